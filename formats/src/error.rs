//! `FormatsError`: the one error type of the crate. Every message names the file, topic,
//! type or field it is about; a variant that wraps a cause does not print it (`{:#}` does).

use std::path::PathBuf;

/// Errors of `ctr-formats`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FormatsError {
    /// Reading or writing a file failed (the message names the file; the cause is the
    /// source).
    #[error("{}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP library reported an error.
    #[error("{context}")]
    Mcap {
        /// What was being done, with the file or topic where known.
        context: String,
        /// The underlying error.
        #[source]
        source: mcap::McapError,
    },
    /// A message could not be encoded to or decoded from CDR.
    #[error("{}", cdr_message(topic, type_name, *sequence, reason))]
    Cdr {
        /// The topic, or `""` when encoding outside a channel.
        topic: String,
        /// The ROS 2 type.
        type_name: String,
        /// The message's sequence number, when reading a file.
        sequence: Option<u32>,
        /// What went wrong.
        reason: String,
    },
    /// A `.msg` schema text could not be parsed.
    #[error("schema of {type_name}: {reason}")]
    Schema {
        /// The ROS 2 type.
        type_name: String,
        /// What went wrong.
        reason: String,
    },
    /// A channel's schema is not one this crate knows or can decode.
    #[error("unknown schema for {topic}: type {type_name:?}, schema encoding {encoding:?}")]
    UnknownSchema {
        /// The topic (`""` when looking a type up outside a channel).
        topic: String,
        /// The schema name.
        type_name: String,
        /// The schema encoding.
        encoding: String,
    },
    /// A channel carries another type than the one asked for.
    #[error("{topic} carries {found}, not {expected}")]
    TypeMismatch {
        /// The topic.
        topic: String,
        /// The type asked for.
        expected: String,
        /// The channel's type.
        found: String,
    },
    /// A topic is not in the file.
    #[error("no channel {topic} in {file}")]
    UnknownTopic {
        /// The topic.
        topic: String,
        /// The file (or `<memory>`).
        file: String,
    },
    /// A topic was added twice with different types.
    #[error("topic {topic} already has type {existing}, cannot add it as {requested}")]
    TopicConflict {
        /// The topic.
        topic: String,
        /// Its type.
        existing: String,
        /// The other type.
        requested: String,
    },
    /// A channel id that this writer did not hand out.
    #[error("channel id {id} was not added to this writer")]
    UnknownChannel {
        /// The id.
        id: u16,
    },
    /// A metadata record is missing a field or has a bad value.
    #[error("metadata {name:?}, field {field:?}: {reason}")]
    BadMetadata {
        /// The metadata record name.
        name: String,
        /// The entry.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A recorded scenario (the `session` record's TOML text) cannot be read.
    #[error("scenario {origin}: {field}: {reason}")]
    BadScenario {
        /// The file or name the scenario came from.
        origin: String,
        /// The key path of the offending key (`file` for a TOML syntax error).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The file is not MCAP at all (or too short to tell).
    #[error("{file} is not an MCAP file: {reason}")]
    NotMcap {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
    /// A setting is out of range.
    #[error("setting {setting}: {reason}")]
    BadSetting {
        /// The setting.
        setting: String,
        /// Why.
        reason: String,
    },
    /// An input file that cannot be used as it is (damaged, a topic of another type).
    #[error("{}: {reason}", file.display())]
    BadInput {
        /// The file.
        file: PathBuf,
        /// Why.
        reason: String,
    },
    /// A copy (`recover`, `add_events`) was asked to overwrite its input.
    #[error("input and output are the same file {}", path.display())]
    SamePath {
        /// The file.
        path: PathBuf,
    },
}

fn cdr_message(topic: &str, type_name: &str, sequence: Option<u32>, reason: &str) -> String {
    let mut out = format!("CDR {type_name}");
    if !topic.is_empty() {
        out.push_str(&format!(" on {topic}"));
    }
    if let Some(s) = sequence {
        out.push_str(&format!(" (sequence {s})"));
    }
    out.push_str(": ");
    out.push_str(reason);
    out
}

/// `Result` with [`FormatsError`].
pub type Result<T, E = FormatsError> = std::result::Result<T, E>;

impl FormatsError {
    /// An [`FormatsError::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }

    /// An [`FormatsError::Mcap`] with its context.
    pub fn mcap(context: impl Into<String>, source: mcap::McapError) -> Self {
        Self::Mcap {
            context: context.into(),
            source,
        }
    }
}

/// An error and its causes as one line, `outer: cause: cause` (what anyhow's `{:#}` prints),
/// for a library that keeps an error as text (a warning about a file it skipped). Every error
/// of the toolchain leaves its cause to `source()` instead of printing it, so each cause shows
/// once.
pub fn error_chain(err: &(dyn std::error::Error + 'static)) -> String {
    let mut line = err.to_string();
    let mut cause = err.source();
    while let Some(c) = cause {
        line.push_str(": ");
        line.push_str(&c.to_string());
        cause = c.source();
    }
    line
}

#[cfg(test)]
mod chain_tests {
    use super::*;

    #[test]
    fn a_cause_already_in_the_message_is_not_repeated() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let err = FormatsError::io("/x/y.mcap", io);
        let line = error_chain(&err);
        assert_eq!(line.matches("no such file").count(), 1, "{line}");
        assert!(line.contains("/x/y.mcap"), "{line}");
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        assert_eq!(FormatsError::io("/x/y.mcap", io).to_string(), "/x/y.mcap");
    }
}
