//! What the bench loop emits: [`Output`] (one variant per topic), [`FrameRequest`] (a frame
//! to render elsewhere), [`Tick`], and [`backbone_path`], the rendered backbone as a path.
//! (The robot's own values become messages in `ctr_robot::msgs`.)

use ctr_formats::msgs::{
    CameraCalibration, CameraInfo, ControllerStep, EmSample, JointState, OmniButtonEvent,
    OmniState, Path, PointStamped, PoseStamped, SessionEvent, TfMessage,
};
use ctr_formats::topics::FRAME_ROBOT;
use ctr_robot::msgs::{path, pose_mm};

use crate::scene::{Backbone, Scene};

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

/// The backbone as a path (coincident points at tube ends once).
pub fn backbone_path(b: &Backbone, stamp: u64) -> Path {
    let keep =
        (0..b.len()).filter(|&k| k == 0 || (b.points_mm[k] - b.points_mm[k - 1]).norm() > 1e-9);
    path(
        stamp,
        FRAME_ROBOT,
        keep.map(|k| pose_mm(&b.points_mm[k], &b.rotations[k])),
    )
}
