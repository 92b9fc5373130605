//! `SessionReader`: opens a session file (held in memory), describes it ([`SessionInfo`]) and
//! hands out its messages raw, decoded into the message structs, or decoded dynamically from
//! the file's own schemas. A closed file is described from its summary; a file without one
//! (a crash, a cut copy) is scanned, and what is missing is reported, not an error.

mod info;
mod records;
mod scan;
mod summary;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

pub use info::{
    AttachmentInfo, ChannelInfo, Damage, RawMessage, SessionInfo, Stamped, Truncation,
    UnknownSchema,
};
pub(crate) use records::{ChannelRec, MsgRec};
pub(crate) use scan::Layout;

use crate::cdr;
use crate::dynamic::{MsgSchema, Value};
use crate::error::{FormatsError, Result};
use crate::metadata::{RECORDING_STATS, RecordingStats, SESSION_METADATA, SessionMetadata};
use crate::msgs::RosMessage;
use crate::schema::SCHEMA_ENCODING;
use records::{Next, next_record, parse_record};
use scan::Block;

/// How to open a file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// Scan every record (checking every chunk's CRC) even when the file has a summary.
    pub force_scan: bool,
}

/// A session file opened for reading.
pub struct SessionReader {
    name: String,
    data: Vec<u8>,
    layout: Layout,
    info: SessionInfo,
}

impl std::fmt::Debug for SessionReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SessionReader")
            .field("name", &self.name)
            .field("info", &self.info)
            .finish()
    }
}

impl SessionReader {
    /// Opens `path` (read into memory).
    pub fn open(path: &Path) -> Result<Self> {
        Self::open_with(path, ReadOptions::default())
    }

    /// Opens `path` with `options`.
    pub fn open_with(path: &Path, options: ReadOptions) -> Result<Self> {
        let data = std::fs::read(path).map_err(|e| FormatsError::io(path, e))?;
        Self::from_bytes_with(path.display().to_string(), data, options)
    }

    /// Reads a file already in memory; `name` names it in messages.
    pub fn from_bytes(name: impl Into<String>, data: Vec<u8>) -> Result<Self> {
        Self::from_bytes_with(name, data, ReadOptions::default())
    }

    /// [`Self::from_bytes`] with `options`.
    pub fn from_bytes_with(
        name: impl Into<String>,
        data: Vec<u8>,
        options: ReadOptions,
    ) -> Result<Self> {
        let name = name.into();
        let mut note = None;
        let summary = if options.force_scan {
            None
        } else {
            summary::from_summary(&data).unwrap_or_else(|e| {
                note = Some(e);
                None
            })
        };
        let mut layout = match summary {
            Some(l) => l,
            None => scan::scan(&data).map_err(|reason| FormatsError::NotMcap {
                file: name.clone(),
                reason,
            })?,
        };
        if let Some(reason) = note {
            layout.damaged.insert(
                0,
                Damage {
                    offset: 0,
                    record: "summary".into(),
                    reason,
                },
            );
        }
        layout.channels.sort_by_key(|c| c.id);
        let info = info::describe(&layout, data.len() as u64);
        Ok(Self {
            name,
            data,
            layout,
            info,
        })
    }

    /// What is in the file.
    pub fn info(&self) -> &SessionInfo {
        &self.info
    }

    /// How the file ends early, if it does (same as `info().truncation`).
    pub fn truncation(&self) -> Option<&Truncation> {
        self.info.truncation.as_ref()
    }

    /// The entries of the first metadata record named `name`.
    pub fn metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.layout
            .metadata
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }

    /// The `session` metadata record, if present.
    pub fn session_metadata(&self) -> Option<Result<SessionMetadata>> {
        self.metadata(SESSION_METADATA)
            .map(SessionMetadata::from_entries)
    }

    /// The `recording_stats` metadata record, if present.
    pub fn recording_stats(&self) -> Option<Result<RecordingStats>> {
        self.metadata(RECORDING_STATS)
            .map(RecordingStats::from_entries)
    }

    /// The data of the first attachment named `name`.
    pub fn attachment(&self, name: &str) -> Option<Vec<u8>> {
        let a = self.layout.attachments.iter().find(|a| a.name == name)?;
        self.data.get(a.data.clone()).map(<[u8]>::to_vec)
    }

    fn channel(&self, topic: &str) -> Result<&ChannelRec> {
        self.layout
            .channels
            .iter()
            .find(|c| c.topic == topic)
            .ok_or_else(|| FormatsError::UnknownTopic {
                topic: topic.to_owned(),
                file: self.name.clone(),
            })
    }

    /// The messages of `topics` (every topic if empty) merged in log-time order; messages with
    /// equal log times stay in file order.
    pub fn raw_messages(&self, topics: &[&str]) -> Result<Vec<RawMessage>> {
        let wanted: Option<BTreeSet<u16>> = if topics.is_empty() {
            None
        } else {
            Some(
                topics
                    .iter()
                    .map(|t| self.channel(t).map(|c| c.id))
                    .collect::<Result<_>>()?,
            )
        };
        let mut out = Vec::new();
        self.for_each_message(wanted.as_ref(), &mut |m| {
            let (topic, type_name) = self.topic_and_type(m.header.channel_id);
            out.push(RawMessage {
                topic,
                type_name,
                sequence: m.header.sequence,
                log_time_nanos: m.header.log_time,
                publish_time_nanos: m.header.publish_time,
                data: m.data,
            });
        })?;
        out.sort_by_key(|m| m.log_time_nanos);
        Ok(out)
    }

    fn topic_and_type(&self, channel_id: u16) -> (String, String) {
        let Some(c) = self.layout.channels.iter().find(|c| c.id == channel_id) else {
            return (String::new(), String::new());
        };
        let ty = self
            .layout
            .schemas
            .get(&c.schema_id)
            .map(|s| s.name.clone())
            .unwrap_or_default();
        (c.topic.clone(), ty)
    }

    /// The messages of `topic` decoded as `M`, in log-time order. The channel's type must be
    /// `M`'s.
    pub fn decoded<M: RosMessage>(&self, topic: &str) -> Result<Vec<Stamped<M>>> {
        let c = self.channel(topic)?;
        let found = self
            .layout
            .schemas
            .get(&c.schema_id)
            .map(|s| s.name.as_str())
            .unwrap_or("");
        if !same_type(found, M::TYPE_NAME) {
            return Err(FormatsError::TypeMismatch {
                topic: topic.to_owned(),
                expected: M::TYPE_NAME.to_owned(),
                found: found.to_owned(),
            });
        }
        self.raw_messages(&[topic])?
            .into_iter()
            .map(|m| {
                let msg = cdr::decode::<M>(&m.data)
                    .map_err(|e| cdr::with_context(e, topic, m.sequence))?;
                Ok(Stamped {
                    log_time_nanos: m.log_time_nanos,
                    publish_time_nanos: m.publish_time_nanos,
                    sequence: m.sequence,
                    msg,
                })
            })
            .collect()
    }

    /// The parsed schema the file carries for `topic`.
    pub fn schema(&self, topic: &str) -> Result<MsgSchema> {
        let c = self.channel(topic)?;
        let unknown = |type_name: &str, encoding: &str| FormatsError::UnknownSchema {
            topic: topic.to_owned(),
            type_name: type_name.to_owned(),
            encoding: encoding.to_owned(),
        };
        let s = self
            .layout
            .schemas
            .get(&c.schema_id)
            .ok_or_else(|| unknown("", ""))?;
        if s.encoding != SCHEMA_ENCODING {
            return Err(unknown(&s.name, &s.encoding));
        }
        let text = std::str::from_utf8(&s.data).map_err(|_| unknown(&s.name, &s.encoding))?;
        MsgSchema::parse(&s.name, text)
    }

    /// The messages of `topic` decoded with the file's own schema, in log-time order.
    pub fn decoded_dynamic(&self, topic: &str) -> Result<Vec<Stamped<Value>>> {
        let schema = self.schema(topic)?;
        self.raw_messages(&[topic])?
            .into_iter()
            .map(|m| {
                let msg = schema.decode(&m.data).map_err(|e| FormatsError::Cdr {
                    topic: topic.to_owned(),
                    type_name: m.type_name.clone(),
                    sequence: Some(m.sequence),
                    reason: e.to_string(),
                })?;
                Ok(Stamped {
                    log_time_nanos: m.log_time_nanos,
                    publish_time_nanos: m.publish_time_nanos,
                    sequence: m.sequence,
                    msg,
                })
            })
            .collect()
    }

    /// The file's layout (for `recover`).
    pub(crate) fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The data of an attachment of the layout.
    pub(crate) fn attachment_bytes(&self, range: std::ops::Range<usize>) -> &[u8] {
        self.data.get(range).unwrap_or_default()
    }

    /// Calls `f` with every message (of the `wanted` channels) in file order.
    pub(crate) fn for_each_message(
        &self,
        wanted: Option<&BTreeSet<u16>>,
        f: &mut dyn FnMut(MsgRec),
    ) -> Result<()> {
        let keep = |id: u16| wanted.is_none_or(|w| w.contains(&id));
        for block in &self.layout.blocks {
            let items = match block {
                Block::Chunk {
                    offset, channels, ..
                } => {
                    if channels
                        .as_ref()
                        .is_some_and(|c| !c.iter().any(|&id| keep(id)))
                    {
                        continue;
                    }
                    let rec = match next_record(&self.data, *offset) {
                        Next::Record(r) => r,
                        _ => return Err(self.chunk_error(*offset, mcap::McapError::UnexpectedEof)),
                    };
                    records::decode_chunk(&rec, &self.data)
                        .map_err(|e| self.chunk_error(*offset, e))?
                }
                Block::Partial { offset } => {
                    let body = self
                        .data
                        .get(offset + records::RECORD_PREFIX..)
                        .unwrap_or_default();
                    records::decode_partial_chunk(body).0
                }
                Block::Loose { offset, end } => {
                    let body = self
                        .data
                        .get(offset + records::RECORD_PREFIX..*end)
                        .unwrap_or_default();
                    match parse_record(mcap::records::op::MESSAGE, body) {
                        Ok(r) => records::chunk_item(r).into_iter().collect(),
                        Err(e) => return Err(self.chunk_error(*offset, e)),
                    }
                }
            };
            for item in items {
                if let records::ChunkItem::Message(m) = item {
                    if keep(m.header.channel_id) {
                        f(m);
                    }
                }
            }
        }
        Ok(())
    }

    fn chunk_error(&self, offset: usize, e: mcap::McapError) -> FormatsError {
        FormatsError::mcap(format!("{}: record at offset {offset}", self.name), e)
    }
}

/// Whether two type names (`pkg/msg/Type` or `pkg/Type`) name the same type.
fn same_type(a: &str, b: &str) -> bool {
    use crate::dynamic::parse::normalize_type_name;
    match (normalize_type_name(a), normalize_type_name(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}
