//! Who a synthetic person is: the population persons are drawn from ([`PersonPopulation`],
//! loadable from TOML so that a calibration can write a fitted population file) and one
//! person's drawn traits ([`PersonTraits`], serialisable to store with a synthetic session).
//!
//! Every default names its source, or says that it is ours. "Ours" means: an assumption of this
//! project, chosen to be plausible and left to the calibration (issue 15) to move.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// A distribution of one trait over the population.
///
/// In TOML: `{ dist = "fixed", value = 0.1 }`, `{ dist = "uniform", lo = 1.5, hi = 3.5 }` or
/// `{ dist = "normal", mean = 0.2, sd = 0.025, lo = 0.15, hi = 0.25 }` (a normal clipped to
/// [lo, hi]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "snake_case")]
pub enum Dist {
    /// Every person has `value`.
    Fixed {
        /// The value.
        value: f32,
    },
    /// Uniform on [lo, hi].
    Uniform {
        /// Lower bound.
        lo: f32,
        /// Upper bound.
        hi: f32,
    },
    /// Normal(mean, sd), clipped to [lo, hi].
    Normal {
        /// Mean.
        mean: f32,
        /// Standard deviation.
        sd: f32,
        /// Lower clip.
        lo: f32,
        /// Upper clip.
        hi: f32,
    },
}

impl Dist {
    /// One draw.
    pub fn sample(&self, rng: &mut ChaCha8Rng) -> f32 {
        match *self {
            Dist::Fixed { value } => value,
            Dist::Uniform { lo, hi } => {
                if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                }
            }
            Dist::Normal { mean, sd, lo, hi } => Normal::new(mean, sd.max(0.0)).map_or(mean, |n| n.sample(rng)).clamp(lo, hi),
        }
    }

    /// The distribution's range, [lo, hi].
    pub fn range(&self) -> (f32, f32) {
        match *self {
            Dist::Fixed { value } => (value, value),
            Dist::Uniform { lo, hi } | Dist::Normal { lo, hi, .. } => (lo, hi),
        }
    }

    /// Check that every number is finite and the range lies in [min, max]; `field` names it.
    pub fn check(&self, field: &'static str, min: f32, max: f32) -> Result<(), PopulationError> {
        let bad = |reason: String| Err(PopulationError::Field { field, reason });
        let finite = match *self {
            Dist::Fixed { value } => value.is_finite(),
            Dist::Uniform { lo, hi } => lo.is_finite() && hi.is_finite(),
            Dist::Normal { mean, sd, lo, hi } => mean.is_finite() && sd.is_finite() && lo.is_finite() && hi.is_finite() && sd >= 0.0,
        };
        if !finite {
            return bad(format!("{self:?}: every number must be finite (and sd ≥ 0)"));
        }
        let (lo, hi) = self.range();
        if lo > hi {
            return bad(format!("{self:?}: lo must not exceed hi"));
        }
        if lo < min || hi > max {
            return bad(format!("{self:?}: values must lie in [{min}, {max}]"));
        }
        Ok(())
    }
}

/// A population file that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PopulationError {
    /// Not readable.
    #[error("{path}: cannot read: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// Not valid TOML for a population (toml's message names the line and field).
    #[error("{path}: {message}")]
    Parse {
        /// The file (or `<inline>`).
        path: PathBuf,
        /// toml's message.
        message: String,
    },
    /// A field out of its physical range.
    #[error("person population field `{field}`: {reason}")]
    Field {
        /// The field.
        field: &'static str,
        /// Why.
        reason: String,
    },
}

/// The distributions synthetic persons are drawn from.
///
/// The defaults, with sources:
///
/// - `visual_delay_s`, normal(0.20, 0.025) clipped to [0.15, 0.25] s: how late the person sees
///   the robot's bat. Simple visual reaction times of adults are about 0.19–0.22 s (Welford
///   1980, *Reaction Times*, ch. 3; Luce 1986, *Response Times*); corrections of an ongoing reach
///   to a target that jumps begin after about 0.11–0.15 s (Brenner & Smeets 1997, "Fast
///   responses of the human hand to changes in target position", J. Motor Behavior 29(4)). The
///   spread (sd) is ours.
/// - `auditory_delay_s`, normal(0.15, 0.02) clipped to [0.11, 0.20] s: how late the tones are
///   acted on. Simple auditory reaction times are about 0.14–0.16 s, some 30–40 ms shorter than
///   visual ones (Woodworth & Schlosberg 1954, *Experimental Psychology*, ch. 2; Welford 1980).
///   The spread is ours.
/// - `decision_interval_s`, normal(0.10, 0.02) clipped to [0.06, 0.16] s: intermittent control,
///   a new submovement decided at most this often unless an event (a tone, a threat) intervenes.
///   Human arm control is intermittent (Miall, Weir & Stein 1993, "Intermittency in human manual
///   tracking tasks", J. Motor Behavior 25(1); Gawthrop, Loram, Lakie & Gollee 2011,
///   "Intermittent control: a computational theory of human control", Biol. Cybern. 104); the
///   period of about 0.1 s and its spread are ours.
/// - `peak_speed_mps`, uniform(1.5, 3.5) m/s: the fastest any point of the bat moves, fresh; the
///   range of [`crate::attackers::HumanMotion`] (see its sources).
/// - `fitts_intercept_s` uniform(0.02, 0.08) s and `fitts_slope_s_per_bit` uniform(0.07, 0.13)
///   s/bit: Fitts' law MT = a + b·log2(2D/W) (Fitts 1954, "The information capacity of the human
///   motor system in controlling the amplitude of movement", J. Exp. Psychol. 47(6): an index of
///   performance of about 10 bits/s, b ≈ 0.1 s/bit; MacKenzie 1992, "Fitts' law as a research and
///   design tool in human-computer interaction", HCI 7, reviews intercepts of 0–0.2 s). The
///   ranges are ours within those.
/// - `noise_per_speed_s`, uniform(0.006, 0.016) s, and `noise_floor_m`, fixed 0.003 m:
///   signal-dependent end-point noise, sd = floor + k·D/T for a reach of distance D in time T.
///   The noise of a motor command grows with its size (Harris & Wolpert 1998, "Signal-dependent
///   noise determines motor planning", Nature 394), which gives the linear speed–accuracy law of
///   rapid aimed moves, effective target width ∝ D/T (Schmidt, Zelaznik, Hawkins, Frank & Quinn
///   1979, "Motor-output variability", Psychol. Review 86(5)). The constants are ours: a 0.4 m
///   reach in 0.2 s ends with 1.5–3.5 cm sd.
/// - `aggression`, uniform(0, 1): risk taken near the robot's bat (the time-to-contact at which
///   the person withdraws, 0.35 s at 0 to 0.10 s at 1; the clearance it demands; its patience).
///   Ours.
/// - `exploration`, uniform(0.05, 0.5): the probability of picking a tactic at random rather than
///   the best-valued one at each new attack. The seed found that players whose scores varied
///   more scored better (Fig. 4.5a); the range is ours.
/// - `learning_rate`, uniform(0.1, 0.5): the step of every value and belief update. Ours.
/// - `fatigue_per_game`, uniform(0.005, 0.02), and `min_vigour`, fixed 0.8: peak speed lost per
///   game played in a session, and the floor; centred on [`crate::attackers::HumanMotion`]'s 1 %
///   per game (an assumption there too).
/// - `patience_scale`, fixed 1: how long the person waits for an opening before it strikes
///   anyway, as a multiple of each tactic's patience (the tactics' patience is ours, 0.4–1.2 s;
///   scaled further by 1.5 − aggression): the tempo of play. Ours; `fencing calibrate-person`
///   fits it.
/// - `belief_offset_sd_m`, fixed 0.058 m: the sd, per axis, of the error of the person's first
///   guess of the (invisible) target centre, i.e. an rms error of 0.10 m (0.058·√3). Ours: the
///   seed's participants could not see the target and found it from the tones (after 5 minutes
///   with them; the seed says nothing of what they knew then). `fencing calibrate-person` fits
///   it.
/// - `robot_speed_prior_mps`, uniform(1.0, 2.5) m/s: the person's first guess of how fast the
///   robot's bat can move, then learned from what it sees. Ours, around the PR2 gripper's
///   ~2 m/s (see [`crate::ActionScale::DEFENDER`]).
/// - `robot_speed_memory_s`, fixed 1.0 s: the time over which the person averages the robot's
///   seen speed into its estimate. Ours.
/// - `hold_prior_s`, uniform(0.3, 1.5) s: how long the person first means to stay in the target
///   once in; then learned from when the robot's bat caught it (see the person model's
///   `HOLD_*` constants). Ours.
/// - `tactic_prior_points_per_s`, uniform(0, 5): each tactic's starting value, a personal taste
///   for a style before any experience. Ours.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PersonPopulation {
    /// Visual delay, seconds.
    pub visual_delay_s: Dist,
    /// Auditory reaction delay, seconds.
    pub auditory_delay_s: Dist,
    /// Intermittent-control decision interval, seconds.
    pub decision_interval_s: Dist,
    /// Fresh peak speed of any point of the bat, m/s.
    pub peak_speed_mps: Dist,
    /// Fitts' law intercept a, seconds.
    pub fitts_intercept_s: Dist,
    /// Fitts' law slope b, seconds per bit.
    pub fitts_slope_s_per_bit: Dist,
    /// Signal-dependent noise: end-point sd per unit mean speed, seconds.
    pub noise_per_speed_s: Dist,
    /// End-point sd of the slowest reach, metres.
    pub noise_floor_m: Dist,
    /// Aggression in [0, 1].
    pub aggression: Dist,
    /// Exploration in [0, 1].
    pub exploration: Dist,
    /// Learning rate in (0, 1].
    pub learning_rate: Dist,
    /// Fraction of peak speed lost per game played.
    pub fatigue_per_game: Dist,
    /// Lowest vigour (fraction of fresh peak speed).
    pub min_vigour: Dist,
    /// Sd per axis of the first guess of the target centre, metres.
    pub belief_offset_sd_m: Dist,
    /// First guess of the robot's bat speed, m/s.
    pub robot_speed_prior_mps: Dist,
    /// Memory of the running estimate of the robot's bat speed, seconds.
    pub robot_speed_memory_s: Dist,
    /// How long the person means to stay in the target at first, seconds.
    pub hold_prior_s: Dist,
    /// Starting value of each tactic, points per second.
    pub tactic_prior_points_per_s: Dist,
    /// How long the person waits for an opening before striking anyway, as a multiple of each
    /// tactic's patience.
    pub patience_scale: Dist,
}

impl Default for PersonPopulation {
    fn default() -> Self {
        use Dist::{Fixed, Normal, Uniform};
        Self {
            visual_delay_s: Normal { mean: 0.20, sd: 0.025, lo: 0.15, hi: 0.25 },
            auditory_delay_s: Normal { mean: 0.15, sd: 0.02, lo: 0.11, hi: 0.20 },
            decision_interval_s: Normal { mean: 0.10, sd: 0.02, lo: 0.06, hi: 0.16 },
            peak_speed_mps: Uniform { lo: 1.5, hi: 3.5 },
            fitts_intercept_s: Uniform { lo: 0.02, hi: 0.08 },
            fitts_slope_s_per_bit: Uniform { lo: 0.07, hi: 0.13 },
            noise_per_speed_s: Uniform { lo: 0.006, hi: 0.016 },
            noise_floor_m: Fixed { value: 0.003 },
            aggression: Uniform { lo: 0.0, hi: 1.0 },
            exploration: Uniform { lo: 0.05, hi: 0.5 },
            learning_rate: Uniform { lo: 0.1, hi: 0.5 },
            fatigue_per_game: Uniform { lo: 0.005, hi: 0.02 },
            min_vigour: Fixed { value: 0.8 },
            belief_offset_sd_m: Fixed { value: 0.058 },
            robot_speed_prior_mps: Uniform { lo: 1.0, hi: 2.5 },
            robot_speed_memory_s: Fixed { value: 1.0 },
            hold_prior_s: Uniform { lo: 0.3, hi: 1.5 },
            tactic_prior_points_per_s: Uniform { lo: 0.0, hi: 5.0 },
            patience_scale: Fixed { value: 1.0 },
        }
    }
}

/// The seed of the traits' own random stream is the first game's seed mixed with this, so that
/// the traits and the first game's moves are independent draws.
const TRAITS_STREAM: u64 = 0x5045_5253_4f4e_0001; // "PERSON" 1

/// The calibrated population, as `fencing calibrate-person` wrote it (embedded in the binary).
const FITTED: &str = include_str!("../../../library/person-population.toml");

impl PersonPopulation {
    /// The population fitted to the seed's study two (`fencing calibrate-person`; the file
    /// `policies/library/person-population.toml` says what was fitted and how well). The
    /// built-in `person` is drawn from it.
    pub fn fitted() -> Self {
        Self::parse(FITTED, Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/library/person-population.toml"))).expect("the shipped population is checked by the tests")
    }

    /// Check every distribution against its physical range. Every loader calls this.
    pub fn validate(&self) -> Result<(), PopulationError> {
        self.visual_delay_s.check("visual_delay_s", 0.0, 0.5)?;
        self.auditory_delay_s.check("auditory_delay_s", 0.0, 0.5)?;
        self.decision_interval_s.check("decision_interval_s", 0.01, 1.0)?;
        self.peak_speed_mps.check("peak_speed_mps", 0.1, 10.0)?;
        self.fitts_intercept_s.check("fitts_intercept_s", 0.0, 1.0)?;
        self.fitts_slope_s_per_bit.check("fitts_slope_s_per_bit", 0.0, 1.0)?;
        self.noise_per_speed_s.check("noise_per_speed_s", 0.0, 0.2)?;
        self.noise_floor_m.check("noise_floor_m", 0.0, 0.1)?;
        self.aggression.check("aggression", 0.0, 1.0)?;
        self.exploration.check("exploration", 0.0, 1.0)?;
        self.learning_rate.check("learning_rate", 0.0, 1.0)?;
        self.fatigue_per_game.check("fatigue_per_game", 0.0, 0.5)?;
        self.min_vigour.check("min_vigour", 0.1, 1.0)?;
        self.belief_offset_sd_m.check("belief_offset_sd_m", 0.0, 0.5)?;
        self.robot_speed_prior_mps.check("robot_speed_prior_mps", 0.1, 10.0)?;
        self.robot_speed_memory_s.check("robot_speed_memory_s", 0.01, 100.0)?;
        self.hold_prior_s.check("hold_prior_s", 0.05, 3.0)?;
        self.tactic_prior_points_per_s.check("tactic_prior_points_per_s", -100.0, 100.0)?;
        self.patience_scale.check("patience_scale", 0.05, 5.0)?;
        Ok(())
    }

    /// Parse and check a population; `path` names it in errors. Fields left out keep their
    /// defaults.
    pub fn parse(text: &str, path: &Path) -> Result<Self, PopulationError> {
        let p: PersonPopulation = toml::from_str(text).map_err(|e| PopulationError::Parse { path: path.to_owned(), message: e.to_string().trim_end().to_owned() })?;
        p.validate()?;
        Ok(p)
    }

    /// Read, parse and check a population file.
    pub fn load(path: &Path) -> Result<Self, PopulationError> {
        let text = std::fs::read_to_string(path).map_err(|e| PopulationError::Read { path: path.to_owned(), message: e.to_string() })?;
        Self::parse(&text, path)
    }

    /// The population as TOML (what a calibration writes).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a population is plain numbers")
    }

    /// Draw one person. The same seed gives the same person.
    pub fn draw(&self, seed: u64) -> PersonTraits {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ TRAITS_STREAM);
        let r = &mut rng;
        let visual_delay_s = self.visual_delay_s.sample(r);
        let auditory_delay_s = self.auditory_delay_s.sample(r);
        let decision_interval_s = self.decision_interval_s.sample(r);
        let peak_speed_mps = self.peak_speed_mps.sample(r);
        let fitts_intercept_s = self.fitts_intercept_s.sample(r);
        let fitts_slope_s_per_bit = self.fitts_slope_s_per_bit.sample(r);
        let noise_per_speed_s = self.noise_per_speed_s.sample(r);
        let noise_floor_m = self.noise_floor_m.sample(r);
        let aggression = self.aggression.sample(r);
        let exploration = self.exploration.sample(r);
        let learning_rate = self.learning_rate.sample(r);
        let fatigue_per_game = self.fatigue_per_game.sample(r);
        let min_vigour = self.min_vigour.sample(r);
        let sd = self.belief_offset_sd_m.sample(r);
        let n = Normal::new(0.0f32, sd.max(0.0)).unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("sd 0 is valid"));
        let belief_offset_m = [n.sample(r), n.sample(r), n.sample(r)];
        let robot_speed_prior_mps = self.robot_speed_prior_mps.sample(r);
        let robot_speed_memory_s = self.robot_speed_memory_s.sample(r);
        let hold_prior_s = self.hold_prior_s.sample(r);
        let mut tactic_prior_points_per_s = [0.0; super::tactics::TACTICS];
        for v in &mut tactic_prior_points_per_s {
            *v = self.tactic_prior_points_per_s.sample(r);
        }
        // Drawn last, so that adding it left every earlier trait of a seed as it was.
        let patience_scale = self.patience_scale.sample(r);
        PersonTraits {
            seed,
            visual_delay_s,
            auditory_delay_s,
            decision_interval_s,
            peak_speed_mps,
            fitts_intercept_s,
            fitts_slope_s_per_bit,
            noise_per_speed_s,
            noise_floor_m,
            aggression,
            exploration,
            learning_rate,
            fatigue_per_game,
            min_vigour,
            belief_offset_m,
            robot_speed_prior_mps,
            robot_speed_memory_s,
            hold_prior_s,
            tactic_prior_points_per_s,
            patience_scale,
        }
    }
}

/// One synthetic person: the traits drawn from a [`PersonPopulation`] (see it for the meaning
/// and source of each). Stored with a synthetic session.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PersonTraits {
    /// The seed the traits were drawn with (the first game's seed).
    pub seed: u64,
    /// Visual delay, seconds.
    pub visual_delay_s: f32,
    /// Auditory reaction delay, seconds.
    pub auditory_delay_s: f32,
    /// Decision interval, seconds.
    pub decision_interval_s: f32,
    /// Fresh peak speed of any point of the bat, m/s.
    pub peak_speed_mps: f32,
    /// Fitts' law a, seconds.
    pub fitts_intercept_s: f32,
    /// Fitts' law b, seconds per bit.
    pub fitts_slope_s_per_bit: f32,
    /// End-point sd per unit mean speed, seconds.
    pub noise_per_speed_s: f32,
    /// End-point sd floor, metres.
    pub noise_floor_m: f32,
    /// Aggression in [0, 1].
    pub aggression: f32,
    /// Exploration in [0, 1].
    pub exploration: f32,
    /// Learning rate.
    pub learning_rate: f32,
    /// Peak speed lost per game.
    pub fatigue_per_game: f32,
    /// Lowest vigour.
    pub min_vigour: f32,
    /// Error of the first guess of the target centre (world x, y, z), metres.
    pub belief_offset_m: [f32; 3],
    /// First guess of the robot's bat speed, m/s.
    pub robot_speed_prior_mps: f32,
    /// Memory of the running estimate of the robot's bat speed, seconds.
    pub robot_speed_memory_s: f32,
    /// How long the person means to stay in the target at first, seconds.
    pub hold_prior_s: f32,
    /// Starting value of each tactic (in [`super::Tactic::ALL`] order), points per second.
    pub tactic_prior_points_per_s: [f32; super::tactics::TACTICS],
    /// Patience for an opening, as a multiple of each tactic's.
    pub patience_scale: f32,
}

impl PersonTraits {
    /// The same person devoted to one tactic: it values `tactic` far above every other and
    /// never explores, so it plays `tactic` on every turn (for traces and tests of one tactic).
    pub fn devoted_to(self, tactic: super::Tactic) -> Self {
        let mut prior = [-1000.0; super::tactics::TACTICS];
        prior[tactic.index()] = 1000.0;
        Self { tactic_prior_points_per_s: prior, exploration: 0.0, ..self }
    }
}
