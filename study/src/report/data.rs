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

/// The line of `path` that the record the csv crate places at `byte` starts on. The crate puts a
/// record's start at the byte after the previous record's first terminator byte: on the `\n` of
/// a CRLF, and before any blank lines it skipped; so line ends are skipped first, then the
/// newlines before the record counted. Only called for an error (it reads the file).
fn line_at(path: &Path, byte: u64) -> u64 {
    let Ok(b) = std::fs::read(path) else { return 0 };
    let mut at = (byte as usize).min(b.len());
    while at < b.len() && (b[at] == b'\r' || b[at] == b'\n') {
        at += 1;
    }
    1 + b[..at].iter().filter(|&&c| c == b'\n').count() as u64
}

/// One CSV file of an export read strictly: every cell is typed, a missing value is an empty
/// cell (what `fencing export` writes for NULL) and only where the column allows one, and any
/// other cell that does not parse is an error naming the file, the line and the column.
struct StrictCsv {
    path: std::path::PathBuf,
    reader: csv::Reader<std::fs::File>,
    headers: BTreeMap<String, usize>,
}

impl StrictCsv {
    fn open(path: std::path::PathBuf) -> Result<Self, ReportError> {
        let mut reader = csv::Reader::from_path(&path).map_err(|e| ReportError::Input(format!("{}: {e}", path.display())))?;
        let headers = reader
            .headers()
            .map_err(|e| ReportError::Input(format!("{}: header: {e}", path.display())))?
            .iter()
            .enumerate()
            .map(|(i, h)| (h.to_owned(), i))
            .collect();
        Ok(StrictCsv { path, reader, headers })
    }

    /// The positions of the named columns, each required in the header.
    fn columns(&self, names: &[&'static str]) -> Result<Vec<(&'static str, usize)>, ReportError> {
        names.iter().map(|&name| self.headers.get(name).map(|&i| (name, i)).ok_or_else(|| ReportError::Input(format!("{}: no column `{name}`", self.path.display())))).collect()
    }

    /// The line a record starts on, counted from the file's bytes (right for LF and CRLF line
    /// ends and blank lines, which the csv crate's own line count is not).
    fn line_of(&self, rec: &csv::StringRecord) -> u64 {
        line_at(&self.path, rec.position().map_or(0, |p| p.byte()))
    }

    fn error(&self, rec: &csv::StringRecord, column: &str, why: String) -> ReportError {
        ReportError::Input(format!("{}: line {}, column `{column}`: {why}", self.path.display(), self.line_of(rec)))
    }

    /// The next record; a malformed row (a wrong field count, invalid UTF-8) names its line.
    fn next(&mut self, rec: &mut csv::StringRecord) -> Result<bool, ReportError> {
        match self.reader.read_record(rec) {
            Ok(more) => Ok(more),
            Err(e) => {
                let line = line_at(&self.path, e.position().map_or(0, |p| p.byte()));
                Err(ReportError::Input(format!("{}: line {line}: {e}", self.path.display())))
            }
        }
    }

    fn cell<'r>(&self, rec: &'r csv::StringRecord, (name, i): (&str, usize)) -> Result<&'r str, ReportError> {
        rec.get(i).ok_or_else(|| self.error(rec, name, "the row has no such cell".into()))
    }

    /// Text that must be there.
    fn text(&self, rec: &csv::StringRecord, col: (&str, usize)) -> Result<String, ReportError> {
        match self.cell(rec, col)? {
            "" => Err(self.error(rec, col.0, "is empty, and this column has no missing value".into())),
            v => Ok(v.to_owned()),
        }
    }

    /// Text, or `None` for an empty cell.
    fn text_opt(&self, rec: &csv::StringRecord, col: (&str, usize)) -> Result<Option<String>, ReportError> {
        Ok(Some(self.cell(rec, col)?).filter(|v| !v.is_empty()).map(str::to_owned))
    }

    /// A value of type `T`, or `None` for an empty cell; anything else that does not parse is an
    /// error.
    fn parse_opt<T: std::str::FromStr>(&self, rec: &csv::StringRecord, col: (&str, usize), what: &str) -> Result<Option<T>, ReportError> {
        match self.cell(rec, col)? {
            "" => Ok(None),
            v => v.parse::<T>().map(Some).map_err(|_| self.error(rec, col.0, format!("`{v}` is not {what}"))),
        }
    }

    /// A value of type `T` that must be there.
    fn parse<T: std::str::FromStr>(&self, rec: &csv::StringRecord, col: (&str, usize), what: &str) -> Result<T, ReportError> {
        self.parse_opt(rec, col, what)?.ok_or_else(|| self.error(rec, col.0, "is empty, and this column has no missing value".into()))
    }

    fn int(&self, rec: &csv::StringRecord, col: (&str, usize)) -> Result<i64, ReportError> {
        self.parse(rec, col, "an integer")
    }

    fn int_opt(&self, rec: &csv::StringRecord, col: (&str, usize)) -> Result<Option<i64>, ReportError> {
        self.parse_opt(rec, col, "an integer")
    }

    /// A finite number, or `None` for an empty cell.
    fn num_opt(&self, rec: &csv::StringRecord, col: (&str, usize)) -> Result<Option<f64>, ReportError> {
        match self.parse_opt::<f64>(rec, col, "a number")? {
            Some(x) if !x.is_finite() => Err(self.error(rec, col.0, format!("{x} is not a finite number"))),
            x => Ok(x),
        }
    }
}

/// Read everything from an export's `games.csv`, `frames.csv` and `answers.csv` in `dir`
/// (`heart_rate.csv` is not needed: each game's peak is in `games.csv`), strictly: a cell that
/// does not parse is an error naming file, line and column, never a default; an empty cell is a
/// missing value only in a column that has them (an abort reason, a score of a game that did not
/// end, a peak in a heart-rate dropout, a bat in a tracker dropout).
pub fn from_csv(dir: &Path, progress: &mut dyn FnMut(&str)) -> Result<StudyData, ReportError> {
    let mut data = StudyData::default();

    progress("reading games.csv");
    let mut f = StrictCsv::open(dir.join("games.csv"))?;
    let c = f.columns(&[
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
    ])?;
    let mut r = csv::StringRecord::new();
    while f.next(&mut r)? {
        let synthetic = match f.int(&r, c[19])? {
            1 => true,
            0 => false,
            other => return Err(f.error(&r, "testing_mode", format!("{other} is neither 0 nor 1"))),
        };
        data.games.push(GameRec {
            study: f.text(&r, c[0])?,
            participant: f.text(&r, c[1])?,
            session_id: f.int(&r, c[2])?,
            protocol: f.text(&r, c[3])?,
            game_id: f.int(&r, c[4])?,
            section_number: f.int(&r, c[5])?,
            section_name: f.text(&r, c[6])?,
            game_number: f.int(&r, c[7])?,
            order_in_session: f.int(&r, c[8])?,
            attempt: f.int(&r, c[9])?,
            policy: f.text(&r, c[10])?,
            status: f.text(&r, c[11])?,
            abort_reason: f.text_opt(&r, c[12])?,
            repeated_reason: f.text_opt(&r, c[13])?,
            score: f.num_opt(&r, c[14])?,
            peak_heart_rate_bpm: f.num_opt(&r, c[15])?,
            heart_rate_dropouts: f.int_opt(&r, c[16])?,
            resting_baseline_bpm: f.num_opt(&r, c[17])?,
            walking_baseline_bpm: f.num_opt(&r, c[18])?,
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
    let mut f = StrictCsv::open(dir.join("answers.csv"))?;
    let c = f.columns(&["participant", "session_id", "section_number", "section_policy", "questionnaire", "kind", "item", "value_text", "value_number"])?;
    while f.next(&mut r)? {
        data.answers.push(AnswerRec {
            participant: f.text(&r, c[0])?,
            session_id: f.int(&r, c[1])?,
            section_number: f.int_opt(&r, c[2])?,
            section_policy: f.text_opt(&r, c[3])?,
            questionnaire: f.text(&r, c[4])?,
            kind: f.text(&r, c[5])?,
            item: f.text(&r, c[6])?,
            // Free text may be empty (an unticked option's text, an empty "why").
            value_text: f.cell(&r, c[7])?.to_owned(),
            value_number: f.num_opt(&r, c[8])?,
        });
    }

    progress("reading frames.csv");
    let mut f = StrictCsv::open(dir.join("frames.csv"))?;
    let mut names: Vec<&'static str> = vec!["game_id", "time_s"];
    names.extend(fencing_game::FRAME_CSV_BAT_COLUMNS);
    let c = f.columns(&names)?;
    let mut coords = [None; 12];
    while f.next(&mut r)? {
        let game_id = f.int(&r, c[0])?;
        let time_s: f64 = f.parse(&r, c[1], "a number")?;
        if !time_s.is_finite() {
            return Err(f.error(&r, "time_s", format!("{time_s} is not a finite number")));
        }
        for (i, x) in coords.iter_mut().enumerate() {
            *x = f.num_opt(&r, c[i + 2])?;
        }
        data.frames.entry(game_id).or_default().push(FrameRec { time_s, person: centre(&coords[..6]), robot: centre(&coords[6..]) });
        data.frame_rows += 1;
        if data.frame_rows % 100_000 == 0 {
            progress(&format!("reading frames.csv: {} rows", data.frame_rows));
        }
    }
    Ok(data)
}
