//! The QP shape controller (paper eq. 3-16 with conventions.md): the tip term, the shape term
//! at m points held at fixed arclengths for the step, `f_deploy` (eq. 14, generalised to n
//! tubes as `Σ_{i≥2} (l_1 − l_i)² / 2 l_1²`) and `f_rot = ½ Σ Δa_i² / a0²`, subject to the
//! joint limits (8)-(9) and the step bounds, solved with Clarabel. `c2 = 0` is the QP tip
//! controller. The Clarabel solver is built once and its data updated in place at each step.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, Matrix3xX, Vector3};
use serde::{Deserialize, Serialize};

use super::shape_points::ShapePoints;
use crate::error::{Result, RobotError};
use crate::limits::JointLimits;

/// Settings of the QP controllers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QpSettings {
    /// Weight of the tip term `c1`. Default 1.
    pub c1: f64,
    /// Weight of the shape term `c2`. Default 1 (0 makes the QP tip controller).
    pub c2: f64,
    /// Weight of the even-deployment term `c3`. Default 1.
    pub c3: f64,
    /// Weight of the rotation regulariser `c4`. Default 0.05.
    pub c4: f64,
    /// Bound on each length step `|Δl_i|` (mm). Default 2.
    pub max_length_step_mm: f64,
    /// Bound on each rotation step `|Δa_i|` (rad). Default π/4.
    pub max_rotation_step_rad: f64,
    /// `a0` in `f_rot = ½ Σ Δa_i² / a0²` (rad). Default π/4, the rotation step bound.
    pub rotation_scale_rad: f64,
    /// Floor of the normalisers `‖p0‖` and `‖xi0‖` (mm). Default 0.1.
    pub min_normalizer_mm: f64,
    /// Where the m shape points sit. Default: the tube ends (m = 3 for three tubes).
    pub shape_points: ShapePoints,
}

impl Default for QpSettings {
    fn default() -> Self {
        let quarter = std::f64::consts::FRAC_PI_4;
        Self {
            c1: 1.0,
            c2: 1.0,
            c3: 1.0,
            c4: 0.05,
            max_length_step_mm: 2.0,
            max_rotation_step_rad: quarter,
            rotation_scale_rad: quarter,
            min_normalizer_mm: 0.1,
            shape_points: ShapePoints::default(),
        }
    }
}

impl QpSettings {
    /// The QP tip controller's settings: these with `c2 = 0`.
    pub fn tip_only(&self) -> Self {
        Self {
            c2: 0.0,
            ..self.clone()
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        let bad = |setting: &str, reason: String| {
            Err(RobotError::BadSetting {
                setting: format!("qp.{setting}"),
                reason,
            })
        };
        for (name, v) in [
            ("c1", self.c1),
            ("c2", self.c2),
            ("c3", self.c3),
            ("c4", self.c4),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, format!("{v} must be a non-negative number"));
            }
        }
        for (name, v) in [
            ("max_length_step_mm", self.max_length_step_mm),
            ("max_rotation_step_rad", self.max_rotation_step_rad),
            ("rotation_scale_rad", self.rotation_scale_rad),
            ("min_normalizer_mm", self.min_normalizer_mm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, format!("{v} must be positive"));
            }
        }
        self.shape_points.validate()
    }
}

/// How a QP solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QpStatus {
    /// Solved.
    Solved,
    /// Solved to reduced accuracy (the step is used).
    AlmostSolved,
    /// The constraints admit no step (e.g. the joints were outside the limits).
    Infeasible,
    /// The iteration or time limit was hit.
    MaxIterations,
    /// A numerical failure or lack of progress in the solver.
    NumericalError,
}

impl QpStatus {
    fn from_clarabel(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible
            | SolverStatus::AlmostPrimalInfeasible
            | SolverStatus::DualInfeasible
            | SolverStatus::AlmostDualInfeasible => QpStatus::Infeasible,
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::MaxIterations,
            _ => QpStatus::NumericalError,
        }
    }

    /// Is the step usable?
    pub fn is_solved(self) -> bool {
        matches!(self, QpStatus::Solved | QpStatus::AlmostSolved)
    }

    /// The kebab-case name (`solved`, `almost-solved`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            QpStatus::Solved => "solved",
            QpStatus::AlmostSolved => "almost-solved",
            QpStatus::Infeasible => "infeasible",
            QpStatus::MaxIterations => "max-iterations",
            QpStatus::NumericalError => "numerical-error",
        }
    }
}

/// The linearised problem of one step.
#[derive(Clone, Debug)]
pub struct QpProblem<'a> {
    /// Current joint values `q_k`.
    pub q: &'a [f64],
    /// Tip `p(q_k)` (mm).
    pub tip_mm: Vector3<f64>,
    /// Tip Jacobian `d p / d q` (3 x 2n).
    pub tip_jacobian: &'a Matrix3xX<f64>,
    /// The waypoint `p_k*` (mm).
    pub target_mm: Vector3<f64>,
    /// Shape points `xi(s_i; q_k)` (mm).
    pub points_mm: &'a [Vector3<f64>],
    /// Their fixed-arclength Jacobians `∂ xi(s_i) / ∂ q`.
    pub point_jacobians: &'a [Matrix3xX<f64>],
    /// Their targets `xi*(s_i)` (mm).
    pub point_targets_mm: &'a [Vector3<f64>],
}

/// The QP controller: settings, limits, and the Clarabel solver kept across steps.
pub struct QpController {
    settings: QpSettings,
    limits: JointLimits,
    solver: Option<DefaultSolver<f64>>,
}

impl std::fmt::Debug for QpController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpController")
            .field("settings", &self.settings)
            .field("limits", &self.limits)
            .field("solver_built", &self.solver.is_some())
            .finish()
    }
}

/// A QP step: the joint change and how the solver ended.
#[derive(Clone, Debug, PartialEq)]
pub struct QpStep {
    /// `Δq` (zeros unless solved).
    pub dq: Vec<f64>,
    /// The solver's status.
    pub status: QpStatus,
    /// Interior-point iterations.
    pub iterations: u32,
}

impl QpController {
    /// A controller with validated settings for a robot with these limits.
    pub fn new(settings: QpSettings, limits: JointLimits) -> Result<Self> {
        settings.validate()?;
        Ok(Self {
            settings,
            limits,
            solver: None,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &QpSettings {
        &self.settings
    }

    /// Build `H` (2n x 2n) and `g` of eq. (16).
    pub fn objective(&self, p: &QpProblem<'_>) -> (DMatrix<f64>, DVector<f64>) {
        let s = &self.settings;
        let n = p.q.len() / 2;
        let nv = 2 * n;
        let mut h = DMatrix::zeros(nv, nv);
        let mut g = DVector::zeros(nv);
        // Tip, eq. (12).
        let dp = p.target_mm - p.tip_mm;
        let p0 = dp.norm().max(s.min_normalizer_mm);
        let j = p.tip_jacobian;
        h += (j.transpose() * j) * (s.c1 / (p0 * p0));
        g -= (j.transpose() * dp) * (s.c1 / (p0 * p0));
        // Shape, eq. (13), at the m points.
        let m = p.points_mm.len();
        if s.c2 > 0.0 && m > 0 {
            let xi0 = p
                .points_mm
                .iter()
                .zip(p.point_targets_mm)
                .map(|(a, b)| (b - a).norm())
                .sum::<f64>()
                / m as f64;
            let xi0 = xi0.max(s.min_normalizer_mm);
            let w = s.c2 / (m as f64 * xi0 * xi0);
            for ((ji, x), t) in p
                .point_jacobians
                .iter()
                .zip(p.points_mm)
                .zip(p.point_targets_mm)
            {
                let dxi = t - x;
                h += (ji.transpose() * ji) * w;
                g -= (ji.transpose() * dxi) * w;
            }
        }
        // Even deployment, eq. (14): ½ Σ_{i≥2} ((l1+Δl1) − (li+Δli))² / l1².
        let l1 = p.q[0].max(s.min_normalizer_mm);
        let wd = s.c3 / (l1 * l1);
        for i in 1..n {
            let diff = p.q[0] - p.q[i];
            h[(0, 0)] += wd;
            h[(i, i)] += wd;
            h[(0, i)] -= wd;
            h[(i, 0)] -= wd;
            g[0] += wd * diff;
            g[i] -= wd * diff;
        }
        // Rotation regulariser, eq. (15).
        let wr = s.c4 / (s.rotation_scale_rad * s.rotation_scale_rad);
        for i in n..nv {
            h[(i, i)] += wr;
        }
        (h, g)
    }

    /// Right-hand sides `b` of the constraint rows `A Δq ≤ b` (see [`constraint_matrix`]): step
    /// bounds intersected with the length limits (8), then the gaps (9).
    fn constraint_bounds(&self, q: &[f64]) -> Vec<f64> {
        let n = q.len() / 2;
        let s = &self.settings;
        let mut b = vec![0.0; 4 * n + (n - 1)];
        for j in 0..2 * n {
            let (up, down) = if j < n {
                let len = self.limits.tube_lengths_mm[j];
                (
                    s.max_length_step_mm.min(len - q[j]),
                    s.max_length_step_mm.min(q[j]),
                )
            } else {
                (s.max_rotation_step_rad, s.max_rotation_step_rad)
            };
            b[2 * j] = up;
            b[2 * j + 1] = down;
        }
        for i in 0..n - 1 {
            b[4 * n + i] = q[i] - q[i + 1] - self.limits.min_gap_mm;
        }
        // Round-off can leave q a hair outside a limit: allow a zero step there.
        for x in &mut b {
            if *x < 0.0 && *x > -1e-9 {
                *x = 0.0;
            }
        }
        b
    }

    /// Solve one step's QP.
    pub fn solve(&mut self, problem: &QpProblem<'_>) -> Result<QpStep> {
        let nv = problem.q.len();
        if problem.tip_jacobian.ncols() != nv
            || problem.point_jacobians.iter().any(|j| j.ncols() != nv)
        {
            return Err(RobotError::BadRequest(format!(
                "qp: Jacobians must have {nv} columns"
            )));
        }
        let (h, g) = self.objective(problem);
        if h.iter().chain(g.iter()).any(|x| !x.is_finite()) {
            return Ok(QpStep {
                dq: vec![0.0; nv],
                status: QpStatus::NumericalError,
                iterations: 0,
            });
        }
        // Upper triangle of H, column by column (dense: the pattern never changes).
        let p_nzval: Vec<f64> = (0..nv)
            .flat_map(|j| (0..=j).map(move |i| (i, j)))
            .map(|ij| h[ij])
            .collect();
        let b = self.constraint_bounds(problem.q);
        let q_lin: Vec<f64> = g.iter().copied().collect();
        // Reuse the solver built at an earlier step (same sparsity, new values) when Clarabel
        // accepts the update; build one otherwise.
        let reused = self.solver.take().and_then(|mut solver| {
            let ok = solver.update_P(&p_nzval).is_ok()
                && solver.update_q(&q_lin).is_ok()
                && solver.update_b(&b).is_ok();
            ok.then_some(solver)
        });
        let solver = match reused {
            Some(solver) => solver,
            None => {
                let p_mat = CscMatrix::new(
                    nv,
                    nv,
                    upper_triangle_colptr(nv),
                    upper_triangle_rowval(nv),
                    p_nzval,
                );
                let cones = [SupportedConeT::NonnegativeConeT(b.len())];
                DefaultSolver::new(
                    &p_mat,
                    &q_lin,
                    &constraint_matrix(nv / 2),
                    &b,
                    &cones,
                    solver_settings(),
                )
                .map_err(|e| {
                    RobotError::BadRequest(format!("qp: Clarabel refused the problem: {e}"))
                })?
            }
        };
        let solver = self.solver.insert(solver);
        solver.solve();
        let status = QpStatus::from_clarabel(solver.solution.status);
        let iterations = solver.solution.iterations;
        if !status.is_solved() {
            // A stale scaling can hurt; the next step starts from a freshly built solver.
            self.solver = None;
            return Ok(QpStep {
                dq: vec![0.0; nv],
                status,
                iterations,
            });
        }
        Ok(QpStep {
            dq: solver.solution.x.clone(),
            status,
            iterations,
        })
    }
}

/// Column pointers of a dense upper-triangular `nv x nv` matrix in CSC form.
fn upper_triangle_colptr(nv: usize) -> Vec<usize> {
    (0..=nv).map(|j| j * (j + 1) / 2).collect()
}

/// Row indices of a dense upper-triangular `nv x nv` matrix in CSC form.
fn upper_triangle_rowval(nv: usize) -> Vec<usize> {
    (0..nv).flat_map(|j| 0..=j).collect()
}

/// The constraint matrix `A` for `n` tubes (constant across steps): rows `2j`, `2j + 1` bound
/// `±Δq_j`; row `4n + i` is the gap `−Δl_i + Δl_{i+1}`.
fn constraint_matrix(n: usize) -> CscMatrix<f64> {
    let rows = 4 * n + (n - 1);
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..2 * n {
        let mut entries: Vec<(usize, f64)> = vec![(2 * j, 1.0), (2 * j + 1, -1.0)];
        if j < n {
            // Gap row i (4n + i): −Δl_i + Δl_{i+1} ≤ l_i − l_{i+1} − eps.
            if j >= 1 {
                entries.push((4 * n + j - 1, 1.0));
            }
            if j + 1 < n {
                entries.push((4 * n + j, -1.0));
            }
        }
        entries.sort_by_key(|e| e.0);
        for (r, v) in entries {
            rowval.push(r);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows, 2 * n, colptr, rowval, nzval)
}

fn solver_settings() -> DefaultSettings<f64> {
    // Data updates need presolve off and structural zeros kept; both are valid settings, so
    // the builder cannot fail.
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .build()
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TubeSet;

    fn controller(settings: QpSettings) -> QpController {
        QpController::new(settings, JointLimits::new(&TubeSet::builtin("1").unwrap())).unwrap()
    }

    #[test]
    fn deploy_term_matches_eq_14() {
        let c = controller(QpSettings {
            c1: 0.0,
            c2: 0.0,
            c3: 1.0,
            c4: 0.0,
            ..Default::default()
        });
        let q = [40.0, 30.0, 20.0, 0.0, 0.0, 0.0];
        let j = Matrix3xX::zeros(6);
        let p = QpProblem {
            q: &q,
            tip_mm: Vector3::zeros(),
            tip_jacobian: &j,
            target_mm: Vector3::zeros(),
            points_mm: &[],
            point_jacobians: &[],
            point_targets_mm: &[],
        };
        let (h, g) = c.objective(&p);
        let l1sq = 1600.0;
        assert!((h[(0, 0)] - 2.0 / l1sq).abs() < 1e-15 && (h[(0, 1)] + 1.0 / l1sq).abs() < 1e-15);
        assert!((h[(1, 1)] - 1.0 / l1sq).abs() < 1e-15 && h[(1, 2)] == 0.0);
        assert!((g[0] - (80.0 - 30.0 - 20.0) / l1sq).abs() < 1e-15);
        assert!((g[1] - (30.0 - 40.0) / l1sq).abs() < 1e-15);
        assert!((g[2] - (20.0 - 40.0) / l1sq).abs() < 1e-15);
    }

    #[test]
    fn tip_only_qp_moves_the_linear_tip_onto_the_target_within_bounds() {
        // A linear "robot": the tip moves with l1 along z only. Target 1.5 mm ahead: the QP
        // (tip term dominant, tiny regularisers) steps l1 by about 1.5 mm; 5 mm ahead: the
        // 2 mm bound holds.
        let mut c = controller(QpSettings {
            c2: 0.0,
            c3: 1e-6,
            c4: 1e-6,
            ..Default::default()
        });
        let q = [40.0, 30.0, 20.0, 0.0, 0.0, 0.0];
        let mut j = Matrix3xX::zeros(6);
        j[(2, 0)] = 1.0;
        for (ahead, expect) in [(1.5, 1.5), (5.0, 2.0)] {
            let p = QpProblem {
                q: &q,
                tip_mm: Vector3::new(0.0, 0.0, 40.0),
                tip_jacobian: &j,
                target_mm: Vector3::new(0.0, 0.0, 40.0 + ahead),
                points_mm: &[],
                point_jacobians: &[],
                point_targets_mm: &[],
            };
            let step = c.solve(&p).unwrap();
            assert!(step.status.is_solved(), "{step:?}");
            assert!((step.dq[0] - expect).abs() < 1e-3, "{step:?}");
        }
    }

    #[test]
    fn gap_constraint_holds() {
        // Target behind: l1 wants to retract 2 mm but l1 − l2 = 1.5 with eps = 1.
        let mut c = controller(QpSettings {
            c2: 0.0,
            c3: 1e-6,
            c4: 1e-6,
            ..Default::default()
        });
        let q = [31.5, 30.0, 20.0, 0.0, 0.0, 0.0];
        let mut j = Matrix3xX::zeros(6);
        j[(2, 0)] = 1.0;
        let p = QpProblem {
            q: &q,
            tip_mm: Vector3::new(0.0, 0.0, 31.5),
            tip_jacobian: &j,
            target_mm: Vector3::new(0.0, 0.0, 29.5),
            points_mm: &[],
            point_jacobians: &[],
            point_targets_mm: &[],
        };
        let step = c.solve(&p).unwrap();
        let l1 = q[0] + step.dq[0];
        let l2 = q[1] + step.dq[1];
        assert!(l1 - l2 >= 1.0 - 1e-6, "{step:?}");
    }
}
