//! MADDPG and ST-MADDPG in the simulated Fencing Game (issue 18; the seed's section 5.6): the
//! learning arithmetic of [`fencing_training::maddpg`] fed by games of the runtime's own
//! simulation ([`DuelEnv`]: the plant, controller, safety limits, tracker, filter and rules of
//! every other game here), in the seven configurations of 5.6 by name.
//!
//! - [`train`]: co-evolution of a protector and an attacker from fresh networks, game after game.
//!   Each tick both actors act (uniformly at random for the run's first `random_steps` ticks, as
//!   the seed begins its best-response rounds, then μ(s) plus Gaussian noise, clipped to
//!   [−1, 1]; the attacker's through the PPO trainer's bound, `attacker_action`), the transition
//!   goes into the replay buffer, and every `update_every` ticks the learner makes one update
//!   on a sampled batch. The state is the protector's observation v1 (the tracker's view of both
//!   bats); on a tick without a track, when the protector does not decide, it is the attacker's
//!   own observation v1 (the same layout, on the truth). Both actors read it, so either exports
//!   as a policy of the library's contract ([`export`]). The protector's reward is minus the
//!   official score's change (the game is zero-sum, as the seed has it).
//! - The run folder holds `config.json`, `games.jsonl` (one line per game: score, strikes,
//!   updates, the last update's figures) and a checkpoint (`checkpoint.json`: the networks, their
//!   optimisers and counters; `buffer.bin`: the replay buffer), written every
//!   `checkpoint_every` games and at the end, atomically. Every game's randomness is drawn from
//!   the run's seed and the game's index, so a run killed and resumed in the same folder replays
//!   the games since its last checkpoint and then goes on exactly as an uninterrupted run (a
//!   test compares them).
//! - [`evaluate`]: the trained attacker in games against the heuristic protector, with its
//!   aggressiveness (strikes on the target per game: the chapter's Fig. 4.1's axes).
//! - [`pretrain`]: the seed's pre-training (5.6.2), two rounds of best responses (each agent
//!   learning alone in turn, its opponent held), each a run folder; [`RunConfig::coevolution`]
//!   then starts the seven configurations from its last round with the seed's co-evolution
//!   numbers (5.6.3).
//!
//! - [`figures`]: the experiment's figures from its run folders (the seed's Fig. 5.3 and the
//!   chapter's Fig. 4.1 a/b) and its table per configuration.
//!
//! - The attacker's body ([`RunConfig::attacker_body`], `--attacker-body`): its bat, moved by
//!   action v1 as the synthetic players move theirs (the default), or an arm of its own, the
//!   robot's mirrored across the target under the same controller, limits and plant
//!   ([`crate::game_loop::attacker_arm`]): two arms of identical capabilities, as in the seed.

pub mod figures;

use std::io::Write;
use std::path::Path;

use fencing_policies::{Role, OBSERVATION_V1_LEN};
use fencing_training::maddpg::{ActorUpdate, Agent, Maddpg, MaddpgConfig, ReplayBuffer, Transition, Widths};
use fencing_training::{GaussianPolicy, Mlp};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::controller::ACTION_DIM;
use crate::env::{AttackerEnv, DuelEnv};
use crate::game_loop::attacker_arm::ARM_GAIN;
use crate::game_loop::setup::{derive_seed, AttackerBody, SimulationSettings};
use crate::train::{io_error, read_json, write_atomic, write_json_atomic, ATTACKER_GAIN};

/// The seven configurations of section 5.6: MADDPG ("normal"), and ST-MADDPG with the
/// protector (la0) or the attacker (la1) leading at λ = 50, 500, 1000.
pub const CONFIGURATIONS: [&str; 7] = ["normal", "la0-50", "la0-500", "la0-1000", "la1-50", "la1-500", "la1-1000"];

/// The widths of the game's transitions: observation v1 for the state, action v1 for both.
pub const WIDTHS: Widths = Widths { state: OBSERVATION_V1_LEN, protector_action: ACTION_DIM, attacker_action: ACTION_DIM };

/// The actor update a configuration names, with `cg_iterations` of conjugate gradient.
pub fn actor_update(configuration: &str, cg_iterations: usize) -> Result<ActorUpdate, String> {
    match configuration {
        "normal" => return Ok(ActorUpdate::Simultaneous),
        "br-protector" => return Ok(ActorUpdate::BestResponse { learner: Agent::Protector }),
        "br-attacker" => return Ok(ActorUpdate::BestResponse { learner: Agent::Attacker }),
        _ => {}
    }
    let bad = || format!("configuration `{configuration}`: must be one of {}", CONFIGURATIONS.join(", "));
    let (who, lambda) = configuration.split_once('-').ok_or_else(bad)?;
    let leader = match who {
        "la0" => Agent::Protector,
        "la1" => Agent::Attacker,
        _ => return Err(bad()),
    };
    let lambda: f64 = lambda.parse().map_err(|_| bad())?;
    if !(lambda.is_finite() && lambda >= 0.0) {
        return Err(bad());
    }
    Ok(ActorUpdate::Stackelberg { leader, lambda, cg_iterations })
}

/// A run's numbers (written to `config.json`; a resumed run must be given the same).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// One of [`CONFIGURATIONS`] (or `la0-λ` / `la1-λ` for another λ).
    pub configuration: String,
    /// The run's seed: the networks' draw and every game's seed and noise.
    pub seed: u64,
    /// Games of co-evolution.
    pub games: u32,
    /// Uniformly random ticks at the start (the seed: 10⁴).
    pub random_steps: u64,
    /// Transitions per update (the seed: 1024 in co-evolution, 100 in pre-training).
    pub batch: usize,
    /// Ticks between updates (ours).
    pub update_every: u64,
    /// The replay buffer's capacity (the seed: 10⁶).
    pub buffer_capacity: usize,
    /// The exploration noise's standard deviation, in action v1's units (ours).
    pub noise_sd: f64,
    /// Hidden layers of every network (ours).
    pub hidden: Vec<usize>,
    /// The actors' and the critic's Adam step size. The seed's co-evolution rate is 8·10⁻⁵ after
    /// a pre-training at 8·10⁻⁴; without the pre-training the full preset trains at 8·10⁻⁴.
    pub learning_rate: f64,
    /// Conjugate-gradient iterations of the leader's update (the seed: 5).
    pub cg_iterations: usize,
    /// Games between checkpoints.
    pub checkpoint_every: u32,
    /// A run folder whose networks this run starts from (a pre-training's last round), with
    /// fresh optimisers; none: fresh networks.
    #[serde(default)]
    pub init: Option<std::path::PathBuf>,
    /// What the attacker's actions move: its bat (as the synthetic players do) or an arm of its
    /// own like the robot's, mirrored across the target (the seed's 5.6). Runs recorded before
    /// the arm existed read as `bat`.
    #[serde(default)]
    pub attacker_body: AttackerBody,
    /// The discount factor γ of the critic's target. MADDPG's published 0.95 (the seed gives
    /// none) is a horizon of 0.2 s at 100 decisions a second; runs recorded before γ was a
    /// setting read as 0.95.
    #[serde(default = "default_gamma")]
    pub gamma: f64,
}

fn default_gamma() -> f64 {
    MaddpgConfig::default().gamma
}

impl RunConfig {
    /// The experiment's preset: the seed's figures where it gives them (above), ours elsewhere.
    pub fn full(configuration: &str, seed: u64) -> Self {
        Self {
            configuration: configuration.to_string(),
            seed,
            games: 200,
            random_steps: 10_000,
            batch: 1024,
            update_every: 20,
            buffer_capacity: 1_000_000,
            noise_sd: 0.2,
            hidden: vec![64, 64],
            learning_rate: 8e-4,
            cg_iterations: 5,
            checkpoint_every: 10,
            init: None,
            attacker_body: AttackerBody::Bat,
            gamma: default_gamma(),
        }
    }

    /// The seed's co-evolution (5.6.3) from the pre-trained pair in `init`: no random phase,
    /// step size 8·10⁻⁵, batches of 1024.
    pub fn coevolution(configuration: &str, seed: u64, init: &Path) -> Self {
        Self { random_steps: 0, learning_rate: 8e-5, init: Some(init.to_path_buf()), ..Self::full(configuration, seed) }
    }

    /// One best-response round of the seed's pre-training (5.6.2): `learner` alone learns,
    /// beginning with 10⁴ uniformly random ticks, step size 8·10⁻⁴, batches of 100, for `games`
    /// games (the seed does not say how long; ours).
    pub fn best_response(learner: Agent, seed: u64, games: u32, init: Option<&Path>) -> Self {
        let configuration = match learner {
            Agent::Protector => "br-protector",
            Agent::Attacker => "br-attacker",
        };
        Self { games, batch: 100, learning_rate: 8e-4, init: init.map(Path::to_path_buf), ..Self::full(configuration, seed) }
    }

    /// The same with the smoke preset's sizes (CI).
    pub fn smoke_sized(self) -> Self {
        let smoke = Self::smoke(&self.configuration, self.seed);
        Self { random_steps: smoke.random_steps.min(self.random_steps), batch: smoke.batch, update_every: smoke.update_every, buffer_capacity: smoke.buffer_capacity, hidden: smoke.hidden, checkpoint_every: 1, ..self }
    }

    /// What CI runs: two games, small networks and batches (seconds).
    pub fn smoke(configuration: &str, seed: u64) -> Self {
        Self { games: 2, random_steps: 500, batch: 32, update_every: 50, buffer_capacity: 10_000, hidden: vec![16], checkpoint_every: 1, ..Self::full(configuration, seed) }
    }

    fn maddpg(&self) -> Result<MaddpgConfig, String> {
        if !(self.gamma.is_finite() && (0.0..1.0).contains(&self.gamma)) {
            return Err(format!("gamma {}: must be in [0, 1)", self.gamma));
        }
        Ok(MaddpgConfig { gamma: self.gamma, actor_learning_rate: self.learning_rate, critic_learning_rate: self.learning_rate, actor_update: actor_update(&self.configuration, self.cg_iterations)?, ..MaddpgConfig::default() })
    }

    /// The same run asked for more (or fewer) games: what may change between sessions.
    fn identity(&self) -> Self {
        Self { games: 0, ..self.clone() }
    }
}

/// One game of a run (a line of `games.jsonl`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GameRecord {
    /// The game's index in the run.
    pub game: u32,
    /// The game's seed.
    pub seed: u64,
    /// The attacker's score (the protector's is its negative).
    pub attacker_score: i64,
    /// Strikes on the target: entries of the attacker's bat into it.
    pub strikes: u32,
    /// Updates made in the run so far.
    pub updates: u64,
    /// The game's last update's critic loss (none if the game made no update).
    pub critic_loss: Option<f64>,
    /// Its J, the mean Q over its batch.
    pub mean_q: Option<f64>,
    /// Its leader correction norm (0 for MADDPG).
    pub correction_norm: Option<f64>,
    /// Its conjugate-gradient residual (0 for MADDPG).
    pub cg_residual: Option<f64>,
    /// The norm of its protector's ascent direction (for a leading protector, the total
    /// derivative), before clipping; none in records from before it was kept.
    #[serde(default)]
    pub protector_step_norm: Option<f64>,
    /// The same for the attacker.
    #[serde(default)]
    pub attacker_step_norm: Option<f64>,
    /// Wall time of the game and its updates, seconds.
    pub wall_s: f64,
}

#[derive(Serialize, Deserialize)]
struct Checkpoint {
    config: RunConfig,
    games_done: u32,
    steps: u64,
    learner: Maddpg,
}

/// What a run reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunReport {
    /// Games played in the run (all sessions).
    pub games: u32,
    /// Ticks played.
    pub steps: u64,
    /// Updates made.
    pub updates: u64,
    /// Games played in this session (the rest were on record).
    pub played_now: u32,
}

fn entered(was: &mut bool, now: bool) -> u32 {
    let n = u32::from(now && !*was);
    *was = now;
    n
}

fn to_f64(v: &[f32; OBSERVATION_V1_LEN]) -> [f64; OBSERVATION_V1_LEN] {
    v.map(f64::from)
}

/// The game's action for the attacker's actor output `u` ∈ [−1, 1]: `ATTACKER_GAIN ⊙ u`, the
/// bound the PPO trainer's attackers have (2.5 m/s and 6 rad/s at most; action v1's attacker
/// scale is 12 m/s). The buffer and the critic keep `u`. (At u = action v1 itself, the random
/// phase and the exploration noise flung the bat at several m/s and tens of rad/s in a new
/// direction every few ticks: the tracker's filter gated it as an outlier, the safe hold paused
/// the game, and the games were aborted at 10 s paused.)
///
/// An attacker with an arm of its own gets `ARM_GAIN ⊙ u` instead: its actor's range is the
/// robot's action range, and the arm's controller bounds what it does, as it does the robot's.
fn attacker_action(u: &[f64], body: AttackerBody) -> [f32; ACTION_DIM] {
    let mut a = [0.0f32; ACTION_DIM];
    for ((x, y), g) in a.iter_mut().zip(u).zip(attacker_gain(body)) {
        *x = (y * g) as f32;
    }
    a
}

/// The gain of an attacker's actor for `body` (see [`attacker_action`]).
pub fn attacker_gain(body: AttackerBody) -> [f64; ACTION_DIM] {
    match body {
        AttackerBody::Bat => ATTACKER_GAIN,
        AttackerBody::Arm => ARM_GAIN,
    }
}

fn to_action(v: &[f64]) -> [f32; ACTION_DIM] {
    let mut a = [0.0f32; ACTION_DIM];
    for (x, y) in a.iter_mut().zip(v) {
        *x = *y as f32;
    }
    a
}

/// Progress of a run.
pub enum Progress<'a> {
    /// A game was played (or read back from the record).
    Game {
        /// Its record.
        record: &'a GameRecord,
        /// Whether it was on record from an earlier session.
        resumed: bool,
    },
}

/// A run folder's game records (`games.jsonl`; none if it has no such file yet). A line that does
/// not parse is an error naming the file and line.
pub fn read_games(dir: &Path) -> Result<Vec<GameRecord>, String> {
    let path = dir.join("games.jsonl");
    match std::fs::read_to_string(&path) {
        Ok(text) => text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()).map(|(i, l)| serde_json::from_str(l).map_err(|e| format!("{}:{}: {e}", path.display(), i + 1))).collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(e) => Err(io_error(&path, e)),
    }
}

/// A run folder's configuration (`config.json`), which must be there.
pub fn read_config(dir: &Path) -> Result<RunConfig, String> {
    let path = dir.join("config.json");
    read_json(&path)?.ok_or_else(|| format!("{}: no such file (a run folder of `fencing stackelberg train` or `pretrain`)", path.display()))
}

/// Where [`evaluate`]'s result against `defender` is kept in a run folder.
pub fn evaluation_path(dir: &Path, defender: &str) -> std::path::PathBuf {
    dir.join(format!("evaluation-{defender}.json"))
}

/// A run folder's kept evaluation against `defender`, if it has one.
pub fn read_evaluation(dir: &Path, defender: &str) -> Result<Option<Evaluation>, String> {
    read_json(&evaluation_path(dir, defender))
}

/// Keep `evaluation` in the run folder (atomically).
pub fn write_evaluation(dir: &Path, evaluation: &Evaluation) -> Result<(), String> {
    write_json_atomic(&evaluation_path(dir, &evaluation.defender), evaluation)
}

/// A run folder's checkpoint, which must be there.
fn checkpoint_of(dir: &Path) -> Result<Checkpoint, String> {
    let path = dir.join("checkpoint.json");
    read_json(&path)?.ok_or_else(|| format!("{}: no checkpoint (a run folder of `fencing stackelberg train` or `pretrain`)", path.display()))
}

/// The checkpoint's networks, read back from a run folder: (the protector's actor, the
/// attacker's actor, the run's configuration).
pub fn load_actors(dir: &Path) -> Result<(Mlp, Mlp, RunConfig), String> {
    let c = checkpoint_of(dir)?;
    Ok((c.learner.protector, c.learner.attacker, c.config))
}

/// Co-evolve a protector and an attacker in `dir` (see the module documentation); resumes what
/// is on record there.
pub fn train(config: &RunConfig, settings: &SimulationSettings, dir: &Path, mut progress: impl FnMut(Progress<'_>)) -> Result<RunReport, String> {
    let maddpg = config.maddpg()?;
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
    let config_path = dir.join("config.json");
    if let Some(on_record) = read_json::<RunConfig>(&config_path)? {
        if on_record.identity() != config.identity() {
            return Err(format!("{}: the folder holds another run ({} seed {}); use another --out", config_path.display(), on_record.configuration, on_record.seed));
        }
    }
    write_json_atomic(&config_path, config)?;

    let checkpoint_path = dir.join("checkpoint.json");
    let buffer_path = dir.join("buffer.bin");
    let games_path = dir.join("games.jsonl");
    let (mut learner, mut buffer, mut games_done, mut steps) = match read_json::<Checkpoint>(&checkpoint_path)? {
        Some(c) => {
            let raw = std::fs::read(&buffer_path).map_err(|e| io_error(&buffer_path, e))?;
            let buffer = ReplayBuffer::from_bytes(&raw).map_err(|e| format!("{}: {e}", buffer_path.display()))?;
            (c.learner, buffer, c.games_done, c.steps)
        }
        None => {
            let learner = match &config.init {
                Some(from) => {
                    let c = checkpoint_of(from)?;
                    if c.config.hidden != config.hidden {
                        return Err(format!("{}: its networks' hidden layers are {:?}, this run's {:?}", from.display(), c.config.hidden, config.hidden));
                    }
                    if c.config.attacker_body != config.attacker_body {
                        return Err(format!(
                            "{}: its attacker was trained with the attacker body `{}`, this run's is `{}` (--attacker-body)",
                            from.display(),
                            c.config.attacker_body.name(),
                            config.attacker_body.name()
                        ));
                    }
                    c.learner.restarted(maddpg)
                }
                None => Maddpg::new(WIDTHS, &config.hidden, maddpg, &mut ChaCha8Rng::seed_from_u64(derive_seed(config.seed, 1))),
            };
            (learner, ReplayBuffer::new(WIDTHS, config.buffer_capacity), 0, 0)
        }
    };
    // Games on record beyond the checkpoint are played again (their lines replaced): the record
    // keeps exactly the checkpoint's games.
    let mut records = read_games(dir)?;
    records.truncate(games_done as usize);
    let mut lines = String::new();
    for r in &records {
        lines += &(serde_json::to_string(r).map_err(|e| e.to_string())? + "\n");
        progress(Progress::Game { record: r, resumed: true });
    }
    write_atomic(&games_path, lines.as_bytes())?;
    let mut games_file = std::fs::OpenOptions::new().append(true).open(&games_path).map_err(|e| io_error(&games_path, e))?;

    let mut env = DuelEnv::new(SimulationSettings { attacker_body: config.attacker_body, ..*settings });
    let mut played_now = 0;
    while games_done < config.games {
        let mut last = None;
        let start = std::time::Instant::now();
        let game_seed = derive_seed(config.seed, 1000 + u64::from(games_done));
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(game_seed, 77));
        let (d_obs, decides, a_obs) = env.reset(game_seed).map_err(|e| e.to_string())?;
        let mut state = to_f64(if decides { &d_obs } else { &a_obs });
        let mut inside = false;
        let mut strikes = 0;
        let score = loop {
            let (ap, aa) = if steps < config.random_steps {
                let mut uniform = || (0..ACTION_DIM).map(|_| rng.random_range(-1.0..=1.0)).collect::<Vec<f64>>();
                (uniform(), uniform())
            } else {
                (Maddpg::explore(&learner.protector, &state, config.noise_sd, &mut rng), Maddpg::explore(&learner.attacker, &state, config.noise_sd, &mut rng))
            };
            let step = env.step(to_action(&ap), attacker_action(&aa, config.attacker_body)).map_err(|e| e.to_string())?;
            strikes += entered(&mut inside, step.record.frame.contacts.attacker_in_target);
            let next = to_f64(if step.defender_decides { &step.defender_observation } else { &step.attacker_observation });
            buffer
                .push(&Transition { state: &state, protector_action: &ap, attacker_action: &aa, reward: -step.reward, next_state: &next, done: step.terminated })
                .map_err(|e| format!("game {games_done} tick {}: {e}", step.record.frame.tick))?;
            steps += 1;
            state = next;
            if steps > config.random_steps && steps % config.update_every == 0 {
                let batch = buffer.sample(config.batch, &mut rng).map_err(|e| e.to_string())?;
                last = Some(learner.update(&batch));
            }
            if step.terminated {
                break step.summary.map_or(0, |s| s.score.total);
            }
        };
        let record = GameRecord {
            game: games_done,
            seed: game_seed,
            attacker_score: score,
            strikes,
            updates: learner.updates(),
            critic_loss: last.map(|s| s.critic_loss),
            mean_q: last.map(|s| s.mean_q),
            correction_norm: last.map(|s| s.correction_norm),
            cg_residual: last.map(|s| s.cg_residual),
            protector_step_norm: last.map(|s| s.protector_grad_norm),
            attacker_step_norm: last.map(|s| s.attacker_grad_norm),
            wall_s: start.elapsed().as_secs_f64(),
        };
        games_file.write_all((serde_json::to_string(&record).map_err(|e| e.to_string())? + "\n").as_bytes()).map_err(|e| io_error(&games_path, e))?;
        games_file.sync_data().map_err(|e| io_error(&games_path, e))?;
        games_done += 1;
        played_now += 1;
        progress(Progress::Game { record: &record, resumed: false });
        if games_done % config.checkpoint_every.max(1) == 0 || games_done == config.games {
            // The buffer first: a checkpoint never names a buffer older than itself.
            write_atomic(&buffer_path, &buffer.to_bytes())?;
            let c = Checkpoint { config: config.clone(), games_done, steps, learner };
            write_json_atomic(&checkpoint_path, &c)?;
            learner = c.learner;
        }
    }
    Ok(RunReport { games: games_done, steps, updates: learner.updates(), played_now })
}

/// The rounds of the seed's pre-training (5.6.2): two rounds of best responses, the attacker's
/// first in each (ours: a protector's best response to a random attacker would learn nothing of
/// attacks). Each is a run folder under the pre-training's.
pub const PRETRAINING: [(&str, Agent); 4] = [("1-attacker", Agent::Attacker), ("1-protector", Agent::Protector), ("2-attacker", Agent::Attacker), ("2-protector", Agent::Protector)];

/// The seed's pre-training in `dir`: the [`PRETRAINING`] rounds of `games` games each, every
/// round starting from the one before; resumable round by round (each is a [`train`] run).
/// Returns the last round's folder: the pre-trained pair that `RunConfig::coevolution` starts
/// from.
pub fn pretrain(seed: u64, games: u32, smoke: bool, attacker_body: AttackerBody, gamma: f64, settings: &SimulationSettings, dir: &Path, mut progress: impl FnMut(&str, Progress<'_>)) -> Result<std::path::PathBuf, String> {
    let mut previous: Option<std::path::PathBuf> = None;
    for (k, (name, learner)) in PRETRAINING.into_iter().enumerate() {
        // A seed of its own per round: with the pre-training's seed in every round, each round
        // replayed the same random phase in the same games.
        let mut config = RunConfig::best_response(learner, derive_seed(seed, 500 + k as u64), games, previous.as_deref());
        if smoke {
            config = config.smoke_sized();
        }
        config.attacker_body = attacker_body;
        config.gamma = gamma;
        let round = dir.join(name);
        train(&config, settings, &round, |p| progress(name, p))?;
        previous = Some(round);
    }
    Ok(previous.expect("the pre-training has rounds"))
}

/// An attacker's games against one protector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The protector played against.
    pub defender: String,
    /// Each game's score.
    pub scores: Vec<i64>,
    /// Each game's strikes on the target.
    pub strikes: Vec<u32>,
    /// Mean score.
    pub mean_score: f64,
    /// Mean strikes per game (the aggressiveness of the chapter's Fig. 4.1).
    pub mean_strikes: f64,
}

/// `attacker` (an actor on observation v1, deterministic) in `games` games against `defender`,
/// seeded from `seed`, moving `body` (the body it was trained with: its run's).
pub fn evaluate(attacker: &Mlp, body: AttackerBody, settings: &SimulationSettings, defender: &str, games: u32, seed: u64) -> Result<Evaluation, String> {
    let mut env = AttackerEnv::new(SimulationSettings { attacker_body: body, ..*settings }, defender).map_err(|e| e.to_string())?;
    let mut cache = attacker.cache();
    let (mut scores, mut strikes) = (Vec::new(), Vec::new());
    for g in 0..games {
        let mut obs = env.reset(derive_seed(seed, 2000 + u64::from(g))).map_err(|e| e.to_string())?;
        let mut inside = false;
        let mut n = 0;
        loop {
            let x = to_f64(&obs);
            let a = attacker_action(attacker.forward(&x, &mut cache), body);
            let step = env.step(a).map_err(|e| e.to_string())?;
            n += entered(&mut inside, step.record.frame.contacts.attacker_in_target);
            obs = step.observation;
            if step.terminated {
                scores.push(step.summary.map_or(0, |s| s.score.total));
                break;
            }
        }
        strikes.push(n);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let mean_score = mean(&scores.iter().map(|&s| s as f64).collect::<Vec<_>>());
    let mean_strikes = mean(&strikes.iter().map(|&s| f64::from(s)).collect::<Vec<_>>());
    Ok(Evaluation { defender: defender.to_string(), scores, strikes, mean_score, mean_strikes })
}

/// The ONNX bytes of an actor as a policy of the library's contract for `role`, with the run's
/// provenance in its metadata.
pub fn export(actor: &Mlp, role: Role, name: &str, config: &RunConfig, run: &Path) -> Vec<u8> {
    let gain = match role {
        Role::Attacker => attacker_gain(config.attacker_body).to_vec(),
        Role::Defender => vec![1.0; actor.output_len()],
    };
    let policy = GaussianPolicy { mean: actor.clone(), log_std: vec![0.0; actor.output_len()], gain };
    let extra = [
        ("trainer".to_string(), "st-maddpg".to_string()),
        ("configuration".to_string(), config.configuration.clone()),
        ("seed".to_string(), config.seed.to_string()),
        ("attacker_body".to_string(), config.attacker_body.name().to_string()),
        ("run".to_string(), run.display().to_string()),
    ];
    fencing_training::onnx_bytes(&policy, role, name, &extra)
}
