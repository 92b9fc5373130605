//! Jacobians of the tip, the tube ends and backbone samples with respect to `q`.
//!
//! Forward sensitivities run one full pass on dual numbers with `3n` directions: `l`, `a` at
//! fixed `v = psi'(0)`, and `v`. The shooting condition `r(v, q) = 0` then gives
//! `dv/dq = −(∂r/∂v)⁻¹ ∂r/∂q` (implicit function theorem) and every output's total derivative
//! `∂x/∂q + ∂x/∂v dv/dq`. Tip and tube ends move with `l_i` (the true derivative of `xi(l_i)`);
//! samples are at fixed arclength. Finite differences (central, or the paper's forward ones)
//! re-solve warm-started from the converged solution.

use nalgebra::{DMatrix, Matrix3xX, Vector3};

use super::newton::{self, SolveStatus};
use super::pass::{NodeT, PassInput, run_pass};
use super::{Model, Shape, shape_from_pass, sorted_samples, split_q};
use crate::error::Result;
use crate::scalar::Dual;

/// Jacobians with respect to `q = [l_1..l_n, a_1..a_n]` (columns; mm/mm and mm/rad).
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeJacobians {
    /// `d tip / d q` (3 x 2n).
    pub tip: Matrix3xX<f64>,
    /// `d xi(l_i) / d q` for each tube end, innermost first (the point moves with `l_i`).
    pub tube_ends: Vec<Matrix3xX<f64>>,
    /// `∂ xi(s) / ∂ q` at each requested arclength, held fixed (request order).
    pub samples: Vec<Matrix3xX<f64>>,
    /// `d psi'(0) / d q` (n x 2n, rad/mm per mm or rad), for predicting a warm start.
    /// Empty (0 x 0) for finite-difference methods.
    pub torsion_base: DMatrix<f64>,
}

pub(super) fn sensitivity_n<const N: usize, const D3: usize>(
    model: &Model,
    q: &[f64],
    guess: Option<&[f64]>,
    samples_mm: &[f64],
) -> Result<(Shape, ShapeJacobians)> {
    let torsion = super::solve_torsion_n::<N, D3>(model, q, guess)?;
    let tubes = model.consts::<N>();
    let (l, a) = split_q::<N>(q);
    let input = PassInput {
        l: std::array::from_fn(|i| Dual::<D3>::seed(l[i], i)),
        a: std::array::from_fn(|i| Dual::<D3>::seed(a[i], N + i)),
        v: std::array::from_fn(|i| Dual::<D3>::seed(torsion.torsion_base_rad_per_mm[i], 2 * N + i)),
    };
    let out = run_pass::<Dual<D3>, N, true>(
        &tubes,
        &input,
        model.settings.step_mm,
        &sorted_samples(samples_mm),
    );
    // dv/dq from the shooting condition.
    let drdv: [[f64; N]; N] =
        std::array::from_fn(|i| std::array::from_fn(|m| out.residual[i].d[2 * N + m]));
    let mut dvdq = DMatrix::<f64>::zeros(N, 2 * N);
    let mut torsion = torsion;
    for k in 0..2 * N {
        let rhs: [f64; N] = std::array::from_fn(|i| -out.residual[i].d[k]);
        match newton::solve_small(drdv, rhs) {
            Some(col) => {
                for m in 0..N {
                    dvdq[(m, k)] = col[m];
                }
            }
            None => {
                // The shooting Jacobian is singular at the solution: the configuration is at
                // a bifurcation and dv/dq does not exist. Say so through the status.
                torsion.status = SolveStatus::SingularJacobian;
            }
        }
    }
    let total = |x: &Dual<D3>| -> [f64; D3] {
        let mut d = [0.0; D3];
        for k in 0..2 * N {
            d[k] = x.d[k] + (0..N).map(|m| x.d[2 * N + m] * dvdq[(m, k)]).sum::<f64>();
        }
        d
    };
    let jac_of = |node: &NodeT<Dual<D3>, N>| {
        let rows = node.p.map(|x| total(&x));
        Matrix3xX::from_fn(2 * N, |i, k| rows[i][k])
    };
    let jacobians = ShapeJacobians {
        tip: out
            .nodes
            .last()
            .map_or_else(|| Matrix3xX::zeros(2 * N), jac_of),
        tube_ends: out
            .tube_end_node
            .iter()
            .map(|&k| jac_of(&out.nodes[k]))
            .collect(),
        samples: out.samples.iter().map(jac_of).collect(),
        torsion_base: dvdq,
    };
    Ok((shape_from_pass(q, torsion, &out, |x| x.v), jacobians))
}

/// Finite-difference Jacobians: each column from solves at `q ± h e_k` (central) or `q + h e_k`
/// (forward), warm-started from the converged solution at `q`.
pub(super) fn finite_difference(
    model: &Model,
    q: &[f64],
    guess: Option<&[f64]>,
    samples_mm: &[f64],
    steps: (f64, f64),
    central: bool,
) -> Result<(Shape, ShapeJacobians)> {
    let n = model.n_tubes();
    let base = model.shape_unchecked(q, guess, samples_mm)?;
    let (hl, ha) = steps;
    let warm = base.torsion.torsion_base_rad_per_mm.clone();
    let mut tip = Matrix3xX::zeros(2 * n);
    let mut ends = vec![Matrix3xX::zeros(2 * n); n];
    let mut samples = vec![Matrix3xX::zeros(2 * n); samples_mm.len()];
    let mut worst = base.torsion.status;
    for k in 0..2 * n {
        let h = if k < n { hl } else { ha };
        let eval = |sign: f64| -> Result<Shape> {
            let mut qk = q.to_vec();
            qk[k] += sign * h;
            model.shape_unchecked(&qk, Some(&warm), samples_mm)
        };
        let plus = eval(1.0)?;
        let (minus, denom) = if central {
            (eval(-1.0)?, 2.0 * h)
        } else {
            (base.clone(), h)
        };
        for s in [&plus, &minus] {
            if s.torsion.status != SolveStatus::Converged {
                worst = s.torsion.status;
            }
        }
        let col = |a: &Vector3<f64>, b: &Vector3<f64>| (a - b) / denom;
        tip.set_column(k, &col(&plus.tip_mm, &minus.tip_mm));
        for i in 0..n {
            ends[i].set_column(k, &col(&plus.tube_ends_mm[i], &minus.tube_ends_mm[i]));
        }
        for (j, m) in samples.iter_mut().enumerate() {
            m.set_column(
                k,
                &col(&plus.samples[j].position_mm, &minus.samples[j].position_mm),
            );
        }
    }
    let mut base = base;
    base.torsion.status = worst;
    Ok((
        base,
        ShapeJacobians {
            tip,
            tube_ends: ends,
            samples,
            torsion_base: DMatrix::zeros(0, 0),
        },
    ))
}
