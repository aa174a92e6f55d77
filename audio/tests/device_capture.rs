//! The cues through a real audio stack (issue 22): the device sink (cpal → ALSA → ALSA's
//! PulseAudio plug-in) plays a scripted 20 s game's cues, its tick at absolute 10 ms deadlines,
//! into a private PulseAudio daemon's null sink; `parec` records the sink's monitor; the
//! recording must hold the 440 Hz tone on every score run and the 300 Hz tone on every penalty,
//! in order, silence between, no clicks or dropouts, each tone as long as its ticks, and none
//! heard before its tick pushed it. The latency from push to onset is printed (and written to
//! `$FENCING_AUDIO_CAPTURE_OUT` if set); it is a measurement, not asserted.
//!
//! Needs the `sound-device` feature and Debian's pulseaudio, pulseaudio-utils and
//! libasound2-plugins (`.ci/run` installs them and runs this test on its own, after the
//! workspace's tests, so that the machine's load is this test's). Off CI, a machine without
//! them skips with a message; under CI (`CI` set) that is a failure.

#![cfg(feature = "sound-device")]

use std::time::Instant;

use fencing_audio::capture::{run_device_capture, MonitorCapture, PulseNullSink, NULL_SINK};
use fencing_audio::CueConfig;

fn on_path(name: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(name).is_file()))
}

#[test]
fn a_scripted_games_cues_through_pulseaudio_are_heard_as_scripted() {
    let missing: Vec<&str> = ["pulseaudio", "parec", "pactl"].into_iter().filter(|p| !on_path(p)).collect();
    if !missing.is_empty() {
        let msg = format!("{missing:?} not on PATH (Debian: pulseaudio pulseaudio-utils libasound2-plugins)");
        assert!(std::env::var_os("CI").is_none(), "under CI the audio-stack test may not skip: {msg}");
        eprintln!("skipped: {msg}");
        return;
    }
    let frames: u32 = std::env::var("FENCING_AUDIO_CAPTURE_FRAMES").ok().map_or(CueConfig::default().device_buffer_frames, |v| v.parse().expect("FENCING_AUDIO_CAPTURE_FRAMES: frames"));
    let cfg = CueConfig { device_buffer_frames: frames, ..CueConfig::default() };
    let pulse = PulseNullSink::start(cfg.sample_rate).expect("start a private PulseAudio daemon");
    // ALSA's PulseAudio plug-in finds its server through PULSE_SERVER when the first stream
    // opens. This is the only test in this binary, so nothing reads the environment meanwhile.
    std::env::set_var("PULSE_SERVER", pulse.server());
    // Both ways a Linux lab machine plays: cpal's PulseAudio host (the pulse protocol, which
    // PipeWire's pipewire-pulse serves too) and its ALSA host through ALSA's PulseAudio plug-in.
    // Both hosts are played and written out before anything is asserted, so that a run at a
    // buffer size that fails still leaves its figures (FENCING_AUDIO_CAPTURE_FRAMES=256).
    let ticks = 2050; // 0.5 s of lead-in, then a 20 s round
    let mut runs = Vec::new();
    for host in ["pulseaudio", "alsa"] {
        let underruns_before = pulse.underruns().expect("the daemon's log");
        let capture = MonitorCapture::start(pulse.server(), &format!("{NULL_SINK}.monitor"), cfg.sample_rate, Instant::now())
            .expect("start parec on the null sink's monitor");
        let report = run_device_capture(&cfg, Some(host), capture, ticks).unwrap_or_else(|e| panic!("{host}: {e} (daemon log: {})", pulse.log_tail()));
        let underruns = pulse.underruns().expect("the daemon's log").saturating_sub(underruns_before);
        let mut shown = serde_json::to_value(&report).unwrap();
        shown["analysis"]["latency_ms"] = serde_json::json!(format!("{} values", report.analysis.latency_ms.len()));
        shown["analysis"]["duration_error_ms"] = serde_json::json!(format!("{} values", report.analysis.duration_error_ms.len()));
        println!("{host}: {}", serde_json::to_string_pretty(&shown).unwrap());
        println!("{host}: the server logged {underruns} underruns; the capture holds {} dropouts", report.analysis.dropouts);
        runs.push((host, underruns, report));
    }
    if let Some(out) = std::env::var_os("FENCING_AUDIO_CAPTURE_OUT") {
        let all: Vec<_> = runs.iter().map(|(h, u, r)| serde_json::json!({ "host": h, "server_underruns": u, "report": r })).collect();
        std::fs::write(out, serde_json::to_string_pretty(&all).unwrap()).unwrap();
    }
    for (host, underruns, report) in &runs {
        let a = &report.analysis;
        assert_eq!(a.expected, 80, "{host}: the script's tones");
        assert!(a.faults.is_empty(), "{host}: the capture differs from the script: {:#?}", a.faults);
        assert_eq!(a.bursts, a.expected, "{host}");
        // A dropout (silence inside a tone) is the server running dry, which this two-core
        // virtual machine's stalls can cause at any buffer size; each must be one the server
        // logged, so that none comes from the cue path itself.
        assert!(a.dropouts <= *underruns, "{host}: {} dropouts in the capture, {underruns} underruns in the server's log", a.dropouts);
        assert_eq!(report.device.host, *host);
        // Stream errors are printed, not asserted: ALSA's PulseAudio plug-in answers
        // `snd_pcm_avail_delay` with EIO now and then on this machine (hundreds of times in some
        // games, none in others) and cpal carries on; what reached the server is what the
        // capture checks above.
        println!("{host}: {} stream errors ({} underruns), the first {:?}", report.device.errors, report.device.xruns, report.device.first_error);
        assert_eq!(report.device.sample_rate, cfg.sample_rate, "{host}");
        // Every tick's message reached the callback (the last one silences).
        assert_eq!(report.device.msgs, report.ticks + 1, "{host}");
    }
}
