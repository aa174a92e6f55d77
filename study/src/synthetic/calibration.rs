//! Fitting the synthetic participant's heart and answers to the seed's published shares.
//!
//! How a synthetic person *plays* does not depend on its heart or its answers, so a study is
//! played once and then replayed cheaply for every candidate population:
//!
//! 1. **Record.** Each session of a synthetic study one runs with a [`RecordingHeartRate`] and a
//!    [`RecordingRespondent`]: every stretch the sensor was asked for (sitting, walking,
//!    standing, each game with its frames) and every questionnaire with the history it was
//!    answered on ([`SessionRecording`]).
//! 2. **Replay** ([`replay`]): a candidate participant's simulated sensor is fed the same
//!    stretches, the baselines and game peaks are taken as the session takes them, and the
//!    participant answers the same questionnaires on the same histories with the replayed peaks.
//! 3. **Score** ([`figures`], [`objective`]): the study's figures the report computes (the TAM
//!    distribution of Table 4.1, the heart-rate shares of section 4.4.1 and the four groups of
//!    Fig. 4.5b, the Copeland-rank correlation of difficulty and enjoyment) against the seed's
//!    ([`SEED_FIGURES`]), each miss in units of its tolerance.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use fencing_game::Frame;
use serde::{Deserialize, Serialize};

use super::{ParticipantTraits, SyntheticParticipant, TAM_ITEM_IDS};
use crate::heart_rate::{Activity, HeartRateSample, HeartRateSource, SimulatedHeartRate};
use crate::questionnaire::{AnswerErrors, FormAnswers, Questionnaire};
use crate::report::data::AnswerRec;
use crate::report::study_one::{section_ranks, HR_GROUPS};
use crate::session::respondent::{Respondent, SessionHistory};
use crate::store::{Store, StoreError};

/// One stretch the sensor was asked for.
#[derive(Debug, Clone)]
pub enum Stretch {
    /// Sitting, walking, standing or familiarisation (by [`Activity::phase_name`]).
    Still {
        /// Session time at the start, seconds.
        start_s: f64,
        /// Length, seconds.
        duration_s: f64,
        /// The phase name.
        phase: &'static str,
    },
    /// A game, with its frames.
    Playing {
        /// Session time at the start, seconds.
        start_s: f64,
        /// Length, seconds.
        duration_s: f64,
        /// The game's frames.
        frames: Arc<Vec<Frame>>,
        /// Tick length, seconds.
        tick_s: f64,
    },
}

/// A heart-rate source that records what it was asked for and passes it on.
pub struct RecordingHeartRate {
    inner: Box<dyn HeartRateSource>,
    stretches: Arc<Mutex<Vec<Stretch>>>,
}

impl RecordingHeartRate {
    /// Record what `inner` is asked for into `stretches`.
    pub fn new(inner: Box<dyn HeartRateSource>, stretches: Arc<Mutex<Vec<Stretch>>>) -> Self {
        Self { inner, stretches }
    }
}

impl HeartRateSource for RecordingHeartRate {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn collect(&mut self, start_s: f64, duration_s: f64, activity: Activity<'_>) -> Vec<HeartRateSample> {
        let stretch = match &activity {
            Activity::Playing { frames, tick_s } => Stretch::Playing { start_s, duration_s, frames: Arc::new(frames.to_vec()), tick_s: *tick_s },
            other => Stretch::Still { start_s, duration_s, phase: other.phase_name() },
        };
        if let Ok(mut s) = self.stretches.lock() {
            s.push(stretch);
        }
        self.inner.collect(start_s, duration_s, activity)
    }
}

/// A respondent that records every questionnaire it answers and the history it answered on.
pub struct RecordingRespondent {
    inner: Box<dyn Respondent>,
    asked: Arc<Mutex<Vec<(Questionnaire, SessionHistory)>>>,
}

impl RecordingRespondent {
    /// Record what `inner` is asked into `asked`.
    pub fn new(inner: Box<dyn Respondent>, asked: Arc<Mutex<Vec<(Questionnaire, SessionHistory)>>>) -> Self {
        Self { inner, asked }
    }
}

impl Respondent for RecordingRespondent {
    fn attacker(&mut self, section: Option<usize>, game_index: u32) -> String {
        self.inner.attacker(section, game_index)
    }
    fn answer(&mut self, q: &Questionnaire, history: &SessionHistory) -> Option<FormAnswers> {
        if let Ok(mut a) = self.asked.lock() {
            a.push((q.clone(), history.clone()));
        }
        self.inner.answer(q, history)
    }
    fn answers_stored(&mut self, q: &Questionnaire) {
        self.inner.answers_stored(q)
    }
    fn answers_refused(&mut self, q: &Questionnaire, errors: &AnswerErrors) -> bool {
        self.inner.answers_refused(q, errors)
    }
}

/// One synthetic session as recorded.
#[derive(Debug, Clone)]
pub struct SessionRecording {
    /// The participant's seed (the session's).
    pub seed: u64,
    /// Every stretch the sensor was asked for, in order.
    pub stretches: Vec<Stretch>,
    /// Every questionnaire, with the history it was answered on, in order.
    pub asked: Vec<(Questionnaire, SessionHistory)>,
    /// (section, session time at the start) of every game the session counts, in order
    /// ([`section_games`]): which stretches of play are section games and not practice, aborted
    /// or repeated ones.
    pub section_games: Vec<(usize, f64)>,
}

/// (section, session time at the start) of every game of `session_id` the session counts
/// (completed, not repeated), in order: what [`SessionRecording::section_games`] holds.
pub fn section_games(store: &Store, session_id: i64) -> Result<Vec<(usize, f64)>, StoreError> {
    let err = |source| StoreError::Sqlite { path: store.path().to_owned(), context: "read section games".into(), source };
    let mut stmt = store
        .connection()
        .prepare("SELECT section_number, session_time_start_s FROM games WHERE session_id = ?1 AND status = 'completed' AND repeated_reason IS NULL ORDER BY order_in_session, id")
        .map_err(err)?;
    let rows = stmt.query_map([session_id], |r| Ok((r.get::<_, i64>(0)? as usize, r.get::<_, f64>(1)?))).and_then(|r| r.collect()).map_err(err)?;
    Ok(rows)
}

/// A session replayed for one candidate participant.
#[derive(Debug, Clone)]
pub struct ReplayedSession {
    /// Resting baseline, bpm.
    pub resting_bpm: Option<f64>,
    /// Walking baseline, bpm.
    pub walking_bpm: Option<f64>,
    /// (section, peak bpm) of every section game, in order.
    pub game_peaks: Vec<(usize, Option<u16>)>,
    /// Every questionnaire's answers, as the store would keep them.
    pub answers: Vec<AnswerRec>,
    /// Questionnaires the participant did not answer, or answered invalidly, with the reason
    /// (the session would have refused them: a replay that has any is not the session's).
    pub refused: Vec<String>,
}

fn mean_rate(samples: &[HeartRateSample]) -> Option<f64> {
    let rates: Vec<f64> = samples.iter().filter_map(|s| s.rate_bpm).map(f64::from).collect();
    (!rates.is_empty()).then(|| rates.iter().sum::<f64>() / rates.len() as f64)
}

/// Replay `recording` for the participant `traits`.
pub fn replay(recording: &SessionRecording, traits: &ParticipantTraits) -> ReplayedSession {
    let mut sensor = SimulatedHeartRate::new(traits.heart_rate);
    let (mut resting_bpm, mut walking_bpm) = (None, None);
    let mut game_peaks = Vec::new();
    for s in &recording.stretches {
        match s {
            Stretch::Still { start_s, duration_s, phase } => {
                let activity = match *phase {
                    "baseline_sit" => Activity::Sitting,
                    "baseline_walk" => Activity::Walking,
                    "familiarisation" => Activity::Familiarisation,
                    _ => Activity::Standing,
                };
                let samples = sensor.collect(*start_s, *duration_s, activity);
                match *phase {
                    "baseline_sit" => resting_bpm = mean_rate(&samples),
                    "baseline_walk" => walking_bpm = mean_rate(&samples),
                    _ => {}
                }
            }
            Stretch::Playing { start_s, duration_s, frames, tick_s } => {
                let samples = sensor.collect(*start_s, *duration_s, Activity::Playing { frames, tick_s: *tick_s });
                // A section game is known by its start (the session stores the same time); a
                // practice, aborted or repeated game moves the heart but is no data point.
                if let Some(&(section, _)) = recording.section_games.iter().find(|g| g.1 == *start_s) {
                    game_peaks.push((section, samples.iter().filter_map(|s| s.rate_bpm).max()));
                }
            }
        }
    }
    let mut participant = SyntheticParticipant::with_traits(*traits, &[]);
    let mut answers = Vec::new();
    let mut refused = Vec::new();
    for (q, h) in &recording.asked {
        // The history with the replayed heart: the peaks of the games played so far.
        let mut h = h.clone();
        h.walking_baseline_bpm = walking_bpm;
        let mut k = 0;
        for s in &mut h.sections {
            for p in &mut s.peak_heart_rates_bpm {
                *p = game_peaks.get(k).and_then(|g| g.1);
                k += 1;
            }
        }
        let Some(form) = participant.answer(q, &h) else {
            refused.push(format!("{}: no answers", q.id));
            continue;
        };
        let valid = match q.validate(&form) {
            Ok(v) => v,
            Err(e) => {
                refused.push(format!("{}: {e}", q.id));
                continue;
            }
        };
        let section_number = q.section_number().map(|n| n as i64);
        for row in valid.to_rows(q) {
            answers.push(AnswerRec {
                participant: recording.seed.to_string(),
                session_id: 0,
                section_number,
                section_policy: None,
                questionnaire: q.id.clone(),
                kind: q.kind.name().to_owned(),
                item: row.item,
                value_text: row.value_text,
                value_number: row.value_number,
            });
        }
    }
    ReplayedSession { resting_bpm, walking_bpm, game_peaks, answers, refused }
}

/// The study figures the fit compares with the seed's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParticipantFigures {
    /// Share of each Likert point (1–5) for each TAM item, [`TAM_ITEM_IDS`] order (Table 4.1).
    pub tam_shares: [[f64; 5]; 7],
    /// Share of games whose peak exceeded the resting baseline (seed: "over 99 %").
    pub share_above_resting: f64,
    /// Share of games whose peak exceeded the walking baseline (seed: 92.6 %).
    pub share_above_walking: f64,
    /// Share of games whose peak was at least 1.2× the walking baseline (seed: 29 %).
    pub share_20pct_above_walking: f64,
    /// The highest peak's excess over the walking baseline (seed: 0.58).
    pub max_excess_over_walking: f64,
    /// Share of sections in each heart-rate group of Fig. 4.5b (low, medium, high, ultra-high).
    pub group_shares: [f64; 4],
    /// Pearson correlation of the Copeland ranks of difficulty and enjoyment, pooled over
    /// participants and sections (seed: 0.6).
    pub difficulty_enjoyment_r: f64,
}

/// Table 4.1 of the seed: shares of Likert points 1–5, item by item ([`TAM_ITEM_IDS`] order).
pub const TABLE_4_1: [[f64; 5]; 7] = [
    [0.0, 0.0625, 0.25, 0.375, 0.3125],
    [0.0, 0.1875, 0.1875, 0.625, 0.0],
    [0.0, 0.0625, 0.375, 0.25, 0.3125],
    [0.0, 0.1874, 0.1875, 0.25, 0.375],
    [0.0, 0.0625, 0.0625, 0.3125, 0.5625],
    [0.0, 0.0625, 0.125, 0.3125, 0.5],
    [0.0625, 0.0625, 0.3125, 0.1875, 0.375],
];

/// The seed's figures (section 4.4.1, Table 4.1); the group shares are not published, only
/// that all four groups were filled (Fig. 4.5b), so the fit asks each for at least
/// [`MIN_GROUP_SHARE`].
pub const SEED_FIGURES: ParticipantFigures = ParticipantFigures {
    tam_shares: TABLE_4_1,
    share_above_resting: 0.99,
    share_above_walking: 0.926,
    share_20pct_above_walking: 0.29,
    max_excess_over_walking: 0.58,
    group_shares: [f64::NAN; 4],
    difficulty_enjoyment_r: 0.6,
};

/// The least share of sections each heart-rate group must hold.
pub const MIN_GROUP_SHARE: f64 = 0.05;

/// Tolerances, in the figures' units: one participant of the seed's sixteen is 6.25 % of a TAM
/// item; the shares of games are of 320 games; the correlation's is about its standard error
/// over 64 pooled ranks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tolerances {
    /// Per TAM share.
    pub tam_share: f64,
    /// Per share of games.
    pub game_share: f64,
    /// Of the highest excess.
    pub max_excess: f64,
    /// Of a group's shortfall below [`MIN_GROUP_SHARE`].
    pub group_share: f64,
    /// Of the correlation.
    pub r: f64,
}

/// The tolerances the fit uses.
pub const TOLERANCES: Tolerances = Tolerances { tam_share: 0.0625, game_share: 0.03, max_excess: 0.08, group_share: 0.03, r: 0.1 };

/// The figures of a replayed study.
pub fn figures(sessions: &[ReplayedSession]) -> ParticipantFigures {
    let mut tam_counts = [[0usize; 5]; 7];
    for s in sessions {
        for a in s.answers.iter().filter(|a| a.kind == "tam") {
            if let (Some(i), Some(v)) = (TAM_ITEM_IDS.iter().position(|id| *id == a.item), a.value_number) {
                if (1.0..=5.0).contains(&v) {
                    tam_counts[i][v as usize - 1] += 1;
                }
            }
        }
    }
    let mut tam_shares = [[f64::NAN; 5]; 7];
    for (shares, counts) in tam_shares.iter_mut().zip(&tam_counts) {
        let n: usize = counts.iter().sum();
        if n > 0 {
            for (s, c) in shares.iter_mut().zip(counts) {
                *s = *c as f64 / n as f64;
            }
        }
    }
    let (mut games, mut above_rest, mut above_walk, mut above20) = (0usize, 0usize, 0usize, 0usize);
    let mut max_excess = f64::NAN;
    let mut groups = [0usize; 4];
    let (mut e_all, mut d_all) = (Vec::new(), Vec::new());
    for s in sessions {
        let (Some(rest), Some(walk)) = (s.resting_bpm, s.walking_bpm) else { continue };
        let mut per_section: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
        for &(section, peak) in &s.game_peaks {
            let Some(peak) = peak else { continue };
            let peak = f64::from(peak);
            games += 1;
            above_rest += usize::from(peak > rest);
            let ratio = peak / walk;
            above_walk += usize::from(ratio > 1.0);
            above20 += usize::from(ratio >= 1.2);
            max_excess = if max_excess.is_nan() { ratio - 1.0 } else { max_excess.max(ratio - 1.0) };
            per_section.entry(section).or_default().push(peak);
        }
        for peaks in per_section.values() {
            let level = peaks.iter().sum::<f64>() / peaks.len() as f64 / walk;
            groups[HR_GROUPS.iter().position(|(_, bound)| level <= *bound).unwrap_or(3)] += 1;
        }
        let answers: Vec<&AnswerRec> = s.answers.iter().collect();
        let sections: Vec<i64> = per_section.keys().map(|&k| k as i64).collect();
        if let (Some(e), Some(d)) = (section_ranks(&answers, &sections, "enjoyment"), section_ranks(&answers, &sections, "difficulty")) {
            for k in &sections {
                e_all.push(e[k]);
                d_all.push(d[k]);
            }
        }
    }
    let share = |n: usize, d: usize| if d == 0 { f64::NAN } else { n as f64 / d as f64 };
    let sections: usize = groups.iter().sum();
    ParticipantFigures {
        tam_shares,
        share_above_resting: share(above_rest, games),
        share_above_walking: share(above_walk, games),
        share_20pct_above_walking: share(above20, games),
        max_excess_over_walking: max_excess,
        group_shares: groups.map(|g| share(g, sections)),
        difficulty_enjoyment_r: crate::stats::pearson(&d_all, &e_all).map_or(f64::NAN, |p| p.r),
    }
}

/// Squared misses against the seed, each in units of its tolerance, by name (an undefined
/// figure misses by 10 tolerances).
pub fn misses(f: &ParticipantFigures, t: &Tolerances) -> Vec<(String, f64)> {
    let z = |x: f64, target: f64, tol: f64| if x.is_finite() { ((x - target) / tol).powi(2) } else { 100.0 };
    let mut out = Vec::new();
    for (i, id) in TAM_ITEM_IDS.iter().enumerate() {
        // One term per item: the mean squared miss over its five shares.
        let m = (0..5).map(|k| z(f.tam_shares[i][k], TABLE_4_1[i][k], t.tam_share)).sum::<f64>() / 5.0;
        out.push(((*id).to_owned(), m));
    }
    out.push(("share_above_resting".into(), z(f.share_above_resting, SEED_FIGURES.share_above_resting, t.game_share)));
    out.push(("share_above_walking".into(), z(f.share_above_walking, SEED_FIGURES.share_above_walking, t.game_share)));
    out.push(("share_20pct_above_walking".into(), z(f.share_20pct_above_walking, SEED_FIGURES.share_20pct_above_walking, t.game_share)));
    out.push(("max_excess_over_walking".into(), z(f.max_excess_over_walking, SEED_FIGURES.max_excess_over_walking, t.max_excess)));
    for (g, (name, _)) in HR_GROUPS.iter().enumerate() {
        let s = f.group_shares[g];
        let shortfall = if s.is_finite() { (MIN_GROUP_SHARE - s).max(0.0) } else { 1.0 };
        out.push((format!("group {name}"), (shortfall / t.group_share).powi(2)));
    }
    out.push(("difficulty_enjoyment_r".into(), z(f.difficulty_enjoyment_r, SEED_FIGURES.difficulty_enjoyment_r, t.r)));
    out
}

/// The objective: the sum of [`misses`].
pub fn objective(f: &ParticipantFigures, t: &Tolerances) -> f64 {
    misses(f, t).iter().map(|(_, m)| m).sum()
}
