//! Bench figures for whole games and for ONNX inference.
//!
//! - Games: the heuristic defender and an ONNX defender (a 2×256 tanh MLP with random weights
//!   from the ONNX fixtures — for timing only, it plays no sensible game) against the `stab`
//!   synthetic player, on the simulated clock, on the default fast plant; the heuristic on
//!   rapier's multibody beside it. Per-tick compute time (median, p99, max), games per second
//!   and the speed-up over real time on one core and on all cores, and allocations per tick: in
//!   all, and without the simulated plant's physics (what a real arm would run).
//! - ONNX inference of the 2×256 MLP: the tick's dense evaluator and tract, and — where
//!   Python's onnxruntime is installed — onnxruntime on the same file in the same run, as a
//!   ratio.
//!
//! Wall-clock figures with `Instant`, reported, never asserted.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use fencing_game::{Arena, Rules};
use fencing_policies::onnx::OnnxPolicy;
use fencing_policies::{Library, Observation, Policy, Role};
use serde_json::{json, Value};

use crate::alloc_count::{counting, is_installed, UncountedPlant};
use crate::bench::stats_us;
use crate::game_loop::setup::{simulated_game, simulated_game_on, SimulationSettings, SIMULATION_START_NS};
use crate::game_loop::Game;
use crate::robot::{ArmHardware, PlantKind};

/// The ONNX model of the figures.
pub fn bench_model_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../policies/fixtures/onnx/mlp_2x256.onnx")
}

fn run_game<H: ArmHardware>(mut game: Game<H>, count: bool) -> (Vec<u64>, u64, u64, f64) {
    let tick_ns = 10_000_000;
    let mut times = Vec::with_capacity(2200);
    let (mut allocations, mut ticks) = (0u64, 0u64);
    let start = Instant::now();
    let mut k = 0u64;
    while !game.is_over() {
        let now = SIMULATION_START_NS + k * tick_ns;
        let t = Instant::now();
        let (_, n) = if count { counting(|| game.tick(now, 0, tick_ns)) } else { (game.tick(now, 0, tick_ns), 0) };
        times.push(t.elapsed().as_nanos() as u64);
        if k >= 100 {
            allocations += n;
            ticks += 1;
        }
        k += 1;
    }
    (times, allocations, ticks, start.elapsed().as_secs_f64())
}

fn defender(name: &str, settings: &SimulationSettings) -> Result<Box<dyn Policy>, String> {
    if name == "onnx-2x256" {
        return OnnxPolicy::load(&bench_model_path()).map(|p| Box::new(p) as Box<dyn Policy>).map_err(|e| e.to_string());
    }
    Library::shipped().instantiate(name, Role::Defender, &settings.arena, settings.rules.tick_s as f32).map_err(|e| e.to_string())
}

/// One game's figures: tick compute times, allocations per tick and wall time.
fn one_game(settings: &SimulationSettings, defender_name: &str, seed: u64, counted: bool, uncounted_plant: bool) -> Result<(Vec<u64>, u64, u64, f64), String> {
    let library = Library::shipped();
    let d = defender(defender_name, settings)?;
    let a = library.instantiate("stab", Role::Attacker, &settings.arena, 0.01).map_err(|e| e.to_string())?;
    Ok(if uncounted_plant {
        run_game(simulated_game_on(settings, d, a, seed, UncountedPlant).map_err(|e| e.to_string())?, counted)
    } else {
        run_game(simulated_game(settings, d, a, seed).map_err(|e| e.to_string())?, counted)
    })
}

/// Figures for `games` games of `defender_name` against `stab` on `settings`' plant.
fn games_figures(settings: &SimulationSettings, defender_name: &str, games: u32) -> Value {
    let counted = is_installed();
    let mut times = Vec::new();
    let mut wall = Vec::new();
    let (mut alloc_all, mut alloc_no_plant, mut counted_ticks) = (0u64, 0u64, 0u64);
    for g in 0..games {
        let seed = u64::from(g) + 1;
        match one_game(settings, defender_name, seed, counted, false) {
            Ok((t, n, k, w)) => {
                times.extend(t);
                wall.push(w);
                alloc_all += n;
                counted_ticks += k;
            }
            Err(e) => return json!({ "error": e }),
        }
        if counted {
            if let Ok((_, n, _, _)) = one_game(settings, defender_name, seed, true, true) {
                alloc_no_plant += n;
            }
        }
    }
    wall.sort_by(f64::total_cmp);
    let median_wall = wall[wall.len() / 2];
    let per_tick = |n: u64| if counted { json!(n as f64 / counted_ticks.max(1) as f64) } else { json!("not measured: the counting allocator is not installed") };
    json!({
        "plant": settings.plant.name(),
        "games": games,
        "tick_compute": stats_us(times),
        "game_wall_s_median": median_wall,
        "games_per_s_one_core": 1.0 / median_wall,
        "speedup_over_real_time_one_core": settings.rules.round_s() / median_wall,
        "allocations_per_tick": per_tick(alloc_all),
        "allocations_per_tick_without_simulated_physics": per_tick(alloc_no_plant),
    })
}

/// Games per second with every core playing its own games (heuristic against `stab`, the
/// default plant): `games_per_core` games on each of the machine's cores at once, wall time.
fn games_on_all_cores(settings: &SimulationSettings, games_per_core: u32) -> Value {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let start = Instant::now();
    let results: Vec<Result<u32, String>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..cores)
            .map(|c| {
                s.spawn(move || {
                    for g in 0..games_per_core {
                        one_game(settings, "heuristic", 1000 * c as u64 + u64::from(g) + 1, false, false)?;
                    }
                    Ok(games_per_core)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or_else(|_| Err("a game thread panicked".into()))).collect()
    });
    let wall = start.elapsed().as_secs_f64();
    let mut played = 0;
    for r in results {
        match r {
            Ok(n) => played += n,
            Err(e) => return json!({ "error": e }),
        }
    }
    json!({
        "plant": settings.plant.name(),
        "cores": cores,
        "games": played,
        "wall_s": wall,
        "games_per_s": f64::from(played) / wall,
        "speedup_over_real_time": f64::from(played) * settings.rules.round_s() / wall,
    })
}

/// Figures for `games` games of each defender against `stab`: on the default (fast) plant the
/// heuristic and the 2×256 ONNX defender, on rapier's multibody the heuristic beside it, and
/// games per second on all cores.
pub fn game_bench(games: u32) -> Value {
    let fast = SimulationSettings::new(Arena::default(), Rules::default());
    let reference = SimulationSettings { plant: PlantKind::Rapier, ..fast };
    let heuristic = games_figures(&fast, "heuristic", games);
    let rapier = games_figures(&reference, "heuristic", games.min(2));
    let ratio = match (heuristic["game_wall_s_median"].as_f64(), rapier["game_wall_s_median"].as_f64()) {
        (Some(a), Some(b)) if a > 0.0 => json!(b / a),
        _ => Value::Null,
    };
    json!({
        "heuristic": heuristic,
        "onnx-2x256": games_figures(&fast, "onnx-2x256", games),
        "heuristic_on_rapier": rapier,
        "rapier_game_over_fast_game": ratio,
        "all_cores": games_on_all_cores(&fast, games.max(2)),
        "environment": env_figures(&fast, games, &heuristic),
    })
}

/// The same games (heuristic against `stab`, seeds 1…) stepped through [`crate::env::DefenderEnv`]
/// with the heuristic's own actions handed in from outside: what a caller of the environment
/// pays over the loop (the Python environments add their own call overhead on top).
fn env_figures(settings: &SimulationSettings, games: u32, loop_figures: &Value) -> Value {
    let library = Library::shipped();
    let mut wall = Vec::new();
    let mut steps = 0u64;
    for g in 0..games {
        let seed = u64::from(g) + 1;
        let Ok(mut env) = crate::env::DefenderEnv::new(*settings, "stab") else { return json!({ "error": "no `stab` attacker" }) };
        let Ok(mut heuristic) = library.instantiate("heuristic", Role::Defender, &settings.arena, settings.rules.tick_s as f32) else {
            return json!({ "error": "no heuristic" });
        };
        heuristic.reset(crate::game_loop::setup::derive_seed(seed, crate::game_loop::setup::streams::DEFENDER));
        let t = Instant::now();
        let Ok(mut obs) = env.reset(seed) else { return json!({ "error": "reset failed" }) };
        loop {
            let action = heuristic.act(&Observation { values: obs }).map_or([0.0; 6], |a| a.values);
            let Ok(step) = env.step(action) else { return json!({ "error": "step failed" }) };
            steps += 1;
            obs = step.observation;
            if step.terminated {
                break;
            }
        }
        wall.push(t.elapsed().as_secs_f64());
    }
    if wall.is_empty() {
        return json!({ "games": 0 });
    }
    let total: f64 = wall.iter().sum();
    wall.sort_by(f64::total_cmp);
    let median = wall[wall.len() / 2];
    let loop_median = loop_figures["game_wall_s_median"].as_f64();
    json!({
        "attacker": "stab",
        "games": games,
        "game_wall_s_median": median,
        "steps_per_s_one_core": steps as f64 / total,
        "speedup_over_real_time_one_core": settings.rules.round_s() / median,
        "env_over_loop_game_wall": loop_median.map(|l| median / l),
    })
}

/// ONNX inference of the 2×256 MLP: dense evaluator, tract, and onnxruntime where installed.
pub fn onnx_bench(evaluations: usize) -> Value {
    let path = bench_model_path();
    let mut p = match OnnxPolicy::load(&path) {
        Ok(p) => p,
        Err(e) => return json!({ "error": e.to_string() }),
    };
    let obs = Observation { values: [0.1; 25] };
    let mut dense = Vec::with_capacity(evaluations);
    let mut tract = Vec::with_capacity(evaluations);
    for k in 0..evaluations {
        let mut o = obs;
        o.values[0] = (k % 100) as f32 * 0.01;
        let t = Instant::now();
        let _ = std::hint::black_box(p.act(&o));
        dense.push(t.elapsed().as_nanos() as u64);
        let t = Instant::now();
        let _ = std::hint::black_box(p.evaluate_tract(&o.values));
        tract.push(t.elapsed().as_nanos() as u64);
    }
    let dense_q = stats_us(dense);
    let tract_q = stats_us(tract);
    let ort = onnxruntime_median_us(&path, evaluations);
    let ratio = |q: &Value| match (&ort, q["median_us"].as_f64()) {
        (Ok(o), Some(m)) => json!(m / o),
        _ => Value::Null,
    };
    json!({
        "model": "2×256 tanh MLP, 25 → 6 (random weights, policies/fixtures/onnx/mlp_2x256.onnx)",
        "evaluator_in_tick": p.metadata().evaluator,
        "dense": dense_q,
        "tract": tract_q,
        "onnxruntime_median_us": ort.as_ref().map_or_else(|e| json!(e), |v| json!(v)),
        "dense_over_onnxruntime_median": ratio(&dense_q),
        "tract_over_onnxruntime_median": ratio(&tract_q),
    })
}

/// Median of `n` single-observation `session.run` calls of onnxruntime on `path`, in µs, by a
/// Python subprocess; an explanation when Python or onnxruntime is missing.
fn onnxruntime_median_us(path: &Path, n: usize) -> Result<f64, String> {
    let script = format!(
        "import time, numpy as np, onnxruntime as ort\n\
         o = ort.SessionOptions(); o.intra_op_num_threads = 1; o.inter_op_num_threads = 1\n\
         s = ort.InferenceSession(r'{}', o, providers=['CPUExecutionProvider'])\n\
         x = np.full((1, 25), 0.1, dtype=np.float32); t = []\n\
         for k in range({n}):\n    x[0, 0] = (k % 100) * 0.01; a = time.perf_counter_ns(); s.run(None, {{'obs': x}}); t.append(time.perf_counter_ns() - a)\n\
         t.sort(); print(t[len(t) // 2] / 1000.0)\n",
        path.display()
    );
    let out = Command::new(peer_python()).args(["-c", &script]).output().map_err(|e| format!("not run: python: {e}"))?;
    if !out.status.success() {
        return Err(format!("not run: {}", String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("python failed")));
    }
    String::from_utf8_lossy(&out.stdout).trim().parse().map_err(|e| format!("not run: {e}"))
}

/// The Python to run peers with: the project's virtual environment where it exists
/// (`runtime/scripts/requirements-mujoco.txt` installs MuJoCo into `.venv`), else `python3`.
pub fn peer_python() -> PathBuf {
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    if venv.exists() {
        venv
    } else {
        PathBuf::from("python3")
    }
}

/// The same arm stepped in MuJoCo (Python `mujoco`), side by side in this run where it is
/// installed: MuJoCo loads `runtime/assets/pr2_right_arm.urdf` with its own URDF importer (which
/// merges fixed-joint links: 8 bodies, where rapier's multibody has 14), at the same 1 ms
/// timestep, with the plant's armature (0.01 kg·m²), its Euler integrator, contacts off (the
/// fast plant has no arm contacts either), under gravity with no torques. Two figures: the
/// median and p99 of one `mj_step` call from Python (which includes Python's call overhead),
/// and the mean step inside `mujoco.rollout` (many steps in one C call: MuJoCo's own cost,
/// the fair peer of a step called from Rust).
pub fn mujoco_bench(steps: usize) -> Value {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/pr2_right_arm.urdf");
    let script = format!(
        "import time, mujoco, numpy as np\n\
         from mujoco import rollout\n\
         m = mujoco.MjModel.from_xml_path(r'{}'); m.opt.timestep = 0.001; m.dof_armature[:] = 0.01\n\
         m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT; d = mujoco.MjData(m)\n\
         for _ in range(500): mujoco.mj_step(m, d)\n\
         t = []\n\
         for _ in range({steps}):\n    a = time.perf_counter_ns(); mujoco.mj_step(m, d); t.append(time.perf_counter_ns() - a)\n\
         t.sort()\n\
         s0 = np.concatenate([[d.time], d.qpos, d.qvel]).reshape(1, -1)\n\
         r = []\n\
         for _ in range(5):\n    a = time.perf_counter_ns(); rollout.rollout(m, d, s0, nstep={steps}); r.append((time.perf_counter_ns() - a) / {steps})\n\
         r.sort(); print(t[len(t) // 2] / 1000.0, t[int(len(t) * 0.99)] / 1000.0, m.nbody, mujoco.__version__, r[len(r) // 2] / 1000.0)\n",
        urdf.display()
    );
    let out = match Command::new(peer_python()).args(["-c", &script]).output() {
        Ok(o) if o.status.success() => o,
        Ok(o) => return json!({ "not_run": String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or("python failed").to_owned() }),
        Err(e) => return json!({ "not_run": format!("python3: {e}") }),
    };
    let text = String::from_utf8_lossy(&out.stdout);
    match parse_mujoco_figures(&text) {
        Ok(v) => v,
        Err(e) => json!({ "not_run": format!("the MuJoCo peer's output: {e}") }),
    }
}

/// The peer's one line, `median p99 bodies version rollout_mean`: every field must parse (a
/// figure that does not is named, never left out).
fn parse_mujoco_figures(text: &str) -> Result<Value, String> {
    let f: Vec<&str> = text.split_whitespace().collect();
    if f.len() != 5 {
        return Err(format!("expected 5 fields (median p99 bodies version rollout_mean), got {}: `{}`", f.len(), text.trim()));
    }
    let number = |i: usize, name: &str| f[i].parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("field {} ({name}) `{}` is not a number", i + 1, f[i]));
    let bodies = f[2].parse::<u32>().map_err(|e| format!("field 3 (bodies) `{}`: {e}", f[2]))?;
    Ok(json!({
        "step_median_us": number(0, "median")?,
        "step_p99_us": number(1, "p99")?,
        "rollout_step_mean_us": number(4, "rollout_mean")?,
        "bodies": bodies,
        "mujoco_version": f[3],
    }))
}

#[cfg(test)]
mod tests {
    use super::parse_mujoco_figures;

    #[test]
    fn the_mujoco_peers_line_parses_whole_or_is_refused_by_field() {
        let v = parse_mujoco_figures("7.1 9.5 8 3.3.0 1.2\n").unwrap();
        assert_eq!((v["step_median_us"].as_f64(), v["bodies"].as_u64(), v["mujoco_version"].as_str()), (Some(7.1), Some(8), Some("3.3.0")));
        assert!(parse_mujoco_figures("7.1 9.5 8 3.3.0 x").unwrap_err().contains("field 5 (rollout_mean) `x`"));
        assert!(parse_mujoco_figures("7.1 9.5 eight 3.3.0 1.2").unwrap_err().contains("field 3 (bodies)"));
        assert!(parse_mujoco_figures("7.1 9.5").unwrap_err().contains("expected 5 fields"));
    }
}
