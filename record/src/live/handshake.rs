//! The WebSocket opening handshake (RFC 6455 section 4) as the live view's server does it,
//! sans I/O: parse the client's HTTP upgrade request, pick the Foxglove subprotocol, and build
//! the `101 Switching Protocols` answer (or a `400` naming what is wrong). SHA-1 and base64,
//! which the accept key needs and nothing else here does, are the few lines below rather than
//! two crates.

/// The subprotocol of the Foxglove WebSocket protocol v1.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// The GUID RFC 6455 appends to the client's key.
const WS_GUID: &str = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";

/// The largest request head accepted (browsers send well under 2 KiB).
pub const MAX_REQUEST_BYTES: usize = 16 * 1024;

/// A client's upgrade request, as far as the server needs it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Upgrade {
    /// `Sec-WebSocket-Key`.
    pub key: String,
    /// The subprotocols the client offered, in its order.
    pub protocols: Vec<String>,
}

/// Why a request was refused (sent back as the body of a `400`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Refused(pub String);

/// The index just past the blank line that ends the request head, if it has arrived.
pub fn head_end(buf: &[u8]) -> Option<usize> {
    buf.windows(4).position(|w| w == b"\r\n\r\n").map(|i| i + 4)
}

/// Parses the head of an HTTP/1.1 WebSocket upgrade request.
///
/// # Errors
///
/// Not a `GET`, not an upgrade to `websocket`, no key, or a WebSocket version other than 13.
pub fn parse_upgrade(head: &[u8]) -> Result<Upgrade, Refused> {
    let text = std::str::from_utf8(head).map_err(|_| Refused("request is not UTF-8".into()))?;
    let mut lines = text.split("\r\n");
    let request_line = lines.next().unwrap_or_default();
    if !request_line.starts_with("GET ") {
        return Err(Refused(format!(
            "expected a GET upgrade request, got {request_line:?}"
        )));
    }
    let mut key = None;
    let mut upgrade = false;
    let mut version = None;
    let mut protocols = Vec::new();
    for line in lines.take_while(|l| !l.is_empty()) {
        let Some((name, value)) = line.split_once(':') else {
            continue;
        };
        let value = value.trim();
        match name.trim().to_ascii_lowercase().as_str() {
            "upgrade" => upgrade = value.eq_ignore_ascii_case("websocket"),
            "sec-websocket-key" => key = Some(value.to_owned()),
            "sec-websocket-version" => version = Some(value.to_owned()),
            "sec-websocket-protocol" => protocols.extend(
                value
                    .split(',')
                    .map(|p| p.trim().to_owned())
                    .filter(|p| !p.is_empty()),
            ),
            _ => {}
        }
    }
    if !upgrade {
        return Err(Refused(
            "not a WebSocket upgrade (no `Upgrade: websocket`); open this address in Foxglove \
             (Open connection > Foxglove WebSocket)"
                .into(),
        ));
    }
    if version.as_deref() != Some("13") {
        return Err(Refused(format!(
            "unsupported Sec-WebSocket-Version {version:?} (13 expected)"
        )));
    }
    let key = key.ok_or_else(|| Refused("no Sec-WebSocket-Key".into()))?;
    Ok(Upgrade { key, protocols })
}

/// The `101` answer that accepts `up` with the Foxglove subprotocol.
///
/// # Errors
///
/// The client did not offer [`SUBPROTOCOL`].
pub fn accept_response(up: &Upgrade) -> Result<String, Refused> {
    if !up.protocols.iter().any(|p| p == SUBPROTOCOL) {
        return Err(Refused(format!(
            "the client offered subprotocols {:?}; this server speaks {SUBPROTOCOL}",
            up.protocols
        )));
    }
    Ok(format!(
        "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Accept: {}\r\nSec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n",
        accept_key(&up.key)
    ))
}

/// The `400` answer for a refused request.
pub fn refusal_response(why: &Refused) -> String {
    let body = format!("{why}\n");
    format!(
        "HTTP/1.1 400 Bad Request\r\nContent-Type: text/plain; charset=utf-8\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
}

/// `Sec-WebSocket-Accept` for a client's key: base64(SHA-1(key + GUID)).
pub fn accept_key(key: &str) -> String {
    base64(&sha1(format!("{key}{WS_GUID}").as_bytes()))
}

/// SHA-1 (FIPS 180-4) of `data`. Used only for the handshake's accept key, where RFC 6455
/// requires it; not for anything that needs a secure hash.
pub fn sha1(data: &[u8]) -> [u8; 20] {
    let mut h: [u32; 5] = [
        0x6745_2301,
        0xEFCD_AB89,
        0x98BA_DCFE,
        0x1032_5476,
        0xC3D2_E1F0,
    ];
    let mut msg = data.to_vec();
    let bit_len = (data.len() as u64).wrapping_mul(8);
    msg.push(0x80);
    while msg.len() % 64 != 56 {
        msg.push(0);
    }
    msg.extend_from_slice(&bit_len.to_be_bytes());
    for block in msg.chunks_exact(64) {
        let mut w = [0u32; 80];
        for (i, word) in block.chunks_exact(4).enumerate() {
            w[i] = u32::from_be_bytes([word[0], word[1], word[2], word[3]]);
        }
        for i in 16..80 {
            w[i] = (w[i - 3] ^ w[i - 8] ^ w[i - 14] ^ w[i - 16]).rotate_left(1);
        }
        let [mut a, mut b, mut c, mut d, mut e] = h;
        for (i, &wi) in w.iter().enumerate() {
            let (f, k) = match i {
                0..=19 => ((b & c) | (!b & d), 0x5A82_7999),
                20..=39 => (b ^ c ^ d, 0x6ED9_EBA1),
                40..=59 => ((b & c) | (b & d) | (c & d), 0x8F1B_BCDC),
                _ => (b ^ c ^ d, 0xCA62_C1D6),
            };
            let t = a
                .rotate_left(5)
                .wrapping_add(f)
                .wrapping_add(e)
                .wrapping_add(k)
                .wrapping_add(wi);
            e = d;
            d = c;
            c = b.rotate_left(30);
            b = a;
            a = t;
        }
        for (hi, v) in h.iter_mut().zip([a, b, c, d, e]) {
            *hi = hi.wrapping_add(v);
        }
    }
    let mut out = [0u8; 20];
    for (chunk, v) in out.chunks_exact_mut(4).zip(h) {
        chunk.copy_from_slice(&v.to_be_bytes());
    }
    out
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(data: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(char::from(ALPHABET[((n >> (18 - 6 * i)) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use super::*;

    fn hex(b: &[u8]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    #[test]
    fn sha1_matches_the_fips_examples() {
        // FIPS 180-2 appendix A and the one-block boundary case.
        assert_eq!(
            hex(&sha1(b"abc")),
            "a9993e364706816aba3e25717850c26c9cd0d89d"
        );
        assert_eq!(hex(&sha1(b"")), "da39a3ee5e6b4b0d3255bfef95601890afd80709");
        assert_eq!(
            hex(&sha1(
                b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"
            )),
            "84983e441c3bd26ebaae4aa1f95129e5e54670f1"
        );
        let million_a = vec![b'a'; 1_000_000];
        assert_eq!(
            hex(&sha1(&million_a)),
            "34aa973cd4c4daa4f61eeb2bdbad27316534016f"
        );
    }

    #[test]
    fn base64_matches_rfc_4648() {
        for (input, expected) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), expected);
        }
    }

    #[test]
    fn the_accept_key_of_rfc_6455() {
        // RFC 6455 section 1.3.
        assert_eq!(
            accept_key("dGhlIHNhbXBsZSBub25jZQ=="),
            "s3pPLMBiTxaQ9kYGzzhZRbK+xOo="
        );
    }

    const REQUEST: &str = "GET / HTTP/1.1\r\nHost: 127.0.0.1:8765\r\nUpgrade: websocket\r\n\
        Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\
        Sec-WebSocket-Protocol: other.v2, foxglove.websocket.v1\r\n\
        Sec-WebSocket-Version: 13\r\n\r\n";

    #[test]
    fn a_foxglove_upgrade_is_accepted_with_the_subprotocol() {
        let head = REQUEST.as_bytes();
        assert_eq!(head_end(head), Some(head.len()));
        assert_eq!(head_end(&head[..head.len() - 1]), None);
        let up = parse_upgrade(head).unwrap();
        assert_eq!(up.protocols, ["other.v2", SUBPROTOCOL]);
        let resp = accept_response(&up).unwrap();
        assert!(resp.starts_with("HTTP/1.1 101 "));
        assert!(resp.contains("Sec-WebSocket-Accept: s3pPLMBiTxaQ9kYGzzhZRbK+xOo=\r\n"));
        assert!(resp.contains("Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n"));
        assert!(resp.ends_with("\r\n\r\n"));
    }

    #[test]
    fn other_requests_are_refused_with_the_reason() {
        let no_proto = REQUEST.replace("other.v2, foxglove.websocket.v1", "other.v2");
        let up = parse_upgrade(no_proto.as_bytes()).unwrap();
        assert!(accept_response(&up).unwrap_err().0.contains(SUBPROTOCOL));
        let plain = "GET / HTTP/1.1\r\nHost: x\r\n\r\n";
        let err = parse_upgrade(plain.as_bytes()).unwrap_err();
        assert!(err.0.contains("not a WebSocket upgrade"), "{err}");
        assert!(refusal_response(&err).starts_with("HTTP/1.1 400 "));
        let old = REQUEST.replace("Version: 13", "Version: 8");
        assert!(parse_upgrade(old.as_bytes()).unwrap_err().0.contains("13"));
        let post = REQUEST.replace("GET", "POST");
        assert!(parse_upgrade(post.as_bytes()).is_err());
        let no_key = REQUEST.replace("Sec-WebSocket-Key", "X-Key");
        assert!(parse_upgrade(no_key.as_bytes()).is_err());
    }
}
