//! The live view's server: serves a recording while it is written, to Foxglove (or any client
//! of the Foxglove WebSocket protocol v1) on a loopback address.
//!
//! The recorder's writer hands every message it has written to [`LiveServer::offer`], which
//! never blocks on a viewer: each viewer has its own bounded queue, drained by its own thread.
//! A viewer that falls behind has messages skipped (its queue is full); one that stops reading
//! is dropped when a write to it stalls for [`LiveSettings::stall`]. The file gets every
//! message either way. Once-published channels (`/tf_static`, calibrations, camera info) are
//! re-sent from the last message to each new subscriber, as a latched ROS topic would be.

use std::collections::{HashMap, VecDeque};
use std::io::{ErrorKind, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::frame::{self, Decoder, Opcode};
use super::handshake;
use super::protocol::{self, Channel, ClientOp, Level};
use crate::source::FaultCounts;

/// Live-view settings.
#[derive(Debug, Clone)]
pub struct LiveSettings {
    /// Where to listen: a loopback address.
    pub addr: SocketAddr,
    /// Bytes a viewer may have waiting before messages to it are skipped.
    pub queue_bytes: usize,
    /// A write to a viewer that blocks this long drops the viewer.
    pub stall: Duration,
    /// What `serverInfo` reports in `metadata` (the session's file, say).
    pub metadata: Vec<(String, String)>,
}

impl LiveSettings {
    /// The defaults at `addr`: 16 MiB per viewer (about 10 s of two 640x480 cameras), 2 s
    /// stall.
    pub fn at(addr: SocketAddr) -> Self {
        Self {
            addr,
            queue_bytes: 16 << 20,
            stall: Duration::from_secs(2),
            metadata: Vec::new(),
        }
    }
}

/// The socket send buffer of a viewer's connection (the kernel doubles it for bookkeeping).
const SEND_BUFFER_BYTES: usize = 256 * 1024;

/// The default address of `--live`.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Parses a `--live` address; only loopback addresses are served (the view has no
/// authentication; reach it from another machine through an SSH tunnel).
///
/// # Errors
///
/// Not `IP:PORT`, or not a loopback address.
pub fn parse_addr(text: &str) -> Result<SocketAddr, String> {
    let addr: SocketAddr = text
        .parse()
        .map_err(|_| format!("{text:?} is not an address like {DEFAULT_ADDR} or [::1]:8765"))?;
    if !addr.ip().is_loopback() {
        return Err(format!(
            "{addr} is not a loopback address: the live view serves this machine only \
             (127.0.0.1 or ::1); to watch from another machine, forward the port over SSH \
             (ssh -L 8765:127.0.0.1:8765 ...)"
        ));
    }
    Ok(addr)
}

/// A bound listener, made before the session starts so that a taken port fails early.
#[derive(Debug)]
pub struct LiveBinding {
    listener: TcpListener,
    settings: LiveSettings,
    connected: Arc<AtomicUsize>,
}

impl LiveBinding {
    /// Binds `settings.addr`.
    ///
    /// # Errors
    ///
    /// The address is not loopback, or cannot be bound (in use, say).
    pub fn bind(settings: LiveSettings) -> std::io::Result<Self> {
        if !settings.addr.ip().is_loopback() {
            return Err(std::io::Error::new(
                ErrorKind::InvalidInput,
                format!("{} is not a loopback address", settings.addr),
            ));
        }
        let listener = TcpListener::bind(settings.addr)?;
        listener.set_nonblocking(true)?;
        Ok(Self {
            listener,
            settings,
            connected: Arc::default(),
        })
    }

    /// The number of viewers connected, kept up to date while the server runs (for a status
    /// line).
    pub fn connected(&self) -> Arc<AtomicUsize> {
        Arc::clone(&self.connected)
    }

    /// The bound address (with the port the system chose, when 0 was asked for).
    pub fn addr(&self) -> SocketAddr {
        self.listener.local_addr().unwrap_or(self.settings.addr)
    }

    /// Starts serving `channels` (the recorder's, in its order: a message is offered by its
    /// index in this list).
    ///
    /// # Errors
    ///
    /// The accept thread cannot be started.
    pub fn start(self, channels: Vec<LiveChannel>) -> std::io::Result<LiveServer> {
        let advertised: Vec<Channel> = channels
            .iter()
            .enumerate()
            .map(|(i, c)| Channel {
                id: i as u32 + 1,
                topic: c.topic.clone(),
                schema_name: c.schema_name.clone(),
                schema: c.schema.clone(),
            })
            .collect();
        let session_id = crate::clock::system_now_nanos().to_string();
        let shared = Arc::new(Shared {
            hello: vec![
                protocol::server_info("ctr-record", &session_id, &self.settings.metadata),
                protocol::advertise(&advertised),
            ],
            latched: Mutex::new(vec![None; channels.len()]),
            channels,
            clients: Mutex::new(Vec::new()),
            threads: Mutex::new(Vec::new()),
            counts: FaultCounts::default(),
            stop: AtomicBool::new(false),
            settings: self.settings,
            connected: self.connected,
        });
        let accept_shared = Arc::clone(&shared);
        let listener = self.listener;
        let accept = std::thread::Builder::new()
            .name("live-accept".into())
            .spawn(move || accept_loop(&listener, &accept_shared))?;
        Ok(LiveServer {
            shared,
            accept: Some(accept),
        })
    }
}

/// A channel as the live view advertises it.
#[derive(Debug, Clone)]
pub struct LiveChannel {
    /// Topic.
    pub topic: String,
    /// ROS 2 type, `pkg/msg/Type`.
    pub schema_name: String,
    /// The `ros2msg` schema text.
    pub schema: String,
    /// Published once (or rarely): the last message is sent to each new subscriber.
    pub latched: bool,
}

/// The running server.
#[derive(Debug)]
pub struct LiveServer {
    shared: Arc<Shared>,
    accept: Option<JoinHandle<()>>,
}

#[derive(Debug)]
struct Shared {
    /// `serverInfo` and `advertise`, sent to every viewer first.
    hello: Vec<String>,
    channels: Vec<LiveChannel>,
    /// Per channel: for latched ones, the last message as (log time, payload) once one came.
    latched: Mutex<Vec<Option<LastMessage>>>,
    clients: Mutex<Vec<Arc<Client>>>,
    threads: Mutex<Vec<JoinHandle<()>>>,
    /// `viewers`, `viewers_dropped`, `messages_skipped`.
    counts: FaultCounts,
    stop: AtomicBool,
    settings: LiveSettings,
    /// Viewers connected now.
    connected: Arc<AtomicUsize>,
}

/// A channel's last message: log time (ns) and CDR bytes.
type LastMessage = (u64, Vec<u8>);

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl LiveServer {
    /// Offers a written message to the viewers subscribed to its channel. Never blocks on a
    /// viewer: a full queue skips the message for that viewer.
    pub fn offer(&self, channel: usize, log_time_nanos: u64, data: &[u8]) {
        if self.shared.channels.get(channel).is_some_and(|c| c.latched) {
            if let Some(last) = lock(&self.shared.latched).get_mut(channel) {
                *last = Some((log_time_nanos, data.to_vec()));
            }
        }
        let clients = lock(&self.shared.clients);
        for c in clients.iter() {
            let Some(sub) = lock(&c.subs).get(&channel).copied() else {
                continue;
            };
            let f = protocol::message_data_frame(sub, log_time_nanos, data);
            if !c.push(f, self.shared.settings.queue_bytes) {
                self.shared.counts.add("messages_skipped", 1);
            }
        }
    }

    /// Viewers connected now.
    pub fn viewers(&self) -> usize {
        self.shared.connected.load(Ordering::Relaxed)
    }

    /// What happened so far: `viewers` (connections accepted), `viewers_dropped` (stalled or
    /// broken), `messages_skipped` (not sent to a viewer that was behind).
    pub fn counts(&self) -> &FaultCounts {
        &self.shared.counts
    }

    /// Says goodbye to every viewer (a close frame, flushed for at most the stall time) and
    /// stops the threads.
    pub fn shutdown(mut self) {
        self.stop_threads();
    }

    fn stop_threads(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(a) = self.accept.take() {
            let _ = a.join();
        }
        for c in lock(&self.shared.clients).iter() {
            c.close(close_payload(1001, "session ended"));
        }
        let threads = std::mem::take(&mut *lock(&self.shared.threads));
        for t in threads {
            let _ = t.join();
        }
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if self.accept.is_some() {
            self.stop_threads();
        }
    }
}

/// A close frame's payload: status code and reason.
fn close_payload(code: u16, reason: &str) -> Vec<u8> {
    let mut p = code.to_be_bytes().to_vec();
    p.extend_from_slice(reason.as_bytes());
    p
}

/// One viewer.
#[derive(Debug)]
struct Client {
    peer: SocketAddr,
    stream: TcpStream,
    /// Channel index to subscription id.
    subs: Mutex<HashMap<usize, u32>>,
    out: Mutex<Outbox>,
    ready: Condvar,
}

#[derive(Debug, Default)]
struct Outbox {
    frames: VecDeque<Vec<u8>>,
    bytes: usize,
    /// No more frames after these (a close frame was queued, or the writer failed).
    closed: bool,
}

impl Client {
    /// Queues a data frame unless the queue is over `budget` bytes; false when skipped.
    fn push(&self, f: Vec<u8>, budget: usize) -> bool {
        let mut out = lock(&self.out);
        if out.closed {
            return true;
        }
        if out.bytes + f.len() > budget && !out.frames.is_empty() {
            return false;
        }
        out.bytes += f.len();
        out.frames.push_back(f);
        drop(out);
        self.ready.notify_one();
        true
    }

    /// Queues a protocol frame (never skipped: they are small and rare).
    fn push_control(&self, f: Vec<u8>) {
        let mut out = lock(&self.out);
        if out.closed {
            return;
        }
        out.bytes += f.len();
        out.frames.push_back(f);
        drop(out);
        self.ready.notify_one();
    }

    fn send_text(&self, text: &str) {
        self.push_control(frame::frame(Opcode::Text, text.as_bytes()));
    }

    /// Queues a close frame; nothing is queued after it.
    fn close(&self, payload: Vec<u8>) {
        let mut out = lock(&self.out);
        if !out.closed {
            out.frames.push_back(frame::frame(Opcode::Close, &payload));
            out.closed = true;
        }
        drop(out);
        self.ready.notify_one();
    }

    /// Marks the connection dead and wakes everything blocked on it.
    fn kill(&self) {
        lock(&self.out).closed = true;
        self.ready.notify_one();
        let _ = self.stream.shutdown(Shutdown::Both);
    }
}

fn accept_loop(listener: &TcpListener, shared: &Arc<Shared>) {
    while !shared.stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, peer)) => {
                let conn_shared = Arc::clone(shared);
                let spawned = std::thread::Builder::new()
                    .name(format!("live-{peer}"))
                    .spawn(move || serve_connection(stream, peer, &conn_shared));
                if let Ok(h) = spawned {
                    lock(&shared.threads).push(h);
                }
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(50)),
        }
    }
}

/// Reads the upgrade request (5 s at most) and answers it; the accepted stream, or `None`.
fn handshake(stream: &mut TcpStream) -> Option<()> {
    stream.set_read_timeout(Some(Duration::from_secs(5))).ok()?;
    let mut head = Vec::new();
    let mut buf = [0u8; 2048];
    let end = loop {
        let n = stream.read(&mut buf).ok()?;
        if n == 0 {
            return None;
        }
        head.extend_from_slice(&buf[..n]);
        if let Some(end) = handshake::head_end(&head) {
            break end;
        }
        if head.len() > handshake::MAX_REQUEST_BYTES {
            let why = handshake::Refused("request head too long".into());
            let _ = stream.write_all(handshake::refusal_response(&why).as_bytes());
            return None;
        }
    };
    // A client may not send frames before the 101, so nothing follows the head.
    let answer =
        handshake::parse_upgrade(&head[..end]).and_then(|up| handshake::accept_response(&up));
    match answer {
        Ok(resp) => {
            stream.write_all(resp.as_bytes()).ok()?;
            stream.set_read_timeout(None).ok()?;
            Some(())
        }
        Err(why) => {
            let _ = stream.write_all(handshake::refusal_response(&why).as_bytes());
            None
        }
    }
}

/// One connection: the handshake, then this thread reads the viewer's requests while a second
/// one writes its queue.
fn serve_connection(mut stream: TcpStream, peer: SocketAddr, shared: &Arc<Shared>) {
    let _ = stream.set_nodelay(true);
    if stream.set_nonblocking(false).is_err() || handshake(&mut stream).is_none() {
        let _ = stream.shutdown(Shutdown::Both);
        return;
    }
    let (Ok(write_half), Ok(handle)) = (stream.try_clone(), stream.try_clone()) else {
        return;
    };
    let _ = write_half.set_write_timeout(Some(shared.settings.stall));
    // The kernel's buffer would otherwise grow to megabytes and hide a viewer that stopped
    // reading for many seconds; with this one, a stopped viewer stalls a write within about a
    // second and is dropped after the stall time.
    let _ = rustix::net::sockopt::set_socket_send_buffer_size(&write_half, SEND_BUFFER_BYTES);
    let client = Arc::new(Client {
        peer,
        stream: handle,
        subs: Mutex::new(HashMap::new()),
        out: Mutex::new(Outbox::default()),
        ready: Condvar::new(),
    });
    for text in &shared.hello {
        client.send_text(text);
    }
    shared.counts.add("viewers", 1);
    lock(&shared.clients).push(Arc::clone(&client));
    shared.connected.fetch_add(1, Ordering::Relaxed);
    let writer_client = Arc::clone(&client);
    let writer_shared = Arc::clone(shared);
    let writer = std::thread::Builder::new()
        .name(format!("live-out-{peer}"))
        .spawn(move || write_loop(write_half, &writer_client, &writer_shared));
    if writer.is_ok() {
        read_loop(stream, &client, shared);
    }
    client.close(close_payload(1000, ""));
    if let Ok(w) = writer {
        let _ = w.join();
    }
    client.kill();
    lock(&shared.clients).retain(|c| !Arc::ptr_eq(c, &client));
    shared.connected.fetch_sub(1, Ordering::Relaxed);
}

/// Writes the viewer's queue until it is closed and empty; a write error or a write stalled
/// for the stall time drops the viewer.
fn write_loop(mut stream: TcpStream, client: &Client, shared: &Shared) {
    loop {
        let (frames, closed) = {
            let mut out = lock(&client.out);
            while out.frames.is_empty() && !out.closed {
                out = client
                    .ready
                    .wait(out)
                    .unwrap_or_else(PoisonError::into_inner);
            }
            out.bytes = 0;
            (std::mem::take(&mut out.frames), out.closed)
        };
        for f in &frames {
            if stream.write_all(f).is_err() {
                // A viewer that went away while being said goodbye to was not dropped.
                if !closed {
                    shared.counts.add("viewers_dropped", 1);
                }
                client.kill();
                return;
            }
        }
        if closed {
            let _ = stream.flush();
            // Let the viewer answer the close before the reader's socket goes.
            let _ = stream.shutdown(Shutdown::Write);
            return;
        }
    }
}

/// Reads the viewer's messages until it closes, breaks the protocol, or the server stops.
fn read_loop(mut stream: TcpStream, client: &Client, shared: &Shared) {
    let mut decoder = Decoder::new(1 << 20);
    let mut buf = vec![0u8; 8192];
    // The reader wakes now and then to see whether the server is stopping.
    let _ = stream.set_read_timeout(Some(Duration::from_millis(200)));
    let mut closing_since: Option<Instant> = None;
    loop {
        if shared.stop.load(Ordering::SeqCst) || lock(&client.out).closed {
            // Wait briefly for the viewer's close answer, then go.
            let since = *closing_since.get_or_insert_with(Instant::now);
            if since.elapsed() > shared.settings.stall {
                return;
            }
        }
        let n = match stream.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => n,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => continue,
            Err(_) => return,
        };
        decoder.push(&buf[..n]);
        loop {
            match decoder.next_message() {
                Ok(None) => break,
                Ok(Some(m)) => match m.op {
                    Opcode::Text => handle_text(&m.payload, client, shared),
                    Opcode::Ping => client.push_control(frame::frame(Opcode::Pong, &m.payload)),
                    Opcode::Close => {
                        let code = m.payload.get(..2).map_or(vec![], <[u8]>::to_vec);
                        client.close(code);
                        return;
                    }
                    // No client publishing is offered; pongs need nothing.
                    Opcode::Binary | Opcode::Pong | Opcode::Continuation => {}
                },
                Err(e) => {
                    client.send_text(&protocol::status(Level::Error, &e.to_string()));
                    client.close(close_payload(1002, "protocol error"));
                    return;
                }
            }
        }
    }
}

fn handle_text(payload: &[u8], client: &Client, shared: &Shared) {
    let text = String::from_utf8_lossy(payload);
    match protocol::parse_client(&text) {
        Ok(ClientOp::Subscribe(subs)) => {
            for (sub, channel_id) in subs {
                let index = (channel_id as usize).wrapping_sub(1);
                if index >= shared.channels.len() {
                    client.send_text(&protocol::status(
                        Level::Warning,
                        &format!("subscribe: no channel {channel_id}"),
                    ));
                    continue;
                }
                {
                    let mut subs = lock(&client.subs);
                    if subs.values().any(|&s| s == sub) {
                        drop(subs);
                        client.send_text(&protocol::status(
                            Level::Error,
                            &format!("subscribe: subscription id {sub} is in use"),
                        ));
                        continue;
                    }
                    subs.insert(index, sub);
                }
                let last = lock(&shared.latched).get(index).cloned().flatten();
                if let Some((t, data)) = last {
                    client.push_control(protocol::message_data_frame(sub, t, &data));
                }
            }
        }
        Ok(ClientOp::Unsubscribe(ids)) => {
            lock(&client.subs).retain(|_, s| !ids.contains(s));
        }
        Ok(ClientOp::Unsupported(op)) => client.send_text(&protocol::status(
            Level::Warning,
            &format!("{op} is not offered by this server (it only serves the session)"),
        )),
        Err(e) => client.send_text(&protocol::status(
            Level::Error,
            &format!("from {}: {e}", client.peer),
        )),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use std::io::{Read, Write};

    use super::*;

    #[test]
    fn only_loopback_addresses_are_served() {
        assert_eq!(parse_addr(DEFAULT_ADDR).unwrap().port(), 8765);
        assert!(parse_addr("[::1]:8765").unwrap().ip().is_loopback());
        assert!(parse_addr("0.0.0.0:8765").unwrap_err().contains("SSH"));
        assert!(parse_addr("192.168.1.5:8765").is_err());
        assert!(
            parse_addr("localhost")
                .unwrap_err()
                .contains("not an address")
        );
        let far = LiveSettings::at("10.0.0.1:8765".parse().unwrap());
        assert_eq!(
            LiveBinding::bind(far).unwrap_err().kind(),
            ErrorKind::InvalidInput
        );
    }

    /// What the server answers to `request` (it closes after a refusal).
    fn answer(addr: SocketAddr, request: &str) -> String {
        let mut s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        s.write_all(request.as_bytes()).unwrap();
        let mut out = Vec::new();
        let mut buf = [0u8; 4096];
        while let Ok(n) = s.read(&mut buf) {
            if n == 0 {
                break;
            }
            out.extend_from_slice(&buf[..n]);
            if handshake::head_end(&out).is_some() && out.starts_with(b"HTTP/1.1 101") {
                break;
            }
        }
        String::from_utf8_lossy(&out).into_owned()
    }

    #[test]
    fn a_browser_or_a_client_without_the_subprotocol_is_told_why() {
        let binding = LiveBinding::bind(LiveSettings::at("127.0.0.1:0".parse().unwrap())).unwrap();
        let addr = binding.addr();
        let server = binding
            .start(vec![LiveChannel {
                topic: "/t".into(),
                schema_name: "std_msgs/msg/Empty".into(),
                schema: String::new(),
                latched: false,
            }])
            .unwrap();
        let plain = answer(addr, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
        assert!(plain.starts_with("HTTP/1.1 400"), "{plain}");
        assert!(plain.contains("Foxglove WebSocket"), "{plain}");
        let upgrade = "GET / HTTP/1.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
                       Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n";
        let other = answer(
            addr,
            &format!("{upgrade}Sec-WebSocket-Protocol: chat\r\n\r\n"),
        );
        assert!(other.starts_with("HTTP/1.1 400") && other.contains(handshake::SUBPROTOCOL));
        let ok = answer(
            addr,
            &format!(
                "{upgrade}Sec-WebSocket-Protocol: {}\r\n\r\n",
                handshake::SUBPROTOCOL
            ),
        );
        assert!(ok.starts_with("HTTP/1.1 101"), "{ok}");
        server.shutdown();
    }

    /// Polls `f` for up to 5 s.
    fn eventually(f: impl Fn() -> bool) -> bool {
        let end = Instant::now() + Duration::from_secs(5);
        while Instant::now() < end {
            if f() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        false
    }

    #[test]
    fn a_viewer_is_greeted_counted_while_connected_and_forgotten_when_gone() {
        let binding = LiveBinding::bind(LiveSettings::at("127.0.0.1:0".parse().unwrap())).unwrap();
        let (addr, connected) = (binding.addr(), binding.connected());
        let server = binding.start(Vec::new()).unwrap();
        let mut s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let request = format!(
            "GET / HTTP/1.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\
             Sec-WebSocket-Protocol: {}\r\n\r\n",
            handshake::SUBPROTOCOL
        );
        s.write_all(request.as_bytes()).unwrap();
        // The 101, then serverInfo and advertise as unmasked text frames.
        let mut got = Vec::new();
        let mut buf = [0u8; 4096];
        while !String::from_utf8_lossy(&got).contains("\"advertise\"") {
            let n = s.read(&mut buf).unwrap();
            assert!(n > 0, "closed early: {}", String::from_utf8_lossy(&got));
            got.extend_from_slice(&buf[..n]);
        }
        let text = String::from_utf8_lossy(&got);
        let info = text.find("\"serverInfo\"").unwrap();
        assert!(info < text.find("\"advertise\"").unwrap());
        assert!(eventually(|| connected.load(Ordering::Relaxed) == 1));
        assert_eq!(server.viewers(), 1);
        assert_eq!(server.counts().get("viewers"), 1);
        drop(s);
        assert!(eventually(|| server.viewers() == 0));
        assert_eq!(server.counts().get("viewers_dropped"), 0);
        server.shutdown();
    }
}
