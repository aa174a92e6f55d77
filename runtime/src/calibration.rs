//! The person model's calibration (`fencing calibrate-person`): the population's free
//! parameters fitted, by CMA-ES, so that a synthetic study two against the heuristic defender
//! scores as the seed's participants did.
//!
//! The search is [`crate::cma_es::CmaEs`].
//!
//! **What is fitted and what is not.** The literature figures of the population (reaction
//! times, Fitts' law, motor noise, the decision interval) stay where their sources put them; the
//! fit moves only the ranges the project had to guess ([`FIT_PARAMETERS`]: peak speed,
//! aggression, exploration, learning rate, the first planned hold, fatigue, how well the person
//! knows the target at the start, its patience for an opening). Each is a uniform range
//! `[lo, lo + span]` (fatigue: `[c/2, 3c/2]`; the first guess's sd and the patience: one value
//! each), and the search runs on a unit cube mapped linearly onto the bounds written beside
//! each parameter.
//!
//! **The targets** are study two's published figures against the heuristic ([`STUDY_TWO`]: 10
//! participants × 10 games, per-game mean 383.5, max 929, min −291, the score's regression on
//! games played, slope 30.0 and r = 0.56, and Fig. 4.5a's positive correlation of a
//! participant's score variance with their max score). The objective is the sum of squared
//! misses, each in units of the tolerance the issue set ([`Tolerances`]), and a study of the
//! same shape (persons × games) is simulated for every candidate, on the same seeds for every
//! candidate (common random numbers: candidates differ by their parameters, not their luck).
//!
//! **Held out.** The fitted population then plays a study on persons it was not fitted on (the
//! validation seed): those figures are what the README reports as the fit. What it predicts
//! against other defenders (study two's characterized policy 1: mean 349.1, slope 15.7) is a
//! prediction, reported beside the seed's figure and never fitted.
//!
//! **Resumable.** Every evaluation is appended (and synced) to `evaluations.jsonl` in the run
//! folder as it is made. CMA-ES is seeded and the study deterministic, so a rerun in the same
//! folder proposes the same candidates: those on record are read back instead of played, and
//! the search goes on from where it stopped (with more generations, or as many as were done to
//! write the results of a run cut short). A folder holding another configuration is refused.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use fencing_policies::attackers::person::Dist;
use fencing_policies::attackers::PersonPopulation;
use fencing_policies::library::PERSON;
use fencing_policies::Library;
use serde::{Deserialize, Serialize};

use crate::cma_es::CmaEs;
use crate::search_record::{Evaluated, SearchRecord};
use crate::game_loop::setup::{derive_seed, SimulationSettings};
use crate::simulate::{simulate, SimulateRequest};

/// A study's published figures for people against one defender.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StudyTargets {
    /// Per-game mean score.
    pub mean: f64,
    /// Highest game score.
    pub max: f64,
    /// Lowest game score.
    pub min: f64,
    /// Slope of the score's regression on the number of games played, points per game.
    pub slope: f64,
    /// Its correlation coefficient.
    pub r: f64,
}

/// Study two against the heuristic (section 4.4.2): 10 participants × 10 games.
pub const STUDY_TWO: StudyTargets = StudyTargets { mean: 383.5, max: 929.0, min: -291.0, slope: 30.0, r: 0.56 };

/// Study two against characterized policy 1 (section 4.4.2): a prediction's yardstick, never a
/// target (its max and min are the seed's too).
pub const STUDY_TWO_CHARACTERIZED_1: StudyTargets = StudyTargets { mean: 349.1, max: 744.0, min: -320.0, slope: 15.7, r: 0.34 };

/// The tolerances of the fit, and the acceptance bands of issue 15: mean 383.5 ± 80, max in
/// [700, 1150], min in [−450, −150], slope 30 ± 15 with r ≥ 0.3, a positive variance–max
/// correlation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tolerances {
    /// Mean, points.
    pub mean: f64,
    /// Max, points (half the band).
    pub max: f64,
    /// Min, points (half the band).
    pub min: f64,
    /// Slope, points per game.
    pub slope: f64,
    /// r (0.56 − 0.3).
    pub r: f64,
}

/// Issue 15's bands, as tolerances.
pub const TOLERANCES: Tolerances = Tolerances { mean: 80.0, max: 225.0, min: 150.0, slope: 15.0, r: 0.26 };

/// A study's figures: scores of `persons` persons × `games` games each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyStats {
    /// Persons.
    pub persons: usize,
    /// Games per person.
    pub games: usize,
    /// Per-game mean score.
    pub mean: f64,
    /// Highest game score.
    pub max: f64,
    /// Lowest game score.
    pub min: f64,
    /// Least-squares slope of score on games played (1..=games), over every game.
    pub slope: f64,
    /// Pearson's r of score and games played.
    pub r: f64,
    /// Pearson's r, across persons, of a person's score variance and their max score.
    pub variance_max_r: f64,
    /// The same with their mean score.
    pub variance_mean_r: f64,
    /// Mean score of each game number (1..=games), across persons.
    pub game_means: Vec<f64>,
    /// Every score, person by person.
    pub scores: Vec<Vec<i64>>,
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()) as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let ma = a.iter().sum::<f64>() / n;
    let mb = b.iter().sum::<f64>() / n;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// The figures of a study (`scores[p][g]`: person p's game g). Every person must have played
/// the same number of games, at least two.
pub fn study_stats(scores: &[Vec<i64>]) -> StudyStats {
    let persons = scores.len();
    let games = scores.first().map_or(0, Vec::len);
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for s in scores {
        for (g, &v) in s.iter().enumerate() {
            xs.push((g + 1) as f64);
            ys.push(v as f64);
        }
    }
    let n = ys.len().max(1) as f64;
    let mean = ys.iter().sum::<f64>() / n;
    let mx = xs.iter().sum::<f64>() / n;
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - mean)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    let person_mean = |s: &Vec<i64>| s.iter().sum::<i64>() as f64 / s.len().max(1) as f64;
    // The population variance of a person's games, as Fig. 4.5a plots a spread per participant.
    let variance: Vec<f64> = scores
        .iter()
        .map(|s| {
            let m = person_mean(s);
            s.iter().map(|&v| (v as f64 - m).powi(2)).sum::<f64>() / s.len().max(1) as f64
        })
        .collect();
    let maxes: Vec<f64> = scores.iter().map(|s| s.iter().copied().max().unwrap_or(0) as f64).collect();
    let means: Vec<f64> = scores.iter().map(person_mean).collect();
    let game_means = (0..games).map(|g| scores.iter().map(|s| s[g] as f64).sum::<f64>() / persons.max(1) as f64).collect();
    StudyStats {
        persons,
        games,
        mean,
        max: ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        min: ys.iter().copied().fold(f64::INFINITY, f64::min),
        slope: sxy / sxx,
        r: pearson(&xs, &ys),
        variance_max_r: pearson(&variance, &maxes),
        variance_mean_r: pearson(&variance, &means),
        game_means,
        scores: scores.to_vec(),
    }
}

impl StudyStats {
    /// The fit's objective: squared misses of the targets in units of the tolerances, and a
    /// variance–max correlation short of +0.3 counted in units of 0.3.
    pub fn objective(&self, t: &StudyTargets, tol: &Tolerances) -> f64 {
        let z = |v: f64, target: f64, tol: f64| if v.is_finite() { ((v - target) / tol).powi(2) } else { 100.0 };
        let vm = if self.variance_max_r.is_finite() { ((0.3 - self.variance_max_r).max(0.0) / 0.3).powi(2) } else { 1.0 };
        z(self.mean, t.mean, tol.mean) + z(self.max, t.max, tol.max) + z(self.min, t.min, tol.min) + z(self.slope, t.slope, tol.slope) + z(self.r, t.r, tol.r) + vm
    }

    /// Whether the study lands in issue 15's bands.
    pub fn within_bands(&self) -> bool {
        (self.mean - STUDY_TWO.mean).abs() <= TOLERANCES.mean
            && (700.0..=1150.0).contains(&self.max)
            && (-450.0..=-150.0).contains(&self.min)
            && (self.slope - STUDY_TWO.slope).abs() <= TOLERANCES.slope
            && self.r >= 0.3
            && self.variance_max_r > 0.0
    }
}

/// Seed stream of a study's persons: person p is seeded with derive_seed(seed, PERSONS + p).
pub const PERSONS_STREAM: u64 = 7000;

/// A synthetic study: `persons` persons drawn from `library`'s person population (person p from
/// the seed derive_seed(seed, PERSONS_STREAM + p)), each playing `games` games in a row against
/// `defender`, on every core. Returns the scores, person by person.
pub fn synthetic_study(library: &Library, settings: &SimulationSettings, defender: &str, persons: u32, games: u32, seed: u64) -> Result<Vec<Vec<i64>>, String> {
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).min(persons.max(1) as usize);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<Vec<i64>, String>>>> = Mutex::new(vec![None; persons as usize]);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let p = next.fetch_add(1, Ordering::Relaxed);
                if p >= persons as usize {
                    break;
                }
                let request = SimulateRequest {
                    defender: defender.to_owned(),
                    attacker: PERSON.to_owned(),
                    games,
                    seed: derive_seed(seed, PERSONS_STREAM + p as u64),
                    settings: *settings,
                    wav_dir: None,
                    rrd_dir: None,
                    viewer: None,
                };
                let r = simulate(&request, library, |_, _| {}).map(|report| report.games.iter().map(|g| i64::from(g.score.total)).collect()).map_err(|e| e.to_string());
                results.lock().unwrap_or_else(|e| e.into_inner())[p] = Some(r);
            });
        }
    });
    results.into_inner().unwrap_or_else(|e| e.into_inner()).into_iter().map(|r| r.unwrap_or_else(|| Err("a person's games did not run".into()))).collect()
}

/// One fitted parameter: its name (population field and bound) and its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FitParameter {
    /// `field.lo`, `field.span` or `field.centre`.
    pub name: &'static str,
    /// Lowest value.
    pub lo: f64,
    /// Highest value.
    pub hi: f64,
}

/// What the fit moves, in the order of the search vector. The bounds are ours: wide enough to
/// hold every plausible person, and human where a figure of people exists (a bat's peak speed
/// up to 5 m/s: see `HumanMotion`).
///
/// `belief_offset_sd_m.value` is how well a person knows the invisible target when the games
/// begin (the sd per axis of the first guess of its centre; fixed, not a range): the seed gives
/// its participants 5 minutes with the tones before the practice games and says nothing of what
/// they knew after. It is what there is to learn across games, so it bears on the learning
/// slope. (Tried once before, when the belief drifted toward the person whatever it learned,
/// the fit set it to 0; the belief now converges, `belief.rs`.)
///
/// `patience_scale.value` is the tempo: how long a person waits for an opening before striking
/// anyway, as a multiple of the tactics' own (guessed) patience. Traced against the heuristic
/// (`examples/person_trace.rs`), the persons of the previous fit spent 12.7 s of a 20 s game
/// waiting for an opening and entered the target about 4 times a game.
pub const FIT_PARAMETERS: [FitParameter; 13] = [
    FitParameter { name: "peak_speed_mps.lo", lo: 1.0, hi: 3.0 },
    FitParameter { name: "peak_speed_mps.span", lo: 0.0, hi: 2.0 },
    FitParameter { name: "aggression.lo", lo: 0.0, hi: 0.8 },
    FitParameter { name: "aggression.span", lo: 0.0, hi: 1.0 },
    FitParameter { name: "exploration.lo", lo: 0.0, hi: 0.5 },
    FitParameter { name: "exploration.span", lo: 0.0, hi: 0.5 },
    FitParameter { name: "learning_rate.lo", lo: 0.02, hi: 0.5 },
    FitParameter { name: "learning_rate.span", lo: 0.0, hi: 0.5 },
    FitParameter { name: "hold_prior_s.lo", lo: 0.1, hi: 2.0 },
    FitParameter { name: "hold_prior_s.span", lo: 0.0, hi: 1.5 },
    FitParameter { name: "fatigue_per_game.centre", lo: 0.0, hi: 0.03 },
    FitParameter { name: "belief_offset_sd_m.value", lo: 0.0, hi: 0.15 },
    FitParameter { name: "patience_scale.value", lo: 0.1, hi: 3.0 },
];

/// The parameter values at the unit-cube point `x` (clamped into the cube).
pub fn parameter_values(x: &[f64]) -> Vec<f64> {
    FIT_PARAMETERS.iter().zip(x).map(|(p, &u)| p.lo + (p.hi - p.lo) * u.clamp(0.0, 1.0)).collect()
}

/// The population at the unit-cube point `x`: `base` with the fitted ranges replaced.
pub fn population_at(base: &PersonPopulation, x: &[f64]) -> PersonPopulation {
    let v = parameter_values(x);
    let range = |lo: f64, span: f64, max: f64| Dist::Uniform { lo: lo as f32, hi: (lo + span).min(max) as f32 };
    let mut p = *base;
    p.peak_speed_mps = range(v[0], v[1], 10.0);
    p.aggression = range(v[2], v[3], 1.0);
    p.exploration = range(v[4], v[5], 1.0);
    p.learning_rate = range(v[6], v[7], 1.0);
    p.hold_prior_s = range(v[8], v[9], 3.0);
    p.fatigue_per_game = Dist::Uniform { lo: (0.5 * v[10]) as f32, hi: (1.5 * v[10]) as f32 };
    p.belief_offset_sd_m = Dist::Fixed { value: v[11] as f32 };
    p.patience_scale = Dist::Fixed { value: v[12] as f32 };
    p
}

/// The unit-cube point of `population`'s fitted ranges (where a uniform range is not, its range).
pub fn point_of(population: &PersonPopulation) -> Vec<f64> {
    let lo_span = |d: &Dist| {
        let (lo, hi) = d.range();
        (f64::from(lo), f64::from(hi - lo))
    };
    let (a, b) = lo_span(&population.peak_speed_mps);
    let (c, d) = lo_span(&population.aggression);
    let (e, f) = lo_span(&population.exploration);
    let (g, h) = lo_span(&population.learning_rate);
    let (i, j) = lo_span(&population.hold_prior_s);
    let (flo, fhi) = population.fatigue_per_game.range();
    let (blo, bhi) = population.belief_offset_sd_m.range();
    let (plo, phi) = population.patience_scale.range();
    let values = [a, b, c, d, e, f, g, h, i, j, f64::from(flo + fhi) / 2.0, f64::from(blo + bhi) / 2.0, f64::from(plo + phi) / 2.0];
    FIT_PARAMETERS.iter().zip(values).map(|(p, v)| ((v - p.lo) / (p.hi - p.lo)).clamp(0.0, 1.0)).collect()
}

/// A calibration run's configuration (its folder refuses another).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationConfig {
    /// The fit's seed: CMA-ES's and the fitted study's persons.
    pub seed: u64,
    /// The held-out study's seed.
    pub validation_seed: u64,
    /// Persons per study.
    pub persons: u32,
    /// Games per person.
    pub games: u32,
    /// CMA-ES generations.
    pub generations: u32,
    /// CMA-ES population size (candidates per generation).
    pub candidates: u32,
    /// CMA-ES's first step size, in unit-cube units.
    pub sigma0: f64,
    /// The defender fitted against.
    pub defender: String,
    /// The defender predicted against.
    pub predict_against: String,
    /// The arm's speed scale in every study (1: full speed, as the seed's studies played).
    pub speed_scale: f64,
}

impl CalibrationConfig {
    /// The full fit: study two's shape (10 × 10), 14 generations of 11 candidates.
    pub fn full(seed: u64) -> Self {
        Self { seed, validation_seed: seed.wrapping_add(1), persons: 10, games: 10, generations: 14, candidates: 11, sigma0: 0.25, defender: "heuristic".into(), predict_against: "characterized-1".into(), speed_scale: 1.0 }
    }

    /// The smoke preset CI runs: the whole pipeline on 2 persons × 2 games, one generation of 3.
    pub fn smoke(seed: u64) -> Self {
        Self { persons: 2, games: 2, generations: 1, candidates: 3, ..Self::full(seed) }
    }
}

/// One evaluated candidate (a line of `evaluations.jsonl`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The candidate's index in the run.
    pub index: usize,
    /// The CMA-ES generation.
    pub generation: u32,
    /// The unit-cube point (as CMA-ES proposed it; clamped when mapped).
    pub x: Vec<f64>,
    /// The objective (plus the out-of-cube penalty).
    pub objective: f64,
    /// The study it played.
    pub stats: StudyStats,
}

/// What a finished calibration found.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationReport {
    /// The configuration.
    pub config: CalibrationConfig,
    /// The fitted targets.
    pub targets: StudyTargets,
    /// The tolerances.
    pub tolerances: Tolerances,
    /// The parameters fitted, with their bounds.
    pub parameters: Vec<FitParameter>,
    /// Candidates evaluated in all (played or read back).
    pub evaluations: usize,
    /// Of them, read back from an earlier session's record.
    pub resumed: usize,
    /// The best candidate: its point, parameter values and study on the fit's seed.
    pub best: Evaluation,
    /// The fitted values, by parameter name.
    pub fitted_values: Vec<(String, f64)>,
    /// The starting population's study on the fit's seed (where the fit began).
    pub start: StudyStats,
    /// The fitted population on the held-out persons.
    pub validation: StudyStats,
    /// Whether the held-out study lands in issue 15's bands.
    pub validation_within_bands: bool,
    /// The fitted population against `predict_against`, held-out persons: a prediction.
    pub prediction: StudyStats,
    /// The seed's figures for that defender.
    pub prediction_seed_figures: StudyTargets,
    /// The fitted population.
    pub population: PersonPopulation,
}

impl Evaluated for Evaluation {
    fn point(&self) -> &[f64] {
        &self.x
    }
}

/// Progress of a calibration.
#[derive(Debug, Clone, Copy)]
pub enum Progress<'a> {
    /// A candidate evaluated (`resumed`: read back from the record).
    Evaluated { evaluation: &'a Evaluation, resumed: bool, best: f64 },
    /// A study of the report played (`what`: start, validation, prediction).
    Study { what: &'static str, stats: &'a StudyStats },
}

/// Run (or resume) a calibration in `dir`.
pub fn calibrate(config: &CalibrationConfig, library: &Library, settings: &SimulationSettings, dir: &Path, mut progress: impl FnMut(Progress<'_>)) -> Result<CalibrationReport, String> {
    if config.persons < 2 || config.games < 2 || config.candidates < 2 {
        return Err(format!("a calibration needs at least 2 persons, 2 games and 2 candidates (got {config:?})"));
    }
    if !(config.speed_scale.is_finite() && config.speed_scale > 0.0 && config.speed_scale <= 1.0) {
        return Err(format!("speed scale {}: must be in (0, 1]", config.speed_scale));
    }
    // The number of generations is not part of a run's identity: the search is the same
    // candidates in the same order however long it runs, so a run can be stopped early or
    // extended in its folder.
    let mut record: SearchRecord<Evaluation> = SearchRecord::open(dir, config, |c| CalibrationConfig { generations: 0, ..c.clone() })?;
    let mut scaled = *settings;
    scaled.speed_scale = config.speed_scale;
    let settings = &scaled;
    let base = *library.person_population();
    // The starting population is part of the run's identity: candidates are recorded by their
    // point in the fitted parameters' cube, and the parameters not fitted come from the start.
    let start_path = dir.join("start-population.json");
    let start_text = serde_json::to_string_pretty(&base).map_err(|e| e.to_string())?;
    match std::fs::read_to_string(&start_path) {
        Ok(found) if found.trim_end() != start_text => return Err(format!("{}: this folder holds a run from another starting population; use another folder", start_path.display())),
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => std::fs::write(&start_path, start_text + "\n").map_err(|e| format!("{}: {e}", start_path.display()))?,
        Err(e) => return Err(format!("{}: {e}", start_path.display())),
    }
    let start_point = point_of(&base);
    let study = |population: &PersonPopulation, defender: &str, seed: u64| {
        let lib = library.clone().with_person_population(*population);
        synthetic_study(&lib, settings, defender, config.persons, config.games, seed).map(|s| study_stats(&s))
    };

    // The start is candidate 0 (appended to the record like any other): a search that finds
    // nothing better returns the population it began from. (It used to return its best
    // candidate even when that fitted worse than the start, whose study was played only
    // afterwards, for the report.)
    let (start_eval, start_resumed) = match record.get(&start_point) {
        Some(e) => (e.clone(), true),
        None => {
            let stats = study(&base, &config.defender, config.seed)?;
            let objective = stats.objective(&STUDY_TWO, &TOLERANCES);
            let e = Evaluation { index: 0, generation: 0, x: start_point.clone(), objective, stats };
            record.append(&e)?;
            (e, false)
        }
    };
    progress(Progress::Evaluated { evaluation: &start_eval, resumed: start_resumed, best: start_eval.objective });
    let mut index = 1usize;
    let mut resumed = usize::from(start_resumed);
    let mut best_eval = start_eval.clone();
    let mut best_is_start = true;
    let mut es = CmaEs::new(&start_point, config.sigma0, config.candidates as usize, config.seed);
    for generation in 0..config.generations {
        let candidates = es.ask();
        let mut values = Vec::with_capacity(candidates.len());
        for x in candidates {
            let outside: f64 = x.iter().map(|u| (u - u.clamp(0.0, 1.0)).powi(2)).sum();
            let (evaluation, was_resumed) = match record.get(&x) {
                Some(e) => (e.clone(), true),
                None => {
                    let stats = study(&population_at(&base, &x), &config.defender, config.seed)?;
                    let objective = stats.objective(&STUDY_TWO, &TOLERANCES) + 10.0 * outside;
                    let e = Evaluation { index, generation, x, objective, stats };
                    record.append(&e)?;
                    (e, false)
                }
            };
            index += 1;
            resumed += usize::from(was_resumed);
            if evaluation.objective < best_eval.objective {
                best_eval = evaluation.clone();
                best_is_start = false;
            }
            progress(Progress::Evaluated { evaluation: &evaluation, resumed: was_resumed, best: best_eval.objective });
            values.push(evaluation.objective);
        }
        es.tell(&values);
    }
    let population = if best_is_start { base } else { population_at(&base, &best_eval.x) };
    let start = start_eval.stats;
    progress(Progress::Study { what: "start", stats: &start });
    let validation = study(&population, &config.defender, config.validation_seed)?;
    progress(Progress::Study { what: "validation", stats: &validation });
    let prediction = study(&population, &config.predict_against, config.validation_seed)?;
    progress(Progress::Study { what: "prediction", stats: &prediction });
    let values = parameter_values(&best_eval.x);
    Ok(CalibrationReport {
        config: config.clone(),
        targets: STUDY_TWO,
        tolerances: TOLERANCES,
        parameters: FIT_PARAMETERS.to_vec(),
        evaluations: index,
        resumed,
        fitted_values: FIT_PARAMETERS.iter().zip(values).map(|(p, v)| (p.name.to_owned(), v)).collect(),
        best: best_eval,
        start,
        validation_within_bands: validation.within_bands(),
        validation,
        prediction,
        prediction_seed_figures: STUDY_TWO_CHARACTERIZED_1,
        population,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A person of the shipped population who lures on every turn: games against the heuristic
    /// on the simulated arm, as one session.
    fn lurer_scores(games: u32, seed: u64) -> Vec<i64> {
        use crate::game_loop::setup::{simulated_game, SimulationSettings, SIMULATION_START_NS};
        use crate::game_loop::{play, BufferSink, SimulatedClock};
        use fencing_game::{Arena, Rules};
        use fencing_policies::attackers::person::Tactic;
        use fencing_policies::attackers::PersonModel;
        use fencing_policies::{Policy, Role};
        let arena = Arena::default();
        let settings = SimulationSettings::new(arena, Rules::default());
        let library = Library::shipped();
        let traits = library.person_population().draw(seed).devoted_to(Tactic::Lure);
        let mut attacker: Box<dyn Policy> = Box::new(PersonModel::with_traits(&arena, traits, settings.rules.tick_s as f32));
        let mut defender = library.instantiate("heuristic", Role::Defender, &arena, 0.01).expect("the heuristic");
        let mut scores = Vec::new();
        for g in 0..games {
            let mut game = simulated_game(&settings, defender, attacker, crate::game_loop::setup::derive_seed(seed, u64::from(g))).expect("a game");
            play(&mut game, &mut SimulatedClock::starting_at(SIMULATION_START_NS), &mut BufferSink::with_capacity(0));
            let (summary, d, a) = game.finish();
            scores.push(summary.score.total);
            defender = d;
            attacker = a.expect("a simulated game has an attacker");
        }
        scores
    }

    #[test]
    fn a_lure_pays_against_a_robot_that_follows_the_bait() {
        // The heuristic puts its bat between the target and the person's bat, and the arm is slow
        // to come back: a lure to one side leaves the far side open for a while. A person who
        // lures and then strikes only into what opened scores; one who struck past the robot's
        // bat it had just drawn over, whatever the clearance, was called off ticks into every
        // strike (the trace's five such persons scored −1.4 a game; 416.9 with the strike into
        // the opening).
        let scores: Vec<i64> = (1..=3).flat_map(|p| lurer_scores(4, 100 + p)).collect();
        let mean = scores.iter().sum::<i64>() as f64 / scores.len() as f64;
        println!("a lurer's scores: {scores:?}, mean {mean}");
        // Measured on these 12 games: 3.3 a game with the old strike, 272.9 with this one.
        assert!(mean > 150.0, "a lurer's mean score {mean} over {scores:?}");
    }

    #[test]
    fn study_figures_are_the_textbook_ones() {
        // Two persons, three games: scores rise by 10 a game for one, fall by 10 for the other.
        let s = study_stats(&[vec![0, 10, 20], vec![20, 10, 0]]);
        assert_eq!((s.mean, s.max, s.min), (10.0, 20.0, 0.0));
        assert!(s.slope.abs() < 1e-12 && s.r.abs() < 1e-12);
        let s = study_stats(&[vec![0, 10, 20], vec![10, 20, 30]]);
        assert!((s.slope - 10.0).abs() < 1e-12);
        // r of x = (1,2,3,1,2,3) and y = (0,10,20,10,20,30): Sxy = 40, Sxx = 4, Syy = 550, so
        // r = 40/√2200 (Python's statistics.correlation: 0.8528028654224418).
        assert!((s.r - 0.852_802_865_422_441_8).abs() < 1e-9, "{}", s.r);
        assert_eq!(s.game_means, vec![5.0, 15.0, 25.0]);
    }

    #[test]
    fn the_points_round_trip_through_a_population() {
        let x: Vec<f64> = (0..FIT_PARAMETERS.len()).map(|i| 0.05 + 0.9 * i as f64 / FIT_PARAMETERS.len() as f64).collect();
        let p = population_at(&PersonPopulation::default(), &x);
        p.validate().expect("every point of the cube is a valid population");
        let back = point_of(&p);
        for (a, b) in x.iter().zip(&back) {
            assert!((a - b).abs() < 1e-5, "{x:?} → {back:?}");
        }
    }

    #[test]
    fn the_objective_is_zero_on_the_targets_and_grows_off_them() {
        let mut s = study_stats(&[vec![0, 10], vec![5, 20]]);
        (s.mean, s.max, s.min, s.slope, s.r, s.variance_max_r) = (383.5, 929.0, -291.0, 30.0, 0.56, 0.5);
        assert!(s.objective(&STUDY_TWO, &TOLERANCES).abs() < 1e-12);
        s.mean += 80.0;
        assert!((s.objective(&STUDY_TWO, &TOLERANCES) - 1.0).abs() < 1e-12);
        s.variance_max_r = 0.0;
        assert!((s.objective(&STUDY_TWO, &TOLERANCES) - 2.0).abs() < 1e-12);
    }
}
