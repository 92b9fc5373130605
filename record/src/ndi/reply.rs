//! Replies of the NDI Combined API, from bytes (sans I/O): the framing ([`ReplyBuffer`]:
//! text up to a CR with its CRC, or a binary `BX` frame, header and body each with theirs)
//! and the parsers of the short answers (`OKAY`, `ERRORxx`, `RESET`, `PHSR`, `VER`). The
//! tracking data (`BX`, `TX`) is parsed in `tracking.rs`.

use super::crc::{crc16, crc16_hex};

/// The first two bytes of a binary reply (0xA5C4, little-endian).
pub const BINARY_START: [u8; 2] = [0xC4, 0xA5];
/// Bytes of a binary reply's header: start, body length, header CRC.
const BINARY_HEADER: usize = 6;
/// Longest text reply accepted before it is taken for garbage (a `VER` reply is ~200 bytes;
/// `TX` of many tools a few kB).
const MAX_TEXT_BYTES: usize = 16 << 10;

/// What is wrong with a reply.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReplyError {
    /// The CRC does not match its frame.
    #[error("bad CRC")]
    BadCrc,
    /// Bytes that are no reply at all (no CR in reach, not ASCII).
    #[error("garbage: {0}")]
    Garbage(String),
    /// A well-framed reply whose content does not parse.
    #[error("malformed {what} reply: {reason}")]
    Malformed {
        /// The reply's kind (`PHSR`, `TX`, ...).
        what: &'static str,
        /// What did not parse.
        reason: String,
    },
}

/// One framed reply with its CRC checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Frame {
    /// A text reply without its CRC and CR.
    Text(String),
    /// A binary reply's body.
    Binary(Vec<u8>),
}

/// Collects bytes as they arrive and cuts them into replies.
#[derive(Debug, Default)]
pub struct ReplyBuffer {
    bytes: Vec<u8>,
}

impl ReplyBuffer {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends bytes read from the device.
    pub fn push(&mut self, bytes: &[u8]) {
        self.bytes.extend_from_slice(bytes);
    }

    /// Drops everything buffered (before a command: what is left is a stale reply).
    pub fn clear(&mut self) {
        self.bytes.clear();
    }

    /// Bytes buffered and not yet taken.
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    /// Whether nothing is buffered.
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    /// The next complete reply, if one is buffered: `None` while incomplete. A reply that is
    /// wrong is consumed with its error (a text one up to its CR, a binary one whole; garbage
    /// all that is buffered).
    pub fn take(&mut self) -> Option<Result<Frame, ReplyError>> {
        if self.bytes.starts_with(&BINARY_START) {
            return self.take_binary();
        }
        if self.bytes.len() == 1 && self.bytes[0] == BINARY_START[0] {
            return None;
        }
        let Some(cr) = self.bytes.iter().position(|&b| b == b'\r') else {
            if self.bytes.len() > MAX_TEXT_BYTES {
                let n = self.bytes.len();
                self.bytes.clear();
                return Some(Err(ReplyError::Garbage(format!("{n} bytes without a CR"))));
            }
            return None;
        };
        let line: Vec<u8> = self.bytes.drain(..=cr).collect();
        Some(check_text(&line[..cr]))
    }

    fn take_binary(&mut self) -> Option<Result<Frame, ReplyError>> {
        if self.bytes.len() < BINARY_HEADER {
            return None;
        }
        let header_crc = u16::from_le_bytes([self.bytes[4], self.bytes[5]]);
        if crc16(&self.bytes[..4]) != header_crc {
            // The length cannot be trusted: all that is buffered goes.
            self.bytes.clear();
            return Some(Err(ReplyError::BadCrc));
        }
        let body_len = usize::from(u16::from_le_bytes([self.bytes[2], self.bytes[3]]));
        let total = BINARY_HEADER + body_len + 2;
        if self.bytes.len() < total {
            return None;
        }
        let frame: Vec<u8> = self.bytes.drain(..total).collect();
        let body = &frame[BINARY_HEADER..BINARY_HEADER + body_len];
        let crc = u16::from_le_bytes([frame[total - 2], frame[total - 1]]);
        Some(if crc16(body) == crc {
            Ok(Frame::Binary(body.to_vec()))
        } else {
            Err(ReplyError::BadCrc)
        })
    }
}

/// A text line (without its CR): the payload if its last 4 characters are its CRC.
fn check_text(line: &[u8]) -> Result<Frame, ReplyError> {
    if line.len() < 4 {
        return Err(ReplyError::Garbage(format!(
            "{:?} is too short for a reply",
            String::from_utf8_lossy(line)
        )));
    }
    let (payload, crc) = line.split_at(line.len() - 4);
    if !payload
        .iter()
        .all(|&b| b == b'\n' || (0x20..0x7F).contains(&b))
    {
        return Err(ReplyError::Garbage(format!(
            "{} bytes, not text",
            line.len()
        )));
    }
    if !crc.eq_ignore_ascii_case(&crc16_hex(payload)) {
        return Err(ReplyError::BadCrc);
    }
    // Checked above: printable ASCII and LF only.
    Ok(Frame::Text(String::from_utf8_lossy(payload).into_owned()))
}

/// What a text reply says, before any command-specific parsing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Answer {
    /// `OKAY`.
    Okay,
    /// `RESET`, after a serial break.
    Reset,
    /// `ERRORxx`.
    Error(u8),
    /// `WARNINGxx`: the command was carried out.
    Warning(u8),
    /// Anything else: the command's data.
    Data(String),
}

impl Answer {
    /// Classifies a checked text reply.
    pub fn of(text: &str) -> Answer {
        let code = |rest: &str| (rest.len() == 2).then(|| u8::from_str_radix(rest, 16).ok());
        if text == "OKAY" {
            Answer::Okay
        } else if text == "RESET" {
            Answer::Reset
        } else if let Some(Some(c)) = text.strip_prefix("ERROR").and_then(code) {
            Answer::Error(c)
        } else if let Some(Some(c)) = text.strip_prefix("WARNING").and_then(code) {
            Answer::Warning(c)
        } else {
            Answer::Data(text.to_owned())
        }
    }
}

/// The meaning of a device error code (the API guide's table, the common ones).
pub fn error_meaning(code: u8) -> &'static str {
    match code {
        0x01 => "invalid command",
        0x02 => "command too long",
        0x03 => "command too short",
        0x04 => "invalid CRC calculated for command",
        0x05 => "time-out on command execution",
        0x06 => "unable to set up new communication parameters",
        0x07 => "incorrect number of parameters",
        0x08 => "invalid port handle",
        0x0C => "command invalid in current mode",
        0x0D => "no tool assigned to port handle",
        0x0E => "port handle not initialized",
        0x0F => "port handle not enabled",
        0x10 => "system not initialized",
        0x11 => "unable to stop tracking",
        0x12 => "unable to start tracking",
        0x13 => "unable to initialize tool-in-port",
        0x23 => "command parameter out of range",
        0x29 => "too many tools enabled",
        0x2D => "port handle became unoccupied",
        _ => "see the NDI API guide",
    }
}

pub(crate) fn hex<T: TryFrom<u64>>(what: &'static str, s: &str) -> Result<T, ReplyError> {
    u64::from_str_radix(s, 16)
        .ok()
        .and_then(|v| T::try_from(v).ok())
        .ok_or_else(|| ReplyError::Malformed {
            what,
            reason: format!("{s:?} is not a hex number"),
        })
}

pub(crate) fn field<'a>(
    what: &'static str,
    s: &'a str,
    at: usize,
    len: usize,
) -> Result<&'a str, ReplyError> {
    s.get(at..at + len).ok_or_else(|| ReplyError::Malformed {
        what,
        reason: format!("cut short at character {at} (wanted {len} more)"),
    })
}

/// A `PHSR` reply: each port handle with its 3-hex-digit status.
pub fn parse_phsr(text: &str) -> Result<Vec<(u8, u16)>, ReplyError> {
    let n: usize = hex("PHSR", field("PHSR", text, 0, 2)?)?;
    (0..n)
        .map(|i| {
            let at = 2 + 5 * i;
            Ok((
                hex("PHSR", field("PHSR", text, at, 2)?)?,
                hex("PHSR", field("PHSR", text, at + 2, 3)?)?,
            ))
        })
        .collect()
}

/// A port handle's tool, from the basic block (reply option 0x0001) of `PHINF`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ToolInfo {
    /// Tool type: main type (2 hex: 01 reference, 02 probe, 0B catheter/6-DoF sensor, ...),
    /// switches, LEDs, reserved, subtype (8 characters).
    pub tool_type: String,
    /// Manufacturer (`NDI`).
    pub manufacturer: String,
    /// Tool revision (3 characters).
    pub revision: String,
    /// Serial number (8 hex digits).
    pub serial: String,
    /// Port status (as `PHSR`: 0x01 occupied, 0x10 initialized, 0x20 enabled).
    pub port_status: u8,
}

/// A `PHINF:hh0001` reply: the tool, or `None` for `UNOCCUPIED`.
pub fn parse_phinf(text: &str) -> Result<Option<ToolInfo>, ReplyError> {
    if text.starts_with("UNOCCUPIED") {
        return Ok(None);
    }
    let f = |at, len| field("PHINF", text, at, len).map(|s| s.trim().to_owned());
    Ok(Some(ToolInfo {
        tool_type: f(0, 8)?,
        manufacturer: f(8, 12)?,
        revision: f(20, 3)?,
        serial: f(23, 8)?,
        port_status: hex("PHINF", field("PHINF", text, 31, 2)?)?,
    }))
}

/// The `Freeze Tag:` of a `VER:0` reply, trimmed (e.g. `AURORA Rev 008`).
pub fn freeze_tag(ver: &str) -> Option<&str> {
    ver.lines()
        .find_map(|l| l.strip_prefix("Freeze Tag:"))
        .map(str::trim)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_replies_are_cut_at_the_cr_and_checked() {
        let mut buf = ReplyBuffer::new();
        buf.push(b"OKAYA8");
        assert_eq!(buf.take(), None);
        buf.push(b"96\rERROR016BC2\rOKAY0000\r");
        assert_eq!(buf.take(), Some(Ok(Frame::Text("OKAY".into()))));
        let Some(Ok(Frame::Text(e))) = buf.take() else {
            panic!("an error reply")
        };
        assert_eq!(Answer::of(&e), Answer::Error(1));
        assert_eq!(buf.take(), Some(Err(ReplyError::BadCrc)));
        assert!(buf.is_empty());
        buf.push(b"\x01\xFF\x80zz\r");
        assert!(matches!(buf.take(), Some(Err(ReplyError::Garbage(_)))));
        assert_eq!(Answer::of("RESET"), Answer::Reset);
        assert_eq!(Answer::of("WARNING02"), Answer::Warning(2));
        assert_eq!(Answer::of("ERRORX"), Answer::Data("ERRORX".into()));
    }

    #[test]
    fn phsr_and_ver_replies() {
        assert_eq!(
            parse_phsr("020A0310B031").unwrap(),
            vec![(0x0A, 0x031), (0x0B, 0x031)]
        );
        assert_eq!(parse_phsr("00").unwrap(), vec![]);
        assert!(parse_phsr("020A031").is_err());
        let ver = "Aurora Control Firmware\nNDI S/N: D4-04652\nFreeze Tag: AURORA Rev 008\n";
        assert_eq!(freeze_tag(ver), Some("AURORA Rev 008"));
        assert_eq!(freeze_tag("nothing"), None);
    }

    #[test]
    fn phinf_basic_block() {
        // The layout of NDI's portHandleInfo (offsets 0, 8, 20, 23, 31).
        let t = parse_phinf("0B010000NDI         0013A1B2C3D31")
            .unwrap()
            .unwrap();
        assert_eq!(t.tool_type, "0B010000");
        assert_eq!(t.manufacturer, "NDI");
        assert_eq!(
            (t.revision.as_str(), t.serial.as_str()),
            ("001", "3A1B2C3D")
        );
        assert_eq!(t.port_status, 0x31);
        assert_eq!(parse_phinf("UNOCCUPIED").unwrap(), None);
        assert!(parse_phinf("0B010000NDI").is_err());
    }
}
