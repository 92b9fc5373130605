//! `ctr-analyze report` (Section V-B), the crate's main job ([`make_report`]). A *run* is one
//! measured recording: a recorded session or a `ctr-replay bag --render` replay of one
//! ([`runs`]). Runs are grouped by target and controller; per run, camera and measured phase
//! the maximum over frames of the pixel shape error (the segmented centerline against the
//! desired shape of the frame's instant, projected through the camera's calibration,
//! [`measure`]); the reduction ratio of QP Shape against DLS Tip per target, phase and camera,
//! with the camera that shows the motion named per target; the controllers' computation time
//! per waypoint ([`build`]); and the tables, plots and `index.html` ([`output`], [`plots`]).
//!
//! The desired shape is the one the replayer builds from the session's commands: a replay's
//! own `/ctr/desired_shape`, and for a recorded session that of a replay of it among the
//! inputs (its own recorded desired shape when there is none; the report says which).

pub mod build;
pub mod measure;
pub mod output;
pub mod plot_data;
pub mod plots;
pub mod runs;
pub mod strips;

use std::collections::BTreeMap;
use std::path::PathBuf;

use ctr_formats::Warnings;
use ctr_formats::events::Phase;
use ctr_formats::topics;

use crate::calibrate::session::{SessionCalibrationSettings, calibrate_camera};
use crate::error::{AnalyzeError, Result};
use crate::segment::SegmentSettings;
use measure::{CalibrationUsed, RunMeasure, measure_run};
use runs::{Run, RunKind, discover, open_run};

/// A [`Phase`] in the report's JSON: its name (`navigation`, `manipulation`).
pub(crate) fn serialize_phase<S: serde::Serializer>(
    phase: &Phase,
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    serializer.serialize_str(phase.name())
}

/// Where each camera's calibration comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationMode {
    /// The calibration the run recorded when it has one, else an estimate.
    Auto,
    /// The recorded calibration (an error without one).
    Recorded,
    /// Estimated from the calibration phase of the recorded session of the run's commands
    /// (which must be among the inputs).
    Estimated,
}

impl CalibrationMode {
    /// `auto`, `recorded` or `estimated`.
    pub fn key(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Recorded => "recorded",
            Self::Estimated => "estimated",
        }
    }
}

/// What a report is made from and how.
#[derive(Clone, Debug)]
pub struct ReportConfig {
    /// Run files and folders of runs.
    pub inputs: Vec<PathBuf>,
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// The calibrations.
    pub calibration: CalibrationMode,
    /// Segmentation of the measured frames.
    pub segment: SegmentSettings,
    /// Estimating a calibration from a session.
    pub session_calibration: SessionCalibrationSettings,
    /// The camera to report per target, `(target, camera)`, where the choice by motion is
    /// not wanted.
    pub cameras: Vec<(String, String)>,
    /// Whether frames segmented with status `low_confidence` are measured too (by default
    /// they are counted and left out).
    pub include_low_confidence: bool,
    /// Refuse runs with a damaged chunk (by default the chunk is skipped, with a note).
    pub strict: bool,
}

/// Progress of [`make_report`].
#[derive(Clone, Debug)]
pub enum ReportEvent<'a> {
    /// The runs are open: how many cameras will be measured in all.
    Opened {
        /// Runs.
        runs: usize,
        /// Camera measurements to come.
        cameras: usize,
    },
    /// A run's camera is measured.
    CameraDone {
        /// The run.
        run: &'a str,
    },
    /// Writing the tables and plots.
    Writing,
}

/// A run and its measurement.
#[derive(Debug)]
pub struct MeasuredRun {
    /// The run.
    pub run: Run,
    /// Its measurement.
    pub measure: RunMeasure,
}

/// What [`make_report`] did.
#[derive(Debug)]
pub struct Report {
    /// The runs measured, in input order.
    pub runs: Vec<MeasuredRun>,
    /// The tables' rows and the plots' data.
    pub content: build::ReportContent,
    /// Files skipped (with why) and other notes, as the report's pages list them.
    pub warnings: Warnings,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// Opens the runs of `inputs`: a file given by name must be a run; files found in a folder
/// that are not are skipped with a warning. A damaged chunk of a run is skipped with a
/// warning saying what it held, or with `strict` makes the run unreadable.
///
/// # Errors
///
/// A file given by name that is not a run (or, with `strict`, has a damaged chunk); no runs
/// at all.
pub fn open_runs(inputs: &[PathBuf], strict: bool, warnings: &mut Warnings) -> Result<Vec<Run>> {
    let mut runs = Vec::new();
    for (path, explicit) in discover(inputs)? {
        match open_run(&path, strict) {
            Ok(run) => {
                let reader = run.session.reader();
                for d in reader.damaged_chunks() {
                    warnings.push(
                        path.display().to_string(),
                        d.skipped_warning(reader.info().start_time_nanos),
                    );
                }
                runs.push(run);
            }
            Err(e) if !explicit => warnings.note(format!(
                "skipped {}: {}",
                path.display(),
                ctr_formats::error_chain(&e)
            )),
            Err(e) => return Err(e),
        }
    }
    if runs.is_empty() {
        let names: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
        return Err(AnalyzeError::Session {
            session: names.join(", "),
            reason: "no runs (recorded sessions or replays with camera frames) found".into(),
        });
    }
    Ok(runs)
}

/// The first run of `kind` among `runs` that executed the same commands as `run`.
fn same_commands<'a>(runs: &'a [Run], run: &Run, kind: RunKind) -> Option<&'a Run> {
    runs.iter()
        .find(|r| r.kind == kind && r.commands_id == run.commands_id)
}

/// The run whose `/ctr/desired_shape` `runs[k]` is measured against: itself if a replay, else
/// a replay of its commands, else itself.
fn desired_source(runs: &[Run], k: usize) -> &Run {
    let run = &runs[k];
    if run.kind == RunKind::Replay {
        return run;
    }
    same_commands(runs, run, RunKind::Replay).unwrap_or(run)
}

/// `camera`'s calibration estimated from the calibration phase of the recorded session whose
/// commands `run` executed.
fn estimate(
    runs: &[Run],
    run: &Run,
    camera: &str,
    config: &ReportConfig,
) -> Result<CalibrationUsed> {
    let source = same_commands(runs, run, RunKind::Recorded).ok_or_else(|| {
        run.session.error(format!(
            "estimating the calibration of {camera} needs the recorded session of its commands \
             (session id {}) among the inputs",
            run.commands_id
        ))
    })?;
    let est = calibrate_camera(&source.session, camera, &config.session_calibration)?.estimate?;
    Ok(CalibrationUsed {
        projection: est.projection,
        source: format!("estimated from {}", source.name),
        rms_px: Some(est.rms_px),
    })
}

/// Resolves every camera's calibration of every run (estimates computed once per recorded
/// session and camera).
fn calibrations(
    runs: &[Run],
    config: &ReportConfig,
) -> Result<Vec<Vec<(String, CalibrationUsed)>>> {
    let mut estimates: BTreeMap<(String, String), CalibrationUsed> = BTreeMap::new();
    let mut out = Vec::with_capacity(runs.len());
    for run in runs {
        let mut cams = Vec::new();
        for camera in run.session.cameras() {
            let recorded = run.session.recorded_calibration(&camera)?;
            let used = match (config.calibration, recorded) {
                (CalibrationMode::Auto | CalibrationMode::Recorded, Some(rec)) => CalibrationUsed {
                    projection: rec.projection,
                    source: format!("recorded ({})", rec.source),
                    rms_px: None,
                },
                (CalibrationMode::Recorded, None) => {
                    return Err(AnalyzeError::NoRecordedCalibration {
                        session: run.session.name().to_owned(),
                        topic: topics::camera_calibration_topic(&camera),
                        camera,
                    });
                }
                (CalibrationMode::Auto | CalibrationMode::Estimated, _) => {
                    let key = (run.commands_id.clone(), camera.clone());
                    match estimates.get(&key) {
                        Some(c) => c.clone(),
                        None => {
                            let used = estimate(runs, run, &camera, config)?;
                            estimates.insert(key, used.clone());
                            used
                        }
                    }
                }
            };
            cams.push((camera, used));
        }
        out.push(cams);
    }
    Ok(out)
}

/// Measures the runs of `config.inputs` and writes the report into `config.out_dir`.
///
/// # Errors
///
/// Inputs that are not runs (see [`open_runs`]); a run without the events, desired shape or
/// frames the measurement needs; a calibration that cannot be had
/// ([`AnalyzeError::NoRecordedCalibration`] in [`CalibrationMode::Recorded`]); an output that
/// cannot be written. Frames that cannot be segmented are not errors: they are counted per
/// run.
pub fn make_report(config: &ReportConfig, progress: &dyn Fn(ReportEvent<'_>)) -> Result<Report> {
    config.segment.validate()?;
    let mut warnings = Warnings::new();
    let runs = open_runs(&config.inputs, config.strict, &mut warnings)?;
    let calibrations = calibrations(&runs, config)?;
    progress(ReportEvent::Opened {
        runs: runs.len(),
        cameras: calibrations.iter().map(Vec::len).sum(),
    });
    let mut measures = Vec::with_capacity(runs.len());
    for (k, run) in runs.iter().enumerate() {
        let m = measure_run(
            run,
            desired_source(&runs, k),
            &calibrations[k],
            &config.segment,
            config.include_low_confidence,
            &|| progress(ReportEvent::CameraDone { run: &run.name }),
        )?;
        measures.push(m);
    }
    let measured: Vec<MeasuredRun> = runs
        .into_iter()
        .zip(measures)
        .map(|(run, measure)| MeasuredRun { run, measure })
        .collect();
    let content = build::build(&measured, &config.cameras, &mut warnings);
    progress(ReportEvent::Writing);
    std::fs::create_dir_all(&config.out_dir).map_err(|e| AnalyzeError::Output {
        path: config.out_dir.clone(),
        reason: e.to_string(),
    })?;
    let files = output::write_all(&config.out_dir, config, &measured, &content, &warnings)?;
    Ok(Report {
        runs: measured,
        content,
        warnings,
        files,
    })
}
