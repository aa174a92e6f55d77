//! One error type for the crate, so that every outside input (a config file, a WAV path, a sound
//! device that is missing) ends as a value the caller can print rather than a panic.

use std::path::PathBuf;

/// What can go wrong in the cue path. The tick-side call never returns one: it counts instead.
#[derive(Debug, thiserror::Error)]
pub enum AudioError {
    /// A [`crate::CueConfig`] field out of range.
    #[error("audio config field `{field}` = {value}: {reason}")]
    Config {
        /// The field's name, as in a TOML file.
        field: &'static str,
        /// The offending value, printed.
        value: String,
        /// What it must be instead.
        reason: &'static str,
    },
    /// Creating or writing a WAV file failed.
    #[error("WAV file {path}: {source}")]
    Wav {
        /// The file.
        path: PathBuf,
        /// What hound reported.
        source: hound::Error,
    },
    /// A sink name that is not `none`, `device`, `device:HOST` or `wav:PATH`.
    #[error("audio sink `{0}`: expected `none`, `device`, `device:HOST` (alsa, pulseaudio) or `wav:PATH`")]
    SinkName(String),
    /// The sound device was asked for but this build has no `sound-device` feature.
    #[error("the sound device needs fencing-audio built with the `sound-device` feature (cpal; ALSA headers on Linux)")]
    NoDeviceSupport,
    /// The sound device could not be opened or started.
    #[error("sound device: {0}")]
    Device(String),
    /// A sink thread ended abnormally.
    #[error("audio sink thread: {0}")]
    Thread(String),
}
