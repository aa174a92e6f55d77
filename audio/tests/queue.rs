//! The queue between the tick and the audio side: a full queue drops and counts, never blocks;
//! a gone reader is noticed; the realtime side gates a stale tone off; bad input is an error.

use std::sync::mpsc;
use std::time::Duration;

use fencing_audio::{
    cue_channel, AudioError, CueConfig, CueScheduler, LingerCue, Pushed, RealtimeRenderer, SinkSpec,
};
use fencing_game::TickEvents;

const SCORE: TickEvents = TickEvents {
    score: true,
    penalty: false,
    linger: false,
    delta: 1,
};

#[test]
fn a_full_queue_drops_and_counts_rather_than_blocks() {
    // On another thread with a deadline, so a blocking push fails the test instead of hanging it.
    let (done_tx, done_rx) = mpsc::channel();
    std::thread::spawn(move || {
        let (mut tx, mut rx) = cue_channel(8);
        let outcomes: Vec<Pushed> = (0..100).map(|k| tx.on_tick(k, &SCORE)).collect();
        let queued = outcomes.iter().filter(|p| **p == Pushed::Queued).count();
        let dropped = outcomes.iter().filter(|p| **p == Pushed::Dropped).count();
        let stats = tx.stats();
        // The first 8 are kept, in order; the rest were dropped.
        let kept: Vec<u64> = std::iter::from_fn(|| rx.pop()).map(|m| m.tick).collect();
        // Space again after draining.
        let again = tx.on_tick(100, &SCORE);
        done_tx.send((queued, dropped, stats, kept, again)).unwrap();
    });
    let (queued, dropped, stats, kept, again) = done_rx
        .recv_timeout(Duration::from_secs(30))
        .expect("push blocked");
    assert_eq!((queued, dropped), (8, 92));
    assert_eq!((stats.queued, stats.dropped, stats.capacity), (8, 92, 8));
    assert_eq!(kept, (0..8).collect::<Vec<_>>());
    assert_eq!(again, Pushed::Queued);
}

#[test]
fn a_gone_reader_is_noticed_and_pushes_drop() {
    let (mut tx, rx) = cue_channel(4);
    drop(rx);
    assert!(tx.is_abandoned());
    for k in 0..10 {
        tx.on_tick(k, &SCORE);
    }
    assert_eq!(tx.stats().queued + tx.stats().dropped, 10);
    assert_eq!(
        CueScheduler::disabled().on_tick(0, &SCORE),
        Pushed::Disabled
    );
}

#[test]
fn the_realtime_side_gates_a_stale_score_tone_off_and_counts_gaps() {
    let cfg = CueConfig::default();
    let (mut tx, rx) = cue_channel(16);
    let mut rt = RealtimeRenderer::new(&cfg, rx).unwrap();
    let mut buf = vec![0.0f32; 480];
    tx.on_tick(0, &SCORE);
    tx.on_tick(3, &SCORE); // ticks 1 and 2 lost
    rt.fill(&mut buf);
    assert!(buf.iter().any(|v| *v != 0.0));
    assert_eq!(rt.stats().gap_ticks, 2);
    // The loop stops talking: after stale_ms (50 ms) the tone is released.
    for _ in 0..8 {
        rt.fill(&mut buf);
    }
    assert_eq!(rt.stats().stale_timeouts, 1);
    assert!(buf.iter().all(|v| *v == 0.0));
}

#[test]
fn bad_config_and_sink_names_are_errors_not_panics() {
    let bad = [
        CueConfig {
            sample_rate: 0,
            ..CueConfig::default()
        },
        CueConfig {
            tick_hz: 0,
            ..CueConfig::default()
        },
        CueConfig {
            level: f32::NAN,
            ..CueConfig::default()
        },
        CueConfig {
            level: 2.0,
            ..CueConfig::default()
        },
        CueConfig {
            ramp_ms: 0.0,
            ..CueConfig::default()
        },
        CueConfig {
            score_hz: 30_000.0,
            ..CueConfig::default()
        },
        CueConfig {
            penalty_hz: -1.0,
            ..CueConfig::default()
        },
        CueConfig {
            penalty_hold_ms: f32::INFINITY,
            ..CueConfig::default()
        },
        CueConfig {
            linger: LingerCue::Chirp {
                from_hz: 600.0,
                to_hz: f32::NAN,
                duration_ms: 100.0,
            },
            ..CueConfig::default()
        },
        CueConfig {
            queue_capacity: 0,
            ..CueConfig::default()
        },
        CueConfig {
            stale_ms: -5.0,
            ..CueConfig::default()
        },
    ];
    for c in bad {
        let e = c.validate().unwrap_err();
        assert!(matches!(e, AudioError::Config { .. }), "{e}");
        assert!(fencing_audio::render_ticks(&c, &[SCORE]).is_err());
    }
    assert!(CueConfig::default().validate().is_ok());
    for s in ["", "wav:", "speaker", "WAV:x", "device:", "Device"] {
        assert!(s.parse::<SinkSpec>().is_err(), "{s}");
    }
    assert_eq!("none".parse::<SinkSpec>().unwrap(), SinkSpec::None);
    assert_eq!(
        "wav:/tmp/x.wav".parse::<SinkSpec>().unwrap(),
        SinkSpec::Wav("/tmp/x.wav".into())
    );
    assert_eq!("device".parse::<SinkSpec>().unwrap(), SinkSpec::Device(None));
    assert_eq!(
        "device:alsa".parse::<SinkSpec>().unwrap(),
        SinkSpec::Device(Some("alsa".into()))
    );
    // Without the sound-device feature the device is an error naming the feature.
    #[cfg(not(feature = "sound-device"))]
    assert!(matches!(
        fencing_audio::open(&CueConfig::default(), &SinkSpec::Device(None)),
        Err(AudioError::NoDeviceSupport)
    ));
    // With it, a host this build does not have is an error naming the hosts it has.
    #[cfg(feature = "sound-device")]
    {
        let e = fencing_audio::open(&CueConfig::default(), &SinkSpec::Device(Some("beeper".into())))
            .unwrap_err();
        let m = e.to_string();
        assert!(m.contains("host `beeper`") && m.contains("available here"), "{m}");
    }
    // A WAV path that cannot be created is an error naming it.
    let e = fencing_audio::write_wav("/nonexistent-dir/x.wav", &CueConfig::default(), &[SCORE])
        .unwrap_err();
    assert!(e.to_string().contains("/nonexistent-dir/x.wav"), "{e}");
    // Extreme tick indices do not overflow.
    let mut r = fencing_audio::OfflineRenderer::new(&CueConfig::default()).unwrap();
    let mut out = Vec::new();
    r.render_tick(0, SCORE.into(), &mut out);
    r.render_tick(0, SCORE.into(), &mut out); // a repeat: applied, nothing rendered
    assert_eq!(r.late_msgs(), 1);
    assert_eq!(CueConfig::default().tick_start_sample(u64::MAX), u64::MAX);
}

#[test]
fn the_config_round_trips_through_json_with_defaults() {
    let c: CueConfig =
        serde_json::from_str(r#"{ "score_hz": 500, "linger": { "kind": "silent" } }"#).unwrap();
    assert_eq!(c.score_hz, 500.0);
    assert_eq!(c.penalty_hz, 300.0);
    assert_eq!(c.linger, LingerCue::Silent);
    let back: CueConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
    assert_eq!(back, c);
    assert!(serde_json::from_str::<CueConfig>(r#"{ "scorehz": 500 }"#).is_err());
}

#[test]
fn a_one_tick_score_that_arrives_with_its_end_in_one_buffer_is_still_heard() {
    let cfg = CueConfig::default();
    let (mut tx, rx) = cue_channel(16);
    let mut rt = RealtimeRenderer::new(&cfg, rx).unwrap();
    let mut buf = vec![0.0f32; 256];
    // A late callback: tick 0 (score) and tick 1 (silent) are both waiting.
    tx.on_tick(0, &SCORE);
    tx.on_tick(1, &TickEvents::default());
    rt.fill(&mut buf);
    assert!(buf.iter().any(|v| *v != 0.0), "the one-tick score was lost");
    assert_eq!(rt.stats().held_scores, 1);
    // Released from the next buffer on.
    for _ in 0..3 {
        rt.fill(&mut buf);
    }
    assert!(buf.iter().all(|v| *v == 0.0));
}
