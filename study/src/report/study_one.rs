//! Study one (section 4.4.1): acceptance, heart rate, learning, performance, gameplay style,
//! enjoyment and difficulty.

use std::collections::{BTreeMap, BTreeSet};

use serde::Serialize;

use super::data::{AnswerRec, StudyData};
use super::features::{features, FEATURE_NAMES};
use super::demographics::{self, Demographics};
use super::open_answers::{open_answers, OpenAnswer};
use super::prepare::{Exclusion, Prepared};
use super::{outcome, Outcome};
use crate::questionnaire::{adjective_options, OTHERS};
use crate::stats::{
    mean, one_way_anova, pca, pearson, repeated_measures_anova, sample_variance, standard_error,
    Friedman, OneWayAnova, PairedTTest, PcaScaling, Pearson, RepeatedMeasuresAnova, Summary,
};

/// TAM item codes in Table 4.1's order, with the seed's names.
pub const TAM_ITEMS: [(&str, &str); 7] = [
    ("pu", "Perceived Usefulness"),
    ("peou", "Perceived Ease of Use"),
    ("att", "Attitude"),
    ("itu", "Intention to Use"),
    ("penj", "Perceived Enjoyment"),
    ("de", "Desirability"),
    ("ie", "Increase Engagement"),
];

/// The heart-rate level groups of Fig. 4.5 b: upper bounds of l, inclusive.
pub const HR_GROUPS: [(&str, f64); 4] = [
    ("low (l <= 100%)", 1.0),
    ("medium (100% < l <= 120%)", 1.2),
    ("high (120% < l <= 140%)", 1.4),
    ("ultra-high (l > 140%)", f64::INFINITY),
];

#[derive(Debug, Clone, Serialize)]
pub struct TamDistribution {
    pub item: String,
    pub name: String,
    pub n: usize,
    /// Answers 1..5.
    pub counts: [usize; 5],
    /// Shares of the answers 1..5, in [0, 1].
    pub shares: [f64; 5],
}

#[derive(Debug, Clone, Serialize)]
pub struct GamePeak {
    pub participant: String,
    pub game_id: i64,
    pub policy: String,
    pub section: i64,
    pub game: i64,
    pub peak_bpm: f64,
    pub resting_bpm: Option<f64>,
    pub walking_bpm: Option<f64>,
    /// Peak / walking baseline.
    pub ratio_to_walking: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SectionLevel {
    pub participant: String,
    pub section: i64,
    pub policy: String,
    /// Games of the section with a peak.
    pub games: usize,
    pub mean_peak_bpm: f64,
    pub walking_bpm: f64,
    /// l = mean peak / walking baseline.
    pub level: f64,
    pub group: usize,
    /// Adjectives ticked after the section (empty if the checklist is missing).
    pub adjectives: Vec<String>,
    pub checklist_answered: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct HrGroup {
    pub name: String,
    pub sections: usize,
    /// Sections of the group with a checklist.
    pub with_checklist: usize,
    /// (adjective, count, share of the group's sections with a checklist).
    pub adjectives: Vec<(String, usize, f64)>,
}

#[derive(Debug, Clone, Serialize)]
pub struct HeartRate {
    pub games_with_peak: usize,
    pub games_compared_with_resting: usize,
    pub games_compared_with_walking: usize,
    pub share_above_resting: f64,
    pub share_above_walking: f64,
    /// Share of games whose peak is at least 20 % above the walking baseline.
    pub share_20pct_above_walking: f64,
    /// Among those, the smallest and largest excess over walking, in percent.
    pub excess_range_pct: Option<(f64, f64)>,
    pub sections: Vec<SectionLevel>,
    pub groups: Vec<HrGroup>,
}

#[derive(Debug, Clone, Serialize)]
pub struct PositionStat {
    pub position: i64,
    pub n: usize,
    pub mean: f64,
    /// Standard error of the mean (ddof = 1); None for one game.
    pub se: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct PolicyScores {
    pub policy: String,
    pub games: usize,
    /// n, mean, SD, median, min and max of the policy's counted scores (a reviewer's per-policy
    /// table).
    pub summary: Outcome<Summary>,
    pub positions: Vec<PositionStat>,
    pub best_participant: Option<String>,
    pub best_participant_mean: Option<f64>,
    /// One-way ANOVA of the scores, grouped by game position.
    pub anova_positions: Outcome<OneWayAnova>,
    /// Repeated-measures ANOVA, participants × positions (complete participants only).
    pub rm_anova_positions: Outcome<RepeatedMeasuresAnova>,
    pub rm_subjects: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct ParticipantSpread {
    pub participant: String,
    pub games: usize,
    pub variance: f64,
    pub max: f64,
    pub mean: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ParticipantStyle {
    pub participant: String,
    pub games: usize,
    pub max_score: f64,
    pub mean_features: Vec<f64>,
    /// Sample variance over the participant's games of features 1–4.
    pub variance_first_four: Vec<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct PolicyStyle {
    pub policy: String,
    pub games: usize,
    pub mean_features: Vec<f64>,
    /// The mean feature vector on the first three components.
    pub components: Vec<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RobotStyle {
    pub scaling: PcaScaling,
    pub games: usize,
    pub explained_variance_ratio: Vec<f64>,
    pub retained_variance_3: f64,
    /// The first three principal axes over the eight features.
    pub axes: Vec<Vec<f64>>,
    pub policies: Vec<PolicyStyle>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Style {
    pub feature_names: Vec<String>,
    pub person_games: usize,
    pub participants: Vec<ParticipantStyle>,
    pub top_five: Vec<String>,
    pub bottom_five: Vec<String>,
    /// Mean over the group of each participant's variance of features 1–4.
    pub top_mean_variance: Vec<f64>,
    pub bottom_mean_variance: Vec<f64>,
    /// top / bottom.
    pub ratio: Vec<f64>,
    pub robot: Outcome<RobotStyle>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RankStat {
    pub label: String,
    pub n: usize,
    pub enjoyment_mean: f64,
    pub enjoyment_se: Option<f64>,
    pub difficulty_mean: f64,
    pub difficulty_se: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct PairedComparison {
    pub aspect: String,
    pub a: String,
    pub b: String,
    pub n: usize,
    pub test: Outcome<PairedTTest>,
    /// The test's p adjusted by Holm's step-down method within its family (one aspect's
    /// comparisons between sections, or between policies); NaN where the test is undefined.
    pub p_holm: f64,
}

/// Set each comparison's Holm-adjusted p within the family of those `in_family` picks.
fn adjust_holm(comparisons: &mut [PairedComparison], in_family: impl Fn(&PairedComparison) -> bool) {
    let members: Vec<usize> = (0..comparisons.len()).filter(|&i| in_family(&comparisons[i])).collect();
    let p: Vec<f64> = members.iter().map(|&i| comparisons[i].test.value.as_ref().map_or(f64::NAN, |t| t.p)).collect();
    for (&i, adjusted) in members.iter().zip(crate::stats::holm(&p)) {
        comparisons[i].p_holm = adjusted;
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Rankings {
    /// How ranks are made.
    pub method: String,
    pub participants: usize,
    pub per_policy: Vec<RankStat>,
    pub per_section: Vec<RankStat>,
    pub paired_sections: Vec<PairedComparison>,
    pub paired_policies: Vec<PairedComparison>,
    /// Omnibus tests of each aspect's ranks across levels (Fig. 4.6's "no difference among the
    /// three characterized policies", p = 0.40 / 0.35, and "across sections 2–4", p = 0.5 /
    /// 0.42): Friedman's test, the test for ranks, and the repeated-measures ANOVA on the same
    /// ranks; the seed does not say which it ran.
    pub omnibus: Vec<RankOmnibus>,
    pub difficulty_vs_enjoyment: Outcome<Pearson>,
}

/// One omnibus test of the ranks.
#[derive(Debug, Clone, Serialize)]
pub struct RankOmnibus {
    /// enjoyment or difficulty.
    pub aspect: String,
    /// Which levels: every policy, the policies never played in the first section (the seed's
    /// "three characterized policies"), every section, or the sections after the first (the
    /// seed's "sections 2–4").
    pub across: String,
    /// The levels compared.
    pub levels: Vec<String>,
    /// Participants with a rank at every level.
    pub n: usize,
    pub friedman: Outcome<Friedman>,
    pub rm_anova_on_ranks: Outcome<RepeatedMeasuresAnova>,
}

#[derive(Debug, Clone, Serialize)]
pub struct StudyOne {
    pub study: String,
    pub participants: usize,
    pub participants_complete: usize,
    pub games_counted: usize,
    pub policies: Vec<String>,
    pub tam: Vec<TamDistribution>,
    pub tam_respondents: usize,
    pub heart_rate: HeartRate,
    pub game_peaks: Vec<GamePeak>,
    pub scores: Vec<PolicyScores>,
    /// One-way ANOVA across policies of each participant's mean score per policy.
    pub anova_policies: Outcome<OneWayAnova>,
    /// Repeated-measures ANOVA, participants × policies (mean score per policy).
    pub rm_anova_policies: Outcome<RepeatedMeasuresAnova>,
    pub rm_policy_subjects: usize,
    /// Repeated-measures ANOVA of the policies with the game positions as the blocks, on each
    /// position's mean score (Fig. 4.5 c's points): df (policies − 1, (policies − 1)(positions
    /// − 1)), (3, 12) for study one. The seed's "ANOVA F = 1.51, p = 0.26" across the four
    /// policies fits this design's df, not the participants' ((3, 60) one-way, (3, 45)
    /// repeated): P(F(3, 12) > 1.51) = 0.262, P(F(3, 45) > 1.51) = 0.225 (scipy.stats.f.sf).
    pub rm_anova_policies_by_position: Outcome<RepeatedMeasuresAnova>,
    /// Game positions every policy has a mean for (the blocks of the test above).
    pub positions_blocked: usize,
    pub spread: Vec<ParticipantSpread>,
    pub variance_vs_max: Outcome<Pearson>,
    pub variance_vs_mean: Outcome<Pearson>,
    pub style: Style,
    pub rankings: Outcome<Rankings>,
    /// Every open-ended answer, per participant (short question 1, the checklists' 'Others').
    pub open_answers: Vec<OpenAnswer>,
    /// Who took part, and Increased Engagement by exercise group.
    pub demographics: Demographics,
}

fn by_participant<'a>(answers: &'a [AnswerRec], p: &Prepared<'_>) -> Vec<&'a AnswerRec> {
    answers
        .iter()
        .filter(|a| p.session_of.get(&a.participant) == Some(&a.session_id))
        .collect()
}

/// The TAM distribution of the given answers (`kind = tam`), item by item.
pub fn tam_distribution(answers: &[&AnswerRec]) -> Vec<TamDistribution> {
    TAM_ITEMS
        .iter()
        .map(|(code, name)| {
            let item = format!("tam.{code}");
            let mut counts = [0usize; 5];
            for a in answers.iter().filter(|a| a.kind == "tam" && a.item == item) {
                if let Some(v) = a.value_number {
                    if (1.0..=5.0).contains(&v) {
                        counts[v as usize - 1] += 1;
                    }
                }
            }
            let n: usize = counts.iter().sum();
            let shares = counts.map(|c| {
                if n == 0 {
                    f64::NAN
                } else {
                    c as f64 / n as f64
                }
            });
            TamDistribution {
                item,
                name: (*name).to_owned(),
                n,
                counts,
                shares,
            }
        })
        .collect()
}

/// Copeland ranks of the sections from a participant's pairwise comparisons of one aspect:
/// a section gets 1 point per comparison it wins ("more"), ½ per tie ("equal"); the ranks are
/// 1 (least) to N (most), ties sharing their average rank. `None` unless every pair is answered.
pub fn section_ranks(
    answers: &[&AnswerRec],
    sections: &[i64],
    aspect: &str,
) -> Option<BTreeMap<i64, f64>> {
    let mut points: BTreeMap<i64, f64> = sections.iter().map(|&s| (s, 0.0)).collect();
    let mut pairs = BTreeSet::new();
    for a in answers.iter().filter(|a| a.kind == "pairwise-comparison") {
        let parts: Vec<&str> = a.item.split('.').collect();
        if parts.len() != 4 || parts[0] != "compare" || parts[3] != aspect {
            continue;
        }
        let n = |s: &str| {
            s.strip_prefix("section-")
                .and_then(|x| x.parse::<i64>().ok())
        };
        let (Some(k), Some(j)) = (n(parts[1]), n(parts[2])) else {
            continue;
        };
        if !points.contains_key(&k) || !points.contains_key(&j) {
            continue;
        }
        match a.value_text.as_str() {
            "more" => *points.get_mut(&k)? += 1.0,
            "less" => *points.get_mut(&j)? += 1.0,
            "equal" => {
                *points.get_mut(&k)? += 0.5;
                *points.get_mut(&j)? += 0.5;
            }
            _ => continue,
        }
        pairs.insert((k.min(j), k.max(j)));
    }
    let needed = sections.len() * (sections.len().saturating_sub(1)) / 2;
    if pairs.len() < needed || sections.len() < 2 {
        return None;
    }
    let mut ranks = BTreeMap::new();
    for (&s, &pt) in &points {
        let below = points.values().filter(|&&q| q < pt).count() as f64;
        let equal = points.values().filter(|&&q| q == pt).count() as f64;
        ranks.insert(s, below + (equal + 1.0) / 2.0);
    }
    Some(ranks)
}

fn se_opt(values: &[f64]) -> Option<f64> {
    standard_error(values).ok()
}

pub fn analyse(p: &Prepared<'_>, data: &StudyData, exclusions: &mut Vec<Exclusion>) -> StudyOne {
    let answers = by_participant(&data.answers, p);

    // TAM, Table 4.1: the end questionnaire (no section number).
    let tam_answers: Vec<&AnswerRec> = answers
        .iter()
        .copied()
        .filter(|a| a.kind == "tam" && a.section_number.is_none())
        .collect();
    let tam = tam_distribution(&tam_answers);
    let tam_people: BTreeSet<&str> = tam_answers.iter().map(|a| a.participant.as_str()).collect();
    for who in &p.participants {
        if !tam_people.contains(who.as_str()) {
            exclusions.push(Exclusion {
                study: p.name.clone(),
                participant: who.clone(),
                what: "end TAM questionnaire".into(),
                action: "excluded".into(),
                analyses: "TAM distribution (Table 4.1)".into(),
                reason: "not answered (the session ended before it)".into(),
            });
        }
    }

    // Heart rate.
    let mut game_peaks = Vec::new();
    for g in &p.games {
        if let Some(peak) = g.peak_heart_rate_bpm {
            game_peaks.push(GamePeak {
                participant: g.participant.clone(),
                game_id: g.game_id,
                policy: g.policy.clone(),
                section: g.section_number,
                game: g.game_number,
                peak_bpm: peak,
                resting_bpm: g.resting_baseline_bpm,
                walking_bpm: g.walking_baseline_bpm,
                ratio_to_walking: g.walking_baseline_bpm.map(|w| peak / w),
            });
        }
    }
    let vs_rest: Vec<bool> = game_peaks
        .iter()
        .filter_map(|g| g.resting_bpm.map(|r| g.peak_bpm > r))
        .collect();
    let vs_walk: Vec<f64> = game_peaks
        .iter()
        .filter_map(|g| g.ratio_to_walking)
        .collect();
    let share = |n: usize, d: usize| {
        if d == 0 {
            f64::NAN
        } else {
            n as f64 / d as f64
        }
    };
    let above20: Vec<f64> = vs_walk.iter().copied().filter(|&r| r >= 1.2).collect();
    let excess_range_pct = (!above20.is_empty()).then(|| {
        (
            (above20.iter().cloned().fold(f64::INFINITY, f64::min) - 1.0) * 100.0,
            (above20.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - 1.0) * 100.0,
        )
    });
    let adjective_names: Vec<String> = adjective_options()
        .into_iter()
        .map(|o| o.value)
        .chain([OTHERS.to_owned()])
        .collect();
    let mut sections = Vec::new();
    let mut per_section: BTreeMap<(String, i64), Vec<&GamePeak>> = BTreeMap::new();
    for g in &game_peaks {
        per_section
            .entry((g.participant.clone(), g.section))
            .or_default()
            .push(g);
    }
    for ((who, section), peaks) in &per_section {
        let Some(walking) = peaks[0].walking_bpm else {
            continue;
        };
        let mean_peak = peaks.iter().map(|g| g.peak_bpm).sum::<f64>() / peaks.len() as f64;
        let level = mean_peak / walking;
        let group = HR_GROUPS
            .iter()
            .position(|(_, bound)| level <= *bound)
            .unwrap_or(3);
        let checklist: Vec<&&AnswerRec> = answers
            .iter()
            .filter(|a| {
                a.participant == *who
                    && a.kind == "adjective-checklist"
                    && a.section_number == Some(*section)
            })
            .collect();
        let adjectives = adjective_names
            .iter()
            .filter(|adj| {
                checklist
                    .iter()
                    .any(|a| a.item == format!("adjectives.{adj}") && a.value_number == Some(1.0))
            })
            .cloned()
            .collect();
        if checklist.is_empty() {
            exclusions.push(Exclusion {
                study: p.name.clone(),
                participant: who.clone(),
                what: format!("section-{section} adjective checklist"),
                action: "excluded".into(),
                analyses: "adjective frequencies per heart-rate group (Fig. 4.5 b)".into(),
                reason: "not answered".into(),
            });
        }
        sections.push(SectionLevel {
            participant: who.clone(),
            section: *section,
            policy: peaks[0].policy.clone(),
            games: peaks.len(),
            mean_peak_bpm: mean_peak,
            walking_bpm: walking,
            level,
            group,
            adjectives,
            checklist_answered: !checklist.is_empty(),
        });
    }
    let groups = HR_GROUPS
        .iter()
        .enumerate()
        .map(|(i, (name, _))| {
            let members: Vec<&SectionLevel> = sections.iter().filter(|s| s.group == i).collect();
            let with = members.iter().filter(|s| s.checklist_answered).count();
            HrGroup {
                name: (*name).to_owned(),
                sections: members.len(),
                with_checklist: with,
                adjectives: adjective_names
                    .iter()
                    .map(|adj| {
                        let c = members
                            .iter()
                            .filter(|s| s.adjectives.contains(adj))
                            .count();
                        (adj.clone(), c, share(c, with))
                    })
                    .collect(),
            }
        })
        .collect();
    let heart_rate = HeartRate {
        games_with_peak: game_peaks.len(),
        games_compared_with_resting: vs_rest.len(),
        games_compared_with_walking: vs_walk.len(),
        share_above_resting: share(vs_rest.iter().filter(|&&b| b).count(), vs_rest.len()),
        share_above_walking: share(vs_walk.iter().filter(|&&r| r > 1.0).count(), vs_walk.len()),
        share_20pct_above_walking: share(above20.len(), vs_walk.len()),
        excess_range_pct,
        sections,
        groups,
    };

    // Scores: per policy and game position (Fig. 4.5 c), the ANOVAs.
    let positions: Vec<i64> = p
        .games
        .iter()
        .map(|g| g.game_number)
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let mut scores = Vec::new();
    let mut policy_means: BTreeMap<String, BTreeMap<String, f64>> = BTreeMap::new();
    for policy in &p.policies {
        let games: Vec<_> = p.games.iter().filter(|g| &g.policy == policy).collect();
        let mut groups: Vec<Vec<f64>> = Vec::new();
        let mut stats = Vec::new();
        for &pos in &positions {
            let v: Vec<f64> = games
                .iter()
                .filter(|g| g.game_number == pos)
                .filter_map(|g| g.score)
                .collect();
            if v.is_empty() {
                continue;
            }
            stats.push(PositionStat {
                position: pos,
                n: v.len(),
                mean: mean(&v).unwrap_or(f64::NAN),
                se: se_opt(&v),
            });
            groups.push(v);
        }
        let mut per_participant: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for g in &games {
            per_participant
                .entry(g.participant.clone())
                .or_default()
                .extend(g.score);
        }
        let means: BTreeMap<String, f64> = per_participant
            .iter()
            .map(|(k, v)| (k.clone(), mean(v).unwrap_or(f64::NAN)))
            .collect();
        let best = means
            .iter()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(k, v)| (k.clone(), *v));
        let rows: Vec<Vec<f64>> = p
            .complete
            .iter()
            .filter_map(|who| {
                let mut row: Vec<(i64, f64)> = games
                    .iter()
                    .filter(|g| &g.participant == who)
                    .map(|g| (g.game_number, g.score.unwrap_or(f64::NAN)))
                    .collect();
                row.sort_by_key(|x| x.0);
                (!row.is_empty()).then(|| row.into_iter().map(|x| x.1).collect())
            })
            .collect();
        let all_scores: Vec<f64> = games.iter().filter_map(|g| g.score).collect();
        scores.push(PolicyScores {
            policy: policy.clone(),
            games: games.len(),
            summary: outcome(crate::stats::describe(&all_scores)),
            positions: stats,
            best_participant: best.as_ref().map(|b| b.0.clone()),
            best_participant_mean: best.map(|b| b.1),
            anova_positions: outcome(one_way_anova(&groups)),
            rm_subjects: rows.len(),
            rm_anova_positions: outcome(repeated_measures_anova(&rows)),
        });
        policy_means.insert(policy.clone(), means);
    }
    let policy_groups: Vec<Vec<f64>> = p
        .policies
        .iter()
        .map(|pol| policy_means[pol].values().copied().collect())
        .collect();
    let rm_rows: Vec<Vec<f64>> = p
        .complete
        .iter()
        .map(|who| {
            p.policies
                .iter()
                .map(|pol| policy_means[pol].get(who).copied().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();

    // Policies × game positions on the positions' means (the design of the seed's F): only
    // positions that every policy has.
    let position_rows: Vec<Vec<f64>> = positions
        .iter()
        .filter_map(|&pos| {
            scores
                .iter()
                .map(|s: &PolicyScores| s.positions.iter().find(|x| x.position == pos).map(|x| x.mean))
                .collect::<Option<Vec<f64>>>()
        })
        .collect();

    // Score variance against max and mean (Fig. 4.5 a).
    let mut spread = Vec::new();
    for who in &p.participants {
        let v: Vec<f64> = p
            .games
            .iter()
            .filter(|g| &g.participant == who)
            .filter_map(|g| g.score)
            .collect();
        if let Ok(var) = sample_variance(&v) {
            spread.push(ParticipantSpread {
                participant: who.clone(),
                games: v.len(),
                variance: var,
                max: v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                mean: mean(&v).unwrap_or(f64::NAN),
            });
        }
    }
    let variances: Vec<f64> = spread.iter().map(|s| s.variance).collect();
    let maxes: Vec<f64> = spread.iter().map(|s| s.max).collect();
    let means: Vec<f64> = spread.iter().map(|s| s.mean).collect();

    let style = style(p, data, exclusions);
    let rankings = rankings(p, &answers, exclusions);
    let ie: BTreeMap<String, f64> = tam_answers.iter().filter(|a| a.item == "tam.ie").filter_map(|a| a.value_number.map(|v| (a.participant.clone(), v))).collect();
    let demographics = demographics::analyse(p, &answers, Some(&ie), exclusions);

    StudyOne {
        study: p.name.clone(),
        participants: p.participants.len(),
        participants_complete: p.complete.len(),
        games_counted: p.games.len(),
        policies: p.policies.clone(),
        tam_respondents: tam_people.len(),
        tam,
        heart_rate,
        game_peaks,
        scores,
        anova_policies: outcome(one_way_anova(&policy_groups)),
        rm_policy_subjects: rm_rows.len(),
        rm_anova_policies: outcome(repeated_measures_anova(&rm_rows)),
        positions_blocked: position_rows.len(),
        rm_anova_policies_by_position: outcome(repeated_measures_anova(&position_rows)),
        spread,
        variance_vs_max: outcome(pearson(&variances, &maxes)),
        variance_vs_mean: outcome(pearson(&variances, &means)),
        style,
        rankings,
        open_answers: open_answers(p, data),
        demographics,
    }
}

/// Samples of one bat of one game, dropouts skipped.
fn track(data: &StudyData, game_id: i64, person: bool) -> (Vec<(f64, [f64; 3])>, usize) {
    let frames = data.frames.get(&game_id).map(Vec::as_slice).unwrap_or(&[]);
    let mut missing = 0;
    let samples = frames
        .iter()
        .filter_map(|f| {
            let pos = if person { f.person } else { f.robot };
            if pos.is_none() {
                missing += 1;
            }
            pos.map(|x| (f.time_s, x))
        })
        .collect();
    (samples, missing)
}

fn style(p: &Prepared<'_>, data: &StudyData, exclusions: &mut Vec<Exclusion>) -> Style {
    let mut person: BTreeMap<String, Vec<[f64; 8]>> = BTreeMap::new();
    let mut robot_rows: Vec<(String, [f64; 8])> = Vec::new();
    let mut person_games = 0;
    for g in &p.games {
        let what = format!(
            "game section-{}/game-{} (id {})",
            g.section_number, g.game_number, g.game_id
        );
        for is_person in [true, false] {
            let (samples, missing) = track(data, g.game_id, is_person);
            let bat = if is_person { "person's" } else { "robot's" };
            match features(&samples) {
                Some(f) => {
                    if is_person {
                        person.entry(g.participant.clone()).or_default().push(f.0);
                        person_games += 1;
                    } else {
                        robot_rows.push((g.policy.clone(), f.0));
                    }
                    if missing > 0 {
                        exclusions.push(Exclusion {
                            study: p.name.clone(),
                            participant: g.participant.clone(),
                            what: what.clone(),
                            action: "kept (noted)".into(),
                            analyses: format!("none: {bat} bat features skip the missing frames"),
                            reason: format!(
                                "{missing} frames without the {bat} bat (tracker dropout)"
                            ),
                        });
                    }
                }
                None => exclusions.push(Exclusion {
                    study: p.name.clone(),
                    participant: g.participant.clone(),
                    what: what.clone(),
                    action: "excluded".into(),
                    analyses: format!("gameplay style ({bat} bat features)"),
                    reason: if samples.is_empty() {
                        "no recorded frames".into()
                    } else {
                        format!(
                            "{} frames with the bat, too few or no motion",
                            samples.len()
                        )
                    },
                }),
            }
        }
    }
    let mut participants = Vec::new();
    for (who, rows) in &person {
        if rows.len() < 2 {
            continue;
        }
        let max_score = p
            .games
            .iter()
            .filter(|g| &g.participant == who)
            .filter_map(|g| g.score)
            .fold(f64::NEG_INFINITY, f64::max);
        let col = |k: usize| rows.iter().map(|r| r[k]).collect::<Vec<f64>>();
        participants.push(ParticipantStyle {
            participant: who.clone(),
            games: rows.len(),
            max_score,
            mean_features: (0..8).map(|k| mean(&col(k)).unwrap_or(f64::NAN)).collect(),
            variance_first_four: (0..4)
                .map(|k| sample_variance(&col(k)).unwrap_or(f64::NAN))
                .collect(),
        });
    }
    let mut order: Vec<&ParticipantStyle> = participants.iter().collect();
    order.sort_by(|a, b| {
        b.max_score
            .total_cmp(&a.max_score)
            .then(a.participant.cmp(&b.participant))
    });
    let k = 5.min(order.len() / 2);
    let top: Vec<&ParticipantStyle> = order[..k].to_vec();
    let bottom: Vec<&ParticipantStyle> = order[order.len() - k..].to_vec();
    let group_mean = |g: &[&ParticipantStyle]| -> Vec<f64> {
        (0..4)
            .map(|f| {
                mean(
                    &g.iter()
                        .map(|s| s.variance_first_four[f])
                        .collect::<Vec<_>>(),
                )
                .unwrap_or(f64::NAN)
            })
            .collect()
    };
    let top_mean_variance = group_mean(&top);
    let bottom_mean_variance = group_mean(&bottom);
    let ratio = top_mean_variance
        .iter()
        .zip(&bottom_mean_variance)
        .map(|(a, b)| a / b)
        .collect();

    let rows: Vec<Vec<f64>> = robot_rows.iter().map(|r| r.1.to_vec()).collect();
    let robot = match pca(&rows, PcaScaling::Standardise) {
        Err(e) => Outcome::undefined(e.to_string()),
        Ok(fit) => {
            let mut policies = Vec::new();
            let mut bad = None;
            for policy in &p.policies {
                let mine: Vec<&[f64; 8]> = robot_rows
                    .iter()
                    .filter(|r| &r.0 == policy)
                    .map(|r| &r.1)
                    .collect();
                if mine.is_empty() {
                    continue;
                }
                let mean_features: Vec<f64> = (0..8)
                    .map(|k| mine.iter().map(|r| r[k]).sum::<f64>() / mine.len() as f64)
                    .collect();
                match fit.project(&mean_features) {
                    Ok(c) => policies.push(PolicyStyle {
                        policy: policy.clone(),
                        games: mine.len(),
                        mean_features,
                        components: c.into_iter().take(3).collect(),
                    }),
                    Err(e) => bad = Some(e.to_string()),
                }
            }
            match bad {
                Some(e) => Outcome::undefined(e),
                None => Outcome::ok(RobotStyle {
                    scaling: fit.scaling,
                    games: rows.len(),
                    explained_variance_ratio: fit.explained_variance_ratio.clone(),
                    retained_variance_3: fit.retained_variance(3),
                    axes: fit.components.iter().take(3).cloned().collect(),
                    policies,
                }),
            }
        }
    };
    Style {
        feature_names: FEATURE_NAMES.iter().map(|s| (*s).to_owned()).collect(),
        person_games,
        top_five: top.iter().map(|s| s.participant.clone()).collect(),
        bottom_five: bottom.iter().map(|s| s.participant.clone()).collect(),
        participants,
        top_mean_variance,
        bottom_mean_variance,
        ratio,
        robot,
    }
}

fn rankings(
    p: &Prepared<'_>,
    answers: &[&AnswerRec],
    exclusions: &mut Vec<Exclusion>,
) -> Outcome<Rankings> {
    // participant → aspect → section → rank
    let mut ranks: BTreeMap<String, [BTreeMap<i64, f64>; 2]> = BTreeMap::new();
    for who in &p.participants {
        let mine: Vec<&AnswerRec> = answers
            .iter()
            .copied()
            .filter(|a| &a.participant == who)
            .collect();
        let e = section_ranks(&mine, &p.sections, "enjoyment");
        let d = section_ranks(&mine, &p.sections, "difficulty");
        match (e, d) {
            (Some(e), Some(d)) if p.complete.contains(who) => {
                ranks.insert(who.clone(), [e, d]);
            }
            _ => exclusions.push(Exclusion {
                study: p.name.clone(),
                participant: who.clone(),
                what: "pairwise comparisons".into(),
                action: "excluded (listwise)".into(),
                analyses: "enjoyment and difficulty rankings (Fig. 4.6), their paired t-tests and correlation".into(),
                reason: if p.complete.contains(who) {
                    "not every pair of sections compared".into()
                } else {
                    "did not play every section".into()
                },
            }),
        }
    }
    if ranks.len() < 2 {
        return Outcome::undefined(format!(
            "{} participants with complete comparisons, 2 needed",
            ranks.len()
        ));
    }
    let policy_of = |who: &str, s: i64| p.section_policy.get(who).and_then(|m| m.get(&s)).cloned();
    let stat = |label: String, e: Vec<f64>, d: Vec<f64>| RankStat {
        label,
        n: e.len(),
        enjoyment_mean: mean(&e).unwrap_or(f64::NAN),
        enjoyment_se: se_opt(&e),
        difficulty_mean: mean(&d).unwrap_or(f64::NAN),
        difficulty_se: se_opt(&d),
    };
    // Values per section and per policy, participant by participant (same order).
    let by_section = |aspect: usize, s: i64| -> Vec<f64> {
        ranks
            .values()
            .map(|r| r[aspect].get(&s).copied().unwrap_or(f64::NAN))
            .collect()
    };
    let by_policy = |aspect: usize, pol: &str| -> Vec<f64> {
        ranks
            .iter()
            .map(|(who, r)| {
                r[aspect]
                    .iter()
                    .find(|(s, _)| policy_of(who, **s).as_deref() == Some(pol))
                    .map_or(f64::NAN, |(_, v)| *v)
            })
            .collect()
    };
    let per_section = p
        .sections
        .iter()
        .map(|&s| stat(format!("section {s}"), by_section(0, s), by_section(1, s)))
        .collect();
    let per_policy = p
        .policies
        .iter()
        .map(|pol| stat(pol.clone(), by_policy(0, pol), by_policy(1, pol)))
        .collect();
    let mut paired_sections = Vec::new();
    let mut paired_policies = Vec::new();
    for (aspect_index, aspect) in ["enjoyment", "difficulty"].iter().enumerate() {
        for (i, &a) in p.sections.iter().enumerate() {
            for &b in &p.sections[i + 1..] {
                let (x, y) = (by_section(aspect_index, a), by_section(aspect_index, b));
                paired_sections.push(PairedComparison {
                    aspect: (*aspect).to_owned(),
                    a: format!("section {a}"),
                    b: format!("section {b}"),
                    n: x.len(),
                    test: outcome(crate::stats::paired_t_test(&x, &y)),
                    p_holm: f64::NAN,
                });
            }
        }
        for (i, a) in p.policies.iter().enumerate() {
            for b in &p.policies[i + 1..] {
                let (x, y) = (by_policy(aspect_index, a), by_policy(aspect_index, b));
                paired_policies.push(PairedComparison {
                    aspect: (*aspect).to_owned(),
                    a: a.clone(),
                    b: b.clone(),
                    n: x.len(),
                    test: outcome(crate::stats::paired_t_test(&x, &y)),
                    p_holm: f64::NAN,
                });
            }
        }
    }
    // Post-hoc comparisons, Holm-adjusted within each aspect's family.
    for aspect in ["enjoyment", "difficulty"] {
        adjust_holm(&mut paired_sections, |c| c.aspect == aspect);
        adjust_holm(&mut paired_policies, |c| c.aspect == aspect);
    }
    // The omnibus tests: one row per participant with a rank at every level of the set.
    let first_section_policies: BTreeSet<String> =
        p.sections.first().map_or_else(BTreeSet::new, |&s0| ranks.keys().filter_map(|who| policy_of(who, s0)).collect());
    let later_policies: Vec<String> = p.policies.iter().filter(|pol| !first_section_policies.contains(*pol)).cloned().collect();
    let mut omnibus = Vec::new();
    for (aspect_index, aspect) in ["enjoyment", "difficulty"].iter().enumerate() {
        let mut sets: Vec<(String, Vec<(String, Vec<f64>)>)> = Vec::new();
        sets.push(("policies".into(), p.policies.iter().map(|pol| (pol.clone(), by_policy(aspect_index, pol))).collect()));
        if later_policies.len() >= 3 && later_policies.len() < p.policies.len() {
            sets.push((
                "policies never played in the first section".into(),
                later_policies.iter().map(|pol| (pol.clone(), by_policy(aspect_index, pol))).collect(),
            ));
        }
        sets.push(("sections".into(), p.sections.iter().map(|&s| (format!("section {s}"), by_section(aspect_index, s))).collect()));
        if p.sections.len() >= 4 {
            sets.push((
                "sections after the first".into(),
                p.sections[1..].iter().map(|&s| (format!("section {s}"), by_section(aspect_index, s))).collect(),
            ));
        }
        for (across, columns) in sets {
            let participants = columns.first().map_or(0, |(_, c)| c.len());
            let rows: Vec<Vec<f64>> = (0..participants)
                .map(|i| columns.iter().map(|(_, c)| c[i]).collect::<Vec<f64>>())
                .filter(|row| row.iter().all(|v| v.is_finite()))
                .collect();
            omnibus.push(RankOmnibus {
                aspect: (*aspect).to_owned(),
                across,
                levels: columns.iter().map(|(l, _)| l.clone()).collect(),
                n: rows.len(),
                friedman: outcome(crate::stats::friedman(&rows)),
                rm_anova_on_ranks: outcome(crate::stats::repeated_measures_anova(&rows)),
            });
        }
    }
    let (mut e_all, mut d_all) = (Vec::new(), Vec::new());
    for r in ranks.values() {
        for s in &p.sections {
            e_all.push(r[0][s]);
            d_all.push(r[1][s]);
        }
    }
    Outcome::ok(Rankings {
        method: "Copeland ranks of each participant's pairwise comparisons: a section scores 1 per comparison it wins ('more'), 0.5 per tie; rank 1 = least, N = most enjoyable (difficult), ties share their average rank".into(),
        participants: ranks.len(),
        per_policy,
        per_section,
        paired_sections,
        paired_policies,
        omnibus,
        difficulty_vs_enjoyment: outcome(pearson(&d_all, &e_all)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn answer(item: &str, value: &str) -> AnswerRec {
        AnswerRec {
            participant: "P-1".into(),
            session_id: 1,
            section_number: Some(3),
            section_policy: None,
            questionnaire: "section-3/pairwise-comparison".into(),
            kind: "pairwise-comparison".into(),
            item: item.into(),
            value_text: value.into(),
            value_number: None,
        }
    }

    #[test]
    fn copeland_ranks_share_ties_and_need_every_pair() {
        // 2 beats 1, 3 ties 1, 3 beats 2: points 1 → 0.5, 2 → 1, 3 → 1.5.
        let rows = [
            answer("compare.section-2.section-1.enjoyment", "more"),
            answer("compare.section-3.section-1.enjoyment", "equal"),
            answer("compare.section-3.section-2.enjoyment", "more"),
            answer("compare.section-3.section-2.difficulty", "less"),
        ];
        let refs: Vec<&AnswerRec> = rows.iter().collect();
        let r = section_ranks(&refs, &[1, 2, 3], "enjoyment").unwrap();
        assert_eq!(r.values().copied().collect::<Vec<_>>(), vec![1.0, 2.0, 3.0]);
        // Difficulty: only one pair answered.
        assert!(section_ranks(&refs, &[1, 2, 3], "difficulty").is_none());
        // Ties: two sections equal share ranks 1.5.
        let tie = [answer("compare.section-2.section-1.enjoyment", "equal")];
        let refs: Vec<&AnswerRec> = tie.iter().collect();
        let r = section_ranks(&refs, &[1, 2], "enjoyment").unwrap();
        assert_eq!(r[&1], 1.5);
        assert_eq!(r[&2], 1.5);
    }

    #[test]
    fn tam_shares_are_per_item() {
        let mut rows = Vec::new();
        for v in [1.0, 4.0, 4.0, 5.0] {
            rows.push(AnswerRec {
                kind: "tam".into(),
                item: "tam.pu".into(),
                value_number: Some(v),
                value_text: v.to_string(),
                section_number: None,
                ..answer("", "")
            });
        }
        let refs: Vec<&AnswerRec> = rows.iter().collect();
        let t = tam_distribution(&refs);
        assert_eq!(t[0].n, 4);
        assert_eq!(t[0].shares, [0.25, 0.0, 0.0, 0.5, 0.25]);
        assert_eq!(t[1].n, 0);
        assert!(t[1].shares[0].is_nan());
    }
}
