//! `ctr-record session`: record a real phantom session from the lab's `LAB.toml`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use ctr_formats::{ChunkCompression, WriteSettings};
use ctr_record::status::StatusDisplay;
use ctr_record::{LabRequest, LabSession, RecordError, StopSignal};

/// Arguments of `ctr-record session`.
#[derive(Debug, Args)]
pub struct SessionCli {
    /// The lab's session config: [session], the devices as [[source]], [registration]; see
    /// record/examples/LAB.toml.
    #[arg(long, value_name = "LAB.toml")]
    config: PathBuf,
    /// Output MCAP file.
    #[arg(long, value_name = "FILE.mcap")]
    out: PathBuf,
    /// Stop after this many seconds (default: at Ctrl-C).
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Chunk compression.
    #[arg(long, default_value = "zstd", value_parser = ["zstd", "lz4", "none"])]
    compression: String,
    /// Replace the output file if it exists.
    #[arg(long)]
    force: bool,
    /// No live status on stderr (the summary is still printed).
    #[arg(long, short)]
    quiet: bool,
    /// Do not take phase marks from the terminal's keys ([marks] keys in LAB.toml; by
    /// default one key per phase: c calibration_start, h calibration_end, n
    /// navigation_start, m manipulation_start, e session_end, ...). Keys are read only when
    /// standard input is a terminal and the recorder runs in its foreground.
    #[arg(long)]
    no_keys: bool,
    /// Serve the session live to Foxglove while it records (Foxglove WebSocket protocol, on
    /// a loopback address; default 127.0.0.1:8765). In Foxglove: Open connection > Foxglove
    /// WebSocket > ws://127.0.0.1:8765, then import the layout foxglove/ctr-session.json.
    #[arg(long, value_name = "ADDR", num_args = 0..=1,
          default_missing_value = ctr_record::live::DEFAULT_ADDR,
          value_parser = ctr_record::live::parse_addr)]
    live: Option<std::net::SocketAddr>,
}

/// A library error as the user gave it.
fn with_flag(err: RecordError) -> anyhow::Error {
    match err {
        RecordError::OutputExists { path } => super::output_exists(&path),
        RecordError::BadSetting { ref setting, .. } if setting == "duration_s" => {
            anyhow::Error::new(err).context("--duration")
        }
        err => err.into(),
    }
}

/// Run `ctr-record session`.
pub fn run(a: SessionCli) -> anyhow::Result<ExitCode> {
    let compression: ChunkCompression = a.compression.parse().map_err(anyhow::Error::msg)?;
    let request = LabRequest {
        config: a.config,
        out: a.out.clone(),
        duration_s: a.duration,
        write: WriteSettings {
            compression,
            ..WriteSettings::default()
        },
        force: a.force,
        keyboard: !a.no_keys && ctr_record::marks::stdin_is_interactive(),
        live: a.live.map(|addr| {
            let mut s = ctr_record::live::LiveSettings::at(addr);
            s.metadata = vec![("out".into(), a.out.display().to_string())];
            s
        }),
    };
    // Devices are started here, before the file exists.
    let session = LabSession::new(request).map_err(with_flag)?;
    if !a.quiet {
        for (camera, note) in session.device_notes() {
            eprintln!("{camera}: {note}");
        }
    }
    if let Some(addr) = session.live_addr() {
        // Printed even with --quiet: a script that asked for port 0 needs the port.
        eprintln!("live view: ws://{addr} (Foxglove: Open connection > Foxglove WebSocket)");
    }
    let stop = StopSignal::new();
    ctr_record::signals::install(&stop)?;
    let mut display = StatusDisplay::new(a.quiet);
    let until = a
        .duration
        .map_or("Ctrl-C to stop".to_owned(), |d| format!("of {d:.1} s"));
    let legend = session.keys_legend();
    let live = session.live_addr().zip(session.live_viewers());
    let log = session.mark_log();
    let mut shown = 0;
    let report = session
        .run(&stop, |snap, t| {
            let marks = log.marks();
            let mut footer = Vec::new();
            if let Some(l) = &legend {
                footer.push(format!("marks: {l}"));
            }
            if let Some((addr, viewers)) = &live {
                let n = viewers.load(std::sync::atomic::Ordering::Relaxed);
                let s = if n == 1 { "" } else { "s" };
                footer.push(format!("live view: ws://{addr}, {n} viewer{s}"));
            }
            if let Some((kind, how)) = marks.last() {
                footer.push(format!(
                    "last mark: {} ({how}), {} so far",
                    kind.name(),
                    marks.len()
                ));
            }
            if !std::io::stderr().is_terminal() && !a.quiet {
                for (kind, how) in &marks[shown..] {
                    eprintln!("mark at {t:.1} s: {} ({how})", kind.name());
                }
            }
            shown = marks.len();
            display.update_with(snap, &format!("recorded {t:6.1} s {until}"), &footer)
        })
        .with_context(|| format!("recording {}", a.out.display()))?;
    // A session always ends by its duration or Ctrl-C: nothing to call early.
    Ok(super::summary(&report, false))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use clap::Parser;
    use clap::error::ErrorKind;

    use super::super::{Cli, Command};
    use super::*;

    fn parse(args: &[&str]) -> Result<SessionCli, clap::Error> {
        let argv = ["ctr-record", "session"].iter().chain(args);
        match Cli::try_parse_from(argv)?.command {
            Command::Session(a) => Ok(a),
            other => panic!("not session: {other:?}"),
        }
    }

    #[test]
    fn options_and_their_defaults() {
        let a = parse(&["--config", "LAB.toml", "--out", "s.mcap"]).unwrap();
        assert_eq!(a.config, PathBuf::from("LAB.toml"));
        assert_eq!((a.duration, a.compression.as_str()), (None, "zstd"));
        assert!(!a.force && !a.quiet);
        let a = parse(&[
            "--config",
            "L.toml",
            "--out",
            "s.mcap",
            "--duration",
            "10",
            "--force",
            "-q",
        ])
        .unwrap();
        assert_eq!(a.duration, Some(10.0));
        assert!(a.force && a.quiet);
        assert_eq!(a.live, None);
        let live = |extra: &[&str]| {
            let mut args = vec!["--config", "L", "--out", "s"];
            args.extend_from_slice(extra);
            parse(&args).map(|a| a.live.map(|l| l.to_string()))
        };
        assert_eq!(
            live(&["--live"]).unwrap().as_deref(),
            Some("127.0.0.1:8765")
        );
        assert_eq!(
            live(&["--live", "--force"]).unwrap().as_deref(),
            Some("127.0.0.1:8765")
        );
        assert_eq!(
            live(&["--live", "[::1]:9000"]).unwrap().as_deref(),
            Some("[::1]:9000")
        );
        let err = live(&["--live", "0.0.0.0:8765"]).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::ValueValidation);
        assert!(err.to_string().contains("not a loopback address"), "{err}");
        let kind = |args: &[&str]| parse(args).unwrap_err().kind();
        assert_eq!(
            kind(&["--out", "s.mcap"]),
            ErrorKind::MissingRequiredArgument
        );
        assert_eq!(
            kind(&["--config", "L", "--out", "s", "--duration", "soon"]),
            ErrorKind::ValueValidation
        );
    }
}
