//! A session killed with SIGKILL mid-game loses nothing completed, marks the interrupted game
//! and completes when restarted; the database passes `PRAGMA integrity_check`.
//!
//! The child process is this test binary itself, re-run with only `crash_child_session`
//! selected and the database path in the environment: the session runs with the scripted test
//! double, slowed by a sleep per game so that the parent can kill it inside a game.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use common::ScriptedGame;
use fencing_study::participant::ParticipantId;
use fencing_study::protocol::Protocol;
use fencing_study::session::{run_session, ScriptedCommands, SessionOptions, SessionStatus};
use fencing_study::store::Store;

const CHILD_DB_VAR: &str = "FENCING_STUDY_CRASH_CHILD_DB";

fn demo() -> Protocol {
    Protocol::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("protocols/demo.toml"),
        &["heuristic", "characterized-1"],
    )
    .unwrap()
}

fn run(db: &Path, sleep_per_game: Duration) -> fencing_study::session::SessionReport {
    let protocol = demo();
    let participant = ParticipantId::parse("CR-1").unwrap();
    let mut store = Store::open(db).unwrap();
    let mut player = ScriptedGame {
        sleep_per_game,
        ..Default::default()
    };
    run_session(
        &protocol,
        &participant,
        &mut store,
        &mut player,
        SessionOptions::synthetic(
            &protocol,
            &participant,
            Some(11),
            ScriptedCommands::autostart(),
        ),
    )
    .unwrap()
}

/// The child's body; does nothing unless the parent set the database path.
#[test]
fn crash_child_session() {
    if let Ok(db) = std::env::var(CHILD_DB_VAR) {
        run(Path::new(&db), Duration::from_millis(400));
    }
}

/// (id, status, score, frames, sum of frame scores, heart-rate samples) of each game.
type GameSnapshot = (i64, String, Option<i64>, i64, i64, i64);

fn snapshot(conn: &rusqlite::Connection) -> Vec<GameSnapshot> {
    let mut stmt = conn
        .prepare(
            "SELECT g.id, g.status, g.score,
                    (SELECT COUNT(*) FROM frames f WHERE f.game_id = g.id),
                    (SELECT COALESCE(SUM(f.score), 0) FROM frames f WHERE f.game_id = g.id),
                    (SELECT COUNT(*) FROM heart_rate_samples h WHERE h.game_id = g.id)
             FROM games g ORDER BY g.id",
        )
        .unwrap();
    stmt.query_map([], |r| {
        Ok((
            r.get(0)?,
            r.get(1)?,
            r.get(2)?,
            r.get(3)?,
            r.get(4)?,
            r.get(5)?,
        ))
    })
    .unwrap()
    .map(Result::unwrap)
    .collect()
}

#[test]
fn sigkill_mid_game_loses_nothing_completed_and_the_session_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let db: PathBuf = dir.path().join("crash.sqlite");
    // Create the schema first so that the parent can poll from the start.
    drop(Store::open(&db).unwrap());

    let mut child = Process::new(std::env::current_exe().unwrap())
        .args([
            "crash_child_session",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_DB_VAR, &db)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();

    // Wait until at least two games are complete and the next one has started.
    let poll = rusqlite::Connection::open(&db).unwrap();
    poll.busy_timeout(Duration::from_secs(5)).unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let (completed, started): (i64, i64) = poll
            .query_row("SELECT COALESCE(SUM(status = 'completed'), 0), COALESCE(SUM(status = 'started'), 0) FROM games", [], |r| Ok((r.get(0)?, r.get(1)?)))
            .unwrap_or((0, 0));
        if completed >= 2 && started == 1 {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the child never reached a third game"
        );
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the child ended before it could be killed: {status}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    // std's kill is SIGKILL on Unix: no destructor, no flush, no rollback runs in the child.
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success());

    let before = snapshot(&poll);
    let completed_before: Vec<&GameSnapshot> =
        before.iter().filter(|g| g.1 == "completed").collect();
    let interrupted: Vec<&GameSnapshot> = before.iter().filter(|g| g.1 == "started").collect();
    assert!(completed_before.len() >= 2, "{before:?}");
    assert_eq!(interrupted.len(), 1, "{before:?}");
    // The interrupted game's frames were never committed: a game is one transaction.
    assert_eq!(interrupted[0].3, 0);
    assert!(
        completed_before.iter().all(|g| g.3 == 2000 && g.5 == 20),
        "{completed_before:?}"
    );
    drop(poll);

    // Restart: resume at the next game, complete the session.
    let report = run(&db, Duration::ZERO);
    assert_eq!(report.status, SessionStatus::Completed);
    assert!(report.resumed);
    assert_eq!(report.interrupted_games, vec![interrupted[0].0]);
    assert_eq!(report.games_completed, 6);

    let store = Store::open(&db).unwrap();
    assert_eq!(store.integrity_check().unwrap(), "ok");
    let after = snapshot(store.connection());
    // Every game completed before the kill is there, unchanged.
    for g in &completed_before {
        assert!(after.contains(g), "{g:?} changed or lost: {after:?}");
    }
    // The interrupted one is kept, marked aborted with the reason.
    let (status, reason): (String, String) = store
        .connection()
        .query_row(
            "SELECT status, abort_reason FROM games WHERE id = ?1",
            [interrupted[0].0],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .unwrap();
    assert_eq!(
        (status.as_str(), reason.as_str()),
        ("aborted", "interrupted: process ended")
    );
    // Its slot was played again as a second attempt; no slot was played twice to completion.
    let slots: i64 = store.connection().query_row("SELECT COUNT(DISTINCT section_number || '/' || game_number) FROM games WHERE status = 'completed'", [], |r| r.get(0)).unwrap();
    assert_eq!(slots, 6);
    let sessions: i64 = store
        .connection()
        .query_row(
            "SELECT COUNT(*) FROM sessions WHERE status = 'completed' AND restarts = 1",
            [],
            |r| r.get(0),
        )
        .unwrap();
    assert_eq!(sessions, 1);
}
