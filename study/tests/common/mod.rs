//! Test doubles for the session tests: a kinematic scripted game, scored by the real referee.
//!
//! NOT the game loop: the runtime implements `GamePlayer` with the real loop (robot, tracker,
//! policy). This double only has to produce plausible frames quickly and reproducibly.
#![allow(dead_code)]

use std::time::Duration;

use fencing_game::{classify, Arena, BatEnds, BatState, Frame, Referee, Rules, Vec3};
use fencing_study::session::{GameError, GamePlayer, GameRequest, Lateness, PlayedGame};

/// A scripted game: the person's bat lunges at the target at a strategy-dependent rhythm; the
/// robot's bat chases the point between the target and the person's tip with a lag that grows
/// as the robot is slowed.
#[derive(Debug, Clone, Default)]
pub struct ScriptedGame {
    /// Wall time to sleep per game (the crash test kills the process in it).
    pub sleep_per_game: Duration,
    /// Abort these game indices once (a watchdog hold), by `game_index`.
    pub abort_once: Vec<u32>,
    /// Games played, requests in order.
    pub played: Vec<GameRequest>,
}

fn hash(seed: u64, i: u64) -> f32 {
    let mut z = seed ^ i.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
}

impl GamePlayer for ScriptedGame {
    fn play(&mut self, request: &GameRequest) -> Result<PlayedGame, GameError> {
        if request.policy.is_empty() {
            return Err(GameError::UnknownPolicy(request.policy.clone()));
        }
        self.played.push(request.clone());
        std::thread::sleep(self.sleep_per_game);
        let arena = Arena::default();
        let rules = Rules::default();
        let mut referee = Referee::new(rules);
        let mut truth_referee = Referee::new(rules);
        let target = arena.target.centre_m;
        let period_ticks = match request.attacker.as_str() {
            "stab" => 90.0,
            "slash" => 140.0,
            "feint" => 120.0,
            "idle" => f32::INFINITY,
            _ => 100.0 + 60.0 * hash(request.seed, 0),
        };
        let lag = (0.08 / request.speed_scale.max(0.05)) as f32;
        let reach = 0.05 + 0.1 * hash(request.seed, 1);
        let mut frames = Vec::with_capacity(rules.round_ticks as usize);
        let mut prev: Option<(BatEnds, BatEnds)> = None;
        let mut defender_centre = target + Vec3::new(-0.1, 0.0, 0.0);
        let mut agree = 0u32;
        let abort_at = self
            .abort_once
            .iter()
            .position(|&g| g == request.game_index)
            .map(|i| {
                self.abort_once.remove(i);
                rules.round_ticks / 2
            });
        for tick in 0..rules.round_ticks {
            if Some(tick) == abort_at {
                break;
            }
            let phase = (tick as f32 / period_ticks) * std::f32::consts::TAU;
            let lunge = if period_ticks.is_finite() {
                0.5 * (1.0 - phase.cos())
            } else {
                0.0
            };
            let side = 0.08 * (phase * 0.37 + 6.0 * hash(request.seed, 2)).sin();
            let tip = target
                + Vec3::new(
                    0.45 - (0.45 + reach) * lunge,
                    side,
                    0.05 * (phase * 0.5).sin(),
                );
            let attacker = BatEnds::new(tip, tip + Vec3::new(0.7, 0.0, -0.1));
            let aim = target + (tip - target) * 0.6;
            defender_centre +=
                (aim - defender_centre) * (rules.tick_s as f32 / (lag + rules.tick_s as f32));
            let defender = BatEnds::new(
                defender_centre + Vec3::new(0.0, 0.35, 0.0),
                defender_centre - Vec3::new(0.0, 0.35, 0.0),
            );
            // The "estimate" is the truth with a millimetre-scale tracker error.
            let noise = Vec3::new(
                hash(request.seed, 10 + u64::from(tick)) - 0.5,
                0.0,
                hash(request.seed, 20_000 + u64::from(tick)) - 0.5,
            ) * 0.006;
            let estimate = attacker.translated(noise);
            let contacts = classify(&arena, &estimate, &defender);
            let truth = classify(&arena, &attacker, &defender);
            let Some(events) = referee.step(contacts) else {
                break;
            };
            let truth_events = truth_referee.step(truth).unwrap_or_default();
            agree += u32::from(
                events.score == truth_events.score && events.penalty == truth_events.penalty,
            );
            let vel = |now: Vec3, before: Option<Vec3>| {
                before.map_or(Vec3::ZERO, |b| (now - b) / rules.tick_s as f32)
            };
            let (pa, pd) = match prev {
                Some((a, d)) => (Some(a), Some(d)),
                None => (None, None),
            };
            frames.push(Frame {
                tick,
                time_s: f64::from(tick) * rules.tick_s,
                attacker: BatState {
                    ends: estimate,
                    tip_velocity_mps: vel(estimate.tip, pa.map(|a| a.tip)),
                    grip_velocity_mps: vel(estimate.grip, pa.map(|a| a.grip)),
                },
                defender: BatState {
                    ends: defender,
                    tip_velocity_mps: vel(defender.tip, pd.map(|d| d.tip)),
                    grip_velocity_mps: vel(defender.grip, pd.map(|d| d.grip)),
                },
                contacts,
                events,
                score: referee.score(),
            });
            prev = Some((estimate, defender));
        }
        let summary = referee.summary();
        Ok(PlayedGame {
            ground_truth_agreement: f64::from(agree) / f64::from(summary.ticks.max(1)),
            frames,
            summary,
            tick_s: rules.tick_s,
            safety_interventions: (hash(request.seed, 3) * 3.0) as u32,
            lateness: Lateness::default(),
            abort_reason: abort_at.map(|_| "watchdog: stale tracking (scripted)".to_owned()),
        })
    }
}

/// One section of one game, then a TAM: the shortest session with a questionnaire.
pub fn tam_only() -> fencing_study::protocol::Protocol {
    let text = r#"
name = "tam-only"
description = "one game, then the TAM"
[baseline]
sit_s = 1.0
walk_s = 1.0
[familiarisation]
duration_s = 1.0
[practice]
games = 0
speed_scale = 0.5
policy = "heuristic"
[counterbalancing]
method = "none"
[[sections]]
name = "only"
policy = "heuristic"
games = 1
break_s = 0.0
speed_scale = 1.0
counterbalanced = false
questionnaires = ["tam"]
[end]
questionnaires = []
[testing]
strategies = ["stab"]
"#;
    fencing_study::protocol::Protocol::parse(text, std::path::Path::new("tam-only.toml"), &["heuristic"]).unwrap()
}


/// A synthetic session's options whose answers and commands go through a web console on a free
/// loopback port (`autostart`: the session starts without the console's Start).
pub fn web_session(
    protocol: &fencing_study::protocol::Protocol,
    participant: &fencing_study::participant::ParticipantId,
    seed: u64,
    autostart: bool,
) -> (fencing_study::session::SessionOptions, fencing_study::web::WebConsole) {
    use fencing_study::session::{SessionOptions, SyntheticParticipant};
    let mut options = SessionOptions::synthetic(protocol, participant, Some(seed), Default::default());
    let (console, respondent, commands) = fencing_study::web::WebConsole::start(
        "127.0.0.1:0".parse().unwrap(),
        options.live.clone(),
        Box::new(SyntheticParticipant::new(seed, &protocol.testing_strategies)),
        autostart,
    )
    .unwrap();
    options.respondent = Box::new(respondent);
    options.commands = Box::new(commands);
    (options, console)
}

/// Run a test's client on a thread; if it panics, abort the session so that the runner on the
/// test's thread stops waiting and the panic reaches the test through `join`.
pub fn spawn_guarded<T: Send + 'static>(
    aborter: fencing_study::web::SessionAborter,
    f: impl FnOnce() -> T + Send + 'static,
) -> std::thread::JoinHandle<T> {
    std::thread::spawn(move || match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(panic) => {
            aborter.abort("the test's client panicked");
            std::panic::resume_unwind(panic)
        }
    })
}

