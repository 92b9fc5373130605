//! The project's own `ctr_msgs` types (definitions in `formats/msg/ctr_msgs/msg/`).

use serde::{Deserialize, Serialize};

use super::{Header, Pose};

/// `ctr_msgs/msg/EmSample`: one EM-tracker sensor sample with its quality figures.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EmSample {
    /// Acquisition time and the frame the pose is in.
    pub header: Header,
    /// Sensor name or port handle, e.g. `"tip"`.
    pub sensor: String,
    /// Sensor pose (m).
    pub pose: Pose,
    /// RMS fit error the tracker reports (m).
    pub rms_error: f64,
    /// One of the `EmSample::STATUS_*` values.
    pub status: u8,
    /// The tracker's port status bits as reported (NDI: 0x01 occupied, 0x10 initialized, 0x20
    /// enabled, 0x40 out of volume, 0x80 partially out of volume); 0 when not reported.
    pub port_status: u32,
    /// The tracker's frame number (its own clock); 0 when not reported.
    pub frame_number: u32,
}

impl EmSample {
    /// A valid sample.
    pub const STATUS_OK: u8 = 0;
    /// The sensor is outside the field generator's volume.
    pub const STATUS_OUT_OF_VOLUME: u8 = 1;
    /// The sensor is missing or disconnected.
    pub const STATUS_MISSING: u8 = 2;
    /// The reading is disturbed (e.g. by metal).
    pub const STATUS_DISTURBED: u8 = 3;
    /// The sensor's port is not enabled.
    pub const STATUS_DISABLED: u8 = 4;
}

/// `ctr_msgs/msg/ControllerStep`: what one control step did.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ControllerStep {
    /// Time of the step.
    pub header: Header,
    /// Controller key: `qp-shape`, `qp-tip` or `dls`.
    pub controller: String,
    /// Waypoint index within the session.
    pub waypoint: u32,
    /// Tip error after the step (m).
    pub tip_error: f64,
    /// Mean backbone-to-desired-shape distance after the step (m).
    pub shape_error: f64,
    /// Whether Algorithm 1 fell back to DLS.
    pub fallback: bool,
    /// Wall time of the step (s).
    pub solve_time: f64,
    /// Solver status, e.g. `solved`, `infeasible`, `dls`.
    pub status: String,
    /// DLS iterations taken (0 when the QP step was used).
    pub dls_iterations: u32,
}

/// `ctr_msgs/msg/LoopStep`: one step of the live control loop: timing, held or sent, and the
/// measured joints against the command.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LoopStep {
    /// When the step ran (host clock).
    pub header: Header,
    /// The loop's period (s).
    pub period: f64,
    /// How late the step started against its schedule (s).
    pub lateness: f64,
    /// The controller's computation time (s); 0 when it did not run.
    pub compute_time: f64,
    /// Why the previous command was held; empty when the new one was sent.
    pub hold: String,
    /// How many times the step was shortened for the speed limits (1: not shortened).
    pub slowed_by: f64,
    /// The newest measured joints minus the command sent before them (l in m, a in rad);
    /// empty without measured joints.
    pub measured_minus_command: Vec<f64>,
}

/// `ctr_msgs/msg/SessionEvent`: a phase boundary or operator action.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SessionEvent {
    /// Time of the event.
    pub header: Header,
    /// Event name, e.g. `calibration_start`, `navigation_start`, `manipulation_start`, `session_end`.
    pub event: String,
    /// Free-form detail (JSON or text).
    pub detail: String,
}

/// `ctr_msgs/msg/CameraCalibration`: a 3x4 projection from the robot frame (m) to pixels.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraCalibration {
    /// Time and the frame the projection maps from (`robot`).
    pub header: Header,
    /// Camera name, e.g. `cam_yz`.
    pub camera: String,
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Row-major 3x4 projection: `[u v w]^T = P [x y z 1]^T`, pixel `(u/w, v/w)` with the
    /// pixel-centre convention of conventions.md.
    pub projection: [f64; 12],
    /// Where it came from: `true` (simulated bench), `estimated` or `configured`.
    pub source: String,
    /// Reprojection RMS of an estimate (px); 0 for `true`.
    pub reprojection_rms: f64,
}
