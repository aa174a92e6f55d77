//! The session runner: one participant through one protocol, every number saved as it happens.
//!
//! [`SessionRunner`] is a state machine over the [`SessionPlan`]'s steps: baselines,
//! familiarisation, practice games, the sections' games and breaks, the questionnaires. Two
//! parties drive it: the experimenter, through [`Command`]s (start, pause, resume, repeat the
//! last game, abort with a reason, add a note) read from a [`CommandSource`] between steps, and
//! the participant, who plays the games (through the [`GamePlayer`] the runtime implements) and
//! answers the questionnaires through [`SessionRunner::submit_answers`], the one validating door
//! that the web page and the [`SyntheticParticipant`] both use.
//!
//! Where a session stands is in the store, not in memory: each step is marked done when it is
//! (a game's in the same transaction as its frames). A restarted session reads the plan it
//! recorded, marks a game left `started` as aborted (`interrupted: process ended`) and goes on
//! with the first step not done, so a crash costs at most the game in progress.

mod commands;
mod game;
mod live;
pub(crate) mod respondent;

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use crate::clock::{iso_utc, Clock, SimulatedClock};
use crate::heart_rate::{
    Activity, HeartRateSample, HeartRateSource, SimulatedHeartRate,
};
use crate::participant::ParticipantId;
use crate::protocol::{Protocol, SessionPlan, Step};
use crate::questionnaire::{AnswerErrors, FormAnswers, Questionnaire};
use crate::store::{
    Baseline, GameResult, HeartRateContext, NewGame, NewSession, QuestionnaireRecord, Store, StoreError,
};

pub use crate::synthetic::{ParticipantPopulation, ParticipantTraits, SyntheticParticipant};
pub use commands::{Checkpoint, Command, CommandSource, ConsoleClosed, ScriptedCommands};
pub use game::{GameError, GamePlayer, GameRequest, Lateness, PlayedGame, PARTICIPANT};
pub use live::{GaugeReading, LiveGauges, SessionLive, SessionView};
pub use respondent::{Respondent, SectionHistory, SessionHistory};

/// How a session ended (or stopped).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", content = "reason", rename_all = "snake_case")]
pub enum SessionStatus {
    /// Every step done.
    Completed,
    /// Aborted by the experimenter (or after repeated game failures), with the reason.
    Aborted(String),
    /// Stopped but resumable (paused with the console gone, answers awaited): start it again.
    Suspended(String),
}

/// What a run of a session did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionReport {
    /// The session's row id.
    pub session_id: i64,
    /// The participant.
    pub participant: String,
    /// The protocol's name.
    pub protocol: String,
    /// The session's seed.
    pub seed: u64,
    /// Counterbalancing method.
    pub counterbalancing: String,
    /// Policies in the order played.
    pub section_order: Vec<String>,
    /// Whether this run resumed an earlier, interrupted one.
    pub resumed: bool,
    /// Games found `started` and marked aborted on resuming.
    pub interrupted_games: Vec<i64>,
    /// Recorded games completed in this run.
    pub games_completed_this_run: u32,
    /// Recorded games completed in the whole session (not counting superseded attempts).
    pub games_completed: u32,
    /// How it ended.
    pub status: SessionStatus,
    /// The store.
    pub db_path: std::path::PathBuf,
    /// Session time at the end of this run, seconds.
    pub session_time_s: f64,
}

/// A session could not go on.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The game loop failed.
    #[error("game {step}: {source}")]
    Game {
        /// The step.
        step: String,
        /// The loop's error.
        source: GameError,
    },
    /// The synthetic participant's answers were refused (a bug in the synthetic participant).
    #[error(transparent)]
    Answers(#[from] AnswerErrors),
    /// The session in the store cannot be resumed.
    #[error("session {session_id} of participant {participant} with protocol `{protocol}` is {status}{}; it is not run again", reason.as_ref().map(|r| format!(" ({r})")).unwrap_or_default())]
    AlreadyEnded {
        /// Session id.
        session_id: i64,
        /// Participant.
        participant: String,
        /// Protocol.
        protocol: String,
        /// `completed` or `aborted`.
        status: String,
        /// Abort reason.
        reason: Option<String>,
    },
    /// The stored plan could not be read back.
    #[error("session {session_id}: stored plan unreadable: {reason}")]
    Plan {
        /// Session id.
        session_id: i64,
        /// Why.
        reason: String,
    },
    /// A questionnaire was submitted that is not the one awaited.
    #[error("no questionnaire `{0}` is awaited now")]
    NotAwaited(String),
}

/// Everything a session needs besides the protocol, the participant, the store and the player.
pub struct SessionOptions {
    /// The study's name in the store; `None`: the protocol's name.
    pub study: Option<String>,
    /// The session's seed; `None`: derived from the participant and the protocol, so a rerun
    /// is reproducible.
    pub seed: Option<u64>,
    /// The clock (simulated in testing mode).
    pub clock: Box<dyn Clock>,
    /// Heart-rate samples.
    pub heart_rate: Box<dyn HeartRateSource>,
    /// The participant's side.
    pub respondent: Box<dyn Respondent>,
    /// The experimenter's side.
    pub commands: Box<dyn CommandSource>,
    /// Whether the participant is synthetic (recorded with the session).
    pub testing_mode: bool,
    /// Who a synthetic participant is, JSON (its heart and response style; recorded with the
    /// session); `None` for a real participant.
    pub synthetic_participant: Option<String>,
    /// Attempts at one game slot when the loop aborts it, before the session is aborted.
    pub max_attempts_per_game: u32,
    /// Where the session stands, for the experimenter's console (the game player writes its
    /// gauges).
    pub live: std::sync::Arc<SessionLive>,
}

impl SessionOptions {
    /// Testing mode: simulated clock, simulated heart rate, the synthetic participant seeded
    /// from `seed`, the experimenter's commands from `commands`.
    pub fn synthetic(
        protocol: &Protocol,
        participant: &ParticipantId,
        seed: Option<u64>,
        commands: ScriptedCommands,
    ) -> Self {
        let seed_value = seed.unwrap_or_else(|| default_seed(participant, &protocol.name));
        let traits = ParticipantPopulation::fitted().draw(seed_value);
        SessionOptions {
            study: None,
            seed,
            clock: Box::new(SimulatedClock::starting_now()),
            heart_rate: Box::new(SimulatedHeartRate::new(traits.heart_rate)),
            respondent: Box::new(SyntheticParticipant::with_traits(
                traits,
                &protocol.testing_strategies,
            )),
            commands: Box::new(commands),
            testing_mode: true,
            synthetic_participant: serde_json::to_string(&traits).ok(),
            max_attempts_per_game: 3,
            live: SessionLive::new(),
        }
    }

    /// A real participant: the wall clock, the given heart-rate source and console, the person
    /// holding the bat, answers arriving through [`SessionRunner::submit_answers`] (the runner
    /// suspends at each questionnaire until they do).
    pub fn person(heart_rate: Box<dyn HeartRateSource>, commands: Box<dyn CommandSource>) -> Self {
        SessionOptions {
            study: None,
            seed: None,
            clock: Box::new(crate::clock::WallClock::new()),
            heart_rate,
            respondent: Box::new(Person),
            commands,
            testing_mode: false,
            synthetic_participant: None,
            max_attempts_per_game: 3,
            live: SessionLive::new(),
        }
    }
}

/// A real participant: holds the bat, answers on the questionnaire page.
#[derive(Debug, Clone, Copy, Default)]
pub struct Person;

impl Respondent for Person {
    fn attacker(&mut self, _section: Option<usize>, _game_index: u32) -> String {
        PARTICIPANT.to_owned()
    }
    fn answer(&mut self, _q: &Questionnaire, _history: &SessionHistory) -> Option<FormAnswers> {
        None
    }
}

/// The seed of a session when none is given: FNV-1a of participant and protocol name.
pub fn default_seed(participant: &ParticipantId, protocol_name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in participant
        .as_str()
        .bytes()
        .chain([0u8])
        .chain(protocol_name.bytes())
    {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// splitmix64: independent per-game seeds from the session's seed.
fn mix_seed(seed: u64, salt: u64) -> u64 {
    let mut z = seed ^ salt.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Run (or resume) a participant's session of a protocol to its end, or until it is aborted or
/// suspended.
///
/// A new session is created, with its seed and counterbalanced order recorded, if the
/// participant has none of this protocol; a session left `running` (a crash, a suspension) is
/// resumed at its first step not done; a completed or aborted one is refused
/// ([`SessionError::AlreadyEnded`]).
pub fn run_session(
    protocol: &Protocol,
    participant: &ParticipantId,
    store: &mut Store,
    player: &mut dyn GamePlayer,
    options: SessionOptions,
) -> Result<SessionReport, SessionError> {
    let mut runner = SessionRunner::open(protocol, participant, store, options)?;
    runner.run(player)
}

/// A session in progress; see the module documentation.
pub struct SessionRunner<'s> {
    store: &'s mut Store,
    options: SessionOptions,
    participant: ParticipantId,
    protocol_name: String,
    session_id: i64,
    seed: u64,
    plan: SessionPlan,
    done: BTreeSet<String>,
    /// Session time already spent before this run (a resumed session), seconds.
    time_offset_s: f64,
    resumed: bool,
    interrupted_games: Vec<i64>,
    started: bool,
    paused: bool,
    games_completed_this_run: u32,
    awaiting: Option<(Questionnaire, String, Option<usize>)>,
}

impl<'s> SessionRunner<'s> {
    /// Create or resume the participant's session of the protocol (see [`run_session`]).
    pub fn open(
        protocol: &Protocol,
        participant: &ParticipantId,
        store: &'s mut Store,
        options: SessionOptions,
    ) -> Result<Self, SessionError> {
        let now = iso_utc(options.clock.unix_now_s());
        let study = options
            .study
            .clone()
            .unwrap_or_else(|| protocol.name.clone());
        let study_id = store.ensure_study(&study, &now)?;
        let enrolment = store.enrol_participant(study_id, participant, &now)?;
        let existing = store.latest_session(participant.as_str(), &protocol.name)?;
        let (session_id, seed, plan, resumed) = match existing {
            Some(row) if row.status == "running" => {
                let plan: SessionPlan =
                    serde_json::from_str(&row.plan_json).map_err(|e| SessionError::Plan {
                        session_id: row.id,
                        reason: e.to_string(),
                    })?;
                (row.id, row.seed, plan, true)
            }
            Some(row) => {
                return Err(SessionError::AlreadyEnded {
                    session_id: row.id,
                    participant: participant.to_string(),
                    protocol: protocol.name.clone(),
                    status: row.status,
                    reason: row.abort_reason,
                });
            }
            None => {
                let seed = options
                    .seed
                    .unwrap_or_else(|| default_seed(participant, &protocol.name));
                let plan = protocol.plan(enrolment, seed);
                let order_json = serde_json::to_string(&plan.policy_order()).unwrap_or_default();
                let plan_json = serde_json::to_string(&plan).map_err(|e| SessionError::Plan {
                    session_id: 0,
                    reason: e.to_string(),
                })?;
                let id = store.create_session(&NewSession {
                    study_id,
                    participant_id: participant.as_str(),
                    protocol_name: &protocol.name,
                    protocol_path: &protocol.path.display().to_string(),
                    protocol_text: &protocol.text,
                    seed,
                    counterbalancing: plan.counterbalancing.name(),
                    section_order_json: &order_json,
                    plan_json: &plan_json,
                    testing_mode: options.testing_mode,
                    simulated_clock: options.clock.is_simulated(),
                    heart_rate_source: options.heart_rate.name(),
                    started_at: &now,
                    synthetic_participant: options.synthetic_participant.as_deref(),
                })?;
                for s in &plan.sections {
                    store.ensure_section(id, s)?;
                }
                store.add_event(
                    id,
                    None,
                    &now,
                    0.0,
                    "session_created",
                    &format!("protocol {} seed {seed} order {order_json}", protocol.name),
                )?;
                (id, seed, plan, false)
            }
        };
        let mut interrupted_games = Vec::new();
        let mut time_offset_s = 0.0;
        if resumed {
            interrupted_games = store.mark_interrupted_games(session_id, &now)?;
            store.count_restart(session_id)?;
            time_offset_s = store
                .connection()
                .query_row(
                    "SELECT COALESCE(MAX(session_time_s), 0.0) FROM events WHERE session_id = ?1",
                    [session_id],
                    |r| r.get::<_, f64>(0),
                )
                .map_err(|source| StoreError::Sqlite {
                    path: store.path().to_owned(),
                    context: "read session time".into(),
                    source,
                })?;
            for id in &interrupted_games {
                store.add_event(
                    session_id,
                    Some(*id),
                    &now,
                    time_offset_s,
                    "game_interrupted",
                    "interrupted: process ended",
                )?;
            }
            store.add_event(
                session_id,
                None,
                &now,
                time_offset_s,
                "session_resumed",
                &format!(
                    "{} interrupted game(s) marked aborted",
                    interrupted_games.len()
                ),
            )?;
        }
        let done = store.done_steps(session_id)?;
        options.live.update(|v| {
            v.session_id = Some(session_id);
            v.participant = participant.to_string();
            v.protocol = protocol.name.clone();
            v.state = "waiting_for_start".into();
            v.steps_total = plan.steps.len();
            v.steps_done = plan
                .steps
                .iter()
                .filter(|s| done.contains(&s.key()))
                .count();
            v.step = plan
                .steps
                .iter()
                .map(|s| s.key())
                .find(|k| !done.contains(k));
        });
        Ok(SessionRunner {
            store,
            options,
            participant: participant.clone(),
            protocol_name: protocol.name.clone(),
            session_id,
            seed,
            plan,
            done,
            time_offset_s,
            resumed,
            interrupted_games,
            started: false,
            paused: false,
            games_completed_this_run: 0,
            awaiting: None,
        })
    }

    /// The session's row id.
    pub fn session_id(&self) -> i64 {
        self.session_id
    }

    /// The plan being run.
    pub fn plan(&self) -> &SessionPlan {
        &self.plan
    }

    /// Session time now, seconds.
    pub fn session_time_s(&self) -> f64 {
        self.time_offset_s + self.options.clock.now_s()
    }

    fn now(&self) -> String {
        iso_utc(self.options.clock.unix_now_s())
    }

    fn next_step_index(&self) -> Option<usize> {
        self.plan
            .steps
            .iter()
            .position(|s| !self.done.contains(&s.key()))
    }

    fn event(&self, game_id: Option<i64>, kind: &str, detail: &str) -> Result<(), StoreError> {
        self.options.live.event(
            format!("{:.1} s {kind} {detail}", self.session_time_s())
                .trim()
                .to_owned(),
        );
        self.store.add_event(
            self.session_id,
            game_id,
            &self.now(),
            self.session_time_s(),
            kind,
            detail,
        )
    }

    /// The questionnaire waiting for answers, if the session is at one.
    pub fn awaited_questionnaire(&self) -> Option<&Questionnaire> {
        self.awaiting.as_ref().map(|(q, _, _)| q)
    }

    /// Submit answers to the awaited questionnaire: validated item by item, stored (one row per
    /// item) and the step marked done, or refused with every problem named and nothing stored.
    pub fn submit_answers(
        &mut self,
        questionnaire_id: &str,
        form: &FormAnswers,
    ) -> Result<(), SessionError> {
        let Some((q, step_key, section)) = self
            .awaiting
            .clone()
            .filter(|(q, _, _)| q.id == questionnaire_id)
        else {
            return Err(SessionError::NotAwaited(questionnaire_id.to_owned()));
        };
        match q.validate(form) {
            Ok(valid) => {
                let rows = valid.to_rows(&q);
                let now = self.now();
                let record = QuestionnaireRecord {
                    session_id: self.session_id,
                    section_number: section,
                    questionnaire: &q.id,
                    kind: q.kind.name(),
                    step_key: &step_key,
                    answered_at: &now,
                };
                self.store.save_answers(&record, &rows)?;
                self.done.insert(step_key);
                self.awaiting = None;
                Ok(())
            }
            Err(errors) => {
                self.event(None, "answers_refused", &errors.to_string())?;
                Err(SessionError::Answers(errors))
            }
        }
    }

    /// What the session has seen so far, from the store.
    pub fn history(&self) -> Result<SessionHistory, StoreError> {
        let conn = self.store.connection();
        let err = |source| StoreError::Sqlite {
            path: self.store.path().to_owned(),
            context: "read history".into(),
            source,
        };
        let mut stmt = conn
            .prepare("SELECT section_number, score, peak_heart_rate_bpm, penalty_events FROM games WHERE session_id = ?1 AND status = 'completed' AND repeated_reason IS NULL ORDER BY order_in_session, id")
            .map_err(err)?;
        let rows: Vec<(i64, i64, Option<i64>, i64)> = stmt
            .query_map([self.session_id], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))
            .and_then(|r| r.collect())
            .map_err(err)?;
        let mut h = SessionHistory::default();
        for (section, score, peak, penalties) in rows {
            let n = section as usize;
            if h.sections.last().is_none_or(|s| s.number != n) {
                h.sections.push(SectionHistory {
                    number: n,
                    ..Default::default()
                });
            }
            if let Some(s) = h.sections.last_mut() {
                s.scores.push(score);
                s.peak_heart_rates_bpm
                    .push(peak.and_then(|p| u16::try_from(p).ok()));
                s.penalties.push(penalties);
            }
        }
        h.walking_baseline_bpm = conn
            .query_row(
                "SELECT walking_baseline_bpm FROM sessions WHERE id = ?1",
                [self.session_id],
                |r| r.get(0),
            )
            .map_err(err)?;
        Ok(h)
    }

    /// Apply the experimenter's commands; `Some(status)` if the session stops here.
    fn handle_commands(&mut self) -> Result<Option<SessionStatus>, SessionError> {
        loop {
            let next = self.next_step_index().map(|i| self.plan.steps[i].key());
            let polled = self.options.commands.poll(&Checkpoint {
                next_step: next.as_deref(),
                paused: self.paused,
                started: self.started,
            });
            let commands = match polled {
                Ok(c) => c,
                Err(ConsoleClosed) if self.paused || !self.started => {
                    let why = if self.paused {
                        "paused and the experimenter's console closed"
                    } else {
                        "never started: the experimenter's console closed"
                    };
                    self.event(None, "session_suspended", why)?;
                    return Ok(Some(SessionStatus::Suspended(why.into())));
                }
                Err(ConsoleClosed) => Vec::new(),
            };
            for c in commands {
                match c {
                    Command::Start => {
                        if !self.started {
                            self.started = true;
                            self.event(
                                None,
                                if self.resumed {
                                    "session_restarted"
                                } else {
                                    "session_started"
                                },
                                next.as_deref().unwrap_or("end"),
                            )?;
                        }
                    }
                    Command::Pause => {
                        self.paused = true;
                        self.event(None, "paused", next.as_deref().unwrap_or("end"))?;
                    }
                    Command::Resume => {
                        if self.paused {
                            self.paused = false;
                            self.event(None, "resumed", next.as_deref().unwrap_or("end"))?;
                        }
                    }
                    Command::Note { text } => {
                        let game = self
                            .store
                            .last_completed_game(self.session_id)?
                            .map(|g| g.0);
                        let now = self.now();
                        self.store.add_note(
                            self.session_id,
                            game,
                            &now,
                            self.session_time_s(),
                            &text,
                        )?;
                    }
                    Command::RepeatGame { reason } => {
                        match self.store.last_completed_game(self.session_id)? {
                            Some((game_id, section, game)) => {
                                let key = format!("section-{section}/game-{game}");
                                self.store.mark_game_repeated(game_id, &reason)?;
                                let now = self.now();
                                self.store.reopen_step(self.session_id, &key, &now)?;
                                self.done.remove(&key);
                                self.event(
                                    Some(game_id),
                                    "game_repeat_requested",
                                    &format!("{key}: {reason}"),
                                )?;
                            }
                            None => self.event(
                                None,
                                "command_ignored",
                                &format!("repeat game ({reason}): no completed game yet"),
                            )?,
                        }
                    }
                    Command::Abort { reason } => {
                        let now = self.now();
                        self.event(None, "session_aborted", &reason)?;
                        self.store
                            .finish_session(self.session_id, Some(&reason), &now)?;
                        return Ok(Some(SessionStatus::Aborted(reason)));
                    }
                }
            }
            if self.started && !self.paused {
                self.options.live.update(|v| v.state = "running".into());
                return Ok(None);
            }
            let state = if self.paused {
                "paused"
            } else {
                "waiting_for_start"
            };
            self.options.live.update(|v| v.state = state.into());
            // Waiting for start or resume: let a little time pass (the wall clock sleeps).
            self.options.clock.wait_s(0.1);
        }
    }

    /// Run every remaining step.
    pub fn run(&mut self, player: &mut dyn GamePlayer) -> Result<SessionReport, SessionError> {
        let status = loop {
            if let Some(stop) = self.handle_commands()? {
                break stop;
            }
            let Some(i) = self.next_step_index() else {
                let now = self.now();
                self.event(None, "session_completed", "")?;
                self.store.finish_session(self.session_id, None, &now)?;
                break SessionStatus::Completed;
            };
            let step = self.plan.steps[i].clone();
            let key = step.key();
            // A line per step in the log (stderr, `RUST_LOG`): a session is otherwise silent
            // for an hour.
            tracing::info!(target: "fencing", "session {}: step {} of {}: {key}", self.session_id, i + 1, self.plan.steps.len());
            self.options.live.update(|v| v.step = Some(key));
            if let Some(stop) = self.run_step(&step, player)? {
                break stop;
            }
            let steps_done = self.done.len();
            self.options.live.update(|v| v.steps_done = steps_done);
        };
        let (state, reason) = match &status {
            SessionStatus::Completed => ("completed", None),
            SessionStatus::Aborted(r) => ("aborted", Some(r.clone())),
            SessionStatus::Suspended(r) => ("suspended", Some(r.clone())),
        };
        tracing::info!(target: "fencing", "session {}: {state}{}", self.session_id, reason.as_deref().map_or(String::new(), |r| format!(" ({r})")));
        let session_time_s = self.session_time_s();
        self.options.live.update(|v| {
            v.state = state.into();
            v.reason = reason;
            v.awaiting = None;
            v.session_time_s = session_time_s;
            if state == "completed" {
                v.step = None;
            }
        });
        let games_completed: u32 = self
            .store
            .connection()
            .query_row("SELECT COUNT(*) FROM games WHERE session_id = ?1 AND status = 'completed' AND repeated_reason IS NULL", [self.session_id], |r| r.get(0))
            .map_err(|source| StoreError::Sqlite { path: self.store.path().to_owned(), context: "count games".into(), source })?;
        Ok(SessionReport {
            session_id: self.session_id,
            participant: self.participant.to_string(),
            protocol: self.protocol_name.clone(),
            seed: self.seed,
            counterbalancing: self.plan.counterbalancing.name().into(),
            section_order: self.plan.policy_order(),
            resumed: self.resumed,
            interrupted_games: self.interrupted_games.clone(),
            games_completed_this_run: self.games_completed_this_run,
            games_completed,
            status,
            db_path: self.store.path().to_owned(),
            session_time_s: self.session_time_s(),
        })
    }

    /// UTC seconds at session time 0 (of the whole session, across restarts).
    fn session_start_unix_s(&self) -> f64 {
        self.options.clock.unix_now_s() - self.session_time_s()
    }

    /// A step that lets time pass (a baseline, the familiarisation, a break): its heart-rate
    /// samples, the baseline it sets (`summary` says which, from the samples, with the step's
    /// detail line) and its done mark are committed in ONE transaction, so a crash either keeps
    /// all of it or none (a restart runs the step again and stores its samples once).
    fn timed_step(
        &mut self,
        key: &str,
        duration_s: f64,
        activity: Activity<'_>,
        summary: impl FnOnce(&[HeartRateSample]) -> (Option<Baseline>, String),
    ) -> Result<(), SessionError> {
        let start = self.session_time_s();
        // The step's time passes first: a live sensor's samples of the stretch have arrived
        // only when it is over (the simulated one computes them either way).
        self.options.clock.wait_s(duration_s);
        let samples = self.options.heart_rate.collect(start, duration_s, activity);
        let (baseline, detail) = summary(&samples);
        let source = self.options.heart_rate.name().to_owned();
        let hr = HeartRateContext {
            session_id: self.session_id,
            game_id: None,
            phase: activity.phase_name(),
            step_key: key,
            source: &source,
            session_start_unix_s: self.session_start_unix_s(),
        };
        let detail = format!("{key} {detail}").trim().to_owned();
        let now = self.now();
        let session_time_s = self.session_time_s();
        self.store.commit_timed_step(&hr, &samples, baseline, &now, session_time_s, &detail)?;
        self.options.live.event(format!("{session_time_s:.1} s step_done {detail}").trim().to_owned());
        self.done.insert(key.to_owned());
        let last = samples.last().and_then(|s| s.rate_bpm);
        self.options.live.update(|v| {
            v.heart_rate_bpm = last;
            v.session_time_s = session_time_s;
        });
        Ok(())
    }

    fn run_step(
        &mut self,
        step: &Step,
        player: &mut dyn GamePlayer,
    ) -> Result<Option<SessionStatus>, SessionError> {
        let key = step.key();
        match step {
            Step::BaselineSit { duration_s } | Step::BaselineWalk { duration_s } => {
                let walking = matches!(step, Step::BaselineWalk { .. });
                let activity = if walking { Activity::Walking } else { Activity::Sitting };
                self.timed_step(&key, *duration_s, activity, |samples| {
                    let rates: Vec<f64> = samples.iter().filter_map(|s| s.rate_bpm).map(f64::from).collect();
                    let mean = (!rates.is_empty()).then(|| rates.iter().sum::<f64>() / rates.len() as f64);
                    let detail = format!("mean {:.1} bpm over {} samples, {} dropouts", mean.unwrap_or(f64::NAN), rates.len(), samples.len() - rates.len());
                    (Some(Baseline { walking, mean_bpm: mean }), detail)
                })?;
            }
            Step::Familiarisation { duration_s } => {
                self.timed_step(&key, *duration_s, Activity::Familiarisation, |_| (None, String::new()))?;
            }
            Step::Break { duration_s, .. } => {
                self.timed_step(&key, *duration_s, Activity::Standing, |_| (None, String::new()))?;
            }
            Step::PracticeGame {
                number,
                policy,
                speed_scale,
            } => {
                let attacker = self.options.respondent.attacker(None, 0);
                let request = GameRequest {
                    policy: policy.clone(),
                    attacker,
                    seed: mix_seed(self.seed, 0x5052_4143 + u64::from(*number)),
                    speed_scale: *speed_scale,
                    record: false,
                    game_index: 0,
                };
                let played = player.play(&request).map_err(|source| SessionError::Game {
                    step: key.clone(),
                    source,
                })?;
                let start = self.session_time_s();
                let duration_s = played.summary.ticks as f64 * played.tick_s;
                // The sensor lives through the game; nothing of a practice game is recorded.
                let _ = self.options.heart_rate.collect(
                    start,
                    duration_s,
                    Activity::Playing {
                        frames: &played.frames,
                        tick_s: played.tick_s,
                    },
                );
                self.options.clock.game_played_s(duration_s);
                self.finish_step(&key, "practice game played, not recorded")?;
            }
            Step::Game {
                section,
                game,
                order_in_session,
                policy,
                speed_scale,
            } => {
                return self.run_game(
                    &key,
                    *section,
                    *game,
                    *order_in_session,
                    policy,
                    *speed_scale,
                    player,
                );
            }
            Step::Questionnaire {
                scope,
                kind,
                sections_played,
            } => {
                let q = kind.build(scope, sections_played);
                let section = scope.strip_prefix("section-").and_then(|n| n.parse().ok());
                if q.is_empty() {
                    self.finish_step(&key, "nothing to ask")?;
                    return Ok(None);
                }
                self.awaiting = Some((q.clone(), key.clone(), section));
                let qid = q.id.clone();
                self.options.live.update(|v| {
                    v.awaiting = Some(qid);
                    v.state = "awaiting_answers".into();
                });
                let history = self.history()?;
                loop {
                    let Some(form) = self.options.respondent.answer(&q, &history) else {
                        self.event(None, "awaiting_answers", &q.id)?;
                        // The wait may have ended because the experimenter aborted.
                        if let Some(stop) = self.handle_commands()? {
                            return Ok(Some(stop));
                        }
                        return Ok(Some(SessionStatus::Suspended(format!(
                            "awaiting answers to {}",
                            q.id
                        ))));
                    };
                    match self.submit_answers(&q.id, &form) {
                        Ok(()) => {
                            self.options.respondent.answers_stored(&q);
                            break;
                        }
                        Err(SessionError::Answers(errors)) => {
                            if !self.options.respondent.answers_refused(&q, &errors) {
                                return Err(SessionError::Answers(errors));
                            }
                        }
                        Err(other) => return Err(other),
                    }
                }
                self.options.live.update(|v| {
                    v.awaiting = None;
                    v.state = "running".into();
                });
            }
        }
        Ok(None)
    }

    fn finish_step(&mut self, key: &str, detail: &str) -> Result<(), SessionError> {
        let now = self.now();
        self.store.mark_step_done(self.session_id, key, &now)?;
        self.event(None, "step_done", format!("{key} {detail}").trim())?;
        self.done.insert(key.to_owned());
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn run_game(
        &mut self,
        key: &str,
        section: usize,
        game: u32,
        order_in_session: u32,
        policy: &str,
        speed_scale: f64,
        player: &mut dyn GamePlayer,
    ) -> Result<Option<SessionStatus>, SessionError> {
        let attempt = self.store.attempts(self.session_id, section, game)? + 1;
        let counted_attempt = self.store.counted_attempts(self.session_id, section, game)? + 1;
        let planned = self
            .plan
            .sections
            .iter()
            .find(|s| s.number == section)
            .cloned();
        let section_id = match planned {
            Some(s) => self.store.ensure_section(self.session_id, &s)?,
            None => {
                return Err(SessionError::Plan {
                    session_id: self.session_id,
                    reason: format!("step {key} names section {section}, which the plan lacks"),
                })
            }
        };
        let attacker = self
            .options
            .respondent
            .attacker(Some(section), order_in_session);
        let request = GameRequest {
            policy: policy.to_owned(),
            attacker: attacker.clone(),
            seed: mix_seed(
                self.seed,
                (u64::from(order_in_session) << 16) | u64::from(attempt),
            ),
            speed_scale,
            record: true,
            game_index: order_in_session,
        };
        let start_s = self.session_time_s();
        let now = self.now();
        let game_id = self.store.begin_game(&NewGame {
            session_id: self.session_id,
            section_id,
            section_number: section,
            game_number: game,
            order_in_session,
            attempt,
            policy,
            attacker: &attacker,
            seed: request.seed,
            speed_scale,
            started_at: &now,
            session_time_start_s: start_s,
        })?;
        let played = match player.play(&request) {
            Ok(p) => p,
            Err(e) => {
                let reason = format!("error: {e}");
                let now = self.now();
                self.store.connection().execute("UPDATE games SET status = 'aborted', abort_reason = ?2, ended_at = ?3 WHERE id = ?1", rusqlite::params![game_id, reason, now]).map_err(|source| StoreError::Sqlite { path: self.store.path().to_owned(), context: "abort game".into(), source })?;
                return Err(SessionError::Game {
                    step: key.to_owned(),
                    source: e,
                });
            }
        };
        let duration_s = played.summary.ticks as f64 * played.tick_s;
        let samples = self.options.heart_rate.collect(
            start_s,
            duration_s,
            Activity::Playing {
                frames: &played.frames,
                tick_s: played.tick_s,
            },
        );
        self.options.clock.game_played_s(duration_s);
        let peak = samples.iter().filter_map(|s| s.rate_bpm).max();
        let dropouts = samples.iter().filter(|s| s.dropout).count() as u32;
        let ended_at = self.now();
        let end_s = self.session_time_s();
        let source = self.options.heart_rate.name().to_owned();
        let result = GameResult {
            aborted_reason: played.abort_reason.as_deref(),
            ended_at: &ended_at,
            duration_s,
            summary: played.summary,
            ground_truth_agreement: played.ground_truth_agreement,
            safety_interventions: played.safety_interventions,
            late_ticks: played.lateness.late_ticks,
            max_lateness_s: played.lateness.max_lateness_s,
            mean_lateness_s: played.lateness.mean_lateness_s,
            peak_heart_rate_bpm: peak,
            heart_rate_dropouts: dropouts,
            step_key: key,
            session_time_end_s: end_s,
            attacker_record: played.attacker_record.as_deref(),
        };
        let hr = HeartRateContext {
            session_id: self.session_id,
            game_id: Some(game_id),
            phase: "game",
            step_key: key,
            source: &source,
            session_start_unix_s: self.session_start_unix_s(),
        };
        self.store
            .end_game(game_id, &result, &played.frames, &samples, &hr)?;
        let last_rate = samples.last().and_then(|s| s.rate_bpm);
        let score = played.summary.total;
        self.options.live.update(|v| {
            v.heart_rate_bpm = last_rate;
            v.last_game = Some((key.to_owned(), score));
            v.session_time_s = end_s;
        });
        match &played.abort_reason {
            None => {
                self.done.insert(key.to_owned());
                self.games_completed_this_run += 1;
                let completed = self.games_completed_this_run;
                self.options.live.update(|v| v.games_completed = completed);
                Ok(None)
            }
            Some(reason) if counted_attempt >= self.options.max_attempts_per_game => {
                let why = format!("{key} aborted {counted_attempt} times, last: {reason}");
                let now = self.now();
                self.event(Some(game_id), "session_aborted", &why)?;
                self.store
                    .finish_session(self.session_id, Some(&why), &now)?;
                Ok(Some(SessionStatus::Aborted(why)))
            }
            Some(_) => Ok(None),
        }
    }
}
