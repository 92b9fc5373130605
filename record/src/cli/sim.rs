//! `ctr-record sim`: record a session on the simulated phantom bench.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use ctr_formats::{ChunkCompression, WriteSettings};
use ctr_record::status::StatusDisplay;
use ctr_record::{SimArgs, SimSession, StopSignal};
use ctr_robot::ControllerKind;

/// Arguments of `ctr-record sim`.
#[derive(Debug, Args)]
pub struct SimCli {
    /// Scenario TOML (target, phase durations, circle radius, cameras, noise, seed); see
    /// sample_logs/scenarios/.
    #[arg(long, value_name = "FILE")]
    scenario: PathBuf,
    /// Output MCAP file.
    #[arg(long, value_name = "FILE.mcap")]
    out: PathBuf,
    /// Controller in the loop.
    #[arg(long, value_enum, default_value = "qp-shape")]
    controller: ControllerArg,
    /// Controller settings TOML ([dls], [qp], [algorithm]); default: the paper's.
    #[arg(long, value_name = "FILE")]
    settings: Option<PathBuf>,
    /// Tube set (builtin 1 or 2, or a TOML file), overriding the scenario's.
    #[arg(long)]
    tube_set: Option<String>,
    /// Stop after this many seconds of session time.
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Pace the bench to the wall clock, as hardware would run (default: as fast as possible).
    #[arg(long)]
    realtime: bool,
    /// Chunk compression.
    #[arg(long, default_value = "zstd", value_parser = ["zstd", "lz4", "none"])]
    compression: String,
    /// Replace the output file if it exists.
    #[arg(long)]
    force: bool,
    /// No live status on stderr (the summary is still printed).
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ControllerArg {
    QpShape,
    QpTip,
    Dls,
}

impl From<ControllerArg> for ControllerKind {
    fn from(c: ControllerArg) -> Self {
        match c {
            ControllerArg::QpShape => ControllerKind::QpShape,
            ControllerArg::QpTip => ControllerKind::QpTip,
            ControllerArg::Dls => ControllerKind::Dls,
        }
    }
}

/// Run `ctr-record sim`.
pub fn run(a: SimCli) -> anyhow::Result<ExitCode> {
    let compression: ChunkCompression = a.compression.parse().map_err(anyhow::Error::msg)?;
    let args = SimArgs {
        scenario: a.scenario,
        out: a.out.clone(),
        controller: a.controller.into(),
        settings: a.settings,
        tube_set: a.tube_set,
        duration_s: a.duration,
        realtime: a.realtime,
        write: WriteSettings {
            compression,
            ..WriteSettings::default()
        },
        force: a.force,
    };
    let session = SimSession::new(args)?;
    let stop = StopSignal::new();
    ctr_record::signals::install(&stop)?;
    let total_s = session.duration_s();
    let mut display = StatusDisplay::new(a.quiet);
    let report = session
        .run(&stop, |snap, t| {
            display.update(snap, &format!("session {t:6.1}/{total_s:.1} s  wall"))
        })
        .with_context(|| format!("recording {}", a.out.display()))?;
    let lines = StatusDisplay::table(&report.snapshot, None, "recorded");
    for l in &lines {
        eprintln!("{l}");
    }
    let dropped: u64 = report.snapshot.channels.iter().map(|c| c.dropped).sum();
    eprintln!(
        "wrote {}{}{}",
        report.path.display(),
        if report.stopped {
            " (stopped early; the file is complete)"
        } else {
            ""
        },
        if dropped > 0 {
            format!("; {dropped} messages dropped (counted in recording_stats)")
        } else {
            String::new()
        },
    );
    for e in &report.source_errors {
        eprintln!("ctr-record: source error: {e}");
    }
    Ok(if report.source_errors.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
