//! From measured runs to the report's content ([`build`], [`ReportContent`]): per run, camera
//! and phase the maximum over frames ([`RunPhaseRow`]); per target, phase and camera the QP
//! Shape and DLS Tip errors and their reduction ([`ReductionRow`]); the camera chosen per target
//! (the one with the most lateral motion of the commanded tip,
//! [`super::measure::lateral_motion_px`], unless one is given); the computation time per
//! waypoint; and the per-target data of the plots ([`TargetData`]).
//!
//! Controllers are sorted by [`ControllerKind::order_of`] (QP Shape, QP Tip, DLS Tip, then
//! unknown keys by name), and the reduction ratio is [`ctr_robot::reduction_pct`].

use std::collections::BTreeSet;

use ctr_formats::Warnings;
use ctr_formats::events::Phase;
use ctr_robot::{ControllerKind, reduction_pct};
use serde::Serialize;

use super::measure::{CameraMeasure, FrameMeasure, lateral_motion_px};
use super::plot_data::{CameraData, FrameSample, PhaseSpan, RunSeries, TargetData};
use super::runs::RunKind;
use super::{MeasuredRun, serialize_phase};

/// [`CameraChoice::chosen_by`] of a camera given for its target (the report's tables show it
/// as the command line's option that gives it).
pub const CHOSEN_BY_OVERRIDE: &str = "--camera";
/// [`CameraChoice::chosen_by`] of the camera that shows the most lateral motion.
pub const CHOSEN_BY_MOTION: &str = "lateral motion";

/// One run, camera and phase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunPhaseRow {
    /// Target label.
    pub target: String,
    /// Run file name.
    pub run: String,
    /// `recorded` or `replay`.
    pub kind: String,
    /// Controller key.
    pub controller: String,
    /// Camera.
    pub camera: String,
    /// Whether it is the target's chosen camera.
    pub chosen: bool,
    /// Phase (serialized by name).
    #[serde(serialize_with = "serialize_phase")]
    pub phase: Phase,
    /// Frames in the phase.
    pub frames: u64,
    /// Frames measured (segmented, with a desired shape).
    pub measured: u64,
    /// Maximum over frames of the pixel shape error (px).
    pub max_px: Option<f64>,
    /// Mean over frames of the mean centerline-to-desired distance (px).
    pub mean_px: Option<f64>,
    /// Maximum over frames of the Hausdorff distance (px).
    pub hausdorff_px: Option<f64>,
    /// Maximum over frames of the discrete Fréchet distance (px).
    pub frechet_px: Option<f64>,
    /// Where the camera's calibration came from.
    pub calibration: String,
    /// The file whose desired shape was used.
    pub desired_source: String,
}

/// One target, phase and camera: QP Shape against DLS Tip.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReductionRow {
    /// Target label.
    pub target: String,
    /// Phase (serialized by name).
    #[serde(serialize_with = "serialize_phase")]
    pub phase: Phase,
    /// Camera.
    pub camera: String,
    /// Whether it is the target's chosen camera.
    pub chosen: bool,
    /// QP shape's maximum pixel shape error (px; the maximum over its runs).
    pub e_qp_px: Option<f64>,
    /// DLS's maximum pixel shape error (px).
    pub e_dls_px: Option<f64>,
    /// `(e_dls - e_qp) / e_dls x 100` (%).
    pub reduction_pct: Option<f64>,
    /// QP shape's maximum Hausdorff distance (px).
    pub hausdorff_qp_px: Option<f64>,
    /// DLS's maximum Hausdorff distance (px).
    pub hausdorff_dls_px: Option<f64>,
    /// QP shape's maximum discrete Fréchet distance (px).
    pub frechet_qp_px: Option<f64>,
    /// DLS's maximum discrete Fréchet distance (px).
    pub frechet_dls_px: Option<f64>,
    /// QP shape's mean over frames of the mean centerline-to-desired distance (px; the
    /// largest over its runs).
    pub mean_qp_px: Option<f64>,
    /// DLS's mean over frames of the mean distance (px).
    pub mean_dls_px: Option<f64>,
    /// The reduction of that mean distance (%).
    pub mean_reduction_pct: Option<f64>,
    /// Frames measured for QP shape.
    pub frames_qp: u64,
    /// Frames measured for DLS.
    pub frames_dls: u64,
}

/// One run's computation time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimingRow {
    /// Target label.
    pub target: String,
    /// Run file name.
    pub run: String,
    /// Controller key.
    pub controller: String,
    /// Waypoints in the measured phases.
    pub waypoints: u64,
    /// Mean computation time per waypoint (ms).
    pub mean_solve_ms: Option<f64>,
    /// Largest (ms).
    pub max_solve_ms: Option<f64>,
    /// Fallbacks to DLS (Algorithm 1).
    pub fallbacks: u64,
}

/// One controller's computation time over all its runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerTiming {
    /// Controller key.
    pub controller: String,
    /// Runs.
    pub runs: u64,
    /// Waypoints.
    pub waypoints: u64,
    /// Mean computation time per waypoint over all of them (ms).
    pub mean_solve_ms: Option<f64>,
}

/// The camera chosen for a target.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CameraChoice {
    /// Target label.
    pub target: String,
    /// The chosen camera.
    pub camera: String,
    /// [`CHOSEN_BY_MOTION`] (the most lateral motion of the commanded tip) or
    /// [`CHOSEN_BY_OVERRIDE`] (given for the target).
    pub chosen_by: String,
    /// Each camera's lateral motion of the commanded tip (RMS px), by name.
    pub lateral_motion_px: Vec<(String, Option<f64>)>,
}

/// The report's content: the rows of its tables and the data of its plots.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ReportContent {
    /// Per target, the data of its plots.
    pub targets: Vec<TargetData>,
    /// Per target, phase and camera.
    pub reduction: Vec<ReductionRow>,
    /// Per run, camera and phase.
    pub run_phases: Vec<RunPhaseRow>,
    /// Per run.
    pub timing: Vec<TimingRow>,
    /// Per controller.
    pub controller_timing: Vec<ControllerTiming>,
    /// Per target.
    pub cameras_chosen: Vec<CameraChoice>,
}

/// The largest finite value, if any.
fn fmax(values: impl Iterator<Item = f64>) -> Option<f64> {
    values.filter(|v| v.is_finite()).reduce(f64::max)
}

fn opt_max(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

/// One camera of one run over one phase: its frames, those measured, and the figures over
/// the measured ones (px; `None` without any).
#[derive(Clone, Copy, Debug, PartialEq)]
struct PhaseFigures {
    /// Frames in the phase.
    frames: u64,
    /// Frames measured (segmented, with a desired shape).
    measured: u64,
    /// Maximum over frames of the pixel shape error.
    max_px: Option<f64>,
    /// Mean over frames of the mean centerline-to-desired distance.
    mean_px: Option<f64>,
    /// Maximum over frames of the Hausdorff distance.
    hausdorff_px: Option<f64>,
    /// Maximum over frames of the discrete Fréchet distance.
    frechet_px: Option<f64>,
}

impl PhaseFigures {
    /// The figures of `camera` over `phase`.
    fn of(camera: &CameraMeasure, phase: Phase) -> Self {
        let frames: Vec<_> = camera.frames.iter().filter(|f| f.phase == phase).collect();
        let errors: Vec<_> = frames.iter().filter_map(|f| f.errors).collect();
        let mean_px = (!errors.is_empty())
            .then(|| errors.iter().map(|e| e.mean_px).sum::<f64>() / errors.len() as f64);
        Self {
            frames: frames.len() as u64,
            measured: errors.len() as u64,
            max_px: fmax(errors.iter().map(|e| e.max_px)),
            mean_px,
            hausdorff_px: fmax(errors.iter().map(|e| e.hausdorff_px)),
            frechet_px: fmax(errors.iter().map(|e| e.frechet_px)),
        }
    }
}

/// Builds the report's content from `runs`; `cameras` names the camera to report for some
/// targets (`(target, camera)`, overriding the choice by motion); notes (unmeasured frames,
/// missing controllers, overrides that match nothing) go to `warnings`.
pub fn build(
    runs: &[MeasuredRun],
    cameras: &[(String, String)],
    warnings: &mut Warnings,
) -> ReportContent {
    let targets: BTreeSet<&str> = runs.iter().map(|r| r.run.target.as_str()).collect();
    let mut content = ReportContent::default();
    for target in targets {
        let mut group: Vec<&MeasuredRun> = runs.iter().filter(|r| r.run.target == target).collect();
        group.sort_by_key(|r| {
            (
                ControllerKind::order_of(&r.run.controller),
                r.run.name.clone(),
            )
        });
        let given = cameras
            .iter()
            .find(|(t, _)| t == target)
            .map(|(_, c)| c.as_str());
        build_target(target, &group, given, &mut content, warnings);
    }
    for (t, c) in cameras {
        if !content.targets.iter().any(|d| &d.target == t) {
            warnings.push(
                format!("--camera {t}={c}"),
                format!("no run has target {t}"),
            );
        }
    }
    content.controller_timing = controller_timing(runs);
    content
}

/// Adds one target's rows and plot data to `content`; `group` is its runs in report order.
fn build_target(
    target: &str,
    group: &[&MeasuredRun],
    given_camera: Option<&str>,
    content: &mut ReportContent,
    warnings: &mut Warnings,
) {
    let Some(source) = commands_source(group) else {
        return;
    };
    let tips: Vec<[f64; 3]> = source
        .measure
        .tip_commands_mm
        .iter()
        .map(|(_, p)| *p)
        .collect();
    let camera_names: BTreeSet<&str> = group
        .iter()
        .flat_map(|r| r.measure.cameras.iter().map(|c| c.camera.as_str()))
        .collect();
    let choice = choose_camera(target, group, &camera_names, &tips, given_camera, warnings);
    let chosen = choice.camera.clone();
    content.cameras_chosen.push(choice);
    warn_missing_controllers(target, group, warnings);
    let mut cameras = Vec::new();
    for &camera in &camera_names {
        let is_chosen = camera == chosen;
        let rows = run_phase_rows(target, group, camera, is_chosen, warnings);
        content
            .reduction
            .extend(reduction_rows(target, camera, is_chosen, &rows));
        content.run_phases.extend(rows);
        cameras.push(camera_data(group, camera, is_chosen));
    }
    content.timing.extend(timing_rows(target, group));
    content
        .targets
        .push(target_data(target, group, source, tips, cameras));
}

/// The run whose commands and desired shape stand for the target's (the same for every run of
/// its session): a recorded one when there is one, else the first.
fn commands_source<'a>(group: &[&'a MeasuredRun]) -> Option<&'a MeasuredRun> {
    group
        .iter()
        .find(|r| r.run.kind == RunKind::Recorded)
        .or(group.first())
        .copied()
}

/// The camera to report for `target`: `given` if the runs have it (else a warning), otherwise
/// the one in which the commanded tip `tips_mm` moves farthest from the insertion axis.
fn choose_camera(
    target: &str,
    group: &[&MeasuredRun],
    camera_names: &BTreeSet<&str>,
    tips_mm: &[[f64; 3]],
    given: Option<&str>,
    warnings: &mut Warnings,
) -> CameraChoice {
    let motion: Vec<(String, Option<f64>)> = camera_names
        .iter()
        .map(|&name| {
            let cam = group
                .iter()
                .find_map(|r| r.measure.cameras.iter().find(|c| c.camera == name));
            (
                name.to_owned(),
                cam.and_then(|c| lateral_motion_px(&c.calibration.projection, tips_mm)),
            )
        })
        .collect();
    let by_motion = motion
        .iter()
        .filter_map(|(n, m)| m.map(|m| (n, m)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(n, _)| n.clone())
        .or_else(|| camera_names.first().map(|s| (*s).to_owned()))
        .unwrap_or_default();
    let chosen = match given {
        Some(c) if camera_names.contains(c) => c.to_owned(),
        Some(c) => {
            warnings.push(
                format!("--camera {target}={c}"),
                format!(
                    "the runs have no camera {c} ({}); reporting {by_motion}",
                    camera_names.iter().copied().collect::<Vec<_>>().join(", ")
                ),
            );
            by_motion
        }
        None => by_motion,
    };
    CameraChoice {
        target: target.to_owned(),
        chosen_by: if given == Some(chosen.as_str()) {
            CHOSEN_BY_OVERRIDE.into()
        } else {
            CHOSEN_BY_MOTION.into()
        },
        camera: chosen,
        lateral_motion_px: motion,
    }
}

/// A warning for each of QP Shape and DLS Tip that has no run of `target` (no reduction
/// ratio without both).
fn warn_missing_controllers(target: &str, group: &[&MeasuredRun], warnings: &mut Warnings) {
    for c in [ControllerKind::QpShape, ControllerKind::Dls] {
        if !group.iter().any(|r| r.run.controller == c.key()) {
            warnings.push(
                format!("target {target}"),
                format!(
                    "no {} run, so no reduction ratio (give its session or replay)",
                    c.key()
                ),
            );
        }
    }
}

/// The rows of `camera` per run of `group` and measured phase (phases without frames left
/// out), with a warning for each phase with frames that were not measured.
fn run_phase_rows(
    target: &str,
    group: &[&MeasuredRun],
    camera: &str,
    chosen: bool,
    warnings: &mut Warnings,
) -> Vec<RunPhaseRow> {
    let mut rows = Vec::new();
    for r in group {
        let Some(cam) = r.measure.cameras.iter().find(|c| c.camera == camera) else {
            continue;
        };
        for phase in Phase::MEASURED {
            let figures = PhaseFigures::of(cam, phase);
            if figures.frames == 0 {
                continue;
            }
            if figures.measured < figures.frames {
                warn_unmeasured(r, cam, phase, figures, warnings);
            }
            warn_bridged(r, cam, phase, warnings);
            rows.push(RunPhaseRow {
                target: target.to_owned(),
                run: r.run.name.clone(),
                kind: r.run.kind.key().to_owned(),
                controller: r.run.controller.clone(),
                camera: camera.to_owned(),
                chosen,
                phase,
                frames: figures.frames,
                measured: figures.measured,
                max_px: figures.max_px,
                mean_px: figures.mean_px,
                hausdorff_px: figures.hausdorff_px,
                frechet_px: figures.frechet_px,
                calibration: cam.calibration.source.clone(),
                desired_source: r.measure.desired_source.clone(),
            });
        }
    }
    rows
}

/// Most frame indices listed in a warning.
const LISTED_FRAMES: usize = 12;

/// The note for the measured frames of `cam` in `phase` whose centerline was bridged across a
/// gap in the evidence (their errors are over the other points), listing them.
fn warn_bridged(r: &MeasuredRun, cam: &CameraMeasure, phase: Phase, warnings: &mut Warnings) {
    let bridged: Vec<&FrameMeasure> = cam
        .frames
        .iter()
        .filter(|f| f.phase == phase && f.errors.is_some() && !f.bridged.is_empty())
        .collect();
    if bridged.is_empty() {
        return;
    }
    let spans: usize = bridged.iter().map(|f| f.bridged.len()).sum();
    let mut listed: Vec<String> = bridged
        .iter()
        .take(LISTED_FRAMES)
        .map(|f| f.index.to_string())
        .collect();
    if bridged.len() > LISTED_FRAMES {
        listed.push(format!("... {} more", bridged.len() - LISTED_FRAMES));
    }
    warnings.push(
        r.run.name.clone(),
        format!(
            "{}, {phase}: {} measured frames with {spans} bridged spans (the tube hidden or \
             indistinguishable; errors over the other points): frames {}",
            cam.camera,
            bridged.len(),
            listed.join(", ")
        ),
    );
}

/// The warning for the frames of `cam` in `phase` that were not measured, with their
/// statuses.
fn warn_unmeasured(
    r: &MeasuredRun,
    cam: &CameraMeasure,
    phase: Phase,
    figures: PhaseFigures,
    warnings: &mut Warnings,
) {
    let mut statuses: Vec<&str> = cam
        .frames
        .iter()
        .filter(|f| f.phase == phase && f.errors.is_none())
        .map(|f| f.status.as_str())
        .collect();
    statuses.sort_unstable();
    statuses.dedup();
    warnings.push(
        r.run.name.clone(),
        format!(
            "{}, {phase}: {} of {} frames not measured ({})",
            cam.camera,
            figures.frames - figures.measured,
            figures.frames,
            statuses.join(", ")
        ),
    );
}

/// QP Shape against DLS Tip in `camera` per measured phase, from the camera's `rows` (each
/// controller's figure the largest over its runs).
fn reduction_rows(
    target: &str,
    camera: &str,
    chosen: bool,
    rows: &[RunPhaseRow],
) -> Vec<ReductionRow> {
    let (qp, dls) = (ControllerKind::QpShape.key(), ControllerKind::Dls.key());
    let mut out = Vec::new();
    for phase in Phase::MEASURED {
        let rows: Vec<&RunPhaseRow> = rows.iter().filter(|r| r.phase == phase).collect();
        if rows.is_empty() {
            continue;
        }
        let of = |c: &str, f: &dyn Fn(&RunPhaseRow) -> Option<f64>| {
            rows.iter()
                .filter(|r| r.controller == c)
                .fold(None, |acc, r| opt_max(acc, f(r)))
        };
        let frames_of = |c: &str| {
            rows.iter()
                .filter(|r| r.controller == c)
                .map(|r| r.measured)
                .sum()
        };
        let e_qp = of(qp, &|r| r.max_px);
        let e_dls = of(dls, &|r| r.max_px);
        let (m_qp, m_dls) = (of(qp, &|r| r.mean_px), of(dls, &|r| r.mean_px));
        out.push(ReductionRow {
            target: target.to_owned(),
            phase,
            camera: camera.to_owned(),
            chosen,
            e_qp_px: e_qp,
            e_dls_px: e_dls,
            reduction_pct: e_qp.zip(e_dls).and_then(|(q, d)| reduction_pct(q, d)),
            hausdorff_qp_px: of(qp, &|r| r.hausdorff_px),
            hausdorff_dls_px: of(dls, &|r| r.hausdorff_px),
            frechet_qp_px: of(qp, &|r| r.frechet_px),
            frechet_dls_px: of(dls, &|r| r.frechet_px),
            mean_qp_px: m_qp,
            mean_dls_px: m_dls,
            mean_reduction_pct: m_qp.zip(m_dls).and_then(|(q, d)| reduction_pct(q, d)),
            frames_qp: frames_of(qp),
            frames_dls: frames_of(dls),
        });
    }
    out
}

/// The plot data of `camera`: every run of `group` it saw, its frames timed from the run's
/// own `navigation_start`.
fn camera_data(group: &[&MeasuredRun], camera: &str, chosen: bool) -> CameraData {
    let mut series = Vec::new();
    let (mut width, mut height) = (0, 0);
    for r in group {
        let Some(cam) = r.measure.cameras.iter().find(|c| c.camera == camera) else {
            continue;
        };
        (width, height) = (cam.width, cam.height);
        let run_t0 = r.measure.start_nanos();
        series.push(RunSeries {
            controller: r.run.controller.clone(),
            run: r.run.name.clone(),
            frames: cam
                .frames
                .iter()
                .map(|f| FrameSample {
                    index: f.index,
                    bridged: f.bridged.clone(),
                    time_s: (f.log_time_nanos as f64 - run_t0 as f64) * 1e-9,
                    phase: f.phase,
                    error_px: f.errors.map(|e| e.max_px),
                    centerline_px: f.centerline_px.clone(),
                    desired_px: f.desired_px.clone(),
                })
                .collect(),
        });
    }
    CameraData {
        camera: camera.to_owned(),
        width,
        height,
        chosen,
        runs: series,
    }
}

/// The computation time of each run of `group`.
fn timing_rows(target: &str, group: &[&MeasuredRun]) -> Vec<TimingRow> {
    group
        .iter()
        .map(|r| {
            let t = r.measure.timing;
            TimingRow {
                target: target.to_owned(),
                run: r.run.name.clone(),
                controller: r.run.controller.clone(),
                waypoints: t.waypoints as u64,
                mean_solve_ms: t.mean_solve_ms.is_finite().then_some(t.mean_solve_ms),
                max_solve_ms: t.max_solve_ms.is_finite().then_some(t.max_solve_ms),
                fallbacks: t.fallbacks as u64,
            }
        })
        .collect()
}

/// The plot data of `target`: the commands, desired shape and phases of `source` (times from
/// its `navigation_start`), and the `cameras`.
fn target_data(
    target: &str,
    group: &[&MeasuredRun],
    source: &MeasuredRun,
    tip_commands_mm: Vec<[f64; 3]>,
    cameras: Vec<CameraData>,
) -> TargetData {
    let t0 = source.measure.start_nanos();
    let secs = |t: u64| (t as f64 - t0 as f64) * 1e-9;
    TargetData {
        target: target.to_owned(),
        target_mm: group.iter().find_map(|r| r.run.target_mm),
        tip_commands_mm,
        desired_mm: source.measure.desired_final_mm.clone(),
        phases: source
            .measure
            .phases
            .iter()
            .map(|p| PhaseSpan {
                phase: p.phase,
                start_s: secs(p.start_nanos),
                end_s: secs(p.end_nanos),
            })
            .collect(),
        cameras,
    }
}

/// Each controller's computation time over all its runs, in report order.
fn controller_timing(runs: &[MeasuredRun]) -> Vec<ControllerTiming> {
    let controllers: BTreeSet<&str> = runs.iter().map(|r| r.run.controller.as_str()).collect();
    let mut controllers: Vec<&str> = controllers.into_iter().collect();
    controllers.sort_by_key(|c| (ControllerKind::order_of(c), c.to_string()));
    controllers
        .into_iter()
        .map(|c| {
            let of: Vec<_> = runs.iter().filter(|r| r.run.controller == c).collect();
            let waypoints: usize = of.iter().map(|r| r.measure.timing.waypoints).sum();
            let total_ms: f64 = of
                .iter()
                .map(|r| r.measure.timing.mean_solve_ms * r.measure.timing.waypoints as f64)
                .filter(|v| v.is_finite())
                .sum();
            ControllerTiming {
                controller: c.to_owned(),
                runs: of.len() as u64,
                waypoints: waypoints as u64,
                mean_solve_ms: (waypoints > 0).then(|| total_ms / waypoints as f64),
            }
        })
        .collect()
}
