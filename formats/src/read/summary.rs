//! Reading a closed file's layout from its summary section (footer, schemas, channels,
//! statistics, chunk/metadata/attachment indexes and the message indexes after each chunk),
//! without decompressing any chunk. Every offset is checked; anything inconsistent makes the
//! caller fall back to the linear scan.

use std::collections::BTreeMap;

use mcap::records::{ChunkIndex, Record, op};

use super::records::{Next, RECORD_PREFIX, RawRecord, next_record, parse_record};
use super::scan::{Block, ChunkContents, Layout, add_plain_record};

const FOOTER_BODY: usize = 8 + 8 + 4;

fn record_at(data: &[u8], offset: u64, limit: usize) -> Result<RawRecord<'_>, String> {
    let at = usize::try_from(offset).map_err(|_| format!("offset {offset} out of range"))?;
    match next_record(data, at) {
        Next::Record(r) if r.end() <= limit => Ok(r),
        _ => Err(format!("no complete record at offset {offset}")),
    }
}

fn u64_at(data: &[u8], at: usize) -> u64 {
    let mut b = [0u8; 8];
    if let Some(s) = data.get(at..at + 8) {
        b.copy_from_slice(s);
    }
    u64::from_le_bytes(b)
}

/// The layout from the summary: `Ok(None)` when the file has no usable footer or summary (or
/// the summary cannot describe every message), `Err` when the summary is inconsistent.
pub(crate) fn from_summary(data: &[u8]) -> Result<Option<Layout>, String> {
    let magic = mcap::MAGIC.len();
    if data.len() < magic + RECORD_PREFIX + FOOTER_BODY + magic
        || !data.starts_with(mcap::MAGIC)
        || !data.ends_with(mcap::MAGIC)
    {
        return Ok(None);
    }
    let footer_pos = data.len() - magic - RECORD_PREFIX - FOOTER_BODY;
    let footer = match next_record(data, footer_pos) {
        Next::Record(r) if r.opcode == op::FOOTER && r.body.len() == FOOTER_BODY => r,
        _ => return Err("no footer record before the end magic".into()),
    };
    let summary_start = u64_at(footer.body, 0);
    let mut crc_bytes = [0u8; 4];
    crc_bytes.copy_from_slice(&footer.body[16..20]);
    let summary_crc = u32::from_le_bytes(crc_bytes);
    if summary_start == 0 {
        return Ok(None);
    }
    let start = usize::try_from(summary_start)
        .ok()
        .filter(|&s| s >= magic && s <= footer_pos)
        .ok_or_else(|| format!("summary start {summary_start} is outside the file"))?;
    if summary_crc != 0 {
        let crc = super::records::crc32(&data[start..footer_pos + RECORD_PREFIX + 16]);
        if crc != summary_crc {
            return Err(format!(
                "summary CRC {summary_crc:08x} does not match {crc:08x}"
            ));
        }
    }

    let mut layout = Layout {
        from_summary: true,
        ..Layout::default()
    };
    let mut stats = None;
    let mut chunks: Vec<ChunkIndex> = Vec::new();
    let mut metadata_offsets = Vec::new();
    let mut attachment_offsets = Vec::new();
    let mut pos = start;
    while pos < footer_pos {
        let rec = record_at(data, pos as u64, footer_pos)?;
        pos = rec.end();
        let parsed = parse_record(rec.opcode, rec.body)
            .map_err(|e| format!("summary record at {}: {e}", rec.offset))?;
        match parsed {
            Record::Statistics(s) => stats = Some(s),
            Record::ChunkIndex(c) => chunks.push(c),
            Record::MetadataIndex(m) => metadata_offsets.push(m.offset),
            Record::AttachmentIndex(a) => attachment_offsets.push(a.offset),
            Record::Schema { .. } | Record::Channel(_) => add_plain_record(&mut layout, &rec),
            _ => {}
        }
    }
    let Some(stats) = stats else { return Ok(None) };
    if stats.message_count > 0 && chunks.is_empty() {
        return Ok(None);
    }

    let header = record_at(data, magic as u64, start)?;
    if header.opcode != op::HEADER {
        return Err("the first record is not a header".into());
    }
    add_plain_record(&mut layout, &header);
    for (offset, want) in metadata_offsets
        .iter()
        .map(|o| (o, op::METADATA))
        .chain(attachment_offsets.iter().map(|o| (o, op::ATTACHMENT)))
    {
        let rec = record_at(data, *offset, start)?;
        if rec.opcode != want {
            return Err(format!(
                "index points at a {} record at {offset}",
                super::scan::record_name(rec.opcode)
            ));
        }
        let before = layout.damaged.len();
        add_plain_record(&mut layout, &rec);
        if let Some(d) = layout.damaged.get(before) {
            return Err(d.to_string());
        }
    }

    chunks.sort_by_key(|c| c.chunk_start_offset);
    let mut times: BTreeMap<u16, (u64, u64)> = BTreeMap::new();
    for c in &chunks {
        let rec = record_at(data, c.chunk_start_offset, start)?;
        if rec.opcode != op::CHUNK || (rec.end() - rec.offset) as u64 != c.chunk_length {
            return Err(format!(
                "chunk index does not match the record at {}",
                c.chunk_start_offset
            ));
        }
        let channels = (!c.message_index_offsets.is_empty())
            .then(|| c.message_index_offsets.keys().copied().collect());
        let mut contents = ChunkContents {
            start_time: Some(c.message_start_time),
            end_time: Some(c.message_end_time),
            counts: BTreeMap::new(),
        };
        layout.compressions.insert(c.compression.clone());
        let index_end = (rec.end() as u64).saturating_add(c.message_index_length);
        let index_end = usize::try_from(index_end)
            .ok()
            .filter(|&e| e <= start)
            .ok_or("message index runs past the data")?;
        let mut at = rec.end();
        while at < index_end {
            let idx = record_at(data, at as u64, index_end)?;
            at = idx.end();
            if let Ok(Record::MessageIndex(mi)) = parse_record(idx.opcode, idx.body) {
                *contents.counts.entry(mi.channel_id).or_default() += mi.records.len() as u64;
                for e in &mi.records {
                    let t = times
                        .entry(mi.channel_id)
                        .or_insert((e.log_time, e.log_time));
                    t.0 = t.0.min(e.log_time);
                    t.1 = t.1.max(e.log_time);
                }
            }
        }
        layout.blocks.push(Block::Chunk {
            offset: rec.offset,
            channels,
            contents,
        });
    }
    layout.chunk_count = chunks.len() as u64;
    for (&id, &count) in &stats.channel_message_counts {
        let s = layout.stats.entry(id).or_default();
        s.count = count;
        if let Some(&(first, last)) = times.get(&id) {
            s.first = Some(first);
            s.last = Some(last);
        }
    }
    if stats.message_count > 0 {
        layout.start_time = Some(stats.message_start_time);
        layout.end_time = Some(stats.message_end_time);
    }
    Ok(Some(layout))
}
