//! The MJPEG stream of an HTTP camera without I/O: `multipart/x-mixed-replace` as mjpg-streamer,
//! ustreamer and most IP cameras serve it. Each part is `--boundary`, headers, a blank line and
//! the body: `Content-Length` bytes when the part says, else everything up to the next
//! boundary line. A body is a frame only if it is a complete JPEG (SOI at the start, EOI at
//! the end); anything else is reported, never handed on as a frame.

use std::collections::VecDeque;

/// One part of the stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Part {
    /// Its headers, names lower-cased, in order.
    pub headers: Vec<(String, String)>,
    /// Its body, byte for byte.
    pub body: Vec<u8>,
}

impl Part {
    /// Header `name` (lower-case), if present.
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    /// Whether the body is a complete JPEG: SOI (`FF D8`) first, EOI (`FF D9`) last.
    pub fn is_complete_jpeg(&self) -> bool {
        is_complete_jpeg(&self.body)
    }
}

/// Whether `data` starts with SOI and ends with EOI.
pub fn is_complete_jpeg(data: &[u8]) -> bool {
    data.len() >= 4 && data.starts_with(&[0xFF, 0xD8]) && data.ends_with(&[0xFF, 0xD9])
}

/// A JPEG's width and height, from its start-of-frame marker.
pub fn jpeg_size(data: &[u8]) -> Option<(u16, u16)> {
    let mut i = 2;
    while i + 9 < data.len() {
        if data[i] != 0xFF {
            return None;
        }
        let marker = data[i + 1];
        let len = usize::from(u16::from_be_bytes([data[i + 2], data[i + 3]]));
        // SOF0..SOF15, but DHT (C4), JPG (C8) and DAC (CC).
        if (0xC0..=0xCF).contains(&marker) && !matches!(marker, 0xC4 | 0xC8 | 0xCC) {
            let h = u16::from_be_bytes([data[i + 5], data[i + 6]]);
            let w = u16::from_be_bytes([data[i + 7], data[i + 8]]);
            return Some((w, h));
        }
        i += 2 + len;
    }
    None
}

/// What was wrong with a stretch of the stream.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PartError {
    /// A part's headers did not parse, or were too long.
    #[error("bad part headers: {0}")]
    BadHeaders(String),
    /// A part longer than the limit (skipped to the next boundary).
    #[error("a part of more than {limit} bytes")]
    TooLarge {
        /// The limit.
        limit: usize,
    },
}

/// The boundary of a `multipart/x-mixed-replace; boundary=...` content type.
pub fn boundary_of(content_type: &str) -> Option<String> {
    let (kind, params) = content_type.split_once(';')?;
    if !kind
        .trim()
        .eq_ignore_ascii_case("multipart/x-mixed-replace")
    {
        return None;
    }
    params.split(';').find_map(|p| {
        let (k, v) = p.split_once('=')?;
        if !k.trim().eq_ignore_ascii_case("boundary") {
            return None;
        }
        let v = v.trim().trim_matches('"');
        // Some servers put the leading dashes into the parameter too.
        let v = v.strip_prefix("--").unwrap_or(v);
        (!v.is_empty()).then(|| v.to_owned())
    })
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// Looking for the next `--boundary` line.
    Boundary,
    /// Reading headers.
    Headers,
    /// Reading a body of known length.
    Body(usize),
    /// Reading a body up to the next boundary, searched from this offset on.
    Scan(usize),
}

/// Splits the bytes of a stream into parts.
#[derive(Debug)]
pub struct MultipartParser {
    /// `\r\n--boundary`: what ends a scanned body (and, without the CRLF, starts a part).
    delimiter: Vec<u8>,
    buf: VecDeque<u8>,
    state: State,
    headers: Vec<(String, String)>,
    max_part: usize,
    /// Skipping an oversized part up to the next boundary: whether it was reported yet.
    oversize: Option<bool>,
}

const MAX_HEADERS: usize = 8 << 10;

/// The first `needle` in `haystack` at or after `from`.
fn find(haystack: &[u8], needle: &[u8], from: usize) -> Option<usize> {
    let (&first, _) = needle.split_first()?;
    let last = haystack.len().checked_sub(needle.len())?;
    let mut i = from;
    while i <= last {
        // Jump to the next candidate first byte.
        let next = haystack[i..=last].iter().position(|&b| b == first)?;
        i += next;
        if haystack[i..].starts_with(needle) {
            return Some(i);
        }
        i += 1;
    }
    None
}

impl MultipartParser {
    /// A parser for parts separated by `--boundary`, none larger than `max_part` bytes.
    pub fn new(boundary: &str, max_part: usize) -> Self {
        Self {
            delimiter: format!("\r\n--{boundary}").into_bytes(),
            buf: VecDeque::new(),
            state: State::Boundary,
            headers: Vec::new(),
            max_part,
            oversize: None,
        }
    }

    /// Bytes waiting to be parsed.
    pub fn buffered(&self) -> usize {
        self.buf.len()
    }

    /// Adds bytes from the stream.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend(bytes);
    }

    /// Forgets a stream that ended (a dropped connection): a new one starts at a boundary.
    pub fn reset(&mut self) {
        self.buf.clear();
        self.state = State::Boundary;
        self.headers.clear();
        self.oversize = None;
    }

    /// The next complete part, or what was wrong; `None` until more bytes arrive.
    pub fn next_part(&mut self) -> Option<Result<Part, PartError>> {
        loop {
            match self.state {
                State::Boundary => {
                    let data = self.buf.make_contiguous();
                    // The first boundary may come without the CRLF in front.
                    let marker = &self.delimiter[2..];
                    let at = find(data, marker, 0)?;
                    let line_end = find(data, b"\r\n", at + marker.len())?;
                    self.buf.drain(..line_end + 2);
                    self.state = State::Headers;
                    self.headers.clear();
                }
                State::Headers => {
                    let data = self.buf.make_contiguous();
                    let Some(end) = find(data, b"\r\n", 0) else {
                        if data.len() > MAX_HEADERS {
                            self.state = State::Boundary;
                            self.buf.clear();
                            return Some(Err(PartError::BadHeaders("headers too long".into())));
                        }
                        return None;
                    };
                    let line = String::from_utf8_lossy(&data[..end]).into_owned();
                    self.buf.drain(..end + 2);
                    if line.is_empty() {
                        let length = self
                            .headers
                            .iter()
                            .find(|(n, _)| n == "content-length")
                            .map(|(_, v)| v.trim().parse::<usize>());
                        self.state = match length {
                            None => State::Scan(0),
                            Some(Ok(n)) if n <= self.max_part => State::Body(n),
                            Some(Ok(_)) => {
                                self.oversize = Some(false);
                                State::Scan(0)
                            }
                            Some(Err(_)) => {
                                self.state = State::Boundary;
                                return Some(Err(PartError::BadHeaders(
                                    "Content-Length is not a number".into(),
                                )));
                            }
                        };
                        continue;
                    }
                    let Some((name, value)) = line.split_once(':') else {
                        self.state = State::Boundary;
                        return Some(Err(PartError::BadHeaders(format!("{line:?}"))));
                    };
                    self.headers
                        .push((name.trim().to_ascii_lowercase(), value.trim().to_owned()));
                }
                State::Body(n) => {
                    if self.buf.len() < n {
                        return None;
                    }
                    let body: Vec<u8> = self.buf.drain(..n).collect();
                    self.state = State::Boundary;
                    return Some(Ok(Part {
                        headers: std::mem::take(&mut self.headers),
                        body,
                    }));
                }
                State::Scan(from) => {
                    let too_large = Err(PartError::TooLarge {
                        limit: self.max_part,
                    });
                    let data = self.buf.make_contiguous();
                    let Some(at) = find(data, &self.delimiter, from) else {
                        // Searched up to where a delimiter may still begin.
                        let keep = self.delimiter.len().min(data.len());
                        let searched = data.len() - keep;
                        // Past the limit: keep only what may be the start of a delimiter.
                        if data.len() > self.max_part + self.delimiter.len() {
                            self.buf.drain(..searched);
                            self.state = State::Scan(0);
                            if self.oversize != Some(true) {
                                self.oversize = Some(true);
                                return Some(too_large);
                            }
                        } else {
                            self.state = State::Scan(searched);
                        }
                        return None;
                    };
                    let body: Vec<u8> = self.buf.drain(..at).collect();
                    // Leave `--boundary...` for the boundary state (drop the CRLF before it).
                    self.buf.drain(..2);
                    self.state = State::Boundary;
                    match self.oversize.take() {
                        Some(true) => continue,
                        Some(false) => return Some(too_large),
                        None if body.len() > self.max_part => return Some(too_large),
                        None => {}
                    }
                    return Some(Ok(Part {
                        headers: std::mem::take(&mut self.headers),
                        body,
                    }));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jpeg(n: u8, len: usize) -> Vec<u8> {
        let mut j = vec![0xFF, 0xD8];
        j.extend((0..len).map(|i| n.wrapping_add(i as u8)));
        j.extend([0xFF, 0xD9]);
        j
    }

    fn part(body: &[u8], with_length: bool) -> Vec<u8> {
        let mut p = b"--frame\r\nContent-Type: image/jpeg\r\n".to_vec();
        if with_length {
            p.extend(format!("Content-Length: {}\r\n", body.len()).bytes());
        }
        p.extend(b"X-Timestamp: 12.5\r\n\r\n");
        p.extend(body);
        p.extend(b"\r\n");
        p
    }

    #[test]
    fn parts_with_and_without_length_come_out_byte_for_byte_in_any_chunking() {
        let a = jpeg(1, 3000);
        // A body holding "\r\n--fram" (not the delimiter) and CRLFs.
        let mut b = jpeg(2, 100);
        b.splice(10..10, b"\r\n--fram\r\n".iter().copied());
        let c = jpeg(3, 50);
        let mut stream = part(&a, true);
        stream.extend(part(&b, false));
        stream.extend(part(&c, true));
        stream.extend(b"--frame\r\n");
        for chunk in [1, 7, 4096, stream.len()] {
            let mut p = MultipartParser::new("frame", 1 << 20);
            let mut got = Vec::new();
            for piece in stream.chunks(chunk) {
                p.push(piece);
                while let Some(r) = p.next_part() {
                    got.push(r.unwrap());
                }
            }
            let bodies: Vec<&[u8]> = got.iter().map(|p| p.body.as_slice()).collect();
            assert_eq!(bodies, [&a[..], &b[..], &c[..]], "chunk {chunk}");
            assert!(got.iter().all(Part::is_complete_jpeg));
            assert_eq!(got[0].header("x-timestamp"), Some("12.5"));
        }
    }

    #[test]
    fn a_cut_part_and_an_oversized_one_are_reported_and_the_stream_goes_on() {
        let good = jpeg(1, 100);
        let cut = &jpeg(2, 100)[..60];
        let mut stream = part(&good, true);
        stream.extend(part(cut, false));
        stream.extend(part(&jpeg(3, 5000), false));
        stream.extend(part(&jpeg(4, 5000), true));
        stream.extend(part(&good, true));
        stream.extend(b"--frame\r\n");
        let mut p = MultipartParser::new("frame", 1000);
        p.push(&stream);
        let mut got = Vec::new();
        while let Some(r) = p.next_part() {
            got.push(r);
        }
        assert_eq!(got.len(), 5, "{got:?}");
        assert!(got[0].as_ref().unwrap().is_complete_jpeg());
        // Cut short: a part, but not a JPEG.
        assert!(!got[1].as_ref().unwrap().is_complete_jpeg());
        assert_eq!(got[2], Err(PartError::TooLarge { limit: 1000 }));
        assert_eq!(got[3], Err(PartError::TooLarge { limit: 1000 }));
        assert_eq!(got[4].as_ref().unwrap().body, good);
    }

    #[test]
    fn the_boundary_comes_from_the_content_type() {
        assert_eq!(
            boundary_of("multipart/x-mixed-replace;boundary=boundarydonotcross").as_deref(),
            Some("boundarydonotcross")
        );
        assert_eq!(
            boundary_of("multipart/x-mixed-replace; boundary=\"--frame\"").as_deref(),
            Some("frame")
        );
        assert_eq!(boundary_of("image/jpeg"), None);
        assert_eq!(boundary_of("multipart/x-mixed-replace"), None);
    }
}
