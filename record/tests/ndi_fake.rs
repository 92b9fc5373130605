//! A fake NDI Aurora behind the `Transport` seam, written here from the Combined API's
//! documentation (the research notes on NDI's API guide, ndicapi and scikit-surgerynditracker),
//! not from this crate's parser: its own bit-wise CRC, its own command parsing and reply
//! building. It answers synchronously (a reply is ready when the command is written), and
//! carries the faults real trackers have: a reply with a corrupt CRC, polls it does not
//! answer (stalled), a tool that goes missing, the adapter unplugged, and a power cycle (back
//! at 9600 bit/s, all handles lost).
//!
//! Agreeing with it proves only that the crate agrees with my reading of the protocol; no
//! real tracker was involved.
//!
//! `ctr-bench serve` uses this same file as the simulated bench's tracker (included by path in
//! `bench-serve/src/tracker.rs`), with the bench's EM tip as its [`PoseSource`].

use std::collections::{BTreeMap, VecDeque};
use std::io;
use std::os::fd::OwnedFd;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::Duration;

use rustix::event::{PollFd, PollFlags, Timespec, poll};
use rustix::pty::{OpenptFlags, grantpt, openpt, ptsname, unlockpt};

use ctr_record::ndi::Transport;

/// CRC-16/ARC, bit by bit (the crate's is table-driven).
pub fn crc(bytes: &[u8]) -> u16 {
    let mut crc = 0u16;
    for &b in bytes {
        crc ^= u16::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xA001
            } else {
                crc >> 1
            };
        }
    }
    crc
}

/// A tool's pose in one frame (what the fake reports for a valid handle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FakePose {
    pub q_wxyz: [f32; 4],
    pub position_mm: [f32; 3],
    pub rms_mm: f32,
}

/// One port of the fake.
#[derive(Debug, Clone, Default)]
struct Port {
    initialized: bool,
    enabled: bool,
}

/// What the fake does on each poll (`BX`/`TX` in tracking mode), by poll index.
#[derive(Debug, Clone, Default)]
pub struct Script {
    /// Polls whose reply has one CRC digit (or byte) changed.
    pub corrupt: Vec<usize>,
    /// Polls not answered at all.
    pub stalled: Vec<usize>,
    /// Frames (by frame number) in which the second tool is missing.
    pub missing_frames: std::ops::Range<u32>,
    /// Frames (by frame number) in which the first tool is out of the volume (transform
    /// still reported, as option 0x0800 asks).
    pub out_of_volume_frames: std::ops::Range<u32>,
    /// Polls per tracker frame (a host polling faster than the tracker measures sees the
    /// same frame number again).
    pub polls_per_frame: usize,
    /// The poll from which the adapter is unplugged, and for how many attempts (writes and
    /// opens) it stays so: reads, writes and opens fail meanwhile.
    pub unplugged: Option<(usize, usize)>,
    /// The poll at which the tracker power-cycles (back at 9600 bit/s, handles lost).
    pub restart_at: Option<usize>,
}

/// Where the fake's poses come from instead of [`FakeAurora::pose`]: handle and frame number
/// to the pose, `None` for a tool that is missing (out of the field).
pub type PoseSource = Box<dyn FnMut(u8, u32) -> Option<FakePose> + Send>;

/// The fake tracker.
pub struct FakeAurora {
    /// The device's rate and the host's (set through the transport).
    device_baud: u32,
    host_baud: u32,
    /// Replies waiting to be read, each byte with the rate it was sent at.
    out: VecDeque<(u8, u32)>,
    /// Command bytes received and not yet complete.
    pending: Vec<u8>,
    ports: BTreeMap<u8, Port>,
    tracking: bool,
    initialized: bool,
    freeze_tag: String,
    /// First frame number.
    pub first_frame: u32,
    polls: usize,
    unplugged_polls: usize,
    /// Unplugged at the last write.
    gone: bool,
    pub script: Script,
    /// Every command received, as text without CRC (`INIT:`, `PINIT:0A`, ...).
    pub log: Vec<String>,
    /// Every pose reported, by (handle, frame number).
    pub reported: BTreeMap<(u8, u32), FakePose>,
    /// Frames (numbers) of every tracking reply sent intact.
    pub frames_sent: Vec<u32>,
    /// When each frame's first intact reply was sent (wall clock, ns since 1970).
    pub sent_at_nanos: BTreeMap<u32, u64>,
    /// The poses reported, when not the helix of [`FakeAurora::pose`] (the bench's EM tip).
    pub poses: Option<PoseSource>,
}

impl FakeAurora {
    /// Two tools, on port handles 0x0A and 0x0B, at power-on (9600 bit/s).
    pub fn new(freeze_tag: &str) -> Self {
        let ports = [(0x0A, Port::default()), (0x0B, Port::default())].into();
        FakeAurora {
            device_baud: 9600,
            host_baud: 9600,
            out: VecDeque::new(),
            pending: Vec::new(),
            ports,
            tracking: false,
            initialized: false,
            freeze_tag: freeze_tag.to_owned(),
            first_frame: 1000,
            polls: 0,
            unplugged_polls: 0,
            gone: false,
            script: Script {
                polls_per_frame: 1,
                ..Script::default()
            },
            log: Vec::new(),
            reported: BTreeMap::new(),
            frames_sent: Vec::new(),
            sent_at_nanos: BTreeMap::new(),
            poses: None,
        }
    }

    /// The fake with one tool only, on port handle 0x0A.
    pub fn one_tool(mut self) -> Self {
        self.ports.retain(|h, _| *h == 0x0A);
        self
    }

    /// The fake as if left at `bps` by an earlier session (it ignores 9600 bit/s commands).
    pub fn left_at(mut self, bps: u32) -> Self {
        self.device_baud = bps;
        self
    }

    /// The pose of handle `h` in frame `f`: a helix, so that every frame differs.
    pub fn pose(h: u8, f: u32) -> FakePose {
        let a = f as f32 * 0.01 + f32::from(h);
        let (s, c) = (0.5 * a).sin_cos();
        FakePose {
            q_wxyz: [c, 0.0, 0.0, s],
            position_mm: [100.0 * a.cos(), 100.0 * a.sin(), -150.0 + 0.1 * f as f32],
            rms_mm: 0.1 + 0.001 * (f % 7) as f32,
        }
    }

    fn unplugged(&self) -> bool {
        self.script
            .unplugged
            .is_some_and(|(from, n)| self.polls >= from && self.unplugged_polls < n)
    }

    fn send_text(&mut self, payload: &str, corrupt: bool) {
        let mut crc = crc(payload.as_bytes());
        if corrupt {
            crc ^= 0x0010;
        }
        let bytes = format!("{payload}{crc:04X}\r");
        let rate = self.device_baud;
        self.out.extend(bytes.bytes().map(|b| (b, rate)));
    }

    fn error(&mut self, code: u8) {
        self.send_text(&format!("ERROR{code:02X}"), false);
    }

    fn handle_command(&mut self, line: &[u8]) {
        // `NAME:args` + 4 hex CRC (the crate always sends the CRC).
        let Some(text) = line.get(..line.len().saturating_sub(4)) else {
            return self.error(0x03);
        };
        let text = String::from_utf8_lossy(text).into_owned();
        let given =
            String::from_utf8_lossy(line.get(text.len()..).unwrap_or_default()).into_owned();
        if u16::from_str_radix(&given, 16).ok() != Some(crc(text.as_bytes())) {
            return self.error(0x04);
        }
        self.log.push(text.clone());
        let Some((name, args)) = text.split_once(':') else {
            return self.error(0x01);
        };
        let handle = |s: &str| u8::from_str_radix(s.get(..2).unwrap_or(""), 16).ok();
        match name {
            "INIT" => {
                self.initialized = true;
                self.send_text("OKAY", false);
            }
            "COMM" => {
                let rate = match args.as_bytes().first() {
                    Some(b'0') => 9600,
                    Some(b'2') => 19_200,
                    Some(b'3') => 38_400,
                    Some(b'4') => 57_600,
                    Some(b'5') => 115_200,
                    Some(b'6') => 921_600,
                    _ => return self.error(0x06),
                };
                // OKAY at the old rate, then the switch.
                self.send_text("OKAY", false);
                self.device_baud = rate;
            }
            _ if !self.initialized => self.error(0x10),
            "PHSR" => {
                let which = args.parse::<u8>().unwrap_or(0);
                let list: Vec<(u8, u16)> = self
                    .ports
                    .iter()
                    .filter(|(_, p)| match which {
                        1 => false,
                        2 => !p.initialized,
                        3 => p.initialized && !p.enabled,
                        4 => p.enabled,
                        _ => true,
                    })
                    .map(|(h, p)| {
                        let mut s = 0x01;
                        if p.initialized {
                            s |= 0x10;
                        }
                        if p.enabled {
                            s |= 0x20;
                        }
                        (*h, s)
                    })
                    .collect();
                let mut reply = format!("{:02X}", list.len());
                for (h, s) in list {
                    reply.push_str(&format!("{h:02X}{s:03X}"));
                }
                self.send_text(&reply, false);
            }
            "PINIT" | "PENA" => {
                let Some(h) = handle(args) else {
                    return self.error(0x07);
                };
                let Some(p) = self.ports.get_mut(&h) else {
                    return self.error(0x08);
                };
                if name == "PINIT" {
                    p.initialized = true;
                } else if !p.initialized {
                    return self.error(0x0E);
                } else if args.get(2..) != Some("D") {
                    return self.error(0x09);
                } else {
                    p.enabled = true;
                }
                self.send_text("OKAY", false);
            }
            "VER" => {
                let text = format!(
                    "Aurora Control Firmware\nNDI S/N: FAKE-0001\nFreeze Tag: {}\n\
                     Freeze Date: 2013-07-25\n(C) Northern Digital Inc.\n",
                    self.freeze_tag
                );
                self.send_text(&text, false);
            }
            // Tool information, basic block (option 0001): not available while tracking.
            "PHINF" if self.tracking => self.error(0x0C),
            "PHINF" => {
                let Some(h) = handle(args) else {
                    return self.error(0x07);
                };
                let Some(p) = self.ports.get(&h) else {
                    return self.send_text("UNOCCUPIED", false);
                };
                let mut status = 0x01;
                if p.initialized {
                    status |= 0x10;
                }
                if p.enabled {
                    status |= 0x20;
                }
                let reply = format!(
                    "0B010000{:<12}001{:08X}{status:02X}",
                    "NDI",
                    0xFA4E_0000 + u32::from(h)
                );
                self.send_text(&reply, false);
            }
            "TSTART" => {
                self.tracking = true;
                self.send_text("OKAY", false);
            }
            "TSTOP" => {
                self.tracking = false;
                self.send_text("OKAY", false);
            }
            "BX" | "TX" if !self.tracking => self.error(0x0C),
            "BX" | "TX" => self.poll(name == "BX"),
            _ => self.error(0x01),
        }
    }

    fn poll(&mut self, binary: bool) {
        let k = self.polls;
        self.polls += 1;
        if self.script.stalled.contains(&k) {
            return;
        }
        let f = self.first_frame + (k / self.script.polls_per_frame.max(1)) as u32;
        let corrupt = self.script.corrupt.contains(&k);
        let enabled: Vec<u8> = self
            .ports
            .iter()
            .filter(|(_, p)| p.enabled)
            .map(|(h, _)| *h)
            .collect();
        let second = enabled.get(1).copied();
        let first = enabled.first().copied();
        let mut readings: Vec<(u8, Option<FakePose>, u32)> = Vec::new();
        for &h in &enabled {
            let missing = Some(h) == second && self.script.missing_frames.contains(&f);
            let oov = Some(h) == first && self.script.out_of_volume_frames.contains(&f);
            let status = 0x31 | if oov { 0x40 } else { 0 };
            let pose = match (&mut self.poses, missing) {
                (_, true) => None,
                (Some(source), false) => source(h, f),
                (None, false) => Some(Self::pose(h, f)),
            };
            readings.push((h, pose, status));
        }
        if !corrupt {
            self.frames_sent.push(f);
            let now = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
            self.sent_at_nanos.entry(f).or_insert(now);
            for (h, p, _) in &readings {
                if let Some(p) = p {
                    self.reported.insert((*h, f), *p);
                }
            }
        }
        if binary {
            let mut body = vec![readings.len() as u8];
            for (h, p, status) in &readings {
                body.push(*h);
                match p {
                    Some(p) => {
                        body.push(0x01);
                        for v in p.q_wxyz.iter().chain(&p.position_mm).chain([&p.rms_mm]) {
                            body.extend_from_slice(&v.to_le_bytes());
                        }
                    }
                    None => body.push(0x02),
                }
                body.extend_from_slice(&status.to_le_bytes());
                body.extend_from_slice(&f.to_le_bytes());
            }
            body.extend_from_slice(&0u16.to_le_bytes());
            let mut frame = vec![0xC4, 0xA5];
            frame.extend_from_slice(&(body.len() as u16).to_le_bytes());
            let header_crc = crc(&frame);
            frame.extend_from_slice(&header_crc.to_le_bytes());
            frame.extend_from_slice(&body);
            let body_crc = crc(&body) ^ if corrupt { 0x0100 } else { 0 };
            frame.extend_from_slice(&body_crc.to_le_bytes());
            let rate = self.device_baud;
            self.out.extend(frame.into_iter().map(|b| (b, rate)));
        } else {
            let mut text = format!("{:02X}", readings.len());
            let signed = |v: f32, scale: f32, digits: usize| {
                let n = (v * scale).round() as i64;
                format!("{}{:0digits$}", if n < 0 { '-' } else { '+' }, n.abs())
            };
            for (h, p, status) in &readings {
                text.push_str(&format!("{h:02X}"));
                match p {
                    Some(p) => {
                        for q in p.q_wxyz {
                            text.push_str(&signed(q, 1e4, 5));
                        }
                        for t in p.position_mm {
                            text.push_str(&signed(t, 100.0, 6));
                        }
                        text.push_str(&signed(p.rms_mm, 1e4, 5));
                    }
                    None => text.push_str("MISSING"),
                }
                text.push_str(&format!("{status:08X}{f:08X}\n"));
            }
            text.push_str("0000");
            self.send_text(&text, corrupt);
        }
    }

    fn power_cycle(&mut self) {
        self.device_baud = 9600;
        self.tracking = false;
        self.initialized = false;
        for p in self.ports.values_mut() {
            *p = Port::default();
        }
        self.out.clear();
        self.pending.clear();
    }

    /// Opening the port: fails (as the device file is gone) while unplugged, and counts as
    /// one of the unplugged attempts.
    pub fn open_attempt(&mut self) -> io::Result<()> {
        if self.unplugged() {
            self.unplugged_polls += 1;
            return Err(io::Error::new(io::ErrorKind::NotFound, "no such device"));
        }
        Ok(())
    }

    /// Whether the fake is tracking.
    pub fn tracking(&self) -> bool {
        self.tracking
    }

    /// The device's rate now.
    pub fn device_baud(&self) -> u32 {
        self.device_baud
    }
}

impl Transport for FakeAurora {
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.gone = self.unplugged();
        if self.gone {
            self.unplugged_polls += 1;
            return Err(io::Error::new(io::ErrorKind::NotFound, "no such device"));
        }
        if self.script.restart_at == Some(self.polls) {
            self.script.restart_at = None;
            self.power_cycle();
        }
        if self.host_baud != self.device_baud {
            // At the wrong rate the device sees framing errors: nothing it answers.
            return Ok(());
        }
        for &b in bytes {
            if b == b'\r' {
                let line = std::mem::take(&mut self.pending);
                self.handle_command(&line);
            } else {
                self.pending.push(b);
            }
        }
        Ok(())
    }

    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        if self.gone {
            return Err(io::Error::new(io::ErrorKind::NotFound, "no such device"));
        }
        if self.out.is_empty() {
            // Nothing will come: the wait a real line would take, briefly.
            thread::sleep(timeout.min(Duration::from_millis(1)));
            return Ok(0);
        }
        // Bytes at another rate than the host's arrive as garbage.
        let n = buf.len().min(self.out.len());
        for (slot, (b, rate)) in buf.iter_mut().zip(self.out.drain(..n)) {
            *slot = if rate == self.host_baud { b } else { 0xFF };
        }
        Ok(n)
    }

    fn send_break(&mut self) -> io::Result<()> {
        self.power_cycle();
        self.device_baud = 9600;
        // The reset is answered at 9600.
        self.send_text("RESET", false);
        Ok(())
    }

    fn set_baud(&mut self, bits_per_second: u32) -> io::Result<()> {
        self.host_baud = bits_per_second;
        Ok(())
    }

    fn discard_input(&mut self) -> io::Result<()> {
        self.out.clear();
        Ok(())
    }
}

/// A fake served on a pseudo-terminal: the slave's path (the "serial port"), the fake, the
/// flag that stops the server (the master then closes: the host sees the line hang up) and
/// the server's thread.
pub type PtyServer = (
    PathBuf,
    Arc<Mutex<FakeAurora>>,
    Arc<AtomicBool>,
    thread::JoinHandle<()>,
);

/// A new pseudo-terminal: its master side and the path of its slave side.
pub fn open_pty() -> (OwnedFd, PathBuf) {
    let master: OwnedFd = openpt(OpenptFlags::RDWR | OpenptFlags::NOCTTY).unwrap();
    grantpt(&master).unwrap();
    unlockpt(&master).unwrap();
    let path = PathBuf::from(ptsname(&master, Vec::new()).unwrap().into_string().unwrap());
    (master, path)
}

/// Serves `fake` on a new pseudo-terminal's master side, reading the host's rate from the
/// line's settings (a pty carries no break: the fake starts at its power-on rate).
pub fn serve_on_pty(fake: FakeAurora) -> PtyServer {
    let (master, path) = open_pty();
    let fake = Arc::new(Mutex::new(fake));
    let stop = Arc::new(AtomicBool::new(false));
    let (f, s) = (Arc::clone(&fake), Arc::clone(&stop));
    let handle = thread::spawn(move || {
        let mut buf = [0u8; 4096];
        let ts = Timespec {
            tv_sec: 0,
            tv_nsec: 5_000_000,
        };
        while !s.load(Ordering::SeqCst) {
            let mut fds = [PollFd::new(&master, PollFlags::IN)];
            // Before the slave is opened the master reports a hang-up: wait for it.
            if poll(&mut fds, Some(&ts)).unwrap_or(0) == 0
                || !fds[0].revents().contains(PollFlags::IN)
            {
                thread::sleep(Duration::from_millis(2));
                continue;
            }
            let Ok(n) = rustix::io::read(&master, &mut buf) else {
                continue;
            };
            let mut fake = f.lock().unwrap();
            // The host's rate, from the line's settings.
            if let Ok(t) = rustix::termios::tcgetattr(&master) {
                fake.set_baud(t.output_speed()).unwrap();
            }
            fake.write_all(&buf[..n]).unwrap();
            let mut out = [0u8; 4096];
            loop {
                let m = fake.read(&mut out, Duration::ZERO).unwrap();
                if m == 0 {
                    break;
                }
                let mut rest = &out[..m];
                while !rest.is_empty() {
                    match rustix::io::write(&master, rest) {
                        Ok(k) => rest = &rest[k..],
                        Err(_) => thread::sleep(Duration::from_millis(1)),
                    }
                }
            }
        }
    });
    (path, fake, stop, handle)
}
