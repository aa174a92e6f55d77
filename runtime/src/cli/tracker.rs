//! `fencing tracker`: publish (or record) a simulated tracker stream of a synthetic player's bat.

use std::path::PathBuf;

use fencing_runtime::topics::tracker::{run_tracker, TrackerClock, TrackerOptions};

// The arguments of `fencing tracker`.
#[derive(clap::Args)]
pub struct Args {
    /// The synthetic player: a strategy (stab, slash, feint, evasive, idle, random) or `person`
    /// (the person model, drawn from the shipped population by --seed).
    #[arg(long, default_value = "stab")]
    strategy: fencing_policies::attackers::SyntheticAttacker,
    /// Seed of the player and the tracker.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Seconds to stream (default: until SIGINT / SIGTERM).
    #[arg(long)]
    duration: Option<f64>,
    /// Samples per second.
    #[arg(long, default_value_t = 250.0)]
    rate_hz: f64,
    /// The iceoryx2 service, `fencing/tracker/<name>`.
    #[arg(long, default_value = fencing_tracking::DEFAULT_TRACKER_SERVICE)]
    service: String,
    /// Also write every sample to this CSV (the input of `fencing track`).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Run as fast as possible, stamped from 1 s, publishing nothing (needs --record).
    #[arg(long)]
    simulated_clock: bool,
    /// Latency measurement only: stamp each sample with the time it is sent.
    #[arg(long, hide = true)]
    stamp_at_send: bool,
}

pub fn run(args: Args) -> Result<(), String> {
    let Args { strategy, seed, duration, rate_hz, service, record, simulated_clock, stamp_at_send } = args;
    if simulated_clock && record.is_none() {
        return Err("tracker: --simulated-clock publishes nothing; give --record PATH".into());
    }
    let options = TrackerOptions {
        strategy,
        seed,
        duration_s: duration,
        rate_hz,
        service: (!simulated_clock).then_some(service),
        record,
        clock: if simulated_clock { TrackerClock::Simulated } else { TrackerClock::Real },
        stamp_at_send,
    };
    let report = run_tracker(&options, |name| {
        if simulated_clock {
            tracing::info!(target: "fencing", "fencing tracker: recording {rate_hz} Hz on the simulated clock ({})", strategy.name());
        } else {
            tracing::info!(target: "fencing", "fencing tracker: publishing on {name} at {rate_hz} Hz ({})", strategy.name());
        }
    })
    .map_err(|e| e.to_string())?;
    println!("{}", serde_json::to_string(&report).map_err(|e| e.to_string())?);
    Ok(())
}
