//! Measurements for `fencing bench`: how long a score event takes to reach the first rendered
//! sample, what rendering costs, and what the tick pays to push.
//!
//! Why these and how: the person hears a cue one device buffer or less after the buffer that
//! renders it starts, so the part this crate controls is push → first rendered sample, which is
//! bounded by the callback period. It is measured twice:
//!
//! - `simulated`: the tick and a device callback of `buffer_frames` run on one virtual sample
//!   clock through the real queue and [`RealtimeRenderer`]; deterministic, it shows the
//!   scheduling alone (the tick and the device phase-locked, as in a simulated run).
//! - `threaded`: a tick thread paced at 10 ms absolute deadlines and a callback thread paced at
//!   `buffer_frames / sample_rate` deadlines, on the wall clock, for `threaded_ticks` ticks;
//!   it adds the OS's wake-up jitter on this machine (2 shared cores), as a device thread would.
//!
//! No sound device is used: the buffer size is an assumption, stated in the output
//! (`device_buffer`), and the device sink reports the size it really got when one is used.

use std::time::{Duration, Instant};

use fencing_game::TickEvents;
use serde_json::{json, Value};

use crate::render::RealtimeRenderer;
use crate::schedule::cue_channel;
use crate::{Cue, CueConfig, CueSynth};

/// What [`audio_bench_with`] runs.
#[derive(Debug, Clone, Copy)]
pub struct BenchOptions {
    /// The cue config (its sample rate is the device's).
    pub cfg: CueConfig,
    /// The simulated device buffer, frames. Default 256 (5.33 ms at 48 kHz).
    pub buffer_frames: usize,
    /// Ticks in the simulated-clock run. Default 6000 (60 s).
    pub simulated_ticks: u64,
    /// Ticks in the wall-clock run. Default 200 (2 s).
    pub threaded_ticks: u64,
    /// 10 ms blocks timed for the render cost. Default 3000.
    pub render_blocks: usize,
    /// Ticks of the scripted game played through a real audio stack per host (feature
    /// `sound-device`, with PulseAudio installed; [`crate::capture`]). Default 1050 (10.5 s);
    /// 0 skips it.
    pub device_capture_ticks: u64,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            cfg: CueConfig::default(),
            buffer_frames: 256,
            simulated_ticks: 6000,
            threaded_ticks: 200,
            render_blocks: 3000,
            device_capture_ticks: 1050,
        }
    }
}

/// The audio figures with the default options (about 2.5 s, most of it the wall-clock run).
pub fn audio_bench() -> Value {
    audio_bench_with(&BenchOptions::default())
}

/// A busy, deterministic cue pattern: score runs, a penalty every ~1.3 s, a linger every ~4 s.
fn pattern(k: u64) -> TickEvents {
    let penalty = k % 131 == 60;
    let score = !penalty && (k % 50) < 30;
    TickEvents {
        score,
        penalty,
        linger: k % 397 == 200,
        delta: 0,
    }
}

fn pct(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

fn summary(mut v: Vec<f64>, unit_scale: f64) -> Value {
    v.sort_by(f64::total_cmp);
    let s = |x: f64| (x * unit_scale * 1000.0).round() / 1000.0;
    json!({ "n": v.len(), "median": s(pct(&v, 0.5)), "p99": s(pct(&v, 0.99)), "max": s(v.last().copied().unwrap_or(f64::NAN)) })
}

/// The audio figures as JSON (latency in µs and samples, render cost, push cost, assumptions).
pub fn audio_bench_with(o: &BenchOptions) -> Value {
    let cfg = o.cfg;
    if let Err(e) = cfg.validate() {
        return json!({ "error": e.to_string() });
    }
    let sr = f64::from(cfg.sample_rate);
    let b = o.buffer_frames.max(1);
    let buffer_ms = b as f64 / sr * 1e3;

    let sim = simulated(&cfg, b, o.simulated_ticks);
    let thr = threaded(&cfg, b, o.threaded_ticks);
    let us_per_sample = 1e6 / sr;
    let thr_p99_us = {
        let mut v = thr.0.clone();
        v.sort_by(f64::total_cmp);
        pct(&v, 0.99)
    };

    let render = render_cost(&cfg, o.render_blocks);
    let device_capture = device_capture(&cfg, o.device_capture_ticks);
    let push = push_cost(&cfg);

    json!({
        "device_buffer": {
            "frames": b,
            "ms": (buffer_ms * 1000.0).round() / 1000.0,
            "sample_rate": cfg.sample_rate,
            "assumed": true,
            "note": "no device is opened here; the device sink asks cpal for a fixed buffer of this size where the device allows and reports what it got",
        },
        "scheduling_latency": {
            "definition": "push of a tick's cue in the tick -> first sample of that cue rendered by the callback",
            "simulated": {
                "clock": "one virtual sample clock, tick and callback phase-locked",
                "us": summary(sim.clone(), us_per_sample),
                "samples": summary(sim, 1.0),
            },
            "threaded": {
                "clock": "wall clock: tick thread at 10 ms deadlines, callback thread at buffer-period deadlines",
                "us": summary(thr.0.clone(), 1.0),
                "samples": summary(thr.0.iter().map(|us| us / us_per_sample).collect(), 1.0),
                "callback_lateness_us": summary(thr.1, 1.0),
                "note": "the callback thread is an ordinary (not realtime-priority) thread: its wake-up lateness, reported beside, is the OS's and grows with the machine's load; a device thread at realtime priority sees less",
                "loadavg_1m": std::fs::read_to_string("/proc/loadavg").ok().and_then(|s| s.split_whitespace().next().and_then(|x| x.parse::<f64>().ok())),
                "dropped": thr.2,
            },
            "audible_estimate_p99_ms": ((thr_p99_us / 1000.0 + buffer_ms) * 1000.0).round() / 1000.0,
            "audible_estimate_note": "threaded p99 plus one buffer that the device plays out after the callback returns (double buffering); the device's own output latency comes on top",
            "target_ms": 10.0,
            "target_met": thr_p99_us <= 10_000.0,
            "device_capture": device_capture,
        },
        "render_per_10ms_block": render,
        "tick_push": push,
    })
}

/// Latency in samples of every message, with tick and callback on one virtual sample clock.
fn simulated(cfg: &CueConfig, b: usize, ticks: u64) -> Vec<f64> {
    let (mut tx, rx) = cue_channel(cfg.queue_capacity);
    let Ok(mut r) = RealtimeRenderer::new(cfg, rx) else {
        return Vec::new();
    };
    let mut buf = vec![0.0f32; b];
    let mut lat = Vec::with_capacity(ticks as usize);
    let mut next_tick = 0u64;
    let end = cfg.tick_start_sample(ticks);
    let mut cb = 0u64;
    while cb <= end {
        while next_tick < ticks && cfg.tick_start_sample(next_tick) <= cb {
            tx.on_tick(next_tick, &pattern(next_tick));
            next_tick += 1;
        }
        r.fill_with(&mut buf, |m| {
            lat.push((cb - cfg.tick_start_sample(m.tick)) as f64)
        });
        cb += b as u64;
    }
    lat
}

/// (latency µs per message, callback lateness µs, dropped) on the wall clock.
fn threaded(cfg: &CueConfig, b: usize, ticks: u64) -> (Vec<f64>, Vec<f64>, u64) {
    let (mut tx, rx) = cue_channel(cfg.queue_capacity);
    let Ok(mut r) = RealtimeRenderer::new(cfg, rx) else {
        return (Vec::new(), Vec::new(), 0);
    };
    let period = Duration::from_secs_f64(b as f64 / f64::from(cfg.sample_rate));
    let t0 = Instant::now() + Duration::from_millis(5);
    let cb = std::thread::spawn(move || {
        let mut buf = vec![0.0f32; b];
        let mut lat = Vec::with_capacity(4096);
        let mut late = Vec::with_capacity(4096);
        let mut pushed = Vec::with_capacity(64);
        let mut j = 0u32;
        loop {
            let due = t0 + period * j;
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
            late.push(Instant::now().saturating_duration_since(due).as_secs_f64() * 1e6);
            let done = r.is_abandoned_and_empty();
            pushed.clear();
            r.fill_with(&mut buf, |m| pushed.push(m.pushed_at));
            let rendered = Instant::now();
            lat.extend(
                pushed
                    .iter()
                    .map(|p| rendered.saturating_duration_since(*p).as_secs_f64() * 1e6),
            );
            if done {
                break;
            }
            j += 1;
        }
        (lat, late)
    });
    for k in 0..ticks {
        let due = t0 + Duration::from_millis(10) * (k as u32);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
        tx.on_tick(k, &pattern(k));
    }
    let dropped = tx.stats().dropped;
    drop(tx);
    match cb.join() {
        Ok((lat, late)) => (lat, late, dropped),
        Err(_) => (Vec::new(), Vec::new(), dropped),
    }
}

fn render_cost(cfg: &CueConfig, blocks: usize) -> Value {
    let Ok(mut s) = CueSynth::new(cfg) else {
        return Value::Null;
    };
    let n = (cfg.tick_start_sample(1)) as usize;
    let mut buf = vec![0.0f32; n.max(1)];
    let mut t = Vec::with_capacity(blocks);
    for k in 0..blocks as u64 {
        s.apply(Cue::from(pattern(k)));
        let a = Instant::now();
        s.render(&mut buf);
        t.push(a.elapsed().as_secs_f64() * 1e6);
        std::hint::black_box(&buf);
    }
    let mut sorted = t.clone();
    sorted.sort_by(f64::total_cmp);
    let median = pct(&sorted, 0.5);
    json!({
        "block_samples": n,
        "us": summary(t, 1.0),
        "share_of_real_time_median": (median / 1e4 * 1e6).round() / 1e6,
        "build_note": "the figure is from whatever profile fencing bench was built with",
    })
}

fn push_cost(cfg: &CueConfig) -> Value {
    let (mut tx, mut rx) = cue_channel(cfg.queue_capacity.max(128));
    let mut per_push_ns = Vec::with_capacity(200);
    let ev = pattern(3);
    let mut k = 0u64;
    for _ in 0..200 {
        let a = Instant::now();
        for _ in 0..100 {
            tx.on_tick(k, &ev);
            k += 1;
        }
        per_push_ns.push(a.elapsed().as_secs_f64() * 1e9 / 100.0);
        while rx.pop().is_some() {}
    }
    json!({ "ns_per_push": summary(per_push_ns, 1.0), "dropped": tx.stats().dropped })
}

#[cfg(feature = "sound-device")]
fn device_capture(cfg: &CueConfig, ticks: u64) -> Value {
    if ticks == 0 {
        return json!({ "measured": false, "reason": "device_capture_ticks = 0" });
    }
    crate::capture::device_capture_bench(cfg, ticks)
}

#[cfg(not(feature = "sound-device"))]
fn device_capture(_cfg: &CueConfig, _ticks: u64) -> Value {
    json!({ "measured": false, "reason": "built without the sound-device feature (cargo build --features sound-device; needs libasound2-dev, and pulseaudio at run time)" })
}
