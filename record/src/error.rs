//! `RecordError`: what can go wrong while recording, each variant naming what it concerns.
//! A variant that wraps a cause does not print it (`{:#}` and `ctr_formats::error_chain` do), and
//! settings are named as the library's fields, never as command-line flags.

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
    #[error("encoding a message for {topic}")]
    Encode {
        /// The topic.
        topic: String,
        /// The encoder's error.
        #[source]
        source: ctr_formats::FormatsError,
    },
    /// A file could not be read.
    #[error("cannot read {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A config file (`LAB.toml`) with a field that is wrong.
    #[error("{}: {field}: {reason}", file.display())]
    BadConfig {
        /// The file.
        file: PathBuf,
        /// The field's path, e.g. `source[2].port`, or `line 7` where it does not parse.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A setting is out of range.
    #[error("setting {setting}: {reason}")]
    BadSetting {
        /// The setting (a field of the request or of the pipeline settings).
        setting: String,
        /// Why.
        reason: String,
    },
    /// The output file exists and the request does not allow replacing it.
    #[error("{} exists", path.display())]
    OutputExists {
        /// The file.
        path: PathBuf,
    },
    /// The live view could not listen or start.
    #[error("live view at {addr}")]
    Live {
        /// The address asked for.
        addr: std::net::SocketAddr,
        /// The socket's error.
        #[source]
        source: std::io::Error,
    },
    /// A pipeline thread panicked (a bug); the file is finished with what was written.
    #[error("the {0} thread stopped unexpectedly")]
    ThreadPanicked(String),
}

/// Result alias for the recorder.
pub type Result<T, E = RecordError> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_cause_is_printed_once() {
        let err = RecordError::Io {
            path: "/x/s.toml".into(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        };
        assert_eq!(err.to_string(), "cannot read /x/s.toml");
        assert_eq!(
            ctr_formats::error_chain(&err),
            "cannot read /x/s.toml: no such file"
        );
    }
}
