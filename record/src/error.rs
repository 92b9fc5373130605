//! `RecordError`: what can go wrong while recording, each variant naming what it concerns.

use std::path::PathBuf;

/// Errors of the recording pipeline and its sources.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The output file or another MCAP-level failure.
    #[error(transparent)]
    Formats(#[from] ctr_formats::FormatsError),
    /// The simulated bench rejected its scenario or failed.
    #[error(transparent)]
    Bench(#[from] ctr_bench::BenchError),
    /// The robot model or the controller settings.
    #[error(transparent)]
    Robot(#[from] ctr_robot::RobotError),
    /// A source failed while running.
    #[error("source `{source_name}`: {reason}")]
    Source {
        /// The source's name.
        source_name: String,
        /// What happened.
        reason: String,
    },
    /// A source published on a channel it did not declare.
    #[error("source `{source_name}` published on undeclared channel index {index}")]
    UndeclaredChannel {
        /// The source's name.
        source_name: String,
        /// The local channel index.
        index: usize,
    },
    /// Encoding a message to CDR failed.
    #[error("encoding a message for {topic}: {reason}")]
    Encode {
        /// The topic.
        topic: String,
        /// What failed.
        reason: String,
    },
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A setting is out of range.
    #[error("bad setting `{field}`: {reason}")]
    BadSetting {
        /// The setting.
        field: String,
        /// Why.
        reason: String,
    },
    /// A pipeline thread panicked (a bug); the file is finished with what was written.
    #[error("the {0} thread stopped unexpectedly")]
    ThreadPanicked(String),
}

/// Result alias for the recorder.
pub type Result<T, E = RecordError> = std::result::Result<T, E>;
