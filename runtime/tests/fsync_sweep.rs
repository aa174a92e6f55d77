//! Killed at every fsync of a short synthetic session (`strace -e inject=…:signal=KILL`), then
//! run again to its end, the store holds what an uninterrupted run holds: every step's
//! heart-rate samples once, every game completed once (a game the kill interrupted is kept as an
//! aborted attempt, never counted), every answer once, and the session completed. The store's
//! promise — nothing recorded is lost or duplicated — tried at every commit, not argued.
//!
//! Needs strace (`.ci/run` installs it); under CI a missing strace fails the test instead of
//! skipping it.

use std::path::Path;
use std::process::Command;

const PROTOCOL: &str = r#"
name = "fsync-sweep"
description = "the shortest protocol with every kind of step"
[baseline]
sit_s = 3.0
walk_s = 3.0
[familiarisation]
duration_s = 2.0
[practice]
games = 1
speed_scale = 0.5
policy = "heuristic"
[counterbalancing]
method = "none"
[[sections]]
name = "only"
policy = "heuristic"
games = 2
break_s = 2.0
speed_scale = 1.0
counterbalanced = false
questionnaires = ["adjective-checklist"]
[end]
questionnaires = ["tam"]
[testing]
strategies = ["stab"]
"#;

fn session(db: &Path, protocol: &Path, strace_kill_at: Option<usize>) -> std::process::Output {
    let bin = env!("CARGO_BIN_EXE_fencing");
    let args = ["session", "--synthetic", "--participant", "P001", "--protocol", protocol.to_str().unwrap(), "--db", db.to_str().unwrap()];
    match strace_kill_at {
        None => Command::new(bin).args(args).output().unwrap(),
        Some(n) => Command::new("strace")
            .args(["-f", "-qq", "-o", "/dev/null", "-e", "trace=fsync,fdatasync", "-e", &format!("inject=fsync,fdatasync:signal=KILL:when={n}"), bin])
            .args(args)
            .output()
            .unwrap(),
    }
}

/// What the store holds, as counts that an interrupted-then-finished run must reproduce.
fn contents(db: &Path) -> Vec<(String, i64)> {
    let conn = rusqlite::Connection::open(db).unwrap();
    let q = |sql: &str| -> i64 { conn.query_row(sql, [], |r| r.get(0)).unwrap() };
    vec![
        ("completed sessions".into(), q("SELECT COUNT(*) FROM sessions WHERE status = 'completed'")),
        ("completed games".into(), q("SELECT COUNT(*) FROM games WHERE status = 'completed'")),
        ("frames of completed games".into(), q("SELECT COUNT(*) FROM frames f JOIN games g ON g.id = f.game_id WHERE g.status = 'completed'")),
        ("frames of other games".into(), q("SELECT COUNT(*) FROM frames f JOIN games g ON g.id = f.game_id WHERE g.status <> 'completed'")),
        ("heart-rate samples outside games".into(), q("SELECT COUNT(*) FROM heart_rate_samples WHERE game_id IS NULL")),
        ("heart-rate samples of completed games".into(), q("SELECT COUNT(*) FROM heart_rate_samples h JOIN games g ON g.id = h.game_id WHERE g.status = 'completed'")),
        ("samples at a session time stored twice".into(), q("SELECT COUNT(*) FROM (SELECT 1 FROM heart_rate_samples h LEFT JOIN games g ON g.id = h.game_id WHERE g.id IS NULL OR g.status = 'completed' GROUP BY h.session_id, h.session_time_s HAVING COUNT(*) > 1)")),
        ("answers".into(), q("SELECT COUNT(*) FROM questionnaire_answers")),
        ("steps done".into(), q("SELECT COUNT(*) FROM session_steps WHERE status = 'done'")),
        ("baselines set".into(), q("SELECT COUNT(*) FROM sessions WHERE resting_baseline_bpm IS NOT NULL AND walking_baseline_bpm IS NOT NULL")),
    ]
}

fn completed(db: &Path) -> bool {
    db.exists() && rusqlite::Connection::open(db).unwrap().query_row("SELECT COUNT(*) FROM sessions WHERE status = 'completed'", [], |r| r.get::<_, i64>(0)).unwrap_or(0) == 1
}

#[test]
fn a_session_killed_at_any_fsync_and_run_again_stores_what_an_uninterrupted_one_does() {
    if Command::new("strace").arg("-V").output().is_err() {
        assert!(std::env::var_os("CI").is_none(), "strace is needed for the fsync sweep (.ci/run installs it)");
        eprintln!("skipped: strace not found");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let protocol = dir.path().join("fsync-sweep.toml");
    std::fs::write(&protocol, PROTOCOL).unwrap();

    // The uninterrupted run, and how many fsyncs it makes.
    let reference_db = dir.path().join("reference.sqlite");
    let out = session(&reference_db, &protocol, None);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let reference = contents(&reference_db);
    let trace = dir.path().join("trace");
    let counted = Command::new("strace")
        .args(["-f", "-qq", "-o", trace.to_str().unwrap(), "-e", "trace=fsync,fdatasync", env!("CARGO_BIN_EXE_fencing")])
        .args(["session", "--synthetic", "--participant", "P001", "--protocol", protocol.to_str().unwrap(), "--db", dir.path().join("counted.sqlite").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(counted.status.success(), "{}", String::from_utf8_lossy(&counted.stderr));
    let fsyncs = std::fs::read_to_string(&trace).unwrap().lines().filter(|l| l.contains("fsync(") || l.contains("fdatasync(")).count();
    assert!(fsyncs >= 10, "a session commits at every step: {fsyncs} fsyncs");
    eprintln!("{fsyncs} fsyncs in an uninterrupted run");

    let mut killed = 0;
    for n in 1..=fsyncs {
        let db = dir.path().join(format!("killed-{n}.sqlite"));
        let out = session(&db, &protocol, Some(n));
        if !out.status.success() {
            killed += 1;
        }
        // Run it again until it has ended (a kill after the last commit leaves it completed).
        let mut runs = 0;
        while !completed(&db) {
            runs += 1;
            assert!(runs <= 2, "kill at fsync {n}: the session did not complete after a restart");
            let again = session(&db, &protocol, None);
            assert!(again.status.success(), "kill at fsync {n}, restart: {}", String::from_utf8_lossy(&again.stderr));
        }
        assert_eq!(contents(&db), reference, "killed at fsync {n} of {fsyncs}, then run again");
    }
    assert!(killed >= fsyncs / 2, "the injection killed the runs ({killed} of {fsyncs})");
}
