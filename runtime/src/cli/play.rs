//! `fencing play`: one game in real time against tracker samples on an iceoryx2 service.

use std::path::PathBuf;

use fencing_runtime::play::{play_realtime, PlayRequest};

// The arguments of `fencing play`.
#[derive(clap::Args)]
pub struct Args {
    /// The defender's library name.
    #[arg(long, default_value = "heuristic")]
    defender: String,
    /// The tracker's service, `fencing/tracker/<name>`.
    #[arg(long, default_value = fencing_tracking::DEFAULT_TRACKER_SERVICE)]
    service: String,
    /// How long to play, seconds (the round is stretched to it).
    #[arg(long, default_value_t = 20.0)]
    duration: f64,
    /// Seconds to wait for the first tracker sample.
    #[arg(long, default_value_t = 10.0)]
    wait_for_tracker: f64,
    /// The defender's seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Where the score cues go: none, wav:PATH, or device, or device:HOST for one of cpal's hosts (alsa, pulseaudio); built with --features sound-device.
    #[arg(long, default_value = "none")]
    audio: String,
    /// Write the game's rerun recording to this .rrd file (open with `rerun FILE`).
    #[arg(long)]
    rrd: Option<PathBuf>,
    /// Stream the game to a rerun viewer as it is played, besides the file: the viewer's
    /// address (`rerun+http://HOST:PORT/proxy`, or `HOST:PORT`; with no value the local
    /// viewer's, started with `rerun`). A viewer that is not there or goes away is reported and
    /// the game goes on.
    #[arg(long, num_args = 0..=1, default_missing_value = fencing_runtime::viewer::DEFAULT_VIEWER_URL, value_name = "ADDR", requires = "rrd")]
    viewer: Option<String>,
}

pub fn run(args: Args) -> Result<(), String> {
    let Args { defender, service, duration, wait_for_tracker, seed, audio, rrd, viewer } = args;
    let viewer = viewer.as_deref().map(fencing_runtime::viewer::Viewer::connect).transpose()?.map(std::sync::Arc::new);
    let request = PlayRequest {
        arena: fencing_game::Arena::default(),
        rules: fencing_game::Rules::default(),
        defender,
        service,
        duration_s: duration,
        wait_for_tracker_s: wait_for_tracker,
        seed,
        audio,
        rrd,
        viewer: viewer.clone(),
    };
    let report = play_realtime(&request);
    drop(request);
    super::close_viewer(viewer);
    let report = report?;
    super::print_json(&report)?;
    // The summary is printed either way; a recording that failed fails the command.
    match report.recording.as_ref().and_then(|r| r.error.clone()) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
