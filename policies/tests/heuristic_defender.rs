//! The heuristic defender against the seed's description (sections 4.4 and 5.6.1).

use fencing_game::{BatEnds, BatState, Vec3};
use fencing_policies::geometry::{closest_point_on_segment, seed_printed_ht};
use fencing_policies::{HClose, HeuristicConfig, HeuristicDefender, Observation, Policy};
use statrs::distribution::{Binomial, DiscreteCDF};

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-6
}

#[test]
fn closest_point_on_the_persons_bat_hand_worked_cases() {
    let o = Vec3::ZERO;
    // Perpendicular foot in the middle of the bat.
    let (p, t) = closest_point_on_segment(o, Vec3::new(-1.0, 1.0, 0.0), Vec3::new(1.0, 1.0, 0.0));
    assert!(close(p, Vec3::new(0.0, 1.0, 0.0)) && (t - 0.5).abs() < 1e-6);
    // Foot beyond the lower end: the lower end.
    let (p, t) = closest_point_on_segment(o, Vec3::new(1.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0));
    assert!(close(p, Vec3::new(1.0, 0.0, 0.0)) && t == 0.0);
    // Foot beyond the upper end: the upper end.
    let (p, t) = closest_point_on_segment(o, Vec3::new(-2.0, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0));
    assert!(close(p, Vec3::new(-1.0, 0.0, 0.0)) && t == 1.0);
    // A 3-4-5 case off the axes: from (0,0,0) to the line through (3,0,0)–(3,4,0)… at t = 0.
    let (p, _) = closest_point_on_segment(Vec3::new(0.0, -1.0, 0.0), Vec3::new(3.0, 0.0, 0.0), Vec3::new(3.0, 4.0, 0.0));
    assert!(close(p, Vec3::new(3.0, 0.0, 0.0)));
    // Oblique: segment (0,0,1)–(2,2,1), point (2,0,0): foot at (1,1,1), t = 1/2.
    let (p, t) = closest_point_on_segment(Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0), Vec3::new(2.0, 2.0, 1.0));
    assert!(close(p, Vec3::new(1.0, 1.0, 1.0)) && (t - 0.5).abs() < 1e-6);
    // A bat of zero length.
    let (p, _) = closest_point_on_segment(o, Vec3::ONE, Vec3::ONE);
    assert!(close(p, Vec3::ONE));
}

#[test]
fn the_printed_formula_for_ht_lands_on_the_wrong_part_of_the_bat() {
    // A 0.7 m bat passing 0.2 m from the target centre, its middle nearest.
    let (low, up) = (Vec3::new(-0.35, 0.2, 0.0), Vec3::new(0.35, 0.2, 0.0));
    let (_, t) = closest_point_on_segment(Vec3::ZERO, low, up);
    assert!((t - 0.5).abs() < 1e-6);
    let printed = seed_printed_ht(Vec3::ZERO, low, up, 0.7);
    // (0.35·0.7) / (2·0.7) = 0.175 = 35 % of the projection's 0.5 (L/2 with L = 0.7).
    assert!((printed - 0.175).abs() < 1e-6, "{printed}");
    // They agree only for a 2 m bat, where L² = 2L.
    let (low2, up2) = (Vec3::new(-1.0, 0.2, 0.0), Vec3::new(1.0, 0.2, 0.0));
    assert!((seed_printed_ht(Vec3::ZERO, low2, up2, 2.0) - closest_point_on_segment(Vec3::ZERO, low2, up2).1).abs() < 1e-6);
}

#[test]
fn the_as_printed_heuristic_defends_the_point_the_printed_formula_names() {
    // No randomness in the distance (the full way to h_close) or the angle, so the desired
    // centre is h_close itself.
    let fixed = HeuristicConfig { max_angle_offset_deg: 0.0, distance_fraction_range: (1.0, 1.0), keep_probability: 0.0, ..HeuristicConfig::default() };
    let printed = HeuristicConfig { h_close: HClose::AsPrinted { bat_length_m: 0.7 }, ..fixed };
    // The person's grip 0.35 m to one side, its tip 0.35 m to the other, 0.2 m in front.
    let (grip, tip) = (Vec3::new(0.2, -0.35, 0.0), Vec3::new(0.2, 0.35, 0.0));
    let obs = observation(BatEnds::new(tip, grip), robot_bat());
    let mut by_projection = HeuristicDefender::new(fixed);
    let mut as_printed = HeuristicDefender::new(printed);
    by_projection.reset(3);
    as_printed.reset(3);
    by_projection.act(&obs).unwrap();
    as_printed.act(&obs).unwrap();
    assert!(close(by_projection.last_decision().desired_centre, Vec3::new(0.2, 0.0, 0.0)), "{:?}", by_projection.last_decision());
    // ht = (0.35 · 0.7) / 1.4 = 0.175 of the way from the grip: 0.2275 m short of the middle.
    let want = grip + (tip - grip) * 0.175;
    assert!(close(as_printed.last_decision().desired_centre, want), "{:?} vs {want}", as_printed.last_decision());
    assert_eq!((by_projection.name(), as_printed.name()), ("heuristic", "heuristic-as-printed"));
}

/// An observation with the person's bat at `person` and the robot's at `robot` (both relative
/// to the target centre, which is put at the origin).
fn observation(person: BatEnds, robot: BatEnds) -> Observation {
    Observation::build(&BatState::at_rest(person), &BatState::at_rest(robot), Vec3::ZERO, 0.5)
}

fn person_bat(k: usize) -> BatEnds {
    // A person's bat sweeping around in front of the target, different on every tick.
    let a = k as f32 * 0.013;
    let c = Vec3::new(0.35 + 0.1 * a.sin(), 0.2 * (1.7 * a).cos(), 0.15 * (0.9 * a).sin());
    let d = Vec3::new(-0.6, 0.3 * a.cos(), 0.75).normalize();
    BatEnds::new(c + d * 0.35, c - d * 0.35)
}

fn robot_bat() -> BatEnds {
    BatEnds::new(Vec3::new(-0.2, -0.1, 0.3), Vec3::new(-0.3, -0.2, -0.3))
}

#[test]
fn random_angle_offsets_stay_within_25_degrees_and_cover_the_range() {
    let mut h = HeuristicDefender::new(HeuristicConfig::default());
    h.reset(11);
    let max = 25f32.to_radians();
    let (mut lo, mut hi, mut sum, mut n) = (f32::MAX, f32::MIN, 0.0f64, 0);
    for k in 0..20_000 {
        h.act(&observation(person_bat(k), robot_bat())).unwrap();
        let d = h.last_decision();
        if d.kept {
            continue;
        }
        for a in d.angle_offsets_rad.to_array() {
            assert!(a.abs() <= max + 1e-6, "{} degrees", a.to_degrees());
            lo = lo.min(a);
            hi = hi.max(a);
            sum += f64::from(a);
            n += 1;
        }
        assert!((0.5..=1.0).contains(&d.distance_fraction));
    }
    assert!(lo < -24f32.to_radians() && hi > 24f32.to_radians(), "range [{lo}, {hi}]");
    // Uniform on ±25°: mean 0, sd 25/√3 ≈ 14.4°; the mean of n draws has sd 14.4°/√n.
    let mean_deg = (sum / f64::from(n)).to_degrees();
    assert!(mean_deg.abs() < 4.0 * 14.43 / f64::from(n).sqrt(), "mean {mean_deg}°");
}

#[test]
fn desired_centre_is_between_the_target_and_the_closest_point() {
    let mut h = HeuristicDefender::new(HeuristicConfig::default());
    h.reset(3);
    for k in 0..2000 {
        let person = person_bat(k);
        h.act(&observation(person, robot_bat())).unwrap();
        let d = h.last_decision();
        let (expected_close, _) = closest_point_on_segment(Vec3::ZERO, person.grip, person.tip);
        if !d.kept {
            assert!(close(d.h_close, expected_close));
        }
        assert!((d.desired_centre - d.h_close * d.distance_fraction).length() < 1e-5);
    }
}

#[test]
fn without_offsets_the_bat_is_perpendicular_to_the_persons_bat_and_to_the_line_of_attack() {
    let cfg = HeuristicConfig { max_angle_offset_deg: 0.0, ..HeuristicConfig::default() };
    let mut h = HeuristicDefender::new(cfg);
    h.reset(5);
    for k in 0..500 {
        let person = person_bat(k);
        h.act(&observation(person, robot_bat())).unwrap();
        let d = h.last_decision();
        if d.kept {
            continue; // computed for the previous tick's bat
        }
        let h_dir = (person.tip - person.grip).normalize();
        assert!(d.desired_axis.dot(h_dir).abs() < 1e-4);
        assert!(d.desired_axis.dot(d.h_close.normalize()).abs() < 1e-4);
        assert!((d.desired_axis.length() - 1.0).abs() < 1e-5);
    }
}

#[test]
fn keeps_the_previous_pose_on_half_of_the_ticks() {
    let mut h = HeuristicDefender::new(HeuristicConfig::default());
    h.reset(2024);
    let n = 20_000u64;
    let mut kept = 0u64;
    let mut previous = None;
    for k in 0..n as usize {
        h.act(&observation(person_bat(k), robot_bat())).unwrap();
        let d = h.last_decision();
        if d.kept {
            kept += 1;
            assert_eq!(Some((d.desired_centre, d.desired_axis)), previous, "a kept pose is the previous one");
        }
        previous = Some((d.desired_centre, d.desired_axis));
    }
    // Two-sided binomial test of p = 0.5 (the first tick can never keep: n − 1 trials).
    let b = Binomial::new(0.5, n - 1).unwrap();
    let p_value = 2.0 * b.cdf(kept.min(n - 1 - kept));
    assert!(p_value > 0.001, "kept {kept} of {}: p = {p_value}", n - 1);
}

#[test]
fn the_same_seed_gives_the_same_actions_and_another_seed_others() {
    let run = |seed: u64| {
        let mut h = HeuristicDefender::new(HeuristicConfig::default());
        h.reset(seed);
        (0..500).map(|k| h.act(&observation(person_bat(k), robot_bat())).unwrap().values).collect::<Vec<_>>()
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7), run(8));
}

#[test]
fn actions_are_clipped_and_a_broken_observation_asks_for_nothing() {
    let mut h = HeuristicDefender::new(HeuristicConfig::default());
    h.reset(1);
    let far = BatEnds::new(Vec3::new(50.0, 0.0, 0.0), Vec3::new(50.7, 0.0, 0.0));
    let a = h.act(&observation(far, robot_bat())).unwrap();
    assert!(a.values.iter().all(|v| (-1.0..=1.0).contains(v)));
    let mut broken = observation(person_bat(0), robot_bat());
    broken.values[4] = f32::NAN;
    assert_eq!(h.act(&broken).unwrap(), fencing_policies::Action::HOLD);
}
