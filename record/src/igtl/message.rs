//! OpenIGTLink messages from bytes. A message is a 58-byte header (version, type, device name,
//! timestamp, body size, CRC-64 of the body; big-endian) and its body; in version 2 the body is
//! an extended header (its own size, the metadata's header and body sizes, a message id), the
//! content, then the metadata (key/value pairs). [`IgtlReader`] takes a stream's bytes and
//! gives whole messages: a body larger than the limit is refused before anything is allocated
//! (the stream cannot be followed past it); a body whose CRC does not match, or whose content
//! does not parse, is skipped and reported, and the stream goes on.

use std::collections::VecDeque;

use super::crc64::crc64;

/// The header's size.
pub const HEADER_LEN: usize = 58;

/// A message's header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MessageHeader {
    /// 1 or 2 (3 uses the same layout as 2).
    pub version: u16,
    /// `TRANSFORM`, `IMAGE`, ...
    pub type_name: String,
    /// The device name (`StylusToTracker`).
    pub device_name: String,
    /// The sender's timestamp (ns since 1970); `None` when it sent 0.
    pub timestamp_nanos: Option<u64>,
    /// Body size (bytes).
    pub body_size: u64,
    /// CRC-64 of the body.
    pub crc: u64,
}

fn text(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

fn be_u16(b: &[u8], at: usize) -> u16 {
    u16::from_be_bytes([b[at], b[at + 1]])
}

fn be_u32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn be_u64(b: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    u64::from_be_bytes(a)
}

fn be_f32(b: &[u8], at: usize) -> f32 {
    f32::from_bits(be_u32(b, at))
}

impl MessageHeader {
    /// Reads the 58 header bytes.
    pub fn parse(b: &[u8; HEADER_LEN]) -> Self {
        let (secs, frac) = (u64::from(be_u32(b, 34)), u64::from(be_u32(b, 38)));
        let nanos = secs * 1_000_000_000 + ((frac * 1_000_000_000) >> 32);
        Self {
            version: be_u16(b, 0),
            type_name: text(&b[2..14]),
            device_name: text(&b[14..34]),
            timestamp_nanos: (nanos > 0).then_some(nanos),
            body_size: be_u64(b, 42),
            crc: be_u64(b, 50),
        }
    }
}

/// An IMAGE message's content.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageContent {
    /// Components per pixel (1: scalar, 3: RGB).
    pub components: u8,
    /// 2 int8, 3 uint8, 4 int16, 5 uint16, 6 int32, 7 uint32, 10 float32, 11 float64.
    pub scalar_type: u8,
    /// Whether the pixels are big-endian (else little).
    pub big_endian: bool,
    /// 1 RAS, 2 LPS.
    pub coordinates: u8,
    /// Size (i, j, k) in pixels.
    pub size: [u16; 3],
    /// The direction and spacing columns (t, s, n) and the centre (mm).
    pub matrix: [f32; 12],
    /// The sub-volume's offset and size.
    pub sub_offset: [u16; 3],
    /// The sub-volume's size: the pixels sent.
    pub sub_size: [u16; 3],
    /// The pixels of the sub-volume, as sent.
    pub pixels: Vec<u8>,
}

impl ImageContent {
    /// Bytes per scalar of `scalar_type`.
    pub fn scalar_bytes(scalar_type: u8) -> Option<usize> {
        match scalar_type {
            2 | 3 => Some(1),
            4 | 5 => Some(2),
            6 | 7 | 10 => Some(4),
            11 => Some(8),
            _ => None,
        }
    }
}

/// What a message carries.
#[derive(Debug, Clone, PartialEq)]
pub enum Content {
    /// TRANSFORM: the upper 3x4 of a homogeneous matrix, column by column (R11 R21 R31 R12 ...
    /// TX TY TZ; translation in mm).
    Transform([f32; 12]),
    /// POSITION: a position (mm) and, when sent, an orientation quaternion (x, y, z, w).
    Position {
        /// Position (mm).
        position: [f32; 3],
        /// Orientation (x, y, z, w); missing components of the short forms are derived.
        quaternion: Option<[f32; 4]>,
    },
    /// IMAGE.
    Image(ImageContent),
    /// STATUS: code, sub-code, error name and message.
    Status {
        /// 1 OK; see the OpenIGTLink status codes.
        code: u16,
        /// The device's own sub-code.
        subcode: i64,
        /// Error name.
        error_name: String,
        /// Message text.
        message: String,
    },
    /// A type this reader does not decode (its content kept as bytes).
    Other(Vec<u8>),
}

/// One message.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// Its header.
    pub header: MessageHeader,
    /// Its content.
    pub content: Content,
    /// Version 2 metadata (key, value as UTF-8).
    pub metadata: Vec<(String, String)>,
}

/// What was wrong with a message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IgtlError {
    /// The body size is above the limit: nothing was allocated, and the stream cannot be
    /// followed past it.
    #[error("{type_name} from {device}: a body of {size} bytes (limit {limit})")]
    TooLarge {
        /// The type.
        type_name: String,
        /// The device name.
        device: String,
        /// The size announced.
        size: u64,
        /// The limit.
        limit: u64,
    },
    /// The body's CRC does not match the header's.
    #[error("{type_name} from {device}: bad CRC")]
    BadCrc {
        /// The type.
        type_name: String,
        /// The device name.
        device: String,
    },
    /// The body does not parse as its type.
    #[error("{type_name} from {device}: {reason}")]
    Malformed {
        /// The type.
        type_name: String,
        /// The device name.
        device: String,
        /// Why.
        reason: String,
    },
}

impl IgtlError {
    /// Whether the stream can be followed after it (only a too-large body cannot).
    pub fn is_fatal(&self) -> bool {
        matches!(self, Self::TooLarge { .. })
    }
}

/// Parses `body` (whose CRC matched) of a message with `header`.
fn parse_body(header: MessageHeader, body: &[u8]) -> Result<Message, IgtlError> {
    let bad = |reason: String| IgtlError::Malformed {
        type_name: header.type_name.clone(),
        device: header.device_name.clone(),
        reason,
    };
    let (content, metadata) = if header.version >= 2 {
        if body.len() < 12 {
            return Err(bad("no room for the extended header".into()));
        }
        let ext = usize::from(be_u16(body, 0));
        let meta_header = usize::from(be_u16(body, 2));
        let meta_body = be_u32(body, 4) as usize;
        let meta = meta_header + meta_body;
        if ext < 12 || ext + meta > body.len() {
            return Err(bad(format!(
                "extended header {ext} + metadata {meta} bytes do not fit a body of {}",
                body.len()
            )));
        }
        let content = &body[ext..body.len() - meta];
        let metadata = parse_metadata(&body[body.len() - meta..], meta_header).map_err(bad)?;
        (content, metadata)
    } else {
        (body, Vec::new())
    };
    let content = match header.type_name.as_str() {
        "TRANSFORM" => {
            if content.len() < 48 {
                return Err(bad(format!("{} bytes, not 48", content.len())));
            }
            let mut m = [0f32; 12];
            for (i, v) in m.iter_mut().enumerate() {
                *v = be_f32(content, 4 * i);
            }
            Content::Transform(m)
        }
        "POSITION" => {
            let f = |i: usize| be_f32(content, 4 * i);
            let position = match content.len() {
                12 | 24 | 28 => [f(0), f(1), f(2)],
                n => return Err(bad(format!("{n} bytes, not 12, 24 or 28"))),
            };
            let quaternion = match content.len() {
                28 => Some([f(3), f(4), f(5), f(6)]),
                24 => {
                    let (x, y, z) = (f(3), f(4), f(5));
                    Some([x, y, z, (1.0 - x * x - y * y - z * z).max(0.0).sqrt()])
                }
                _ => None,
            };
            Content::Position {
                position,
                quaternion,
            }
        }
        "IMAGE" => Content::Image(parse_image(content).map_err(bad)?),
        "STATUS" => {
            if content.len() < 30 {
                return Err(bad(format!("{} bytes, fewer than 30", content.len())));
            }
            Content::Status {
                code: be_u16(content, 0),
                subcode: be_u64(content, 2) as i64,
                error_name: text(&content[10..30]),
                message: text(&content[30..]),
            }
        }
        _ => Content::Other(content.to_vec()),
    };
    Ok(Message {
        header,
        content,
        metadata,
    })
}

fn parse_metadata(meta: &[u8], header_len: usize) -> Result<Vec<(String, String)>, String> {
    if meta.is_empty() {
        return Ok(Vec::new());
    }
    if header_len < 2 || meta.len() < header_len {
        return Err("metadata header cut short".into());
    }
    let n = usize::from(be_u16(meta, 0));
    if 2 + 8 * n > header_len {
        return Err(format!(
            "{n} metadata entries do not fit {header_len} header bytes"
        ));
    }
    let mut at = header_len;
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let key_len = usize::from(be_u16(meta, 2 + 8 * i));
        let value_len = be_u32(meta, 2 + 8 * i + 4) as usize;
        let end = at + key_len + value_len;
        if end > meta.len() {
            return Err(format!("metadata entry {i} runs past the body"));
        }
        let key = String::from_utf8_lossy(&meta[at..at + key_len]).into_owned();
        let value = String::from_utf8_lossy(&meta[at + key_len..end]).into_owned();
        out.push((key, value));
        at = end;
    }
    Ok(out)
}

fn parse_image(c: &[u8]) -> Result<ImageContent, String> {
    if c.len() < 72 {
        return Err(format!(
            "{} bytes, fewer than the image header's 72",
            c.len()
        ));
    }
    let size = [be_u16(c, 6), be_u16(c, 8), be_u16(c, 10)];
    let mut matrix = [0f32; 12];
    for (i, v) in matrix.iter_mut().enumerate() {
        *v = be_f32(c, 12 + 4 * i);
    }
    let sub_offset = [be_u16(c, 60), be_u16(c, 62), be_u16(c, 64)];
    let sub_size = [be_u16(c, 66), be_u16(c, 68), be_u16(c, 70)];
    let (components, scalar_type) = (c[2], c[3]);
    let scalar = ImageContent::scalar_bytes(scalar_type)
        .ok_or_else(|| format!("scalar type {scalar_type} is not known"))?;
    let want = sub_size.iter().map(|&s| usize::from(s)).product::<usize>()
        * usize::from(components)
        * scalar;
    let pixels = &c[72..];
    if pixels.len() != want {
        return Err(format!(
            "{} bytes of pixels, not the {want} of {:?} x {components} x {scalar}",
            pixels.len(),
            sub_size
        ));
    }
    Ok(ImageContent {
        components,
        scalar_type,
        big_endian: c[4] == 1,
        coordinates: c[5],
        size,
        matrix,
        sub_offset,
        sub_size,
        pixels: pixels.to_vec(),
    })
}

/// Splits a stream's bytes into messages.
#[derive(Debug)]
pub struct IgtlReader {
    buf: VecDeque<u8>,
    limit: u64,
    header: Option<MessageHeader>,
}

impl IgtlReader {
    /// A reader refusing bodies above `limit` bytes.
    pub fn new(limit: u64) -> Self {
        Self {
            buf: VecDeque::new(),
            limit,
            header: None,
        }
    }

    /// Adds bytes from the stream.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend(bytes);
    }

    /// The next message, or what was wrong with one; `None` until more bytes arrive. After a
    /// fatal error ([`IgtlError::is_fatal`]) the stream must be dropped.
    pub fn next_message(&mut self) -> Option<Result<Message, IgtlError>> {
        let header = match self.header.take() {
            Some(h) => h,
            None => {
                if self.buf.len() < HEADER_LEN {
                    return None;
                }
                let mut b = [0u8; HEADER_LEN];
                for (o, v) in b.iter_mut().zip(self.buf.drain(..HEADER_LEN)) {
                    *o = v;
                }
                let h = MessageHeader::parse(&b);
                if h.body_size > self.limit {
                    return Some(Err(IgtlError::TooLarge {
                        type_name: h.type_name,
                        device: h.device_name,
                        size: h.body_size,
                        limit: self.limit,
                    }));
                }
                h
            }
        };
        // Within the limit, so it fits in memory.
        let size = usize::try_from(header.body_size).unwrap_or(usize::MAX);
        if self.buf.len() < size {
            self.header = Some(header);
            return None;
        }
        let body: Vec<u8> = self.buf.drain(..size).collect();
        if crc64(&body) != header.crc {
            return Some(Err(IgtlError::BadCrc {
                type_name: header.type_name,
                device: header.device_name,
            }));
        }
        Some(parse_body(header, &body))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A version-1 message of `type_name` with `body`.
    fn message(type_name: &str, device: &str, body: &[u8], stamp: (u32, u32)) -> Vec<u8> {
        let mut m = 1u16.to_be_bytes().to_vec();
        let mut t = [0u8; 12];
        t[..type_name.len()].copy_from_slice(type_name.as_bytes());
        m.extend(t);
        let mut d = [0u8; 20];
        d[..device.len()].copy_from_slice(device.as_bytes());
        m.extend(d);
        m.extend(stamp.0.to_be_bytes());
        m.extend(stamp.1.to_be_bytes());
        m.extend((body.len() as u64).to_be_bytes());
        m.extend(crc64(body).to_be_bytes());
        m.extend(body);
        m
    }

    #[test]
    fn transform_and_position_bodies_and_a_bad_crc_that_the_stream_survives() {
        let values: Vec<u8> = (0..12)
            .flat_map(|i| (i as f32 * 1.5).to_be_bytes())
            .collect();
        let mut stream = message("TRANSFORM", "StylusToTracker", &values, (12, 1 << 31));
        let mut bad = message("TRANSFORM", "StylusToTracker", &values, (13, 0));
        let n = bad.len();
        bad[n - 1] ^= 1;
        stream.extend(bad);
        let pos: Vec<u8> = [1.0f32, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0]
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        stream.extend(message("POSITION", "Tip", &pos, (0, 0)));
        let mut r = IgtlReader::new(1 << 20);
        let mut got = Vec::new();
        for b in stream.chunks(5) {
            r.push(b);
            while let Some(m) = r.next_message() {
                got.push(m);
            }
        }
        assert_eq!(got.len(), 3);
        let m = got[0].as_ref().unwrap();
        assert_eq!(m.header.device_name, "StylusToTracker");
        assert_eq!(m.header.timestamp_nanos, Some(12_500_000_000));
        let Content::Transform(t) = m.content else {
            panic!("{m:?}")
        };
        assert_eq!(t[11], 16.5);
        assert!(matches!(got[1], Err(IgtlError::BadCrc { .. })));
        let m = got[2].as_ref().unwrap();
        assert_eq!(m.header.timestamp_nanos, None);
        assert_eq!(
            m.content,
            Content::Position {
                position: [1.0, 2.0, 3.0],
                quaternion: Some([0.0, 0.0, 0.0, 1.0])
            }
        );
    }

    #[test]
    fn a_huge_body_is_refused_before_it_is_read() {
        let mut m = message("IMAGE", "US", &[], (0, 0));
        m[42..50].copy_from_slice(&(1u64 << 60).to_be_bytes());
        let mut r = IgtlReader::new(64 << 20);
        r.push(&m);
        let e = r.next_message().unwrap().unwrap_err();
        assert!(e.is_fatal());
        assert!(e.to_string().contains("1152921504606846976"), "{e}");
    }
}
