//! `fencing calibrate-participant`: fit the synthetic participant's heart and answers
//! ([`ParticipantPopulation`]) to the seed's published shares.
//!
//! **Played once.** A synthetic study one (the shipped protocol, the person model against the
//! shipped library, simulated clock and heart) is run through the real session runner, every
//! session recording what its heart-rate sensor was asked for and every questionnaire it
//! answered ([`fencing_study::synthetic::calibration`]); the sessions go to `study-one.sqlite` in
//! the run folder, a store `fencing report` reads. A second study one on other participants is
//! the held-out set, and a synthetic study two (heuristic against characterized-1) is recorded
//! for the prediction.
//!
//! **Replayed per candidate.** A candidate population's participants (the same seeds for every
//! candidate) get the recorded stretches and questionnaires replayed: milliseconds per study, so
//! CMA-ES can afford hundreds of generations. The objective is the sum of squared misses against
//! Table 4.1 and section 4.4.1 ([`fencing_study::synthetic::calibration::misses`]).
//!
//! **Fitted** ([`FIT_PARAMETERS`]): the heart's exertion and arousal (normal, clipped at 0), penalty bump and reactivity,
//! acceptance's spread, the seven TAM items' centres and spreads, challenge seeking (mean and spread)
//! and impression noise. **Fixed**: resting and walking baselines (literature), the challenge
//! scales, the progress and TAM-enjoyment weights, the equal band (ours; stated in the
//! population).
//!
//! **Prediction, not fitted:** the share of a synthetic study two calling characterized-1 the
//! more intelligent robot (seed: 70 %) depends on how the shipped library plays, not on anything
//! fitted here.
//!
//! Not resumable: the whole run takes minutes (the recording is most of it), and a rerun
//! replays the same seeds to the same result.

use std::path::Path;
use std::sync::{Arc, Mutex};

use fencing_policies::attackers::person::Dist;
use fencing_study::participant::ParticipantId;
use fencing_study::protocol::Protocol;
use fencing_study::report::bench::{study_one_protocol, STUDY_POLICIES};
use fencing_study::session::{run_session, ParticipantPopulation, ScriptedCommands, SessionOptions};
use fencing_study::store::Store;
use fencing_study::synthetic::calibration::{figures, misses, objective, replay, section_games, ParticipantFigures, RecordingHeartRate, RecordingRespondent, ReplayedSession, SessionRecording, SEED_FIGURES, TOLERANCES};
use serde::{Deserialize, Serialize};

use crate::cma_es::CmaEs;
use crate::game_loop::setup::SimulationSettings;
use crate::session::player::SimulatedGamePlayer;

/// One fitted number: its name and its bounds (the search runs on the unit cube mapped
/// linearly onto them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitParameter {
    /// What it sets.
    pub name: &'static str,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// The fitted numbers.
pub const FIT_PARAMETERS: [FitParameter; 25] = [
    FitParameter { name: "exertion_bpm_per_mps.mean", lo: -40.0, hi: 80.0 },
    FitParameter { name: "exertion_bpm_per_mps.sd", lo: 0.0, hi: 60.0 },
    FitParameter { name: "arousal_bpm.mean", lo: -20.0, hi: 40.0 },
    FitParameter { name: "arousal_bpm.sd", lo: 0.0, hi: 30.0 },
    FitParameter { name: "penalty_bump_bpm.centre", lo: 0.0, hi: 15.0 },
    FitParameter { name: "heart_reactivity.lo", lo: 0.0, hi: 1.0 },
    FitParameter { name: "heart_reactivity.span", lo: 0.0, hi: 3.0 },
    FitParameter { name: "acceptance.sd", lo: 0.0, hi: 1.5 },
    FitParameter { name: "tam_centre.pu", lo: 1.0, hi: 5.5 },
    FitParameter { name: "tam_centre.peou", lo: 1.0, hi: 5.5 },
    FitParameter { name: "tam_centre.att", lo: 1.0, hi: 5.5 },
    FitParameter { name: "tam_centre.itu", lo: 1.0, hi: 5.5 },
    FitParameter { name: "tam_centre.penj", lo: 1.0, hi: 5.5 },
    FitParameter { name: "tam_centre.de", lo: 1.0, hi: 5.5 },
    FitParameter { name: "tam_centre.ie", lo: 1.0, hi: 5.5 },
    FitParameter { name: "tam_noise_sd.pu", lo: 0.1, hi: 1.5 },
    FitParameter { name: "tam_noise_sd.peou", lo: 0.1, hi: 1.5 },
    FitParameter { name: "tam_noise_sd.att", lo: 0.1, hi: 1.5 },
    FitParameter { name: "tam_noise_sd.itu", lo: 0.1, hi: 1.5 },
    FitParameter { name: "tam_noise_sd.penj", lo: 0.1, hi: 1.5 },
    FitParameter { name: "tam_noise_sd.de", lo: 0.1, hi: 1.5 },
    FitParameter { name: "tam_noise_sd.ie", lo: 0.1, hi: 1.5 },
    FitParameter { name: "challenge_seeking.mean", lo: -1.0, hi: 3.0 },
    FitParameter { name: "challenge_seeking.sd", lo: 0.0, hi: 2.0 },
    // A floor: an impression without noise makes the correlation a brittle function of the
    // particular games the fit was played on (it fitted one study and missed the held-out one).
    FitParameter { name: "impression_noise_sd", lo: 0.2, hi: 2.0 },
];

/// Upper clips of the heart's per-person gains (a normal draw below 0 is clipped to 0: people
/// whose heart barely responds exist, the low group of Fig. 4.5b).
const EXERTION_MAX_BPM_PER_MPS: f32 = 200.0;
const AROUSAL_MAX_BPM: f32 = 60.0;

fn value(p: &FitParameter, u: f64) -> f64 {
    p.lo + (p.hi - p.lo) * u.clamp(0.0, 1.0)
}

/// The population at the unit-cube point `x`: `base` with the fitted numbers replaced.
pub fn population_at(base: &ParticipantPopulation, x: &[f64]) -> ParticipantPopulation {
    let v: Vec<f32> = FIT_PARAMETERS.iter().zip(x).map(|(p, &u)| value(p, u) as f32).collect();
    let mut p = *base;
    p.exertion_bpm_per_mps = Dist::Normal { mean: v[0], sd: v[1], lo: 0.0, hi: EXERTION_MAX_BPM_PER_MPS };
    p.arousal_bpm = Dist::Normal { mean: v[2], sd: v[3], lo: 0.0, hi: AROUSAL_MAX_BPM };
    p.penalty_bump_bpm = Dist::Uniform { lo: 0.5 * v[4], hi: 1.5 * v[4] };
    p.heart_reactivity = Dist::Uniform { lo: v[5], hi: v[5] + v[6] };
    p.acceptance = Dist::Normal { mean: 0.0, sd: v[7], lo: -2.0, hi: 2.0 };
    p.answers.tam_centre.copy_from_slice(&v[8..15]);
    p.answers.tam_noise_sd.copy_from_slice(&v[15..22]);
    p.challenge_seeking = Dist::Normal { mean: v[22], sd: v[23], lo: -2.0, hi: 3.0 };
    p.answers.impression_noise_sd = v[24];
    p
}

/// The unit-cube point of `p`'s fitted numbers (clamped into the bounds).
pub fn point_of(p: &ParticipantPopulation) -> Vec<f64> {
    let (blo, bhi) = p.penalty_bump_bpm.range();
    let sd = |d: &Dist| match *d {
        Dist::Normal { sd, .. } => sd,
        Dist::Uniform { lo, hi } => (hi - lo) / 12f32.sqrt(),
        Dist::Fixed { .. } => 0.0,
    };
    let mean = |d: &Dist| match *d {
        Dist::Normal { mean, .. } => mean,
        Dist::Uniform { lo, hi } => 0.5 * (lo + hi),
        Dist::Fixed { value } => value,
    };
    let (rlo, rhi) = p.heart_reactivity.range();
    let mut values = vec![mean(&p.exertion_bpm_per_mps), sd(&p.exertion_bpm_per_mps), mean(&p.arousal_bpm), sd(&p.arousal_bpm), 0.5 * (blo + bhi), rlo, rhi - rlo, sd(&p.acceptance)];
    values.extend_from_slice(&p.answers.tam_centre);
    values.extend_from_slice(&p.answers.tam_noise_sd);
    values.extend_from_slice(&[mean(&p.challenge_seeking), sd(&p.challenge_seeking), p.answers.impression_noise_sd]);
    FIT_PARAMETERS.iter().zip(values).map(|(q, v)| ((f64::from(v) - q.lo) / (q.hi - q.lo)).clamp(0.0, 1.0)).collect()
}

/// A run's configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParticipantCalibrationConfig {
    /// CMA-ES's seed.
    pub seed: u64,
    /// Participants of the fitted study one.
    pub fit_participants: u32,
    /// Participants of the held-out study one (the seed's study had 16).
    pub held_out_participants: u32,
    /// Participants of the study two of the prediction (the seed's had 10).
    pub study_two_participants: u32,
    /// CMA-ES generations.
    pub generations: u32,
    /// CMA-ES's initial step, unit-cube units.
    pub sigma: f64,
}

impl ParticipantCalibrationConfig {
    /// The full run: 64 + 16 + 10 participants, 150 generations.
    pub fn full(seed: u64) -> Self {
        Self { seed, fit_participants: 64, held_out_participants: 16, study_two_participants: 10, generations: 150, sigma: 0.2 }
    }

    /// What CI runs: 2 + 1 + 1 participants, 2 generations.
    pub fn smoke(seed: u64) -> Self {
        Self { seed, fit_participants: 2, held_out_participants: 1, study_two_participants: 1, generations: 2, sigma: 0.2 }
    }
}

/// What a run found.
#[derive(Debug, Clone, Serialize)]
pub struct ParticipantCalibrationReport {
    /// The configuration.
    pub config: ParticipantCalibrationConfig,
    /// The fitted numbers, by name.
    pub fitted: Vec<(String, f64)>,
    /// The seed's figures.
    pub seed_figures: ParticipantFigures,
    /// The starting population on the fitted study.
    pub start_fit: ParticipantFigures,
    /// The fitted population on the fitted study.
    pub fitted_fit: ParticipantFigures,
    /// The starting population on the held-out study.
    pub start_held_out: ParticipantFigures,
    /// The fitted population on the held-out study: what the README reports.
    pub fitted_held_out: ParticipantFigures,
    /// The held-out misses, by name, in squared tolerances.
    pub held_out_misses: Vec<(String, f64)>,
    /// Objectives: start and fitted on the fitted study, start and fitted held out.
    pub objectives: [f64; 4],
    /// Prediction: share of the synthetic study two's participants who called characterized-1
    /// the more intelligent robot (seed: 0.7), with the shares who called the heuristic so and
    /// who said "equally".
    pub study_two_intelligent_shares: StudyTwoChoice,
}

/// Shares of a study two's participants choosing each answer of short question 4.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StudyTwoChoice {
    /// Chose the RL policy (characterized-1).
    pub rl: f64,
    /// Chose the heuristic.
    pub heuristic: f64,
    /// Said "equally".
    pub equally: f64,
    /// Participants.
    pub n: usize,
}

/// A recorded session and the policies of its sections in the order played.
struct Recorded {
    recording: SessionRecording,
    section_order: Vec<String>,
}

/// Run `ids` through study sessions of `protocol` into `db`, recording each; two at a time.
fn record(protocol: &Protocol, ids: &[String], db: &Path, settings: &SimulationSettings, progress: &(dyn Fn(&str) + Sync)) -> Result<Vec<Recorded>, String> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Result<Recorded, String>)>> = Mutex::new(Vec::new());
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(ids.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(id) = ids.get(i) else { break };
                let result = (|| {
                    let participant = ParticipantId::parse(id).map_err(|e| e.to_string())?;
                    let mut store = Store::open(db).map_err(|e| e.to_string())?;
                    let mut options = SessionOptions::synthetic(protocol, &participant, None, ScriptedCommands::autostart());
                    let seed = fencing_study::session::default_seed(&participant, &protocol.name);
                    let stretches = Arc::new(Mutex::new(Vec::new()));
                    let asked = Arc::new(Mutex::new(Vec::new()));
                    options.heart_rate = Box::new(RecordingHeartRate::new(options.heart_rate, stretches.clone()));
                    options.respondent = Box::new(RecordingRespondent::new(options.respondent, asked.clone()));
                    let mut player = SimulatedGamePlayer::new(fencing_policies::Library::shipped(), *settings);
                    let report = run_session(protocol, &participant, &mut store, &mut player, options).map_err(|e| format!("{id}: {e}"))?;
                    if report.resumed {
                        return Err(format!("{id}: {} already holds this participant's session; calibrate into a fresh folder", db.display()));
                    }
                    let section_games = section_games(&store, report.session_id).map_err(|e| e.to_string())?;
                    let recording = SessionRecording { seed, stretches: take(&stretches)?, asked: take(&asked)?, section_games };
                    progress(&format!("{id}: {} sections recorded ({})", report.section_order.len(), report.section_order.join(", ")));
                    Ok(Recorded { recording, section_order: report.section_order })
                })();
                if let Ok(mut r) = results.lock() {
                    r.push((i, result));
                }
            });
        }
    });
    let mut results = results.into_inner().map_err(|_| "a recording thread panicked".to_owned())?;
    results.sort_by_key(|(i, _)| *i);
    results.into_iter().map(|(_, r)| r).collect()
}

/// What a recorder holds, taken out.
fn take<T>(m: &Arc<Mutex<Vec<T>>>) -> Result<Vec<T>, String> {
    m.lock().map(|mut v| std::mem::take(&mut *v)).map_err(|_| "a recording thread panicked".to_owned())
}

fn replay_all(recorded: &[Recorded], population: &ParticipantPopulation) -> Vec<ReplayedSession> {
    recorded.iter().map(|r| replay(&r.recording, &population.draw(r.recording.seed))).collect()
}

/// Short question 4's shares in a replayed study two. The answers are the replay's own, so one
/// that names no section played is a defect of the replay, and an error.
fn intelligent_shares(recorded: &[Recorded], replayed: &[ReplayedSession]) -> Result<StudyTwoChoice, String> {
    let (mut rl, mut heuristic, mut equally) = (0usize, 0usize, 0usize);
    for (r, s) in recorded.iter().zip(replayed) {
        let Some(choice) = s.answers.iter().find(|a| a.item == "sq4.choice") else { continue };
        if choice.value_text == "equally" {
            equally += 1;
            continue;
        }
        let policy = choice.value_text.strip_prefix("section-").and_then(|n| n.parse::<usize>().ok()).and_then(|n| r.section_order.get(n.wrapping_sub(1)));
        match policy.map(String::as_str) {
            Some("heuristic") => heuristic += 1,
            Some(_) => rl += 1,
            None => return Err(format!("participant seed {}: sq4.choice `{}` names no section played", r.recording.seed, choice.value_text)),
        }
    }
    let n = rl + heuristic + equally;
    let share = |k: usize| if n == 0 { f64::NAN } else { k as f64 / n as f64 };
    Ok(StudyTwoChoice { rl: share(rl), heuristic: share(heuristic), equally: share(equally), n })
}

/// Run the calibration in `out` (created; its stores must not exist yet), starting from `start`.
pub fn calibrate_participant(config: &ParticipantCalibrationConfig, start: &ParticipantPopulation, settings: &SimulationSettings, out: &Path, progress: &(dyn Fn(&str) + Sync)) -> Result<(ParticipantCalibrationReport, ParticipantPopulation), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    for name in ["study-one-fit.sqlite", "study-one-held-out.sqlite", "study-two.sqlite"] {
        let path = out.join(name);
        if path.exists() {
            return Err(format!("{}: an earlier run's store is there; calibrate into a fresh folder (the run takes minutes and a rerun gives the same result)", path.display()));
        }
    }
    let study_one = study_one_protocol();
    let study_two = Protocol::parse(include_str!("../../study/protocols/study-two.toml"), Path::new("study/protocols/study-two.toml"), &STUDY_POLICIES).map_err(|e| e.to_string())?;
    let ids = |prefix: &str, n: u32| (1..=n).map(|i| format!("{prefix}-{i:03}")).collect::<Vec<_>>();
    progress(&format!("recording a synthetic study one of {} participants (fit)", config.fit_participants));
    let fit = record(&study_one, &ids("FIT", config.fit_participants), &out.join("study-one-fit.sqlite"), settings, progress)?;
    progress(&format!("recording a synthetic study one of {} participants (held out)", config.held_out_participants));
    let held_out = record(&study_one, &ids("HLD", config.held_out_participants), &out.join("study-one-held-out.sqlite"), settings, progress)?;
    progress(&format!("recording a synthetic study two of {} participants (prediction)", config.study_two_participants));
    let two = record(&study_two, &ids("TWO", config.study_two_participants), &out.join("study-two.sqlite"), settings, progress)?;

    let score = |p: &ParticipantPopulation, r: &[Recorded]| {
        let f = figures(&replay_all(r, p));
        (objective(&f, &TOLERANCES), f)
    };
    // A replay must answer every questionnaire validly, as the session did.
    let start_replays = replay_all(&fit, start);
    for (r, s) in fit.iter().zip(&start_replays) {
        if let Some(why) = s.refused.first() {
            return Err(format!("participant seed {}: the replay's answers were refused: {why}", r.recording.seed));
        }
    }
    let start_fit = figures(&start_replays);
    let start_objective = objective(&start_fit, &TOLERANCES);
    let x0 = point_of(start);
    progress(&format!("start: objective {start_objective:.3}"));
    let lambda = 4 + (3.0 * (FIT_PARAMETERS.len() as f64).ln()).floor() as usize;
    let mut cma = CmaEs::new(&x0, config.sigma, lambda, config.seed);
    let (mut best_x, mut best) = (x0.clone(), start_objective);
    for g in 0..config.generations {
        let xs = cma.ask();
        // The candidates of a generation are independent: one thread per core.
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).max(1);
        let chunk = xs.len().div_ceil(threads).max(1);
        let values: Vec<f64> = std::thread::scope(|scope| {
            let handles: Vec<_> = xs.chunks(chunk).map(|part| scope.spawn(|| part.iter().map(|x| score(&population_at(start, x), &fit).0).collect::<Vec<f64>>())).collect();
            handles.into_iter().flat_map(|h| h.join().unwrap_or_else(|_| vec![f64::INFINITY; chunk])).collect()
        });
        for (x, v) in xs.iter().zip(&values) {
            if *v < best {
                best = *v;
                best_x = x.clone();
            }
        }
        cma.tell(&values);
        if g % 10 == 0 || g + 1 == config.generations {
            progress(&format!("generation {:>3}: best objective {best:.3} (sigma {:.3})", g + 1, cma.sigma()));
        }
    }
    let fitted = population_at(start, &best_x);
    fitted.validate().map_err(|e| e.to_string())?;
    let (fitted_objective, fitted_fit) = score(&fitted, &fit);
    let (start_held_objective, start_held_out) = score(start, &held_out);
    let (held_objective, fitted_held_out) = score(&fitted, &held_out);
    let study_two_intelligent_shares = intelligent_shares(&two, &replay_all(&two, &fitted))?;
    let report = ParticipantCalibrationReport {
        config: config.clone(),
        fitted: FIT_PARAMETERS.iter().zip(&best_x).map(|(p, &u)| (p.name.to_owned(), value(p, u))).collect(),
        seed_figures: SEED_FIGURES,
        start_fit,
        fitted_fit,
        start_held_out,
        fitted_held_out,
        held_out_misses: misses(&fitted_held_out, &TOLERANCES),
        objectives: [start_objective, fitted_objective, start_held_objective, held_objective],
        study_two_intelligent_shares,
    };
    Ok((report, fitted))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_cube_maps_onto_the_population_and_back() {
        let x: Vec<f64> = (0..FIT_PARAMETERS.len()).map(|i| (i as f64 * 0.37 + 0.1) % 1.0).collect();
        let p = population_at(&ParticipantPopulation::default(), &x);
        p.validate().expect("every point of the cube is a valid population");
        for (a, b) in x.iter().zip(point_of(&p)) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
    }
}
