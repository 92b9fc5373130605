//! `SessionReader`: opens a session file (held in memory), describes it ([`SessionInfo`]) and
//! hands out its messages raw, decoded into the message structs, or decoded dynamically from
//! the file's own schemas. A closed file is described from its summary; a file without one
//! (a crash, a cut copy) is scanned, and what is missing is reported, not an error. A chunk
//! that cannot be read (a bad CRC) is found by [`SessionReader::damaged_chunks`] before the
//! first message is handed out and skipped, with what it held; [`ReadOptions::strict`]
//! refuses such a file instead.

mod info;
mod records;
mod scan;
mod summary;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::OnceLock;

pub use info::{
    AttachmentInfo, ChannelInfo, Damage, DamagedChunk, RawMessage, SessionInfo, Stamped,
    Truncation, UnknownSchema,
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
    /// Refuse to hand out messages from a file with a damaged chunk (instead of skipping the
    /// chunk): [`FormatsError::BadInput`] naming the chunks.
    pub strict: bool,
}

/// A session file opened for reading.
pub struct SessionReader {
    name: String,
    data: Vec<u8>,
    layout: Layout,
    info: SessionInfo,
    options: ReadOptions,
    /// Every damaged chunk, found on first use (each chunk decoded once, its CRC checked).
    damaged_chunks: OnceLock<Vec<DamagedChunk>>,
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
            options,
            damaged_chunks: OnceLock::new(),
        })
    }

    /// The chunks whose messages cannot be read, with what they held, in file order. The
    /// first call checks every chunk a summary pointed to (decompressing it and checking its
    /// CRC, at a few hundred MB/s); a scanned file's were checked as it was scanned.
    pub fn damaged_chunks(&self) -> &[DamagedChunk] {
        self.damaged_chunks
            .get_or_init(|| self.find_damaged_chunks())
    }

    fn find_damaged_chunks(&self) -> Vec<DamagedChunk> {
        let topic = |id: u16| {
            self.layout
                .channels
                .iter()
                .find(|c| c.id == id)
                .map_or_else(|| format!("channel {id}"), |c| c.topic.clone())
        };
        let damaged =
            |offset: usize, reason: String, contents: &scan::ChunkContents| DamagedChunk {
                offset: offset as u64,
                reason,
                start_time_nanos: contents.start_time,
                end_time_nanos: contents.end_time,
                messages: contents
                    .counts
                    .iter()
                    .map(|(&id, &n)| (topic(id), n))
                    .collect(),
            };
        let mut out: Vec<DamagedChunk> = self
            .layout
            .damaged_chunks
            .iter()
            .map(|(offset, reason, contents)| damaged(*offset, reason.clone(), contents))
            .collect();
        if self.layout.from_summary {
            for block in &self.layout.blocks {
                if let Block::Chunk {
                    offset, contents, ..
                } = block
                {
                    let result = match next_record(&self.data, *offset) {
                        Next::Record(r) => records::verify_chunk(&r, &self.data),
                        _ => Err(mcap::McapError::UnexpectedEof),
                    };
                    if let Err(e) = result {
                        out.push(damaged(*offset, e.to_string(), contents));
                    }
                }
            }
        }
        out.sort_by_key(|d| d.offset);
        out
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
    ///
    /// Damaged chunks are skipped ([`Self::damaged_chunks`] says what they held), or with
    /// [`ReadOptions::strict`] refused before any message is handed out.
    pub(crate) fn for_each_message(
        &self,
        wanted: Option<&BTreeSet<u16>>,
        f: &mut dyn FnMut(MsgRec),
    ) -> Result<()> {
        let keep = |id: u16| wanted.is_none_or(|w| w.contains(&id));
        let damaged = self.damaged_chunks();
        if self.options.strict && !damaged.is_empty() {
            let start = self.info.start_time_nanos;
            let what: Vec<String> = damaged.iter().map(|d| d.describe(start)).collect();
            return Err(FormatsError::BadInput {
                file: self.name.clone().into(),
                reason: format!(
                    "refused (strict reading) for {} {}: {}",
                    damaged.len(),
                    if damaged.len() == 1 {
                        "damaged chunk"
                    } else {
                        "damaged chunks"
                    },
                    what.join("; ")
                ),
            });
        }
        for block in &self.layout.blocks {
            let items = match block {
                Block::Chunk {
                    offset, channels, ..
                } => {
                    if channels
                        .as_ref()
                        .is_some_and(|c| !c.iter().any(|&id| keep(id)))
                        || damaged.iter().any(|d| d.offset == *offset as u64)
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
