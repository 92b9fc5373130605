//! Low-level MCAP record access on an in-memory file: walking top-level records with every
//! length checked, parsing record bodies without letting a malformed body panic the parser,
//! and decoding chunks (whole, with CRC check, or the readable prefix of an incomplete one).

use std::collections::BTreeMap;

use mcap::records::{MessageHeader, Record, op};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{McapError, McapResult};

/// Opcode (1) and record length (8).
pub(crate) const RECORD_PREFIX: usize = 9;

/// One top-level record: its offset in the file, opcode and body.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RawRecord<'a> {
    pub offset: usize,
    pub opcode: u8,
    pub body: &'a [u8],
}

impl RawRecord<'_> {
    /// The offset just after this record.
    pub fn end(&self) -> usize {
        self.offset + RECORD_PREFIX + self.body.len()
    }
}

/// The outcome of reading the record at an offset.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Next<'a> {
    /// A complete record.
    Record(RawRecord<'a>),
    /// The offset is the end of the data.
    End,
    /// A record starts here but does not fit in the data.
    Incomplete {
        /// The opcode, if its byte is present.
        opcode: Option<u8>,
        /// The length the record claims, if present.
        claimed: Option<u64>,
    },
}

/// Reads the record at `pos` of `data`.
pub(crate) fn next_record(data: &[u8], pos: usize) -> Next<'_> {
    let rest = data.get(pos..).unwrap_or_default();
    if rest.is_empty() {
        return Next::End;
    }
    let Some((prefix, after)) = rest.split_first_chunk::<RECORD_PREFIX>() else {
        return Next::Incomplete {
            opcode: Some(rest[0]),
            claimed: None,
        };
    };
    let opcode = prefix[0];
    let mut len_bytes = [0u8; 8];
    len_bytes.copy_from_slice(&prefix[1..]);
    let len = u64::from_le_bytes(len_bytes);
    match usize::try_from(len).ok().filter(|&l| l <= after.len()) {
        Some(l) => Next::Record(RawRecord {
            offset: pos,
            opcode,
            body: &after[..l],
        }),
        None => Next::Incomplete {
            opcode: Some(opcode),
            claimed: Some(len),
        },
    }
}

/// A little-endian cursor for checking record layouts.
struct Fields<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Fields<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.pos.checked_add(n)?;
        let out = self.data.get(self.pos..end)?;
        self.pos = end;
        Some(out)
    }
    fn u32(&mut self) -> Option<u32> {
        self.take(4)
            .and_then(|b| b.try_into().ok())
            .map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8)
            .and_then(|b| b.try_into().ok())
            .map(u64::from_le_bytes)
    }
    fn string(&mut self) -> Option<&'a [u8]> {
        let n = self.u32()? as usize;
        self.take(n)
    }
}

/// Where an attachment body's data is: `(start, len)` within the body, if the layout fits.
pub(crate) fn attachment_data(body: &[u8]) -> Option<(usize, usize)> {
    let mut f = Fields { data: body, pos: 0 };
    f.take(16)?;
    f.string()?;
    f.string()?;
    let len = usize::try_from(f.u64()?).ok()?;
    let start = f.pos;
    f.take(len)?;
    f.take(4)?;
    Some((start, len))
}

/// Parses a record body like `mcap::parse_record`, after checking the layouts that parser
/// would slice without checking (attachments).
pub(crate) fn parse_record(opcode: u8, body: &[u8]) -> McapResult<Record<'_>> {
    if opcode == op::ATTACHMENT && attachment_data(body).is_none() {
        return Err(McapError::BadAttachmentLength {
            header: 0,
            available: body.len() as u64,
        });
    }
    mcap::parse_record(opcode, body)
}

/// An owned schema record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct SchemaRec {
    pub id: u16,
    pub name: String,
    pub encoding: String,
    pub data: Vec<u8>,
}

/// An owned channel record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ChannelRec {
    pub id: u16,
    pub schema_id: u16,
    pub topic: String,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
}

/// An owned message record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct MsgRec {
    pub header: MessageHeader,
    pub data: Vec<u8>,
}

/// A record found inside a chunk.
#[derive(Debug, Clone)]
pub(crate) enum ChunkItem {
    Schema(SchemaRec),
    Channel(ChannelRec),
    Message(MsgRec),
}

/// Converts a parsed record into a chunk item (other record kinds give `None`).
pub(crate) fn chunk_item(record: Record<'_>) -> Option<ChunkItem> {
    Some(match record {
        Record::Schema { header, data } => ChunkItem::Schema(SchemaRec {
            id: header.id,
            name: header.name,
            encoding: header.encoding,
            data: data.into_owned(),
        }),
        Record::Channel(c) => ChunkItem::Channel(ChannelRec {
            id: c.id,
            schema_id: c.schema_id,
            topic: c.topic,
            message_encoding: c.message_encoding,
            metadata: c.metadata,
        }),
        Record::Message { header, data } => ChunkItem::Message(MsgRec {
            header,
            data: data.into_owned(),
        }),
        _ => return None,
    })
}

/// The chunk header fields needed here, read from the start of a chunk body.
#[derive(Debug, Clone)]
pub(crate) struct ChunkHead {
    pub uncompressed_size: u64,
    pub compression: String,
    /// Length of the header within the body.
    pub header_len: usize,
}

/// Reads the chunk header at the start of `body` (which may be cut short after the header).
pub(crate) fn chunk_head(body: &[u8]) -> Option<ChunkHead> {
    let mut f = Fields { data: body, pos: 0 };
    f.take(16)?;
    let uncompressed_size = f.u64()?;
    f.take(4)?;
    let compression = String::from_utf8(f.string()?.to_vec()).ok()?;
    f.take(8)?;
    Some(ChunkHead {
        uncompressed_size,
        compression,
        header_len: f.pos,
    })
}

/// The record-size limit for reading a chunk of `compressed` bytes that claims `uncompressed`.
fn record_limit(compressed: usize, uncompressed: Option<u64>) -> usize {
    const FLOOR: usize = 64 << 20;
    const CAP: usize = 2 << 30;
    let by_ratio = compressed.saturating_mul(256).clamp(FLOOR, CAP);
    match uncompressed.and_then(|u| usize::try_from(u).ok()) {
        Some(u) => by_ratio.min(u.max(1)),
        None => by_ratio,
    }
}

/// Streams the records of `bytes` (one chunk record with its prefix) through the mcap linear
/// reader, calling `f` for each; returns the first error.
fn stream_chunk(bytes: &[u8], limit: usize, f: &mut dyn FnMut(ChunkItem)) -> McapResult<()> {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(limit),
    );
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        match event? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { data, opcode } => {
                if let Some(item) = chunk_item(parse_record(opcode, data)?) {
                    f(item);
                }
            }
        }
    }
    Ok(())
}

/// Decodes a complete chunk record, checking its CRC: all of its records, or an error.
pub(crate) fn decode_chunk(rec: &RawRecord<'_>, whole_file: &[u8]) -> McapResult<Vec<ChunkItem>> {
    let head = chunk_head(rec.body).ok_or(McapError::UnexpectedEoc)?;
    let bytes = whole_file
        .get(rec.offset..rec.end())
        .ok_or(McapError::UnexpectedEof)?;
    let limit = record_limit(rec.body.len(), Some(head.uncompressed_size));
    let mut items = Vec::new();
    stream_chunk(bytes, limit, &mut |item| items.push(item))?;
    Ok(items)
}

/// Checks a complete chunk record: its data decompresses, its CRC matches, and its records
/// parse (what [`decode_chunk`] does, without keeping them).
pub(crate) fn verify_chunk(rec: &RawRecord<'_>, whole_file: &[u8]) -> McapResult<()> {
    let head = chunk_head(rec.body).ok_or(McapError::UnexpectedEoc)?;
    let bytes = whole_file
        .get(rec.offset..rec.end())
        .ok_or(McapError::UnexpectedEof)?;
    let limit = record_limit(rec.body.len(), Some(head.uncompressed_size));
    stream_chunk(bytes, limit, &mut |_| {})
}

/// Decodes what can be read of an incomplete chunk whose body starts at `body` (everything up
/// to the end of the file): the complete records before the data runs out, and why it stopped.
pub(crate) fn decode_partial_chunk(body: &[u8]) -> (Vec<ChunkItem>, String) {
    let Some(head) = chunk_head(body) else {
        return (Vec::new(), "its header is incomplete".into());
    };
    let avail = body.len() - head.header_len;
    // Rebuild the record with the sizes of what is there, and no CRC to check.
    let mut bytes = Vec::with_capacity(RECORD_PREFIX + body.len());
    bytes.push(op::CHUNK);
    bytes.extend_from_slice(&(body.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&body[..16]);
    bytes.extend_from_slice(&u64::MAX.to_le_bytes());
    bytes.extend_from_slice(&0u32.to_le_bytes());
    bytes.extend_from_slice(&(head.compression.len() as u32).to_le_bytes());
    bytes.extend_from_slice(head.compression.as_bytes());
    bytes.extend_from_slice(&(avail as u64).to_le_bytes());
    bytes.extend_from_slice(&body[head.header_len..]);
    let mut items = Vec::new();
    let limit = record_limit(avail, None);
    let why = match stream_chunk(&bytes, limit, &mut |item| items.push(item)) {
        Ok(()) => "it ends after its last complete record".to_owned(),
        Err(e) => format!("its data stops: {e}"),
    };
    (items, why)
}

/// CRC-32 (IEEE), as MCAP uses for its CRC fields.
pub(crate) fn crc32(data: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut table = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            table[i] = c;
            i += 1;
        }
        table
    };
    let mut crc = !0u32;
    for &b in data {
        crc = TABLE[((crc ^ b as u32) & 0xFF) as usize] ^ (crc >> 8);
    }
    !crc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn malformed_attachment_bodies_are_errors() {
        // 36 bytes is the smallest attachment: times, two empty strings, data length, CRC.
        for len in 0..36 {
            let body = vec![0u8; len];
            assert!(parse_record(op::ATTACHMENT, &body).is_err());
        }
    }

    #[test]
    fn records_that_do_not_fit_are_incomplete() {
        let mut data = vec![op::HEADER];
        data.extend_from_slice(&100u64.to_le_bytes());
        data.extend_from_slice(&[0; 10]);
        assert!(matches!(
            next_record(&data, 0),
            Next::Incomplete {
                claimed: Some(100),
                ..
            }
        ));
        assert!(matches!(
            next_record(&data, data.len() - 3),
            Next::Incomplete { claimed: None, .. }
        ));
        assert!(matches!(next_record(&data, data.len()), Next::End));
    }
}
