//! `fencing report`: the study's statistics report from a store or an export.

use std::path::PathBuf;

use fencing_study::report::{report, ReportInput};

// The arguments of `fencing report`.
#[derive(clap::Args)]
pub struct Args {
    /// A SQLite store.
    #[arg(long, conflicts_with = "csv")]
    db: Option<PathBuf>,
    /// An export folder (games.csv, frames.csv, answers.csv …) instead of a store.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// The output folder.
    #[arg(long, default_value = "data/report")]
    out: PathBuf,
}

pub fn run(args: Args) -> Result<(), String> {
    let input = match (args.db, args.csv) {
        (_, Some(dir)) => ReportInput::Csv(dir),
        (Some(db), None) => ReportInput::Db(db),
        (None, None) => ReportInput::Db(PathBuf::from("data/fencing.sqlite")),
    };
    let summary = report(input, &args.out).map_err(|e| e.to_string())?;
    println!("report: {}\nnumbers: {}", summary.html.display(), summary.summary_json.display());
    if summary.synthetic_participants > 0 {
        println!("synthetic data: {} of {} participants are synthetic (testing mode)", summary.synthetic_participants, summary.participants);
    }
    Ok(())
}
