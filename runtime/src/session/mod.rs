//! A study session (`fencing session`): one participant through one protocol, with the questionnaire page and the
//! experimenter's console served while it runs.
//!
//! - Testing mode (`--synthetic`): simulated games and heart rate on the simulated clock; the
//!   synthetic participant answers through the participant's HTTP API (as the page would), the
//!   session starts by itself. A whole session takes seconds.
//! - A real participant: games in real time against the tracker's service, answers on the
//!   participant's page (a tablet), the experimenter starts and steers the session on the
//!   console with the token printed at start. Heart rate: from a sensor bridge's iceoryx2
//!   service (`--heart-rate-service`; `fencing heart-rate` publishes a simulated one), or none.

pub mod player;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use fencing_policies::Library;
use fencing_study::heart_rate::NoSensor;
use fencing_study::participant::ParticipantId;
use fencing_study::protocol::Protocol;
use fencing_study::session::{self, SessionOptions, SessionReport, SyntheticParticipant};
use fencing_study::store::Store;
use fencing_study::web::client::answer_until_ended;
use fencing_study::web::WebConsole;

use crate::game_loop::setup::SimulationSettings;
use crate::session::player::{SimulatedGamePlayer, TrackedGamePlayer};

/// What to run.
#[derive(Debug, Clone)]
pub struct SessionRequest {
    /// The protocol.
    pub protocol: Protocol,
    /// The policy library its policies are named in.
    pub library: Library,
    /// The participant.
    pub participant: ParticipantId,
    /// Testing mode.
    pub synthetic: bool,
    /// The store.
    pub db: PathBuf,
    /// The session's seed.
    pub seed: Option<u64>,
    /// Where the page and the console listen.
    pub web: SocketAddr,
    /// The tracker's service (a real participant).
    pub tracker_service: String,
    /// Where the cues go (a real participant): `none`, `wav:PATH`, `device`.
    pub audio: String,
    /// The heart-rate sensor bridge's service (a real participant); `None`: no sensor.
    pub heart_rate_service: Option<String>,
    /// The simulated arm's identified parameters; `None`: the runtime's defaults.
    pub arm_params: Option<crate::controller::ArmParams>,
    /// Every game's rerun recording, and the live viewer (`--rrd-dir`, `--viewer`).
    pub recording: player::GameRecording,
}

/// How long the synthetic participant waits for a questionnaire before it gives up: longer than
/// any stretch of a synthetic session without one.
const SYNTHETIC_PATIENCE: Duration = Duration::from_secs(600);

/// Run the session; addresses go to stderr as soon as the server listens.
pub fn run(request: &SessionRequest) -> Result<SessionReport, String> {
    if let Some(dir) = request.db.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    }
    let mut store = Store::open(&request.db).map_err(|e| e.to_string())?;
    let library = request.library.clone();
    let mut settings = SimulationSettings::new(fencing_game::Arena::default(), fencing_game::Rules::default());
    settings.arm = request.arm_params;
    let protocol = &request.protocol;
    let participant = &request.participant;
    let opening = |live: &fencing_study::session::SessionLive| {
        live.update(|v| {
            v.participant = participant.to_string();
            v.protocol = protocol.name.clone();
            v.state = "opening".into();
        })
    };
    if request.synthetic {
        let seed = request.seed.unwrap_or_else(|| session::default_seed(participant, &protocol.name));
        let mut options = SessionOptions::synthetic(protocol, participant, request.seed, session::ScriptedCommands::autostart());
        opening(&options.live);
        // Who holds the bat comes from one synthetic participant (in the runner), the answers
        // from another drawn from the same seed (behind HTTP): the same person, two threads.
        let (console, respondent, commands) = WebConsole::start(request.web, options.live.clone(), Box::new(SyntheticParticipant::new(seed, &protocol.testing_strategies)), true).map_err(|e| e.to_string())?;
        announce(&console);
        options.respondent = Box::new(respondent);
        options.commands = Box::new(commands);
        let url = console.participant_url();
        let strategies = protocol.testing_strategies.clone();
        let aborter = console.aborter();
        let answering = std::thread::Builder::new()
            .name("synthetic-participant".into())
            .spawn(move || {
                let result = answer_until_ended(&url, SyntheticParticipant::new(seed, &strategies), SYNTHETIC_PATIENCE);
                // A participant that cannot go on must not leave the session waiting for it.
                if let Err(e) = &result {
                    aborter.abort(&format!("synthetic participant failed: {e}"));
                }
                result
            })
            .map_err(|e| format!("cannot start the synthetic participant: {e}"))?;
        let mut player = SimulatedGamePlayer::new(library, settings).with_live(options.live.clone()).with_recording(request.recording.clone());
        let result = session::run_session(protocol, participant, &mut store, &mut player, options);
        console.session_ended();
        let answered = answering.join().map_err(|_| "the synthetic participant panicked".to_owned())?;
        console.stop().map_err(|e| e.to_string())?;
        let report = result.map_err(|e| e.to_string())?;
        let answered = answered.map_err(|e| e.to_string())?;
        tracing::info!(target: "fencing", "synthetic participant: {} questionnaires answered over HTTP ({} requests)", answered.answered, answered.requests);
        Ok(report)
    } else {
        let audio: fencing_audio::SinkSpec = request.audio.parse().map_err(|e: fencing_audio::AudioError| format!("--audio {}: {e}", request.audio))?;
        let heart_rate: Box<dyn fencing_study::heart_rate::HeartRateSource> = match &request.heart_rate_service {
            Some(service) => Box::new(crate::topics::heart_rate::TopicHeartRate::open(service).map_err(|e| e.to_string())?),
            None => Box::new(NoSensor),
        };
        let hr_name = heart_rate.name().to_owned();
        let mut options = SessionOptions::person(heart_rate, Box::new(session::ScriptedCommands::autostart()));
        opening(&options.live);
        let (console, respondent, commands) = WebConsole::start(request.web, options.live.clone(), Box::new(session::Person), false).map_err(|e| e.to_string())?;
        announce(&console);
        tracing::info!(target: "fencing", "waiting for Start on the console; heart rate: {hr_name}");
        options.respondent = Box::new(respondent);
        options.commands = Box::new(commands);
        let mut player = TrackedGamePlayer::new(library, settings, request.tracker_service.clone(), 30.0, audio).with_live(options.live.clone()).with_recording(request.recording.clone());
        let result = session::run_session(protocol, participant, &mut store, &mut player, options);
        console.session_ended();
        console.stop().map_err(|e| e.to_string())?;
        result.map_err(|e| e.to_string())
    }
}

fn announce(console: &WebConsole) {
    tracing::info!(target: "fencing", "participant's page: {}", console.participant_url());
    tracing::info!(target: "fencing", "experimenter's console: {}", console.console_url());
    tracing::info!(target: "fencing", "console token: {}", console.token());
}
