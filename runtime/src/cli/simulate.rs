//! `fencing simulate`: seeded simulated games of a defender against a synthetic attacker.

use std::path::PathBuf;

use fencing_policies::attackers::PersonPopulation;
use fencing_runtime::config;
use fencing_runtime::game_loop::setup::SimulationSettings;
use fencing_runtime::robot::{ContactModel, PlantKind};
use fencing_runtime::progress::{Display, Progress};
use fencing_runtime::simulate::{simulate, SimulateRequest};

// The arguments of `fencing simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// The defender's library name.
    #[arg(long, default_value = "heuristic")]
    defender: String,
    /// The attacker's library name (person, stab, slash, feint, evasive, idle, random).
    #[arg(long, default_value = "stab")]
    attacker: String,
    /// How many games.
    #[arg(long, default_value_t = 1)]
    games: u32,
    /// The run's seed (every game's seeds derive from it).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Arena TOML (default: the built-in arena).
    #[arg(long)]
    arena: Option<PathBuf>,
    /// Rules TOML (default: the seed's rules).
    #[arg(long)]
    rules: Option<PathBuf>,
    /// A policy library folder (default: the shipped library).
    #[arg(long)]
    library: Option<PathBuf>,
    /// The arm's speed scale (1 = full speed; the study's practice games use 0.5).
    #[arg(long, default_value_t = 1.0)]
    speed_scale: f64,
    /// Write every game's cue track (440 Hz score, 300 Hz penalty) as game-NNN.wav here.
    #[arg(long)]
    wav_dir: Option<PathBuf>,
    /// Write every game's rerun recording as game-NNN-seed-S.rrd here (open with `rerun FILE`).
    #[arg(long)]
    rrd_dir: Option<PathBuf>,
    /// The plant that simulates the arm: `chain` (the fast fixed-chain dynamics) or `rapier`
    /// (rapier's multibody, the reference).
    #[arg(long, value_enum, default_value_t = PlantKind::Chain)]
    plant: PlantKind,
    /// Draw the `person` attacker from this population file (TOML, the fields of
    /// `PersonPopulation`; default: the calibrated population shipped in
    /// policies/library/person-population.toml).
    #[arg(long)]
    person_population: Option<PathBuf>,
    /// Let the bats pass through each other in the plant (they only score touches), as the
    /// simulation did before the bats collided.
    #[arg(long)]
    no_bat_contact: bool,
    /// The arm's identified parameters (`fencing sysid fit`; default: the runtime's).
    #[arg(long)]
    arm_params: Option<PathBuf>,
    /// What the attacker's actions move: `bat` (its bat, as every synthetic player and a
    /// person's hand) or `arm` (an arm like the robot's, mirrored across the target, under the
    /// robot's controller and limits: the two arms of the seed's section 5.6).
    #[arg(long, value_enum, default_value = "bat")]
    attacker_body: fencing_runtime::game_loop::setup::AttackerBody,
    /// Stream every game (one recording per game, in order) to a rerun viewer as it is played, besides the file: the viewer's
    /// address (`rerun+http://HOST:PORT/proxy`, or `HOST:PORT`; with no value the local
    /// viewer's, started with `rerun`). A viewer that is not there or goes away is reported and
    /// the game goes on.
    #[arg(long, num_args = 0..=1, default_missing_value = fencing_runtime::viewer::DEFAULT_VIEWER_URL, value_name = "ADDR", requires = "rrd_dir")]
    viewer: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<(), String> {
    let Args { defender, attacker, games, seed, arena, rules, library, speed_scale, wav_dir, rrd_dir, plant, person_population, no_bat_contact, arm_params, attacker_body, viewer, json } = args;
    let viewer = viewer.as_deref().map(fencing_runtime::viewer::Viewer::connect).transpose()?.map(std::sync::Arc::new);
    for dir in wav_dir.iter().chain(rrd_dir.iter()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    }
    let arena = config::load_arena(arena.as_deref()).map_err(|e| e.to_string())?;
    let rules = config::load_rules(rules.as_deref()).map_err(|e| e.to_string())?;
    let mut library = super::library(library)?;
    if let Some(path) = person_population {
        library = library.with_person_population(PersonPopulation::load(&path).map_err(|e| e.to_string())?);
    }
    if !(speed_scale.is_finite() && speed_scale > 0.0 && speed_scale <= 1.0) {
        return Err(format!("--speed-scale {speed_scale}: must be in (0, 1]"));
    }
    let mut settings = SimulationSettings::new(arena, rules);
    settings.speed_scale = speed_scale;
    settings.plant = plant;
    settings.attacker_body = attacker_body;
    settings.arm = arm_params.as_deref().map(fencing_runtime::sysid::ArmParams::load).transpose()?;
    if no_bat_contact {
        settings.bat_contact = ContactModel::NONE;
    }
    let request = SimulateRequest { defender, attacker, games, seed, settings, wav_dir, rrd_dir, viewer: viewer.clone() };
    let progress = Progress::new("simulate", "games", u64::from(games), Display::for_command(json));
    progress.stage(&format!("{} vs {}", request.defender, request.attacker));
    let report = simulate(&request, &library, |_, _| progress.inc(1));
    progress.finish();
    drop(request);
    super::close_viewer(viewer);
    let report = report.map_err(|e| e.to_string())?;
    if json {
        return super::print_json(&report);
    }
    for (g, s) in report.games.iter().enumerate() {
        println!(
            "game {g:>3}: score {:>5} (truth {:>5}), agreement {:.3}, interventions {}{}",
            s.score.total,
            s.true_score.map_or(0, |t| t.total),
            s.truth_agreement.unwrap_or(f64::NAN),
            s.interventions.total(),
            s.aborted.as_deref().map_or(String::new(), |r| format!(", aborted: {r}"))
        );
    }
    println!("{} vs {}: mean {:.1} ± {:.1} (sd) over {} games", report.defender, report.attacker, report.mean_score, report.sd_score, report.games.len());
    for r in report.recordings.iter().flatten() {
        println!("{}: {} records written, {} dropped", r.path.display(), r.written, r.dropped);
    }
    Ok(())
}
