//! The heuristic defender of the seed (sections 4.4 "Baseline Heuristic Policy" and 5.6.1).
//!
//! On each tick, with probability `keep_probability` (0.5) the robot keeps the desired bat pose
//! of the previous tick; otherwise it computes a new one:
//!
//! - centre: b_p = tar + (h_close − tar) · uniform(0.5, 1), where h_close is the point of the
//!   person's bat closest to the target centre — by default computed as the true projection
//!   onto the segment, as the seed's words say ([`crate::geometry::closest_point_on_segment`]
//!   documents how the printed formula differs); [`HClose::AsPrinted`] computes it by the
//!   seed's printed formula instead (the built-in `heuristic-as-printed`, see there);
//! - orientation: the bat perpendicular to the person's bat, then turned by angles drawn
//!   uniformly from [−25°, 25°] about the world x, y and z axes (in that order: R = Rz·Ry·Rx).
//!
//! "Perpendicular to the person's bat" leaves one direction free; we take the one that is also
//! perpendicular to the line from the target centre to h_close, so that the robot's bat lies
//! across the person's line of attack like a barrier (the seed: "positions the protector's
//! sword as a barrier between the target zone and the closest point on the attacker's sword").
//! When that line is degenerate (h_close at the centre, or along the person's bat) any
//! perpendicular is used. A bat is a symmetric capsule, so the direction closer to the robot's
//! current bat axis is chosen, which avoids needless half turns.
//!
//! The policy then asks the controller for the offset from the current bat pose to the desired
//! one ([`Action::from_offset`]), clipped to action v1's range.

use fencing_game::{Rot3, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::action::{Action, ActionScale};
use crate::geometry::{any_perpendicular, axis, closest_point_on_segment, rotation_vector_between, seed_printed_ht};
use crate::observation::Observation;
use crate::policy::{Policy, PolicyError, Role};

/// The built-in name of the heuristic defender (h_close by projection).
pub const HEURISTIC: &str = "heuristic";
/// The built-in name of the heuristic defender with h_close by the seed's printed formula.
pub const HEURISTIC_AS_PRINTED: &str = "heuristic-as-printed";

/// The heuristic's numbers, all from the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeuristicConfig {
    /// Largest random angular offset about each world axis, degrees. Seed: 25°.
    pub max_angle_offset_deg: f32,
    /// Probability of keeping the previous desired pose on a tick. Seed: 50 %.
    pub keep_probability: f64,
    /// Range of the fraction of the way from the target centre to h_close. Seed: uniform(0.5, 1).
    pub distance_fraction_range: (f32, f32),
    /// How h_close is computed.
    pub h_close: HClose,
}

impl Default for HeuristicConfig {
    fn default() -> Self {
        Self { max_angle_offset_deg: 25.0, keep_probability: 0.5, distance_fraction_range: (0.5, 1.0), h_close: HClose::Projection }
    }
}

/// Which reading of the seed's h_close ("the point on the human's bat closest to the target")
/// the heuristic plays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HClose {
    /// The true closest point (the projection onto the bat's segment): what the seed's words say.
    Projection,
    /// The seed's printed formula, ht = clamp((tar − h_low)·(h_up − h_low) / (2·L_sword), 0, 1),
    /// with h_low the person's grip, h_up its tip and L_sword the person's bat length. For a
    /// 0.7 m bat it takes 0.35 of the true parameter, a point nearer the person's hand: the
    /// robot's bat then stands off the line to the bat's tip. If the seed's code was what it
    /// printed, its participants played this robot; `fencing calibrate-person --defender
    /// heuristic-as-printed` measures the person model against it (README, "The person model").
    AsPrinted {
        /// L_sword, metres.
        bat_length_m: f32,
    },
}

/// What the heuristic decided on one tick (for tests and the record).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeuristicDecision {
    /// Whether the previous desired pose was kept.
    pub kept: bool,
    /// The drawn angular offsets about x, y, z, radians (those of the pose in force).
    pub angle_offsets_rad: Vec3,
    /// The drawn fraction of the way to h_close (that of the pose in force).
    pub distance_fraction: f32,
    /// The point of the person's bat closest to the target centre, relative to it, metres.
    pub h_close: Vec3,
    /// The desired bat centre, relative to the target centre, metres.
    pub desired_centre: Vec3,
    /// The desired bat axis (unit).
    pub desired_axis: Vec3,
}

/// The heuristic defender.
#[derive(Debug, Clone)]
pub struct HeuristicDefender {
    config: HeuristicConfig,
    rng: ChaCha8Rng,
    desired: Option<HeuristicDecision>,
    last: HeuristicDecision,
}

impl HeuristicDefender {
    /// A heuristic defender; call [`Policy::reset`] with the game's seed before each game.
    pub fn new(config: HeuristicConfig) -> Self {
        Self { config, rng: ChaCha8Rng::seed_from_u64(0), desired: None, last: HeuristicDecision::default() }
    }

    /// What was decided on the last tick.
    pub fn last_decision(&self) -> HeuristicDecision {
        self.last
    }

    fn new_desired(&mut self, obs: &Observation) -> HeuristicDecision {
        let person = obs.attacker_ends();
        // The observation is relative to the target centre, so tar = 0 here.
        let tar = Vec3::ZERO;
        let h_close = match self.config.h_close {
            HClose::Projection => closest_point_on_segment(tar, person.grip, person.tip).0,
            HClose::AsPrinted { bat_length_m } => person.grip + (person.tip - person.grip) * seed_printed_ht(tar, person.grip, person.tip, bat_length_m),
        };
        let (lo, hi) = self.config.distance_fraction_range;
        let u = self.rng.random_range(lo..=hi);
        let centre = tar + (h_close - tar) * u;

        let h_dir = axis(&person);
        let base = if h_dir == Vec3::ZERO {
            Vec3::Z
        } else {
            let across = h_dir.cross(h_close - tar);
            if across.length() > 1e-4 { across.normalize() } else { any_perpendicular(h_dir) }
        };
        let max = self.config.max_angle_offset_deg.to_radians();
        let offsets = Vec3::new(
            self.rng.random_range(-max..=max),
            self.rng.random_range(-max..=max),
            self.rng.random_range(-max..=max),
        );
        let turn = Rot3::from_rotation_z(offsets.z) * Rot3::from_rotation_y(offsets.y) * Rot3::from_rotation_x(offsets.x);
        HeuristicDecision {
            kept: false,
            angle_offsets_rad: offsets,
            distance_fraction: u,
            h_close,
            desired_centre: centre,
            desired_axis: (turn * base).normalize(),
        }
    }
}

impl Policy for HeuristicDefender {
    fn name(&self) -> &str {
        match self.config.h_close {
            HClose::Projection => HEURISTIC,
            HClose::AsPrinted { .. } => HEURISTIC_AS_PRINTED,
        }
    }

    fn role(&self) -> Role {
        Role::Defender
    }

    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.desired = None;
        self.last = HeuristicDecision::default();
    }

    fn act(&mut self, obs: &Observation) -> Result<Action, PolicyError> {
        if !obs.is_finite() {
            // No estimate of the person's bat: ask for nothing; the watchdog decides what next.
            return Ok(Action::HOLD);
        }
        // The draw happens every tick, also on the first, so the random stream does not depend
        // on whether a previous pose existed.
        let keep = self.rng.random_bool(self.config.keep_probability);
        let decision = match (keep, self.desired) {
            (true, Some(previous)) => HeuristicDecision { kept: true, ..previous },
            _ => self.new_desired(obs),
        };
        self.desired = Some(decision);
        self.last = decision;

        let robot = obs.defender_ends();
        let current_axis = axis(&robot);
        let mut want = decision.desired_axis;
        if current_axis != Vec3::ZERO && want.dot(current_axis) < 0.0 {
            want = -want;
        }
        let rotation = if current_axis == Vec3::ZERO { Vec3::ZERO } else { rotation_vector_between(current_axis, want) };
        Ok(Action::from_offset(decision.desired_centre - robot.centre(), rotation, ActionScale::DEFENDER))
    }
}
