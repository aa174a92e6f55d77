//! Offline smoothing of a recorded tracker stream: the filter forward, the RTS smoother back.
//!
//! For analysis only (it allocates per sample). Each segment between two (re-)initialisations
//! of the filter is smoothed on its own: a re-initialisation is a new track, not a transition
//! the model can explain, so the smoother must not carry information across it.

use fencing_game::glamx::DVec3;
use serde::{Deserialize, Serialize};

use crate::filter::{BatFilter, BatFilterConfig, SampleOutcome};
use crate::kalman::{
    process_noise, rts_smooth, transition_matrix, StateCovariance, StateVector,
};
use crate::sample::TrackerSample;

/// The smoothed bat at one accepted sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SmoothedBatPoint {
    /// The sample's timestamp, ns.
    pub timestamp_ns: u64,
    /// The sample's sequence number.
    pub sequence: u64,
    /// The time the pose describes (timestamp − assumed latency), ns.
    pub measurement_time_ns: i64,
    /// Which track segment (0, 1, …) the point belongs to; a new one starts at every
    /// (re-)initialisation.
    pub segment: u32,
    /// Tip position, metres.
    pub tip_position_m: [f64; 3],
    /// Tip velocity, m/s.
    pub tip_velocity_m_per_s: [f64; 3],
    /// Grip position, metres.
    pub grip_position_m: [f64; 3],
    /// Grip velocity, m/s.
    pub grip_velocity_m_per_s: [f64; 3],
    /// RMS over the axes of the tip position's standard deviation, metres.
    pub tip_position_std_m: f64,
    /// RMS over the axes of the grip position's standard deviation, metres.
    pub grip_position_std_m: f64,
}

/// One end's forward pass over one segment, for the smoother.
#[derive(Default)]
struct EndHistory {
    xs: Vec<StateVector>,
    ps: Vec<StateCovariance>,
    fs: Vec<StateCovariance>,
    qs: Vec<StateCovariance>,
}

impl EndHistory {
    fn push(&mut self, x: StateVector, p: StateCovariance, f: StateCovariance, q: StateCovariance) {
        self.xs.push(x);
        self.ps.push(p);
        self.fs.push(f);
        self.qs.push(q);
    }
}

fn std_of(p: &StateCovariance) -> f64 {
    ((p[(0, 0)] + p[(2, 2)] + p[(4, 4)]) / 3.0).max(0.0).sqrt()
}

/// Filter `samples` with a [`BatFilter`] of `config` and smooth every track segment with the
/// RTS smoother. One point per accepted sample, in order. Samples the filter rejects give no
/// point.
pub fn smooth_samples(config: &BatFilterConfig, samples: &[TrackerSample]) -> Vec<SmoothedBatPoint> {
    let mut filter = BatFilter::new(*config);
    let mut out = Vec::new();
    let mut segment_start = 0usize;
    let mut segment: u32 = 0;
    let mut tip = EndHistory::default();
    let mut grip = EndHistory::default();
    let mut last_time_ns: Option<i128> = None;

    let flush = |out: &mut Vec<SmoothedBatPoint>, start: usize, tip: &mut EndHistory, grip: &mut EndHistory| {
        // If the smoother cannot invert (it cannot happen with Q, R > 0), the filtered values
        // already in the histories are kept: a filtered estimate beats none.
        rts_smooth(&mut tip.xs, &mut tip.ps, &tip.fs, &tip.qs);
        rts_smooth(&mut grip.xs, &mut grip.ps, &grip.fs, &grip.qs);
        for (i, point) in out[start..].iter_mut().enumerate() {
            let (xt, xg) = (tip.xs[i], grip.xs[i]);
            point.tip_position_m = [xt[0], xt[2], xt[4]];
            point.tip_velocity_m_per_s = [xt[1], xt[3], xt[5]];
            point.grip_position_m = [xg[0], xg[2], xg[4]];
            point.grip_velocity_m_per_s = [xg[1], xg[3], xg[5]];
            point.tip_position_std_m = std_of(&tip.ps[i]);
            point.grip_position_std_m = std_of(&grip.ps[i]);
        }
        *tip = EndHistory::default();
        *grip = EndHistory::default();
    };

    for sample in samples {
        let outcome = filter.update(sample);
        let new_segment = match outcome {
            SampleOutcome::Initialised | SampleOutcome::Reacquired => true,
            SampleOutcome::Accepted { .. } => false,
            _ => continue,
        };
        let Some(track) = filter.track() else { continue };
        if new_segment && !tip.xs.is_empty() {
            flush(&mut out, segment_start, &mut tip, &mut grip);
            segment_start = out.len();
            segment += 1;
        }
        let (f, q_tip, q_grip) = match (new_segment, last_time_ns) {
            (false, Some(t_prev)) => {
                let dt_s = (track.measurement_time_ns - t_prev) as f64 * 1e-9;
                (
                    transition_matrix(dt_s),
                    process_noise(dt_s, track.tip.acceleration_variance_m2_per_s4),
                    process_noise(dt_s, track.grip.acceleration_variance_m2_per_s4),
                )
            }
            _ => (StateCovariance::identity(), StateCovariance::zeros(), StateCovariance::zeros()),
        };
        tip.push(track.tip.x, track.tip.p, f, q_tip);
        grip.push(track.grip.x, track.grip.p, f, q_grip);
        last_time_ns = Some(track.measurement_time_ns);
        out.push(SmoothedBatPoint {
            timestamp_ns: sample.timestamp_ns,
            sequence: sample.sequence,
            // Clamped, not wrapped: a timestamp near u64::MAX must not come out negative.
            measurement_time_ns: track.measurement_time_ns.clamp(i128::from(i64::MIN), i128::from(i64::MAX)) as i64,
            segment,
            tip_position_m: track.tip.position_m(),
            tip_velocity_m_per_s: track.tip.velocity_m_per_s(),
            grip_position_m: track.grip.position_m(),
            grip_velocity_m_per_s: track.grip.velocity_m_per_s(),
            tip_position_std_m: std_of(&track.tip.p),
            grip_position_std_m: std_of(&track.grip.p),
        });
    }
    if !tip.xs.is_empty() {
        flush(&mut out, segment_start, &mut tip, &mut grip);
    }
    out
}

/// The smoothed tip and grip of a point as glam vectors, metres.
pub fn ends_of(point: &SmoothedBatPoint) -> (DVec3, DVec3) {
    (DVec3::from_array(point.tip_position_m), DVec3::from_array(point.grip_position_m))
}
