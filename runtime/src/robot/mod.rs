//! The simulated robot: the PR2's right arm holding the defender's bat, as a rapier3d multibody.
//!
//! Why a module of its own: the controller must not know whether the arm it drives is simulated
//! or real (ros2_control's hardware interface). So this module has two faces:
//!
//! - [`ArmModel`] is what any controller knows about the arm — the kinematic chain, joint limits
//!   and link masses read from the shipped URDF (`runtime/assets/pr2_right_arm.urdf`) — with
//!   forward kinematics, the 6×7 bat Jacobian and the gravity torque in [`kinematics`].
//! - [`ArmHardware`] is the read/write boundary (joint state in, joint torques out, one 1 ms
//!   step). Two simulated plants implement it from the same URDF and [`PlantParams`]:
//!   [`ChainArm`] (`chain`: the fast fixed-chain dynamics, CRBA + RNEA + Cholesky, the
//!   default) and [`RapierArm`] (`rapier_arm`: rapier3d's reduced-coordinate multibody, the
//!   reference); [`SimArm`] (`plant`) is the one a run chose. Both push their bat with the
//!   person's through [`contact`]. A bridge to the real PR2 would implement the same trait.
//!
//! Joint order everywhere is the URDF chain's: shoulder pan, shoulder lift, upper-arm roll,
//! elbow flex, forearm roll, wrist flex, wrist roll ([`ARM_JOINT_NAMES`]).

pub mod chain;
pub mod contact;
pub mod kinematics;
pub mod model;
pub mod mujoco_bridge;
pub mod plant;
pub mod rapier_arm;
pub mod state;

pub use kinematics::{ArmKinematics, Jacobian6x7};
pub use model::{ArmModel, JointSpec, RobotError, ARM_DOF, ARM_JOINT_NAMES, PR2_RIGHT_ARM_URDF};
pub use chain::{ChainArm, ChainModel};
pub use contact::{BatContact, ContactModel};
pub use plant::{PlantKind, PlantParams, SimArm, SUBSTEP_S};
pub use mujoco_bridge::MujocoArm;
pub use rapier_arm::RapierArm;
pub use state::{ArmHardware, JointState};
