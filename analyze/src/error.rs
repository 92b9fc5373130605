//! `AnalyzeError`: the one error type of the library. Bad input (an unreadable image, a
//! session without the topics asked for, a degenerate calibration point set, invalid
//! settings) is an error; a frame in which the robot cannot be found is not (it gets a
//! [`crate::SegmentStatus`]).

use std::path::PathBuf;

/// What went wrong.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// An image could not be decoded or encoded.
    #[error("image {name}: {reason}")]
    Image {
        /// The file (or message) the image came from.
        name: String,
        /// What the decoder said.
        reason: String,
    },
    /// Two images that must have the same size do not.
    #[error("{what}: image is {found_width}x{found_height}, expected {width}x{height}")]
    SizeMismatch {
        /// What was compared (e.g. `background`).
        what: String,
        /// Expected width (px).
        width: u32,
        /// Expected height (px).
        height: u32,
        /// Found width (px).
        found_width: u32,
        /// Found height (px).
        found_height: u32,
    },
    /// A setting is out of range.
    #[error("setting {field}: {reason}")]
    BadSettings {
        /// The field.
        field: String,
        /// Why it is rejected.
        reason: String,
    },
    /// The session lacks what an analysis needs (a topic, an event, frames).
    #[error("session {session}: {reason}")]
    Session {
        /// The session file.
        session: String,
        /// What is missing.
        reason: String,
    },
    /// A calibration point set from which no projection can be estimated.
    #[error("calibration{camera}: {reason}", camera = camera_suffix(.camera))]
    DegenerateCalibration {
        /// The camera, if known.
        camera: Option<String>,
        /// Why (too few points, coplanar, ...).
        reason: String,
    },
    /// An output file (table, plot, page) could not be written.
    #[error("{path}: {reason}")]
    Output {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Reading the session file failed.
    #[error(transparent)]
    Formats(#[from] ctr_formats::FormatsError),
    /// A table file could not be written.
    #[error(transparent)]
    Table(#[from] ctr_tables::TableError),
}

fn camera_suffix(camera: &Option<String>) -> String {
    camera
        .as_ref()
        .map(|c| format!(" of {c}"))
        .unwrap_or_default()
}

impl AnalyzeError {
    /// An [`AnalyzeError::BadSettings`].
    pub fn bad_settings(field: &str, reason: impl Into<String>) -> Self {
        Self::BadSettings {
            field: field.to_owned(),
            reason: reason.into(),
        }
    }

    /// This error with the camera named (for calibration errors).
    pub fn for_camera(self, name: &str) -> Self {
        match self {
            Self::DegenerateCalibration { reason, .. } => Self::DegenerateCalibration {
                camera: Some(name.to_owned()),
                reason,
            },
            other => other,
        }
    }
}

/// The library's result type.
pub type Result<T, E = AnalyzeError> = std::result::Result<T, E>;
