//! Where the person thinks the (invisible) target is, learned from the tones.
//!
//! The seed's participants could not see the target zone: the 440 Hz tone told them their bat
//! was in, the 300 Hz tone that they were touched there (section 4.3.1). The person starts with
//! a guess and corrects it after each attack, a delta rule on the evidence (ours):
//!
//! - **hit** (a tone was heard during the attack): the centre lies within a radius of the bat
//!   points where the tone sounded; a belief farther than that from their mean moves toward the
//!   nearest point that is not (a projection onto the consistent ball), and a belief already
//!   consistent with them stays. (Pulling the belief to within half a radius of the mean, as it
//!   first did, dragged it toward the person: tones mostly sound as the bat crosses the near
//!   surface, and the belief crept 13 cm toward the person over three games, each game's strikes
//!   aimed shallower than the last, and the scores fell game by game.)
//! - **silence** where the belief puts the inside: the centre is not within a radius of those
//!   points; the belief moves away from them, to a radius beyond. This counts in an attack that
//!   then heard a tone too: a strike passes through the silent near side of a belief that sits
//!   too close to the person before it hears the tone deeper in, and with only the tones
//!   counted once any sounded, nothing ever pushed such a belief back (with the tones already
//!   judged against the right radius, beliefs still drifted 3–5 cm toward the person over ten
//!   games, all the same way: every entry side lies on the person's half). The two constraints
//!   are met together (alternating projections).
//! - **miss** (no tone at all in an attack): the next aim is spread wider (a search that widens
//!   with each consecutive miss).

use fencing_game::Vec3;
use serde::{Deserialize, Serialize};

/// The person's belief of the target centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetBelief {
    /// Believed centre, world frame, metres.
    pub centre_m: Vec3,
    /// Consecutive attacks that heard nothing.
    pub misses: u32,
    /// Attacks that heard a tone, over the session.
    pub hits_total: u32,
    in_sum: Vec3,
    in_n: u32,
    silent_sum: Vec3,
    silent_n: u32,
}

impl TargetBelief {
    /// A first guess.
    pub fn new(centre_m: Vec3) -> Self {
        Self { centre_m, misses: 0, hits_total: 0, in_sum: Vec3::ZERO, in_n: 0, silent_sum: Vec3::ZERO, silent_n: 0 }
    }

    /// A tone said the bat was in; `p` is the point of the bat then closest to the belief.
    pub fn note_in(&mut self, p: Vec3) {
        self.in_sum += p;
        self.in_n += 1;
    }

    /// Silence while the bat's point `p` was, by the belief, inside.
    pub fn note_silent(&mut self, p: Vec3) {
        self.silent_sum += p;
        self.silent_n += 1;
    }

    /// Close the evidence of one attack (`attacked`: the person did strike) and learn from it at
    /// `rate`; `radius_m` is the target's radius (the person knows its size from the first hits;
    /// we give it). An attack that heard no tone is a miss. Returns whether it was a hit.
    pub fn conclude(&mut self, attacked: bool, rate: f32, radius_m: f32) -> bool {
        let hit = self.in_n > 0;
        let in_mean = hit.then(|| self.in_sum / self.in_n as f32);
        let silent_mean = (self.silent_n > 0 && (hit || attacked)).then(|| self.silent_sum / self.silent_n as f32);
        // The centre most like this one that both kinds of evidence allow: within a radius of
        // where the tone sounded, a radius or more from where it was silent (alternating
        // projections onto the two sets, ending on the tones' so that a hit is never argued
        // away).
        let mut goal = self.centre_m;
        for _ in 0..4 {
            if let Some(m) = silent_mean {
                let off = goal - m;
                if off.length() < radius_m {
                    goal = m + off.normalize_or(-Vec3::X) * radius_m;
                }
            }
            if let Some(m) = in_mean {
                goal = m + (goal - m).clamp_length_max(radius_m);
            }
        }
        self.centre_m += (goal - self.centre_m) * rate;
        if hit {
            self.misses = 0;
            self.hits_total += 1;
        } else if attacked {
            self.misses += 1;
        }
        self.in_sum = Vec3::ZERO;
        self.in_n = 0;
        self.silent_sum = Vec3::ZERO;
        self.silent_n = 0;
        hit
    }

    /// How far the next aim is spread around the belief: half a radius per consecutive miss, at
    /// most 0.75 radii (ours). (At most 1.5 radii, an sd per axis, the aims of a person whose
    /// strikes kept being cut short strayed 40 cm from the target on average: its waiting spots
    /// and lures were nowhere near it.)
    pub fn search_radius_m(&self, radius_m: f32) -> f32 {
        (self.misses as f32 * 0.5 * radius_m).min(0.75 * radius_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f32 = 0.15;

    fn centre() -> Vec3 {
        Vec3::new(0.75, -0.10, 1.10)
    }

    #[test]
    fn tones_at_the_near_surface_leave_a_right_belief_where_it_is() {
        // Tones heard as the bat crosses the surface on the person's side (+x): a belief at the
        // true centre is consistent with every one of them and must not creep toward the person.
        let mut b = TargetBelief::new(centre());
        for _ in 0..50 {
            b.note_in(centre() + Vec3::X * 0.14);
            assert!(b.conclude(true, 0.5, R));
        }
        assert!((b.centre_m - centre()).length() < 1e-6, "{:?}", b.centre_m - centre());
    }

    #[test]
    fn a_belief_the_tones_contradict_moves_until_they_do_not() {
        // Believed 30 cm behind the target; the tones sound 10 cm in front of the centre. The
        // belief ends a radius from the tone points (5 cm from the truth), no farther, no nearer.
        let mut b = TargetBelief::new(centre() - Vec3::X * 0.30);
        for _ in 0..60 {
            b.note_in(centre() + Vec3::X * 0.10);
            b.conclude(true, 0.5, R);
        }
        let from_tones = (b.centre_m - (centre() + Vec3::X * 0.10)).length();
        assert!((from_tones - R).abs() < 1e-3, "{from_tones}");
        assert!((b.centre_m - centre()).length() < 0.05 + 1e-3);
    }

    #[test]
    fn silence_on_the_way_in_corrects_a_belief_too_close_to_the_person_even_after_a_hit() {
        // Believed 6 cm toward the person (+x). The strike crosses the believed inside at
        // 17–20 cm in front of the true centre in silence, then the tone sounds from 14 cm in.
        // The belief must move back toward the truth (to a radius beyond the silent points'
        // mean, 3.5 cm off), not stay where the tones alone allow (6 cm off, with them).
        let wrong = centre() + Vec3::X * 0.06;
        let mut b = TargetBelief::new(wrong);
        for _ in 0..20 {
            b.note_silent(centre() + Vec3::X * 0.20);
            b.note_silent(centre() + Vec3::X * 0.17);
            b.note_in(centre() + Vec3::X * 0.14);
            assert!(b.conclude(true, 0.5, R));
        }
        let err = b.centre_m - centre();
        assert!(err.x < 0.04, "the belief moved back toward the truth: {err:?}");
        assert!((b.centre_m - (centre() + Vec3::X * 0.14)).length() <= R + 1e-4, "and stays consistent with the tones");
    }

    #[test]
    fn silence_where_the_belief_puts_the_inside_pushes_it_away() {
        let wrong = centre() + Vec3::Y * 0.2;
        let mut b = TargetBelief::new(wrong);
        b.note_silent(wrong + Vec3::Y * 0.02);
        assert!(!b.conclude(true, 1.0, R));
        assert!((b.centre_m - (wrong + Vec3::Y * 0.02)).length() >= R - 1e-5, "moved a radius off the silent point");
        assert_eq!(b.misses, 1);
        assert!(b.search_radius_m(R) > 0.0, "and the next aim is spread wider");
    }
}
