//! `fencing calibrate-person`: fit the person model's population to the seed's study two.

use std::path::PathBuf;

use fencing_runtime::calibration::{calibrate, CalibrationConfig, CalibrationReport, Progress, StudyStats};

// The arguments of `fencing calibrate-person`.
#[derive(clap::Args)]
pub struct Args {
    /// The run folder: its record (config.json, evaluations.jsonl) and results
    /// (calibration.json, person-population.toml). A rerun in the same folder resumes.
    #[arg(long, default_value = "runs/calibrate-person")]
    out: PathBuf,
    /// The fit's seed (CMA-ES and the fitted study's persons; the held-out study uses seed + 1).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// `full` (10 persons × 10 games, 14 generations of 11) or `smoke` (2 × 2, one generation
    /// of 3: what CI runs).
    #[arg(long, default_value = "full")]
    preset: String,
    /// Generations (default: the preset's). 0: no search, the studies of the --start population
    /// alone (a synthetic study two, its held-out twin and the prediction).
    #[arg(long)]
    generations: Option<u32>,
    /// The arm's speed scale in the studies (1 = full speed, as the seed's studies played).
    #[arg(long, default_value_t = 1.0)]
    speed_scale: f64,
    /// The defender the studies are played against (fitted against, and its held-out twin):
    /// `heuristic` (the seed's words), or `heuristic-as-printed` (the seed's printed formula).
    #[arg(long, default_value = "heuristic")]
    defender: String,
    /// Persons per study (default: the preset's, 10 as in study two). More persons make the
    /// held-out figures less noisy (a study of 10 × 10 is what the seed had).
    #[arg(long)]
    persons: Option<u32>,
    /// Start from this population file (default: the shipped population).
    #[arg(long)]
    start: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

fn line(what: &str, s: &StudyStats) -> String {
    format!("{what}: mean {:.1}, max {:.0}, min {:.0}, slope {:.1} r {:.2}, variance–max r {:.2}", s.mean, s.max, s.min, s.slope, s.r, s.variance_max_r)
}

pub fn run(args: Args) -> Result<(), String> {
    let mut config = match args.preset.as_str() {
        "full" => CalibrationConfig::full(args.seed),
        "smoke" => CalibrationConfig::smoke(args.seed),
        other => return Err(format!("--preset {other}: must be full or smoke")),
    };
    if let Some(g) = args.generations {
        config.generations = g;
    }
    config.speed_scale = args.speed_scale;
    config.defender = args.defender.clone();
    if let Some(n) = args.persons {
        config.persons = n;
    }
    let settings = super::default_settings()?;
    let mut library = super::library(None)?;
    if let Some(path) = &args.start {
        library = library.with_person_population(fencing_policies::attackers::PersonPopulation::load(path).map_err(|e| e.to_string())?);
    }
    let report: CalibrationReport = calibrate(&config, &library, &settings, &args.out, |p| match p {
        Progress::Evaluated { evaluation: e, resumed, best } => tracing::info!(target: "fencing", 
            "generation {:>2} candidate {:>3}{}: objective {:>7.3} (best {:>7.3}); {}",
            e.generation,
            e.index,
            if resumed { " (on record)" } else { "" },
            e.objective,
            best,
            line("study", &e.stats)
        ),
        Progress::Study { what, stats } => tracing::info!(target: "fencing", "{}", line(what, stats)),
    })?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    let report_path = args.out.join("calibration.json");
    std::fs::write(&report_path, json.clone() + "\n").map_err(|e| format!("{}: {e}", report_path.display()))?;
    let toml_path = args.out.join("person-population.toml");
    let header = format!(
        "# The person model's population, fitted by `fencing calibrate-person --seed {} --preset {} --defender {}` to the\n# seed's study two against the heuristic (calibration.json beside it has the figures).\n# Held out ({} persons x {} games, seed {}): {}\n",
        config.seed,
        args.preset,
        config.defender,
        config.persons,
        config.games,
        config.validation_seed,
        line("", &report.validation).trim_start_matches(": ")
    );
    std::fs::write(&toml_path, header + &report.population.to_toml()).map_err(|e| format!("{}: {e}", toml_path.display()))?;
    if args.json {
        println!("{json}");
    } else {
        println!("{}", line("fitted (fit seed)", &report.best.stats));
        println!("{}", line("held out", &report.validation));
        println!("held out within issue 15's bands: {}", report.validation_within_bands);
        println!("{}", line(&format!("prediction against {}", config.predict_against), &report.prediction));
        println!("wrote {} and {}", report_path.display(), toml_path.display());
    }
    Ok(())
}
