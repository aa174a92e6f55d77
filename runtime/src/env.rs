//! The game stepped from outside: the core of the Python environments (issue 19), which wrap it.
//!
//! It is the very game `fencing simulate` plays — the same plant, controller and safety limits,
//! simulated tracker and filter, rules and synthetic players, built by the same
//! [`simulated_game`] — with the defender's decision handed out: [`DefenderEnv::reset`] returns
//! the first observation v1 the defender policy would be given, and [`DefenderEnv::step`] takes
//! the action v1 the policy would have returned and plays on to the next decision.
//!
//! How it stays the same game: [`Game::tick`] is read → decide → act → score → emit; the
//! environment calls [`Game::observe`] (read, and the observation decide builds) and
//! [`Game::advance`] (act, score, emit with the given action), the same code `tick` runs, on the
//! clock `play` uses in simulation (tick k at start + k · tick, never late). A tick without a
//! track has no decision (decide returns none and the arm holds), so the environment plays it
//! itself and adds its score change to the step's reward. `runtime/tests/game_env.rs` checks it
//! tick for tick against [`play`](crate::game_loop::play).
//!
//! Actions are taken as the runtime takes them, not checked here: the controller scales the
//! action v1 to its bounds and clips there, and a non-finite value holds the arm (the watchdog),
//! as a policy's NaN does. The step reports the tick's record, so a caller sees the hold.
//!
//! [`AttackerEnv`] is the same for the person's side: the synthetic person's attacker policy
//! decides in each tick's emit phase, after the robot has moved, on its own bat and the robot's
//! as they are ([`Game::attacker_observation`]); the environment hands that observation out and
//! moves the bat by the caller's action ([`Game::attack`]), as the emit phase moves it by the
//! policy's (a non-finite action holds the bat, and is counted, as a policy's is). The person's
//! first pose is the one a policy without a kinematic start gets (a trained network): the
//! synthetic players' guard. The tones the person hears are in each step's record
//! (`record.frame.events`).

use fencing_policies::{Action, Library, Observation, Policy, PolicyError, Role, OBSERVATION_V1_LEN};

use crate::controller::ACTION_DIM;
use crate::game_loop::setup::{policies, simulated_game, SetupError, SimulationSettings, SIMULATION_START_NS};
use crate::game_loop::{Game, GameSummary, TickRecord};

/// The defender's seat in an environment's game: the environment decides, so the game never
/// asks this policy (if it did, it would get an error and the arm would hold).
#[derive(Debug)]
struct OutsideDefender;

impl Policy for OutsideDefender {
    fn name(&self) -> &str {
        "outside"
    }
    fn role(&self) -> Role {
        Role::Defender
    }
    fn reset(&mut self, _seed: u64) {}
    fn act(&mut self, _observation: &Observation) -> Result<Action, PolicyError> {
        Err(PolicyError::Evaluation { policy: "outside".into(), reason: "the environment's caller decides".into() })
    }
}

/// The person's seat in an environment's game: the environment decides (the game's emit phase
/// keeps the observation instead of asking this policy).
#[derive(Debug)]
struct OutsideAttacker;

impl Policy for OutsideAttacker {
    fn name(&self) -> &str {
        "outside"
    }
    fn role(&self) -> Role {
        Role::Attacker
    }
    fn reset(&mut self, _seed: u64) {}
    fn act(&mut self, _observation: &Observation) -> Result<Action, PolicyError> {
        Err(PolicyError::Evaluation { policy: "outside".into(), reason: "the environment's caller decides".into() })
    }
}

/// What went wrong outside the game.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The game could not be set up (a name not in the library, a bad setting).
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// `step` before `reset`, or after the game ended.
    #[error("step without a game in progress: call reset first (the last game {0})")]
    NoGame(&'static str),
}

/// One step: what the tick (and any undecided ticks after it) did, and the next decision.
#[derive(Debug, Clone)]
pub struct EnvStep {
    /// The next decision's observation v1 (zeros once the game is over).
    pub observation: [f32; OBSERVATION_V1_LEN],
    /// The defender's reward: minus the official score's change over this step's ticks.
    pub reward: f64,
    /// The round is over (or the game was aborted by the pacing policy).
    pub terminated: bool,
    /// Ticks played by this step: the decided one and those without a track after it (the
    /// first step also those before the first decision).
    pub ticks: u32,
    /// The decided tick's record (events, contacts, interventions, truth).
    pub record: TickRecord,
    /// The summary, once terminated.
    pub summary: Option<GameSummary>,
}

// SAFETY (both environments' `Send`): a `Game` is not `Send` only because of
// `PersonSide::Tracked`, whose iceoryx2 subscriber is single-threaded (an `Rc`). An environment's
// games are built by `simulated_game` alone, whose person is always `PersonSide::Simulated`, so
// no environment ever holds a subscriber; every other part of its game is `Send`, which
// `_every_other_part_is_send` checks at compile time. The Python environments need `Send` to
// step with the GIL released.
unsafe impl Send for DefenderEnv {}
unsafe impl Send for AttackerEnv {}

#[allow(dead_code)]
fn _every_other_part_is_send() {
    fn send<T: Send>() {}
    send::<crate::game_loop::SimulatedPerson>();
    send::<crate::controller::DefenderArm>();
    send::<Box<dyn Policy>>();
    send::<fencing_game::Referee>();
    send::<fencing_audio::CueScheduler>();
    send::<crate::game_loop::PersonSense>();
    send::<crate::game_loop::PacingPolicy>();
    send::<crate::controller::InterventionCounts>();
    send::<fencing_game::Arena>();
    send::<fencing_game::Rules>();
    send::<Library>();
    send::<SimulationSettings>();
    send::<Observation>();
    send::<Option<TickRecord>>();
}

/// The defender's side of a simulated game against a named attacker of the library.
pub struct DefenderEnv {
    settings: SimulationSettings,
    library: Library,
    attacker: String,
    game: Option<Game>,
    tick_ns: u64,
    /// The tick to play next.
    k: u64,
    /// The official score after the last tick played.
    score: i64,
    /// Ticks played by `reset` before the first decision, and their reward: the first step
    /// counts them.
    carried: (u32, f64),
    ended: &'static str,
}

impl std::fmt::Debug for DefenderEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DefenderEnv").field("attacker", &self.attacker).field("tick", &self.k).finish_non_exhaustive()
    }
}

impl DefenderEnv {
    /// An environment against `attacker` (a name `fencing simulate --attacker` takes) in the
    /// shipped library. Fails if the name is not there.
    pub fn new(settings: SimulationSettings, attacker: &str) -> Result<Self, EnvError> {
        let library = Library::shipped();
        // Instantiated once here so that a bad name fails now, not at the first reset.
        policies(&library, &settings, "heuristic", attacker)?;
        let tick_ns = (settings.rules.tick_s * 1e9).round() as u64;
        Ok(Self { settings, library, attacker: attacker.to_string(), game: None, tick_ns, k: 0, score: 0, carried: (0, 0.0), ended: "was never started" })
    }

    /// The observation length (observation v1).
    pub const OBSERVATION_LEN: usize = OBSERVATION_V1_LEN;
    /// The action length (action v1).
    pub const ACTION_LEN: usize = ACTION_DIM;

    /// A new game with `seed` (the same seed as `fencing simulate --seed` gives the same
    /// attacker, tracker noise and arm), played up to the defender's first decision.
    pub fn reset(&mut self, seed: u64) -> Result<[f32; OBSERVATION_V1_LEN], EnvError> {
        let (_, attacker) = policies(&self.library, &self.settings, "heuristic", &self.attacker)?;
        let game = simulated_game(&self.settings, Box::new(OutsideDefender), attacker, seed)?;
        self.game = Some(game);
        self.k = 0;
        self.score = 0;
        let mut reward = 0.0;
        let mut ticks = 0;
        let (obs, _) = self.play_to_next_decision(&mut reward, &mut ticks);
        self.carried = (ticks, reward);
        Ok(obs.map_or([0.0; OBSERVATION_V1_LEN], |o| o.values))
    }

    /// Play the pending decision with `action`, then on to the next decision.
    pub fn step(&mut self, action: [f32; ACTION_DIM]) -> Result<EnvStep, EnvError> {
        let game = self.game.as_mut().ok_or(EnvError::NoGame(self.ended))?;
        let record = game.advance(Some(action), 0, self.tick_ns).ok_or(EnvError::NoGame(self.ended))?;
        self.k += 1;
        let (carried_ticks, carried_reward) = std::mem::take(&mut self.carried);
        let mut reward = carried_reward - (record.frame.score - self.score) as f64;
        self.score = record.frame.score;
        let mut ticks = 1 + carried_ticks;
        let (obs, summary) = self.play_to_next_decision(&mut reward, &mut ticks);
        let terminated = summary.is_some();
        Ok(EnvStep { observation: obs.map_or([0.0; OBSERVATION_V1_LEN], |o| o.values), reward, terminated, ticks, record, summary })
    }

    /// Observe at each next tick; play those without a decision; stop at a decision (its
    /// observation) or at the game's end (its summary, and the game dropped).
    fn play_to_next_decision(&mut self, reward: &mut f64, ticks: &mut u32) -> (Option<Observation>, Option<GameSummary>) {
        let Some(game) = self.game.as_mut() else { return (None, None) };
        while !game.is_over() {
            let now = SIMULATION_START_NS + self.k * self.tick_ns;
            if let Some(obs) = game.observe(now) {
                return (Some(obs), None);
            }
            let Some(record) = game.advance(None, 0, self.tick_ns) else { break };
            self.k += 1;
            *ticks += 1;
            *reward -= (record.frame.score - self.score) as f64;
            self.score = record.frame.score;
        }
        let summary = game.summary();
        self.game = None;
        self.ended = "has ended";
        (None, Some(summary))
    }
}

/// The person's side of a simulated game against a named defender of the library.
pub struct AttackerEnv {
    settings: SimulationSettings,
    library: Library,
    defender: String,
    game: Option<Game>,
    tick_ns: u64,
    /// The tick to play next.
    k: u64,
    /// The official score after the last tick played.
    score: i64,
    last_record: Option<TickRecord>,
    ended: &'static str,
}

impl std::fmt::Debug for AttackerEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AttackerEnv").field("defender", &self.defender).field("tick", &self.k).finish_non_exhaustive()
    }
}

impl AttackerEnv {
    /// An environment against `defender` (a name `fencing simulate --defender` takes) in the
    /// shipped library. Fails if the name is not there.
    pub fn new(settings: SimulationSettings, defender: &str) -> Result<Self, EnvError> {
        let library = Library::shipped();
        policies(&library, &settings, defender, "stab")?;
        let tick_ns = (settings.rules.tick_s * 1e9).round() as u64;
        Ok(Self { settings, library, defender: defender.to_string(), game: None, tick_ns, k: 0, score: 0, last_record: None, ended: "was never started" })
    }

    /// A new game with `seed` (the defender, the tracker noise and the arm as `fencing
    /// simulate --seed` has them), played to the person's first decision: the end of tick 0.
    pub fn reset(&mut self, seed: u64) -> Result<[f32; OBSERVATION_V1_LEN], EnvError> {
        let (defender, _) = policies(&self.library, &self.settings, &self.defender, "stab")?;
        self.game = Some(simulated_game(&self.settings, defender, Box::new(OutsideAttacker), seed)?.with_outside_attacker());
        self.k = 0;
        self.score = 0;
        let (obs, _, _, _, _) = self.play_tick();
        Ok(obs)
    }

    /// Move the person's bat by `action` (action v1 at the attacker's scale) and play the next
    /// tick; the reward is the official score's change over it (the person's).
    pub fn step(&mut self, action: [f32; ACTION_DIM]) -> Result<EnvStep, EnvError> {
        let game = self.game.as_mut().ok_or(EnvError::NoGame(self.ended))?;
        if !game.attack(Action { values: action }) {
            return Err(EnvError::NoGame(self.ended));
        }
        let (observation, reward, terminated, record, summary) = self.play_tick();
        let record = record.ok_or(EnvError::NoGame(self.ended))?;
        Ok(EnvStep { observation, reward, terminated, ticks: 1, record, summary })
    }

    /// One tick with the defender deciding inside; the person's observation from its emit.
    fn play_tick(&mut self) -> ([f32; OBSERVATION_V1_LEN], f64, bool, Option<TickRecord>, Option<GameSummary>) {
        let Some(game) = self.game.as_mut() else { return ([0.0; OBSERVATION_V1_LEN], 0.0, true, None, None) };
        if game.is_over() {
            return ([0.0; OBSERVATION_V1_LEN], 0.0, true, None, self.end());
        }
        let now = SIMULATION_START_NS + self.k * self.tick_ns;
        let record = game.tick(now, 0, self.tick_ns);
        self.k += 1;
        self.last_record = Some(record);
        let reward = (record.frame.score - self.score) as f64;
        self.score = record.frame.score;
        match (game.is_over(), game.attacker_observation()) {
            (false, Some(obs)) => (obs.values, reward, false, Some(record), None),
            _ => ([0.0; OBSERVATION_V1_LEN], reward, true, Some(record), self.end()),
        }
    }

    /// The last tick's record: after `reset`, tick 0's (what the person heard is in its
    /// `frame.events`, unless it was `paused`).
    pub fn last_record(&self) -> Option<&TickRecord> {
        self.last_record.as_ref()
    }

    fn end(&mut self) -> Option<GameSummary> {
        let game = self.game.take()?;
        self.ended = "has ended";
        Some(game.summary())
    }
}

/// One step of both sides ([`DuelEnv`]).
#[derive(Debug, Clone)]
pub struct DuelStep {
    /// The defender's next observation v1 (zeros when it has no decision: see `defender_decides`).
    pub defender_observation: [f32; OBSERVATION_V1_LEN],
    /// Whether the defender decides at the next tick (no track: the arm holds, and the next
    /// step's defender action is not used, as the loop asks no policy then).
    pub defender_decides: bool,
    /// The attacker's next observation v1: its own bat and the robot's at this tick's end.
    pub attacker_observation: [f32; OBSERVATION_V1_LEN],
    /// The attacker's reward, the official score's change over the tick (the defender's is
    /// minus this).
    pub reward: f64,
    /// The round is over (or the game was aborted by the pacing policy).
    pub terminated: bool,
    /// The tick's record.
    pub record: TickRecord,
    /// The summary, once terminated.
    pub summary: Option<GameSummary>,
}

/// Both sides of a simulated game stepped from outside together, one tick per step: the core of
/// the PettingZoo parallel environment.
///
/// The loop is not simultaneous (see the module's note): in tick t the defender decides on the
/// read at its start, then the robot moves, then the person decides its move for tick t + 1 on
/// what it sees at the end of tick t. Both cannot be asked at once without one of them deciding
/// on older information, so here the attacker does: the attacker's action given to
/// [`DuelEnv::step`] for tick t is its answer to the observation the previous step returned (the
/// end of tick t − 1), and it moves the bat for tick t + 1, one tick (10 ms) later than the loop
/// would — a tenth or less of a person's reaction time. The defender's side is exactly the
/// loop's. [`DefenderEnv`] and [`AttackerEnv`] are the exact forms, one side each.
pub struct DuelEnv {
    settings: SimulationSettings,
    game: Option<Game>,
    tick_ns: u64,
    /// The tick to play next (observed, waiting for `step`).
    k: u64,
    score: i64,
    defender_decides: bool,
    ended: &'static str,
}

// SAFETY: as for `DefenderEnv` and `AttackerEnv` above: its game is built by `simulated_game`
// alone, whose person is always simulated.
unsafe impl Send for DuelEnv {}

impl std::fmt::Debug for DuelEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DuelEnv").field("tick", &self.k).finish_non_exhaustive()
    }
}

impl DuelEnv {
    /// An environment of both sides.
    pub fn new(settings: SimulationSettings) -> Self {
        let tick_ns = (settings.rules.tick_s * 1e9).round() as u64;
        Self { settings, game: None, tick_ns, k: 0, score: 0, defender_decides: false, ended: "was never started" }
    }

    /// A new game with `seed` (the tracker noise and the arm as `fencing simulate --seed` has
    /// them), observed at tick 0: (the defender's observation, whether it decides, the
    /// attacker's observation: its bat at the synthetic players' guard and the robot's at rest).
    pub fn reset(&mut self, seed: u64) -> Result<([f32; OBSERVATION_V1_LEN], bool, [f32; OBSERVATION_V1_LEN]), EnvError> {
        let mut game = simulated_game(&self.settings, Box::new(OutsideDefender), Box::new(OutsideAttacker), seed)?.with_outside_attacker();
        let defender = game.observe(SIMULATION_START_NS);
        let attacker = game.attacker_view(0.0).map_or([0.0; OBSERVATION_V1_LEN], |o| o.values);
        self.game = Some(game);
        self.k = 0;
        self.score = 0;
        self.defender_decides = defender.is_some();
        Ok((defender.map_or([0.0; OBSERVATION_V1_LEN], |o| o.values), self.defender_decides, attacker))
    }

    /// Play the observed tick with the defender's `defender` action (unused if it has no
    /// decision) and move the person's bat for the tick after it by `attacker`, then observe the
    /// next tick. Actions are taken as the runtime takes a policy's (clipped; a non-finite one
    /// holds the arm or the bat).
    pub fn step(&mut self, defender: [f32; ACTION_DIM], attacker: [f32; ACTION_DIM]) -> Result<DuelStep, EnvError> {
        let game = self.game.as_mut().ok_or(EnvError::NoGame(self.ended))?;
        let record = game.advance(self.defender_decides.then_some(defender), 0, self.tick_ns).ok_or(EnvError::NoGame(self.ended))?;
        self.k += 1;
        let reward = (record.frame.score - self.score) as f64;
        self.score = record.frame.score;
        // What the person sees at this tick's end, then its move (decided a tick earlier).
        let attacker_observation = game.attacker_observation().map_or([0.0; OBSERVATION_V1_LEN], |o| o.values);
        game.attack(Action { values: attacker });
        if game.is_over() {
            let summary = game.summary();
            self.game = None;
            self.ended = "has ended";
            self.defender_decides = false;
            return Ok(DuelStep { defender_observation: [0.0; OBSERVATION_V1_LEN], defender_decides: false, attacker_observation, reward, terminated: true, record, summary: Some(summary) });
        }
        let defender = game.observe(SIMULATION_START_NS + self.k * self.tick_ns);
        self.defender_decides = defender.is_some();
        Ok(DuelStep {
            defender_observation: defender.map_or([0.0; OBSERVATION_V1_LEN], |o| o.values),
            defender_decides: self.defender_decides,
            attacker_observation,
            reward,
            terminated: false,
            record,
            summary: None,
        })
    }
}
