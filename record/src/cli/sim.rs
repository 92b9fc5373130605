//! `ctr-record sim`: record a session on the simulated phantom bench.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use ctr_formats::{ChunkCompression, WriteSettings};
use ctr_record::status::StatusDisplay;
use ctr_record::{RecordError, SimRequest, SimSession, StopSignal};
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
    /// Start the session at this time (ns since the Unix epoch; a file's is its metadata's
    /// `start_time_nanos`, see `ctr-record info`) instead of now: the bench is deterministic, so
    /// a scenario re-recorded with its file's start reproduces the file's messages.
    #[arg(long, value_name = "NS", conflicts_with = "realtime")]
    start_nanos: Option<u64>,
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

/// The flag of a setting of [`SimRequest`], to name it in errors.
fn flag_of(setting: &str) -> Option<&'static str> {
    Some(match setting {
        "scenario" => "--scenario",
        "out" => "--out",
        "settings" => "--settings",
        "tube_set" => "--tube-set",
        "duration_s" => "--duration",
        "start_nanos" => "--start-nanos",
        _ => return None,
    })
}

/// A library error as the user gave it: a bad setting under its flag, an existing output
/// with the flag that replaces it.
fn with_flag(err: RecordError) -> anyhow::Error {
    match err {
        RecordError::OutputExists { path } => super::output_exists(&path),
        RecordError::BadSetting { ref setting, .. } => match flag_of(setting) {
            Some(flag) => anyhow::Error::new(err).context(flag),
            None => err.into(),
        },
        err => err.into(),
    }
}

/// Run `ctr-record sim`.
pub fn run(a: SimCli) -> anyhow::Result<ExitCode> {
    let compression: ChunkCompression = a.compression.parse().map_err(anyhow::Error::msg)?;
    let request = SimRequest {
        scenario: a.scenario,
        out: a.out.clone(),
        controller: a.controller.into(),
        settings: a.settings,
        tube_set: a.tube_set,
        duration_s: a.duration,
        realtime: a.realtime,
        start_nanos: a.start_nanos,
        write: WriteSettings {
            compression,
            ..WriteSettings::default()
        },
        force: a.force,
    };
    let session = SimSession::new(request).map_err(with_flag)?;
    let stop = StopSignal::new();
    ctr_record::signals::install(&stop)?;
    let total_s = session.duration_s();
    let mut display = StatusDisplay::new(a.quiet);
    let report = session
        .run(&stop, |snap, t| {
            display.update(snap, &format!("session {t:6.1}/{total_s:.1} s  wall"))
        })
        .with_context(|| format!("recording {}", a.out.display()))?;
    Ok(super::summary(&report, report.stopped))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use clap::Parser;
    use clap::error::ErrorKind;

    use super::super::{Cli, Command};
    use super::*;

    fn parse(args: &[&str]) -> Result<SimCli, clap::Error> {
        let argv = ["ctr-record", "sim"].iter().chain(args);
        match Cli::try_parse_from(argv)?.command {
            Command::Sim(a) => Ok(a),
            other => panic!("not sim: {other:?}"),
        }
    }

    #[test]
    fn defaults() {
        let a = parse(&["--scenario", "s.toml", "--out", "o.mcap"]).unwrap();
        assert_eq!(a.scenario, PathBuf::from("s.toml"));
        assert_eq!(a.out, PathBuf::from("o.mcap"));
        assert!(matches!(a.controller, ControllerArg::QpShape));
        assert_eq!(a.compression, "zstd");
        assert_eq!((a.settings, a.tube_set, a.duration), (None, None, None));
        assert!(!a.realtime && !a.force && !a.quiet);
    }

    #[test]
    fn every_option() {
        let a = parse(&[
            "--scenario",
            "s.toml",
            "--out",
            "o.mcap",
            "--controller",
            "dls",
            "--settings",
            "c.toml",
            "--tube-set",
            "2",
            "--duration",
            "2.5",
            "--realtime",
            "--compression",
            "lz4",
            "--force",
            "-q",
        ])
        .unwrap();
        assert_eq!(ControllerKind::from(a.controller), ControllerKind::Dls);
        assert_eq!(a.settings, Some(PathBuf::from("c.toml")));
        assert_eq!(a.tube_set.as_deref(), Some("2"));
        assert_eq!(a.duration, Some(2.5));
        assert_eq!(a.compression, "lz4");
        assert!(a.realtime && a.force && a.quiet);
    }

    #[test]
    fn bad_arguments_are_refused() {
        let kind = |args: &[&str]| parse(args).unwrap_err().kind();
        assert_eq!(
            kind(&["--scenario", "s.toml"]),
            ErrorKind::MissingRequiredArgument
        );
        let base = ["--scenario", "s.toml", "--out", "o.mcap"];
        let with = |extra: &[&'static str]| [base.as_slice(), extra].concat();
        assert_eq!(
            kind(&with(&["--controller", "pid"])),
            ErrorKind::InvalidValue
        );
        assert_eq!(
            kind(&with(&["--compression", "gzip"])),
            ErrorKind::InvalidValue
        );
        assert_eq!(
            kind(&with(&["--duration", "soon"])),
            ErrorKind::ValueValidation
        );
        assert_eq!(
            kind(&with(&["--out", "again.mcap"])),
            ErrorKind::ArgumentConflict
        );
        assert_eq!(kind(&with(&["--json"])), ErrorKind::UnknownArgument);
        assert_eq!(
            kind(&with(&["--start-nanos", "-5"])),
            ErrorKind::UnknownArgument
        );
        assert_eq!(
            kind(&with(&["--start-nanos", "1.5e18"])),
            ErrorKind::ValueValidation
        );
        assert_eq!(
            kind(&with(&[
                "--start-nanos",
                "1797289073873889272",
                "--realtime"
            ])),
            ErrorKind::ArgumentConflict
        );
    }

    #[test]
    fn a_start_time_is_taken_in_nanoseconds() {
        let a = parse(&[
            "--scenario",
            "s.toml",
            "--out",
            "o.mcap",
            "--start-nanos",
            "1797289073873889272",
        ])
        .unwrap();
        assert_eq!(a.start_nanos, Some(1_797_289_073_873_889_272));
        assert_eq!(
            parse(&["--scenario", "s.toml", "--out", "o.mcap"])
                .unwrap()
                .start_nanos,
            None
        );
    }

    #[test]
    fn library_settings_are_named_by_their_flags() {
        let err = with_flag(RecordError::BadSetting {
            setting: "duration_s".into(),
            reason: "-1 is not a positive number of seconds".into(),
        });
        assert_eq!(
            format!("{err:#}"),
            "--duration: setting duration_s: -1 is not a positive number of seconds"
        );
        let err = with_flag(RecordError::OutputExists {
            path: "/x/keep.mcap".into(),
        });
        assert_eq!(
            err.to_string(),
            "--out /x/keep.mcap exists; pass --force to replace it"
        );
    }
}
