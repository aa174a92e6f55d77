//! What the session needs from the game loop: the [`GamePlayer`] trait and its types.
//!
//! The runtime implements [`GamePlayer`] with the realtime loop (real robot, or the simulation
//! with a synthetic player); the study only asks for a game and records what comes back.

use fencing_game::{Frame, RoundSummary};
use serde::{Deserialize, Serialize};

pub use fencing_policies::library::PARTICIPANT;

/// What the session asks the game loop to play.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GameRequest {
    /// The robot's policy, a name in the policy library (`heuristic`, `warm-start`, …).
    pub policy: String,
    /// Who holds the other bat: [`PARTICIPANT`], or a synthetic attacker (`person`, `stab`, …).
    pub attacker: String,
    /// Seeds everything random in the game.
    pub seed: u64,
    /// The robot's speed: 1.0 normal, below 1 slowed (practice games).
    pub speed_scale: f64,
    /// Whether the game's frames will be stored (practice games are not).
    pub record: bool,
    /// The game's number in the session, from 1 (0 for practice games).
    pub game_index: u32,
}

/// How late the loop's ticks were (real clock; zero under the simulated clock).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Lateness {
    /// Ticks that started after their deadline.
    pub late_ticks: u32,
    /// The largest lateness, seconds.
    pub max_lateness_s: f64,
    /// The mean lateness over all ticks, seconds.
    pub mean_lateness_s: f64,
}

/// A game as played.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayedGame {
    /// Every tick's frame, 100 Hz.
    pub frames: Vec<Frame>,
    /// The referee's counts (on the estimated state, what the system scores).
    pub summary: RoundSummary,
    /// Tick length, seconds.
    pub tick_s: f64,
    /// Share of ticks (0–1) on which the score event computed on the true state equals the one
    /// computed on the tracker's estimate.
    pub ground_truth_agreement: f64,
    /// Safety interventions (clipping, limits, watchdog holds) during the game.
    pub safety_interventions: u32,
    /// Tick lateness.
    pub lateness: Lateness,
    /// Why the game stopped before its end (a watchdog hold, the experimenter), if it did.
    pub abort_reason: Option<String>,
    /// A synthetic attacker's record of itself after the game (the person model's traits and
    /// what it has learned), JSON; `None` for a real participant.
    pub attacker_record: Option<String>,
}

/// The game loop could not play a game at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GameError {
    /// The policy library has no such policy.
    #[error("policy `{0}` is not in the policy library")]
    UnknownPolicy(String),
    /// No such attacker.
    #[error("attacker `{0}` is neither `participant` nor a synthetic attacker")]
    UnknownAttacker(String),
    /// Anything else, said.
    #[error("the game could not be played: {0}")]
    Failed(String),
}

/// Plays one game; the runtime implements it with the real loop (real robot or simulation).
pub trait GamePlayer {
    /// Play the requested game to its end (or its abort) and hand back what happened.
    fn play(&mut self, request: &GameRequest) -> Result<PlayedGame, GameError>;
}
