//! Many simulated games (`fencing simulate`) of a defender against a synthetic attacker, as fast
//! as the CPU allows, reproducible from one seed.

use fencing_policies::Library;
use serde::Serialize;

use crate::game_loop::setup::{derive_seed, policies, simulated_game, SetupError, SimulationSettings};
use crate::game_loop::{play, BufferSink, FanOut, GameSummary, SimulatedClock, TickSink};
use crate::bounds::game_ticks_bound;
use crate::recorder::{Recorder, RecorderConfig, RecorderReport};


/// Seed stream of the games of a run: game g is played with the low 53 bits of
/// derive_seed(seed, GAME_STREAM + g) — 53 bits so that every JSON reader (JavaScript, pandas'
/// float parsing) keeps the recorded seed exact.
pub const GAME_STREAM: u64 = 1000;

/// The seed of game `g` of a run seeded with `seed`.
pub fn game_seed(seed: u64, g: u32) -> u64 {
    derive_seed(seed, GAME_STREAM + u64::from(g)) & ((1 << 53) - 1)
}

/// What to simulate.
#[derive(Debug, Clone)]
pub struct SimulateRequest {
    /// The defender's library name.
    pub defender: String,
    /// The attacker's library name.
    pub attacker: String,
    /// How many games.
    pub games: u32,
    /// The run's seed.
    pub seed: u64,
    /// Arena, rules, tracker, filter, pacing, speed.
    pub settings: SimulationSettings,
    /// Where to write every game's cue track (game-NNN.wav), if anywhere.
    pub wav_dir: Option<std::path::PathBuf>,
    /// Where to write every game's rerun recording (game-NNN-seed-S.rrd), if anywhere.
    pub rrd_dir: Option<std::path::PathBuf>,
    /// A live viewer every recorded game is streamed to as well (with `rrd_dir` only).
    pub viewer: Option<std::sync::Arc<crate::viewer::Viewer>>,
}

/// The outcome of a run. Wall-clock figures are left out on purpose: with the same request the
/// report is identical, bit for bit.
#[derive(Debug, Clone, Serialize)]
pub struct SimulationReport {
    /// The run's seed.
    pub seed: u64,
    /// The defender.
    pub defender: String,
    /// The attacker.
    pub attacker: String,
    /// Every game.
    pub games: Vec<GameSummary>,
    /// Mean score on the estimate, points.
    pub mean_score: f64,
    /// Sample standard deviation of the score (0 for one game).
    pub sd_score: f64,
    /// Mean agreement of estimate and truth scoring.
    pub mean_truth_agreement: f64,
    /// Every game's recording (with `--rrd-dir`): records received, written, dropped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recordings: Option<Vec<RecorderReport>>,
}

/// The file name of game `g`'s recording.
pub fn rrd_name(g: u32, seed: u64) -> String {
    format!("game-{g:03}-seed-{seed}.rrd")
}


/// Run the games; `progress(done, total)` is called after each.
pub fn simulate(request: &SimulateRequest, library: &Library, mut progress: impl FnMut(u32, u32)) -> Result<SimulationReport, SetupError> {
    let (mut defender, mut attacker) = policies(library, &request.settings, &request.defender, &request.attacker)?;
    let mut games = Vec::with_capacity(request.games as usize);
    let mut recordings = Vec::new();
    for g in 0..request.games {
        let seed = game_seed(request.seed, g);
        let mut game = simulated_game(&request.settings, defender, attacker, seed)?;
        let mut clock = SimulatedClock::starting_at(crate::game_loop::setup::SIMULATION_START_NS);
        let capacity = if request.wav_dir.is_some() { 2 * request.settings.rules.round_ticks as usize + 1024 } else { 0 };
        let mut sink = BufferSink::with_capacity(capacity);
        let recording = match &request.rrd_dir {
            Some(dir) => {
                let path = dir.join(rrd_name(g, seed));
                let name = format!("{} vs {}, game {g}, seed {seed}", request.defender, request.attacker);
                // A queue that holds the whole game: the simulated clock runs far faster than
                // 100 Hz, and a simulated game must not lose records to the recorder's pace
                // (the buffer is allocated before the game, as the BufferSink's is).
                let queue_capacity = game_ticks_bound(&request.settings);
                let config = RecorderConfig { path, name, arena: request.settings.arena, rules: request.settings.rules, queue_capacity, viewer: request.viewer.clone() };
                Some(Recorder::start(config).map_err(|e| SetupError::Output(e.to_string()))?)
            }
            None => None,
        };
        match recording {
            Some(mut recorder) => {
                play(&mut game, &mut clock, &mut FanOut { first: &mut sink, second: &mut recorder as &mut dyn TickSink });
                let report = recorder.finish();
                if let Some(e) = &report.error {
                    return Err(SetupError::Output(e.clone()));
                }
                recordings.push(report);
            }
            None => {
                play(&mut game, &mut clock, &mut sink);
            }
        }
        if let Some(dir) = &request.wav_dir {
            // The cue track of the scored ticks, rendered after the game (never in the tick).
            let events: Vec<_> = sink.records.iter().filter(|r| !r.paused).map(|r| r.frame.events).collect();
            let path = dir.join(format!("game-{g:03}.wav"));
            fencing_audio::write_wav(&path, &fencing_audio::CueConfig::default(), &events)
                .map_err(|e| SetupError::Output(format!("{}: {e}", path.display())))?;
        }
        let (summary, d, a) = game.finish();
        defender = d;
        attacker = a.expect("a simulated game has an attacker");
        games.push(summary);
        progress(g + 1, request.games);
    }
    let scores: Vec<f64> = games.iter().map(|g| g.score.total as f64).collect();
    let n = scores.len() as f64;
    let mean = if n > 0.0 { scores.iter().sum::<f64>() / n } else { f64::NAN };
    let sd = if n > 1.0 { (scores.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() } else { 0.0 };
    let agreements: Vec<f64> = games.iter().filter_map(|g| g.truth_agreement).collect();
    let mean_agreement = agreements.iter().sum::<f64>() / agreements.len().max(1) as f64;
    Ok(SimulationReport { seed: request.seed, defender: request.defender.clone(), attacker: request.attacker.clone(), games, mean_score: mean, sd_score: sd, mean_truth_agreement: mean_agreement, recordings: request.rrd_dir.is_some().then_some(recordings) })
}
