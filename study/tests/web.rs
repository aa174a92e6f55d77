//! The web layer over HTTP: the synthetic participant answers through the participant API, the
//! console needs its token, streams the session and aborts it; refused answers are explained and
//! nothing of them is stored.

mod common;

use std::path::Path;
use std::time::Duration;

use fencing_study::participant::ParticipantId;
use fencing_study::protocol::Protocol;
use fencing_study::session::{
    run_session, Command, SessionStatus, SyntheticParticipant,
};
use fencing_study::store::Store;
use fencing_study::web::client::answer_until_ended;

use common::{spawn_guarded, tam_only, web_session, ScriptedGame};

fn demo() -> Protocol {
    Protocol::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("protocols/demo.toml"),
        &["heuristic", "characterized-1"],
    )
    .unwrap()
}

fn count(store: &Store, sql: &str) -> i64 {
    store.connection().query_row(sql, [], |r| r.get(0)).unwrap()
}

#[test]
fn a_synthetic_session_answers_every_questionnaire_through_http() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = Store::open(&dir.path().join("s.sqlite")).unwrap();
    let protocol = demo();
    let participant = ParticipantId::parse("W01").unwrap();
    let seed = 11;
    let (options, console) = web_session(&protocol, &participant, seed, true);
    let url = console.participant_url();
    let aborter = console.aborter();
    let answering = std::thread::spawn(move || {
        let r = answer_until_ended(
            &url,
            SyntheticParticipant::new(seed, &[]),
            Duration::from_secs(60),
        );
        if let Err(e) = &r {
            aborter.abort(&e.to_string());
        }
        r
    });
    let report = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut ScriptedGame::default(),
        options,
    )
    .unwrap();
    console.session_ended();
    let answered = answering.join().unwrap().unwrap();
    assert_eq!(report.status, SessionStatus::Completed);
    let stored_questionnaires = count(
        &store,
        "SELECT COUNT(DISTINCT questionnaire) FROM questionnaire_answers",
    );
    assert!(
        stored_questionnaires >= 8,
        "demo asks ≥ 8 questionnaires, {stored_questionnaires} stored"
    );
    assert_eq!(
        i64::from(answered.answered),
        stored_questionnaires,
        "every stored answer came over HTTP"
    );
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM events WHERE kind = 'answers_refused'"
        ),
        0
    );
    console.stop().unwrap();
}

fn http() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(20)))
        .build()
        .into()
}

#[test]
fn refused_answers_name_each_problem_and_store_nothing_until_corrected() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = Store::open(&dir.path().join("s.sqlite")).unwrap();
    let protocol = tam_only();
    let participant = ParticipantId::parse("W02").unwrap();
    let (options, console) = web_session(&protocol, &participant, 5, true);
    let url = console.participant_url();
    let db = dir.path().join("s.sqlite");
    let aborter = console.aborter();
    let client = spawn_guarded(aborter, move || {
        let agent = http();
        // Wait for the TAM.
        let q = loop {
            let v: serde_json::Value = agent
                .get(&format!("{url}api/questionnaire"))
                .call()
                .unwrap()
                .body_mut()
                .read_json()
                .unwrap();
            if v["state"] == "questionnaire" {
                break v["questionnaire"].clone();
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        let id = q["id"].as_str().unwrap().to_owned();
        let items: Vec<String> = q["items"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i["id"].as_str().unwrap().to_owned())
            .collect();
        // A 6 on the 5-point scale, and the last item missing.
        let mut answers = serde_json::Map::new();
        for (n, item) in items.iter().enumerate() {
            let v = match n {
                0 => "6".to_owned(),
                n if n == items.len() - 1 => continue,
                _ => "4".to_owned(),
            };
            answers.insert(item.clone(), serde_json::json!([v]));
        }
        let post = |answers: &serde_json::Map<String, serde_json::Value>| {
            let mut r = agent
                .post(&format!("{url}api/answers"))
                .send_json(serde_json::json!({"questionnaire_id": id, "answers": answers}))
                .unwrap();
            let status = r.status().as_u16();
            (
                status,
                r.body_mut().read_json::<serde_json::Value>().unwrap(),
            )
        };
        let (status, body) = post(&answers);
        assert_eq!(status, 422, "{body}");
        let fields: Vec<&str> = body["errors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["field"].as_str().unwrap())
            .collect();
        assert_eq!(
            fields,
            vec![items[0].as_str(), items[items.len() - 1].as_str()],
            "{body}"
        );
        assert!(
            body["message"]
                .as_str()
                .unwrap()
                .contains("not on the 5-point scale"),
            "{body}"
        );
        // Nothing stored yet (the store is read by a second connection, as a researcher would).
        let peek = rusqlite::Connection::open(&db).unwrap();
        let n: i64 = peek
            .query_row("SELECT COUNT(*) FROM questionnaire_answers", [], |r| {
                r.get(0)
            })
            .unwrap();
        assert_eq!(n, 0);
        // A field that is not an item is refused too.
        let mut tampered = answers.clone();
        tampered.insert("other.participant".into(), serde_json::json!(["1"]));
        assert_eq!(post(&tampered).0, 422);
        // Corrected: stored.
        answers.insert(items[0].clone(), serde_json::json!(["5"]));
        answers.insert(items[items.len() - 1].clone(), serde_json::json!(["3"]));
        let (status, body) = post(&answers);
        assert_eq!(status, 200, "{body}");
        // The same questionnaire again: closed.
        assert_eq!(post(&answers).0, 409);
        (id, items)
    });
    let report = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut ScriptedGame::default(),
        options,
    )
    .unwrap();
    let (id, items) = client.join().unwrap();
    assert_eq!(report.status, SessionStatus::Completed);
    let stored: Vec<(String, String)> = {
        let mut stmt = store
            .connection()
            .prepare("SELECT item, value_text FROM questionnaire_answers WHERE questionnaire = ?1 ORDER BY id")
            .unwrap();
        stmt.query_map([&id], |r| Ok((r.get(0)?, r.get(1)?)))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap()
    };
    assert_eq!(stored.len(), items.len());
    assert_eq!(stored[0], (items[0].clone(), "5".to_owned()));
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM events WHERE kind = 'answers_refused'"
        ),
        2
    );
    console.stop().unwrap();
}

#[test]
fn the_console_needs_its_token_streams_the_session_and_aborts_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = Store::open(&dir.path().join("s.sqlite")).unwrap();
    let protocol = tam_only();
    let participant = ParticipantId::parse("W03").unwrap();
    // No autostart: the session waits for the console's start.
    let (options, console) = web_session(&protocol, &participant, 9, false);
    let base = format!("http://{}", console.addr());
    let token = console.token().to_owned();
    let participant_url = console.participant_url();
    let aborter = console.aborter();
    let client = spawn_guarded(aborter, move || {
        let agent = http();
        let get = |path: &str| {
            agent
                .get(&format!("{base}{path}"))
                .call()
                .unwrap()
                .status()
                .as_u16()
        };
        assert_eq!(get("/console"), 401);
        assert_eq!(get("/console?token=wrong"), 401);
        assert_eq!(get("/console/events"), 401);
        assert_eq!(get("/console/api/state"), 401);
        assert_eq!(get(&format!("/console?token={token}")), 200);
        assert_eq!(
            get("/p/not-the-key/"),
            404,
            "the participant page needs its key"
        );
        assert_eq!(get("/p/not-the-key/api/questionnaire"), 404);
        let no_token = agent
            .post(&format!("{base}/console/api/command"))
            .send_json(Command::Start)
            .unwrap();
        assert_eq!(no_token.status().as_u16(), 401);
        // The event stream's first event is the session waiting for its start.
        let mut events = agent
            .get(&format!("{base}/console/events?token={token}"))
            .call()
            .unwrap();
        assert_eq!(events.status().as_u16(), 200);
        let mut reader = std::io::BufReader::new(events.body_mut().as_reader());
        let mut data = String::new();
        use std::io::BufRead;
        let mut line = String::new();
        // Events until the runner has opened the session (the server is up before it).
        while reader.read_line(&mut line).unwrap() > 0 {
            if let Some(d) = line.strip_prefix("data: ") {
                data = d.trim().to_owned();
                if !data.contains("\"state\":\"opening\"") {
                    break;
                }
            }
            line.clear();
        }
        let first: serde_json::Value = serde_json::from_str(&data).unwrap();
        assert_eq!(first["session"]["state"], "waiting_for_start", "{first}");
        assert_eq!(first["session"]["participant"], "W03");
        let command = |c: Command| {
            agent
                .post(&format!("{base}/console/api/command"))
                .header("authorization", &format!("Bearer {token}"))
                .send_json(c)
                .unwrap()
                .status()
                .as_u16()
        };
        assert_eq!(command(Command::Start), 202);
        // Wait for the TAM, then abort instead of answering.
        loop {
            let v: serde_json::Value = agent
                .get(&format!("{participant_url}api/questionnaire"))
                .call()
                .unwrap()
                .body_mut()
                .read_json()
                .unwrap();
            if v["state"] == "questionnaire" {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        assert_eq!(
            command(Command::Note {
                text: "participant asked for water".into()
            }),
            202
        );
        assert_eq!(
            command(Command::Abort {
                reason: "participant withdrew".into()
            }),
            202
        );
        let bad = agent
            .post(&format!("{base}/console/api/command?token={token}"))
            .send("{\"command\":\"explode\"}")
            .unwrap();
        assert_eq!(bad.status().as_u16(), 400);
        // The stream shows the abort.
        let mut saw_abort = false;
        line.clear();
        while reader.read_line(&mut line).unwrap() > 0 {
            if let Some(d) = line.strip_prefix("data: ") {
                let v: serde_json::Value = serde_json::from_str(d.trim()).unwrap();
                if v["session"]["state"] == "aborted" {
                    assert_eq!(v["session"]["reason"], "participant withdrew");
                    saw_abort = true;
                    break;
                }
            }
            line.clear();
        }
        assert!(saw_abort);
    });
    let report = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut ScriptedGame::default(),
        options,
    )
    .unwrap();
    assert_eq!(
        report.status,
        SessionStatus::Aborted("participant withdrew".into())
    );
    client.join().unwrap();
    assert_eq!(
        count(&store, "SELECT COUNT(*) FROM questionnaire_answers"),
        0
    );
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM games WHERE status = 'completed'"
        ),
        1,
        "the game before the abort is kept"
    );
    console.stop().unwrap();
}
