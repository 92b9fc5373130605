//! An NDI tracker over any byte transport: the start-up sequence (probe with `INIT`, a serial
//! break when it gets no answer, `COMM`, the port handles freed, initialized and enabled,
//! `VER` to choose `BX` or `TX`, `TSTART`), one tracking frame per [`Tracker::poll`], and
//! `TSTOP`. Every reply is CRC-checked; a bad one, a timeout or garbage is counted in
//! [`Faults`] and returned as an error, never as data.
//!
//! The [`Transport`] is the seam to the hardware: a serial port in a session, a fake device in
//! the tests.

use std::io;
use std::time::{Duration, Instant};

use super::command::{Baud, Command, HandleQuery, TRACKING_REPLY_OPTION};
use super::reply::{
    Answer, Frame, ReplyBuffer, ReplyError, ToolInfo, error_meaning, freeze_tag, parse_phinf,
    parse_phsr,
};
use super::tracking::{TrackingFrame, parse_bx, parse_tx};

/// The bytes between this crate and a tracker.
pub trait Transport: Send {
    /// Writes all of `bytes`.
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()>;
    /// Reads what arrives within `timeout` into `buf`: the count, 0 if nothing came. An error
    /// means the device is gone (unplugged).
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize>;
    /// Sends a serial break (the tracker resets to 9600 bit/s and answers `RESET`).
    fn send_break(&mut self) -> io::Result<()>;
    /// Sets the host side's rate.
    fn set_baud(&mut self, bits_per_second: u32) -> io::Result<()>;
    /// Drops bytes received and not yet read.
    fn discard_input(&mut self) -> io::Result<()>;
}

/// How the tracking data is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplyMode {
    /// `BX`, binary.
    Binary,
    /// `TX`, text.
    Text,
}

/// The configured choice of [`ReplyMode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplyChoice {
    /// Always `BX`.
    Binary,
    /// Always `TX`.
    Text,
    /// From the firmware's `VER:0` freeze tag: `TX` on Aurora revisions 007 and 008, `BX`
    /// otherwise (scikit-surgerynditracker's rule: BX misreported tools on those).
    Auto,
}

/// What the tracker is asked to do at start-up, and how long it is given.
#[derive(Debug, Clone)]
pub struct TrackerSettings {
    /// The rate switched to with `COMM` after `INIT`.
    pub baud: Baud,
    /// BX, TX or from `VER`.
    pub reply: ReplyChoice,
    /// How long a reply may take.
    pub reply_timeout: Duration,
    /// How long the first `INIT` may take before a break is sent (a tracker left at another
    /// rate does not answer at 9600).
    pub probe_timeout: Duration,
    /// How long `RESET` may take after a break (NDI's clients allow 5 to 7 s).
    pub reset_timeout: Duration,
    /// The pause after `COMM`'s `OKAY` before the host switches (ndicapi: 100 ms).
    pub comm_settle: Duration,
    /// Ask each enabled handle for its tool (`PHINF`, before `TSTART`: not available while
    /// tracking); `ctr-record probe` shows them.
    pub tool_info: bool,
}

impl Default for TrackerSettings {
    fn default() -> Self {
        Self {
            baud: Baud::B115200,
            reply: ReplyChoice::Auto,
            reply_timeout: Duration::from_millis(1000),
            probe_timeout: Duration::from_millis(500),
            reset_timeout: Duration::from_secs(7),
            comm_settle: Duration::from_millis(100),
            tool_info: false,
        }
    }
}

/// Faults counted over the tracker's life (none is ever written as data).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Faults {
    /// Replies whose CRC did not match.
    pub bad_crc: u64,
    /// Commands that got no (complete) reply in time.
    pub timeouts: u64,
    /// Replies that were no reply at all, or did not parse.
    pub garbage: u64,
    /// `ERRORxx` replies.
    pub device_errors: u64,
}

/// What went wrong talking to the tracker.
#[derive(Debug, thiserror::Error)]
pub enum NdiError {
    /// The transport failed: the device is gone.
    #[error("the device is gone")]
    Lost(#[source] io::Error),
    /// No reply in time.
    #[error("{command}: no reply within {timeout_ms} ms")]
    Timeout {
        /// The command.
        command: &'static str,
        /// The time allowed.
        timeout_ms: u128,
    },
    /// A reply that is wrong.
    #[error("{command}: {error}")]
    Reply {
        /// The command.
        command: &'static str,
        /// What is wrong.
        error: ReplyError,
    },
    /// The device refused the command.
    #[error("{command}: ERROR{code:02X} ({})", error_meaning(*code))]
    Device {
        /// The command.
        command: &'static str,
        /// The device's error code.
        code: u8,
    },
    /// The reply was not the one expected.
    #[error("{command}: expected {expected}, got {got:?}")]
    Unexpected {
        /// The command.
        command: &'static str,
        /// What was expected.
        expected: &'static str,
        /// What came.
        got: String,
    },
    /// No tool is plugged in (no port handle could be enabled).
    #[error("no port handle could be enabled: is a tool plugged in?")]
    NoTools,
}

impl NdiError {
    /// Whether the device is gone (rather than one reply lost).
    pub fn is_lost(&self) -> bool {
        matches!(self, NdiError::Lost(_))
    }
}

/// A started tracker.
pub struct Tracker<T: Transport> {
    transport: T,
    settings: TrackerSettings,
    buffer: ReplyBuffer,
    faults: Faults,
    handles: Vec<u8>,
    tools: Vec<Option<ToolInfo>>,
    firmware: String,
    mode: ReplyMode,
    tracking: bool,
}

/// Most rounds of `PHSR` / `PINIT` (a tool that needs several, e.g. a dual 5-DoF sensor,
/// shows new handles after each).
const HANDLE_ROUNDS: usize = 4;

impl<T: Transport> Tracker<T> {
    /// Runs the start-up sequence on `transport` and enters tracking mode.
    pub fn start(transport: T, settings: TrackerSettings) -> Result<Self, NdiError> {
        let mut t = Tracker {
            transport,
            settings,
            buffer: ReplyBuffer::new(),
            faults: Faults::default(),
            handles: Vec::new(),
            tools: Vec::new(),
            firmware: String::new(),
            mode: ReplyMode::Binary,
            tracking: false,
        };
        t.initialize()?;
        t.enable_handles()?;
        let ver = t.data(&Command::Ver(0))?;
        t.mode = match t.settings.reply {
            ReplyChoice::Binary => ReplyMode::Binary,
            ReplyChoice::Text => ReplyMode::Text,
            ReplyChoice::Auto => match freeze_tag(&ver) {
                Some(tag)
                    if tag.starts_with("AURORA Rev 007") || tag.starts_with("AURORA Rev 008") =>
                {
                    ReplyMode::Text
                }
                _ => ReplyMode::Binary,
            },
        };
        t.firmware = ver;
        if t.settings.tool_info {
            for h in t.handles.clone() {
                let text = t.data(&Command::Phinf(h))?;
                let info = parse_phinf(&text).map_err(|error| t.bad("PHINF", error))?;
                t.tools.push(info);
            }
        }
        t.okay(&Command::Tstart)?;
        t.tracking = true;
        Ok(t)
    }

    /// `INIT` at 9600 bit/s (after a break if it gets no answer), then `COMM`.
    fn initialize(&mut self) -> Result<(), NdiError> {
        self.transport.set_baud(9600).map_err(NdiError::Lost)?;
        let probe = self.settings.probe_timeout;
        match self.command_within(&Command::Init, probe) {
            Ok(Frame::Text(s)) if Answer::of(&s) == Answer::Okay => {}
            Err(e) if e.is_lost() => return Err(e),
            _ => {
                // Left at another rate, or mid-command: a break resets it to 9600.
                self.buffer.clear();
                self.transport.discard_input().map_err(NdiError::Lost)?;
                self.transport.send_break().map_err(NdiError::Lost)?;
                let reset = self.settings.reset_timeout;
                match self.read_frame("RESET", reset)? {
                    Frame::Text(s) if Answer::of(&s) == Answer::Reset => {}
                    other => {
                        return Err(NdiError::Unexpected {
                            command: "break",
                            expected: "RESET",
                            got: format!("{other:?}"),
                        });
                    }
                }
                self.okay(&Command::Init)?;
            }
        }
        if self.settings.baud != Baud::B9600 {
            self.okay(&Command::Comm(self.settings.baud))?;
            std::thread::sleep(self.settings.comm_settle);
            self.transport
                .set_baud(self.settings.baud.bits_per_second())
                .map_err(NdiError::Lost)?;
        }
        Ok(())
    }

    /// Frees the handles to be freed, initializes the occupied ones and enables them.
    fn enable_handles(&mut self) -> Result<(), NdiError> {
        for (h, _) in self.phsr(HandleQuery::ToFree)? {
            self.okay(&Command::Phf(h))?;
        }
        for _ in 0..HANDLE_ROUNDS {
            let pending = self.phsr(HandleQuery::NotInitialized)?;
            if pending.is_empty() {
                break;
            }
            for (h, _) in pending {
                self.okay(&Command::Pinit(h))?;
            }
        }
        for (h, _) in self.phsr(HandleQuery::NotEnabled)? {
            self.okay(&Command::Pena(h))?;
        }
        let mut enabled: Vec<u8> = self
            .phsr(HandleQuery::Enabled)?
            .into_iter()
            .map(|(h, _)| h)
            .collect();
        enabled.sort_unstable();
        if enabled.is_empty() {
            return Err(NdiError::NoTools);
        }
        self.handles = enabled;
        Ok(())
    }

    fn phsr(&mut self, q: HandleQuery) -> Result<Vec<(u8, u16)>, NdiError> {
        let text = self.data(&Command::Phsr(q))?;
        parse_phsr(&text).map_err(|error| self.bad("PHSR", error))
    }

    /// The enabled port handles, ascending (the order the configured tool names follow).
    pub fn handles(&self) -> &[u8] {
        &self.handles
    }

    /// Each enabled handle's tool (`PHINF`), in [`Tracker::handles`] order; empty unless
    /// [`TrackerSettings::tool_info`] asked for them.
    pub fn tools(&self) -> &[Option<ToolInfo>] {
        &self.tools
    }

    /// The `VER:0` reply.
    pub fn firmware(&self) -> &str {
        &self.firmware
    }

    /// `BX` or `TX`.
    pub fn mode(&self) -> ReplyMode {
        self.mode
    }

    /// The faults counted so far.
    pub fn faults(&self) -> Faults {
        self.faults
    }

    /// The transport (to inspect a fake in tests).
    pub fn transport(&self) -> &T {
        &self.transport
    }

    /// One frame of tracking data. An error is one poll lost (counted), unless
    /// [`NdiError::is_lost`].
    pub fn poll(&mut self) -> Result<TrackingFrame, NdiError> {
        match self.mode {
            ReplyMode::Binary => match self.command(&Command::Bx(TRACKING_REPLY_OPTION))? {
                Frame::Binary(body) => parse_bx(&body).map_err(|error| self.bad("BX", error)),
                Frame::Text(s) => Err(self.refused("BX", &s, "data")),
            },
            ReplyMode::Text => {
                let text = self.data(&Command::Tx(TRACKING_REPLY_OPTION))?;
                parse_tx(&text).map_err(|error| self.bad("TX", error))
            }
        }
    }

    /// Leaves tracking mode (`TSTOP`) and returns the transport.
    pub fn stop(mut self) -> (T, Result<(), NdiError>) {
        let r = if self.tracking {
            self.okay(&Command::Tstop)
        } else {
            Ok(())
        };
        self.tracking = false;
        (self.transport, r)
    }

    /// A reply that did not parse: counted as garbage.
    fn bad(&mut self, command: &'static str, error: ReplyError) -> NdiError {
        self.faults.garbage += 1;
        NdiError::Reply { command, error }
    }

    /// A reply that is not the one expected: counted as garbage.
    fn unexpected(
        &mut self,
        command: &'static str,
        expected: &'static str,
        got: String,
    ) -> NdiError {
        self.faults.garbage += 1;
        NdiError::Unexpected {
            command,
            expected,
            got,
        }
    }

    /// A text reply other than the `expected` one: the device's error, or unexpected.
    fn refused(&mut self, command: &'static str, text: &str, expected: &'static str) -> NdiError {
        match Answer::of(text) {
            Answer::Error(code) => {
                self.faults.device_errors += 1;
                NdiError::Device { command, code }
            }
            _ => self.unexpected(command, expected, text.to_owned()),
        }
    }

    /// Sends `c` and expects `OKAY` (or a warning: done all the same).
    fn okay(&mut self, c: &Command) -> Result<(), NdiError> {
        match self.command(c)? {
            Frame::Text(s) => match Answer::of(&s) {
                Answer::Okay | Answer::Warning(_) => Ok(()),
                _ => Err(self.refused(c.name(), &s, "OKAY")),
            },
            Frame::Binary(_) => Err(self.unexpected(c.name(), "OKAY", "a binary reply".into())),
        }
    }

    /// Sends `c` and expects text data (not an error).
    fn data(&mut self, c: &Command) -> Result<String, NdiError> {
        match self.command(c)? {
            Frame::Text(s) => match Answer::of(&s) {
                Answer::Data(d) => Ok(d),
                _ => Err(self.refused(c.name(), &s, "data")),
            },
            Frame::Binary(_) => {
                Err(self.unexpected(c.name(), "a text reply", "a binary reply".into()))
            }
        }
    }

    fn command(&mut self, c: &Command) -> Result<Frame, NdiError> {
        let timeout = self.settings.reply_timeout;
        self.command_within(c, timeout)
    }

    /// Sends `c` (after dropping any stale reply) and reads its reply.
    fn command_within(&mut self, c: &Command, timeout: Duration) -> Result<Frame, NdiError> {
        self.buffer.clear();
        self.transport.discard_input().map_err(NdiError::Lost)?;
        self.transport
            .write_all(&c.encode())
            .map_err(NdiError::Lost)?;
        self.read_frame(c.name(), timeout)
    }

    /// Reads one reply within `timeout`.
    fn read_frame(&mut self, command: &'static str, timeout: Duration) -> Result<Frame, NdiError> {
        let deadline = Instant::now() + timeout;
        let mut chunk = [0u8; 4096];
        loop {
            if let Some(frame) = self.buffer.take() {
                return frame.map_err(|error| {
                    match error {
                        ReplyError::BadCrc => self.faults.bad_crc += 1,
                        _ => self.faults.garbage += 1,
                    }
                    NdiError::Reply { command, error }
                });
            }
            let left = deadline.saturating_duration_since(Instant::now());
            let n = self
                .transport
                .read(&mut chunk, left)
                .map_err(NdiError::Lost)?;
            // Time is up when nothing more came (a reply already waiting is taken even if this
            // thread was held up past the deadline), or at twice the time whatever comes (a
            // line at the wrong rate streams garbage without a CR).
            let now = Instant::now();
            if now >= deadline && (n == 0 || now >= deadline + timeout) {
                self.faults.timeouts += 1;
                self.buffer.clear();
                return Err(NdiError::Timeout {
                    command,
                    timeout_ms: timeout.as_millis(),
                });
            }
            self.buffer.push(&chunk[..n]);
        }
    }
}
