//! What the bench loop emits: [`Output`] (one variant per topic), [`FrameRequest`] (a frame
//! to render elsewhere), [`Tick`], and the conversions of the loop's state to messages (joint
//! commands in SI units, controller steps, the desired shape and backbone as paths).

use ctr_formats::msgs::{
    CameraCalibration, CameraInfo, ControllerStep, EmSample, Header, JointState, OmniButtonEvent,
    OmniState, Path, PointStamped, PoseStamped, SessionEvent, TfMessage,
};
use ctr_robot::control::DesiredShape;
use ctr_robot::{ControllerKind, StepReport};
use nalgebra::Vector3;

use crate::msgs::{M_PER_MM, frame_along, path, pose_mm};
use crate::scene::{Backbone, Scene};

/// Spacing of the published desired shape (mm).
const DESIRED_SPACING_MM: f64 = 1.0;

/// A message the bench produced.
#[derive(Clone, Debug, PartialEq)]
pub enum Output {
    /// `/phantom/state` (1 kHz).
    Stylus(OmniState),
    /// `/phantom/button` (at the start and on change).
    Button(OmniButtonEvent),
    /// `/ctr/tip_command`: the waypoint of a controller step (controller rate).
    TipCommand(PointStamped),
    /// `/ctr/joint_command` (1 kHz from insertion): `l1..ln` (m), `a1..an` (rad).
    JointCommand(JointState),
    /// `/ctr/controller_step` (controller rate).
    ControllerStep(ControllerStep),
    /// `/aurora/tip/pose` (EM rate, from insertion).
    EmPose(PoseStamped),
    /// `/aurora/tip/sample` (EM rate, from insertion).
    EmSample(EmSample),
    /// `/ctr/backbone`: the modelled backbone at each frame time (from insertion).
    Backbone(Path),
    /// `/ctr/desired_shape` (desired rate, while the controller runs).
    DesiredShape(Path),
    /// `/session/event`.
    Event(SessionEvent),
    /// `/<camera>/camera_info` of camera `.0` (static outputs).
    CameraInfo(usize, CameraInfo),
    /// The true calibration of camera `.0` (static outputs).
    Calibration(usize, CameraCalibration),
    /// `/tf_static`: robot → camera optical frames, robot → stylus, robot → em.
    Tf(TfMessage),
    /// A camera frame to render.
    Frame(FrameRequest),
}

/// A camera frame due: render it with `bench.cameras()[camera].render_jpeg(&scene,
/// frame_index)` (or `compressed_image(.., stamp_nanos)`).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameRequest {
    /// Index into [`crate::Bench::cameras`].
    pub camera: usize,
    /// Time since the session start (ns).
    pub time_nanos: u64,
    /// The header stamp: epoch + time (ns).
    pub stamp_nanos: u64,
    /// Frame number of this camera, from 0.
    pub frame_index: u64,
    /// What the camera sees.
    pub scene: Scene,
}

/// The outputs of one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    /// Time since the session start (ns).
    pub time_nanos: u64,
    /// The messages due at this tick.
    pub outputs: Vec<Output>,
}

/// `sensor_msgs/JointState` of `q` (`l` in m, `a` in rad), velocity by the difference from
/// the previous 1 ms command (zero without one).
pub fn joint_state(q: &[f64], previous: Option<&[f64]>, stamp: u64) -> JointState {
    let n = q.len() / 2;
    let si = |k: usize, v: f64| if k < n { v * M_PER_MM } else { v };
    let position: Vec<f64> = q.iter().enumerate().map(|(k, &v)| si(k, v)).collect();
    let velocity = match previous {
        Some(prev) => q
            .iter()
            .zip(prev)
            .enumerate()
            .map(|(k, (a, b))| si(k, a - b) * 1000.0)
            .collect(),
        None => vec![0.0; q.len()],
    };
    JointState {
        header: Header::new(stamp, ""),
        name: (0..2 * n)
            .map(|k| ctr_robot::limits::joint_name(k, n))
            .collect(),
        position,
        velocity,
        effort: Vec::new(),
    }
}

/// The message of a controller step: errors in m, solve time in s, status = the QP's status
/// or `dls`.
pub fn step_message(report: &StepReport, header: Header, waypoint: u32) -> ControllerStep {
    ControllerStep {
        header,
        controller: report.controller.key().into(),
        waypoint,
        tip_error: report.tip_error_mm * M_PER_MM,
        shape_error: report.shape_error_mm * M_PER_MM,
        fallback: report.fallback,
        solve_time: report.solve_time.as_secs_f64(),
        status: report.qp_status.map_or("dls", |s| s.as_str()).into(),
        dls_iterations: report.dls_iterations,
    }
}

/// The message of a step the controller refused: status `error: <reason>`, the robot did not
/// move, `tip_error` (m) from where it is, shape error NaN.
pub fn failed_step_message(
    controller: ControllerKind,
    reason: &str,
    tip_error: f64,
    header: Header,
    waypoint: u32,
) -> ControllerStep {
    ControllerStep {
        header,
        controller: controller.key().into(),
        waypoint,
        tip_error,
        shape_error: f64::NAN,
        fallback: false,
        solve_time: 0.0,
        status: format!("error: {reason}"),
        dls_iterations: 0,
    }
}

/// The desired shape so far, resampled every 1 mm of arclength (and its end point), each pose
/// along the curve's tangent.
pub fn desired_path(desired: &DesiredShape, stamp: u64) -> Path {
    let length = desired.length_mm();
    let count = (length / DESIRED_SPACING_MM).floor() as usize;
    let mut s: Vec<f64> = (0..=count).map(|k| k as f64 * DESIRED_SPACING_MM).collect();
    if length - count as f64 * DESIRED_SPACING_MM > 1e-9 {
        s.push(length);
    }
    let points: Vec<Vector3<f64>> = s.iter().map(|&si| desired.point_at(si)).collect();
    let poses = (0..points.len()).map(|k| {
        let tangent = if k + 1 < points.len() {
            points[k + 1] - points[k]
        } else if k > 0 {
            points[k] - points[k - 1]
        } else {
            Vector3::z()
        };
        pose_mm(&points[k], &frame_along(&tangent))
    });
    path(stamp, "robot", poses)
}

/// The backbone as a path (coincident points at tube ends once).
pub fn backbone_path(b: &Backbone, stamp: u64) -> Path {
    let keep =
        (0..b.len()).filter(|&k| k == 0 || (b.points_mm[k] - b.points_mm[k - 1]).norm() > 1e-9);
    path(
        stamp,
        "robot",
        keep.map(|k| pose_mm(&b.points_mm[k], &b.rotations[k])),
    )
}
