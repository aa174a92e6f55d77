//! The person's side of a tick: where the person's bat really is (in simulation) and where the
//! tracker says it is.
//!
//! On the real system only the tracker's estimate exists. In simulation a synthetic player
//! moves a kinematic bat; a simulated Vive samples that true motion (noise, latency, dropouts,
//! offset jumps); the Kalman filter turns the samples into the estimate the policy and the
//! rules see. The truth is kept beside the estimate so that scoring error can be measured.
//! Nothing in the tick knows which of the two it has (ros2_control's habit).

use fencing_game::{Arena, BatEnds, BatState, Rot3, TipEnd, Vec3};
use fencing_policies::{Action, ActionScale, Observation, Policy, PolicyError};
use fencing_tracking::{BatFilter, BatTrajectory, SimulatedTracker, TrackStatus, TrackerSample, TrackerSubscriber};
use glamx::{DPose3, DQuat, DVec3};

use super::attacker_arm::AttackerArm;

/// What the loop knows of the person's bat at a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonSense {
    /// The tracker's estimate predicted to the tick (None: no track yet).
    pub estimate: Option<BatState>,
    /// The estimate's status.
    pub status: TrackStatus,
    /// Age of the last accepted measurement, s.
    pub measurement_age_s: f64,
    /// The true bat (simulation only).
    pub truth: Option<BatState>,
}

/// How many ticks of true motion are kept for the tracker to sample with its latency: 32
/// ticks (0.32 s), well beyond the 20 ms latency and any jitter.
const HISTORY_TICKS: usize = 32;

/// The true bat's recent motion, one entry per tick start, interpolated between ticks.
#[derive(Debug, Clone)]
struct TrueMotion {
    times_s: [f64; HISTORY_TICKS],
    bats: [BatEnds; HISTORY_TICKS],
    len: usize,
    head: usize,
    tip: TipEnd,
}

impl TrueMotion {
    fn new(tip: TipEnd, t_s: f64, bat: BatEnds) -> Self {
        Self { times_s: [t_s; HISTORY_TICKS], bats: [bat; HISTORY_TICKS], len: 1, head: 0, tip }
    }

    fn push(&mut self, t_s: f64, bat: BatEnds) {
        self.head = (self.head + 1) % HISTORY_TICKS;
        self.times_s[self.head] = t_s;
        self.bats[self.head] = bat;
        self.len = (self.len + 1).min(HISTORY_TICKS);
    }

    fn at(&self, back: usize) -> (f64, BatEnds) {
        let i = (self.head + HISTORY_TICKS - back) % HISTORY_TICKS;
        (self.times_s[i], self.bats[i])
    }

    fn ends_at(&self, t_s: f64) -> BatEnds {
        let (t_new, b_new) = self.at(0);
        if t_s >= t_new {
            return b_new;
        }
        for back in 1..self.len {
            let (t0, b0) = self.at(back);
            if t_s >= t0 {
                let (t1, b1) = self.at(back - 1);
                let a = ((t_s - t0) / (t1 - t0).max(1e-12)) as f32;
                return BatEnds::new(b0.tip.lerp(b1.tip, a), b0.grip.lerp(b1.grip, a));
            }
        }
        self.at(self.len - 1).1
    }
}

/// The bat frame (origin at the centre, z along the bat toward +z's end) of a bat's ends.
pub fn bat_pose_of(ends: &BatEnds, tip: TipEnd) -> DPose3 {
    let d = |v: Vec3| DVec3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z));
    let plus = match tip {
        TipEnd::PositiveZ => ends.tip - ends.grip,
        TipEnd::NegativeZ => ends.grip - ends.tip,
    };
    let axis = plus.normalize_or(Vec3::Z);
    let r = Rot3::from_rotation_arc(Vec3::Z, axis);
    let q = DQuat::from_xyzw(f64::from(r.x), f64::from(r.y), f64::from(r.z), f64::from(r.w)).normalize();
    DPose3::from_parts(d(ends.centre()), q)
}

impl BatTrajectory for TrueMotion {
    fn bat_pose_at(&self, t_s: f64) -> DPose3 {
        bat_pose_of(&self.ends_at(t_s), self.tip)
    }
}

/// A synthetic person: a synthetic player's kinematic bat, seen through a simulated tracker.
pub struct SimulatedPerson {
    attacker: Box<dyn Policy>,
    motion: TrueMotion,
    previous: BatEnds,
    tracker: SimulatedTracker,
    filter: BatFilter,
    tick_s: f64,
    target_centre_m: Vec3,
    samples: u64,
    attacker_failures: u64,
    /// The attacker's own arm, if it has one: its action then drives the arm, not the bat.
    arm: Option<Box<AttackerArm>>,
}

impl SimulatedPerson {
    /// A synthetic person playing `attacker` (reset by the caller), starting at its start bat at
    /// `start_ns`.
    pub fn new(attacker: Box<dyn Policy>, arena: &Arena, tracker: SimulatedTracker, filter: BatFilter, start_ns: u64, tick_s: f64) -> Self {
        let start = attacker.start_bat().unwrap_or_else(|| {
            // A policy without a kinematic start (a network trained as attacker): start at the
            // synthetic players' guard.
            fencing_policies::attackers::PersonBody::for_arena(arena).guard.ends(arena.attacker_bat.length_m)
        });
        Self {
            attacker,
            motion: TrueMotion::new(arena.attacker_bat.tip, start_ns as f64 * 1e-9, start),
            previous: start,
            tracker,
            filter,
            tick_s,
            target_centre_m: arena.target.centre_m,
            samples: 0,
            attacker_failures: 0,
            arm: None,
        }
    }

    /// The same person with an arm of its own: its bat starts where the arm holds it (at the
    /// arm's home pose, at `start_ns`) and moves by the arm's controller from then on.
    pub fn with_arm(mut self, arm: AttackerArm, start_ns: u64) -> Self {
        let start = arm.bat().ends;
        self.motion = TrueMotion::new(self.motion.tip, start_ns as f64 * 1e-9, start);
        self.previous = start;
        self.arm = Some(Box::new(arm));
        self
    }

    /// The bat now (truth).
    pub fn true_bat(&self) -> BatEnds {
        self.motion.at(0).1
    }

    fn true_state(&self) -> BatState {
        let bat = self.true_bat();
        let dt = self.tick_s as f32;
        BatState { ends: bat, tip_velocity_mps: (bat.tip - self.previous.tip) / dt, grip_velocity_mps: (bat.grip - self.previous.grip) / dt }
    }

    /// The filter's counters.
    pub fn filter(&self) -> &BatFilter {
        &self.filter
    }

    /// The simulated tracker.
    pub fn tracker(&self) -> &SimulatedTracker {
        &self.tracker
    }

    /// Samples delivered so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The attacker's name.
    pub fn attacker_name(&self) -> &str {
        self.attacker.name()
    }

    /// The attacker policy, back (for the next game of a session).
    pub fn into_attacker(self) -> Box<dyn Policy> {
        self.attacker
    }

    /// Ticks on which the attacker policy failed (its bat then held still).
    pub fn attacker_failures(&self) -> u64 {
        self.attacker_failures
    }
}

/// A real person, seen through tracker samples arriving on an iceoryx2 service.
pub struct TrackedPerson {
    subscriber: TrackerSubscriber,
    filter: BatFilter,
    receive_errors: u64,
}

impl TrackedPerson {
    /// A person whose tracker publishes on `subscriber`'s service.
    pub fn new(subscriber: TrackerSubscriber, filter: BatFilter) -> Self {
        Self { subscriber, filter, receive_errors: 0 }
    }

    /// The subscriber (loss and order counts).
    pub fn subscriber(&self) -> &TrackerSubscriber {
        &self.subscriber
    }

    /// The filter.
    pub fn filter(&self) -> &BatFilter {
        &self.filter
    }

    /// Receive errors from the service so far.
    pub fn receive_errors(&self) -> u64 {
        self.receive_errors
    }
}

/// Either kind of person.
pub enum PersonSide {
    /// A synthetic player in simulation.
    Simulated(Box<SimulatedPerson>),
    /// A person behind a tracker.
    Tracked(Box<TrackedPerson>),
}

fn sense_from(filter: &BatFilter, now_ns: u64, truth: Option<BatState>) -> PersonSense {
    let e = filter.estimate_at(now_ns);
    PersonSense { estimate: e.bat_state(), status: e.status, measurement_age_s: e.measurement_age_s, truth }
}

impl PersonSide {
    /// Read phase: take every tracker sample stamped up to `now_ns` into the filter, and return
    /// the estimate predicted to `now_ns` (and, in simulation, the truth).
    pub fn sense(&mut self, now_ns: u64) -> PersonSense {
        match self {
            PersonSide::Simulated(p) => {
                let SimulatedPerson { tracker, motion, filter, samples, .. } = &mut **p;
                *samples += tracker.samples_until(now_ns, motion, |s: TrackerSample| {
                    filter.update(&s);
                }) as u64;
                let truth = p.true_state();
                sense_from(&p.filter, now_ns, Some(truth))
            }
            PersonSide::Tracked(p) => {
                let TrackedPerson { subscriber, filter, receive_errors } = &mut **p;
                if subscriber.drain(|s| {
                    filter.update(&s);
                })
                .is_err()
                {
                    *receive_errors += 1;
                }
                sense_from(&p.filter, now_ns, None)
            }
        }
    }

    /// The tick's score events as the person hears them (the 440 Hz / 300 Hz tones): a
    /// synthetic person listens (the person model learns the target and pulls out on a
    /// penalty); a real person hears the real cues.
    pub fn hear(&mut self, events: &fencing_game::TickEvents) {
        if let PersonSide::Simulated(p) = self {
            p.attacker.hear(events);
        }
    }

    /// After the robot has moved: a synthetic person moves its bat for the next tick, seeing
    /// its own bat and the robot's as they are (a person knows where their own bat is).
    pub fn advance(&mut self, defender: &BatState, elapsed_fraction: f32, next_tick_ns: u64) -> Result<(), PolicyError> {
        let Some(obs) = self.attacker_observation(defender, elapsed_fraction) else { return Ok(()) };
        let PersonSide::Simulated(p) = self else { return Ok(()) };
        let result = p.attacker.act(&obs);
        self.apply_attack(&result, defender, next_tick_ns);
        result.map(|_| ())
    }

    /// What a synthetic person's attacker policy is given after the robot has moved: its own
    /// bat and the robot's as they are (none for a tracked person, who decides for themselves).
    pub fn attacker_observation(&self, defender: &BatState, elapsed_fraction: f32) -> Option<Observation> {
        let PersonSide::Simulated(p) = self else { return None };
        Some(Observation::build(&p.true_state(), defender, p.target_centre_m, elapsed_fraction))
    }

    /// Move a synthetic person's bat for the tick at `next_tick_ns` by the attacker's `result`:
    /// the action applied to the bat at the attacker's scale, or, if it failed or is not finite,
    /// the bat held where it is (and the failure counted). An attacker with an arm of its own
    /// gives the action to the arm instead (re-scaled to the robot's scale; a failure is no
    /// command, which the arm's watchdog judges), whose plant touches the robot's bat
    /// `defender`.
    pub fn apply_attack(&mut self, result: &Result<Action, PolicyError>, defender: &BatState, next_tick_ns: u64) {
        let PersonSide::Simulated(p) = self else { return };
        let bat = p.true_bat();
        let valid = match result {
            Ok(action) if action.first_non_finite().is_none() => Some(action),
            _ => {
                p.attacker_failures += 1;
                None
            }
        };
        let next = match (&mut p.arm, valid) {
            (Some(arm), action) => arm.tick(action, defender).ends,
            (None, Some(action)) => action.apply_to(&bat, ActionScale::ATTACKER),
            (None, None) => bat,
        };
        p.previous = bat;
        p.motion.push(next_tick_ns as f64 * 1e-9, next);
    }
}
