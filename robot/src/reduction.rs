//! The shape error reduction ratio of Section IV-E, `r = (e_DLS - e_QP) / e_DLS x 100` (%),
//! the paper's figure of merit for the simulation study (per path, max shape error in mm), the
//! bag replay (per phase) and the report (per target and phase, max pixel error). One rule for
//! all three: no ratio unless both errors are finite and `e_DLS` is positive (a DLS run with no
//! shape error leaves nothing to reduce).

/// The reduction ratio of `e_qp` against `e_dls` (%), or `None` unless both are finite and
/// `e_dls > 0`.
///
/// ```
/// use ctr_robot::reduction_pct;
/// assert_eq!(reduction_pct(1.0, 4.0), Some(75.0));
/// assert_eq!(reduction_pct(5.0, 4.0), Some(-25.0));
/// assert_eq!(reduction_pct(1.0, 0.0), None);
/// assert_eq!(reduction_pct(f64::NAN, 4.0), None);
/// ```
pub fn reduction_pct(e_qp: f64, e_dls: f64) -> Option<f64> {
    (e_qp.is_finite() && e_dls.is_finite() && e_dls > 0.0).then(|| (e_dls - e_qp) / e_dls * 100.0)
}
