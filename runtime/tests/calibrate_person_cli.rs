//! `fencing calibrate-person` end to end on its smoke preset: it writes a usable population and
//! its record, a rerun in the same folder reads every evaluation back instead of playing it
//! (none duplicated), a line cut off by a killed process is played again, and a folder holding
//! another configuration is refused by name.

use std::path::Path;
use std::process::{Command, Output};

use fencing_policies::attackers::PersonPopulation;

fn calibrate(out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["calibrate-person", "--preset", "smoke", "--seed", "3", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path).unwrap().lines().map(str::to_owned).collect()
}

#[test]
fn a_smoke_calibration_writes_a_population_resumes_and_refuses_another_configuration() {
    let dir = std::env::temp_dir().join(format!("fencing-calibrate-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);

    let first = calibrate(&dir, &[]);
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("calibration.json")).unwrap()).unwrap();
    assert_eq!(report["evaluations"], 4, "the start, then one generation of three candidates");
    assert_eq!(report["resumed"], 0);
    assert_eq!(report["validation"]["persons"], 2);
    assert_eq!(report["validation"]["games"], 2);
    assert_eq!(report["prediction"]["scores"].as_array().unwrap().len(), 2, "the prediction is played too");
    assert_eq!(report["fitted_values"].as_array().unwrap().len(), report["parameters"].as_array().unwrap().len());
    // The population written is a valid population file, and it is the report's.
    let population = PersonPopulation::load(&dir.join("person-population.toml")).expect("the written population loads");
    let reported: PersonPopulation = serde_json::from_value(report["population"].clone()).unwrap();
    assert_eq!(population, reported);
    let record = lines(&dir.join("evaluations.jsonl"));
    assert_eq!(record.len(), 4);
    // The start is candidate 0, and the search returns nothing that fits worse than it.
    let start: serde_json::Value = serde_json::from_str(&record[0]).unwrap();
    assert_eq!(start["stats"], report["start"], "candidate 0 is the start's study");
    let objective = |v: &serde_json::Value| v["objective"].as_f64().unwrap();
    assert!(objective(&report["best"]) <= objective(&start), "best {} vs start {}", report["best"], start);
    let best_on_record = record.iter().map(|l| objective(&serde_json::from_str(l).unwrap())).fold(f64::INFINITY, f64::min);
    assert_eq!(objective(&report["best"]), best_on_record, "the best is the record's best");

    // A rerun plays nothing again: every candidate is on record, the record is unchanged.
    let second = calibrate(&dir, &[]);
    assert!(second.status.success(), "{}", String::from_utf8_lossy(&second.stderr));
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert_eq!(stderr.matches("(on record)").count(), 4, "{stderr}");
    assert_eq!(lines(&dir.join("evaluations.jsonl")), record, "nothing duplicated or lost");
    let again: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("calibration.json")).unwrap()).unwrap();
    assert_eq!(again["resumed"], 4);
    assert_eq!(again["best"], report["best"], "the same search, the same best candidate");

    // A run stopped early or extended is the same search: two generations replay the first.
    let longer = calibrate(&dir, &["--generations", "2"]);
    assert!(longer.status.success(), "{}", String::from_utf8_lossy(&longer.stderr));
    assert_eq!(String::from_utf8_lossy(&longer.stderr).matches("(on record)").count(), 4);
    let extended = lines(&dir.join("evaluations.jsonl"));
    assert_eq!(extended.len(), 7);
    assert_eq!(extended[..4], record[..], "the start's and the first generation's record kept as they were");
    let again = calibrate(&dir, &[]);
    assert!(again.status.success());
    assert_eq!(String::from_utf8_lossy(&again.stderr).matches("(on record)").count(), 4);

    // A killed run's half-written last line: that candidate is played again, the rest read back.
    let text = std::fs::read_to_string(dir.join("evaluations.jsonl")).unwrap();
    let cut = text.len() - text.lines().last().unwrap().len() / 2 - 1;
    std::fs::write(dir.join("evaluations.jsonl"), &text[..cut]).unwrap();
    let third = calibrate(&dir, &["--generations", "2"]);
    assert!(third.status.success(), "{}", String::from_utf8_lossy(&third.stderr));
    assert_eq!(String::from_utf8_lossy(&third.stderr).matches("(on record)").count(), 6);
    assert_eq!(lines(&dir.join("evaluations.jsonl")), extended, "the cut candidate played again to the same line");

    // Another starting population in the same folder is refused, naming the file.
    let start = dir.with_extension("start.toml");
    let mut other_start = PersonPopulation::load(&dir.join("person-population.toml")).unwrap();
    other_start.min_vigour = fencing_policies::attackers::person::Dist::Fixed { value: 0.7 };
    std::fs::write(&start, other_start.to_toml()).unwrap();
    let from_other = calibrate(&dir, &["--start", start.to_str().unwrap()]);
    assert!(!from_other.status.success());
    let err = String::from_utf8_lossy(&from_other.stderr);
    assert!(err.contains("start-population.json") && err.contains("another starting population"), "{err}");
    assert_eq!(lines(&dir.join("evaluations.jsonl")), extended, "the refused run wrote nothing");
    let _ = std::fs::remove_file(&start);

    // Another configuration in the same folder is refused, naming the file.
    let other = calibrate(&dir, &["--speed-scale", "0.5"]);
    assert!(!other.status.success());
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(err.contains("config.json") && err.contains("another configuration"), "{err}");
    assert_eq!(lines(&dir.join("evaluations.jsonl")), extended, "the refused run wrote nothing");

    let _ = std::fs::remove_dir_all(&dir);
}
