//! `BenchError`: every error of the bench crate (bad scenarios, unreadable files, the robot
//! model refusing a request, bad camera projections, JPEG encoding). A variant that wraps a
//! cause does not print it.

use std::path::PathBuf;

use ctr_robot::RobotError;

/// An error of the simulated bench.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A scenario (file or text) is invalid. `field` is the key path, e.g. `cameras[1].fps`
    /// (array indices are 1-based, as in tube-set errors) or `operator.circle_radius_mm`.
    #[error("scenario {origin}: {field}: {reason}")]
    BadScenario {
        /// The file or name the scenario came from.
        origin: String,
        /// The key path of the offending field (`file` for a TOML syntax error).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A file could not be read.
    #[error("cannot read {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The robot model or a controller refused a request (e.g. a tube set that does not load).
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// A camera cannot be built (e.g. a singular projection matrix).
    #[error("camera {camera}: {reason}")]
    BadCamera {
        /// The camera's name.
        camera: String,
        /// What is wrong.
        reason: String,
    },
    /// JPEG encoding failed.
    #[error("camera {camera}: JPEG encoding failed: {reason}")]
    Jpeg {
        /// The camera's name.
        camera: String,
        /// The encoder's message.
        reason: String,
    },
}

/// `Result` with [`BenchError`].
pub type Result<T, E = BenchError> = std::result::Result<T, E>;
