//! Recording: the tick's records go through a wait-free queue to a recorder thread that writes
//! a rerun recording, one `.rrd` file per game.
//!
//! ```text
//! tick (100 Hz) ── Recorder::accept(&TickRecord) ──► SPSC queue (rtrb, preallocated, wait-free)
//!                                                        │  full: the record is dropped and counted
//!                                   recorder thread ◄────┘
//!                                     forward kinematics of the arm, rerun archetypes
//!                                        └─► rerun's batcher thread ─► RrdFileSink ─► FILE.rrd
//! ```
//!
//! The tick side ([`Recorder::accept`]) only pushes a `Copy` record into a ring buffer that was
//! allocated when the recorder started: it never blocks, never allocates, and when the
//! recorder thread has fallen so far behind that the queue is full the record is counted as
//! dropped (never silently lost). Everything slow — the arm's forward kinematics, rerun's
//! Arrow serialisation, compression, file I/O — happens on the recorder's threads.
//!
//! The file is written by our own rerun log sink ([`RrdFileSink`]) rather than rerun's
//! `FileSink`, because rerun's only logs a write error (and stops) on its own thread: ours keeps
//! the first error, names the file in it, and [`Recorder::finish`] reports it.
//!
//! What a recording holds (entity paths; the world frame is REP-103, z up, metres):
//! - `world/arena/target` (ellipsoid), `world/arena/safety_line`, `world/arena/workspace`:
//!   static;
//! - `world/person/bat` (the tracker's estimate, the bat the rules scored), `world/person/bat_true`
//!   (the simulated truth, when there is one), `world/robot/bat`: capsules of the bats' radii;
//! - `world/robot/arm/links` (a line strip base → seven joint origins → gripper) and
//!   `world/robot/arm/joints` (points), from the recorded joint angles through the arm model's
//!   forward kinematics;
//! - `score/total`, `score/truth`, `score/events` (the points of each score event),
//!   `contacts/*`;
//! - `status/tracking` (0 no track, 1 stale, 2 tracking), `status/arm_active`, `status/paused`,
//!   `interventions/total`;
//! - `timing/lateness_ms`, `timing/compute_ms`;
//! - `log/events`, `log/status`, `log/interventions`: text logs of score events, tracking and
//!   arm-mode changes, and every tick's interventions by name.
//!
//! Timelines: `tick` (the round's tick, the rules' clock; it stands still while the game is
//! paused), `game_time` (the round's tick in seconds) and `loop_tick` (every tick the loop ran,
//! paused ones included, so that a pause is visible too).

use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::Instant;

use fencing_game::{Arena, Rules};
use serde::Serialize;

use crate::game_loop::{TickRecord, TickSink};
use crate::robot::kinematics::to_pose3;
use crate::robot::{ArmModel, RobotError, ARM_DOF};
#[cfg(feature = "recording")]
use writing::*;

/// Everything that needs rerun: the file, the sink, the archetypes (without the `recording`
/// feature [`Recorder::start`] says so instead).
#[cfg(feature = "recording")]
mod writing {
pub(super) use std::fs::File;
pub(super) use std::io::BufWriter;
pub(super) use std::sync::{Arc, Mutex};
pub(super) use std::time::Duration;

pub(super) use fencing_game::{BatEnds, Vec3};
pub(super) use fencing_tracking::TrackStatus;
pub(super) use rerun::external::re_build_info::CrateVersion;
pub(super) use rerun::external::re_log_encoding::{Encoder, EncodingOptions};
pub(super) use rerun::log::{ChunkBatcherConfig, LogMsg};
pub(super) use rerun::sink::{LogSink, MultiSink, SinkFlushError};
pub(super) use rerun::RecordingStream;

pub(super) use crate::controller::events::Intervention;
pub(super) use crate::controller::ArmMode;
}

/// The rerun version the recordings are written with; a viewer of the same version opens them
/// (`pip install rerun-sdk==0.36.3`). Kept beside the dependency's pin in the workspace.
pub const RERUN_VERSION: &str = "0.36.3";

/// The queue between the tick and the recorder thread for a realtime game, records: 512 ticks,
/// 5.12 s at 100 Hz. The recorder only has to keep up on average; a stall of its thread (a
/// slow disk, a page-cache flush) shorter than this loses nothing. 512 records are about
/// 0.3 MB, allocated once when the recorder starts.
pub const DEFAULT_QUEUE_CAPACITY: usize = 512;

/// How long the recorder thread sleeps when the queue is empty. 1 ms: a tenth of a tick, so
/// that the queue never holds more than a tick's worth while the thread naps; sleeping is the
/// consumer's side, the tick never waits for it.
#[cfg(feature = "recording")]
const IDLE_SLEEP: std::time::Duration = std::time::Duration::from_millis(1);

/// What to record, and where.
#[derive(Debug, Clone)]
pub struct RecorderConfig {
    /// The `.rrd` file to write (created, or truncated, when the recorder starts).
    pub path: PathBuf,
    /// The recording's name in the viewer (e.g. `heuristic vs stab, game 3, seed 42`).
    pub name: String,
    /// The arena (the target, the safety line, the bats' radii, the arm's base).
    pub arena: Arena,
    /// The rules (the tick length of the timelines).
    pub rules: Rules,
    /// Capacity of the queue from the tick, records (see [`DEFAULT_QUEUE_CAPACITY`]).
    pub queue_capacity: usize,
    /// A live viewer to stream to besides the file (`--viewer`; [`crate::viewer`]).
    pub viewer: Option<std::sync::Arc<crate::viewer::Viewer>>,
}

/// Why a recording could not be started.
#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    /// The file could not be created.
    #[error("{}: cannot create the recording: {source}", path.display())]
    Create {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// rerun refused to start the recording (its header could not be written, or its threads
    /// could not be started).
    #[error("{}: cannot start the recording: {message}", path.display())]
    Rerun {
        /// The file.
        path: PathBuf,
        /// rerun's message.
        message: String,
    },
    /// The arm model (for the links' forward kinematics) could not be built.
    #[error("recording {}: {source}", path.display())]
    Arm {
        /// The file.
        path: PathBuf,
        /// The model's error.
        source: RobotError,
    },
    /// A queue of no records cannot carry any.
    #[error("recording {}: queue capacity must be at least 1", path.display())]
    Capacity {
        /// The file.
        path: PathBuf,
    },
    /// This build has no recording (`fencing-runtime` without its `recording` feature).
    #[error("recording {}: this build has no recording (fencing-runtime's `recording` feature)", path.display())]
    NotBuilt {
        /// The file asked for.
        path: PathBuf,
    },
    /// The recorder thread could not be started.
    #[error("recording {}: cannot start the recorder thread: {source}", path.display())]
    Thread {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}

/// What a recording came to. Without wall-clock figures, so that a seeded `fencing simulate`
/// that records stays reproducible to the bit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecorderReport {
    /// The file.
    pub path: PathBuf,
    /// Records handed to the recorder by the tick.
    pub received: u64,
    /// Records the recorder thread logged into the recording.
    pub written: u64,
    /// Records dropped because the queue was full (the recorder thread had fallen behind).
    pub dropped: u64,
    /// The first error of rerun or of the file, naming the file; when set, the file is
    /// incomplete (it may hold fewer records than `written`).
    pub error: Option<String>,
    /// Seconds the recorder thread spent writing (logging and finishing the file), for the
    /// bench's records per second; left out of the JSON, which is meant to be reproducible.
    #[serde(skip)]
    pub busy_s: f64,
}

/// The tick's side of a recording: a [`TickSink`] that queues each record for the recorder
/// thread. Call [`Recorder::finish`] at the end of the game (dropping it finishes too, and
/// throws the report away).
pub struct Recorder {
    producer: Option<rtrb::Producer<TickRecord>>,
    thread: Option<JoinHandle<ThreadOutcome>>,
    path: PathBuf,
    received: u64,
    dropped: u64,
}

struct ThreadOutcome {
    written: u64,
    error: Option<String>,
    busy_s: f64,
}

impl Recorder {
    /// Create the file and start the recorder thread. Fails (naming the file) when the file
    /// cannot be created, so that a game never starts with a recording that cannot be written.
    pub fn start(config: RecorderConfig) -> Result<Self, RecorderError> {
        let path = config.path.clone();
        if config.queue_capacity == 0 {
            return Err(RecorderError::Capacity { path });
        }
        #[cfg(not(feature = "recording"))]
        {
            let _ = config;
            Err(RecorderError::NotBuilt { path })
        }
        #[cfg(feature = "recording")]
        {
            let model = ArmModel::from_arena(&config.arena).map_err(|source| RecorderError::Arm { path: path.clone(), source })?;
            let sink = RrdFileSink::create(&path)?;
            let file = sink.shared();
            let (_, store_info, properties, _, hooks, _) = rerun::RecordingStreamBuilder::new("fencing")
                .recording_name(config.name.clone())
                // Record whatever the RERUN environment variable says: the user asked for this file.
                .enabled(true)
                .into_args();
            // An explicit batcher configuration: rerun's environment variables do not change how
            // a game is recorded.
            // With a viewer, the file and the viewer each get every message; the viewer's sink never
            // blocks (see crate::viewer), so the file is written at its own pace whatever it does.
            let sink: Box<dyn LogSink> = match &config.viewer {
                Some(viewer) => Box::new(MultiSink::new(vec![Box::new(sink), Box::new(viewer.sink())])),
                None => Box::new(sink),
            };
            let rec = RecordingStream::new(store_info, properties, Some(ChunkBatcherConfig::DEFAULT), hooks, sink)
                .map_err(|e| RecorderError::Rerun { path: path.clone(), message: e.to_string() })?;
            let (producer, consumer) = rtrb::RingBuffer::new(config.queue_capacity);
            let writer = RecordWriter::new(rec, model, config.arena, config.rules);
            let thread = std::thread::Builder::new()
                .name("fencing-recorder".into())
                .spawn(move || run_recorder(consumer, writer, file))
                .map_err(|source| RecorderError::Thread { path: path.clone(), source })?;
            Ok(Self { producer: Some(producer), thread: Some(thread), path, received: 0, dropped: 0 })
        }
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Records handed to the recorder so far.
    pub fn received(&self) -> u64 {
        self.received
    }

    /// Records dropped so far (queue full).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Close the queue, wait for the recorder thread to write everything queued and to finish
    /// the file, and report.
    pub fn finish(mut self) -> RecorderReport {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> RecorderReport {
        // Dropping the producer tells the thread that no more records come.
        drop(self.producer.take());
        let outcome = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(o)) => o,
            Some(Err(_)) => ThreadOutcome { written: 0, error: Some(format!("{}: the recorder thread panicked", self.path.display())), busy_s: 0.0 },
            None => ThreadOutcome { written: 0, error: Some(format!("{}: the recorder was already finished", self.path.display())), busy_s: 0.0 },
        };
        RecorderReport { path: self.path.clone(), received: self.received, written: outcome.written, dropped: self.dropped, error: outcome.error, busy_s: outcome.busy_s }
    }
}

impl TickSink for Recorder {
    /// Wait-free and allocation-free: one push into the preallocated ring, or one count.
    fn accept(&mut self, record: &TickRecord) {
        self.received += 1;
        match &mut self.producer {
            Some(p) => {
                if p.push(*record).is_err() {
                    self.dropped += 1;
                }
            }
            None => self.dropped += 1,
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if self.thread.is_some() {
            let _ = self.finish_inner();
        }
    }
}

#[cfg(feature = "recording")]
fn run_recorder(mut consumer: rtrb::Consumer<TickRecord>, mut writer: RecordWriter, file: Arc<Mutex<FileState>>) -> ThreadOutcome {
    let mut busy = Duration::ZERO;
    let mut write = |writer: &mut RecordWriter, r: &TickRecord| {
        let t = Instant::now();
        writer.write(r);
        busy += t.elapsed();
    };
    loop {
        match consumer.pop() {
            Ok(r) => write(&mut writer, &r),
            Err(_) if consumer.is_abandoned() => {
                // The producer is gone; what it pushed before going is still queued.
                while let Ok(r) = consumer.pop() {
                    write(&mut writer, &r);
                }
                break;
            }
            Err(_) => std::thread::sleep(IDLE_SLEEP),
        }
    }
    let t = Instant::now();
    let written = writer.written;
    let mut error = writer.error.take();
    // Dropping the stream flushes rerun's batcher into the sink and joins its thread; then the
    // sink has seen every message and the file can be ended.
    drop(writer);
    let file_error = FileState::finish(&file);
    busy += t.elapsed();
    if error.is_none() {
        error = file_error;
    }
    ThreadOutcome { written, error, busy_s: busy.as_secs_f64() }
}

// ---------------------------------------------------------------------------------------------
// The file.

#[cfg(feature = "recording")]
/// The state of the `.rrd` file, shared by the sink (on rerun's batcher thread) and the
/// recorder thread (which ends the file).
struct FileState {
    path: PathBuf,
    encoder: Option<Encoder<BufWriter<File>>>,
    error: Option<String>,
}

#[cfg(feature = "recording")]
impl FileState {
    fn lock(state: &Mutex<FileState>) -> std::sync::MutexGuard<'_, FileState> {
        // A panic while the lock was held cannot leave the state inconsistent in a way that
        // matters here (at worst a half-written message, which the error already reports).
        state.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// End the stream (rerun's end marker), flush and sync the file; the first error, if any.
    fn finish(state: &Mutex<FileState>) -> Option<String> {
        let mut s = Self::lock(state);
        let path = s.path.display().to_string();
        if let Some(mut encoder) = s.encoder.take() {
            if s.error.is_none() {
                let result = encoder
                    .finish()
                    .map_err(|e| e.to_string())
                    .and_then(|()| encoder.into_inner().map_err(|e| e.to_string()))
                    .and_then(|w| w.into_inner().map_err(|e| e.error().to_string()))
                    .and_then(|f| f.sync_all().map_err(|e| e.to_string()));
                if let Err(e) = result {
                    s.error = Some(format!("{path}: cannot finish the recording: {e}"));
                }
            }
        }
        s.error.clone()
    }
}

#[cfg(feature = "recording")]
/// A rerun log sink that encodes every message into an `.rrd` file and keeps the first error.
struct RrdFileSink {
    state: Arc<Mutex<FileState>>,
}

#[cfg(feature = "recording")]
impl RrdFileSink {
    fn create(path: &Path) -> Result<Self, RecorderError> {
        let file = File::create(path).map_err(|source| RecorderError::Create { path: path.to_owned(), source })?;
        // Compressed like rerun's own file sink (LZ4): a 20 s game is a few MB.
        let encoder = Encoder::new_eager(CrateVersion::LOCAL, EncodingOptions::PROTOBUF_COMPRESSED, BufWriter::new(file))
            .map_err(|e| RecorderError::Rerun { path: path.to_owned(), message: e.to_string() })?;
        Ok(Self { state: Arc::new(Mutex::new(FileState { path: path.to_owned(), encoder: Some(encoder), error: None })) })
    }

    fn shared(&self) -> Arc<Mutex<FileState>> {
        Arc::clone(&self.state)
    }
}

#[cfg(feature = "recording")]
impl LogSink for RrdFileSink {
    fn send(&self, msg: LogMsg) {
        let mut s = FileState::lock(&self.state);
        if s.error.is_some() {
            return; // the file is already broken; the first error is the one reported
        }
        let result = match s.encoder.as_mut() {
            Some(e) => e.append(&msg).map(|_| ()).map_err(|e| e.to_string()),
            None => Err("a message arrived after the recording was finished".to_owned()),
        };
        if let Err(e) = result {
            s.error = Some(format!("{}: cannot write the recording: {e}", s.path.display()));
        }
    }

    /// Flushes the file's buffer; the file has no timeout to honour (a local write either
    /// completes or fails, and the first failure is kept for the report).
    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        let mut s = FileState::lock(&self.state);
        if let Some(e) = &s.error {
            return Err(SinkFlushError::failed(e.clone()));
        }
        if let Some(Err(e)) = s.encoder.as_mut().map(|e| e.flush_blocking()) {
            let message = format!("{}: cannot write the recording: {e}", s.path.display());
            s.error = Some(message.clone());
            return Err(SinkFlushError::failed(message));
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// What is logged.

#[cfg(feature = "recording")]
/// Colours (RGBA): the person's bat orange, its truth grey and see-through, the robot blue, the
/// target green.
const PERSON_COLOUR: [u8; 4] = [230, 120, 30, 255];
#[cfg(feature = "recording")]
const TRUTH_COLOUR: [u8; 4] = [160, 160, 160, 110];
#[cfg(feature = "recording")]
const ROBOT_COLOUR: [u8; 4] = [40, 110, 220, 255];
#[cfg(feature = "recording")]
const ARM_COLOUR: [u8; 4] = [120, 130, 150, 255];
#[cfg(feature = "recording")]
const TARGET_COLOUR: [u8; 4] = [40, 180, 80, 160];
#[cfg(feature = "recording")]
const LINE_COLOUR: [u8; 4] = [220, 40, 40, 200];

#[cfg(feature = "recording")]
/// Turns records into rerun archetypes, on the recorder thread.
struct RecordWriter {
    rec: RecordingStream,
    model: ArmModel,
    arena: Arena,
    written: u64,
    error: Option<String>,
    /// The previous record's loop tick and joint angles: the arm as it was when this record's
    /// tick started, which is the arm that held the bat the rules scored.
    previous: Option<(u32, [f64; ARM_DOF])>,
    truth_score: i64,
    last_tracking: Option<TrackStatus>,
    last_mode: Option<ArmMode>,
    wrote_statics: bool,
    tick_s: f64,
}

#[cfg(feature = "recording")]
impl RecordWriter {
    fn new(rec: RecordingStream, model: ArmModel, arena: Arena, rules: Rules) -> Self {
        Self { rec, model, arena, written: 0, error: None, previous: None, truth_score: 0, last_tracking: None, last_mode: None, wrote_statics: false, tick_s: rules.tick_s }
    }

    fn write(&mut self, r: &TickRecord) {
        if !self.wrote_statics {
            self.wrote_statics = true;
            if let Err(e) = self.write_statics() {
                self.error.get_or_insert_with(|| e.to_string());
            }
        }
        match self.write_record(r) {
            Ok(()) => self.written += 1,
            Err(e) => {
                self.error.get_or_insert_with(|| e.to_string());
            }
        }
    }

    fn write_statics(&self) -> rerun::RecordingStreamResult<()> {
        let rec = &self.rec;
        let a = &self.arena;
        // The layout the viewer opens on, in the file too (a store of its own beside the
        // recording's).
        crate::viewer::blueprint().send(rec, rerun::blueprint::BlueprintActivation { make_active: true, make_default: true })?;
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        rec.log_static(
            "world/arena/target",
            &rerun::Ellipsoids3D::from_centers_and_radii([a.target.centre_m.to_array()], [a.target.radius_m])
                .with_colors([rerun::Color::from_unmultiplied_rgba(TARGET_COLOUR[0], TARGET_COLOUR[1], TARGET_COLOUR[2], TARGET_COLOUR[3])])
                .with_fill_mode(rerun::FillMode::MajorWireframe),
        )?;
        // The safety line as the vertical plane it is: a 2 m wide, 2 m tall rectangle through
        // its point, across its normal.
        let n = a.safety_line.normal.normalize_or_zero();
        let across = Vec3::Z.cross(n).normalize_or_zero();
        let p = a.safety_line.point_m;
        let base = Vec3::new(p.x, p.y, 0.0);
        let corners = [base - across, base + across, base + across + Vec3::Z * 2.0, base - across + Vec3::Z * 2.0, base - across];
        rec.log_static(
            "world/arena/safety_line",
            &rerun::LineStrips3D::new([corners.map(|c| c.to_array())]).with_colors([colour(LINE_COLOUR)]).with_radii([0.004]),
        )?;
        let (min, max) = (a.workspace.min_m, a.workspace.max_m);
        rec.log_static(
            "world/arena/workspace",
            &rerun::Boxes3D::from_mins_and_sizes([min.to_array()], [(max - min).to_array()]).with_colors([colour([150, 150, 150, 80])]),
        )?;
        // Markers for the score events, lines for everything else (the viewer's default).
        rec.log_static("score/events", &rerun::SeriesPoints::new().with_marker_sizes([4.0]))?;
        Ok(())
    }

    fn write_record(&mut self, r: &TickRecord) -> rerun::RecordingStreamResult<()> {
        let rec = &self.rec;
        let f = &r.frame;
        rec.set_time_sequence("tick", i64::from(f.tick));
        rec.set_time_sequence("loop_tick", i64::from(r.loop_tick));
        rec.set_duration_secs("game_time", f64::from(f.tick) * self.tick_s);

        // The bats.
        let radius = self.arena.attacker_bat.radius_m;
        if ends_finite(&f.attacker.ends) {
            rec.log("world/person/bat", &capsule(&f.attacker.ends, radius, PERSON_COLOUR))?;
        } else {
            // No estimate on this tick (no track): show none rather than the last one.
            rec.log("world/person/bat", &rerun::Capsules3D::clear_fields())?;
        }
        if let Some(truth) = &r.true_attacker {
            rec.log("world/person/bat_true", &capsule(&truth.ends, radius, TRUTH_COLOUR))?;
        }
        rec.log("world/robot/bat", &capsule(&f.defender.ends, self.arena.defender_bat.radius_m, ROBOT_COLOUR))?;

        // The arm at the start of the tick (see `previous`); the first record, or one after a
        // dropped record, has only its own angles (one tick later).
        let q = match self.previous {
            Some((k, q)) if k.wrapping_add(1) == r.loop_tick => q,
            _ => r.joint_position_rad,
        };
        self.previous = Some((r.loop_tick, r.joint_position_rad));
        let strip = arm_polyline(&self.model, &q);
        rec.log("world/robot/arm/links", &rerun::LineStrips3D::new([strip]).with_colors([colour(ARM_COLOUR)]).with_radii([0.02]))?;
        rec.log("world/robot/arm/joints", &rerun::Points3D::new(strip[1..=ARM_DOF].iter().copied()).with_radii([0.03]).with_colors([colour(ARM_COLOUR)]))?;

        // Score and events.
        rec.log("score/total", &rerun::Scalars::single(f.score as f64))?;
        if let Some(e) = &r.true_events {
            self.truth_score += i64::from(e.delta);
        }
        if r.true_attacker.is_some() {
            rec.log("score/truth", &rerun::Scalars::single(self.truth_score as f64))?;
        }
        let ev = &f.events;
        if ev.score || ev.penalty || ev.linger {
            rec.log("score/events", &rerun::Scalars::single(f64::from(ev.delta)))?;
            let what: Vec<&str> = [(ev.score, "score"), (ev.penalty, "penalty"), (ev.linger, "linger")].iter().filter(|x| x.0).map(|x| x.1).collect();
            let level = if ev.penalty { rerun::TextLogLevel::WARN } else { rerun::TextLogLevel::INFO };
            rec.log("log/events", &rerun::TextLog::new(format!("{} ({:+}), score {}", what.join(" + "), ev.delta, f.score)).with_level(level))?;
        }
        let c = &f.contacts;
        rec.log("contacts/attacker_in_target", &rerun::Scalars::single(f64::from(u8::from(c.attacker_in_target))))?;
        rec.log("contacts/defender_in_target", &rerun::Scalars::single(f64::from(u8::from(c.defender_in_target))))?;
        rec.log("contacts/bats_touch", &rerun::Scalars::single(f64::from(u8::from(c.bats_touch))))?;

        // Status.
        rec.log("status/tracking", &rerun::Scalars::single(tracking_code(r.tracking)))?;
        rec.log("status/arm_active", &rerun::Scalars::single(f64::from(u8::from(r.arm_mode == ArmMode::Active))))?;
        rec.log("status/paused", &rerun::Scalars::single(f64::from(u8::from(r.paused))))?;
        if self.last_tracking != Some(r.tracking) {
            let level = if r.tracking == TrackStatus::Tracking { rerun::TextLogLevel::INFO } else { rerun::TextLogLevel::WARN };
            rec.log("log/status", &rerun::TextLog::new(format!("tracking: {:?}", r.tracking)).with_level(level))?;
            self.last_tracking = Some(r.tracking);
        }
        if self.last_mode != Some(r.arm_mode) {
            let (text, level) = match r.arm_mode {
                ArmMode::Active => ("arm: active".to_owned(), rerun::TextLogLevel::INFO),
                ArmMode::Hold(reason) => (format!("arm: hold ({reason:?})"), rerun::TextLogLevel::WARN),
            };
            rec.log("log/status", &rerun::TextLog::new(text).with_level(level))?;
            self.last_mode = Some(r.arm_mode);
        }
        rec.log("interventions/total", &rerun::Scalars::single(r.interventions.total() as f64))?;
        if r.interventions.total() > 0 {
            let text: Vec<String> = r.interventions.nonzero().map(|(k, n)| format!("{} ×{n}", intervention_name(k))).collect();
            rec.log("log/interventions", &rerun::TextLog::new(text.join(", ")).with_level(rerun::TextLogLevel::DEBUG))?;
        }

        // Timing.
        rec.log("timing/lateness_ms", &rerun::Scalars::single(r.lateness_ns as f64 * 1e-6))?;
        rec.log("timing/compute_ms", &rerun::Scalars::single(r.compute_ns as f64 * 1e-6))?;
        Ok(())
    }
}

#[cfg(feature = "recording")]
fn colour(c: [u8; 4]) -> rerun::Color {
    rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

#[cfg(feature = "recording")]
fn ends_finite(e: &BatEnds) -> bool {
    e.tip.is_finite() && e.grip.is_finite()
}

#[cfg(feature = "recording")]
/// A bat as a capsule from its grip to its tip. rerun's capsule runs along its local +z from
/// its translation; the rotation from +z to the bat's direction is computed here, with the
/// project's glam, so that rerun's own glam feature stays off.
fn capsule(ends: &BatEnds, radius_m: f32, c: [u8; 4]) -> rerun::Capsules3D {
    let d = ends.tip - ends.grip;
    let length = d.length();
    let rotation = if length > 1e-6 { fencing_game::Rot3::from_rotation_arc(Vec3::Z, d / length) } else { fencing_game::Rot3::IDENTITY };
    rerun::Capsules3D::from_lengths_and_radii([length], [radius_m])
        .with_translations([ends.grip.to_array()])
        .with_quaternions([rerun::Quaternion::from(rotation.to_array())])
        .with_colors([colour(c)])
}

/// The arm as a line strip: the base, the seven joint origins in chain order, and the bat's
/// grip end (where the gripper holds it), world frame, m.
pub fn arm_polyline(model: &ArmModel, q: &[f64; ARM_DOF]) -> [[f32; 3]; ARM_DOF + 2] {
    let kin = model.kinematics(q);
    let mut strip = [[0.0f32; 3]; ARM_DOF + 2];
    let b = model.base_pose.translation.vector;
    strip[0] = [b.x as f32, b.y as f32, b.z as f32];
    for (i, o) in kin.joint_origin_m.iter().enumerate() {
        strip[i + 1] = [o.x as f32, o.y as f32, o.z as f32];
    }
    strip[ARM_DOF + 1] = model.bat.ends_at(&to_pose3(&kin.bat_pose)).grip.to_array();
    strip
}

#[cfg(feature = "recording")]
fn tracking_code(s: TrackStatus) -> f64 {
    match s {
        TrackStatus::NoTrack => 0.0,
        TrackStatus::Stale => 1.0,
        TrackStatus::Tracking => 2.0,
    }
}

#[cfg(feature = "recording")]
/// The intervention's name as the summaries' JSON writes it (snake_case).
fn intervention_name(k: Intervention) -> String {
    match serde_json::to_value(k) {
        Ok(serde_json::Value::String(s)) => s,
        _ => format!("{k:?}"),
    }
}


// ---------------------------------------------------------------------------------------------
// The bench figure.

/// `fencing bench`'s `recorder` figure: how many records per second the recorder thread
/// sustains. One simulated game (heuristic vs stab, the default arena and rules) is played
/// into a buffer, then its records are handed to a recorder at once (a queue of the whole
/// game, so that nothing drops) writing to a temporary file; the rate is records written over
/// the thread's busy time (logging and finishing the file). 100 Hz needs 100 records/s.
pub fn recorder_bench() -> serde_json::Value {
    use crate::game_loop::setup::{policies, simulated_game, SimulationSettings, SIMULATION_START_NS};
    use crate::game_loop::{play, BufferSink, SimulatedClock};
    use serde_json::json;

    let settings = SimulationSettings::new(Arena::default(), Rules::default());
    let bound = crate::bounds::game_ticks_bound(&settings);
    let game = policies(&fencing_policies::Library::shipped(), &settings, "heuristic", "stab").and_then(|(d, a)| simulated_game(&settings, d, a, 1));
    let mut game = match game {
        Ok(g) => g,
        Err(e) => return json!({ "error": e.to_string() }),
    };
    let mut buffer = BufferSink::with_capacity(bound);
    play(&mut game, &mut SimulatedClock::starting_at(SIMULATION_START_NS), &mut buffer);
    let path = std::env::temp_dir().join(format!("fencing-recorder-bench-{}.rrd", std::process::id()));
    let config = RecorderConfig { path: path.clone(), name: "bench".into(), arena: settings.arena, rules: settings.rules, queue_capacity: bound, viewer: None };
    let mut recorder = match Recorder::start(config) {
        Ok(r) => r,
        Err(e) => return json!({ "error": e.to_string() }),
    };
    let wall = Instant::now();
    for r in &buffer.records {
        recorder.accept(r);
    }
    let report = recorder.finish();
    let wall_s = wall.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&path).map(|m| m.len()).ok();
    let _ = std::fs::remove_file(&path);
    json!({
        "records": report.written,
        "dropped": report.dropped,
        "error": report.error,
        "busy_s": report.busy_s,
        "records_per_s": report.written as f64 / report.busy_s.max(1e-9),
        "wall_records_per_s": report.written as f64 / wall_s.max(1e-9),
        "rrd_bytes": bytes,
        "bytes_per_record": bytes.map(|b| b as f64 / report.written.max(1) as f64),
        "rerun": RERUN_VERSION,
    })
}
