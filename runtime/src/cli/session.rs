//! `fencing session`: a participant through a study protocol (or a synthetic one, testing mode).

use std::path::{Path, PathBuf};

use fencing_runtime::session::SessionRequest;
use fencing_study::participant::ParticipantId;
use fencing_study::protocol::Protocol;
use fencing_study::report::{report_with, ReportInput};

/// The demo protocol, embedded so that `fencing session --synthetic` runs on a fresh machine.
const DEMO_PROTOCOL: &str = include_str!("../../../study/protocols/demo.toml");

// The arguments of `fencing session`.
#[derive(clap::Args)]
pub struct Args {
    /// The protocol TOML (default: the shipped demo protocol, built from the library's policies).
    #[arg(long)]
    protocol: Option<PathBuf>,
    /// A policy library folder (default: the shipped library): the protocol's policies are
    /// names in it (a policy trained in Python: `fencing.onnx.write_library`).
    #[arg(long)]
    library: Option<PathBuf>,
    /// The participant's pseudonymous id.
    #[arg(long, default_value = "P001")]
    participant: String,
    /// Testing mode: a synthetic participant, simulated games, simulated heart rate and clock.
    #[arg(long)]
    synthetic: bool,
    /// The SQLite store.
    #[arg(long, default_value = "data/fencing.sqlite")]
    db: PathBuf,
    /// The session's seed (default: derived from participant and protocol).
    #[arg(long)]
    seed: Option<u64>,
    /// Where the participant's page and the experimenter's console listen (default:
    /// 127.0.0.1:8080 with a participant, any free loopback port with --synthetic).
    #[arg(long)]
    web: Option<std::net::SocketAddr>,
    /// The tracker's service, `fencing/tracker/<name>` (a real participant's games).
    #[arg(long, default_value = fencing_tracking::DEFAULT_TRACKER_SERVICE)]
    tracker_service: String,
    /// Where the score cues go in a real participant's games: none, wav:PATH, device, or device:HOST (alsa, pulseaudio; built with --features sound-device).
    #[arg(long, default_value = "none")]
    audio: String,
    /// A real participant's heart rate: the sensor bridge's service, `fencing/heart_rate/<name>`
    /// (default: no sensor).
    #[arg(long)]
    heart_rate_service: Option<String>,
    /// The simulated arm's identified parameters (`fencing sysid fit`; default: the runtime's).
    #[arg(long)]
    arm_params: Option<PathBuf>,
    /// Print JSON instead of text.
    /// Record every game as a rerun file here (`practice-…` and `game-NNN-POLICY-seed-S.rrd`).
    #[arg(long)]
    rrd_dir: Option<PathBuf>,
    /// Stream every game to a rerun viewer as it is played, besides its file: the viewer's
    /// address (`rerun+http://HOST:PORT/proxy`, or `HOST:PORT`; with no value the local
    /// viewer's, started with `rerun`). A viewer that is not there or goes away is reported and
    /// the session goes on.
    #[arg(long, num_args = 0..=1, default_missing_value = fencing_runtime::viewer::DEFAULT_VIEWER_URL, value_name = "ADDR", requires = "rrd_dir")]
    viewer: Option<String>,
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<(), String> {
    let Args { protocol, library, participant, synthetic, db, seed, web, tracker_service, audio, heart_rate_service, arm_params, rrd_dir, viewer, json } = args;
    let viewer = viewer.as_deref().map(fencing_runtime::viewer::Viewer::connect).transpose()?.map(std::sync::Arc::new);
    if let Some(dir) = &rrd_dir {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    }
    let library = super::library(library)?;
    let known = library.names(fencing_policies::Role::Defender);
    let protocol = match protocol {
        Some(path) => Protocol::load(&path, &known).map_err(|e| e.to_string())?,
        None => Protocol::parse(DEMO_PROTOCOL, Path::new("study/protocols/demo.toml"), &known).map_err(|e| e.to_string())?,
    };
    let participant = ParticipantId::parse(&participant).map_err(|e| e.to_string())?;
    let web = web.unwrap_or_else(|| if synthetic { ([127, 0, 0, 1], 0).into() } else { ([127, 0, 0, 1], 8080).into() });
    let arm_params = arm_params.as_deref().map(fencing_runtime::sysid::ArmParams::load).transpose()?;
    let recording = fencing_runtime::session::player::GameRecording { dir: rrd_dir, viewer: viewer.clone() };
    let request = SessionRequest { protocol, library, participant, synthetic, db, seed, web, tracker_service, audio, heart_rate_service, arm_params, recording };
    let report = fencing_runtime::session::run(&request);
    drop(request);
    super::close_viewer(viewer);
    let report = report?;
    if json {
        super::print_json(&report)?;
    } else {
        println!(
            "session {} of participant {} ({}): {:?}, {} games completed, seed {}",
            report.session_id, report.participant, report.protocol, report.status, report.games_completed, report.seed
        );
        println!("data: {}", report.db_path.display());
    }
    let out = report.db_path.parent().unwrap_or(Path::new(".")).join("report");
    match report_with(ReportInput::Db(report.db_path.clone()), &out, false) {
        Ok(r) => tracing::info!(target: "fencing", "report: {}", r.html.display()),
        Err(e) => tracing::error!(target: "fencing", "report not written: {e}"),
    }
    Ok(())
}
