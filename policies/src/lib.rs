//! Who moves the bats.
//!
//! Two kinds of agent move a bat in the Fencing Game: defenders (the robot — the heuristic
//! baseline or a trained policy) and attackers (a person; here also scripted synthetic players).
//! Both see the same observation and answer with the same kind of action, through one
//! [`Policy`] trait.
//!
//! - [`observation`]: observation v1, its layout written once, with its normalisation.
//! - [`action`]: action v1, a normalised end-effector pose offset and its per-tick maxima.
//! - [`role`]: [`Role`], which bat an agent moves (below both the action and the policy).
//! - [`policy`]: the [`Policy`] trait.
//! - [`heuristic`]: the heuristic defender of the seed (sections 4.4 and 5.6.1).
//! - [`geometry`]: the small pieces of bat geometry the policies share.
//! - [`attackers`]: scripted synthetic players with human-like motion.
//!
//! A policy never commands torques: the runtime's controller and its safety limits always stand
//! between a policy and the robot. Every policy is deterministic given its seed.

pub mod action;
pub mod attackers;
pub mod geometry;
pub mod heuristic;
pub mod library;
pub mod observation;
pub mod onnx;
pub mod policy;
pub mod role;

pub use action::{Action, ActionScale, ACTION_V1_LEN, ACTION_VERSION};
pub use heuristic::{HClose, HeuristicConfig, HeuristicDefender, HEURISTIC, HEURISTIC_AS_PRINTED};
pub use library::{Library, LibraryEntry, LibraryError};
pub use observation::{Observation, OBSERVATION_V1_LEN, OBSERVATION_VERSION};
pub use policy::{Policy, PolicyError, Role};
