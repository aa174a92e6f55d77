//! `fencing play` in real time against `fencing tracker` in another process: the loop runs
//! paced, receives every tracker sample, plays the cues into a WAV file and reports its
//! lateness. No wall-time figure is asserted: on a loaded machine the tails are the machine's.

use std::process::{Command, Stdio};

#[test]
fn play_runs_against_a_tracker_in_another_process() {
    let dir = tempfile::tempdir().unwrap();
    let service = format!("fencing/tracker/play-test-{}", std::process::id());
    let mut tracker = Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["tracker", "--duration", "20", "--service", &service, "--seed", "5"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let wav = dir.path().join("cues.wav");
    let out = Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["play", "--duration", "2", "--service", &service, "--audio", &format!("wav:{}", wav.display())])
        .output()
        .unwrap();
    let _ = tracker.kill();
    let _ = tracker.wait();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["ticks"].as_u64().unwrap() >= 200, "at least the 2 s round: {v}");
    assert!(v["tracker_received"].as_u64().unwrap() > 0);
    assert_eq!(v["tracker_lost"], 0, "no sample lost at 250 Hz");
    assert!(v["lateness"]["median_us"].is_number() && v["lateness"]["p99_us"].is_number());
    assert!(v["missed_deadlines"].is_number());
    assert_eq!(v["game"]["attacker"], "participant");
    assert_eq!(v["audio"]["dropped"], 0);
    assert!(std::fs::metadata(&wav).unwrap().len() > 44, "the cue track was written");
}

#[test]
fn play_without_a_tracker_says_so() {
    let out = Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["play", "--service", "fencing/tracker/nobody-here", "--wait-for-tracker", "0.5"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("no tracker sample") && e.contains("nobody-here"), "{e}");
}
