//! The bat geometry the policies share.

use fencing_game::{BatEnds, Rot3, Vec3};

/// The point of the segment `a`–`b` closest to `p`, and its parameter t ∈ [0, 1] (a + t·(b − a)).
///
/// This is the correct form of the seed's h_close. The seed prints
/// `ht = max(0, min(1, (tar − h_low)·(h_up − h_low) / (2·L_sword)))`, which divides the dot
/// product by twice the bat length; the projection of `tar − h_low` onto the segment divides it
/// by the squared length |h_up − h_low|² instead. The printed form agrees with the projection
/// only when L = 2 m (L² = 2L); for the 0.7 m bats here it lands at 0.35/1.0 = 35 % of the right
/// parameter, i.e. on another part of the bat. See `seed_printed_ht` and the tests.
pub fn closest_point_on_segment(p: Vec3, a: Vec3, b: Vec3) -> (Vec3, f32) {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 <= f32::EPSILON {
        return (a, 0.0);
    }
    let t = ((p - a).dot(ab) / len2).clamp(0.0, 1.0);
    (a + ab * t, t)
}

/// The seed's printed ht: played only by the built-in `heuristic-as-printed`
/// ([`crate::heuristic::HClose::AsPrinted`]); `heuristic` plays the projection.
pub fn seed_printed_ht(tar: Vec3, h_low: Vec3, h_up: Vec3, bat_length_m: f32) -> f32 {
    ((tar - h_low).dot(h_up - h_low) / (2.0 * bat_length_m)).clamp(0.0, 1.0)
}

/// A bat's axis from grip to tip, normalised (zero when the ends coincide).
pub fn axis(bat: &BatEnds) -> Vec3 {
    (bat.tip - bat.grip).normalize_or_zero()
}

/// The shortest rotation taking direction `from` to direction `to`, as a rotation vector
/// (axis × angle, radians). Both must be unit vectors.
pub fn rotation_vector_between(from: Vec3, to: Vec3) -> Vec3 {
    Rot3::from_rotation_arc(from, to).to_scaled_axis()
}

/// Any unit vector perpendicular to `v` (which must be non-zero), chosen stably.
pub fn any_perpendicular(v: Vec3) -> Vec3 {
    v.any_orthonormal_vector()
}
