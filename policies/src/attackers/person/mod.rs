//! The person model: a synthetic attacker that plays closed-loop on what a person perceives.
//!
//! Unlike the scripted strategies (`player.rs`), which drive open-loop into the target, the
//! person model
//!
//! - **sees late** ([`perception`]): the robot's bat as it was a visual delay ago (0.15–0.25 s,
//!   a trait), predicted forward over that delay at its seen velocity; its own bat as it is;
//! - **hears the tones** ([`Policy::hear`]): the tick's score events are the seed's 440 Hz
//!   (in the target), 300 Hz (touched there) and linger cues; it acts on them an auditory
//!   reaction time late, pulls out on the penalty tone, and learns from them where the target
//!   is ([`belief`]) — it never sees the target;
//! - **moves like a person** ([`motor`]): intermittent control (a new submovement every
//!   decision interval, or on an event), superposed minimum-jerk submovements whose duration
//!   follows Fitts' law, signal-dependent end-point noise, a guard, the arm's reach and the
//!   safety line as hard limits (see [`motor`] for what that means), and a peak speed that no
//!   point of its bat ever exceeds;
//! - **plays tactics** ([`tactics`]): it looks for the opening (the part of the believed target
//!   the robot's bat cannot reach before the person's bat gets there: its own Fitts time against
//!   the perceived robot bat's clearance / the robot speed it estimates), strikes into it,
//!   stays while the tones say it is in and the robot's bat keeps off, withdraws when the
//!   robot's bat closes in (time to contact below a threshold set by its aggression), feints,
//!   hovers to let a robot that parks in the target pay the linger rule, and lures: it waits
//!   beside one side until the robot's bat comes over to it, then strikes from the far side
//!   and stays until the robot's bat closes in. The scripted styles (stab, slash, feint,
//!   evasive) are its tactics, with wait and lure; exploration is how often it picks one at
//!   random instead of the best-valued, and a tactic's value is learned only from the turns
//!   that attacked or heard something;
//! - **differs from person to person** ([`PersonPopulation`] → [`PersonTraits`]);
//! - **learns over a session**: the target belief, the value of each tactic and entry side, and
//!   its estimate of the robot's speed carry over from game to game, and it tires.
//!
//! **Sessions and seeds.** [`Policy::reset`] starts a game. The first reset's seed draws the
//! person's traits (unless they were given with [`PersonModel::with_traits`]); every reset's
//! seed drives that game's own randomness. So `--games 10 --seed S` — resets with the seeds the
//! runtime derives from S — is one person, drawn from S, playing ten games in a row, learning and
//! tiring as it goes; each later reset counts one more game played, as [`super::SyntheticPlayer`]
//! does.
//!
//! `act` and `hear` allocate nothing: every history is a fixed ring, every plan a fixed array.

pub mod belief;
pub mod motor;
pub mod perception;
pub mod population;
pub mod tactics;

use fencing_game::{Arena, BatEnds, TickEvents, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

pub use belief::TargetBelief;
pub use motor::{BodyLimits, ARM_REACH_M, HAND_MARGIN_M};
pub use perception::{PerceivedBat, HISTORY};
pub use population::{Dist, PersonPopulation, PersonTraits, PopulationError};
pub use tactics::{Tactic, TacticValues, SIDES, TACTICS};

use self::motor::{bat_distance, end_point_sd_m, movement_duration_s, step, Plan};
use self::perception::{Hearing, Seen, Tones, Vision};
use self::tactics::{opposite_side, side_direction};
use super::motion::PersonBody;
use crate::action::{Action, ActionScale};
use crate::geometry::closest_point_on_segment;
use crate::observation::Observation;
use crate::policy::{Policy, PolicyError, Role};

/// How long a wait lasts before the person weighs it up, seconds: longer than the linger
/// rule's 2 s, so that a robot that parks can be seen to pay (ours).
pub const WAIT_WINDOW_S: f32 = 2.5;

/// The shortest lure, seconds: the bait must be seen to sit there (ours).
pub const LURE_MIN_S: f32 = 0.4;
/// The longest lure, seconds: a robot that does not follow the bait by then will not (ours).
pub const LURE_MAX_S: f32 = 2.0;

/// How much more margin (seconds) the person demands of an opening after an attack that was
/// touched in the target, per unit learning rate; and how much less after one that scored
/// untouched (ours). The person starts as cautious as its aggression says and learns over the
/// session how close to the robot's bat it can afford to go: the seed's participants scored
/// more the more games they had played (30 points a game, study two).
pub const MARGIN_UP_S: f32 = 0.10;
/// See [`MARGIN_UP_S`].
pub const MARGIN_DOWN_S: f32 = 0.05;
/// The range the learned hold stays in, seconds (ours).
pub const HOLD_RANGE_S: (f32, f32) = (0.05, 3.0);
/// After a hold that ended untouched, the person tries a hold this much longer, as a fraction,
/// per unit learning rate (ours).
pub const HOLD_LENGTHEN: f32 = 0.25;
/// After a touch in the target, the person aims its hold at this fraction of the time it was in
/// before the touch (ours).
pub const HOLD_BEFORE_TOUCH: f32 = 0.7;

/// How deep in the believed tone sphere the bat's axis must be for an aim to count as in the
/// target, metres (ours: a little more than the end-point noise of a fast reach).
pub const IN_DEPTH_M: f32 = 0.03;

/// The range the learned margin offset stays in, seconds (ours).
pub const MARGIN_BIAS_RANGE_S: (f32, f32) = (-0.3, 0.4);

fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t.clamp(0.0, 1.0)
}

/// The person's last weighing of an opening (for traces: where the waiting goes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OpeningSeen {
    /// When it was weighed, seconds into the game.
    pub at_s: f32,
    /// The best opening's clearance from the robot's bat, metres (after the end-point noise).
    pub clearance_m: f32,
    /// The clearance the person demands, metres (by its aggression).
    pub clearance_needed_m: f32,
    /// The best opening's margin: the time the robot's bat needs to close the clearance less
    /// the reach's duration, seconds.
    pub margin_s: f32,
    /// The margin the person demands, seconds.
    pub margin_needed_s: f32,
    /// Whether it was open (both demands met).
    pub open: bool,
    /// Whether the person was out of patience (it strikes open or not).
    pub impatient: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Outside the target, deciding every decision interval.
    Ready,
    /// A fake close to one side.
    Feinting { until_s: f32 },
    /// Waiting beside side `side` of the target for the robot's bat to come over to it (the
    /// lure), since `since_s`.
    Luring { since_s: f32, side: usize },
    /// Reaching into the target; `sweep_at_s` is when a slash turns into its sweep.
    Striking { arrive_s: f32, sweep_at_s: Option<f32> },
    /// In the target.
    Holding { since_s: f32, corrections: u8 },
    /// A slash's sweep through the target to the far side. (It used to count as a withdrawal,
    /// so neither a threat nor the penalty tone stopped it: a sweep into the robot's bat was
    /// touched for as long as it lasted, 34 ticks in a row.)
    Sweeping { until_s: f32 },
    /// Pulling out.
    Withdrawing { until_s: f32 },
}

/// One tactic's turn: from its choice to its appraisal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Episode {
    tactic: Tactic,
    side: usize,
    start_s: f32,
    points: i32,
    attacked: bool,
    /// Whether the penalty tone was heard during the turn.
    penalised: bool,
    /// When the strike arrived in the target (the hold began).
    arrived_s: Option<f32>,
    /// How long after the hold began the first touch there was (from the penalty tone, less
    /// the auditory delay).
    touched_after_s: Option<f32>,
    feinted: bool,
    /// The side the robot's bat was lured to, once the lure is over: the strike then goes in
    /// from the far side.
    lured: Option<usize>,
    ended_s: Option<f32>,
    search_m: Vec3,
}

/// An attack the person might make.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Opening {
    side: usize,
    tip: Vec3,
    grip: Vec3,
    /// Where the reach goes round to first (outside the believed target on the side attacked),
    /// if the bat is not there already.
    via: Option<(Vec3, Vec3)>,
    /// The first leg's duration (0 without a via point).
    via_s: f32,
    clearance_m: f32,
    margin_s: f32,
    duration_s: f32,
    score: f32,
}

/// What the person carries from game to game (for records and tests).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PersonSession {
    /// Games played before the current one.
    pub games_played: u32,
    /// Fraction of fresh peak speed left.
    pub vigour: f32,
    /// The believed target centre, world frame.
    pub belief_centre_m: Vec3,
    /// The belief's error (believed − true centre), metres.
    pub belief_error_m: Vec3,
    /// The learned values of tactics and sides.
    pub values: TacticValues,
    /// The person's estimate of the robot's bat speed, m/s.
    pub robot_speed_estimate_mps: f32,
    /// The margin the person has learned to demand of an opening beyond its aggression's,
    /// seconds (negative: bolder).
    pub margin_bias_s: f32,
    /// How long the person means to stay in the target once in, seconds: learned from when the
    /// robot's bat caught it (the robot's timing).
    pub hold_s: f32,
}

/// The person model. See the module documentation.
#[derive(Debug, Clone)]
pub struct PersonModel {
    population: PersonPopulation,
    given_traits: Option<PersonTraits>,
    traits: Option<PersonTraits>,
    tr: PersonTraits,
    limits: BodyLimits,
    guard: BatEnds,
    toward_person: Vec3,
    centre_m: Vec3,
    radius_m: f32,
    /// How far from the target centre the bat's axis is when the tone starts: the target's
    /// radius plus the person's bat's (the rules score the bat's surface, not its axis). The
    /// tones teach the person this sphere; judging them against the bare radius, every tone
    /// heard with the axis in the outer 3 cm dragged the belief toward the person, and beliefs
    /// that started right drifted 6–8 cm toward the person over ten games (aims shallower,
    /// scores falling game by game).
    tone_radius_m: f32,
    radii_m: f32,
    tick_s: f32,
    rng: ChaCha8Rng,
    games_played: u32,
    belief: TargetBelief,
    values: TacticValues,
    robot_speed_mps: f32,
    margin_bias_s: f32,
    hold_s: f32,
    t_s: f32,
    acts: u64,
    vision: Vision,
    hearing: Hearing,
    plan: Plan,
    phase: Phase,
    next_decision_s: f32,
    episode: Episode,
    last_in_tone_s: f32,
    /// The next heard tick to act on (an index into the hearing ring's count).
    heard_next: u64,
    vis_ticks: usize,
    aud_ticks: usize,
    last_opening: OpeningSeen,
}

impl PersonModel {
    /// A person of `population` in `arena`, ticking every `tick_s` seconds. Its traits are drawn
    /// at the first [`Policy::reset`], from that reset's seed.
    pub fn new(arena: &Arena, population: &PersonPopulation, tick_s: f32) -> Self {
        let placeholder = population.draw(0);
        let body = PersonBody::for_arena(arena);
        let guard = body.guard.ends(body.bat_length_m);
        let seen = Seen { robot: guard, robot_tip_v: Vec3::ZERO, robot_grip_v: Vec3::ZERO, own: guard };
        let episode = Episode { tactic: Tactic::Stab, side: 0, start_s: 0.0, points: 0, attacked: false, penalised: false, arrived_s: None, touched_after_s: None, feinted: false, lured: None, ended_s: None, search_m: Vec3::ZERO };
        Self {
            population: *population,
            given_traits: None,
            traits: None,
            tr: placeholder,
            limits: BodyLimits::for_arena(arena),
            guard,
            toward_person: arena.safety_line.normal,
            centre_m: arena.target.centre_m,
            radius_m: arena.target.radius_m,
            tone_radius_m: arena.target.radius_m + arena.attacker_bat.radius_m,
            radii_m: arena.attacker_bat.radius_m + arena.defender_bat.radius_m,
            tick_s,
            rng: ChaCha8Rng::seed_from_u64(0),
            games_played: 0,
            belief: TargetBelief::new(arena.target.centre_m),
            values: TacticValues::new(placeholder.tactic_prior_points_per_s),
            robot_speed_mps: placeholder.robot_speed_prior_mps,
            margin_bias_s: 0.0,
            hold_s: placeholder.hold_prior_s,
            t_s: 0.0,
            acts: 0,
            vision: Vision::new(seen),
            hearing: Hearing::default(),
            plan: Plan::hold(guard.tip, guard.grip),
            phase: Phase::Ready,
            next_decision_s: 0.0,
            episode,
            last_in_tone_s: f32::NEG_INFINITY,
            heard_next: 0,
            vis_ticks: 0,
            aud_ticks: 0,
            last_opening: OpeningSeen::default(),
        }
    }

    /// A person with the given traits (a stored participant, a calibration's candidate): the
    /// first reset's seed then draws nothing.
    pub fn with_traits(arena: &Arena, traits: PersonTraits, tick_s: f32) -> Self {
        let mut p = Self::new(arena, &PersonPopulation::default(), tick_s);
        p.given_traits = Some(traits);
        p
    }

    /// The person's traits, once drawn (after the first reset).
    pub fn traits(&self) -> Option<&PersonTraits> {
        self.traits.as_ref()
    }

    /// What the person has learned so far in the session.
    pub fn session(&self) -> PersonSession {
        PersonSession {
            games_played: self.games_played,
            vigour: self.vigour(),
            belief_centre_m: self.belief.centre_m,
            belief_error_m: self.belief.centre_m - self.centre_m,
            values: self.values,
            robot_speed_estimate_mps: self.robot_speed_mps,
            margin_bias_s: self.margin_bias_s,
            hold_s: self.hold_s,
        }
    }

    /// The body's hard limits.
    pub fn limits(&self) -> &BodyLimits {
        &self.limits
    }

    /// The visual delay in ticks (the robot's bat is perceived this many ticks late).
    pub fn visual_delay_ticks(&self) -> usize {
        self.vis_ticks
    }

    /// The auditory delay in ticks (a tone is acted on this many ticks after its tick).
    pub fn auditory_delay_ticks(&self) -> usize {
        self.aud_ticks
    }

    /// The phase of the attack in play, by name (for diagnostics and records): `ready`,
    /// `feinting`, `luring`, `striking`, `holding`, `sweeping` or `withdrawing`.
    pub fn phase_name(&self) -> &'static str {
        match self.phase {
            Phase::Ready => "ready",
            Phase::Feinting { .. } => "feinting",
            Phase::Luring { .. } => "luring",
            Phase::Striking { .. } => "striking",
            Phase::Holding { .. } => "holding",
            Phase::Sweeping { .. } => "sweeping",
            Phase::Withdrawing { .. } => "withdrawing",
        }
    }

    /// The tactic in play.
    pub fn tactic(&self) -> Tactic {
        self.episode.tactic
    }

    /// Fraction of fresh peak speed left after the games played.
    pub fn vigour(&self) -> f32 {
        (1.0 - self.tr.fatigue_per_game * self.games_played as f32).max(self.tr.min_vigour)
    }

    /// The fastest any point of the bat moves in this game, m/s.
    pub fn peak_speed_mps(&self) -> f32 {
        self.tr.peak_speed_mps * self.vigour()
    }

    /// Where the bat's planned motion ends, (tip, grip), world frame (for tests and traces).
    pub fn planned_goal(&self) -> (Vec3, Vec3) {
        self.plan.goal()
    }

    /// The last opening the person weighed (for traces).
    pub fn last_opening(&self) -> OpeningSeen {
        self.last_opening
    }

    fn delay_ticks(&self, s: f32) -> usize {
        ((s / self.tick_s).round().max(0.0) as usize).min(HISTORY - 1)
    }

    fn choose_tactic(&mut self) -> Tactic {
        if self.rng.random_bool(f64::from(self.tr.exploration.clamp(0.0, 1.0))) {
            Tactic::ALL[self.rng.random_range(0..TACTICS)]
        } else {
            self.values.best()
        }
    }

    fn new_episode(&mut self) {
        let tactic = self.choose_tactic();
        let spread = self.belief.search_radius_m(self.radius_m);
        let n = Normal::new(0.0f32, spread.max(1e-6)).unwrap_or_else(|_| Normal::new(0.0, 1e-6).expect("valid"));
        let search_m = if spread > 0.0 { Vec3::new(n.sample(&mut self.rng), n.sample(&mut self.rng), n.sample(&mut self.rng)) } else { Vec3::ZERO };
        self.episode = Episode { tactic, side: 0, start_s: self.t_s, points: 0, attacked: false, penalised: false, arrived_s: None, touched_after_s: None, feinted: false, lured: None, ended_s: None, search_m };
    }

    fn conclude_episode(&mut self) {
        let e = self.episode;
        let rate = e.points as f32 / (self.t_s - e.start_s).max(0.3);
        // A turn that neither attacked nor heard anything says nothing of its tactic: the person
        // just did not find a way in. (Learning 0 points per second from it, every tactic whose
        // attacks had cost points sank below the ones never tried, and persons ended up
        // hovering through whole games, 0 scoring ticks.)
        if e.attacked || e.points != 0 {
            self.values.update(e.tactic, e.attacked.then_some(e.side), rate, self.tr.learning_rate);
        }
        if e.attacked {
            let step = if e.penalised {
                MARGIN_UP_S
            } else if e.points > 0 {
                -MARGIN_DOWN_S
            } else {
                0.0
            };
            self.margin_bias_s = (self.margin_bias_s + self.tr.learning_rate * step).clamp(MARGIN_BIAS_RANGE_S.0, MARGIN_BIAS_RANGE_S.1);
            // The robot's timing: touched `touched_after_s` into a hold, the person means to leave
            // sooner next time; a hold that ran untouched to its end, a little longer.
            let lr = self.tr.learning_rate;
            if let Some(after) = e.touched_after_s {
                self.hold_s += lr * (HOLD_BEFORE_TOUCH * after - self.hold_s).min(0.0);
            } else if e.arrived_s.is_some() && e.points > 0 {
                self.hold_s += lr * HOLD_LENGTHEN * self.hold_s;
            }
            self.hold_s = self.hold_s.clamp(HOLD_RANGE_S.0, HOLD_RANGE_S.1);
        }
        self.belief.conclude(e.attacked, self.tr.learning_rate, self.tone_radius_m);
        self.new_episode();
    }

    fn aim_centre(&self) -> Vec3 {
        self.belief.centre_m + self.episode.search_m
    }

    fn duration(&self, distance_m: f32, width_m: f32) -> f32 {
        movement_duration_s(distance_m, width_m, self.peak_speed_mps(), self.tr.fitts_intercept_s, self.tr.fitts_slope_s_per_bit)
    }

    /// Revise the plan to put the tip at `tip` (the bat aimed from the hand), with end-point
    /// noise; returns the duration.
    fn reach(&mut self, own: &BatEnds, tip: Vec3, width_m: f32, noisy: bool) -> f32 {
        let (tip, grip) = self.limits.aim(tip);
        let (goal_tip, _) = self.plan.goal();
        let d = (tip - own.tip).length().max((tip - goal_tip).length());
        let t = self.duration(d, width_m);
        let mut noise = Vec3::ZERO;
        if noisy {
            let sd = end_point_sd_m(d, t, self.tr.noise_floor_m, self.tr.noise_per_speed_s);
            if let Ok(n) = Normal::new(0.0f32, sd) {
                noise = Vec3::new(n.sample(&mut self.rng), n.sample(&mut self.rng), n.sample(&mut self.rng));
            }
        }
        self.plan.revise(self.t_s, tip + noise, grip + noise, t);
        t
    }

    /// Where the tip hovers beside side `side`: `gap_m` outside the sphere the tones mark (the
    /// target's radius plus the bat's: a bat whose axis hovered `gap_m` outside the bare radius
    /// was 1 cm from sounding at the lure's and the wait's 4 cm, and the robot's bat that came
    /// over to it pushed it in: a third of the penalty points against the heuristic were taken
    /// luring or waiting).
    fn hover_tip(&self, side: usize, gap_m: f32) -> Vec3 {
        self.aim_centre() + side_direction(side, self.toward_person) * (self.tone_radius_m + gap_m)
    }

    /// The best attack now, and whether the robot's bat leaves it open.
    ///
    /// Each side is reached round the target, as a person goes round the robot's bat rather than
    /// through it: first to a point just outside the believed surface on that side (unless the
    /// bat is near it already), then in. The clearance it can count on is the least of the robot
    /// bat's distance from the bat at the end, at the via point and halfway to it, less 1.5
    /// end-point sd (ours); the margin is the time the robot's bat needs to close that clearance
    /// at the speed the person credits it with, less the time the reach takes.
    fn best_opening(&mut self, own: &BatEnds, robot: &PerceivedBat) -> Opening {
        let style = self.episode.tactic.style();
        let evasive = self.episode.tactic == Tactic::Evasive;
        let centre = self.aim_centre();
        let mut best: Option<Opening> = None;
        let mut unreachable: Option<Opening> = None;
        let clearance_of = |limits: &BodyLimits, tip: Vec3| {
            let (t, g) = limits.aim(tip);
            bat_distance(&BatEnds::new(t, g), &robot.ends).0
        };
        let lured = self.episode.lured.map(|j| side_direction(j, self.toward_person));
        for side in 0..SIDES {
            let dir = side_direction(side, self.toward_person);
            // After a lure, only the far side of the target (the side across from the bait and
            // its two neighbours).
            if lured.is_some_and(|l| dir.dot(l) > -0.2) {
                continue;
            }
            let via_tip = centre + dir * (self.radius_m + 0.08);
            let to_via = (via_tip - own.tip).length();
            // Straight in, and (when the bat is not there already) round by the via point.
            for use_via in [false, to_via > 0.06] {
            let (via, d_via, via_s) = if use_via {
                let d = clearance_of(&self.limits, via_tip).min(clearance_of(&self.limits, own.tip.lerp(via_tip, 0.5)));
                let t = self.duration(to_via, 0.1);
                (Some(self.limits.aim(via_tip)), d, 0.6 * t)
            } else {
                (None, f32::INFINITY, 0.0)
            };
            let start = if use_via { via_tip } else { own.tip };
            for rho in [style.aim_radius_fraction, 0.5 * (style.aim_radius_fraction + 0.9), 0.9] {
                let (tip, grip) = self.limits.aim(centre + dir * (rho * self.radius_m));
                // An aim the body cannot reach is clamped (the arm's reach, the safety line): a
                // clamped aim that leaves the bat outside the believed target is no attack, however
                // far it keeps from the robot's bat. (Counting it, the person found its best
                // "openings" there: against the heuristic 20 % of its holds never entered the
                // target, most of them 0.3 m from the centre, held in silence until it gave up.)
                let reachable = self.bat_gap_m(tip) <= -IN_DEPTH_M;
                let (d_end, ..) = bat_distance(&BatEnds::new(tip, grip), &robot.ends);
                let d_mid = if use_via { f32::INFINITY } else { clearance_of(&self.limits, own.tip.lerp(tip, 0.5)) };
                let distance = (tip - start).length();
                let raw_clearance = d_end.min(d_mid).min(d_via) - self.radii_m;
                let duration_s = via_s + self.duration(distance, self.strike_width_m(rho));
                let sd = end_point_sd_m(distance, duration_s - via_s, self.tr.noise_floor_m, self.tr.noise_per_speed_s);
                let clearance_m = raw_clearance - 1.5 * sd;
                let margin_s = clearance_m.max(0.0) / self.robot_speed_mps.max(0.3) - duration_s;
                let jitter = self.tr.exploration * self.rng.random_range(0.0..0.05);
                let base = if evasive { clearance_m } else { margin_s + 0.03 * (1.0 - rho) };
                let score = base + 0.01 * self.values.side[side] + jitter;
                let o = Opening { side, tip, grip, via, via_s, clearance_m, margin_s, duration_s, score };
                let slot = if reachable { &mut best } else { &mut unreachable };
                if slot.is_none_or(|b| o.score > b.score) {
                    *slot = Some(o);
                }
            }
            }
        }
        // Only if no aim at all reaches into the target (a belief far off) the best of the rest.
        best.or(unreachable).expect("every side has a far side")
    }

    /// The width of a strike aimed at `rho` radii from the believed centre, as Fitts' law counts
    /// it: the span of aims that still put the bat in the target, twice what is left of the
    /// radius (and the bat's own) beyond the aim. The target, not the gap beside the robot's
    /// bat, is what the reach must hit: with the clearance as its width, every strike was a
    /// slow, precise reach (0.4 s for 30 cm) that the robot's bat always caught; a jab into the
    /// target takes half that.
    fn strike_width_m(&self, rho: f32) -> f32 {
        (2.0 * ((1.0 - rho) * self.radius_m + 0.5 * self.radii_m)).clamp(0.02, 0.3)
    }

    fn strike(&mut self, own: &BatEnds, o: Opening) {
        let rho = ((o.tip - self.aim_centre()).length() / self.radius_m).clamp(0.0, 1.0);
        let width = self.strike_width_m(rho);
        let t = match o.via {
            Some((via_tip, via_grip)) => {
                // Round to the via point, and on into the target from 60 % of the way there
                // (superposed: one continuous reach).
                let d1 = self.reach(own, via_tip, 0.1, true);
                let _ = via_grip;
                let start = self.t_s + 0.6 * d1;
                let d2 = self.duration((o.tip - via_tip).length(), width);
                let sd = end_point_sd_m((o.tip - via_tip).length(), d2, self.tr.noise_floor_m, self.tr.noise_per_speed_s);
                let noise = self.noise(sd);
                self.plan.revise_at(self.t_s, start, o.tip + noise, o.grip + noise, d2);
                0.6 * d1 + d2
            }
            None => self.reach(own, o.tip, width, true),
        };
        let sweep_at_s = self.episode.tactic.style().sweep.then_some(self.t_s + t - 0.4 * t.min(0.5));
        self.phase = Phase::Striking { arrive_s: self.t_s + t, sweep_at_s };
        self.episode.attacked = true;
        self.episode.side = o.side;
    }

    fn noise(&mut self, sd: f32) -> Vec3 {
        match Normal::new(0.0f32, sd) {
            Ok(n) => Vec3::new(n.sample(&mut self.rng), n.sample(&mut self.rng), n.sample(&mut self.rng)),
            Err(_) => Vec3::ZERO,
        }
    }

    /// Pull out: the quickest way out of the believed target that does not head into the robot's
    /// bat. The person weighs four directions for its tip: back along the bat's own axis (toward
    /// the person), radially out (from the believed centre through the bat's nearest point), and
    /// each of those turned half toward "away from the robot's bat" as perceived; it drops those
    /// that head toward the robot's bat, and takes the one that gets the bat out of the tones'
    /// sphere in the shortest move, then on until it keeps the tactic's hover gap (at least 12 cm)
    /// outside that sphere. A withdrawal is urgent: the reach under way is stopped where it is (a
    /// stop-signal abort, not a superposed revision) and replaced.
    ///
    /// (It used to go to the hover of the side attacked, which could lie across the target: the
    /// bat then swept through the robot's bat on its way out. Then straight back along the axis:
    /// against the heuristic, which blocks from the person's side, 55 % of the persons' penalty
    /// points were taken while withdrawing, none while holding. Back and away from the robot, half
    /// and half, was worse: the move out of the target got longer.)
    fn withdraw(&mut self, own: &BatEnds, robot: &PerceivedBat) {
        let (tip, grip) = self.plan.at(self.t_s);
        self.plan = Plan::hold(tip, grip);
        let gap = self.episode.tactic.style().hover_gap_m.max(0.12);
        let c = self.belief.centre_m;
        let axis_back = (own.grip - own.tip).normalize_or(self.toward_person);
        let (q, _) = closest_point_on_segment(c, own.grip, own.tip);
        let radial = (q - c).normalize_or(axis_back);
        let (_, _, _, on_own, on_robot) = bat_distance(own, &robot.ends);
        let away = (on_own - on_robot).normalize_or_zero();
        let out_gap = 0.02;
        // The shortest move along `dir` after which the bat keeps `gap_m` outside the believed
        // tone sphere (0.45 m at most, in 2.5 cm steps).
        let distance_to = |dir: Vec3, gap_m: f32| {
            let mut d = 0.05;
            while d < 0.45 && self.bat_gap_m(own.tip + dir * d) < gap_m {
                d += 0.025;
            }
            d
        };
        let mut best = (axis_back, f32::INFINITY);
        for dir in [axis_back, radial, (axis_back + away).normalize_or(axis_back), (radial + away).normalize_or(radial)] {
            if dir.dot(away) < -0.2 {
                continue;
            }
            let d = distance_to(dir, out_gap);
            if d < best.1 {
                best = (dir, d);
            }
        }
        let dir = best.0;
        let target = own.tip + dir * distance_to(dir, gap);
        let t = self.reach(own, target, 0.3, false);
        self.phase = Phase::Withdrawing { until_s: self.t_s + t };
    }

    /// Pull right back to the guard, out of the target whatever the belief says: the answer to
    /// the penalty tone (touched in the target), which the person cannot place by sight.
    fn retreat(&mut self, own: &BatEnds) {
        let (tip, grip) = self.plan.at(self.t_s);
        self.plan = Plan::hold(tip, grip);
        let d = (self.guard.tip - own.tip).length().max((self.guard.grip - own.grip).length());
        let t = self.duration(d, 0.3);
        self.plan.revise(self.t_s, self.guard.tip, self.guard.grip, t);
        self.phase = Phase::Withdrawing { until_s: self.t_s + t };
        self.episode.attacked = true;
    }

    /// Whether the bat is at the believed target (within 5 cm of its surface).
    fn near_target(&self, own: &BatEnds) -> bool {
        let (near, _) = closest_point_on_segment(self.belief.centre_m, own.grip, own.tip);
        (near - self.belief.centre_m).length() < self.radius_m + 0.05
    }

    /// Whether the robot's bat, as perceived, is about to touch the person's bat.
    fn threatened(&self, own: &BatEnds, robot: &PerceivedBat, own_v: (Vec3, Vec3)) -> bool {
        self.threatened_within(own, robot, own_v, lerp(0.06, 0.015, self.tr.aggression))
    }

    /// [`Self::threatened`] with the static clearance rule at `static_m`.
    fn threatened_within(&self, own: &BatEnds, robot: &PerceivedBat, own_v: (Vec3, Vec3), static_m: f32) -> bool {
        let (d, s, t, pa, pb) = bat_distance(own, &robot.ends);
        let clearance = d - self.radii_m;
        let a = self.tr.aggression;
        // Touching outside the target costs nothing (the rules charge contact only while the
        // person's bat is in it): the static rule holds only near the believed target.
        if self.near_target(own) && clearance < static_m {
            return true;
        }
        let n = (pa - pb).normalize_or_zero();
        // The person's own motion closes in only if it is heading somewhere the robot's bat is:
        // it knows where its bat is going (the efference copy), and a reach planned to stop
        // clear of a still robot bat is not a threat. (Counting every move toward the robot's
        // bat, the person called off its own strikes two ticks in, 20 cm away from a parked bat.)
        let (goal_tip, goal_grip) = self.plan.goal();
        let goal_clear = bat_distance(&BatEnds::new(goal_tip, goal_grip), &robot.ends).0 - self.radii_m > static_m;
        let own_point_v = if goal_clear { Vec3::ZERO } else { own_v.1.lerp(own_v.0, s) };
        let closing = (robot.velocity_at(t) - own_point_v).dot(n);
        closing > 1e-3 && clearance / closing < lerp(0.35, 0.10, a)
    }

    fn decide(&mut self, own: &BatEnds, robot: &PerceivedBat) {
        if let Some(end) = self.episode.ended_s {
            if self.t_s >= end + self.tr.auditory_delay_s + self.tick_s {
                self.conclude_episode();
            } else {
                return;
            }
        }
        let style = self.episode.tactic.style();
        let a = self.tr.aggression;
        let o = self.best_opening(own, robot);
        let waited = self.t_s - self.episode.start_s;
        let wait = self.episode.tactic == Tactic::Wait;
        let need = lerp(0.20, -0.10, a) + self.margin_bias_s + if wait { 0.1 } else { 0.0 } - if self.episode.feinted { 0.1 } else { 0.0 };
        let clearance_needed = lerp(0.05, 0.015, a);
        let open = o.clearance_m >= clearance_needed && o.margin_s >= need;
        // A lure counts as no feint: it strikes only into the opening it made. (Striking after it
        // whatever the clearance, as after a feint, the person struck past the robot's bat it had
        // just drawn over to the bait, at −8 cm of clearance at the median, and the threat rule
        // called every such strike off two to eight ticks in: five persons made to lure every turn
        // scored −1.4 a game against the heuristic, and 416.9 once the strike waited for the
        // opening: `examples/person_trace.rs` with TACTIC lure.)
        let lured = self.episode.lured.is_some();
        let impatient = (self.episode.feinted && !lured) || waited > style.patience_s * (1.5 - a) * self.tr.patience_scale;
        self.last_opening = OpeningSeen { at_s: self.t_s, clearance_m: o.clearance_m, clearance_needed_m: clearance_needed, margin_s: o.margin_s, margin_needed_s: need, open, impatient };
        if self.episode.tactic == Tactic::Lure && self.episode.lured.is_none() {
            let side = self.lure_side(robot);
            let tip = self.wait_spot(own, side, style.hover_gap_m);
            self.reach(own, tip, 0.1, true);
            self.phase = Phase::Luring { since_s: self.t_s, side };
            self.episode.side = side;
        } else if open || impatient {
            // Out of patience the person goes for the best opening there is, open or not (it
            // used to wait on for one with clearance, and against the heuristic, whose bat sits
            // between the person's bat and the target, it struck two to five times a game).
            self.strike(own, o);
        } else if style.fake && !self.episode.feinted && waited > 0.3 * style.patience_s * self.tr.patience_scale {
            let side = if o.side == 0 { self.rng.random_range(1..SIDES) } else { opposite_side(o.side) };
            let t = self.reach(own, self.hover_tip(side, 0.03), 0.1, true);
            let sell = self.rng.random_range(0.15..0.3);
            self.phase = Phase::Feinting { until_s: self.t_s + t + sell };
            self.episode.feinted = true;
        } else if waited > WAIT_WINDOW_S && (wait || waited > 2.0 * WAIT_WINDOW_S) {
            // A wait is weighed up after its window; an attack that found no opening at all
            // (the robot's bat on every side) after twice that.
            self.episode.ended_s = Some(self.t_s);
        } else {
            let tip = self.wait_spot(own, o.side, style.hover_gap_m);
            if (self.plan.goal().0 - self.limits.aim(tip).0).length() > 0.03 {
                self.reach(own, tip, 0.1, true);
            }
            self.episode.side = o.side;
        }
    }

    /// Where to go now to wait beside side `side`, `gap_m` outside the believed tone sphere: round
    /// the target, not through it (a spot across the target is approached by the point out
    /// from the target halfway there), and with the whole bat out of it, not only the tip (a
    /// waiting bat whose shaft crossed the target was touched there, and the heuristic's
    /// barrier, which follows the bat, kept touching it all the way out).
    fn wait_spot(&self, own: &BatEnds, side: usize, gap_m: f32) -> Vec3 {
        let goal = self.clear_spot(self.hover_tip(side, gap_m), gap_m);
        let c = self.belief.centre_m;
        let mid = own.tip.lerp(goal, 0.5);
        if self.bat_gap_m(mid) < gap_m {
            self.clear_spot(c + (mid - c + self.toward_person * 0.05).normalize_or(self.toward_person) * (self.tone_radius_m + gap_m + 0.05), gap_m)
        } else {
            goal
        }
    }

    /// How far the axis of the bat aimed at `tip` keeps outside the believed tone sphere (where
    /// the bat starts to sound), metres (negative: inside).
    fn bat_gap_m(&self, tip: Vec3) -> f32 {
        let (t, g) = self.limits.aim(tip);
        let (q, _) = closest_point_on_segment(self.belief.centre_m, g, t);
        (q - self.belief.centre_m).length() - self.tone_radius_m
    }

    /// `tip` moved out until the bat aimed at it keeps `gap_m` outside the believed tone sphere
    /// (pushed away from the centre, through the bat's nearest point, a few times).
    fn clear_spot(&self, mut tip: Vec3, gap_m: f32) -> Vec3 {
        let c = self.belief.centre_m;
        for _ in 0..4 {
            let (t, g) = self.limits.aim(tip);
            let (q, _) = closest_point_on_segment(c, g, t);
            let off = q - c;
            let short = self.tone_radius_m + gap_m - off.length();
            if short <= 1e-3 {
                break;
            }
            tip += off.normalize_or(self.toward_person) * short;
        }
        tip
    }

    /// The side to bait: one of the eight around the target (the near face has no far side),
    /// scored by how near the robot's bat already is to it (it comes over soonest) and by what
    /// the person has learned of striking the side across from it; a little at random, as much
    /// as the person explores.
    fn lure_side(&mut self, robot: &PerceivedBat) -> usize {
        let c = self.aim_centre();
        let (q, _) = closest_point_on_segment(c, robot.ends.grip, robot.ends.tip);
        let robot_dir = (q - c).normalize_or(self.toward_person);
        let mut best = (1, f32::NEG_INFINITY);
        for j in 1..SIDES {
            let score = robot_dir.dot(side_direction(j, self.toward_person)) + 0.02 * self.values.side[opposite_side(j)] + self.tr.exploration * self.rng.random_range(0.0..1.0);
            if score > best.1 {
                best = (j, score);
            }
        }
        best.0
    }

    /// Whether the robot's bat, as perceived, has come over to the bait on side `side`: the
    /// point of it nearest the believed centre lies at least 0.4 radii out toward that side.
    fn took_bait(&self, robot: &PerceivedBat, side: usize) -> bool {
        let c = self.aim_centre();
        let (q, _) = closest_point_on_segment(c, robot.ends.grip, robot.ends.tip);
        (q - c).dot(side_direction(side, self.toward_person)) > 0.4 * self.radius_m
    }

    /// The tones heard one auditory delay ago, acted on now.
    ///
    /// The delay is counted in heard ticks, not in acts: a tick the game pauses is acted through
    /// but not heard (the cues are silent), so counting acts would put the tone being "recalled"
    /// ahead of the newest one heard after any pause, and the person would go deaf for the rest
    /// of the game (it did: seed 2's third game, −5751, 500 penalty ticks in a row after a 2 s
    /// pause). Each heard tick is acted on exactly once, `aud_ticks` heard ticks after it.
    fn listen(&mut self, own: &BatEnds) {
        let heard = self.hearing.count();
        while self.heard_next + self.aud_ticks as u64 + 1 <= heard {
            let index = self.heard_next;
            self.heard_next += 1;
            if let Some(tones) = self.hearing.get(index) {
                self.on_tones(own, tones);
            }
        }
    }

    fn on_tones(&mut self, own: &BatEnds, tones: Tones) {
        self.episode.points += tones.points();
        let then = self.vision.back(self.aud_ticks).own;
        let (p, _) = closest_point_on_segment(self.belief.centre_m, then.grip, then.tip);
        // Silence counts whatever the person is doing when it hears it: counting it only while
        // striking or holding, the tones of a withdrawal's last ticks in (near the surface on the
        // person's side) were kept and the silence of its first ticks out was not, a one-sided
        // pull that dragged the belief toward the person, game after game.
        if tones.in_target() {
            self.belief.note_in(p);
            self.last_in_tone_s = self.t_s;
        } else if (p - self.belief.centre_m).length() < self.tone_radius_m {
            self.belief.note_silent(p);
        }
        if tones.penalty {
            self.episode.penalised = true;
            if let (Some(arrived), None) = (self.episode.arrived_s, self.episode.touched_after_s) {
                self.episode.touched_after_s = Some((self.t_s - self.tr.auditory_delay_s - arrived).max(0.0));
            }
        }
        if tones.penalty && !matches!(self.phase, Phase::Withdrawing { .. }) {
            self.retreat(own);
        }
    }
}

impl Policy for PersonModel {
    fn name(&self) -> &str {
        "person"
    }

    fn role(&self) -> Role {
        Role::Attacker
    }

    fn start_bat(&self) -> Option<BatEnds> {
        Some(self.guard)
    }

    fn record(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "model": "person", "traits": self.traits, "session": self.session() }))
    }

    fn reset(&mut self, seed: u64) {
        if self.traits.is_some() {
            self.games_played += 1;
        } else {
            let tr = self.given_traits.unwrap_or_else(|| self.population.draw(seed));
            self.traits = Some(tr);
            self.tr = tr;
            self.belief = TargetBelief::new(self.centre_m + Vec3::from_array(tr.belief_offset_m));
            self.values = TacticValues::new(tr.tactic_prior_points_per_s);
            self.robot_speed_mps = tr.robot_speed_prior_mps;
            self.margin_bias_s = 0.0;
            self.hold_s = tr.hold_prior_s;
        }
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.vis_ticks = self.delay_ticks(self.tr.visual_delay_s);
        self.aud_ticks = self.delay_ticks(self.tr.auditory_delay_s);
        self.last_opening = OpeningSeen::default();
        self.t_s = 0.0;
        self.acts = 0;
        let g = self.guard;
        self.vision.reset(Seen { robot: g, robot_tip_v: Vec3::ZERO, robot_grip_v: Vec3::ZERO, own: g });
        self.hearing.reset();
        self.plan = Plan::hold(g.tip, g.grip);
        self.phase = Phase::Ready;
        self.next_decision_s = self.tr.visual_delay_s + self.tr.decision_interval_s;
        self.last_in_tone_s = f32::NEG_INFINITY;
        self.heard_next = 0;
        // An attack cut off by the end of the last game is learned from as far as it went.
        if self.games_played > 0 {
            self.belief.conclude(self.episode.attacked, self.tr.learning_rate, self.tone_radius_m);
        }
        self.new_episode();
    }

    fn hear(&mut self, events: &TickEvents) {
        self.hearing.push(Tones::of(events));
    }

    fn act(&mut self, obs: &Observation) -> Result<Action, PolicyError> {
        if !obs.is_finite() {
            return Ok(Action::HOLD);
        }
        let c = self.centre_m;
        let own = obs.attacker_ends().translated(c);
        let own_v = obs.attacker_velocities();
        let (tip_v, grip_v) = obs.defender_velocities();
        self.vision.push(Seen { robot: obs.defender_ends().translated(c), robot_tip_v: tip_v, robot_grip_v: grip_v, own });
        self.acts += 1;
        let robot = self.vision.robot(self.vis_ticks, self.tick_s);

        // What it sees of the robot's speed: a running mean over the trait's memory, so that the
        // estimate is the robot's typical speed, not its fastest. (A peak tracker, quick to rise
        // and slow to fall, came to credit the heuristic with its top speed for good after the
        // first game; the person then saw no opening anywhere and its scores fell game by game.)
        let seen = robot.tip_v.length().max(robot.grip_v.length());
        // A robot bat the person is pushing moves at the person's speed: not evidence of the
        // robot's own (a person feels the push).
        let pushed = bat_distance(&own, &robot.ends).0 - self.radii_m < 0.02;
        if !pushed {
            self.robot_speed_mps += (self.tick_s / self.tr.robot_speed_memory_s.max(self.tick_s)) * (seen - self.robot_speed_mps);
        }
        self.robot_speed_mps = self.robot_speed_mps.clamp(0.3, 6.0);

        self.listen(&own);
        let t = self.t_s;
        match self.phase {
            Phase::Striking { .. } | Phase::Holding { .. } | Phase::Feinting { .. } | Phase::Sweeping { .. } if self.threatened(&own, &robot, own_v) => self.withdraw(&own, &robot),
            // Waiting at (or, by a wrong belief, in) the target with the robot's bat on it: back
            // off rather than wait there to be touched. Only a touch or the robot's own approach
            // counts: a robot's bat that merely sits near is no threat to a bat outside the
            // target, and the person's own move to its waiting spot is not the robot closing in
            // (counting it, the person backed off every time it settled beside a parked bat, and
            // persons facing a robot parked in the target scored 5–43 ticks a game).
            Phase::Ready if self.near_target(&own) && self.threatened_within(&own, &robot, (Vec3::ZERO, Vec3::ZERO), 0.005) => self.withdraw(&own, &robot),
            Phase::Striking { arrive_s, sweep_at_s } => {
                if sweep_at_s.is_some_and(|at| t >= at) {
                    let side = opposite_side(self.episode.side);
                    let tip = self.hover_tip(side, self.episode.tactic.style().hover_gap_m);
                    let d = self.reach(&own, tip, 0.3, true);
                    self.phase = Phase::Sweeping { until_s: t + d };
                } else if t >= arrive_s {
                    self.phase = Phase::Holding { since_s: t, corrections: 0 };
                    self.episode.arrived_s.get_or_insert(t);
                }
            }
            Phase::Holding { since_s, corrections } => {
                // How long to stay is what the person has learned of the robot's timing, whatever
                // the tactic. (A cap per tactic by aggression, 0.75–2.25 s for a stab, ended a
                // third of the holds against the heuristic still in and clear of the robot's bat,
                // 0.76 s in on average;
                // without it, and with unreachable aims no longer taken for openings, 40 persons
                // scored 250.6 / 248.3 (fit seed / held out) where they had scored 212.7 / 230.2.)
                let hold_max = self.hold_s;
                let listen = self.tr.auditory_delay_s + 0.12;
                if t - since_s > hold_max {
                    self.withdraw(&own, &robot);
                } else if t - since_s > listen && t - self.last_in_tone_s > listen {
                    let depth = if corrections == 0 { 0.3 } else { -0.3 };
                    let tip = self.aim_centre() + side_direction(self.episode.side, self.toward_person) * (depth * self.radius_m);
                    let (t_tip, t_grip) = self.limits.aim(tip);
                    let clear = bat_distance(&BatEnds::new(t_tip, t_grip), &robot.ends).0 - self.radii_m > lerp(0.06, 0.015, self.tr.aggression);
                    if corrections < 2 && clear {
                        // Silence: not in after all. Corrective submovements deeper (if the
                        // robot's bat leaves room): to 0.3 radii short of the believed centre,
                        // then as far past it; then out. (With one, most holds ended in silence:
                        // the first guess of the centre is 10 cm rms off.)
                        self.reach(&own, tip, 0.05, true);
                        self.phase = Phase::Holding { since_s: t, corrections: corrections + 1 };
                    } else {
                        self.withdraw(&own, &robot);
                    }
                }
            }
            Phase::Withdrawing { until_s } | Phase::Sweeping { until_s } if t >= until_s => {
                self.phase = Phase::Ready;
                if self.episode.attacked {
                    self.episode.ended_s = Some(t);
                }
            }
            Phase::Luring { since_s, side } => {
                // The bait is out of the target (touching there costs nothing): the person
                // waits until the robot's bat has come over and settled a moment, or gives the
                // lure up after LURE_MAX_S, and then strikes from the far side.
                let waited = t - since_s;
                if (waited > LURE_MIN_S && self.took_bait(&robot, side)) || waited > LURE_MAX_S {
                    self.episode.lured = Some(side);
                    self.episode.feinted = true;
                    self.phase = Phase::Ready;
                    self.next_decision_s = t;
                } else if t >= self.next_decision_s {
                    let tip = self.wait_spot(&own, side, self.episode.tactic.style().hover_gap_m);
                    if (self.plan.goal().0 - self.limits.aim(tip).0).length() > 0.03 {
                        self.reach(&own, tip, 0.1, true);
                    }
                }
            }
            Phase::Feinting { until_s } if t >= until_s => {
                self.phase = Phase::Ready;
                self.next_decision_s = t;
            }
            _ => {}
        }
        if t >= self.next_decision_s {
            self.next_decision_s = t + self.tr.decision_interval_s * self.rng.random_range(0.8..1.2);
            if self.phase == Phase::Ready {
                self.decide(&own, &robot);
            }
        }

        let next = t + self.tick_s;
        let (want_tip, want_grip) = self.plan.at(next);
        let (translation, rotation) = step(&self.limits, &own, want_tip, want_grip, self.peak_speed_mps() * self.tick_s);
        self.t_s = next;
        Ok(Action::from_offset(translation, rotation, ActionScale::ATTACKER))
    }
}
