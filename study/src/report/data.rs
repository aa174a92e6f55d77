//! The report's input, read either from the store or from an export's CSV files into the same
//! records, so that both paths give the same report.
//!
//! What is read: every game row (every attempt, with its status, abort and repeat reasons and the
//! session's baselines), the person's and the robot's bat per frame (the centre of each bat,
//! the midpoint of its two ends; a frame whose bat is missing — a tracker dropout, stored as
//! NULL — keeps `None`), and every questionnaire answer. From the store the sessions' status and
//! abort reason are read too; an export does not carry them, so from CSV they are `None` and the
//! report infers an early leave from the games alone.

use std::collections::BTreeMap;
use std::path::Path;

use rusqlite::types::Value;

use super::ReportError;
use crate::store::Store;

/// One game row (one attempt).
#[derive(Debug, Clone, PartialEq)]
pub struct GameRec {
    pub study: String,
    pub participant: String,
    pub session_id: i64,
    pub protocol: String,
    pub game_id: i64,
    pub section_number: i64,
    pub section_name: String,
    pub game_number: i64,
    pub order_in_session: i64,
    pub attempt: i64,
    pub policy: String,
    pub status: String,
    pub abort_reason: Option<String>,
    pub repeated_reason: Option<String>,
    pub score: Option<f64>,
    pub peak_heart_rate_bpm: Option<f64>,
    pub heart_rate_dropouts: Option<i64>,
    pub resting_baseline_bpm: Option<f64>,
    pub walking_baseline_bpm: Option<f64>,
    /// The session's participant was synthetic (testing mode: the person model, a simulated
    /// heart, modelled answers).
    pub synthetic: bool,
}

/// A session as far as the report needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionRec {
    pub session_id: i64,
    pub participant: String,
    pub study: String,
    pub protocol: String,
    /// `running`, `completed`, `aborted`; `None` when read from CSV.
    pub status: Option<String>,
    pub abort_reason: Option<String>,
}

/// One questionnaire answer row.
#[derive(Debug, Clone, PartialEq)]
pub struct AnswerRec {
    pub participant: String,
    pub session_id: i64,
    pub section_number: Option<i64>,
    pub section_policy: Option<String>,
    pub questionnaire: String,
    pub kind: String,
    pub item: String,
    pub value_text: String,
    pub value_number: Option<f64>,
}

/// One frame of a game: time and the centre of each bat (None in a tracker dropout).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameRec {
    pub time_s: f64,
    pub person: Option<[f64; 3]>,
    pub robot: Option<[f64; 3]>,
}

/// Everything read.
#[derive(Debug, Clone, Default)]
pub struct StudyData {
    pub games: Vec<GameRec>,
    pub sessions: Vec<SessionRec>,
    pub answers: Vec<AnswerRec>,
    /// Frames by game id, in tick order.
    pub frames: BTreeMap<i64, Vec<FrameRec>>,
    /// Frames read in all.
    pub frame_rows: usize,
}

const GAMES_SQL: &str = "
SELECT st.name, s.participant_id, g.session_id, s.protocol_name, g.id, g.section_number, sec.name,
       g.game_number, g.order_in_session, g.attempt, g.policy, g.status, g.abort_reason,
       g.repeated_reason, g.score, g.peak_heart_rate_bpm, g.heart_rate_dropouts,
       s.resting_baseline_bpm, s.walking_baseline_bpm, s.testing_mode
FROM games g JOIN sessions s ON s.id = g.session_id JOIN studies st ON st.id = s.study_id
JOIN sections sec ON sec.id = g.section_id
ORDER BY g.session_id, g.order_in_session, g.attempt";

const SESSIONS_SQL: &str = "
SELECT s.id, s.participant_id, st.name, s.protocol_name, s.status, s.abort_reason
FROM sessions s JOIN studies st ON st.id = s.study_id ORDER BY s.id";

const ANSWERS_SQL: &str = "
SELECT s.participant_id, a.session_id, a.section_number, sec.policy, a.questionnaire, a.kind,
       a.item, a.value_text, a.value_number
FROM questionnaire_answers a JOIN sessions s ON s.id = a.session_id
LEFT JOIN sections sec ON sec.session_id = a.session_id AND sec.number = a.section_number
ORDER BY a.session_id, a.id";

const FRAMES_SQL: &str = "
SELECT game_id, time_s,
       attacker_tip_x, attacker_tip_y, attacker_tip_z, attacker_grip_x, attacker_grip_y, attacker_grip_z,
       defender_tip_x, defender_tip_y, defender_tip_z, defender_grip_x, defender_grip_y, defender_grip_z
FROM frames ORDER BY game_id, tick";

fn real(v: Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(i as f64),
        Value::Real(x) => Some(x),
        Value::Text(t) => t.parse().ok(),
        _ => None,
    }
}

fn text(v: Value) -> Option<String> {
    match v {
        Value::Text(t) => Some(t),
        Value::Integer(i) => Some(i.to_string()),
        Value::Real(x) => Some(x.to_string()),
        _ => None,
    }
}

fn int(v: Value) -> Option<i64> {
    match v {
        Value::Integer(i) => Some(i),
        Value::Real(x) => Some(x as i64),
        Value::Text(t) => t.parse().ok(),
        _ => None,
    }
}

/// The centre of a bat from its six end coordinates, `None` if any is missing.
fn centre(c: &[Option<f64>]) -> Option<[f64; 3]> {
    let mut out = [0.0; 3];
    for (axis, o) in out.iter_mut().enumerate() {
        *o = 0.5 * (c[axis]? + c[axis + 3]?);
    }
    Some(out)
}

/// Read everything from the store at `path`.
pub fn from_db(path: &Path, progress: &mut dyn FnMut(&str)) -> Result<StudyData, ReportError> {
    if !path.exists() {
        return Err(ReportError::Input(format!(
            "no such store: {}",
            path.display()
        )));
    }
    let store = Store::open(path).map_err(|e| ReportError::Input(e.to_string()))?;
    let conn = store.connection();
    let q = |what: &str, e: rusqlite::Error| ReportError::Input(format!("reading {what}: {e}"));
    let mut data = StudyData::default();
    let rows = |sql: &str, what: &str| -> Result<Vec<Vec<Value>>, ReportError> {
        let mut stmt = conn.prepare(sql).map_err(|e| q(what, e))?;
        let n = stmt.column_count();
        let mapped = stmt
            .query_map([], |r| (0..n).map(|i| r.get::<_, Value>(i)).collect())
            .map_err(|e| q(what, e))?;
        mapped
            .collect::<Result<Vec<Vec<Value>>, _>>()
            .map_err(|e| q(what, e))
    };
    progress("reading games");
    for r in rows(GAMES_SQL, "games")? {
        let mut it = r.into_iter();
        let mut next = || it.next().unwrap_or(Value::Null);
        data.games.push(GameRec {
            study: text(next()).unwrap_or_default(),
            participant: text(next()).unwrap_or_default(),
            session_id: int(next()).unwrap_or_default(),
            protocol: text(next()).unwrap_or_default(),
            game_id: int(next()).unwrap_or_default(),
            section_number: int(next()).unwrap_or_default(),
            section_name: text(next()).unwrap_or_default(),
            game_number: int(next()).unwrap_or_default(),
            order_in_session: int(next()).unwrap_or_default(),
            attempt: int(next()).unwrap_or_default(),
            policy: text(next()).unwrap_or_default(),
            status: text(next()).unwrap_or_default(),
            abort_reason: text(next()),
            repeated_reason: text(next()),
            score: real(next()),
            peak_heart_rate_bpm: real(next()),
            heart_rate_dropouts: int(next()),
            resting_baseline_bpm: real(next()),
            walking_baseline_bpm: real(next()),
            synthetic: int(next()).ok_or_else(|| ReportError::Input("reading games: sessions.testing_mode is NULL".into()))? != 0,
        });
    }
    for r in rows(SESSIONS_SQL, "sessions")? {
        let mut it = r.into_iter();
        let mut next = || it.next().unwrap_or(Value::Null);
        data.sessions.push(SessionRec {
            session_id: int(next()).unwrap_or_default(),
            participant: text(next()).unwrap_or_default(),
            study: text(next()).unwrap_or_default(),
            protocol: text(next()).unwrap_or_default(),
            status: text(next()),
            abort_reason: text(next()),
        });
    }
    progress("reading answers");
    for r in rows(ANSWERS_SQL, "answers")? {
        let mut it = r.into_iter();
        let mut next = || it.next().unwrap_or(Value::Null);
        data.answers.push(AnswerRec {
            participant: text(next()).unwrap_or_default(),
            session_id: int(next()).unwrap_or_default(),
            section_number: int(next()),
            section_policy: text(next()),
            questionnaire: text(next()).unwrap_or_default(),
            kind: text(next()).unwrap_or_default(),
            item: text(next()).unwrap_or_default(),
            value_text: text(next()).unwrap_or_default(),
            value_number: real(next()),
        });
    }
    let total: i64 = conn
        .query_row("SELECT COUNT(*) FROM frames", [], |r| r.get(0))
        .map_err(|e| q("frames", e))?;
    let mut stmt = conn.prepare(FRAMES_SQL).map_err(|e| q("frames", e))?;
    let mut cursor = stmt.query([]).map_err(|e| q("frames", e))?;
    let mut coords = [None; 12];
    while let Some(row) = cursor.next().map_err(|e| q("frames", e))? {
        let game_id: i64 = row.get(0).map_err(|e| q("frames", e))?;
        let time_s: f64 = row.get(1).map_err(|e| q("frames", e))?;
        for (i, c) in coords.iter_mut().enumerate() {
            *c = row
                .get::<_, Option<f64>>(i + 2)
                .map_err(|e| q("frames", e))?;
        }
        data.frames.entry(game_id).or_default().push(FrameRec {
            time_s,
            person: centre(&coords[..6]),
            robot: centre(&coords[6..]),
        });
        data.frame_rows += 1;
        if data.frame_rows % 100_000 == 0 {
            progress(&format!("reading frames {}/{}", data.frame_rows, total));
        }
    }
    Ok(data)
}

/// Read everything from an export's `games.csv`, `frames.csv` and `answers.csv` in `dir`
/// (`heart_rate.csv` is not needed: each game's peak is in `games.csv`).
pub fn from_csv(dir: &Path, progress: &mut dyn FnMut(&str)) -> Result<StudyData, ReportError> {
    let open =
        |name: &str| -> Result<(csv::Reader<std::fs::File>, BTreeMap<String, usize>), ReportError> {
            let path = dir.join(name);
            let mut reader = csv::Reader::from_path(&path)
                .map_err(|e| ReportError::Input(format!("{}: {e}", path.display())))?;
            let headers = reader
                .headers()
                .map_err(|e| ReportError::Input(format!("{}: {e}", path.display())))?
                .iter()
                .enumerate()
                .map(|(i, h)| (h.to_owned(), i))
                .collect();
            Ok((reader, headers))
        };
    // The positions of the named columns in `file`'s header.
    let columns = |headers: &BTreeMap<String, usize>, file: &str, names: &[&str]| {
        names
            .iter()
            .map(|name| {
                headers
                    .get(*name)
                    .copied()
                    .ok_or_else(|| ReportError::Input(format!("{file}: no column `{name}`")))
            })
            .collect::<Result<Vec<usize>, _>>()
    };
    let field = |rec: &csv::StringRecord, i: usize| -> Option<String> {
        rec.get(i).filter(|s| !s.is_empty()).map(str::to_owned)
    };
    let num = |rec: &csv::StringRecord, i: usize| -> Option<f64> {
        rec.get(i).and_then(|s| s.parse::<f64>().ok())
    };
    let integer = |rec: &csv::StringRecord, i: usize| -> Option<i64> {
        rec.get(i).and_then(|s| s.parse::<i64>().ok())
    };
    let bad = |file: &str, e: csv::Error| ReportError::Input(format!("{file}: {e}"));
    let mut data = StudyData::default();

    progress("reading games.csv");
    let (mut reader, h) = open("games.csv")?;
    let names = [
        "study",
        "participant",
        "session_id",
        "protocol",
        "game_id",
        "section_number",
        "section_name",
        "game_number",
        "order_in_session",
        "attempt",
        "policy",
        "status",
        "abort_reason",
        "repeated_reason",
        "score",
        "peak_heart_rate_bpm",
        "heart_rate_dropouts",
        "resting_baseline_bpm",
        "walking_baseline_bpm",
        "testing_mode",
    ];
    let c = columns(&h, "games.csv", &names)?;
    for rec in reader.records() {
        let r = rec.map_err(|e| bad("games.csv", e))?;
        let line = r.position().map_or(0, |p| p.line());
        let synthetic = match field(&r, c[19]).as_deref() {
            Some("1") => true,
            Some("0") => false,
            other => return Err(ReportError::Input(format!("games.csv line {line}, column testing_mode: {other:?} is neither 0 nor 1"))),
        };
        data.games.push(GameRec {
            study: field(&r, c[0]).unwrap_or_default(),
            participant: field(&r, c[1]).unwrap_or_default(),
            session_id: integer(&r, c[2]).unwrap_or_default(),
            protocol: field(&r, c[3]).unwrap_or_default(),
            game_id: integer(&r, c[4]).unwrap_or_default(),
            section_number: integer(&r, c[5]).unwrap_or_default(),
            section_name: field(&r, c[6]).unwrap_or_default(),
            game_number: integer(&r, c[7]).unwrap_or_default(),
            order_in_session: integer(&r, c[8]).unwrap_or_default(),
            attempt: integer(&r, c[9]).unwrap_or_default(),
            policy: field(&r, c[10]).unwrap_or_default(),
            status: field(&r, c[11]).unwrap_or_default(),
            abort_reason: field(&r, c[12]),
            repeated_reason: field(&r, c[13]),
            score: num(&r, c[14]),
            peak_heart_rate_bpm: num(&r, c[15]),
            heart_rate_dropouts: integer(&r, c[16]),
            resting_baseline_bpm: num(&r, c[17]),
            walking_baseline_bpm: num(&r, c[18]),
            synthetic,
        });
    }
    let mut seen = std::collections::BTreeSet::new();
    for g in &data.games {
        if seen.insert(g.session_id) {
            data.sessions.push(SessionRec {
                session_id: g.session_id,
                participant: g.participant.clone(),
                study: g.study.clone(),
                protocol: g.protocol.clone(),
                status: None,
                abort_reason: None,
            });
        }
    }

    progress("reading answers.csv");
    let (mut reader, h) = open("answers.csv")?;
    let names = [
        "participant",
        "session_id",
        "section_number",
        "section_policy",
        "questionnaire",
        "kind",
        "item",
        "value_text",
        "value_number",
    ];
    let c = columns(&h, "answers.csv", &names)?;
    for rec in reader.records() {
        let r = rec.map_err(|e| bad("answers.csv", e))?;
        data.answers.push(AnswerRec {
            participant: field(&r, c[0]).unwrap_or_default(),
            session_id: integer(&r, c[1]).unwrap_or_default(),
            section_number: integer(&r, c[2]),
            section_policy: field(&r, c[3]),
            questionnaire: field(&r, c[4]).unwrap_or_default(),
            kind: field(&r, c[5]).unwrap_or_default(),
            item: field(&r, c[6]).unwrap_or_default(),
            value_text: r.get(c[7]).unwrap_or_default().to_owned(),
            value_number: num(&r, c[8]),
        });
    }

    progress("reading frames.csv");
    let (mut reader, h) = open("frames.csv")?;
    let mut names = vec!["game_id".to_owned(), "time_s".to_owned()];
    for bat in ["attacker", "defender"] {
        for end in ["tip", "grip"] {
            for axis in ["x", "y", "z"] {
                names.push(format!("{bat}_{end}_{axis}"));
            }
        }
    }
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let c = columns(&h, "frames.csv", &names)?;
    let mut rec = csv::StringRecord::new();
    let mut coords = [None; 12];
    while reader
        .read_record(&mut rec)
        .map_err(|e| bad("frames.csv", e))?
    {
        let game_id = integer(&rec, c[0])
            .ok_or_else(|| ReportError::Input("frames.csv: a row without game_id".into()))?;
        let time_s = num(&rec, c[1]).unwrap_or(f64::NAN);
        for (i, x) in coords.iter_mut().enumerate() {
            *x = num(&rec, c[i + 2]);
        }
        data.frames.entry(game_id).or_default().push(FrameRec {
            time_s,
            person: centre(&coords[..6]),
            robot: centre(&coords[6..]),
        });
        data.frame_rows += 1;
        if data.frame_rows % 100_000 == 0 {
            progress(&format!("reading frames.csv: {} rows", data.frame_rows));
        }
    }
    Ok(data)
}
