//! The operator's phase marks during a real session: the same events the bench writes
//! (`calibration_start`, `navigation_start`, ...) on the recorder's `/session/event`, from a
//! key on the recording terminal ([`KeyboardMarks`], one key per event) or from a stylus
//! button ([`ButtonMarks`], each press the next event of a sequence). [`MarkLog`] keeps what
//! was marked for the live status line.

use std::io::{IsTerminal, Read};
use std::os::fd::AsFd;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use ctr_formats::events::EventKind;

use crate::error::Result;
use crate::source::{ChannelSpec, Publisher, Source, StopSignal};

/// The events marked so far, shared between the marking sources and the status line.
#[derive(Debug, Clone, Default)]
pub struct MarkLog(Arc<Mutex<Vec<(EventKind, String)>>>);

impl MarkLog {
    /// Notes that `kind` was marked `how` (`key n`, `grey button`).
    pub fn push(&self, kind: EventKind, how: &str) {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push((kind, how.to_owned()));
    }

    /// Every mark so far, in order.
    pub fn marks(&self) -> Vec<(EventKind, String)> {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }
}

/// The default keys: the first letter of each phase (`h` for homing, which `calibration_end`
/// starts).
pub const DEFAULT_KEYS: [(char, EventKind); 7] = [
    ('b', EventKind::BackgroundStart),
    ('i', EventKind::Insertion),
    ('c', EventKind::CalibrationStart),
    ('h', EventKind::CalibrationEnd),
    ('n', EventKind::NavigationStart),
    ('m', EventKind::ManipulationStart),
    ('e', EventKind::SessionEnd),
];

/// The default sequence a stylus button steps through.
pub const DEFAULT_SEQUENCE: [EventKind; 5] = [
    EventKind::CalibrationStart,
    EventKind::CalibrationEnd,
    EventKind::NavigationStart,
    EventKind::ManipulationStart,
    EventKind::SessionEnd,
];

/// `[c] calibration_start  [n] navigation_start ...` for the status line.
pub fn legend(keys: &[(char, EventKind)]) -> String {
    keys.iter()
        .map(|(k, e)| format!("[{k}] {}", e.name()))
        .collect::<Vec<_>>()
        .join("  ")
}

/// Which button of the Touch stylus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Button {
    /// `grey_button` of `OmniButtonEvent`.
    Grey,
    /// `white_button`.
    White,
}

/// A stylus button that marks phases: each press (0 → 1) writes the next event of
/// `sequence`; presses after the last are ignored.
#[derive(Debug, Clone)]
pub struct ButtonMarks {
    /// The `OmniButtonEvent` topic (one of the session's ros2 sources).
    pub topic: String,
    /// The button.
    pub button: Button,
    /// The events, in the order the presses write them.
    pub sequence: Vec<EventKind>,
    /// Where the marks are noted.
    pub log: MarkLog,
}

/// A [`ButtonMarks`] following its button's state.
#[derive(Debug)]
pub(crate) struct ButtonState {
    pub marks: ButtonMarks,
    held: bool,
    next: usize,
}

impl ButtonState {
    pub fn new(marks: ButtonMarks) -> Self {
        Self {
            marks,
            held: false,
            next: 0,
        }
    }

    /// The event a sample with the buttons `(grey, white)` marks, if it is a press.
    pub fn press(&mut self, grey: i32, white: i32) -> Option<EventKind> {
        let held = match self.marks.button {
            Button::Grey => grey != 0,
            Button::White => white != 0,
        };
        let pressed = held && !self.held;
        self.held = held;
        if !pressed {
            return None;
        }
        let kind = *self.marks.sequence.get(self.next)?;
        self.next += 1;
        Some(kind)
    }
}

/// Marks from the recording terminal's keys (standard input, put in non-canonical mode
/// without echo while the session runs, restored after).
#[derive(Debug)]
pub struct KeyboardMarks {
    keys: Vec<(char, EventKind)>,
    log: MarkLog,
}

impl KeyboardMarks {
    /// Marks from `keys`, noted in `log`.
    pub fn new(keys: Vec<(char, EventKind)>, log: MarkLog) -> Self {
        Self { keys, log }
    }

    /// The event key `byte` marks.
    pub fn mark_for(&self, byte: u8) -> Option<EventKind> {
        let c = char::from(byte).to_ascii_lowercase();
        self.keys.iter().find(|(k, _)| *k == c).map(|(_, e)| *e)
    }
}

/// Whether standard input is a terminal this process may read keys from: a terminal that is
/// not its controlling one, or whose foreground process group it is in (a recorder started in
/// the background with `&` would be stopped by the kernel as soon as it read or set its
/// controlling terminal).
pub fn stdin_is_interactive() -> bool {
    let stdin = std::io::stdin();
    stdin.is_terminal()
        && match rustix::termios::tcgetpgrp(stdin.as_fd()) {
            Ok(fg) => fg == rustix::process::getpgrp(),
            Err(_) => true,
        }
}

/// Standard input's terminal mode, restored when dropped.
struct RawStdin(Option<rustix::termios::Termios>);

impl RawStdin {
    fn enter() -> Self {
        let stdin = std::io::stdin();
        if !stdin_is_interactive() {
            return Self(None);
        }
        let fd = stdin.as_fd();
        let Ok(saved) = rustix::termios::tcgetattr(fd) else {
            return Self(None);
        };
        let mut raw = saved.clone();
        raw.local_modes -= rustix::termios::LocalModes::ICANON | rustix::termios::LocalModes::ECHO;
        raw.special_codes[rustix::termios::SpecialCodeIndex::VMIN] = 1;
        raw.special_codes[rustix::termios::SpecialCodeIndex::VTIME] = 0;
        let _ = rustix::termios::tcsetattr(fd, rustix::termios::OptionalActions::Now, &raw);
        Self(Some(saved))
    }
}

impl Drop for RawStdin {
    fn drop(&mut self) {
        if let Some(saved) = &self.0 {
            let _ = rustix::termios::tcsetattr(
                std::io::stdin().as_fd(),
                rustix::termios::OptionalActions::Now,
                saved,
            );
        }
    }
}

/// Whether standard input has a byte within `timeout`.
fn stdin_ready(timeout: Duration) -> bool {
    let stdin = std::io::stdin();
    let mut fds = [rustix::event::PollFd::new(
        &stdin,
        rustix::event::PollFlags::IN,
    )];
    let ts = rustix::event::Timespec {
        tv_sec: 0,
        tv_nsec: i64::try_from(timeout.as_nanos().min(999_999_999)).unwrap_or(0),
    };
    matches!(rustix::event::poll(&mut fds, Some(&ts)), Ok(n) if n > 0)
}

impl Source for KeyboardMarks {
    fn name(&self) -> &str {
        "keyboard"
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        Vec::new()
    }

    fn run(&mut self, out: &mut Publisher, stop: &StopSignal) -> Result<()> {
        let _raw = RawStdin::enter();
        let mut buf = [0u8; 16];
        while !stop.is_stopped() {
            if !stdin_ready(Duration::from_millis(100)) {
                continue;
            }
            let n = match std::io::stdin().lock().read(&mut buf) {
                Ok(0) => break, // end of input: no more keys, the session goes on
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(_) => break,
            };
            for &b in &buf[..n] {
                if let Some(kind) = self.mark_for(b) {
                    let how = format!("key {}", char::from(b).to_ascii_lowercase());
                    out.session_event(out.clock().log_time(0), kind, &how)?;
                    self.log.push(kind, &how);
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_and_presses_mark_their_events() {
        let k = KeyboardMarks::new(DEFAULT_KEYS.to_vec(), MarkLog::default());
        assert_eq!(k.mark_for(b'n'), Some(EventKind::NavigationStart));
        assert_eq!(k.mark_for(b'N'), Some(EventKind::NavigationStart));
        assert_eq!(k.mark_for(b'x'), None);
        assert!(legend(&DEFAULT_KEYS).contains("[h] calibration_end"));
        let mut b = ButtonState::new(ButtonMarks {
            topic: "/phantom/button".into(),
            button: Button::Grey,
            sequence: vec![EventKind::NavigationStart, EventKind::SessionEnd],
            log: MarkLog::default(),
        });
        // Held across samples is one press; the white button is not this one.
        let presses: Vec<Option<EventKind>> =
            [(1, 0), (1, 0), (0, 1), (0, 0), (1, 1), (0, 0), (1, 0)]
                .into_iter()
                .map(|(g, w)| b.press(g, w))
                .collect();
        assert_eq!(
            presses,
            [
                Some(EventKind::NavigationStart),
                None,
                None,
                None,
                Some(EventKind::SessionEnd),
                None,
                None
            ]
        );
    }
}
