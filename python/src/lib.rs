//! `fencing._fencing`: the game stepped from Python. Thin on purpose: every step is
//! [`fencing_runtime::env`]'s, with the GIL released while the game runs; the Gymnasium classes
//! (`python/fencing/env.py`) wrap these in spaces and numpy arrays.
//!
//! Actions go to the game as the runtime takes a policy's: six numbers, clipped to [−1, 1] by
//! the action scaling, a NaN holding the arm (defender) or the bat (attacker). A wrong length is
//! a `ValueError`; nothing from Python can panic the game.

use std::sync::Mutex;

use fencing_game::{Arena, Rules};
use fencing_policies::{Library, Observation, Policy, Role, ACTION_V1_LEN, OBSERVATION_V1_LEN};
use fencing_runtime::env::{AttackerEnv, DefenderEnv, DuelEnv, DuelStep, EnvError, EnvStep};
use fencing_runtime::game_loop::setup::{derive_seed, policies, simulated_game, streams, SimulationSettings, SIMULATION_START_NS};
use fencing_runtime::game_loop::{play, NullSink, SimulatedClock};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

fn settings() -> SimulationSettings {
    SimulationSettings::new(Arena::default(), Rules::default())
}

fn env_err(e: EnvError) -> PyErr {
    match e {
        EnvError::Setup(s) => PyValueError::new_err(s.to_string()),
        EnvError::NoGame(_) => PyRuntimeError::new_err(e.to_string()),
    }
}

fn action_of(values: &[f32]) -> PyResult<[f32; ACTION_V1_LEN]> {
    <[f32; ACTION_V1_LEN]>::try_from(values)
        .map_err(|_| PyValueError::new_err(format!("an action v1 has {ACTION_V1_LEN} values, this one has {}", values.len())))
}

/// A step for Python: (observation, reward, terminated, the tick's record as JSON, the game's
/// summary as JSON once terminated). JSON because the record is the runtime's own serialised
/// form (events, contacts, interventions by name, the truth), the same as `fencing simulate`'s.
type PyStep = (Vec<f32>, f64, bool, u32, String, Option<String>);

/// A step's record and summary as the runtime's own JSON.
fn record_json(record: &fencing_runtime::game_loop::TickRecord, summary: Option<&fencing_runtime::game_loop::GameSummary>) -> PyResult<(String, Option<String>)> {
    let err = |e: serde_json::Error| PyRuntimeError::new_err(e.to_string());
    Ok((serde_json::to_string(record).map_err(err)?, summary.map(serde_json::to_string).transpose().map_err(err)?))
}

fn py_step(s: EnvStep) -> PyResult<PyStep> {
    let (record, summary) = record_json(&s.record, s.summary.as_ref())?;
    Ok((s.observation.to_vec(), s.reward, s.terminated, s.ticks, record, summary))
}

fn lock<T>(m: &Mutex<T>) -> PyResult<std::sync::MutexGuard<'_, T>> {
    m.lock().map_err(|_| PyRuntimeError::new_err("the environment was poisoned by an earlier failure"))
}

/// Both environments, for the two classes' shared methods (a `#[pyclass]` cannot be generic).
trait Stepped: Send {
    fn reset(&mut self, seed: u64) -> Result<[f32; OBSERVATION_V1_LEN], EnvError>;
    fn step(&mut self, action: [f32; ACTION_V1_LEN]) -> Result<EnvStep, EnvError>;
}

impl Stepped for DefenderEnv {
    fn reset(&mut self, seed: u64) -> Result<[f32; OBSERVATION_V1_LEN], EnvError> {
        DefenderEnv::reset(self, seed)
    }
    fn step(&mut self, action: [f32; ACTION_V1_LEN]) -> Result<EnvStep, EnvError> {
        DefenderEnv::step(self, action)
    }
}

impl Stepped for AttackerEnv {
    fn reset(&mut self, seed: u64) -> Result<[f32; OBSERVATION_V1_LEN], EnvError> {
        AttackerEnv::reset(self, seed)
    }
    fn step(&mut self, action: [f32; ACTION_V1_LEN]) -> Result<EnvStep, EnvError> {
        AttackerEnv::step(self, action)
    }
}

/// Reset with the GIL released.
fn reset_in<E: Stepped>(py: Python<'_>, m: &Mutex<E>, seed: u64) -> PyResult<Vec<f32>> {
    let mut guard = lock(m)?;
    let env = &mut *guard;
    let obs = py.detach(|| env.reset(seed)).map_err(env_err)?;
    Ok(obs.to_vec())
}

/// Step with the GIL released.
fn step_in<E: Stepped>(py: Python<'_>, m: &Mutex<E>, action: &[f32]) -> PyResult<PyStep> {
    let a = action_of(action)?;
    let mut guard = lock(m)?;
    let env = &mut *guard;
    let s = py.detach(|| env.step(a)).map_err(env_err)?;
    py_step(s)
}

/// The defender's side against a named attacker (`DefenderEnv` in Rust).
#[pyclass(module = "fencing._fencing")]
struct DefenderCore {
    env: Mutex<DefenderEnv>,
}

#[pymethods]
impl DefenderCore {
    #[new]
    #[pyo3(signature = (attacker = "person"))]
    fn new(attacker: &str) -> PyResult<Self> {
        Ok(Self { env: Mutex::new(DefenderEnv::new(settings(), attacker).map_err(env_err)?) })
    }

    /// The first observation of the game with `seed`.
    fn reset(&self, py: Python<'_>, seed: u64) -> PyResult<Vec<f32>> {
        reset_in(py, &self.env, seed)
    }

    /// Play the decision with `action`: (observation, reward, terminated, ticks, record, summary).
    fn step(&self, py: Python<'_>, action: Vec<f32>) -> PyResult<PyStep> {
        step_in(py, &self.env, &action)
    }
}

/// The person's side against a named defender (`AttackerEnv` in Rust).
#[pyclass(module = "fencing._fencing")]
struct AttackerCore {
    env: Mutex<AttackerEnv>,
}

#[pymethods]
impl AttackerCore {
    #[new]
    #[pyo3(signature = (defender = "heuristic"))]
    fn new(defender: &str) -> PyResult<Self> {
        Ok(Self { env: Mutex::new(AttackerEnv::new(settings(), defender).map_err(env_err)?) })
    }

    /// The first observation of the game with `seed` (the end of its tick 0).
    fn reset(&self, py: Python<'_>, seed: u64) -> PyResult<Vec<f32>> {
        reset_in(py, &self.env, seed)
    }

    /// Move the person's bat by `action` and play the next tick.
    fn step(&self, py: Python<'_>, action: Vec<f32>) -> PyResult<PyStep> {
        step_in(py, &self.env, &action)
    }
}

/// A duel step for Python: (defender observation, defender decides, attacker observation, the
/// attacker's reward, terminated, the tick's record as JSON, the summary as JSON once terminated).
type PyDuelStep = (Vec<f32>, bool, Vec<f32>, f64, bool, String, Option<String>);

fn py_duel_step(s: DuelStep) -> PyResult<PyDuelStep> {
    let (record, summary) = record_json(&s.record, s.summary.as_ref())?;
    Ok((s.defender_observation.to_vec(), s.defender_decides, s.attacker_observation.to_vec(), s.reward, s.terminated, record, summary))
}

/// Both sides together, one tick a step (`DuelEnv` in Rust; the attacker one tick late).
#[pyclass(module = "fencing._fencing")]
struct DuelCore {
    env: Mutex<DuelEnv>,
}

#[pymethods]
impl DuelCore {
    #[new]
    fn new() -> Self {
        Self { env: Mutex::new(DuelEnv::new(settings())) }
    }

    /// The game with `seed` observed at tick 0: (defender observation, it decides, attacker
    /// observation).
    fn reset(&self, py: Python<'_>, seed: u64) -> PyResult<(Vec<f32>, bool, Vec<f32>)> {
        let mut guard = lock(&self.env)?;
        let env = &mut *guard;
        let (d, decides, a) = py.detach(|| env.reset(seed)).map_err(env_err)?;
        Ok((d.to_vec(), decides, a.to_vec()))
    }

    /// Play the tick with both actions.
    fn step(&self, py: Python<'_>, defender: Vec<f32>, attacker: Vec<f32>) -> PyResult<PyDuelStep> {
        let (d, a) = (action_of(&defender)?, action_of(&attacker)?);
        let mut guard = lock(&self.env)?;
        let env = &mut *guard;
        let s = py.detach(|| env.step(d, a)).map_err(env_err)?;
        py_duel_step(s)
    }
}

/// N defender environments against one attacker, stepped together in Rust on every core (the
/// vectorised form). Each game that ends is reset at once with the next seed of its own
/// sequence (environment i plays seeds base + i, base + i + N, …), its last observation
/// replaced by the new game's first, as Gymnasium's same-step autoreset has it. The games run on
/// a pool of its own (rayon: threads kept between calls, one environment a task), so a step
/// costs no thread start.
#[pyclass(module = "fencing._fencing")]
struct DefenderVecCore {
    envs: Mutex<Vec<(DefenderEnv, u64)>>,
    pool: rayon::ThreadPool,
}

/// A finished game: (environment index, seed, official score, true score).
type Finished = (usize, u64, i64, Option<i64>);

/// One vector step for Python: (observations N×25 flat, rewards, terminated, ticks, the
/// finished games).
type PyVecStep = (Vec<f32>, Vec<f64>, Vec<bool>, Vec<u32>, Vec<Finished>);

#[pymethods]
impl DefenderVecCore {
    /// `n` environments against `attacker`, on `threads` threads (default: the machine's cores).
    #[new]
    #[pyo3(signature = (attacker, n, threads = None))]
    fn new(attacker: &str, n: usize, threads: Option<usize>) -> PyResult<Self> {
        if n == 0 {
            return Err(PyValueError::new_err("a vector of environments needs at least one"));
        }
        let envs = (0..n).map(|_| DefenderEnv::new(settings(), attacker).map(|e| (e, 0))).collect::<Result<Vec<_>, _>>().map_err(env_err)?;
        let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get())).clamp(1, n);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("fencing-vec-{i}"))
            .build()
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the environments' threads: {e}")))?;
        Ok(Self { envs: Mutex::new(envs), pool })
    }

    /// Reset every environment: environment i plays seed `seed + i` first. Observations N×25.
    fn reset(&self, py: Python<'_>, seed: u64) -> PyResult<Vec<f32>> {
        use rayon::prelude::*;
        let mut guard = lock(&self.envs)?;
        let envs = &mut *guard;
        let pool = &self.pool;
        let out = py.detach(|| -> Result<Vec<f32>, EnvError> {
            let mut obs = vec![0.0f32; envs.len() * OBSERVATION_V1_LEN];
            pool.install(|| {
                envs.par_iter_mut().zip(obs.par_chunks_mut(OBSERVATION_V1_LEN)).enumerate().try_for_each(|(i, ((env, s), o))| {
                    *s = seed.wrapping_add(i as u64);
                    o.copy_from_slice(&env.reset(*s)?);
                    Ok::<(), EnvError>(())
                })
            })?;
            Ok(obs)
        });
        out.map_err(env_err)
    }

    /// Step every environment with its action (N×6 flat).
    fn step(&self, py: Python<'_>, actions: Vec<f32>) -> PyResult<PyVecStep> {
        use rayon::prelude::*;
        let mut guard = lock(&self.envs)?;
        let envs = &mut *guard;
        let n = envs.len();
        if actions.len() != n * ACTION_V1_LEN {
            return Err(PyValueError::new_err(format!("{n} environments take {} action values ({n} × {ACTION_V1_LEN}), not {}", n * ACTION_V1_LEN, actions.len())));
        }
        let pool = &self.pool;
        let out = py.detach(|| -> Result<PyVecStep, EnvError> {
            let mut obs = vec![0.0f32; n * OBSERVATION_V1_LEN];
            let mut rewards = vec![0.0f64; n];
            let mut done = vec![false; n];
            let mut ticks = vec![0u32; n];
            let finished: Vec<Option<Finished>> = pool.install(|| {
                envs.par_iter_mut()
                    .zip(actions.par_chunks(ACTION_V1_LEN))
                    .zip(obs.par_chunks_mut(OBSERVATION_V1_LEN))
                    .zip(rewards.par_iter_mut().zip(done.par_iter_mut()).zip(ticks.par_iter_mut()))
                    .enumerate()
                    .map(|(i, (((( env, seed), a), o), ((reward, done), ticks)))| -> Result<Option<Finished>, EnvError> {
                        let mut action = [0.0f32; ACTION_V1_LEN];
                        action.copy_from_slice(a);
                        let step = env.step(action)?;
                        *reward = step.reward;
                        *done = step.terminated;
                        *ticks = step.ticks;
                        match step.summary {
                            Some(summary) => {
                                let end = (i, *seed, summary.score.total, summary.true_score.map(|t| t.total));
                                *seed = seed.wrapping_add(n as u64);
                                o.copy_from_slice(&env.reset(*seed)?);
                                Ok(Some(end))
                            }
                            None => {
                                o.copy_from_slice(&step.observation);
                                Ok(None)
                            }
                        }
                    })
                    .collect::<Result<Vec<_>, _>>()
            })?;
            Ok((obs, rewards, done, ticks, finished.into_iter().flatten().collect()))
        });
        out.map_err(env_err)
    }

    /// How many environments.
    fn __len__(&self) -> PyResult<usize> {
        Ok(lock(&self.envs)?.len())
    }
}

/// A policy of the shipped library, seeded as a game with `seed` seeds it (for tests and for
/// playing the library's policies against a Python one).
#[pyclass(module = "fencing._fencing")]
struct LibraryPolicy {
    policy: Mutex<Box<dyn Policy>>,
    role: Role,
}

#[pymethods]
impl LibraryPolicy {
    /// `role` is "defender" or "attacker"; `library` a library folder (a `manifest.toml`, as
    /// `fencing.onnx.write_library` writes one) instead of the shipped library.
    #[new]
    #[pyo3(signature = (name, role, library = None))]
    fn new(name: &str, role: &str, library: Option<std::path::PathBuf>) -> PyResult<Self> {
        let role = match role {
            "defender" => Role::Defender,
            "attacker" => Role::Attacker,
            other => return Err(PyValueError::new_err(format!("role `{other}`: expected `defender` or `attacker`"))),
        };
        let s = settings();
        let library = match library {
            Some(dir) => Library::load(&dir).map_err(|e| PyValueError::new_err(e.to_string()))?,
            None => Library::shipped(),
        };
        let policy = library.instantiate(name, role, &s.arena, s.rules.tick_s as f32).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Self { policy: Mutex::new(policy), role })
    }

    /// Seed it as the game with `seed` seeds its side.
    fn reset_for_game(&self, seed: u64) -> PyResult<()> {
        let stream = match self.role {
            Role::Defender => streams::DEFENDER,
            Role::Attacker => streams::ATTACKER,
        };
        lock(&self.policy)?.reset(derive_seed(seed, stream));
        Ok(())
    }

    /// Its action for an observation v1 (a policy's error is a `RuntimeError`).
    fn act(&self, observation: Vec<f32>) -> PyResult<Vec<f32>> {
        let values = <[f32; OBSERVATION_V1_LEN]>::try_from(observation.as_slice())
            .map_err(|_| PyValueError::new_err(format!("an observation v1 has {OBSERVATION_V1_LEN} values, this one has {}", observation.len())))?;
        let a = lock(&self.policy)?.act(&Observation { values }).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(a.values.to_vec())
    }
}

/// The official score and the loop ticks of `fencing simulate --defender D --attacker A --seed S`'s
/// game, played by the loop itself (what the environments are checked against).
#[pyfunction]
fn simulate(py: Python<'_>, defender: &str, attacker: &str, seed: u64) -> PyResult<(i64, u32)> {
    let (defender, attacker) = (defender.to_string(), attacker.to_string());
    // Built and played inside, so that nothing that is not `Send` crosses the GIL's release.
    let summary = py.detach(move || -> Result<_, String> {
        let s = settings();
        let (d, a) = policies(&Library::shipped(), &s, &defender, &attacker).map_err(|e| e.to_string())?;
        let mut game = simulated_game(&s, d, a, seed).map_err(|e| e.to_string())?;
        let mut clock = SimulatedClock::starting_at(SIMULATION_START_NS);
        Ok(play(&mut game, &mut clock, &mut NullSink))
    });
    let summary = summary.map_err(PyValueError::new_err)?;
    Ok((summary.score.total, summary.loop_ticks))
}

#[pymodule]
fn _fencing(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<DefenderCore>()?;
    m.add_class::<AttackerCore>()?;
    m.add_class::<LibraryPolicy>()?;
    m.add_class::<DuelCore>()?;
    m.add_class::<DefenderVecCore>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add("OBSERVATION_LEN", OBSERVATION_V1_LEN)?;
    m.add("ACTION_LEN", ACTION_V1_LEN)?;
    // The bound the project's trainers put on an attacker's action (fraction of action v1's
    // attacker scale, per entry): see `fencing.env.AttackerEnv`.
    m.add("ATTACKER_GAIN", fencing_runtime::train::ATTACKER_GAIN.to_vec())?;
    Ok(())
}
