//! The error type of `ctr-replay`'s library ([`ReplayError`]).
//!
//! A variant that wraps a cause keeps it as its source and does not print it, so `{:#}` (and
//! the binary's error line) prints every cause once. Settings are named as the library names
//! them (`bandwidth_mm`, `q_init`, `phases`), never by a command-line flag: the binary puts
//! its flags in front as context, and turns a [`Remedy`] into the flag that gets round a
//! refused session.

/// A setting that would let a session the replay refused be replayed after all (the binary
/// names its flag).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Remedy {
    /// Another tip-command topic, or tip commands made from the stylus.
    TipSource,
    /// Other phases to replay.
    Phases,
    /// The initial joint values, given outright.
    InitialJoints,
}

/// Everything `ctr-replay` refuses.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// From the robot model (tube sets, joint values).
    #[error(transparent)]
    Robot(#[from] ctr_robot::RobotError),
    /// A CSV input that cannot be read as a whole (bad header).
    #[error("{source_name}, line {line}: {reason}")]
    BadCsv {
        /// The file name, or `<stdin>`.
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// Reading input or writing output failed.
    #[error("{what}")]
    Io {
        /// What was being read or written (`reading FILE`, `creating DIR`).
        what: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A setting out of range, or one that cannot be used.
    #[error("setting {setting}: {reason}")]
    BadSetting {
        /// The setting, as the library's configurations name it (`bandwidth_mm`,
        /// `stylus.rate_hz`, `workspace.samples`).
        setting: String,
        /// What is wrong with it.
        reason: String,
    },
    /// No acceptable tip path could be drawn (e.g. every candidate left the workspace).
    #[error("path generation: {0}")]
    Paths(String),
    /// Writing an output file (table, plot, summary) failed.
    #[error("writing {}: {reason}", path.display())]
    Output {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// Reading a session file, or writing a replay's MCAP, failed.
    #[error(transparent)]
    Formats(#[from] ctr_formats::FormatsError),
    /// The simulated bench's cameras refused (a recorded projection that is not a camera, a
    /// JPEG that does not encode).
    #[cfg(feature = "render")]
    #[error(transparent)]
    Bench(#[from] ctr_bench::BenchError),
    /// A session that cannot be replayed as it is (no usable tip commands, a field that does
    /// not parse, no joint values to start from, ...).
    #[error("{}: {reason}", file.display())]
    BadSession {
        /// The session file.
        file: std::path::PathBuf,
        /// What is wrong, naming the topic, record or field.
        reason: String,
        /// The setting that would get round it, if one would.
        remedy: Option<Remedy>,
    },
    /// The session names no tube set (no `session` metadata, or an empty `tube_set` entry),
    /// and none was given.
    #[error(
        "{}: the session has no tube set (no `tube_set` entry in its `session` metadata)",
        file.display()
    )]
    NoTubeSet {
        /// The session file.
        file: std::path::PathBuf,
    },
    /// Frames were to be rendered, but the session has no camera to render them through.
    #[error(
        "{}: the session has no camera with a calibration (/<camera>/calibration, \
         ctr_msgs/msg/CameraCalibration) and recorded frames (/<camera>/image/compressed) to \
         render through",
        file.display()
    )]
    NothingToRender {
        /// The session file.
        file: std::path::PathBuf,
    },
}

impl ReplayError {
    /// A [`ReplayError::BadSetting`].
    pub fn bad_setting(setting: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::BadSetting {
            setting: setting.into(),
            reason: reason.into(),
        }
    }
}

impl From<ctr_tables::TableError> for ReplayError {
    fn from(e: ctr_tables::TableError) -> Self {
        Self::Output {
            path: e.path,
            reason: e.reason,
        }
    }
}

/// Result alias for `ctr-replay`.
pub type Result<T, E = ReplayError> = std::result::Result<T, E>;
