//! The report's first screen: each of the seed's headline numbers (section 4.4) beside this
//! study's, so that a reader sees at once where the data agree with the published study and
//! where they do not, before the evidence. Every figure is also in the tables below and in
//! `summary.json`; this only puts them side by side. Seed figures are quoted as printed.

use serde::Serialize;

use super::study_one::StudyOne;
use super::study_two::StudyTwo;
use super::tables::fmt_num;
use super::{Outcome, StudyReport};

/// One headline number.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    /// The study's name in the store.
    pub study: String,
    /// What is measured.
    pub finding: String,
    /// The seed's figure, as printed (section 4.4).
    pub seed: String,
    /// This study's.
    pub this_study: String,
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.1} %", x * 100.0)
    } else {
        "undefined".into()
    }
}

fn share(k: usize, n: usize) -> String {
    if n == 0 {
        "no data".into()
    } else {
        format!("{} ({k} of {n})", pct(k as f64 / n as f64))
    }
}

fn or_why<T>(o: &Outcome<T>, f: impl Fn(&T) -> String) -> String {
    match (&o.value, &o.undefined) {
        (Some(v), _) => f(v),
        (None, why) => format!("not computed: {}", why.as_deref().unwrap_or("no data")),
    }
}

/// The findings of every study of the report, in its order.
pub fn findings(studies: &[StudyReport]) -> Vec<Finding> {
    let mut out = Vec::new();
    for s in studies {
        match s {
            StudyReport::One { summary, .. } => study_one(summary, &mut out),
            StudyReport::Two { summary, .. } => study_two(summary, &mut out),
        }
    }
    out
}

/// The seed's Table 4.1 shares of agree + strongly agree that its text gives.
const SEED_TAM_AGREE: [(&str, &str); 6] = [("tam.pu", "68.75 %"), ("tam.peou", "62.5 %"), ("tam.itu", "62.5 %"), ("tam.penj", "87.5 %"), ("tam.de", "81.25 %"), ("tam.ie", "56.25 %")];

/// The seed's per-policy ANOVAs of the score over a section's five games.
const SEED_LEARNING_P: [(&str, &str); 4] = [("warm-start", "0.96"), ("characterized-1", "0.74"), ("characterized-2", "0.85"), ("characterized-3", "0.43")];

fn study_one(s: &StudyOne, out: &mut Vec<Finding>) {
    let mut add = |finding: &str, seed: &str, this_study: String| {
        out.push(Finding { study: s.study.clone(), finding: finding.to_owned(), seed: seed.to_owned(), this_study });
    };
    let d = &s.demographics;
    let sex = |v: &str| d.sex.iter().find(|x| x.0 == v).map_or(0, |x| x.1);
    add(
        "participants",
        "16 (10 male, 6 female)",
        if d.respondents == 0 {
            format!("{} (no demographics answered)", s.participants)
        } else {
            format!("{} ({} male, {} female, {} other or no answer; {} answered)", s.participants, sex("male"), sex("female"), d.respondents - sex("male") - sex("female"), d.respondents)
        },
    );
    add("age, years", "M = 28.8, SD = 5.56", or_why(&d.age, |a| format!("M = {}, SD = {}", fmt_num(a.mean), a.sd.map_or("undefined".into(), fmt_num))));
    add("weekly exercise", "9 more than three hours, 7 less", format!("{} three hours or more, {} less", d.exercise_at_or_above_split, d.exercise_below_split));
    for (item, seed) in SEED_TAM_AGREE {
        let Some(t) = s.tam.iter().find(|t| t.item == item) else { continue };
        let agree = t.counts[3] + t.counts[4];
        add(&format!("TAM {}: agree or strongly agree", t.name), seed, share(agree, t.n));
    }
    if let Some(ie) = &d.ie_by_exercise {
        let g = &ie.groups[0];
        add("IE agree among those exercising less than three hours", "71 %", format!("{}; Fisher's exact p = {} against the others", share(g.agree, g.n), fmt_num(ie.fisher.p)));
    }
    let hr = &s.heart_rate;
    add("games whose peak heart rate exceeds the resting baseline", "over 99 %", format!("{} of {} games", pct(hr.share_above_resting), hr.games_compared_with_resting));
    add("… exceeds the walking baseline", "92.6 %", format!("{} of {} games", pct(hr.share_above_walking), hr.games_compared_with_walking));
    add(
        "… is 20 % or more above the walking baseline",
        "29 %, 20–58 % above",
        match hr.excess_range_pct {
            Some((lo, hi)) => format!("{}, {}–{} % above", pct(hr.share_20pct_above_walking), fmt_num(lo), fmt_num(hi)),
            None => pct(hr.share_20pct_above_walking),
        },
    );
    let learning: Vec<String> = s.scores.iter().map(|p| format!("{} p = {}", p.policy, or_why(&p.anova_positions, |a| fmt_num(a.p)))).collect();
    let seed_learning: Vec<String> = SEED_LEARNING_P.iter().map(|(p, v)| format!("{p} p = {v}")).collect();
    add("score rise over a section's five games (one-way ANOVA per policy)", &format!("none significant: {}", seed_learning.join(", ")), learning.join(", "));
    add(
        "scores across the policies (repeated-measures ANOVA, game positions as blocks)",
        "F = 1.51, p = 0.26 (fits df 3, 12)",
        or_why(&s.rm_anova_policies_by_position, |a| format!("F({}, {}) = {}, p = {}", a.df_levels, a.df_error, fmt_num(a.f), fmt_num(a.p))),
    );
    add(
        "score variance against maximum and mean score (Fig. 4.5 a)",
        "positive, both",
        format!("max r = {}, mean r = {}", or_why(&s.variance_vs_max, |r| format!("{} (p = {})", fmt_num(r.r), fmt_num(r.p))), or_why(&s.variance_vs_mean, |r| format!("{} (p = {})", fmt_num(r.r), fmt_num(r.p)))),
    );
    if let Some(r) = &s.rankings.value {
        for (aspect, across, seed, label) in [
            ("enjoyment", "policies never played in the first section", "p = 0.40", "enjoyment ranks across the characterized policies"),
            ("difficulty", "policies never played in the first section", "p = 0.35", "difficulty ranks across the characterized policies"),
            ("enjoyment", "sections after the first", "p = 0.5", "enjoyment ranks across sections 2–4"),
            ("difficulty", "sections after the first", "p = 0.42", "difficulty ranks across sections 2–4"),
        ] {
            if let Some(o) = r.omnibus.iter().find(|o| o.aspect == aspect && o.across == across) {
                add(label, seed, format!("Friedman p = {}; RM-ANOVA on ranks p = {}", or_why(&o.friedman, |f| fmt_num(f.p)), or_why(&o.rm_anova_on_ranks, |a| fmt_num(a.p))));
            }
        }
        add("difficulty–enjoyment correlation of the ranks", "0.6", or_why(&r.difficulty_vs_enjoyment, |c| format!("r = {} (p = {}, n = {})", fmt_num(c.r), fmt_num(c.p), c.n)));
    } else {
        add("enjoyment and difficulty ranks (Fig. 4.6)", "p = 0.40, 0.35 (policies); 0.5, 0.42 (sections 2–4); r = 0.6", or_why(&s.rankings, |_| String::new()));
    }
}

/// The seed's study two, per policy: mean, max, min; slope, r, p.
const SEED_STUDY_TWO: [(&str, &str, &str); 2] = [
    ("heuristic", "mean 383.5, max 929, min −291", "30.0 per game, r = 0.56, p = 9.3e-10"),
    ("characterized-1", "mean 349.1, max 744, min −320", "15.7 per game, r = 0.34, p = 0.0005"),
];

fn study_two(s: &StudyTwo, out: &mut Vec<Finding>) {
    let mut add = |finding: String, seed: &str, this_study: String| {
        out.push(Finding { study: s.study.clone(), finding, seed: seed.to_owned(), this_study });
    };
    // The baseline (the heuristic) first, as the seed reports it.
    let mut scores: Vec<&super::study_two::PolicyScore> = s.scores.iter().collect();
    scores.sort_by_key(|p| (p.policy != s.policy_a, p.policy != s.policy_b, p.policy.clone()));
    for p in scores {
        let seed = SEED_STUDY_TWO.iter().find(|x| x.0 == p.policy);
        add(
            format!("score against {}", p.policy),
            seed.map_or("–", |x| x.1),
            or_why(&p.summary, |x| format!("mean {}, max {}, min {}", fmt_num(x.mean), fmt_num(x.max), fmt_num(x.min))),
        );
        add(
            format!("learning slope against {} (score on game position)", p.policy),
            seed.map_or("–", |x| x.2),
            format!(
                "{}; participants as a random effect: {}",
                or_why(&p.regression, |r| format!("{} per game, r = {}, p = {}", fmt_num(r.slope), fmt_num(r.r), fmt_num(r.p))),
                or_why(&p.mixed_regression, |m| format!("{} per game, p = {}", fmt_num(m.slope), fmt_num(m.slope_p)))
            ),
        );
    }
    if let Some(q) = s.short_questions.iter().find(|q| q.question == "sq4") {
        for (policy, seed) in [("characterized-1", "70 %")] {
            if let Some(&k) = q.choices.get(policy) {
                add(format!("called {policy} the more intelligent robot (short question 4)"), seed, share(k, q.answered));
            }
        }
    }
    let d = &s.demographics;
    add("participants".into(), "10 of study one's 16", format!("{} ({} answered the demographics)", s.participants, d.respondents));
}
