//! The cues the person hears: 440 Hz while scoring, 300 Hz on a penalty (seed, section 4.3.1).
//! The target is not visible to the participant; these tones are how they know their bat is in
//! it (seed, section 4.4), so a cue must start and stop with the score and never click.
//!
//! The path, tick to loudspeaker:
//!
//! ```text
//! tick (100 Hz) ── CueScheduler::on_tick(k, &TickEvents) ──► SPSC queue (rtrb, wait-free)
//!                                                              │
//!          ┌───────────────────────────────────────────────────┴─────────────┐
//!          ▼                                                                 ▼
//!  RealtimeRenderer::fill (sound device callback)             OfflineRenderer (WAV sink)
//!  applies waiting cues at the buffer start                   places tick k at sample
//!                                                             k × sample_rate / tick_hz
//!          └──────────────── CueSynth: three raised-cosine gated sine voices ─┘
//! ```
//!
//! - [`config`]: [`CueConfig`], the tones, ramps, hold, linger cue and queue, and the choices.
//! - [`synth`]: [`CueSynth`], phase-continuous oscillators behind raised-cosine gates.
//! - [`schedule`]: [`CueScheduler`] for the tick, [`CueReceiver`] for the audio side.
//! - [`render`]: [`OfflineRenderer`] / [`render_ticks`] (deterministic) and [`RealtimeRenderer`].
//! - [`sink`]: none, WAV ([`write_wav`], [`WavSink`]), and the device (feature `sound-device`).
//! - [`capture`]: the cues through a real audio stack (a private PulseAudio null sink, `parec`),
//!   captured and checked.
//! - [`mod@bench`]: [`audio_bench`], the figures `fencing bench` reports.
//!
//! The crate decides nothing about the score itself: it sounds what [`fencing_game::TickEvents`] says.

pub mod bench;
pub mod capture;
pub mod config;
mod error;
pub mod render;
pub mod schedule;
pub mod sink;
pub mod synth;

pub use bench::{audio_bench, audio_bench_with, BenchOptions};
pub use config::{CueConfig, LingerCue, SynthParams};
pub use error::AudioError;
pub use render::{render_ticks, OfflineRenderer, RealtimeRenderer, RealtimeStats};
pub use schedule::{cue_channel, CueMsg, CueReceiver, CueScheduler, Pushed, SchedulerStats};
pub use sink::{
    open, write_wav, CueOutput, OutputReport, SinkSpec, WavReport, WavSink, WavSinkThread,
};
pub use synth::{Cue, CueSynth, SynthCounts};
