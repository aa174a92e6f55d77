//! The defender's arm under control: one 10 ms game tick of the act phase.
//!
//! A tick: the watchdog judges the action and the loop's health; a followed action becomes a
//! desired bat pose (offset from the measured pose, then the pose limits); then ten 1 ms
//! substeps each advance ruckig's reference, compute the Jacobian-transpose torques with
//! their guards and clip, write them to the hardware and step it. The same code drives the
//! simulated arm and would drive a real one ([`ArmHardware`]).

use std::time::Instant;

use fencing_game::{Arena, BatEnds, TipEnd, Vec3};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use serde::Serialize;

use super::action::{scale_action, ACTION_DIM};
use super::events::{Intervention, InterventionCounts, InterventionEvent, InterventionLog};
use super::law::{
    add_point_force, clip_torques, joint_velocity_guard, null_space_projection, pose_error, task_wrench, Gains,
    JointVector,
};
use super::limits::{SafetyLimits, MIN_SPEED_SCALE};
use super::trajectory::CartesianTrajectory;
use super::watchdog::{HoldReason, LoopHealth, Verdict, Watchdog};
use crate::robot::kinematics::to_pose3;
use crate::robot::plant::counterbalance_torque_nm;
use crate::robot::{ArmHardware, ArmKinematics, ArmModel, JointState, PlantKind, RobotError, SimArm, ARM_DOF};

/// Control substeps per 10 ms game tick.
pub const SUBSTEPS_PER_TICK: usize = 10;

/// Whether the arm follows actions or holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "mode", content = "reason")]
pub enum ArmMode {
    /// Following the policy's actions.
    Active,
    /// In the safe hold (gravity-compensated, damped), for this reason.
    Hold(HoldReason),
}

/// The controller's configuration besides the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmConfig {
    /// The law's gains.
    pub gains: Gains,
    /// Where the bat's centre rests at start, m. Default: 0.20 m in front of the target centre
    /// (toward the robot), the bat upright — a guard between the person and the target.
    pub home_bat_centre_m: Option<Vec3>,
    /// The counterbalance fraction the controller assumes the plant has (see `PlantParams`).
    pub counterbalance_fraction: f64,
}

impl Default for ArmConfig {
    fn default() -> Self {
        Self { gains: Gains::default(), home_bat_centre_m: None, counterbalance_fraction: 1.0 }
    }
}

/// Velocities of the bat, m/s and rad/s, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BatVelocity {
    /// Velocity of the tip.
    pub tip_mps: Vec3,
    /// Velocity of the grip end.
    pub grip_mps: Vec3,
    /// Angular velocity of the bat.
    pub angular_radps: Vec3,
}

/// Wall time of one tick's parts, nanoseconds, per substep.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct TickTiming {
    /// `ArmHardware::step` (the physics step for the simulated arm).
    pub physics_ns: [u32; SUBSTEPS_PER_TICK],
    /// The control law with its kinematics and guards.
    pub controller_ns: [u32; SUBSTEPS_PER_TICK],
    /// ruckig's update.
    pub ruckig_ns: [u32; SUBSTEPS_PER_TICK],
    /// The whole tick, including the watchdog and the desired-pose limits.
    pub total_ns: u64,
}

/// What one tick did and what the arm's state was, measured after every substep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TickReport {
    /// The tick's number (0-based).
    pub tick: u64,
    /// The mode at the end of the tick.
    pub mode: ArmMode,
    /// The interventions of this tick.
    pub interventions: InterventionCounts,
    /// The bat at the end of the tick (forward kinematics of the measured joints).
    pub bat: BatEnds,
    /// The bat's velocities at the end of the tick.
    pub bat_velocity: BatVelocity,
    /// Largest tip speed over the substeps, m/s.
    pub max_tip_speed_mps: f64,
    /// Largest tip speed over the substeps when a bat end was within the tip-speed zone, m/s.
    pub max_tip_speed_near_person_mps: f64,
    /// Largest |q̇ᵢ| / velocity limitᵢ over joints and substeps.
    pub max_joint_speed_ratio: f64,
    /// Largest |τᵢ| / torque limitᵢ of the written torques over joints and substeps.
    pub max_joint_torque_ratio: f64,
    /// Largest signed distance of the bat's surface past the safety line over the substeps, m
    /// (negative: behind the line).
    pub max_bat_past_line_m: f64,
    /// Whether every torque written to the hardware was finite.
    pub torques_finite: bool,
    /// Where the tick's time went.
    pub timing: TickTiming,
}

impl TickReport {
    /// This tick's interventions as event rows.
    pub fn events(&self) -> impl Iterator<Item = InterventionEvent> + '_ {
        self.interventions.nonzero().map(move |(kind, count)| InterventionEvent { tick: self.tick, kind, count })
    }
}

/// Why a [`DefenderArm`] could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmError {
    /// The robot model or plant.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The home pose is out of the arm's reach.
    #[error("the home bat pose {0:?} is out of the arm's reach")]
    HomeUnreachable(Vec3),
    /// An arm the arena cannot give (the attacker's arm with a bat unlike the robot's).
    #[error("{0}")]
    Config(String),
}

/// The defender's arm: hardware, model, limits, trajectory, law and watchdog.
pub struct DefenderArm<H: ArmHardware = SimArm> {
    hw: H,
    model: ArmModel,
    limits: SafetyLimits,
    config: ArmConfig,
    trajectory: CartesianTrajectory,
    watchdog: Watchdog,
    mode: ArmMode,
    speed_scale: f64,
    tick: u64,
    log: InterventionLog,
    pending: InterventionCounts,
    home_rotation: UnitQuaternion<f64>,
    posture_rad: [f64; ARM_DOF],
    tip_z_m: f64,
    desired: (Vector3<f64>, UnitQuaternion<f64>),
}

/// How far the measured bat centre may be from the reference for an action's offset to apply
/// to the reference rather than the measurement, m. Ours: 5 cm, one action's largest step.
pub const TRACKING_BAND_M: f64 = 0.05;
/// The same band for orientation, rad. Ours: 0.3 rad, about one action's largest turn.
pub const TRACKING_BAND_RAD: f64 = 0.3;

/// Seeds for the home-pose inverse kinematics: elbow out to the right and down, wrist level.
const HOME_IK_SEEDS: [[f64; ARM_DOF]; 3] = [
    [-0.3, 0.3, -1.5, -1.4, 1.5, -0.6, 0.0],
    [-0.2, 0.5, 0.0, -1.6, 0.0, -0.1, 0.0],
    [-0.5, 0.0, -1.0, -1.0, 1.0, -0.8, 0.0],
];

impl DefenderArm<SimArm> {
    /// The simulated arm of `arena`, at its home pose, with default limits and gains.
    pub fn simulated(arena: &Arena) -> Result<Self, ArmError> {
        Self::simulated_with(arena, ArmConfig::default())
    }

    /// The simulated arm of `arena` with the given configuration, on the default plant.
    pub fn simulated_with(arena: &Arena, config: ArmConfig) -> Result<Self, ArmError> {
        Self::simulated_on(PlantKind::default(), arena, config)
    }

    /// The simulated arm of `arena` on the plant `kind`.
    pub fn simulated_on(kind: PlantKind, arena: &Arena, config: ArmConfig) -> Result<Self, ArmError> {
        let model = ArmModel::from_arena(arena)?;
        let q = home_joint_angles(&model, arena, &config)?;
        let hw = SimArm::new(kind, arena, &q)?;
        let limits = SafetyLimits::for_arena(arena, &model);
        Ok(Self::new(hw, model, limits, config))
    }
}

/// The joint angles of the home pose of `config` in `arena`.
pub fn home_joint_angles(model: &ArmModel, arena: &Arena, config: &ArmConfig) -> Result<[f64; ARM_DOF], ArmError> {
    let c = config.home_bat_centre_m.unwrap_or(arena.target.centre_m - Vec3::new(0.20, 0.0, 0.0));
    // Upright: the bat's local frame aligned with the world's, turned with the base.
    let target = Isometry3::from_parts(
        Translation3::new(c.x as f64, c.y as f64, c.z as f64),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), arena.robot_base_yaw_rad as f64),
    );
    HOME_IK_SEEDS
        .iter()
        .filter_map(|seed| model.solve_ik(&target, seed))
        .next()
        .ok_or(ArmError::HomeUnreachable(c))
}

fn v3(v: &Vector3<f64>) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

fn elapsed_ns(t: Instant) -> u32 {
    t.elapsed().as_nanos().min(u32::MAX as u128) as u32
}

impl<H: ArmHardware> DefenderArm<H> {
    /// Control `hw` (whose current pose becomes home) with `model` under `limits`.
    pub fn new(hw: H, model: ArmModel, limits: SafetyLimits, config: ArmConfig) -> Self {
        let state = hw.read();
        let kin = model.kinematics(&state.position_rad);
        let home_rotation = kin.bat_pose.rotation;
        let p = kin.bat_pose.translation.vector;
        let mut posture = state.position_rad;
        for (k, spec) in model.joints.iter().enumerate() {
            if spec.is_limited() {
                posture[k] = 0.5 * (spec.lower_rad + spec.upper_rad);
            }
        }
        let tip_z_m = match model.bat.tip {
            TipEnd::PositiveZ => 0.5 * model.bat.length_m as f64,
            TipEnd::NegativeZ => -0.5 * model.bat.length_m as f64,
        };
        let mut trajectory = CartesianTrajectory::new(home_rotation, p, home_rotation);
        trajectory.set_limits(&limits.trajectory, 1.0);
        Self {
            hw,
            model,
            limits,
            config,
            trajectory,
            watchdog: Watchdog::default(),
            mode: ArmMode::Active,
            speed_scale: 1.0,
            tick: 0,
            log: InterventionLog::default(),
            pending: InterventionCounts::default(),
            home_rotation,
            posture_rad: posture,
            tip_z_m,
            desired: (p, home_rotation),
        }
    }

    /// The hardware (the simulated arm, for its physics world and bat collider).
    pub fn hardware(&self) -> &H {
        &self.hw
    }

    /// The hardware, mutably (tests perturb the plant).
    pub fn hardware_mut(&mut self) -> &mut H {
        &mut self.hw
    }

    /// The arm's model.
    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    /// The limits in force.
    pub fn limits(&self) -> &SafetyLimits {
        &self.limits
    }

    /// Follow actions or hold.
    pub fn mode(&self) -> ArmMode {
        self.mode
    }

    /// Ticks run so far.
    pub fn ticks(&self) -> u64 {
        self.tick
    }

    /// Interventions so far, with the first and last tick of each kind.
    pub fn interventions(&self) -> &InterventionLog {
        &self.log
    }

    /// The joint state now.
    pub fn joint_state(&self) -> JointState {
        self.hw.read()
    }

    /// The desired bat pose of the last followed action (after the pose limits).
    pub fn desired_bat_pose(&self) -> fencing_game::Pose3 {
        to_pose3(&Isometry3::from_parts(Translation3::from(self.desired.0), self.desired.1))
    }

    /// The bat's ends now (forward kinematics of the measured joints: what a real system sees).
    pub fn bat_ends(&self) -> BatEnds {
        let kin = self.model.kinematics(&self.hw.read().position_rad);
        self.model.bat.ends_at(&to_pose3(&kin.bat_pose))
    }

    /// The bat's pose now.
    pub fn bat_pose(&self) -> fencing_game::Pose3 {
        to_pose3(&self.model.kinematics(&self.hw.read().position_rad).bat_pose)
    }

    /// The bat's velocities now.
    pub fn bat_velocity(&self) -> BatVelocity {
        let s = self.hw.read();
        let kin = self.model.kinematics(&s.position_rad);
        self.velocity_of(&kin, &s)
    }

    fn velocity_of(&self, kin: &ArmKinematics, s: &JointState) -> BatVelocity {
        let qd = JointVector::from_row_slice(&s.velocity_radps);
        let tip = kin.jacobian_at(&kin.bat_point_m(self.tip_z_m)) * qd;
        let grip = kin.jacobian_at(&kin.bat_point_m(-self.tip_z_m)) * qd;
        BatVelocity {
            tip_mps: v3(&tip.fixed_rows::<3>(0).into_owned()),
            grip_mps: v3(&grip.fixed_rows::<3>(0).into_owned()),
            angular_radps: v3(&tip.fixed_rows::<3>(3).into_owned()),
        }
    }

    /// The slowed mode: scale ruckig's limits and the tip speed limit by `scale` (clamped to
    /// [`MIN_SPEED_SCALE`], 1; a non-finite scale is ignored). 1 is full speed.
    pub fn set_speed_scale(&mut self, scale: f64) {
        if scale.is_finite() {
            self.speed_scale = scale.clamp(MIN_SPEED_SCALE, 1.0);
            self.trajectory.set_limits(&self.limits.trajectory, self.speed_scale);
        }
    }

    /// The speed scale in force.
    pub fn speed_scale(&self) -> f64 {
        self.speed_scale
    }

    /// The tip speed limit in force (scaled in the slowed mode), m/s.
    pub fn tip_speed_limit_mps(&self) -> f64 {
        self.limits.max_tip_speed_near_person_mps * self.speed_scale
    }

    /// Hold now (the game paused).
    pub fn request_hold(&mut self) {
        if self.mode == ArmMode::Active {
            self.mode = ArmMode::Hold(HoldReason::Requested);
            self.pending.add(Intervention::HoldRequested);
        }
    }

    /// Leave the hold: the reference restarts at rest at the measured pose. Returns whether
    /// the arm was holding.
    pub fn release_hold(&mut self) -> bool {
        if let ArmMode::Hold(_) = self.mode {
            let kin = self.model.kinematics(&self.hw.read().position_rad);
            self.trajectory.reset(kin.bat_pose.translation.vector, kin.bat_pose.rotation);
            self.desired = (kin.bat_pose.translation.vector, kin.bat_pose.rotation);
            self.watchdog.reset();
            self.mode = ArmMode::Active;
            self.pending.add(Intervention::HoldReleased);
            true
        } else {
            false
        }
    }

    /// One 10 ms tick: judge `action` (absent: no command this tick) and `health`, then run
    /// the ten control substeps.
    pub fn tick(&mut self, action: Option<&[f32; ACTION_DIM]>, health: LoopHealth) -> TickReport {
        let t_tick = Instant::now();
        let mut ev = std::mem::take(&mut self.pending);
        if self.mode == ArmMode::Active {
            match self.watchdog.check(action, &health, &self.limits) {
                Verdict::Hold(reason) => {
                    self.mode = ArmMode::Hold(reason);
                    ev.add(reason.intervention());
                }
                Verdict::Follow(a) => self.follow(&a, &mut ev),
            }
        }
        self.run_substeps(ev, t_tick)
    }

    /// One 10 ms tick commanded by an absolute desired bat pose instead of an action (absent:
    /// no command this tick, the last target stands) — how system identification's excitation
    /// sequences drive the arm, real or simulated. The pose passes the same watchdog (a
    /// non-finite pose is a non-finite command; missing commands count) and the same pose
    /// limits as an action's.
    pub fn tick_to_pose(&mut self, pose: Option<&Isometry3<f64>>, health: LoopHealth) -> TickReport {
        let t_tick = Instant::now();
        let mut ev = std::mem::take(&mut self.pending);
        if self.mode == ArmMode::Active {
            // The watchdog judges actions; a pose is judged as the action it stands for.
            let finite = pose.map(|p| p.translation.vector.iter().chain(p.rotation.coords.iter()).all(|x| x.is_finite()));
            let probe = finite.map(|f| if f { [0.0f32; ACTION_DIM] } else { [f32::NAN; ACTION_DIM] });
            match self.watchdog.check(probe.as_ref(), &health, &self.limits) {
                Verdict::Hold(reason) => {
                    self.mode = ArmMode::Hold(reason);
                    ev.add(reason.intervention());
                }
                Verdict::Follow(_) => {
                    if let Some(p) = pose {
                        self.command_pose(p.translation.vector, p.rotation, &mut ev);
                    }
                }
            }
        }
        self.run_substeps(ev, t_tick)
    }

    fn run_substeps(&mut self, mut ev: InterventionCounts, t_tick: Instant) -> TickReport {
        let mut timing = TickTiming::default();
        let mut max_tip = 0.0f64;
        let mut max_tip_near = 0.0f64;
        let mut max_speed_ratio = 0.0f64;
        let mut max_torque_ratio = 0.0f64;
        let mut max_past_line = f64::NEG_INFINITY;
        let mut finite = true;
        for s in 0..SUBSTEPS_PER_TICK {
            let state = self.hw.read();
            let t0 = Instant::now();
            let kin = self.model.kinematics(&state.position_rad);
            if s > 0 {
                self.measure(&kin, &state, &mut max_tip, &mut max_tip_near, &mut max_speed_ratio, &mut max_past_line);
            }
            let controller_a = elapsed_ns(t0);
            let t1 = Instant::now();
            let reference = match self.mode {
                ArmMode::Active => match self.trajectory.step() {
                    Ok(r) => Some(r),
                    Err(()) => {
                        ev.add(Intervention::TrajectoryFallback);
                        self.trajectory.reset(kin.bat_pose.translation.vector, kin.bat_pose.rotation);
                        Some(self.trajectory.current())
                    }
                },
                ArmMode::Hold(_) => None,
            };
            timing.ruckig_ns[s] = elapsed_ns(t1);
            let t2 = Instant::now();
            let mut tau = match reference {
                Some(r) => self.active_torque(&kin, &state, &r, &mut ev),
                None => self.hold_torque(&kin, &state),
            };
            if !tau.iter().all(|t| t.is_finite()) {
                ev.add(Intervention::TorqueNotFinite);
                tau = self.hold_torque(&kin, &state);
                if !tau.iter().all(|t| t.is_finite()) {
                    tau = [0.0; ARM_DOF];
                }
            }
            if clip_torques(&mut tau, &self.limits.joint_torque_limit_nm) {
                ev.add(Intervention::TorqueClipped);
            }
            for k in 0..ARM_DOF {
                max_torque_ratio = max_torque_ratio.max(tau[k].abs() / self.limits.joint_torque_limit_nm[k]);
            }
            finite &= self.hw.write(&tau);
            timing.controller_ns[s] = controller_a.saturating_add(elapsed_ns(t2));
            let t3 = Instant::now();
            self.hw.step();
            timing.physics_ns[s] = elapsed_ns(t3);
        }
        let state = self.hw.read();
        let kin = self.model.kinematics(&state.position_rad);
        self.measure(&kin, &state, &mut max_tip, &mut max_tip_near, &mut max_speed_ratio, &mut max_past_line);
        let bat = self.model.bat.ends_at(&to_pose3(&kin.bat_pose));
        let bat_velocity = self.velocity_of(&kin, &state);

        self.log.record(self.tick, &ev);
        let report = TickReport {
            tick: self.tick,
            mode: self.mode,
            interventions: ev,
            bat,
            bat_velocity,
            max_tip_speed_mps: max_tip,
            max_tip_speed_near_person_mps: max_tip_near,
            max_joint_speed_ratio: max_speed_ratio,
            max_joint_torque_ratio: max_torque_ratio,
            max_bat_past_line_m: max_past_line,
            torques_finite: finite,
            timing: TickTiming { total_ns: t_tick.elapsed().as_nanos().min(u64::MAX as u128) as u64, ..timing },
        };
        self.tick += 1;
        report
    }

    fn signed_line_distance_m(&self, p: &Vector3<f64>) -> f64 {
        let l = &self.limits.safety_line;
        let n = Vector3::new(l.normal.x as f64, l.normal.y as f64, l.normal.z as f64);
        let p0 = Vector3::new(l.point_m.x as f64, l.point_m.y as f64, l.point_m.z as f64);
        (p - p0).dot(&n)
    }

    fn line_normal(&self) -> Vector3<f64> {
        let n = self.limits.safety_line.normal;
        Vector3::new(n.x as f64, n.y as f64, n.z as f64)
    }

    fn near_person(&self, kin: &ArmKinematics) -> bool {
        let depth = self.limits.tip_speed_zone_depth_m;
        [self.tip_z_m, -self.tip_z_m].iter().any(|&z| self.signed_line_distance_m(&kin.bat_point_m(z)) >= -depth)
    }

    fn measure(
        &self,
        kin: &ArmKinematics,
        s: &JointState,
        max_tip: &mut f64,
        max_tip_near: &mut f64,
        max_speed_ratio: &mut f64,
        max_past_line: &mut f64,
    ) {
        let qd = JointVector::from_row_slice(&s.velocity_radps);
        let tip = kin.jacobian_at(&kin.bat_point_m(self.tip_z_m)) * qd;
        let speed = tip.fixed_rows::<3>(0).norm();
        *max_tip = max_tip.max(speed);
        if self.near_person(kin) {
            *max_tip_near = max_tip_near.max(speed);
        }
        for k in 0..ARM_DOF {
            *max_speed_ratio = max_speed_ratio.max(s.velocity_radps[k].abs() / self.limits.joint_velocity_limit_radps[k]);
        }
        for z in [self.tip_z_m, -self.tip_z_m] {
            let d = self.signed_line_distance_m(&kin.bat_point_m(z)) + self.limits.bat_radius_m;
            *max_past_line = max_past_line.max(d);
        }
    }

    /// Turn a followed action into the desired pose, through the pose limits.
    fn follow(&mut self, action: &[f32; ACTION_DIM], ev: &mut InterventionCounts) {
        let Some(offset) = scale_action(action) else {
            return; // the watchdog has already refused non-finite actions
        };
        if offset.clipped {
            ev.add(Intervention::ActionClipped);
        }
        let kin = self.model.kinematics(&self.hw.read().position_rad);
        let (base_p, base_r) = self.offset_base(&kin);
        let [tx, ty, tz] = offset.translation_m;
        let turn = UnitQuaternion::from_scaled_axis(Vector3::from(offset.rotation_rad));
        self.command_pose(base_p + Vector3::new(tx, ty, tz), turn * base_r, ev);
    }

    /// Make `(p, rotation)` the desired pose, through the pose limits: the workspace box, the
    /// largest turn from home and the safety line.
    fn command_pose(&mut self, mut p: Vector3<f64>, rotation: UnitQuaternion<f64>, ev: &mut InterventionCounts) {
        let mut r = self.trajectory.rotation_vector(&rotation);

        let ws = &self.limits.workspace;
        let (lo, hi) = (ws.min_m, ws.max_m);
        let clamped = Vector3::new(
            p.x.clamp(lo.x as f64, hi.x as f64),
            p.y.clamp(lo.y as f64, hi.y as f64),
            p.z.clamp(lo.z as f64, hi.z as f64),
        );
        if clamped != p {
            ev.add(Intervention::WorkspaceClamped);
            p = clamped;
        }
        let max_angle = self.limits.max_orientation_from_home_rad;
        if r.norm() > max_angle {
            ev.add(Intervention::OrientationClamped);
            r *= max_angle / r.norm();
        }
        let rotation = UnitQuaternion::from_scaled_axis(r) * self.home_rotation;
        let n = self.line_normal();
        let mut excess = f64::NEG_INFINITY;
        for z in [self.tip_z_m, -self.tip_z_m] {
            let end = p + rotation * Vector3::new(0.0, 0.0, z);
            excess = excess.max(
                self.signed_line_distance_m(&end) + self.limits.bat_radius_m + self.limits.safety_line_margin_m,
            );
        }
        if excess > 0.0 {
            ev.add(Intervention::SafetyLineClamped);
            p -= n * excess;
        }
        self.desired = (p, rotation);
        self.trajectory.set_target(&p, &r);
    }

    /// The pose an action's offset applies to — "the current end-effector pose" (seed 4.3.4).
    /// That is the controller's current reference pose (ruckig's state) while the arm tracks
    /// it within [`TRACKING_BAND_M`] and [`TRACKING_BAND_RAD`], and the measured pose
    /// otherwise. The reference, not the measurement: re-anchoring to the measurement every
    /// tick lets any small static error (the posture torque, friction) creep the bat along
    /// under zero actions; the reference holds still. The band: a blocked arm (or one just out
    /// of the hold) falls back to the measurement, so the reference never winds up far from it.
    /// A policy's offset = wanted − measured still lands on `wanted` once the arm has caught up
    /// with the reference.
    fn offset_base(&self, kin: &ArmKinematics) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let r = self.trajectory.current();
        let measured_p = kin.bat_pose.translation.vector;
        let measured_r = kin.bat_pose.rotation;
        if (r.position_m - measured_p).norm() <= TRACKING_BAND_M && r.rotation.angle_to(&measured_r) <= TRACKING_BAND_RAD {
            (r.position_m, r.rotation)
        } else {
            (measured_p, measured_r)
        }
    }

    fn gravity_compensation(&self, kin: &ArmKinematics, q: &[f64; ARM_DOF]) -> [f64; ARM_DOF] {
        let cb = counterbalance_torque_nm(&self.model, self.config.counterbalance_fraction, q);
        let mut g = kin.gravity_torque_nm;
        for k in 0..ARM_DOF {
            g[k] -= cb[k];
        }
        g
    }

    /// The safe hold: gravity-compensated and damped.
    fn hold_torque(&self, kin: &ArmKinematics, s: &JointState) -> [f64; ARM_DOF] {
        let mut tau = self.gravity_compensation(kin, &s.position_rad);
        for k in 0..ARM_DOF {
            tau[k] -= self.config.gains.hold_damping_nms_per_rad[k] * s.velocity_radps[k];
        }
        tau
    }

    fn active_torque(
        &self,
        kin: &ArmKinematics,
        s: &JointState,
        r: &super::trajectory::ReferenceSample,
        ev: &mut InterventionCounts,
    ) -> [f64; ARM_DOF] {
        let gains = &self.config.gains;
        let q = &s.position_rad;
        let qd = JointVector::from_row_slice(&s.velocity_radps);
        let j = kin.bat_jacobian();
        let xdot = j * qd;
        let p = kin.bat_pose.translation.vector;
        let e = pose_error(&r.position_m, &r.rotation, &p, &kin.bat_pose.rotation);
        let vref = Vector6::new(
            r.velocity_mps.x,
            r.velocity_mps.y,
            r.velocity_mps.z,
            r.angular_velocity_radps.x,
            r.angular_velocity_radps.y,
            r.angular_velocity_radps.z,
        );
        let wrench = task_wrench(gains, &e, &(vref - xdot));
        let task = j.transpose() * wrench;
        let mut posture = JointVector::zeros();
        for k in 0..ARM_DOF {
            posture[k] = gains.k_null_nm_per_rad * (self.posture_rad[k] - q[k]) - gains.d_null_nms_per_rad * qd[k];
        }
        let null = null_space_projection(&j, &posture, gains.projector_damping);
        let g = self.gravity_compensation(kin, q);
        let mut tau = [0.0; ARM_DOF];
        for k in 0..ARM_DOF {
            tau[k] = task[k] + null[k] + g[k];
        }

        // Safety-line guard: push each bat end back once its surface is within the guard band.
        let n = self.line_normal();
        let mut line_guard = false;
        for z in [self.tip_z_m, -self.tip_z_m] {
            let point = kin.bat_point_m(z);
            let d = self.signed_line_distance_m(&point) + self.limits.bat_radius_m;
            let band = d + self.limits.safety_line_guard_m;
            if band > 0.0 {
                let jp = kin.jacobian_at(&point);
                let vn = (jp * qd).fixed_rows::<3>(0).dot(&n);
                let push = gains.line_guard_stiffness_n_per_m * band + gains.line_guard_damping_ns_per_m * vn.max(0.0);
                add_point_force(&mut tau, &jp, &(-n * push));
                line_guard = true;
            }
        }
        if line_guard {
            ev.add(Intervention::SafetyLineGuard);
        }

        // Tip-speed guard near the person.
        if self.near_person(kin) {
            let tip = kin.bat_point_m(self.tip_z_m);
            let jt = kin.jacobian_at(&tip);
            let v = (jt * qd).fixed_rows::<3>(0).into_owned();
            let guard = self.limits.tip_speed_guard_fraction * self.tip_speed_limit_mps();
            let speed = v.norm();
            if speed > guard {
                let brake = gains.tip_guard_gain_ns_per_m * (speed - guard);
                add_point_force(&mut tau, &jt, &(-v / speed * brake));
                ev.add(Intervention::TipSpeedGuard);
            }
        }

        if joint_velocity_guard(
            &mut tau,
            &g,
            &s.velocity_radps,
            &self.limits.joint_velocity_limit_radps,
            &self.limits.joint_torque_limit_nm,
            self.limits.joint_velocity_guard_fraction,
        ) {
            ev.add(Intervention::JointVelocityGuard);
        }
        tau
    }
}
