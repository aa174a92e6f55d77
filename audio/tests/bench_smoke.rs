//! `audio_bench` runs and reports every figure it promises (no time is asserted: DESIGN.md).

use fencing_audio::{audio_bench_with, BenchOptions};

#[test]
fn audio_bench_reports_latency_render_cost_and_the_buffer_assumption() {
    let v = audio_bench_with(&BenchOptions {
        simulated_ticks: 500,
        threaded_ticks: 30,
        render_blocks: 100,
        device_capture_ticks: 0,
        ..BenchOptions::default()
    });
    println!("{}", serde_json::to_string_pretty(&v).unwrap());
    assert_eq!(v["device_buffer"]["frames"], 256);
    let sim = &v["scheduling_latency"]["simulated"];
    // Phase-locked, a cue waits for the next 256-frame buffer: never more than one buffer.
    assert!(sim["samples"]["max"].as_f64().unwrap() < 256.0);
    assert_eq!(sim["samples"]["n"], 500);
    assert!(
        v["scheduling_latency"]["threaded"]["us"]["n"]
            .as_u64()
            .unwrap()
            >= 30
    );
    assert!(
        v["scheduling_latency"]["threaded"]["us"]["median"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(v["render_per_10ms_block"]["us"]["median"].as_f64().unwrap() > 0.0);
    assert!(v["tick_push"]["ns_per_push"]["median"].as_f64().unwrap() > 0.0);
    // The real audio stack is said to be not measured, and why.
    let dc = &v["scheduling_latency"]["device_capture"];
    assert_eq!(dc["measured"], false);
    assert!(dc["reason"].as_str().is_some_and(|r| !r.is_empty()));
}
