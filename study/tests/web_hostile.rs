//! The web layer under hostile clients, on loopback, bounded in count and time (issue 21): while a
//! synthetic participant answers a whole demo session over HTTP, other clients send oversized
//! bodies, hold slow connections open, try wrong and missing tokens and the participant's key on
//! the console, and race the participant with copies of its answers. The session completes,
//! every accepted submission is stored once and nothing else is.

mod common;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use fencing_study::participant::ParticipantId;
use fencing_study::protocol::Protocol;
use fencing_study::session::{run_session, Respondent, SessionStatus, SyntheticParticipant};
use fencing_study::store::Store;
use fencing_study::web::client::answer_until_ended;
use fencing_study::web::ParticipantState;

use common::{web_session, ScriptedGame};

fn http() -> ureq::Agent {
    ureq::Agent::config_builder().http_status_as_error(false).timeout_global(Some(Duration::from_secs(20))).build().into()
}

#[derive(Default)]
struct Tally {
    requests: AtomicU64,
    refused: AtomicU64,
    accepted_copies: AtomicU64,
    closed: AtomicU64,
    unexpected: std::sync::Mutex<Vec<String>>,
}

impl Tally {
    fn expect(&self, what: &str, status: u16, allowed: &[u16]) {
        self.requests.fetch_add(1, Ordering::Relaxed);
        if allowed.contains(&status) {
            if status >= 400 {
                self.refused.fetch_add(1, Ordering::Relaxed);
            }
        } else {
            self.unexpected.lock().unwrap().push(format!("{what}: status {status}, expected one of {allowed:?}"));
        }
    }
}

#[test]
fn hostile_clients_do_not_disturb_the_session_or_the_store() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = Store::open(&dir.path().join("s.sqlite")).unwrap();
    let protocol = Protocol::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("protocols/demo.toml"), &["heuristic", "characterized-1"]).unwrap();
    let participant = ParticipantId::parse("H01").unwrap();
    let seed = 21;
    let (options, console) = web_session(&protocol, &participant, seed, true);
    let url = console.participant_url();
    let base = format!("http://{}", console.addr());
    let token = console.token().to_owned();
    let key = url.trim_end_matches('/').rsplit('/').next().unwrap().to_owned();
    let done = Arc::new(AtomicBool::new(false));
    let tally = Arc::new(Tally::default());
    let deadline = Instant::now() + Duration::from_secs(120);

    let mut hostile = Vec::new();
    // Oversized bodies, on the participant's API and page and the console's command.
    {
        let (done, tally, url, base, token, key, addr) = (done.clone(), tally.clone(), url.clone(), base.clone(), token.clone(), key.clone(), console.addr());
        hostile.push(std::thread::spawn(move || {
            let agent = http();
            let big = vec![b'x'; 8 << 20];
            let mut rounds = 0;
            // At least 4 rounds, whether or not the session has ended meanwhile; at most 6.
            while (rounds < 4 || !done.load(Ordering::Relaxed)) && rounds < 6 && Instant::now() < deadline {
                for target in [format!("{url}api/answers"), url.clone(), format!("{base}/console/api/command?token={token}")] {
                    match agent.post(&target).header("content-type", "application/json").send(&big[..]) {
                        Ok(r) => tally.expect("oversized body", r.status().as_u16(), &[413]),
                        // The server may close the connection as soon as the limit is passed.
                        Err(_) => {
                            tally.requests.fetch_add(1, Ordering::Relaxed);
                            tally.closed.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                }
                // A declared length over the limit is refused before the body is read: the
                // status line comes back while the client has sent almost nothing.
                if let Ok(mut raw) = TcpStream::connect(addr) {
                    let _ = raw.set_read_timeout(Some(Duration::from_secs(5)));
                    let request = format!("POST /p/{key}/api/answers HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{{", 8 << 20);
                    let _ = raw.write_all(request.as_bytes());
                    let mut head = [0u8; 12];
                    let status = match raw.read_exact(&mut head) {
                        Ok(()) => String::from_utf8_lossy(&head[9..12]).parse::<u16>().unwrap_or(0),
                        Err(_) => 0,
                    };
                    tally.expect("a declared oversized body", status, &[413]);
                }
                rounds += 1;
            }
            0usize
        }));
    }
    // Wrong and missing tokens; the participant's key used for the console; a wrong key.
    {
        let (done, tally, base, key) = (done.clone(), tally.clone(), base.clone(), key.clone());
        hostile.push(std::thread::spawn(move || {
            let agent = http();
            let mut rounds = 0;
            while (rounds < 20 || !done.load(Ordering::Relaxed)) && rounds < 40 && Instant::now() < deadline {
                for path in ["/console", "/console/api/state", "/console/events"] {
                    for q in ["".to_owned(), "?token=wrong".to_owned(), format!("?token={key}")] {
                        let r = agent.get(&format!("{base}{path}{q}")).call().unwrap();
                        tally.expect("console without its token", r.status().as_u16(), &[401]);
                    }
                }
                let r = agent.post(&format!("{base}/console/api/command?token={key}")).send_json(serde_json::json!({"command": "abort", "reason": "hostile"})).unwrap();
                tally.expect("a command with the participant's key", r.status().as_u16(), &[401]);
                let r = agent.get(&format!("{base}/p/not-the-key/api/questionnaire")).call().unwrap();
                tally.expect("a wrong participant key", r.status().as_u16(), &[404]);
                let r = agent.post(&format!("{base}/p/not-the-key/api/answers")).send_json(serde_json::json!({"questionnaire_id": "x", "answers": {}})).unwrap();
                tally.expect("answers under a wrong key", r.status().as_u16(), &[404]);
                let r = agent.post(&format!("{base}/p/{key}/api/answers")).send(&b"{not json"[..]).unwrap();
                tally.expect("a body that is not JSON", r.status().as_u16(), &[400]);
                rounds += 1;
                std::thread::sleep(Duration::from_millis(20));
            }
            0usize
        }));
    }
    // Slow clients: connections that send half a request a byte at a time and hold on.
    {
        let (done, addr) = (done.clone(), console.addr());
        hostile.push(std::thread::spawn(move || {
            let mut held: Vec<TcpStream> = (0..16).filter_map(|_| TcpStream::connect(addr).ok()).collect();
            let partial = b"POST /p/x/api/answers HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 100000\r\n\r\n{";
            let mut i = 0;
            let start = Instant::now();
            while (start.elapsed() < Duration::from_secs(1) || !done.load(Ordering::Relaxed)) && Instant::now() < deadline {
                for s in held.iter_mut() {
                    let _ = s.write_all(&partial[i % partial.len()..i % partial.len() + 1]);
                }
                i += 1;
                std::thread::sleep(Duration::from_millis(50));
            }
            held.len()
        }));
    }
    // A client that trickles a body it declared honestly is cut off at the server's deadline
    // (10 s) with a 408, not left holding its handler.
    {
        let (tally, addr, key) = (tally.clone(), console.addr(), key.clone());
        hostile.push(std::thread::spawn(move || {
            let Ok(mut raw) = TcpStream::connect(addr) else { return 0usize };
            let _ = raw.set_read_timeout(Some(Duration::from_millis(100)));
            let _ = raw.write_all(format!("POST /p/{key}/api/answers HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: 400\r\n\r\n").as_bytes());
            let start = Instant::now();
            let mut head = Vec::new();
            while start.elapsed() < Duration::from_secs(20) && head.len() < 12 {
                let _ = raw.write_all(b" ");
                let mut buf = [0u8; 64];
                if let Ok(n) = raw.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    head.extend_from_slice(&buf[..n]);
                }
            }
            let status = String::from_utf8_lossy(head.get(9..12).unwrap_or(b"000")).parse::<u16>().unwrap_or(0);
            tally.expect("a trickled body", status, &[408]);
            assert!(start.elapsed() >= Duration::from_secs(9), "cut off at the deadline, not before: {:?}", start.elapsed());
            0usize
        }));
    }
    // Copycats: clients that race the participant with valid answers to every open
    // questionnaire, several at once.
    for c in 0..3u64 {
        let (done, tally, url) = (done.clone(), tally.clone(), url.clone());
        hostile.push(std::thread::spawn(move || {
            let agent = http();
            let mut me = SyntheticParticipant::new(100 + c, &[]);
            while !done.load(Ordering::Relaxed) && Instant::now() < deadline {
                let Ok(mut r) = agent.get(&format!("{url}api/questionnaire")).call() else { continue };
                let Ok(state) = r.body_mut().read_json::<ParticipantState>() else { continue };
                if let ParticipantState::Questionnaire(a) = state {
                    let answers = me.answer(&a.questionnaire, &a.history).unwrap_or_default();
                    let r = agent
                        .post(&format!("{url}api/answers"))
                        .send_json(serde_json::json!({"questionnaire_id": a.questionnaire.id, "answers": answers}))
                        .unwrap();
                    let status = r.status().as_u16();
                    if status == 200 {
                        tally.accepted_copies.fetch_add(1, Ordering::Relaxed);
                    }
                    // Stored, already answered or closed by another client; refused when its
                    // answers do not fit.
                    tally.expect("a racing submission", status, &[200, 409, 410, 422]);
                }
                std::thread::sleep(Duration::from_millis(3));
            }
            0usize
        }));
    }

    let aborter = console.aborter();
    let answering = std::thread::spawn(move || {
        let r = answer_until_ended(&url, SyntheticParticipant::new(seed, &[]), Duration::from_secs(60));
        if let Err(e) = &r {
            aborter.abort(&e.to_string());
        }
        r
    });
    let report = run_session(&protocol, &participant, &mut store, &mut ScriptedGame::default(), options).unwrap();
    console.session_ended();
    let answered = answering.join().unwrap().unwrap();
    done.store(true, Ordering::Relaxed);
    let slow_held: usize = hostile.into_iter().map(|h| h.join().unwrap()).sum();
    console.stop().unwrap();

    assert_eq!(report.status, SessionStatus::Completed, "the session goes on");
    let unexpected = tally.unexpected.lock().unwrap().clone();
    assert!(unexpected.is_empty(), "{unexpected:#?}");
    let q = |sql: &str| -> i64 { store.connection().query_row(sql, [], |r| r.get(0)).unwrap() };
    let stored = q("SELECT COUNT(DISTINCT questionnaire) FROM questionnaire_answers");
    let copies = tally.accepted_copies.load(Ordering::Relaxed) as i64;
    // Every accepted submission is one stored questionnaire, and nothing is stored twice.
    assert_eq!(i64::from(answered.answered) + copies, stored, "participant {} + copies {copies} vs stored {stored}", answered.answered);
    assert_eq!(q("SELECT COUNT(*) FROM (SELECT questionnaire, item, value_text, COUNT(*) AS c FROM questionnaire_answers GROUP BY questionnaire, item, value_text HAVING c > 1)"), 0);
    assert!(stored >= 8, "the demo's questionnaires are all answered: {stored}");
    eprintln!(
        "hostile clients: {} requests, {} refused as expected, {} oversized bodies cut off by the server, {} racing copies accepted, {} slow connections held; participant answered {} of {stored} questionnaires; 0 lost",
        tally.requests.load(Ordering::Relaxed),
        tally.refused.load(Ordering::Relaxed),
        tally.closed.load(Ordering::Relaxed),
        copies,
        slow_held,
        answered.answered
    );
}
