//! `fencing simulate` is reproducible to the bit under a seed, and a different seed plays a
//! different game.

use std::process::Command;

fn simulate(seed: &str, games: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["simulate", "--defender", "heuristic", "--attacker", "stab", "--games", games, "--seed", seed, "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn the_same_seed_gives_identical_output_and_another_seed_does_not() {
    let a = simulate("7", "10");
    let b = simulate("7", "10");
    assert_eq!(a, b, "same seed, same output");
    let v: serde_json::Value = serde_json::from_str(&a).unwrap();
    let games = v["games"].as_array().unwrap();
    assert_eq!(games.len(), 10);
    // Since the bats collide in the plant, a stab that meets the robot's bat rests against it
    // at the capsules' surface instead of passing through, so a centimetre of tracker error
    // (an offset jump of the simulated Vive) flips "touching" on the estimate for whole
    // stretches of a game: single games agree less (0.72 at the least for this seed, where
    // every game agreed on more than 0.86 of its ticks with the bats passing through each
    // other); over the run the estimate still agrees with the truth on most ticks.
    let mut sum = 0.0;
    for g in games {
        assert_eq!(g["score"]["ticks"], 2000, "every game plays a full round");
        assert!(g["aborted"].is_null());
        let agreement = g["truth_agreement"].as_f64().unwrap();
        assert!(agreement > 0.6, "scoring on the estimate agrees with the truth on most ticks: {agreement}");
        sum += agreement;
    }
    assert!(sum / games.len() as f64 > 0.8, "mean agreement {}", sum / games.len() as f64);
    let seeds: std::collections::HashSet<_> = games.iter().map(|g| g["seed"].as_u64().unwrap()).collect();
    assert_eq!(seeds.len(), 10, "each game has its own seed");

    let c = simulate("8", "2");
    let w: serde_json::Value = serde_json::from_str(&c).unwrap();
    assert_ne!(v["games"][0]["score"], w["games"][0]["score"], "another seed, another game");
}

#[test]
fn unknown_policies_are_refused_with_the_known_names() {
    let out = Command::new(env!("CARGO_BIN_EXE_fencing")).args(["simulate", "--defender", "characterized-9"]).output().unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("characterized-9") && e.contains("heuristic"), "{e}");
    let out = Command::new(env!("CARGO_BIN_EXE_fencing")).args(["simulate", "--attacker", "heuristic"]).output().unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("has the role defender, not attacker"), "{e}");
}

#[test]
fn every_game_can_write_its_cue_track() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["simulate", "--attacker", "evasive", "--games", "2", "--seed", "3", "--wav-dir", dir.path().to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for g in 0..2 {
        let path = dir.path().join(format!("game-{g:03}.wav"));
        let bytes = std::fs::read(&path).unwrap();
        // 20 s at 48 kHz, 16-bit mono, plus the 44-byte header and at most 0.1 s of release tail.
        let round = 44 + 2 * 48_000 * 20;
        assert!((round..=round + 2 * 4_800).contains(&bytes.len()), "{}: {} bytes", path.display(), bytes.len());
    }
}

#[test]
fn on_the_reference_plant_without_bat_contact_the_game_is_the_one_played_before_the_fast_plant() {
    // The fixture is `fencing simulate --defender heuristic --attacker stab --games 2 --seed 1
    // --json` printed by commit dff77d1, before the tick was split into its five phases and
    // before the fast plant and the bats' contact: the reference plant with the bats passing
    // through each other must still play that game to the bit.
    let out = Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["simulate", "--defender", "heuristic", "--attacker", "stab", "--games", "2", "--seed", "1", "--json", "--plant", "rapier", "--no-bat-contact"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let before = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/simulate_before_the_fast_plant.json")).unwrap();
    assert_eq!(String::from_utf8(out.stdout).unwrap(), before);
}

/// Progress and the log on stderr: no bar and a line per stage when stderr is not a terminal
/// (here, a pipe), nothing but JSON on stdout either way; a bar with the rate and time left on
/// a terminal (a pseudo-terminal from `script`, util-linux); `RUST_LOG` and `-v` set the level.
#[test]
fn long_commands_show_a_bar_on_a_terminal_and_log_lines_elsewhere() {
    let out = Command::new(env!("CARGO_BIN_EXE_fencing")).args(["simulate", "--games", "2", "--seed", "1"]).output().unwrap();
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("INFO") && stderr.contains("simulate: heuristic vs stab") && stderr.contains("simulate: finished, 2 of 2 games"), "a line per stage: {stderr}");
    assert!(!stderr.contains('\r') && !stderr.contains("eta"), "no bar off a terminal: {stderr:?}");
    // -v shows debug lines' level, RUST_LOG overrides it; a bad RUST_LOG is said, not fatal.
    let quiet = Command::new(env!("CARGO_BIN_EXE_fencing")).env("RUST_LOG", "warn").args(["simulate", "--games", "1"]).output().unwrap();
    assert!(quiet.status.success() && !String::from_utf8_lossy(&quiet.stderr).contains("INFO"), "{}", String::from_utf8_lossy(&quiet.stderr));
    let bad = Command::new(env!("CARGO_BIN_EXE_fencing")).env("RUST_LOG", "fencing=loud").args(["simulate", "--games", "1"]).output().unwrap();
    assert!(bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("is not a filter"), "{}", String::from_utf8_lossy(&bad.stderr));
    let verbose = Command::new(env!("CARGO_BIN_EXE_fencing")).args(["-v", "simulate", "--games", "1", "--json"]).output().unwrap();
    assert!(verbose.status.success());
    serde_json::from_slice::<serde_json::Value>(&verbose.stdout).expect("stdout is the JSON alone");

    // On a terminal: the bar, with its rate and time left.
    let Ok(tty) = Command::new("script").args(["-qfec", &format!("{} simulate --games 3 --seed 1", env!("CARGO_BIN_EXE_fencing")), "/dev/null"]).output() else {
        println!("note: no `script` (util-linux): the terminal's bar not tested");
        return;
    };
    assert!(tty.status.success(), "{}", String::from_utf8_lossy(&tty.stderr));
    let shown = String::from_utf8_lossy(&tty.stdout);
    assert!(shown.contains("games/s") || shown.contains("/s"), "the bar shows a rate: {shown:?}");
    assert!(shown.contains("eta"), "and the time left: {shown:?}");
}
