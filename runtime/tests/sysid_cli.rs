//! `fencing sysid` end to end on its smoke preset: an excitation, a recording of it on the
//! simulated arm with other parameters, a fit that writes a loadable parameter file, its
//! report and its figure; the parameter file drives `fencing simulate`; bad input is refused
//! by name.

use std::path::Path;
use std::process::{Command, Output};

fn fencing(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fencing")).args(args).output().unwrap()
}

fn ok(out: &Output) -> String {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn excite_record_fit_and_load() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let excitation = d.join("e.csv");
    ok(&fencing(&["sysid", "excite", "--out", s(&excitation), "--duration-s", "1", "--seed", "2"]));
    let truth = d.join("truth.toml");
    ok(&fencing(&["sysid", "defaults", "--out", s(&truth)]));
    let text = std::fs::read_to_string(&truth).unwrap().replace("kp_linear_n_per_m = 1000.0", "kp_linear_n_per_m = 1500.0");
    std::fs::write(&truth, text).unwrap();
    std::fs::create_dir_all(d.join("fit")).unwrap();
    let recording = d.join("fit/r.csv");
    let printed = ok(&fencing(&["sysid", "record", "--commands", s(&excitation), "--out", s(&recording), "--arm-params", s(&truth), "--noise-bat-m", "1e-4"]));
    assert!(printed.contains("100 steps"), "{printed}");
    // A recording is never overwritten.
    let again = fencing(&["sysid", "record", "--commands", s(&excitation), "--out", s(&recording)]);
    assert!(!again.status.success() && String::from_utf8_lossy(&again.stderr).contains("r.csv"));

    let params = d.join("fitted.toml");
    let printed = ok(&fencing(&["sysid", "fit", "--recordings", s(&d.join("fit")), "--out", s(&params), "--preset", "smoke", "--truth", s(&truth), "--fit", "gains"]));
    assert!(printed.contains("noise floor"), "{printed}");
    let work = d.join("fitted.fit");
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(work.join("fit.json")).unwrap()).unwrap();
    assert_eq!(report["evaluations"], 18, "three generations of six");
    assert_eq!(report["truth"].as_array().unwrap().len(), 26, "every parameter against the truth");
    assert!(report["best"]["cost_mm2"].as_f64().unwrap() <= report["start_cost_mm2"].as_f64().unwrap());
    assert!(std::fs::read_to_string(work.join("trajectory-r.svg")).unwrap().starts_with("<svg"));
    assert!(std::fs::read_to_string(work.join("evaluations.jsonl")).unwrap().lines().count() == 18);
    // The fitted file drives the simulated arm of `fencing simulate`.
    let sim = ok(&fencing(&["simulate", "--games", "1", "--seed", "1", "--arm-params", s(&params), "--json"]));
    assert!(sim.contains("\"games\""), "{sim}");
    // A file with a bad field is refused by its name.
    let bad = d.join("bad.toml");
    std::fs::write(&bad, std::fs::read_to_string(&params).unwrap().replace("[controller]", "[controller]\nkp_typo = 1.0")).unwrap();
    let out = fencing(&["simulate", "--games", "1", "--arm-params", s(&bad)]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("bad.toml") && err.contains("kp_typo"), "{err}");
    // A MuJoCo arm without its Python is a clear error, not a hang or a panic.
    let out = fencing(&["sysid", "record", "--hardware", "mujoco", "--python", "/nonexistent/python", "--commands", s(&excitation), "--out", s(&d.join("mj.csv"))]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("/nonexistent/python"), "{err}");
}
