//! The simulation study's records: one per controller and waypoint, one per controller and
//! path, the backbone traces behind Fig. 5, and the summary behind Table II.

use serde::{Deserialize, Serialize};

/// One controller's step at one waypoint of one path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WaypointRecord {
    /// Path index (0-based).
    pub path: u32,
    /// Waypoint index along the path (0-based).
    pub waypoint: u32,
    /// Controller key: `dls`, `qp-tip` or `qp-shape`.
    pub controller: String,
    /// The controller that produced the step: the controller itself, or `dls` on a fallback.
    pub used: String,
    /// Whether Algorithm 1 fell back to DLS at this waypoint.
    pub fallback: bool,
    /// The QP solver's status (`solved`, `almost-solved`, `max-iterations`, ...), `-` for DLS.
    pub qp_status: String,
    /// The DLS iterations taken (0 when DLS did not run).
    pub dls_iterations: u32,
    /// Tip error after the step, full model (mm).
    pub tip_error_mm: f64,
    /// Shape error at the controller's m points after the step (mean distance, mm).
    pub shape_error_points_mm: f64,
    /// Evaluation shape error after the step: mean distance over the backbone every 1 mm (mm).
    pub shape_error_mm: f64,
    /// Wall time of the step (model, Jacobians, QP, check, fallback) (ms).
    pub solve_time_ms: f64,
    /// The commanded waypoint (mm).
    pub target_mm: [f64; 3],
    /// The tip after the step (mm).
    pub tip_mm: [f64; 3],
    /// The joint values after the step, `[l1, l2, l3, a1, a2, a3]` (mm, rad).
    pub q: Vec<f64>,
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

/// Mean and standard deviation (population).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

/// A mean alone.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mean {
    /// Mean (null in JSON when there is nothing to average).
    pub mean: Option<f64>,
}

/// Mean and median.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanMedian {
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
}

/// One controller's row of Table II.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerSummary {
    /// Maximum tip error per path: mean and std over paths (mm).
    pub max_tip_error_mm: MeanStd,
    /// Maximum shape error per path: mean and std over paths (mm).
    pub max_shape_error_mm: MeanStd,
    /// Per-path shape reduction vs DLS, averaged over paths (%).
    pub shape_reduction_pct: Mean,
    /// Fallbacks per path in percent of its waypoints, averaged over paths.
    pub fallback_pct: f64,
    /// Step time over all waypoints (ms).
    pub time_per_waypoint_ms: MeanMedian,
    /// Waypoints over all paths.
    pub waypoints: u64,
}
