//! The error type of `ctr-robot`: bad input (files, joint values, settings, requests). A
//! variant that wraps a cause does not print it.
//!
//! Non-convergence is not an error: solvers report it as a status in their result.

use std::path::PathBuf;

/// Everything that `ctr-robot` refuses as bad input.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// A tube-set file (or built-in name) that cannot be used.
    #[error("tube set {origin}: {field}: {reason}")]
    BadTubeSet {
        /// The file path or built-in name the tube set came from.
        origin: String,
        /// The offending field, e.g. `tube[2].outer_diameter_mm` (or `file` for I/O and syntax).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A file that could not be read.
    #[error("cannot read {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A joint vector that the model cannot evaluate (wrong length, not finite, tubes out of order).
    #[error("joint values {q:?}: {reason}")]
    BadJoints {
        /// The joint values as given, `[l_1..l_n, a_1..a_n]` in mm and rad.
        q: Vec<f64>,
        /// What is wrong with them.
        reason: String,
    },
    /// Joint values outside the robot's joint limits.
    #[error("joint values outside the limits: {reason}")]
    OutOfLimits {
        /// Which limit is violated, with the values.
        reason: String,
    },
    /// A setting (kinematics, controller) out of its range; `setting` is its TOML key path,
    /// e.g. `qp.c1` or `kinematics.step_mm`.
    #[error("setting {setting}: {reason}")]
    BadSetting {
        /// The setting's key path.
        setting: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A request that makes no sense (a backbone sample beyond the tip, an unknown
    /// controller name, a problem the QP solver refuses).
    #[error("{0}")]
    BadRequest(String),
}

/// Result alias for `ctr-robot`.
pub type Result<T, E = RobotError> = std::result::Result<T, E>;
