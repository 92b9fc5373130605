//! The simulation study's records: one per controller and waypoint ([`WaypointRecord`], around
//! the [`StepRecord`] the bag replay writes too), one per controller and path
//! ([`PathRecord`]), the backbone traces behind Fig. 5 ([`BackboneTrace`]), and the summary
//! behind Table II ([`ControllerSummary`] with its [`Reduction`], of the statistics in
//! [`crate::stats`]).

use serde::{Deserialize, Serialize};

pub use crate::stats::{MeanMedian, MeanStdSem};
use crate::steps::StepRecord;

/// One controller's step at one waypoint of one path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WaypointRecord {
    /// Path index (0-based).
    pub path: u32,
    /// Controller key: `dls`, `qp-tip`, `qp-shape` (or `qp-shape-m6`.. in the m sweep).
    pub controller: String,
    /// The commanded waypoint (mm).
    pub target_mm: [f64; 3],
    /// What the controller did there (waypoint index along the path, errors, joint values).
    #[serde(flatten)]
    pub step: StepRecord,
}

/// One controller over one path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathRecord {
    /// Path index (0-based).
    pub path: u32,
    /// Controller key.
    pub controller: String,
    /// Waypoints on the path.
    pub waypoints: u32,
    /// Maximum tip error over the path (mm), the paper's ē_tip.
    pub max_tip_error_mm: f64,
    /// Maximum evaluation shape error over the path (mm), the paper's ē_shape.
    pub max_shape_error_mm: f64,
    /// Waypoints at which Algorithm 1 fell back to DLS.
    pub fallbacks: u32,
    /// `100 · fallbacks / waypoints`.
    pub fallback_pct: f64,
    /// Mean step time (ms).
    pub mean_time_ms: f64,
    /// Median step time (ms).
    pub median_time_ms: f64,
    /// `r = (ē_shape,DLS − ē_shape) / ē_shape,DLS · 100` on this path; `None` for DLS itself
    /// or when DLS was not run.
    pub shape_reduction_pct: Option<f64>,
}

/// The backbone at every waypoint of one path under one controller (Fig. 5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BackboneTrace {
    /// Path index.
    pub path: u32,
    /// Controller key.
    pub controller: String,
    /// The waypoints of the path (mm).
    pub waypoints_mm: Vec<[f64; 3]>,
    /// The backbone after each waypoint's step, sampled from base to tip (mm).
    pub backbones_mm: Vec<Vec<[f64; 3]>>,
}

/// The shape reduction of one controller against DLS over the paths, and its spread.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reduction {
    /// Mean over the paths with a reduction (%); `None` if there are none (DLS itself).
    pub mean: Option<f64>,
    /// Population standard deviation over those paths (%).
    pub std: Option<f64>,
    /// Standard error of the mean (%); `None` for fewer than two paths.
    pub sem: Option<f64>,
    /// Paths with a reduction.
    pub paths: u32,
    /// Paths per block (the study's path indices `[b B, (b + 1) B)` form block `b`).
    pub block_paths: u32,
    /// The mean reduction of every complete block, in block order (%).
    pub blocks: Vec<f64>,
    /// The least of the block means (%).
    pub block_min: Option<f64>,
    /// The greatest of the block means (%).
    pub block_max: Option<f64>,
}

/// One controller's row of Table II, every figure with its spread over paths.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerSummary {
    /// Paths the controller ran.
    pub paths: u32,
    /// Maximum tip error per path: mean, std and standard error over paths (mm).
    pub max_tip_error_mm: MeanStdSem,
    /// Maximum shape error per path: mean, std and standard error over paths (mm).
    pub max_shape_error_mm: MeanStdSem,
    /// Per-path shape reduction vs DLS over paths, and per block of paths (%).
    pub shape_reduction_pct: Reduction,
    /// Fallbacks per path in percent of its waypoints: mean, std and standard error over paths.
    pub fallback_pct: MeanStdSem,
    /// Step time over all waypoints (ms); its standard error is that of the per-path mean times.
    pub time_per_waypoint_ms: MeanMedian,
    /// Standard error of the per-path mean step times (ms).
    pub time_per_waypoint_sem_ms: f64,
    /// Waypoints over all paths.
    pub waypoints: u64,
}
