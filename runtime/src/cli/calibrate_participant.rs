//! `fencing calibrate-participant`: fit the synthetic participant's heart and answers to the
//! seed's published shares (Table 4.1, section 4.4.1).

use std::path::PathBuf;

use fencing_runtime::participant_calibration::{calibrate_participant, ParticipantCalibrationConfig};
use fencing_study::session::ParticipantPopulation;
use fencing_study::synthetic::calibration::ParticipantFigures;

// The arguments of `fencing calibrate-participant`.
#[derive(clap::Args)]
pub struct Args {
    /// The run folder (must not hold an earlier run's stores): the recorded synthetic studies
    /// (study-one-fit.sqlite, study-one-held-out.sqlite, study-two.sqlite: `fencing report`
    /// reads them), calibration.json and participant-population.toml.
    #[arg(long, default_value = "runs/calibrate-participant")]
    out: PathBuf,
    /// CMA-ES's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// `full` (64 fitted + 16 held-out study-one participants, 10 of study two, 150 generations)
    /// or `smoke` (2 + 1 + 1, 2 generations: what CI runs).
    #[arg(long, default_value = "full")]
    preset: String,
    /// Generations (default: the preset's). 0: no search, the figures of the --start population
    /// on the recorded studies alone.
    #[arg(long)]
    generations: Option<u32>,
    /// Participants of the held-out study one (default: the preset's, 16 for full).
    #[arg(long)]
    held_out: Option<u32>,
    /// Start from this population file (default: the prior, `ParticipantPopulation::default()`,
    /// which is where the shipped fit started: the default run reproduces it).
    #[arg(long)]
    start: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

/// One line of figures.
pub fn line(f: &ParticipantFigures) -> String {
    format!(
        "peaks > resting {:.1} %, > walking {:.1} %, >= 1.2x walking {:.1} %, highest +{:.0} %; sections low/medium/high/ultra {:.0}/{:.0}/{:.0}/{:.0} %; difficulty-enjoyment r {:.2}",
        100.0 * f.share_above_resting,
        100.0 * f.share_above_walking,
        100.0 * f.share_20pct_above_walking,
        100.0 * f.max_excess_over_walking,
        100.0 * f.group_shares[0],
        100.0 * f.group_shares[1],
        100.0 * f.group_shares[2],
        100.0 * f.group_shares[3],
        f.difficulty_enjoyment_r
    )
}

pub fn run(args: Args) -> Result<(), String> {
    let mut config = match args.preset.as_str() {
        "full" => ParticipantCalibrationConfig::full(args.seed),
        "smoke" => ParticipantCalibrationConfig::smoke(args.seed),
        other => return Err(format!("--preset {other}: must be full or smoke")),
    };
    if let Some(g) = args.generations {
        config.generations = g;
    }
    if let Some(n) = args.held_out {
        config.held_out_participants = n;
    }
    let start = match &args.start {
        Some(path) => ParticipantPopulation::load(path).map_err(|e| e.to_string())?,
        None => ParticipantPopulation::default(),
    };
    let settings = super::default_settings()?;
    let (report, fitted) = calibrate_participant(&config, &start, &settings, &args.out, &|m| tracing::info!(target: "fencing", "{m}"))?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    let report_path = args.out.join("calibration.json");
    std::fs::write(&report_path, json.clone() + "\n").map_err(|e| format!("{}: {e}", report_path.display()))?;
    let toml_path = args.out.join("participant-population.toml");
    let s = &report.study_two_intelligent_shares;
    let header = format!(
        "# The synthetic participant's population (heart and answers), fitted by\n#   fencing calibrate-participant --seed {} --preset {}\n# to Table 4.1 and section 4.4.1 of the seed on a recorded synthetic study one\n# (calibration.json beside it has every figure). Objective (sum of squared misses in tolerances):\n# start {:.1}, fitted {:.1} on the fitted participants; held out ({} participants): start {:.1}, fitted {:.1}.\n# Held out: {}\n# Prediction (not fitted), study two: {:.0} % call characterized-1 the more intelligent robot (seed: 70 %).\n",
        config.seed,
        args.preset,
        report.objectives[0],
        report.objectives[1],
        config.held_out_participants,
        report.objectives[2],
        report.objectives[3],
        line(&report.fitted_held_out),
        100.0 * s.rl
    );
    std::fs::write(&toml_path, header + &fitted.to_toml()).map_err(|e| format!("{}: {e}", toml_path.display()))?;
    if args.json {
        println!("{json}");
    } else {
        println!("seed:     {}", line(&report.seed_figures));
        println!("start:    {}", line(&report.start_held_out));
        println!("held out: {}", line(&report.fitted_held_out));
        for (name, miss) in &report.held_out_misses {
            println!("  miss {name}: {miss:.2}");
        }
        println!("prediction, study two: characterized-1 more intelligent {:.0} %, heuristic {:.0} %, equally {:.0} % of {} (seed: 70 % characterized-1)", 100.0 * s.rl, 100.0 * s.heuristic, 100.0 * s.equally, s.n);
        println!("wrote {} and {}", report_path.display(), toml_path.display());
    }
    Ok(())
}
