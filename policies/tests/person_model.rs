//! The person model's behaviour: it scores against a parked robot without piling up penalties,
//! answers a move of the robot's bat no sooner than it can see it, keeps its body behind the
//! safety line and its bat under its peak speed, differs from person to person but not from
//! run to run, learns over a session, and allocates nothing in the tick.
//!
//! The games here are a small kinematic loop of the test's own: the person's action moves its
//! bat (`Action::apply_to` with `ActionScale::ATTACKER`, as the runtime's simulated person
//! does), the defender's bat is moved by a scripted rule or by the heuristic defender's action
//! (with `ActionScale::DEFENDER`, its speed capped at the PR2 gripper's ~2 m/s in place of the
//! robot plant), and the game crate's rules score every tick; the score events go back to the
//! person through `hear`, as the game loop must.

use std::path::Path;

use fencing_game::{classify, Arena, BatEnds, BatState, Referee, RoundSummary, Rules, TickEvents, Vec3};
use fencing_policies::attackers::person::{PersonPopulation, PersonTraits, HAND_MARGIN_M};
use fencing_policies::attackers::PersonModel;
use fencing_policies::{Action, ActionScale, HeuristicConfig, HeuristicDefender, Observation, Policy};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TICK_S: f32 = 0.01;
const GAME_TICKS: usize = 2000;
/// The robot's bat speed in the test loop, m/s (the PR2 gripper's ~2 m/s).
const ROBOT_SPEED_MPS: f32 = 2.0;

mod common;

// ---- the kinematic loop ----

/// Who moves the robot's bat in a test game.
enum Defender {
    /// Stays where it is.
    Parked,
    /// The heuristic defender, its speed capped.
    Heuristic(HeuristicDefender),
    /// Random reaches around the target, a new one every 0.2–0.6 s.
    Random { rng: ChaCha8Rng, goal: BatEnds, until: usize },
    /// From tick `at`, a straight move by `offset` at the robot's speed.
    MoveAt { at: usize, offset: Vec3 },
}

/// The robot's bat moved toward `want`, its centre at most `ROBOT_SPEED_MPS` per tick and its
/// ends turning at most as fast, its centre kept in the arena's workspace box.
fn robot_step(arena: &Arena, now: &BatEnds, want: &BatEnds) -> BatEnds {
    let max = ROBOT_SPEED_MPS * TICK_S;
    let a0 = (now.tip - now.grip).normalize();
    let mut a1 = (want.tip - want.grip).normalize_or(a0);
    if a1.dot(a0) < 0.0 {
        a1 = -a1;
    }
    let rot = fencing_game::Rot3::from_rotation_arc(a0, a1).to_scaled_axis().clamp_length_max(max / (0.5 * arena.defender_bat.length_m));
    let centre = arena.workspace.clamp(want.centre());
    let t = (centre - now.centre()).clamp_length_max(max);
    Action::from_offset(t, rot, ActionScale::DEFENDER).apply_to(now, ActionScale::DEFENDER)
}

impl Defender {
    fn step(&mut self, arena: &Arena, k: usize, obs: &Observation, robot: &BatEnds) -> BatEnds {
        match self {
            Defender::Parked => *robot,
            Defender::Heuristic(h) => {
                let action = h.act(obs).unwrap();
                let want = action.apply_to(robot, ActionScale::DEFENDER);
                robot_step(arena, robot, &want)
            }
            Defender::Random { rng, goal, until } => {
                if k >= *until {
                    let c = arena.target.centre_m + Vec3::new(rng.random_range(-0.3..0.25), rng.random_range(-0.35..0.35), rng.random_range(-0.3..0.3));
                    let axis = Vec3::new(rng.random_range(-0.3..0.3), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)).normalize_or(Vec3::Y);
                    let h = axis * (0.5 * arena.defender_bat.length_m);
                    *goal = BatEnds::new(c + h, c - h);
                    *until = k + rng.random_range(20..60);
                }
                robot_step(arena, robot, goal)
            }
            Defender::MoveAt { at, offset } => {
                if k >= *at && offset.length() > 1e-9 {
                    let d = offset.clamp_length_max(ROBOT_SPEED_MPS * TICK_S);
                    *offset -= d;
                    robot.translated(d)
                } else {
                    *robot
                }
            }
        }
    }
}

/// One game's record.
struct Trace {
    bats: Vec<BatEnds>,
    robots: Vec<BatEnds>,
    events: Vec<TickEvents>,
    summary: RoundSummary,
}

fn state(now: &BatEnds, before: &BatEnds) -> BatState {
    BatState { ends: *now, tip_velocity_mps: (now.tip - before.tip) / TICK_S, grip_velocity_mps: (now.grip - before.grip) / TICK_S }
}

/// The robot's bat parked through the middle of the target, across it (along y).
fn parked_in_target(arena: &Arena) -> BatEnds {
    let c = arena.target.centre_m;
    BatEnds::new(c + Vec3::new(0.0, 0.35, 0.0), c - Vec3::new(0.0, 0.35, 0.0))
}

/// The robot's bat parked below the target, out of it.
fn parked_below(arena: &Arena) -> BatEnds {
    let c = arena.target.centre_m + Vec3::new(-0.05, 0.0, -0.32);
    BatEnds::new(c + Vec3::new(0.0, 0.35, 0.0), c - Vec3::new(0.0, 0.35, 0.0))
}

/// Play one game of `ticks` ticks; `reset_seed` is passed to both players' reset.
fn play(person: &mut PersonModel, defender: &mut Defender, robot_start: BatEnds, reset_seed: u64, ticks: usize) -> Trace {
    let arena = Arena::default();
    let rules = Rules::default();
    person.reset(reset_seed);
    if let Defender::Heuristic(h) = defender {
        h.reset(reset_seed ^ 0xdefe);
    }
    let mut referee = Referee::new(rules);
    let mut bat = person.start_bat().unwrap();
    let mut previous = bat;
    let mut robot = robot_start;
    let mut robot_previous = robot;
    let mut trace = Trace { bats: Vec::with_capacity(ticks), robots: Vec::with_capacity(ticks), events: Vec::with_capacity(ticks), summary: RoundSummary::default() };
    for k in 0..ticks {
        let fraction = k as f32 / GAME_TICKS as f32;
        let obs = Observation::build(&state(&bat, &previous), &state(&robot, &robot_previous), arena.target.centre_m, fraction);
        let action = person.act(&obs).unwrap();
        let next = action.apply_to(&bat, ActionScale::ATTACKER);
        let next_robot = defender.step(&arena, k, &obs, &robot);
        previous = bat;
        bat = next;
        robot_previous = robot;
        robot = next_robot;
        let events = referee.step(classify(&arena, &bat, &robot)).unwrap_or_default();
        person.hear(&events);
        trace.bats.push(bat);
        trace.robots.push(robot);
        trace.events.push(events);
    }
    trace.summary = referee.summary();
    trace
}

/// A person of the default population; its traits are drawn at its first reset.
fn person() -> PersonModel {
    PersonModel::new(&Arena::default(), &PersonPopulation::default(), TICK_S)
}

fn heuristic() -> Defender {
    Defender::Heuristic(HeuristicDefender::new(HeuristicConfig::default()))
}

fn heuristic_start(arena: &Arena) -> BatEnds {
    let c = arena.target.centre_m + Vec3::new(-0.15, 0.0, 0.0);
    BatEnds::new(c + Vec3::new(0.0, 0.35, 0.0), c - Vec3::new(0.0, 0.35, 0.0))
}

fn longest_penalty_run(events: &[TickEvents]) -> usize {
    let (mut run, mut longest) = (0, 0);
    for e in events {
        run = if e.penalty { run + 1 } else { 0 };
        longest = longest.max(run);
    }
    longest
}

// ---- (1) a parked robot pays, and touches are short ----

#[test]
fn against_a_robot_parked_in_the_target_the_person_scores_and_takes_few_penalties() {
    let arena = Arena::default();
    let mut in_target_total = 0;
    let mut game_total = 0;
    for seed in 1..=8u64 {
        let mut p = person();
        let t = play(&mut p, &mut Defender::Parked, parked_in_target(&arena), seed, GAME_TICKS);
        let s = t.summary;
        let traits = *p.traits().unwrap();
        let longest = longest_penalty_run(&t.events);
        println!("seed {seed}: {s:?}, longest penalty run {longest}, session {:?}", p.session());
        // Hearing the penalty tone, pulling out: at most an auditory reaction time and a
        // withdrawal's worth of ticks (0.25 s) of −10 in a row.
        let allowed = ((traits.auditory_delay_s + 0.25) / TICK_S).ceil() as usize;
        assert!(longest <= allowed, "seed {seed}: {longest} penalty ticks in a row (allowed {allowed})");
        // Few touches: a couple of short contacts' worth, or a quarter of the scoring ticks.
        assert!(s.penalty_events <= 15 + s.score_events / 4, "seed {seed}: {} penalty ticks against {} scoring ticks", s.penalty_events, s.score_events);
        assert!(s.linger_events >= 5, "seed {seed}: the parked robot lingers ({} awards)", s.linger_events);
        in_target_total += s.score_events;
        game_total += s.total;
    }
    assert!(in_target_total > 8 * 150, "the persons spend time in the target: {in_target_total} scoring ticks over 8 games");
    assert!(game_total > 8 * 150, "the persons score beyond the linger awards: {game_total} points over 8 games");
}

// ---- (2) no answer before the person can see ----

#[test]
fn a_sudden_move_of_the_robots_bat_is_answered_no_sooner_than_the_reaction_time() {
    let arena = Arena::default();
    let mut tested = 0;
    for seed in 1..=10u64 {
        let mut a = person();
        let quiet = play(&mut a, &mut Defender::Parked, parked_below(&arena), seed, GAME_TICKS);
        // A moment when the person is in the target, scoring for the last 10 ticks.
        let (vis, aud) = (a.visual_delay_ticks(), a.auditory_delay_ticks());
        // A moment when the person has been in the target, scoring, for 10 ticks, and (left
        // alone) stays in for as long again as it takes to see the move: it is holding.
        let Some(k0) = (30..GAME_TICKS - 200).find(|&k| quiet.events[k - 10..k + vis + 10].iter().all(|e| e.score)) else { continue };
        let traits = *a.traits().unwrap();
        // At k0 the robot's bat starts toward the person's bat at 2 m/s and stops 1 cm short.
        let (bat, robot) = (quiet.bats[k0 - 1], quiet.robots[k0 - 1]);
        let (pa, pr) = closest(&bat, &robot);
        let gap = (pa - pr).length() - 2.0 * arena.attacker_bat.radius_m - 0.01;
        let offset = (pa - pr).normalize() * gap.max(0.0);
        let mut b = person();
        let moved = play(&mut b, &mut Defender::MoveAt { at: k0, offset }, parked_below(&arena), seed, GAME_TICKS);
        let first_diff = (0..GAME_TICKS).find(|&k| (quiet.bats[k].tip - moved.bats[k].tip).length() > 1e-6 || (quiet.bats[k].grip - moved.bats[k].grip).length() > 1e-6);
        let first_tone_diff = (0..GAME_TICKS).find(|&k| quiet.events[k] != moved.events[k]).unwrap_or(usize::MAX);
        let first_diff = first_diff.unwrap_or_else(|| panic!("seed {seed}: the person never answered the robot's move"));
        // The bat after act k is bats[k]; act k sees the robot of tick k − vis and the tones of
        // tick k − 1 − aud, so the earliest possible answer to the move is act k0 + vis (or one
        // auditory delay after a tone the move changed).
        let earliest = (k0 + vis).min(first_tone_diff.saturating_add(1 + aud));
        assert!(first_diff >= earliest, "seed {seed}: answered at tick {first_diff}, the move began at {k0}, visual delay {vis}, tones differ from {first_tone_diff}");
        assert!(first_diff >= k0 + 11, "seed {seed}: answered {} ticks after the move, faster than any person", first_diff - k0);
        assert!((vis as f32 * TICK_S - traits.visual_delay_s).abs() <= 0.5 * TICK_S);
        assert!(first_diff <= k0 + vis + 50, "seed {seed}: the person took {} ticks to answer", first_diff - k0);
        tested += 1;
    }
    assert!(tested >= 5, "only {tested} persons were found in the target to test");
}

fn closest(a: &BatEnds, b: &BatEnds) -> (Vec3, Vec3) {
    // Sampled closest points of two segments: fine enough for a test's approach direction.
    let mut best = (f32::INFINITY, a.tip, b.tip);
    for i in 0..=50 {
        let p = a.grip.lerp(a.tip, i as f32 / 50.0);
        for j in 0..=50 {
            let q = b.grip.lerp(b.tip, j as f32 / 50.0);
            let d = (p - q).length();
            if d < best.0 {
                best = (d, p, q);
            }
        }
    }
    (best.1, best.2)
}

// ---- (3) the body's hard limits ----

#[test]
fn the_hand_never_crosses_the_safety_line_and_the_bat_never_exceeds_its_peak_speed() {
    let arena = Arena::default();
    let line = arena.safety_line;
    for seed in 1..=12u64 {
        let mut p = person();
        let mut defender = Defender::Random { rng: ChaCha8Rng::seed_from_u64(seed * 7 + 1), goal: heuristic_start(&arena), until: 0 };
        for game in 0..2u64 {
            let t = play(&mut p, &mut defender, heuristic_start(&arena), seed * 100 + game, GAME_TICKS);
            let limits = *p.limits();
            let peak = p.peak_speed_mps();
            assert!(peak <= p.traits().unwrap().peak_speed_mps + 1e-6);
            let mut previous = p.start_bat().unwrap();
            for (k, b) in t.bats.iter().enumerate() {
                let behind = line.signed_distance_m(b.grip);
                assert!(behind >= HAND_MARGIN_M - 1e-4, "seed {seed} game {game} tick {k}: the hand is {behind} m behind the line");
                assert!((b.grip - limits.shoulder_m).length() <= limits.reach_m + 1e-4, "seed {seed} tick {k}: the hand is out of reach");
                assert!((b.length() - arena.attacker_bat.length_m).abs() < 1e-3, "the bat keeps its length");
                let fastest = (b.tip - previous.tip).length().max((b.grip - previous.grip).length()) / TICK_S;
                assert!(fastest <= peak * 1.001 + 1e-3, "seed {seed} game {game} tick {k}: {fastest} m/s, peak {peak}");
                previous = *b;
            }
        }
    }
}

// ---- (4) persons differ; a seed is one person ----

#[test]
fn different_seeds_are_different_persons_and_the_same_seed_plays_identically() {
    let arena = Arena::default();
    let session = |seed: u64| {
        let mut p = person();
        let mut d = heuristic();
        let g1 = play(&mut p, &mut d, heuristic_start(&arena), seed, 600);
        let g2 = play(&mut p, &mut d, heuristic_start(&arena), seed + 1000, 600);
        (*p.traits().unwrap(), g1.bats, g2.bats, g2.summary)
    };
    let a = session(11);
    let b = session(11);
    let c = session(12);
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1, "same seed, same first game");
    assert_eq!(a.2, b.2, "same seed, same second game (what was learned is the same)");
    assert_eq!(a.3, b.3);
    assert_ne!(a.0, c.0, "another seed, another person");
    assert_ne!(a.1, c.1, "another person plays differently");
    // The traits are drawn from the first reset's seed only: a person given seed 11 first and
    // something else next is still person 11.
    let mut p = person();
    p.reset(11);
    p.reset(99);
    assert_eq!(*p.traits().unwrap(), a.0);
    assert_eq!(p.session().games_played, 1);
}

// ---- (5) learning over a session ----

#[test]
fn a_persons_score_against_the_heuristic_rises_over_ten_games_on_average() {
    let arena = Arena::default();
    let persons = 40u64; // 12 was too few: the early and late thirds differed by less than their noise
    let mut by_game = [0.0f64; 10];
    for s in 0..persons {
        let mut p = person();
        let mut d = heuristic();
        for (g, total) in by_game.iter_mut().enumerate() {
            let t = play(&mut p, &mut d, heuristic_start(&arena), 1000 * s + g as u64 + 1, GAME_TICKS);
            *total += t.summary.total as f64 / persons as f64;
        }
    }
    let early = by_game[..3].iter().sum::<f64>() / 3.0;
    let late = by_game[7..].iter().sum::<f64>() / 3.0;
    let n = by_game.len() as f64;
    let mean_x = (n - 1.0) / 2.0;
    let mean_y = by_game.iter().sum::<f64>() / n;
    let slope = by_game.iter().enumerate().map(|(x, y)| (x as f64 - mean_x) * (y - mean_y)).sum::<f64>() / by_game.iter().enumerate().map(|(x, _)| (x as f64 - mean_x).powi(2)).sum::<f64>();
    println!("mean score by game over {persons} persons: {by_game:?}; slope {slope:.1} points/game");
    assert!(late > early, "games 8–10 ({late:.1}) should beat games 1–3 ({early:.1}): {by_game:?}");
    assert!(slope > 0.0, "the regression slope over games is positive: {slope}");
}

#[test]
fn the_belief_of_the_invisible_target_gets_better_over_a_session_and_does_not_drift_toward_the_person() {
    // The tones are all the person learns the target from, and every entry side lies on the
    // person's half of it: a belief that took only the tones' side of the evidence crept toward
    // the person (+x) game after game, even from a right first guess.
    let arena = Arena::default();
    let persons = 12u64;
    let (mut first, mut last, mut drift_x) = (0.0f32, 0.0f32, 0.0f32);
    for s in 0..persons {
        let mut p = person();
        let mut d = heuristic();
        for g in 0..10u64 {
            play(&mut p, &mut d, heuristic_start(&arena), 5000 * s + g + 1, GAME_TICKS);
            if g == 0 {
                first += Vec3::from_array(p.traits().unwrap().belief_offset_m).length() / persons as f32;
            }
        }
        let e = p.session().belief_error_m;
        last += e.length() / persons as f32;
        drift_x += e.x / persons as f32;
    }
    println!("belief error: first guess {first:.3} m, after ten games {last:.3} m (mean x {drift_x:+.3} m)");
    assert!(last < 0.75 * first, "the belief got better: {first:.3} → {last:.3} m");
    assert!(drift_x.abs() < 0.03, "and not toward either player: mean x error {drift_x:+.3} m");
}

// ---- (6) nothing allocated in the tick ----

#[test]
fn act_and_hear_allocate_nothing() {
    let arena = Arena::default();
    let mut p = person();
    let mut d = heuristic();
    // A session's worth of state first (learning, belief), then count.
    let _ = play(&mut p, &mut d, heuristic_start(&arena), 5, GAME_TICKS);
    p.reset(6);
    let mut bat = p.start_bat().unwrap();
    let mut previous = bat;
    let mut robot = heuristic_start(&arena);
    let mut robot_previous = robot;
    let mut referee = Referee::new(Rules::default());
    let mut allocations = 0;
    for k in 0..GAME_TICKS {
        let obs = Observation::build(&state(&bat, &previous), &state(&robot, &robot_previous), arena.target.centre_m, k as f32 / GAME_TICKS as f32);
        let (action, n) = common::counted(|| p.act(&obs).unwrap());
        allocations += n;
        let next_robot = d.step(&arena, k, &obs, &robot);
        previous = bat;
        bat = action.apply_to(&bat, ActionScale::ATTACKER);
        robot_previous = robot;
        robot = next_robot;
        let events = referee.step(classify(&arena, &bat, &robot)).unwrap_or_default();
        allocations += common::counted(|| p.hear(&events)).1;
    }
    assert_eq!(allocations, 0, "act and hear allocate nothing");
}

// ---- the population file ----

#[test]
fn a_population_round_trips_through_toml_and_bad_files_are_refused_by_field() {
    let default = PersonPopulation::default();
    default.validate().unwrap();
    let text = default.to_toml();
    let back = PersonPopulation::parse(&text, Path::new("population.toml")).unwrap();
    assert_eq!(back, default);
    // A file that names only what the calibration moved keeps the rest at the defaults.
    let partial = PersonPopulation::parse("aggression = { dist = \"uniform\", lo = 0.2, hi = 0.9 }\n", Path::new("fit.toml")).unwrap();
    assert_eq!(partial.visual_delay_s, default.visual_delay_s);
    assert_ne!(partial.aggression, default.aggression);
    let e = PersonPopulation::parse("aggression = { dist = \"uniform\", lo = 0.2, hi = 1.9 }\n", Path::new("bad.toml")).unwrap_err().to_string();
    assert!(e.contains("aggression"), "{e}");
    let e = PersonPopulation::parse("agression = { dist = \"fixed\", value = 0.5 }\n", Path::new("typo.toml")).unwrap_err().to_string();
    assert!(e.contains("typo.toml") && e.contains("agression"), "{e}");
    // Drawn traits lie in their distributions' ranges and serialise (to store with a session).
    for seed in 0..50 {
        let t = default.draw(seed);
        let (lo, hi) = default.visual_delay_s.range();
        assert!((lo..=hi).contains(&t.visual_delay_s));
        let (lo, hi) = default.peak_speed_mps.range();
        assert!((lo..=hi).contains(&t.peak_speed_mps));
        let json = serde_json::to_string(&t).unwrap();
        let back: PersonTraits = serde_json::from_str(&json).unwrap();
        assert_eq!(back, t);
    }
    // A person given its traits plays as them.
    let t = default.draw(3);
    let mut p = PersonModel::with_traits(&Arena::default(), t, TICK_S);
    p.reset(77);
    assert_eq!(*p.traits().unwrap(), t);
}

#[test]
fn the_shipped_population_is_the_recorded_fit() {
    // The built-in `person` is drawn from the population `fencing calibrate-person` wrote, and
    // the file shipped is the one its record reports (not a hand-edited one).
    let fitted = PersonPopulation::fitted();
    fitted.validate().expect("the shipped population is valid");
    assert_ne!(fitted, PersonPopulation::default(), "the fit moved the prior");
    let record: serde_json::Value = serde_json::from_str(include_str!("../library/person-calibration/calibration.json")).unwrap();
    let recorded: PersonPopulation = serde_json::from_value(record["population"].clone()).unwrap();
    assert_eq!(fitted, recorded);
}
