//! The shipped library's trained policies (issue 9): the shipped protocols find them, and each
//! plays a simulated game through the runtime without a policy failure, the defenders as the
//! robot and the attackers as synthetic players.

use std::path::Path;

use fencing_game::{Arena, Rules};
use fencing_policies::{Library, Role};
use fencing_runtime::game_loop::setup::{simulated_game, SimulationSettings, SIMULATION_START_NS};
use fencing_runtime::game_loop::{play, NullSink, SimulatedClock};
use fencing_study::protocol::Protocol;

#[test]
fn shipped_protocols_load_against_the_shipped_library() {
    let library = Library::shipped();
    let known = library.names(Role::Defender);
    for name in ["demo.toml", "study-one.toml", "study-two.toml"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../study/protocols").join(name);
        Protocol::load(&path, &known).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn every_trained_policy_plays_a_game() {
    let library = Library::shipped();
    let rules = Rules { round_ticks: 300, ..Rules::default() };
    let settings = SimulationSettings::new(Arena::default(), rules);
    let tick_s = rules.tick_s as f32;
    let trained: Vec<_> = library.entries().iter().filter(|e| e.kind == fencing_policies::library::EntryKind::Onnx).cloned().collect();
    assert!(trained.len() >= 8, "warm-start and characterized-1..3, each with its attacker: {}", trained.len());
    for e in &trained {
        let (defender, attacker) = match e.role {
            Role::Defender => ("heuristic".to_owned(), "stab".to_owned()),
            Role::Attacker => ("heuristic".to_owned(), e.name.clone()),
        };
        let defender = if e.role == Role::Defender { e.name.clone() } else { defender };
        let d = library.instantiate(&defender, Role::Defender, &settings.arena, tick_s).unwrap();
        let a = library.instantiate(&attacker, Role::Attacker, &settings.arena, tick_s).unwrap();
        let mut game = simulated_game(&settings, d, a, 7).unwrap();
        let summary = play(&mut game, &mut SimulatedClock::starting_at(SIMULATION_START_NS), &mut NullSink);
        assert_eq!(summary.policy_failures, 0, "{}", e.name);
        assert!(summary.aborted.is_none(), "{}: {:?}", e.name, summary.aborted);
        assert_eq!(summary.score.ticks, 300, "{}", e.name);
    }
}
