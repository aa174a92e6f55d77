//! One game: the 100 Hz loop of read → decide → act → score → emit.
//!
//! ```text
//! read     person: tracker samples → Kalman filter → the person's bat, predicted to now
//!          robot: joint state → forward kinematics → the robot's bat
//! decide   observation v1 → defender policy → action v1 (a NaN is the watchdog's)
//! act      DefenderArm::tick: watchdog, pose limits, ruckig, 10 × 1 ms substeps of the
//!          Jacobian-transpose law under the safety limits, physics
//! score    the rules on the estimate (what a real system sees) and, in simulation, on the
//!          truth; their agreement is counted
//! emit     the tick's record to the sink (a preallocated buffer or a queue; never a file)
//! ```
//!
//! The tick allocates nothing and does no I/O (`tests/no_allocation_in_tick.rs` counts). While
//! the arm holds (watchdog or a run of late ticks) scoring pauses: paused ticks do not count
//! toward the round, and the game resumes after a stretch of healthy ticks, or is aborted when
//! it has been paused too long.

use fencing_audio::CueScheduler;
use fencing_game::{classify, Arena, BatState, Frame, Referee, RoundSummary, Rules, TickContacts, TickEvents};
use fencing_policies::{Action, Observation, Policy};
use fencing_tracking::TrackStatus;
use serde::Serialize;

use super::clock::Clock;
use super::person::{PersonSense, PersonSide};
use crate::controller::{ArmMode, DefenderArm, InterventionCounts, LoopHealth, TickReport, ACTION_DIM};
use crate::robot::{ArmHardware, SimArm};

/// How the loop treats late ticks and pauses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PacingPolicy {
    /// A tick that starts more than this after its deadline counts as late, s. Ours: 1 ms, a
    /// tenth of a tick (the issue's realtime target is p99 ≤ 0.5 ms).
    pub late_tick_s: f64,
    /// A run of more than this many consecutive late ticks holds the arm and pauses scoring.
    /// Ours: 3 (30 ms of a loop that cannot keep up). A single tick later than the watchdog's
    /// own limit (5 ms) holds at once.
    pub max_consecutive_late_ticks: u32,
    /// After a hold, this many consecutive healthy ticks resume the game. Ours: 50 (0.5 s),
    /// long enough for a tracker dropout to be over and the filter to have re-converged.
    pub resume_after_healthy_ticks: u32,
    /// A game paused for longer than this in total is aborted, s. Ours: 10 s, half a round.
    pub max_paused_s: f64,
}

impl Default for PacingPolicy {
    fn default() -> Self {
        Self { late_tick_s: 0.001, max_consecutive_late_ticks: 3, resume_after_healthy_ticks: 50, max_paused_s: 10.0 }
    }
}

/// Everything one tick produced: the recorder's unit. Plain `Copy` data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TickRecord {
    /// Loop tick index (paused ticks included).
    pub loop_tick: u32,
    /// The frame the rules scored (on the tracker's estimate). Its `tick` is the round tick.
    pub frame: Frame,
    /// The person's true bat, in simulation.
    pub true_attacker: Option<BatState>,
    /// What the rules made of the truth (simulation only).
    pub true_contacts: Option<TickContacts>,
    /// The score events on the truth.
    pub true_events: Option<TickEvents>,
    /// Whether scoring was paused on this tick.
    pub paused: bool,
    /// The tracker estimate's status.
    pub tracking: TrackStatus,
    /// The arm's mode after the tick.
    pub arm_mode: ArmMode,
    /// Interventions of this tick.
    pub interventions: InterventionCounts,
    /// The joint positions after the tick, rad.
    pub joint_position_rad: [f64; 7],
    /// How late the tick started, ns (0 with a simulated clock).
    pub lateness_ns: u64,
    /// How long the tick's work took, ns (wall time; not part of the game's outcome).
    pub compute_ns: u64,
}

/// Where tick records go. Implementations must not block or allocate in `accept`.
pub trait TickSink {
    /// Take one record.
    fn accept(&mut self, record: &TickRecord);
}

/// Keeps every record in a buffer reserved up front (simulation, tests).
#[derive(Debug, Default)]
pub struct BufferSink {
    /// The records.
    pub records: Vec<TickRecord>,
    /// Records that did not fit (the buffer never grows inside a tick).
    pub dropped: u64,
}

impl BufferSink {
    /// A sink with room for `capacity` records.
    pub fn with_capacity(capacity: usize) -> Self {
        Self { records: Vec::with_capacity(capacity), dropped: 0 }
    }
}

impl TickSink for BufferSink {
    fn accept(&mut self, record: &TickRecord) {
        if self.records.len() < self.records.capacity() {
            self.records.push(*record);
        } else {
            self.dropped += 1;
        }
    }
}

/// Hands every record to two sinks (a buffer for the summary and a recorder, say).
pub struct FanOut<'a> {
    /// The first sink.
    pub first: &'a mut dyn TickSink,
    /// The second sink.
    pub second: &'a mut dyn TickSink,
}

impl TickSink for FanOut<'_> {
    fn accept(&mut self, record: &TickRecord) {
        self.first.accept(record);
        self.second.accept(record);
    }
}

/// Discards records (benchmarks of the loop alone).
#[derive(Debug, Default)]
pub struct NullSink;

impl TickSink for NullSink {
    fn accept(&mut self, _record: &TickRecord) {}
}

/// How a game ended and what it scored.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GameSummary {
    /// The seed the game was played with.
    pub seed: u64,
    /// The defender's name.
    pub defender: String,
    /// The attacker's name (or `person`).
    pub attacker: String,
    /// The rules' counts on the tracker's estimate (the official score).
    pub score: RoundSummary,
    /// The same on the truth (simulation only).
    pub true_score: Option<RoundSummary>,
    /// Share of scored ticks whose events on the estimate equal those on the truth.
    pub truth_agreement: Option<f64>,
    /// Loop ticks run (scored and paused).
    pub loop_ticks: u32,
    /// Loop ticks on which scoring was paused.
    pub paused_ticks: u32,
    /// Ticks that started late (by the pacing policy's threshold).
    pub late_ticks: u32,
    /// The longest run of consecutive late ticks.
    pub longest_late_run: u32,
    /// Ticks on which the defender policy failed (NaN, error).
    pub policy_failures: u32,
    /// Interventions of every layer over the game.
    pub interventions: InterventionCounts,
    /// Largest tip speed of the robot's bat near the person, m/s.
    pub max_tip_speed_near_person_mps: f64,
    /// Largest reach of the robot's bat past the safety line, m (negative: never reached it).
    pub max_bat_past_line_m: f64,
    /// Tracker samples taken into the filter (simulation).
    pub tracker_samples: u64,
    /// Why the game was aborted, if it was.
    pub aborted: Option<String>,
}

/// What the read phase found.
struct Sensed {
    person: PersonSense,
    robot: BatState,
    round_tick: u32,
    elapsed_fraction: f32,
}

/// What the act phase did.
struct Acted {
    report: TickReport,
    holding: bool,
}

/// What the score phase found.
struct Scored {
    estimate: BatState,
    contacts: TickContacts,
    events: TickEvents,
    true_contacts: Option<TickContacts>,
    true_events: Option<TickEvents>,
}

/// A game in progress, on the simulated arm or any other [`ArmHardware`].
pub struct Game<H: ArmHardware = SimArm> {
    arena: Arena,
    rules: Rules,
    pacing: PacingPolicy,
    arm: DefenderArm<H>,
    defender: Box<dyn Policy>,
    person: PersonSide,
    referee: Referee,
    truth_referee: Referee,
    seed: u64,
    loop_tick: u32,
    paused_ticks: u32,
    late_ticks: u32,
    late_run: u32,
    longest_late_run: u32,
    healthy_run: u32,
    agreeing_ticks: u32,
    policy_failures: u32,
    interventions: InterventionCounts,
    max_tip_near: f64,
    max_past_line: f64,
    aborted: Option<&'static str>,
    cues: CueScheduler,
    /// The robot's bat as the last tick's report measured it (the arm's state now), so that the
    /// read phase does not run the forward kinematics again.
    robot: BatState,
    /// A tick read by [`Game::observe`] and waiting for [`Game::advance`], with its time.
    pending: Option<(Sensed, u64)>,
    /// The synthetic person's decisions are made outside ([`Game::with_outside_attacker`]).
    outside_attacker: bool,
    /// The attacker's observation at the last emit and the tick its move is for, waiting for
    /// [`Game::attack`].
    pending_attack: Option<(Observation, u64)>,
}

impl<H: ArmHardware> Game<H> {
    /// A game of `defender` against `person` with the arm at its home pose. The policies must
    /// have been reset with the game's seed.
    pub fn new(arena: Arena, rules: Rules, pacing: PacingPolicy, arm: DefenderArm<H>, defender: Box<dyn Policy>, person: PersonSide, seed: u64) -> Self {
        let v = arm.bat_velocity();
        let robot = BatState { ends: arm.bat_ends(), tip_velocity_mps: v.tip_mps, grip_velocity_mps: v.grip_mps };
        Self {
            robot,
            arena,
            rules,
            pacing,
            arm,
            defender,
            person,
            referee: Referee::new(rules),
            truth_referee: Referee::new(rules),
            seed,
            loop_tick: 0,
            paused_ticks: 0,
            late_ticks: 0,
            late_run: 0,
            longest_late_run: 0,
            healthy_run: 0,
            agreeing_ticks: 0,
            policy_failures: 0,
            interventions: InterventionCounts::default(),
            max_tip_near: 0.0,
            max_past_line: f64::NEG_INFINITY,
            aborted: None,
            cues: CueScheduler::disabled(),
            pending: None,
            outside_attacker: false,
            pending_attack: None,
        }
    }

    /// Leave the synthetic person's moves to a caller ([`crate::env::AttackerEnv`]): each
    /// tick's emit phase keeps the observation its attacker policy would have been given
    /// ([`Game::attacker_observation`]) and the bat moves when [`Game::attack`] is called.
    pub fn with_outside_attacker(mut self) -> Self {
        self.outside_attacker = true;
        self
    }

    /// The observation the attacker is waiting to act on, if any.
    pub fn attacker_observation(&self) -> Option<Observation> {
        self.pending_attack.map(|(o, _)| o)
    }

    /// The attacker's observation of the game as it stands (its own bat, the robot's as last
    /// measured) at `elapsed_fraction` of the round: for a caller that asks before any tick has
    /// been played (none for a tracked person).
    pub fn attacker_view(&self, elapsed_fraction: f32) -> Option<Observation> {
        self.person.attacker_observation(&self.robot, elapsed_fraction)
    }

    /// Move the synthetic person's bat by `action` (action v1, attacker scale) for the next
    /// tick, as the emit phase moves it by its attacker policy's; false if no move is pending.
    pub fn attack(&mut self, action: Action) -> bool {
        let Some((_, next_tick_ns)) = self.pending_attack.take() else { return false };
        self.person.apply_attack(&Ok(action), &self.robot, next_tick_ns);
        true
    }

    /// Play the score cues through `cues` (wait-free; the default plays none).
    pub fn with_cues(mut self, cues: CueScheduler) -> Self {
        self.cues = cues;
        self
    }

    /// The cue scheduler's counts (queued, dropped).
    pub fn cue_stats(&self) -> fencing_audio::SchedulerStats {
        self.cues.stats()
    }

    /// Whether the game is over (round complete or aborted).
    pub fn is_over(&self) -> bool {
        self.referee.is_over() || self.aborted.is_some()
    }

    /// The arm.
    pub fn arm(&self) -> &DefenderArm<H> {
        &self.arm
    }

    /// The person's side.
    pub fn person(&self) -> &PersonSide {
        &self.person
    }

    /// Abort the game now (the experimenter, or a fatal condition).
    pub fn abort(&mut self, reason: &'static str) {
        self.aborted = Some(reason);
    }

    /// One tick at time `now_ns`, `lateness_ns` after its deadline: DESIGN.md's five phases.
    pub fn tick(&mut self, now_ns: u64, lateness_ns: u64, tick_ns: u64) -> TickRecord {
        let sensed = self.read(now_ns);
        let action = self.decide(&sensed);
        self.act_score_emit(&sensed, action, lateness_ns, now_ns + tick_ns)
    }

    /// The first half of a tick decided outside the game ([`crate::env`]): the read phase at
    /// `now_ns`, and the observation v1 the defender policy would be given (none without a
    /// track: then [`Game::advance`] must be given no action, as decide gives none). The tick is
    /// pending until [`Game::advance`]; a second call reads again and replaces it.
    pub fn observe(&mut self, now_ns: u64) -> Option<Observation> {
        let sensed = self.read(now_ns);
        let obs = Self::observation(&self.arena, &sensed);
        self.pending = Some((sensed, now_ns));
        obs
    }

    /// The second half: the pending tick's act, score and emit phases with `action` in place of
    /// the defender policy's, exactly as [`Game::tick`] runs them. `None` if no tick is pending.
    pub fn advance(&mut self, action: Option<[f32; ACTION_DIM]>, lateness_ns: u64, tick_ns: u64) -> Option<TickRecord> {
        let (sensed, now_ns) = self.pending.take()?;
        Some(self.act_score_emit(&sensed, action, lateness_ns, now_ns + tick_ns))
    }

    /// act, score and emit.
    fn act_score_emit(&mut self, sensed: &Sensed, action: Option<[f32; ACTION_DIM]>, lateness_ns: u64, next_tick_ns: u64) -> TickRecord {
        let acted = self.act(sensed, action, lateness_ns);
        let scored = self.score(sensed, &acted);
        self.emit(sensed, &acted, &scored, lateness_ns, next_tick_ns)
    }

    /// The defender's observation v1 of a read, if the person is tracked.
    fn observation(arena: &Arena, sensed: &Sensed) -> Option<Observation> {
        let person = sensed.person.estimate?;
        Some(Observation::build(&person, &sensed.robot, arena.target.centre_m, sensed.elapsed_fraction))
    }

    /// read: the person's bat (tracker estimate, and the truth in simulation) and the robot's
    /// (the last tick's report measured it: the arm's state now).
    fn read(&mut self, now_ns: u64) -> Sensed {
        let round_tick = self.referee.tick();
        Sensed {
            person: self.person.sense(now_ns),
            robot: self.robot,
            round_tick,
            elapsed_fraction: round_tick as f32 / self.rules.round_ticks as f32,
        }
    }

    /// decide: observation v1 → the defender policy → action v1. No track, no action; a policy
    /// error becomes a NaN action, which the watchdog judges and holds on.
    fn decide(&mut self, sensed: &Sensed) -> Option<[f32; ACTION_DIM]> {
        let obs = Self::observation(&self.arena, sensed)?;
        Some(match self.defender.act(&obs) {
            Ok(a) => a.values,
            Err(_) => {
                self.policy_failures += 1;
                [f32::NAN; ACTION_DIM]
            }
        })
    }

    /// act: the pacing policy judges the loop's health, the arm runs its ten substeps under the
    /// safety limits, and a hold pauses or a healthy stretch resumes the game.
    fn act(&mut self, sensed: &Sensed, action: Option<[f32; ACTION_DIM]>, lateness_ns: u64) -> Acted {
        let health = self.pace(sensed, lateness_ns);
        // The plant's bats touch the person's bat as it is (the truth in simulation; a
        // simulated arm against a tracked person touches the estimate; real hardware ignores it).
        let person_bat = sensed.person.truth.or(sensed.person.estimate);
        self.arm.hardware_mut().set_person_bat(person_bat.as_ref(), f64::from(self.arena.attacker_bat.radius_m));
        let report: TickReport = self.arm.tick(action.as_ref(), health);
        self.interventions.merge(&report.interventions);
        self.max_tip_near = self.max_tip_near.max(report.max_tip_speed_near_person_mps);
        self.max_past_line = self.max_past_line.max(report.max_bat_past_line_m);
        self.robot = BatState { ends: report.bat, tip_velocity_mps: report.bat_velocity.tip_mps, grip_velocity_mps: report.bat_velocity.grip_mps };
        let holding = self.pause_or_resume(sensed, &action, &report, health.tick_lateness_s);
        Acted { report, holding }
    }

    /// The pacing policy: a run of late ticks holds the arm (the watchdog holds at once on one
    /// very late tick); the loop's health for the watchdog.
    fn pace(&mut self, sensed: &Sensed, lateness_ns: u64) -> LoopHealth {
        let lateness_s = lateness_ns as f64 * 1e-9;
        if lateness_s > self.pacing.late_tick_s {
            self.late_ticks += 1;
            self.late_run += 1;
            self.longest_late_run = self.longest_late_run.max(self.late_run);
            if self.late_run > self.pacing.max_consecutive_late_ticks {
                self.arm.request_hold();
            }
        } else {
            self.late_run = 0;
        }
        let tracking_age_s = match sensed.person.status {
            TrackStatus::Tracking => sensed.person.measurement_age_s,
            TrackStatus::Stale | TrackStatus::NoTrack => f64::INFINITY,
        };
        LoopHealth { tick_lateness_s: lateness_s, tracking_age_s }
    }

    /// Whether the game is paused this tick; a hold is released after a stretch of healthy
    /// ticks (tracking, on time, a finite action).
    fn pause_or_resume(&mut self, sensed: &Sensed, action: &Option<[f32; ACTION_DIM]>, report: &TickReport, lateness_s: f64) -> bool {
        let holding = matches!(report.mode, ArmMode::Hold(_));
        let healthy = sensed.person.status == TrackStatus::Tracking && lateness_s <= self.pacing.late_tick_s && action.is_some_and(|a| a.iter().all(|x| x.is_finite()));
        self.healthy_run = if healthy { self.healthy_run + 1 } else { 0 };
        if holding && self.healthy_run >= self.pacing.resume_after_healthy_ticks {
            self.arm.release_hold();
        }
        holding
    }

    /// score: the rules on the estimate (what a real system sees) against the robot's bat as
    /// the tick began, and in simulation the same on the truth. A paused tick scores nothing
    /// and counts toward the pause limit.
    fn score(&mut self, sensed: &Sensed, acted: &Acted) -> Scored {
        let estimate = sensed.person.estimate.unwrap_or(BatState::at_rest(fencing_game::BatEnds::new(
            fencing_game::Vec3::splat(f32::NAN),
            fencing_game::Vec3::splat(f32::NAN),
        )));
        let contacts = classify(&self.arena, &estimate.ends, &sensed.robot.ends);
        let mut scored = Scored { estimate, contacts, events: TickEvents::default(), true_contacts: None, true_events: None };
        if acted.holding {
            self.paused_ticks += 1;
            if f64::from(self.paused_ticks) * self.rules.tick_s > self.pacing.max_paused_s {
                self.aborted = Some("paused longer than the pacing policy allows");
            }
        } else {
            scored.events = self.referee.step(contacts).unwrap_or_default();
            if let Some(truth) = sensed.person.truth {
                let c = classify(&self.arena, &truth.ends, &sensed.robot.ends);
                let e = self.truth_referee.step(c).unwrap_or_default();
                self.agreeing_ticks += u32::from(e == scored.events);
                scored.true_contacts = Some(c);
                scored.true_events = Some(e);
            }
        }
        scored
    }

    /// emit: the cues (wait-free; a full queue drops and counts, it never blocks) and the same
    /// events to a synthetic person's ears, the person moving on for the next tick (seeing the
    /// robot's bat as it now is), and the tick's record.
    fn emit(&mut self, sensed: &Sensed, acted: &Acted, scored: &Scored, lateness_ns: u64, next_tick_ns: u64) -> TickRecord {
        if acted.holding {
            self.cues.silence(u64::from(self.loop_tick));
        } else {
            self.cues.on_tick(u64::from(self.loop_tick), &scored.events);
            // What the cues play is what the person hears.
            self.person.hear(&scored.events);
        }
        if self.outside_attacker {
            self.pending_attack = self.person.attacker_observation(&self.robot, sensed.elapsed_fraction).map(|o| (o, next_tick_ns));
        } else {
            let _ = self.person.advance(&self.robot, sensed.elapsed_fraction, next_tick_ns);
        }
        let report = &acted.report;
        let record = TickRecord {
            loop_tick: self.loop_tick,
            frame: Frame {
                tick: sensed.round_tick,
                time_s: f64::from(sensed.round_tick) * self.rules.tick_s,
                attacker: scored.estimate,
                defender: sensed.robot,
                contacts: scored.contacts,
                events: scored.events,
                score: self.referee.score(),
            },
            true_attacker: sensed.person.truth,
            true_contacts: scored.true_contacts,
            true_events: scored.true_events,
            paused: acted.holding,
            tracking: sensed.person.status,
            arm_mode: report.mode,
            interventions: report.interventions,
            joint_position_rad: self.arm.joint_state().position_rad,
            lateness_ns,
            compute_ns: report.timing.total_ns,
        };
        self.loop_tick += 1;
        record
    }

    /// The game's outcome so far.
    pub fn summary(&self) -> GameSummary {
        let simulated = matches!(self.person, PersonSide::Simulated(_));
        let scored = self.truth_referee.tick();
        GameSummary {
            seed: self.seed,
            defender: self.defender.name().to_owned(),
            attacker: match &self.person {
                PersonSide::Simulated(p) => p.attacker_name().to_owned(),
                PersonSide::Tracked(_) => fencing_policies::library::PARTICIPANT.to_owned(),
            },
            score: self.referee.summary(),
            true_score: simulated.then(|| self.truth_referee.summary()),
            truth_agreement: (simulated && scored > 0).then(|| f64::from(self.agreeing_ticks) / f64::from(scored)),
            loop_ticks: self.loop_tick,
            paused_ticks: self.paused_ticks,
            late_ticks: self.late_ticks,
            longest_late_run: self.longest_late_run,
            policy_failures: self.policy_failures,
            interventions: self.interventions,
            max_tip_speed_near_person_mps: self.max_tip_near,
            max_bat_past_line_m: self.max_past_line,
            tracker_samples: match &self.person {
                PersonSide::Simulated(p) => p.samples(),
                PersonSide::Tracked(p) => p.filter().counters().samples,
            },
            aborted: self.aborted.map(str::to_owned),
        }
    }
}

impl<H: ArmHardware> Game<H> {
    /// End the game: its summary, and the policies back for the next game (a synthetic player
    /// carries its fatigue and learning across a session's games).
    pub fn finish(self) -> (GameSummary, Box<dyn Policy>, Option<Box<dyn Policy>>) {
        let summary = self.summary();
        let attacker = match self.person {
            PersonSide::Simulated(p) => Some(p.into_attacker()),
            PersonSide::Tracked(_) => None,
        };
        (summary, self.defender, attacker)
    }
}

/// Play `game` to its end on `clock`, one tick per `rules.tick_s`, handing every record to
/// `sink`. Returns the summary.
pub fn play<H: ArmHardware>(game: &mut Game<H>, clock: &mut dyn Clock, sink: &mut dyn TickSink) -> GameSummary {
    let tick_ns = (game.rules.tick_s * 1e9).round() as u64;
    let start = clock.now_ns();
    let mut k: u64 = 0;
    while !game.is_over() {
        let deadline = start + k * tick_ns;
        let lateness = clock.wait_until(deadline);
        let now = if clock.is_real() { clock.now_ns() } else { deadline };
        let record = game.tick(now, lateness, tick_ns);
        sink.accept(&record);
        k += 1;
    }
    game.summary()
}
