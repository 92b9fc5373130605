//! The live status on stderr: per-channel message counts, rates and drops, refreshed in place
//! on a terminal and printed as a line every few seconds otherwise (logs, CI).

use std::io::{IsTerminal, Write};
use std::time::Duration;

use crate::pipeline::Snapshot;

/// Renders snapshots to stderr.
#[derive(Debug)]
pub struct StatusDisplay {
    tty: bool,
    drawn_lines: usize,
    last_plain: Option<Duration>,
    previous: Option<Snapshot>,
    quiet: bool,
}

fn human_bytes(b: u64) -> String {
    let b = b as f64;
    if b >= 1e9 {
        format!("{:.2} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.0} kB", b / 1e3)
    }
}

impl StatusDisplay {
    /// A display on stderr; `quiet` prints nothing until the final summary.
    pub fn new(quiet: bool) -> Self {
        Self {
            tty: std::io::stderr().is_terminal(),
            drawn_lines: 0,
            last_plain: None,
            previous: None,
            quiet,
        }
    }

    /// The table of channels: topic, messages, rate since the previous snapshot, drops.
    pub fn table(snapshot: &Snapshot, previous: Option<&Snapshot>, header: &str) -> Vec<String> {
        let total_bytes: u64 = snapshot.channels.iter().map(|c| c.bytes).sum();
        let dropped: u64 = snapshot.channels.iter().map(|c| c.dropped).sum();
        let mut lines = vec![format!(
            "{header} {:7.1} s  {}  {} dropped  queued {}",
            snapshot.elapsed.as_secs_f64(),
            human_bytes(total_bytes),
            dropped,
            human_bytes(snapshot.queued_bytes as u64),
        )];
        let width = snapshot
            .channels
            .iter()
            .map(|c| c.topic.len())
            .max()
            .unwrap_or(0);
        for (k, c) in snapshot.channels.iter().enumerate() {
            let rate = previous
                .and_then(|p| {
                    let dt = snapshot.elapsed.checked_sub(p.elapsed)?.as_secs_f64();
                    let before = p.channels.get(k)?.written;
                    (dt > 0.0).then(|| (c.written.saturating_sub(before)) as f64 / dt)
                })
                .map_or_else(String::new, |r| format!("{r:8.1}/s"));
            lines.push(format!(
                "  {:width$}  {:9} msgs {rate:>10}  {:>9}  dropped {}",
                c.topic,
                c.written,
                human_bytes(c.bytes),
                c.dropped,
            ));
        }
        lines
    }

    /// Show `snapshot`, with `header` (e.g. the session time reached) at the start.
    pub fn update(&mut self, snapshot: &Snapshot, header: &str) {
        self.update_with(snapshot, header, &[]);
    }

    /// [`StatusDisplay::update`] with `footer` lines under the table (on a terminal only:
    /// the keys that mark phases, the last mark).
    pub fn update_with(&mut self, snapshot: &Snapshot, header: &str, footer: &[String]) {
        if self.quiet {
            return;
        }
        let mut lines = Self::table(snapshot, self.previous.as_ref(), header);
        lines.extend(footer.iter().cloned());
        let mut err = std::io::stderr().lock();
        if self.tty {
            if self.drawn_lines > 0 {
                let _ = write!(err, "\x1b[{}A", self.drawn_lines);
            }
            for l in &lines {
                let _ = writeln!(err, "\x1b[2K{l}");
            }
            self.drawn_lines = lines.len();
        } else {
            let due = self
                .last_plain
                .is_none_or(|t| snapshot.elapsed.saturating_sub(t) >= Duration::from_secs(5));
            if due {
                let _ = writeln!(err, "{}", lines[0]);
                self.last_plain = Some(snapshot.elapsed);
            }
        }
        self.previous = Some(snapshot.clone());
    }
}
