//! Measuring one run ([`measure_run`]): the measured phases from the events, per camera the
//! frames of those phases segmented, and per frame the desired shape of that instant (the last
//! `/ctr/desired_shape` at or before the frame) projected through the camera's calibration,
//! and the pixel shape errors between the two ([`crate::metrics::shape_errors`]). Also the
//! controller's computation time per waypoint and the commanded tip positions.

use ctr_formats::events::{EventKind, Phase};
use ctr_formats::msgs::{ControllerStep, Path as PathMsg, PointStamped};
use ctr_formats::projection::project_m;
use ctr_formats::topics;

use super::runs::Run;
use crate::calibrate::Projection;
use crate::error::Result;
use crate::metrics::{ShapeErrors, shape_errors};
use crate::segment::{SegmentSettings, SegmentStatus, Segmenter};
use crate::session::{Session, segment_frames};

/// A measured phase's window (log times, ns): from its start event to the next phase's start
/// (the last phase to `session_end`, or to the end of the file).
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseWindow {
    /// [`Phase::Navigation`] or [`Phase::Manipulation`].
    pub phase: Phase,
    /// Start (ns, inclusive).
    pub start_nanos: u64,
    /// End (ns, exclusive).
    pub end_nanos: u64,
}

/// The measured phases of `session`, in order: `navigation` from `navigation_start`,
/// `manipulation` from `manipulation_start`.
///
/// # Errors
///
/// [`crate::AnalyzeError::Session`] without a `navigation_start` event.
pub fn phase_windows(session: &Session) -> Result<Vec<PhaseWindow>> {
    let nav_start = EventKind::NavigationStart;
    let nav = session.event_time(nav_start).ok_or_else(|| {
        session.error(format!(
            "no `{nav_start}` event: the measured phases are unknown"
        ))
    })?;
    let manip = session
        .event_time(EventKind::ManipulationStart)
        .filter(|&t| t >= nav);
    let end = session
        .event_time(EventKind::SessionEnd)
        .unwrap_or_else(|| last_log_time(session).saturating_add(1));
    let mut out = Vec::new();
    match manip {
        Some(m) => {
            out.push(PhaseWindow {
                phase: Phase::Navigation,
                start_nanos: nav,
                end_nanos: m,
            });
            out.push(PhaseWindow {
                phase: Phase::Manipulation,
                start_nanos: m,
                end_nanos: end.max(m),
            });
        }
        None => out.push(PhaseWindow {
            phase: Phase::Navigation,
            start_nanos: nav,
            end_nanos: end.max(nav),
        }),
    }
    Ok(out)
}

fn last_log_time(session: &Session) -> u64 {
    session
        .reader()
        .info()
        .channels
        .iter()
        .map(|c| c.last_log_time_nanos)
        .max()
        .unwrap_or(0)
}

/// The phase of log time `t`, if it lies in a measured phase.
pub fn phase_at(windows: &[PhaseWindow], t: u64) -> Option<Phase> {
    windows
        .iter()
        .find(|w| t >= w.start_nanos && t < w.end_nanos)
        .map(|w| w.phase)
}

/// The desired shape over time: each `/ctr/desired_shape` message's log time and points
/// (robot frame, m), in time order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DesiredTimeline {
    shapes: Vec<(u64, Vec<[f64; 3]>)>,
}

impl DesiredTimeline {
    /// The desired shapes `session` holds.
    ///
    /// # Errors
    ///
    /// [`crate::AnalyzeError::Session`] without a `/ctr/desired_shape` topic; the reader's error if
    /// it does not decode.
    pub fn from_session(session: &Session) -> Result<Self> {
        if session
            .reader()
            .info()
            .channel(topics::DESIRED_SHAPE)
            .is_none()
        {
            return Err(session.error(format!(
                "no {} topic: the desired shape is unknown",
                topics::DESIRED_SHAPE
            )));
        }
        // Decoded in log-time order, which `at` relies on.
        let shapes = session
            .reader()
            .decoded::<PathMsg>(topics::DESIRED_SHAPE)?
            .into_iter()
            .map(|m| (m.log_time_nanos, path_points_m(&m.msg)))
            .collect();
        Ok(Self { shapes })
    }

    /// The desired shape current at `t` (the last at or before it).
    pub fn at(&self, t: u64) -> Option<&[[f64; 3]]> {
        let k = self.shapes.partition_point(|(ts, _)| *ts <= t);
        k.checked_sub(1).map(|k| self.shapes[k].1.as_slice())
    }

    /// The last desired shape (m).
    pub fn last(&self) -> Option<&[[f64; 3]]> {
        self.shapes.last().map(|(_, p)| p.as_slice())
    }
}

/// The positions of a `nav_msgs/Path` (m, in its frame).
pub fn path_points_m(path: &PathMsg) -> Vec<[f64; 3]> {
    path.poses
        .iter()
        .map(|p| [p.pose.position.x, p.pose.position.y, p.pose.position.z])
        .collect()
}

/// `points_m` through `projection`, leaving out points behind the camera (as
/// [`Projection::project`]).
pub fn project_curve(projection: &Projection, points_m: &[[f64; 3]]) -> Vec<[f64; 2]> {
    let row_major = projection.to_row_major();
    points_m
        .iter()
        .filter_map(|&p| project_m(&row_major, p))
        .collect()
}

/// The calibration a camera is measured with.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationUsed {
    /// The projection (robot frame m to pixels).
    pub projection: Projection,
    /// Where it came from: `recorded (<source>)` or `estimated from <file>`.
    pub source: String,
    /// The estimate's reprojection RMS (px), for an estimate.
    pub rms_px: Option<f64>,
}

/// One measured frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameMeasure {
    /// Index of the frame on its topic.
    pub index: usize,
    /// Log time (ns).
    pub log_time_nanos: u64,
    /// Its phase.
    pub phase: Phase,
    /// The segmentation status (`ok`, `no_robot`, ...), or `no_desired_shape`.
    pub status: String,
    /// The errors, when both curves are known.
    pub errors: Option<ShapeErrors>,
    /// The segmented centerline (px), base first.
    pub centerline_px: Vec<[f64; 2]>,
    /// Its spans bridged across gaps in the evidence (index ranges, inclusive): the errors
    /// are over the other points.
    pub bridged: Vec<[usize; 2]>,
    /// The segmentation's confidence (0 to 1).
    pub confidence: f64,
    /// The projected desired shape (px), base first.
    pub desired_px: Vec<[f64; 2]>,
}

/// One camera of a run, measured.
#[derive(Clone, Debug)]
pub struct CameraMeasure {
    /// The camera.
    pub camera: String,
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// The calibration used.
    pub calibration: CalibrationUsed,
    /// The frames of the measured phases, in time order.
    pub frames: Vec<FrameMeasure>,
}

/// The controller's computation time over the measured phases.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// Waypoints (controller steps) in the measured phases.
    pub waypoints: usize,
    /// Mean wall time per waypoint (ms).
    pub mean_solve_ms: f64,
    /// Largest wall time of a waypoint (ms).
    pub max_solve_ms: f64,
    /// Steps where Algorithm 1 fell back to DLS.
    pub fallbacks: usize,
}

/// Everything measured on one run.
#[derive(Clone, Debug)]
pub struct RunMeasure {
    /// The measured phases.
    pub phases: Vec<PhaseWindow>,
    /// The cameras.
    pub cameras: Vec<CameraMeasure>,
    /// The controller's computation time.
    pub timing: Timing,
    /// The commanded tip positions in the measured phases (log time ns, robot frame mm).
    pub tip_commands_mm: Vec<(u64, [f64; 3])>,
    /// The desired shape at the end (robot frame, mm).
    pub desired_final_mm: Vec<[f64; 3]>,
    /// Which file the desired shape came from.
    pub desired_source: String,
}

impl RunMeasure {
    /// The origin of the run's times (ns): the start of its first measured phase, the
    /// `navigation_start` event.
    pub fn start_nanos(&self) -> u64 {
        self.phases.first().map_or(0, |p| p.start_nanos)
    }
}

/// Segments the measured frames of `camera` and measures each against `desired`.
///
/// # Errors
///
/// The session's errors (no frames, no background frames, undecodable messages).
pub fn measure_camera(
    session: &Session,
    camera: &str,
    calibration: CalibrationUsed,
    desired: &DesiredTimeline,
    phases: &[PhaseWindow],
    segment: &SegmentSettings,
    include_low_confidence: bool,
) -> Result<CameraMeasure> {
    let frames = session.frames(camera)?;
    let background = session.background(camera, &frames)?;
    let (width, height) = (background.width(), background.height());
    let segmenter = Segmenter::new(background, segment.clone())?;
    // The frames of the measured phases (moved, not copied), with their index and phase.
    let (indexed, measured): (Vec<(usize, Phase)>, Vec<_>) = frames
        .into_iter()
        .enumerate()
        .filter_map(|(k, f)| phase_at(phases, f.log_time_nanos).map(|p| ((k, p), f)))
        .unzip();
    let base = calibration.projection.base_hint();
    let segmented = segment_frames(&segmenter, &measured, &base);
    let out = segmented
        .into_iter()
        .zip(&indexed)
        .map(|(f, &(index, phase))| {
            let desired_px = desired
                .at(f.log_time_nanos)
                .map(|d| project_curve(&calibration.projection, d))
                .unwrap_or_default();
            let seg = &f.segmentation;
            // Over the measured points only (not the bridged spans), and for a trace of low
            // confidence only when asked.
            let usable = seg.is_ok()
                || (include_low_confidence && seg.status == SegmentStatus::LowConfidence);
            let errors = usable
                .then(|| shape_errors(&seg.measured_points(), &desired_px))
                .flatten();
            let status = if seg.has_centerline() && desired_px.is_empty() {
                "no_desired_shape".to_owned()
            } else {
                f.segmentation.status.key().to_owned()
            };
            FrameMeasure {
                index,
                log_time_nanos: f.log_time_nanos,
                phase,
                status,
                errors,
                bridged: f.segmentation.bridged,
                confidence: f.segmentation.confidence,
                centerline_px: f.segmentation.centerline,
                desired_px,
            }
        })
        .collect();
    Ok(CameraMeasure {
        camera: camera.to_owned(),
        width,
        height,
        calibration,
        frames: out,
    })
}

/// The controller steps of the measured phases.
///
/// # Errors
///
/// The reader's error if `/ctr/controller_step` does not decode.
pub fn timing(session: &Session, phases: &[PhaseWindow]) -> Result<Timing> {
    let steps: Vec<ControllerStep> = session
        .decoded_or_empty::<ControllerStep>(topics::CONTROLLER_STEP)?
        .into_iter()
        .filter(|m| phase_at(phases, m.log_time_nanos).is_some())
        .map(|m| m.msg)
        .collect();
    let times_ms: Vec<f64> = steps
        .iter()
        .map(|s| s.solve_time * 1e3)
        .filter(|t| t.is_finite())
        .collect();
    Ok(Timing {
        waypoints: steps.len(),
        mean_solve_ms: if times_ms.is_empty() {
            f64::NAN
        } else {
            times_ms.iter().sum::<f64>() / times_ms.len() as f64
        },
        max_solve_ms: times_ms.iter().copied().fold(f64::NAN, f64::max),
        fallbacks: steps.iter().filter(|s| s.fallback).count(),
    })
}

/// The tip commands of the measured phases (robot frame, mm).
///
/// # Errors
///
/// The reader's error if `/ctr/tip_command` does not decode.
pub fn tip_commands_mm(session: &Session, phases: &[PhaseWindow]) -> Result<Vec<(u64, [f64; 3])>> {
    Ok(session
        .decoded_or_empty::<PointStamped>(topics::TIP_COMMAND)?
        .into_iter()
        .filter(|m| phase_at(phases, m.log_time_nanos).is_some())
        .map(|m| {
            let p = m.msg.point;
            (m.log_time_nanos, [p.x * 1e3, p.y * 1e3, p.z * 1e3])
        })
        .collect())
}

/// Measures `run` with the desired shape of `desired_from` (the run itself, or a replay of the
/// same commands) and one calibration per camera; `on_camera` is called after each camera.
///
/// # Errors
///
/// As [`phase_windows`], [`DesiredTimeline::from_session`], [`measure_camera`].
pub fn measure_run(
    run: &Run,
    desired_from: &Run,
    calibrations: &[(String, CalibrationUsed)],
    segment: &SegmentSettings,
    include_low_confidence: bool,
    on_camera: &dyn Fn(),
) -> Result<RunMeasure> {
    let phases = phase_windows(&run.session)?;
    let desired = DesiredTimeline::from_session(&desired_from.session)?;
    let mut cameras = Vec::new();
    for (camera, calibration) in calibrations {
        let m = measure_camera(
            &run.session,
            camera,
            calibration.clone(),
            &desired,
            &phases,
            segment,
            include_low_confidence,
        )
        .map_err(|e| e.for_camera(camera))?;
        cameras.push(m);
        on_camera();
    }
    Ok(RunMeasure {
        timing: timing(&run.session, &phases)?,
        tip_commands_mm: tip_commands_mm(&run.session, &phases)?,
        desired_final_mm: desired
            .last()
            .unwrap_or_default()
            .iter()
            .map(|p| [p[0] * 1e3, p[1] * 1e3, p[2] * 1e3])
            .collect(),
        desired_source: desired_from.name.clone(),
        phases,
        cameras,
    })
}

/// How much lateral motion (away from the insertion axis) `camera` shows: the RMS distance in
/// pixels between each commanded tip position and the point of the insertion axis (the robot
/// frame's z axis) at the same depth, both projected. The report measures each target in the
/// camera where this is largest, the plane that shows the motion.
pub fn lateral_motion_px(projection: &Projection, tips_mm: &[[f64; 3]]) -> Option<f64> {
    let d: Vec<f64> = tips_mm
        .iter()
        .filter_map(|p| {
            let a = projection.project([p[0] * 1e-3, p[1] * 1e-3, p[2] * 1e-3])?;
            let b = projection.project([0.0, 0.0, p[2] * 1e-3])?;
            Some((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2))
        })
        .collect();
    (!d.is_empty()).then(|| (d.iter().sum::<f64>() / d.len() as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn projection_yz() -> Projection {
        // Looks along -x: u = 320 + 5000 y, v = 180 - 5000 (z - 0.05) (m to px at 5 px/mm).
        Projection::from_row_major(&[
            0.0, 5000.0, 0.0, 320.0, //
            0.0, 0.0, -5000.0, 430.0, //
            0.0, 0.0, 0.0, 1.0,
        ])
    }

    #[test]
    fn the_desired_shape_at_a_time_is_the_last_one_before_it() {
        let d = DesiredTimeline {
            shapes: vec![(10, vec![[0.0; 3]]), (20, vec![[1.0; 3]])],
        };
        assert!(d.at(9).is_none());
        assert_eq!(d.at(10).unwrap()[0], [0.0; 3]);
        assert_eq!(d.at(19).unwrap()[0], [0.0; 3]);
        assert_eq!(d.at(25).unwrap()[0], [1.0; 3]);
        assert_eq!(d.last().unwrap()[0], [1.0; 3]);
    }

    #[test]
    fn phases_split_at_their_events() {
        let w = [
            PhaseWindow {
                phase: Phase::Navigation,
                start_nanos: 10,
                end_nanos: 20,
            },
            PhaseWindow {
                phase: Phase::Manipulation,
                start_nanos: 20,
                end_nanos: 30,
            },
        ];
        assert_eq!(phase_at(&w, 9), None);
        assert_eq!(phase_at(&w, 10), Some(Phase::Navigation));
        assert_eq!(phase_at(&w, 20), Some(Phase::Manipulation));
        assert_eq!(phase_at(&w, 30), None);
    }

    #[test]
    fn lateral_motion_sees_only_the_motion_in_the_cameras_plane() {
        let p = projection_yz();
        // Motion along x is along this camera's optical axis: invisible.
        let along_x = [[5.0, 0.0, 40.0], [-5.0, 0.0, 50.0]];
        assert!(lateral_motion_px(&p, &along_x).unwrap() < 1e-9);
        // 2 mm off the axis in y is 10 px at 5 px/mm.
        let along_y = [[0.0, 2.0, 40.0], [0.0, -2.0, 50.0]];
        assert!((lateral_motion_px(&p, &along_y).unwrap() - 10.0).abs() < 1e-9);
        assert!(lateral_motion_px(&p, &[]).is_none());
    }

    #[test]
    fn projected_curves_keep_points_in_front_of_the_camera() {
        let p = projection_yz();
        let c = project_curve(&p, &[[0.0, 0.0, 0.05], [0.0, 0.001, 0.06]]);
        assert_eq!(c.len(), 2);
        assert!((c[0][0] - 320.0).abs() < 1e-9 && (c[0][1] - 180.0).abs() < 1e-9);
        assert!((c[1][0] - 325.0).abs() < 1e-9 && (c[1][1] - 130.0).abs() < 1e-9);
    }
}
