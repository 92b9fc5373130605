//! What a [`super::SessionReader`] reports about a file: channels, metadata, attachments,
//! chunks and times, truncation and damage; and the message types it hands out.

use std::collections::BTreeMap;
use std::fmt;

use super::scan::Layout;
use crate::dynamic::MsgSchema;
use crate::schema::SCHEMA_ENCODING;
use crate::write::MESSAGE_ENCODING;

/// A channel of the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// The MCAP channel id.
    pub id: u16,
    /// The topic.
    pub topic: String,
    /// The schema name (the ROS 2 type, e.g. `sensor_msgs/msg/CompressedImage`), `""` if none.
    pub type_name: String,
    /// The schema encoding (`ros2msg`).
    pub schema_encoding: String,
    /// The message encoding (`cdr`).
    pub message_encoding: String,
    /// Messages on the channel.
    pub message_count: u64,
    /// Log time of its first message (ns; 0 without messages).
    pub first_log_time_nanos: u64,
    /// Log time of its last message (ns; 0 without messages).
    pub last_log_time_nanos: u64,
}

/// An attachment of the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AttachmentInfo {
    /// Its name.
    pub name: String,
    /// Its media type.
    pub media_type: String,
    /// Its log time (ns).
    pub log_time_nanos: u64,
    /// Its size (bytes).
    pub len: u64,
}

/// How a file ends early.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Truncation {
    /// Bytes up to the end of the last complete record.
    pub bytes_readable: u64,
    /// The file size.
    pub bytes_total: u64,
    /// What is incomplete or missing.
    pub reason: String,
}

impl Truncation {
    /// Bytes after the last complete record.
    pub fn bytes_lost(&self) -> u64 {
        self.bytes_total.saturating_sub(self.bytes_readable)
    }
}

/// A complete record that could not be used (bad CRC, bad layout); it was skipped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Damage {
    /// Its offset in the file.
    pub offset: u64,
    /// The record kind, e.g. `chunk`.
    pub record: String,
    /// Why.
    pub reason: String,
}

impl fmt::Display for Damage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} at offset {}: {}",
            self.record, self.offset, self.reason
        )
    }
}

/// A chunk whose messages cannot be read (its CRC fails, its data does not decompress or
/// parse), and what it held as far as the file still says: its time range from its own header
/// (or its chunk index), its messages per topic from its message indexes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DamagedChunk {
    /// Its offset in the file.
    pub offset: u64,
    /// Why it cannot be read.
    pub reason: String,
    /// Log time of its first message (ns), if its header or index still says.
    pub start_time_nanos: Option<u64>,
    /// Log time of its last message (ns), if its header or index still says.
    pub end_time_nanos: Option<u64>,
    /// Its messages per topic, from its message indexes (empty if those are lost too).
    pub messages: BTreeMap<String, u64>,
}

impl DamagedChunk {
    /// Messages it held, as far as its message indexes say.
    pub fn message_count(&self) -> u64 {
        self.messages.values().sum()
    }

    /// Its time range as "a-b s" from `start_nanos` (the session's start), when both are known.
    pub fn span_s(&self, start_nanos: u64) -> Option<String> {
        let (a, b) = (self.start_time_nanos?, self.end_time_nanos?);
        Some(format!(
            "{:.3}-{:.3} s",
            a.saturating_sub(start_nanos) as f64 * 1e-9,
            b.saturating_sub(start_nanos) as f64 * 1e-9
        ))
    }

    /// Its messages per topic as "topic n, topic n", `None` when its index no longer lists
    /// them.
    pub fn topic_counts(&self) -> Option<String> {
        let topics: Vec<String> = self
            .messages
            .iter()
            .map(|(t, n)| format!("{t} {n}"))
            .collect();
        (!topics.is_empty()).then(|| topics.join(", "))
    }

    /// The chunk, why it is damaged, the messages per topic it held and its time range
    /// relative to `start_nanos` (the session's start, if known): "damaged chunk at offset
    /// 4134357 (Chunk CRC failed ...): 2112 messages (/phantom/state 1000, ...), 9.600-10.999 s
    /// into the session".
    pub fn describe(&self, start_nanos: Option<u64>) -> String {
        let when = match (self.start_time_nanos, self.end_time_nanos, start_nanos) {
            (Some(_), Some(_), Some(s)) => {
                format!("{} into the session", self.span_s(s).unwrap_or_default())
            }
            (Some(a), Some(b), None) => format!("log times {a}-{b} ns"),
            _ => "an unknown time range".to_owned(),
        };
        let what = match self.topic_counts() {
            Some(topics) => format!("{} messages ({topics})", self.message_count()),
            None => "messages its index no longer lists".to_owned(),
        };
        format!(
            "damaged chunk at offset {} ({}): {what}, {when}",
            self.offset, self.reason
        )
    }

    /// The warning of a reader that went round it: "skipped the damaged chunk at offset ...;
    /// those messages are lost".
    pub fn skipped_warning(&self, start_nanos: Option<u64>) -> String {
        format!(
            "skipped the {}; those messages are lost",
            self.describe(start_nanos)
        )
    }
}

/// A channel whose messages cannot be decoded from its schema.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownSchema {
    /// The topic.
    pub topic: String,
    /// The schema name.
    pub type_name: String,
    /// The schema encoding.
    pub encoding: String,
    /// Why it cannot be used.
    pub reason: String,
}

/// What is in a file.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SessionInfo {
    /// The MCAP header's profile (`ros2`).
    pub profile: String,
    /// The MCAP header's library.
    pub library: String,
    /// The channels in id order.
    pub channels: Vec<ChannelInfo>,
    /// The metadata records in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// The attachments in file order.
    pub attachments: Vec<AttachmentInfo>,
    /// Complete chunks.
    pub chunk_count: u64,
    /// Chunk compressions seen (`zstd`, `lz4`, `none`).
    pub compressions: Vec<String>,
    /// Messages in the file.
    pub message_count: u64,
    /// The earliest message log time (ns).
    pub start_time_nanos: Option<u64>,
    /// The latest message log time (ns).
    pub end_time_nanos: Option<u64>,
    /// Whether the summary section was used (otherwise the file was scanned).
    pub from_summary: bool,
    /// How the file ends early, if it does.
    pub truncation: Option<Truncation>,
    /// Complete records that were skipped.
    pub damaged: Vec<Damage>,
    /// Channels whose schema cannot be decoded.
    pub unknown_schemas: Vec<UnknownSchema>,
    /// File size (bytes).
    pub file_size: u64,
}

impl SessionInfo {
    /// The channel of `topic`.
    pub fn channel(&self, topic: &str) -> Option<&ChannelInfo> {
        self.channels.iter().find(|c| c.topic == topic)
    }
}

/// One message as stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawMessage {
    /// The topic.
    pub topic: String,
    /// The channel's type (schema name).
    pub type_name: String,
    /// The per-channel sequence number.
    pub sequence: u32,
    /// Log time (ns).
    pub log_time_nanos: u64,
    /// Publish time (ns).
    pub publish_time_nanos: u64,
    /// The CDR data.
    pub data: Vec<u8>,
}

/// A decoded message with its times.
#[derive(Debug, Clone, PartialEq)]
pub struct Stamped<M> {
    /// Log time (ns).
    pub log_time_nanos: u64,
    /// Publish time (ns).
    pub publish_time_nanos: u64,
    /// The per-channel sequence number.
    pub sequence: u32,
    /// The message.
    pub msg: M,
}

/// The [`SessionInfo`] of a layout.
pub(crate) fn describe(layout: &Layout, file_size: u64) -> SessionInfo {
    let mut unknown_schemas = Vec::new();
    let channels = layout
        .channels
        .iter()
        .map(|c| {
            let schema = layout.schemas.get(&c.schema_id);
            let (type_name, encoding) = schema.map_or((String::new(), String::new()), |s| {
                (s.name.clone(), s.encoding.clone())
            });
            let problem = match schema {
                None => Some("the channel has no schema".to_owned()),
                Some(s) if s.encoding != SCHEMA_ENCODING => {
                    Some(format!("schema encoding is not {SCHEMA_ENCODING}"))
                }
                Some(_) if c.message_encoding != MESSAGE_ENCODING => Some(format!(
                    "message encoding {:?} is not {MESSAGE_ENCODING}",
                    c.message_encoding
                )),
                Some(s) => match std::str::from_utf8(&s.data) {
                    Err(_) => Some("schema text is not UTF-8".to_owned()),
                    Ok(text) => MsgSchema::parse(&s.name, text).err().map(|e| e.to_string()),
                },
            };
            if let Some(reason) = problem {
                unknown_schemas.push(UnknownSchema {
                    topic: c.topic.clone(),
                    type_name: type_name.clone(),
                    encoding: encoding.clone(),
                    reason,
                });
            }
            let st = layout.stats.get(&c.id).copied().unwrap_or_default();
            ChannelInfo {
                id: c.id,
                topic: c.topic.clone(),
                type_name,
                schema_encoding: encoding,
                message_encoding: c.message_encoding.clone(),
                message_count: st.count,
                first_log_time_nanos: st.first.unwrap_or(0),
                last_log_time_nanos: st.last.unwrap_or(0),
            }
        })
        .collect();
    SessionInfo {
        profile: layout.profile.clone(),
        library: layout.library.clone(),
        channels,
        metadata: layout.metadata.clone(),
        attachments: layout
            .attachments
            .iter()
            .map(|a| AttachmentInfo {
                name: a.name.clone(),
                media_type: a.media_type.clone(),
                log_time_nanos: a.log_time,
                len: a.data.len() as u64,
            })
            .collect(),
        chunk_count: layout.chunk_count,
        compressions: layout
            .compressions
            .iter()
            .map(|c| {
                if c.is_empty() {
                    "none".to_owned()
                } else {
                    c.clone()
                }
            })
            .collect(),
        message_count: layout.stats.values().map(|s| s.count).sum(),
        start_time_nanos: layout.start_time,
        end_time_nanos: layout.end_time,
        from_summary: layout.from_summary,
        truncation: layout.truncation.clone(),
        damaged: layout.damaged.clone(),
        unknown_schemas,
        file_size,
    }
}
