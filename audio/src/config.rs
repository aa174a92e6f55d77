//! The cue parameters as one value, loadable from TOML like the rules, and checked once.
//!
//! Everything the synthesiser and the scheduler need in samples is derived here
//! ([`CueConfig::params`]), so that neither the tick nor the audio callback converts units or
//! meets an invalid value. Defaults are the seed's (section 4.3.1: 440 Hz while the person
//! scores, 300 Hz on a penalty) plus the choices this crate documents:
//!
//! - **Ramps**: 5 ms raised-cosine attack and release, so that a tone gated per 10 ms tick
//!   starts and stops without a click yet still begins within half a tick of its score event.
//! - **Penalty hold**: a penalty sounds for at least 100 ms (ten ticks) from its tick and, while
//!   it sounds, silences the score tone: a −10 lasts a single tick under the default rules, and
//!   a 10 ms blip would be easy to miss, while the person must hear it. Penalties on nearby
//!   ticks extend the hold (100 ms from the last one).
//! - **Linger**: the seed gives no sound for the +10 linger award. The default is a short rising
//!   chirp (660 → 990 Hz over 150 ms), distinct from both tones; [`LingerCue::ScoreTone`] plays
//!   the score tone for a while instead, and [`LingerCue::Silent`] nothing.
//! - **Priority**: penalty > linger > score. Exactly one voice is gated on at any time and a
//!   switch is a crossfade of the two ramps, so the output never exceeds `level`.

use serde::{Deserialize, Serialize};

use crate::AudioError;

/// What the person hears when the robot's lingering earns them +10.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LingerCue {
    /// A linear frequency sweep, phase-continuous, with the usual ramps.
    Chirp {
        /// Start frequency, Hz.
        from_hz: f32,
        /// End frequency, Hz.
        to_hz: f32,
        /// Length of the sweep, milliseconds.
        duration_ms: f32,
    },
    /// The score tone, held on for this long whatever the score gate says.
    ScoreTone {
        /// How long, milliseconds.
        duration_ms: f32,
    },
    /// No sound.
    Silent,
}

impl Default for LingerCue {
    fn default() -> Self {
        LingerCue::Chirp {
            from_hz: 660.0,
            to_hz: 990.0,
            duration_ms: 150.0,
        }
    }
}

/// The cues' parameters. `Default` is the seed's tones with this crate's documented choices.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CueConfig {
    /// Output sample rate, Hz. Default 48 000.
    pub sample_rate: u32,
    /// Game ticks per second; tick k starts at sample `k * sample_rate / tick_hz`. Default 100.
    pub tick_hz: u32,
    /// Peak amplitude of every tone, full scale = 1.0. Default 0.25 (−12 dBFS); the loudness in
    /// the room is the amplifier's business.
    pub level: f32,
    /// Attack and release ramp (raised cosine), milliseconds. Default 5.
    pub ramp_ms: f32,
    /// Tone while the person scores, Hz. Seed: 440.
    pub score_hz: f32,
    /// Tone on a penalty, Hz. Seed: 300.
    pub penalty_hz: f32,
    /// How long a penalty tone sounds from its tick, milliseconds (at least one tick). Default 100.
    pub penalty_hold_ms: f32,
    /// The linger cue.
    pub linger: LingerCue,
    /// Slots in the queue from the tick to the audio side (one message per tick). Default 1024
    /// (10 s of ticks): it fills only when the audio side has stopped draining.
    pub queue_capacity: usize,
    /// Realtime path only: with no message for this long the score tone is gated off, so that a
    /// stalled or finished loop does not leave a tone sounding. Default 50 ms (five ticks).
    pub stale_ms: f32,
    /// Sound device only: frames per device callback asked of the host (it holds two). Default
    /// 1024 (21.3 ms at 48 kHz): measured through PulseAudio on this two-core machine
    /// (`tests/device_capture.rs`, README), 256 frames let the server run dry hundreds of times
    /// in a 20 s game (dropouts, heard as clicks) and 1024 none, at a push → onset latency of
    /// about 30 ms median. A machine that shows no dropouts at 256 can take it for ~6 ms.
    pub device_buffer_frames: u32,
}

impl Default for CueConfig {
    fn default() -> Self {
        Self {
            sample_rate: 48_000,
            tick_hz: 100,
            level: 0.25,
            ramp_ms: 5.0,
            score_hz: 440.0,
            penalty_hz: 300.0,
            penalty_hold_ms: 100.0,
            linger: LingerCue::default(),
            queue_capacity: 1024,
            stale_ms: 50.0,
            device_buffer_frames: 1024,
        }
    }
}

/// [`CueConfig`] in the units the synthesiser uses: samples and cycles per sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynthParams {
    /// Sample rate, Hz.
    pub sample_rate: u32,
    /// Ticks per second.
    pub tick_hz: u32,
    /// Peak amplitude.
    pub level: f32,
    /// Ramp length, samples (≥ 1).
    pub ramp_samples: u32,
    /// Score tone, cycles per sample.
    pub score_inc: f64,
    /// Penalty tone, cycles per sample.
    pub penalty_inc: f64,
    /// Penalty hold, samples (≥ one tick).
    pub penalty_hold_samples: u64,
    /// Linger cue in samples.
    pub linger: LingerParams,
    /// Realtime stale timeout, samples.
    pub stale_samples: u64,
}

/// [`LingerCue`] in samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LingerParams {
    /// A sweep from `from_inc` to `to_inc` cycles per sample over `samples`.
    Chirp {
        /// Start, cycles per sample.
        from_inc: f64,
        /// End, cycles per sample.
        to_inc: f64,
        /// Length, samples (≥ 1).
        samples: u64,
    },
    /// The score voice held on for `samples`.
    ScoreTone {
        /// Length, samples (≥ 1).
        samples: u64,
    },
    /// Nothing.
    Silent,
}

fn field_err(field: &'static str, value: impl ToString, reason: &'static str) -> AudioError {
    AudioError::Config {
        field,
        value: value.to_string(),
        reason,
    }
}

impl CueConfig {
    /// Check every field; every constructor in this crate calls it.
    pub fn validate(&self) -> Result<(), AudioError> {
        self.params().map(|_| ())
    }

    /// Derived parameters, or the first field out of range.
    pub fn params(&self) -> Result<SynthParams, AudioError> {
        if !(8_000..=384_000).contains(&self.sample_rate) {
            return Err(field_err(
                "sample_rate",
                self.sample_rate,
                "must be 8000..=384000 Hz",
            ));
        }
        if !(1..=1000).contains(&self.tick_hz) {
            return Err(field_err("tick_hz", self.tick_hz, "must be 1..=1000"));
        }
        if !(self.level.is_finite() && (0.0..=1.0).contains(&self.level)) {
            return Err(field_err(
                "level",
                self.level,
                "must be in 0..=1 (full scale)",
            ));
        }
        let sr = f64::from(self.sample_rate);
        let nyquist = sr / 2.0;
        let ms_to_samples = |ms: f32| (f64::from(ms) * sr / 1000.0).round() as u64;
        if !(self.ramp_ms.is_finite() && self.ramp_ms > 0.0 && self.ramp_ms <= 100.0) {
            return Err(field_err(
                "ramp_ms",
                self.ramp_ms,
                "must be > 0 and ≤ 100 ms",
            ));
        }
        let freq = |field: &'static str, hz: f32| -> Result<f64, AudioError> {
            if hz.is_finite() && hz > 0.0 && f64::from(hz) < nyquist {
                Ok(f64::from(hz) / sr)
            } else {
                Err(field_err(
                    field,
                    hz,
                    "must be > 0 Hz and below half the sample rate",
                ))
            }
        };
        let dur = |field: &'static str, ms: f32| -> Result<u64, AudioError> {
            if ms.is_finite() && (0.0..=60_000.0).contains(&ms) {
                Ok(ms_to_samples(ms))
            } else {
                Err(field_err(field, ms, "must be in 0..=60000 ms"))
            }
        };
        let score_inc = freq("score_hz", self.score_hz)?;
        let penalty_inc = freq("penalty_hz", self.penalty_hz)?;
        let tick_samples = u64::from(self.sample_rate / self.tick_hz).max(1);
        let penalty_hold_samples = dur("penalty_hold_ms", self.penalty_hold_ms)?.max(tick_samples);
        let linger = match self.linger {
            LingerCue::Chirp {
                from_hz,
                to_hz,
                duration_ms,
            } => LingerParams::Chirp {
                from_inc: freq("linger.from_hz", from_hz)?,
                to_inc: freq("linger.to_hz", to_hz)?,
                samples: dur("linger.duration_ms", duration_ms)?.max(1),
            },
            LingerCue::ScoreTone { duration_ms } => LingerParams::ScoreTone {
                samples: dur("linger.duration_ms", duration_ms)?.max(1),
            },
            LingerCue::Silent => LingerParams::Silent,
        };
        if !(1..=1 << 20).contains(&self.queue_capacity) {
            return Err(field_err(
                "queue_capacity",
                self.queue_capacity,
                "must be 1..=1048576",
            ));
        }
        if !(16..=16_384).contains(&self.device_buffer_frames) {
            return Err(field_err(
                "device_buffer_frames",
                self.device_buffer_frames,
                "must be 16..=16384",
            ));
        }
        if !(self.stale_ms.is_finite() && self.stale_ms > 0.0 && self.stale_ms <= 60_000.0) {
            return Err(field_err(
                "stale_ms",
                self.stale_ms,
                "must be > 0 and ≤ 60000 ms",
            ));
        }
        Ok(SynthParams {
            sample_rate: self.sample_rate,
            tick_hz: self.tick_hz,
            level: self.level,
            ramp_samples: (ms_to_samples(self.ramp_ms).max(1)).min(u64::from(u32::MAX)) as u32,
            score_inc,
            penalty_inc,
            penalty_hold_samples,
            linger,
            stale_samples: ms_to_samples(self.stale_ms).max(1),
        })
    }

    /// The first sample of tick `k`: `k * sample_rate / tick_hz`, exact (integer) arithmetic.
    pub fn tick_start_sample(&self, k: u64) -> u64 {
        tick_start_sample(self.sample_rate, self.tick_hz, k)
    }
}

/// `k * sample_rate / tick_hz` without overflow (saturating at `u64::MAX`).
pub fn tick_start_sample(sample_rate: u32, tick_hz: u32, k: u64) -> u64 {
    let v = u128::from(k) * u128::from(sample_rate) / u128::from(tick_hz.max(1));
    u64::try_from(v).unwrap_or(u64::MAX)
}
