//! Where the person's bat is: the one job of this crate is to turn tracker samples into an
//! estimate of the person's bat (both ends, with velocities) at the tick's time.
//!
//! - [`clock`]: the host's monotonic clock, the clock of every sample's timestamp.
//! - [`sample`]: the tracker sample, plain `#[repr(C)]` data that can cross processes as it
//!   is, with a validity state mirroring OpenVR's.
//! - [`mount`]: the fixed transform from the tracker on the bat to the bat's two ends.
//! - [`simulated`]: a Vive-like simulated tracker (rate, jitter, latency, noise, offsets,
//!   occlusion dropouts, offset jumps), seeded and deterministic.
//! - [`kalman`]: the constant-velocity Kalman filter for one point and the RTS smoother, the
//!   same computation as filterpy's (checked against `fixtures/kalman_reference.json`).
//! - [`filter`]: the bat filter — gating, re-acquisition, stale tracks, prediction to the
//!   tick to cancel latency.
//! - [`smoother`]: offline filtering and smoothing of a recorded stream.
//! - [`topics`]: the iceoryx2 services `fencing/tracker/…` (publisher, subscriber with loss
//!   and order counts, clean start after a crashed peer).
//!
//! It is not where scoring or control happen; the `fencing tracker` / `fencing track`
//! commands build on these types in the runtime.

pub mod clock;
pub mod filter;
pub mod heart_rate;
pub mod kalman;
pub mod mount;
pub mod sample;
pub mod simulated;
pub mod smoother;
pub mod topics;

pub use clock::monotonic_now_ns;
pub use filter::{
    BatEstimate, BatFilter, BatFilterConfig, FilterCounters, SampleOutcome, TrackStatus,
};
pub use kalman::{rts_smooth, ConstantVelocityKalman};
pub use mount::TrackerMount;
pub use sample::{TrackerSample, TrackingValidity};
pub use simulated::{BatTrajectory, SimulatedTracker, SimulatedTrackerConfig, SimulatedTrackerError};
pub use smoother::{smooth_samples, SmoothedBatPoint};
pub use heart_rate::{HeartRateNotification, HeartRatePublisher, HeartRateSubscriber, DEFAULT_HEART_RATE_SERVICE};
pub use topics::{
    cleanup_dead_nodes, CleanupReport, StreamCounters, TopicError, TopicPayload, TopicPublisher, TopicSubscriber,
    TrackerPublisher, TrackerSubscriber, DEFAULT_TRACKER_SERVICE,
};
