//! Study protocols: what a session consists of, read from TOML and checked before it starts.
//!
//! A protocol is questionnaires before anything else (`[start]`: the demographics), baselines
//! (sit, walk), familiarisation, practice games (slowed, never
//! recorded), then sections of games against one policy each with breaks between games, the
//! questionnaires after each section and at the end, and how sections are counterbalanced
//! across participants. `study/protocols/` ships the seed's two studies (section 4.4) and a
//! demo that needs only the `heuristic` policy.
//!
//! [`Protocol::load`] refuses a malformed file, or one that names a policy the caller's library
//! does not have, with the file, the line and the reason, before anything starts.
//! [`Protocol::plan`] turns a protocol and a participant into the session's steps, with the
//! counterbalanced section order (a balanced Latin square by participant, or a permutation
//! seeded by the session's seed) that the session records.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use toml::Spanned;

use crate::questionnaire::QuestionnaireKind;

/// A protocol that cannot be run: where and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}:{}:{}: {reason}", path.display(), line, column)]
pub struct ProtocolError {
    /// The protocol file.
    pub path: PathBuf,
    /// Line of the problem, from 1 (0 when the file could not be read at all).
    pub line: usize,
    /// Column, from 1 (0 when unknown).
    pub column: usize,
    /// What is wrong.
    pub reason: String,
}

/// How the counterbalanced sections are ordered for a participant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CounterbalancingMethod {
    /// Williams' balanced Latin square: row by the participant's enrolment number in the study
    /// (every section follows every other equally often over a full set of rows).
    #[default]
    BalancedLatinSquare,
    /// A permutation drawn from the session's seed.
    SeededPermutation,
    /// The order of the file.
    None,
}

impl CounterbalancingMethod {
    /// The name used in files and the store.
    pub fn name(self) -> &'static str {
        match self {
            CounterbalancingMethod::BalancedLatinSquare => "balanced-latin-square",
            CounterbalancingMethod::SeededPermutation => "seeded-permutation",
            CounterbalancingMethod::None => "none",
        }
    }
}

// ---- the file's shape ---------------------------------------------------------------------

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProtocolFile {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    baseline: BaselineFile,
    familiarisation: FamiliarisationFile,
    practice: PracticeFile,
    #[serde(default)]
    counterbalancing: CounterbalancingFile,
    sections: Spanned<Vec<SectionFile>>,
    #[serde(default)]
    start: EndFile,
    #[serde(default)]
    end: EndFile,
    #[serde(default)]
    testing: TestingFile,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BaselineFile {
    sit_s: Spanned<f64>,
    walk_s: Spanned<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FamiliarisationFile {
    duration_s: Spanned<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PracticeFile {
    games: u32,
    speed_scale: Spanned<f64>,
    policy: Option<Spanned<String>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CounterbalancingFile {
    #[serde(default)]
    method: CounterbalancingMethod,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SectionFile {
    name: Spanned<String>,
    policy: Spanned<String>,
    games: Spanned<u32>,
    break_s: Spanned<f64>,
    #[serde(default = "one")]
    speed_scale: Spanned<f64>,
    #[serde(default)]
    counterbalanced: bool,
    #[serde(default)]
    questionnaires: Vec<QuestionnaireKind>,
}

fn one() -> Spanned<f64> {
    Spanned::new(0..0, 1.0)
}

/// `[start]` and `[end]`: the questionnaires asked before the baselines and after the last
/// section.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct EndFile {
    #[serde(default)]
    questionnaires: Vec<QuestionnaireKind>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct TestingFile {
    #[serde(default)]
    strategies: Vec<Spanned<String>>,
}

// ---- the checked protocol -----------------------------------------------------------------

/// One section as the protocol describes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SectionSpec {
    /// A name for the record (`characterised-a`); the participant sees only "Section N".
    pub name: String,
    /// The robot's policy, a name in the policy library.
    pub policy: String,
    /// Games in the section.
    pub games: u32,
    /// Break between two games, seconds.
    pub break_s: f64,
    /// The robot's speed, 1.0 normal, below 1 slowed.
    pub speed_scale: f64,
    /// Whether this section's place is counterbalanced with the other counterbalanced ones.
    pub counterbalanced: bool,
    /// Asked after the section, in order.
    pub questionnaires: Vec<QuestionnaireKind>,
}

/// A protocol, checked against a policy library.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Protocol {
    /// The protocol's name (`study-one`).
    pub name: String,
    /// What it is for.
    pub description: String,
    /// Where it was read from.
    pub path: PathBuf,
    /// The file's text, stored with each session so that the session can be re-read exactly.
    pub text: String,
    /// Resting baseline (sitting), seconds.
    pub baseline_sit_s: f64,
    /// Walking baseline, seconds.
    pub baseline_walk_s: f64,
    /// Familiarisation with the target and the cues, seconds.
    pub familiarisation_s: f64,
    /// Practice games (slowed, not recorded).
    pub practice_games: u32,
    /// The robot's speed in practice games.
    pub practice_speed_scale: f64,
    /// The policy of the practice games; `None`: the first section's.
    pub practice_policy: Option<String>,
    /// How counterbalanced sections are ordered.
    pub counterbalancing: CounterbalancingMethod,
    /// The sections in the file's order.
    pub sections: Vec<SectionSpec>,
    /// Questionnaires before the baselines (the demographics), scope `start`.
    pub start_questionnaires: Vec<QuestionnaireKind>,
    /// Asked after the last section.
    pub end_questionnaires: Vec<QuestionnaireKind>,
    /// Synthetic attackers the synthetic participant plays as in testing mode (empty: the person
    /// model).
    pub testing_strategies: Vec<String>,
}

/// Where a byte range of a text falls: line and column, from 1.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

impl Protocol {
    /// Read and check a protocol file against the names of the caller's policy library.
    pub fn load<S: AsRef<str>>(
        path: &Path,
        known_policies: &[S],
    ) -> Result<Protocol, ProtocolError> {
        let text = std::fs::read_to_string(path).map_err(|e| ProtocolError {
            path: path.to_owned(),
            line: 0,
            column: 0,
            reason: format!("cannot read the protocol: {e}"),
        })?;
        Self::parse(&text, path, known_policies)
    }

    /// Check a protocol's text; `path` names it in errors.
    pub fn parse<S: AsRef<str>>(
        text: &str,
        path: &Path,
        known_policies: &[S],
    ) -> Result<Protocol, ProtocolError> {
        let at = |span: Range<usize>, reason: String| {
            let (line, column) = line_column(text, span.start);
            ProtocolError {
                path: path.to_owned(),
                line,
                column,
                reason,
            }
        };
        let file: ProtocolFile = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            at(span, e.message().to_owned())
        })?;
        let known: Vec<&str> = known_policies.iter().map(AsRef::as_ref).collect();
        let check_policy = |p: &Spanned<String>| -> Result<String, ProtocolError> {
            if known.contains(&p.get_ref().as_str()) {
                Ok(p.get_ref().clone())
            } else {
                Err(at(
                    p.span(),
                    format!(
                        "policy `{}` is not in the policy library (it has: {})",
                        p.get_ref(),
                        if known.is_empty() {
                            "nothing".to_owned()
                        } else {
                            known.join(", ")
                        }
                    ),
                ))
            }
        };
        let non_negative = |v: &Spanned<f64>, field: &str| -> Result<f64, ProtocolError> {
            let x = *v.get_ref();
            if x.is_finite() && x >= 0.0 {
                Ok(x)
            } else {
                Err(at(
                    v.span(),
                    format!("`{field}` = {x}: must be a finite number of seconds ≥ 0"),
                ))
            }
        };
        let speed = |v: &Spanned<f64>, field: &str| -> Result<f64, ProtocolError> {
            let x = *v.get_ref();
            if x.is_finite() && x > 0.0 && x <= 1.0 {
                Ok(x)
            } else {
                Err(at(v.span(), format!("`{field}` = {x}: must be in (0, 1] (1 is the robot's normal speed, below 1 slowed)")))
            }
        };

        if file.name.get_ref().trim().is_empty() {
            return Err(at(file.name.span(), "`name` is empty".into()));
        }
        let sections_span = file.sections.span();
        let sections_file = file.sections.into_inner();
        if sections_file.is_empty() {
            return Err(at(
                sections_span,
                "a protocol needs at least one section".into(),
            ));
        }
        let mut sections = Vec::new();
        for s in &sections_file {
            if *s.games.get_ref() == 0 {
                return Err(at(
                    s.games.span(),
                    format!(
                        "section `{}`: `games` = 0: a section needs at least one game",
                        s.name.get_ref()
                    ),
                ));
            }
            sections.push(SectionSpec {
                name: s.name.get_ref().clone(),
                policy: check_policy(&s.policy)?,
                games: *s.games.get_ref(),
                break_s: non_negative(&s.break_s, "break_s")?,
                speed_scale: speed(&s.speed_scale, "speed_scale")?,
                counterbalanced: s.counterbalanced,
                questionnaires: s.questionnaires.clone(),
            });
        }
        let counterbalanced = sections.iter().filter(|s| s.counterbalanced).count();
        if file.counterbalancing.method != CounterbalancingMethod::None && counterbalanced == 1 {
            let s = sections_file
                .iter()
                .find(|s| s.counterbalanced)
                .map_or(sections_span.clone(), |s| s.name.span());
            return Err(at(
                s,
                "only one section is counterbalanced: mark at least two, or none".into(),
            ));
        }
        if file.counterbalancing.method == CounterbalancingMethod::None && counterbalanced > 0 {
            return Err(at(
                sections_span,
                "sections are marked `counterbalanced` but `[counterbalancing] method = \"none\"`"
                    .into(),
            ));
        }
        let mut testing_strategies = Vec::new();
        for s in &file.testing.strategies {
            fencing_policies::attackers::SyntheticAttacker::from_str(s.get_ref()).map_err(|e| at(s.span(), e))?;
            testing_strategies.push(s.get_ref().clone());
        }
        let practice_policy = file
            .practice
            .policy
            .as_ref()
            .map(check_policy)
            .transpose()?;
        Ok(Protocol {
            name: file.name.get_ref().clone(),
            description: file.description,
            path: path.to_owned(),
            text: text.to_owned(),
            baseline_sit_s: non_negative(&file.baseline.sit_s, "sit_s")?,
            baseline_walk_s: non_negative(&file.baseline.walk_s, "walk_s")?,
            familiarisation_s: non_negative(&file.familiarisation.duration_s, "duration_s")?,
            practice_games: file.practice.games,
            practice_speed_scale: speed(&file.practice.speed_scale, "speed_scale")?,
            practice_policy,
            counterbalancing: file.counterbalancing.method,
            sections,
            start_questionnaires: file.start.questionnaires,
            end_questionnaires: file.end.questionnaires,
            testing_strategies,
        })
    }

    /// Recorded games in the whole protocol.
    pub fn recorded_games(&self) -> u32 {
        self.sections.iter().map(|s| s.games).sum()
    }

    /// The section order for one participant: `participant_number` is the participant's
    /// enrolment number in the study (0 for the first), `seed` the session's seed.
    pub fn section_order(&self, participant_number: u64, seed: u64) -> Vec<usize> {
        let slots: Vec<usize> = (0..self.sections.len())
            .filter(|&i| self.sections[i].counterbalanced)
            .collect();
        let n = slots.len();
        let permutation: Vec<usize> = match self.counterbalancing {
            _ if n < 2 => (0..n).collect(),
            CounterbalancingMethod::None => (0..n).collect(),
            CounterbalancingMethod::BalancedLatinSquare => {
                balanced_latin_square_row(n, participant_number)
            }
            CounterbalancingMethod::SeededPermutation => {
                let mut p: Vec<usize> = (0..n).collect();
                p.shuffle(&mut ChaCha8Rng::seed_from_u64(seed ^ 0x5345_4354_494f_4e53));
                p
            }
        };
        let mut order: Vec<usize> = (0..self.sections.len()).collect();
        for (k, &slot) in slots.iter().enumerate() {
            order[slot] = slots[permutation[k]];
        }
        order
    }

    /// The session's steps for one participant, in order.
    pub fn plan(&self, participant_number: u64, seed: u64) -> SessionPlan {
        let order = self.section_order(participant_number, seed);
        let sections: Vec<PlannedSection> = order
            .iter()
            .enumerate()
            .map(|(k, &i)| PlannedSection {
                number: k + 1,
                spec_index: i,
                spec: self.sections[i].clone(),
            })
            .collect();
        let mut steps: Vec<Step> = self
            .start_questionnaires
            .iter()
            .map(|&kind| Step::Questionnaire { scope: "start".into(), kind, sections_played: Vec::new() })
            .collect();
        steps.extend([
            Step::BaselineSit {
                duration_s: self.baseline_sit_s,
            },
            Step::BaselineWalk {
                duration_s: self.baseline_walk_s,
            },
            Step::Familiarisation {
                duration_s: self.familiarisation_s,
            },
        ]);
        let practice_policy = self
            .practice_policy
            .clone()
            .unwrap_or_else(|| sections[0].spec.policy.clone());
        for number in 1..=self.practice_games {
            steps.push(Step::PracticeGame {
                number,
                policy: practice_policy.clone(),
                speed_scale: self.practice_speed_scale,
            });
        }
        let mut order_in_session = 0;
        for s in &sections {
            for game in 1..=s.spec.games {
                if game > 1 {
                    steps.push(Step::Break {
                        section: s.number,
                        after_game: game - 1,
                        duration_s: s.spec.break_s,
                    });
                }
                order_in_session += 1;
                steps.push(Step::Game {
                    section: s.number,
                    game,
                    order_in_session,
                    policy: s.spec.policy.clone(),
                    speed_scale: s.spec.speed_scale,
                });
            }
            let played: Vec<usize> = (1..=s.number).collect();
            for &kind in &s.spec.questionnaires {
                steps.push(Step::Questionnaire {
                    scope: format!("section-{}", s.number),
                    kind,
                    sections_played: played.clone(),
                });
            }
        }
        let all: Vec<usize> = (1..=sections.len()).collect();
        for &kind in &self.end_questionnaires {
            steps.push(Step::Questionnaire {
                scope: "end".into(),
                kind,
                sections_played: all.clone(),
            });
        }
        SessionPlan {
            counterbalancing: self.counterbalancing,
            participant_number,
            section_order: order,
            sections,
            steps,
        }
    }
}

/// Row `participant_number` of Williams' balanced Latin square for `n` conditions: a sequence
/// in which, over all rows, each condition follows each other equally often. For odd `n` the
/// square has 2n rows (each row and its reverse).
pub fn balanced_latin_square_row(n: usize, participant_number: u64) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let rows = if n % 2 == 0 { n } else { 2 * n } as u64;
    let r = (participant_number % rows) as usize;
    // First row: 0, 1, n−1, 2, n−2, …
    let mut first = Vec::with_capacity(n);
    let (mut lo, mut hi) = (1usize, n.saturating_sub(1));
    first.push(0);
    while first.len() < n {
        first.push(lo);
        lo += 1;
        if first.len() < n {
            first.push(hi);
            hi = hi.saturating_sub(1);
        }
    }
    let shift = r % n;
    let mut row: Vec<usize> = first.iter().map(|&c| (c + shift) % n).collect();
    if r >= n {
        row.reverse();
    }
    row
}

/// A section in the participant's order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedSection {
    /// Its number in the session, from 1 (what the participant sees).
    pub number: usize,
    /// Its index among the protocol file's sections.
    pub spec_index: usize,
    /// What it is.
    pub spec: SectionSpec,
}

/// One step of a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "step", rename_all = "snake_case")]
pub enum Step {
    /// Sit still while the resting heart rate is recorded.
    BaselineSit {
        /// Seconds.
        duration_s: f64,
    },
    /// Walk while the walking heart rate is recorded.
    BaselineWalk {
        /// Seconds.
        duration_s: f64,
    },
    /// Find the target with the bat and hear the cues.
    Familiarisation {
        /// Seconds.
        duration_s: f64,
    },
    /// A practice game: slowed robot, nothing recorded but the fact it was played.
    PracticeGame {
        /// From 1.
        number: u32,
        /// The robot's policy.
        policy: String,
        /// The robot's speed.
        speed_scale: f64,
    },
    /// A recorded game.
    Game {
        /// Section number, from 1.
        section: usize,
        /// Game number in the section, from 1.
        game: u32,
        /// Game number in the session, from 1.
        order_in_session: u32,
        /// The robot's policy.
        policy: String,
        /// The robot's speed.
        speed_scale: f64,
    },
    /// A break between two games.
    Break {
        /// Section number.
        section: usize,
        /// The game just played.
        after_game: u32,
        /// Seconds.
        duration_s: f64,
    },
    /// A questionnaire.
    Questionnaire {
        /// `start`, `section-N` or `end`.
        scope: String,
        /// Which one.
        kind: QuestionnaireKind,
        /// The sections played so far, numbers from 1.
        sections_played: Vec<usize>,
    },
}

impl Step {
    /// A stable key for the step, used to find where a restarted session stands.
    pub fn key(&self) -> String {
        match self {
            Step::BaselineSit { .. } => "baseline-sit".into(),
            Step::BaselineWalk { .. } => "baseline-walk".into(),
            Step::Familiarisation { .. } => "familiarisation".into(),
            Step::PracticeGame { number, .. } => format!("practice-{number}"),
            Step::Game { section, game, .. } => format!("section-{section}/game-{game}"),
            Step::Break {
                section,
                after_game,
                ..
            } => format!("section-{section}/break-{after_game}"),
            Step::Questionnaire { scope, kind, .. } => format!("{scope}/{}", kind.name()),
        }
    }
}

impl fmt::Display for Step {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.key())
    }
}

/// A protocol laid out for one participant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionPlan {
    /// How the order was chosen.
    pub counterbalancing: CounterbalancingMethod,
    /// The participant's enrolment number used for a Latin-square row.
    pub participant_number: u64,
    /// For each section number − 1, the index of the protocol file's section played there.
    pub section_order: Vec<usize>,
    /// The sections in the participant's order.
    pub sections: Vec<PlannedSection>,
    /// Every step, in order.
    pub steps: Vec<Step>,
}

impl SessionPlan {
    /// The policies in the order played (what the session records as its counterbalancing).
    pub fn policy_order(&self) -> Vec<String> {
        self.sections
            .iter()
            .map(|s| s.spec.policy.clone())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balanced_latin_square_even_has_each_condition_once_per_position() {
        let rows: Vec<Vec<usize>> = (0..4).map(|p| balanced_latin_square_row(4, p)).collect();
        assert_eq!(rows[0], vec![0, 1, 3, 2]);
        for pos in 0..4 {
            let mut col: Vec<usize> = rows.iter().map(|r| r[pos]).collect();
            col.sort();
            assert_eq!(col, vec![0, 1, 2, 3]);
        }
        // Every ordered pair (a then b) appears exactly once as neighbours.
        let mut pairs = std::collections::BTreeSet::new();
        for r in &rows {
            for w in r.windows(2) {
                assert!(pairs.insert((w[0], w[1])), "pair {w:?} twice");
            }
        }
        assert_eq!(pairs.len(), 12);
    }

    #[test]
    fn balanced_latin_square_odd_uses_reversed_rows() {
        let rows: Vec<Vec<usize>> = (0..6).map(|p| balanced_latin_square_row(3, p)).collect();
        let mut pairs = std::collections::BTreeMap::new();
        for r in &rows {
            for w in r.windows(2) {
                *pairs.entry((w[0], w[1])).or_insert(0) += 1;
            }
        }
        assert_eq!(pairs.len(), 6);
        assert!(pairs.values().all(|&c| c == 2), "{pairs:?}");
        assert_eq!(balanced_latin_square_row(3, 6), rows[0]);
    }

    #[test]
    fn line_column_counts_from_one() {
        assert_eq!(line_column("a\nbc\n", 3), (2, 2));
        assert_eq!(line_column("abc", 0), (1, 1));
    }
}
