//! Shared by the audio tests: the scripted game, a Goertzel detector, a WAV reader.

#![allow(dead_code)]

use std::path::Path;

use fencing_game::TickEvents;

/// The scripted game: score on ticks 100..150, penalty on 200..203, silence elsewhere, 400 ticks.
pub fn scripted_game() -> Vec<TickEvents> {
    (0..400u32)
        .map(|k| {
            let score = (100..150).contains(&k);
            let penalty = (200..203).contains(&k);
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
        })
        .collect()
}

/// Amplitude of the component at `hz` in `x` (Goertzel; a pure tone of amplitude A at `hz`
/// over whole cycles gives A): the capture analysis's own detector.
pub fn tone_amp(x: &[f64], hz: f64, sample_rate: f64) -> f64 {
    fencing_audio::capture::tone_amp(x, hz, sample_rate)
}

/// A 16-bit mono WAV as samples scaled to full scale ±1, and its sample rate.
pub fn read_wav(path: &Path) -> (Vec<i16>, u32) {
    let mut r = hound::WavReader::open(path).expect("open wav");
    let spec = r.spec();
    assert_eq!(spec.channels, 1);
    assert_eq!(spec.bits_per_sample, 16);
    let s: Vec<i16> = r.samples::<i16>().map(|s| s.expect("sample")).collect();
    (s, spec.sample_rate)
}

pub fn to_f64(x: &[i16]) -> Vec<f64> {
    x.iter().map(|&v| f64::from(v) / 32767.0).collect()
}
