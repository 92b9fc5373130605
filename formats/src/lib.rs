//! `ctr-formats`: the message types and MCAP I/O of CTR shape-control sessions.
//!
//! A session file is an MCAP file with profile `ros2`, `ros2msg` schemas and CDR messages, as
//! `ros2 bag record` writes it, so ROS 2 tools and Foxglove open it as it is. This crate owns:
//!
//! - [`msgs`]: serde structs laid out field for field as their ROS 2 `.msg` types, and the
//!   project's own `ctr_msgs` (definitions in `formats/msg/`, a package `colcon` builds);
//! - [`schema`]: the embedded `.msg` texts and the concatenated schema of each type;
//! - [`cdr`]: CDR encoding and decoding of the structs;
//! - [`dynamic`]: a decoder driven by `.msg` text, for any `ros2msg` channel;
//! - [`topics`]: the topic table (topic, type, rate, frame, meaning);
//! - [`events`]: the session events and the phases they start;
//! - [`projection`]: the pinhole projection of a camera calibration (robot frame to pixels);
//! - [`mod@write`], [`read`], [`mod@recover`]: writing, reading and repairing session files;
//! - [`mark`]: a copy of a session file with session events added afterwards;
//! - [`metadata`]: the `session` and `recording_stats` metadata records;
//! - [`scenario`]: the recorded bench scenario (the `session` record's TOML text) as a
//!   lenient typed view, and the stylus-to-tip mapping;
//! - [`warnings`]: what a stage read around instead of failing, for the binaries and reports.
//!
//! ```
//! use std::io::Cursor;
//! use ctr_formats::msgs::{Header, Point, PointStamped};
//! use ctr_formats::{SessionReader, SessionWriter, WriteSettings, topics};
//!
//! let mut w = SessionWriter::new(Cursor::new(Vec::new()), &WriteSettings::default())?;
//! let ch = w.add_channel::<PointStamped>(topics::TIP_COMMAND)?;
//! let msg = PointStamped {
//!     header: Header::new(1_000, topics::FRAME_ROBOT),
//!     point: Point { x: 0.01, y: 0.0, z: 0.12 },
//! };
//! w.write(ch, 1_000, 1_000, &msg)?;
//! let (summary, cursor) = w.finish_into_inner()?;
//! assert_eq!(summary.messages, 1);
//!
//! let r = SessionReader::from_bytes("memory", cursor.into_inner())?;
//! assert_eq!(r.info().profile, "ros2");
//! let read = r.decoded::<PointStamped>(topics::TIP_COMMAND)?;
//! assert_eq!(read[0].msg, msg);
//! assert_eq!(read[0].log_time_nanos, 1_000);
//! # Ok::<(), ctr_formats::FormatsError>(())
//! ```

pub mod calibration_file;
pub mod cdr;
pub mod dynamic;
pub mod error;
pub mod events;
pub mod mark;
pub mod metadata;
pub mod msgs;
pub mod projection;
pub mod read;
pub mod recover;
pub mod scenario;
pub mod schema;
pub mod topics;
pub mod warnings;
pub mod write;

pub use cdr::{decode, encode, encode_into};
pub use error::{FormatsError, Result, error_chain};
pub use events::{EventKind, Phase};
pub use mark::{Mark, add_events, session_start_nanos};
pub use metadata::{
    CLOCK_SIMULATED, CLOCK_WALL, RECORDING_STATS, RecordingStats, SESSION_METADATA,
    SessionMetadata, TopicCounts,
};
pub use msgs::RosMessage;
pub use read::{
    AttachmentInfo, ChannelInfo, DamagedChunk, RawMessage, ReadOptions, SessionInfo, SessionReader,
    Stamped, Truncation,
};
pub use recover::{RecoverReport, recover};
pub use scenario::{RecordedScenario, StylusMapping};
pub use schema::schema_text;
pub use warnings::{Warning, Warnings};
pub use write::{ChannelId, ChunkCompression, SessionWriter, WriteSettings, WriteSummary};
