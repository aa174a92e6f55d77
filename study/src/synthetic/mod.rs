//! The synthetic participant of testing mode: plays as the policy library's person model (one
//! person for the whole session, drawn from the session's seed, learning and tiring from game to
//! game) unless the protocol names other synthetic attackers, and answers every questionnaire
//! from its experience of the games, seeded, through the same validating door as a person.
//!
//! **Who it is** ([`ParticipantTraits`], drawn from the [`ParticipantPopulation`] fitted by
//! `fencing calibrate-participant`, stored with the session): a heart (the simulated sensor's
//! baselines, exertion, arousal and penalty responses) and a response style (acceptance of
//! competitive robots, how much a challenge is enjoyed, the spread of answers and impressions).
//!
//! **What it experienced** in a section ([`Experience`]): the challenge felt (a low mean score
//! and many penalty tones, against the mean of the sections played so far), progress (last game's score against the first's), how far its heart
//! rate rose above its walking baseline.
//!
//! **What it answers:**
//! - a section's *difficulty* is the challenge felt, its *enjoyment* the challenge weighted by the
//!   person's challenge seeking plus progress, its robot's *intelligence* the challenge; each an
//!   impression with the person's noise (drawn once per section and aspect, so every comparison
//!   of the same section agrees); two impressions within the equal band are "equal";
//! - the TAM: each item's centre plus the person's acceptance plus the session's enjoyment, with
//!   answer noise, rounded to the scale;
//! - demographics (age, sex, weekly exercise and its forms) as drawn with the person
//!   ([`Demographics`], from the seed's description of its participants);
//! - adjectives with probabilities that follow enjoyment, challenge and heart rate (Fig. 4.5b:
//!   higher heart rate went with feeling motivated, intimidated, physically demanded).

pub mod calibration;
pub mod population;

use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use fencing_policies::attackers::Strategy;
use fencing_policies::library::PERSON;

pub use population::{AnswerModel, Demographics, DemographicsModel, ParticipantPopulation, ParticipantTraits, ResponseStyle, TAM_ITEM_IDS};

use crate::questionnaire::{FormAnswers, ItemKind, Questionnaire, QuestionnaireKind, EXERCISE_FORMS, OTHERS};
use crate::session::respondent::{Respondent, SectionHistory, SessionHistory};

/// A seeded synthetic participant.
#[derive(Debug, Clone)]
pub struct SyntheticParticipant {
    /// Answer noise.
    rng: ChaCha8Rng,
    /// Which synthetic attacker plays the next game (apart from `rng`, so that the answers do
    /// not depend on whether this instance also chose the attackers).
    choosing: ChaCha8Rng,
    strategies: Vec<String>,
    current: Option<String>,
    traits: ParticipantTraits,
}

/// What a participant experienced in one section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experience {
    /// Section number.
    pub section: usize,
    /// Challenge felt: −mean score / score scale + penalties per game / penalty scale.
    pub challenge: f64,
    /// Last game's score minus the first's, in score-scale units.
    pub progress: f64,
    /// Mean peak heart rate over the walking baseline, minus 1 (0 when unknown).
    pub heart_rate_excess: f64,
}

/// The aspects a participant has an impression of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aspect {
    /// How difficult the section was.
    Difficulty,
    /// How enjoyable.
    Enjoyment,
    /// How intelligent its robot seemed.
    Intelligence,
}

impl SyntheticParticipant {
    /// A participant drawn from `seed` (the fitted population), playing among the synthetic
    /// attackers `strategies` (empty: the person model alone, [`PERSON`]).
    pub fn new(seed: u64, strategies: &[String]) -> Self {
        Self::with_traits(ParticipantPopulation::fitted().draw(seed), strategies)
    }

    /// A participant with the given traits (a calibration's candidate, a stored participant).
    pub fn with_traits(traits: ParticipantTraits, strategies: &[String]) -> Self {
        let rng = ChaCha8Rng::seed_from_u64(traits.seed ^ 0x5359_4e54_4845_5449);
        let choosing = ChaCha8Rng::seed_from_u64(traits.seed ^ 0x4154_5441_434b_4552);
        let strategies = if strategies.is_empty() { vec![PERSON.to_owned()] } else { strategies.to_vec() };
        SyntheticParticipant { rng, choosing, strategies, current: None, traits }
    }

    /// Who this participant is.
    pub fn traits(&self) -> &ParticipantTraits {
        &self.traits
    }

    fn likert(&mut self, centre: f64, sd: f32) -> String {
        let sd = f64::from(sd);
        let noise = Normal::new(0.0, sd.max(0.0)).map_or(0.0, |n| n.sample(&mut self.rng));
        ((centre + noise).round().clamp(1.0, 5.0) as u8).to_string()
    }

    /// What the participant experienced in `section`.
    pub fn experience(&self, section: &SectionHistory, walking_baseline_bpm: Option<f64>) -> Experience {
        let r = &self.traits.response;
        let n = section.scores.len().max(1) as f64;
        let mean_penalties = section.penalties.iter().sum::<i64>() as f64 / n;
        let challenge = -section.mean_score() / f64::from(r.model.challenge_score_scale_points) + mean_penalties / f64::from(r.model.challenge_penalty_scale);
        let progress = match (section.scores.first(), section.scores.last()) {
            (Some(a), Some(b)) if section.scores.len() > 1 => (b - a) as f64 / f64::from(r.model.challenge_score_scale_points),
            _ => 0.0,
        };
        let peaks: Vec<f64> = section.peak_heart_rates_bpm.iter().flatten().map(|&p| f64::from(p)).collect();
        let heart_rate_excess = match walking_baseline_bpm {
            Some(w) if w > 0.0 && !peaks.is_empty() => peaks.iter().sum::<f64>() / peaks.len() as f64 / w - 1.0,
            _ => 0.0,
        };
        Experience { section: section.number, challenge, progress, heart_rate_excess }
    }

    /// The participant's impression of one aspect of a section: what the games say plus a noise
    /// drawn once per participant, section and aspect.
    pub fn impression(&self, e: &Experience, aspect: Aspect) -> f64 {
        let r = &self.traits.response;
        let base = match aspect {
            Aspect::Difficulty | Aspect::Intelligence => e.challenge,
            Aspect::Enjoyment => f64::from(r.challenge_seeking) * e.challenge + f64::from(r.model.progress_weight) * e.progress,
        };
        let code = match aspect {
            Aspect::Difficulty => 1u64,
            Aspect::Enjoyment => 2,
            Aspect::Intelligence => 3,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(self.traits.seed ^ 0x494d_5052_4553_5300 ^ ((e.section as u64) << 8) ^ code);
        let sd = f64::from(r.model.impression_noise_sd).max(0.0);
        base + Normal::new(0.0, sd).map_or(0.0, |n| n.sample(&mut rng))
    }
}

/// The experience of every section in `history`, the challenge relative to the sections'
/// mean (the person's reference: the robots of a session are judged against each other).
fn experiences(p: &SyntheticParticipant, history: &SessionHistory) -> Vec<Experience> {
    let mut seen: Vec<Experience> = history.sections.iter().map(|s| p.experience(s, history.walking_baseline_bpm)).collect();
    let reference = seen.iter().map(|e| e.challenge).sum::<f64>() / seen.len().max(1) as f64;
    for e in &mut seen {
        e.challenge -= reference;
    }
    seen
}

impl Respondent for SyntheticParticipant {
    fn attacker(&mut self, _section: Option<usize>, _game_index: u32) -> String {
        // Mostly keep the current strategy; now and then explore another (the seed's better
        // players kept trying new strategies).
        let keep = self.current.is_some() && self.choosing.random_bool(0.6);
        if !keep {
            self.current = self.strategies.choose(&mut self.choosing).cloned();
        }
        self.current
            .clone()
            .unwrap_or_else(|| Strategy::Stab.name().to_owned())
    }

    fn answer(&mut self, q: &Questionnaire, history: &SessionHistory) -> Option<FormAnswers> {
        let mut form = FormAnswers::new();
        let section_number = q.section_number();
        let seen = experiences(self, history);
        let of = |n: usize| seen.iter().find(|e| e.section == n).copied();
        let r = self.traits.response;
        let band = f64::from(r.model.equal_band);
        match q.kind {
            QuestionnaireKind::Tam => {
                // The session's enjoyment (the section's when the TAM follows one section).
                let felt: Vec<f64> = match section_number.and_then(of) {
                    Some(e) => vec![self.impression(&e, Aspect::Enjoyment)],
                    None => seen.iter().map(|e| self.impression(e, Aspect::Enjoyment)).collect(),
                };
                let enjoyment = if felt.is_empty() { 0.0 } else { felt.iter().sum::<f64>() / felt.len() as f64 };
                for item in &q.items {
                    let Some(i) = TAM_ITEM_IDS.iter().position(|id| *id == item.id) else {
                        continue;
                    };
                    let centre = f64::from(r.model.tam_centre[i]) + f64::from(r.acceptance) + f64::from(r.model.tam_enjoyment_weight) * enjoyment;
                    let v = self.likert(centre, r.model.tam_noise_sd[i]);
                    form.insert(item.id.clone(), vec![v]);
                }
            }
            QuestionnaireKind::AdjectiveChecklist => {
                let e = section_number.and_then(of).unwrap_or(Experience { section: 0, challenge: 0.0, progress: 0.0, heart_rate_excess: 0.0 });
                let joy = self.impression(&e, Aspect::Enjoyment).clamp(-2.0, 2.0);
                let challenge = e.challenge.clamp(-2.0, 2.0);
                let heart = e.heart_rate_excess.clamp(0.0, 1.0);
                let mut ticked = Vec::new();
                let chances = [
                    ("exciting", 0.5 + 0.25 * joy),
                    ("joyful", 0.35 + 0.25 * joy),
                    ("frustrating", 0.15 + 0.25 * (challenge - joy)),
                    ("motivating", 0.35 + 0.15 * joy + 0.5 * heart),
                    ("amusing", 0.3 + 0.15 * joy),
                    ("intimidating", 0.05 + 0.4 * heart),
                    ("physically_demanding", 0.1 + 1.5 * heart),
                    ("cognitively_demanding", 0.3 + 0.2 * challenge),
                    ("boring", 0.05 - 0.05 * challenge),
                ];
                for (v, p) in chances {
                    if self.rng.random_bool(p.clamp(0.0, 1.0)) {
                        ticked.push(v.to_owned());
                    }
                }
                if self.rng.random_bool(0.1) {
                    ticked.push(OTHERS.to_owned());
                    form.insert("adjectives.other".into(), vec!["tiring".into()]);
                }
                if ticked.is_empty() {
                    ticked.push(if joy >= 0.0 { "exciting" } else { "frustrating" }.to_owned());
                }
                form.insert("adjectives".into(), ticked);
            }
            QuestionnaireKind::PairwiseComparison => {
                for item in &q.items {
                    // compare.section-K.section-J.aspect
                    let parts: Vec<&str> = item.id.split('.').collect();
                    let (Some(k), Some(j), Some(aspect)) = (parts.get(1), parts.get(2), parts.get(3)) else {
                        continue;
                    };
                    let n = |s: &str| s.strip_prefix("section-").and_then(|n| n.parse::<usize>().ok());
                    let aspect = match *aspect {
                        "difficulty" => Aspect::Difficulty,
                        "enjoyment" => Aspect::Enjoyment,
                        _ => Aspect::Intelligence,
                    };
                    let v = match (n(k).and_then(of), n(j).and_then(of)) {
                        (Some(a), Some(b)) => {
                            let d = self.impression(&a, aspect) - self.impression(&b, aspect);
                            if d > band {
                                "more"
                            } else if d < -band {
                                "less"
                            } else {
                                "equal"
                            }
                        }
                        _ => "equal",
                    };
                    form.insert(item.id.clone(), vec![v.into()]);
                }
            }
            QuestionnaireKind::Demographics => {
                let d = self.traits.demographics;
                form.insert("demo.age".into(), vec![d.age_years.to_string()]);
                form.insert("demo.sex".into(), vec![if d.female { "female" } else { "male" }.into()]);
                form.insert("demo.exercise_hours".into(), vec![d.exercise_hours_per_week.to_string()]);
                let forms: Vec<String> = EXERCISE_FORMS.iter().zip(d.exercise_forms).filter(|(_, ticked)| *ticked).map(|((v, _), _)| (*v).to_owned()).collect();
                if !forms.is_empty() {
                    form.insert("demo.exercise_forms".into(), forms);
                }
            }
            QuestionnaireKind::ShortQuestion1 => {
                form.insert("sq1.change".into(), vec!["Let me see the target zone at the start of each game.".into()]);
            }
            QuestionnaireKind::ShortQuestion2 | QuestionnaireKind::ShortQuestion3 | QuestionnaireKind::ShortQuestion4 => {
                let (choice_id, why_id, aspect, why) = match q.kind {
                    QuestionnaireKind::ShortQuestion2 => ("sq2.choice", "sq2.why", Aspect::Difficulty, "It kept me from scoring."),
                    QuestionnaireKind::ShortQuestion3 => ("sq3.choice", "sq3.why", Aspect::Enjoyment, "It was the better challenge."),
                    _ => ("sq4.choice", "sq4.why", Aspect::Intelligence, "It seemed to anticipate my moves."),
                };
                let mut felt: Vec<(usize, f64)> = seen.iter().map(|e| (e.section, self.impression(e, aspect))).collect();
                felt.sort_by(|a, b| b.1.total_cmp(&a.1));
                let choice = match felt.as_slice() {
                    [top, next, ..] if top.1 - next.1 > band => format!("section-{}", top.0),
                    [top] => format!("section-{}", top.0),
                    _ => "equally".to_owned(),
                };
                let valid = q.items.iter().find(|i| i.id == choice_id).is_some_and(|i| matches!(&i.kind, ItemKind::Choice { options } if options.iter().any(|o| o.value == choice)));
                form.insert(choice_id.into(), vec![if valid { choice } else { "equally".into() }]);
                form.insert(why_id.into(), vec![why.into()]);
            }
        }
        Some(form)
    }
}
