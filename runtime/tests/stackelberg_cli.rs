//! `fencing stackelberg` end to end on its smoke preset: a run trained in two sessions (with a
//! game on record past its checkpoint, as a kill leaves it) ends exactly where an uninterrupted
//! run does; a folder of another configuration is refused by name; the attacker is evaluated
//! against the heuristic (and the evaluation kept in the run folder); the figures and table are
//! written from run folders; either agent exports as an ONNX policy the contract accepts.

use std::path::Path;
use std::process::{Command, Output};

fn fencing(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fencing")).args(args).output().unwrap()
}

fn train(out: &Path, configuration: &str, games: &str) -> Output {
    fencing(&["stackelberg", "train", "--preset", "smoke", "--seed", "4", "--configuration", configuration, "--games", games, "--json", "--out", out.to_str().unwrap()])
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// games.jsonl without its wall times (which differ from run to run).
fn games(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("games.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_s");
            v
        })
        .collect()
}

#[test]
fn a_run_resumed_after_a_kill_ends_where_an_uninterrupted_run_does() {
    let root = std::env::temp_dir().join(format!("fencing-stackelberg-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (straight, parts) = (root.join("straight"), root.join("parts"));

    let report: serde_json::Value = serde_json::from_str(&ok(&train(&straight, "la1-50", "2"))).unwrap();
    assert_eq!(report["games"], 2);
    assert!(report["updates"].as_u64().unwrap() > 0, "the smoke run updates: {report}");

    ok(&train(&parts, "la1-50", "1"));
    // A game logged after the last checkpoint, as a kill between the two leaves it.
    let log = parts.join("games.jsonl");
    let text = std::fs::read_to_string(&log).unwrap();
    std::fs::write(&log, format!("{text}{}", text.lines().last().unwrap().replace("\"game\":0", "\"game\":1") + "\n")).unwrap();
    let resumed: serde_json::Value = serde_json::from_str(&ok(&train(&parts, "la1-50", "2"))).unwrap();
    assert_eq!(resumed["played_now"], 1, "the game past the checkpoint is played again: {resumed}");

    assert_eq!(games(&straight), games(&parts), "the same games");
    assert_eq!(games(&straight).len(), 2);
    assert_eq!(std::fs::read(straight.join("checkpoint.json")).unwrap(), std::fs::read(parts.join("checkpoint.json")).unwrap(), "the same networks");
    assert_eq!(std::fs::read(straight.join("buffer.bin")).unwrap(), std::fs::read(parts.join("buffer.bin")).unwrap(), "the same buffer");

    let other = train(&parts, "normal", "2");
    assert!(!other.status.success());
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(err.contains("config.json") && err.contains("another run"), "{err}");

    let e: serde_json::Value = serde_json::from_str(&ok(&fencing(&["stackelberg", "evaluate", "--run", straight.to_str().unwrap(), "--games", "2"]))).unwrap();
    assert_eq!(e["defender"], "heuristic");
    assert_eq!(e["scores"].as_array().unwrap().len(), 2);
    assert_eq!(e["strikes"].as_array().unwrap().len(), 2);
    let kept: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(straight.join("evaluation-heuristic.json")).unwrap()).unwrap();
    assert_eq!(kept, e, "the evaluation is kept in the run folder as printed");

    // The figures and table of the two runs (one configuration and seed, one evaluated).
    let figs = root.join("figures");
    let table = ok(&fencing(&["stackelberg", "figures", "--out", figs.to_str().unwrap(), straight.to_str().unwrap(), parts.to_str().unwrap()]));
    assert!(table.contains("| la1-50 | 2 | 2 |"), "{table}");
    for f in ["fig-5-3-protector-score.svg", "fig-4-1a-attacker-score.svg", "fig-4-1b-attacker-strikes.svg", "table.md", "table.json"] {
        assert!(figs.join(f).is_file(), "{f}");
    }

    for (role, contract) in [("attacker", "attacker"), ("protector", "defender")] {
        let file = root.join(format!("{role}.onnx"));
        ok(&fencing(&["stackelberg", "export", "--run", straight.to_str().unwrap(), "--role", role, "--name", "st-test", "--out", file.to_str().unwrap()]));
        let check: serde_json::Value = serde_json::from_str(&ok(&fencing(&["policy", "check", file.to_str().unwrap(), "--json"]))).unwrap();
        assert_eq!(check["role"], contract, "{check}");
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_configuration_that_is_not_one_is_refused() {
    let dir = std::env::temp_dir().join(format!("fencing-stackelberg-bad-{}", std::process::id()));
    let o = train(&dir, "la2-50", "1");
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("la2-50"));
    let o = train(&dir, "la0-x", "1");
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("la0-x"));
    // A discount factor that is no discount is refused by name.
    let o = fencing(&["stackelberg", "train", "--preset", "smoke", "--gamma", "1", "--out", dir.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("gamma 1"), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_pretraining_holds_each_rounds_other_agent_and_the_coevolution_starts_from_it() {
    let root = std::env::temp_dir().join(format!("fencing-stackelberg-pre-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let pre = root.join("pre");
    let out = ok(&fencing(&["stackelberg", "pretrain", "--preset", "smoke", "--games", "1", "--seed", "6", "--out", pre.to_str().unwrap()]));
    assert!(out.contains("2-protector"), "{out}");
    let learner = |round: &str| -> serde_json::Value { serde_json::from_slice::<serde_json::Value>(&std::fs::read(pre.join(round).join("checkpoint.json")).unwrap()).unwrap()["learner"].clone() };
    let rounds = ["1-attacker", "1-protector", "2-attacker", "2-protector"];
    for pair in rounds.windows(2) {
        let (before, after) = (learner(pair[0]), learner(pair[1]));
        let learns = if pair[1].ends_with("attacker") { "attacker" } else { "protector" };
        let held = if learns == "attacker" { "protector" } else { "attacker" };
        assert_eq!(before[held], after[held], "{}: the {held} is held", pair[1]);
        assert_ne!(before[learns], after[learns], "{}: the {learns} learns", pair[1]);
    }
    let config: serde_json::Value = serde_json::from_slice(&std::fs::read(pre.join("1-protector").join("config.json")).unwrap()).unwrap();
    assert_eq!(config["batch"], 32, "the smoke preset's batch (full: the seed's 100)");
    assert_eq!(config["configuration"], "br-protector");

    let co = root.join("co");
    let from = pre.join("2-protector");
    ok(&fencing(&["stackelberg", "train", "--preset", "smoke", "--configuration", "la0-500", "--from", from.to_str().unwrap(), "--out", co.to_str().unwrap()]));
    let config: serde_json::Value = serde_json::from_slice(&std::fs::read(co.join("config.json")).unwrap()).unwrap();
    assert_eq!((config["random_steps"].as_u64(), config["learning_rate"].as_f64()), (Some(0), Some(8e-5)), "the seed's co-evolution: {config}");
    assert_eq!(std::fs::read_to_string(co.join("games.jsonl")).unwrap().lines().count(), 2);
    // A pre-training of a bat-moving attacker is not the start of a two-arm run.
    let arm = fencing(&["stackelberg", "train", "--preset", "smoke", "--configuration", "la0-500", "--attacker-body", "arm", "--from", from.to_str().unwrap(), "--out", root.join("co-arm").to_str().unwrap()]);
    assert!(!arm.status.success());
    let err = String::from_utf8_lossy(&arm.stderr);
    assert!(err.contains("attacker body `bat`") && err.contains("`arm`"), "{err}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_run_of_two_arms_records_its_attacker_body_and_is_evaluated_and_exported_with_it() {
    let dir = std::env::temp_dir().join(format!("fencing-stackelberg-arm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = dir.join("run");
    ok(&fencing(&["stackelberg", "train", "--preset", "smoke", "--seed", "2", "--configuration", "la1-50", "--games", "1", "--attacker-body", "arm", "--gamma", "0.99", "--out", run.to_str().unwrap()]));
    let config: serde_json::Value = serde_json::from_slice(&std::fs::read(run.join("config.json")).unwrap()).unwrap();
    assert_eq!(config["attacker_body"], "arm");
    assert_eq!(config["gamma"], 0.99);
    let g = games(&run);
    assert_eq!(g.len(), 1);
    // The attacker's arm cannot cross its safety line, so a game of two arms is a game (it was
    // played to its end: its record has a score), not an abort.
    assert!(g[0]["attacker_score"].is_i64(), "{:?}", g[0]);
    let e: serde_json::Value = serde_json::from_str(&ok(&fencing(&["stackelberg", "evaluate", "--run", run.to_str().unwrap(), "--games", "1"]))).unwrap();
    assert_eq!(e["scores"].as_array().map(Vec::len), Some(1));
    let onnx = dir.join("attacker.onnx");
    ok(&fencing(&["stackelberg", "export", "--run", run.to_str().unwrap(), "--role", "attacker", "--name", "arm-attacker", "--out", onnx.to_str().unwrap()]));
    let bytes = std::fs::read(&onnx).unwrap();
    assert!(bytes.windows(b"attacker_body".len()).any(|w| w == b"attacker_body"), "the export names its body");
    let _ = std::fs::remove_dir_all(&dir);
}
