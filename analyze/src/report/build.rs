//! From measured runs to the report's content ([`build`]): per run, camera and phase the
//! maximum over frames ([`RunPhaseRow`]); per target, phase and camera the QP shape and DLS
//! errors and their reduction ([`ReductionRow`]); the camera chosen per target (the one with
//! the most lateral motion of the commanded tip, [`super::measure::lateral_motion_px`]); the
//! computation time per waypoint; and the per-target data of the plots ([`TargetData`]).

use std::collections::BTreeSet;

use serde::Serialize;

use super::MeasuredRun;
use super::measure::{CameraMeasure, lateral_motion_px};
use super::model::{CameraData, FrameSample, PHASES, PhaseSpan, RunSeries, TargetData};
use crate::metrics::reduction_pct;

/// Controller keys in report order (as in the paper's tables); others follow, sorted.
pub const CONTROLLER_ORDER: [&str; 3] = ["qp-shape", "qp-tip", "dls"];

/// The QP shape controller's key (the `qp` of `e_qp_px`).
pub const QP_SHAPE: &str = "qp-shape";
/// The DLS controller's key.
pub const DLS: &str = "dls";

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
    /// Phase.
    pub phase: String,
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

/// One target, phase and camera: QP shape against DLS.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReductionRow {
    /// Target label.
    pub target: String,
    /// Phase.
    pub phase: String,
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
    /// `lateral motion` (the most lateral motion of the commanded tip) or `--camera`.
    pub chosen_by: String,
    /// Each camera's lateral motion of the commanded tip (RMS px), by name.
    pub lateral_motion_px: Vec<(String, Option<f64>)>,
}

/// The report's content.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Built {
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

/// The position of `controller` in report order.
pub fn controller_rank(controller: &str) -> usize {
    CONTROLLER_ORDER
        .iter()
        .position(|c| *c == controller)
        .unwrap_or(CONTROLLER_ORDER.len())
}

fn fmax(values: impl Iterator<Item = f64>) -> Option<f64> {
    values.filter(|v| v.is_finite()).reduce(f64::max)
}

fn opt_max(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

/// The phase figures of one camera of one run.
fn phase_figures(cam: &CameraMeasure, phase: &str) -> (u64, u64, [Option<f64>; 4]) {
    let frames: Vec<_> = cam.frames.iter().filter(|f| f.phase == phase).collect();
    let errors: Vec<_> = frames.iter().filter_map(|f| f.errors).collect();
    let mean = (!errors.is_empty())
        .then(|| errors.iter().map(|e| e.mean_px).sum::<f64>() / errors.len() as f64);
    (
        frames.len() as u64,
        errors.len() as u64,
        [
            fmax(errors.iter().map(|e| e.max_px)),
            mean,
            fmax(errors.iter().map(|e| e.hausdorff_px)),
            fmax(errors.iter().map(|e| e.frechet_px)),
        ],
    )
}

/// Builds the report's content from `runs`; `cameras` names the camera to report for some
/// targets (`(target, camera)`, overriding the choice by motion); notes (unmeasured frames,
/// missing controllers, overrides that match nothing) go to `warnings`.
pub fn build(
    runs: &[MeasuredRun],
    cameras: &[(String, String)],
    warnings: &mut Vec<String>,
) -> Built {
    let targets: BTreeSet<&str> = runs.iter().map(|r| r.run.target.as_str()).collect();
    let mut built = Built::default();
    for target in targets {
        let mut group: Vec<&MeasuredRun> = runs.iter().filter(|r| r.run.target == target).collect();
        group.sort_by_key(|r| (controller_rank(&r.run.controller), r.run.name.clone()));
        let chosen = cameras
            .iter()
            .find(|(t, _)| t == target)
            .map(|(_, c)| c.as_str());
        build_target(target, &group, chosen, &mut built, warnings);
    }
    for (t, c) in cameras {
        if !built.targets.iter().any(|d| &d.target == t) {
            warnings.push(format!("--camera {t}={c}: no run has target {t}"));
        }
    }
    let controllers: BTreeSet<&str> = runs.iter().map(|r| r.run.controller.as_str()).collect();
    let mut controllers: Vec<&str> = controllers.into_iter().collect();
    controllers.sort_by_key(|c| (controller_rank(c), c.to_string()));
    for c in controllers {
        let of: Vec<_> = runs.iter().filter(|r| r.run.controller == c).collect();
        let waypoints: usize = of.iter().map(|r| r.measure.timing.waypoints).sum();
        let total_ms: f64 = of
            .iter()
            .map(|r| r.measure.timing.mean_solve_ms * r.measure.timing.waypoints as f64)
            .filter(|v| v.is_finite())
            .sum();
        built.controller_timing.push(ControllerTiming {
            controller: c.to_owned(),
            runs: of.len() as u64,
            waypoints: waypoints as u64,
            mean_solve_ms: (waypoints > 0).then(|| total_ms / waypoints as f64),
        });
    }
    built
}

fn build_target(
    target: &str,
    group: &[&MeasuredRun],
    given_camera: Option<&str>,
    built: &mut Built,
    warnings: &mut Vec<String>,
) {
    let Some(first) = group.first() else {
        return;
    };
    // The commands and desired shape are the same for every run of the target's session; take
    // them from a recorded run when there is one.
    let source = group
        .iter()
        .find(|r| r.run.kind == super::runs::RunKind::Recorded)
        .unwrap_or(first);
    let tips: Vec<[f64; 3]> = source
        .measure
        .tip_commands_mm
        .iter()
        .map(|(_, p)| *p)
        .collect();
    let t0 = source.measure.start_nanos();
    let secs = |t: u64| (t as f64 - t0 as f64) * 1e-9;

    let camera_names: BTreeSet<&str> = group
        .iter()
        .flat_map(|r| r.measure.cameras.iter().map(|c| c.camera.as_str()))
        .collect();
    let motion: Vec<(String, Option<f64>)> = camera_names
        .iter()
        .map(|&name| {
            let cam = group
                .iter()
                .find_map(|r| r.measure.cameras.iter().find(|c| c.camera == name));
            (
                name.to_owned(),
                cam.and_then(|c| lateral_motion_px(&c.calibration.projection, &tips)),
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
    let chosen = match given_camera {
        Some(c) if camera_names.contains(c) => c.to_owned(),
        Some(c) => {
            warnings.push(format!(
                "--camera {target}={c}: the runs have no camera {c} ({}); reporting {by_motion}",
                camera_names.iter().copied().collect::<Vec<_>>().join(", ")
            ));
            by_motion
        }
        None => by_motion,
    };
    built.cameras_chosen.push(CameraChoice {
        target: target.to_owned(),
        camera: chosen.clone(),
        chosen_by: if given_camera == Some(chosen.as_str()) {
            "--camera".into()
        } else {
            "lateral motion".into()
        },
        lateral_motion_px: motion,
    });
    for c in [QP_SHAPE, DLS] {
        if !group.iter().any(|r| r.run.controller == c) {
            warnings.push(format!(
                "target {target}: no {c} run, so no reduction ratio (give its session or replay)"
            ));
        }
    }

    let mut cameras = Vec::new();
    for &camera in &camera_names {
        let mut series = Vec::new();
        let mut width_height = (0, 0);
        for r in group {
            let Some(cam) = r.measure.cameras.iter().find(|c| c.camera == camera) else {
                continue;
            };
            width_height = (cam.width, cam.height);
            let run_t0 = r.measure.start_nanos();
            for phase in PHASES {
                let (frames, measured, [max, mean, hausdorff, frechet]) = phase_figures(cam, phase);
                if frames == 0 {
                    continue;
                }
                if measured < frames {
                    let mut statuses: Vec<&str> = cam
                        .frames
                        .iter()
                        .filter(|f| f.phase == phase && f.errors.is_none())
                        .map(|f| f.status.as_str())
                        .collect();
                    statuses.sort_unstable();
                    statuses.dedup();
                    warnings.push(format!(
                        "{}: {camera}, {phase}: {} of {frames} frames not measured ({})",
                        r.run.name,
                        frames - measured,
                        statuses.join(", ")
                    ));
                }
                built.run_phases.push(RunPhaseRow {
                    target: target.to_owned(),
                    run: r.run.name.clone(),
                    kind: r.run.kind.key().to_owned(),
                    controller: r.run.controller.clone(),
                    camera: camera.to_owned(),
                    chosen: camera == chosen,
                    phase: phase.to_owned(),
                    frames,
                    measured,
                    max_px: max,
                    mean_px: mean,
                    hausdorff_px: hausdorff,
                    frechet_px: frechet,
                    calibration: cam.calibration.source.clone(),
                    desired_source: r.measure.desired_source.clone(),
                });
            }
            series.push(RunSeries {
                controller: r.run.controller.clone(),
                run: r.run.name.clone(),
                frames: cam
                    .frames
                    .iter()
                    .map(|f| FrameSample {
                        time_s: (f.log_time_nanos as f64 - run_t0 as f64) * 1e-9,
                        phase: f.phase.to_owned(),
                        error_px: f.errors.map(|e| e.max_px),
                        centerline_px: f.centerline_px.clone(),
                        desired_px: f.desired_px.clone(),
                    })
                    .collect(),
            });
        }
        for phase in PHASES {
            let rows: Vec<&RunPhaseRow> = built
                .run_phases
                .iter()
                .filter(|r| r.target == target && r.camera == camera && r.phase == phase)
                .collect();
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
            let e_qp = of(QP_SHAPE, &|r| r.max_px);
            let e_dls = of(DLS, &|r| r.max_px);
            let (m_qp, m_dls) = (of(QP_SHAPE, &|r| r.mean_px), of(DLS, &|r| r.mean_px));
            built.reduction.push(ReductionRow {
                target: target.to_owned(),
                phase: phase.to_owned(),
                camera: camera.to_owned(),
                chosen: camera == chosen,
                e_qp_px: e_qp,
                e_dls_px: e_dls,
                reduction_pct: e_qp.zip(e_dls).and_then(|(q, d)| reduction_pct(q, d)),
                hausdorff_qp_px: of(QP_SHAPE, &|r| r.hausdorff_px),
                hausdorff_dls_px: of(DLS, &|r| r.hausdorff_px),
                frechet_qp_px: of(QP_SHAPE, &|r| r.frechet_px),
                frechet_dls_px: of(DLS, &|r| r.frechet_px),
                mean_qp_px: m_qp,
                mean_dls_px: m_dls,
                mean_reduction_pct: m_qp.zip(m_dls).and_then(|(q, d)| reduction_pct(q, d)),
                frames_qp: frames_of(QP_SHAPE),
                frames_dls: frames_of(DLS),
            });
        }
        cameras.push(CameraData {
            camera: camera.to_owned(),
            width: width_height.0,
            height: width_height.1,
            chosen: camera == chosen,
            runs: series,
        });
    }
    for r in group {
        let t = r.measure.timing;
        built.timing.push(TimingRow {
            target: target.to_owned(),
            run: r.run.name.clone(),
            controller: r.run.controller.clone(),
            waypoints: t.waypoints as u64,
            mean_solve_ms: t.mean_solve_ms.is_finite().then_some(t.mean_solve_ms),
            max_solve_ms: t.max_solve_ms.is_finite().then_some(t.max_solve_ms),
            fallbacks: t.fallbacks as u64,
        });
    }
    built.targets.push(TargetData {
        target: target.to_owned(),
        target_mm: group.iter().find_map(|r| r.run.target_mm),
        tip_commands_mm: tips,
        desired_mm: source.measure.desired_final_mm.clone(),
        phases: source
            .measure
            .phases
            .iter()
            .map(|p| PhaseSpan {
                phase: p.phase.to_owned(),
                start_s: secs(p.start_nanos),
                end_s: secs(p.end_nanos),
            })
            .collect(),
        cameras,
    });
}
