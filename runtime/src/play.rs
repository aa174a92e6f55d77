//! One game in real time (`fencing play`): the realtime loop against tracker samples on an iceoryx2 service — the
//! simulated tracker process (`fencing tracker`) or a real tracker bridge — with the robot
//! simulated, paced at absolute 10 ms deadlines, reporting how late every tick was.

use std::time::{Duration, Instant};

use fencing_game::{Arena, Rules};
use fencing_policies::{Library, Role};
use fencing_tracking::{BatFilter, BatFilterConfig, TrackerMount, TrackerSubscriber};
use glamx::{DPose3, DQuat, DVec3};
use serde::Serialize;

use crate::controller::{ArmConfig, DefenderArm};
use crate::game_loop::{play, BufferSink, FanOut, Game, GameSummary, PacingPolicy, PersonSide, RealClock, TickSink, TrackedPerson};
use crate::realtime::{quantiles, Quantiles};
use crate::recorder::{Recorder, RecorderConfig, RecorderReport, DEFAULT_QUEUE_CAPACITY};

/// What to play.
#[derive(Debug, Clone)]
pub struct PlayRequest {
    /// The arena.
    pub arena: Arena,
    /// The rules (the round is stretched to `duration_s`).
    pub rules: Rules,
    /// The defender's library name.
    pub defender: String,
    /// The tracker's service name.
    pub service: String,
    /// How long to play, s.
    pub duration_s: f64,
    /// How long to wait for the first tracker sample, s.
    pub wait_for_tracker_s: f64,
    /// The seed of the defender.
    pub seed: u64,
    /// Where the cues go: `none`, `wav:PATH`, or `device` (with the `sound-device` feature).
    pub audio: String,
    /// Where to write the game's rerun recording, if anywhere.
    pub rrd: Option<std::path::PathBuf>,
    /// A live viewer the recording is streamed to as well (with `rrd` only).
    pub viewer: Option<std::sync::Arc<crate::viewer::Viewer>>,
}

/// How a realtime run went.
#[derive(Debug, Clone, Serialize)]
pub struct PlayReport {
    /// The game.
    pub game: GameSummary,
    /// The loop thread's scheduling.
    pub realtime: crate::realtime::RealtimeSetup,
    /// The peer side by side: a thread that only sleeps to the same deadlines (the platform's
    /// own lateness, the floor under the loop's).
    pub timer_probe: Option<crate::realtime::ProbeReport>,
    /// Ticks of the loop that started more than 5 ms late.
    pub ticks_over_5ms: usize,
    /// Ticks run.
    pub ticks: usize,
    /// How late ticks started after their deadlines.
    pub lateness: Quantiles,
    /// How long a tick's work took.
    pub compute: Quantiles,
    /// Ticks that started more than a whole tick late (a missed deadline).
    pub missed_deadlines: usize,
    /// Tracker samples received, lost (by sequence) and out of order.
    pub tracker_received: u64,
    /// Lost samples.
    pub tracker_lost: u64,
    /// Out-of-order samples.
    pub tracker_out_of_order: u64,
    /// Peak resident memory of this process, MB (VmHWM).
    pub peak_memory_mb: Option<f64>,
    /// Cues queued and dropped, and what the sink wrote.
    pub audio: serde_json::Value,
    /// The rerun recording (with `--rrd`): records received, written, dropped, and any error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recording: Option<RecorderReport>,
}

fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// The person's side of a realtime game: a subscriber on the tracker's `service` and the
/// filter, returned once the first sample has arrived (so that a game does not start in a
/// hold), or an error after `wait_s` without one.
pub fn tracked_person(arena: &Arena, service: &str, filter: BatFilterConfig, wait_s: f64) -> Result<PersonSide, String> {
    let mut subscriber = TrackerSubscriber::open(service).map_err(|e| e.to_string())?;
    // The tracker puck sits 4 cm forward of and 25 cm below the bat's grip end.
    let mount = TrackerMount::from_bat_config(&arena.attacker_bat, DPose3::from_parts(DVec3::new(0.04, 0.0, -0.25), DQuat::IDENTITY));
    let mut filter = BatFilter::new(BatFilterConfig { mount, ..filter });
    let waited = Instant::now();
    loop {
        if matches!(subscriber.drain(|s| { filter.update(&s); }), Ok(k) if k > 0) {
            return Ok(PersonSide::Tracked(Box::new(TrackedPerson::new(subscriber, filter))));
        }
        if waited.elapsed().as_secs_f64() > wait_s {
            return Err(format!("no tracker sample on `{service}` within {wait_s} s (is `fencing tracker` running?)"));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Play in real time.
pub fn play_realtime(request: &PlayRequest) -> Result<PlayReport, String> {
    if !(request.duration_s.is_finite() && request.duration_s > 0.0 && request.duration_s <= 3600.0) {
        return Err(format!("--duration {}: must be in (0, 3600] s", request.duration_s));
    }
    let mut rules = request.rules;
    rules.round_ticks = (request.duration_s / rules.tick_s).round().max(1.0) as u32;
    let library = Library::shipped();
    let mut defender = library.instantiate(&request.defender, Role::Defender, &request.arena, rules.tick_s as f32).map_err(|e| e.to_string())?;
    defender.reset(request.seed);
    let person = tracked_person(&request.arena, &request.service, BatFilterConfig::default(), request.wait_for_tracker_s)?;

    let arm = DefenderArm::simulated_with(&request.arena, ArmConfig::default()).map_err(|e| e.to_string())?;
    let pacing = PacingPolicy::default();
    let spec: fencing_audio::SinkSpec = request.audio.parse().map_err(|e: fencing_audio::AudioError| format!("--audio {}: {e}", request.audio))?;
    let (cues, cue_output) = fencing_audio::open(&fencing_audio::CueConfig::default(), &spec).map_err(|e| e.to_string())?;
    let mut game = Game::new(request.arena, rules, pacing, arm, defender, person, request.seed).with_cues(cues);
    let ticks_bound = crate::bounds::ticks_bound(&rules, &pacing);
    let mut sink = BufferSink::with_capacity(ticks_bound);
    // The recorder starts before the game, so that a file that cannot be written stops the
    // command before the arm moves.
    let mut recorder = match &request.rrd {
        Some(path) => {
            let name = format!("{} vs person, seed {}", request.defender, request.seed);
            let config = RecorderConfig { path: path.clone(), name, arena: request.arena, rules, queue_capacity: DEFAULT_QUEUE_CAPACITY, viewer: request.viewer.clone() };
            Some(Recorder::start(config).map_err(|e| e.to_string())?)
        }
        None => None,
    };
    // Only this thread is raised, after the recorder's and the cue feeder's threads exist.
    let realtime = crate::realtime::raise_this_thread(crate::realtime::LOOP_PRIORITY);
    let tick_ns = (rules.tick_s * 1e9) as u64;
    let probe = crate::realtime::TimerProbe::start(tick_ns, ticks_bound).map_err(|e| format!("cannot start the timer probe: {e}"))?;
    let summary = match recorder.as_mut() {
        Some(r) => play(&mut game, &mut RealClock, &mut FanOut { first: &mut sink, second: r as &mut dyn TickSink }),
        None => play(&mut game, &mut RealClock, &mut sink),
    };
    crate::realtime::lower_this_thread();
    let timer_probe = probe.finish();
    let recording = recorder.map(Recorder::finish);
    let lateness: Vec<u64> = sink.records.iter().map(|r| r.lateness_ns).collect();
    let missed = lateness.iter().filter(|&&l| l > tick_ns).count();
    let cue_stats = game.cue_stats();
    let counters = match game.person() {
        PersonSide::Tracked(p) => p.subscriber().counters(),
        PersonSide::Simulated(_) => Default::default(),
    };
    Ok(PlayReport {
        realtime,
        timer_probe,
        ticks_over_5ms: lateness.iter().filter(|&&l| l > 5_000_000).count(),
        ticks: sink.records.len(),
        lateness: quantiles(lateness),
        compute: quantiles(sink.records.iter().map(|r| r.compute_ns).collect()),
        missed_deadlines: missed,
        tracker_received: counters.received,
        tracker_lost: counters.lost,
        tracker_out_of_order: counters.out_of_order,
        peak_memory_mb: peak_memory_mb(),
        audio: {
            drop(game); // closes the cue queue, so that the sink can finish
            let output = cue_output.finish().map_err(|e| e.to_string())?;
            serde_json::json!({ "queued": cue_stats.queued, "dropped": cue_stats.dropped, "sink": output.sink, "wav": output.wav })
        },
        game: summary,
        recording,
    })
}
