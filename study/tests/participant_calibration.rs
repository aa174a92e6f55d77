//! The participant calibration's replay is faithful: replaying a recorded synthetic session with
//! the participant it was played with gives back the stored peaks and answers exactly (a game
//! the loop aborted included), and the figures the fit computes on it are the report's figures
//! on the store.

use std::sync::{Arc, Mutex};

use fencing_study::participant::ParticipantId;
use fencing_study::report::bench::study_one_protocol;
use fencing_study::report::{report_with, ReportInput};
use fencing_study::scripted_game::{Script, ScriptedGame};
use fencing_study::session::{default_seed, run_session, ParticipantPopulation, ScriptedCommands, SessionOptions};
use fencing_study::store::Store;
use fencing_study::synthetic::calibration::{figures, replay, section_games, RecordingHeartRate, RecordingRespondent, SessionRecording};

fn record(db: &std::path::Path, id: &str) -> SessionRecording {
    let protocol = study_one_protocol();
    let participant = ParticipantId::parse(id).unwrap();
    let mut store = Store::open(db).unwrap();
    let mut options = SessionOptions::synthetic(&protocol, &participant, None, ScriptedCommands::autostart());
    let stretches = Arc::new(Mutex::new(Vec::new()));
    let asked = Arc::new(Mutex::new(Vec::new()));
    options.heart_rate = Box::new(RecordingHeartRate::new(options.heart_rate, stretches.clone()));
    options.respondent = Box::new(RecordingRespondent::new(options.respondent, asked.clone()));
    // One participant's third game is aborted by the loop and played again: its stretch of
    // play moves the heart but is no data point, and the replay must know it.
    let mut game = ScriptedGame::new(Script::ByPolicy);
    if id == "SYN-002" {
        game.abort_once = vec![3];
    }
    let report = run_session(&protocol, &participant, &mut store, &mut game, options).unwrap();
    let stretches = std::mem::take(&mut *stretches.lock().unwrap());
    let asked = std::mem::take(&mut *asked.lock().unwrap());
    let section_games = section_games(&store, report.session_id).unwrap();
    SessionRecording { seed: default_seed(&participant, &protocol.name), stretches, asked, section_games }
}

#[test]
fn a_replay_with_the_sessions_own_participant_gives_back_the_store() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.sqlite");
    let ids = ["SYN-001", "SYN-002", "SYN-003", "SYN-004"];
    let recordings: Vec<SessionRecording> = ids.iter().map(|id| record(&db, id)).collect();
    let population = ParticipantPopulation::fitted();
    let replayed: Vec<_> = recordings.iter().map(|r| replay(r, &population.draw(r.seed))).collect();

    let store = Store::open(&db).unwrap();
    let conn = store.connection();
    for ((id, r), rec) in ids.iter().zip(&replayed).zip(&recordings) {
        let peaks: Vec<Option<u16>> = conn
            .prepare("SELECT g.peak_heart_rate_bpm FROM games g JOIN sessions s ON s.id = g.session_id WHERE s.participant_id = ?1 AND g.status = 'completed' AND g.repeated_reason IS NULL ORDER BY g.order_in_session")
            .unwrap()
            .query_map([id], |row| row.get::<_, Option<i64>>(0))
            .unwrap()
            .map(|p| p.unwrap().map(|p| p as u16))
            .collect();
        assert_eq!(peaks.len(), 20, "{id}: every section game");
        assert_eq!(peaks, r.game_peaks.iter().map(|g| g.1).collect::<Vec<_>>(), "{id}: peaks");
        let walking: Option<f64> = conn.query_row("SELECT walking_baseline_bpm FROM sessions WHERE participant_id = ?1", [id], |row| row.get(0)).unwrap();
        assert_eq!(walking, r.walking_bpm, "{id}: walking baseline");
        let mut stored: Vec<(String, String, String)> = conn
            .prepare("SELECT a.questionnaire, a.item, a.value_text FROM questionnaire_answers a JOIN sessions s ON s.id = a.session_id WHERE s.participant_id = ?1")
            .unwrap()
            .query_map([id], |row| Ok((row.get(0)?, row.get(1)?, row.get(2)?)))
            .unwrap()
            .map(Result::unwrap)
            .collect();
        let mut again: Vec<(String, String, String)> = r.answers.iter().map(|a| (a.questionnaire.clone(), a.item.clone(), a.value_text.clone())).collect();
        stored.sort();
        again.sort();
        assert!(!stored.is_empty());
        assert_eq!(stored, again, "{id}: answers");
        assert!(r.refused.is_empty(), "{id}: {:?}", r.refused);
        let traits: String = conn.query_row("SELECT synthetic_participant FROM sessions WHERE participant_id = ?1", [id], |row| row.get(0)).unwrap();
        let traits: fencing_study::session::ParticipantTraits = serde_json::from_str(&traits).unwrap();
        assert_eq!(traits, population.draw(rec.seed), "{id}: the stored traits are the session's participant");
    }

    // The fit's figures are the report's.
    let f = figures(&replayed);
    let out = dir.path().join("report");
    let summary = report_with(ReportInput::Db(db.clone()), &out, false).unwrap();
    assert_eq!(summary.synthetic_participants, 4, "the report counts the synthetic participants");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let one = &json["studies"][0]["analyses"];
    let hr = &one["heart_rate"];
    let close = |a: f64, b: &serde_json::Value, what: &str| assert!((a - b.as_f64().unwrap()).abs() < 1e-12, "{what}: fit {a} vs report {b}");
    close(f.share_above_resting, &hr["share_above_resting"], "share above resting");
    close(f.share_above_walking, &hr["share_above_walking"], "share above walking");
    close(f.share_20pct_above_walking, &hr["share_20pct_above_walking"], "share 1.2x walking");
    close(f.difficulty_enjoyment_r, &one["rankings"]["value"]["difficulty_vs_enjoyment"]["value"]["r"], "difficulty-enjoyment r");
    for (i, item) in one["tam"].as_array().unwrap().iter().enumerate() {
        for k in 0..5 {
            close(f.tam_shares[i][k], &item["shares"][k], &format!("TAM {} share of {}", item["item"], k + 1));
        }
    }
    assert!(json["synthetic_data"].as_str().unwrap().starts_with("4 of 4 participants are synthetic"));
}
