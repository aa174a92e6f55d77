//! The study store: one SQLite file (WAL) that loses nothing completed.
//!
//! Tables (schema version 2, see [`MIGRATIONS`]): `studies`, `participants` (pseudonymous ids
//! only), `sessions` (protocol text, seed, counterbalanced order), `sections`, `session_steps`
//! (which steps of the plan are done: how a restarted session finds where it stands), `games`,
//! `frames` (one row per 10 ms tick), `heart_rate_samples`, `questionnaire_answers` (one row per
//! item), `notes` and `events`. Version 2 adds who a synthetic participant was:
//! `sessions.synthetic_participant` (its heart and response style, JSON) and
//! `games.attacker_record` (the synthetic attacker's traits and what it had learned after the
//! game, JSON); both are NULL for a real participant.
//!
//! Durability: the database is in WAL mode with `synchronous = FULL`, so a committed transaction
//! survives a SIGKILL or a power loss. A game's row is written (`status = 'started'`) when it
//! starts; its frames, heart-rate samples, results and the step's completion are committed in
//! ONE transaction when it ends. A process killed mid-game therefore leaves a `started` game and
//! no frames of it; [`Store::mark_interrupted_games`] marks it `aborted` with the reason
//! `interrupted: process ended` when the session is restarted.
//!
//! Migrations: `PRAGMA user_version` holds the schema version; [`Store::open`] applies every
//! newer migration in one transaction and refuses a file written by a newer schema.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use fencing_game::{Frame, RoundSummary};
use rusqlite::{params, Connection, OptionalExtension, Transaction};

use crate::heart_rate::HeartRateSample;
use crate::participant::ParticipantId;
use crate::protocol::PlannedSection;
use crate::questionnaire::AnswerRow;

/// The schema, one migration per version: `MIGRATIONS[i]` takes version i to i + 1.
pub const MIGRATIONS: &[&str] = &[r#"
CREATE TABLE studies (
    id          INTEGER PRIMARY KEY,
    name        TEXT NOT NULL UNIQUE,
    created_at  TEXT NOT NULL
);
CREATE TABLE participants (
    id          TEXT PRIMARY KEY,           -- pseudonymous code, checked by ParticipantId
    study_id    INTEGER NOT NULL REFERENCES studies(id),
    enrolment_number INTEGER NOT NULL,      -- 0 for the study's first participant
    enrolled_at TEXT NOT NULL,
    UNIQUE (study_id, enrolment_number)
);
CREATE TABLE sessions (
    id              INTEGER PRIMARY KEY,
    study_id        INTEGER NOT NULL REFERENCES studies(id),
    participant_id  TEXT NOT NULL REFERENCES participants(id),
    protocol_name   TEXT NOT NULL,
    protocol_path   TEXT NOT NULL,
    protocol_text   TEXT NOT NULL,
    seed            INTEGER NOT NULL,
    counterbalancing TEXT NOT NULL,         -- method
    section_order   TEXT NOT NULL,          -- JSON: policies in the order played
    plan            TEXT NOT NULL,          -- JSON: the whole plan
    testing_mode    INTEGER NOT NULL,       -- 1: synthetic participant
    simulated_clock INTEGER NOT NULL,
    heart_rate_source TEXT NOT NULL,
    status          TEXT NOT NULL CHECK (status IN ('running', 'completed', 'aborted')),
    abort_reason    TEXT,
    started_at      TEXT NOT NULL,
    ended_at        TEXT,
    restarts        INTEGER NOT NULL DEFAULT 0,
    resting_baseline_bpm REAL,
    walking_baseline_bpm REAL
);
CREATE TABLE sections (
    id              INTEGER PRIMARY KEY,
    session_id      INTEGER NOT NULL REFERENCES sessions(id),
    number          INTEGER NOT NULL,       -- from 1, in the participant's order
    name            TEXT NOT NULL,
    policy          TEXT NOT NULL,
    games_planned   INTEGER NOT NULL,
    break_s         REAL NOT NULL,
    speed_scale     REAL NOT NULL,
    UNIQUE (session_id, number)
);
CREATE TABLE session_steps (
    session_id      INTEGER NOT NULL REFERENCES sessions(id),
    step_key        TEXT NOT NULL,
    status          TEXT NOT NULL CHECK (status IN ('done', 'reopened')),
    done_at         TEXT NOT NULL,
    PRIMARY KEY (session_id, step_key)
);
CREATE TABLE games (
    id              INTEGER PRIMARY KEY,
    session_id      INTEGER NOT NULL REFERENCES sessions(id),
    section_id      INTEGER NOT NULL REFERENCES sections(id),
    section_number  INTEGER NOT NULL,
    game_number     INTEGER NOT NULL,       -- in the section, from 1
    order_in_session INTEGER NOT NULL,      -- from 1
    attempt         INTEGER NOT NULL,       -- 1, then 2, … for a replayed game
    policy          TEXT NOT NULL,
    attacker        TEXT NOT NULL,          -- 'participant' (a real one) or a synthetic attacker
    seed            INTEGER NOT NULL,
    speed_scale     REAL NOT NULL,
    status          TEXT NOT NULL CHECK (status IN ('started', 'completed', 'aborted')),
    abort_reason    TEXT,
    repeated_reason TEXT,                   -- set when the experimenter had it played again
    started_at      TEXT NOT NULL,
    ended_at        TEXT,
    session_time_start_s REAL NOT NULL,
    duration_s      REAL,
    score           INTEGER,
    ticks           INTEGER,
    score_events    INTEGER,
    penalty_events  INTEGER,
    linger_events   INTEGER,
    attacker_in_target_ticks INTEGER,
    defender_in_target_ticks INTEGER,
    contact_ticks   INTEGER,
    round_complete  INTEGER,
    ground_truth_agreement REAL,
    safety_interventions INTEGER,
    late_ticks      INTEGER,
    max_lateness_s  REAL,
    mean_lateness_s REAL,
    peak_heart_rate_bpm INTEGER,
    heart_rate_dropouts INTEGER
);
CREATE INDEX games_by_session ON games (session_id, order_in_session);
CREATE TABLE frames (
    game_id INTEGER NOT NULL REFERENCES games(id),
    tick    INTEGER NOT NULL,
    time_s  REAL NOT NULL,
    attacker_tip_x REAL, attacker_tip_y REAL, attacker_tip_z REAL,
    attacker_grip_x REAL, attacker_grip_y REAL, attacker_grip_z REAL,
    defender_tip_x REAL, defender_tip_y REAL, defender_tip_z REAL,
    defender_grip_x REAL, defender_grip_y REAL, defender_grip_z REAL,
    attacker_tip_vx REAL, attacker_tip_vy REAL, attacker_tip_vz REAL,
    attacker_grip_vx REAL, attacker_grip_vy REAL, attacker_grip_vz REAL,
    defender_tip_vx REAL, defender_tip_vy REAL, defender_tip_vz REAL,
    defender_grip_vx REAL, defender_grip_vy REAL, defender_grip_vz REAL,
    attacker_in_target INTEGER NOT NULL,
    defender_in_target INTEGER NOT NULL,
    bats_touch INTEGER NOT NULL,
    score_event INTEGER NOT NULL,
    penalty_event INTEGER NOT NULL,
    linger_event INTEGER NOT NULL,
    delta INTEGER NOT NULL,
    score INTEGER NOT NULL,
    PRIMARY KEY (game_id, tick)
) WITHOUT ROWID;
CREATE TABLE heart_rate_samples (
    id              INTEGER PRIMARY KEY,
    session_id      INTEGER NOT NULL REFERENCES sessions(id),
    game_id         INTEGER REFERENCES games(id),
    phase           TEXT NOT NULL,          -- baseline_sit, baseline_walk, familiarisation, standing, game
    step_key        TEXT NOT NULL,
    session_time_s  REAL NOT NULL,
    recorded_at     TEXT NOT NULL,
    rate_bpm        INTEGER,                -- NULL in a dropout
    sensor_contact  TEXT NOT NULL,
    energy_expended_kj INTEGER,
    rr_intervals_s  TEXT NOT NULL,          -- space-separated seconds
    dropout         INTEGER NOT NULL,
    source          TEXT NOT NULL
);
CREATE INDEX heart_rate_by_session ON heart_rate_samples (session_id, session_time_s);
CREATE TABLE questionnaire_answers (
    id              INTEGER PRIMARY KEY,
    session_id      INTEGER NOT NULL REFERENCES sessions(id),
    section_number  INTEGER,                -- NULL for the end questionnaires
    questionnaire   TEXT NOT NULL,          -- e.g. section-2/tam
    kind            TEXT NOT NULL,          -- e.g. tam
    item            TEXT NOT NULL,          -- e.g. tam.pu, adjectives.exciting
    value_text      TEXT NOT NULL,
    value_number    REAL,
    answered_at     TEXT NOT NULL,
    UNIQUE (session_id, questionnaire, item)
);
CREATE TABLE notes (
    id              INTEGER PRIMARY KEY,
    session_id      INTEGER NOT NULL REFERENCES sessions(id),
    game_id         INTEGER REFERENCES games(id),
    written_at      TEXT NOT NULL,
    session_time_s  REAL NOT NULL,
    text            TEXT NOT NULL
);
CREATE TABLE events (
    id              INTEGER PRIMARY KEY,
    session_id      INTEGER NOT NULL REFERENCES sessions(id),
    game_id         INTEGER REFERENCES games(id),
    at              TEXT NOT NULL,
    session_time_s  REAL NOT NULL,
    kind            TEXT NOT NULL,
    detail          TEXT NOT NULL
);
"#, r#"
ALTER TABLE sessions ADD COLUMN synthetic_participant TEXT;  -- JSON: a synthetic participant's traits
ALTER TABLE games ADD COLUMN attacker_record TEXT;            -- JSON: a synthetic attacker after the game
"#];

/// The schema version this build writes.
pub fn schema_version() -> i64 {
    MIGRATIONS.len() as i64
}

/// A store operation that failed.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// SQLite said no.
    #[error("store {path}: {context}: {source}")]
    Sqlite {
        /// The database file.
        path: PathBuf,
        /// What was being done.
        context: String,
        /// SQLite's error.
        source: rusqlite::Error,
    },
    /// The file was written by a newer schema than this build knows.
    #[error("store {path}: schema version {found} is newer than this build's {known}; use a newer fencing")]
    NewerSchema {
        /// The database file.
        path: PathBuf,
        /// `user_version` found.
        found: i64,
        /// [`schema_version`].
        known: i64,
    },
    /// Something in the store contradicts what the caller asked.
    #[error("store {path}: {reason}")]
    Inconsistent {
        /// The database file.
        path: PathBuf,
        /// What.
        reason: String,
    },
}

/// The open store.
#[derive(Debug)]
pub struct Store {
    conn: Connection,
    path: PathBuf,
}

/// A session row as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionRow {
    /// Row id.
    pub id: i64,
    /// `running`, `completed` or `aborted`.
    pub status: String,
    /// The seed.
    pub seed: u64,
    /// The plan, JSON.
    pub plan_json: String,
    /// The abort reason.
    pub abort_reason: Option<String>,
}

/// A session to create.
#[derive(Debug, Clone)]
pub struct NewSession<'a> {
    /// Study row id.
    pub study_id: i64,
    /// Participant.
    pub participant_id: &'a str,
    /// Protocol name, path and text.
    pub protocol_name: &'a str,
    /// Where the protocol was read from.
    pub protocol_path: &'a str,
    /// The protocol's text.
    pub protocol_text: &'a str,
    /// The session's seed.
    pub seed: u64,
    /// Counterbalancing method name.
    pub counterbalancing: &'a str,
    /// JSON list of policies in the order played.
    pub section_order_json: &'a str,
    /// JSON plan.
    pub plan_json: &'a str,
    /// Synthetic participant.
    pub testing_mode: bool,
    /// Simulated clock.
    pub simulated_clock: bool,
    /// Heart-rate source name.
    pub heart_rate_source: &'a str,
    /// UTC timestamp.
    pub started_at: &'a str,
    /// Who a synthetic participant is (JSON); `None` for a real one.
    pub synthetic_participant: Option<&'a str>,
}

/// A game to begin.
#[derive(Debug, Clone)]
pub struct NewGame<'a> {
    /// Session row id.
    pub session_id: i64,
    /// Section row id.
    pub section_id: i64,
    /// Section number, from 1.
    pub section_number: usize,
    /// Game number in the section, from 1.
    pub game_number: u32,
    /// Game number in the session, from 1.
    pub order_in_session: u32,
    /// Attempt, from 1.
    pub attempt: u32,
    /// Robot policy.
    pub policy: &'a str,
    /// `person` or a strategy.
    pub attacker: &'a str,
    /// Game seed.
    pub seed: u64,
    /// Robot speed.
    pub speed_scale: f64,
    /// UTC timestamp.
    pub started_at: &'a str,
    /// Session time at the start, seconds.
    pub session_time_start_s: f64,
}

/// What a game's end writes besides its frames.
#[derive(Debug, Clone)]
pub struct GameResult<'a> {
    /// `completed` or `aborted`.
    pub aborted_reason: Option<&'a str>,
    /// UTC timestamp.
    pub ended_at: &'a str,
    /// Game time played, seconds.
    pub duration_s: f64,
    /// The referee's counts.
    pub summary: RoundSummary,
    /// Share of ticks on which scoring the true state and the estimate agreed.
    pub ground_truth_agreement: f64,
    /// Safety interventions.
    pub safety_interventions: u32,
    /// Ticks that started late.
    pub late_ticks: u32,
    /// Largest lateness, seconds.
    pub max_lateness_s: f64,
    /// Mean lateness, seconds.
    pub mean_lateness_s: f64,
    /// Peak heart rate in the game, bpm.
    pub peak_heart_rate_bpm: Option<u16>,
    /// Heart-rate samples that were dropouts.
    pub heart_rate_dropouts: u32,
    /// The step this game fills, marked done in the same transaction (completed games only).
    pub step_key: &'a str,
    /// Session time at the end, seconds.
    pub session_time_end_s: f64,
    /// A synthetic attacker's record of itself after the game (JSON).
    pub attacker_record: Option<&'a str>,
}

/// Which questionnaire a set of answers belongs to.
#[derive(Debug, Clone, Copy)]
pub struct QuestionnaireRecord<'a> {
    /// Session row id.
    pub session_id: i64,
    /// The section just played, `None` for the end questionnaires.
    pub section_number: Option<usize>,
    /// The questionnaire's id (`section-2/tam`).
    pub questionnaire: &'a str,
    /// Its kind (`tam`).
    pub kind: &'a str,
    /// The session step it fills, marked done with the answers.
    pub step_key: &'a str,
    /// UTC timestamp.
    pub answered_at: &'a str,
}

/// Where heart-rate samples belong.
#[derive(Debug, Clone, Copy)]
pub struct HeartRateContext<'a> {
    /// Session row id.
    pub session_id: i64,
    /// Game row id, if in a game.
    pub game_id: Option<i64>,
    /// Phase name.
    pub phase: &'a str,
    /// Step key.
    pub step_key: &'a str,
    /// The source's name.
    pub source: &'a str,
    /// UTC seconds at session time 0, to stamp each sample.
    pub session_start_unix_s: f64,
}

/// A baseline a step measured: which one, and its mean rate (`None` if every sample was a
/// dropout).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Baseline {
    /// The walking baseline (else the resting one).
    pub walking: bool,
    /// Mean rate over the step's samples, bpm.
    pub mean_bpm: Option<f64>,
}

impl Store {
    /// Open (or create, with its folder) the store at `path`, in WAL mode, migrated to
    /// [`schema_version`].
    pub fn open(path: &Path) -> Result<Store, StoreError> {
        let sql = |context: &str, source| StoreError::Sqlite {
            path: path.to_owned(),
            context: context.to_owned(),
            source,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| StoreError::Inconsistent {
                path: path.to_owned(),
                reason: format!("cannot create the folder {}: {e}", dir.display()),
            })?;
        }
        let conn = Connection::open(path).map_err(|e| sql("open", e))?;
        conn.busy_timeout(std::time::Duration::from_secs(10))
            .map_err(|e| sql("busy timeout", e))?;
        // Switching a new file to WAL needs the file to itself, and SQLite answers "database is
        // locked" at once, without its busy handler, while another connection opens it at the
        // same moment (two stations starting on one new store): retry for up to the busy
        // timeout.
        let mut tries = 0;
        let mode: String = loop {
            match conn.query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0)) {
                Ok(mode) => break mode,
                Err(rusqlite::Error::SqliteFailure(f, _))
                    if matches!(f.code, rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked) && tries < 200 =>
                {
                    tries += 1;
                    std::thread::sleep(std::time::Duration::from_millis(50));
                }
                Err(e) => return Err(sql("journal_mode = WAL", e)),
            }
        };
        if !mode.eq_ignore_ascii_case("wal") {
            return Err(StoreError::Inconsistent {
                path: path.to_owned(),
                reason: format!("journal mode is `{mode}`, WAL is needed"),
            });
        }
        conn.execute_batch("PRAGMA synchronous = FULL; PRAGMA foreign_keys = ON;")
            .map_err(|e| sql("pragmas", e))?;
        let mut store = Store {
            conn,
            path: path.to_owned(),
        };
        store.migrate()?;
        Ok(store)
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The underlying connection, for reading (exports, tests).
    pub fn connection(&self) -> &Connection {
        &self.conn
    }

    fn err(&self, context: &str) -> impl FnOnce(rusqlite::Error) -> StoreError + '_ {
        let context = context.to_owned();
        move |source| StoreError::Sqlite {
            path: self.path.clone(),
            context,
            source,
        }
    }

    fn migrate(&mut self) -> Result<(), StoreError> {
        let path = self.path.clone();
        // The version is read inside a write transaction taken up front (IMMEDIATE), so that of
        // two processes opening a new store at once (two stations on one file), one migrates
        // and the other, waiting on the lock, then finds the schema there. (Read before the
        // transaction, both found version 0 and the second failed with "table studies already
        // exists": its session never started.)
        let tx = self
            .conn
            .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
            .map_err(|source| StoreError::Sqlite {
                path: path.clone(),
                context: "begin migration".into(),
                source,
            })?;
        let found: i64 = tx
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(|source| StoreError::Sqlite {
                path: path.clone(),
                context: "read user_version".into(),
                source,
            })?;
        let known = schema_version();
        if found > known {
            return Err(StoreError::NewerSchema {
                path: path.clone(),
                found,
                known,
            });
        }
        for (i, m) in MIGRATIONS.iter().enumerate().skip(found as usize) {
            tx.execute_batch(m).map_err(|source| StoreError::Sqlite {
                path: path.clone(),
                context: format!("migration to version {}", i + 1),
                source,
            })?;
        }
        tx.pragma_update(None, "user_version", known)
            .map_err(|source| StoreError::Sqlite {
                path: path.clone(),
                context: "set user_version".into(),
                source,
            })?;
        tx.commit().map_err(|source| StoreError::Sqlite {
            path,
            context: "commit migration".into(),
            source,
        })
    }

    /// `PRAGMA integrity_check`'s answer (`ok` when the file is sound).
    pub fn integrity_check(&self) -> Result<String, StoreError> {
        self.conn
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))
            .map_err(self.err("integrity_check"))
    }

    /// The study's row id, created if new.
    pub fn ensure_study(&self, name: &str, at: &str) -> Result<i64, StoreError> {
        self.conn
            .execute(
                "INSERT OR IGNORE INTO studies (name, created_at) VALUES (?1, ?2)",
                params![name, at],
            )
            .map_err(self.err("insert study"))?;
        self.conn
            .query_row("SELECT id FROM studies WHERE name = ?1", [name], |r| {
                r.get(0)
            })
            .map_err(self.err("find study"))
    }

    /// The participant's enrolment number in the study (0 for the first), enrolling them if new.
    /// A participant id belongs to one study.
    /// Taking a [`ParticipantId`] means only a checked pseudonymous code can reach the table.
    pub fn enrol_participant(
        &self,
        study_id: i64,
        participant: &ParticipantId,
        at: &str,
    ) -> Result<u64, StoreError> {
        let participant_id = participant.as_str();
        // The existing row, or the next number and its insert, in one write transaction taken
        // up front (IMMEDIATE): two sessions enrolling into one store at once (two stations on
        // one file, the participant calibration's parallel recordings) otherwise both read the
        // same MAX and the second insert failed on UNIQUE (study_id, enrolment_number) — seen in
        // `fencing calibrate-participant`, whose held-out participant then never ran.
        let tx = rusqlite::Transaction::new_unchecked(&self.conn, rusqlite::TransactionBehavior::Immediate)
            .map_err(self.err("begin enrolment"))?;
        let existing: Option<(i64, i64)> = tx
            .query_row(
                "SELECT study_id, enrolment_number FROM participants WHERE id = ?1",
                [participant_id],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .optional()
            .map_err(self.err("find participant"))?;
        if let Some((study, number)) = existing {
            if study != study_id {
                return Err(StoreError::Inconsistent {
                    path: self.path.clone(),
                    reason: format!(
                        "participant `{participant_id}` is enrolled in another study (id {study})"
                    ),
                });
            }
            return Ok(number as u64);
        }
        let next: i64 = tx.query_row("SELECT COALESCE(MAX(enrolment_number) + 1, 0) FROM participants WHERE study_id = ?1", [study_id], |r| r.get(0)).map_err(self.err("next enrolment"))?;
        tx.execute("INSERT INTO participants (id, study_id, enrolment_number, enrolled_at) VALUES (?1, ?2, ?3, ?4)", params![participant_id, study_id, next, at])
            .map_err(self.err("insert participant"))?;
        tx.commit().map_err(self.err("commit enrolment"))?;
        Ok(next as u64)
    }

    /// The participant's latest session of this protocol, if any.
    pub fn latest_session(
        &self,
        participant_id: &str,
        protocol_name: &str,
    ) -> Result<Option<SessionRow>, StoreError> {
        self.conn
            .query_row(
                "SELECT id, status, seed, plan, abort_reason FROM sessions WHERE participant_id = ?1 AND protocol_name = ?2 ORDER BY id DESC LIMIT 1",
                params![participant_id, protocol_name],
                |r| Ok(SessionRow { id: r.get(0)?, status: r.get(1)?, seed: r.get::<_, i64>(2)? as u64, plan_json: r.get(3)?, abort_reason: r.get(4)? }),
            )
            .optional()
            .map_err(self.err("find session"))
    }

    /// Create a session (status `running`) and return its id.
    pub fn create_session(&self, s: &NewSession<'_>) -> Result<i64, StoreError> {
        self.conn
            .execute(
                "INSERT INTO sessions (study_id, participant_id, protocol_name, protocol_path, protocol_text, seed, counterbalancing, section_order, plan, testing_mode, simulated_clock, heart_rate_source, status, started_at, synthetic_participant)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, 'running', ?13, ?14)",
                params![s.study_id, s.participant_id, s.protocol_name, s.protocol_path, s.protocol_text, s.seed as i64, s.counterbalancing, s.section_order_json, s.plan_json, s.testing_mode, s.simulated_clock, s.heart_rate_source, s.started_at, s.synthetic_participant],
            )
            .map_err(self.err("insert session"))?;
        Ok(self.conn.last_insert_rowid())
    }

    /// Count a restart of a session.
    pub fn count_restart(&self, session_id: i64) -> Result<(), StoreError> {
        self.conn
            .execute(
                "UPDATE sessions SET restarts = restarts + 1 WHERE id = ?1",
                [session_id],
            )
            .map_err(self.err("count restart"))?;
        Ok(())
    }

    /// End a session: `completed`, or `aborted` with a reason.
    pub fn finish_session(
        &self,
        session_id: i64,
        abort_reason: Option<&str>,
        at: &str,
    ) -> Result<(), StoreError> {
        let status = if abort_reason.is_some() {
            "aborted"
        } else {
            "completed"
        };
        self.conn
            .execute(
                "UPDATE sessions SET status = ?2, abort_reason = ?3, ended_at = ?4 WHERE id = ?1",
                params![session_id, status, abort_reason, at],
            )
            .map_err(self.err("finish session"))?;
        Ok(())
    }

    /// Commit a timed step (a baseline, the familiarisation, a break) in ONE transaction: its
    /// heart-rate samples, the baseline it measured, its done mark and its `step_done` event.
    /// A crash before the commit leaves none of them, so the restarted session runs the step
    /// again and stores its samples once.
    pub fn commit_timed_step(&mut self, hr: &HeartRateContext<'_>, samples: &[HeartRateSample], baseline: Option<Baseline>, at: &str, session_time_s: f64, detail: &str) -> Result<(), StoreError> {
        let path = self.path.clone();
        let e = |context: &str| {
            let path = path.clone();
            let context = context.to_owned();
            move |source| StoreError::Sqlite { path, context, source }
        };
        let tx = self.conn.transaction().map_err(e("begin timed step"))?;
        insert_heart_rate(&tx, hr, samples).map_err(e("insert heart rate"))?;
        if let Some(b) = baseline {
            let sql = if b.walking { "UPDATE sessions SET walking_baseline_bpm = ?2 WHERE id = ?1" } else { "UPDATE sessions SET resting_baseline_bpm = ?2 WHERE id = ?1" };
            tx.execute(sql, params![hr.session_id, b.mean_bpm]).map_err(e("set baseline"))?;
        }
        mark_step(&tx, hr.session_id, hr.step_key, "done", at).map_err(e("mark step done"))?;
        tx.execute("INSERT INTO events (session_id, game_id, at, session_time_s, kind, detail) VALUES (?1, NULL, ?2, ?3, 'step_done', ?4)", params![hr.session_id, at, session_time_s, detail]).map_err(e("insert event"))?;
        tx.commit().map_err(e("commit timed step"))
    }

    /// Mark every game of the session left `started` (the process ended mid-game) as aborted
    /// with the reason `interrupted: process ended`; returns their ids.
    pub fn mark_interrupted_games(
        &self,
        session_id: i64,
        at: &str,
    ) -> Result<Vec<i64>, StoreError> {
        let mut stmt = self
            .conn
            .prepare(
                "SELECT id FROM games WHERE session_id = ?1 AND status = 'started' ORDER BY id",
            )
            .map_err(self.err("find interrupted games"))?;
        let ids: Vec<i64> = stmt
            .query_map([session_id], |r| r.get(0))
            .and_then(|rows| rows.collect())
            .map_err(self.err("find interrupted games"))?;
        for id in &ids {
            self.conn
                .execute("UPDATE games SET status = 'aborted', abort_reason = 'interrupted: process ended', ended_at = ?2 WHERE id = ?1", params![id, at])
                .map_err(self.err("mark interrupted game"))?;
        }
        Ok(ids)
    }

    /// The section's row id, created if new.
    pub fn ensure_section(
        &self,
        session_id: i64,
        section: &PlannedSection,
    ) -> Result<i64, StoreError> {
        let spec = &section.spec;
        self.conn
            .execute(
                "INSERT OR IGNORE INTO sections (session_id, number, name, policy, games_planned, break_s, speed_scale) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                params![session_id, section.number as i64, spec.name, spec.policy, spec.games, spec.break_s, spec.speed_scale],
            )
            .map_err(self.err("insert section"))?;
        self.conn
            .query_row(
                "SELECT id FROM sections WHERE session_id = ?1 AND number = ?2",
                params![session_id, section.number as i64],
                |r| r.get(0),
            )
            .map_err(self.err("find section"))
    }

    /// The steps of the session that are done.
    pub fn done_steps(&self, session_id: i64) -> Result<BTreeSet<String>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT step_key FROM session_steps WHERE session_id = ?1 AND status = 'done'")
            .map_err(self.err("read steps"))?;
        let keys = stmt
            .query_map([session_id], |r| r.get(0))
            .and_then(|rows| rows.collect())
            .map_err(self.err("read steps"))?;
        Ok(keys)
    }

    /// Mark a step done.
    pub fn mark_step_done(&self, session_id: i64, key: &str, at: &str) -> Result<(), StoreError> {
        mark_step(&self.conn, session_id, key, "done", at).map_err(self.err("mark step done"))
    }

    /// Reopen a step (a game the experimenter wants played again).
    pub fn reopen_step(&self, session_id: i64, key: &str, at: &str) -> Result<(), StoreError> {
        mark_step(&self.conn, session_id, key, "reopened", at).map_err(self.err("reopen step"))
    }

    /// How many attempts of a game slot exist already.
    pub fn attempts(
        &self,
        session_id: i64,
        section_number: usize,
        game_number: u32,
    ) -> Result<u32, StoreError> {
        self.conn
            .query_row("SELECT COUNT(*) FROM games WHERE session_id = ?1 AND section_number = ?2 AND game_number = ?3", params![session_id, section_number as i64, game_number], |r| r.get(0))
            .map_err(self.err("count attempts"))
    }

    /// How many attempts of a game slot the loop or the experimenter ended: every attempt but
    /// those a crash interrupted (a crash is not the participant's attempt, so it does not
    /// count toward the session's limit).
    pub fn counted_attempts(&self, session_id: i64, section_number: usize, game_number: u32) -> Result<u32, StoreError> {
        self.conn
            .query_row("SELECT COUNT(*) FROM games WHERE session_id = ?1 AND section_number = ?2 AND game_number = ?3 AND abort_reason IS NOT 'interrupted: process ended'", params![session_id, section_number as i64, game_number], |r| r.get(0))
            .map_err(self.err("count attempts"))
    }

    /// Write a game's row with `status = 'started'` and return its id.
    pub fn begin_game(&self, g: &NewGame<'_>) -> Result<i64, StoreError> {
        self.conn
            .execute(
                "INSERT INTO games (session_id, section_id, section_number, game_number, order_in_session, attempt, policy, attacker, seed, speed_scale, status, started_at, session_time_start_s)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, 'started', ?11, ?12)",
                params![g.session_id, g.section_id, g.section_number as i64, g.game_number, g.order_in_session, g.attempt, g.policy, g.attacker, g.seed as i64, g.speed_scale, g.started_at, g.session_time_start_s],
            )
            .map_err(self.err("begin game"))?;
        Ok(self.conn.last_insert_rowid())
    }

    /// End a game in one transaction: its frames, its heart-rate samples, its results, and, for
    /// a completed game, its step marked done. Either all of it is in the store or none.
    pub fn end_game(
        &mut self,
        game_id: i64,
        result: &GameResult<'_>,
        frames: &[Frame],
        heart_rate: &[HeartRateSample],
        hr: &HeartRateContext<'_>,
    ) -> Result<(), StoreError> {
        let path = self.path.clone();
        let e = |context: &'static str| {
            let path = path.clone();
            move |source| StoreError::Sqlite {
                path,
                context: context.to_owned(),
                source,
            }
        };
        let tx = self
            .conn
            .transaction()
            .map_err(e("begin game transaction"))?;
        insert_frames(&tx, game_id, frames).map_err(e("insert frames"))?;
        insert_heart_rate(&tx, hr, heart_rate).map_err(e("insert heart rate"))?;
        let s = &result.summary;
        let status = if result.aborted_reason.is_some() {
            "aborted"
        } else {
            "completed"
        };
        let session_id: i64 = tx
            .query_row(
                "SELECT session_id FROM games WHERE id = ?1",
                [game_id],
                |r| r.get(0),
            )
            .map_err(e("find game"))?;
        tx.execute(
            "UPDATE games SET status = ?2, abort_reason = ?3, ended_at = ?4, duration_s = ?5, score = ?6, ticks = ?7, score_events = ?8, penalty_events = ?9, linger_events = ?10,
                attacker_in_target_ticks = ?11, defender_in_target_ticks = ?12, contact_ticks = ?13, round_complete = ?14, ground_truth_agreement = ?15, safety_interventions = ?16,
                late_ticks = ?17, max_lateness_s = ?18, mean_lateness_s = ?19, peak_heart_rate_bpm = ?20, heart_rate_dropouts = ?21, attacker_record = ?22 WHERE id = ?1",
            params![
                game_id,
                status,
                result.aborted_reason,
                result.ended_at,
                result.duration_s,
                s.total,
                s.ticks,
                s.score_events,
                s.penalty_events,
                s.linger_events,
                s.attacker_in_target_ticks,
                s.defender_in_target_ticks,
                s.contact_ticks,
                s.complete,
                result.ground_truth_agreement,
                result.safety_interventions,
                result.late_ticks,
                result.max_lateness_s,
                result.mean_lateness_s,
                result.peak_heart_rate_bpm,
                result.heart_rate_dropouts,
                result.attacker_record
            ],
        )
        .map_err(e("update game"))?;
        let detail = match result.aborted_reason {
            Some(r) => format!("{}: aborted: {r}", result.step_key),
            None => format!("{}: score {}", result.step_key, s.total),
        };
        tx.execute(
            "INSERT INTO events (session_id, game_id, at, session_time_s, kind, detail) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
            params![session_id, game_id, result.ended_at, result.session_time_end_s, if result.aborted_reason.is_some() { "game_aborted" } else { "game_completed" }, detail],
        )
        .map_err(e("insert event"))?;
        if result.aborted_reason.is_none() {
            mark_step(&tx, session_id, result.step_key, "done", result.ended_at)
                .map_err(e("mark step done"))?;
        }
        tx.commit().map_err(e("commit game"))
    }

    /// Mark a completed game as superseded: the experimenter had it played again.
    pub fn mark_game_repeated(&self, game_id: i64, reason: &str) -> Result<(), StoreError> {
        self.conn
            .execute(
                "UPDATE games SET repeated_reason = ?2 WHERE id = ?1",
                params![game_id, reason],
            )
            .map_err(self.err("mark game repeated"))?;
        Ok(())
    }

    /// Store one questionnaire's validated answers and mark its step done, in one transaction.
    pub fn save_answers(
        &mut self,
        record: &QuestionnaireRecord<'_>,
        rows: &[AnswerRow],
    ) -> Result<(), StoreError> {
        let QuestionnaireRecord {
            session_id,
            section_number,
            questionnaire,
            kind,
            step_key,
            answered_at: at,
        } = *record;
        let path = self.path.clone();
        let e = |context: &'static str| {
            let path = path.clone();
            move |source| StoreError::Sqlite {
                path,
                context: context.to_owned(),
                source,
            }
        };
        let tx = self.conn.transaction().map_err(e("begin answers"))?;
        {
            let mut stmt = tx
                .prepare("INSERT OR REPLACE INTO questionnaire_answers (session_id, section_number, questionnaire, kind, item, value_text, value_number, answered_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)")
                .map_err(e("prepare answers"))?;
            for r in rows {
                stmt.execute(params![
                    session_id,
                    section_number.map(|n| n as i64),
                    questionnaire,
                    kind,
                    r.item,
                    r.value_text,
                    r.value_number,
                    at
                ])
                .map_err(e("insert answer"))?;
            }
        }
        mark_step(&tx, session_id, step_key, "done", at).map_err(e("mark questionnaire done"))?;
        tx.commit().map_err(e("commit answers"))
    }

    /// An experimenter's note.
    pub fn add_note(
        &self,
        session_id: i64,
        game_id: Option<i64>,
        at: &str,
        session_time_s: f64,
        text: &str,
    ) -> Result<(), StoreError> {
        self.conn
            .execute("INSERT INTO notes (session_id, game_id, written_at, session_time_s, text) VALUES (?1, ?2, ?3, ?4, ?5)", params![session_id, game_id, at, session_time_s, text])
            .map_err(self.err("insert note"))?;
        Ok(())
    }

    /// An event of the session (start, pause, resume, restart, step, command…).
    pub fn add_event(
        &self,
        session_id: i64,
        game_id: Option<i64>,
        at: &str,
        session_time_s: f64,
        kind: &str,
        detail: &str,
    ) -> Result<(), StoreError> {
        self.conn
            .execute("INSERT INTO events (session_id, game_id, at, session_time_s, kind, detail) VALUES (?1, ?2, ?3, ?4, ?5, ?6)", params![session_id, game_id, at, session_time_s, kind, detail])
            .map_err(self.err("insert event"))?;
        Ok(())
    }

    /// The latest completed, not superseded game of the session: (id, step key).
    pub fn last_completed_game(
        &self,
        session_id: i64,
    ) -> Result<Option<(i64, usize, u32)>, StoreError> {
        self.conn
            .query_row(
                "SELECT id, section_number, game_number FROM games WHERE session_id = ?1 AND status = 'completed' AND repeated_reason IS NULL ORDER BY id DESC LIMIT 1",
                [session_id],
                |r| Ok((r.get(0)?, r.get::<_, i64>(1)? as usize, r.get(2)?)),
            )
            .optional()
            .map_err(self.err("find last game"))
    }
}

fn mark_step(
    conn: &Connection,
    session_id: i64,
    key: &str,
    status: &str,
    at: &str,
) -> rusqlite::Result<()> {
    conn.execute(
        "INSERT INTO session_steps (session_id, step_key, status, done_at) VALUES (?1, ?2, ?3, ?4)
         ON CONFLICT (session_id, step_key) DO UPDATE SET status = excluded.status, done_at = excluded.done_at",
        params![session_id, key, status, at],
    )?;
    Ok(())
}

fn insert_frames(tx: &Transaction<'_>, game_id: i64, frames: &[Frame]) -> rusqlite::Result<()> {
    /// game_id, tick, time_s, 12 positions, 12 velocities, 6 flags, delta, score.
    const FRAME_COLUMNS: usize = 35;
    let placeholders = (1..=FRAME_COLUMNS)
        .map(|i| format!("?{i}"))
        .collect::<Vec<_>>()
        .join(", ");
    let mut stmt = tx.prepare(&format!("INSERT INTO frames VALUES ({placeholders})"))?;
    for f in frames {
        let bats = fencing_game::bats_to_columns(&f.attacker.ends, &f.defender.ends);
        let mut values: Vec<rusqlite::types::Value> = Vec::with_capacity(FRAME_COLUMNS);
        values.push(game_id.into());
        values.push(i64::from(f.tick).into());
        values.push(f.time_s.into());
        values.extend(bats.iter().map(|&v| finite(f64::from(v))));
        for v in [
            f.attacker.tip_velocity_mps,
            f.attacker.grip_velocity_mps,
            f.defender.tip_velocity_mps,
            f.defender.grip_velocity_mps,
        ] {
            values.extend(v.to_array().iter().map(|&x| finite(f64::from(x))));
        }
        let c = &f.contacts;
        let ev = &f.events;
        for b in [
            c.attacker_in_target,
            c.defender_in_target,
            c.bats_touch,
            ev.score,
            ev.penalty,
            ev.linger,
        ] {
            values.push(i64::from(b).into());
        }
        values.push(i64::from(ev.delta).into());
        values.push(f.score.into());
        stmt.execute(rusqlite::params_from_iter(values))?;
    }
    Ok(())
}

/// A non-finite coordinate (a tracker dropout) is stored as NULL, never as a fake number.
fn finite(x: f64) -> rusqlite::types::Value {
    if x.is_finite() {
        x.into()
    } else {
        rusqlite::types::Value::Null
    }
}

fn insert_heart_rate(
    tx: &Transaction<'_>,
    hr: &HeartRateContext<'_>,
    samples: &[HeartRateSample],
) -> rusqlite::Result<()> {
    let mut stmt = tx.prepare(
        "INSERT INTO heart_rate_samples (session_id, game_id, phase, step_key, session_time_s, recorded_at, rate_bpm, sensor_contact, energy_expended_kj, rr_intervals_s, dropout, source)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
    )?;
    for s in samples {
        let rr = s
            .rr_intervals_s
            .iter()
            .map(|x| format!("{x:.6}"))
            .collect::<Vec<_>>()
            .join(" ");
        stmt.execute(params![
            hr.session_id,
            hr.game_id,
            hr.phase,
            hr.step_key,
            s.session_time_s,
            crate::clock::iso_utc(hr.session_start_unix_s + s.session_time_s),
            s.rate_bpm,
            s.contact.as_str(),
            s.energy_expended_kj,
            rr,
            s.dropout,
            hr.source
        ])?;
    }
    Ok(())
}
