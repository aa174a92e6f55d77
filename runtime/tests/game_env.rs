//! The environment is the game `play` plays (issue 19's core): stepped with the actions the
//! heuristic defender itself returns for the environment's observations, it gives the same
//! records, tick for tick, and the same summary as the loop with the heuristic deciding; the
//! rewards add up to minus the score; a NaN action holds the arm as a policy's NaN does; misuse
//! is an error, not a panic.

use fencing_game::{Arena, Rules};
use fencing_policies::{Library, Observation, Role};
use fencing_game::BatEnds;
use fencing_policies::{Action, Policy, PolicyError};
use fencing_runtime::env::{AttackerEnv, DefenderEnv, DuelEnv, EnvError};
use fencing_runtime::game_loop::setup::{derive_seed, policies, simulated_game, streams, SimulationSettings, SIMULATION_START_NS};
use fencing_runtime::game_loop::{play, BufferSink, SimulatedClock, TickRecord};

fn settings() -> SimulationSettings {
    SimulationSettings::new(Arena::default(), Rules::default())
}

/// The record without its wall-clock compute time, which differs from run to run, as text: a
/// tick without a track has a NaN estimate, which `==` never equals, and `{:?}` prints every
/// float exactly (shortest round trip), so equal text is equal values.
fn comparable(r: &TickRecord) -> String {
    format!("{:?}", TickRecord { compute_ns: 0, ..*r })
}

#[test]
fn stepped_with_the_heuristics_own_actions_it_is_the_simulated_game_tick_for_tick() {
    let s = settings();
    let library = Library::shipped();
    for (attacker, seed) in [("stab", 1u64), ("person", 7), ("evasive", 3)] {
        // The loop, the heuristic deciding: what `fencing simulate` runs.
        let (d, a) = policies(&library, &s, "heuristic", attacker).unwrap();
        let mut game = simulated_game(&s, d, a, seed).unwrap();
        let mut sink = BufferSink::with_capacity(s.rules.round_ticks as usize * 4);
        let mut clock = SimulatedClock::starting_at(SIMULATION_START_NS);
        let summary = play(&mut game, &mut clock, &mut sink);

        // The environment, the heuristic's actions handed in from outside.
        let mut env = DefenderEnv::new(s, attacker).unwrap();
        let mut heuristic = library.instantiate("heuristic", Role::Defender, &s.arena, s.rules.tick_s as f32).unwrap();
        heuristic.reset(derive_seed(seed, streams::DEFENDER));
        let mut obs = env.reset(seed).unwrap();
        let (mut reward, mut ticks, mut steps) = (0.0, 0u32, 0usize);
        let end = loop {
            let action = heuristic.act(&Observation { values: obs }).unwrap().values;
            let step = env.step(action).unwrap();
            let k = step.record.loop_tick as usize;
            assert_eq!(comparable(&step.record), comparable(&sink.records[k]), "{attacker} seed {seed}: tick {k}");
            reward += step.reward;
            ticks += step.ticks;
            steps += 1;
            obs = step.observation;
            if step.terminated {
                break step.summary.expect("a terminated step has the summary");
            }
        };
        assert_eq!(ticks as usize, sink.records.len(), "{attacker}: every tick played");
        assert!(steps > sink.records.len() / 2, "{attacker}: {steps} decisions of {} ticks", sink.records.len());
        // The same summary in every count; only the defender's name differs (the environment's
        // seat is "outside").
        assert_eq!(end.defender, "outside");
        assert_eq!(fencing_runtime::game_loop::GameSummary { defender: summary.defender.clone(), ..end }, summary, "{attacker} seed {seed}");
        assert_eq!(reward, -(summary.score.total as f64), "{attacker}: the defender's rewards are minus the score");
        println!("{attacker} seed {seed}: {steps} decisions, {ticks} ticks, score {}", summary.score.total);
        // The game is over: stepping again is an error.
        assert!(matches!(env.step([0.0; 6]), Err(EnvError::NoGame(_))));
        // Reset starts the same game again.
        assert_eq!(env.reset(seed).unwrap(), {
            let mut e = DefenderEnv::new(s, attacker).unwrap();
            e.reset(seed).unwrap()
        });
    }
}

#[test]
fn a_nan_action_holds_the_arm_and_misuse_is_an_error() {
    let s = settings();
    let mut env = DefenderEnv::new(s, "stab").unwrap();
    assert!(matches!(env.step([0.0; 6]), Err(EnvError::NoGame(_))), "step before reset");
    let e = DefenderEnv::new(s, "no-such-attacker").unwrap_err();
    assert!(e.to_string().contains("no-such-attacker"), "{e}");
    env.reset(2).unwrap();
    let step = env.step([f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    assert!(matches!(step.record.arm_mode, fencing_runtime::controller::ArmMode::Hold(_)), "{:?}", step.record.arm_mode);
    // Far out of bounds is clipped by the controller, as a policy's would be: the game goes on.
    let step = env.step([1e9, -1e9, 1e9, -1e9, 1e9, -1e9]).unwrap();
    assert!(!step.terminated);
    assert!(step.record.joint_position_rad.iter().all(|q| q.is_finite()));
}

/// An attacker with no kinematic start (as a trained network has none), acting as `inner`: the
/// loop's side of the attacker environment's comparison.
struct NoStart(Box<dyn Policy>);

impl Policy for NoStart {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn role(&self) -> Role {
        Role::Attacker
    }
    fn reset(&mut self, seed: u64) {
        self.0.reset(seed);
    }
    fn act(&mut self, observation: &Observation) -> Result<Action, PolicyError> {
        self.0.act(observation)
    }
    fn start_bat(&self) -> Option<BatEnds> {
        None
    }
    fn hear(&mut self, events: &fencing_game::TickEvents) {
        self.0.hear(events);
    }
}

#[test]
fn the_attackers_side_stepped_with_a_policys_own_actions_is_the_simulated_game_tick_for_tick() {
    let s = settings();
    let library = Library::shipped();
    let tick_s = s.rules.tick_s as f32;
    for (attacker, seed) in [("stab", 1u64), ("person", 7), ("evasive", 3)] {
        let d = library.instantiate("heuristic", Role::Defender, &s.arena, tick_s).unwrap();
        let a = library.instantiate(attacker, Role::Attacker, &s.arena, tick_s).unwrap();
        let mut game = simulated_game(&s, d, Box::new(NoStart(a)), seed).unwrap();
        let mut sink = BufferSink::with_capacity(s.rules.round_ticks as usize * 4);
        let mut clock = SimulatedClock::starting_at(SIMULATION_START_NS);
        let summary = play(&mut game, &mut clock, &mut sink);

        let mut env = AttackerEnv::new(s, "heuristic").unwrap();
        let mut person = library.instantiate(attacker, Role::Attacker, &s.arena, tick_s).unwrap();
        person.reset(derive_seed(seed, streams::ATTACKER));
        let mut obs = env.reset(seed).unwrap();
        let first = *env.last_record().unwrap();
        assert_eq!(comparable(&first), comparable(&sink.records[0]));
        // What the person heard at the end of the tick, before deciding (the emit phase's order).
        let hear = |p: &mut Box<dyn Policy>, r: &TickRecord| {
            if !r.paused {
                p.hear(&r.frame.events);
            }
        };
        hear(&mut person, &first);
        let (mut reward, mut ticks) = (0.0, 1usize);
        let end = loop {
            let action = person.act(&Observation { values: obs }).map_or([f32::NAN; 6], |a| a.values);
            let step = env.step(action).unwrap();
            let k = step.record.loop_tick as usize;
            assert_eq!(k, ticks, "{attacker}: one tick a step");
            assert_eq!(comparable(&step.record), comparable(&sink.records[k]), "{attacker} seed {seed}: tick {k}");
            hear(&mut person, &step.record);
            reward += step.reward;
            ticks += 1;
            obs = step.observation;
            if step.terminated {
                break step.summary.expect("a terminated step has the summary");
            }
        };
        assert_eq!(ticks, sink.records.len(), "{attacker}: every tick played");
        assert_eq!(end.attacker, "outside");
        assert_eq!(fencing_runtime::game_loop::GameSummary { attacker: summary.attacker.clone(), ..end }, summary, "{attacker} seed {seed}");
        assert_eq!(reward, summary.score.total as f64, "{attacker}: the person's rewards are the score");
        println!("attacker side, {attacker} seed {seed}: {ticks} ticks, score {}", summary.score.total);
        assert!(matches!(env.step([0.0; 6]), Err(EnvError::NoGame(_))));
    }
    // A NaN move holds the bat where it is; a bad name is an error naming it.
    let mut env = AttackerEnv::new(s, "heuristic").unwrap();
    assert!(matches!(env.step([0.0; 6]), Err(EnvError::NoGame(_))), "step before reset");
    assert!(AttackerEnv::new(s, "no-such-defender").unwrap_err().to_string().contains("no-such-defender"));
    env.reset(5).unwrap();
    let before = env.last_record().unwrap().true_attacker.unwrap().ends;
    let step = env.step([f32::NAN; 6]).unwrap();
    let after = step.record.true_attacker.unwrap().ends;
    assert_eq!((before.tip, before.grip), (after.tip, after.grip), "the bat held");
}

/// An attacker one tick late, as [`DuelEnv`]'s is: at each tick it answers the observation of
/// the tick before (holding still at the first), having heard what it would have heard by then.
/// No kinematic start, as a trained network has none.
struct OneTickLate {
    inner: Box<dyn Policy>,
    seen: Option<Observation>,
    heard: Option<fencing_game::TickEvents>,
}

impl Policy for OneTickLate {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn role(&self) -> Role {
        Role::Attacker
    }
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed);
        self.seen = None;
        self.heard = None;
    }
    fn act(&mut self, observation: &Observation) -> Result<Action, PolicyError> {
        let action = match self.seen.replace(*observation) {
            Some(previous) => self.inner.act(&previous),
            None => Ok(Action { values: [0.0; 6] }),
        };
        if let Some(events) = self.heard.take() {
            self.inner.hear(&events);
        }
        action
    }
    fn start_bat(&self) -> Option<BatEnds> {
        None
    }
    fn hear(&mut self, events: &fencing_game::TickEvents) {
        self.heard = Some(*events);
    }
}

#[test]
fn both_sides_stepped_together_are_the_loop_with_the_attacker_one_tick_late() {
    let s = settings();
    let library = Library::shipped();
    let tick_s = s.rules.tick_s as f32;
    for (attacker, seed) in [("stab", 1u64), ("person", 7)] {
        let d = library.instantiate("heuristic", Role::Defender, &s.arena, tick_s).unwrap();
        let a = library.instantiate(attacker, Role::Attacker, &s.arena, tick_s).unwrap();
        let late = OneTickLate { inner: a, seen: None, heard: None };
        let mut game = simulated_game(&s, d, Box::new(late), seed).unwrap();
        let mut sink = BufferSink::with_capacity(s.rules.round_ticks as usize * 4);
        let mut clock = SimulatedClock::starting_at(SIMULATION_START_NS);
        let summary = play(&mut game, &mut clock, &mut sink);

        let mut env = DuelEnv::new(s);
        let mut heuristic = library.instantiate("heuristic", Role::Defender, &s.arena, tick_s).unwrap();
        heuristic.reset(derive_seed(seed, streams::DEFENDER));
        let mut person = library.instantiate(attacker, Role::Attacker, &s.arena, tick_s).unwrap();
        person.reset(derive_seed(seed, streams::ATTACKER));
        let (mut defender_obs, mut decides, _) = env.reset(seed).unwrap();
        let mut attacker_obs: Option<[f32; 25]> = None;
        let (mut reward, mut ticks, mut decisions) = (0.0, 0usize, 0usize);
        let end = loop {
            let d_action = if decides {
                decisions += 1;
                heuristic.act(&Observation { values: defender_obs }).unwrap().values
            } else {
                [f32::NAN; 6] // not used: the arm holds, as the loop asks no policy then
            };
            let a_action = match attacker_obs {
                Some(o) => person.act(&Observation { values: o }).map_or([f32::NAN; 6], |a| a.values),
                None => [0.0; 6],
            };
            let step = env.step(d_action, a_action).unwrap();
            let k = step.record.loop_tick as usize;
            assert_eq!(k, ticks, "{attacker}: one tick a step");
            assert_eq!(comparable(&step.record), comparable(&sink.records[k]), "{attacker} seed {seed}: tick {k}");
            if !step.record.paused {
                person.hear(&step.record.frame.events);
            }
            reward += step.reward;
            ticks += 1;
            (defender_obs, decides, attacker_obs) = (step.defender_observation, step.defender_decides, Some(step.attacker_observation));
            if step.terminated {
                break step.summary.expect("a terminated step has the summary");
            }
        };
        assert_eq!(ticks, sink.records.len(), "{attacker}: every tick played");
        assert!(decisions > ticks / 2, "{attacker}: {decisions} decisions of {ticks} ticks");
        assert_eq!((end.defender.as_str(), end.attacker.as_str()), ("outside", "outside"));
        assert_eq!(fencing_runtime::game_loop::GameSummary { defender: summary.defender.clone(), attacker: summary.attacker.clone(), ..end }, summary, "{attacker} seed {seed}");
        assert_eq!(reward, summary.score.total as f64, "{attacker}: the attacker's rewards are the score");
        println!("both sides, {attacker} seed {seed}: {ticks} ticks, {decisions} decisions, score {}", summary.score.total);
        assert!(matches!(env.step([0.0; 6], [0.0; 6]), Err(EnvError::NoGame(_))));
    }
}
