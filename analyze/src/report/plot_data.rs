//! The data behind the report's plots, per target ([`TargetData`]): the commanded tip positions
//! and desired shape, the measured phases' spans, and per camera and run the frames' errors,
//! centerlines and projected desired shapes. Pixel coordinates follow the project's convention
//! (x right, y down, origin top-left, pixel centres at integers); times are seconds since the
//! target's `navigation_start` event; positions in the robot frame are in mm. (The phases
//! measured are [`Phase::MEASURED`].)

use ctr_formats::events::Phase;
use serde::Serialize;

use super::serialize_phase;

/// One target: the runs of its commands, per camera.
#[derive(Clone, Debug, Serialize)]
pub struct TargetData {
    /// The target's label (e.g. `target1`).
    pub target: String,
    /// The target position (robot frame, mm), if the session says.
    pub target_mm: Option<[f64; 3]>,
    /// The commanded tip positions of the measured phases (robot frame, mm), in time order.
    pub tip_commands_mm: Vec<[f64; 3]>,
    /// The desired shape at the end of the session (robot frame, mm), base first.
    pub desired_mm: Vec<[f64; 3]>,
    /// Start of each measured phase (s since `navigation_start`), in order; the last phase
    /// ends at `end_s`.
    pub phases: Vec<PhaseSpan>,
    /// The cameras, sorted by name.
    pub cameras: Vec<CameraData>,
}

/// A phase's time span.
#[derive(Clone, Debug, Serialize)]
pub struct PhaseSpan {
    /// [`Phase::Navigation`] or [`Phase::Manipulation`] (serialized by name).
    #[serde(serialize_with = "serialize_phase")]
    pub phase: Phase,
    /// Start (s since `navigation_start`).
    pub start_s: f64,
    /// End (s since `navigation_start`).
    pub end_s: f64,
}

/// One camera of a target.
#[derive(Clone, Debug, Serialize)]
pub struct CameraData {
    /// The camera's name (e.g. `cam_yz`).
    pub camera: String,
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Whether this is the camera the report uses for the target (the plane showing the
    /// motion).
    pub chosen: bool,
    /// The runs seen by this camera, QP Shape first, then QP Tip, then DLS Tip, then others.
    pub runs: Vec<RunSeries>,
}

/// One run (one controller) as one camera saw it.
#[derive(Clone, Debug, Serialize)]
pub struct RunSeries {
    /// Controller key: `qp-shape`, `qp-tip`, `dls`, ...
    pub controller: String,
    /// The run's file name.
    pub run: String,
    /// The frames of the measured phases, in time order.
    pub frames: Vec<FrameSample>,
}

/// One frame of a run.
#[derive(Clone, Debug, Serialize)]
pub struct FrameSample {
    /// Index of the frame on its camera's topic.
    pub index: usize,
    /// Time (s since `navigation_start`).
    pub time_s: f64,
    /// The phase it belongs to (serialized by name).
    #[serde(serialize_with = "serialize_phase")]
    pub phase: Phase,
    /// The pixel shape error (max distance from the centerline to the desired curve, px);
    /// `None` if the frame could not be segmented.
    pub error_px: Option<f64>,
    /// The segmented centerline (px), base first; empty if segmentation failed.
    pub centerline_px: Vec<[f64; 2]>,
    /// Its spans bridged across gaps in the evidence (index ranges, inclusive).
    pub bridged: Vec<[usize; 2]>,
    /// The desired shape projected into the image (px), base first.
    pub desired_px: Vec<[f64; 2]>,
}
