//! The desired pose, made smooth: ruckig's jerk-limited online trajectory in six Cartesian DoFs.
//!
//! The six DoFs are the bat centre's x, y, z and the components of the rotation vector that
//! takes the home orientation to the desired one (r = log(R·R_homeᵀ), world frame). Because the
//! limits keep |r| ≤ 1.2 rad < π, r is unique and continuous, so per-axis limits on it are
//! meaningful. ruckig runs at the control rate (1 kHz): each call advances the reference one
//! substep, recomputing the time-optimal profile only when the target changed (once per tick).
//!
//! Ruckig here is `rsruckig`, the pure-Rust port of the reference implementation, with the six
//! DoFs as a const generic so that its inputs and outputs are fixed arrays. The `ruckig` crate
//! (a wrapper of the C++ library) was used first; its wrapper collects its output into new
//! `Vec`s on every update (about 15 allocations per tick, measured), which the tick's contract
//! forbids. Errors are reported as results, not formatted (`IgnoreErrorHandler`), so that a
//! refused input allocates nothing either.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rsruckig::prelude::{DataArrayOrVec, IgnoreErrorHandler, InputParameter, OutputParameter, Ruckig, RuckigResult};

use super::limits::TrajectoryLimits;
use crate::robot::SUBSTEP_S;

/// One sample of the reference.
#[derive(Debug, Clone, Copy)]
pub struct ReferenceSample {
    /// Bat centre, m.
    pub position_m: Vector3<f64>,
    /// Bat centre velocity, m/s.
    pub velocity_mps: Vector3<f64>,
    /// Bat orientation.
    pub rotation: UnitQuaternion<f64>,
    /// Angular velocity, rad/s (world frame), from the rotation vector's rate.
    pub angular_velocity_radps: Vector3<f64>,
}

/// ruckig over the bat's pose.
pub struct CartesianTrajectory {
    ruckig: Ruckig<6, IgnoreErrorHandler>,
    input: InputParameter<6>,
    output: OutputParameter<6>,
    home_rotation: UnitQuaternion<f64>,
}

/// The left Jacobian of SO(3): ω = J_l(r)·ṙ for R = exp(r).
pub fn so3_left_jacobian(r: &Vector3<f64>) -> Matrix3<f64> {
    let theta = r.norm();
    let k = r.cross_matrix();
    if theta < 1e-6 {
        return Matrix3::identity() + k * 0.5;
    }
    let t2 = theta * theta;
    Matrix3::identity() + k * ((1.0 - theta.cos()) / t2) + k * k * ((theta - theta.sin()) / (t2 * theta))
}

impl CartesianTrajectory {
    /// A trajectory at rest at `position_m` with the given home orientation.
    pub fn new(home_rotation: UnitQuaternion<f64>, position_m: Vector3<f64>, rotation: UnitQuaternion<f64>) -> Self {
        let mut t = Self {
            ruckig: Ruckig::new(None, SUBSTEP_S),
            input: InputParameter::new(None),
            output: OutputParameter::new(None),
            home_rotation,
        };
        // ruckig's default time synchronisation of the six DoFs stays, though it makes the
        // reference jump between profiles on a last-bit change of its inputs (system
        // identification measured it: a 1e-12 rad change of the start, trajectories 1.4 mm RMS
        // apart over 10 s). Unsynchronised DoFs made the motion continuous, but the safety
        // property test (`robot_safety.rs`) then found the tip at 1.34 m/s near the person for
        // the 1.18 m/s limit: independent axes at their limits together outrun the tip-speed
        // guard. Until a reference that is both continuous and bounded in its tip speed exists,
        // safety wins.
        t.set_limits(&TrajectoryLimits::default(), 1.0);
        t.reset(position_m, rotation);
        t
    }

    /// The rotation vector of `rotation` relative to home.
    pub fn rotation_vector(&self, rotation: &UnitQuaternion<f64>) -> Vector3<f64> {
        (rotation * self.home_rotation.inverse()).scaled_axis()
    }

    /// Set the per-axis limits, scaled for the slowed mode: velocity × s, acceleration × s²,
    /// jerk × s³ (a slower playback of the same motion).
    pub fn set_limits(&mut self, limits: &TrajectoryLimits, speed_scale: f64) {
        let s = speed_scale;
        let (v, a, j) = (
            limits.max_linear_velocity_mps * s,
            limits.max_linear_acceleration_mps2 * s * s,
            limits.max_linear_jerk_mps3 * s * s * s,
        );
        let (w, wa, wj) = (
            limits.max_angular_velocity_radps * s,
            limits.max_angular_acceleration_radps2 * s * s,
            limits.max_angular_jerk_radps3 * s * s * s,
        );
        self.input.max_velocity = DataArrayOrVec::Stack([v, v, v, w, w, w]);
        self.input.max_acceleration = DataArrayOrVec::Stack([a, a, a, wa, wa, wa]);
        self.input.max_jerk = DataArrayOrVec::Stack([j, j, j, wj, wj, wj]);
    }

    /// Restart at rest at a pose (after a hold, or when ruckig refused an input).
    pub fn reset(&mut self, position_m: Vector3<f64>, rotation: UnitQuaternion<f64>) {
        let r = self.rotation_vector(&rotation);
        let p = [position_m.x, position_m.y, position_m.z, r.x, r.y, r.z];
        self.input.current_position = DataArrayOrVec::Stack(p);
        self.input.current_velocity = DataArrayOrVec::Stack([0.0; 6]);
        self.input.current_acceleration = DataArrayOrVec::Stack([0.0; 6]);
        self.input.target_position = DataArrayOrVec::Stack(p);
        self.input.target_velocity = DataArrayOrVec::Stack([0.0; 6]);
        self.input.target_acceleration = DataArrayOrVec::Stack([0.0; 6]);
        self.ruckig.reset();
    }

    /// Aim at a new desired pose (rotation vector relative to home), to arrive at rest.
    pub fn set_target(&mut self, position_m: &Vector3<f64>, rotation_vector: &Vector3<f64>) {
        let r = rotation_vector;
        self.input.target_position = DataArrayOrVec::Stack([position_m.x, position_m.y, position_m.z, r.x, r.y, r.z]);
    }

    /// The reference's current sample, without advancing.
    pub fn current(&self) -> ReferenceSample {
        self.sample(&self.input.current_position, &self.input.current_velocity)
    }

    fn sample(&self, p: &DataArrayOrVec<f64, 6>, v: &DataArrayOrVec<f64, 6>) -> ReferenceSample {
        let r = Vector3::new(p[3], p[4], p[5]);
        let rdot = Vector3::new(v[3], v[4], v[5]);
        ReferenceSample {
            position_m: Vector3::new(p[0], p[1], p[2]),
            velocity_mps: Vector3::new(v[0], v[1], v[2]),
            rotation: UnitQuaternion::from_scaled_axis(r) * self.home_rotation,
            angular_velocity_radps: so3_left_jacobian(&r) * rdot,
        }
    }

    /// Advance one substep. `Err` if ruckig refused (the caller resets to the measured pose).
    pub fn step(&mut self) -> Result<ReferenceSample, ()> {
        match self.ruckig.update(&self.input, &mut self.output) {
            Ok(RuckigResult::Working | RuckigResult::Finished) => {
                let ok = (0..6).all(|i| self.output.new_position[i].is_finite() && self.output.new_velocity[i].is_finite());
                if !ok {
                    return Err(());
                }
                self.output.pass_to_input(&mut self.input);
                Ok(self.sample(&self.output.new_position, &self.output.new_velocity))
            }
            _ => Err(()),
        }
    }
}
