//! The layout of a file (header, schemas, channels, metadata, attachments and where the
//! messages are) and the linear scan that finds it in any readable file: every record in
//! order up to the end or to the first incomplete record, chunks decoded and CRC-checked (a
//! bad chunk is reported and skipped), the readable prefix of an incomplete last chunk kept.

use std::collections::{BTreeMap, BTreeSet};
use std::ops::Range;

use mcap::records::{MessageHeader, Record, op};

use super::info::{Damage, Truncation};
use super::records::{
    ChannelRec, ChunkItem, Next, RECORD_PREFIX, RawRecord, SchemaRec, attachment_data, chunk_head,
    chunk_item, decode_chunk, decode_partial_chunk, next_record, parse_record,
};

/// What a chunk's header and message indexes say it holds (for a chunk that turns out damaged).
#[derive(Debug, Clone, Default)]
pub(crate) struct ChunkContents {
    pub start_time: Option<u64>,
    pub end_time: Option<u64>,
    /// Messages per channel id, from the message indexes after the chunk.
    pub counts: BTreeMap<u16, u64>,
}

impl ChunkContents {
    /// The times from a chunk record's body (its first 16 bytes).
    pub fn from_head(body: &[u8]) -> Self {
        let u64_at = |at: usize| {
            body.get(at..at + 8)
                .and_then(|b| b.try_into().ok())
                .map(u64::from_le_bytes)
        };
        Self {
            start_time: u64_at(0),
            end_time: u64_at(8),
            counts: BTreeMap::new(),
        }
    }

    /// Adds a message index record's entries.
    pub fn add_index(&mut self, body: &[u8]) {
        if let Ok(Record::MessageIndex(mi)) = parse_record(op::MESSAGE_INDEX, body) {
            *self.counts.entry(mi.channel_id).or_default() += mi.records.len() as u64;
        }
    }
}

/// Where messages are stored.
#[derive(Debug, Clone)]
pub(crate) enum Block {
    /// A complete chunk record at `offset`; `channels` are the channels it holds, if known;
    /// `contents` what its header and indexes say it holds.
    Chunk {
        offset: usize,
        channels: Option<BTreeSet<u16>>,
        contents: ChunkContents,
    },
    /// The incomplete chunk at `offset` that runs to the end of the file.
    Partial { offset: usize },
    /// A message record outside chunks.
    Loose { offset: usize, end: usize },
}

/// An attachment and where its data is in the file.
#[derive(Debug, Clone)]
pub(crate) struct AttachmentRef {
    pub name: String,
    pub media_type: String,
    pub log_time: u64,
    pub create_time: u64,
    pub data: Range<usize>,
}

/// Messages and times of one channel.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ChanStats {
    pub count: u64,
    pub first: Option<u64>,
    pub last: Option<u64>,
}

impl ChanStats {
    pub fn add(&mut self, log_time: u64) {
        self.count += 1;
        self.first = Some(self.first.map_or(log_time, |f| f.min(log_time)));
        self.last = Some(self.last.map_or(log_time, |l| l.max(log_time)));
    }
}

/// Everything known about a file's contents.
#[derive(Debug, Clone, Default)]
pub(crate) struct Layout {
    pub profile: String,
    pub library: String,
    pub schemas: BTreeMap<u16, SchemaRec>,
    pub channels: Vec<ChannelRec>,
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    pub attachments: Vec<AttachmentRef>,
    pub blocks: Vec<Block>,
    pub stats: BTreeMap<u16, ChanStats>,
    pub chunk_count: u64,
    pub compressions: BTreeSet<String>,
    pub damaged: Vec<Damage>,
    /// Chunks the scan found damaged (offset, reason, what they held).
    pub damaged_chunks: Vec<(usize, String, ChunkContents)>,
    pub truncation: Option<Truncation>,
    pub from_summary: bool,
    /// Messages read from an incomplete last chunk.
    pub partial_messages: u64,
    /// Whether the data section's end record was read.
    pub data_end_seen: bool,
    pub start_time: Option<u64>,
    pub end_time: Option<u64>,
}

impl Layout {
    pub fn add_schema(&mut self, s: SchemaRec) {
        self.schemas.entry(s.id).or_insert(s);
    }

    pub fn add_channel(&mut self, c: ChannelRec) {
        if !self.channels.iter().any(|o| o.id == c.id) {
            self.channels.push(c);
        }
    }

    fn add_message(&mut self, h: &MessageHeader) {
        self.stats.entry(h.channel_id).or_default().add(h.log_time);
        let t = h.log_time;
        self.start_time = Some(self.start_time.map_or(t, |s| s.min(t)));
        self.end_time = Some(self.end_time.map_or(t, |e| e.max(t)));
    }

    /// Adds the records of a chunk; returns the channels of its messages and how many there were.
    fn add_items(&mut self, items: Vec<ChunkItem>) -> (BTreeSet<u16>, u64) {
        let mut channels = BTreeSet::new();
        let mut n = 0;
        for item in items {
            match item {
                ChunkItem::Schema(s) => self.add_schema(s),
                ChunkItem::Channel(c) => self.add_channel(c),
                ChunkItem::Message(m) => {
                    channels.insert(m.header.channel_id);
                    self.add_message(&m.header);
                    n += 1;
                }
            }
        }
        (channels, n)
    }

    fn damage(&mut self, offset: usize, record: &str, reason: impl std::fmt::Display) {
        self.damaged.push(Damage {
            offset: offset as u64,
            record: record.to_owned(),
            reason: reason.to_string(),
        });
    }
}

/// The name of a record kind, for messages.
pub(crate) fn record_name(opcode: u8) -> &'static str {
    match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        _ => "unknown",
    }
}

/// Handles one complete top-level record that is not a chunk, a footer or data end.
pub(crate) fn add_plain_record(layout: &mut Layout, rec: &RawRecord<'_>) {
    let parsed = match parse_record(rec.opcode, rec.body) {
        Ok(r) => r,
        Err(e) => return layout.damage(rec.offset, record_name(rec.opcode), e),
    };
    match parsed {
        Record::Header(h) => {
            layout.profile = h.profile;
            layout.library = h.library;
        }
        Record::Metadata(m) => layout.metadata.push((m.name, m.metadata)),
        Record::Attachment { header, .. } => {
            if let Some((start, len)) = attachment_data(rec.body) {
                let start = rec.offset + RECORD_PREFIX + start;
                layout.attachments.push(AttachmentRef {
                    name: header.name,
                    media_type: header.media_type,
                    log_time: header.log_time,
                    create_time: header.create_time,
                    data: start..start + len,
                });
            }
        }
        Record::Message { header, .. } => {
            layout.add_message(&header);
            layout.blocks.push(Block::Loose {
                offset: rec.offset,
                end: rec.end(),
            });
        }
        other => match chunk_item(other) {
            Some(ChunkItem::Schema(s)) => layout.add_schema(s),
            Some(ChunkItem::Channel(c)) => layout.add_channel(c),
            _ => {}
        },
    }
}

/// Scans the whole readable part of `data`. Errors only when `data` is not MCAP at all.
pub(crate) fn scan(data: &[u8]) -> Result<Layout, String> {
    if data.len() < mcap::MAGIC.len() {
        return Err(format!("{} bytes, shorter than the MCAP magic", data.len()));
    }
    if !data.starts_with(mcap::MAGIC) {
        return Err("it does not start with the MCAP magic".into());
    }
    let mut layout = Layout::default();
    let mut pos = mcap::MAGIC.len();
    let mut in_summary = false;
    // The last chunk's contents (the message indexes after it are its): (block or damaged
    // entry, is damaged).
    let mut last_chunk: Option<(usize, bool)> = None;
    let truncate = |layout: &mut Layout, at: usize, reason: String| {
        layout.truncation = Some(Truncation {
            bytes_readable: at as u64,
            bytes_total: data.len() as u64,
            reason,
        });
    };
    loop {
        let rec = match next_record(data, pos) {
            Next::Record(r) => r,
            Next::End => {
                truncate(
                    &mut layout,
                    pos,
                    "the file ends without a footer (it was not closed)".into(),
                );
                break;
            }
            Next::Incomplete { opcode, claimed } => {
                let have = data.len() - pos;
                let claimed = claimed.map_or("?".into(), |c| {
                    c.saturating_add(RECORD_PREFIX as u64).to_string()
                });
                let name = opcode.map_or("unknown", record_name);
                let mut reason =
                    format!("incomplete {name} record at offset {pos} ({have} of {claimed} bytes)");
                if opcode == Some(op::CHUNK) && !in_summary {
                    let body = data.get(pos + RECORD_PREFIX..).unwrap_or_default();
                    let (items, why) = decode_partial_chunk(body);
                    let (_, n) = layout.add_items(items);
                    layout.partial_messages = n;
                    if let Some(head) = chunk_head(body) {
                        layout.compressions.insert(head.compression);
                    }
                    layout.blocks.push(Block::Partial { offset: pos });
                    reason.push_str(&format!("; {n} complete messages read from it, then {why}"));
                }
                truncate(&mut layout, pos, reason);
                break;
            }
        };
        pos = rec.end();
        match rec.opcode {
            op::CHUNK => match decode_chunk(&rec, data) {
                Ok(items) => {
                    let (channels, _) = layout.add_items(items);
                    if let Some(head) = chunk_head(rec.body) {
                        layout.compressions.insert(head.compression);
                    }
                    layout.chunk_count += 1;
                    last_chunk = Some((layout.blocks.len(), false));
                    layout.blocks.push(Block::Chunk {
                        offset: rec.offset,
                        channels: Some(channels),
                        contents: ChunkContents::from_head(rec.body),
                    });
                }
                Err(e) => {
                    layout.damage(rec.offset, "chunk", &e);
                    last_chunk = Some((layout.damaged_chunks.len(), true));
                    layout.damaged_chunks.push((
                        rec.offset,
                        e.to_string(),
                        ChunkContents::from_head(rec.body),
                    ));
                }
            },
            op::MESSAGE_INDEX if !in_summary => match last_chunk {
                Some((k, true)) => {
                    if let Some(d) = layout.damaged_chunks.get_mut(k) {
                        d.2.add_index(rec.body);
                    }
                }
                Some((k, false)) => {
                    if let Some(Block::Chunk { contents, .. }) = layout.blocks.get_mut(k) {
                        contents.add_index(rec.body);
                    }
                }
                None => {}
            },
            op::DATA_END => {
                in_summary = true;
                layout.data_end_seen = true;
            }
            op::FOOTER => {
                if data.get(pos..) != Some(mcap::MAGIC) {
                    truncate(
                        &mut layout,
                        pos,
                        "the end magic after the footer is missing or wrong".into(),
                    );
                }
                break;
            }
            op::MESSAGE_INDEX
            | op::CHUNK_INDEX
            | op::ATTACHMENT_INDEX
            | op::METADATA_INDEX
            | op::STATISTICS
            | op::SUMMARY_OFFSET => {}
            op::MESSAGE if in_summary => {}
            _ => add_plain_record(&mut layout, &rec),
        }
    }
    Ok(layout)
}
