//! Settings of the kinematics: integration step, Newton tolerances, Jacobian method.

use serde::{Deserialize, Serialize};

use crate::error::{Result, RobotError};

/// How Jacobians are computed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case", tag = "method")]
pub enum JacobianMethod {
    /// Forward sensitivities: the integrator run on dual numbers, with the shooting unknowns'
    /// dependence on `q` from the implicit function theorem. Exact for the discrete model.
    #[default]
    Sensitivity,
    /// Central differences on the converged solution (each perturbed solve warm-started).
    CentralDifference {
        /// Step for the lengths (mm).
        length_step_mm: f64,
        /// Step for the rotations (rad).
        angle_step_rad: f64,
    },
    /// Forward differences, as the paper does (0.1 mm and 0.1 rad reproduce it).
    ForwardDifference {
        /// Step for the lengths (mm).
        length_step_mm: f64,
        /// Step for the rotations (rad).
        angle_step_rad: f64,
    },
}

impl JacobianMethod {
    /// The paper's forward differences: 0.1 mm and 0.1 rad.
    pub const PAPER: JacobianMethod = JacobianMethod::ForwardDifference {
        length_step_mm: 0.1,
        angle_step_rad: 0.1,
    };
}

/// Settings of [`crate::Model`]. Every field has a documented default; a partial TOML table
/// loads with the rest defaulted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KinematicsSettings {
    /// Largest integration step (mm). Default 10 mm: with the 4th-order integrators the tip of
    /// tube sets 1 and 2 is then within about 1e-5 mm of the converged (step → 0) solution.
    pub step_mm: f64,
    /// Shooting tolerance on `max_i |psi_i'(l_i)|` (rad/mm). Default 1e-12, which puts the tip
    /// within about 1e-8 mm of the exact shooting solution.
    pub tolerance_rad_per_mm: f64,
    /// Most Newton iterations of the shooting. Default 50.
    pub max_iterations: u32,
    /// Jacobian method. Default: forward sensitivities.
    pub jacobian: JacobianMethod,
}

impl Default for KinematicsSettings {
    fn default() -> Self {
        Self {
            step_mm: 10.0,
            tolerance_rad_per_mm: 1e-12,
            max_iterations: 50,
            jacobian: JacobianMethod::Sensitivity,
        }
    }
}

impl KinematicsSettings {
    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        let bad = |setting: &str, reason: String| {
            Err(RobotError::BadSetting {
                setting: format!("kinematics.{setting}"),
                reason,
            })
        };
        if !(self.step_mm.is_finite() && self.step_mm > 0.0) {
            return bad("step_mm", format!("{} must be positive", self.step_mm));
        }
        if !(self.tolerance_rad_per_mm.is_finite() && self.tolerance_rad_per_mm > 0.0) {
            return bad(
                "tolerance_rad_per_mm",
                format!("{} must be positive", self.tolerance_rad_per_mm),
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1".into());
        }
        if let JacobianMethod::CentralDifference {
            length_step_mm,
            angle_step_rad,
        }
        | JacobianMethod::ForwardDifference {
            length_step_mm,
            angle_step_rad,
        } = self.jacobian
        {
            if !(length_step_mm > 0.0 && angle_step_rad > 0.0) {
                return bad(
                    "jacobian",
                    format!(
                        "the steps must be positive (length_step_mm = {length_step_mm}, \
                         angle_step_rad = {angle_step_rad})"
                    ),
                );
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partial_toml_loads_with_defaults() {
        let s: KinematicsSettings = toml::from_str("step_mm = 5.0").unwrap();
        assert_eq!(
            s,
            KinematicsSettings {
                step_mm: 5.0,
                ..Default::default()
            }
        );
        let s: KinematicsSettings = toml::from_str(
            "jacobian = { method = \"forward-difference\", length_step_mm = 0.1, angle_step_rad = 0.1 }",
        )
        .unwrap();
        assert_eq!(s.jacobian, JacobianMethod::PAPER);
        assert!(toml::from_str::<KinematicsSettings>("stepmm = 5.0").is_err());
        let bad = KinematicsSettings {
            step_mm: -1.0,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("step_mm"));
    }
}
