//! Study two (section 4.4.2): scores per policy, learning within each policy, the TAM between
//! the policies (Table 4.3) and the short questions.

use std::collections::BTreeMap;

use serde::Serialize;

use super::data::{AnswerRec, StudyData};
use super::demographics::{self, Demographics};
use super::open_answers::{open_answers, OpenAnswer};
use super::prepare::{Exclusion, Prepared};
use super::study_one::TAM_ITEMS;
use super::{outcome, Outcome};
use crate::stats::{
    describe, linear_regression, median, paired_t_test, random_intercept_regression, welch_t_test, LinearRegression, MixedSlope, PairedTTest, Summary, WelchTTest,
};

#[derive(Debug, Clone, Serialize)]
pub struct PolicyScore {
    pub policy: String,
    pub summary: Outcome<Summary>,
    /// Score on the game's position in the section (1..N), every counted game pooled.
    pub regression: Outcome<LinearRegression>,
    /// The same slope with the participants as a random effect (a random intercept each, REML):
    /// a participant's games are not independent people.
    pub mixed_regression: Outcome<MixedSlope>,
    /// (position, score) of every counted game, for the figure.
    pub points: Vec<(f64, f64)>,
}

/// The study two policy that is the baseline, not learned: Table 4.3's differences are signed
/// baseline − RL.
pub const BASELINE_POLICY: &str = "heuristic";

#[derive(Debug, Clone, Serialize)]
pub struct TamComparison {
    pub item: String,
    pub name: String,
    /// Median of each policy's answers (every answer, paired or not).
    pub median_a: Option<f64>,
    pub median_b: Option<f64>,
    /// Mean and sample SD of each policy's answers (every answer): Table 4.3's "medians" (3.6,
    /// 3.9, 4.1 …) cannot be medians of ten integer answers, they are means.
    pub mean_a: Option<f64>,
    pub mean_b: Option<f64>,
    pub sd_a: Option<f64>,
    pub sd_b: Option<f64>,
    pub n_a: usize,
    pub n_b: usize,
    /// Participants who answered the item after both sections.
    pub pairs: usize,
    /// Paired t-test, policy a against policy b.
    pub test: Outcome<PairedTTest>,
}

/// Study two as the 2×2 crossover it is (each participant plays both policies, in one of two
/// orders): the policies compared directly, and the counterbalancing checked, on each complete
/// participant's mean score per policy (Jones & Kenward, *Design and Analysis of Cross-Over
/// Trials*, ch. 2: the period and carry-over tests compare the two order groups).
#[derive(Debug, Clone, Serialize)]
pub struct Crossover {
    /// Complete participants with games of both policies.
    pub participants: usize,
    /// Of them, those who met policy a first, and policy b first.
    pub a_first: usize,
    pub b_first: usize,
    /// Paired t-test over participants of their mean score against a and against b (a − b,
    /// baseline − RL): the direct comparison of the policies.
    pub policy_difference: Outcome<PairedTTest>,
    /// The section-order (period) effect: Welch's t-test of the participants' (a − b) between
    /// the a-first and the b-first group. In the a-first group a − b is the policy effect plus
    /// the period effect, in the b-first group minus it, so the groups differ by twice the
    /// period effect; `mean_difference / 2` estimates it.
    pub period_effect: Outcome<WelchTTest>,
    /// Carry-over (order × policy): Welch's t-test of the participants' mean over both policies
    /// between the two groups; a difference means the order changed the scores as a whole, and
    /// the direct comparison above is then biased.
    pub carryover: Outcome<WelchTTest>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ShortQuestion {
    pub question: String,
    pub prompt: String,
    pub answered: usize,
    /// Chosen policy (or `equally`) → count.
    pub choices: BTreeMap<String, usize>,
    /// (chosen policy, reason as written) → count.
    pub reasons: Vec<(String, String, usize)>,
}

#[derive(Debug, Clone, Serialize)]
pub struct StudyTwo {
    pub study: String,
    pub participants: usize,
    pub participants_complete: usize,
    pub games_counted: usize,
    pub policies: Vec<String>,
    pub scores: Vec<PolicyScore>,
    pub policy_a: String,
    pub policy_b: String,
    pub tam: Vec<TamComparison>,
    pub short_questions: Vec<ShortQuestion>,
    /// The policies compared directly, and the order checked.
    pub crossover: Crossover,
    /// Every open-ended answer, per participant (short question 1, each short question's reason).
    pub open_answers: Vec<OpenAnswer>,
    /// Who took part (no IE split: the TAM is asked per section, not once at the end).
    pub demographics: Demographics,
}

pub fn analyse(p: &Prepared<'_>, data: &StudyData, exclusions: &mut Vec<Exclusion>) -> StudyTwo {
    let scores = p
        .policies
        .iter()
        .map(|pol| {
            let scored: Vec<(f64, f64, &str)> = p
                .games
                .iter()
                .filter(|g| &g.policy == pol)
                .filter_map(|g| g.score.map(|s| (g.game_number as f64, s, g.participant.as_str())))
                .collect();
            let points: Vec<(f64, f64)> = scored.iter().map(|q| (q.0, q.1)).collect();
            let x: Vec<f64> = points.iter().map(|q| q.0).collect();
            let y: Vec<f64> = points.iter().map(|q| q.1).collect();
            let who: Vec<&str> = scored.iter().map(|q| q.2).collect();
            PolicyScore {
                policy: pol.clone(),
                summary: outcome(describe(&y)),
                regression: outcome(linear_regression(&x, &y)),
                mixed_regression: outcome(random_intercept_regression(&x, &y, &who)),
                points,
            }
        })
        .collect();

    let answers: Vec<&AnswerRec> = data
        .answers
        .iter()
        .filter(|a| p.session_of.get(&a.participant) == Some(&a.session_id))
        .collect();
    let policy_of = |a: &AnswerRec| -> Option<String> {
        a.section_policy.clone().or_else(|| {
            a.section_number
                .and_then(|s| p.section_policy.get(&a.participant)?.get(&s).cloned())
        })
    };
    // Signed by role, not by order: a is the baseline (the heuristic, where the study has it)
    // and b the learned policy, so every difference reads baseline − RL as the seed's Table 4.3
    // does, whichever policy the counterbalancing put first in the data.
    // A study two whose data hold fewer than two policies has no comparison: the missing side
    // is named as missing (its tests come out undefined, for want of pairs) and the report says
    // why among the exclusions, rather than comparing against an empty name.
    let baseline_first = p.policies.iter().position(|x| x == BASELINE_POLICY).unwrap_or(0);
    let mut ordered = p.policies.get(baseline_first).into_iter().chain(p.policies.iter().enumerate().filter(|(i, _)| *i != baseline_first).map(|(_, x)| x));
    const MISSING: &str = "(no second policy in the data)";
    let pa = ordered.next().cloned().unwrap_or_else(|| MISSING.to_owned());
    let pb = ordered.next().cloned().unwrap_or_else(|| MISSING.to_owned());
    if p.policies.len() != 2 {
        exclusions.push(Exclusion {
            study: p.name.clone(),
            participant: String::new(),
            what: "study".into(),
            action: "kept (noted)".into(),
            analyses: "Table 4.3's paired comparisons and the intelligence shares".into(),
            reason: format!("a study two compares two policies; the data hold {}: {:?}", p.policies.len(), p.policies),
        });
    }
    let mut tam = Vec::new();
    for (code, name) in TAM_ITEMS {
        let item = format!("tam.{code}");
        // participant → policy → value
        let mut by: BTreeMap<&str, BTreeMap<String, f64>> = BTreeMap::new();
        for a in answers.iter().filter(|a| a.kind == "tam" && a.item == item) {
            if let (Some(pol), Some(v)) = (policy_of(a), a.value_number) {
                by.entry(a.participant.as_str()).or_default().insert(pol, v);
            }
        }
        let all =
            |pol: &str| -> Vec<f64> { by.values().filter_map(|m| m.get(pol).copied()).collect() };
        let (va, vb) = (all(&pa), all(&pb));
        let (mut xa, mut xb) = (Vec::new(), Vec::new());
        for (who, m) in &by {
            match (m.get(&pa), m.get(&pb)) {
                (Some(&a), Some(&b)) if p.complete.contains(*who) => {
                    xa.push(a);
                    xb.push(b);
                }
                _ if code == "pu" => exclusions.push(Exclusion {
                    study: p.name.clone(),
                    participant: (*who).to_owned(),
                    what: "TAM pair".into(),
                    action: "excluded (listwise)".into(),
                    analyses: "paired TAM t-tests (Table 4.3); their answers stay in the medians"
                        .into(),
                    reason:
                        "the TAM was not answered after both sections, or a section is incomplete"
                            .into(),
                }),
                _ => {}
            }
        }
        tam.push(TamComparison {
            item,
            name: name.to_owned(),
            median_a: median(&va).ok(),
            median_b: median(&vb).ok(),
            mean_a: crate::stats::mean(&va).ok(),
            mean_b: crate::stats::mean(&vb).ok(),
            sd_a: crate::stats::sample_sd(&va).ok(),
            sd_b: crate::stats::sample_sd(&vb).ok(),
            n_a: va.len(),
            n_b: vb.len(),
            pairs: xa.len(),
            test: outcome(paired_t_test(&xa, &xb)),
        });
    }

    let mut short_questions = Vec::new();
    for (q, prompt) in [
        (
            "sq2",
            "Which robot is more challenging/difficult to play against?",
        ),
        ("sq3", "Which robot is more enjoyable/fun to play against?"),
        ("sq4", "Which robot is more intelligent?"),
    ] {
        let mut choices: BTreeMap<String, usize> = BTreeMap::new();
        let mut chosen_by: BTreeMap<&str, String> = BTreeMap::new();
        for pol in &p.policies {
            choices.insert(pol.clone(), 0);
        }
        choices.insert("equally".into(), 0);
        for a in answers.iter().filter(|a| a.item == format!("{q}.choice")) {
            let choice = match a
                .value_text
                .strip_prefix("section-")
                .and_then(|s| s.parse::<i64>().ok())
            {
                Some(s) => p
                    .section_policy
                    .get(&a.participant)
                    .and_then(|m| m.get(&s).cloned())
                    .unwrap_or_else(|| format!("section {s} (not played)")),
                None => a.value_text.clone(),
            };
            *choices.entry(choice.clone()).or_default() += 1;
            chosen_by.insert(a.participant.as_str(), choice);
        }
        let mut reasons: BTreeMap<(String, String), usize> = BTreeMap::new();
        for a in answers.iter().filter(|a| a.item == format!("{q}.why")) {
            let text = a.value_text.trim().to_owned();
            if text.is_empty() {
                continue;
            }
            let choice = chosen_by
                .get(a.participant.as_str())
                .cloned()
                .unwrap_or_default();
            *reasons.entry((choice, text)).or_default() += 1;
        }
        short_questions.push(ShortQuestion {
            question: q.to_owned(),
            prompt: prompt.to_owned(),
            answered: chosen_by.len(),
            choices,
            reasons: reasons.into_iter().map(|((c, t), n)| (c, t, n)).collect(),
        });
    }

    let crossover = crossover(p, &pa, &pb);
    StudyTwo {
        study: p.name.clone(),
        participants: p.participants.len(),
        participants_complete: p.complete.len(),
        games_counted: p.games.len(),
        policies: p.policies.clone(),
        scores,
        policy_a: pa,
        policy_b: pb,
        tam,
        short_questions,
        crossover,
        open_answers: open_answers(p, data),
        demographics: demographics::analyse(p, &answers, None, exclusions),
    }
}

/// [`Crossover`] of the complete participants' counted games.
fn crossover(p: &Prepared<'_>, pa: &str, pb: &str) -> Crossover {
    // participant → (policy → scores, the policy of the first counted game)
    let mut by: BTreeMap<&str, (BTreeMap<&str, Vec<f64>>, Option<(i64, &str)>)> = BTreeMap::new();
    for g in p.games.iter().filter(|g| p.complete.contains(&g.participant)) {
        let Some(score) = g.score else { continue };
        let entry = by.entry(g.participant.as_str()).or_default();
        entry.0.entry(g.policy.as_str()).or_default().push(score);
        if entry.1.is_none_or(|(order, _)| g.order_in_session < order) {
            entry.1 = Some((g.order_in_session, g.policy.as_str()));
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (mut xa, mut xb) = (Vec::new(), Vec::new());
    // (a − b, (a + b) / 2) of each order group.
    let (mut a_first, mut b_first) = (Vec::new(), Vec::new());
    for (scores, first) in by.values() {
        let (Some(a), Some(b)) = (scores.get(pa), scores.get(pb)) else { continue };
        let (a, b) = (mean(a), mean(b));
        xa.push(a);
        xb.push(b);
        match first {
            Some((_, f)) if *f == pa => a_first.push((a - b, (a + b) / 2.0)),
            Some((_, f)) if *f == pb => b_first.push((a - b, (a + b) / 2.0)),
            _ => {}
        }
    }
    let (a_first_difference, a_first_mean): (Vec<f64>, Vec<f64>) = a_first.iter().copied().unzip();
    let (b_first_difference, b_first_mean): (Vec<f64>, Vec<f64>) = b_first.iter().copied().unzip();
    Crossover {
        participants: xa.len(),
        a_first: a_first.len(),
        b_first: b_first.len(),
        policy_difference: outcome(paired_t_test(&xa, &xb)),
        period_effect: outcome(welch_t_test(&a_first_difference, &b_first_difference)),
        carryover: outcome(welch_t_test(&a_first_mean, &b_first_mean)),
    }
}
