//! `fencing calibrate-participant` end to end on its smoke preset: it records synthetic studies
//! a report can read (marked synthetic), writes a loadable population and its record, and a
//! second run into the same folder is refused by name instead of mixing two runs' sessions.

use std::path::Path;
use std::process::{Command, Output};

use fencing_study::session::ParticipantPopulation;

fn fencing(args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fencing")).args(args).arg(out).output().unwrap()
}

#[test]
fn a_smoke_calibration_records_studies_writes_a_population_and_refuses_a_used_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let first = fencing(&["calibrate-participant", "--preset", "smoke", "--out"], &out);
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("calibration.json")).unwrap()).unwrap();
    assert_eq!(report["fitted"].as_array().unwrap().len(), fencing_runtime::participant_calibration::FIT_PARAMETERS.len());
    let objectives = report["objectives"].as_array().unwrap();
    assert!(objectives[1].as_f64().unwrap() <= objectives[0].as_f64().unwrap(), "the fit is no worse than its start on the fitted study: {objectives:?}");
    let population = ParticipantPopulation::load(&out.join("participant-population.toml")).expect("the written population loads");
    population.validate().unwrap();
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(stdout.contains("held out:") && stdout.contains("prediction, study two"), "{stdout}");

    // The recorded study is a store like any other: the report reads it and says it is synthetic.
    let db = out.join("study-one-fit.sqlite");
    let report_dir = dir.path().join("report");
    let r = Command::new(env!("CARGO_BIN_EXE_fencing")).args(["report", "--db"]).arg(&db).arg("--out").arg(&report_dir).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).contains("synthetic data: 2 of 2 participants"), "{}", String::from_utf8_lossy(&r.stdout));

    let again = fencing(&["calibrate-participant", "--preset", "smoke", "--out"], &out);
    assert!(!again.status.success());
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(stderr.contains("study-one-fit.sqlite") && stderr.contains("fresh folder"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
