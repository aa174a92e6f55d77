//! The controller between a policy and the arm: actions in, joint torques out, limits between.
//!
//! Why it is its own module: DESIGN.md's rule that policies never command torques. Everything a
//! policy's action passes through on its way to the joints is here, in the order it happens:
//!
//! - [`action`]: action v1, a normalised bat-pose offset, and its per-tick scaling constants.
//! - [`watchdog`]: NaN actions, missing commands, a late loop or stale tracking → the safe hold.
//! - [`limits`]: every safety limit as one config, with the ISO/TS 15066 derivation of the
//!   bat-tip speed limit.
//! - [`trajectory`]: ruckig's jerk-limited reference for the bat's pose, and the slowed mode.
//! - [`law`]: the Jacobian-transpose law with gravity compensation and a null-space posture
//!   term, and the torque-level guards.
//! - [`events`]: every intervention of every layer, counted with its tick.
//! - [`arm`]: [`DefenderArm`], one 10 ms tick of all the above over ten 1 ms substeps.
//! - [`arm_params`]: the plant's and the law's identified parameters as a file.

pub mod action;
pub mod arm;
pub mod arm_params;
pub mod events;
pub mod law;
pub mod limits;
pub mod trajectory;
pub mod watchdog;

pub use action::{action_towards, scale_action, ACTION_DIM, MAX_ROTATION_PER_TICK_RAD, MAX_TRANSLATION_PER_TICK_M};
pub use arm_params::ArmParams;
pub use arm::{ArmConfig, ArmError, ArmMode, BatVelocity, DefenderArm, TickReport, TickTiming, SUBSTEPS_PER_TICK};
pub use events::{Intervention, InterventionCounts, InterventionEvent, InterventionLog};
pub use law::Gains;
pub use limits::{SafetyLimits, TrajectoryLimits, PRACTICE_SPEED_SCALE};
pub use watchdog::{HoldReason, LoopHealth};
