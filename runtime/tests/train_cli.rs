//! `fencing train` end to end on the smoke preset: every stage runs, the library it writes
//! loads, and a run killed mid-way (SIGKILL) resumes from its checkpoints to exactly the
//! policies of a run that was never interrupted.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use fencing_policies::onnx::OnnxPolicy;
use fencing_policies::{Library, Role};

fn train(out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fencing")).args(["train", "--preset", "smoke", "--quiet", "--json", "--out"]).arg(out).output().unwrap()
}

fn onnx_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "onnx"))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    files.sort();
    files
}

#[test]
fn smoke_pipeline_runs_every_stage_and_a_killed_run_resumes_to_the_same_policies() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let out = train(&whole);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();

    // Phase one: 2 iterations × (1 + 1) updates; phase two: 4 runs × 1 iteration × (1 + 1).
    let log = fencing_runtime::train::read_log(&whole.join("training-log.jsonl")).unwrap();
    assert_eq!(log.len(), 4 + 4 * 2);
    assert_eq!(log.iter().filter(|l| l.phase == 1 && l.trainee == Role::Attacker).count(), 2);
    assert!(log.iter().all(|l| l.stats.samples > 0 && l.games == 2));
    assert_eq!(summary["updates"], 12);

    // Three distinct phase-two runs became characterized-1..3.
    let mut runs: Vec<u64> = summary["characterized_runs"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    runs.sort();
    runs.dedup();
    assert_eq!(runs.len(), 3);
    assert!(runs.iter().all(|&r| r < 4));

    // The library loads, every trained file passes the contract with its role, and the
    // evaluation covers the heuristic and the four trained defenders against every strategy.
    let library = Library::load(&whole.join("library")).unwrap();
    // A trained attacker that is a copy of the warm-start one (a phase-two run's last block can
    // draw version 0 of its history) is written as one, and only then.
    library.check_copies().unwrap();
    let arena = fencing_game::Arena::default();
    for name in fencing_runtime::train::trained_names() {
        library.instantiate(name, Role::Defender, &arena, 0.01).unwrap_or_else(|e| panic!("{name}: {e}"));
        library.instantiate(&format!("{name}-attacker"), Role::Attacker, &arena, 0.01).unwrap_or_else(|e| panic!("{name}-attacker: {e}"));
        let p = OnnxPolicy::load(&whole.join("library").join(format!("{name}.onnx"))).unwrap();
        assert_eq!(p.metadata().role, Role::Defender);
        assert!(p.metadata().all.iter().any(|(k, v)| k == "fencing.training_seed" && v == "1"));
    }
    // Five defenders (the heuristic and four trained) against six scripted strategies and the
    // person model.
    let evaluation = summary["evaluation"].as_array().unwrap();
    assert_eq!(evaluation.len(), 5 * 7);
    assert_eq!(evaluation.iter().filter(|r| r["attacker"] == "person").count(), 5);
    for f in ["training.svg", "style.svg"] {
        let svg = std::fs::read_to_string(whole.join("figures").join(f)).unwrap();
        assert!(svg.starts_with("<svg") && !svg.contains("figure not drawn"), "{f}");
    }
    // `fencing policy check` reads an exported file.
    let check = Command::new(env!("CARGO_BIN_EXE_fencing")).args(["policy", "check"]).arg(whole.join("library/characterized-1.onnx")).output().unwrap();
    assert!(check.status.success() && String::from_utf8_lossy(&check.stdout).contains("role: defender"));

    // The same run, killed once its first phase-two run has a checkpoint, then resumed.
    let killed = dir.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["train", "--preset", "smoke", "--quiet", "--out"])
        .arg(&killed)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let marker = killed.join("checkpoints/phase-two-run-0.json");
    let start = Instant::now();
    while !marker.exists() {
        assert!(start.elapsed() < Duration::from_secs(300), "no phase-two checkpoint after 300 s");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(!killed.join("summary.json").exists(), "the killed run must not have finished");
    let resumed = train(&killed);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    let a = onnx_files(&whole.join("library"));
    let b = onnx_files(&killed.join("library"));
    assert_eq!(a.len(), 8);
    assert_eq!(a, b, "the resumed run's policies differ from the uninterrupted run's");
    assert_eq!(fencing_runtime::train::read_log(&killed.join("training-log.jsonl")).unwrap().len(), log.len());
}

#[test]
fn a_run_directory_refuses_another_configuration() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("config.json"), serde_json::to_vec(&fencing_runtime::train::TrainConfig::smoke(99)).unwrap()).unwrap();
    let out = train(dir.path());
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("config.json") && e.contains("another configuration"), "{e}");

    let bad = Command::new(env!("CARGO_BIN_EXE_fencing")).args(["train", "--preset", "huge", "--out"]).arg(dir.path().join("x")).output().unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--preset `huge`"));
}
