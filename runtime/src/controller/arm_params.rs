//! The arm's identified parameters as a file: the plant's θ_m and the controller's θ_c (seed
//! 4.3.4), written by `fencing sysid fit` and read by `simulate`, `session` and `train`
//! (`--arm-params FILE`). Here, beside the controller that puts the law around the plant,
//! because the engine's setup applies them (and the engine imports no verb's module).
//!
//! Every field is required: a file that leaves one out is refused by name, because a silent
//! default would make a run look identified when part of it is a guess.

use std::path::Path;

use fencing_game::Arena;
use serde::{Deserialize, Serialize};

use super::law::Gains;
use crate::robot::{ArmModel, PlantParams, RobotError, ARM_DOF};

/// The plant's parameters as the file has them (`[plant]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// Viscous joint damping, N·m·s/rad, per joint in the URDF's order.
    pub damping_nms_per_rad: [f64; ARM_DOF],
    /// Armature, kg·m², per joint.
    pub armature_kgm2: [f64; ARM_DOF],
    /// Dry friction, N·m, per joint.
    pub friction_nm: [f64; ARM_DOF],
    /// The fraction of the shoulder's gravity load the spring counterbalance carries.
    pub counterbalance_fraction: f64,
}

/// The controller gains system identification fits (`[controller]`); the law's other gains
/// (null space, hold, guards) are safety settings, not identified, and keep their defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Translational stiffness, N/m.
    pub kp_linear_n_per_m: f64,
    /// Translational damping, N·s/m.
    pub kd_linear_ns_per_m: f64,
    /// Rotational stiffness, N·m/rad.
    pub kp_angular_nm_per_rad: f64,
    /// Rotational damping, N·m·s/rad.
    pub kd_angular_nms_per_rad: f64,
}

/// The plant's and the controller's identified parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmParams {
    /// θ_m.
    pub plant: PlantSection,
    /// θ_c.
    pub controller: ControllerSection,
}

impl ArmParams {
    /// The defaults the runtime uses without a file: the URDF's damping, our armature, no
    /// friction, an ideal counterbalance, and [`Gains::default`].
    pub fn defaults(arena: &Arena) -> Result<Self, RobotError> {
        let p = PlantParams::from_model(&ArmModel::from_arena(arena)?);
        let g = Gains::default();
        Ok(Self::from_parts(&p, &g))
    }

    /// The file's view of a plant's and a law's parameters.
    pub fn from_parts(p: &PlantParams, g: &Gains) -> Self {
        Self {
            plant: PlantSection {
                damping_nms_per_rad: p.damping_nms_per_rad,
                armature_kgm2: p.armature_kgm2,
                friction_nm: p.friction_nm,
                counterbalance_fraction: p.counterbalance_fraction,
            },
            controller: ControllerSection {
                kp_linear_n_per_m: g.kp_linear_n_per_m,
                kd_linear_ns_per_m: g.kd_linear_ns_per_m,
                kp_angular_nm_per_rad: g.kp_angular_nm_per_rad,
                kd_angular_nms_per_rad: g.kd_angular_nms_per_rad,
            },
        }
    }

    /// The plant's parameters.
    pub fn plant_params(&self) -> PlantParams {
        let p = &self.plant;
        PlantParams {
            damping_nms_per_rad: p.damping_nms_per_rad,
            armature_kgm2: p.armature_kgm2,
            friction_nm: p.friction_nm,
            counterbalance_fraction: p.counterbalance_fraction,
        }
    }

    /// The law's gains: the identified four, the rest [`Gains::default`].
    pub fn gains(&self) -> Gains {
        let c = &self.controller;
        Gains {
            kp_linear_n_per_m: c.kp_linear_n_per_m,
            kd_linear_ns_per_m: c.kd_linear_ns_per_m,
            kp_angular_nm_per_rad: c.kp_angular_nm_per_rad,
            kd_angular_nms_per_rad: c.kd_angular_nms_per_rad,
            ..Gains::default()
        }
    }

    /// Check every value: finite, damping/friction/armature not negative (armature and the
    /// gains positive), the counterbalance in [0, 1.5]. The error names the field.
    pub fn validate(&self) -> Result<(), String> {
        let p = &self.plant;
        let arrays: [(&str, &[f64; ARM_DOF], bool); 3] =
            [("plant.damping_nms_per_rad", &p.damping_nms_per_rad, false), ("plant.armature_kgm2", &p.armature_kgm2, true), ("plant.friction_nm", &p.friction_nm, false)];
        for (name, values, positive) in arrays {
            for (k, v) in values.iter().enumerate() {
                if !v.is_finite() || *v < 0.0 || (positive && *v <= 0.0) {
                    return Err(format!("{name}[{k}] = {v}: must be finite and {}", if positive { "positive" } else { "not negative" }));
                }
            }
        }
        if !(p.counterbalance_fraction.is_finite() && (0.0..=1.5).contains(&p.counterbalance_fraction)) {
            return Err(format!("plant.counterbalance_fraction = {}: must be in [0, 1.5]", p.counterbalance_fraction));
        }
        let c = &self.controller;
        for (name, v) in [
            ("controller.kp_linear_n_per_m", c.kp_linear_n_per_m),
            ("controller.kd_linear_ns_per_m", c.kd_linear_ns_per_m),
            ("controller.kp_angular_nm_per_rad", c.kp_angular_nm_per_rad),
            ("controller.kd_angular_nms_per_rad", c.kd_angular_nms_per_rad),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v}: must be finite and positive"));
            }
        }
        Ok(())
    }

    /// Read and check a parameter file.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        Self::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parse and check the TOML text of a parameter file.
    pub fn parse(text: &str) -> Result<Self, String> {
        let params: ArmParams = toml::from_str(text).map_err(|e| e.to_string())?;
        params.validate()?;
        Ok(params)
    }

    /// The file's text, with `header` as comment lines on top.
    pub fn to_toml(&self, header: &str) -> Result<String, String> {
        let body = toml::to_string(self).map_err(|e| e.to_string())?;
        let comments: String = header.lines().map(|l| format!("# {l}\n")).collect();
        Ok(format!("{comments}{body}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_round_trips_and_a_missing_or_bad_field_is_named() {
        let d = ArmParams::defaults(&Arena::default()).unwrap();
        let text = d.to_toml("made by a test").unwrap();
        assert_eq!(ArmParams::parse(&text).unwrap(), d);
        let missing = text.replace("kd_angular_nms_per_rad", "kd_angular_typo");
        let e = ArmParams::parse(&missing).unwrap_err();
        assert!(e.contains("kd_angular"), "{e}");
        let mut bad = d;
        bad.plant.armature_kgm2[3] = 0.0;
        let e = ArmParams::parse(&bad.to_toml("").unwrap()).unwrap_err();
        assert!(e.contains("plant.armature_kgm2[3]"), "{e}");
    }
}
