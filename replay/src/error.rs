//! The error type of `ctr-replay`'s library.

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
    #[error("{what}: {source}")]
    Io {
        /// What was being read or written.
        what: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A setting out of range.
    #[error("{0}")]
    BadSetting(String),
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
}

/// Result alias for `ctr-replay`.
pub type Result<T, E = ReplayError> = std::result::Result<T, E>;
