//! Who a synthetic participant is besides how it plays: its body's heart-rate response and its
//! way of answering questionnaires, drawn per participant from a [`ParticipantPopulation`].
//!
//! How it plays is the policy library's person model (`fencing_policies::attackers::person`);
//! this is the rest of the participant. Each figure says where it comes from:
//!
//! - **Literature** (fixed, not fitted): resting heart rate of healthy adults 60–80 bpm, slow
//!   walking 15–30 bpm above it (see [`crate::heart_rate::simulated`]).
//! - **Fitted** by `fencing calibrate-participant` to the seed's published shares (Table 4.1's
//!   TAM distributions; section 4.4.1's heart-rate shares: 92.6 % of games peak above the walking
//!   baseline, 29 % at 1.2× or more, the highest 58 % above; all four heart-rate groups of
//!   Fig. 4.5b filled; the difficulty–enjoyment correlation of 0.6): the exertion, arousal and
//!   penalty responses of the heart; the TAM item centres, the spread of acceptance between
//!   people and of answers within a person; how much a person enjoys a challenge and how noisy
//!   their impression of a section is (`fencing_runtime::participant_calibration::FIT_PARAMETERS`
//!   lists them with their bounds).
//! - **Ours** (fixed, stated): the scales that turn a section's score and penalties into the
//!   challenge felt, the weight of progress and of the session's enjoyment, the band within which
//!   two sections feel equal.

use std::path::{Path, PathBuf};

use fencing_policies::attackers::person::{Dist, PopulationError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::heart_rate::SimulatedHeartRateConfig;

/// The fitted population, embedded (`fencing calibrate-participant` writes it; its header says
/// how well it fits).
const FITTED: &str = include_str!("../../calibration/participant-population.toml");

/// Draws of the heart and of the answers come from streams of their own, so that adding a
/// field to one does not change the other.
const HEART_STREAM: u64 = 0x4852_5f50_4152_5449;
const ANSWER_STREAM: u64 = 0x414e_5357_4552_5331;
const DEMOGRAPHICS_STREAM: u64 = 0x4445_4d4f_4752_4150;

/// Who the participants are (the demographics questionnaire's answers), from section 4.4's
/// description of its 16 participants. Not fitted: nothing else in the model depends on them
/// (how a synthetic person plays and answers does not follow from its age, sex or exercise), so
/// a synthetic study's demographics reproduce the seed's sample and its Increased Engagement
/// split by exercise group shows no difference by construction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemographicsModel {
    /// Age, years (the seed: M = 28.8, SD = 5.56; the clip to 18–60 is ours).
    pub age_years: Dist,
    /// Chance of answering `female` to the sex item, otherwise `male` (the seed: 6 of 16).
    pub female_share: f32,
    /// Hours of physical exercise in a typical week, rounded to the half hour (ours: a normal of
    /// mean 3.15 h and SD 2.5 h, clipped to 0–20 h and rounded, puts Φ((2.75 − 3.15)/2.5) =
    /// 43.6 % below three hours, the seed's 7 of 16 = 43.75 %, and Φ((0.25 − 3.15)/2.5) = 12 % at
    /// zero; the unit test below checks the share on 4000 draws).
    pub exercise_hours_per_week: Dist,
    /// Chance of ticking each form of exercise of
    /// [`crate::questionnaire::EXERCISE_FORMS`], in its order, for a person who exercises
    /// (ours: the seed names jogging, walking, cardio and weight training as the most frequent
    /// and gives no shares).
    pub exercise_form_chances: [f32; 8],
}

impl Default for DemographicsModel {
    fn default() -> Self {
        DemographicsModel {
            age_years: Dist::Normal { mean: 28.8, sd: 5.56, lo: 18.0, hi: 60.0 },
            female_share: 6.0 / 16.0,
            exercise_hours_per_week: Dist::Normal { mean: 3.15, sd: 2.5, lo: 0.0, hi: 20.0 },
            exercise_form_chances: [0.45, 0.45, 0.4, 0.4, 0.2, 0.15, 0.15, 0.1],
        }
    }
}

/// One synthetic participant's demographics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Demographics {
    /// Whole years.
    pub age_years: u8,
    /// `true`: answers `female`; `false`: `male`.
    pub female: bool,
    /// Hours per week, a multiple of 0.5.
    pub exercise_hours_per_week: f32,
    /// Which of [`crate::questionnaire::EXERCISE_FORMS`] the person does (none when they do not
    /// exercise).
    pub exercise_forms: [bool; 8],
}

/// The seven items of the modified TAM, in the order of Table 4.1.
pub const TAM_ITEM_IDS: [&str; 7] = ["tam.pu", "tam.peou", "tam.att", "tam.itu", "tam.penj", "tam.de", "tam.ie"];

/// How answers follow from the experience: the figures every participant of a population shares
/// (what differs per person is in [`ResponseStyle`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnswerModel {
    /// Each TAM item's centre for a person of average acceptance who enjoyed the session as
    /// much as the average, Likert points, in [`TAM_ITEM_IDS`] order (fitted).
    pub tam_centre: [f32; 7],
    /// Spread of one answer around its item's centre, Likert points, [`TAM_ITEM_IDS`] order
    /// (fitted: items differ in how much people disagree on them, Table 4.1).
    pub tam_noise_sd: [f32; 7],
    /// Spread of a person's impression of a section (its difficulty, enjoyment, intelligence)
    /// around what the games say, in units of challenge (fitted).
    pub impression_noise_sd: f32,
    /// Points of mean score per unit of challenge felt (ours). The challenge is felt relative to
    /// the sections played so far (their mean is the person's reference), so the robots of a
    /// session are judged against each other, not against an absolute scale.
    pub challenge_score_scale_points: f32,
    /// Penalty tones per game per unit of challenge felt (ours).
    pub challenge_penalty_scale: f32,
    /// Enjoyment per unit of progress (last game's score minus the first's, in score-scale
    /// units) within a section (ours).
    pub progress_weight: f32,
    /// How much the session's mean enjoyment moves every TAM answer, Likert points per unit
    /// (ours).
    pub tam_enjoyment_weight: f32,
    /// Two sections whose impressions differ by less than this feel equal (ours).
    pub equal_band: f32,
}

/// The population synthetic participants are drawn from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticipantPopulation {
    /// Resting heart rate, bpm (literature: 60–80).
    pub resting_bpm: Dist,
    /// Walking heart rate above resting, bpm (literature: 15–30).
    pub walking_rise_bpm: Dist,
    /// Heart rate per m/s of mean bat speed while playing, bpm·s/m (fitted).
    pub exertion_bpm_per_mps: Dist,
    /// Heart rate from competing alone while playing, bpm (fitted).
    pub arousal_bpm: Dist,
    /// Heart-rate bump after each penalty tone (surprise, frustration), bpm (fitted).
    pub penalty_bump_bpm: Dist,
    /// How strongly this person's heart responds, a factor on both the exertion and the arousal
    /// drawn above (fitted): people differ in fitness and in how much a contest stirs them, and
    /// the two go together within a person, so the calm and the stirred both occur (Fig. 4.5b
    /// fills the low and the ultra-high groups).
    pub heart_reactivity: Dist,
    /// A person's acceptance of competitive robots, added to every TAM item's centre, Likert
    /// points (fitted: its spread).
    pub acceptance: Dist,
    /// How much a section's challenge adds to its enjoyment, per unit of challenge: above 0 the
    /// person enjoys a harder robot (fitted).
    pub challenge_seeking: Dist,
    /// How answers follow from the experience, the same for every person (the `[answers]`
    /// table).
    pub answers: AnswerModel,
    /// Who the participants are (the `[demographics]` table; absent: the seed's study one, as
    /// [`DemographicsModel::default`] states).
    #[serde(default)]
    pub demographics: DemographicsModel,
}

impl Default for ParticipantPopulation {
    /// The prior the calibration starts from.
    fn default() -> Self {
        ParticipantPopulation {
            resting_bpm: Dist::Uniform { lo: 60.0, hi: 80.0 },
            walking_rise_bpm: Dist::Uniform { lo: 15.0, hi: 30.0 },
            exertion_bpm_per_mps: Dist::Uniform { lo: 10.0, hi: 50.0 },
            arousal_bpm: Dist::Uniform { lo: 5.0, hi: 15.0 },
            penalty_bump_bpm: Dist::Uniform { lo: 2.0, hi: 6.0 },
            heart_reactivity: Dist::Fixed { value: 1.0 },
            acceptance: Dist::Normal { mean: 0.0, sd: 0.6, lo: -2.0, hi: 2.0 },
            challenge_seeking: Dist::Normal { mean: 0.8, sd: 0.5, lo: -2.0, hi: 3.0 },
            answers: AnswerModel {
                tam_centre: [3.9, 3.3, 3.8, 3.8, 4.3, 4.2, 3.7],
                tam_noise_sd: [0.5; 7],
                impression_noise_sd: 0.4,
                challenge_score_scale_points: 200.0,
                challenge_penalty_scale: 20.0,
                progress_weight: 0.3,
                tam_enjoyment_weight: 0.5,
                equal_band: 0.15,
            },
            demographics: DemographicsModel::default(),
        }
    }
}

impl ParticipantPopulation {
    /// The population fitted to the seed (`study/calibration/participant-population.toml`).
    pub fn fitted() -> Self {
        Self::parse(FITTED, Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/calibration/participant-population.toml"))).expect("the shipped population is checked by the tests")
    }

    /// Check every figure against its plausible range. Every loader calls this.
    pub fn validate(&self) -> Result<(), PopulationError> {
        self.resting_bpm.check("resting_bpm", 30.0, 120.0)?;
        self.walking_rise_bpm.check("walking_rise_bpm", 0.0, 80.0)?;
        self.exertion_bpm_per_mps.check("exertion_bpm_per_mps", 0.0, 300.0)?;
        self.arousal_bpm.check("arousal_bpm", 0.0, 80.0)?;
        self.penalty_bump_bpm.check("penalty_bump_bpm", 0.0, 40.0)?;
        self.heart_reactivity.check("heart_reactivity", 0.0, 5.0)?;
        self.acceptance.check("acceptance", -4.0, 4.0)?;
        self.challenge_seeking.check("challenge_seeking", -5.0, 5.0)?;
        let field = |field: &'static str, v: f32, lo: f32, hi: f32| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(PopulationError::Field { field, reason: format!("{v} is not in [{lo}, {hi}]") })
            }
        };
        for c in self.answers.tam_centre {
            field("tam_centre", c, 0.0, 6.0)?;
        }
        for sd in self.answers.tam_noise_sd {
            field("tam_noise_sd", sd, 0.0, 3.0)?;
        }
        field("impression_noise_sd", self.answers.impression_noise_sd, 0.0, 5.0)?;
        field("challenge_score_scale_points", self.answers.challenge_score_scale_points, 1.0, 10_000.0)?;
        field("challenge_penalty_scale", self.answers.challenge_penalty_scale, 0.1, 10_000.0)?;
        field("progress_weight", self.answers.progress_weight, -5.0, 5.0)?;
        field("tam_enjoyment_weight", self.answers.tam_enjoyment_weight, -5.0, 5.0)?;
        field("equal_band", self.answers.equal_band, 0.0, 5.0)?;
        let d = &self.demographics;
        d.age_years.check("demographics.age_years", 18.0, 99.0)?;
        d.exercise_hours_per_week.check("demographics.exercise_hours_per_week", 0.0, 80.0)?;
        field("demographics.female_share", d.female_share, 0.0, 1.0)?;
        for c in d.exercise_form_chances {
            field("demographics.exercise_form_chances", c, 0.0, 1.0)?;
        }
        Ok(())
    }

    /// Parse and check a population; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, PopulationError> {
        let p: ParticipantPopulation = toml::from_str(text).map_err(|e| PopulationError::Parse { path: path.to_owned(), message: e.to_string().trim_end().to_owned() })?;
        p.validate()?;
        Ok(p)
    }

    /// Read, parse and check a population file.
    pub fn load(path: &Path) -> Result<Self, PopulationError> {
        let text = std::fs::read_to_string(path).map_err(|e| PopulationError::Read { path: PathBuf::from(path), message: e.to_string() })?;
        Self::parse(&text, path)
    }

    /// The population as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a population is plain numbers")
    }

    /// Draw one participant; the same seed gives the same participant.
    pub fn draw(&self, seed: u64) -> ParticipantTraits {
        let mut heart = ChaCha8Rng::seed_from_u64(seed ^ HEART_STREAM);
        let h = &mut heart;
        let resting_bpm = f64::from(self.resting_bpm.sample(h));
        let walking_bpm = resting_bpm + f64::from(self.walking_rise_bpm.sample(h));
        let exertion_bpm_per_mps = f64::from(self.exertion_bpm_per_mps.sample(h));
        let arousal_bpm = f64::from(self.arousal_bpm.sample(h));
        let penalty_bump_bpm = f64::from(self.penalty_bump_bpm.sample(h));
        let reactivity = f64::from(self.heart_reactivity.sample(h));
        let (exertion_bpm_per_mps, arousal_bpm) = (reactivity * exertion_bpm_per_mps, reactivity * arousal_bpm);
        let heart_rate = SimulatedHeartRateConfig { resting_bpm, walking_bpm, exertion_bpm_per_mps, arousal_bpm, penalty_bump_bpm, seed, ..SimulatedHeartRateConfig::default() };
        let mut answers = ChaCha8Rng::seed_from_u64(seed ^ ANSWER_STREAM);
        let a = &mut answers;
        let response = ResponseStyle { acceptance: self.acceptance.sample(a), challenge_seeking: self.challenge_seeking.sample(a), model: self.answers };
        let mut who = ChaCha8Rng::seed_from_u64(seed ^ DEMOGRAPHICS_STREAM);
        let w = &mut who;
        let d = &self.demographics;
        let age_years = d.age_years.sample(w).round().clamp(18.0, 99.0) as u8;
        let female = w.random_bool(f64::from(d.female_share).clamp(0.0, 1.0));
        let exercise_hours_per_week = ((d.exercise_hours_per_week.sample(w) * 2.0).round() / 2.0).clamp(0.0, 80.0);
        let mut exercise_forms = [false; 8];
        for (form, &chance) in exercise_forms.iter_mut().zip(&d.exercise_form_chances) {
            *form = w.random_bool(f64::from(chance).clamp(0.0, 1.0));
        }
        if exercise_hours_per_week == 0.0 {
            exercise_forms = [false; 8];
        } else if !exercise_forms.contains(&true) {
            exercise_forms[1] = true; // Someone who exercises and ticked nothing walks.
        }
        let demographics = Demographics { age_years, female, exercise_hours_per_week, exercise_forms };
        ParticipantTraits { seed, heart_rate, response, demographics }
    }
}

/// How one participant answers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ResponseStyle {
    /// Added to every TAM item's centre, Likert points.
    pub acceptance: f32,
    /// Enjoyment per unit of challenge.
    pub challenge_seeking: f32,
    /// The population's answer model (stored with the person, so a session's record says
    /// everything its answers came from).
    pub model: AnswerModel,
}

/// One synthetic participant besides its play: stored with its session.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParticipantTraits {
    /// The seed they were drawn from (the session's).
    pub seed: u64,
    /// The body's heart-rate response (the simulated sensor's parameters).
    pub heart_rate: SimulatedHeartRateConfig,
    /// The way of answering.
    pub response: ResponseStyle,
    /// The demographics questionnaire's answers.
    pub demographics: Demographics,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_population_parses_and_draws_within_its_ranges() {
        let p = ParticipantPopulation::fitted();
        for seed in 0..200 {
            let t = p.draw(seed);
            assert!((60.0..=80.0).contains(&t.heart_rate.resting_bpm), "{t:?}");
            assert!(t.heart_rate.walking_bpm - t.heart_rate.resting_bpm >= 15.0 - 1e-6);
            assert_eq!(t, p.draw(seed), "the same seed draws the same participant");
        }
        assert_ne!(p.draw(1), p.draw(2));
    }

    #[test]
    fn the_demographics_reproduce_the_seeds_participants_in_a_large_sample() {
        let p = ParticipantPopulation::fitted();
        let n = 4000;
        let d: Vec<Demographics> = (0..n).map(|seed| p.draw(seed).demographics).collect();
        let ages: Vec<f64> = d.iter().map(|d| f64::from(d.age_years)).collect();
        let mean = ages.iter().sum::<f64>() / n as f64;
        let sd = (ages.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        assert!((mean - 28.8).abs() < 0.4 && (sd - 5.56).abs() < 0.4, "age {mean} ({sd})");
        let share = |f: &dyn Fn(&Demographics) -> bool| d.iter().filter(|x| f(x)).count() as f64 / n as f64;
        assert!((share(&|x| x.female) - 6.0 / 16.0).abs() < 0.03);
        assert!((share(&|x| f64::from(x.exercise_hours_per_week) < crate::questionnaire::EXERCISE_SPLIT_HOURS) - 7.0 / 16.0).abs() < 0.03);
        for x in &d {
            assert_eq!(x.exercise_hours_per_week * 2.0, (x.exercise_hours_per_week * 2.0).round(), "half hours");
            assert_eq!(x.exercise_hours_per_week > 0.0, x.exercise_forms.contains(&true), "{x:?}");
        }
        // The demographics have their own stream: the heart and the answers are as before.
        let mut other = p;
        other.demographics.female_share = 1.0;
        assert_eq!(other.draw(7).heart_rate, p.draw(7).heart_rate);
        assert_eq!(other.draw(7).response, p.draw(7).response);
    }

    #[test]
    fn a_bad_field_is_named() {
        let mut text = ParticipantPopulation::default().to_toml();
        text = text.replace("impression_noise_sd = 0.4", "impression_noise_sd = -1.0");
        let e = ParticipantPopulation::parse(&text, Path::new("pop.toml")).unwrap_err().to_string();
        assert!(e.contains("impression_noise_sd"), "{e}");
        let e = ParticipantPopulation::parse("resting_bpm = 3", Path::new("pop.toml")).unwrap_err().to_string();
        assert!(e.contains("pop.toml"), "{e}");
    }
}
