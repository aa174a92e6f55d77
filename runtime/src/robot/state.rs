//! The arm's joint state and the hardware boundary the controller drives.
//!
//! Kept apart from the simulation so that the controller depends on this small contract only:
//! read the joints, write torques, advance one control period.

use fencing_game::BatState;

use super::model::ARM_DOF;

/// Joint positions and velocities, in the URDF's joint order.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointState {
    /// Joint angles, radians.
    pub position_rad: [f64; ARM_DOF],
    /// Joint angular velocities, radians per second.
    pub velocity_radps: [f64; ARM_DOF],
}

impl JointState {
    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.position_rad.iter().chain(self.velocity_radps.iter()).all(|x| x.is_finite())
    }
}

/// What a controller needs from an arm, simulated or real (ros2_control's `read`/`write`).
pub trait ArmHardware {
    /// The joint state now.
    fn read(&self) -> JointState;
    /// Command joint torques (motor torques, N·m) for the next control period. The hardware
    /// refuses non-finite values (it holds the previous command instead) and reports whether it
    /// did, so that no NaN ever reaches the physics.
    fn write(&mut self, torque_nm: &[f64; ARM_DOF]) -> bool;
    /// Advance one control period (1 ms) with the last written torques.
    fn step(&mut self);
    /// The control period, seconds.
    fn period_s(&self) -> f64;
    /// Where the person's bat is (radius `radius_m`), for the plant's contact between the bats:
    /// a simulated plant pushes its bat with it over the coming tick's substeps (moving it on at
    /// its velocities); real hardware ignores it, since the real bat pushes by itself. `None`:
    /// no bat to touch.
    fn set_person_bat(&mut self, _bat: Option<&BatState>, _radius_m: f64) {}
    /// A fault the hardware has (a lost connection, a reading that is not a number), if any:
    /// its readings are no longer to be trusted, and whoever drives it stops. The simulated
    /// plants have none.
    fn fault(&self) -> Option<&str> {
        None
    }
}
