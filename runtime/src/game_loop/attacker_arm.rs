//! The attacker's own arm (issue 18; the seed's section 5.6: "both the antagonist and
//! protagonist agents have identical physical capabilities"): the PR2's other arm, mirrored
//! across the target, under the same controller, safety limits and plant as the robot's.
//!
//! **The mirror.** The reflection across the vertical plane through the target centre whose
//! normal is the safety line's (toward the person) maps the robot's right arm, standing at its
//! base and facing the person, onto a left arm standing at the person's side and facing the
//! robot: the PR2's other arm, placed across the target. So the attacker's arm is simulated as
//! the robot's own arm in a mirror world: a [`DefenderArm`] built on the very same arena, whose
//! inputs are reflected in and whose outputs are reflected out. In the mirror world the
//! attacker's arm stands where the robot's does, with the robot's home pose, workspace box,
//! safety line (in the real world it keeps the attacker's bat a safety line's distance from the
//! robot's side, as the robot's line keeps the robot's bat from the person) and tip-speed zone;
//! the robot's bat, reflected, is the bat its plant touches. Nothing of the controller is
//! written twice.
//!
//! Points reflect as `p ↦ p − 2((p − c)·n)n`, directions and velocities as `v ↦ v − 2(v·n)n`.
//! An action's rotation is an axial vector, which a reflection turns as `ω ↦ −(ω − 2(ω·n)n)`
//! (a turn seen in a mirror turns the other way).
//!
//! **What it is given.** An attacker's action v1 (the library's contract for an attacker: the
//! attacker's scale, world frame), re-scaled to the robot's ([`ActionScale::DEFENDER`]) and
//! clipped there: the arm can be asked no more than the robot's arm can (identical
//! capabilities). [`ARM_GAIN`] is the gain that maps an actor's [−1, 1] onto that range. The
//! controller then bounds what the arm does (ruckig, joint and torque limits, the tip-speed
//! limit near the other side, the safety line). Each plant sees the other
//! bat as it stood at the start of the tick (the robot's plant the attacker's, as it sees a
//! person's; the attacker's the robot's), a symmetric approximation of two arms in one world.

use fencing_game::{Arena, BatEnds, BatState, Vec3};
use fencing_policies::{Action, ActionScale};

use crate::controller::{ArmError, DefenderArm, LoopHealth, ACTION_DIM};
use crate::robot::ArmHardware;

/// The gain that maps an attacker actor's output in [−1, 1] onto action v1 at the attacker's
/// scale so that it spans exactly the robot's action range: the robot's scale over the
/// attacker's, per component (0.05 / 0.12 m, 0.25 / 0.6 rad per tick).
pub const ARM_GAIN: [f64; ACTION_DIM] = {
    let t = (ActionScale::DEFENDER.max_translation_m_per_tick / ActionScale::ATTACKER.max_translation_m_per_tick) as f64;
    let r = (ActionScale::DEFENDER.max_rotation_rad_per_tick / ActionScale::ATTACKER.max_rotation_rad_per_tick) as f64;
    [t, t, t, r, r, r]
};

/// The reflection across the plane through `centre` with unit normal `normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mirror {
    centre: Vec3,
    normal: Vec3,
}

impl Mirror {
    /// The mirror of `arena`: the vertical plane through the target centre, normal to the
    /// safety line (toward the person).
    pub fn of_arena(arena: &Arena) -> Self {
        Self { centre: arena.target.centre_m, normal: arena.safety_line.normal.normalize_or(Vec3::X) }
    }

    /// A point reflected.
    pub fn point(&self, p: Vec3) -> Vec3 {
        p - self.normal * (2.0 * (p - self.centre).dot(self.normal))
    }

    /// A direction, offset or velocity reflected.
    pub fn vector(&self, v: Vec3) -> Vec3 {
        v - self.normal * (2.0 * v.dot(self.normal))
    }

    /// An axial vector (a rotation vector, an angular velocity) reflected.
    pub fn axial(&self, w: Vec3) -> Vec3 {
        -self.vector(w)
    }

    /// A bat's ends reflected.
    pub fn ends(&self, b: &BatEnds) -> BatEnds {
        BatEnds::new(self.point(b.tip), self.point(b.grip))
    }

    /// A bat's state reflected.
    pub fn state(&self, s: &BatState) -> BatState {
        BatState { ends: self.ends(&s.ends), tip_velocity_mps: self.vector(s.tip_velocity_mps), grip_velocity_mps: self.vector(s.grip_velocity_mps) }
    }

    /// Action v1 reflected: its translation as a vector, its rotation as an axial vector.
    pub fn action(&self, a: &[f32; ACTION_DIM]) -> [f32; ACTION_DIM] {
        let t = self.vector(Vec3::new(a[0], a[1], a[2]));
        let r = self.axial(Vec3::new(a[3], a[4], a[5]));
        [t.x, t.y, t.z, r.x, r.y, r.z]
    }
}

/// The attacker's arm: the robot's arm and controller in the mirror world.
pub struct AttackerArm {
    arm: DefenderArm,
    mirror: Mirror,
    bat_radius_m: f64,
    last: BatState,
}

impl AttackerArm {
    /// The attacker's arm for a game of `arena`: `arm` is an arm built as the robot's is (the
    /// plant, its parameters, the controller's gains, the speed scale), at its home pose, and
    /// runs in the mirror world. The arena's two bats must be alike (the arm holds the
    /// attacker's bat by the robot's gripper model): a different attacker bat is refused.
    pub fn new(arena: &Arena, arm: DefenderArm) -> Result<Self, ArmError> {
        if arena.attacker_bat != arena.defender_bat {
            return Err(ArmError::Config(format!(
                "the attacker's arm holds a bat like the robot's; the arena's attacker bat {:?} differs from its defender bat {:?}",
                arena.attacker_bat, arena.defender_bat
            )));
        }
        let mirror = Mirror::of_arena(arena);
        let ends = mirror.ends(&arm.bat_ends());
        Ok(Self { arm, mirror, bat_radius_m: f64::from(arena.defender_bat.radius_m), last: BatState::at_rest(ends) })
    }

    /// The bat now, world frame.
    pub fn bat(&self) -> BatState {
        self.last
    }

    /// One tick: the robot's bat `defender` (world frame) is what the plant touches; `action`
    /// (an attacker's action v1, world frame; none: no command, which the watchdog counts) is
    /// re-scaled to the robot's action scale (the offset it asks for, clipped to what the robot
    /// may be asked), reflected into the mirror world and run through the controller's ten
    /// substeps. Returns the bat after the tick, world frame.
    pub fn tick(&mut self, action: Option<&Action>, defender: &BatState) -> BatState {
        let seen = self.mirror.state(defender);
        self.arm.hardware_mut().set_person_bat(Some(&seen), self.bat_radius_m);
        let reflected = action.map(|a| {
            let (t, r) = a.offset(ActionScale::ATTACKER);
            self.mirror.action(&Action::from_offset(t, r, ActionScale::DEFENDER).values)
        });
        let report = self.arm.tick(reflected.as_ref(), LoopHealth::default());
        self.last = BatState {
            ends: self.mirror.ends(&report.bat),
            tip_velocity_mps: self.mirror.vector(report.bat_velocity.tip_mps),
            grip_velocity_mps: self.mirror.vector(report.bat_velocity.grip_mps),
        };
        self.last
    }
}

impl std::fmt::Debug for AttackerArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AttackerArm").field("mirror", &self.mirror).field("bat", &self.last).finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game_loop::setup::{policies, simulated_game, AttackerBody, SimulationSettings, SIMULATION_START_NS};
    use crate::game_loop::{play, BufferSink, SimulatedClock, TickRecord};
    use fencing_game::Rules;

    /// One game of the heuristic against `attacker` with the attacker's body `body`: its records.
    fn game(attacker: &str, body: AttackerBody, seed: u64) -> (Vec<TickRecord>, crate::game_loop::GameSummary) {
        let settings = SimulationSettings { attacker_body: body, ..SimulationSettings::new(Arena::default(), Rules::default()) };
        let (d, a) = policies(&fencing_policies::Library::shipped(), &settings, "heuristic", attacker).expect("built-in policies");
        let mut g = simulated_game(&settings, d, a, seed).expect("a game");
        let mut sink = BufferSink::with_capacity(crate::bounds::game_ticks_bound(&settings));
        let summary = play(&mut g, &mut SimulatedClock::starting_at(SIMULATION_START_NS), &mut sink);
        (sink.records, summary)
    }

    fn peak_tip_speed_mps(records: &[TickRecord]) -> f32 {
        records.iter().filter_map(|r| r.true_attacker).map(|b| b.tip_velocity_mps.length()).fold(0.0, f32::max)
    }

    #[test]
    fn an_attacker_with_an_arm_plays_a_whole_game_from_its_side_within_the_mirrored_limits() {
        let arena = Arena::default();
        let mirror = Mirror::of_arena(&arena);
        let (arm, summary) = game("stab", AttackerBody::Arm, 3);
        assert!(summary.aborted.is_none(), "{:?}", summary.aborted);
        assert_eq!(summary.score.ticks, Rules::default().round_ticks);
        let first = arm[0].true_attacker.expect("simulation has the truth").ends;
        // It starts at the robot's home pose seen in the mirror: on the person's side of the target.
        assert!(first.centre().x > arena.target.centre_m.x + 0.1, "{first:?}");
        // Its bat keeps the safety line's margin from the robot's side, as the robot's keeps it
        // from the person's: every end of it, reflected, is on the robot's side of the line.
        let worst = arm
            .iter()
            .filter_map(|r| r.true_attacker)
            .flat_map(|b| [b.ends.tip, b.ends.grip])
            .map(|p| arena.safety_line.signed_distance_m(mirror.point(p)))
            .fold(f32::NEG_INFINITY, f32::max);
        assert!(worst < 0.0, "the attacker's bat crossed its safety line by {worst} m");
        // The arm cannot follow a kinematic bat's speed: the same player, the same seed, with its
        // bat alone, moves it faster than the arm ever does.
        let (bat, _) = game("stab", AttackerBody::Bat, 3);
        let (v_arm, v_bat) = (peak_tip_speed_mps(&arm), peak_tip_speed_mps(&bat));
        assert!(v_arm < v_bat, "arm {v_arm} m/s, bat {v_bat} m/s");
        assert!(v_arm < 5.0, "the arm's tip at {v_arm} m/s");
    }

    #[test]
    fn a_game_of_two_arms_is_the_same_game_for_the_same_seed() {
        let (a, sa) = game("feint", AttackerBody::Arm, 9);
        let (b, sb) = game("feint", AttackerBody::Arm, 9);
        assert_eq!(sa.score, sb.score);
        assert_eq!(a.len(), b.len());
        assert!(a.iter().zip(&b).all(|(x, y)| x.true_attacker == y.true_attacker && x.joint_position_rad == y.joint_position_rad));
    }

    #[test]
    fn a_still_action_leaves_the_arm_still_and_an_action_moves_its_bat_the_way_it_asks() {
        let arena = Arena::default();
        let settings = SimulationSettings::new(arena, Rules::default());
        let mut arm = AttackerArm::new(&arena, crate::game_loop::setup::simulated_arm(&settings).expect("the robot's arm")).expect("an arm");
        let far = BatState::at_rest(BatEnds::new(Vec3::new(-0.5, 0.8, 0.3), Vec3::new(-0.5, 0.8, -0.4)));
        let start = arm.bat().ends.centre();
        for _ in 0..50 {
            arm.tick(Some(&Action::HOLD), &far);
        }
        let held = arm.bat().ends.centre();
        assert!((held - start).length() < 0.01, "held still it drifted {} m", (held - start).length());
        // Toward the robot (−x, world frame) for half a second, a tenth of the robot's range: the
        // arm follows at the pace the robot's own arm does under the same action, mirrored
        // (0.095 m/s, measured on the robot's arm asked for +x from its home).
        let toward = Action::from_offset(Vec3::new(-0.005, 0.0, 0.0), Vec3::ZERO, ActionScale::ATTACKER);
        for _ in 0..50 {
            arm.tick(Some(&toward), &far);
        }
        let moved = arm.bat().ends.centre() - held;
        assert!(moved.x < -0.03 && moved.y.abs() < 0.01 && moved.z.abs() < 0.01, "moved {moved:?}");
        // Driven at the robot's full range toward the target's centre, it gets there.
        let centre = arena.target.centre_m;
        let mut inside = false;
        for _ in 0..300 {
            let b = arm.bat().ends;
            let a = Action::from_offset(centre - b.centre(), Vec3::ZERO, ActionScale::ATTACKER);
            let now = arm.tick(Some(&a), &far).ends;
            inside |= (now.centre() - centre).length() < arena.target.radius_m;
        }
        assert!(inside, "the arm never brought its bat into the target: it ended at {:?}", arm.bat().ends.centre());
    }

    #[test]
    fn the_robots_arm_and_the_attackers_mirrored_arm_move_alike_under_mirrored_actions() {
        let arena = Arena::default();
        let settings = SimulationSettings::new(arena, Rules::default());
        let mirror = Mirror::of_arena(&arena);
        let mut attacker = AttackerArm::new(&arena, crate::game_loop::setup::simulated_arm(&settings).expect("the robot's arm")).expect("an arm");
        let mut robot = crate::game_loop::setup::simulated_arm(&settings).expect("the robot's arm");
        let far = BatState::at_rest(BatEnds::new(Vec3::new(-0.5, 0.8, 0.3), Vec3::new(-0.5, 0.8, -0.4)));
        robot.hardware_mut().set_person_bat(Some(&mirror.state(&far)), 0.03);
        for k in 0..100 {
            let phase = k as f32 * 0.1;
            let a = Action::from_offset(Vec3::new(-0.02, 0.015 * phase.sin(), 0.01 * phase.cos()), Vec3::new(0.05 * phase.cos(), 0.0, 0.08), ActionScale::ATTACKER);
            let b = attacker.tick(Some(&a), &far);
            let (t, r) = a.offset(ActionScale::ATTACKER);
            let asked = Action::from_offset(mirror.vector(t), mirror.axial(r), ActionScale::DEFENDER);
            let report = robot.tick(Some(&asked.values), LoopHealth::default());
            let seen = mirror.ends(&b.ends);
            assert!((seen.tip - report.bat.tip).length() < 1e-5 && (seen.grip - report.bat.grip).length() < 1e-5, "tick {k}: {seen:?} vs {:?}", report.bat);
        }
    }

    #[test]
    fn the_mirror_is_an_involution_that_fixes_the_target_and_turns_rotations_the_other_way() {
        let arena = Arena::default();
        let m = Mirror::of_arena(&arena);
        let c = arena.target.centre_m;
        assert!((m.point(c) - c).length() < 1e-6);
        let p = Vec3::new(0.1, 0.4, 1.3);
        assert!((m.point(m.point(p)) - p).length() < 1e-6);
        // The robot's base (the origin, 0.75 m from the target along the normal) goes to the
        // person's side, as far beyond the target.
        let base = m.point(arena.robot_base_position_m);
        assert!((base.x - 2.0 * c.x).abs() < 1e-6 && (base.y - arena.robot_base_position_m.y).abs() < 1e-6);
        // A turn about the mirror's normal keeps its axis and sense; a turn about an axis in
        // the mirror's plane is reversed.
        let n = arena.safety_line.normal;
        assert!((m.axial(n) - n).length() < 1e-6, "a turn about the mirror's normal is unchanged");
        assert!((m.axial(Vec3::Z) + Vec3::Z).length() < 1e-6, "a turn about an axis in the plane is reversed");
        // Reflection commutes with rotating a bat: rotating then reflecting equals reflecting
        // then rotating by the reflected axial vector.
        let w = Vec3::new(0.2, -0.5, 0.3);
        let r = fencing_game::Rot3::from_scaled_axis(w);
        let r_m = fencing_game::Rot3::from_scaled_axis(m.axial(w));
        let v = Vec3::new(0.3, 0.1, -0.7);
        assert!((m.vector(r * v) - r_m * m.vector(v)).length() < 1e-5);
    }
}
