//! Building a simulated game from names and a seed, as `fencing simulate`, the benchmarks and
//! the study's synthetic sessions do.
//!
//! One game seed fans out into independent seeds for everything random in the game (the
//! defender, the attacker, the tracker), so that changing one part's randomness never shifts
//! another's, and every seed is recorded through the game seed.

use fencing_game::{Arena, Rules};
use fencing_policies::{Library, LibraryError, Policy, Role};
use fencing_tracking::{BatFilter, BatFilterConfig, SimulatedTracker, SimulatedTrackerConfig, TrackerMount};
use glamx::{DPose3, DVec3};

use super::attacker_arm::AttackerArm;
use super::game::{Game, PacingPolicy};
use super::person::{PersonSide, SimulatedPerson};
use crate::controller::{arm::home_joint_angles, ArmConfig, ArmError, ArmParams, DefenderArm, SafetyLimits};
use crate::robot::{ArmHardware, ArmModel, ContactModel, PlantKind, SimArm};

/// Where a simulated game's clock starts, ns: 1 s, so that the tracker's first samples and
/// their 20 ms latency never reach back before zero.
pub const SIMULATION_START_NS: u64 = 1_000_000_000;

/// Everything about a simulated game except the policies and the seed.
#[derive(Debug, Clone, Copy)]
pub struct SimulationSettings {
    /// The arena.
    pub arena: Arena,
    /// The rules.
    pub rules: Rules,
    /// Late ticks and pauses.
    pub pacing: PacingPolicy,
    /// The simulated tracker (its seed and start are set per game).
    pub tracker: SimulatedTrackerConfig,
    /// The Kalman filter.
    pub filter: BatFilterConfig,
    /// The arm's speed scale: 1 for play, below 1 for the study's slowed practice games.
    pub speed_scale: f64,
    /// Which plant simulates the arm.
    pub plant: PlantKind,
    /// The bats' physical contact in the plant ([`ContactModel::NONE`]: they pass through each
    /// other, as before the plant modelled it; the rules score touches either way).
    pub bat_contact: ContactModel,
    /// The arm's identified parameters (`fencing sysid fit`); `None`: the runtime's defaults.
    pub arm: Option<ArmParams>,
    /// What the synthetic attacker moves: its bat alone (every synthetic player, and the person
    /// model) or an arm of its own like the robot's (the seed's section 5.6).
    pub attacker_body: AttackerBody,
}

/// What a synthetic attacker's action moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum AttackerBody {
    /// The bat itself, kinematically, at the attacker's action scale (a person's hand: the
    /// synthetic players and the person model bound their own motion).
    #[default]
    Bat,
    /// The robot's arm mirrored across the target, under the robot's controller, limits and
    /// plant, at the robot's action scale ([`super::attacker_arm`]): two arms of identical
    /// capabilities, as the seed's section 5.6 has them.
    Arm,
}

impl AttackerBody {
    /// Its name on the command line and in records.
    pub fn name(self) -> &'static str {
        match self {
            AttackerBody::Bat => "bat",
            AttackerBody::Arm => "arm",
        }
    }
}

impl SimulationSettings {
    /// The defaults for `arena` and `rules`: the arena's person's bat on the tracker's mount.
    pub fn new(arena: Arena, rules: Rules) -> Self {
        let mount = TrackerMount::from_bat_config(&arena.attacker_bat, DPose3::from_parts(DVec3::new(0.04, 0.0, -0.25), glamx::DQuat::IDENTITY));
        let tracker = SimulatedTrackerConfig { mount, ..SimulatedTrackerConfig::default() };
        let filter = BatFilterConfig { mount, ..BatFilterConfig::default() };
        Self { arena, rules, pacing: PacingPolicy::default(), tracker, filter, speed_scale: 1.0, plant: PlantKind::default(), bat_contact: ContactModel::FOAM_BATS, arm: None, attacker_body: AttackerBody::Bat }
    }
}

/// Why a game could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// A policy name or file.
    #[error(transparent)]
    Library(#[from] LibraryError),
    /// The arm.
    #[error(transparent)]
    Arm(#[from] ArmError),
    /// The tracker's configuration.
    #[error("simulated tracker: {0}")]
    Tracker(String),
    /// A file the run writes could not be written.
    #[error("cannot write {0}")]
    Output(String),
}

/// splitmix64: a well-mixed, documented way to derive independent seeds from one.
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed.wrapping_add(stream.wrapping_mul(0x9e37_79b9_7f4a_7c15)).wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed streams of a game.
pub mod streams {
    /// The defender policy's.
    pub const DEFENDER: u64 = 1;
    /// The attacker policy's.
    pub const ATTACKER: u64 = 2;
    /// The simulated tracker's.
    pub const TRACKER: u64 = 3;
}

/// The two policies of a simulated game, from the library.
pub fn policies(library: &Library, settings: &SimulationSettings, defender: &str, attacker: &str) -> Result<(Box<dyn Policy>, Box<dyn Policy>), SetupError> {
    let tick_s = settings.rules.tick_s as f32;
    Ok((
        library.instantiate(defender, Role::Defender, &settings.arena, tick_s)?,
        library.instantiate(attacker, Role::Attacker, &settings.arena, tick_s)?,
    ))
}

/// A simulated game of `defender` against `attacker` (both reset here with seeds derived from
/// `seed`), with a fresh arm at its home pose.
pub fn simulated_game(settings: &SimulationSettings, defender: Box<dyn Policy>, attacker: Box<dyn Policy>, seed: u64) -> Result<Game, SetupError> {
    simulated_game_on(settings, defender, attacker, seed, |sim| sim)
}

/// The same, with the simulated arm wrapped by `plant` (the allocation count and the
/// benchmarks wrap it).
pub fn simulated_game_on<H: ArmHardware>(
    settings: &SimulationSettings,
    mut defender: Box<dyn Policy>,
    mut attacker: Box<dyn Policy>,
    seed: u64,
    plant: impl FnOnce(SimArm) -> H,
) -> Result<Game<H>, SetupError> {
    defender.reset(derive_seed(seed, streams::DEFENDER));
    attacker.reset(derive_seed(seed, streams::ATTACKER));
    let tracker_config = SimulatedTrackerConfig { seed: derive_seed(seed, streams::TRACKER), start_time_ns: SIMULATION_START_NS, ..settings.tracker };
    let tracker = SimulatedTracker::new(tracker_config).map_err(|e| SetupError::Tracker(e.to_string()))?;
    let filter = BatFilter::new(settings.filter);
    let mut person = SimulatedPerson::new(attacker, &settings.arena, tracker, filter, SIMULATION_START_NS, settings.rules.tick_s);
    if settings.attacker_body == AttackerBody::Arm {
        let mut arm = simulated_arm(settings)?;
        arm.set_speed_scale(settings.speed_scale);
        let arm = AttackerArm::new(&settings.arena, arm)?;
        person = person.with_arm(arm, SIMULATION_START_NS);
    }
    let (sim, model, limits, config) = simulated_arm_parts(settings)?;
    let mut arm = DefenderArm::new(plant(sim), model, limits, config);
    arm.set_speed_scale(settings.speed_scale);
    Ok(Game::new(settings.arena, settings.rules, settings.pacing, arm, defender, PersonSide::Simulated(Box::new(person)), seed))
}

/// The simulated arm of `settings` at its home pose: its plant, with the identified
/// parameters when the settings have them, and the controller's gains from them.
pub fn simulated_arm(settings: &SimulationSettings) -> Result<DefenderArm, ArmError> {
    let (sim, model, limits, config) = simulated_arm_parts(settings)?;
    Ok(DefenderArm::new(sim, model, limits, config))
}

fn simulated_arm_parts(settings: &SimulationSettings) -> Result<(SimArm, ArmModel, SafetyLimits, ArmConfig), ArmError> {
    let mut config = ArmConfig::default();
    if let Some(p) = &settings.arm {
        config.gains = p.gains();
    }
    let model = ArmModel::from_arena(&settings.arena).map_err(ArmError::from)?;
    let q = home_joint_angles(&model, &settings.arena, &config)?;
    let mut sim = match &settings.arm {
        Some(p) => SimArm::with_params(settings.plant, &settings.arena, p.plant_params(), &q),
        None => SimArm::new(settings.plant, &settings.arena, &q),
    }
    .map_err(ArmError::from)?;
    sim.set_contact_model(settings.bat_contact);
    let limits = SafetyLimits::for_arena(&settings.arena, &model);
    Ok((sim, model, limits, config))
}
