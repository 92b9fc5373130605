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
    /// Reading a session file, or writing a replay's MCAP, failed.
    #[error(transparent)]
    Formats(#[from] ctr_formats::FormatsError),
    /// The simulated bench's cameras refused (a recorded projection that is not a camera, a
    /// JPEG that does not encode).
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
    },
    /// The session names no tube set (no `session` metadata, or an empty `tube_set` entry),
    /// and none was given.
    #[error(
        "{}: the session has no tube set (no `tube_set` entry in its `session` metadata); \
         give one with --tube-set 1|2|FILE",
        file.display()
    )]
    NoTubeSet {
        /// The session file.
        file: std::path::PathBuf,
    },
}

/// Result alias for `ctr-replay`.
pub type Result<T, E = ReplayError> = std::result::Result<T, E>;
