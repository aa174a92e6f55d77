//! `fencing train`: train the policy library (co-evolution, style tournament, export, evaluation).

use std::path::PathBuf;

use fencing_runtime::train::{summary_text, train, TrainConfig, TrainRequest};

// The arguments of `fencing train`.
#[derive(clap::Args)]
pub struct Args {
    /// The run directory (checkpoints, log, figures, library/).
    #[arg(long, default_value = "data/train")]
    out: PathBuf,
    /// `full` (the pipeline) or `smoke` (every stage, tiny sizes, 1 s rounds).
    #[arg(long, default_value = "full")]
    preset: String,
    /// The run's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Games per PPO update.
    #[arg(long)]
    games_per_update: Option<u32>,
    /// N_mu = N_nu: updates of each agent per phase-one iteration.
    #[arg(long)]
    phase_one_updates: Option<u32>,
    /// Independent phase-two runs.
    #[arg(long)]
    phase_two_runs: Option<u32>,
    /// Iterations of each phase-two run.
    #[arg(long)]
    phase_two_iterations: Option<u32>,
    /// Updates of each agent per phase-two iteration.
    #[arg(long)]
    phase_two_updates: Option<u32>,
    /// Tournament games per defender-attacker pair.
    #[arg(long)]
    tournament_games: Option<u32>,
    /// Evaluation games per defender and synthetic attacker.
    #[arg(long)]
    evaluation_games: Option<u32>,
    /// Round length, s.
    #[arg(long)]
    round_s: Option<f64>,
    /// The arm's identified parameters the games are played with (`fencing sysid fit`;
    /// default: the runtime's).
    #[arg(long)]
    arm_params: Option<PathBuf>,
    /// Game threads (default: the machine's cores).
    #[arg(long)]
    workers: Option<usize>,
    /// No progress line.
    #[arg(long)]
    quiet: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<(), String> {
    let Args { out, preset, seed, games_per_update, phase_one_updates, phase_two_runs, phase_two_iterations, phase_two_updates, tournament_games, evaluation_games, round_s, arm_params, workers, quiet, json } = args;
    let mut config = match preset.as_str() {
        "full" => TrainConfig::full(seed),
        "smoke" => TrainConfig::smoke(seed),
        other => return Err(format!("--preset `{other}`: expected `full` or `smoke`")),
    };
    config.games_per_update = games_per_update.unwrap_or(config.games_per_update);
    config.phase_one_updates = phase_one_updates.unwrap_or(config.phase_one_updates);
    config.phase_two_runs = phase_two_runs.unwrap_or(config.phase_two_runs);
    config.phase_two_iterations = phase_two_iterations.unwrap_or(config.phase_two_iterations);
    config.phase_two_updates = phase_two_updates.unwrap_or(config.phase_two_updates);
    config.tournament_games = tournament_games.unwrap_or(config.tournament_games);
    config.evaluation_games = evaluation_games.unwrap_or(config.evaluation_games);
    if let Some(r) = round_s {
        if !(r.is_finite() && r > 0.0) {
            return Err(format!("--round-s {r}: expected a positive number of seconds"));
        }
        config.round_s = r;
    }
    config.arm_params = arm_params.as_deref().map(fencing_runtime::sysid::ArmParams::load).transpose()?;
    let workers = workers.unwrap_or_else(fencing_runtime::train::rollout::workers).max(1);
    let summary = train(&TrainRequest { config, out: out.clone(), workers, quiet })?;
    if json {
        super::print_json(&summary)
    } else {
        println!("{}", summary_text(&summary, &out));
        Ok(())
    }
}
