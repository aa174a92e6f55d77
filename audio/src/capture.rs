//! The cues through a real audio stack, captured and analysed (issue 22).
//!
//! What a lab's machine does: the device sink (cpal → ALSA → PulseAudio or PipeWire) plays the
//! cues, and the person hears what the server mixes. To test that path without a sound card,
//! [`PulseNullSink`] starts a private PulseAudio daemon (its own socket in a fresh folder, no
//! D-Bus, no session) with one null sink at 48 kHz, [`MonitorCapture`] records the null sink's
//! monitor with `parec` and time-stamps every read on the monotonic clock, and [`analyse`]
//! checks the recording as the WAV tests check a WAV file: the 440 Hz tone on score ticks, the
//! 300 Hz tone on penalty ticks, silence between, no clicks, and how late each tone began after
//! the tick pushed its cue.
//!
//! How the capture is put on the tick's clock: a read that returns at monotonic time `t` with
//! `n` samples in all says sample `n` reached the monitor no later than `t`. The smallest
//! `t − n / rate` over all reads (the lower envelope) is the capture's origin, late by the
//! shortest delivery delay (parec asks for 2 ms blocks), so a tone onset at sample `i` happened
//! at `origin + i / rate`. The latency is that instant minus the push instant: it includes the
//! scheduling (push → rendered, at most one callback period), the ALSA plug-in's and the
//! server's buffering, up to the null sink's playback; a real card's DAC adds its own on top.
//! The null sink runs on the system's clock, so sample clock and monotonic clock do not drift;
//! [`CaptureAnalysis::clock_drift_ppm`] measures it rather than assuming it.
//!
//! [`run_device_capture`] (feature `sound-device`) plays a scripted game through
//! [`crate::open`]`(SinkSpec::Device(host))` — the call `fencing play --audio device` and the session
//! make — with the tick at absolute 10 ms deadlines, and analyses the capture.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fencing_game::TickEvents;
use serde::Serialize;

use crate::{AudioError, CueConfig};

/// Ticks of silence before the first cue (the stream settles).
pub const LEAD_TICKS: u64 = 50;
/// The scripted pattern's period, ticks: a score run, a gap, one penalty tick, a gap. The gaps
/// (150 ms and 100 ms, less the release ramp) are longer than a device period of 1024 frames
/// twice over, so no tone runs into the next however the callbacks fall.
pub const PERIOD_TICKS: u64 = 50;
/// Score ticks at the start of each period.
pub const SCORE_TICKS: u64 = 15;
/// The period's penalty tick.
pub const PENALTY_TICK: u64 = 30;

/// The scripted game's events at tick `k`: silence for [`LEAD_TICKS`], then every
/// [`PERIOD_TICKS`] a score run of [`SCORE_TICKS`] ticks and one penalty at [`PENALTY_TICK`]
/// (its tone held for the config's `penalty_hold_ms`). Each tone starts from silence, so each
/// onset in the capture is unambiguous.
pub fn scripted_events(k: u64) -> TickEvents {
    if k < LEAD_TICKS {
        return TickEvents::default();
    }
    let j = (k - LEAD_TICKS) % PERIOD_TICKS;
    let score = j < SCORE_TICKS;
    let penalty = j == PENALTY_TICK;
    TickEvents {
        score,
        penalty,
        linger: false,
        delta: if score {
            1
        } else if penalty {
            -10
        } else {
            0
        },
    }
}

/// Which tone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Tone {
    /// 440 Hz: in the target.
    Score,
    /// 300 Hz: touched.
    Penalty,
}

/// A tone the script starts, and when its tick pushed it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExpectedOnset {
    /// The tick that turned the tone on.
    pub tick: u64,
    /// Which tone.
    pub tone: Tone,
    /// The push of that tick's cue, seconds on the run's clock.
    pub pushed_s: f64,
    /// The push of the tick that ended it (the score's first silent tick; the penalty's last
    /// held tick + 1), seconds on the run's clock.
    pub ended_s: f64,
}

/// The onsets of [`scripted_events`] over `ticks` ticks, given each tick's push time (s).
///
/// A penalty's tone lasts the synth's hold (`penalty_hold_ms`, at least a tick), counted in
/// samples from its push; a score's from its first push to the push of its first silent tick.
/// Only whole periods are expected ([`run_device_capture`] plays whole periods).
pub fn expected_onsets(cfg: &CueConfig, push_s: &[f64]) -> Vec<ExpectedOnset> {
    let hold_s = cfg.params().map_or(0.0, |p| p.penalty_hold_samples as f64 / f64::from(p.sample_rate));
    let ticks = push_s.len() as u64;
    let at = |k: u64| push_s.get(k as usize).copied();
    let mut out = Vec::new();
    let mut k = LEAD_TICKS;
    while k < ticks {
        if k + PERIOD_TICKS >= ticks {
            break; // not a whole period (the last push, which silences, is tick `ticks - 1`)
        }
        let end_score = k + SCORE_TICKS;
        let pen = k + PENALTY_TICK;
        if let (Some(on), Some(off)) = (at(k), at(end_score)) {
            out.push(ExpectedOnset { tick: k, tone: Tone::Score, pushed_s: on, ended_s: off });
        }
        if let Some(on) = at(pen) {
            out.push(ExpectedOnset { tick: pen, tone: Tone::Penalty, pushed_s: on, ended_s: on + hold_s });
        }
        k += PERIOD_TICKS;
    }
    out
}

/// The capture's clock: when sample 0 reached the monitor, seconds on the run's clock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CaptureClock {
    /// The lower envelope of `read time − samples so far / rate`, s.
    pub origin_s: f64,
    /// How far the sample clock drifted from the monotonic clock, parts per million: the lower
    /// envelope over the last half of the reads minus over the first half, over the time between
    /// the halves' first reads (positive: the sample clock runs slow).
    pub drift_ppm: f64,
    /// Reads.
    pub reads: usize,
}

impl CaptureClock {
    /// From reads `(returned at s, samples so far)` at `rate` Hz.
    pub fn from_reads(reads: &[(f64, u64)], rate: f64) -> Option<Self> {
        let env = |r: &[(f64, u64)]| r.iter().map(|(t, n)| t - *n as f64 / rate).fold(f64::INFINITY, f64::min);
        let origin_s = env(reads);
        if !origin_s.is_finite() {
            return None;
        }
        let half = reads.len() / 2;
        let (a, b) = reads.split_at(half);
        let span = match (a.first(), b.first()) {
            (Some((ta, _)), Some((tb, _))) => tb - ta,
            _ => 0.0,
        };
        let drift_ppm = if span > 0.0 { (env(b) - env(a)) / span * 1e6 } else { 0.0 };
        Some(Self { origin_s, drift_ppm, reads: reads.len() })
    }

    /// When sample `i` reached the monitor, s.
    pub fn time_of(&self, i: usize, rate: f64) -> f64 {
        self.origin_s + i as f64 / rate
    }
}

/// One tone in the capture: a run of sound between silences.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Burst {
    /// First sample above the silence threshold.
    pub start: usize,
    /// One past the last sample above it.
    pub end: usize,
    /// Amplitude at 440 Hz over the burst's steady part.
    pub amp_score: f64,
    /// Amplitude at 300 Hz over the same.
    pub amp_penalty: f64,
    /// The largest step between neighbouring samples inside the burst, away from dropouts.
    pub max_step: f64,
    /// Runs of silence inside the tone of at least [`DROPOUT_MIN`] samples: the server ran dry
    /// and played silence (a clean tone is never that long near zero).
    pub dropouts: usize,
    /// Samples of those runs.
    pub dropout_samples: usize,
}

/// A run of this many samples at silence inside a tone is a dropout (0.5 ms at 48 kHz; a clean
/// 300 Hz tone at the cue level is near zero for one or two samples per crossing).
pub const DROPOUT_MIN: usize = 24;

/// What [`analyse`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaptureAnalysis {
    /// The capture's clock.
    pub clock: CaptureClock,
    /// Samples captured.
    pub samples: usize,
    /// Tones found.
    pub bursts: usize,
    /// Tones the script started.
    pub expected: usize,
    /// Tick push → tone onset in the capture, one per matched tone, ms, in order.
    pub latency_ms: Vec<f64>,
    /// The tones' lengths minus their pushes' spacing, ms, one per matched tone.
    pub duration_error_ms: Vec<f64>,
    /// The largest step between neighbouring samples anywhere in a tone, away from dropouts.
    pub max_step: f64,
    /// Dropouts inside tones (the server ran dry and played silence): the platform's, counted
    /// and compared with the server's own underrun log by the test, not a fault of the cues.
    pub dropouts: usize,
    /// Their total length, ms.
    pub dropout_ms: f64,
    /// The largest step a clean tone can take: 2π · 440 Hz · level / rate, with 10 % margin.
    pub click_bound: f64,
    /// The clock's drift, ppm.
    pub clock_drift_ppm: f64,
    /// Every way the capture differs from the script; empty when it is clean.
    pub faults: Vec<String>,
}

/// Below this the capture is silence (the path is float end to end at unit volume, so silence
/// is exactly zero; this leaves room for a server that dithers).
const SILENCE: f32 = 1e-4;
/// A gap this long (s) ends a burst; shorter ones inside a tone are dropouts.
const GAP_S: f64 = 0.04;

/// The bursts of sound in `x`.
pub fn bursts(x: &[f32], cfg: &CueConfig) -> Vec<Burst> {
    let rate = f64::from(cfg.sample_rate);
    let gap = (GAP_S * rate) as usize;
    let ramp = (f64::from(cfg.ramp_ms) * rate / 1000.0).ceil() as usize;
    let mut out = Vec::new();
    let mut i = 0;
    while i < x.len() {
        if x[i].abs() <= SILENCE {
            i += 1;
            continue;
        }
        let start = i;
        let mut last = i;
        let mut j = i;
        while j < x.len() && j - last <= gap {
            if x[j].abs() > SILENCE {
                last = j;
            }
            j += 1;
        }
        let end = last + 1;
        let seg = &x[start..end];
        // Dropouts: runs of silence inside the tone; the samples next to one are its edges, not
        // clicks of the tone itself.
        let mut near_dropout = vec![false; seg.len()];
        let (mut dropouts, mut dropout_samples) = (0, 0);
        let mut k = 0;
        while k < seg.len() {
            if seg[k].abs() <= SILENCE {
                let r0 = k;
                while k < seg.len() && seg[k].abs() <= SILENCE {
                    k += 1;
                }
                if k - r0 >= DROPOUT_MIN {
                    dropouts += 1;
                    dropout_samples += k - r0;
                    let lo = r0.saturating_sub(2);
                    let hi = (k + 2).min(seg.len());
                    near_dropout[lo..hi].iter_mut().for_each(|v| *v = true);
                }
            } else {
                k += 1;
            }
        }
        let max_step = seg
            .windows(2)
            .enumerate()
            .filter(|(n, _)| !near_dropout[*n] && !near_dropout[n + 1])
            .map(|(_, w)| f64::from((w[1] - w[0]).abs()))
            .fold(0.0, f64::max);
        // The tone is judged on its longest stretch without a dropout, less the ramps.
        let (mut best, mut run_start) = ((0, 0), None);
        // A sentinel at the end closes the last stretch.
        for (n, near) in near_dropout.iter().chain(std::iter::once(&true)).enumerate() {
            let clear = !*near;
            match (clear, run_start) {
                (true, None) => run_start = Some(n),
                (false, Some(r)) => {
                    if n - r > best.1 - best.0 {
                        best = (r, n);
                    }
                    run_start = None;
                }
                _ => {}
            }
        }
        let stretch = &seg[best.0..best.1];
        let steady = if stretch.len() > 2 * ramp + 16 { &stretch[ramp..stretch.len() - ramp] } else { stretch };
        let xs: Vec<f64> = steady.iter().map(|v| f64::from(*v)).collect();
        out.push(Burst {
            start,
            end,
            amp_score: tone_amp(&xs, f64::from(cfg.score_hz), rate),
            amp_penalty: tone_amp(&xs, f64::from(cfg.penalty_hz), rate),
            max_step,
            dropouts,
            dropout_samples,
        });
        i = end;
    }
    out
}

/// Amplitude of the component at `hz` in `x` (Goertzel; a pure tone of amplitude A gives A).
pub fn tone_amp(x: &[f64], hz: f64, rate: f64) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let w = std::f64::consts::TAU * hz / rate;
    let c = 2.0 * w.cos();
    let (mut s1, mut s2) = (0.0f64, 0.0f64);
    for &v in x {
        let s0 = v + c * s1 - s2;
        s2 = s1;
        s1 = s0;
    }
    let p = (s1 * s1 + s2 * s2 - c * s1 * s2).max(0.0);
    2.0 * p.sqrt() / x.len() as f64
}

/// Check a capture `x` (mono, `cfg.sample_rate`) against the script's onsets. `tolerance_s` is
/// how far a tone's length may differ from its pushes' spacing: the callback period twice (the
/// on and the off each wait for a callback) plus the release ramp.
pub fn analyse(x: &[f32], clock: CaptureClock, cfg: &CueConfig, expected: &[ExpectedOnset], tolerance_s: f64) -> CaptureAnalysis {
    let rate = f64::from(cfg.sample_rate);
    let level = f64::from(cfg.level);
    let found = bursts(x, cfg);
    let click_bound = 1.1 * std::f64::consts::TAU * f64::from(cfg.score_hz.max(cfg.penalty_hz)) * level / rate;
    let mut faults = Vec::new();
    if found.len() != expected.len() {
        faults.push(format!("{} tones in the capture, {} in the script", found.len(), expected.len()));
    }
    let mut latency_ms = Vec::with_capacity(expected.len());
    let mut duration_error_ms = Vec::with_capacity(expected.len());
    let mut max_step = 0.0f64;
    for (n, (b, e)) in found.iter().zip(expected).enumerate() {
        let (want, other, name) = match e.tone {
            Tone::Score => (b.amp_score, b.amp_penalty, "440 Hz"),
            Tone::Penalty => (b.amp_penalty, b.amp_score, "300 Hz"),
        };
        if !(want > 0.5 * level && want > 3.0 * other) {
            faults.push(format!("tone {n} (tick {}): {name} at {want:.4}, the other at {other:.4}", e.tick));
        }
        max_step = max_step.max(b.max_step);
        if b.max_step > click_bound {
            faults.push(format!("tone {n} (tick {}): a step of {:.4} between samples (bound {click_bound:.4}): a click", e.tick, b.max_step));
        }
        let onset = clock.time_of(b.start, rate);
        let lat = onset - e.pushed_s;
        if lat < 0.0 {
            faults.push(format!("tone {n} (tick {}): heard {:.3} ms before its push", e.tick, -lat * 1e3));
        }
        latency_ms.push(lat * 1e3);
        // A dropout delays the rest of the tone by its length (the server plays the late samples
        // late), so it is taken out of the tone's length before comparing.
        let dur = (b.end - b.start - b.dropout_samples) as f64 / rate;
        let derr = dur - (e.ended_s - e.pushed_s);
        if derr.abs() > tolerance_s {
            faults.push(format!("tone {n} (tick {}): {:.1} ms long, its pushes {:.1} ms apart (tolerance {:.1} ms)", e.tick, dur * 1e3, (e.ended_s - e.pushed_s) * 1e3, tolerance_s * 1e3));
        }
        duration_error_ms.push(derr * 1e3);
    }
    CaptureAnalysis {
        clock,
        samples: x.len(),
        bursts: found.len(),
        expected: expected.len(),
        latency_ms,
        duration_error_ms,
        max_step,
        dropouts: found.iter().map(|b| b.dropouts).sum(),
        dropout_ms: found.iter().map(|b| b.dropout_samples).sum::<usize>() as f64 / rate * 1e3,
        click_bound,
        clock_drift_ppm: clock.drift_ppm,
        faults,
    }
}

fn find_program(name: &str) -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|p| std::env::split_paths(&p).map(|d| d.join(name)).find(|f| f.is_file()))
}

fn device_err(what: impl std::fmt::Display) -> AudioError {
    AudioError::Device(what.to_string())
}

/// A private PulseAudio daemon with one null sink, `fencing_null`, at the cue rate: its own
/// folder (socket, state, log) under the temporary directory, anonymous access on that socket
/// only, no D-Bus. Stopped, and the folder removed, on drop.
#[derive(Debug)]
pub struct PulseNullSink {
    child: Child,
    dir: PathBuf,
    server: String,
}

/// The null sink's name; its monitor is `fencing_null.monitor`.
pub const NULL_SINK: &str = "fencing_null";

impl PulseNullSink {
    /// Start `pulseaudio` (from `PATH`) and wait until it answers `pactl info` (at most 10 s).
    pub fn start(rate: u32) -> Result<Self, AudioError> {
        let exe = find_program("pulseaudio").ok_or_else(|| device_err("`pulseaudio` not found on PATH (Debian: pulseaudio)"))?;
        find_program("pactl").ok_or_else(|| device_err("`pactl` not found on PATH (Debian: pulseaudio-utils)"))?;
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
        let dir = std::env::temp_dir().join(format!("fencing-pulse-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|e| device_err(format!("{}: {e}", dir.display())))?;
        let socket = dir.join("native");
        let log = dir.join("pulseaudio.log");
        let child = Command::new(exe)
            .args(["-n", "--log-level=debug", "--daemonize=no", "--exit-idle-time=-1", "--use-pid-file=no", "--disable-shm=yes"])
            .arg(format!("--log-target=file:{}", log.display()))
            .arg("-L")
            .arg(format!("module-native-protocol-unix socket={} auth-anonymous=1", socket.display()))
            .arg("-L")
            .arg(format!("module-null-sink sink_name={NULL_SINK} rate={rate} channels=1 format=float32le norewinds=1"))
            .env("HOME", &dir)
            .env("XDG_RUNTIME_DIR", &dir)
            .env("XDG_CONFIG_HOME", &dir)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| device_err(format!("start pulseaudio: {e}")))?;
        let mut me = Self { child, server: format!("unix:{}", socket.display()), dir };
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            if let Ok(Some(status)) = me.child.try_wait() {
                return Err(device_err(format!("pulseaudio exited ({status}): {}", me.log_tail())));
            }
            let ok = socket.exists()
                && Command::new("pactl")
                    .args(["--server", &me.server, "info"])
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .status()
                    .is_ok_and(|s| s.success());
            if ok {
                return Ok(me);
            }
            if Instant::now() > deadline {
                return Err(device_err(format!("pulseaudio did not answer within 10 s: {}", me.log_tail())));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// The server's address, for `PULSE_SERVER` and `--server`.
    pub fn server(&self) -> &str {
        &self.server
    }

    /// The daemon's folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Underruns the server logged so far: a playback stream that ran dry ("Underrun on '…'",
    /// "Implicit underrun of '…'": protocol-native's debug lines; the daemon logs at debug).
    /// An unreadable log is an error naming it: counting it as no underruns would hide them.
    pub fn underruns(&self) -> Result<usize, AudioError> {
        let path = self.dir.join("pulseaudio.log");
        let log = std::fs::read(&path).map_err(|e| device_err(format!("{}: {e}", path.display())))?;
        let log = String::from_utf8_lossy(&log);
        Ok(log.matches("Implicit underrun of '").count() + log.matches("Underrun on '").count())
    }

    /// The last lines of the daemon's log, for an error (or why there are none).
    pub fn log_tail(&self) -> String {
        let path = self.dir.join("pulseaudio.log");
        match std::fs::read(&path) {
            Ok(log) => {
                let log = String::from_utf8_lossy(&log);
                let lines: Vec<&str> = log.lines().rev().take(5).collect();
                lines.into_iter().rev().collect::<Vec<_>>().join(" | ")
            }
            Err(e) => format!("no log ({}: {e})", path.display()),
        }
    }
}

impl Drop for PulseNullSink {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// `parec` recording a source (mono float at `rate`), every read time-stamped.
#[derive(Debug)]
pub struct MonitorCapture {
    child: Child,
    reader: Option<std::thread::JoinHandle<()>>,
    shared: Arc<Mutex<CaptureBuf>>,
    t0: Instant,
    rate: u32,
}

#[derive(Debug, Default)]
struct CaptureBuf {
    samples: Vec<f32>,
    reads: Vec<(f64, u64)>,
    error: Option<String>,
}

/// What [`MonitorCapture::stop`] returns.
#[derive(Debug, Clone)]
pub struct Captured {
    /// The samples, mono.
    pub samples: Vec<f32>,
    /// Every read: (returned at, s on the run's clock; samples so far).
    pub reads: Vec<(f64, u64)>,
}

impl MonitorCapture {
    /// Start `parec --server SERVER --device SOURCE` with 2 ms blocks; `t0` is the run's clock.
    pub fn start(server: &str, source: &str, rate: u32, t0: Instant) -> Result<Self, AudioError> {
        let exe = find_program("parec").ok_or_else(|| device_err("`parec` not found on PATH (Debian: pulseaudio-utils)"))?;
        let mut child = Command::new(exe)
            .args(["--server", server, "--device", source, "--raw", "--format=float32le", "--channels=1", "--latency-msec=2", "--process-time-msec=1"])
            .arg(format!("--rate={rate}"))
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| device_err(format!("start parec: {e}")))?;
        let mut out = child.stdout.take().ok_or_else(|| device_err("parec has no stdout"))?;
        let shared = Arc::new(Mutex::new(CaptureBuf::default()));
        let sh = Arc::clone(&shared);
        let reader = std::thread::Builder::new()
            .name("parec-reader".into())
            .spawn(move || {
                let mut buf = [0u8; 4096];
                let mut carry: Vec<u8> = Vec::with_capacity(4);
                loop {
                    match out.read(&mut buf) {
                        Ok(0) => break,
                        Ok(n) => {
                            let t = t0.elapsed().as_secs_f64();
                            carry.extend_from_slice(&buf[..n]);
                            let whole = carry.len() / 4 * 4;
                            let Ok(mut g) = sh.lock() else { break };
                            g.samples.extend(carry[..whole].chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])));
                            let total = g.samples.len() as u64;
                            g.reads.push((t, total));
                            drop(g);
                            carry.drain(..whole);
                        }
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                        Err(e) => {
                            if let Ok(mut g) = sh.lock() {
                                g.error = Some(e.to_string());
                            }
                            break;
                        }
                    }
                }
            })
            .map_err(|e| device_err(format!("parec reader thread: {e}")))?;
        Ok(Self { child, reader: Some(reader), shared, t0, rate })
    }

    /// Seconds of sound captured so far.
    pub fn captured_s(&self) -> f64 {
        self.shared.lock().map_or(0.0, |g| g.samples.len() as f64 / f64::from(self.rate))
    }

    /// The run's clock.
    pub fn t0(&self) -> Instant {
        self.t0
    }

    /// Stop parec and hand over what it recorded.
    pub fn stop(mut self) -> Result<Captured, AudioError> {
        let _ = self.child.kill();
        let _ = self.child.wait();
        if let Some(r) = self.reader.take() {
            r.join().map_err(|_| device_err("parec reader thread panicked"))?;
        }
        let mut g = self.shared.lock().map_err(|_| device_err("capture buffer poisoned"))?;
        if let Some(e) = g.error.take() {
            return Err(device_err(format!("reading parec: {e}")));
        }
        Ok(Captured { samples: std::mem::take(&mut g.samples), reads: std::mem::take(&mut g.reads) })
    }
}

impl Drop for MonitorCapture {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// What [`run_device_capture`] measured.
#[derive(Debug, Clone, Serialize)]
pub struct DeviceCaptureReport {
    /// Ticks played (the request rounded down to whole periods after the lead-in).
    pub ticks: u64,
    /// What the device sink reported (rate, channels, callback sizes, push → render).
    #[cfg(feature = "sound-device")]
    pub device: crate::sink::device::DeviceReport,
    /// How late ticks started after their 10 ms deadlines, ms: median and p99.
    pub tick_lateness_ms: [f64; 2],
    /// The capture checked against the script.
    pub analysis: CaptureAnalysis,
    /// Tick push → tone onset in the capture, ms: median and p99.
    pub latency_ms: [f64; 2],
}

/// The median and p99 of `v` (nearest rank).
pub fn median_p99(v: &[f64]) -> [f64; 2] {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let at = |p: f64| {
        if s.is_empty() {
            f64::NAN
        } else {
            s[((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1]
        }
    };
    [at(0.5), at(0.99)]
}

/// Play [`scripted_events`] for `ticks` ticks through the default sound device, with the tick
/// at absolute 10 ms deadlines as the game loop paces it, while `capture` records; then analyse.
///
/// The host's default device must play to the server `capture` records from: `PULSE_SERVER`
/// names it, for cpal's PulseAudio host and for ALSA's PulseAudio plug-in (which reads it when
/// the process first opens ALSA).
#[cfg(feature = "sound-device")]
pub fn run_device_capture(cfg: &CueConfig, host: Option<&str>, capture: MonitorCapture, ticks: u64) -> Result<DeviceCaptureReport, AudioError> {
    // Whole periods only, at least one, so that every tone the script starts is expected.
    let periods = (ticks.saturating_sub(LEAD_TICKS) / PERIOD_TICKS).max(1);
    let ticks = LEAD_TICKS + periods * PERIOD_TICKS;
    let t0 = capture.t0();
    // The capture is running before the device opens.
    let wait = Instant::now() + Duration::from_secs(5);
    while capture.captured_s() < 0.2 {
        if Instant::now() > wait {
            return Err(device_err("parec recorded nothing within 5 s"));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let (mut tx, out) = crate::open(cfg, &crate::SinkSpec::Device(host.map(str::to_string)))?;
    let tick = Duration::from_secs(1) / cfg.tick_hz;
    let mut push_s = Vec::with_capacity(ticks as usize + 1);
    let mut late_ms = Vec::with_capacity(ticks as usize + 1);
    let start = Instant::now() + Duration::from_millis(200);
    for k in 0..=ticks {
        let deadline = start + tick * k as u32;
        let now = Instant::now();
        if deadline > now {
            std::thread::sleep(deadline - now);
        }
        let woke = Instant::now();
        late_ms.push(woke.saturating_duration_since(deadline).as_secs_f64() * 1e3);
        push_s.push(woke.duration_since(t0).as_secs_f64());
        if k == ticks {
            tx.silence(k);
        } else {
            tx.on_tick(k, &scripted_events(k));
        }
    }
    std::thread::sleep(Duration::from_millis(500));
    drop(tx);
    let report = match out.finish()? {
        crate::OutputReport { device: Some(d), .. } => d,
        _ => return Err(device_err("the device sink gave no report")),
    };
    let captured = capture.stop()?;
    let rate = f64::from(cfg.sample_rate);
    if report.sample_rate != cfg.sample_rate {
        return Err(device_err(format!("the device ran at {} Hz, the capture at {} Hz", report.sample_rate, cfg.sample_rate)));
    }
    let clock = CaptureClock::from_reads(&captured.reads, rate).ok_or_else(|| device_err("parec delivered nothing"))?;
    let expected = expected_onsets(cfg, &push_s);
    let period_s = report.max_buffer_frames as f64 / rate;
    let tolerance = 2.0 * period_s + f64::from(cfg.ramp_ms) / 1000.0 + 0.002;
    let analysis = analyse(&captured.samples, clock, cfg, &expected, tolerance);
    let latency_ms = median_p99(&analysis.latency_ms);
    Ok(DeviceCaptureReport { ticks, device: report, tick_lateness_ms: median_p99(&late_ms), analysis, latency_ms })
}

/// The figures `fencing bench` reports under `audio.scheduling_latency.device_capture`: a
/// private null-sink daemon, then a `ticks`-tick scripted game through each of cpal's
/// PulseAudio and ALSA hosts at the config's `device_buffer_frames`, push → onset median and
/// p99, dropouts against the server's underruns. Sets `PULSE_SERVER` for this process (the ALSA
/// plug-in reads it when ALSA is first opened), so call it before anything else opens ALSA.
#[cfg(feature = "sound-device")]
pub fn device_capture_bench(cfg: &CueConfig, ticks: u64) -> serde_json::Value {
    use serde_json::json;
    let pulse = match PulseNullSink::start(cfg.sample_rate) {
        Ok(p) => p,
        Err(e) => return json!({ "measured": false, "reason": e.to_string() }),
    };
    std::env::set_var("PULSE_SERVER", pulse.server());
    let mut hosts = serde_json::Map::new();
    for host in ["pulseaudio", "alsa"] {
        let run = pulse.underruns().and_then(|before| {
            let c = MonitorCapture::start(pulse.server(), &format!("{NULL_SINK}.monitor"), cfg.sample_rate, Instant::now())?;
            let r = run_device_capture(cfg, Some(host), c, ticks)?;
            Ok((r, pulse.underruns()?.saturating_sub(before)))
        });
        let v = match run {
            Ok((r, underruns)) => json!({
                "latency_ms": { "n": r.analysis.latency_ms.len(), "median": r.latency_ms[0], "p99": r.latency_ms[1] },
                "tones": r.analysis.bursts,
                "expected": r.analysis.expected,
                "faults": r.analysis.faults.len(),
                "first_fault": r.analysis.faults.first(),
                "dropouts": r.analysis.dropouts,
                "server_underruns": underruns,
                "callback_frames_max": r.device.max_buffer_frames,
                "callback_scheduler": r.device.callback_scheduler,
                "push_to_render_mean_us": r.device.latency_mean_us,
                "tick_lateness_ms": { "median": r.tick_lateness_ms[0], "p99": r.tick_lateness_ms[1] },
            }),
            Err(e) => json!({ "measured": false, "reason": e.to_string() }),
        };
        hosts.insert(host.to_string(), v);
    }
    json!({
        "definition": "tick push -> onset of its tone in a PulseAudio null sink's monitor, recorded by parec (the server's mix, before any sound card's own latency)",
        "device_buffer_frames": cfg.device_buffer_frames,
        "ticks": ticks,
        "hosts": hosts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render_ticks;

    /// A capture made by the offline renderer (sample-exact tick timing), delayed by `delay`
    /// samples, with its reads arriving in 96-sample blocks `jitter(i)` seconds late.
    fn synthetic(cfg: &CueConfig, ticks: u64, delay: usize) -> (Vec<f32>, Vec<f64>, CaptureClock) {
        let events: Vec<TickEvents> = (0..ticks).map(scripted_events).collect();
        let track = render_ticks(cfg, &events).unwrap();
        let mut x = vec![0.0f32; delay];
        x.extend_from_slice(&track);
        x.extend(std::iter::repeat_n(0.0, 4800));
        let rate = f64::from(cfg.sample_rate);
        let push_s: Vec<f64> = (0..=ticks).map(|k| k as f64 / f64::from(cfg.tick_hz)).collect();
        let reads: Vec<(f64, u64)> = (1..=x.len() / 96)
            .map(|i| {
                let n = (i * 96) as u64;
                (n as f64 / rate + 0.0005 + 0.003 * ((i * 7919) % 13) as f64 / 13.0, n)
            })
            .collect();
        let clock = CaptureClock::from_reads(&reads, rate).unwrap();
        (x, push_s, clock)
    }

    #[test]
    fn a_clean_delayed_track_is_clean_with_its_delay_as_the_latency() {
        let cfg = CueConfig::default();
        let (x, push_s, clock) = synthetic(&cfg, 450, 1440); // 30 ms late
        let expected = expected_onsets(&cfg, &push_s);
        assert_eq!(expected.len(), 16);
        let a = analyse(&x, clock, &cfg, &expected, 0.012);
        assert!(a.faults.is_empty(), "{:?}", a.faults);
        assert_eq!(a.bursts, 16);
        assert_eq!(a.dropouts, 0);
        for l in &a.latency_ms {
            // The delay plus the fastest read's 0.5 ms delivery delay, which the lower envelope
            // cannot see (the figure is an upper bound by that much), plus the few samples the
            // raised-cosine attack takes to rise above the silence threshold.
            assert!((l - 30.5).abs() < 0.3, "latency {l} ms");
        }
        assert!(a.clock_drift_ppm.abs() < 1.0, "drift {}", a.clock_drift_ppm);
        assert!(a.max_step < a.click_bound);
    }

    #[test]
    fn a_dropout_a_click_a_wrong_tone_and_a_missing_tone_are_faults() {
        let cfg = CueConfig::default();
        let (x, push_s, clock) = synthetic(&cfg, 450, 0);
        let expected = expected_onsets(&cfg, &push_s);
        let b = bursts(&x, &cfg);
        // A 2 ms dropout in the middle of the third tone (an underrun the server filled with
        // silence) is a dropout, counted, and not a click of the tone.
        let mut y = x.clone();
        let mid = (b[2].start + b[2].end) / 2;
        y[mid..mid + 96].iter_mut().for_each(|v| *v = 0.0);
        let a = analyse(&y, clock, &cfg, &expected, 0.012);
        assert!(a.faults.is_empty(), "{:?}", a.faults);
        assert_eq!((a.dropouts, (a.dropout_ms * 1000.0).round()), (1, 2000.0));
        // A jump in the tone's phase (half a period) is a click.
        let mut y = x.clone();
        y[mid..b[2].end].iter_mut().for_each(|v| *v = -*v);
        let a = analyse(&y, clock, &cfg, &expected, 0.012);
        assert!(a.faults.iter().any(|f| f.contains("tone 2") && f.contains("click")), "{:?}", a.faults);
        assert_eq!(a.dropouts, 0);
        // A gap of 50 ms splits a tone: one tone too many.
        let mut y = x.clone();
        y[mid..mid + 2400].iter_mut().for_each(|v| *v = 0.0);
        let a = analyse(&y, clock, &cfg, &expected, 0.012);
        assert!(a.faults[0].contains("17 tones in the capture, 16 in the script"), "{:?}", a.faults);
        // A penalty tone replaced by the score's.
        let mut y = x.clone();
        let (s, e) = (b[1].start, b[1].end);
        let rate = f64::from(cfg.sample_rate);
        for (i, v) in y[s..e].iter_mut().enumerate() {
            *v = (v.abs() > 0.0) as u8 as f32 * cfg.level * (std::f64::consts::TAU * 440.0 * i as f64 / rate).sin() as f32;
        }
        let a = analyse(&y, clock, &cfg, &expected, 0.012);
        assert!(a.faults.iter().any(|f| f.contains("tone 1") && f.contains("300 Hz")), "{:?}", a.faults);
        // A tone that never sounded.
        let mut y = x.clone();
        y[b[4].start..b[4].end].iter_mut().for_each(|v| *v = 0.0);
        let a = analyse(&y, clock, &cfg, &expected, 0.012);
        assert!(!a.faults.is_empty());
        // Heard before it was pushed: the capture's clock 50 ms ahead of the tick's.
        let early = CaptureClock { origin_s: clock.origin_s - 0.05, ..clock };
        let a = analyse(&x, early, &cfg, &expected, 0.012);
        assert!(a.faults.iter().any(|f| f.contains("before its push")), "{:?}", a.faults);
    }

    #[test]
    fn the_clock_is_the_lower_envelope_and_sees_drift() {
        let rate = 48_000.0;
        // Reads 1 ms late, but one every ten is only 0.2 ms late: the envelope finds 0.2 ms.
        let reads: Vec<(f64, u64)> = (1..1000u64).map(|i| (i as f64 * 0.002 + if i % 10 == 0 { 0.0002 } else { 0.001 }, i * 96)).collect();
        let c = CaptureClock::from_reads(&reads, rate).unwrap();
        assert!((c.origin_s - 0.0002).abs() < 1e-9, "{}", c.origin_s);
        assert!(c.drift_ppm.abs() < 1e-3);
        // A sample clock 100 ppm slow against the monotonic clock.
        let slow: Vec<(f64, u64)> = (1..1000u64).map(|i| (i as f64 * 0.002 * (1.0 + 1e-4), i * 96)).collect();
        let c = CaptureClock::from_reads(&slow, rate).unwrap();
        assert!((c.drift_ppm - 100.0).abs() < 5.0, "drift {}", c.drift_ppm);
        assert!(CaptureClock::from_reads(&[], rate).is_none());
    }

    #[test]
    fn median_and_p99_are_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(median_p99(&v), [50.0, 99.0]);
        assert!(median_p99(&[]).iter().all(|x| x.is_nan()));
    }
}
