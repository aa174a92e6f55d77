//! Whole synthetic sessions under the simulated clock: what is stored, the experimenter's
//! commands, aborted games, the export.

mod common;

use std::path::{Path, PathBuf};

use common::ScriptedGame;
use fencing_study::export::export;
use fencing_study::participant::ParticipantId;
use fencing_study::protocol::Protocol;
use fencing_study::session::{
    run_session, Command, ScriptedCommands, SessionError, SessionOptions, SessionStatus,
};
use fencing_study::store::Store;

fn demo() -> Protocol {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("protocols/demo.toml");
    Protocol::load(&path, &["heuristic", "characterized-1"]).unwrap()
}

fn count(store: &Store, sql: &str) -> i64 {
    store.connection().query_row(sql, [], |r| r.get(0)).unwrap()
}

fn temp_db() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("study.sqlite");
    (dir, db)
}

#[test]
fn a_synthetic_session_runs_the_whole_demo_protocol_and_stores_everything() {
    let (_dir, db) = temp_db();
    let protocol = demo();
    let participant = ParticipantId::parse("SYN-001").unwrap();
    let mut store = Store::open(&db).unwrap();
    let mut player = ScriptedGame::default();
    let wall = std::time::Instant::now();
    let report = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut player,
        SessionOptions::synthetic(
            &protocol,
            &participant,
            Some(7),
            ScriptedCommands::autostart(),
        ),
    )
    .unwrap();
    assert_eq!(report.status, SessionStatus::Completed);
    assert_eq!(report.games_completed, 6);
    assert_eq!(report.counterbalancing, "balanced-latin-square");
    // Baselines, familiarisation, practice, 6 games of 20 s and 4 breaks of 15 s: over 4 minutes
    // of session time, in much less wall time.
    assert!(report.session_time_s > 240.0, "{}", report.session_time_s);
    assert!(wall.elapsed().as_secs_f64() < report.session_time_s);

    // Two practice games at a slowed speed, not recorded; then six recorded games.
    assert_eq!(player.played.len(), 8);
    assert!(player.played[..2]
        .iter()
        .all(|r| !r.record && r.speed_scale < 1.0));
    assert!(player.played[2..]
        .iter()
        .all(|r| r.record && r.attacker != "participant"));
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games"), 6);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games WHERE status = 'completed' AND ticks = 2000 AND round_complete = 1"), 6);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM frames"), 6 * 2000);
    assert_eq!(
        count(&store, "SELECT COUNT(DISTINCT game_id) FROM frames"),
        6
    );
    // The frames' last score is the game's score.
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games g WHERE g.score = (SELECT score FROM frames f WHERE f.game_id = g.id AND f.tick = 1999)"), 6);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games WHERE ground_truth_agreement BETWEEN 0.5 AND 1.0 AND peak_heart_rate_bpm > 40"), 6);
    // Heart rate: about one sample a second, baselines included, and the baselines recorded.
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM heart_rate_samples WHERE phase = 'baseline_sit'"
        ),
        60
    );
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM heart_rate_samples WHERE phase = 'game'"
        ),
        6 * 20
    );
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM sessions WHERE resting_baseline_bpm < walking_baseline_bpm"
        ),
        1
    );
    // Sections in the recorded order; the Latin square's first row for the first participant.
    assert_eq!(count(&store, "SELECT COUNT(*) FROM sections"), 2);
    let order: String = store
        .connection()
        .query_row("SELECT section_order FROM sessions", [], |r| r.get(0))
        .unwrap();
    assert_eq!(order, "[\"heuristic\",\"characterized-1\"]");
    // Questionnaires: after each section adjectives (+others) and TAM; one comparison after
    // section 2; four short questions at the end.
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM questionnaire_answers WHERE kind = 'tam'"
        ),
        14
    );
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM questionnaire_answers WHERE kind = 'pairwise-comparison'"
        ),
        2
    );
    assert!(
        count(
            &store,
            "SELECT COUNT(*) FROM questionnaire_answers WHERE kind = 'adjective-checklist'"
        ) >= 20
    );
    assert_eq!(count(&store, "SELECT COUNT(DISTINCT questionnaire) FROM questionnaire_answers WHERE kind LIKE 'short-question-%'"), 4);
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM sessions WHERE status = 'completed' AND ended_at IS NOT NULL"
        ),
        1
    );
    assert_eq!(store.integrity_check().unwrap(), "ok");

    // Running it again is refused: the session is complete.
    let again = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut player,
        SessionOptions::synthetic(
            &protocol,
            &participant,
            Some(7),
            ScriptedCommands::autostart(),
        ),
    );
    assert!(
        matches!(again, Err(SessionError::AlreadyEnded { .. })),
        "{again:?}"
    );
}

#[test]
fn the_same_seed_gives_the_same_session() {
    let protocol = demo();
    let participant = ParticipantId::parse("P1").unwrap();
    let mut answers = Vec::new();
    for _ in 0..2 {
        let (_dir, db) = temp_db();
        let mut store = Store::open(&db).unwrap();
        run_session(
            &protocol,
            &participant,
            &mut store,
            &mut ScriptedGame::default(),
            SessionOptions::synthetic(&protocol, &participant, None, ScriptedCommands::autostart()),
        )
        .unwrap();
        let mut stmt = store
            .connection()
            .prepare("SELECT item || '=' || value_text FROM questionnaire_answers ORDER BY id")
            .unwrap();
        let a: Vec<String> = stmt
            .query_map([], |r| r.get(0))
            .unwrap()
            .map(Result::unwrap)
            .collect();
        let mut stmt = store.connection().prepare("SELECT score || ',' || attacker || ',' || COALESCE(peak_heart_rate_bpm, -1) FROM games ORDER BY id").unwrap();
        let g: Vec<String> = stmt
            .query_map([], |r| r.get(0))
            .unwrap()
            .map(Result::unwrap)
            .collect();
        answers.push((a, g));
    }
    assert_eq!(answers[0], answers[1]);
}

#[test]
fn experimenter_commands_pause_note_repeat_and_are_recorded() {
    let (_dir, db) = temp_db();
    let protocol = demo();
    let participant = ParticipantId::parse("P2").unwrap();
    let mut store = Store::open(&db).unwrap();
    let script = vec![
        (
            "section-1/break-1".to_owned(),
            Command::Note {
                text: "bat slipped".into(),
            },
        ),
        (
            "section-1/break-1".to_owned(),
            Command::RepeatGame {
                reason: "participant dropped the bat".into(),
            },
        ),
        ("section-2/game-1".to_owned(), Command::Pause),
        ("section-2/game-1".to_owned(), Command::Resume),
    ];
    let report = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut ScriptedGame::default(),
        SessionOptions::synthetic(
            &protocol,
            &participant,
            Some(3),
            ScriptedCommands::new(script),
        ),
    )
    .unwrap();
    assert_eq!(report.status, SessionStatus::Completed);
    assert_eq!(report.games_completed, 6);
    // Game 1 of section 1 was played twice; the first is kept, marked repeated.
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games"), 7);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games WHERE repeated_reason = 'participant dropped the bat' AND section_number = 1 AND game_number = 1 AND attempt = 1"), 1);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games WHERE section_number = 1 AND game_number = 1 AND attempt = 2 AND status = 'completed'"), 1);
    assert_eq!(
        count(&store, "SELECT COUNT(*) FROM frames"),
        7 * 2000,
        "the repeated game's frames are kept"
    );
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM notes WHERE text = 'bat slipped' AND game_id IS NOT NULL"
        ),
        1
    );
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM events WHERE kind IN ('paused', 'resumed')"
        ),
        2
    );
}

#[test]
fn an_abort_ends_the_session_with_its_reason_and_keeps_what_was_done() {
    let (_dir, db) = temp_db();
    let protocol = demo();
    let participant = ParticipantId::parse("P3").unwrap();
    let mut store = Store::open(&db).unwrap();
    let script = vec![(
        "section-1/game-3".to_owned(),
        Command::Abort {
            reason: "participant felt dizzy".into(),
        },
    )];
    let report = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut ScriptedGame::default(),
        SessionOptions::synthetic(
            &protocol,
            &participant,
            Some(3),
            ScriptedCommands::new(script),
        ),
    )
    .unwrap();
    assert_eq!(
        report.status,
        SessionStatus::Aborted("participant felt dizzy".into())
    );
    assert_eq!(report.games_completed, 2);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM sessions WHERE status = 'aborted' AND abort_reason = 'participant felt dizzy'"), 1);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM frames"), 2 * 2000);
}

#[test]
fn a_pause_nobody_resumes_suspends_and_a_restart_goes_on() {
    let (_dir, db) = temp_db();
    let protocol = demo();
    let participant = ParticipantId::parse("P4").unwrap();
    let mut store = Store::open(&db).unwrap();
    let script = vec![("section-2/game-1".to_owned(), Command::Pause)];
    let report = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut ScriptedGame::default(),
        SessionOptions::synthetic(
            &protocol,
            &participant,
            Some(3),
            ScriptedCommands::new(script),
        ),
    )
    .unwrap();
    assert!(
        matches!(report.status, SessionStatus::Suspended(_)),
        "{:?}",
        report.status
    );
    assert_eq!(report.games_completed, 3);
    let report = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut ScriptedGame::default(),
        SessionOptions::synthetic(
            &protocol,
            &participant,
            Some(3),
            ScriptedCommands::autostart(),
        ),
    )
    .unwrap();
    assert_eq!(report.status, SessionStatus::Completed);
    assert!(report.resumed);
    assert_eq!(report.games_completed_this_run, 3);
    assert_eq!(report.games_completed, 6);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM sessions"), 1);
}

#[test]
fn a_game_the_loop_aborts_is_kept_and_played_again() {
    let (_dir, db) = temp_db();
    let protocol = demo();
    let participant = ParticipantId::parse("P5").unwrap();
    let mut store = Store::open(&db).unwrap();
    let mut player = ScriptedGame {
        abort_once: vec![2],
        ..Default::default()
    };
    let report = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut player,
        SessionOptions::synthetic(
            &protocol,
            &participant,
            Some(3),
            ScriptedCommands::autostart(),
        ),
    )
    .unwrap();
    assert_eq!(report.status, SessionStatus::Completed);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games WHERE status = 'aborted' AND abort_reason LIKE 'watchdog%' AND order_in_session = 2 AND ticks = 1000"), 1);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games WHERE status = 'completed' AND order_in_session = 2 AND attempt = 2"), 1);
    assert_eq!(report.games_completed, 6);
}

#[test]
fn export_writes_long_format_csv_with_headers() {
    let (dir, db) = temp_db();
    let protocol = demo();
    let participant = ParticipantId::parse("P6").unwrap();
    {
        let mut store = Store::open(&db).unwrap();
        run_session(
            &protocol,
            &participant,
            &mut store,
            &mut ScriptedGame::default(),
            SessionOptions::synthetic(
                &protocol,
                &participant,
                Some(1),
                ScriptedCommands::autostart(),
            ),
        )
        .unwrap();
    }
    let out = dir.path().join("export");
    let summary = export(&db, &out).unwrap();
    let rows: std::collections::BTreeMap<String, u64> = summary
        .files
        .iter()
        .map(|(p, n)| (p.file_name().unwrap().to_string_lossy().into_owned(), *n))
        .collect();
    assert_eq!(rows["games.csv"], 6);
    assert_eq!(rows["frames.csv"], 12_000);
    assert!(rows["heart_rate.csv"] > 200);
    assert!(rows["answers.csv"] > 30);

    let games = std::fs::read_to_string(out.join("games.csv")).unwrap();
    let mut lines = games.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..3], ["study", "participant", "session_id"]);
    for col in [
        "policy",
        "score",
        "ground_truth_agreement",
        "safety_interventions",
        "status",
        "started_at",
        "peak_heart_rate_bpm",
        "walking_baseline_bpm",
    ] {
        assert!(header.contains(&col), "{col} missing from {header:?}");
    }
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(first.len(), header.len());
    let started = first[header.iter().position(|h| *h == "started_at").unwrap()];
    assert!(
        started.len() == 24 && started.ends_with('Z') && &started[10..11] == "T",
        "{started}"
    );

    let frames = std::fs::read_to_string(out.join("frames.csv")).unwrap();
    let fh: Vec<&str> = frames.lines().next().unwrap().split(',').collect();
    for col in fencing_game::FRAME_CSV_BAT_COLUMNS {
        assert!(fh.contains(&col), "{col}");
    }
    assert!(fh.contains(&"score") && fh.contains(&"tick") && fh.contains(&"bats_touch"));

    let answers = std::fs::read_to_string(out.join("answers.csv")).unwrap();
    assert!(answers.lines().next().unwrap().starts_with(
        "participant,session_id,section_number,section_policy,questionnaire,kind,item,value_text"
    ));
    assert!(answers.contains(",tam.pu,"));

    let hr = std::fs::read_to_string(out.join("heart_rate.csv")).unwrap();
    assert!(hr.lines().next().unwrap().contains("dropout"));
}

#[test]
fn the_store_migrates_once_and_refuses_a_newer_schema() {
    let (_dir, db) = temp_db();
    drop(Store::open(&db).unwrap());
    let store = Store::open(&db).unwrap();
    let version: i64 = store
        .connection()
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .unwrap();
    assert_eq!(version, fencing_study::store::schema_version());
    let mode: String = store
        .connection()
        .query_row("PRAGMA journal_mode", [], |r| r.get(0))
        .unwrap();
    assert_eq!(mode, "wal");
    store
        .connection()
        .execute_batch("PRAGMA user_version = 99")
        .unwrap();
    drop(store);
    let e = Store::open(&db).unwrap_err();
    assert!(e.to_string().contains("99"), "{e}");
}

#[test]
fn a_person_session_waits_for_answers_that_the_runner_validates() {
    use fencing_study::heart_rate::{SimulatedHeartRate, SimulatedHeartRateConfig};
    use fencing_study::questionnaire::FormAnswers;
    use fencing_study::session::SessionRunner;

    let (_dir, db) = temp_db();
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("protocols/demo.toml"))
            .unwrap();
    // No waiting on the wall clock in a test: zero-length baselines, breaks and familiarisation.
    let text = text
        .replace("sit_s = 60.0", "sit_s = 0.0")
        .replace("walk_s = 30.0", "walk_s = 0.0")
        .replace("duration_s = 60.0", "duration_s = 0.0")
        .replace("break_s = 15.0", "break_s = 0.0");
    let protocol = Protocol::parse(&text, Path::new("demo.toml"), &["heuristic", "characterized-1"]).unwrap();
    let participant = ParticipantId::parse("P9").unwrap();
    let mut store = Store::open(&db).unwrap();
    let options = SessionOptions::person(
        Box::new(SimulatedHeartRate::new(SimulatedHeartRateConfig::default())),
        Box::new(ScriptedCommands::autostart()),
    );
    let mut runner = SessionRunner::open(&protocol, &participant, &mut store, options).unwrap();
    let mut player = ScriptedGame::default();
    // The demographics come first, before the baselines: nothing is played until they are in.
    let report = runner.run(&mut player).unwrap();
    assert!(matches!(&report.status, SessionStatus::Suspended(why) if why.contains("start/demographics")), "{:?}", report.status);
    assert!(player.played.is_empty());
    let mut about = FormAnswers::new();
    for (item, value) in [("demo.age", "inf"), ("demo.sex", "female"), ("demo.exercise_hours", "2.5")] {
        about.insert(item.into(), vec![value.into()]);
    }
    let refused = runner.submit_answers("start/demographics", &about).unwrap_err();
    assert!(refused.to_string().contains("demo.age"), "{refused}");
    about.insert("demo.age".into(), vec!["27".into()]);
    runner.submit_answers("start/demographics", &about).unwrap();
    let report = runner.run(&mut player).unwrap();
    assert!(
        matches!(&report.status, SessionStatus::Suspended(why) if why.contains("section-1/adjective-checklist")),
        "{:?}",
        report.status
    );
    assert!(player.played.iter().all(|r| r.attacker == "participant"));
    let q = runner.awaited_questionnaire().unwrap().clone();
    assert_eq!(q.id, "section-1/adjective-checklist");

    let mut form = FormAnswers::new();
    form.insert("adjectives".into(), vec!["boredom".into()]);
    let refused = runner.submit_answers(&q.id, &form).unwrap_err();
    assert!(refused.to_string().contains("boredom"), "{refused}");
    assert!(matches!(
        runner.submit_answers("end/tam", &form),
        Err(SessionError::NotAwaited(_))
    ));
    form.insert("adjectives".into(), vec!["exciting".into()]);
    runner.submit_answers(&q.id, &form).unwrap();
    let report = runner.run(&mut player).unwrap();
    assert!(
        matches!(&report.status, SessionStatus::Suspended(why) if why.contains("section-1/tam")),
        "{:?}",
        report.status
    );
    drop(runner);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM questionnaire_answers WHERE item = 'adjectives.exciting' AND value_number = 1"), 1);
    assert_eq!(
        count(
            &store,
            "SELECT COUNT(*) FROM events WHERE kind = 'answers_refused'"
        ),
        2
    );
    assert_eq!(count(&store, "SELECT COUNT(*) FROM questionnaire_answers WHERE item = 'demo.age' AND value_number = 27"), 1);
    assert_eq!(count(&store, "SELECT testing_mode FROM sessions"), 0);
}

/// A game player that panics when asked for the game at `order_in_session` (a process ending
/// mid-game: its `started` row stays in the store).
struct CrashesAt {
    inner: ScriptedGame,
    order_in_session: u32,
}

impl fencing_study::session::GamePlayer for CrashesAt {
    fn play(&mut self, request: &fencing_study::session::GameRequest) -> Result<fencing_study::session::PlayedGame, fencing_study::session::GameError> {
        if request.record && request.game_index == self.order_in_session {
            panic!("the process ends mid-game");
        }
        self.inner.play(request)
    }
}

#[test]
fn crashes_are_not_attempts_two_crashes_and_an_abort_in_one_slot_do_not_end_the_session() {
    let (_dir, db) = temp_db();
    let protocol = demo();
    let participant = ParticipantId::parse("P8").unwrap();
    let options = || SessionOptions::synthetic(&protocol, &participant, Some(4), ScriptedCommands::autostart());
    for _ in 0..2 {
        let crashed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let mut store = Store::open(&db).unwrap();
            let mut player = CrashesAt { inner: ScriptedGame::default(), order_in_session: 2 };
            run_session(&protocol, &participant, &mut store, &mut player, options())
        }));
        assert!(crashed.is_err(), "the player crashed the run");
    }
    let mut store = Store::open(&db).unwrap();
    let mut player = ScriptedGame { abort_once: vec![2], ..Default::default() };
    let report = run_session(&protocol, &participant, &mut store, &mut player, options()).unwrap();
    assert_eq!(report.status, SessionStatus::Completed, "two crashes and one abort are one attempt of the participant's");
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games WHERE order_in_session = 2 AND abort_reason = 'interrupted: process ended'"), 2);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM games WHERE status = 'completed'"), 6);
}

#[test]
fn a_timed_step_stores_its_samples_once_with_its_done_mark() {
    // The baselines, the familiarisation and the breaks commit their samples and their done
    // mark together: every stored sample of a timed step belongs to a step marked done, and no
    // session time is stored twice.
    let (_dir, db) = temp_db();
    let protocol = demo();
    let participant = ParticipantId::parse("P9").unwrap();
    let mut store = Store::open(&db).unwrap();
    run_session(&protocol, &participant, &mut store, &mut ScriptedGame::default(), SessionOptions::synthetic(&protocol, &participant, Some(5), ScriptedCommands::autostart())).unwrap();
    assert_eq!(count(&store, "SELECT COUNT(*) FROM heart_rate_samples h WHERE h.game_id IS NULL AND NOT EXISTS (SELECT 1 FROM session_steps s WHERE s.session_id = h.session_id AND s.step_key = h.step_key AND s.status = 'done')"), 0);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM (SELECT session_time_s FROM heart_rate_samples GROUP BY session_id, session_time_s HAVING COUNT(*) > 1)"), 0);
    assert_eq!(count(&store, "SELECT COUNT(*) FROM events WHERE kind = 'step_done' AND detail LIKE 'baseline-walk mean %'"), 1);
    assert!(count(&store, "SELECT COUNT(*) FROM sessions WHERE walking_baseline_bpm IS NOT NULL AND resting_baseline_bpm IS NOT NULL") == 1);
}
