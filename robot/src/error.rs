//! The error type of `ctr-robot`: bad input (files, joint values, requests).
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
    /// A request that makes no sense (a backbone sample beyond the tip, a bad setting).
    #[error("{0}")]
    BadRequest(String),
}

/// Result alias for `ctr-robot`.
pub type Result<T, E = RobotError> = std::result::Result<T, E>;
