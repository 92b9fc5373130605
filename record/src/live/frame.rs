//! WebSocket framing (RFC 6455 section 5) for the live view's server, sans I/O: server frames
//! are built unmasked into bytes; client frames, which must be masked, are parsed from a byte
//! stream as it arrives, with fragmented messages reassembled and control frames passed
//! through between fragments.

/// What a frame or message carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Opcode {
    /// A continuation of a fragmented message.
    Continuation,
    /// UTF-8 text.
    Text,
    /// Bytes.
    Binary,
    /// Closing handshake.
    Close,
    /// Ping (answered by a pong with the same payload).
    Ping,
    /// Pong.
    Pong,
}

impl Opcode {
    fn code(self) -> u8 {
        match self {
            Opcode::Continuation => 0x0,
            Opcode::Text => 0x1,
            Opcode::Binary => 0x2,
            Opcode::Close => 0x8,
            Opcode::Ping => 0x9,
            Opcode::Pong => 0xA,
        }
    }

    fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            0x0 => Opcode::Continuation,
            0x1 => Opcode::Text,
            0x2 => Opcode::Binary,
            0x8 => Opcode::Close,
            0x9 => Opcode::Ping,
            0xA => Opcode::Pong,
            _ => return None,
        })
    }

    fn is_control(self) -> bool {
        matches!(self, Opcode::Close | Opcode::Ping | Opcode::Pong)
    }
}

/// The header of an unmasked server frame with `len` payload bytes; the payload follows it.
pub fn header(op: Opcode, len: usize) -> Vec<u8> {
    let mut h = Vec::with_capacity(10);
    h.push(0x80 | op.code());
    if len < 126 {
        h.push(len as u8);
    } else if let Ok(short) = u16::try_from(len) {
        h.push(126);
        h.extend_from_slice(&short.to_be_bytes());
    } else {
        h.push(127);
        h.extend_from_slice(&(len as u64).to_be_bytes());
    }
    h
}

/// A whole unmasked server frame.
pub fn frame(op: Opcode, payload: &[u8]) -> Vec<u8> {
    let mut f = header(op, payload.len());
    f.extend_from_slice(payload);
    f
}

/// A complete message (or control frame) from the client.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// Text, Binary, Close, Ping or Pong.
    pub op: Opcode,
    /// The unmasked payload (reassembled when the message came in fragments).
    pub payload: Vec<u8>,
}

/// A protocol violation by the client; the connection is closed with it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// RFC 6455: every client frame is masked.
    #[error("client frame is not masked")]
    Unmasked,
    /// Reserved bits without a negotiated extension.
    #[error("reserved bits set (no extension was negotiated)")]
    Reserved,
    /// An opcode RFC 6455 does not define.
    #[error("unknown opcode {0:#x}")]
    UnknownOpcode(u8),
    /// A control frame longer than 125 bytes or fragmented.
    #[error("malformed control frame")]
    BadControl,
    /// A continuation with no message to continue, or a new message inside a fragmented one.
    #[error("fragments out of order")]
    BadFragment,
    /// A message longer than the server accepts from a viewer.
    #[error("message of {0} bytes is over the limit")]
    TooLong(u64),
}

/// Parses client frames from a byte stream.
#[derive(Debug)]
pub struct Decoder {
    buf: Vec<u8>,
    max_message_bytes: usize,
    /// A fragmented message being reassembled: its opcode and the payload so far.
    partial: Option<(Opcode, Vec<u8>)>,
}

impl Decoder {
    /// A decoder that refuses messages over `max_message_bytes`.
    pub fn new(max_message_bytes: usize) -> Self {
        Self {
            buf: Vec::new(),
            max_message_bytes,
            partial: None,
        }
    }

    /// Appends bytes read from the socket.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// The next complete message, `None` when more bytes are needed.
    ///
    /// # Errors
    ///
    /// A protocol violation ([`FrameError`]); the stream cannot be resynchronised after it.
    pub fn next_message(&mut self) -> Result<Option<Message>, FrameError> {
        loop {
            let Some((fin, op, payload)) = self.next_frame()? else {
                return Ok(None);
            };
            if op.is_control() {
                if !fin || payload.len() > 125 {
                    return Err(FrameError::BadControl);
                }
                return Ok(Some(Message { op, payload }));
            }
            let (op, payload) = match (self.partial.take(), op) {
                (None, Opcode::Continuation) | (Some(_), Opcode::Text | Opcode::Binary) => {
                    return Err(FrameError::BadFragment);
                }
                (None, op) => (op, payload),
                (Some((op, mut so_far)), _) => {
                    so_far.extend_from_slice(&payload);
                    (op, so_far)
                }
            };
            if payload.len() > self.max_message_bytes {
                return Err(FrameError::TooLong(payload.len() as u64));
            }
            if fin {
                return Ok(Some(Message { op, payload }));
            }
            self.partial = Some((op, payload));
        }
    }

    /// One frame off the buffer: (FIN, opcode, unmasked payload).
    fn next_frame(&mut self) -> Result<Option<(bool, Opcode, Vec<u8>)>, FrameError> {
        let b = &self.buf;
        if b.len() < 2 {
            return Ok(None);
        }
        if b[0] & 0x70 != 0 {
            return Err(FrameError::Reserved);
        }
        let fin = b[0] & 0x80 != 0;
        let op = Opcode::from_code(b[0] & 0x0F).ok_or(FrameError::UnknownOpcode(b[0] & 0x0F))?;
        if b[1] & 0x80 == 0 {
            return Err(FrameError::Unmasked);
        }
        let (len, mut at) = match b[1] & 0x7F {
            126 if b.len() >= 4 => (u64::from(u16::from_be_bytes([b[2], b[3]])), 4),
            127 if b.len() >= 10 => {
                let mut n = [0u8; 8];
                n.copy_from_slice(&b[2..10]);
                (u64::from_be_bytes(n), 10)
            }
            126 | 127 => return Ok(None),
            n => (u64::from(n), 2),
        };
        if len > self.max_message_bytes as u64 {
            return Err(FrameError::TooLong(len));
        }
        let len = len as usize;
        if b.len() < at + 4 + len {
            return Ok(None);
        }
        let mask = [b[at], b[at + 1], b[at + 2], b[at + 3]];
        at += 4;
        let payload: Vec<u8> = b[at..at + len]
            .iter()
            .enumerate()
            .map(|(i, x)| x ^ mask[i % 4])
            .collect();
        self.buf.drain(..at + len);
        Ok(Some((fin, op, payload)))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use super::*;

    /// A masked client frame, as a browser sends it.
    fn client_frame(fin: bool, op: u8, payload: &[u8], mask: [u8; 4]) -> Vec<u8> {
        let mut f = vec![if fin { 0x80 } else { 0 } | op];
        match payload.len() {
            n if n < 126 => f.push(0x80 | n as u8),
            n if n <= 0xFFFF => {
                f.push(0x80 | 126);
                f.extend_from_slice(&(n as u16).to_be_bytes());
            }
            n => {
                f.push(0x80 | 127);
                f.extend_from_slice(&(n as u64).to_be_bytes());
            }
        }
        f.extend_from_slice(&mask);
        f.extend(payload.iter().enumerate().map(|(i, x)| x ^ mask[i % 4]));
        f
    }

    #[test]
    fn the_examples_of_rfc_6455_section_5_7() {
        // A single-frame unmasked text message "Hello" (what the server sends).
        assert_eq!(
            frame(Opcode::Text, b"Hello"),
            [0x81, 0x05, 0x48, 0x65, 0x6c, 0x6c, 0x6f]
        );
        // A single-frame masked text message "Hello" (what a client sends).
        let mut d = Decoder::new(1 << 20);
        d.push(&[
            0x81, 0x85, 0x37, 0xfa, 0x21, 0x3d, 0x7f, 0x9f, 0x4d, 0x51, 0x58,
        ]);
        let m = d.next_message().unwrap().unwrap();
        assert_eq!((m.op, m.payload.as_slice()), (Opcode::Text, &b"Hello"[..]));
        // 256 bytes and 64 KiB binary messages in a single unmasked frame: the length forms.
        assert_eq!(header(Opcode::Binary, 256), [0x82, 0x7E, 0x01, 0x00]);
        assert_eq!(
            header(Opcode::Binary, 65536),
            [0x82, 0x7F, 0, 0, 0, 0, 0, 1, 0, 0]
        );
        assert_eq!(header(Opcode::Binary, 125), [0x82, 125]);
        assert_eq!(header(Opcode::Binary, 65535), [0x82, 126, 0xFF, 0xFF]);
    }

    #[test]
    fn messages_arrive_byte_by_byte_and_in_fragments_around_a_ping() {
        let mask = [1, 2, 3, 4];
        let mut stream = client_frame(false, 0x1, b"{\"op\":", mask);
        stream.extend(client_frame(true, 0x9, b"hi", mask));
        stream.extend(client_frame(true, 0x0, b"\"x\"}", mask));
        let long = vec![7u8; 70_000];
        stream.extend(client_frame(true, 0x2, &long, mask));
        let mut d = Decoder::new(1 << 20);
        let mut got = Vec::new();
        for b in &stream {
            d.push(std::slice::from_ref(b));
            while let Some(m) = d.next_message().unwrap() {
                got.push(m);
            }
        }
        assert_eq!(got.len(), 3);
        assert_eq!(
            (got[0].op, got[0].payload.as_slice()),
            (Opcode::Ping, &b"hi"[..])
        );
        assert_eq!(got[1].payload, b"{\"op\":\"x\"}");
        assert_eq!((got[2].op, got[2].payload.len()), (Opcode::Binary, 70_000));
    }

    #[test]
    fn violations_are_errors() {
        let err = |bytes: Vec<u8>| {
            let mut d = Decoder::new(1000);
            d.push(&bytes);
            d.next_message().unwrap_err()
        };
        assert_eq!(
            err(vec![0x81, 0x05, b'H', b'e', b'l', b'l', b'o']),
            FrameError::Unmasked
        );
        assert_eq!(
            err(client_frame(true, 0x3, b"", [0; 4])),
            FrameError::UnknownOpcode(3)
        );
        assert_eq!(err(vec![0xC1, 0x80, 0, 0, 0, 0]), FrameError::Reserved);
        assert_eq!(
            err(client_frame(false, 0x9, b"", [0; 4])),
            FrameError::BadControl
        );
        assert_eq!(
            err(client_frame(true, 0x0, b"x", [0; 4])),
            FrameError::BadFragment
        );
        assert_eq!(
            err(client_frame(true, 0x2, &[0; 1001], [0; 4])),
            FrameError::TooLong(1001)
        );
        let mut two_starts = client_frame(false, 0x1, b"a", [0; 4]);
        two_starts.extend(client_frame(true, 0x1, b"b", [0; 4]));
        assert_eq!(err(two_starts), FrameError::BadFragment);
        // A fragmented message that grows over the limit.
        let mut growing = client_frame(false, 0x2, &[0; 600], [0; 4]);
        growing.extend(client_frame(true, 0x0, &[0; 600], [0; 4]));
        assert_eq!(err(growing), FrameError::TooLong(1200));
    }
}
