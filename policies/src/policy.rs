//! The one trait every agent that moves a bat implements.

use fencing_game::{BatEnds, TickEvents};

use crate::action::Action;
use crate::observation::Observation;
pub use crate::role::Role;

/// A policy failed to produce an action this tick. The runtime's watchdog takes over.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolicyError {
    /// The policy produced NaN or an infinite value at the given action index.
    #[error("policy `{policy}` returned a non-finite action (index {index})")]
    NonFinite {
        /// The policy's name.
        policy: String,
        /// The first bad index.
        index: usize,
    },
    /// The policy's evaluation failed (e.g. the ONNX runtime reported an error).
    #[error("policy `{policy}` failed: {reason}")]
    Evaluation {
        /// The policy's name.
        policy: String,
        /// Why.
        reason: String,
    },
}

/// An agent that moves one bat: observation in, action out.
///
/// `act` is called once per 10 ms tick and must not allocate or block (the tick's contract);
/// `reset` is called between games. Given the same seed and the same observations, a policy
/// returns the same actions.
pub trait Policy: Send {
    /// A short name for records and messages (`heuristic`, `stab`, the library name…).
    fn name(&self) -> &str;
    /// Which bat this policy moves.
    fn role(&self) -> Role;
    /// Start a new game; `seed` seeds everything random in the game to come.
    fn reset(&mut self, seed: u64);
    /// The action for this tick.
    fn act(&mut self, observation: &Observation) -> Result<Action, PolicyError>;
    /// Where this policy's bat starts a game, for a policy that moves a kinematic bat (a
    /// synthetic person); `None` for the robot, whose bat starts where the arm is.
    fn start_bat(&self) -> Option<BatEnds> {
        None
    }
    /// The tick's score events, as the person hears them (the seed's 440 Hz / 300 Hz tones);
    /// only a synthetic person listens. The game loop calls it once per tick, after the rules
    /// have scored the tick and before the next `act`. Must not allocate or block. The default
    /// ignores them.
    fn hear(&mut self, events: &TickEvents) {
        let _ = events;
    }
    /// Who this player is and what it has learned, as JSON, for the record of a game it played
    /// (a synthetic person's traits and session state; stored with the game). Called between
    /// games, never in the tick. `None` (the default): nothing beyond the name.
    fn record(&self) -> Option<serde_json::Value> {
        None
    }
}
