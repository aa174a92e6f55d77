//! Scripted synthetic players: attackers with human-like motion, for testing mode.
//!
//! A synthetic player stands where a person stands (behind the safety line, an arm's reach from
//! the target), moves its bat with minimum-jerk reaches at human peak speeds, reacts after a
//! human reaction time, trembles, tires over a session and slowly learns. The strategies are
//! those a tester needs: stab, slash, feint, evasive, idle (never attacks — the rules' linger
//! case) and random. A [`script`] (TOML) gives an exact sequence of moves for reproducing a
//! specific situation. The [`person`] model is the closed-loop synthetic person: it sees the
//! robot's bat late, hears the tones, and plays these styles as tactics it learns to mix.
//!
//! An attacker's observation carries its own bat's true pose (a person knows where their own
//! bat is) and the robot's; its action is an offset of its own bat (action v1 with
//! [`crate::ActionScale::ATTACKER`]), which the simulation applies to the person's kinematic bat.

pub mod motion;
pub mod person;
pub mod player;
pub mod script;

pub use motion::{BatPose, HumanMotion, PersonBody};
pub use person::{PersonModel, PersonPopulation, PersonSession, PersonTraits, Tactic};
pub use player::{Strategy, SyntheticPlayer};
pub use script::{Script, ScriptError, ScriptedPlayer};

/// A synthetic attacker by its name: a scripted strategy or the person model (`person`). The
/// one place that says which names are synthetic attackers: the library's built-in entries, a
/// protocol's `[testing] strategies` and `fencing tracker --strategy` all parse through it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SyntheticAttacker {
    /// A scripted strategy.
    Strategy(Strategy),
    /// The person model.
    Person,
}

impl SyntheticAttacker {
    /// Its name.
    pub fn name(&self) -> &'static str {
        match self {
            SyntheticAttacker::Strategy(s) => s.name(),
            SyntheticAttacker::Person => crate::library::PERSON,
        }
    }
}

impl From<Strategy> for SyntheticAttacker {
    fn from(s: Strategy) -> Self {
        SyntheticAttacker::Strategy(s)
    }
}

impl std::str::FromStr for SyntheticAttacker {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == crate::library::PERSON {
            Ok(SyntheticAttacker::Person)
        } else {
            s.parse::<Strategy>().map(SyntheticAttacker::Strategy).map_err(|e| format!("{e} (or `person`, the person model)"))
        }
    }
}
