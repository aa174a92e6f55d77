//! The synthetic participant of testing mode: plays as the policy library's person model (one
//! person for the whole session, drawn from the session's seed, learning and tiring from game to
//! game) unless the protocol names other synthetic attackers, and answers every questionnaire
//! plausibly, seeded, through the same validating door as a person.
//!
//! Its answers follow what happened to it, so that analyses of a synthetic data set have
//! something to find: a latent acceptance of competitive robots (drawn per participant) sets the
//! TAM answers; perceived enjoyment rises with its mean score; the adjectives lean toward
//! joyful/exciting when it scores well and frustrating when it does not, toward physically
//! demanding when its heart rate rose well above its walking baseline; in comparisons a section
//! with a higher mean score is more enjoyable and less difficult.

use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use fencing_policies::attackers::Strategy;
use fencing_policies::library::PERSON;

use crate::questionnaire::{FormAnswers, ItemKind, Questionnaire, QuestionnaireKind, OTHERS};
use crate::session::respondent::{Respondent, SessionHistory};

/// A score difference between two sections' means that the synthetic participant notices, points.
const NOTICED_SCORE_DIFFERENCE: f64 = 25.0;
/// A mean score the synthetic participant finds good, points (the seed's study two means are
/// 350–380, Table/Section 4.4.2).
const GOOD_SCORE: f64 = 200.0;

/// A seeded synthetic participant.
#[derive(Debug, Clone)]
pub struct SyntheticParticipant {
    rng: ChaCha8Rng,
    strategies: Vec<String>,
    current: Option<String>,
    /// Latent acceptance of a competitive robot, on the TAM's 1–5 scale.
    acceptance: f64,
}

impl SyntheticParticipant {
    /// A participant drawn from `seed`, playing among the synthetic attackers `strategies`
    /// (empty: the person model alone, [`PERSON`]).
    pub fn new(seed: u64, strategies: &[String]) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5359_4e54_4845_5449);
        let strategies = if strategies.is_empty() {
            vec![PERSON.to_owned()]
        } else {
            strategies.to_vec()
        };
        let acceptance = rng.random_range(2.8..4.6);
        SyntheticParticipant {
            rng,
            strategies,
            current: None,
            acceptance,
        }
    }

    fn likert(&mut self, centre: f64) -> String {
        let noise: f64 = self.rng.random_range(-0.9..0.9);
        ((centre + noise).round().clamp(1.0, 5.0) as u8).to_string()
    }
}

/// A score mapped to −1…1 around what the participant finds good.
fn score_feeling(mean_score: f64) -> f64 {
    (mean_score / GOOD_SCORE).tanh()
}

impl Respondent for SyntheticParticipant {
    fn attacker(&mut self, _section: Option<usize>, _game_index: u32) -> String {
        // Mostly keep the current strategy; now and then explore another (the seed's better
        // players kept trying new strategies).
        let keep = self.current.is_some() && self.rng.random_bool(0.6);
        if !keep {
            self.current = self.strategies.choose(&mut self.rng).cloned();
        }
        self.current
            .clone()
            .unwrap_or_else(|| Strategy::Stab.name().to_owned())
    }

    fn answer(&mut self, q: &Questionnaire, history: &SessionHistory) -> Option<FormAnswers> {
        let mut form = FormAnswers::new();
        let section_number =
            q.id.strip_prefix("section-")
                .and_then(|r| r.split('/').next())
                .and_then(|n| n.parse::<usize>().ok());
        let mean_of = |n: usize| {
            history
                .sections
                .iter()
                .find(|s| s.number == n)
                .map_or(0.0, |s| s.mean_score())
        };
        let all_scores: Vec<i64> = history
            .sections
            .iter()
            .flat_map(|s| s.scores.iter().copied())
            .collect();
        let overall = if all_scores.is_empty() {
            0.0
        } else {
            all_scores.iter().sum::<i64>() as f64 / all_scores.len() as f64
        };
        let relevant = section_number.map_or(overall, mean_of);
        let feeling = score_feeling(relevant);
        match q.kind {
            QuestionnaireKind::Tam => {
                for item in &q.items {
                    let centre = match item.id.as_str() {
                        "tam.penj" => self.acceptance + 0.8 * feeling,
                        "tam.peou" => 3.0 + 1.0 * feeling,
                        "tam.de" => self.acceptance + 0.4 * feeling,
                        _ => self.acceptance,
                    };
                    let v = self.likert(centre);
                    form.insert(item.id.clone(), vec![v]);
                }
            }
            QuestionnaireKind::AdjectiveChecklist => {
                let section =
                    section_number.and_then(|n| history.sections.iter().find(|s| s.number == n));
                let peak =
                    section.and_then(|s| s.peak_heart_rates_bpm.iter().flatten().max().copied());
                let exertion = match (peak, history.walking_baseline_bpm) {
                    (Some(p), Some(w)) if w > 0.0 => f64::from(p) / w - 1.0,
                    _ => 0.0,
                };
                let mut ticked = Vec::new();
                let chances = [
                    ("exciting", 0.5 + 0.3 * feeling),
                    ("joyful", 0.35 + 0.4 * feeling),
                    ("frustrating", 0.25 - 0.4 * feeling),
                    ("motivating", 0.4),
                    ("amusing", 0.3 + 0.2 * feeling),
                    ("intimidating", 0.1),
                    ("physically_demanding", 0.2 + 1.5 * exertion),
                    ("cognitively_demanding", 0.35 - 0.2 * feeling),
                    ("boring", 0.05),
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
                    ticked.push(
                        if feeling >= 0.0 {
                            "exciting"
                        } else {
                            "frustrating"
                        }
                        .to_owned(),
                    );
                }
                form.insert("adjectives".into(), ticked);
            }
            QuestionnaireKind::PairwiseComparison => {
                for item in &q.items {
                    // compare.section-K.section-J.aspect
                    let parts: Vec<&str> = item.id.split('.').collect();
                    let (Some(k), Some(j), Some(aspect)) =
                        (parts.get(1), parts.get(2), parts.get(3))
                    else {
                        continue;
                    };
                    let n = |s: &str| {
                        s.strip_prefix("section-")
                            .and_then(|n| n.parse::<usize>().ok())
                            .unwrap_or(0)
                    };
                    let diff = mean_of(n(k)) - mean_of(n(j)) + self.rng.random_range(-15.0..15.0);
                    let better = if diff > NOTICED_SCORE_DIFFERENCE {
                        1
                    } else if diff < -NOTICED_SCORE_DIFFERENCE {
                        -1
                    } else {
                        0
                    };
                    let sign = if *aspect == "difficulty" {
                        -better
                    } else {
                        better
                    };
                    let v = match sign {
                        1 => "more",
                        -1 => "less",
                        _ => "equal",
                    };
                    form.insert(item.id.clone(), vec![v.into()]);
                }
            }
            QuestionnaireKind::ShortQuestion1 => {
                form.insert(
                    "sq1.change".into(),
                    vec!["Let me see the target zone at the start of each game.".into()],
                );
            }
            QuestionnaireKind::ShortQuestion2
            | QuestionnaireKind::ShortQuestion3
            | QuestionnaireKind::ShortQuestion4 => {
                let (choice_id, why_id) = match q.kind {
                    QuestionnaireKind::ShortQuestion2 => ("sq2.choice", "sq2.why"),
                    QuestionnaireKind::ShortQuestion3 => ("sq3.choice", "sq3.why"),
                    _ => ("sq4.choice", "sq4.why"),
                };
                let mut by_score: Vec<(usize, f64)> = history
                    .sections
                    .iter()
                    .map(|s| (s.number, s.mean_score()))
                    .collect();
                by_score.sort_by(|a, b| a.1.total_cmp(&b.1));
                let (lowest, highest) = (by_score.first().copied(), by_score.last().copied());
                let choice = match (lowest, highest) {
                    (Some(lo), Some(hi)) if hi.1 - lo.1 > NOTICED_SCORE_DIFFERENCE => {
                        match q.kind {
                            QuestionnaireKind::ShortQuestion3 => format!("section-{}", hi.0),
                            _ => format!("section-{}", lo.0),
                        }
                    }
                    _ => "equally".to_owned(),
                };
                let valid = q.items.iter().find(|i| i.id == choice_id).is_some_and(|i| matches!(&i.kind, ItemKind::Choice { options } if options.iter().any(|o| o.value == choice)));
                form.insert(
                    choice_id.into(),
                    vec![if valid { choice } else { "equally".into() }],
                );
                form.insert(
                    why_id.into(),
                    vec!["It depended on how well I scored.".into()],
                );
            }
        }
        Some(form)
    }
}
