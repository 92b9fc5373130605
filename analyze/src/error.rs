//! `AnalyzeError`: the one error type of the library. Bad input (an unreadable image, a
//! session without the topics asked for, a degenerate calibration point set, a bad setting)
//! is an error; a frame in which the robot cannot be found is not (it gets a
//! [`crate::SegmentStatus`]).
//!
//! A variant that wraps a cause does not print it (`{:#}` or an error chain prints each cause
//! once), and the messages speak of settings and files, never of command-line flags (the
//! binary adds those).

use std::path::PathBuf;

/// What went wrong.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    /// A file or folder could not be read.
    #[error("cannot read {}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        #[source]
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
    #[error("setting {setting}: {reason}")]
    BadSetting {
        /// The setting (a field of the settings, e.g. `spacing_px`).
        setting: String,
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
    /// The recorded calibrations were asked for and a camera of a session has none.
    #[error("session {session}: no {topic} topic, so no recorded calibration of {camera}")]
    NoRecordedCalibration {
        /// The session file.
        session: String,
        /// The camera.
        camera: String,
        /// The calibration topic it lacks (`/<camera>/calibration`).
        topic: String,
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
    #[error("{}: {reason}", path.display())]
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
    /// An [`AnalyzeError::BadSetting`].
    pub fn bad_setting(setting: &str, reason: impl Into<String>) -> Self {
        Self::BadSetting {
            setting: setting.to_owned(),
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

#[cfg(test)]
mod tests {
    use std::error::Error as _;

    use super::*;

    #[test]
    fn a_message_does_not_repeat_its_source() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let err = AnalyzeError::Io {
            path: PathBuf::from("/x/a.mcap"),
            source: io,
        };
        assert_eq!(err.to_string(), "cannot read /x/a.mcap");
        assert_eq!(
            err.source().map(ToString::to_string).as_deref(),
            Some("no such file")
        );
        assert_eq!(
            format!("{:#}", anyhow::Error::new(err)),
            "cannot read /x/a.mcap: no such file"
        );
    }

    #[test]
    fn a_bad_setting_is_named() {
        let err = AnalyzeError::bad_setting("spacing_px", "must be in (0, 100], got 0");
        assert_eq!(
            err.to_string(),
            "setting spacing_px: must be in (0, 100], got 0"
        );
        assert!(err.source().is_none());
    }
}
