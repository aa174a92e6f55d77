//! `fencing heart-rate`: publish simulated heart-rate notifications, or forward a real strap's.

use fencing_runtime::topics::heart_rate::publish_simulated;

// The arguments of `fencing heart-rate`.
#[derive(clap::Args)]
pub struct Args {
    /// The service, `fencing/heart_rate/<name>`.
    #[arg(long, default_value = fencing_tracking::DEFAULT_HEART_RATE_SERVICE)]
    service: String,
    /// Seed of the simulated participant.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Notifications per second (a strap sends about 1).
    #[arg(long, default_value_t = 1.0)]
    rate_hz: f64,
    /// Seconds of sensor time to publish (default: until SIGINT / SIGTERM).
    #[arg(long)]
    duration: Option<f64>,
    /// Forward a real chest strap over Bluetooth LE instead (built with `--features ble`).
    #[arg(long)]
    ble: bool,
    /// With --ble: the strap whose advertised name contains this.
    #[arg(long)]
    device: Option<String>,
    /// With --ble: seconds to scan for the strap.
    #[arg(long, default_value_t = 10.0)]
    scan_s: f64,
}

pub fn run(args: Args) -> Result<(), String> {
    let Args { service, seed, rate_hz, duration, ble, device, scan_s } = args;
    if ble {
        #[cfg(feature = "ble")]
        {
            let report = fencing_runtime::topics::heart_rate_ble::bridge(&service, device.as_deref(), scan_s)?;
            tracing::info!(target: "fencing", "{service}: {} notifications forwarded from `{}`, {} too long", report.forwarded, report.device, report.too_long);
            return Ok(());
        }
        #[cfg(not(feature = "ble"))]
        {
            let _ = (device, scan_s);
            return Err("--ble: this fencing was built without the `ble` feature (cargo build --release --features fencing-runtime/ble; needs libdbus-1-dev)".into());
        }
    }
    let report = publish_simulated(&service, seed, rate_hz, duration)?;
    tracing::info!(target: "fencing", "{service}: {} notifications sent, {} without skin contact", report.sent, report.without_contact);
    Ok(())
}
