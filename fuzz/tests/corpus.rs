//! Every fuzz target over its committed seed corpus (`fuzz/corpus/<target>/`) and over every
//! input a fuzzer once failed on (`fuzz/regressions/<target>/`, kept after the fix): on stable,
//! in the ordinary test run. A target fails by panicking, so a regression that comes back fails
//! here. The seeds must also get somewhere: each target's corpus has inputs its reader accepts
//! (otherwise fuzzing would only mutate refusals).

use std::path::{Path, PathBuf};

fn inputs(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut files: Vec<PathBuf> = entries.map(|e| e.expect("a directory entry").path()).filter(|p| p.is_file()).collect();
    files.sort();
    files
}

#[test]
fn every_target_runs_its_corpus_and_regressions_and_its_seeds_are_accepted() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut report = Vec::new();
    for (name, target) in fencing_fuzz::TARGETS {
        let seeds = inputs(&root.join("corpus").join(name));
        assert!(!seeds.is_empty(), "{name}: no seed corpus in fuzz/corpus/{name}");
        let accepted: Vec<&PathBuf> = seeds.iter().filter(|p| target(&std::fs::read(p).expect("a seed"))).collect();
        assert!(!accepted.is_empty(), "{name}: no seed of fuzz/corpus/{name} is accepted by its reader");
        let regressions = inputs(&root.join("regressions").join(name));
        for p in &regressions {
            target(&std::fs::read(p).expect("a regression input"));
        }
        report.push(format!("{name}: {} seeds ({} accepted), {} regressions", seeds.len(), accepted.len(), regressions.len()));
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn every_target_is_a_libfuzzer_binary() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).expect("fuzz/Cargo.toml");
    for (name, _) in fencing_fuzz::TARGETS {
        let body = std::fs::read_to_string(root.join("fuzz_targets").join(format!("{name}.rs"))).unwrap_or_else(|_| panic!("fuzz/fuzz_targets/{name}.rs"));
        assert!(body.contains(&format!("fencing_fuzz::{name}(data)")), "{name}.rs does not call fencing_fuzz::{name}");
        assert!(manifest.contains(&format!("name = \"{name}\"")), "fuzz/Cargo.toml has no [[bin]] {name}");
    }
}
