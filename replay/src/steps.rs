//! What one controller did at one waypoint ([`StepRecord`]), the one record behind the study's
//! waypoint rows (`waypoints.parquet`) and the bag replay's step rows (`steps.parquet`), made
//! from the controller's [`StepReport`] ([`StepRecord::from_report`]) or for a step the
//! controller refused ([`StepRecord::refused`]); and the table columns both tables write the
//! same way ([`metric_columns`], [`xyz_columns`], [`joint_columns`]).
//!
//! Both tables write the QP's status as `qp_status`, `-` for the DLS controller (and for a
//! refused step, whose reason the bag's table keeps in its `error` column).

use ctr_robot::control::QpStatus;
use ctr_robot::{ControllerKind, StepReport};
use ctr_tables::Table;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// What one controller did at one waypoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Waypoint index (0-based).
    pub waypoint: u32,
    /// The controller whose step was applied: the controller itself, or DLS on a fallback;
    /// `None` for a refused step.
    pub used: Option<ControllerKind>,
    /// Whether Algorithm 1 fell back to DLS at this waypoint.
    pub fallback: bool,
    /// The QP solver's status (`solved`, `almost-solved`, `max-iterations`, ...); `None` for
    /// the DLS controller and for a refused step.
    pub qp_status: Option<QpStatus>,
    /// The DLS iterations taken (0 when DLS did not run).
    pub dls_iterations: u32,
    /// Tip error after the step, full model (mm).
    pub tip_error_mm: f64,
    /// Shape error at the controller's m points after the step (mean distance, mm); NaN for a
    /// refused step.
    pub shape_error_points_mm: f64,
    /// Evaluation shape error after the step: mean distance over the backbone every 1 mm (mm);
    /// NaN for a refused step.
    pub shape_error_mm: f64,
    /// Wall time of the step (model, Jacobians, QP, check, fallback) (ms); 0 for a refused
    /// step.
    pub solve_time_ms: f64,
    /// The tip after the step (mm).
    pub tip_mm: [f64; 3],
    /// The joint values after the step, `[l1..ln (mm), a1..an (rad)]`.
    pub q: Vec<f64>,
    /// Why the controller refused the step (the robot stayed where it was); `None` when it ran.
    pub error: Option<String>,
}

/// `[x, y, z]` of a vector.
fn xyz(p: &Vector3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

impl StepRecord {
    /// The record of the step `report` at waypoint `waypoint`.
    pub fn from_report(waypoint: u32, report: StepReport) -> Self {
        Self {
            waypoint,
            used: Some(report.used),
            fallback: report.fallback,
            qp_status: report.qp_status,
            dls_iterations: report.dls_iterations,
            tip_error_mm: report.tip_error_mm,
            shape_error_points_mm: report.shape_error_points_mm,
            shape_error_mm: report.shape_error_mm,
            solve_time_ms: report.solve_time.as_secs_f64() * 1e3,
            tip_mm: xyz(&report.tip_mm),
            q: report.q,
            error: None,
        }
    }

    /// The record of a step the controller refused for `reason`: the robot stays at `q`, whose
    /// tip is `tip_mm` (`None`, NaN, when the model cannot evaluate it) and `tip_error_mm` from
    /// the target.
    pub fn refused(
        waypoint: u32,
        reason: String,
        tip_mm: Option<Vector3<f64>>,
        tip_error_mm: f64,
        q: Vec<f64>,
    ) -> Self {
        Self {
            waypoint,
            used: None,
            fallback: false,
            qp_status: None,
            dls_iterations: 0,
            tip_error_mm,
            shape_error_points_mm: f64::NAN,
            shape_error_mm: f64::NAN,
            solve_time_ms: 0.0,
            tip_mm: tip_mm.map_or([f64::NAN; 3], |p| xyz(&p)),
            q,
            error: Some(reason),
        }
    }

    /// Whether the controller ran the step (it did not refuse it).
    pub fn ran(&self) -> bool {
        self.error.is_none()
    }

    /// The `used` column: the controller key, `-` for a refused step.
    pub fn used_key(&self) -> &'static str {
        self.used.map_or("-", ControllerKind::key)
    }

    /// The `qp_status` column: the QP's status, `-` for DLS and for a refused step.
    pub fn qp_status_name(&self) -> &'static str {
        self.qp_status.map_or("-", QpStatus::as_str)
    }
}

/// `table` with the columns `dls_iterations tip_error_mm shape_error_points_mm shape_error_mm
/// solve_time_ms` of `steps` (NaN errors of refused steps stay NaN).
pub(crate) fn metric_columns(table: Table, steps: &[&StepRecord]) -> Table {
    let exact = |f: fn(&StepRecord) -> f64| steps.iter().map(move |s| Some(f(s)));
    table
        .u32("dls_iterations", steps.iter().map(|s| s.dls_iterations))
        .f64_exact("tip_error_mm", exact(|s| s.tip_error_mm))
        .f64_exact("shape_error_points_mm", exact(|s| s.shape_error_points_mm))
        .f64_exact("shape_error_mm", exact(|s| s.shape_error_mm))
        .f64_exact("solve_time_ms", exact(|s| s.solve_time_ms))
}

/// `table` with the columns `<prefix>_x_mm <prefix>_y_mm <prefix>_z_mm` of `points` (mm;
/// NaN stays NaN).
pub(crate) fn xyz_columns(mut table: Table, prefix: &str, points: &[[f64; 3]]) -> Table {
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        table = table.f64_exact(
            &format!("{prefix}_{name}_mm"),
            points.iter().map(|p| Some(p[axis])),
        );
    }
    table
}

/// `table` with the joint columns `l1_mm .. ln_mm a1_rad .. an_rad` of `steps`, `n` from the
/// longest joint vector (`2n` entries); a shorter `q` leaves its missing values empty.
pub(crate) fn joint_columns(mut table: Table, steps: &[&StepRecord]) -> Table {
    let n = steps
        .iter()
        .map(|s| s.q.len().div_ceil(2))
        .max()
        .unwrap_or(0);
    for (offset, letter, unit) in [(0, "l", "mm"), (n, "a", "rad")] {
        for i in 0..n {
            table = table.f64(
                &format!("{letter}{}_{unit}", i + 1),
                steps.iter().map(|s| s.q.get(offset + i).copied()),
            );
        }
    }
    table
}
