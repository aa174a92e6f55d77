//! The report's tables: each is written as CSV and shown in the HTML; every number of the
//! tables is also in summary.json, in the analyses' own structure.

use serde::Serialize;

use super::prepare::Exclusion;
use super::study_one::{StudyOne, HR_GROUPS};
use super::demographics::Demographics;
use super::open_answers::OpenAnswer;
use super::study_two::StudyTwo;
use super::Outcome;
use crate::stats::{OneWayAnova, PairedTTest, Pearson, RepeatedMeasuresAnova, WelchTTest};

/// One cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Cell {
    Text(String),
    Int(i64),
    Num(f64),
    /// A share in [0, 1], shown as a percentage.
    Share(f64),
    Missing,
}

impl Cell {
    fn opt(x: Option<f64>) -> Cell {
        x.map_or(Cell::Missing, Cell::Num)
    }
    fn t(s: impl Into<String>) -> Cell {
        Cell::Text(s.into())
    }
    /// The value as written to CSV: full precision, empty when missing.
    pub fn csv(&self) -> String {
        match self {
            Cell::Text(s) => s.clone(),
            Cell::Int(i) => i.to_string(),
            Cell::Num(x) | Cell::Share(x) => {
                if x.is_nan() {
                    "nan".into()
                } else {
                    format!("{x:?}")
                }
            }
            Cell::Missing => String::new(),
        }
    }
    /// The value as shown in the HTML.
    pub fn html(&self) -> String {
        match self {
            Cell::Text(s) => super::markup::escape(s),
            Cell::Int(i) => i.to_string(),
            Cell::Num(x) => fmt_num(*x),
            Cell::Share(x) if x.is_finite() => format!("{:.2} %", x * 100.0),
            Cell::Share(x) => fmt_num(*x),
            Cell::Missing => "–".into(),
        }
    }
}

/// Four significant digits; small values in scientific notation; NaN as "undefined".
pub fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        return "undefined".into();
    }
    if x.is_infinite() {
        return if x > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-3..1e7).contains(&a) {
        return format!("{x:.3e}");
    }
    let mag = a.log10().floor() as i32;
    let decimals = (3 - mag).clamp(0, 6) as usize;
    format!("{x:.decimals$}")
}

/// One table.
#[derive(Debug, Clone, Serialize)]
pub struct Table {
    /// File stem of the CSV (`study-one_scores_by_position`).
    pub name: String,
    pub title: String,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<Cell>>,
}

fn table(name: String, title: &str, columns: &[&str], rows: Vec<Vec<Cell>>) -> Table {
    // Every row has a cell per column (a test or its "undefined because" added in one place and
    // not the other would shift the columns silently).
    debug_assert!(rows.iter().all(|r| r.len() == columns.len()), "table {name}: a row's length is not the header's ({})", columns.len());
    Table {
        name,
        title: title.to_owned(),
        columns: columns.iter().map(|s| (*s).to_owned()).collect(),
        rows,
    }
}

/// A test's cells: its figures, then an empty "undefined" cell; or, when the test could not be
/// run, as many empty cells and why.
fn outcome_cells<T, const N: usize>(o: &Outcome<T>, figures: impl Fn(&T) -> [Cell; N]) -> Vec<Cell> {
    match &o.value {
        Some(v) => figures(v).into_iter().chain([Cell::Missing]).collect(),
        None => std::iter::repeat_with(|| Cell::Missing)
            .take(N)
            .chain([Cell::t(o.undefined.clone().unwrap_or_default())])
            .collect(),
    }
}

fn anova_cells(o: &Outcome<OneWayAnova>) -> Vec<Cell> {
    outcome_cells(o, |a| {
        [
            Cell::Num(a.f),
            Cell::Num(a.p),
            Cell::Int(a.df_between as i64),
            Cell::Int(a.df_within as i64),
            Cell::Num(a.eta_squared),
            // No sphericity to correct in independent groups.
            Cell::Missing,
            Cell::Missing,
        ]
    })
}

fn rm_cells(o: &Outcome<RepeatedMeasuresAnova>) -> Vec<Cell> {
    outcome_cells(o, |a| {
        [
            Cell::Num(a.f),
            Cell::Num(a.p),
            Cell::Int(a.df_levels as i64),
            Cell::Int(a.df_error as i64),
            Cell::Num(a.partial_eta_squared),
            Cell::Num(a.greenhouse_geisser_epsilon),
            Cell::Num(a.p_greenhouse_geisser),
        ]
    })
}

fn t_cells(o: &Outcome<PairedTTest>) -> Vec<Cell> {
    outcome_cells(o, |t| {
        [
            Cell::Num(t.mean_difference),
            Cell::Num(t.t),
            Cell::Num(t.p),
            Cell::Int(t.df as i64),
            Cell::Num(t.cohen_dz),
        ]
    })
}

fn r_cells(o: &Outcome<Pearson>) -> Vec<Cell> {
    outcome_cells(o, |r| [Cell::Num(r.r), Cell::Num(r.p), Cell::Int(r.n as i64)])
}

pub fn exclusions(list: &[Exclusion]) -> Table {
    table(
        "exclusions".into(),
        "Excluded or noted data",
        &[
            "study",
            "participant",
            "what",
            "action",
            "analyses",
            "reason",
        ],
        list.iter()
            .map(|x| {
                vec![
                    Cell::t(&x.study),
                    Cell::t(&x.participant),
                    Cell::t(&x.what),
                    Cell::t(&x.action),
                    Cell::t(&x.analyses),
                    Cell::t(&x.reason),
                ]
            })
            .collect(),
    )
}

pub fn study_one(s: &StudyOne) -> Vec<Table> {
    let n = |x: &str| format!("{}_{x}", super::file_stem(&s.study));
    let mut out = Vec::new();
    out.push(table(
        n("tam_distribution"),
        "Table 4.1: modified TAM, share of each answer (end questionnaire)",
        &[
            "item",
            "name",
            "n",
            "1 strongly disagree",
            "2 disagree",
            "3 neutral",
            "4 agree",
            "5 strongly agree",
        ],
        s.tam
            .iter()
            .map(|t| {
                let mut r = vec![Cell::t(&t.item), Cell::t(&t.name), Cell::Int(t.n as i64)];
                r.extend(t.shares.iter().map(|&x| Cell::Share(x)));
                r
            })
            .collect(),
    ));
    let hr = &s.heart_rate;
    out.push(table(
        n("heart_rate_shares"),
        "Heart rate: games whose peak exceeds the baselines",
        &["measure", "games compared", "share"],
        vec![
            vec![
                Cell::t("peak > resting baseline"),
                Cell::Int(hr.games_compared_with_resting as i64),
                Cell::Share(hr.share_above_resting),
            ],
            vec![
                Cell::t("peak > walking baseline"),
                Cell::Int(hr.games_compared_with_walking as i64),
                Cell::Share(hr.share_above_walking),
            ],
            vec![
                Cell::t("peak >= 1.2 x walking baseline"),
                Cell::Int(hr.games_compared_with_walking as i64),
                Cell::Share(hr.share_20pct_above_walking),
            ],
            vec![
                Cell::t("smallest excess over walking among those (%)"),
                Cell::Missing,
                Cell::opt(hr.excess_range_pct.map(|r| r.0)),
            ],
            vec![
                Cell::t("largest excess over walking among those (%)"),
                Cell::Missing,
                Cell::opt(hr.excess_range_pct.map(|r| r.1)),
            ],
        ],
    ));
    out.push(table(
        n("heart_rate_games"),
        "Heart rate: peak of each counted game",
        &[
            "participant",
            "game id",
            "policy",
            "section",
            "game",
            "peak bpm",
            "resting bpm",
            "walking bpm",
            "peak / walking",
        ],
        s.game_peaks
            .iter()
            .map(|g| {
                vec![
                    Cell::t(&g.participant),
                    Cell::Int(g.game_id),
                    Cell::t(&g.policy),
                    Cell::Int(g.section),
                    Cell::Int(g.game),
                    Cell::Num(g.peak_bpm),
                    Cell::opt(g.resting_bpm),
                    Cell::opt(g.walking_bpm),
                    Cell::opt(g.ratio_to_walking),
                ]
            })
            .collect(),
    ));
    out.push(table(
        n("heart_rate_sections"),
        "Heart rate: section level l = mean peak / walking baseline",
        &[
            "participant",
            "section",
            "policy",
            "games",
            "mean peak bpm",
            "walking bpm",
            "l",
            "group",
            "adjectives",
        ],
        hr.sections
            .iter()
            .map(|x| {
                vec![
                    Cell::t(&x.participant),
                    Cell::Int(x.section),
                    Cell::t(&x.policy),
                    Cell::Int(x.games as i64),
                    Cell::Num(x.mean_peak_bpm),
                    Cell::Num(x.walking_bpm),
                    Cell::Num(x.level),
                    Cell::t(HR_GROUPS[x.group].0),
                    Cell::t(if x.checklist_answered {
                        x.adjectives.join(" ")
                    } else {
                        "(no checklist)".into()
                    }),
                ]
            })
            .collect(),
    ));
    let adjective_names: Vec<String> = hr
        .groups
        .first()
        .map(|g| g.adjectives.iter().map(|a| a.0.clone()).collect())
        .unwrap_or_default();
    let mut cols = vec!["group", "sections", "with checklist"];
    let names: Vec<String> = adjective_names
        .iter()
        .map(|a| format!("{a} (share)"))
        .collect();
    cols.extend(names.iter().map(String::as_str));
    out.push(table(
        n("adjectives_by_heart_rate"),
        "Fig. 4.5 b: adjective frequencies per heart-rate group (share of the group's sections with a checklist)",
        &cols,
        hr.groups
            .iter()
            .map(|g| {
                let mut r = vec![Cell::t(&g.name), Cell::Int(g.sections as i64), Cell::Int(g.with_checklist as i64)];
                // A group without a checklist has no shares: shown as missing ("–"), not as a
                // row of "undefined" (the 0/0 stays NaN in summary.json).
                r.extend(g.adjectives.iter().map(|a| if g.with_checklist == 0 { Cell::Missing } else { Cell::Share(a.2) }));
                r
            })
            .collect(),
    ));
    let mut rows = Vec::new();
    for p in &s.scores {
        for pos in &p.positions {
            rows.push(vec![
                Cell::t(&p.policy),
                Cell::Int(pos.position),
                Cell::Int(pos.n as i64),
                Cell::Num(pos.mean),
                Cell::opt(pos.se),
            ]);
        }
    }
    out.push(table(
        n("policy_scores"),
        "Game scores per policy (every counted game)",
        &["policy", "games", "mean", "sd", "median", "min", "max", "undefined because"],
        s.scores
            .iter()
            .map(|p| {
                let mut row = vec![Cell::t(&p.policy)];
                row.extend(outcome_cells(&p.summary, |d| {
                    [Cell::Int(d.n as i64), Cell::Num(d.mean), Cell::opt(d.sd), Cell::Num(d.median), Cell::Num(d.min), Cell::Num(d.max)]
                }));
                row
            })
            .collect(),
    ));
    out.push(table(
        n("scores_by_position"),
        "Fig. 4.5 c: score per policy and game position (mean ± standard error)",
        &["policy", "game", "n", "mean", "se"],
        rows,
    ));
    let mut rows = Vec::new();
    for p in &s.scores {
        let mut r = vec![
            Cell::t(&p.policy),
            Cell::t("one-way ANOVA across game positions"),
            Cell::Int(p.games as i64),
        ];
        r.extend(anova_cells(&p.anova_positions));
        rows.push(r);
        let mut r = vec![
            Cell::t(&p.policy),
            Cell::t("repeated-measures ANOVA, participants x game positions"),
            Cell::Int(p.rm_subjects as i64),
        ];
        r.extend(rm_cells(&p.rm_anova_positions));
        rows.push(r);
    }
    let across_policies = [
        ("one-way ANOVA across policies (participants' mean scores)", s.participants, anova_cells(&s.anova_policies)),
        ("repeated-measures ANOVA, participants x policies (mean scores)", s.rm_policy_subjects, rm_cells(&s.rm_anova_policies)),
        (
            "repeated-measures ANOVA, game positions x policies (the positions' mean scores, Fig. 4.5 c's points; n = positions): the design whose df the seed's F = 1.51, p = 0.26 fits",
            s.positions_blocked,
            rm_cells(&s.rm_anova_policies_by_position),
        ),
    ];
    for (test, n, cells) in across_policies {
        rows.push([Cell::t("all policies"), Cell::t(test), Cell::Int(n as i64)].into_iter().chain(cells).collect());
    }
    out.push(table(
        n("score_anovas"),
        "Learning: ANOVAs of the scores (n = games, or participants for the policy and repeated-measures tests)",
        &["policy", "test", "n", "F", "p", "df1", "df2", "eta squared (partial for the repeated-measures tests)", "Greenhouse-Geisser epsilon", "p (Greenhouse-Geisser)", "undefined because"],
        rows,
    ));
    out.push(table(
        n("best_participant"),
        "Fig. 4.5 c: best participant's mean score per policy",
        &["policy", "participant", "mean score"],
        s.scores
            .iter()
            .map(|p| {
                vec![
                    Cell::t(&p.policy),
                    Cell::t(p.best_participant.clone().unwrap_or_default()),
                    Cell::opt(p.best_participant_mean),
                ]
            })
            .collect(),
    ));
    out.push(table(
        n("score_spread"),
        "Fig. 4.5 a: each participant's score variance, maximum and mean",
        &["participant", "games", "variance", "max", "mean"],
        s.spread
            .iter()
            .map(|x| {
                vec![
                    Cell::t(&x.participant),
                    Cell::Int(x.games as i64),
                    Cell::Num(x.variance),
                    Cell::Num(x.max),
                    Cell::Num(x.mean),
                ]
            })
            .collect(),
    ));
    let mut a = vec![Cell::t("variance vs maximum")];
    a.extend(r_cells(&s.variance_vs_max));
    let mut b = vec![Cell::t("variance vs mean")];
    b.extend(r_cells(&s.variance_vs_mean));
    out.push(table(
        n("spread_correlations"),
        "Fig. 4.5 a: Pearson correlations",
        &["pair", "r", "p", "n", "undefined because"],
        vec![a, b],
    ));

    let st = &s.style;
    let mut cols = vec!["participant", "games", "max score"];
    cols.extend(st.feature_names.iter().map(String::as_str));
    let var_names: Vec<String> = st.feature_names[..4]
        .iter()
        .map(|f| format!("variance of {f}"))
        .collect();
    cols.extend(var_names.iter().map(String::as_str));
    out.push(table(
        n("person_style"),
        "Gameplay style of the person's bat: mean of each feature over the participant's games, variance of features 1–4",
        &cols,
        st.participants
            .iter()
            .map(|p| {
                let mut r = vec![Cell::t(&p.participant), Cell::Int(p.games as i64), Cell::Num(p.max_score)];
                r.extend(p.mean_features.iter().map(|&x| Cell::Num(x)));
                r.extend(p.variance_first_four.iter().map(|&x| Cell::Num(x)));
                r
            })
            .collect(),
    ));
    out.push(table(
        n("style_variance_top_bottom"),
        "Style variance, top five vs bottom five performers (by maximum score): mean over the group of each participant's variance",
        &["feature", "top five", "bottom five", "top / bottom"],
        (0..st.top_mean_variance.len())
            .map(|k| vec![Cell::t(&st.feature_names[k]), Cell::Num(st.top_mean_variance[k]), Cell::Num(st.bottom_mean_variance[k]), Cell::Num(st.ratio[k])])
            .collect(),
    ));
    if let Some(r) = &st.robot.value {
        out.push(table(
            n("robot_style_pca"),
            "Robot bat style per policy on the first three principal components (PCA of standardised per-game features)",
            &["policy", "games", "PC1", "PC2", "PC3"],
            r.policies
                .iter()
                .map(|p| {
                    let mut row = vec![Cell::t(&p.policy), Cell::Int(p.games as i64)];
                    row.extend((0..3).map(|i| Cell::opt(p.components.get(i).copied())));
                    row
                })
                .collect(),
        ));
        let mut rows: Vec<Vec<Cell>> = (0..r.axes.len())
            .map(|i| {
                let mut row = vec![
                    Cell::t(format!("PC{}", i + 1)),
                    Cell::Share(r.explained_variance_ratio[i]),
                ];
                row.extend(r.axes[i].iter().map(|&x| Cell::Num(x)));
                row
            })
            .collect();
        let mut total = vec![Cell::t("first three"), Cell::Share(r.retained_variance_3)];
        total.extend((0..8).map(|_| Cell::Missing));
        rows.push(total);
        let mut cols = vec!["component", "variance share"];
        cols.extend(st.feature_names.iter().map(String::as_str));
        out.push(table(
            n("robot_style_components"),
            "Principal axes (loadings) and the variance each keeps",
            &cols,
            rows,
        ));
    }
    if let Some(r) = &s.rankings.value {
        let rank_rows = |v: &[super::study_one::RankStat]| -> Vec<Vec<Cell>> {
            v.iter()
                .map(|x| {
                    vec![
                        Cell::t(&x.label),
                        Cell::Int(x.n as i64),
                        Cell::Num(x.enjoyment_mean),
                        Cell::opt(x.enjoyment_se),
                        Cell::Num(x.difficulty_mean),
                        Cell::opt(x.difficulty_se),
                    ]
                })
                .collect()
        };
        let cols = [
            "policy or section",
            "n",
            "enjoyment rank mean",
            "se",
            "difficulty rank mean",
            "se",
        ];
        let mut rows = rank_rows(&r.per_policy);
        rows.extend(rank_rows(&r.per_section));
        out.push(table(
            n("rankings"),
            "Fig. 4.6: mean enjoyment and difficulty ranks per policy and per section",
            &cols,
            rows,
        ));
        let mut rows = Vec::new();
        for c in r.paired_sections.iter().chain(&r.paired_policies) {
            let mut row = vec![
                Cell::t(&c.aspect),
                Cell::t(&c.a),
                Cell::t(&c.b),
                Cell::Int(c.n as i64),
            ];
            row.extend(t_cells(&c.test));
            row.push(Cell::Num(c.p_holm));
            rows.push(row);
        }
        out.push(table(
            n("ranking_paired_t"),
            "Paired t-tests of the ranks between sections and between policies (post hoc: p adjusted by Holm's method within each aspect's sections, or policies)",
            &[
                "aspect",
                "a",
                "b",
                "n",
                "mean difference (a - b)",
                "t",
                "p",
                "df",
                "Cohen's d_z",
                "undefined because",
                "p (Holm)",
            ],
            rows,
        ));
        let mut rows = Vec::new();
        for o in &r.omnibus {
            let mut row = vec![Cell::t(&o.aspect), Cell::t(&o.across), Cell::t(&o.levels.join(", ")), Cell::Int(o.n as i64)];
            row.extend(outcome_cells(&o.friedman, |f| [Cell::Num(f.statistic), Cell::Num(f.p), Cell::Int(f.df as i64)]));
            row.extend(rm_cells(&o.rm_anova_on_ranks));
            rows.push(row);
        }
        out.push(table(
            n("ranking_omnibus"),
            "Omnibus tests of the ranks (Fig. 4.6; the seed: p = 0.40 enjoyment, 0.35 difficulty across the three characterized policies; 0.5, 0.42 across sections 2-4): Friedman's test and the repeated-measures ANOVA on the ranks",
            &[
                "aspect",
                "across",
                "levels",
                "n",
                "Friedman chi-square",
                "p",
                "df",
                "undefined because",
                "RM-ANOVA F on ranks",
                "p",
                "df levels",
                "df error",
                "partial eta squared",
                "Greenhouse-Geisser epsilon",
                "p (Greenhouse-Geisser)",
                "undefined because",
            ],
            rows,
        ));
        let mut row = vec![Cell::t(
            "difficulty rank vs enjoyment rank (every participant x section)",
        )];
        row.extend(r_cells(&r.difficulty_vs_enjoyment));
        out.push(table(
            n("ranking_correlation"),
            "Correlation of difficulty with enjoyment",
            &["pair", "r", "p", "n", "undefined because"],
            vec![row],
        ));
    }
    out.push(open_answers(&n("open_answers"), &s.open_answers));
    out.extend(demographics(&n, &s.demographics, true));
    out
}

pub fn study_two(s: &StudyTwo) -> Vec<Table> {
    let n = |x: &str| format!("{}_{x}", super::file_stem(&s.study));
    let mut out = Vec::new();
    out.push(table(
        n("scores"),
        "Game scores per policy, and the linear regression of score on the game's position",
        &[
            "policy",
            "games",
            "mean",
            "max",
            "min",
            "sd",
            "slope",
            "intercept",
            "r",
            "p",
            "undefined because",
        ],
        s.scores
            .iter()
            .map(|p| {
                let mut row = vec![Cell::t(&p.policy)];
                match &p.summary.value {
                    Some(d) => row.extend([
                        Cell::Int(d.n as i64),
                        Cell::Num(d.mean),
                        Cell::Num(d.max),
                        Cell::Num(d.min),
                        Cell::opt(d.sd),
                    ]),
                    None => row.extend((0..5).map(|_| Cell::Missing)),
                }
                match &p.regression.value {
                    Some(r) => row.extend([
                        Cell::Num(r.slope),
                        Cell::Num(r.intercept),
                        Cell::Num(r.r),
                        Cell::Num(r.p),
                        Cell::Missing,
                    ]),
                    None => {
                        row.extend((0..4).map(|_| Cell::Missing));
                        row.push(Cell::t(p.regression.undefined.clone().unwrap_or_default()));
                    }
                }
                row
            })
            .collect(),
    ));
    let ma = format!("median {}", s.policy_a);
    let mb = format!("median {}", s.policy_b);
    let mean_a = format!("mean {}", s.policy_a);
    let mean_b = format!("mean {}", s.policy_b);
    let sd_a = format!("sd {}", s.policy_a);
    let sd_b = format!("sd {}", s.policy_b);
    out.push(table(
        n("tam_paired"),
        &format!(
            "Table 4.3: TAM per policy (median, mean and sd: the seed's \"medians\" are means) and paired t-tests, signed by role: a = {} (the baseline), b = {}, differences a − b whatever the order",
            s.policy_a, s.policy_b
        ),
        &[
            "item",
            "name",
            &ma,
            &mb,
            &mean_a,
            &mean_b,
            &sd_a,
            &sd_b,
            "pairs",
            "mean difference (a - b)",
            "t",
            "p",
            "df",
            "Cohen's d_z",
            "undefined because",
        ],
        s.tam
            .iter()
            .map(|t| {
                let mut row = vec![
                    Cell::t(&t.item),
                    Cell::t(&t.name),
                    Cell::opt(t.median_a),
                    Cell::opt(t.median_b),
                    Cell::opt(t.mean_a),
                    Cell::opt(t.mean_b),
                    Cell::opt(t.sd_a),
                    Cell::opt(t.sd_b),
                    Cell::Int(t.pairs as i64),
                ];
                row.extend(t_cells(&t.test));
                row
            })
            .collect(),
    ));
    let mut rows = Vec::new();
    for q in &s.short_questions {
        for (choice, count) in &q.choices {
            rows.push(vec![
                Cell::t(&q.question),
                Cell::t(&q.prompt),
                Cell::t(choice),
                Cell::Int(*count as i64),
            ]);
        }
    }
    out.push(table(
        n("short_questions"),
        "Short questions 2–4: which robot (counts)",
        &["question", "prompt", "choice", "count"],
        rows,
    ));
    let mut rows = Vec::new();
    for q in &s.short_questions {
        for (choice, text, count) in &q.reasons {
            rows.push(vec![
                Cell::t(&q.question),
                Cell::t(choice),
                Cell::t(text),
                Cell::Int(*count as i64),
            ]);
        }
    }
    out.push(table(
        n("short_question_reasons"),
        "Short questions 2–4: the reasons given, as written (counts)",
        &["question", "choice", "reason", "count"],
        rows,
    ));
    out.push(table(
        n("learning_mixed"),
        "Learning within each policy with the participants as a random effect: score on the game's position, a random intercept per participant (REML, as statsmodels' MixedLM); the slope's z test",
        &["policy", "games", "participants", "slope", "slope SE", "z", "p", "intercept", "participants' variance", "residual variance", "undefined because"],
        s.scores
            .iter()
            .map(|p| {
                let mut row = vec![Cell::t(&p.policy)];
                row.extend(outcome_cells(&p.mixed_regression, |m| {
                    [
                        Cell::Int(m.n as i64),
                        Cell::Int(m.groups as i64),
                        Cell::Num(m.slope),
                        Cell::Num(m.slope_stderr),
                        Cell::Num(m.slope_z),
                        Cell::Num(m.slope_p),
                        Cell::Num(m.intercept),
                        Cell::Num(m.group_variance),
                        Cell::Num(m.residual_variance),
                    ]
                }));
                row
            })
            .collect(),
    ));
    let c = &s.crossover;
    let welch = |o: &Outcome<WelchTTest>| {
        outcome_cells(o, |t| [Cell::Num(t.mean_difference), Cell::Num(t.t), Cell::Num(t.p), Cell::Num(t.df), Cell::Num(t.cohen_d), Cell::t("Cohen's d (average variance)")])
    };
    let paired = |o: &Outcome<PairedTTest>| {
        outcome_cells(o, |t| [Cell::Num(t.mean_difference), Cell::Num(t.t), Cell::Num(t.p), Cell::Num(t.df as f64), Cell::Num(t.cohen_dz), Cell::t("Cohen's d_z")])
    };
    let mut rows = Vec::new();
    let mut row = |what: String, test: &str, n: String, cells: Vec<Cell>| {
        let mut r = vec![Cell::t(what), Cell::t(test), Cell::t(n)];
        r.extend(cells);
        rows.push(r);
    };
    row(format!("{} − {} (mean score per participant)", s.policy_a, s.policy_b), "paired t", c.participants.to_string(), paired(&c.policy_difference));
    row(format!("section order: ({a} − {b}) of {a}-first vs {b}-first (2 × the period effect)", a = s.policy_a, b = s.policy_b), "Welch t", format!("{} + {}", c.a_first, c.b_first), welch(&c.period_effect));
    row("carry-over: mean over both policies, a-first vs b-first".into(), "Welch t", format!("{} + {}", c.a_first, c.b_first), welch(&c.carryover));
    out.push(table(
        n("crossover"),
        "The policies compared directly (paired over participants) and the counterbalancing checked (the 2 × 2 crossover's period and carry-over tests)",
        &["comparison", "test", "n", "mean difference", "t", "p", "df", "effect size", "effect size is", "undefined because"],
        rows,
    ));
    out.push(open_answers(&n("open_answers"), &s.open_answers));
    out.extend(demographics(&n, &s.demographics, false));
    out
}

/// The seed's figures beside study one's demographics (section 4.4 describes its 16).
const SEED_DEMOGRAPHICS: [(&str, &str); 6] = [
    ("age, years", "M = 28.8, SD = 5.56"),
    ("sex: female", "6 of 16"),
    ("sex: male", "10 of 16"),
    ("exercise < 3 h a week", "7 of 16 (\"less than three hours\")"),
    ("exercise >= 3 h a week", "9 of 16 (\"more than three hours\")"),
    ("< 3 h a week", "71 % (\"of those who exercise less than three hours a week\")"),
];

/// The demographics table, and with `seed` (study one) the seed's figures beside ours and the
/// Increased Engagement split.
fn demographics(n: &dyn Fn(&str) -> String, d: &Demographics, seed: bool) -> Vec<Table> {
    let seed_of = |what: &str| if seed { SEED_DEMOGRAPHICS.iter().find(|s| s.0 == what).map_or(Cell::Missing, |s| Cell::t(s.1)) } else { Cell::Missing };
    let share = |k: usize| if d.respondents == 0 { Cell::Missing } else { Cell::Share(k as f64 / d.respondents as f64) };
    let count_row = |what: &str, k: usize| {
        let mut r = vec![Cell::t(what), Cell::Int(d.respondents as i64), Cell::Int(k as i64), share(k)];
        r.extend(std::iter::repeat_n(Cell::Missing, 5));
        r.push(seed_of(what));
        r
    };
    let summary_row = |what: &str, o: &Outcome<crate::stats::Summary>| {
        let mut r = vec![Cell::t(what)];
        match &o.value {
            Some(x) => r.extend([Cell::Int(x.n as i64), Cell::Missing, Cell::Missing, Cell::Num(x.mean), Cell::opt(x.sd), Cell::Num(x.median), Cell::Num(x.min), Cell::Num(x.max)]),
            // `describe` fails only on no values: n = 0 says it.
            None => r.extend(std::iter::once(Cell::Int(0)).chain(std::iter::repeat_n(Cell::Missing, 7))),
        }
        r.push(seed_of(what));
        r
    };
    let mut rows = vec![{
        let mut r = vec![Cell::t("participants who answered"), Cell::Int(d.participants as i64), Cell::Int(d.respondents as i64)];
        r.push(if d.participants == 0 { Cell::Missing } else { Cell::Share(d.respondents as f64 / d.participants as f64) });
        r.extend(std::iter::repeat_n(Cell::Missing, 5));
        r.push(if seed { Cell::t("16") } else { Cell::Missing });
        r
    }];
    rows.push(summary_row("age, years", &d.age));
    for (v, k) in &d.sex {
        let label = crate::questionnaire::SEX_OPTIONS.iter().find(|o| o.0 == v).map_or(v.as_str(), |o| o.1);
        rows.push(count_row(&format!("sex: {}", label.to_lowercase()), *k));
    }
    rows.push(summary_row("weekly exercise, hours", &d.exercise_hours));
    rows.push(count_row("exercise < 3 h a week", d.exercise_below_split));
    rows.push(count_row("exercise >= 3 h a week", d.exercise_at_or_above_split));
    for (v, k) in &d.exercise_forms {
        let label = crate::questionnaire::EXERCISE_FORMS.iter().find(|o| o.0 == v).map_or("others", |o| o.1);
        rows.push(count_row(&format!("exercise form: {}", label.to_lowercase()), *k));
    }
    let mut out = vec![table(
        n("demographics"),
        "Participants (demographics questionnaire): counts and shares of those who answered; the split at three hours puts exactly 3 h with \"3 h or more\" (the seed: \"more than\" / \"less than three hours\")",
        &["measure", "n", "count", "share", "mean", "SD", "median", "min", "max", "seed"],
        rows,
    )];
    if let Some(ie) = &d.ie_by_exercise {
        let rows = ie
            .groups
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let mut r = vec![Cell::t(&g.group), Cell::Int(g.n as i64), Cell::Int(g.agree as i64), if g.n == 0 { Cell::Missing } else { Cell::Share(g.share_agree) }];
                match &g.ie.value {
                    Some(x) => r.extend([Cell::Num(x.mean), Cell::opt(x.sd), Cell::Num(x.median)]),
                    None => r.extend([Cell::Missing, Cell::Missing, Cell::Missing]),
                }
                // The test compares the first two groups; it sits on the "all" row.
                if i == 2 {
                    r.extend([Cell::Num(ie.fisher.odds_ratio), Cell::Num(ie.fisher.p)]);
                } else {
                    r.extend([Cell::Missing, Cell::Missing]);
                }
                r.push(seed_of(&g.group));
                r
            })
            .collect();
        out.push(table(
            n("ie_by_exercise"),
            "Increased Engagement (TAM item IE, end questionnaire) by weekly exercise: agree = 4 or 5; Fisher's exact test (two-sided) of agreeing against the group, odds ratio of < 3 h against >= 3 h",
            &["group", "n", "agree", "share agreeing", "mean IE", "SD", "median", "odds ratio", "p (Fisher's exact)", "seed"],
            rows,
        ));
    }
    out
}

/// The findings of the report's first screen.
pub fn findings(findings: &[super::findings::Finding]) -> Table {
    table(
        "findings".into(),
        "Findings: the seed's headline numbers (section 4.4, as printed) beside this study's",
        &["study", "finding", "seed", "this study"],
        findings.iter().map(|f| vec![Cell::t(&f.study), Cell::t(&f.finding), Cell::t(&f.seed), Cell::t(&f.this_study)]).collect(),
    )
}

/// The open-ended answers, one row each, by participant.
fn open_answers(name: &str, answers: &[OpenAnswer]) -> Table {
    table(
        name.to_owned(),
        "Open-ended answers, per participant (short question 1, each short question's reason with the choice it explains, the checklists' 'Others')",
        &["participant", "questionnaire", "section policy", "item", "choice", "answer"],
        answers
            .iter()
            .map(|a| {
                vec![
                    Cell::t(&a.participant),
                    Cell::t(&a.questionnaire),
                    a.section_policy.as_ref().map_or(Cell::Missing, Cell::t),
                    Cell::t(&a.item),
                    a.choice.as_ref().map_or(Cell::Missing, Cell::t),
                    Cell::t(&a.text),
                ]
            })
            .collect(),
    )
}
