//! The README's main job: `fencing session --synthetic` on its embedded defaults runs a
//! synthetic participant through the demo protocol with simulated games, stores it, writes the
//! report, and `fencing export` turns the store into CSV.

use std::process::Command;

fn fencing(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fencing")).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_synthetic_session_is_stored_reported_and_exported() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("data/fencing.sqlite");
    let rrd = dir.path().join("rrd");
    let (ok, stdout, stderr) = fencing(&["session", "--synthetic", "--db", db.to_str().unwrap(), "--rrd-dir", rrd.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("Completed") && stdout.contains("6 games completed"), "{stdout}");
    // The log says where the session stands, a line per step.
    assert!(stderr.contains("step 1 of") && stderr.contains("start/demographics") && stderr.contains(": completed"), "{stderr}");
    // Every game, practice included, is a rerun file of its own.
    let files: Vec<String> = std::fs::read_dir(&rrd).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(files.iter().filter(|f| f.starts_with("game-") && f.ends_with(".rrd")).count(), 6, "{files:?}");
    assert!(files.iter().any(|f| f.starts_with("practice-")), "{files:?}");
    assert!(stdout.contains(db.to_str().unwrap()), "it says where the data is: {stdout}");
    assert!(stderr.contains("report.html"), "it says where the report is: {stderr}");
    assert!(stderr.contains("questionnaires answered over HTTP"), "the synthetic participant answers through the page's API: {stderr}");
    assert!(dir.path().join("data/report/report.html").exists());
    let html = std::fs::read_to_string(dir.path().join("data/report/report.html")).unwrap();
    assert!(html.contains("Synthetic data.") && html.contains("1 of 1 participants are synthetic"), "the report says the data are synthetic");

    // Who the synthetic participant was is stored with the session, and the person model's
    // traits and what it had learned with each game.
    {
        let conn = rusqlite::Connection::open(&db).unwrap();
        let (testing, traits): (bool, String) = conn.query_row("SELECT testing_mode, synthetic_participant FROM sessions", [], |r| Ok((r.get(0)?, r.get(1)?))).unwrap();
        assert!(testing);
        let traits: serde_json::Value = serde_json::from_str(&traits).unwrap();
        assert!(traits["heart_rate"]["walking_bpm"].as_f64().unwrap() > traits["heart_rate"]["resting_bpm"].as_f64().unwrap(), "{traits}");
        let records: Vec<(String, String)> = conn.prepare("SELECT attacker, attacker_record FROM games ORDER BY order_in_session").unwrap().query_map([], |r| Ok((r.get(0)?, r.get(1)?))).unwrap().map(Result::unwrap).collect();
        assert_eq!(records.len(), 6);
        let played: Vec<u64> = records
            .iter()
            .map(|(attacker, record)| {
                assert_eq!(attacker, "person");
                let r: serde_json::Value = serde_json::from_str(record).unwrap();
                assert_eq!(r["model"], "person");
                assert!(r["traits"]["peak_speed_mps"].as_f64().unwrap() > 0.0, "{r}");
                r["session"]["games_played"].as_u64().unwrap()
            })
            .collect();
        assert!(played.windows(2).all(|w| w[1] > w[0]), "one person learning from game to game: games played {played:?}");
    }

    let (ok, _, stderr) = fencing(&["session", "--synthetic", "--db", db.to_str().unwrap()]);
    assert!(!ok, "a completed session is not run again");
    assert!(!stderr.contains("panicked"), "{stderr}");

    let out = dir.path().join("export");
    let (ok, stdout, stderr) = fencing(&["export", "--db", db.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("games.csv: 6 rows"), "{stdout}");
    let frames = std::fs::read_to_string(out.join("frames.csv")).unwrap();
    assert!(frames.lines().count() >= 6 * 2000, "every recorded tick is exported");
}

#[test]
fn a_participant_id_that_is_not_pseudonymous_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("f.sqlite");
    let (ok, _, stderr) = fencing(&["session", "--synthetic", "--participant", "jane.doe@example.org", "--db", db.to_str().unwrap()]);
    assert!(!ok, "a participant id that looks like a name or e-mail is refused");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// A real participant's session serves the console, waits for the experimenter, and ends when
/// the experimenter aborts it from the console (no tracker is running, so no game is played).
#[test]
fn a_real_participant_session_is_steered_from_the_console() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("f.sqlite");
    let mut child = Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["session", "--participant", "P042", "--web", "127.0.0.1:0", "--tracker-service", "fencing/tracker/nobody-here", "--db", db.to_str().unwrap(), "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut console = None;
    let mut token = None;
    let mut lines = stderr.lines();
    for line in lines.by_ref() {
        let line = line.unwrap();
        // Log lines (time, level, message): the addresses follow their labels.
        if let Some((_, url)) = line.split_once("experimenter's console: ") {
            console = Some(url.to_owned());
        }
        if let Some((_, t)) = line.split_once("console token: ") {
            token = Some(t.to_owned());
            break;
        }
    }
    let (console, token) = (console.expect("console address printed"), token.expect("token printed"));
    let base = console.split("/console").next().unwrap().to_owned();
    let agent: ureq::Agent = ureq::Agent::config_builder().http_status_as_error(false).build().into();
    // The console is up before the session is opened: "opening", then waiting for Start.
    let started = std::time::Instant::now();
    let state = loop {
        let state: serde_json::Value = agent.get(&format!("{base}/console/api/state?token={token}")).call().unwrap().body_mut().read_json().unwrap();
        if state["session"]["state"] != "opening" || started.elapsed().as_secs() > 30 {
            break state;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert_eq!(state["session"]["state"], "waiting_for_start", "{state}");
    assert_eq!(state["session"]["participant"], "P042");
    let status = agent
        .post(&format!("{base}/console/api/command?token={token}"))
        .send_json(serde_json::json!({"command": "abort", "reason": "rehearsal over"}))
        .unwrap()
        .status();
    assert_eq!(status.as_u16(), 202);
    let out = child.wait_with_output().unwrap();
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    assert!(out.status.success(), "{rest:?}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["status"]["status"], "aborted", "{report}");
    assert_eq!(report["status"]["reason"], "rehearsal over");
    let conn = rusqlite::Connection::open(&db).unwrap();
    let (source, testing): (String, bool) = conn.query_row("SELECT heart_rate_source, testing_mode FROM sessions", [], |r| Ok((r.get(0)?, r.get(1)?))).unwrap();
    assert_eq!((source.as_str(), testing), ("none", false));
}
