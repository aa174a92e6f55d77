//! Where the cues go: nowhere, a WAV file, or the sound device.
//!
//! Why three and why chosen at run time: a study session plays to the room (the device), every
//! simulated or recorded game can leave a cue track that a test or a person can check (WAV),
//! and a tournament of thousands of fast games wants no audio at all (none). The tick sees the
//! same [`CueScheduler`] in every case; [`open`] pairs it with the chosen back end.

pub mod wav;

#[cfg(feature = "sound-device")]
pub mod device;

use std::path::PathBuf;
use std::str::FromStr;

use crate::schedule::{cue_channel, CueScheduler};
use crate::{AudioError, CueConfig};

pub use wav::{write_wav, WavReport, WavSink, WavSinkThread};

/// Which sink, as a command line names it: `none`, `device`, `device:HOST`, or `wav:PATH`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SinkSpec {
    /// No audio: the scheduler is disabled and costs nothing.
    None,
    /// A 16-bit mono WAV file of the cue track, rendered sample-accurately by tick index.
    Wav(PathBuf),
    /// The default output device of a host (`device:alsa`, `device:pulseaudio`; `device` alone
    /// is cpal's default host: PulseAudio when a server answers, else ALSA). Needs the
    /// `sound-device` feature.
    Device(Option<String>),
}

impl FromStr for SinkSpec {
    type Err = AudioError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "none" => Ok(SinkSpec::None),
            "device" => Ok(SinkSpec::Device(None)),
            _ => {
                if let Some(p) = s.strip_prefix("wav:").filter(|p| !p.is_empty()) {
                    Ok(SinkSpec::Wav(PathBuf::from(p)))
                } else if let Some(h) = s.strip_prefix("device:").filter(|h| !h.is_empty()) {
                    Ok(SinkSpec::Device(Some(h.to_string())))
                } else {
                    Err(AudioError::SinkName(s.to_string()))
                }
            }
        }
    }
}

/// The audio side of an open sink. Keep it alive for the game; [`CueOutput::finish`] after the
/// last tick (a WAV sink writes its tail and closes the file).
#[derive(Debug)]
pub enum CueOutput {
    /// Nothing.
    None,
    /// A thread draining the queue into a WAV file.
    Wav(WavSinkThread),
    /// The sound device's stream (not `Send` on every platform: keep it on the thread that opened it).
    #[cfg(feature = "sound-device")]
    Device(device::DeviceSink),
}

/// What a sink did, for a game's summary.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OutputReport {
    /// `none`, `wav` or `device`.
    pub sink: &'static str,
    /// The WAV file written, if any.
    pub wav: Option<WavReport>,
    /// The device's figures, if any.
    #[cfg(feature = "sound-device")]
    pub device: Option<device::DeviceReport>,
}

impl CueOutput {
    /// Stop and report. The scheduler should be dropped or silent by now.
    pub fn finish(self) -> Result<OutputReport, AudioError> {
        match self {
            CueOutput::None => Ok(OutputReport {
                sink: "none",
                wav: None,
                #[cfg(feature = "sound-device")]
                device: None,
            }),
            CueOutput::Wav(t) => Ok(OutputReport {
                sink: "wav",
                wav: Some(t.finish()?),
                #[cfg(feature = "sound-device")]
                device: None,
            }),
            #[cfg(feature = "sound-device")]
            CueOutput::Device(d) => Ok(OutputReport {
                sink: "device",
                wav: None,
                device: Some(d.finish()),
            }),
        }
    }
}

/// Open a sink: the scheduler for the tick and the audio side to keep alive.
pub fn open(cfg: &CueConfig, spec: &SinkSpec) -> Result<(CueScheduler, CueOutput), AudioError> {
    cfg.validate()?;
    match spec {
        SinkSpec::None => Ok((CueScheduler::disabled(), CueOutput::None)),
        SinkSpec::Wav(path) => {
            let (tx, rx) = cue_channel(cfg.queue_capacity);
            let sink = WavSink::create(path, cfg, rx)?;
            Ok((tx, CueOutput::Wav(WavSinkThread::spawn(sink)?)))
        }
        #[cfg(feature = "sound-device")]
        SinkSpec::Device(host) => {
            let (tx, rx) = cue_channel(cfg.queue_capacity);
            Ok((
                tx,
                CueOutput::Device(device::DeviceSink::open(
                    cfg,
                    rx,
                    cfg.device_buffer_frames,
                    host.as_deref(),
                )?),
            ))
        }
        #[cfg(not(feature = "sound-device"))]
        SinkSpec::Device(_) => Err(AudioError::NoDeviceSupport),
    }
}
