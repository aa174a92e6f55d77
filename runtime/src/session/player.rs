//! The study's [`GamePlayer`], implemented with the game loop: how `fencing session` plays the
//! games a protocol asks for.
//!
//! In testing mode the games are simulated (simulated clock, a synthetic player behind the
//! simulated tracker). A synthetic player is kept from game to game of a session, so that it
//! tires and learns across the session as a person would; a new strategy starts fresh.
//!
//! With a real participant ([`TrackedGamePlayer`]) the games are played in real time against
//! the tracker's iceoryx2 service (the tracker bridge, or `fencing tracker` in rehearsal), the
//! cues go to the chosen sink, and the robot is the simulated arm until a hardware driver is
//! wired in.
//!
//! Both write every tick's figures to the session's live gauges (atomic stores, nothing that
//! allocates or waits), which the experimenter's console shows.

use std::collections::HashMap;
use std::sync::Arc;

use fencing_policies::{Library, LibraryError, Policy, Role};
use fencing_study::session::{GameError, GamePlayer, GameRequest, Lateness, PlayedGame, SessionLive, PARTICIPANT};

use crate::controller::ArmMode;
use crate::game_loop::setup::{simulated_game, SimulationSettings, SIMULATION_START_NS};
use crate::game_loop::{play, BufferSink, Game, GameSummary, RealClock, SimulatedClock, TickRecord, TickSink};
use crate::recorder::{Recorder, RecorderConfig, DEFAULT_QUEUE_CAPACITY};

/// Where a session's games are recorded as rerun files (`fencing session --rrd-dir`), and the
/// live viewer they are streamed to as well (`--viewer`). The store stays the study's record:
/// a recording that fails is logged, and the game counts.
#[derive(Debug, Clone, Default)]
pub struct GameRecording {
    /// One `.rrd` per game here.
    pub dir: Option<std::path::PathBuf>,
    /// The live viewer (with `dir` only).
    pub viewer: Option<Arc<crate::viewer::Viewer>>,
}

impl GameRecording {
    /// The recorder of the game `request` asks for, if recording; `queue_capacity` records.
    fn start(&self, request: &GameRequest, settings: &SimulationSettings, queue_capacity: usize) -> Option<Recorder> {
        let dir = self.dir.as_ref()?;
        let what = if request.game_index == 0 { "practice".to_owned() } else { format!("game-{:03}", request.game_index) };
        let path = dir.join(format!("{what}-{}-seed-{}.rrd", request.policy, request.seed));
        let name = format!("{} vs {}, {what}, seed {}", request.policy, request.attacker, request.seed);
        let config = RecorderConfig { path, name, arena: settings.arena, rules: settings.rules, queue_capacity, viewer: self.viewer.clone() };
        match Recorder::start(config) {
            Ok(r) => Some(r),
            Err(e) => {
                tracing::error!(target: "fencing", "not recorded: {e}");
                None
            }
        }
    }
}

/// End a game's recording and log how it went.
fn finish_recording(recorder: Option<Recorder>) {
    let Some(r) = recorder else { return };
    let report = r.finish();
    match (&report.error, report.dropped) {
        (Some(e), _) => tracing::error!(target: "fencing", "recording {}: {e}", report.path.display()),
        (None, 0) => tracing::debug!(target: "fencing", "recorded {} ({} ticks)", report.path.display(), report.written),
        (None, d) => tracing::warn!(target: "fencing", "recorded {} with {d} of {} ticks dropped (the recorder fell behind)", report.path.display(), report.received),
    }
}

/// Passes records on (and to the recorder) and writes the live gauges.
struct LiveSink<'a> {
    inner: &'a mut BufferSink,
    recorder: Option<&'a mut Recorder>,
    live: Option<&'a SessionLive>,
    late_ns: u64,
}

impl TickSink for LiveSink<'_> {
    fn accept(&mut self, r: &TickRecord) {
        self.inner.accept(r);
        if let Some(rec) = self.recorder.as_deref_mut() {
            rec.accept(r);
        }
        if let Some(live) = self.live {
            let holding = matches!(r.arm_mode, ArmMode::Hold(_));
            live.gauges.tick(r.frame.tick, r.frame.score, r.paused, r.lateness_ns, r.lateness_ns > self.late_ns, r.compute_ns, holding);
        }
    }
}

/// Play `game` to its end with `clock`, gauges written; the records.
#[allow(clippy::too_many_arguments)]
fn play_recorded<H: crate::robot::ArmHardware>(game: &mut Game<H>, clock: &mut dyn crate::game_loop::Clock, live: Option<&SessionLive>, recorder: Option<&mut Recorder>, rules: &fencing_game::Rules, max_paused_s: f64, late_tick_s: f64) -> (GameSummary, BufferSink) {
    let round = rules.round_ticks as usize;
    let max_paused = (max_paused_s / rules.tick_s).ceil() as usize;
    let mut buffer = BufferSink::with_capacity(round + max_paused + 16);
    if let Some(l) = live {
        l.gauges.begin_game(rules.round_ticks);
    }
    let summary = {
        let mut sink = LiveSink { inner: &mut buffer, recorder, live, late_ns: (late_tick_s * 1e9) as u64 };
        play(game, clock, &mut sink)
    };
    if let Some(l) = live {
        l.gauges.end_game();
    }
    (summary, buffer)
}

/// What the study keeps of a played game.
fn played_game(summary: GameSummary, records: &BufferSink, tick_s: f64) -> PlayedGame {
    let lateness_s: Vec<f64> = records.records.iter().map(|r| r.lateness_ns as f64 * 1e-9).collect();
    PlayedGame {
        frames: records.records.iter().filter(|r| !r.paused).map(|r| r.frame).collect(),
        summary: summary.score,
        tick_s,
        ground_truth_agreement: summary.truth_agreement.unwrap_or(f64::NAN),
        safety_interventions: u32::try_from(summary.interventions.total()).unwrap_or(u32::MAX),
        lateness: Lateness {
            late_ticks: summary.late_ticks,
            max_lateness_s: lateness_s.iter().cloned().fold(0.0, f64::max),
            mean_lateness_s: lateness_s.iter().sum::<f64>() / lateness_s.len().max(1) as f64,
        },
        abort_reason: summary.aborted,
        attacker_record: None,
    }
}

/// Plays the session's games in simulation.
pub struct SimulatedGamePlayer {
    library: Library,
    settings: SimulationSettings,
    attackers: HashMap<String, Box<dyn Policy>>,
    live: Option<Arc<SessionLive>>,
    recording: GameRecording,
}

impl SimulatedGamePlayer {
    /// A player with the given library and settings (the speed scale is the request's).
    pub fn new(library: Library, settings: SimulationSettings) -> Self {
        Self { library, settings, attackers: HashMap::new(), live: None, recording: GameRecording::default() }
    }

    /// Record every game (and stream it to a viewer).
    pub fn with_recording(mut self, recording: GameRecording) -> Self {
        self.recording = recording;
        self
    }

    /// Write each tick's figures to the session's live gauges.
    pub fn with_live(mut self, live: Arc<SessionLive>) -> Self {
        self.live = Some(live);
        self
    }
}

fn library_error(e: LibraryError, name: &str, role: Role) -> GameError {
    match (e, role) {
        (LibraryError::Unknown { .. }, Role::Defender) => GameError::UnknownPolicy(name.to_owned()),
        (LibraryError::Unknown { .. }, Role::Attacker) => GameError::UnknownAttacker(name.to_owned()),
        (e, _) => GameError::Failed(e.to_string()),
    }
}

impl GamePlayer for SimulatedGamePlayer {
    fn play(&mut self, request: &GameRequest) -> Result<PlayedGame, GameError> {
        if request.attacker == PARTICIPANT {
            return Err(GameError::Failed(
                "this session plays simulated games; a real participant needs `fencing play` against the tracker".into(),
            ));
        }
        if !(request.speed_scale.is_finite() && request.speed_scale > 0.0 && request.speed_scale <= 1.0) {
            return Err(GameError::Failed(format!("speed scale {} is not in (0, 1]", request.speed_scale)));
        }
        let tick_s = self.settings.rules.tick_s as f32;
        let defender = self
            .library
            .instantiate(&request.policy, Role::Defender, &self.settings.arena, tick_s)
            .map_err(|e| library_error(e, &request.policy, Role::Defender))?;
        let attacker = match self.attackers.remove(&request.attacker) {
            Some(a) => a,
            None => self
                .library
                .instantiate(&request.attacker, Role::Attacker, &self.settings.arena, tick_s)
                .map_err(|e| library_error(e, &request.attacker, Role::Attacker))?,
        };
        let mut settings = self.settings;
        settings.speed_scale = request.speed_scale;
        let mut game = simulated_game(&settings, defender, attacker, request.seed).map_err(|e| GameError::Failed(e.to_string()))?;
        let mut clock = SimulatedClock::starting_at(SIMULATION_START_NS);
        // A queue for the whole game: the simulated clock outruns the recorder.
        let mut recorder = self.recording.start(request, &settings, crate::bounds::game_ticks_bound(&settings));
        let (summary, records) = play_recorded(&mut game, &mut clock, self.live.as_deref(), recorder.as_mut(), &settings.rules, settings.pacing.max_paused_s, settings.pacing.late_tick_s);
        finish_recording(recorder);
        let (_, _defender, attacker) = game.finish();
        let mut played = played_game(summary, &records, settings.rules.tick_s);
        if let Some(a) = attacker {
            played.attacker_record = a.record().map(|r| r.to_string());
            self.attackers.insert(request.attacker.clone(), a);
        }
        Ok(played)
    }
}

/// Plays a real participant's games in real time against the tracker's service.
pub struct TrackedGamePlayer {
    library: Library,
    settings: SimulationSettings,
    service: String,
    wait_for_tracker_s: f64,
    audio: fencing_audio::SinkSpec,
    live: Option<Arc<SessionLive>>,
    recording: GameRecording,
}

impl TrackedGamePlayer {
    /// Games against the tracker on `service`, waiting up to `wait_for_tracker_s` for its first
    /// sample before each game, cues to `audio`.
    pub fn new(library: Library, settings: SimulationSettings, service: String, wait_for_tracker_s: f64, audio: fencing_audio::SinkSpec) -> Self {
        Self { library, settings, service, wait_for_tracker_s, audio, live: None, recording: GameRecording::default() }
    }

    /// Record every game (and stream it to a viewer).
    pub fn with_recording(mut self, recording: GameRecording) -> Self {
        self.recording = recording;
        self
    }

    /// Write each tick's figures to the session's live gauges.
    pub fn with_live(mut self, live: Arc<SessionLive>) -> Self {
        self.live = Some(live);
        self
    }
}

impl GamePlayer for TrackedGamePlayer {
    fn play(&mut self, request: &GameRequest) -> Result<PlayedGame, GameError> {
        if request.attacker != PARTICIPANT {
            return Err(GameError::Failed(format!("this session plays against a person on the tracker; attacker `{}` is a synthetic player (use --synthetic)", request.attacker)));
        }
        if !(request.speed_scale.is_finite() && request.speed_scale > 0.0 && request.speed_scale <= 1.0) {
            return Err(GameError::Failed(format!("speed scale {} is not in (0, 1]", request.speed_scale)));
        }
        let settings = self.settings;
        let mut defender = self
            .library
            .instantiate(&request.policy, Role::Defender, &settings.arena, settings.rules.tick_s as f32)
            .map_err(|e| library_error(e, &request.policy, Role::Defender))?;
        defender.reset(request.seed);
        let person = crate::play::tracked_person(&settings.arena, &self.service, settings.filter, self.wait_for_tracker_s).map_err(GameError::Failed)?;
        let mut arm = crate::game_loop::setup::simulated_arm(&settings).map_err(|e| GameError::Failed(e.to_string()))?;
        arm.set_speed_scale(request.speed_scale);
        let (cues, cue_output) = fencing_audio::open(&fencing_audio::CueConfig::default(), &self.audio).map_err(|e| GameError::Failed(e.to_string()))?;
        let mut game = Game::new(settings.arena, settings.rules, settings.pacing, arm, defender, person, request.seed).with_cues(cues);
        // Started before the loop's thread is raised, as `fencing play` does.
        let mut recorder = self.recording.start(request, &settings, DEFAULT_QUEUE_CAPACITY);
        let realtime = crate::realtime::raise_this_thread(crate::realtime::LOOP_PRIORITY);
        if let Some(why) = &realtime.refused {
            tracing::warn!(target: "fencing", "the game loop runs without realtime scheduling ({why}): expect late ticks");
        }
        let (summary, records) = play_recorded(&mut game, &mut RealClock, self.live.as_deref(), recorder.as_mut(), &settings.rules, settings.pacing.max_paused_s, settings.pacing.late_tick_s);
        crate::realtime::lower_this_thread();
        finish_recording(recorder);
        drop(game); // closes the cue queue, so that the sink can finish
        cue_output.finish().map_err(|e| GameError::Failed(format!("cue sink: {e}")))?;
        Ok(played_game(summary, &records, settings.rules.tick_s))
    }
}
