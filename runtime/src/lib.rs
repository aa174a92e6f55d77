//! The Fencing runtime: what plays the game, and the `fencing` command line over it.
//!
//! This crate puts the pure game (`fencing-game`) together with the outside world: files,
//! clocks, threads, the simulated robot. The binary in `main.rs` is a thin layer over the
//! modules here.
//!
//! - [`config`]: loading arena and rules files, with errors that name the file and line.
//! - [`rescore`]: re-scoring a recorded game from its per-tick bat positions.
//! - [`tracker_cmd`], [`track_cmd`]: `fencing tracker` (a simulated tracker publishing over
//!   iceoryx2) and `fencing track` (offline filtering and smoothing of a recorded stream).
//! - [`bench_tracking`]: the tracking figures of `fencing bench`.
//! - [`recorder`]: the recorder thread writing every game to a rerun `.rrd` file.
//! - [`train`]: `fencing train`, the seed's co-evolution, style selection and the trained library.

pub mod bench;
pub mod alloc_count;
pub mod bench_game;
pub mod bench_tracking;
pub mod config;
pub mod controller;
pub mod game_loop;
#[cfg(feature = "ble")]
pub mod heart_rate_ble;
pub mod heart_rate_topic;
pub mod play;
pub mod realtime;
pub mod recorder;
pub mod rescore;
pub mod session_cmd;
pub mod robot;
pub mod simulate;
pub mod study_player;
pub mod train;
pub mod track_cmd;
pub mod tracker_cmd;
