//! The arm simulated by MuJoCo in another process, as [`ArmHardware`]: the closest this machine
//! comes to a real robot for system identification — another engine, with parameters the fit
//! does not know, driven by the very controller the runtime runs.
//!
//! The process is `runtime/scripts/mujoco_arm_server.py` (its docstring has the protocol: one
//! request and one reply of little-endian float64s per 1 ms period over its stdin and stdout).
//! A request that fails (the process died, wrote garbage) leaves the state as it was and is
//! kept as the bridge's [`fault`](ArmHardware::fault): `ArmHardware` cannot return errors, so
//! its driver checks it.

use std::io::{BufReader, BufWriter, Read, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

use super::model::ARM_DOF;
use super::plant::{PlantParams, SUBSTEP_S};
use super::state::{ArmHardware, JointState};

/// The MuJoCo arm process.
pub struct MujocoArm {
    child: Child,
    input: BufWriter<ChildStdin>,
    output: BufReader<ChildStdout>,
    state: JointState,
    torque_nm: [f64; ARM_DOF],
    failure: Option<String>,
}

fn list(values: &[f64]) -> String {
    values.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(",")
}

impl MujocoArm {
    /// Start `script` with `python`, the arm at rest at `q0_rad`, with `params` as MuJoCo's
    /// damping, armature, friction loss and counterbalance.
    pub fn spawn(python: &Path, script: &Path, params: &PlantParams, q0_rad: &[f64; ARM_DOF]) -> Result<Self, String> {
        let mut child = Command::new(python)
            .arg(script)
            .arg(format!("--damping={}", list(&params.damping_nms_per_rad)))
            .arg(format!("--armature={}", list(&params.armature_kgm2)))
            .arg(format!("--frictionloss={}", list(&params.friction_nm)))
            .arg(format!("--counterbalance={:?}", params.counterbalance_fraction))
            .arg(format!("--q0={}", list(q0_rad)))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| format!("{} {}: cannot start: {e}", python.display(), script.display()))?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            return Err("the MuJoCo process has no pipes".into());
        };
        let mut arm = Self {
            child,
            input: BufWriter::new(stdin),
            output: BufReader::new(stdout),
            state: JointState { position_rad: *q0_rad, velocity_radps: [0.0; ARM_DOF] },
            torque_nm: [0.0; ARM_DOF],
            failure: None,
        };
        arm.set_joint_state(&JointState { position_rad: *q0_rad, velocity_radps: [0.0; ARM_DOF] });
        match arm.failure.take() {
            Some(f) => Err(format!("the MuJoCo process did not answer: {f}")),
            None => Ok(arm),
        }
    }

    /// Teleport the arm to a joint state.
    pub fn set_joint_state(&mut self, state: &JointState) {
        let mut msg = Vec::with_capacity(1 + 8 * 2 * ARM_DOF);
        msg.push(b'J');
        for v in state.position_rad.iter().chain(&state.velocity_radps) {
            msg.extend_from_slice(&v.to_le_bytes());
        }
        self.request(&msg);
    }

    fn request(&mut self, msg: &[u8]) {
        if self.failure.is_some() {
            return;
        }
        let mut reply = [0u8; 8 * 2 * ARM_DOF];
        let result = self.input.write_all(msg).and_then(|()| self.input.flush()).and_then(|()| self.output.read_exact(&mut reply));
        match result {
            Ok(()) => {
                let mut s = JointState::default();
                for k in 0..ARM_DOF {
                    let at = |i: usize| f64::from_le_bytes(reply[8 * i..8 * i + 8].try_into().unwrap_or([0; 8]));
                    s.position_rad[k] = at(k);
                    s.velocity_radps[k] = at(ARM_DOF + k);
                }
                if s.is_finite() {
                    self.state = s;
                } else {
                    self.failure = Some("the MuJoCo arm's state is not finite".into());
                }
            }
            Err(e) => self.failure = Some(format!("the MuJoCo process: {e}")),
        }
    }
}

impl ArmHardware for MujocoArm {
    fn read(&self) -> JointState {
        self.state
    }

    fn write(&mut self, torque_nm: &[f64; ARM_DOF]) -> bool {
        if torque_nm.iter().all(|t| t.is_finite()) {
            self.torque_nm = *torque_nm;
            true
        } else {
            false
        }
    }

    fn step(&mut self) {
        let mut msg = [0u8; 1 + 8 * ARM_DOF];
        msg[0] = b'S';
        for (k, t) in self.torque_nm.iter().enumerate() {
            msg[1 + 8 * k..9 + 8 * k].copy_from_slice(&t.to_le_bytes());
        }
        self.request(&msg);
    }

    fn period_s(&self) -> f64 {
        SUBSTEP_S
    }

    fn fault(&self) -> Option<&str> {
        self.failure.as_deref()
    }
}

impl Drop for MujocoArm {
    fn drop(&mut self) {
        let _ = self.input.write_all(b"Q").and_then(|()| self.input.flush());
        let _ = self.child.wait();
    }
}
