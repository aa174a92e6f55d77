//! The tick allocates nothing: whole games are run under a counting global allocator, and the
//! allocations made inside ticks after a warm-up are counted (the set-up and the sink's
//! reserved buffer are outside).
//!
//! Everything is counted, the simulated plant included: the default plant (the fast fixed-chain
//! dynamics, with the bats' contact) allocates nothing either, so a whole simulated game —
//! tracker, filter, policies, watchdog, ruckig, control law, physics, rules, record — runs
//! without touching the heap. Only rapier's multibody, the reference plant, allocates in its
//! step (about 22 allocations per 1 ms substep, reported by `fencing bench`); its test wraps it
//! in [`UncountedPlant`] to count the rest of the tick around it.

use fencing_game::{Arena, Rules};
use fencing_policies::Library;
use fencing_runtime::alloc_count::{counting, is_installed, CountingAllocator, UncountedPlant};
use fencing_runtime::game_loop::setup::{policies, simulated_game_on, AttackerBody, SimulationSettings, SIMULATION_START_NS};
use fencing_runtime::game_loop::{BufferSink, TickSink};
use fencing_runtime::recorder::{Recorder, RecorderConfig};
use fencing_runtime::robot::PlantKind;
use fencing_runtime::bounds::game_ticks_bound;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

fn allocations_in_ticks(defender: &str, attacker: &str, seed: u64) -> (u64, u64) {
    allocations_in_ticks_into(defender, attacker, seed, &mut BufferSink::with_capacity(4000))
}

fn allocations_in_ticks_into(defender: &str, attacker: &str, seed: u64, sink: &mut dyn TickSink) -> (u64, u64) {
    let settings = SimulationSettings::new(Arena::default(), Rules::default());
    let (d, a) = policies(&Library::shipped(), &settings, defender, attacker).unwrap();
    let game = simulated_game_on(&settings, d, a, seed, |sim| sim).unwrap();
    count_ticks(game, sink)
}

fn count_ticks<H: fencing_runtime::robot::ArmHardware>(mut game: fencing_runtime::game_loop::Game<H>, sink: &mut dyn TickSink) -> (u64, u64) {
    let tick_ns = 10_000_000;
    let warm_up = 100;
    let (mut k, mut total) = (0u64, 0u64);
    while !game.is_over() {
        let now = SIMULATION_START_NS + k * tick_ns;
        let (record, n) = counting(|| game.tick(now, 0, tick_ns));
        let ((), m) = counting(|| sink.accept(&record));
        if k >= warm_up {
            total += n + m;
        }
        k += 1;
    }
    (total, k - warm_up)
}

#[test]
fn the_counter_counts() {
    assert!(is_installed());
    let (_, n) = counting(|| std::hint::black_box(vec![1u8; 10]));
    assert_eq!(n, 1);
}

#[test]
fn a_whole_game_allocates_nothing_inside_its_ticks() {
    for (defender, attacker, seed) in [("heuristic", "stab", 1), ("heuristic", "evasive", 2), ("heuristic", "random", 3), ("heuristic", "idle", 4)] {
        let (allocations, ticks) = allocations_in_ticks(defender, attacker, seed);
        assert!(ticks >= 1900);
        assert_eq!(allocations, 0, "{defender} vs {attacker}: {allocations} allocations in {ticks} ticks");
    }
}

#[test]
fn around_the_rapier_reference_plant_the_tick_allocates_nothing() {
    let mut settings = SimulationSettings::new(Arena::default(), Rules::default());
    settings.plant = PlantKind::Rapier;
    let (d, a) = policies(&Library::shipped(), &settings, "heuristic", "stab").unwrap();
    let game = simulated_game_on(&settings, d, a, 6, UncountedPlant).unwrap();
    let (allocations, ticks) = count_ticks(game, &mut BufferSink::with_capacity(4000));
    assert!(ticks >= 1900);
    assert_eq!(allocations, 0, "{allocations} allocations in {ticks} ticks around the rapier plant");
}

#[test]
fn an_attacker_with_an_arm_of_its_own_allocates_nothing_in_the_tick() {
    // Both arms on the default (chain) plant, both counted: the robot's and the attacker's.
    let mut settings = SimulationSettings::new(Arena::default(), Rules::default());
    settings.attacker_body = AttackerBody::Arm;
    let (d, a) = policies(&Library::shipped(), &settings, "heuristic", "feint").unwrap();
    let game = simulated_game_on(&settings, d, a, 8, |sim| sim).unwrap();
    let (allocations, ticks) = count_ticks(game, &mut BufferSink::with_capacity(4000));
    assert!(ticks >= 1900);
    assert_eq!(allocations, 0, "{allocations} allocations in {ticks} ticks of two arms");
}

#[test]
fn the_default_plant_is_counted() {
    let settings = SimulationSettings::new(Arena::default(), Rules::default());
    assert_eq!(settings.plant, PlantKind::Chain, "the count above covers the fast plant");
}

#[test]
fn recording_a_game_allocates_nothing_inside_its_ticks() {
    // The recorder's sink in the tick: one push into the ring allocated at start. Its thread
    // (rerun's serialisation, the file) allocates, outside the tick and on another thread,
    // which the per-thread count leaves out by construction.
    let dir = tempfile::tempdir().unwrap();
    let settings = SimulationSettings::new(Arena::default(), Rules::default());
    let path = dir.path().join("counted.rrd");
    let config = RecorderConfig { path, name: "counted".into(), arena: settings.arena, rules: settings.rules, queue_capacity: game_ticks_bound(&settings), viewer: None };
    let mut recorder = Recorder::start(config).unwrap();
    let (allocations, ticks) = allocations_in_ticks_into("heuristic", "stab", 5, &mut recorder);
    let report = recorder.finish();
    assert!(ticks >= 1900);
    assert_eq!(allocations, 0, "{allocations} allocations in {ticks} ticks with the recorder");
    assert_eq!((report.dropped, report.written, report.error), (0, report.received, None));
}
