//! System identification (issue 16): the recording reader refuses broken files by file, line
//! and column; pose commands pass the controller's limits; a short seeded fit on a tiny
//! problem recovers what it can see and resumes from its record; fitted parameters load and
//! change the simulated arm.

use std::path::{Path, PathBuf};

use fencing_game::Arena;
use fencing_runtime::controller::{ArmConfig, ArmMode, DefenderArm, Intervention, LoopHealth, SafetyLimits};
use fencing_runtime::game_loop::setup::{simulated_arm, SimulationSettings};
use fencing_runtime::robot::{PlantKind, SimArm};
use fencing_runtime::sysid::excitation::home_pose;
use fencing_runtime::sysid::fit::{objective, params_at, point_of, recording_error, ParameterGroup};
use fencing_runtime::sysid::{self, ArmParams, ExcitationConfig, FitConfig, MeasurementNoise, RecordingWriter};
use nalgebra::{Isometry3, Translation3, Vector3};

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fencing-sysid-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Record `excitation` on the simulated arm with `params` into `path`.
fn record(path: &Path, excitation: &ExcitationConfig, params: &ArmParams, noise: &MeasurementNoise) {
    let arena = Arena::default();
    let commands = sysid::excitation(&arena, excitation).unwrap();
    let (model, q, _) = home_pose(&arena).unwrap();
    let sim = SimArm::with_params(PlantKind::Chain, &arena, params.plant_params(), &q).unwrap();
    let limits = SafetyLimits::for_arena(&arena, &model);
    let mut arm = DefenderArm::new(sim, model, limits, ArmConfig { gains: params.gains(), ..ArmConfig::default() });
    let mut w = RecordingWriter::create(path).unwrap();
    let report = sysid::play(&mut arm, &commands, noise, 7, &mut w).unwrap();
    w.finish().unwrap();
    assert_eq!(report.steps, commands.len());
    assert_eq!(report.intervened_ticks, 0, "an excitation stays inside every limit, so no safety layer acts");
}

fn short(seed: u64, duration_s: f64) -> ExcitationConfig {
    ExcitationConfig { seed, duration_s, step_every_s: 0.5, ..ExcitationConfig::default() }
}

#[test]
fn the_reader_refuses_broken_recordings_by_file_line_and_column() {
    let dir = temp("reader");
    let good = dir.join("good.csv");
    record(&good, &short(1, 0.2), &ArmParams::defaults(&Arena::default()).unwrap(), &MeasurementNoise::default());
    let text = std::fs::read_to_string(&good).unwrap();
    let rec = sysid::read_recording(&good).unwrap();
    assert_eq!(rec.samples.len(), 20);
    assert_eq!(sysid::read_commands(&good).unwrap().len(), 20, "a recording's commands can be played again");

    let lines: Vec<&str> = text.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    // Replace one cell of data line `line` (1-based file line) and read it back.
    let broken = |name: &str, line: usize, column: &str, value: &str| -> String {
        let mut rows: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        let mut cells: Vec<String> = rows[line - 1].split(',').map(str::to_owned).collect();
        cells[col(column)] = value.to_owned();
        rows[line - 1] = cells.join(",");
        let path = dir.join(name);
        std::fs::write(&path, rows.join("\n") + "\n").unwrap();
        sysid::read_recording(&path).unwrap_err()
    };
    let e = broken("word.csv", 5, "q3_rad", "abc");
    assert!(e.contains("word.csv") && e.contains("line 5") && e.contains("q3_rad") && e.contains("abc"), "{e}");
    let e = broken("nan.csv", 7, "bat_z_m", "NaN");
    assert!(e.contains("line 7") && e.contains("bat_z_m") && e.contains("finite"), "{e}");
    let e = broken("empty.csv", 3, "qd6_radps", "");
    assert!(e.contains("line 3") && e.contains("qd6_radps"), "{e}");
    let e = broken("gap.csv", 9, "time_s", "0.5");
    assert!(e.contains("line 9") && e.contains("time_s") && e.contains("apart"), "{e}");
    let e = broken("start.csv", 2, "time_s", "3.0");
    assert!(e.contains("line 2") && e.contains("time_s") && e.contains("starts at 0"), "{e}");
    let e = broken("quaternion.csv", 4, "command_qw", "0.5");
    assert!(e.contains("line 4") && e.contains("command_qw") && e.contains("norm"), "{e}");
    let e = broken("scale.csv", 6, "speed_scale", "1.5");
    assert!(e.contains("line 6") && e.contains("speed_scale"), "{e}");

    // A missing column, a short row, too few rows.
    let path = dir.join("missing.csv");
    std::fs::write(&path, text.replace("bat_qy", "bat_qq")).unwrap();
    let e = sysid::read_recording(&path).unwrap_err();
    assert!(e.contains("missing.csv") && e.contains("line 1") && e.contains("bat_qy"), "{e}");
    let path = dir.join("short-row.csv");
    let mut rows: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    rows[10] = rows[10].rsplit_once(',').unwrap().0.to_owned();
    std::fs::write(&path, rows.join("\n") + "\n").unwrap();
    let e = sysid::read_recording(&path).unwrap_err();
    assert!(e.contains("short-row.csv") && e.contains("line 11"), "{e}");
    let path = dir.join("one-row.csv");
    std::fs::write(&path, lines[..2].join("\n") + "\n").unwrap();
    let e = sysid::read_recording(&path).unwrap_err();
    assert!(e.contains("one-row.csv") && e.contains("at least 2"), "{e}");
    // A CRLF file is read alike, and its errors name the same lines.
    let path = dir.join("crlf.csv");
    std::fs::write(&path, text.replace('\n', "\r\n")).unwrap();
    assert_eq!(sysid::read_recording(&path).unwrap().samples, rec.samples);
    // Nothing to fit in a folder without recordings.
    let empty = dir.join("none");
    std::fs::create_dir_all(&empty).unwrap();
    assert!(sysid::read_folder(&empty).unwrap_err().contains("no recordings"));
    // A recording is never overwritten.
    assert!(RecordingWriter::create(&good).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn pose_commands_pass_the_watchdog_and_the_pose_limits() {
    let arena = Arena::default();
    let mut arm = DefenderArm::simulated(&arena).unwrap();
    let home = arm.bat_pose();
    // A pose far past the safety line is pulled back behind it.
    let line = arena.safety_line.point_m.x as f64;
    let far = Isometry3::from_parts(Translation3::new(line + 0.5, home.translation.y as f64, home.translation.z as f64), nalgebra::UnitQuaternion::identity());
    let tick = arm.tick_to_pose(Some(&far), LoopHealth::default());
    assert!(tick.interventions.get(Intervention::SafetyLineClamped) > 0 || tick.interventions.get(Intervention::WorkspaceClamped) > 0);
    assert!((arm.desired_bat_pose().translation.x as f64) < line, "the desired pose stays behind the line");
    // Missing commands count toward the watchdog as missing actions do.
    for _ in 0..200 {
        arm.tick_to_pose(None, LoopHealth::default());
    }
    assert!(matches!(arm.mode(), ArmMode::Hold(_)), "commands that stop arriving hold the arm");
    // A non-finite pose is a non-finite command.
    let mut arm = DefenderArm::simulated(&arena).unwrap();
    let nan = Isometry3::from_parts(Translation3::from(Vector3::new(f64::NAN, 0.0, 1.0)), nalgebra::UnitQuaternion::identity());
    let tick = arm.tick_to_pose(Some(&nan), LoopHealth::default());
    assert!(matches!(tick.mode, ArmMode::Hold(_)) && tick.interventions.get(Intervention::ActionNotFinite) == 1);
}

#[test]
fn fitted_parameters_load_and_change_the_simulated_arm() {
    let arena = Arena::default();
    let dir = temp("load");
    let mut p = ArmParams::defaults(&arena).unwrap();
    p.plant.damping_nms_per_rad[0] *= 3.0;
    p.controller.kp_linear_n_per_m *= 0.5;
    let path = dir.join("params.toml");
    std::fs::write(&path, p.to_toml("a test's").unwrap()).unwrap();
    let loaded = ArmParams::load(&path).unwrap();
    assert_eq!(loaded, p);
    let mut settings = SimulationSettings::new(arena, fencing_game::Rules::default());
    settings.arm = Some(loaded);
    let arm = simulated_arm(&settings).unwrap();
    assert_eq!(*arm.hardware().params(), p.plant_params(), "the plant runs on the file's parameters");
    // The gains act: the same recording replays differently with the file's parameters.
    let rec_path = dir.join("r.csv");
    record(&rec_path, &short(2, 1.0), &ArmParams::defaults(&arena).unwrap(), &MeasurementNoise::default());
    let rec = sysid::read_recording(&rec_path).unwrap();
    let own = recording_error(&arena, PlantKind::Chain, &ArmParams::defaults(&arena).unwrap(), &rec);
    let other = recording_error(&arena, PlantKind::Chain, &p, &rec);
    assert!(own.rms_position_m < 1e-9, "a noiseless recording replays exactly on its own parameters: {own:?}");
    assert!(other.rms_position_m > 1e-4, "other parameters move the bat otherwise: {other:?}");
    // A file with a bad value is refused by field.
    std::fs::write(&path, p.to_toml("").unwrap().replace("counterbalance_fraction = 1.0", "counterbalance_fraction = -1.0")).unwrap();
    assert!(ArmParams::load(&path).unwrap_err().contains("plant.counterbalance_fraction"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_short_seeded_fit_on_a_tiny_problem_converges_and_resumes() {
    let arena = Arena::default();
    let dir = temp("fit");
    let defaults = ArmParams::defaults(&arena).unwrap();
    // The truth: the gains the recordings were made with are off the defaults.
    let mut truth = defaults;
    truth.controller.kp_linear_n_per_m *= 1.6;
    truth.controller.kd_linear_ns_per_m *= 0.7;
    let recordings_dir = dir.join("recordings");
    std::fs::create_dir_all(&recordings_dir).unwrap();
    record(&recordings_dir.join("a.csv"), &short(3, 1.0), &truth, &MeasurementNoise::default());
    let recordings = sysid::read_folder(&recordings_dir).unwrap();
    let start_cost = objective(&arena, PlantKind::Chain, &defaults, &recordings);
    let truth_cost = objective(&arena, PlantKind::Chain, &truth, &recordings);
    assert!(truth_cost < 1e-9 && start_cost > 1e-3, "start {start_cost} mm², truth {truth_cost} mm²");

    // Only the gains are free: a four-parameter problem a dozen generations solve.
    let config = FitConfig { generations: 12, restarts: 0, candidates: 8, free: vec![ParameterGroup::Gains], ..FitConfig::smoke(5, defaults, &recordings) };
    let work = dir.join("work");
    let report = sysid::fit(&arena, &config, &recordings, &[], &work, |_| {}).unwrap();
    assert_eq!(report.resumed, 0);
    assert!(report.best.cost_mm2 < 0.2 * start_cost, "the fit cuts the error: {} → {} mm²", start_cost, report.best.cost_mm2);
    let kp = report.fitted.controller.kp_linear_n_per_m;
    let kp_start = defaults.controller.kp_linear_n_per_m;
    let kp_truth = truth.controller.kp_linear_n_per_m;
    assert!((kp - kp_truth).abs() < (kp_start - kp_truth).abs(), "the stiffness moves toward the truth: {kp_start} → {kp} (truth {kp_truth})");
    // Seeded: the same run again gives the same result, all of it read back from the record.
    let again = sysid::fit(&arena, &config, &recordings, &[], &work, |_| {}).unwrap();
    assert_eq!(again.resumed, report.evaluations);
    assert_eq!(again.best.x, report.best.x);
    // Extended in its folder, it plays only the new generations.
    let longer = FitConfig { generations: 14, ..config.clone() };
    let extended = sysid::fit(&arena, &longer, &recordings, &[], &work, |_| {}).unwrap();
    assert_eq!(extended.resumed, report.evaluations);
    assert_eq!(extended.evaluations, report.evaluations + 16);
    // Another configuration in the same folder is refused.
    let other = FitConfig { seed: 6, ..config.clone() };
    assert!(sysid::fit(&arena, &other, &recordings, &[], &work, |_| {}).unwrap_err().contains("another configuration"));
    // The cube's points and the parameters map onto each other.
    let back = params_at(&defaults, &point_of(&defaults, &truth));
    assert!((back.controller.kp_linear_n_per_m - kp_truth).abs() < 1e-6 * kp_truth);
    let _ = std::fs::remove_dir_all(&dir);
}
