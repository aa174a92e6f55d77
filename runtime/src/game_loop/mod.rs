//! The realtime loop: one game of the Fencing Game, tick by tick, on a real or simulated clock.
//!
//! - [`clock`]: the real clock (absolute deadlines, measured lateness) and the simulated one.
//! - [`person`]: the person's bat — a synthetic player seen through a simulated tracker, or a
//!   real person through tracker samples on iceoryx2.
//! - [`game`]: the tick (read → decide → act → score → emit) and a game played to its end.
//! - [`attacker_arm`]: the attacker's own arm (the robot's, mirrored across the target), for
//!   games of two arms (the seed's section 5.6).
//! - [`setup`]: building a game from names and seeds, as the commands and the study do.

pub mod attacker_arm;
pub mod clock;
pub mod game;
pub mod person;
pub mod setup;

pub use attacker_arm::{AttackerArm, Mirror};
pub use clock::{Clock, RealClock, SimulatedClock};
pub use game::{play, BufferSink, FanOut, Game, GameSummary, NullSink, PacingPolicy, TickRecord, TickSink};
pub use person::{PersonSense, PersonSide, SimulatedPerson, TrackedPerson};
