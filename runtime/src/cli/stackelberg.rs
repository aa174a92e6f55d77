//! `fencing stackelberg pretrain|train|evaluate|figures|export`: MADDPG and ST-MADDPG in the simulated game
//! (issue 18; the seed's section 5.6).

use std::path::PathBuf;

use clap::Subcommand;
use fencing_policies::Role;
use fencing_runtime::game_loop::setup::AttackerBody;
use fencing_runtime::stackelberg::{evaluate, export, figures, load_actors, pretrain, train, write_evaluation, Progress, RunConfig, PRETRAINING};

// The arguments of `fencing stackelberg`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: StackelbergCommand,
}

#[derive(Subcommand)]
enum StackelbergCommand {
    /// The seed's pre-training (5.6.2): two rounds of best responses, each agent learning alone
    /// in turn, each beginning with 10⁴ random ticks; one run folder per round under --out
    /// (resumes what --out holds). `train --from OUT/2-protector` co-evolves from the result.
    Pretrain {
        /// The run's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// `full` or `smoke` (small networks and batches, 500 random ticks: CI).
        #[arg(long, default_value = "full")]
        preset: String,
        /// Games per round (ours; the seed does not say).
        #[arg(long, default_value_t = 20)]
        games: u32,
        /// What the attacker moves: `bat` (its bat, as the synthetic players do) or `arm` (an
        /// arm like the robot's, mirrored across the target: the seed's 5.6).
        #[arg(long, value_enum, default_value = "bat")]
        attacker_body: AttackerBody,
        /// The critic's discount factor γ (MADDPG's published 0.95: a 0.2 s horizon at 100 Hz).
        #[arg(long, default_value_t = 0.95)]
        gamma: f64,
        /// The pre-training's folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Co-evolve a protector and an attacker by one configuration (resumes what --out holds).
    Train {
        /// normal, la0-50, la0-500, la0-1000, la1-50, la1-500 or la1-1000 (la0: the protector
        /// leads; la1: the attacker; the number is λ).
        #[arg(long, default_value = "normal")]
        configuration: String,
        /// The run's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// `full` (the experiment's numbers) or `smoke` (two games, small networks: CI).
        #[arg(long, default_value = "full")]
        preset: String,
        /// Games (default: the preset's); a later call with more games goes on.
        #[arg(long)]
        games: Option<u32>,
        /// Start from this run's networks (a pre-training's last round): the seed's co-evolution
        /// (no random phase, step size 8·10⁻⁵). Without it, fresh networks at 8·10⁻⁴.
        #[arg(long)]
        from: Option<PathBuf>,
        /// The run folder.
        #[arg(long)]
        out: PathBuf,
        /// What the attacker moves: `bat` or `arm` (see `pretrain`); a run started --from a
        /// pre-training must name the pre-training's.
        #[arg(long, value_enum, default_value = "bat")]
        attacker_body: AttackerBody,
        /// The critic's discount factor γ (MADDPG's published 0.95: a 0.2 s horizon at 100 Hz).
        #[arg(long, default_value_t = 0.95)]
        gamma: f64,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Play a run's attacker against a protector (the heuristic by default): score and strikes,
    /// printed and kept in the run folder (`evaluation-DEFENDER.json`, which `figures` reads).
    Evaluate {
        /// The run folder.
        #[arg(long)]
        run: PathBuf,
        /// The protector (a name `fencing simulate --defender` takes).
        #[arg(long, default_value = "heuristic")]
        defender: String,
        /// Games (the seed: 100).
        #[arg(long, default_value_t = 100)]
        games: u32,
        /// The games' seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// The experiment's figures (the seed's Fig. 5.3, the chapter's Fig. 4.1 a/b) and its table
    /// per configuration, from `train` run folders and the evaluations kept in them.
    Figures {
        /// Where to write them (SVG, table.md, table.json).
        #[arg(long)]
        out: PathBuf,
        /// The run folders.
        #[arg(required = true)]
        runs: Vec<PathBuf>,
    },
    /// Write a run's protector or attacker as an ONNX policy of the library's contract.
    Export {
        /// The run folder.
        #[arg(long)]
        run: PathBuf,
        /// `protector` (a defender policy) or `attacker`.
        #[arg(long)]
        role: String,
        /// The policy's name in its metadata.
        #[arg(long)]
        name: String,
        /// The ONNX file to write.
        #[arg(long)]
        out: PathBuf,
    },
}

pub fn run(args: Args) -> Result<(), String> {
    match args.command {
        StackelbergCommand::Pretrain { seed, preset, games, attacker_body, gamma, out } => {
            let smoke = match preset.as_str() {
                "full" => false,
                "smoke" => true,
                other => return Err(format!("--preset {other}: must be full or smoke")),
            };
            let bar = fencing_runtime::progress::Progress::new("pre-training", "games", u64::from(games) * PRETRAINING.len() as u64, fencing_runtime::progress::Display::for_command(false));
            let last = pretrain(seed, games, smoke, attacker_body, gamma, &super::default_settings()?, &out, |round, p| match p {
                Progress::Game { record: r, resumed } => {
                    bar.inc(1);
                    tracing::info!(target: "fencing", "round {round} game {:>3}{}: attacker {:>6}, strikes {:>3}, updates {:>6}", r.game, if resumed { " (on record)" } else { "" }, r.attacker_score, r.strikes, r.updates);
                }
            })?;
            bar.finish();
            println!("pre-trained pair: {}", last.display());
            Ok(())
        }
        StackelbergCommand::Train { configuration, seed, preset, games, from, out, attacker_body, gamma, json } => {
            let mut config = match (preset.as_str(), &from) {
                ("full", None) => RunConfig::full(&configuration, seed),
                ("smoke", None) => RunConfig::smoke(&configuration, seed),
                ("full", Some(from)) => RunConfig::coevolution(&configuration, seed, from),
                ("smoke", Some(from)) => RunConfig { games: 2, ..RunConfig::coevolution(&configuration, seed, from).smoke_sized() },
                (other, _) => return Err(format!("--preset {other}: must be full or smoke")),
            };
            if let Some(g) = games {
                config.games = g;
            }
            config.attacker_body = attacker_body;
            config.gamma = gamma;
            let bar = fencing_runtime::progress::Progress::new("stackelberg", "games", u64::from(config.games), fencing_runtime::progress::Display::for_command(json));
            let report = train(&config, &super::default_settings()?, &out, |p| match p {
                Progress::Game { record: r, resumed } => {
                    bar.inc(1);
                    let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.4}"));
                    let g = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.2e}"));
                    tracing::info!(target: "fencing", "game {:>4}{}: attacker {:>6}, strikes {:>3}, updates {:>6}, critic loss {}, J {}, steps {} / {}, correction {}, cg residual {}, {:.1} s",
                        r.game, if resumed { " (on record)" } else { "" }, r.attacker_score, r.strikes, r.updates, f(r.critic_loss), f(r.mean_q), g(r.protector_step_norm), g(r.attacker_step_norm), g(r.correction_norm), g(r.cg_residual), r.wall_s);
                }
            })?;
            bar.finish();
            if json {
                return super::print_json(&report);
            }
            println!("{}: {} games ({} now), {} ticks, {} updates", out.display(), report.games, report.played_now, report.steps, report.updates);
            Ok(())
        }
        StackelbergCommand::Evaluate { run, defender, games, seed } => {
            let (_, attacker, config) = load_actors(&run)?;
            let e = evaluate(&attacker, config.attacker_body, &super::default_settings()?, &defender, games, seed)?;
            write_evaluation(&run, &e)?;
            super::print_json(&e)
        }
        StackelbergCommand::Figures { out, runs } => {
            let w = figures::write(&runs, &out)?;
            print!("{}", figures::table_markdown(&w.rows));
            for f in &w.files {
                println!("wrote {}", f.display());
            }
            Ok(())
        }
        StackelbergCommand::Export { run, role, name, out } => {
            let (protector, attacker, config) = load_actors(&run)?;
            let (actor, role) = match role.as_str() {
                "protector" => (protector, Role::Defender),
                "attacker" => (attacker, Role::Attacker),
                other => return Err(format!("--role {other}: must be protector or attacker")),
            };
            let bytes = export(&actor, role, &name, &config, &run);
            std::fs::write(&out, bytes).map_err(|e| format!("{}: {e}", out.display()))?;
            println!("wrote {}", out.display());
            Ok(())
        }
    }
}
