//! The damped-least-squares tip controller (paper eq. 18) as a Newton iteration:
//! `Δq = −(Jᵀ W0 J + W1)⁻¹ Jᵀ W0 (p(q) − p*)` until 50 iterations or a tip error ≤ 0.1 mm.
//!
//! Every iterate stays inside the joint limits without stalling at them (conventions.md): a
//! length at a bound whose step would push it further is held there, and consecutive tubes
//! whose gap is at `eps` and would shrink are moved together; that iteration's step is solved
//! over the remaining free directions (an active-set DLS). What still crosses a limit is
//! projected back. A step that increases the tip error is halved (up to four times): the
//! forward map has kinks where a tube's curved part starts to leave the insertion point, and
//! the plain iteration can oscillate across them indefinitely. The columns of a fully
//! retracted outer tube are taken just outside the insertion point (look-ahead), so the
//! iteration can bring such a tube out at a better angle.

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Result, RobotError};
use crate::kinematics::Model;
use crate::limits::JointLimits;

/// Settings of the DLS tip controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DlsSettings {
    /// Diagonal of `W0` (weights of the tip error's x, y, z). Default `[1, 1, 1]`.
    pub w0: [f64; 3],
    /// Diagonal of `W1` (damping per joint, `l_1..l_n, a_1..a_n`). Default `0.1` each (the
    /// paper's tube set 1); [`DlsSettings::paper`] gives tube set 2's.
    pub w1: Vec<f64>,
    /// Most Newton iterations per waypoint. Default 50.
    pub max_iterations: u32,
    /// Stop when the tip error is at most this (mm). Default 0.1.
    pub tolerance_mm: f64,
}

impl Default for DlsSettings {
    fn default() -> Self {
        Self {
            w0: [1.0; 3],
            w1: vec![0.1; 6],
            max_iterations: 50,
            tolerance_mm: 0.1,
        }
    }
}

impl DlsSettings {
    /// The paper's weights for a built-in tube set name (`"2"`: `W1 = diag(0.25 I3, 0.98 I3)`;
    /// otherwise `W1 = 0.1 I6`), for an `n`-tube robot.
    pub fn paper(tube_set: &str, n: usize) -> Self {
        let w1 = if tube_set == "2" && n == 3 {
            vec![0.25, 0.25, 0.25, 0.98, 0.98, 0.98]
        } else {
            vec![0.1; 2 * n]
        };
        Self {
            w1,
            ..Self::default()
        }
    }

    /// Check the settings for an `n`-tube robot.
    pub fn validate(&self, n: usize) -> Result<()> {
        let bad = |setting: &str, reason: String| {
            Err(RobotError::BadSetting {
                setting: format!("dls.{setting}"),
                reason,
            })
        };
        if self.w0.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
            return bad("w0", format!("{:?} must be positive", self.w0));
        }
        if self.w1.len() != 2 * n || self.w1.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
            return bad(
                "w1",
                format!("{:?} must be {} positive values", self.w1, 2 * n),
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1".into());
        }
        if !(self.tolerance_mm.is_finite() && self.tolerance_mm > 0.0) {
            return bad(
                "tolerance_mm",
                format!("{} must be positive", self.tolerance_mm),
            );
        }
        Ok(())
    }
}

/// The result of driving the tip to one waypoint.
#[derive(Clone, Debug, PartialEq)]
pub struct DlsOutcome {
    /// The joint values reached.
    pub q: Vec<f64>,
    /// The tip there (mm).
    pub tip_mm: Vector3<f64>,
    /// The tip error there (mm).
    pub tip_error_mm: f64,
    /// Newton iterations (updates of q).
    pub iterations: u32,
    /// Whether the tolerance was reached.
    pub converged: bool,
    /// `psi'(0)` at `q`, a warm start for the next solve.
    pub torsion_guess: Vec<f64>,
}

/// Drive the tip from `q` towards `target_mm`.
pub fn dls_to_target(
    model: &Model,
    limits: &JointLimits,
    settings: &DlsSettings,
    q: &[f64],
    guess: Option<&[f64]>,
    target_mm: &Vector3<f64>,
) -> Result<DlsOutcome> {
    let n = model.n_tubes();
    settings.validate(n)?;
    let mut q = q.to_vec();
    let (mut shape, mut jac) = model.shape_with_jacobians(&q, guess, &[])?;
    let mut err = shape.tip_mm - target_mm;
    let mut iterations = 0;
    loop {
        let tip_error_mm = err.norm();
        let converged = tip_error_mm <= settings.tolerance_mm;
        if converged || iterations >= settings.max_iterations {
            return Ok(DlsOutcome {
                q,
                tip_mm: shape.tip_mm,
                tip_error_mm,
                iterations,
                converged,
                torsion_guess: shape.torsion.torsion_base_rad_per_mm,
            });
        }
        let jac_tip =
            look_ahead_jacobian(model, &q, &jac.tip, &shape.torsion.torsion_base_rad_per_mm)?;
        let dq = active_set_step(&jac_tip, &err, &q, limits, settings);
        // Step-length safeguard: the forward map has kinks (where a curved part starts to
        // leave the insertion point, l_i = L_c,i), across which the plain iteration can
        // oscillate; halve the step until the tip error does not increase (equal is accepted:
        // rotating a retracted tube changes nothing yet, but prepares its extension).
        let mut accepted = None;
        let mut alpha = 1.0;
        for _ in 0..=MAX_HALVINGS {
            let mut q_try: Vec<f64> = q.iter().zip(&dq).map(|(x, d)| x + alpha * d).collect();
            project_into_limits(&mut q_try, limits);
            let warm = shape.torsion.torsion_base_rad_per_mm.clone();
            let (s_try, j_try) = model.shape_with_jacobians(&q_try, Some(&warm), &[])?;
            let e_try = s_try.tip_mm - target_mm;
            if e_try.norm() <= tip_error_mm {
                accepted = Some((q_try, s_try, j_try, e_try));
                break;
            }
            alpha *= 0.5;
        }
        let Some((q_new, s_new, j_new, e_new)) = accepted else {
            // Every step along the DLS direction increases the error: a local minimum at the
            // limits, or the target out of reach. Stop with what was reached.
            return Ok(DlsOutcome {
                q,
                tip_mm: shape.tip_mm,
                tip_error_mm,
                iterations,
                converged: false,
                torsion_guess: shape.torsion.torsion_base_rad_per_mm,
            });
        };
        q = q_new;
        shape = s_new;
        jac = j_new;
        err = e_new;
        iterations += 1;
    }
}

/// Deployed length below which a tube counts as retracted for [`look_ahead_jacobian`] (mm).
const RETRACTED_MM: f64 = 0.5;

/// The tip Jacobian, with the columns of each retracted outer tube (`l_i < 0.5 mm`) taken at
/// `l_i = 0.5 mm`. A tube retracted to `l_i = 0` has no effect on the shape, so its rotation's
/// column is zero and its length's column is that of extending it at its current angle: the
/// iteration could never find that extending it at another angle reaches the target, and
/// stalls there (seen on tube set 2). The look-ahead columns show the DLS what the tube does
/// once it is out.
fn look_ahead_jacobian(
    model: &Model,
    q: &[f64],
    jac: &nalgebra::Matrix3xX<f64>,
    guess: &[f64],
) -> Result<nalgebra::Matrix3xX<f64>> {
    let n = q.len() / 2;
    let mut out = jac.clone();
    for i in 1..n {
        if q[i] < RETRACTED_MM && q[i - 1] > RETRACTED_MM + 1e-9 {
            let mut probe = q.to_vec();
            probe[i] = RETRACTED_MM;
            let (_, pj) = model.shape_with_jacobians(&probe, Some(guess), &[])?;
            out.set_column(i, &pj.tip.column(i));
            out.set_column(n + i, &pj.tip.column(n + i));
        }
    }
    Ok(out)
}

/// Most halvings of a DLS step that does not reduce the tip error.
const MAX_HALVINGS: u32 = 4;

/// Slack within which a length counts as at its limit (mm).
const AT_LIMIT_MM: f64 = 1e-9;

/// One DLS step with the active set: lengths held at a bound they would cross, gaps at `eps`
/// that would shrink closed (the two lengths tied).
fn active_set_step(
    jac: &nalgebra::Matrix3xX<f64>,
    err: &Vector3<f64>,
    q: &[f64],
    limits: &JointLimits,
    settings: &DlsSettings,
) -> Vec<f64> {
    let n = q.len() / 2;
    let mut held = vec![false; n];
    let mut tied = vec![false; n.saturating_sub(1)]; // tied[i]: Δl_i = Δl_{i+1}
    loop {
        let dq = reduced_step(jac, err, n, &held, &tied, settings);
        let mut changed = false;
        for i in 0..n {
            let l = q[i];
            let pushes_out = (l <= AT_LIMIT_MM && dq[i] < 0.0)
                || (l >= limits.tube_lengths_mm[i] - AT_LIMIT_MM && dq[i] > 0.0);
            if pushes_out && !held[i] {
                held[i] = true;
                changed = true;
            }
            if i + 1 < n {
                let at_gap = q[i] - q[i + 1] <= limits.min_gap_mm + AT_LIMIT_MM;
                if at_gap && dq[i] - dq[i + 1] < 0.0 && !tied[i] {
                    tied[i] = true;
                    changed = true;
                }
            }
        }
        if !changed {
            return dq;
        }
    }
}

/// The DLS step restricted to the free directions: lengths not held, tied lengths as one.
fn reduced_step(
    jac: &nalgebra::Matrix3xX<f64>,
    err: &Vector3<f64>,
    n: usize,
    held: &[bool],
    tied: &[bool],
    settings: &DlsSettings,
) -> Vec<f64> {
    // Groups of lengths that move together; a group with a held member is held.
    let mut group = vec![usize::MAX; n];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in 0..n {
        if i > 0 && tied[i - 1] {
            group[i] = group[i - 1];
            groups[group[i]].push(i);
        } else {
            group[i] = groups.len();
            groups.push(vec![i]);
        }
    }
    // Columns of the map from free variables to Δq.
    let mut columns: Vec<Vec<usize>> = groups
        .into_iter()
        .filter(|g| g.iter().all(|&i| !held[i]))
        .collect();
    columns.extend((n..2 * n).map(|k| vec![k]));
    let k = columns.len();
    let mut jr = DMatrix::zeros(3, k);
    let mut w1 = DMatrix::zeros(k, k);
    for (c, members) in columns.iter().enumerate() {
        for &j in members {
            for r in 0..3 {
                jr[(r, c)] += jac[(r, j)];
            }
            w1[(c, c)] += settings.w1[j];
        }
    }
    let w0 = DMatrix::from_diagonal(&DVector::from_row_slice(&settings.w0));
    let e = DVector::from_row_slice(err.as_slice());
    let lhs = jr.transpose() * &w0 * &jr + w1;
    let rhs = -(jr.transpose() * &w0 * e);
    // W1 > 0 makes lhs positive definite; Cholesky cannot fail on finite input.
    let z = match lhs.cholesky() {
        Some(ch) => ch.solve(&rhs),
        None => DVector::zeros(k),
    };
    let mut dq = vec![0.0; 2 * n];
    for (c, members) in columns.iter().enumerate() {
        for &j in members {
            dq[j] = z[c];
        }
    }
    dq
}

/// Project the lengths into the limits: each inside `[(n − i) eps .. L_i]` and at least `eps`
/// short of the next inner tube's end (inner tubes first, so an outer tube yields).
pub fn project_into_limits(q: &mut [f64], limits: &JointLimits) {
    let n = q.len() / 2;
    let eps = limits.min_gap_mm;
    for i in 0..n {
        let lower = eps * (n - 1 - i) as f64;
        let mut upper = limits.tube_lengths_mm[i];
        if i > 0 {
            upper = upper.min(q[i - 1] - eps);
        }
        q[i] = q[i].max(lower).min(upper.max(lower));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{KinematicsSettings, TubeSet};

    fn setup(set: &str) -> (Model, JointLimits) {
        let ts = TubeSet::builtin(set).unwrap();
        let limits = JointLimits::new(&ts);
        (
            Model::new(ts, KinematicsSettings::default()).unwrap(),
            limits,
        )
    }

    #[test]
    fn reaches_a_nearby_target() {
        let (model, limits) = setup("1");
        let q = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0];
        let target = Vector3::new(1.0, -4.0, 46.0);
        let out = dls_to_target(
            &model,
            &limits,
            &DlsSettings::paper("1", 3),
            &q,
            None,
            &target,
        )
        .unwrap();
        assert!(out.converged && out.tip_error_mm <= 0.1, "{out:?}");
        assert!(limits.check(&out.q).is_ok());
    }

    #[test]
    fn does_not_stall_with_a_tube_at_its_limit() {
        // l3 = 0 at its lower bound: a target that wants it to retract further must be reached
        // with the other joints.
        let (model, limits) = setup("2");
        let q = [12.0, 6.0, 0.0, 0.0, 0.0, 0.0];
        let near = model
            .shape(&[11.0, 5.0, 0.0, 0.3, 0.2, 0.0], None, &[])
            .unwrap()
            .tip_mm;
        let out = dls_to_target(
            &model,
            &limits,
            &DlsSettings::paper("2", 3),
            &q,
            None,
            &near,
        )
        .unwrap();
        assert!(out.converged, "{out:?}");
        assert!(limits.check(&out.q).is_ok());
        // The gap constraint at eps: l1 - l2 = 1 with a target pulling l1 back.
        let q = [7.0, 6.0, 2.0, 0.0, 0.0, 0.0];
        let near = model
            .shape(&[6.0, 5.0, 2.0, 0.0, 0.0, 0.0], None, &[])
            .unwrap()
            .tip_mm;
        let out = dls_to_target(
            &model,
            &limits,
            &DlsSettings::paper("2", 3),
            &q,
            None,
            &near,
        )
        .unwrap();
        assert!(out.converged, "{out:?}");
        assert!(limits.check(&out.q).is_ok());
    }

    #[test]
    fn a_retracted_tube_is_brought_out_when_the_target_needs_it() {
        // Tube 3 fully retracted (l3 = 0): its rotation has no effect there, and extending it
        // at its current angle moves the tip away. Reaching the target needs both; without the
        // look-ahead columns this DLS stalled at 0.2 mm (a stall seen on tube set 2 paths).
        let (model, limits) = setup("2");
        let q = [116.87, 55.0, 0.0, 0.36, 0.35, -2.22];
        let target = Vector3::new(12.0, -32.4, 110.7);
        let out = dls_to_target(
            &model,
            &limits,
            &DlsSettings::paper("2", 3),
            &q,
            None,
            &target,
        )
        .unwrap();
        assert!(out.converged, "{out:?}");
        assert!(out.q[2] > 0.0);
    }

    #[test]
    fn projection_respects_every_limit() {
        let (_, limits) = setup("1");
        let mut q = vec![200.0, 199.5, -3.0, 0.0, 0.0, 0.0];
        project_into_limits(&mut q, &limits);
        assert!(limits.check(&q).is_ok(), "{q:?}");
        let mut q = vec![0.5, 0.2, 0.1, 0.0, 0.0, 0.0];
        project_into_limits(&mut q, &limits);
        assert!(limits.check(&q).is_ok(), "{q:?}");
    }
}
