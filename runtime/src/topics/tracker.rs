//! `fencing tracker`: a standalone process that publishes a simulated tracker stream, so that
//! the runtime can run in a second process exactly as against a real tracker bridge.
//!
//! A synthetic player ([`SyntheticPlayer`] with a [`Strategy`]) moves a kinematic bat by its
//! actions at 100 Hz, as in a game (the robot's bat parked out of the way: there is no robot
//! in this process); the [`SimulatedTracker`] samples that true trajectory at 250 Hz with its
//! Vive-like noise, latency, offsets and dropouts; each sample is published on the iceoryx2
//! service `fencing/tracker/<name>` ([`TrackerPublisher`]) when its timestamp comes due on the
//! host's monotonic clock. The deadlines are absolute (the sample's own stamp), so lateness
//! never accumulates: a late sample is published at once and the next is due on time again.
//!
//! With the simulated clock the same stream is produced as fast as the CPU allows, stamped
//! from 1 s, for recordings (`--record`) and tests.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use fencing_game::glamx::{DPose3, DQuat, DVec3};
use fencing_game::{Arena, BatEnds, BatState, TipEnd, Vec3};
use fencing_policies::attackers::{HumanMotion, PersonModel, PersonPopulation, Strategy, SyntheticAttacker, SyntheticPlayer};
use fencing_policies::{ActionScale, Observation, Policy};
use fencing_tracking::clock::{monotonic_now_ns, sleep_until_ns};
use fencing_tracking::{
    BatTrajectory, SimulatedTracker, SimulatedTrackerConfig, TrackerMount, TrackerPublisher, TrackerSample,
};
use serde::Serialize;

/// The synthetic player's tick, seconds: the runtime's 100 Hz.
pub const PLAYER_TICK_S: f64 = 0.01;

/// Poses of the true bat kept for the tracker to look back at (latency and jitter): 0.64 s.
const HISTORY_TICKS: usize = 64;

/// The robot's bat parked low and to the side, out of the target (no robot in this process).
fn parked_robot() -> BatEnds {
    BatEnds::new(Vec3::new(0.4, -0.6, 0.9), Vec3::new(0.4, -0.6, 0.2))
}

/// The bat's frame (origin at its centre, local z along it toward the tip for
/// [`TipEnd::PositiveZ`]) from its two ends. The roll about the bat's axis is not given by the
/// ends; the shortest rotation from the local z axis is used.
pub fn bat_pose_from_ends(ends: &BatEnds, tip_end: TipEnd) -> DPose3 {
    let d = |v: Vec3| DVec3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z));
    let (tip, grip) = (d(ends.tip), d(ends.grip));
    let toward_tip = (tip - grip).normalize_or(DVec3::Z);
    let local = match tip_end {
        TipEnd::PositiveZ => DVec3::Z,
        TipEnd::NegativeZ => -DVec3::Z,
    };
    DPose3::from_parts((tip + grip) * 0.5, DQuat::from_rotation_arc(local, toward_tip))
}

/// The player behind a trajectory (an enum, not a boxed policy, so the stream stays `Clone`).
#[derive(Debug, Clone)]
enum Player {
    Scripted(SyntheticPlayer),
    Person(Box<PersonModel>),
}

impl Player {
    fn policy(&mut self) -> &mut dyn Policy {
        match self {
            Player::Scripted(p) => p,
            Player::Person(p) => p.as_mut(),
        }
    }
}

/// The true bat of a synthetic player, stepped at 100 Hz and interpolated between ticks
/// (positions linearly, orientations by slerp). Times are seconds on the samples' clock.
#[derive(Debug, Clone)]
pub struct PlayerBatTrajectory {
    player: Player,
    target_centre_m: Vec3,
    tip_end: TipEnd,
    bat: BatEnds,
    previous: BatEnds,
    start_s: f64,
    ticks: u64,
    /// (time, pose) of the latest ticks, oldest first; never empty.
    history: VecDeque<(f64, DPose3)>,
}

impl PlayerBatTrajectory {
    /// A player (a strategy or the person model, drawn from the shipped population by `seed`),
    /// seeded, whose first tick is at `start_s`. With no game around it, the player sees the
    /// robot's bat parked below the target and hears no tones.
    pub fn new(player: impl Into<SyntheticAttacker>, seed: u64, arena: &Arena, tip_end: TipEnd, start_s: f64) -> Self {
        let mut player = match player.into() {
            SyntheticAttacker::Strategy(strategy) => Player::Scripted(SyntheticPlayer::new(strategy, arena, HumanMotion::default(), PLAYER_TICK_S as f32)),
            SyntheticAttacker::Person => Player::Person(Box::new(PersonModel::new(arena, &PersonPopulation::fitted(), PLAYER_TICK_S as f32))),
        };
        player.policy().reset(seed);
        // A synthetic player always has a guard to start from; the arena's centre otherwise.
        let bat = player.policy().start_bat().unwrap_or_else(|| {
            let c = arena.target.centre_m;
            BatEnds::new(c + Vec3::new(0.5, 0.0, 0.35), c + Vec3::new(0.5, 0.0, -0.35))
        });
        let mut history = VecDeque::with_capacity(HISTORY_TICKS);
        history.push_back((start_s, bat_pose_from_ends(&bat, tip_end)));
        Self { player, target_centre_m: arena.target.centre_m, tip_end, bat, previous: bat, start_s, ticks: 0, history }
    }

    /// The bat's ends now (after the latest tick).
    pub fn ends(&self) -> BatEnds {
        self.bat
    }

    /// Step the player until its latest tick is at or after `t_s`.
    pub fn advance_to(&mut self, t_s: f64) {
        // A bound so that a wild `t_s` cannot loop for ever: one hour of ticks per call.
        for _ in 0..360_000 {
            let latest = self.start_s + self.ticks as f64 * PLAYER_TICK_S;
            if latest >= t_s {
                return;
            }
            self.step();
        }
    }

    fn step(&mut self) {
        let state = BatState {
            ends: self.bat,
            tip_velocity_mps: (self.bat.tip - self.previous.tip) / PLAYER_TICK_S as f32,
            grip_velocity_mps: (self.bat.grip - self.previous.grip) / PLAYER_TICK_S as f32,
        };
        // No game clock in a standalone tracker: elapsed fraction 0, as the players' own tests.
        let obs = Observation::build(&state, &BatState::at_rest(parked_robot()), self.target_centre_m, 0.0);
        self.previous = self.bat;
        if let Ok(action) = self.player.policy().act(&obs) {
            self.bat = action.apply_to(&self.bat, ActionScale::ATTACKER);
        }
        self.ticks += 1;
        if self.history.len() == HISTORY_TICKS {
            self.history.pop_front();
        }
        let t = self.start_s + self.ticks as f64 * PLAYER_TICK_S;
        self.history.push_back((t, bat_pose_from_ends(&self.bat, self.tip_end)));
    }
}

impl BatTrajectory for PlayerBatTrajectory {
    fn bat_pose_at(&self, t_s: f64) -> DPose3 {
        let (first, last) = match (self.history.front(), self.history.back()) {
            (Some(f), Some(l)) => (*f, *l),
            _ => return DPose3::IDENTITY,
        };
        if t_s.is_nan() || t_s <= first.0 {
            return first.1;
        }
        if t_s >= last.0 {
            return last.1;
        }
        // Ticks are evenly spaced: index straight into the history.
        let k = (((t_s - first.0) / PLAYER_TICK_S).floor() as usize).min(self.history.len() - 2);
        let (t0, a) = self.history[k];
        let (t1, b) = self.history[k + 1];
        let u = ((t_s - t0) / (t1 - t0)).clamp(0.0, 1.0);
        DPose3::from_parts(a.translation.lerp(b.translation, u), a.rotation.slerp(b.rotation, u))
    }
}

/// A synthetic player observed by a simulated tracker: the stream `fencing tracker` publishes.
#[derive(Debug, Clone)]
pub struct SyntheticTrackerStream {
    trajectory: PlayerBatTrajectory,
    tracker: SimulatedTracker,
}

impl SyntheticTrackerStream {
    /// The stream of `strategy` played with `seed`, observed by a tracker of `config` (whose
    /// `start_time_ns` is also the player's first tick).
    pub fn new(strategy: impl Into<SyntheticAttacker>, seed: u64, config: SimulatedTrackerConfig) -> Result<Self, TrackerError> {
        let tracker = SimulatedTracker::new(config).map_err(|e| TrackerError::Options(e.to_string()))?;
        let arena = Arena::default();
        let trajectory =
            PlayerBatTrajectory::new(strategy, seed, &arena, config.mount.tip, config.start_time_ns as f64 * 1e-9);
        Ok(Self { trajectory, tracker })
    }

    /// The timestamp of the next sample, ns: its deadline.
    pub fn next_timestamp_ns(&self) -> u64 {
        self.tracker.next_timestamp_ns()
    }

    /// The next sample, stepping the player as far as the tracker needs.
    pub fn next_sample(&mut self) -> TrackerSample {
        self.trajectory.advance_to(self.tracker.next_timestamp_ns() as f64 * 1e-9);
        self.tracker.next_sample(&self.trajectory)
    }

    /// The true bat (ground truth) at `t_s`, within the last 0.64 s of play.
    pub fn true_bat_pose_at(&self, t_s: f64) -> DPose3 {
        self.trajectory.bat_pose_at(t_s)
    }

    /// The simulated tracker (its offsets and occlusion state are ground truth too).
    pub fn tracker(&self) -> &SimulatedTracker {
        &self.tracker
    }
}

/// Why `fencing tracker` could not run.
#[derive(Debug, thiserror::Error)]
pub enum TrackerError {
    /// An option is out of range.
    #[error("tracker: {0}")]
    Options(String),
    /// The iceoryx2 service failed.
    #[error("{0}")]
    Topic(#[from] fencing_tracking::TopicError),
    /// The recording could not be written.
    #[error("{path}: cannot write: {message}")]
    Record {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

/// Which clock paces the stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackerClock {
    /// The host's monotonic clock: each sample is published when its stamp comes due.
    Real,
    /// As fast as possible, stamped from 1 s.
    Simulated,
}

/// The options of `fencing tracker`.
#[derive(Debug, Clone)]
pub struct TrackerOptions {
    /// The synthetic player: a strategy or the person model.
    pub strategy: SyntheticAttacker,
    /// Seed of the player and the tracker.
    pub seed: u64,
    /// How long to stream, seconds; `None` until stopped (SIGINT / SIGTERM).
    pub duration_s: Option<f64>,
    /// Samples per second.
    pub rate_hz: f64,
    /// The iceoryx2 service, `fencing/tracker/<name>`; `None` publishes nothing (with
    /// `record`, a recording only).
    pub service: Option<String>,
    /// Also write every sample to this CSV (the input format of `fencing track`).
    pub record: Option<PathBuf>,
    /// The pacing clock.
    pub clock: TrackerClock,
    /// For latency measurement only: overwrite each sample's timestamp with the monotonic
    /// time just before it is sent.
    pub stamp_at_send: bool,
}

impl Default for TrackerOptions {
    fn default() -> Self {
        Self {
            strategy: SyntheticAttacker::Strategy(Strategy::Stab),
            seed: 0,
            duration_s: None,
            rate_hz: 250.0,
            service: Some(fencing_tracking::DEFAULT_TRACKER_SERVICE.to_owned()),
            record: None,
            clock: TrackerClock::Real,
            stamp_at_send: false,
        }
    }
}

/// What a `fencing tracker` run did.
#[derive(Debug, Clone, Serialize)]
pub struct TrackerReport {
    /// The service, if any.
    pub service: Option<String>,
    /// The strategy's name.
    pub strategy: String,
    /// The seed.
    pub seed: u64,
    /// Samples produced (and published).
    pub samples: u64,
    /// Samples whose publication came more than one period after their stamp (real clock).
    pub late_samples: u64,
    /// The largest delay from a sample's stamp to its publication, microseconds (real clock).
    pub max_lateness_us: f64,
    /// Subscribers the last sample was delivered to.
    pub subscribers_at_end: usize,
    /// Dead iceoryx2 nodes whose stale resources were removed before opening.
    pub dead_nodes_removed: u64,
    /// Whether SIGINT / SIGTERM ended the run.
    pub stopped_by_signal: bool,
}

/// The sample count of `duration_s` at `rate_hz`, or `None` for no limit.
fn sample_limit(options: &TrackerOptions) -> Result<Option<u64>, TrackerError> {
    match options.duration_s {
        None => Ok(None),
        Some(d) if (0.0..=1e7).contains(&d) => Ok(Some((d * options.rate_hz).round() as u64)),
        Some(d) => Err(TrackerError::Options(format!("--duration {d}: must be a number of seconds in [0, 1e7]"))),
    }
}

/// Run `fencing tracker`. `on_ready` is called once the service is open, before the first
/// sample (the command prints a line there, so that a parent process knows when to expect
/// samples).
pub fn run_tracker(options: &TrackerOptions, on_ready: impl FnOnce(&str)) -> Result<TrackerReport, TrackerError> {
    let limit = sample_limit(options)?;
    if options.service.is_none() && options.record.is_none() {
        return Err(TrackerError::Options("nothing to do: neither a service nor a recording".into()));
    }
    let mut publisher = match &options.service {
        Some(name) => Some(TrackerPublisher::open_handling_signals(name)?),
        None => None,
    };
    let mut record = match &options.record {
        Some(path) => Some(crate::offline::track::SampleCsvWriter::create(path).map_err(|message| TrackerError::Record {
            path: path.clone(),
            message,
        })?),
        None => None,
    };
    let lead_ns = 20_000_000; // the first sample 20 ms after start-up
    let start_time_ns = match options.clock {
        TrackerClock::Real => monotonic_now_ns().saturating_add(lead_ns),
        // From 1 s, so that measurement times (stamp − latency) are never negative.
        TrackerClock::Simulated => 1_000_000_000,
    };
    let config = SimulatedTrackerConfig {
        seed: options.seed,
        rate_hz: options.rate_hz,
        start_time_ns,
        mount: TrackerMount::default(),
        ..SimulatedTrackerConfig::default()
    };
    let mut stream = SyntheticTrackerStream::new(options.strategy, options.seed, config)?;
    let period_ns = 1e9 / options.rate_hz;
    let mut report = TrackerReport {
        service: options.service.clone(),
        strategy: options.strategy.name().to_owned(),
        seed: options.seed,
        samples: 0,
        late_samples: 0,
        max_lateness_us: 0.0,
        subscribers_at_end: 0,
        dead_nodes_removed: publisher.as_ref().map_or(0, |p| p.cleanup_report().removed),
        stopped_by_signal: false,
    };
    on_ready(options.service.as_deref().unwrap_or("(no service)"));

    while limit.is_none_or(|n| report.samples < n) {
        if publisher.as_ref().is_some_and(TrackerPublisher::termination_requested) {
            report.stopped_by_signal = true;
            break;
        }
        let due_ns = stream.next_timestamp_ns();
        if options.clock == TrackerClock::Real {
            sleep_until_ns(due_ns);
            let late_ns = monotonic_now_ns().saturating_sub(due_ns) as f64;
            report.max_lateness_us = report.max_lateness_us.max(late_ns * 1e-3);
            if late_ns > period_ns {
                report.late_samples += 1;
            }
        }
        let mut sample = stream.next_sample();
        if options.stamp_at_send {
            sample.timestamp_ns = monotonic_now_ns();
        }
        if let Some(p) = publisher.as_mut() {
            report.subscribers_at_end = p.publish(&sample)?;
        }
        if let (Some(w), Some(path)) = (record.as_mut(), options.record.as_ref()) {
            w.write(&sample).map_err(|message| TrackerError::Record { path: path.clone(), message })?;
        }
        report.samples += 1;
    }
    if let (Some(w), Some(path)) = (record, options.record.as_ref()) {
        w.finish().map_err(|message| TrackerError::Record { path: path.clone(), message })?;
    }
    Ok(report)
}

/// Write `samples` in `fencing track`'s input format (a helper for tests and tools).
pub fn write_samples_csv(path: &Path, samples: &[TrackerSample]) -> Result<(), String> {
    let mut w = crate::offline::track::SampleCsvWriter::create(path)?;
    for s in samples {
        w.write(s)?;
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pose_from_the_ends_puts_the_ends_back() {
        let ends = BatEnds::new(Vec3::new(1.2, 0.1, 1.4), Vec3::new(1.5, -0.2, 0.8));
        let mount = TrackerMount::default();
        let pose = bat_pose_from_ends(&ends, TipEnd::PositiveZ);
        let tracker = mount.tracker_pose_from_bat_pose(&pose);
        let (tip, grip) = mount.ends_from_tracker_pose(&tracker);
        let length = f64::from((ends.tip - ends.grip).length());
        // The mount's bat is 0.70 m; the ends are placed at ±0.35 along the true axis.
        let axis = (tip - grip).normalize();
        let true_axis = DVec3::new(-0.3, 0.3, 0.6).normalize();
        assert!((axis - true_axis).length() < 1e-6, "{axis:?}");
        assert!(((tip - grip).length() - 0.70).abs() < 1e-9, "length {length}");
    }

    #[test]
    fn the_person_model_holds_a_trackers_bat_too() {
        // `fencing tracker --strategy person`: seeded like any player, and the person strikes
        // at the (parked robot's) target, so its bat comes to within a radius of the centre.
        assert_eq!("person".parse::<SyntheticAttacker>(), Ok(SyntheticAttacker::Person));
        assert!("tickle".parse::<SyntheticAttacker>().unwrap_err().contains("person"));
        let arena = Arena::default();
        let run = |seed| {
            let mut t = PlayerBatTrajectory::new(SyntheticAttacker::Person, seed, &arena, TipEnd::PositiveZ, 0.0);
            (1..=1000).map(|k| { t.advance_to(k as f64 * PLAYER_TICK_S); t.ends() }).collect::<Vec<_>>()
        };
        let a = run(3);
        assert_eq!(a, run(3), "same seed, same bat");
        assert_ne!(a, run(4));
        let c = arena.target.centre_m;
        let nearest = a.iter().map(|e| (fencing_policies::geometry::closest_point_on_segment(c, e.grip, e.tip).0 - c).length()).fold(f32::INFINITY, f32::min);
        assert!(nearest < arena.target.radius_m, "the person's bat came within {nearest} m of the centre");
    }

    #[test]
    fn the_stream_is_seeded_ordered_and_follows_the_player() {
        let config = SimulatedTrackerConfig { seed: 5, ..SimulatedTrackerConfig::default() };
        let run = |seed| {
            let mut s = SyntheticTrackerStream::new(Strategy::Stab, seed, config).unwrap();
            (0..2500).map(|_| s.next_sample()).collect::<Vec<_>>()
        };
        let a = run(5);
        assert_eq!(a, run(5), "same seed, same stream");
        assert_ne!(a, run(6));
        assert!(a.windows(2).all(|w| w[1].sequence == w[0].sequence + 1 && w[1].timestamp_ns > w[0].timestamp_ns));
        // 10 s at 250 Hz, and the bat moves (a stab reaches the target).
        assert!((a[2499].timestamp_ns as f64 * 1e-9 - 9.996).abs() < 1e-3);
        let xs: Vec<f64> = a.iter().filter(|s| s.is_usable()).map(|s| s.position_m[0]).collect();
        let spread = xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min);
        assert!(spread > 0.1, "the tracker moves with the player: {spread} m");
    }
}
