//! The post-study report (issue 8): every analysis of the seed's two studies (sections 4.4.1
//! and 4.4.2), computed from the store or from an export, with the figures a paper needs.
//!
//! [`report`] reads the data ([`ReportInput::Db`] or [`ReportInput::Csv`], the same records
//! either way), decides what counts (see [`prepare`] for the missing-data rules, which the
//! report prints), runs the analyses of each study found ([`study_one`], [`study_two`]; a
//! study's kind comes from its protocol name, `study-one` / `study-two`, or else from its number
//! of policies) and writes into the output directory:
//!
//! - `report.html`: one self-contained page: first the findings (each of the seed's headline
//!   numbers beside this study's, [`findings`]), then the figures (inline SVG drawn with
//!   plotters), then each study's tables, then the missing-data rules and what they excluded;
//! - `summary.json`: every number of the report, in the analyses' structure (a statistic that
//!   is undefined for the data, as scipy's nan, is `null`; an infinite one is the string `"inf"`
//!   or `"-inf"`, [`json`]; a test that could not be run has `value: null` and
//!   `undefined: "why"`);
//! - `tables/*.csv`: each table of the report;
//! - `figures/<study>_<figure>.svg`: each figure as a standalone SVG file a paper can include
//!   (the same drawing the page inlines).
//!
//! Each stage is a line of the log (`tracing`) while it runs. [`report_bench`] times it.

pub mod bench;
pub mod data;
pub mod demographics;
pub mod features;
pub mod json;
pub mod figures;
pub mod findings;
pub mod html;
pub mod markup;
pub mod open_answers;
pub mod prepare;
pub mod study_one;
pub mod study_two;
pub mod tables;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

pub use bench::report_bench;
use prepare::StudyKind;
use tables::Table;

use crate::stats::StatsResult;

/// The smoothness measure used for feature 8.
pub const SMOOTHNESS: &str = "log dimensionless jerk (LDLJ, velocity-based): -ln(T^3 / v_peak^2 * integral of |jerk|^2 dt) over the game; higher is smoother";

/// Where the report reads from.
#[derive(Debug, Clone, PartialEq)]
pub enum ReportInput {
    /// A study store (SQLite).
    Db(PathBuf),
    /// A directory with an export's `games.csv`, `frames.csv`, `answers.csv`.
    Csv(PathBuf),
}

/// What [`report`] wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReportSummary {
    pub html: PathBuf,
    pub summary_json: PathBuf,
    pub tables: Vec<PathBuf>,
    /// The figures' SVG files.
    pub figures: Vec<PathBuf>,
    /// The studies reported, `name (kind)`.
    pub studies: Vec<String>,
    /// Entries of the exclusion list.
    pub exclusions: usize,
    pub games_counted: usize,
    pub frames_read: usize,
    /// Participants in the input, and how many of them were synthetic (testing mode).
    pub participants: usize,
    pub synthetic_participants: usize,
}

/// A report that could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The input could not be read.
    #[error("report input: {0}")]
    Input(String),
    /// The input holds no game.
    #[error("report input {0}: no games in it")]
    NoGames(String),
    /// An output file could not be written.
    #[error("report output {path}: {reason}")]
    Write { path: PathBuf, reason: String },
}

/// A statistic, or why it is not given.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome<T> {
    pub value: Option<T>,
    pub undefined: Option<String>,
}

impl<T> Outcome<T> {
    pub fn ok(value: T) -> Self {
        Outcome {
            value: Some(value),
            undefined: None,
        }
    }
    pub fn undefined(why: impl Into<String>) -> Self {
        Outcome {
            value: None,
            undefined: Some(why.into()),
        }
    }
}

pub(crate) fn outcome<T>(r: StatsResult<T>) -> Outcome<T> {
    match r {
        Ok(v) => Outcome::ok(v),
        Err(e) => Outcome::undefined(e.to_string()),
    }
}

/// One study's analyses, tables and figures (id, caption, SVG).
#[derive(Debug, Clone)]
pub enum StudyReport {
    One {
        summary: Box<study_one::StudyOne>,
        tables: Vec<Table>,
        figures: Vec<(String, String, String)>,
    },
    Two {
        summary: Box<study_two::StudyTwo>,
        tables: Vec<Table>,
        figures: Vec<(String, String, String)>,
    },
}

impl StudyReport {
    pub fn name(&self) -> &str {
        match self {
            StudyReport::One { summary, .. } => &summary.study,
            StudyReport::Two { summary, .. } => &summary.study,
        }
    }
    fn tables(&self) -> &[Table] {
        match self {
            StudyReport::One { tables, .. } | StudyReport::Two { tables, .. } => tables,
        }
    }
    fn figures(&self) -> &[(String, String, String)] {
        match self {
            StudyReport::One { figures, .. } | StudyReport::Two { figures, .. } => figures,
        }
    }
}

/// A study's name as it starts its tables' and figures' file names: anything but ASCII letters,
/// digits, `-` and `_` replaced by `_` (the name is the researcher's, from the store; a file
/// name made from it must stay in its folder).
pub fn file_stem(study: &str) -> String {
    study
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' })
        .collect()
}

/// The file name of a study's figure in `figures/`: `<study>_<figure id>.svg`.
pub fn figure_file_name(study: &str, id: &str) -> String {
    format!("{}_{id}.svg", file_stem(study))
}

/// The missing-data rules, as the report states them.
pub const RULES: &str = "A game counts if it was completed, not superseded by a replay, and has a score; aborted games (watchdog, crash) and games the experimenter had replayed are excluded from every analysis and the slot's replayed attempt is used. A participant who lacks a counted game in any slot of the study (e.g. left early) keeps their counted games in the per-game analyses (score summaries, one-way ANOVAs, regressions, heart rate, styles) and is excluded listwise from the analyses that need every condition (repeated-measures ANOVAs, rankings, paired t-tests). A game without any valid heart-rate sample is excluded from the heart-rate analyses; a game with some dropout samples keeps the peak of its valid samples. A session without a baseline is excluded from comparisons with that baseline. Frames without a bat (tracker dropouts) are skipped in the bat's features. Everything excluded or noted is listed below with the reason.";

/// The report's stages in the log (stderr; `tracing`, shown by `fencing report`).
struct Progress {
    start: Instant,
}

impl Progress {
    fn say(&mut self, what: &str) {
        tracing::info!(target: "fencing", "report [{:6.2} s] {what}", self.start.elapsed().as_secs_f64());
    }
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    std::fs::write(path, bytes).map_err(|e| ReportError::Write {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}

fn write_csv(path: &Path, t: &Table) -> Result<(), ReportError> {
    let err = |e: csv::Error| ReportError::Write {
        path: path.to_owned(),
        reason: e.to_string(),
    };
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record(&t.columns).map_err(err)?;
    for r in &t.rows {
        w.write_record(r.iter().map(tables::Cell::csv))
            .map_err(err)?;
    }
    w.flush().map_err(|e| ReportError::Write {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}

/// Make the report of `input` in `out_dir` (created if missing); see the module documentation.
pub fn report(input: ReportInput, out_dir: &Path) -> Result<ReportSummary, ReportError> {
    report_with(input, out_dir, true)
}

/// [`report`], with the progress line on or off.
pub fn report_with(
    input: ReportInput,
    out_dir: &Path,
    progress: bool,
) -> Result<ReportSummary, ReportError> {
    let mut p = Progress { start: Instant::now() };
    let mut say = |what: &str| {
        if progress {
            p.say(what);
        }
    };
    let (data, label) = match &input {
        ReportInput::Db(path) => (
            data::from_db(path, &mut say)?,
            format!("store {}", path.display()),
        ),
        ReportInput::Csv(dir) => (
            data::from_csv(dir, &mut say)?,
            format!("CSV export {}", dir.display()),
        ),
    };
    if data.games.is_empty() {
        return Err(ReportError::NoGames(label));
    }
    let participants: std::collections::BTreeSet<&str> = data.games.iter().map(|g| g.participant.as_str()).collect();
    let synthetic: std::collections::BTreeSet<&str> = data.games.iter().filter(|g| g.synthetic).map(|g| g.participant.as_str()).collect();
    let synthetic_counts = (synthetic.len(), participants.len());
    say("preparing");
    let prepared = prepare::prepare(&data);
    let mut exclusions = Vec::new();
    let mut studies = Vec::new();
    for study in &prepared {
        exclusions.extend(study.exclusions.iter().cloned());
        say(&format!(
            "analysing {} (features of {} games)",
            study.name,
            study.games.len()
        ));
        match study.kind {
            StudyKind::One => {
                let summary = study_one::analyse(study, &data, &mut exclusions);
                say(&format!("drawing {}", study.name));
                let mut figures = vec![
                    ("fig-4-5a".to_owned(), "Fig. 4.5 a: each participant's score variance against their maximum and mean score.".to_owned(), figures::spread(&summary.spread)),
                    ("fig-4-5b".to_owned(), "Fig. 4.5 b: adjectives chosen after a section, by the section's heart-rate level l.".to_owned(), figures::adjectives(&summary.heart_rate.groups)),
                    ("fig-4-5c".to_owned(), "Fig. 4.5 c: mean ± standard error of the score per game against each policy; red dashed: the best participant's mean.".to_owned(), figures::learning(&summary.scores)),
                ];
                if let Some(r) = &summary.style.robot.value {
                    figures.push(("fig-style".into(), "Each policy's robot-bat style (mean of its games) on the principal components.".into(), figures::style(r)));
                }
                if let Some(r) = &summary.rankings.value {
                    figures.push(("fig-4-6".into(), "Fig. 4.6: mean enjoyment and difficulty ranks (± standard error) per policy and per section.".into(), figures::rankings(&r.per_policy, &r.per_section)));
                }
                let tables = tables::study_one(&summary);
                studies.push(StudyReport::One {
                    summary: Box::new(summary),
                    tables,
                    figures,
                });
            }
            StudyKind::Two => {
                let summary = study_two::analyse(study, &data, &mut exclusions);
                let figures = vec![(
                    "fig-study-two-regression".to_owned(),
                    "Study two: score against the game's position, per policy, with the least-squares line.".to_owned(),
                    // The baseline (the heuristic) first, as in the findings and the seed.
                    figures::regression(&{
                        let mut scores = summary.scores.clone();
                        scores.sort_by_key(|p| (p.policy != summary.policy_a, p.policy.clone()));
                        scores
                    }),
                )];
                let tables = tables::study_two(&summary);
                studies.push(StudyReport::Two {
                    summary: Box::new(summary),
                    tables,
                    figures,
                });
            }
        }
    }

    say("writing");
    let tables_dir = out_dir.join("tables");
    std::fs::create_dir_all(&tables_dir).map_err(|e| ReportError::Write {
        path: tables_dir.clone(),
        reason: e.to_string(),
    })?;
    let exclusion_table = tables::exclusions(&exclusions);
    let findings = findings::findings(&studies);
    let findings_table = tables::findings(&findings);
    let mut table_paths = Vec::new();
    for t in [&findings_table, &exclusion_table].into_iter().chain(studies.iter().flat_map(|s| s.tables())) {
        let path = tables_dir.join(format!("{}.csv", t.name));
        write_csv(&path, t)?;
        table_paths.push(path);
    }
    let figures_dir = out_dir.join("figures");
    std::fs::create_dir_all(&figures_dir).map_err(|e| ReportError::Write {
        path: figures_dir.clone(),
        reason: e.to_string(),
    })?;
    let mut figure_paths = Vec::new();
    for s in &studies {
        for (id, _, svg) in s.figures() {
            let path = figures_dir.join(figure_file_name(s.name(), id));
            write(&path, format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{svg}\n").as_bytes())?;
            figure_paths.push(path);
        }
    }
    let html = html::page(&label, &studies, &findings_table, &exclusion_table, RULES, synthetic_counts);
    let html_path = out_dir.join("report.html");
    write(&html_path, html.as_bytes())?;

    let json_path = out_dir.join("summary.json");
    let json_error = |e: serde_json::Error| ReportError::Write { path: json_path.clone(), reason: e.to_string() };
    let json_studies: Vec<serde_json::Value> = studies
        .iter()
        .map(|s| match s {
            StudyReport::One { summary, .. } => json::to_value(summary).map(|a| serde_json::json!({"kind": "study_one", "analyses": a})),
            StudyReport::Two { summary, .. } => json::to_value(summary).map(|a| serde_json::json!({"kind": "study_two", "analyses": a})),
        })
        .collect::<Result<_, _>>()
        .map_err(json_error)?;
    let summary = serde_json::json!({
        "generator": "fencing-study report",
        "input": label,
        "missing_data_rules": RULES,
        "features": {
            "names": features::FEATURE_NAMES,
            "bat_mass_kg": features::BAT_MASS_KG,
            "smoothness": SMOOTHNESS,
            "trajectory": "centre of the bat (midpoint of its two ends), one sample per frame; person's bat for participants, robot's bat for policies",
        },
        "frames_read": data.frame_rows,
        "participants": synthetic_counts.1,
        "synthetic_participants": synthetic_counts.0,
        "synthetic_data": if synthetic_counts.0 > 0 { format!("{} of {} participants are synthetic (testing mode: the person model plays, the heart rate is simulated, the answers are modelled); their figures describe the simulation, not people", synthetic_counts.0, synthetic_counts.1) } else { "none: every participant is a person".to_owned() },
        "findings": findings,
        "exclusions": exclusions,
        "studies": json_studies,
        "tables": table_paths.iter().map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())).collect::<Vec<_>>(),
        "figures": figure_paths.iter().map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&summary).map_err(json_error)?;
    write(&json_path, text.as_bytes())?;
    say("done");
    Ok(ReportSummary {
        html: html_path,
        summary_json: json_path,
        tables: table_paths,
        figures: figure_paths,
        studies: prepared
            .iter()
            .map(|s| {
                format!(
                    "{} ({})",
                    s.name,
                    match s.kind {
                        StudyKind::One => "study one",
                        StudyKind::Two => "study two",
                    }
                )
            })
            .collect(),
        exclusions: exclusions.len(),
        games_counted: prepared.iter().map(|s| s.games.len()).sum(),
        frames_read: data.frame_rows,
        participants: synthetic_counts.1,
        synthetic_participants: synthetic_counts.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_study_name_cannot_take_a_file_out_of_its_folder() {
        assert_eq!(file_stem("study-one"), "study-one");
        assert_eq!(file_stem("../../etc/passwd"), "______etc_passwd");
        assert_eq!(figure_file_name("a b/c", "fig-4-5a"), "a_b_c_fig-4-5a.svg");
    }

    #[test]
    fn axis_labels_are_short_and_distinct() {
        let l = |v, lo, hi| figures::axis_label(v, lo, hi);
        assert_eq!(l(130_000.0, 60_000.0, 200_000.0), "130k");
        assert_eq!(l(1_240_000.0, 0.0, 2_000_000.0), "1.2M");
        // A narrow axis of large numbers keeps the digits that tell its labels apart.
        assert_eq!(l(-7650.0, -7900.0, -7550.0), "-7650");
        assert_eq!(l(-8250.0, -8450.0, -8200.0), "-8250");
        assert_eq!(l(0.2, 0.0, 1.0), "0.2");
        assert_eq!(l(0.0, -1.0, 1.0), "0.0");
        assert_eq!(l(-291.0, -400.0, 1000.0), "-291");
    }
}
