//! `ctr-analyze report`: arguments, their translation into a [`ReportConfig`], the progress
//! bar and the printed summary (the headline reduction table and the files written).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use ctr_analyze::AnalyzeError;
use ctr_analyze::report::build::CHOSEN_BY_OVERRIDE;
use ctr_analyze::report::output::reduction_table;
use ctr_analyze::report::{CalibrationMode, ReportConfig, ReportEvent, make_report};
use ctr_analyze::{SegmentSettings, Threshold};
use ctr_cli_support::outln;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(super) enum CalibrationArg {
    /// The calibration each run recorded (/<camera>/calibration), else an estimate.
    Auto,
    /// Only the recorded calibrations.
    Recorded,
    /// Estimated from the calibration phase of each target's recorded session (EM positions
    /// and segmented tip pixels; normalized DLT, then Levenberg-Marquardt).
    Estimated,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Runs: recorded sessions (ctr-record) and replays made with `ctr-replay bag --render`,
    /// as files or folders (a folder's *.mcap files; those that are not runs are skipped with
    /// a note).
    #[arg(value_name = "PATHS", required = true)]
    pub(super) inputs: Vec<PathBuf>,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub(super) out: PathBuf,
    /// Where each camera's calibration comes from.
    #[arg(long, value_enum, default_value = "auto")]
    pub(super) calibration: CalibrationArg,
    /// The camera to report for a target, as TARGET=CAMERA (repeatable); by default the one
    /// in which the commanded tip moves farthest from the insertion axis.
    #[arg(long = "camera", value_name = "TARGET=CAMERA", value_parser = parse_camera)]
    pub(super) cameras: Vec<(String, String)>,
    /// A fixed threshold on the background difference (0-255) instead of Otsu's.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..))]
    pub(super) threshold: Option<u8>,
    /// Measure the frames whose segmentation has status low_confidence too (by default they
    /// are counted in the notes and left out of the figures).
    #[arg(long)]
    pub(super) include_low_confidence: bool,
    /// Refuse a run with a damaged chunk (a bad CRC) instead of measuring around it (by
    /// default the chunk is skipped, with a note naming its time range and the messages lost).
    #[arg(long)]
    pub(super) strict: bool,
    /// Do not print the summary.
    #[arg(long)]
    pub(super) quiet: bool,
}

fn parse_camera(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((t, c)) if !t.trim().is_empty() && !c.trim().is_empty() => {
            Ok((t.trim().to_owned(), c.trim().to_owned()))
        }
        _ => Err(format!(
            "expected TARGET=CAMERA, e.g. target1=cam_xz; got `{s}`"
        )),
    }
}

impl ReportArgs {
    pub(super) fn config(&self) -> ReportConfig {
        ReportConfig {
            inputs: self.inputs.clone(),
            out_dir: self.out.clone(),
            calibration: match self.calibration {
                CalibrationArg::Auto => CalibrationMode::Auto,
                CalibrationArg::Recorded => CalibrationMode::Recorded,
                CalibrationArg::Estimated => CalibrationMode::Estimated,
            },
            segment: SegmentSettings {
                threshold: self.threshold.map_or(Threshold::Otsu, Threshold::Fixed),
                ..SegmentSettings::default()
            },
            session_calibration: Default::default(),
            cameras: self.cameras.clone(),
            include_low_confidence: self.include_low_confidence,
            strict: self.strict,
        }
    }
}

pub fn run(args: &ReportArgs) -> anyhow::Result<ExitCode> {
    let config = args.config();
    let bar = ctr_cli_support::progress_bar(
        None,
        "{spinner} {msg} [{bar:30}] {pos}/{len} cameras ({elapsed})",
    );
    bar.set_message("opening runs");
    let report = make_report(&config, &|event| match event {
        ReportEvent::Opened { cameras, .. } => {
            bar.set_length(cameras as u64);
            bar.set_message("segmenting and measuring");
        }
        ReportEvent::CameraDone { run } => {
            bar.set_message(run.to_owned());
            bar.inc(1);
        }
        ReportEvent::Writing => bar.set_message("writing tables and plots"),
    });
    bar.finish_and_clear();
    let report = report.map_err(|e| {
        let recorded_missing = matches!(e, AnalyzeError::NoRecordedCalibration { .. });
        let e = anyhow::Error::new(e);
        if recorded_missing {
            e.context("--calibration recorded (try --calibration estimated)")
        } else {
            e
        }
    })?;
    if args.quiet {
        return Ok(ExitCode::SUCCESS);
    }
    let mut out = String::new();
    outln!(
        out,
        "{} runs, {} targets -> {}",
        report.runs.len(),
        report.content.targets.len(),
        config.out_dir.display()
    );
    for c in &report.content.cameras_chosen {
        let why = if c.chosen_by == CHOSEN_BY_OVERRIDE {
            "(--camera)"
        } else {
            "shows the motion"
        };
        outln!(out, "target {}: camera {} {why}", c.target, c.camera);
    }
    let chosen: Vec<_> = report
        .content
        .reduction
        .iter()
        .filter(|r| r.chosen)
        .cloned()
        .collect();
    outln!(out, "\n{}", reduction_table(&chosen).markdown());
    for t in &report.content.controller_timing {
        outln!(
            out,
            "{}: {} waypoints, mean computation time {} ms per waypoint",
            t.controller,
            t.waypoints,
            t.mean_solve_ms.map_or("–".into(), |v| format!("{v:.3}"))
        );
    }
    for w in &report.warnings {
        outln!(out, "note: {w}");
    }
    outln!(
        out,
        "\nopen {}",
        config.out_dir.join("index.html").display()
    );
    ctr_cli_support::emit(&out)?;
    Ok(ExitCode::SUCCESS)
}
