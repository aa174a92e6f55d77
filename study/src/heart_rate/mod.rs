//! Heart rate: the sensor's packets, the samples a session records, and where they come from.
//!
//! - [`measurement`]: the Bluetooth Heart Rate Measurement characteristic (0x2A37) parser.
//! - [`simulated`]: a seeded sensor whose rate follows exertion and arousal with
//!   first-order-plus-dead-time dynamics, for testing mode.
//!
//! A session asks its [`HeartRateSource`] for the samples of each stretch of time (a baseline, a
//! game, a break) together with what the participant was doing. A real device source would hand
//! back the notifications it received in that stretch; the simulated one computes them. A
//! second in which the sensor gave no usable rate is a sample with `dropout = true`, so that
//! gaps are in the record rather than silently skipped.

pub mod measurement;
pub mod simulated;

use fencing_game::Frame;
use serde::{Deserialize, Serialize};

pub use measurement::{
    parse_heart_rate_measurement, HeartRateMeasurement, HeartRateParseError, SensorContact,
};
pub use simulated::{SimulatedHeartRate, SimulatedHeartRateConfig};

/// One heart-rate sample of a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeartRateSample {
    /// Session time of the sample, seconds from the session's start.
    pub session_time_s: f64,
    /// Heart rate, beats per minute; `None` in a dropout.
    pub rate_bpm: Option<u16>,
    /// Skin contact as the sensor reported it.
    pub contact: SensorContact,
    /// Accumulated energy expended, kilojoules, if the sensor sends it.
    pub energy_expended_kj: Option<u16>,
    /// RR intervals carried by this sample, seconds.
    pub rr_intervals_s: Vec<f64>,
    /// The sensor gave no usable rate for this sample's second (no notification, or no contact).
    pub dropout: bool,
}

impl HeartRateSample {
    /// A sample from a parsed notification received at `session_time_s`. A notification whose
    /// sensor reports no skin contact is a dropout: its rate is not a heart rate.
    pub fn from_measurement(session_time_s: f64, m: &HeartRateMeasurement) -> Self {
        let dropout = m.contact == SensorContact::NotDetected;
        HeartRateSample {
            session_time_s,
            rate_bpm: if dropout { None } else { Some(m.rate_bpm) },
            contact: m.contact,
            energy_expended_kj: m.energy_expended_kj,
            rr_intervals_s: m.rr_intervals_s(),
            dropout,
        }
    }
}

/// What the participant is doing over a stretch of time; the simulated sensor's input.
#[derive(Debug, Clone, Copy)]
pub enum Activity<'a> {
    /// Sitting still (the resting baseline).
    Sitting,
    /// Walking (the walking baseline).
    Walking,
    /// Standing between games, answering questionnaires, listening to instructions.
    Standing,
    /// Moving the bat gently to find the target (familiarisation).
    Familiarisation,
    /// Playing a game: the frames say how fast the person's bat moved and what the score did.
    Playing {
        /// The game's frames, 100 Hz.
        frames: &'a [Frame],
        /// Tick length, seconds.
        tick_s: f64,
    },
}

impl Activity<'_> {
    /// The name used in the store and the exports.
    pub fn phase_name(&self) -> &'static str {
        match self {
            Activity::Sitting => "baseline_sit",
            Activity::Walking => "baseline_walk",
            Activity::Standing => "standing",
            Activity::Familiarisation => "familiarisation",
            Activity::Playing { .. } => "game",
        }
    }
}

/// Where a session's heart-rate samples come from.
pub trait HeartRateSource {
    /// `simulated`, `ble:<device>`, …: recorded with each sample.
    fn name(&self) -> &str;
    /// The samples over session time `[start_s, start_s + duration_s)`, during which the
    /// participant did `activity`, oldest first.
    fn collect(
        &mut self,
        start_s: f64,
        duration_s: f64,
        activity: Activity<'_>,
    ) -> Vec<HeartRateSample>;
}

/// No sensor connected (or the BLE source not built): the session runs without heart rate.
/// The session records `none` as its source, so an analysis sees that the rates are missing
/// rather than zero; no sample, not even a dropout, is invented.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoSensor;

impl HeartRateSource for NoSensor {
    fn name(&self) -> &str {
        "none"
    }
    fn collect(
        &mut self,
        _start_s: f64,
        _duration_s: f64,
        _activity: Activity<'_>,
    ) -> Vec<HeartRateSample> {
        Vec::new()
    }
}
