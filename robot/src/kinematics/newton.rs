//! The shooting: Newton's method on `v = psi'(0)` with residual `psi_i'(l_i) = 0`, its Jacobian
//! from the variational equations (the torsion pass run on dual numbers), and a backtracking
//! line search so that a cold start from zero converges too.

use serde::{Deserialize, Serialize};

use super::pass::{PassInput, TubeConst, run_pass};
use super::settings::KinematicsSettings;
use crate::scalar::Dual;

/// How the shooting ended. Only `Converged` means the shape satisfies the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolveStatus {
    /// The residual is within the tolerance.
    Converged,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The Newton Jacobian was singular.
    SingularJacobian,
    /// No step along the Newton direction reduced the residual.
    LineSearchFailed,
    /// The iteration produced a non-finite value.
    NotFinite,
}

/// The solution of the torsion boundary-value problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Torsion {
    /// How the shooting ended.
    pub status: SolveStatus,
    /// Newton iterations taken.
    pub iterations: u32,
    /// `max_i |psi_i'(l_i)|` at the returned solution (rad/mm).
    pub residual_rad_per_mm: f64,
    /// `psi_i'(0)` (rad/mm), innermost tube first.
    pub torsion_base_rad_per_mm: Vec<f64>,
}

/// Solve `A x = b` for a small dense system by Gaussian elimination with partial pivoting;
/// `None` if `A` is singular.
pub(crate) fn solve_small<const N: usize>(
    mut a: [[f64; N]; N],
    mut b: [f64; N],
) -> Option<[f64; N]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for c in 0..N {
        let p = (c..N).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() <= 1e-14 * scale {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..N {
            let f = a[r][c] / a[c][c];
            for k in c..N {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; N];
    for c in (0..N).rev() {
        let mut s = b[c];
        for k in c + 1..N {
            s -= a[c][k] * x[k];
        }
        x[c] = s / a[c][c];
    }
    Some(x)
}

fn max_abs<const N: usize>(r: &[f64; N]) -> f64 {
    r.iter().fold(
        0.0f64,
        |m, x| if x.is_nan() { f64::NAN } else { m.max(x.abs()) },
    )
}

/// Residual and its Jacobian w.r.t. `v` at `v`.
fn residual<const N: usize>(
    tubes: &[TubeConst; N],
    l: [f64; N],
    a: [f64; N],
    v: &[f64; N],
    step_mm: f64,
) -> ([f64; N], [[f64; N]; N]) {
    let input = PassInput {
        l: l.map(Dual::<N>::from),
        a: a.map(Dual::<N>::from),
        v: std::array::from_fn(|m| Dual::seed(v[m], m)),
    };
    let out = run_pass::<Dual<N>, N, false>(tubes, &input, step_mm, &[]);
    (out.residual.map(|x| x.v), out.residual.map(|x| x.d))
}

/// Newton's method with backtracking from `v0`.
pub(crate) fn solve<const N: usize>(
    tubes: &[TubeConst; N],
    l: [f64; N],
    a: [f64; N],
    v0: [f64; N],
    settings: &KinematicsSettings,
) -> Torsion {
    let mut v = v0;
    let (mut r, mut jac) = residual(tubes, l, a, &v, settings.step_mm);
    let mut norm = max_abs(&r);
    let mut iterations = 0;
    let status = loop {
        if !norm.is_finite() {
            break SolveStatus::NotFinite;
        }
        if norm <= settings.tolerance_rad_per_mm {
            break SolveStatus::Converged;
        }
        if iterations >= settings.max_iterations {
            break SolveStatus::MaxIterations;
        }
        iterations += 1;
        let Some(dv) = solve_small(jac, r.map(|x| -x)) else {
            break SolveStatus::SingularJacobian;
        };
        let mut alpha = 1.0;
        let accepted = loop {
            let vt: [f64; N] = std::array::from_fn(|i| v[i] + alpha * dv[i]);
            let (rt, jt) = residual(tubes, l, a, &vt, settings.step_mm);
            let nt = max_abs(&rt);
            if nt.is_finite() && nt < norm * (1.0 - 1e-4 * alpha) {
                break Some((vt, rt, jt, nt));
            }
            alpha *= 0.5;
            if alpha < 1e-4 {
                break None;
            }
        };
        match accepted {
            Some((vt, rt, jt, nt)) => {
                v = vt;
                r = rt;
                jac = jt;
                norm = nt;
            }
            None => break SolveStatus::LineSearchFailed,
        }
    };
    Torsion {
        status,
        iterations,
        residual_rad_per_mm: norm,
        torsion_base_rad_per_mm: v.to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::solve_small;

    #[test]
    fn small_solver_solves_and_refuses_singular() {
        let a = [[2.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 4.0]];
        let x = solve_small(a, [1.0, 2.0, 3.0]).unwrap();
        for i in 0..3 {
            let ax: f64 = (0..3).map(|k| a[i][k] * x[k]).sum();
            assert!((ax - [1.0, 2.0, 3.0][i]).abs() < 1e-14);
        }
        assert!(solve_small([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0]).is_none());
        assert!(solve_small([[0.0, 1.0], [1.0, 0.0]], [2.0, 3.0]) == Some([3.0, 2.0]));
    }
}
