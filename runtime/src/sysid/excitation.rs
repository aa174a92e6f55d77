//! Excitation sequences a lab can run on the real arm, and playing one through the controller.
//!
//! An excitation moves the desired bat pose around the home pose by sums of sines (several
//! frequencies per axis, so that the arm's response at each is in the data) and steps (held
//! offsets, so that the stiffness and the static loads are), faded in over the first second so
//! the arm starts from rest. Every command is kept inside the workspace box (shrunk by a
//! margin) and behind the safety line with both bat ends, and the sequence is played slowed
//! (its speed scale, default [`PRACTICE_SPEED_SCALE`]): the controller's own limits then hold
//! the arm to a fraction of its speed, and every other safety layer stays in force.

use fencing_game::Arena;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::recording::{measure, Command, RecordingWriter, Sample, STEP_S};
use crate::controller::arm::home_joint_angles;
use crate::controller::{ArmConfig, ArmMode, DefenderArm, LoopHealth, SafetyLimits, PRACTICE_SPEED_SCALE};
use crate::robot::{ArmHardware, ArmModel, ARM_DOF};

/// How an excitation is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExcitationConfig {
    /// Length, s.
    pub duration_s: f64,
    /// The seed of its sines and steps.
    pub seed: u64,
    /// The speed scale it is played at.
    pub speed_scale: f64,
    /// Largest sum of the sines' amplitudes per axis, m.
    pub amplitude_m: f64,
    /// The same for the rotation about each axis, rad.
    pub rotation_amplitude_rad: f64,
    /// Sines per axis.
    pub sines_per_axis: usize,
    /// Lowest and highest sine frequency, Hz.
    pub frequency_range_hz: (f64, f64),
    /// Seconds between steps.
    pub step_every_s: f64,
    /// Largest step offset per axis, m.
    pub step_m: f64,
    /// How far inside the workspace box and the safety line every command stays, m.
    pub margin_m: f64,
}

impl Default for ExcitationConfig {
    /// Ours: 10 s; 3 sines per axis between 0.2 and 1.5 Hz summing to at most 6 cm and 0.2 rad;
    /// a step of up to 4 cm every 2.5 s; 3 cm inside every bound; at the practice speed scale.
    fn default() -> Self {
        Self {
            duration_s: 10.0,
            seed: 1,
            speed_scale: PRACTICE_SPEED_SCALE,
            amplitude_m: 0.06,
            rotation_amplitude_rad: 0.2,
            sines_per_axis: 3,
            frequency_range_hz: (0.2, 1.5),
            step_every_s: 2.5,
            step_m: 0.04,
            margin_m: 0.03,
        }
    }
}

impl ExcitationConfig {
    fn validate(&self) -> Result<(), String> {
        let (lo, hi) = self.frequency_range_hz;
        let ok = self.duration_s.is_finite()
            && self.duration_s >= 2.0 * STEP_S
            && self.speed_scale > 0.0
            && self.speed_scale <= 1.0
            && self.amplitude_m.is_finite()
            && self.amplitude_m >= 0.0
            && self.rotation_amplitude_rad.is_finite()
            && self.rotation_amplitude_rad >= 0.0
            && lo > 0.0
            && hi >= lo
            && hi.is_finite()
            && self.step_every_s > 0.0
            && self.step_m.is_finite()
            && self.step_m >= 0.0
            && self.margin_m.is_finite()
            && self.margin_m >= 0.0;
        if ok {
            Ok(())
        } else {
            Err(format!("excitation settings out of range: {self:?}"))
        }
    }
}

/// The home bat pose of `arena` (where every excitation is centred and every recording starts).
pub fn home_pose(arena: &Arena) -> Result<(ArmModel, [f64; ARM_DOF], Isometry3<f64>), String> {
    let model = ArmModel::from_arena(arena).map_err(|e| e.to_string())?;
    let q = home_joint_angles(&model, arena, &ArmConfig::default()).map_err(|e| e.to_string())?;
    let pose = model.kinematics(&q).bat_pose;
    Ok((model, q, pose))
}

/// Draw an excitation for `arena`.
pub fn excitation(arena: &Arena, config: &ExcitationConfig) -> Result<Vec<Command>, String> {
    config.validate()?;
    let (model, _, home) = home_pose(arena)?;
    let limits = SafetyLimits::for_arena(arena, &model);
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let (f_lo, f_hi) = config.frequency_range_hz;
    // Six axes (x, y, z, then rotations about x, y, z), each a sum of sines (amplitude,
    // frequency, phase) whose amplitudes add up to at most the axis's bound.
    let mut sines = Vec::with_capacity(6);
    for axis in 0..6 {
        let bound = if axis < 3 { config.amplitude_m } else { config.rotation_amplitude_rad };
        let weights: Vec<f64> = (0..config.sines_per_axis).map(|_| rng.random_range(0.5..1.0)).collect();
        let total: f64 = weights.iter().sum::<f64>().max(f64::MIN_POSITIVE);
        let axis_sines: Vec<(f64, f64, f64)> = weights
            .iter()
            .map(|w| (bound * w / total, f_lo * (f_hi / f_lo).powf(rng.random_range(0.0..1.0)), rng.random_range(0.0..std::f64::consts::TAU)))
            .collect();
        sines.push(axis_sines);
    }
    let ticks = (config.duration_s / STEP_S).round() as usize;
    let half = 0.5 * model.bat.length_m as f64;
    let ws = &limits.workspace;
    let line = &limits.safety_line;
    let n = Vector3::new(line.normal.x as f64, line.normal.y as f64, line.normal.z as f64);
    let p0 = Vector3::new(line.point_m.x as f64, line.point_m.y as f64, line.point_m.z as f64);
    let step_ticks = ((config.step_every_s / STEP_S).round() as usize).max(1);
    let mut step = Vector3::zeros();
    let mut out = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let t = k as f64 * STEP_S;
        if k > 0 && k % step_ticks == 0 {
            step = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * config.step_m;
        }
        // Faded in over the first second (smoothstep), so the arm starts from rest.
        let s = (t / 1.0).min(1.0);
        let fade = s * s * (3.0 - 2.0 * s);
        let mut v = [0.0; 6];
        for (axis, axis_sines) in sines.iter().enumerate() {
            v[axis] = fade * axis_sines.iter().map(|(a, f, phi)| a * (std::f64::consts::TAU * f * t + phi).sin()).sum::<f64>();
        }
        let mut p = home.translation.vector + Vector3::new(v[0], v[1], v[2]) + fade * step;
        let m = config.margin_m;
        p.x = p.x.clamp(ws.min_m.x as f64 + m, ws.max_m.x as f64 - m);
        p.y = p.y.clamp(ws.min_m.y as f64 + m, ws.max_m.y as f64 - m);
        p.z = p.z.clamp(ws.min_m.z as f64 + m, ws.max_m.z as f64 - m);
        let rotation = UnitQuaternion::from_scaled_axis(Vector3::new(v[3], v[4], v[5])) * home.rotation;
        // Both bat ends behind the safety line by the controller's margin and ours.
        let excess = [half, -half]
            .iter()
            .map(|z| (p + rotation * Vector3::new(0.0, 0.0, *z) - p0).dot(&n) + limits.bat_radius_m + limits.safety_line_margin_m + m)
            .fold(f64::NEG_INFINITY, f64::max);
        if excess > 0.0 {
            p -= n * excess;
        }
        out.push(Command { time_s: t, speed_scale: config.speed_scale, pose: Isometry3::from_parts(Translation3::from(p), rotation) });
    }
    Ok(out)
}

/// Measurement noise added to a simulated recording (standard deviations; 0: none).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MeasurementNoise {
    /// On each joint angle, rad.
    pub joint_rad: f64,
    /// On each joint velocity, rad/s.
    pub joint_velocity_radps: f64,
    /// On each coordinate of the bat's position, m.
    pub bat_position_m: f64,
    /// On the bat's orientation (a random rotation vector's coordinates), rad.
    pub bat_rotation_rad: f64,
}

/// What playing a sequence did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlayReport {
    /// Steps played (= rows written).
    pub steps: usize,
    /// Ticks with any intervention of a safety layer (a clamp or a guard).
    pub intervened_ticks: usize,
    /// Largest tip speed, m/s.
    pub max_tip_speed_mps: f64,
}

/// Play `commands` through `arm` (real or simulated), writing a row per step: the command and
/// the measurements at the step's start, with `noise` added (seeded by `seed`). A hold (the
/// watchdog or a layer stopped the arm) or a hardware fault ends the play with an error: the
/// recording up to it is kept, and the error says where it stopped.
pub fn play<H: ArmHardware>(
    arm: &mut DefenderArm<H>,
    commands: &[Command],
    noise: &MeasurementNoise,
    seed: u64,
    writer: &mut RecordingWriter,
) -> Result<PlayReport, String> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draw = |sd: f64| if sd > 0.0 { Normal::new(0.0, sd).map_or(0.0, |d| d.sample(&mut rng)) } else { 0.0 };
    let mut report = PlayReport { steps: 0, intervened_ticks: 0, max_tip_speed_mps: 0.0 };
    for c in commands {
        let (mut joints, bat) = measure(arm);
        for k in 0..ARM_DOF {
            joints.position_rad[k] += draw(noise.joint_rad);
            joints.velocity_radps[k] += draw(noise.joint_velocity_radps);
        }
        let dp = Vector3::new(draw(noise.bat_position_m), draw(noise.bat_position_m), draw(noise.bat_position_m));
        let dr = Vector3::new(draw(noise.bat_rotation_rad), draw(noise.bat_rotation_rad), draw(noise.bat_rotation_rad));
        let bat = Isometry3::from_parts(Translation3::from(bat.translation.vector + dp), UnitQuaternion::from_scaled_axis(dr) * bat.rotation);
        writer.write(&Sample { command: *c, joints, bat })?;
        report.steps += 1;
        arm.set_speed_scale(c.speed_scale);
        let tick = arm.tick_to_pose(Some(&c.pose), LoopHealth::default());
        if let Some(fault) = arm.hardware().fault() {
            return Err(format!("the arm's hardware failed at t = {:.2} s ({fault}); the recording ends before it", c.time_s));
        }
        report.intervened_ticks += usize::from(tick.interventions.nonzero().next().is_some());
        report.max_tip_speed_mps = report.max_tip_speed_mps.max(tick.max_tip_speed_mps);
        if let ArmMode::Hold(reason) = tick.mode {
            return Err(format!("the arm stopped in the safe hold ({reason:?}) at t = {:.2} s; the recording ends there", c.time_s));
        }
    }
    Ok(report)
}
