//! The fit: θ_m and θ_c that make the simulated arm's bat follow each recording's command
//! sequence the way the recorded one did (seed 4.3.4: argmin Σ_t (s_r^t − s_s^t)², CMA-ES).
//!
//! A recording is replayed from its first row's measured joint state through the very
//! controller the runtime drives the arm with (`DefenderArm::tick_to_pose`), one command per
//! 10 ms step, and the simulated bat pose at the start of every later row is compared with the
//! recorded one. The error of a row is |Δp|² + (ρ·Δθ)², Δp the bat centre's position error,
//! Δθ the angle of the rotation between the two orientations, ρ = [`ORIENTATION_WEIGHT_M_PER_RAD`]
//! (an orientation error of 0.1 rad counts as much as 1 cm). The objective is its mean over
//! every row of every recording, in mm².
//!
//! The search runs in a unit cube, one coordinate per parameter mapped linearly (or in log
//! scale for the positive, scale-like ones) onto its bounds; a candidate outside the cube is
//! played at its projection into it and charged the squared distance. CMA-ES restarts with a
//! doubled population (IPOP) from the best point so far. A generation's candidates are played
//! on all cores; every evaluation goes to the run's record, so a killed fit resumes where it
//! stopped.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use fencing_game::Arena;
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::controller::ArmParams;
use super::recording::Recording;
use crate::cma_es::CmaEs;
use crate::controller::{ArmConfig, DefenderArm, LoopHealth, SafetyLimits};
use crate::game_loop::setup::derive_seed;
use crate::robot::{ArmModel, PlantKind, SimArm, ARM_DOF};
use crate::search_record::{Evaluated, SearchRecord};

/// ρ: metres of position error one radian of orientation error counts as.
pub const ORIENTATION_WEIGHT_M_PER_RAD: f64 = 0.1;
/// The charge per squared unit-cube distance outside the cube, mm².
const OUTSIDE_PENALTY_MM2: f64 = 1e3;
/// A replay that went non-finite or failed costs this, mm² (far above any real error).
const FAILED_COST_MM2: f64 = 1e9;

/// How far a simulated trajectory is from a recorded one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryError {
    /// RMS of the bat centre's position error, m.
    pub rms_position_m: f64,
    /// RMS of the orientation error's angle, rad.
    pub rms_orientation_rad: f64,
    /// The mean row error |Δp|² + (ρ·Δθ)², mm².
    pub cost_mm2: f64,
    /// Rows compared.
    pub rows: usize,
}

impl TrajectoryError {
    const FAILED: TrajectoryError = TrajectoryError { rms_position_m: f64::INFINITY, rms_orientation_rad: f64::INFINITY, cost_mm2: FAILED_COST_MM2, rows: 0 };
}

/// The simulated arm of a replay: `params` on `kind`, at `recording`'s first measured state.
fn arm_at(arena: &Arena, kind: PlantKind, params: &ArmParams, recording: &Recording) -> Result<DefenderArm<SimArm>, String> {
    let first = &recording.samples[0].joints;
    let model = ArmModel::from_arena(arena).map_err(|e| e.to_string())?;
    let mut sim = SimArm::with_params(kind, arena, params.plant_params(), &first.position_rad).map_err(|e| e.to_string())?;
    sim.set_joint_state(first);
    let limits = SafetyLimits::for_arena(arena, &model);
    Ok(DefenderArm::new(sim, model, limits, ArmConfig { gains: params.gains(), ..ArmConfig::default() }))
}

/// Replay `recording`'s commands on the simulated arm: the bat pose at the start of every row
/// (the first is the simulated arm's initial pose, the recorded joints' forward kinematics).
pub fn replay(arena: &Arena, kind: PlantKind, params: &ArmParams, recording: &Recording) -> Result<Vec<Isometry3<f64>>, String> {
    let mut arm = arm_at(arena, kind, params, recording)?;
    let mut poses = Vec::with_capacity(recording.samples.len());
    poses.push(arm.model().kinematics(&arm.joint_state().position_rad).bat_pose);
    for s in &recording.samples[..recording.samples.len() - 1] {
        arm.set_speed_scale(s.command.speed_scale);
        arm.tick_to_pose(Some(&s.command.pose), LoopHealth::default());
        poses.push(arm.model().kinematics(&arm.joint_state().position_rad).bat_pose);
    }
    Ok(poses)
}

/// The error of `simulated` (from [`replay`]) against `recording`, over every row but the first.
pub fn trajectory_error(recording: &Recording, simulated: &[Isometry3<f64>]) -> TrajectoryError {
    let (mut sp, mut sr) = (0.0, 0.0);
    let mut rows = 0usize;
    for (s, sim) in recording.samples.iter().zip(simulated).skip(1) {
        let dp = (sim.translation.vector - s.bat.translation.vector).norm_squared();
        let dr = sim.rotation.angle_to(&s.bat.rotation).powi(2);
        sp += dp;
        sr += dr;
        rows += 1;
    }
    if rows == 0 || !(sp.is_finite() && sr.is_finite()) {
        return TrajectoryError::FAILED;
    }
    let n = rows as f64;
    TrajectoryError {
        rms_position_m: (sp / n).sqrt(),
        rms_orientation_rad: (sr / n).sqrt(),
        cost_mm2: (sp + ORIENTATION_WEIGHT_M_PER_RAD.powi(2) * sr) / n * 1e6,
        rows,
    }
}

/// Replay and score one recording.
pub fn recording_error(arena: &Arena, kind: PlantKind, params: &ArmParams, recording: &Recording) -> TrajectoryError {
    match replay(arena, kind, params, recording) {
        Ok(sim) if sim.iter().all(|p| p.translation.vector.iter().chain(p.rotation.coords.iter()).all(|x| x.is_finite())) => {
            trajectory_error(recording, &sim)
        }
        _ => TrajectoryError::FAILED,
    }
}

/// The objective over a set of recordings: the mean row error over all their rows, mm².
pub fn objective(arena: &Arena, kind: PlantKind, params: &ArmParams, recordings: &[Recording]) -> f64 {
    let (mut sum, mut rows) = (0.0, 0usize);
    for r in recordings {
        let e = recording_error(arena, kind, params, r);
        if e.rows == 0 {
            return FAILED_COST_MM2;
        }
        sum += e.cost_mm2 * e.rows as f64;
        rows += e.rows;
    }
    if rows == 0 {
        FAILED_COST_MM2
    } else {
        sum / rows as f64
    }
}

/// One fitted parameter and its bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SysidParameter {
    /// The field it sets (`plant.damping_nms_per_rad[3]`, `controller.kp_linear_n_per_m`, …).
    pub name: String,
    /// Lower bound, in the field's unit.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Whether the cube maps to it in log scale.
    pub log: bool,
}

impl SysidParameter {
    fn value(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }

    fn coordinate(&self, v: f64) -> f64 {
        let u = if self.log { (v.max(self.lo).ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln()) } else { (v - self.lo) / (self.hi - self.lo) };
        u.clamp(0.0, 1.0)
    }
}

/// The fitted parameters, bounded around `nominal` (the runtime's defaults): each joint's
/// damping and armature within ×1/10…×10 of nominal (log scale), each joint's dry friction in
/// 0…2 N·m (shoulder and elbow) or 0…0.5 N·m (forearm and wrist), the counterbalance fraction
/// in 0.8…1.2, and the four task-space gains within ×1/4…×4 (log scale). 26 in all.
pub fn parameters(nominal: &ArmParams) -> Vec<SysidParameter> {
    let mut out = Vec::with_capacity(26);
    let p = &nominal.plant;
    for k in 0..ARM_DOF {
        let d = p.damping_nms_per_rad[k].max(1e-3);
        out.push(SysidParameter { name: format!("plant.damping_nms_per_rad[{k}]"), lo: d / 10.0, hi: d * 10.0, log: true });
    }
    for k in 0..ARM_DOF {
        let a = p.armature_kgm2[k].max(1e-4);
        out.push(SysidParameter { name: format!("plant.armature_kgm2[{k}]"), lo: a / 10.0, hi: a * 10.0, log: true });
    }
    for k in 0..ARM_DOF {
        out.push(SysidParameter { name: format!("plant.friction_nm[{k}]"), lo: 0.0, hi: if k < 4 { 2.0 } else { 0.5 }, log: false });
    }
    out.push(SysidParameter { name: "plant.counterbalance_fraction".into(), lo: 0.8, hi: 1.2, log: false });
    let c = &nominal.controller;
    for (name, v) in [
        ("controller.kp_linear_n_per_m", c.kp_linear_n_per_m),
        ("controller.kd_linear_ns_per_m", c.kd_linear_ns_per_m),
        ("controller.kp_angular_nm_per_rad", c.kp_angular_nm_per_rad),
        ("controller.kd_angular_nms_per_rad", c.kd_angular_nms_per_rad),
    ] {
        out.push(SysidParameter { name: name.into(), lo: v / 4.0, hi: v * 4.0, log: true });
    }
    out
}

/// The parameters at the cube point `x` (of [`parameters`]`(nominal)`).
pub fn params_at(nominal: &ArmParams, x: &[f64]) -> ArmParams {
    let ps = parameters(nominal);
    let v: Vec<f64> = ps.iter().zip(x).map(|(p, u)| p.value(*u)).collect();
    let mut out = *nominal;
    for k in 0..ARM_DOF {
        out.plant.damping_nms_per_rad[k] = v[k];
        out.plant.armature_kgm2[k] = v[ARM_DOF + k];
        out.plant.friction_nm[k] = v[2 * ARM_DOF + k];
    }
    out.plant.counterbalance_fraction = v[21];
    out.controller.kp_linear_n_per_m = v[22];
    out.controller.kd_linear_ns_per_m = v[23];
    out.controller.kp_angular_nm_per_rad = v[24];
    out.controller.kd_angular_nms_per_rad = v[25];
    out
}

/// The cube point of `params` (clamped into the bounds around `nominal`).
pub fn point_of(nominal: &ArmParams, params: &ArmParams) -> Vec<f64> {
    let p = &params.plant;
    let c = &params.controller;
    let values: Vec<f64> = p
        .damping_nms_per_rad
        .iter()
        .chain(&p.armature_kgm2)
        .chain(&p.friction_nm)
        .copied()
        .chain([p.counterbalance_fraction, c.kp_linear_n_per_m, c.kd_linear_ns_per_m, c.kp_angular_nm_per_rad, c.kd_angular_nms_per_rad])
        .collect();
    parameters(nominal).iter().zip(values).map(|(p, v)| p.coordinate(v)).collect()
}

/// The values of `params`, in the order of [`parameters`].
pub fn values_of(nominal: &ArmParams, params: &ArmParams) -> Vec<f64> {
    let ps = parameters(nominal);
    ps.iter().zip(point_of(nominal, params)).map(|(p, u)| p.value(u)).collect()
}

/// A group of fitted parameters: a fit frees some groups and holds the others at the start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum ParameterGroup {
    /// The seven joint dampings.
    Damping,
    /// The seven armatures.
    Armature,
    /// The seven dry frictions.
    Friction,
    /// The counterbalance fraction.
    Counterbalance,
    /// The four task-space gains of the controller (θ_c).
    Gains,
}

impl ParameterGroup {
    /// Every group: θ_m and θ_c.
    pub const ALL: [ParameterGroup; 5] = [Self::Damping, Self::Armature, Self::Friction, Self::Counterbalance, Self::Gains];

    /// The indices of its parameters in [`parameters`].
    fn indices(self) -> std::ops::Range<usize> {
        match self {
            Self::Damping => 0..ARM_DOF,
            Self::Armature => ARM_DOF..2 * ARM_DOF,
            Self::Friction => 2 * ARM_DOF..3 * ARM_DOF,
            Self::Counterbalance => 21..22,
            Self::Gains => 22..26,
        }
    }
}

/// The indices of `groups`' parameters, in order.
pub fn free_indices(groups: &[ParameterGroup]) -> Vec<usize> {
    let mut out: Vec<usize> = groups.iter().flat_map(|g| g.indices()).collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// A fit's configuration (its folder refuses another).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitConfig {
    /// CMA-ES's seed.
    pub seed: u64,
    /// Generations per restart at most.
    pub generations: u32,
    /// Restarts after the first run (each with twice the population).
    pub restarts: u32,
    /// The first run's population (candidates per generation).
    pub candidates: u32,
    /// The first step size, in unit-cube units.
    pub sigma0: f64,
    /// A run stops early once its step size is below this.
    pub min_sigma: f64,
    /// The plant the fit simulates.
    pub plant: PlantKind,
    /// Where the search starts and what its bounds are centred on.
    pub start: ArmParams,
    /// The groups of parameters fitted; the others stay at the start's values.
    pub free: Vec<ParameterGroup>,
    /// The fitted recordings: file names and a fingerprint of their numbers.
    pub recordings: Vec<(String, String)>,
}

impl FitConfig {
    /// The full fit: 150 generations of 16, then one restart of 150 generations of 32.
    pub fn full(seed: u64, start: ArmParams, recordings: &[Recording]) -> Self {
        Self { seed, generations: 150, restarts: 1, candidates: 16, sigma0: 0.2, min_sigma: 1e-3, plant: PlantKind::Chain, start, free: ParameterGroup::ALL.to_vec(), recordings: fingerprints(recordings) }
    }

    /// The smoke preset CI runs: three generations of 6, no restart.
    pub fn smoke(seed: u64, start: ArmParams, recordings: &[Recording]) -> Self {
        Self { generations: 3, restarts: 0, candidates: 6, ..Self::full(seed, start, recordings) }
    }
}

/// The recordings' names and FNV-1a fingerprints of their numbers' bits.
pub fn fingerprints(recordings: &[Recording]) -> Vec<(String, String)> {
    recordings
        .iter()
        .map(|r| {
            let mut h: u64 = 0xcbf2_9ce4_8422_2325;
            let mut eat = |v: f64| {
                for b in v.to_bits().to_le_bytes() {
                    h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
                }
            };
            for s in &r.samples {
                let c = &s.command;
                for v in [c.time_s, c.speed_scale].iter().chain(c.pose.translation.vector.iter()).chain(c.pose.rotation.coords.iter()) {
                    eat(*v);
                }
                for v in s.joints.position_rad.iter().chain(&s.joints.velocity_radps).chain(s.bat.translation.vector.iter()).chain(s.bat.rotation.coords.iter()) {
                    eat(*v);
                }
            }
            let name = r.path.file_name().map_or_else(|| r.path.display().to_string(), |n| n.to_string_lossy().into_owned());
            (name, format!("{h:016x}"))
        })
        .collect()
}

/// One evaluated candidate (a line of `evaluations.jsonl`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitEvaluation {
    /// The candidate's index in the run.
    pub index: usize,
    /// The restart it belongs to (0: the first run).
    pub restart: u32,
    /// The generation within it.
    pub generation: u32,
    /// The point as CMA-ES proposed it: the free parameters' unit-cube coordinates.
    pub x: Vec<f64>,
    /// The objective (with the out-of-cube charge), mm².
    pub cost_mm2: f64,
}

impl Evaluated for FitEvaluation {
    fn point(&self) -> &[f64] {
        &self.x
    }
}

/// One recording's error before and after the fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingFit {
    /// Its file name.
    pub recording: String,
    /// With the start parameters.
    pub before: TrajectoryError,
    /// With the fitted parameters.
    pub after: TrajectoryError,
}

/// A fitted parameter's start and end.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedValue {
    /// The parameter and its bounds.
    pub parameter: SysidParameter,
    /// Where the fit started.
    pub start: f64,
    /// What it found.
    pub fitted: f64,
}

/// What a finished fit found.
#[derive(Debug, Clone, Serialize)]
pub struct FitReport {
    /// The configuration.
    pub config: FitConfig,
    /// Candidates evaluated in all (played or read back).
    pub evaluations: usize,
    /// Of them, read back from an earlier session's record.
    pub resumed: usize,
    /// The start's objective, mm².
    pub start_cost_mm2: f64,
    /// The best candidate.
    pub best: FitEvaluation,
    /// Every parameter's start and fitted value.
    pub values: Vec<FittedValue>,
    /// The fitted recordings' errors.
    pub fitted_recordings: Vec<RecordingFit>,
    /// The held-out recordings' errors (not seen by the search).
    pub held_out_recordings: Vec<RecordingFit>,
    /// The fitted parameters.
    pub fitted: ArmParams,
}

/// Progress of a fit.
#[derive(Debug, Clone, Copy)]
pub struct FitProgress {
    /// The restart.
    pub restart: u32,
    /// The generation within it.
    pub generation: u32,
    /// Candidates evaluated so far.
    pub evaluations: usize,
    /// Of them, read back.
    pub resumed: usize,
    /// The best objective so far, mm².
    pub best_cost_mm2: f64,
    /// CMA-ES's step size now.
    pub sigma: f64,
}

/// Evaluate `points` on all cores (results in the order given). A worker that panicked is an
/// error, never a candidate without a value.
fn evaluate_all(arena: &Arena, config: &FitConfig, recordings: &[Recording], points: &[Vec<f64>]) -> Result<Vec<f64>, String> {
    let full = |x: &[f64]| full_point(config, x);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(points.len()).max(1);
    let next = AtomicUsize::new(0);
    let mut out = vec![f64::NAN; points.len()];
    let results: Vec<std::thread::Result<Vec<(usize, f64)>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(x) = points.get(i) else { break };
                        let outside: f64 = x.iter().map(|u| (u - u.clamp(0.0, 1.0)).powi(2)).sum();
                        let cost = objective(arena, config.plant, &params_at(&config.start, &full(x)), recordings) + OUTSIDE_PENALTY_MM2 * outside;
                        mine.push((i, cost));
                    }
                    mine
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join()).collect()
    });
    for worker in results {
        let Ok(mine) = worker else {
            return Err("a replay worker panicked; no candidate of this generation was recorded".into());
        };
        for (i, c) in mine {
            out[i] = c;
        }
    }
    if out.iter().any(|c| c.is_nan()) {
        return Err("a candidate of this generation was not played; none of it was recorded".into());
    }
    Ok(out)
}

/// The whole unit-cube point of the free coordinates `x`: the held parameters at the start's.
pub fn full_point(config: &FitConfig, x: &[f64]) -> Vec<f64> {
    let mut point = point_of(&config.start, &config.start);
    for (i, u) in free_indices(&config.free).into_iter().zip(x) {
        point[i] = *u;
    }
    point
}

fn recording_fits(arena: &Arena, kind: PlantKind, before: &ArmParams, after: &ArmParams, recordings: &[Recording]) -> Vec<RecordingFit> {
    recordings
        .iter()
        .map(|r| RecordingFit {
            recording: r.path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            before: recording_error(arena, kind, before, r),
            after: recording_error(arena, kind, after, r),
        })
        .collect()
}

/// Run (or resume) a fit of `recordings` in the folder `dir`, scoring the result on `held_out`.
pub fn fit(
    arena: &Arena,
    config: &FitConfig,
    recordings: &[Recording],
    held_out: &[Recording],
    dir: &Path,
    mut progress: impl FnMut(FitProgress),
) -> Result<FitReport, String> {
    if recordings.is_empty() {
        return Err("a fit needs at least one recording".into());
    }
    if config.candidates < 2 || !(config.sigma0 > 0.0 && config.sigma0.is_finite()) {
        return Err(format!("a fit needs at least 2 candidates and a positive step size (got {} and {})", config.candidates, config.sigma0));
    }
    config.start.validate().map_err(|e| format!("the start parameters: {e}"))?;
    if fingerprints(recordings) != config.recordings {
        return Err("the configuration names other recordings than the ones given".into());
    }
    // The generation budget is not part of a run's identity: the same candidates come in the
    // same order however long it runs, so a fit can be stopped early or extended in its folder.
    let mut record: SearchRecord<FitEvaluation> = SearchRecord::open(dir, config, |c| FitConfig { generations: 0, restarts: 0, ..c.clone() })?;
    let free = free_indices(&config.free);
    if free.is_empty() {
        return Err("a fit needs at least one group of parameters to fit".into());
    }
    let start_full = point_of(&config.start, &config.start);
    let start_point: Vec<f64> = free.iter().map(|&i| start_full[i]).collect();
    let start_cost = objective(arena, config.plant, &config.start, recordings);
    let mut best = FitEvaluation { index: 0, restart: 0, generation: 0, x: start_point.clone(), cost_mm2: start_cost };
    let (mut index, mut resumed) = (0usize, 0usize);
    for restart in 0..=config.restarts {
        let lambda = (config.candidates as usize) << restart.min(8);
        let mut es = CmaEs::new(&best.x.iter().map(|u| u.clamp(0.0, 1.0)).collect::<Vec<_>>(), config.sigma0, lambda, derive_seed(config.seed, u64::from(restart)));
        for generation in 0..config.generations {
            let candidates = es.ask();
            let missing: Vec<Vec<f64>> = candidates.iter().filter(|x| record.get(x).is_none()).cloned().collect();
            let played = evaluate_all(arena, config, recordings, &missing)?;
            let mut fresh = missing.iter().zip(played);
            let mut values = Vec::with_capacity(candidates.len());
            for x in candidates {
                let e = match record.get(&x) {
                    Some(e) => {
                        resumed += 1;
                        e.clone()
                    }
                    None => {
                        let (_, cost) = fresh.next().ok_or("internal: a candidate was not played")?;
                        let e = FitEvaluation { index, restart, generation, x, cost_mm2: cost };
                        record.append(&e)?;
                        e
                    }
                };
                index += 1;
                if e.cost_mm2 < best.cost_mm2 {
                    best = e.clone();
                }
                values.push(e.cost_mm2);
            }
            es.tell(&values);
            progress(FitProgress { restart, generation, evaluations: index, resumed, best_cost_mm2: best.cost_mm2, sigma: es.sigma() });
            if es.sigma() < config.min_sigma {
                break;
            }
        }
    }
    let fitted = params_at(&config.start, &full_point(config, &best.x));
    let start_values = values_of(&config.start, &config.start);
    let fitted_values = values_of(&config.start, &fitted);
    let values = parameters(&config.start)
        .into_iter()
        .zip(start_values.into_iter().zip(fitted_values))
        .map(|(parameter, (start, fitted))| FittedValue { parameter, start, fitted })
        .collect();
    Ok(FitReport {
        config: config.clone(),
        evaluations: index,
        resumed,
        start_cost_mm2: start_cost,
        fitted_recordings: recording_fits(arena, config.plant, &config.start, &fitted, recordings),
        held_out_recordings: recording_fits(arena, config.plant, &config.start, &fitted, held_out),
        best,
        values,
        fitted,
    })
}
