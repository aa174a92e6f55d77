//! The sound device through cpal (feature `sound-device`, off by default: on Linux it needs
//! ALSA's headers to build, and no test may depend on a machine having a sound card).
//!
//! The callback runs a [`RealtimeRenderer`] on the same queue the WAV sink drains: it pops every
//! waiting message, renders mono into a scratch buffer allocated before the stream starts, and
//! copies it to every channel. It records in atomics how late each message was when its first
//! sample was rendered (push → render) and the buffer sizes the device really asked for, so a
//! live session can report its own scheduling latency.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use cpal::traits::{DeviceTrait, HostTrait, StreamTrait};
use cpal::{BufferSize, FromSample, SampleFormat, SizedSample, StreamConfig, SupportedBufferSize};

use crate::render::RealtimeRenderer;
use crate::schedule::CueReceiver;
use crate::{AudioError, CueConfig};

/// The `SCHED_FIFO` priority the callback's thread asks for on its first call: below the game
/// loop's (80, `fencing_runtime::realtime::LOOP_PRIORITY`), so the cues can never delay a tick,
/// and above every ordinary thread and the sound server's own (PulseAudio runs its I/O threads at
/// `SCHED_RR` 5), so that a busy machine does not make the server run dry. Measured on this
/// machine (`tests/device_capture.rs`): as an ordinary thread the PulseAudio host's callback
/// underran the server a few times in a 20 s game, each a dropout heard as a click.
pub const CALLBACK_PRIORITY: i32 = 70;

/// The scratch buffer's size, frames; longer device buffers are rendered in pieces.
const SCRATCH_FRAMES: usize = 8192;

#[derive(Debug, Default)]
struct Shared {
    callbacks: AtomicU64,
    frames: AtomicU64,
    max_buffer_frames: AtomicU64,
    msgs: AtomicU64,
    /// Messages whose latency was timed (at most 64 per buffer; the rest of a late burst only counted).
    timed_msgs: AtomicU64,
    latency_sum_us: AtomicU64,
    latency_max_us: AtomicU64,
    errors: AtomicU64,
    xruns: AtomicU64,
    /// The first and the last stream error the host reported, as it worded them (the error
    /// callback is not the audio callback: it may allocate).
    first_error: std::sync::Mutex<Option<String>>,
    last_error: std::sync::Mutex<Option<String>>,
    output_latency_us: AtomicU64,
    /// The callback thread's scheduling: 0 not yet asked, > 0 the `SCHED_FIFO` priority
    /// granted, < 0 the errno of the refusal.
    realtime: std::sync::atomic::AtomicI64,
}

/// Ask for `SCHED_FIFO` at `priority` for the calling thread; the priority, or −errno.
#[cfg(target_os = "linux")]
fn raise_this_thread(priority: i32) -> i64 {
    let param = libc::sched_param { sched_priority: priority };
    // SAFETY: pid 0 is the calling thread; `param` is a valid sched_param that outlives the call.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc == 0 {
        i64::from(priority)
    } else {
        -i64::from(std::io::Error::last_os_error().raw_os_error().unwrap_or(libc::EINVAL).max(1))
    }
}

/// Elsewhere the callback stays on the host's own thread policy.
#[cfg(not(target_os = "linux"))]
fn raise_this_thread(_priority: i32) -> i64 {
    -i64::from(libc::ENOSYS)
}

/// What the device did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DeviceReport {
    /// The host (`alsa`, `pulseaudio`, …).
    pub host: String,
    /// The device's name.
    pub name: String,
    /// The rate the stream ran at, Hz.
    pub sample_rate: u32,
    /// Channels (the cue is copied to each).
    pub channels: u16,
    /// Buffer size asked for, frames (`None`: the device's default).
    pub requested_buffer_frames: Option<u32>,
    /// The largest buffer a callback was given, frames.
    pub max_buffer_frames: u64,
    /// Callbacks run.
    pub callbacks: u64,
    /// Frames rendered.
    pub frames: u64,
    /// Messages applied.
    pub msgs: u64,
    /// Mean push → first rendered sample, µs.
    pub latency_mean_us: f64,
    /// Largest push → first rendered sample, µs.
    pub latency_max_us: u64,
    /// The device's own callback → playback delay, last seen, µs (0 if it gives none).
    pub output_latency_us: u64,
    /// Stream errors reported, underruns among them.
    pub errors: u64,
    /// Underruns (and overruns) the host reported: the device ran out of samples.
    pub xruns: u64,
    /// The first stream error, as the host worded it.
    pub first_error: Option<String>,
    /// The last one.
    pub last_error: Option<String>,
    /// The callback thread's scheduling: `SCHED_FIFO 70`, or why not (it needs CAP_SYS_NICE,
    /// root or an rtprio limit; refused, the cues still play, on an ordinary thread).
    pub callback_scheduler: String,
}

/// An open output stream playing the cues.
pub struct DeviceSink {
    _stream: cpal::Stream,
    shared: Arc<Shared>,
    host: String,
    name: String,
    sample_rate: u32,
    channels: u16,
    requested_buffer_frames: Option<u32>,
}

impl std::fmt::Debug for DeviceSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DeviceSink")
            .field("name", &self.name)
            .field("sample_rate", &self.sample_rate)
            .finish_non_exhaustive()
    }
}

fn dev_err(what: &str, e: impl std::fmt::Display) -> AudioError {
    AudioError::Device(format!("{what}: {e}"))
}

impl DeviceSink {
    /// Open the default output device of `host` (cpal's default host when `None`: PulseAudio
    /// when a server answers, else ALSA) at `cfg.sample_rate` if it supports it (else at its own
    /// default rate), asking for `buffer_frames` per callback, and start playing.
    pub fn open(cfg: &CueConfig, rx: CueReceiver, buffer_frames: u32, host: Option<&str>) -> Result<Self, AudioError> {
        let host = match host {
            None => cpal::default_host(),
            Some(name) => {
                let id: cpal::HostId = name.parse().map_err(|e| {
                    let known: Vec<String> = cpal::available_hosts().iter().map(|h| h.to_string()).collect();
                    AudioError::Device(format!("host `{name}`: {e} (available here: {})", known.join(", ")))
                })?;
                cpal::host_from_id(id).map_err(|e| dev_err(&format!("host `{name}`"), e))?
            }
        };
        let host_name = host.id().to_string();
        let device = host
            .default_output_device()
            .ok_or_else(|| AudioError::Device(format!("host `{host_name}` has no default output device")))?;
        let name = device.to_string();
        let default = device
            .default_output_config()
            .map_err(|e| dev_err("default output config", e))?;
        let wanted: cpal::SampleRate = cfg.sample_rate;
        let chosen = device
            .supported_output_configs()
            .ok()
            .and_then(|mut it| {
                it.find(|c| {
                    c.sample_format() == default.sample_format()
                        && c.min_sample_rate() <= wanted
                        && wanted <= c.max_sample_rate()
                })
            })
            .map(|c| c.with_sample_rate(wanted))
            .unwrap_or(default);
        let format = chosen.sample_format();
        let requested_buffer_frames = match chosen.buffer_size() {
            SupportedBufferSize::Range { min, max } => Some(buffer_frames.clamp(*min, *max)),
            SupportedBufferSize::Unknown => None,
        };
        let mut sc: StreamConfig = chosen.config();
        sc.buffer_size = requested_buffer_frames.map_or(BufferSize::Default, BufferSize::Fixed);
        let mut rcfg = *cfg;
        rcfg.sample_rate = sc.sample_rate;
        let renderer = RealtimeRenderer::new(&rcfg, rx)?;
        let shared = Arc::new(Shared::default());
        let stream = match format {
            SampleFormat::F32 => build::<f32>(&device, &sc, renderer, &shared),
            SampleFormat::I16 => build::<i16>(&device, &sc, renderer, &shared),
            SampleFormat::U16 => build::<u16>(&device, &sc, renderer, &shared),
            SampleFormat::I32 => build::<i32>(&device, &sc, renderer, &shared),
            other => {
                return Err(AudioError::Device(format!(
                    "sample format {other} not supported"
                )))
            }
        }
        .map_err(|e| dev_err("build output stream", e))?;
        stream.play().map_err(|e| dev_err("start stream", e))?;
        Ok(Self {
            _stream: stream,
            shared,
            host: host_name,
            name,
            sample_rate: sc.sample_rate,
            channels: sc.channels,
            requested_buffer_frames,
        })
    }

    /// The figures so far.
    pub fn report(&self) -> DeviceReport {
        let s = &self.shared;
        let msgs = s.msgs.load(Ordering::Relaxed);
        let timed = s.timed_msgs.load(Ordering::Relaxed);
        DeviceReport {
            host: self.host.clone(),
            name: self.name.clone(),
            sample_rate: self.sample_rate,
            channels: self.channels,
            requested_buffer_frames: self.requested_buffer_frames,
            max_buffer_frames: s.max_buffer_frames.load(Ordering::Relaxed),
            callbacks: s.callbacks.load(Ordering::Relaxed),
            frames: s.frames.load(Ordering::Relaxed),
            msgs,
            latency_mean_us: if timed == 0 {
                0.0
            } else {
                s.latency_sum_us.load(Ordering::Relaxed) as f64 / timed as f64
            },
            latency_max_us: s.latency_max_us.load(Ordering::Relaxed),
            output_latency_us: s.output_latency_us.load(Ordering::Relaxed),
            errors: s.errors.load(Ordering::Relaxed),
            xruns: s.xruns.load(Ordering::Relaxed),
            first_error: s.first_error.lock().ok().and_then(|g| g.clone()),
            last_error: s.last_error.lock().ok().and_then(|g| g.clone()),
            callback_scheduler: match s.realtime.load(Ordering::Relaxed) {
                0 => "not yet run".into(),
                p if p > 0 => format!("SCHED_FIFO {p}"),
                e => format!(
                    "the host's own (SCHED_FIFO refused: {})",
                    std::io::Error::from_raw_os_error(i32::try_from(-e).unwrap_or(0))
                ),
            },
        }
    }

    /// Stop the stream and report.
    pub fn finish(self) -> DeviceReport {
        self.report()
    }
}

fn build<T>(
    device: &cpal::Device,
    sc: &StreamConfig,
    mut r: RealtimeRenderer,
    shared: &Arc<Shared>,
) -> Result<cpal::Stream, cpal::Error>
where
    T: SizedSample + FromSample<f32> + Send + 'static,
{
    let channels = usize::from(sc.channels.max(1));
    let mut mono = vec![0.0f32; SCRATCH_FRAMES];
    let s = Arc::clone(shared);
    let e = Arc::clone(shared);
    let mut raised = false;
    device.build_output_stream(
        *sc,
        move |data: &mut [T], info: &cpal::OutputCallbackInfo| {
            if !raised {
                raised = true;
                s.realtime.store(raise_this_thread(CALLBACK_PRIORITY), Ordering::Relaxed);
            }
            let frames = data.len() / channels;
            let mut done = 0;
            let mut msgs = 0u64;
            let mut timed = 0u64;
            let mut sum_us = 0u64;
            let mut max_us = 0u64;
            let mut pushed = [None::<Instant>; 64];
            while done < frames {
                let n = (frames - done).min(mono.len());
                let buf = &mut mono[..n];
                let mut k = 0usize;
                r.fill_with(buf, |m| {
                    if k < pushed.len() {
                        pushed[k] = Some(m.pushed_at);
                    }
                    k += 1;
                });
                msgs += k as u64;
                let rendered = Instant::now();
                for p in pushed.iter_mut().take(k.min(64)) {
                    if let Some(t) = p.take() {
                        let us = rendered.saturating_duration_since(t).as_micros() as u64;
                        sum_us += us;
                        max_us = max_us.max(us);
                        timed += 1;
                    }
                }
                for (i, v) in buf.iter().enumerate() {
                    let x = T::from_sample(*v);
                    for c in 0..channels {
                        if let Some(d) = data.get_mut((done + i) * channels + c) {
                            *d = x;
                        }
                    }
                }
                done += n;
            }
            let ts = info.timestamp();
            let d = ts.playback.duration_since(ts.callback);
            s.output_latency_us
                .store(d.as_micros() as u64, Ordering::Relaxed);
            s.callbacks.fetch_add(1, Ordering::Relaxed);
            s.frames.fetch_add(frames as u64, Ordering::Relaxed);
            s.max_buffer_frames
                .fetch_max(frames as u64, Ordering::Relaxed);
            s.msgs.fetch_add(msgs, Ordering::Relaxed);
            s.timed_msgs.fetch_add(timed, Ordering::Relaxed);
            s.latency_sum_us.fetch_add(sum_us, Ordering::Relaxed);
            s.latency_max_us.fetch_max(max_us, Ordering::Relaxed);
        },
        move |err: cpal::Error| {
            e.errors.fetch_add(1, Ordering::Relaxed);
            if err.kind() == cpal::ErrorKind::Xrun {
                e.xruns.fetch_add(1, Ordering::Relaxed);
            }
            let text = format!("{:?}: {err}", err.kind());
            if let Ok(mut g) = e.first_error.lock() {
                g.get_or_insert_with(|| text.clone());
            }
            if let Ok(mut g) = e.last_error.lock() {
                *g = Some(text);
            }
        },
        None,
    )
}
