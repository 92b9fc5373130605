//! An MJPEG camera over HTTP: the `GET` of its stream URL (plain `http://`, HTTP/1.1, no
//! chunked transfer, as mjpg-streamer, ustreamer and IP cameras serve it), the response checked
//! (status 200, a `multipart/x-mixed-replace` content type with its boundary), then the body
//! fed to the [`MultipartParser`]. The TCP socket is the only part that touches the network.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::time::Duration;

use super::multipart::{MultipartParser, Part, PartError, boundary_of};
use crate::net::connect_tcp;

/// A parsed `http://host[:port]/path` URL.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HttpUrl {
    /// Host name or address.
    pub host: String,
    /// Port (80 if not given).
    pub port: u16,
    /// Path and query (`/` if not given).
    pub path: String,
}

impl HttpUrl {
    /// Parses `url`.
    ///
    /// # Errors
    ///
    /// Not `http://`, no host, a bad port.
    pub fn parse(url: &str) -> Result<Self, String> {
        let rest = url
            .strip_prefix("http://")
            .ok_or_else(|| format!("{url:?}: only http:// URLs (MJPEG over HTTP)"))?;
        let (authority, path) = match rest.find('/') {
            Some(i) => (&rest[..i], &rest[i..]),
            None => (rest, "/"),
        };
        if authority.contains('@') {
            return Err(format!("{url:?}: credentials in the URL are not supported"));
        }
        let (host, port) = match authority.rsplit_once(':') {
            Some((h, p)) if !h.ends_with(']') || authority.starts_with('[') => {
                let port = p
                    .parse::<u16>()
                    .map_err(|_| format!("{url:?}: port {p:?} is not a number"))?;
                (h, port)
            }
            _ => (authority, 80),
        };
        let host = host.trim_start_matches('[').trim_end_matches(']');
        if host.is_empty() {
            return Err(format!("{url:?}: no host"));
        }
        Ok(Self {
            host: host.to_owned(),
            port,
            path: path.to_owned(),
        })
    }
}

/// An open MJPEG stream.
#[derive(Debug)]
pub struct MjpegStream {
    stream: TcpStream,
    parser: MultipartParser,
    buf: Vec<u8>,
}

/// The longest response head read.
const MAX_HEAD: usize = 16 << 10;

fn invalid(reason: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, reason)
}

impl MjpegStream {
    /// Connects to `url` (within `timeout`) and reads the response head; parts of at most
    /// `max_part` bytes.
    ///
    /// # Errors
    ///
    /// No connection, no answer within `timeout`, a status other than 200, a content type that
    /// is not `multipart/x-mixed-replace` with a boundary, chunked transfer.
    pub fn connect(url: &HttpUrl, timeout: Duration, max_part: usize) -> io::Result<Self> {
        let mut stream = connect_tcp(&url.host, url.port, timeout, timeout)?;
        let host = if url.host.contains(':') {
            format!("[{}]:{}", url.host, url.port)
        } else {
            format!("{}:{}", url.host, url.port)
        };
        write!(
            stream,
            "GET {} HTTP/1.1\r\nHost: {host}\r\nUser-Agent: ctr-record/{}\r\nAccept: \
             multipart/x-mixed-replace, image/jpeg\r\nConnection: close\r\n\r\n",
            url.path,
            env!("CARGO_PKG_VERSION")
        )?;
        // The head, up to the blank line.
        let mut head = Vec::new();
        let mut chunk = [0u8; 4096];
        let end = loop {
            if let Some(i) = head.windows(4).position(|w| w == b"\r\n\r\n") {
                break i;
            }
            if head.len() > MAX_HEAD {
                return Err(invalid("the response head is too long".into()));
            }
            let n = stream.read(&mut chunk)?;
            if n == 0 {
                return Err(invalid(
                    "the camera closed the connection before answering".into(),
                ));
            }
            head.extend_from_slice(&chunk[..n]);
        };
        let text = String::from_utf8_lossy(&head[..end]).into_owned();
        let mut lines = text.split("\r\n");
        let status = lines.next().unwrap_or_default();
        let code = status.split_whitespace().nth(1).unwrap_or_default();
        if code != "200" {
            return Err(invalid(format!("the camera answered {status:?}")));
        }
        let mut content_type = None;
        for l in lines {
            let Some((name, value)) = l.split_once(':') else {
                continue;
            };
            let name = name.trim().to_ascii_lowercase();
            if name == "content-type" {
                content_type = Some(value.trim().to_owned());
            } else if name == "transfer-encoding" && value.trim().eq_ignore_ascii_case("chunked") {
                return Err(invalid("chunked transfer encoding is not supported".into()));
            }
        }
        let content_type = content_type.unwrap_or_default();
        let boundary = boundary_of(&content_type).ok_or_else(|| {
            invalid(format!(
                "content type {content_type:?} is not multipart/x-mixed-replace with a boundary"
            ))
        })?;
        let mut parser = MultipartParser::new(&boundary, max_part);
        parser.push(&head[end + 4..]);
        Ok(Self {
            stream,
            parser,
            buf: vec![0; 256 << 10],
        })
    }

    /// The next part, or what was wrong with a stretch of the stream; `Ok(None)` when nothing
    /// complete arrived within the read timeout.
    ///
    /// # Errors
    ///
    /// The connection failed or the camera closed it.
    pub fn next_part(&mut self) -> io::Result<Option<Result<Part, PartError>>> {
        loop {
            if let Some(p) = self.parser.next_part() {
                return Ok(Some(p));
            }
            match self.stream.read(&mut self.buf) {
                Ok(0) => {
                    return Err(io::Error::new(
                        io::ErrorKind::UnexpectedEof,
                        "the camera closed the stream",
                    ));
                }
                Ok(n) => self.parser.push(&self.buf[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    return Ok(None);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls() {
        let u = HttpUrl::parse("http://127.0.0.1:8080/stream?x=1").unwrap();
        assert_eq!(
            (u.host.as_str(), u.port, u.path.as_str()),
            ("127.0.0.1", 8080, "/stream?x=1")
        );
        let u = HttpUrl::parse("http://cam.local").unwrap();
        assert_eq!((u.port, u.path.as_str()), (80, "/"));
        let u = HttpUrl::parse("http://[::1]:81/s").unwrap();
        assert_eq!((u.host.as_str(), u.port), ("::1", 81));
        assert!(HttpUrl::parse("https://cam/").is_err());
        assert!(HttpUrl::parse("http://:80/").is_err());
        assert!(HttpUrl::parse("http://cam:x/").is_err());
        assert!(HttpUrl::parse("http://u:p@cam/").is_err());
    }
}
