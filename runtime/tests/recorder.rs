//! The recorder: a game recorded at 100 Hz (or as fast as the simulated clock goes) loses no
//! record, the `.rrd` file reads back with rerun's own decoder, a recorder that cannot keep up
//! counts what it drops, and files that cannot be written are reported by name.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use fencing_game::{Arena, Rules};
use fencing_policies::Library;
use fencing_runtime::game_loop::setup::{policies, simulated_game, SimulationSettings, SIMULATION_START_NS};
use fencing_runtime::game_loop::{play, BufferSink, FanOut, SimulatedClock, TickRecord, TickSink};
use fencing_runtime::recorder::{arm_polyline, Recorder, RecorderConfig, DEFAULT_QUEUE_CAPACITY};
use fencing_runtime::robot::ArmModel;
use rerun::external::re_log_types::LogMsg;

/// What an `.rrd` file holds: rows per entity path, and the (loop tick, value) pairs of the
/// scalar entities.
#[derive(Debug, Default)]
struct Contents {
    rows: BTreeMap<String, usize>,
    scalars: BTreeMap<String, Vec<(i64, f64)>>,
    max_tick: i64,
}

fn read_rrd(path: &Path) -> Contents {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let decoder = re_log_encoding::DecoderApp::decode_eager(std::io::BufReader::new(file)).unwrap_or_else(|e| panic!("{}: not an .rrd: {e}", path.display()));
    let mut c = Contents::default();
    for msg in decoder {
        let msg = msg.unwrap_or_else(|e| panic!("{}: does not decode: {e}", path.display()));
        // The recording's data; a blueprint (the viewer's layout) is a store of its own.
        let LogMsg::ArrowMsg(store, arrow) = msg else { continue };
        if !store.is_recording() {
            continue;
        }
        let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).unwrap();
        let entity = chunk.entity_path().to_string().trim_start_matches('/').to_owned();
        *c.rows.entry(entity.clone()).or_default() += chunk.num_rows();
        if let Some(t) = chunk.timelines().get(&"tick".into()) {
            c.max_tick = c.max_tick.max(t.times_raw().iter().copied().max().unwrap_or(0));
        }
        let Some(loop_ticks) = chunk.timelines().get(&"loop_tick".into()) else { continue };
        let values: Vec<&[f64]> = chunk.iter_slices::<f64>(rerun::Scalars::descriptor_scalars().component).collect();
        if !values.is_empty() {
            let series = c.scalars.entry(entity).or_default();
            for (k, v) in loop_ticks.times_raw().iter().zip(values) {
                series.push((*k, v[0]));
            }
        }
    }
    for s in c.scalars.values_mut() {
        s.sort_by_key(|p| p.0);
    }
    c
}

fn settings(round_ticks: u32) -> SimulationSettings {
    let rules = Rules { round_ticks, ..Rules::default() };
    SimulationSettings::new(Arena::default(), rules)
}

fn config(path: &Path, settings: &SimulationSettings, queue_capacity: usize) -> RecorderConfig {
    RecorderConfig { path: path.to_owned(), name: "test".into(), arena: settings.arena, rules: settings.rules, queue_capacity, viewer: None }
}

#[test]
fn a_game_at_100_hz_loses_nothing_and_the_file_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("paced.rrd");
    let s = settings(400); // 4 s of play, paced as `fencing play` paces it
    let (d, a) = policies(&Library::shipped(), &s, "heuristic", "stab").unwrap();
    let mut game = simulated_game(&s, d, a, 11).unwrap();
    let mut recorder = Recorder::start(config(&path, &s, DEFAULT_QUEUE_CAPACITY)).unwrap();
    let mut buffer = BufferSink::with_capacity(4000);
    // The game's own clock is simulated (the synthetic player and tracker live on it); the
    // loop is held to 100 Hz of wall time by sleeping to absolute deadlines between ticks.
    let tick_ns = 10_000_000;
    let start = Instant::now();
    let mut k = 0u64;
    while !game.is_over() {
        let deadline = start + Duration::from_nanos(k * tick_ns);
        if let Some(wait) = deadline.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let record = game.tick(SIMULATION_START_NS + k * tick_ns, 0, tick_ns);
        FanOut { first: &mut buffer, second: &mut recorder as &mut dyn TickSink }.accept(&record);
        k += 1;
    }
    let summary = game.summary();
    let report = recorder.finish();
    assert_eq!(report.error, None);
    assert_eq!(report.dropped, 0, "{report:?}");
    assert_eq!(report.received, k);
    assert_eq!(report.written, k);
    assert_eq!(u64::from(summary.loop_ticks), k);

    let c = read_rrd(&path);
    for entity in ["world/robot/bat", "world/robot/arm/links", "world/robot/arm/joints", "world/person/bat", "world/person/bat_true", "score/total", "status/tracking", "status/arm_active", "timing/lateness_ms", "timing/compute_ms"] {
        assert_eq!(c.rows.get(entity).copied(), Some(k as usize), "{entity}: one row per tick; {:?}", c.rows);
    }
    for entity in ["world", "world/arena/target", "world/arena/safety_line", "world/arena/workspace"] {
        assert!(c.rows.contains_key(entity), "{entity} missing: {:?}", c.rows);
    }
    assert_eq!(c.max_tick, i64::from(summary.score.ticks) - 1, "the tick timeline is the round's tick");
    // The values are the game's: the score series ends at the game's score, and every score
    // event is there with its points.
    let score = &c.scalars["score/total"];
    assert_eq!(score.last().unwrap().1, summary.score.total as f64);
    let events = c.scalars.get("score/events").map_or(0, Vec::len);
    let expected_events = buffer.records.iter().filter(|r| r.frame.events.score || r.frame.events.penalty || r.frame.events.linger).count();
    assert_eq!(events, expected_events);
    let compute: Vec<f64> = buffer.records.iter().map(|r| r.compute_ns as f64 * 1e-6).collect();
    let recorded: Vec<f64> = c.scalars["timing/compute_ms"].iter().map(|p| p.1).collect();
    assert_eq!(recorded, compute, "tick timing recorded as measured");
}

#[test]
fn a_simulated_game_at_full_speed_loses_nothing_with_a_game_sized_queue() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fast.rrd");
    let s = settings(600);
    let (d, a) = policies(&Library::shipped(), &s, "heuristic", "evasive").unwrap();
    let mut game = simulated_game(&s, d, a, 5).unwrap();
    let bound = fencing_runtime::bounds::game_ticks_bound(&s);
    let mut recorder = Recorder::start(config(&path, &s, bound)).unwrap();
    let summary = play(&mut game, &mut SimulatedClock::starting_at(SIMULATION_START_NS), &mut recorder);
    let report = recorder.finish();
    assert_eq!((report.dropped, report.written, report.error.as_deref()), (0, u64::from(summary.loop_ticks), None));
    let c = read_rrd(&path);
    assert_eq!(c.rows["timing/compute_ms"], summary.loop_ticks as usize);
    assert_eq!(c.scalars["score/total"].last().unwrap().1, summary.score.total as f64);
}

/// A few real records of a game, to feed the recorder directly.
fn some_records(n: u32) -> (SimulationSettings, Vec<TickRecord>) {
    let s = settings(n);
    let (d, a) = policies(&Library::shipped(), &s, "heuristic", "stab").unwrap();
    let mut game = simulated_game(&s, d, a, 3).unwrap();
    let mut buffer = BufferSink::with_capacity(2 * n as usize + 1100);
    play(&mut game, &mut SimulatedClock::starting_at(SIMULATION_START_NS), &mut buffer);
    (s, buffer.records)
}

#[test]
fn a_recorder_that_cannot_keep_up_counts_what_it_drops() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiny.rrd");
    let (s, records) = some_records(50);
    // A 4-record queue fed 20 000 records without a pause: pushing one is a copy of a few
    // hundred bytes, logging one is a dozen rerun archetypes, so the queue overflows.
    let mut recorder = Recorder::start(config(&path, &s, 4)).unwrap();
    let n = 20_000u32;
    for i in 0..n {
        let mut r = records[i as usize % records.len()];
        r.loop_tick = i;
        recorder.accept(&r);
    }
    let report = recorder.finish();
    assert_eq!(report.error, None);
    assert_eq!(report.received, u64::from(n));
    assert!(report.dropped > 0, "{report:?}");
    assert_eq!(report.written + report.dropped, report.received, "every record is written or counted as dropped");
    // And the file holds exactly the records said to be written.
    let c = read_rrd(&path);
    assert_eq!(c.rows["timing/compute_ms"] as u64, report.written);
}

#[test]
fn a_file_that_cannot_be_created_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let (s, _) = some_records(1);
    let path = dir.path().join("no-such-folder").join("game.rrd");
    let e = Recorder::start(config(&path, &s, 16)).err().expect("cannot create a file in a missing folder").to_string();
    assert!(e.contains(&path.display().to_string()), "{e}");
    assert!(e.contains("cannot create"), "{e}");
    let e = Recorder::start(config(&dir.path().join("x.rrd"), &s, 0)).err().unwrap().to_string();
    assert!(e.contains("x.rrd") && e.contains("queue capacity"), "{e}");
}

#[test]
fn a_write_error_in_the_middle_of_a_game_is_reported_with_the_file() {
    // /dev/full opens, and every write to it fails with ENOSPC: a disk that fills up mid-game.
    let path = Path::new("/dev/full");
    if !path.exists() {
        eprintln!("no /dev/full on this system; skipped");
        return;
    }
    let (s, records) = some_records(300);
    let mut recorder = Recorder::start(config(path, &s, records.len())).unwrap();
    for r in &records {
        recorder.accept(r);
    }
    let report = recorder.finish();
    let e = report.error.expect("the write error is reported");
    assert!(e.contains("/dev/full") && e.contains("cannot write"), "{e}");
}

#[test]
fn the_arm_drawn_holds_the_bat_the_rules_scored() {
    // The recorder draws the arm at the previous record's joint angles: the arm as the tick
    // began, which holds the robot's bat of this record's frame.
    let (s, records) = some_records(200);
    let model = ArmModel::from_arena(&s.arena).unwrap();
    for w in records.windows(2) {
        let strip = arm_polyline(&model, &w[0].joint_position_rad);
        let grip = w[1].frame.defender.ends.grip.to_array();
        let gap = strip.last().unwrap().iter().zip(grip).map(|(a, b)| (a - b).powi(2)).sum::<f32>().sqrt();
        assert!(gap < 1e-4, "loop tick {}: the drawn gripper is {gap} m from the bat's grip", w[1].loop_tick);
    }
}

#[test]
fn fencing_simulate_writes_one_recording_per_game_and_counts_in_its_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["simulate", "--attacker", "slash", "--games", "2", "--seed", "9", "--rrd-dir", dir.path().to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let recordings = v["recordings"].as_array().expect("the summary has the recordings");
    assert_eq!(recordings.len(), 2);
    for (g, r) in recordings.iter().enumerate() {
        let game = &v["games"][g];
        let seed = game["seed"].as_u64().unwrap();
        let path = dir.path().join(fencing_runtime::simulate::rrd_name(g as u32, seed));
        assert_eq!(r["path"].as_str().unwrap(), path.to_str().unwrap(), "the file is named by the game and its seed");
        assert_eq!(r["dropped"], 0);
        assert_eq!(r["written"], game["loop_ticks"]);
        assert_eq!(r["received"], game["loop_ticks"]);
        assert!(r["error"].is_null());
        let c = read_rrd(&path);
        assert_eq!(c.rows["timing/compute_ms"] as u64, game["loop_ticks"].as_u64().unwrap());
        assert_eq!(c.scalars["score/total"].last().unwrap().1, game["score"]["total"].as_f64().unwrap());
    }

    // A folder that cannot be made: the command fails and names it.
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"not a folder").unwrap();
    let target = file.join("recordings");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["simulate", "--games", "1", "--rrd-dir", target.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains(target.to_str().unwrap()), "{e}");
}

#[test]
fn the_bench_figure_records_a_whole_game() {
    let v = fencing_runtime::recorder::recorder_bench();
    eprintln!("{v}");
    assert!(v["error"].is_null(), "{v}");
    assert_eq!(v["dropped"], 0);
    assert!(v["records"].as_u64().unwrap() >= 2000, "a whole round: {v}");
    assert!(v["rrd_bytes"].as_u64().unwrap() > 0);
    assert!(v["records_per_s"].as_f64().unwrap().is_finite());
}

#[test]
fn fencing_play_records_the_realtime_game_against_a_tracker_process() {
    let dir = tempfile::tempdir().unwrap();
    let service = format!("fencing/tracker/rrd-test-{}", std::process::id());
    let mut tracker = std::process::Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["tracker", "--duration", "30", "--service", &service, "--seed", "2"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let play = |rrd: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_fencing")).args(["play", "--duration", "3", "--service", &service, "--rrd", rrd.to_str().unwrap()]).output().unwrap()
    };
    // A file that cannot be created: refused before the game, by name.
    let bad = dir.path().join("missing").join("play.rrd");
    let refused = play(&bad);
    let path = dir.path().join("play.rrd");
    let out = play(&path);
    let _ = tracker.kill();
    let _ = tracker.wait();
    assert!(!refused.status.success());
    let e = String::from_utf8_lossy(&refused.stderr);
    assert!(e.contains(bad.to_str().unwrap()) && e.contains("cannot create"), "{e}");

    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &v["recording"];
    let ticks = v["ticks"].as_u64().unwrap();
    assert!(ticks >= 300, "{v}");
    assert_eq!(r["dropped"], 0, "nothing dropped at 100 Hz: {r}");
    assert_eq!(r["received"].as_u64(), Some(ticks));
    assert_eq!(r["written"].as_u64(), Some(ticks));
    assert!(r["error"].is_null());
    let c = read_rrd(&path);
    assert_eq!(c.rows["timing/lateness_ms"] as u64, ticks);
    assert_eq!(c.rows["world/person/bat"] as u64, ticks);
    assert!(!c.rows.contains_key("world/person/bat_true"), "no truth in a tracked game");
    assert_eq!(c.scalars["score/total"].last().unwrap().1, v["game"]["score"]["total"].as_f64().unwrap());
}
