//! A scripted stand-in for the game loop, for tests and benchmarks: a [`GamePlayer`] whose
//! games are kinematic (no robot, tracker or policy), scored by the real referee, quick and
//! reproducible from the request's seed.
//!
//! NOT the game loop: the runtime implements [`GamePlayer`] with the real loop (this crate does
//! not depend on the runtime). The session tests play their sessions with it, and the report's
//! benchmark ([`report_bench`](crate::report::report_bench)) fills its store with it; both only
//! need plausible frames.
//!
//! The person's bat lunges at the target at a rhythm; the robot's bat chases the point between
//! the target and the person's tip with a lag that grows as the robot is slowed. [`Script`]
//! says where the rhythm and the lag come from.

use std::time::Duration;

use fencing_game::{classify, Arena, BatEnds, BatState, Frame, Referee, Rules, Vec3};

use crate::session::{GameError, GamePlayer, GameRequest, Lateness, PlayedGame};

/// Where a scripted game's rhythm and lag come from, and what it adds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Script {
    /// The session tests': the rhythm from the attacker's strategy (`idle` stands still), one
    /// lag for every policy, the scored bat off the true one by a millimetre-scale tracker
    /// error (so that truth agreement is below one), a seeded count of safety interventions.
    #[default]
    ByStrategy,
    /// The report benchmark's: a seeded rhythm, a lag that depends on the policy (so that the
    /// policies differ in the report), the truth scored, no interventions.
    ByPolicy,
}

/// A scripted game player (see the module).
#[derive(Debug, Clone, Default)]
pub struct ScriptedGame {
    /// Where rhythm and lag come from.
    pub script: Script,
    /// Wall time to sleep per game (the crash test kills the process in it).
    pub sleep_per_game: Duration,
    /// Abort these game indices once (a watchdog hold), by `game_index`.
    pub abort_once: Vec<u32>,
    /// Games played, requests in order.
    pub played: Vec<GameRequest>,
}

impl ScriptedGame {
    /// A player of `script`'s games.
    pub fn new(script: Script) -> Self {
        Self { script, ..Self::default() }
    }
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
        let (period_ticks, lag) = match self.script {
            Script::ByStrategy => {
                let period = match request.attacker.as_str() {
                    "stab" => 90.0,
                    "slash" => 140.0,
                    "feint" => 120.0,
                    "idle" => f32::INFINITY,
                    _ => 100.0 + 60.0 * hash(request.seed, 0),
                };
                (period, (0.08 / request.speed_scale.max(0.05)) as f32)
            }
            Script::ByPolicy => {
                let policy_salt = request.policy.bytes().map(u64::from).sum::<u64>();
                let lag = (0.05 + 0.02 * (policy_salt % 5) as f64) / request.speed_scale.max(0.05);
                (90.0 + 70.0 * hash(request.seed, 0), lag as f32)
            }
        };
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
            // The "estimate": the truth, with a millimetre-scale tracker error in the tests.
            let estimate = match self.script {
                Script::ByStrategy => {
                    let noise = Vec3::new(
                        hash(request.seed, 10 + u64::from(tick)) - 0.5,
                        0.0,
                        hash(request.seed, 20_000 + u64::from(tick)) - 0.5,
                    ) * 0.006;
                    attacker.translated(noise)
                }
                Script::ByPolicy => attacker,
            };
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
        let (ground_truth_agreement, safety_interventions) = match self.script {
            Script::ByStrategy => (
                f64::from(agree) / f64::from(summary.ticks.max(1)),
                (hash(request.seed, 3) * 3.0) as u32,
            ),
            // The truth is what is scored.
            Script::ByPolicy => (1.0, 0),
        };
        Ok(PlayedGame {
            ground_truth_agreement,
            frames,
            summary,
            tick_s: rules.tick_s,
            safety_interventions,
            lateness: Lateness::default(),
            abort_reason: abort_at.map(|_| "watchdog: stale tracking (scripted)".to_owned()),
            attacker_record: None,
        })
    }
}
