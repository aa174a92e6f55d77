//! `fencing sysid`: system identification of the arm and its controller (seed 4.3.4).

use std::path::{Path, PathBuf};

use fencing_runtime::config;
use fencing_runtime::controller::{ArmConfig, DefenderArm, SafetyLimits};
use fencing_runtime::robot::{MujocoArm, PlantKind, SimArm};
use fencing_runtime::sysid::excitation::home_pose;
use fencing_runtime::sysid::fit::{replay, FitProgress, ParameterGroup};
use fencing_runtime::sysid::{self, plot, ArmParams, ExcitationConfig, FitConfig, MeasurementNoise, RecordingWriter};

// The arguments of `fencing sysid`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Write an excitation: a command sequence (sums of sines and steps of the bat pose around
    /// home, inside every bound, slowed) to record on an arm.
    Excite(ExciteArgs),
    /// Play a command sequence through the controller on the simulated arm and write the
    /// recording (what a lab does on the real arm with the same sequence).
    Record(RecordArgs),
    /// Fit the plant's parameters and the controller's gains to recordings (CMA-ES; resumes
    /// an interrupted fit in the same --work folder).
    Fit(FitArgs),
    /// Write the runtime's default arm parameters as a parameter file (a start to edit).
    Defaults(DefaultsArgs),
}

#[derive(clap::Args)]
struct ExciteArgs {
    /// The excitation file to write (CSV).
    #[arg(long)]
    out: PathBuf,
    /// Its seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Its length, s.
    #[arg(long, default_value_t = 10.0)]
    duration_s: f64,
    /// The speed scale it is played at (default: the practice games' 0.5).
    #[arg(long)]
    speed_scale: Option<f64>,
    /// Arena TOML (default: the built-in arena).
    #[arg(long)]
    arena: Option<PathBuf>,
}

#[derive(clap::Args)]
struct RecordArgs {
    /// The command sequence (an excitation, or a recording whose commands to play again).
    #[arg(long)]
    commands: PathBuf,
    /// The recording to write (refused if it exists).
    #[arg(long)]
    out: PathBuf,
    /// The arm's parameters: the plant's (or MuJoCo's) and the controller's gains (default: the
    /// runtime's defaults).
    #[arg(long)]
    arm_params: Option<PathBuf>,
    /// Which arm: `sim` (the runtime's plant, --plant) or `mujoco` (the same URDF in MuJoCo, in
    /// a Python process: runtime/scripts/mujoco_arm_server.py).
    #[arg(long, default_value = "sim")]
    hardware: String,
    /// The Python with the `mujoco` package, for --hardware mujoco.
    #[arg(long, default_value = ".venv/bin/python")]
    python: PathBuf,
    /// The plant that simulates the arm (--hardware sim).
    #[arg(long, value_enum, default_value_t = PlantKind::Chain)]
    plant: PlantKind,
    /// Measurement noise on each joint angle, rad (standard deviation).
    #[arg(long, default_value_t = 0.0)]
    noise_joint_rad: f64,
    /// Measurement noise on each joint velocity, rad/s.
    #[arg(long, default_value_t = 0.0)]
    noise_joint_velocity_radps: f64,
    /// Measurement noise on each coordinate of the bat's position, m.
    #[arg(long, default_value_t = 0.0)]
    noise_bat_m: f64,
    /// Measurement noise on the bat's orientation, rad.
    #[arg(long, default_value_t = 0.0)]
    noise_bat_rad: f64,
    /// The noise's seed.
    #[arg(long, default_value_t = 1)]
    noise_seed: u64,
    /// Arena TOML (default: the built-in arena).
    #[arg(long)]
    arena: Option<PathBuf>,
}

#[derive(clap::Args)]
struct FitArgs {
    /// The folder of recordings to fit (*.csv).
    #[arg(long)]
    recordings: PathBuf,
    /// A folder of held-out recordings, scored before and after but not fitted.
    #[arg(long)]
    held_out: Option<PathBuf>,
    /// The fitted parameter file to write.
    #[arg(long)]
    out: PathBuf,
    /// The fit's folder: its record (config.json, evaluations.jsonl), the report (fit.json) and
    /// the figures (trajectory-*.svg). Default: the --out file's name with `.fit`. A rerun in
    /// the same folder resumes.
    #[arg(long)]
    work: Option<PathBuf>,
    /// Start from (and bound around) this parameter file (default: the runtime's defaults).
    #[arg(long)]
    start: Option<PathBuf>,
    /// The parameters the recordings were made with, when known (a synthetic check): the
    /// report then gives each fitted value's error against it.
    #[arg(long)]
    truth: Option<PathBuf>,
    /// CMA-ES's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// `full` (150 generations of 16, one IPOP restart of 32) or `smoke` (3 generations of 6: what
    /// CI runs).
    #[arg(long, default_value = "full")]
    preset: String,
    /// Generations per restart (default: the preset's).
    #[arg(long)]
    generations: Option<u32>,
    /// Restarts (default: the preset's).
    #[arg(long)]
    restarts: Option<u32>,
    /// The plant the fit simulates.
    #[arg(long, value_enum, default_value_t = PlantKind::Chain)]
    plant: PlantKind,
    /// The groups of parameters to fit, comma-separated (damping, armature, friction,
    /// counterbalance, gains); the others stay at --start's. Default: all.
    #[arg(long = "fit", value_enum, value_delimiter = ',')]
    free: Vec<ParameterGroup>,
    /// Arena TOML (default: the built-in arena).
    #[arg(long)]
    arena: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct DefaultsArgs {
    /// The parameter file to write.
    #[arg(long)]
    out: PathBuf,
    /// Arena TOML (default: the built-in arena).
    #[arg(long)]
    arena: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<(), String> {
    match args.command {
        Command::Excite(a) => excite(a),
        Command::Record(a) => record(a),
        Command::Fit(a) => fit(a),
        Command::Defaults(a) => defaults(a),
    }
}

fn arena(path: Option<&Path>) -> Result<fencing_game::Arena, String> {
    config::load_arena(path).map_err(|e| e.to_string())
}

/// The parameters of `path`, or the runtime's defaults.
pub fn arm_params(path: Option<&Path>, arena: &fencing_game::Arena) -> Result<ArmParams, String> {
    match path {
        Some(p) => ArmParams::load(p),
        None => ArmParams::defaults(arena).map_err(|e| e.to_string()),
    }
}

fn excite(a: ExciteArgs) -> Result<(), String> {
    let arena = arena(a.arena.as_deref())?;
    let mut config = ExcitationConfig { seed: a.seed, duration_s: a.duration_s, ..ExcitationConfig::default() };
    if let Some(s) = a.speed_scale {
        config.speed_scale = s;
    }
    let commands = sysid::excitation(&arena, &config)?;
    sysid::recording::write_commands(&a.out, &commands)?;
    println!("wrote {} ({} steps, {:.2} s, speed scale {}, seed {})", a.out.display(), commands.len(), a.duration_s, config.speed_scale, a.seed);
    Ok(())
}

fn record(a: RecordArgs) -> Result<(), String> {
    let arena = arena(a.arena.as_deref())?;
    let params = arm_params(a.arm_params.as_deref(), &arena)?;
    let commands = sysid::read_commands(&a.commands)?;
    let noise = MeasurementNoise { joint_rad: a.noise_joint_rad, joint_velocity_radps: a.noise_joint_velocity_radps, bat_position_m: a.noise_bat_m, bat_rotation_rad: a.noise_bat_rad };
    for (name, v) in [("--noise-joint-rad", noise.joint_rad), ("--noise-joint-velocity-radps", noise.joint_velocity_radps), ("--noise-bat-m", noise.bat_position_m), ("--noise-bat-rad", noise.bat_rotation_rad)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("{name} {v}: must be a finite standard deviation (≥ 0)"));
        }
    }
    // The arm starts at home, at rest, as the runtime starts it.
    let (model, q, _) = home_pose(&arena)?;
    let limits = SafetyLimits::for_arena(&arena, &model);
    let config = ArmConfig { gains: params.gains(), ..ArmConfig::default() };
    // The arm first, the file after: an arm that cannot start leaves no empty recording behind.
    let (played, on, writer) = match a.hardware.as_str() {
        "sim" => {
            let sim = SimArm::with_params(a.plant, &arena, params.plant_params(), &q).map_err(|e| e.to_string())?;
            let mut arm = DefenderArm::new(sim, model, limits, config);
            let mut writer = RecordingWriter::create(&a.out)?;
            (sysid::play(&mut arm, &commands, &noise, a.noise_seed, &mut writer), format!("the {} plant", a.plant.name()), writer)
        }
        "mujoco" => {
            let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/mujoco_arm_server.py");
            let hw = MujocoArm::spawn(&a.python, &script, &params.plant_params(), &q)?;
            let mut arm = DefenderArm::new(hw, model, limits, config);
            let mut writer = RecordingWriter::create(&a.out)?;
            (sysid::play(&mut arm, &commands, &noise, a.noise_seed, &mut writer), "MuJoCo".to_owned(), writer)
        }
        other => return Err(format!("--hardware {other}: must be sim or mujoco")),
    };
    writer.finish()?;
    let report = played?;
    println!(
        "wrote {} ({} steps on {on}; {} ticks with a safety layer acting; tip speed at most {:.2} m/s)",
        a.out.display(),
        report.steps,
        report.intervened_ticks,
        report.max_tip_speed_mps
    );
    Ok(())
}

fn defaults(a: DefaultsArgs) -> Result<(), String> {
    let arena = arena(a.arena.as_deref())?;
    let text = ArmParams::defaults(&arena).map_err(|e| e.to_string())?.to_toml("The runtime's default arm parameters (`fencing sysid defaults`).")?;
    std::fs::write(&a.out, text).map_err(|e| format!("{}: cannot write: {e}", a.out.display()))?;
    println!("wrote {}", a.out.display());
    Ok(())
}

fn fit(a: FitArgs) -> Result<(), String> {
    let arena = arena(a.arena.as_deref())?;
    let start = arm_params(a.start.as_deref(), &arena)?;
    let truth = a.truth.as_deref().map(ArmParams::load).transpose()?;
    let recordings = sysid::read_folder(&a.recordings)?;
    let held_out = match &a.held_out {
        Some(dir) => sysid::read_folder(dir)?,
        None => Vec::new(),
    };
    let mut config = match a.preset.as_str() {
        "full" => FitConfig::full(a.seed, start, &recordings),
        "smoke" => FitConfig::smoke(a.seed, start, &recordings),
        other => return Err(format!("--preset {other}: must be full or smoke")),
    };
    config.plant = a.plant;
    if !a.free.is_empty() {
        config.free = a.free.clone();
    }
    if let Some(g) = a.generations {
        config.generations = g;
    }
    if let Some(r) = a.restarts {
        config.restarts = r;
    }
    let work = a.work.clone().unwrap_or_else(|| a.out.with_extension("fit"));
    let report = sysid::fit(&arena, &config, &recordings, &held_out, &work, |p: FitProgress| {
        tracing::info!(target: "fencing", 
            "restart {} generation {:>3}: {} candidates ({} on record), best {:.4} mm², step size {:.4}",
            p.restart, p.generation, p.evaluations, p.resumed, p.best_cost_mm2, p.sigma
        )
    })?;
    let mut json = serde_json::to_value(&report).map_err(|e| e.to_string())?;
    if let Some(truth) = &truth {
        let values = sysid::fit::values_of(&config.start, truth);
        let rows: Vec<serde_json::Value> = report
            .values
            .iter()
            .zip(values)
            .map(|(v, t)| serde_json::json!({"parameter": v.parameter.name, "truth": t, "start": v.start, "fitted": v.fitted, "relative_error": (v.fitted - t) / t.abs().max(1e-9)}))
            .collect();
        json["truth"] = serde_json::Value::Array(rows);
        // The noise floor: what the true parameters themselves score on the same recordings.
        let floor = |set: &[sysid::Recording]| -> Vec<serde_json::Value> {
            set.iter()
                .map(|r| {
                    let e = sysid::fit::recording_error(&arena, config.plant, truth, r);
                    serde_json::json!({"recording": r.path.file_name().map(|n| n.to_string_lossy().into_owned()), "error": e})
                })
                .collect()
        };
        json["truth_fitted_recordings"] = serde_json::Value::Array(floor(&recordings));
        json["truth_held_out_recordings"] = serde_json::Value::Array(floor(&held_out));
        json["truth_cost_mm2"] = serde_json::json!(sysid::fit::objective(&arena, config.plant, truth, &recordings));
    }
    let text = serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?;
    let report_path = work.join("fit.json");
    std::fs::write(&report_path, text.clone() + "\n").map_err(|e| format!("{}: {e}", report_path.display()))?;
    // Figures: every held-out recording (or, without any, the first fitted one).
    let shown: Vec<&sysid::Recording> = if held_out.is_empty() { recordings.iter().take(1).collect() } else { held_out.iter().collect() };
    let mut figures = Vec::new();
    for r in shown {
        let before = replay(&arena, config.plant, &config.start, r)?;
        let after = replay(&arena, config.plant, &report.fitted, r)?;
        let stem = r.path.file_stem().map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
        let path = work.join(format!("trajectory-{stem}.svg"));
        std::fs::write(&path, plot::trajectories(r, &before, &after)).map_err(|e| format!("{}: {e}", path.display()))?;
        figures.push(path);
    }
    let header = format!(
        "Fitted by `fencing sysid fit --recordings {} --seed {} --preset {}` ({} evaluations; record and report in {}).\nObjective {:.4} mm² at the start, {:.4} mm² fitted.",
        a.recordings.display(),
        a.seed,
        a.preset,
        report.evaluations,
        work.display(),
        report.start_cost_mm2,
        report.best.cost_mm2
    );
    std::fs::write(&a.out, report.fitted.to_toml(&header)?).map_err(|e| format!("{}: cannot write: {e}", a.out.display()))?;
    if a.json {
        println!("{text}");
        return Ok(());
    }
    let line = |what: &str, f: &sysid::fit::RecordingFit| {
        format!(
            "{what} {}: RMS position {:.2} → {:.2} mm, orientation {:.4} → {:.4} rad",
            f.recording,
            f.before.rms_position_m * 1e3,
            f.after.rms_position_m * 1e3,
            f.before.rms_orientation_rad,
            f.after.rms_orientation_rad
        )
    };
    for f in &report.fitted_recordings {
        println!("{}", line("fitted", f));
    }
    for f in &report.held_out_recordings {
        println!("{}", line("held out", f));
    }
    for (what, key) in [("fitted", "truth_fitted_recordings"), ("held out", "truth_held_out_recordings")] {
        for r in json.get(key).and_then(|t| t.as_array()).into_iter().flatten() {
            println!(
                "{what} {}: with the true parameters (the noise floor) RMS position {:.2} mm, orientation {:.4} rad",
                r["recording"].as_str().unwrap_or(""),
                r["error"]["rms_position_m"].as_f64().unwrap_or(f64::NAN) * 1e3,
                r["error"]["rms_orientation_rad"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    if let Some(rows) = json.get("truth").and_then(|t| t.as_array()) {
        for r in rows {
            println!(
                "{:<36} truth {:>10.4}  start {:>10.4}  fitted {:>10.4}  ({:+.1} %)",
                r["parameter"].as_str().unwrap_or(""),
                r["truth"].as_f64().unwrap_or(f64::NAN),
                r["start"].as_f64().unwrap_or(f64::NAN),
                r["fitted"].as_f64().unwrap_or(f64::NAN),
                100.0 * r["relative_error"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    println!("wrote {}, {} and {} figure(s) in {}", a.out.display(), report_path.display(), figures.len(), work.display());
    Ok(())
}
