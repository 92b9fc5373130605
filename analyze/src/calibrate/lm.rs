//! Levenberg–Marquardt refinement of a projection on normalized data: the 12 entries are kept
//! on the unit sphere (the projection's scale is free), each step taken in the sphere's
//! tangent space (an orthonormal basis of the 11 directions orthogonal to `p`, from a
//! Householder reflection), with the analytic Jacobian of the pixel residuals.

use nalgebra::{Matrix3x4, SMatrix, SVector, Vector3};

type P12 = SVector<f64, 12>;

/// The refined projection (normalized coordinates).
pub(super) struct Refined {
    pub p: Matrix3x4<f64>,
    pub iterations: usize,
    pub converged: bool,
}

fn to_vec(p: &Matrix3x4<f64>) -> P12 {
    P12::from_fn(|k, _| p[(k / 4, k % 4)])
}

fn to_mat(p: &P12) -> Matrix3x4<f64> {
    Matrix3x4::from_fn(|r, c| p[4 * r + c])
}

/// Sum of squared residuals.
fn cost(p: &P12, pts3: &[Vector3<f64>], pts2: &[[f64; 2]]) -> f64 {
    pts3.iter()
        .zip(pts2)
        .map(|(x, u)| {
            let xh = [x.x, x.y, x.z, 1.0];
            let dot = |r: usize| (0..4).map(|j| p[4 * r + j] * xh[j]).sum::<f64>();
            let w = dot(2);
            if w.abs() < 1e-300 {
                return f64::INFINITY;
            }
            (dot(0) / w - u[0]).powi(2) + (dot(1) / w - u[1]).powi(2)
        })
        .sum()
}

/// The 12x11 orthonormal basis of the directions orthogonal to the unit vector `p`.
fn tangent_basis(p: &P12) -> SMatrix<f64, 12, 11> {
    // Householder H = I - 2 v v^T / v^T v with v = p + sign(p0) e0 maps e0 to -sign(p0) p;
    // its other columns are orthogonal to p.
    let mut v = *p;
    let sign = if p[0] >= 0.0 { 1.0 } else { -1.0 };
    v[0] += sign;
    let vv = v.dot(&v);
    SMatrix::<f64, 12, 11>::from_fn(|r, c| {
        let col = c + 1;
        let id = if r == col { 1.0 } else { 0.0 };
        id - 2.0 * v[r] * v[col] / vv
    })
}

/// Gauss–Newton normal equations in the tangent space: `J^T J` and `J^T r`.
fn normal_equations(
    p: &P12,
    basis: &SMatrix<f64, 12, 11>,
    pts3: &[Vector3<f64>],
    pts2: &[[f64; 2]],
) -> (SMatrix<f64, 11, 11>, SVector<f64, 11>) {
    let mut h = SMatrix::<f64, 11, 11>::zeros();
    let mut g = SVector::<f64, 11>::zeros();
    for (x, u) in pts3.iter().zip(pts2) {
        let xh = [x.x, x.y, x.z, 1.0];
        let dot = |r: usize| (0..4).map(|j| p[4 * r + j] * xh[j]).sum::<f64>();
        let w = dot(2);
        let (pu, pv) = (dot(0) / w, dot(1) / w);
        let mut ju = P12::zeros();
        let mut jv = P12::zeros();
        for j in 0..4 {
            ju[j] = xh[j] / w;
            ju[8 + j] = -pu * xh[j] / w;
            jv[4 + j] = xh[j] / w;
            jv[8 + j] = -pv * xh[j] / w;
        }
        let (tu, tv) = (basis.transpose() * ju, basis.transpose() * jv);
        h += tu * tu.transpose() + tv * tv.transpose();
        g += tu * (pu - u[0]) + tv * (pv - u[1]);
    }
    (h, g)
}

/// Refines `p0` (normalized coordinates) for at most `max_iterations` iterations.
pub(super) fn refine(
    p0: &Matrix3x4<f64>,
    pts3: &[Vector3<f64>],
    pts2: &[[f64; 2]],
    max_iterations: usize,
) -> Refined {
    let mut p = to_vec(p0).normalize();
    let mut c = cost(&p, pts3, pts2);
    let mut lambda = 1e-3;
    let mut converged = false;
    let mut iterations = 0;
    while iterations < max_iterations && !converged {
        iterations += 1;
        let basis = tangent_basis(&p);
        let (h, g) = normal_equations(&p, &basis, pts3, pts2);
        let mut improved = false;
        while lambda < 1e12 {
            let mut damped = h;
            for k in 0..11 {
                damped[(k, k)] += lambda * h[(k, k)].max(1e-12);
            }
            let Some(chol) = damped.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = chol.solve(&(-g));
            let candidate = (p + basis * step).normalize();
            let cc = cost(&candidate, pts3, pts2);
            if cc < c {
                converged = (c - cc) <= 1e-12 * c || cc < 1e-28;
                p = candidate;
                c = cc;
                lambda = (lambda / 10.0).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            // No step lowers the cost: at a minimum (to rounding).
            converged = true;
        }
    }
    Refined {
        p: to_mat(&p),
        iterations,
        converged,
    }
}
