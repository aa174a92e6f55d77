//! The Fencing runtime: what plays the game, and the library under the `fencing` command line.
//!
//! This crate puts the pure game (`fencing-game`) together with the outside world: files,
//! clocks, threads, the simulated robot. The binary (`main.rs` and `cli/`, one file per verb) is
//! a thin layer over the modules here; the tests use the same public API.
//!
//! The engine:
//! - [`game_loop`]: the tick (read, decide, act, score, emit), its clocks and its sinks.
//! - [`env`]: the game stepped from outside (reset, step with the defender's action), which the
//!   Python environments wrap.
//! - [`robot`]: the simulated arm (plants behind `ArmHardware`), model and kinematics.
//! - [`controller`]: the Jacobian-transpose controller, its trajectory and safety limits.
//! - [`recorder`]: the recorder thread writing every game to a rerun `.rrd` file.
//! - [`realtime`]: realtime scheduling of the loop thread and lateness figures.
//! - [`bounds`]: how many ticks a game can run (what per-game buffers are sized by).
//! - [`config`]: loading arena and rules files, with errors that name the file and line.
//!
//! What the verbs run:
//! - [`simulate`]: many seeded simulated games of a defender against a synthetic attacker.
//! - [`play`]: one game in real time against a tracker's iceoryx2 service.
//! - [`session`]: a study session, and the study's `GamePlayer` implemented with the loop.
//! - [`offline`]: re-scoring recorded games, filtering and smoothing recorded tracker samples.
//! - [`topics`]: the simulated tracker stream and the heart-rate source and publishers.
//! - [`bench`], [`bench_game`], [`bench_tracking`]: the figures of `fencing bench`.
//! - [`train`]: `fencing train`, the seed's co-evolution, style selection and the trained library.
//! - [`alloc_count`]: the counting allocator the binary installs (the tick allocates nothing).

pub mod alloc_count;
pub mod bench;
pub mod bench_game;
pub mod bench_tracking;
pub mod bounds;
pub mod calibration;
pub mod cma_es;
pub mod config;
pub mod controller;
pub mod env;
pub mod game_loop;
pub mod offline;
pub mod participant_calibration;
pub mod play;
pub mod progress;
pub mod realtime;
pub mod recorder;
pub mod robot;
pub mod session;
pub mod search_record;
pub mod simulate;
pub mod stackelberg;
pub mod sysid;
pub mod topics;
pub mod train;
pub mod viewer;
