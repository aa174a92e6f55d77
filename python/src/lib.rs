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
use fencing_runtime::env::{AttackerEnv, DefenderEnv, EnvError, EnvStep};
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

fn py_step(s: EnvStep) -> PyResult<PyStep> {
    let record = serde_json::to_string(&s.record).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let summary = s.summary.map(|x| serde_json::to_string(&x)).transpose().map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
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

/// A policy of the shipped library, seeded as a game with `seed` seeds it (for tests and for
/// playing the library's policies against a Python one).
#[pyclass(module = "fencing._fencing")]
struct LibraryPolicy {
    policy: Mutex<Box<dyn Policy>>,
    role: Role,
}

#[pymethods]
impl LibraryPolicy {
    /// `role` is "defender" or "attacker".
    #[new]
    fn new(name: &str, role: &str) -> PyResult<Self> {
        let role = match role {
            "defender" => Role::Defender,
            "attacker" => Role::Attacker,
            other => return Err(PyValueError::new_err(format!("role `{other}`: expected `defender` or `attacker`"))),
        };
        let s = settings();
        let policy = Library::shipped().instantiate(name, role, &s.arena, s.rules.tick_s as f32).map_err(|e| PyValueError::new_err(e.to_string()))?;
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
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add("OBSERVATION_LEN", OBSERVATION_V1_LEN)?;
    m.add("ACTION_LEN", ACTION_V1_LEN)?;
    Ok(())
}
