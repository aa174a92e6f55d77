//! The person's repertoire: the scripted styles as tactics, the entry sides of the target, and
//! what the person has learned of each (a value per tactic and per side, in points per second).

use fencing_game::Vec3;
use serde::{Deserialize, Serialize};

/// How many tactics.
pub const TACTICS: usize = 6;
/// How many entry sides of the target: its near face and eight around it.
pub const SIDES: usize = 9;

/// A tactic: how the person goes about one attack.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tactic {
    /// A deep thrust into the opening, held while it stays open.
    Stab,
    /// A sweep through the target from the opening to the far side, not held.
    Slash,
    /// A fake close to one side, then a strike into the opening it makes.
    Feint,
    /// A shallow strike into the side farthest from the robot's bat, held briefly.
    Evasive,
    /// Hover close to the target and let a robot that parks in it pay (the linger rule); strike
    /// only into a clear opening.
    Wait,
    /// Lure then strike: wait beside one side of the target until the robot's bat comes over to
    /// it (a defender that puts its bat between the target and the person's bat follows the
    /// bait, and a slow one — the seed's reference is limited to 0.4 m/s — takes a while to come
    /// back), then strike from the far side and stay in until the robot's bat closes in.
    Lure,
}

/// The shape of a tactic (ours, all of it: the scripted styles of `player.rs` in numbers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// How deep the aim lies: the tip's distance from the believed centre as a fraction of the
    /// radius (0 the centre, 1 the surface).
    pub aim_radius_fraction: f32,
    /// Gap between the tip and the believed surface while hovering, metres.
    pub hover_gap_m: f32,
    /// Longest wait for an opening before striking anyway, seconds (scaled by 1.5 − aggression;
    /// infinite: never forced).
    pub patience_s: f32,
    /// Sweep through instead of holding.
    pub sweep: bool,
    /// Fake before striking.
    pub fake: bool,
}

impl Tactic {
    /// Every tactic, in the order of the value arrays.
    pub const ALL: [Tactic; TACTICS] = [Tactic::Stab, Tactic::Slash, Tactic::Feint, Tactic::Evasive, Tactic::Wait, Tactic::Lure];

    /// Its index in [`Tactic::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Tactic::Stab => "stab",
            Tactic::Slash => "slash",
            Tactic::Feint => "feint",
            Tactic::Evasive => "evasive",
            Tactic::Wait => "wait",
            Tactic::Lure => "lure",
        }
    }

    /// Its shape.
    pub fn style(self) -> Style {
        let s = |aim_radius_fraction, hover_gap_m, patience_s, sweep, fake| Style { aim_radius_fraction, hover_gap_m, patience_s, sweep, fake };
        match self {
            Tactic::Stab => s(0.35, 0.10, 0.8, false, false),
            Tactic::Slash => s(0.5, 0.10, 0.8, true, false),
            Tactic::Feint => s(0.45, 0.06, 0.4, false, true),
            Tactic::Evasive => s(0.65, 0.12, 1.2, false, false),
            Tactic::Wait => s(0.6, 0.04, f32::INFINITY, false, false),
            Tactic::Lure => s(0.45, 0.04, 1.0, false, false),
        }
    }
}

/// The unit direction, from the target centre, of entry side `j`: side 0 is the near face
/// (toward the person, `toward_person`), sides 1–8 lie 60° from it, every 45° around.
pub fn side_direction(j: usize, toward_person: Vec3) -> Vec3 {
    if j == 0 {
        return toward_person;
    }
    let lateral = Vec3::Z.cross(toward_person).normalize_or(Vec3::Y);
    let phi = (j - 1) as f32 * std::f32::consts::FRAC_PI_4;
    (toward_person * 0.5 + (lateral * phi.cos() + Vec3::Z * phi.sin()) * 0.866_025_4).normalize()
}

/// The side across the target from side `j` (the near face is its own opposite).
pub fn opposite_side(j: usize) -> usize {
    if j == 0 {
        0
    } else {
        1 + (j - 1 + 4) % 8
    }
}

/// What the person has learned of its tactics and the target's sides: a running value of each
/// (points per second of the attacks that used it), moved by the learning rate toward each new
/// outcome (a delta rule: Rescorla & Wagner 1972; Sutton & Barto 2018, ch. 2, the
/// constant-step-size average).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TacticValues {
    /// Value per tactic, points per second, in [`Tactic::ALL`] order.
    pub tactic: [f32; TACTICS],
    /// Attacks made with each tactic.
    pub tactic_uses: [u32; TACTICS],
    /// Value per entry side, points per second.
    pub side: [f32; SIDES],
    /// Attacks made on each side.
    pub side_uses: [u32; SIDES],
}

impl TacticValues {
    /// Fresh values: the person's taste for each tactic, nothing known of the sides.
    pub fn new(prior: [f32; TACTICS]) -> Self {
        Self { tactic: prior, tactic_uses: [0; TACTICS], side: [0.0; SIDES], side_uses: [0; SIDES] }
    }

    /// Learn from one attack's outcome.
    pub fn update(&mut self, tactic: Tactic, side: Option<usize>, points_per_s: f32, rate: f32) {
        // The step is the learning rate, or 1/n while fewer than 1/rate attacks have been made
        // with it (a sample mean at first): one lucky or unlucky early turn would otherwise fix
        // the person on a tactic or off it for the session.
        let k = tactic.index();
        self.tactic_uses[k] += 1;
        self.tactic[k] += rate.max(1.0 / self.tactic_uses[k] as f32) * (points_per_s - self.tactic[k]);
        if let Some(j) = side.filter(|&j| j < SIDES) {
            self.side_uses[j] += 1;
            self.side[j] += rate.max(1.0 / self.side_uses[j] as f32) * (points_per_s - self.side[j]);
        }
    }

    /// The best-valued tactic (the first on a tie).
    pub fn best(&self) -> Tactic {
        let mut best = 0;
        for k in 1..TACTICS {
            if self.tactic[k] > self.tactic[best] {
                best = k;
            }
        }
        Tactic::ALL[best]
    }
}
