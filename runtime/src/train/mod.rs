//! `fencing train`: the seed's two-phase iterative co-evolution (Algorithm 3, section 4.3.2),
//! the style tournament and selection (section 4.3.3), the evaluation against the synthetic
//! attackers, and the export of the policy library, all in the runtime's own simulated game.
//!
//! Stages, each resumable (an interrupted run picks up where its last checkpoint left it):
//!
//! 1. **Phase one** (warm start): N_iter = 2 iterations; in each the attacker (the seed's
//!    antagonist μ) is trained for N_μ PPO updates against the defender's latest policy, then
//!    the defender (protagonist ν) for N_ν updates against the attacker's latest. Rewards: the
//!    game score (the attacker's; its negative for the defender) plus the shaping terms of
//!    [`rollout`] times `shaping_weight`.
//! 2. **Phase two**: `phase_two_runs` independent runs from the warm-start pair, rewards from
//!    the game score alone. As Algorithm 3 prints it, each iteration first sets the defender to
//!    a random version from its history and trains the attacker against it, then sets the
//!    attacker to a random version from its history and trains the defender against that. Each
//!    run's last defender and the attacker it last trained against are the run's pair.
//! 3. **Tournament**: every phase-two defender (and the warm-start) against every phase-two
//!    attacker, `tournament_games` games each, deterministic policies; the robot bat's eight
//!    trajectory features per game ([`style`]).
//! 4. **Selection**: PCA on the phase-two defenders' styles, three components, the three most
//!    distinct defenders ([`style::select`]) become characterized-1..3.
//! 5. **Export**: ONNX files and a manifest (`library/`), loadable with `--library`.
//! 6. **Evaluation**: the shipped defenders and the heuristic against every synthetic attacker,
//!    `evaluation_games` games each with the same seeds, through `fencing simulate`'s code.
//!
//! Everything random derives from the one seed (splitmix64 streams); a resumed run is bit for
//! bit the run that was interrupted (the tests kill one and compare).

pub mod figures;
pub mod rollout;
pub mod style;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use fencing_game::{Arena, Rules};
use fencing_policies::attackers::Strategy;
use fencing_policies::{Library, LibraryEntry, Role, ACTION_V1_LEN, OBSERVATION_V1_LEN};
use fencing_training::{Agent, GaussianPolicy, PpoConfig, UpdateStats};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::game_loop::setup::{derive_seed, SimulationSettings};
use rollout::{parallel, play_game, Matchup};

/// The attacker's gain: the largest per-tick offset a trained attacker may ask, as a fraction
/// of action v1's attacker scale (0.12 m, 0.6 rad). In the seed both agents were PR2 arms of the
/// same capabilities (section 5.6.1); here the attacker moves a kinematic bat, so its network's
/// output is bounded to 0.025 m and 0.06 rad per tick (2.5 m/s, 6 rad/s), a little above what
/// the PR2 arm reaches at the gripper (some 2 m/s from its joint velocity limits; see
/// `ActionScale::DEFENDER`), as the seed's people were "slightly faster than our PR2 robot",
/// instead of action v1's 12 m/s, which no arm and no person reaches.
pub const ATTACKER_GAIN: [f64; ACTION_V1_LEN] = [0.025 / 0.12, 0.025 / 0.12, 0.025 / 0.12, 0.1, 0.1, 0.1];

/// Everything that decides a training run's outcome. A run directory keeps its config; resuming
/// with another is refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// The run's seed.
    pub seed: u64,
    /// Hidden layer widths of every network (tanh).
    pub hidden: Vec<usize>,
    /// Initial log σ of the policies' noise (in units of the action's range).
    pub initial_log_std: f64,
    /// Games per PPO update (each a full round).
    pub games_per_update: u32,
    /// Phase one's N_iter.
    pub phase_one_iterations: u32,
    /// N_μ = N_ν of phase one: updates of each agent per iteration.
    pub phase_one_updates: u32,
    /// Weight of the shaping terms in phase one, reward per metre per tick.
    pub shaping_weight: f64,
    /// Independent phase-two runs (the seed: six).
    pub phase_two_runs: u32,
    /// Iterations of each phase-two run.
    pub phase_two_iterations: u32,
    /// Updates of each agent per phase-two iteration.
    pub phase_two_updates: u32,
    /// Round length, s (the seed: 20).
    pub round_s: f64,
    /// Tournament games of each defender against each attacker (the seed: 100).
    pub tournament_games: u32,
    /// Evaluation games of each shipped defender against each synthetic attacker.
    pub evaluation_games: u32,
    /// PPO's settings.
    pub ppo: PpoConfig,
    /// The arm's identified parameters the games are played with (`fencing sysid fit`);
    /// absent: the runtime's defaults. Part of the run's identity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm_params: Option<crate::controller::ArmParams>,
}

impl TrainConfig {
    /// The full pipeline: 2 × (15 + 15) updates of phase one, six phase-two runs of 2 × (3 + 3)
    /// updates, 8 full games per update, 100 tournament games per pair (the seed's), 50
    /// evaluation games per pair (the issue's). PPO runs 5 epochs per batch rather than the
    /// paper's 10: on two cores the update costs as much as the games it learns from, and half
    /// the epochs buy more games in the same wall time.
    pub fn full(seed: u64) -> Self {
        Self {
            seed,
            hidden: vec![64, 64],
            initial_log_std: -0.5,
            games_per_update: 8,
            phase_one_iterations: 2,
            phase_one_updates: 15,
            shaping_weight: 1.0,
            phase_two_runs: 6,
            phase_two_iterations: 2,
            phase_two_updates: 3,
            round_s: 20.0,
            tournament_games: 100,
            evaluation_games: 50,
            ppo: PpoConfig { epochs: 5, ..PpoConfig::default() },
            arm_params: None,
        }
    }

    /// A smoke run for CI: every stage, tiny sizes, 1 s rounds.
    pub fn smoke(seed: u64) -> Self {
        Self {
            hidden: vec![16],
            games_per_update: 2,
            phase_one_updates: 1,
            phase_two_runs: 4,
            phase_two_iterations: 1,
            phase_two_updates: 1,
            round_s: 1.0,
            tournament_games: 2,
            evaluation_games: 1,
            ppo: PpoConfig { epochs: 2, minibatch: 64, ..PpoConfig::default() },
            ..Self::full(seed)
        }
    }

    /// The simulation the games run in.
    pub fn settings(&self) -> SimulationSettings {
        let rules = Rules { round_ticks: (self.round_s / Rules::default().tick_s).round().max(1.0) as u32, ..Rules::default() };
        let mut settings = SimulationSettings::new(Arena::default(), rules);
        settings.arm = self.arm_params;
        settings
    }
}

/// What the run is doing now: a bar on a terminal, a log line per stage otherwise
/// ([`crate::progress`]); nothing at all when `quiet`.
struct Progress {
    shown: Option<crate::progress::Progress>,
}

impl Progress {
    fn new(total: usize, quiet: bool) -> Self {
        Self { shown: (!quiet).then(|| crate::progress::Progress::new("training", "games", total as u64, crate::progress::Display::for_command(false))) }
    }

    /// Games a resumed run had already played.
    fn skip(&self, games: usize) {
        if let Some(p) = &self.shown {
            p.inc(games as u64);
        }
    }

    /// One more game of `stage`.
    fn game(&self, stage: &str) {
        if let Some(p) = &self.shown {
            p.stage(stage);
            p.inc(1);
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(p) = &self.shown {
            p.finish();
        }
    }
}

/// A block of updates of one agent in one iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Block {
    iteration: u32,
    trainee: Role,
    updates: u32,
}

fn schedule(iterations: u32, updates: u32) -> Vec<Block> {
    (1..=iterations).flat_map(|iteration| [Block { iteration, trainee: Role::Attacker, updates }, Block { iteration, trainee: Role::Defender, updates }]).collect()
}

/// One run of Algorithm 3 (phase one, or one phase-two run), as checkpointed.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct RunState {
    phase: u8,
    run: u32,
    block: usize,
    update_in_block: u32,
    updates_done: u64,
    opponent_chosen: bool,
    attacker: Agent,
    defender: Agent,
    attacker_history: Vec<Agent>,
    defender_history: Vec<Agent>,
    /// Wall time spent in this run so far, s (rollouts + learning).
    seconds: f64,
    rollout_seconds: f64,
    learn_seconds: f64,
    done: bool,
}

/// One line of the training log (`training-log.jsonl`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LogLine {
    /// 1 or 2.
    pub phase: u8,
    /// The phase-two run (0 in phase one).
    pub run: u32,
    /// The iteration of Algorithm 3.
    pub iteration: u32,
    /// Who learned.
    pub trainee: Role,
    /// Updates of this run before this one.
    pub update: u64,
    /// Games played.
    pub games: u32,
    /// The antagonist's (attacker's) mean official score over the update's games: Fig. 4.3.
    pub attacker_mean_score: f64,
    /// The trainee's mean undiscounted reward per game (shaping included in phase one).
    pub trainee_mean_return: f64,
    /// PPO's figures.
    pub stats: UpdateStats,
    /// Wall time of the rollouts, s.
    pub rollout_s: f64,
    /// Wall time of the PPO update, s.
    pub learn_s: f64,
}

pub(crate) fn io_error(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", path.display())
}

/// Write `value` as JSON to `path` atomically (a temporary file renamed over it), so that a
/// kill mid-write leaves the previous checkpoint whole.
pub(crate) fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<(), String> {
    write_atomic(path, &serde_json::to_vec(value).map_err(|e| io_error(path, e))?)
}

/// Write `bytes` to `path` atomically: a temporary file beside it, synced, renamed over it.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| io_error(&tmp, e))?;
        f.write_all(bytes).map_err(|e| io_error(&tmp, e))?;
        f.sync_all().map_err(|e| io_error(&tmp, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| io_error(path, e))
}

/// `path` read as JSON; none if there is no such file.
pub(crate) fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Option<T>, String> {
    match std::fs::read(path) {
        Ok(bytes) => serde_json::from_slice(&bytes).map(Some).map_err(|e| format!("{}: not readable as what it should hold ({e}); if it is a checkpoint, delete it to start that stage again", path.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(io_error(path, e)),
    }
}

/// The training log's lines, the last of each (phase, run, update) kept (a line written just
/// before a kill is written again by the resumed run).
pub fn read_log(path: &Path) -> Result<Vec<LogLine>, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_error(path, e)),
    };
    let mut lines: Vec<LogLine> = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<LogLine>(line) {
            Ok(l) => {
                lines.retain(|o| (o.phase, o.run, o.update) != (l.phase, l.run, l.update));
                lines.push(l);
            }
            // A line cut by a kill is the only one that can be partial: the last.
            Err(_) if k + 1 == text.lines().count() => {}
            Err(e) => return Err(format!("{}: line {}: {e}", path.display(), k + 1)),
        }
    }
    lines.sort_by_key(|l| (l.phase, l.run, l.update));
    Ok(lines)
}

/// A stage whose result is kept in `path`: read back if an earlier run finished it (`skipped`
/// is told), else computed and written.
fn stage<T: Serialize + for<'de> Deserialize<'de>>(path: &Path, skipped: impl FnOnce(), compute: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    if let Some(done) = read_json(path)? {
        skipped();
        return Ok(done);
    }
    let value = compute()?;
    write_json_atomic(path, &value)?;
    Ok(value)
}

/// A kill can cut the log's last line; cut it off before appending to the log again.
fn drop_partial_last_line(path: &Path) -> Result<(), String> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_error(path, e)),
    };
    if bytes.last().is_some_and(|&b| b != b'\n') {
        let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let f = std::fs::OpenOptions::new().write(true).open(path).map_err(|e| io_error(path, e))?;
        f.set_len(keep as u64).map_err(|e| io_error(path, e))?;
    }
    Ok(())
}

/// The seed of game `g` of update `u` of a run seeded `run_seed` (53 bits, as every game seed).
fn training_game_seed(run_seed: u64, u: u64, g: u32) -> u64 {
    derive_seed(run_seed, (u << 16) | u64::from(g)) & ((1 << 53) - 1)
}

const PHASE_ONE_STREAM: u64 = 10;
const PHASE_TWO_STREAM: u64 = 20;
const TOURNAMENT_STREAM: u64 = 30;
const EVALUATION_STREAM: u64 = 40;
const INIT_STREAM: u64 = 50;

/// Where a run's files go.
#[derive(Debug, Clone)]
pub struct TrainRequest {
    /// The configuration.
    pub config: TrainConfig,
    /// The run directory.
    pub out: PathBuf,
    /// Game threads (default: the machine's cores).
    pub workers: usize,
    /// No progress line.
    pub quiet: bool,
}

/// What a finished pipeline reports (also `summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct TrainSummary {
    /// The configuration.
    pub config: TrainConfig,
    /// The commit the run was started at (`git rev-parse HEAD`, `-dirty` when the tree had
    /// changes, kept in the run directory's `commit` file for resumptions), or `unknown`.
    pub commit: String,
    /// Game threads.
    pub workers: usize,
    /// Wall time of phase one, s (summed over resumed sessions).
    pub phase_one_s: f64,
    /// Wall time of each phase-two run, s.
    pub phase_two_s: Vec<f64>,
    /// Wall time of the tournament, s.
    pub tournament_s: f64,
    /// Wall time of the evaluation, s.
    pub evaluation_s: f64,
    /// PPO updates in all.
    pub updates: u64,
    /// Mean wall time of one training step (the rollouts of one update and its PPO update), s.
    pub mean_update_s: f64,
    /// Of it, the rollouts'.
    pub mean_rollout_s: f64,
    /// Of it, learning's.
    pub mean_learn_s: f64,
    /// Decisions (samples) per update, mean.
    pub mean_samples_per_update: f64,
    /// The phase-two runs whose defenders became characterized-1..3, in that order.
    pub characterized_runs: Vec<u32>,
    /// The selection.
    pub style: style::StyleSelection,
    /// The evaluation.
    pub evaluation: Vec<EvaluationRow>,
}

/// One defender against one synthetic attacker.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EvaluationRow {
    /// The defender.
    pub defender: String,
    /// The synthetic attacker.
    pub attacker: String,
    /// Games.
    pub games: u32,
    /// Mean score conceded (the attacker's official score).
    pub mean_score: f64,
    /// Its sample sd.
    pub sd_score: f64,
}

fn commit() -> String {
    let run = |args: &[&str]| std::process::Command::new("git").args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().ok().filter(|o| o.status.success());
    match run(&["rev-parse", "HEAD"]) {
        Some(o) => {
            let mut c = String::from_utf8_lossy(&o.stdout).trim().to_owned();
            if run(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.stdout.is_empty()) {
                c.push_str("-dirty");
            }
            c
        }
        None => "unknown".to_owned(),
    }
}

struct Ctx<'a> {
    request: &'a TrainRequest,
    settings: SimulationSettings,
    progress: &'a Progress,
    log: PathBuf,
}

impl Ctx<'_> {
    fn checkpoint(&self, phase: u8, run: u32) -> PathBuf {
        let name = if phase == 1 { "phase-one.json".to_owned() } else { format!("phase-two-run-{run}.json") };
        self.request.out.join("checkpoints").join(name)
    }

    /// Run (or resume) one run of Algorithm 3 to its end.
    fn run(&self, mut state: RunState) -> Result<RunState, String> {
        let c = &self.request.config;
        let (iterations, updates) = if state.phase == 1 { (c.phase_one_iterations, c.phase_one_updates) } else { (c.phase_two_iterations, c.phase_two_updates) };
        let blocks = schedule(iterations, updates);
        let run_seed = if state.phase == 1 { derive_seed(c.seed, PHASE_ONE_STREAM) } else { derive_seed(c.seed, PHASE_TWO_STREAM + 1000 * u64::from(state.run)) };
        let path = self.checkpoint(state.phase, state.run);
        let stage = if state.phase == 1 { "phase one".to_owned() } else { format!("phase two, run {}", state.run) };
        while state.block < blocks.len() {
            let block = blocks[state.block];
            if state.phase == 2 && !state.opponent_chosen {
                // Algorithm 3, phase two: the agent not trained in this block is set to a
                // random version from its history.
                let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(run_seed, 1_000_000 + state.block as u64));
                match block.trainee {
                    Role::Attacker => state.defender = state.defender_history[rng.random_range(0..state.defender_history.len())].clone(),
                    Role::Defender => state.attacker = state.attacker_history[rng.random_range(0..state.attacker_history.len())].clone(),
                }
                state.opponent_chosen = true;
            }
            let started = Instant::now();
            let matchup = Matchup {
                defender: Arc::new(state.defender.policy.clone()),
                attacker: Arc::new(state.attacker.policy.clone()),
                learner: Some(block.trainee),
                shaping_weight: if state.phase == 1 { c.shaping_weight } else { 0.0 },
            };
            let u = state.updates_done;
            let games = parallel(
                c.games_per_update as usize,
                self.request.workers,
                |g| play_game(&self.settings, &matchup, training_game_seed(run_seed, u, g as u32)).map_err(|e| e.to_string()),
                || self.progress.game(&stage),
            )?;
            let rollout_s = started.elapsed().as_secs_f64();
            let attacker_mean_score = games.iter().map(|g| g.summary.score.total as f64).sum::<f64>() / games.len().max(1) as f64;
            let trainee_mean_return = games.iter().map(|g| g.steps.iter().map(|s| s.reward).sum::<f64>()).sum::<f64>() / games.len().max(1) as f64;
            let episodes: Vec<_> = games.into_iter().map(|g| g.steps).collect();
            let learn_started = Instant::now();
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(run_seed, 2_000_000 + u));
            let agent = match block.trainee {
                Role::Attacker => &mut state.attacker,
                Role::Defender => &mut state.defender,
            };
            let stats = fencing_training::update(agent, &episodes, &c.ppo, &mut rng);
            let snapshot = agent.clone();
            let learn_s = learn_started.elapsed().as_secs_f64();
            match block.trainee {
                Role::Attacker => state.attacker_history.push(snapshot),
                Role::Defender => state.defender_history.push(snapshot),
            }
            let line = LogLine {
                phase: state.phase,
                run: state.run,
                iteration: block.iteration,
                trainee: block.trainee,
                update: u,
                games: c.games_per_update,
                attacker_mean_score,
                trainee_mean_return,
                stats,
                rollout_s,
                learn_s,
            };
            let mut log = std::fs::OpenOptions::new().create(true).append(true).open(&self.log).map_err(|e| io_error(&self.log, e))?;
            writeln!(log, "{}", serde_json::to_string(&line).map_err(|e| io_error(&self.log, e))?).map_err(|e| io_error(&self.log, e))?;
            state.updates_done += 1;
            state.update_in_block += 1;
            if state.update_in_block >= block.updates {
                state.block += 1;
                state.update_in_block = 0;
                state.opponent_chosen = false;
            }
            state.seconds += started.elapsed().as_secs_f64();
            state.rollout_seconds += rollout_s;
            state.learn_seconds += learn_s;
            write_json_atomic(&path, &state)?;
        }
        if !state.done {
            state.done = true;
            write_json_atomic(&path, &state)?;
        }
        Ok(state)
    }
}

fn games_of_run(c: &TrainConfig, phase: u8) -> usize {
    let (iterations, updates) = if phase == 1 { (c.phase_one_iterations, c.phase_one_updates) } else { (c.phase_two_iterations, c.phase_two_updates) };
    (2 * iterations * updates * c.games_per_update) as usize
}

fn games_done(c: &TrainConfig, state: &RunState) -> usize {
    state.updates_done as usize * c.games_per_update as usize
}

/// The attackers every defender is evaluated against: the scripted strategies and the person
/// model (one person, drawn from the evaluation's seed, playing every defender's games in a row,
/// the same person for every defender).
fn evaluation_attackers() -> Vec<&'static str> {
    Strategy::ALL.iter().map(|a| a.name()).chain(std::iter::once(fencing_policies::library::PERSON)).collect()
}

/// The trained library's file names.
pub fn trained_names() -> [&'static str; 4] {
    ["warm-start", "characterized-1", "characterized-2", "characterized-3"]
}

/// Run the whole pipeline (resuming whatever an earlier, interrupted run in `out` finished).
pub fn train(request: &TrainRequest) -> Result<TrainSummary, String> {
    let c = &request.config;
    if c.phase_two_runs < 3 {
        return Err(format!("--phase-two-runs {}: the style selection needs at least 3 phase-two runs", c.phase_two_runs));
    }
    if c.games_per_update == 0 || c.tournament_games == 0 || c.evaluation_games == 0 {
        return Err("games per update, tournament games and evaluation games must be at least 1".into());
    }
    let out = &request.out;
    std::fs::create_dir_all(out.join("checkpoints")).map_err(|e| io_error(out, e))?;
    let config_path = out.join("config.json");
    match read_json::<TrainConfig>(&config_path)? {
        Some(existing) if &existing != c => {
            return Err(format!(
                "{}: this run directory was started with another configuration ({}); use a new --out, or the same settings to resume",
                config_path.display(),
                serde_json::to_string(&existing).unwrap_or_default()
            ))
        }
        Some(_) => {}
        None => write_json_atomic(&config_path, c)?,
    }
    let log_path = out.join("training-log.jsonl");
    drop_partial_last_line(&log_path)?;
    // The commit the run was started at, kept for its resumptions: the policies' provenance
    // names the code that trained them, not the code that finished exporting them.
    let commit_path = out.join("commit");
    let commit = match std::fs::read_to_string(&commit_path) {
        Ok(c) => c.trim().to_owned(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let c = commit();
            std::fs::write(&commit_path, format!("{c}\n")).map_err(|e| io_error(&commit_path, e))?;
            c
        }
        Err(e) => return Err(io_error(&commit_path, e)),
    };
    let settings = c.settings();
    let runs = c.phase_two_runs as usize;
    let tournament_games = (runs + 1) * runs * c.tournament_games as usize;
    let evaluation_games = 5 * evaluation_attackers().len() * c.evaluation_games as usize;
    let total = games_of_run(c, 1) + runs * games_of_run(c, 2) + tournament_games + evaluation_games;
    let progress = Progress::new(total, request.quiet);
    let ctx = Ctx { request, settings, progress: &progress, log: log_path };

    // Phase one.
    let p1_path = ctx.checkpoint(1, 0);
    let p1 = match read_json::<RunState>(&p1_path)? {
        Some(s) => s,
        None => {
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(c.seed, INIT_STREAM));
            let attacker = Agent::new(OBSERVATION_V1_LEN, ACTION_V1_LEN, &c.hidden, c.initial_log_std, ATTACKER_GAIN.to_vec(), &c.ppo, &mut rng);
            let defender = Agent::new(OBSERVATION_V1_LEN, ACTION_V1_LEN, &c.hidden, c.initial_log_std, vec![1.0; ACTION_V1_LEN], &c.ppo, &mut rng);
            RunState {
                phase: 1,
                run: 0,
                block: 0,
                update_in_block: 0,
                updates_done: 0,
                opponent_chosen: false,
                attacker_history: vec![attacker.clone()],
                defender_history: vec![defender.clone()],
                attacker,
                defender,
                seconds: 0.0,
                rollout_seconds: 0.0,
                learn_seconds: 0.0,
                done: false,
            }
        }
    };
    progress.skip(games_done(c, &p1));
    let p1 = ctx.run(p1)?;

    // Phase two: six runs from the warm-start pair.
    let mut p2 = Vec::new();
    for run in 0..c.phase_two_runs {
        let path = ctx.checkpoint(2, run);
        let state = match read_json::<RunState>(&path)? {
            Some(s) => s,
            None => RunState {
                phase: 2,
                run,
                block: 0,
                update_in_block: 0,
                updates_done: 0,
                opponent_chosen: false,
                attacker: p1.attacker.clone(),
                defender: p1.defender.clone(),
                attacker_history: vec![p1.attacker.clone()],
                defender_history: vec![p1.defender.clone()],
                seconds: 0.0,
                rollout_seconds: 0.0,
                learn_seconds: 0.0,
                done: false,
            },
        };
        progress.skip(games_done(c, &state));
        p2.push(ctx.run(state)?);
    }

    // Tournament: every phase-two defender, and the warm-start, against every phase-two attacker.
    let tournament_path = out.join("tournament.json");
    let tournament: Tournament = stage(&tournament_path, || progress.skip(tournament_games), || {
        {
            let started = Instant::now();
            let mut defenders: Vec<(String, GaussianPolicy)> = p2.iter().map(|s| (format!("run-{}", s.run), s.defender.policy.clone())).collect();
            defenders.push(("warm-start".into(), p1.defender.policy.clone()));
            let attackers: Vec<(String, GaussianPolicy)> = p2.iter().map(|s| (format!("run-{}", s.run), s.attacker.policy.clone())).collect();
            let t = tournament(&ctx, &defenders, &attackers)?;
            Ok(Tournament { seconds: started.elapsed().as_secs_f64(), ..t })
        }
    })?;

    // Selection.
    let candidates: Vec<(String, Vec<[f64; style::FEATURES]>)> = tournament.defenders.iter().filter(|d| d.name != "warm-start").map(|d| (d.name.clone(), d.features.clone())).collect();
    let others: Vec<(String, Vec<[f64; style::FEATURES]>)> = tournament.defenders.iter().filter(|d| d.name == "warm-start").map(|d| (d.name.clone(), d.features.clone())).collect();
    let selection = style::select(&candidates, &others, 4).map_err(|e| e.to_string())?;
    let characterized_runs: Vec<u32> = selection.chosen.iter().map(|&i| p2[i].run).collect();
    write_json_atomic(&out.join("style.json"), &selection)?;

    // Export.
    let library_dir = out.join("library");
    std::fs::create_dir_all(&library_dir).map_err(|e| io_error(&library_dir, e))?;
    let mut pairs: Vec<(String, &RunState)> = vec![("warm-start".into(), &p1)];
    for (k, &i) in selection.chosen.iter().enumerate() {
        pairs.push((format!("characterized-{}", k + 1), &p2[i]));
    }
    let mut entries: Vec<LibraryEntry> = Library::shipped().entries().iter().filter(|e| e.kind == fencing_policies::library::EntryKind::Builtin).cloned().collect();
    for (name, state) in &pairs {
        let origin = if state.phase == 1 { "phase one (warm start)".to_owned() } else { format!("phase-two run {}", state.run) };
        let meta = vec![
            ("fencing.training_seed".to_owned(), c.seed.to_string()),
            ("fencing.training_origin".to_owned(), origin.clone()),
            ("fencing.training_commit".to_owned(), commit.clone()),
            ("fencing.hidden".to_owned(), format!("{:?}", c.hidden)),
        ];
        let style_text = match selection.candidates.iter().chain(&selection.others).find(|d| d.name == (if state.phase == 1 { "warm-start".to_owned() } else { format!("run-{}", state.run) })) {
            Some(d) => format!("trained defender; style on the principal components ({:.2}, {:.2}, {:.2}); mean speed {:.2} m/s", d.components[0], d.components[1], d.components[2], d.features[3]),
            None => "trained defender".to_owned(),
        };
        for (role, policy, file_name, entry_name) in [
            (Role::Defender, &state.defender.policy, format!("{name}.onnx"), name.clone()),
            (Role::Attacker, &state.attacker.policy, format!("{name}-attacker.onnx"), format!("{name}-attacker")),
        ] {
            let bytes = fencing_training::onnx_bytes(policy, role, &entry_name, &meta);
            let path = library_dir.join(&file_name);
            std::fs::write(&path, &bytes).map_err(|e| io_error(&path, e))?;
            let style = match role {
                Role::Defender => style_text.clone(),
                Role::Attacker => format!("trained attacker, the opponent of `{name}` at the end of its training (usable as a synthetic player)"),
            };
            // A phase-two run's last block trains the defender against an attacker drawn from
            // the run's history, whose version 0 is the warm-start attacker: then this file is a
            // copy of `warm-start-attacker`, and the manifest says so (the library of b7a8cbc
            // shipped one as "phase-two run 5", unsaid).
            let version = (role == Role::Attacker && state.phase == 2)
                .then(|| state.attacker_history.iter().position(|h| fencing_training::onnx_bytes(&h.policy, role, &entry_name, &meta) == bytes))
                .flatten();
            let (copy_of, drawn) = match version {
                Some(0) => (Some("warm-start-attacker".to_owned()), ": the attacker its last block trained the defender against, drawn from the run's attacker history, is version 0, warm-start-attacker itself".to_owned()),
                Some(k) => (None, format!(": the attacker its last block trained the defender against is version {k} of the run's attacker history (0 is the warm-start attacker)")),
                None => (None, String::new()),
            };
            entries.push(LibraryEntry {
                name: entry_name,
                role,
                kind: fencing_policies::library::EntryKind::Onnx,
                file: Some(file_name),
                sha256: Some(fencing_policies::library::sha256_hex(&bytes)),
                style,
                provenance: format!(
                    "fencing train, seed {}, {origin}, commit {commit}, {} PPO updates, {:.0} s of training{}{drawn}",
                    c.seed,
                    state.updates_done,
                    state.seconds,
                    if state.phase == 2 { format!(" after phase one's {} updates in {:.0} s", p1.updates_done, p1.seconds) } else { String::new() }
                ),
                same_weights_as: copy_of,
            });
        }
    }
    #[derive(Serialize)]
    struct Manifest<'a> {
        policy: &'a [LibraryEntry],
    }
    let manifest = format!(
        "# The policy library written by `fencing train` (seed {}, commit {commit}).\n# Built-in entries copied from the shipped manifest; ONNX entries trained by this run.\n\n{}",
        c.seed,
        toml::to_string(&Manifest { policy: &entries }).map_err(|e| e.to_string())?
    );
    let manifest_path = library_dir.join("manifest.toml");
    std::fs::write(&manifest_path, manifest).map_err(|e| io_error(&manifest_path, e))?;
    let library = Library::load(&library_dir).map_err(|e| e.to_string())?;

    // Evaluation against the synthetic attackers, same seeds for every defender.
    let evaluation_path = out.join("evaluation.json");
    let evaluation: Evaluation = stage(&evaluation_path, || progress.skip(evaluation_games), || {
        {
            let started = Instant::now();
            let mut jobs = Vec::new();
            for defender in std::iter::once("heuristic").chain(trained_names()) {
                for attacker in evaluation_attackers() {
                    jobs.push((defender.to_owned(), attacker.to_owned()));
                }
            }
            let eval_seed = derive_seed(c.seed, EVALUATION_STREAM);
            let rows = parallel(
                jobs.len(),
                request.workers,
                |i| {
                    let (defender, attacker) = &jobs[i];
                    let req = crate::simulate::SimulateRequest {
                        defender: defender.clone(),
                        attacker: attacker.clone(),
                        games: c.evaluation_games,
                        seed: eval_seed,
                        settings: ctx.settings,
                        wav_dir: None,
                        rrd_dir: None,
                    viewer: None,
                    };
                    let r = crate::simulate::simulate(&req, &library, |_, _| progress.game("evaluation")).map_err(|e| e.to_string())?;
                    Ok::<_, String>(EvaluationRow { defender: defender.clone(), attacker: attacker.clone(), games: c.evaluation_games, mean_score: r.mean_score, sd_score: r.sd_score })
                },
                || {},
            )?;
            Ok(Evaluation { rows, seconds: started.elapsed().as_secs_f64() })
        }
    })?;

    // Figures and the summary.
    let log = read_log(&ctx.log)?;
    let figures_dir = out.join("figures");
    std::fs::create_dir_all(&figures_dir).map_err(|e| io_error(&figures_dir, e))?;
    for (name, svg) in [("training.svg", figures::training(&log)), ("style.svg", figures::style(&selection))] {
        let path = figures_dir.join(name);
        std::fs::write(&path, svg).map_err(|e| io_error(&path, e))?;
    }
    let all_runs: Vec<&RunState> = std::iter::once(&p1).chain(&p2).collect();
    let updates: u64 = all_runs.iter().map(|s| s.updates_done).sum();
    let per = |f: fn(&RunState) -> f64| all_runs.iter().map(|s| f(s)).sum::<f64>() / updates.max(1) as f64;
    let summary = TrainSummary {
        config: c.clone(),
        commit,
        workers: request.workers,
        phase_one_s: p1.seconds,
        phase_two_s: p2.iter().map(|s| s.seconds).collect(),
        tournament_s: tournament.seconds,
        evaluation_s: evaluation.seconds,
        updates,
        mean_update_s: per(|s| s.seconds),
        mean_rollout_s: per(|s| s.rollout_seconds),
        mean_learn_s: per(|s| s.learn_seconds),
        mean_samples_per_update: log.iter().map(|l| l.stats.samples as f64).sum::<f64>() / log.len().max(1) as f64,
        characterized_runs,
        style: selection,
        evaluation: evaluation.rows,
    };
    write_json_atomic(&out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// The tournament's record.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Tournament {
    /// Every defender with its per-game features, in game order.
    pub defenders: Vec<TournamentDefender>,
    /// Attackers' names.
    pub attackers: Vec<String>,
    /// Games per pair.
    pub games_per_pair: u32,
    /// Wall time, s.
    pub seconds: f64,
}

/// One defender's tournament.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TournamentDefender {
    /// Its name.
    pub name: String,
    /// Mean score conceded against each attacker, in `attackers` order.
    pub mean_score: Vec<f64>,
    /// Per-game features (attacker by attacker, games in seed order; a game whose bat never
    /// moved has none and is left out).
    pub features: Vec<[f64; style::FEATURES]>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct Evaluation {
    rows: Vec<EvaluationRow>,
    seconds: f64,
}

fn tournament(ctx: &Ctx<'_>, defenders: &[(String, GaussianPolicy)], attackers: &[(String, GaussianPolicy)]) -> Result<Tournament, String> {
    let c = &ctx.request.config;
    let g_per = c.tournament_games as usize;
    let seed = derive_seed(c.seed, TOURNAMENT_STREAM);
    let jobs: Vec<(usize, usize, usize)> = (0..defenders.len()).flat_map(|d| (0..attackers.len()).flat_map(move |a| (0..g_per).map(move |g| (d, a, g)))).collect();
    let defender_arcs: Vec<Arc<GaussianPolicy>> = defenders.iter().map(|(_, p)| Arc::new(p.clone())).collect();
    let attacker_arcs: Vec<Arc<GaussianPolicy>> = attackers.iter().map(|(_, p)| Arc::new(p.clone())).collect();
    let games = parallel(
        jobs.len(),
        ctx.request.workers,
        |i| {
            let (d, a, g) = jobs[i];
            let matchup = Matchup { defender: defender_arcs[d].clone(), attacker: attacker_arcs[a].clone(), learner: None, shaping_weight: 0.0 };
            // The same seeds for every defender against attacker a: the pairs differ only in
            // who plays.
            play_game(&ctx.settings, &matchup, training_game_seed(seed, a as u64, g as u32)).map(|p| (p.summary.score.total, p.style)).map_err(|e| e.to_string())
        },
        || ctx.progress.game("tournament"),
    )?;
    let mut out = Vec::new();
    for (d, (name, _)) in defenders.iter().enumerate() {
        let mut mean_score = Vec::new();
        let mut features = Vec::new();
        for a in 0..attackers.len() {
            let base = (d * attackers.len() + a) * g_per;
            let slice = &games[base..base + g_per];
            mean_score.push(slice.iter().map(|(s, _)| *s as f64).sum::<f64>() / g_per as f64);
            features.extend(slice.iter().filter_map(|(_, f)| *f));
        }
        out.push(TournamentDefender { name: name.clone(), mean_score, features });
    }
    Ok(Tournament { defenders: out, attackers: attackers.iter().map(|(n, _)| n.clone()).collect(), games_per_pair: c.tournament_games, seconds: 0.0 })
}

/// The summary in words and tables (what `fencing train` prints).
pub fn summary_text(s: &TrainSummary, out: &Path) -> String {
    let mut t = String::new();
    let minutes = |x: f64| x / 60.0;
    t += &format!("fencing train: seed {}, commit {}, {} workers, {} PPO updates\n", s.config.seed, s.commit, s.workers, s.updates);
    t += &format!(
        "wall time: phase one {:.1} min, phase two {:.1} min ({} runs), tournament {:.1} min, evaluation {:.1} min\n",
        minutes(s.phase_one_s),
        minutes(s.phase_two_s.iter().sum()),
        s.phase_two_s.len(),
        minutes(s.tournament_s),
        minutes(s.evaluation_s)
    );
    t += &format!("one training step (update): {:.2} s ({:.2} s rollouts of {} games, {:.2} s PPO), {:.0} decisions\n", s.mean_update_s, s.mean_rollout_s, s.config.games_per_update, s.mean_learn_s, s.mean_samples_per_update);
    t += &format!(
        "style: {} of the variance in 3 components; characterized-1..3 = phase-two runs {:?}; their smallest distance {:.3} vs the largest single-defender spread {:.3} ({})\n",
        format_args!("{:.1} %", 100.0 * s.style.retained_variance),
        s.characterized_runs,
        s.style.min_chosen_distance,
        s.style.max_seed_spread,
        if s.style.distinct_beyond_spread { "distinct" } else { "NOT beyond the spread" }
    );
    t += "\nmean score conceded against the synthetic attackers (lower is better for the defender):\n";
    let attackers = evaluation_attackers();
    t += &format!("| defender | {} | mean |\n|---|{}---|\n", attackers.join(" | "), "---|".repeat(attackers.len()));
    let mut defenders: Vec<&str> = Vec::new();
    for r in &s.evaluation {
        if !defenders.contains(&r.defender.as_str()) {
            defenders.push(&r.defender);
        }
    }
    for d in defenders {
        let rows: Vec<&EvaluationRow> = s.evaluation.iter().filter(|r| r.defender == d).collect();
        let cells: Vec<String> = attackers.iter().map(|a| rows.iter().find(|r| r.attacker == *a).map_or("–".into(), |r| format!("{:.1}", r.mean_score))).collect();
        let mean = rows.iter().map(|r| r.mean_score).sum::<f64>() / rows.len().max(1) as f64;
        t += &format!("| {d} | {} | {mean:.1} |\n", cells.join(" | "));
    }
    t += &format!("\nfiles: {0}/library (ONNX + manifest.toml), {0}/figures, {0}/summary.json, {0}/training-log.jsonl\n", out.display());
    t
}
