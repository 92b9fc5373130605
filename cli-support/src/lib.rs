//! `ctr-cli-support`: what the three binaries (`ctr-record`, `ctr-replay`, `ctr-analyze`) do
//! the same way, so that each `main.rs` is three lines and each behaves like the others:
//!
//! - [`main`]: parse the arguments, run, print an error as one line `<bin>: error: <error>:
//!   <cause>: <cause>` (`{:#}`: every library error leaves its cause to `source()` rather
//!   than printing it, so each cause shows once) and exit 2;
//! - [`emit`] and [`outln!`]: text to stdout, where a closed pipe (`| head`) ends the output
//!   quietly instead of failing; [`is_broken_pipe`] for the binaries' own writers;
//! - [`progress_bar`]: a progress bar on stderr when it is a terminal, hidden otherwise.
//!
//! Like ripgrep's `grep-cli`: small, and only what every binary needs.

use std::io::{IsTerminal, Write as _};
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// `writeln!` into a `String` (which cannot fail).
///
/// ```
/// let mut s = String::new();
/// ctr_cli_support::outln!(s, "{} topics", 3);
/// assert_eq!(s, "3 topics\n");
/// ```
#[macro_export]
macro_rules! outln {
    ($s:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($s, $($arg)*);
    }};
}

/// The body of a binary's `main`: parses `C` from the command line (clap prints usage errors
/// and `--help` itself, exit 2 and 0), runs `run`, and on an error prints `<name>: error: ` and
/// the error with its causes (`{:#}`), exiting 2.
pub fn main<C: clap::Parser>(
    name: &str,
    run: impl FnOnce(C) -> anyhow::Result<ExitCode>,
) -> ExitCode {
    let args = C::parse();
    match run(args) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("{name}: error: {err:#}");
            ExitCode::from(2)
        }
    }
}

/// Whether `err` is a closed pipe on the other end (the reader went away, e.g. `| head`).
pub fn is_broken_pipe(err: &std::io::Error) -> bool {
    err.kind() == std::io::ErrorKind::BrokenPipe
}

/// Writes `text` to stdout; a closed pipe is not an error (the output simply ends).
///
/// # Errors
///
/// Any other write error of stdout.
pub fn emit(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if !is_broken_pipe(&e) => Err(e),
        _ => Ok(()),
    }
}

/// A progress bar on stderr when it is a terminal (hidden otherwise), drawn with the indicatif
/// `template` (a bad template falls back to the default bar); `len` is the number of steps, or
/// `None` for a spinner.
pub fn progress_bar(len: Option<u64>, template: &str) -> ProgressBar {
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(len, ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_cause_is_printed_once() {
        // What `main` prints: `{:#}`, which relies on no message repeating its source.
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let err = anyhow::Error::new(io).context("reading a.mcap");
        assert_eq!(format!("{err:#}"), "reading a.mcap: no such file");
    }

    #[test]
    fn broken_pipe_is_recognised() {
        let e = std::io::Error::new(std::io::ErrorKind::BrokenPipe, "closed");
        assert!(is_broken_pipe(&e));
        let e = std::io::Error::other("full");
        assert!(!is_broken_pipe(&e));
    }

    #[test]
    fn a_progress_bar_off_a_terminal_is_hidden() {
        let bar = progress_bar(Some(3), "{bar} {pos}/{len}");
        if !std::io::stderr().is_terminal() {
            assert!(bar.is_hidden());
        }
        let bar = progress_bar(None, "{invalid");
        bar.inc(1);
    }
}
