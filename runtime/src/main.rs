//! `fencing`: the command line. A thin layer over the runtime's library: each verb lives in
//! `cli/` (its arguments and a `run` that parses, calls the library and prints); this file
//! names the verbs and dispatches.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;

#[global_allocator]
static ALLOCATOR: fencing_runtime::alloc_count::CountingAllocator = fencing_runtime::alloc_count::CountingAllocator;

#[derive(Parser)]
#[command(name = "fencing", version, about = "Fencing: a realtime runtime for a competitive human-robot game")]
struct Cli {
    /// More log on stderr: -v debug, -vv trace (`RUST_LOG` overrides, e.g.
    /// `RUST_LOG=fencing_study=debug`).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Publish simulated heart-rate notifications (0x2A37 bytes) on an iceoryx2 service, as a
    /// sensor bridge would (rehearsals, tests).
    HeartRate(cli::heart_rate::Args),
    /// Publish a simulated tracker stream (a synthetic player's bat) on an iceoryx2 service.
    Tracker(cli::tracker::Args),
    /// Filter (or smooth) a recorded tracker stream offline.
    Track(cli::track::Args),
    /// Re-score a recorded game (CSV of per-tick bat end positions) under given rules.
    Rescore(cli::rescore::Args),
    /// Simulate games of a defender against a synthetic attacker (simulated clock, seeded).
    Simulate(cli::simulate::Args),
    /// Run a participant through a study protocol (testing mode: a synthetic participant).
    Session(cli::session::Args),
    /// Write the study's statistics report (report.html, summary.json, tables as CSV).
    Report(cli::report::Args),
    /// Export a store as long-format CSV (games, frames, heart rate, answers).
    Export(cli::export::Args),
    /// Play in real time against tracker samples on an iceoryx2 service (the robot simulated).
    Play(cli::play::Args),
    /// Measure: robot, game loop, ONNX inference, tracking, audio (JSON figures).
    Bench(cli::bench::Args),
    /// Train the policy library: the seed's two-phase co-evolution (Algorithm 3) with PPO, the
    /// style tournament and selection, ONNX export, and the evaluation against the synthetic
    /// attackers. Resumes an interrupted run in the same --out.
    Train(cli::train::Args),
    /// Inspect policies: validate an ONNX file, or list the policy library.
    Policy(cli::policy::Args),
    /// Fit the person model's population to the seed's study two against the heuristic
    /// (CMA-ES; resumes an interrupted run in the same --out).
    CalibratePerson(cli::calibrate_person::Args),
    /// Fit the synthetic participant's heart and answers to the seed's published shares
    /// (Table 4.1, section 4.4.1) on a recorded synthetic study one (CMA-ES).
    CalibrateParticipant(cli::calibrate_participant::Args),
    /// System identification of the arm and its controller (seed 4.3.4): excitation sequences,
    /// recordings, and the CMA-ES fit of the plant's parameters and the controller's gains.
    Sysid(cli::sysid::Args),
    /// MADDPG and ST-MADDPG in the simulated game (seed 5.6): train a configuration, evaluate its
    /// attacker against the heuristic, export either agent as an ONNX policy.
    Stackelberg(cli::stackelberg::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    fencing_runtime::progress::init_logging(cli.verbose);
    let result = match cli.command {
        Command::HeartRate(args) => cli::heart_rate::run(args),
        Command::Tracker(args) => cli::tracker::run(args),
        Command::Track(args) => cli::track::run(args),
        Command::Rescore(args) => cli::rescore::run(args),
        Command::Simulate(args) => cli::simulate::run(args),
        Command::CalibratePerson(args) => cli::calibrate_person::run(args),
        Command::CalibrateParticipant(args) => cli::calibrate_participant::run(args),
        Command::Session(args) => cli::session::run(args),
        Command::Report(args) => cli::report::run(args),
        Command::Export(args) => cli::export::run(args),
        Command::Play(args) => cli::play::run(args),
        Command::Bench(args) => cli::bench::run(args),
        Command::Train(args) => cli::train::run(args),
        Command::Policy(args) => cli::policy::run(args),
        Command::Sysid(args) => cli::sysid::run(args),
        Command::Stackelberg(args) => cli::stackelberg::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("fencing: {message}");
            ExitCode::FAILURE
        }
    }
}
