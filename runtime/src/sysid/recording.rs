//! The recording format of system identification: one CSV row per 10 ms control step.
//!
//! A row holds the step's start time, the command sent for the step (the desired bat pose
//! handed to the controller, and the speed scale in force) and what was measured at the step's
//! start (the joint angles and velocities, the bat's pose). The real arm's side writes it from
//! any [`ArmHardware`] through [`RecordingWriter`], and so does the simulated arm, so that a lab
//! records the real PR2 with the same command it uses in simulation. An excitation file is the
//! same table with only the command columns.
//!
//! Columns (SI units, REP-103 world frame, joints in the URDF's order, quaternions w-first):
//! `time_s`, `speed_scale`, `command_{x,y,z}_m`, `command_q{w,x,y,z}`, `q{0..6}_rad`,
//! `qd{0..6}_radps`, `bat_{x,y,z}_m`, `bat_q{w,x,y,z}`. Times rise by the control step
//! ([`STEP_S`], ± [`STEP_TOLERANCE_S`]); quaternions are unit (± [`QUATERNION_TOLERANCE`]);
//! every cell is a finite number. Anything else is an error naming the file, line and column.

use std::io::Write;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::controller::DefenderArm;
use crate::offline::table::{Row, Table, TableError};
use crate::robot::{ArmHardware, JointState, ARM_DOF};

/// The control step a recording's rows are apart, s: one game tick.
pub const STEP_S: f64 = 0.01;
/// How far a step may be from [`STEP_S`], s (a real recorder's jitter).
pub const STEP_TOLERANCE_S: f64 = 0.002;
/// How far a quaternion's norm may be from 1.
pub const QUATERNION_TOLERANCE: f64 = 1e-3;

/// The command columns.
pub const COMMAND_COLUMNS: [&str; 9] =
    ["time_s", "speed_scale", "command_x_m", "command_y_m", "command_z_m", "command_qw", "command_qx", "command_qy", "command_qz"];
/// The joint-angle columns.
pub const POSITION_COLUMNS: [&str; ARM_DOF] = ["q0_rad", "q1_rad", "q2_rad", "q3_rad", "q4_rad", "q5_rad", "q6_rad"];
/// The joint-velocity columns.
pub const VELOCITY_COLUMNS: [&str; ARM_DOF] = ["qd0_radps", "qd1_radps", "qd2_radps", "qd3_radps", "qd4_radps", "qd5_radps", "qd6_radps"];
/// The measured bat-pose columns.
pub const BAT_COLUMNS: [&str; 7] = ["bat_x_m", "bat_y_m", "bat_z_m", "bat_qw", "bat_qx", "bat_qy", "bat_qz"];

/// One step's command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The step's start, s from the recording's start.
    pub time_s: f64,
    /// The arm's speed scale for the step (1: full speed).
    pub speed_scale: f64,
    /// The desired bat pose.
    pub pose: Isometry3<f64>,
}

/// One step: its command and the measurements at its start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The command.
    pub command: Command,
    /// The measured joints.
    pub joints: JointState,
    /// The measured bat pose.
    pub bat: Isometry3<f64>,
}

/// A recording read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Where it was read from (names it in reports).
    pub path: PathBuf,
    /// Its rows.
    pub samples: Vec<Sample>,
}

fn header(with_measurements: bool) -> Vec<&'static str> {
    let mut h: Vec<&'static str> = COMMAND_COLUMNS.to_vec();
    if with_measurements {
        h.extend(POSITION_COLUMNS);
        h.extend(VELOCITY_COLUMNS);
        h.extend(BAT_COLUMNS);
    }
    h
}

fn pose_cells(p: &Isometry3<f64>) -> [f64; 7] {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    [t.x, t.y, t.z, q.w, q.i, q.j, q.k]
}

fn cells(values: impl IntoIterator<Item = f64>) -> String {
    // `{:?}` prints the shortest text that parses back to the same f64.
    values.into_iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(",")
}

/// Write an excitation (commands only).
pub fn write_commands(path: &Path, commands: &[Command]) -> Result<(), String> {
    let mut text = header(false).join(",") + "\n";
    for c in commands {
        text += &cells([c.time_s, c.speed_scale].into_iter().chain(pose_cells(&c.pose)));
        text.push('\n');
    }
    std::fs::write(path, text).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// Writes a recording row by row as an arm is driven.
pub struct RecordingWriter {
    path: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
}

impl RecordingWriter {
    /// A new recording at `path` (refused if it exists: a recording is never overwritten).
    pub fn create(path: &Path) -> Result<Self, String> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| format!("{}: cannot create: {e}", path.display()))?;
        let mut w = Self { path: path.to_owned(), out: std::io::BufWriter::new(file) };
        w.line(&(header(true).join(",") + "\n"))?;
        Ok(w)
    }

    fn line(&mut self, text: &str) -> Result<(), String> {
        self.out.write_all(text.as_bytes()).map_err(|e| format!("{}: cannot write: {e}", self.path.display()))
    }

    /// Write one sample.
    pub fn write(&mut self, s: &Sample) -> Result<(), String> {
        let c = &s.command;
        let row = cells(
            [c.time_s, c.speed_scale]
                .into_iter()
                .chain(pose_cells(&c.pose))
                .chain(s.joints.position_rad)
                .chain(s.joints.velocity_radps)
                .chain(pose_cells(&s.bat)),
        ) + "\n";
        self.line(&row)
    }

    /// Flush and sync the file.
    pub fn finish(mut self) -> Result<(), String> {
        self.out.flush().map_err(|e| format!("{}: cannot write: {e}", self.path.display()))?;
        self.out.get_ref().sync_all().map_err(|e| format!("{}: cannot sync: {e}", self.path.display()))
    }
}

/// What the arm measures now, as a recording has it: the joints, and the bat's pose from them
/// (forward kinematics of the measured joints, as on the real arm).
pub fn measure<H: ArmHardware>(arm: &DefenderArm<H>) -> (JointState, Isometry3<f64>) {
    let joints = arm.joint_state();
    let bat = arm.model().kinematics(&joints.position_rad).bat_pose;
    (joints, bat)
}

fn err(e: TableError) -> String {
    e.to_string()
}

fn read_pose(row: &Row<'_>, idx: &[usize], names: &[&str]) -> Result<Isometry3<f64>, String> {
    let mut v = [0.0; 7];
    for k in 0..7 {
        v[k] = row.number(idx[k], names[k]).map_err(err)?;
    }
    let q = Quaternion::new(v[3], v[4], v[5], v[6]);
    let norm = q.norm();
    if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
        return Err(row.bad(names[3], format!("the quaternion ({}, {}, {}, {}) has norm {norm}, not 1", v[3], v[4], v[5], v[6])).to_string());
    }
    // A quaternion that is unit to rounding is taken as written, not normalised again: the
    // controller's reference (ruckig's profile choice) can amplify a last-bit change of a
    // command into a different trajectory, and a recording's commands must replay as sent.
    let rotation = if (norm - 1.0).abs() <= 4.0 * f64::EPSILON { UnitQuaternion::new_unchecked(q) } else { UnitQuaternion::from_quaternion(q) };
    Ok(Isometry3::from_parts(Translation3::from(Vector3::new(v[0], v[1], v[2])), rotation))
}

/// Checks the time and speed-scale cells of consecutive rows.
struct Clock {
    last: Option<f64>,
}

impl Clock {
    fn check(&mut self, row: &Row<'_>, time_s: f64, speed_scale: f64) -> Result<(), String> {
        if let Some(last) = self.last {
            let step = time_s - last;
            if (step - STEP_S).abs() > STEP_TOLERANCE_S {
                return Err(row.bad("time_s", format!("{time_s} s is {step} s after the row before; rows must be {STEP_S} ± {STEP_TOLERANCE_S} s apart")).to_string());
            }
        } else if time_s.abs() > STEP_TOLERANCE_S {
            return Err(row.bad("time_s", format!("the first row's time is {time_s} s; a recording starts at 0")).to_string());
        }
        if !(speed_scale > 0.0 && speed_scale <= 1.0) {
            return Err(row.bad("speed_scale", format!("{speed_scale} is not in (0, 1]")).to_string());
        }
        self.last = Some(time_s);
        Ok(())
    }
}

fn read_command(row: &Row<'_>, idx: &[usize], clock: &mut Clock) -> Result<Command, String> {
    let time_s = row.number(idx[0], COMMAND_COLUMNS[0]).map_err(err)?;
    let speed_scale = row.number(idx[1], COMMAND_COLUMNS[1]).map_err(err)?;
    clock.check(row, time_s, speed_scale)?;
    let pose = read_pose(row, &idx[2..9], &COMMAND_COLUMNS[2..9])?;
    Ok(Command { time_s, speed_scale, pose })
}

/// Read an excitation's (or a recording's) commands.
pub fn read_commands(path: &Path) -> Result<Vec<Command>, String> {
    let mut table = Table::open(path).map_err(err)?;
    let idx = table.columns(COMMAND_COLUMNS).map_err(err)?;
    let mut clock = Clock { last: None };
    let mut out = Vec::new();
    while let Some(row) = table.next_row().map_err(err)? {
        out.push(read_command(&row, &idx, &mut clock)?);
    }
    if out.len() < 2 {
        return Err(format!("{}: {} rows; a command sequence needs at least 2", path.display(), out.len()));
    }
    Ok(out)
}

/// Read a recording.
pub fn read_recording(path: &Path) -> Result<Recording, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    read_recording_from(std::io::BufReader::new(file), path)
}

/// Read a recording from `input`; `path` names it in errors.
pub fn read_recording_from(input: impl std::io::Read, path: &Path) -> Result<Recording, String> {
    let mut table = Table::from_reader(input, path).map_err(err)?;
    let cmd = table.columns(COMMAND_COLUMNS).map_err(err)?;
    let q = table.columns(POSITION_COLUMNS).map_err(err)?;
    let qd = table.columns(VELOCITY_COLUMNS).map_err(err)?;
    let bat = table.columns(BAT_COLUMNS).map_err(err)?;
    let mut clock = Clock { last: None };
    let mut samples = Vec::new();
    while let Some(row) = table.next_row().map_err(err)? {
        let command = read_command(&row, &cmd, &mut clock)?;
        let mut joints = JointState::default();
        for k in 0..ARM_DOF {
            joints.position_rad[k] = row.number(q[k], POSITION_COLUMNS[k]).map_err(err)?;
            joints.velocity_radps[k] = row.number(qd[k], VELOCITY_COLUMNS[k]).map_err(err)?;
        }
        let bat = read_pose(&row, &bat, &BAT_COLUMNS)?;
        samples.push(Sample { command, joints, bat });
    }
    if samples.len() < 2 {
        return Err(format!("{}: {} rows; a recording needs at least 2", path.display(), samples.len()));
    }
    Ok(Recording { path: path.to_owned(), samples })
}

/// The recordings (`*.csv`) of a folder, in name order.
pub fn read_folder(dir: &Path) -> Result<Vec<Recording>, String> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: cannot read: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err(format!("{}: no recordings (*.csv) in it", dir.display()));
    }
    paths.iter().map(|p| read_recording(p)).collect()
}
