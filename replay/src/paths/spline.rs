//! The smoothing cubic spline of the paper's eq. (17) (Biagiotti & Melchiorri, "Trajectory
//! Planning for Automatic Machines and Robots", smoothing cubic splines; the same functional as
//! MATLAB's `csaps`): given points `v_0..v_B` in R³, weights `ω_b > 0` and `μ ∈ (0, 1]`, the
//! cubic spline `f` with knots at `u_b` and natural end conditions that minimises
//!
//! `μ Σ ω_b ‖f(u_b) − v_b‖² + (1 − μ) ∫ ‖f''(u)‖² du`.
//!
//! The knots `u_b` are the chord lengths normalised to `[0, 1]` (conventions.md).
//!
//! Solved in closed form per coordinate with Reinsch's algorithm (Green & Silverman,
//! "Nonparametric Regression and Generalized Linear Models", §2.3): with `λ = (1 − μ)/μ`,
//! the interior second derivatives `γ` solve the pentadiagonal system
//! `(R + λ Qᵀ W⁻¹ Q) γ = Qᵀ v`, and the fitted values are `a = v − λ W⁻¹ Q γ`.

use serde::{Deserialize, Serialize};

use crate::error::{ReplayError, Result};

/// A fitted smoothing cubic spline in R³ on `u ∈ [0, 1]` (or the given knot range).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SmoothingSpline {
    /// The knots `u_0 < … < u_B`.
    knots: Vec<f64>,
    /// The fitted values `f(u_b)` (mm).
    values_mm: Vec<[f64; 3]>,
    /// The second derivatives `f''(u_b)` (mm per unit of u²); zero at both ends.
    second_mm: Vec<[f64; 3]>,
}

/// `u_b`: cumulative chord length of `points_mm`, normalised to `[0, 1]`.
///
/// # Errors
///
/// [`ReplayError::Paths`] if there are fewer than two points, a point is not finite, or two
/// consecutive points coincide (the parametrisation would not be strictly increasing).
pub fn chord_length_knots(points_mm: &[[f64; 3]]) -> Result<Vec<f64>> {
    if points_mm.len() < 2 {
        return Err(ReplayError::Paths(format!(
            "a spline needs at least 2 points, got {}",
            points_mm.len()
        )));
    }
    if points_mm.iter().flatten().any(|x| !x.is_finite()) {
        return Err(ReplayError::Paths("a spline point is not finite".into()));
    }
    let mut knots = Vec::with_capacity(points_mm.len());
    knots.push(0.0);
    let mut total = 0.0;
    for (b, pair) in points_mm.windows(2).enumerate() {
        let chord = distance(&pair[0], &pair[1]);
        if chord <= 1e-12 {
            return Err(ReplayError::Paths(format!(
                "spline points {b} and {} coincide",
                b + 1
            )));
        }
        total += chord;
        knots.push(total);
    }
    for u in &mut knots {
        *u /= total;
    }
    if let Some(last) = knots.last_mut() {
        *last = 1.0;
    }
    Ok(knots)
}

impl SmoothingSpline {
    /// Fit the smoothing spline to `points_mm` with weights `weights` (one per point) and
    /// smoothing parameter `mu`, parametrised by normalised chord length.
    ///
    /// # Errors
    ///
    /// [`ReplayError::Paths`] for bad input: see [`chord_length_knots`] and
    /// [`SmoothingSpline::fit_with_knots`].
    pub fn fit(points_mm: &[[f64; 3]], weights: &[f64], mu: f64) -> Result<Self> {
        let knots = chord_length_knots(points_mm)?;
        Self::fit_with_knots(&knots, points_mm, weights, mu)
    }

    /// Fit the smoothing spline with explicit knots `knots` (strictly increasing).
    /// `mu = 1` gives the natural interpolating cubic spline.
    ///
    /// # Errors
    ///
    /// [`ReplayError::Paths`] if the lengths differ, there are fewer than two points, the knots
    /// are not strictly increasing and finite, a weight is not positive and finite, or `mu` is
    /// outside `(0, 1]`.
    pub fn fit_with_knots(
        knots: &[f64],
        points_mm: &[[f64; 3]],
        weights: &[f64],
        mu: f64,
    ) -> Result<Self> {
        let n = points_mm.len();
        let bad = |m: String| Err(ReplayError::Paths(format!("smoothing spline: {m}")));
        if n < 2 {
            return bad(format!("needs at least 2 points, got {n}"));
        }
        if knots.len() != n || weights.len() != n {
            return bad(format!(
                "{n} points but {} knots and {} weights",
                knots.len(),
                weights.len()
            ));
        }
        if points_mm.iter().flatten().any(|x| !x.is_finite()) {
            return bad("a point is not finite".into());
        }
        if knots.iter().any(|u| !u.is_finite()) || knots.windows(2).any(|w| w[1] <= w[0]) {
            return bad(format!("knots {knots:?} are not strictly increasing"));
        }
        if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
            return bad(format!("weight {w} must be positive"));
        }
        if !(mu > 0.0 && mu <= 1.0) {
            return bad(format!("mu = {mu} must be in (0, 1]"));
        }
        let lambda = (1.0 - mu) / mu;
        let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();

        // Interior unknowns γ_1..γ_{n-2} (index j = i - 1 for knot i).
        let m = n - 2;
        let mut second_mm = vec![[0.0; 3]; n];
        let mut values_mm = points_mm.to_vec();
        if m > 0 {
            // Q: n × m, column j (knot i = j + 1) has entries at rows i-1, i, i+1.
            let q_col = |j: usize| -> [(usize, f64); 3] {
                let i = j + 1;
                [
                    (i - 1, 1.0 / h[i - 1]),
                    (i, -1.0 / h[i - 1] - 1.0 / h[i]),
                    (i + 1, 1.0 / h[i]),
                ]
            };
            // A = R + λ Qᵀ W⁻¹ Q, symmetric with half-bandwidth 2.
            let mut band = Band::new(m, 2);
            for j in 0..m {
                let i = j + 1;
                band.add(j, j, (h[i - 1] + h[i]) / 3.0);
                if j + 1 < m {
                    band.add(j, j + 1, h[i] / 6.0);
                }
            }
            if lambda > 0.0 {
                for j in 0..m {
                    for k in j..(j + 3).min(m) {
                        let mut s = 0.0;
                        for (rj, qj) in q_col(j) {
                            for (rk, qk) in q_col(k) {
                                if rj == rk {
                                    s += qj * qk / weights[rj];
                                }
                            }
                        }
                        band.add(j, k, lambda * s);
                    }
                }
            }
            band.factor()?;
            for c in 0..3 {
                // Right-hand side Qᵀ v.
                let mut rhs: Vec<f64> = (0..m)
                    .map(|j| q_col(j).iter().map(|&(r, q)| q * points_mm[r][c]).sum())
                    .collect();
                band.solve(&mut rhs);
                for j in 0..m {
                    second_mm[j + 1][c] = rhs[j];
                }
                if lambda > 0.0 {
                    // a = v − λ W⁻¹ Q γ.
                    for (j, &g) in rhs.iter().enumerate() {
                        for (r, q) in q_col(j) {
                            values_mm[r][c] -= lambda * q * g / weights[r];
                        }
                    }
                }
            }
        }
        Ok(Self {
            knots: knots.to_vec(),
            values_mm,
            second_mm,
        })
    }

    /// The knots `u_b`.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The fitted values `f(u_b)` at the knots (mm).
    pub fn values_mm(&self) -> &[[f64; 3]] {
        &self.values_mm
    }

    /// The parameter range `[u_0, u_B]` (`[0, 1]` for a chord-length fit).
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[0], self.knots[self.knots.len() - 1])
    }

    /// The segment containing `u` (clamped to the domain) and the offset `t = u − u_i`.
    fn locate(&self, u: f64) -> (usize, f64) {
        let (lo, hi) = self.domain();
        let u = if u.is_nan() { lo } else { u.clamp(lo, hi) };
        let segments = self.knots.len() - 1;
        let i = self.knots[1..segments]
            .partition_point(|&k| k <= u)
            .min(segments - 1);
        (i, u - self.knots[i])
    }

    /// Per coordinate: `(a_i, b_i, c_i / 2, d_i)` of the cubic on segment `i`, so that
    /// `f = a + b t + (c/2) t² + d t³`.
    fn coefficients(&self, i: usize, c: usize) -> [f64; 4] {
        let h = self.knots[i + 1] - self.knots[i];
        let (a0, a1) = (self.values_mm[i][c], self.values_mm[i + 1][c]);
        let (g0, g1) = (self.second_mm[i][c], self.second_mm[i + 1][c]);
        let b = (a1 - a0) / h - h * (2.0 * g0 + g1) / 6.0;
        let d = (g1 - g0) / (6.0 * h);
        [a0, b, g0 / 2.0, d]
    }

    /// `f(u)` (mm); `u` is clamped to the domain.
    pub fn eval(&self, u: f64) -> [f64; 3] {
        let (i, t) = self.locate(u);
        std::array::from_fn(|c| {
            let [a, b, c2, d] = self.coefficients(i, c);
            a + t * (b + t * (c2 + t * d))
        })
    }

    /// `f'(u)` (mm per unit of u); `u` is clamped to the domain.
    pub fn derivative(&self, u: f64) -> [f64; 3] {
        let (i, t) = self.locate(u);
        std::array::from_fn(|c| {
            let [_, b, c2, d] = self.coefficients(i, c);
            b + t * (2.0 * c2 + 3.0 * t * d)
        })
    }

    /// `f''(u)` (mm per unit of u²); `u` is clamped to the domain.
    pub fn second_derivative(&self, u: f64) -> [f64; 3] {
        let (i, t) = self.locate(u);
        std::array::from_fn(|c| {
            let [_, _, c2, d] = self.coefficients(i, c);
            2.0 * c2 + 6.0 * t * d
        })
    }

    /// The roughness `∫ ‖f''(u)‖² du` over the domain (exact: `f''` is piecewise linear).
    pub fn roughness(&self) -> f64 {
        let mut sum = 0.0;
        for i in 0..self.knots.len() - 1 {
            let h = self.knots[i + 1] - self.knots[i];
            for c in 0..3 {
                let (g0, g1) = (self.second_mm[i][c], self.second_mm[i + 1][c]);
                sum += h / 3.0 * (g0 * g0 + g0 * g1 + g1 * g1);
            }
        }
        sum
    }

    /// The value of eq. (17) for this spline: `μ Σ ω_b ‖f(u_b) − v_b‖² + (1 − μ) ∫ ‖f''‖²`.
    pub fn functional(&self, points_mm: &[[f64; 3]], weights: &[f64], mu: f64) -> f64 {
        let fit: f64 = self
            .values_mm
            .iter()
            .zip(points_mm)
            .zip(weights)
            .map(|((f, v), w)| w * distance(f, v).powi(2))
            .sum();
        mu * fit + (1.0 - mu) * self.roughness()
    }

    /// `(u, f(u))` at `segments + 1` parameter values equally spaced over the domain.
    pub fn sample_uniform(&self, segments: usize) -> Vec<(f64, [f64; 3])> {
        let segments = segments.max(1);
        let (lo, hi) = self.domain();
        (0..=segments)
            .map(|k| {
                let u = if k == segments {
                    hi
                } else {
                    lo + (hi - lo) * k as f64 / segments as f64
                };
                (u, self.eval(u))
            })
            .collect()
    }

    /// Dense samples `(u, f(u))` from `u_0` to `u_B`, equally spaced in u, with successive points
    /// at most `max_spacing_mm` apart (Euclidean). The count is doubled until that holds.
    pub fn sample_dense(&self, max_spacing_mm: f64) -> Vec<(f64, [f64; 3])> {
        let spacing = if max_spacing_mm.is_finite() && max_spacing_mm > 0.0 {
            max_spacing_mm
        } else {
            0.25
        };
        let estimate = polyline_length(&self.sample_uniform(64));
        // Cap the work: 2^22 samples is far beyond any path of this toolchain.
        let mut segments = ((estimate / spacing).ceil() as usize).clamp(1, 1 << 22);
        loop {
            let samples = self.sample_uniform(segments);
            let worst = samples
                .windows(2)
                .map(|w| distance(&w[0].1, &w[1].1))
                .fold(0.0, f64::max);
            if worst <= spacing || segments >= 1 << 22 {
                return samples;
            }
            segments *= 2;
        }
    }

    /// The length of the curve (mm), from a dense polyline (spacing ≤ 0.01 mm).
    pub fn length_mm(&self) -> f64 {
        polyline_length(&self.sample_dense(0.01))
    }
}

/// Euclidean distance.
pub(crate) fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn polyline_length(samples: &[(f64, [f64; 3])]) -> f64 {
    samples.windows(2).map(|w| distance(&w[0].1, &w[1].1)).sum()
}

/// A symmetric positive-definite band matrix (upper band stored), factored in place by a
/// banded Cholesky `A = Uᵀ U`.
struct Band {
    n: usize,
    p: usize,
    /// `upper[i][k]` = `A[i][i + k]`, `k = 0..=p`; after `factor`, `U[i][i + k]`.
    upper: Vec<Vec<f64>>,
}

impl Band {
    fn new(n: usize, p: usize) -> Self {
        Self {
            n,
            p,
            upper: vec![vec![0.0; p + 1]; n],
        }
    }

    /// `A[i][j] += x` for `i ≤ j ≤ i + p`.
    fn add(&mut self, i: usize, j: usize, x: f64) {
        self.upper[i][j - i] += x;
    }

    /// Banded Cholesky `A = Uᵀ U`.
    fn factor(&mut self) -> Result<()> {
        for i in 0..self.n {
            // Diagonal.
            let mut d = self.upper[i][0];
            for k in i.saturating_sub(self.p)..i {
                let u = self.upper[k][i - k];
                d -= u * u;
            }
            if !(d > 0.0 && d.is_finite()) {
                return Err(ReplayError::Paths(
                    "smoothing spline: the system is not positive definite".into(),
                ));
            }
            let d = d.sqrt();
            self.upper[i][0] = d;
            // Row i of U to the right of the diagonal.
            for j in i + 1..(i + self.p + 1).min(self.n) {
                let mut s = self.upper[i][j - i];
                for k in j.saturating_sub(self.p)..i {
                    s -= self.upper[k][i - k] * self.upper[k][j - k];
                }
                self.upper[i][j - i] = s / d;
            }
        }
        Ok(())
    }

    /// Solve `Uᵀ U x = b` in place.
    fn solve(&self, b: &mut [f64]) {
        for i in 0..self.n {
            let mut s = b[i];
            for k in i.saturating_sub(self.p)..i {
                s -= self.upper[k][i - k] * b[k];
            }
            b[i] = s / self.upper[i][0];
        }
        for i in (0..self.n).rev() {
            let mut s = b[i];
            for j in i + 1..(i + self.p + 1).min(self.n) {
                s -= self.upper[i][j - i] * b[j];
            }
            b[i] = s / self.upper[i][0];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ctr_rng::Rng;

    fn random_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
        let mut rng = Rng::new(seed, 0);
        let mut z = 0.0;
        (0..n)
            .map(|_| {
                z += rng.range(5.0, 40.0);
                [rng.range(-20.0, 20.0), rng.range(-20.0, 20.0), z]
            })
            .collect()
    }

    fn close(a: &[f64; 3], b: &[f64; 3], tol: f64) -> bool {
        distance(a, b) <= tol
    }

    #[test]
    fn chord_length_knots_are_normalised() {
        let p = [[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [3.0, 4.0, 15.0]];
        let u = chord_length_knots(&p).unwrap();
        assert_eq!(u.len(), 3);
        assert!((u[1] - 0.25).abs() < 1e-15 && u[0] == 0.0 && u[2] == 1.0);
        assert!(chord_length_knots(&p[..1]).is_err());
        assert!(chord_length_knots(&[p[0], p[0]]).is_err());
    }

    #[test]
    fn mu_one_interpolates_and_is_c2() {
        for n in [2, 3, 4, 7] {
            let p = random_points(n, n as u64);
            let w: Vec<f64> = (0..n).map(|k| 0.5 + k as f64).collect();
            let s = SmoothingSpline::fit(&p, &w, 1.0).unwrap();
            for (u, v) in s.knots().iter().zip(&p) {
                assert!(close(&s.eval(*u), v, 1e-10), "n {n}");
            }
            // Natural ends, continuous first and second derivatives at interior knots.
            assert!(close(&s.second_derivative(0.0), &[0.0; 3], 1e-9));
            assert!(close(&s.second_derivative(1.0), &[0.0; 3], 1e-9));
            for &u in &s.knots()[1..n - 1] {
                let e = 1e-9;
                assert!(close(&s.derivative(u - e), &s.derivative(u + e), 1e-5));
                assert!(close(
                    &s.second_derivative(u - e),
                    &s.second_derivative(u + e),
                    1e-4
                ));
                assert!(close(&s.eval(u - e), &s.eval(u + e), 1e-6));
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let p = random_points(5, 11);
        let s = SmoothingSpline::fit(&p, &[1.0, 0.2, 3.0, 0.5, 1.0], 0.9).unwrap();
        let e = 1e-6;
        for u in [0.1, 0.33, 0.5, 0.77, 0.95] {
            let (a, b) = (s.eval(u - e), s.eval(u + e));
            let fd: [f64; 3] = std::array::from_fn(|c| (b[c] - a[c]) / (2.0 * e));
            assert!(close(&s.derivative(u), &fd, 1e-4));
            let (a, b) = (s.derivative(u - e), s.derivative(u + e));
            let fd: [f64; 3] = std::array::from_fn(|c| (b[c] - a[c]) / (2.0 * e));
            assert!(close(&s.second_derivative(u), &fd, 1e-3));
        }
    }

    #[test]
    fn straight_line_is_reproduced_for_any_mu() {
        let p: Vec<[f64; 3]> = [0.0, 1.0, 3.5, 4.0, 9.0]
            .iter()
            .map(|t| [1.0 + 2.0 * t, -3.0 + 0.5 * t, 10.0 + 7.0 * t])
            .collect();
        let w = [1.0, 10.0, 0.1, 2.0, 0.3];
        for mu in [1.0, 0.9994, 0.5, 0.01, 1e-6] {
            let s = SmoothingSpline::fit(&p, &w, mu).unwrap();
            for (u, v) in s.knots().iter().zip(&p) {
                assert!(close(&s.eval(*u), v, 1e-9), "mu {mu}");
            }
            assert!(s.roughness() < 1e-12);
        }
    }

    /// Eq. (17) as a function of the knot values alone: the natural interpolating spline
    /// through `values` minimises the roughness among curves through them.
    fn functional_of_values(
        knots: &[f64],
        values: &[[f64; 3]],
        points: &[[f64; 3]],
        w: &[f64],
        mu: f64,
    ) -> f64 {
        let interp = SmoothingSpline::fit_with_knots(knots, values, w, 1.0).unwrap();
        interp.functional(points, w, mu)
    }

    #[test]
    fn the_fit_minimises_the_functional() {
        let p = random_points(6, 3);
        let w = [2.0, 0.05, 0.3, 1.0, 0.1, 0.7];
        for mu in [0.2, 0.9, 1.0 / (6e-4 + 1.0)] {
            let s = SmoothingSpline::fit(&p, &w, mu).unwrap();
            let knots = s.knots().to_vec();
            let best = s.functional(&p, &w, mu);
            assert!(
                (best - functional_of_values(&knots, s.values_mm(), &p, &w, mu)).abs()
                    < 1e-9 * best.max(1.0)
            );
            let mut rng = Rng::new(77, 0);
            for _ in 0..200 {
                let scale = rng.range(1e-3, 1.0);
                let perturbed: Vec<[f64; 3]> = s
                    .values_mm()
                    .iter()
                    .map(|v| std::array::from_fn(|c| v[c] + scale * rng.range(-1.0, 1.0)))
                    .collect();
                let other = functional_of_values(&knots, &perturbed, &p, &w, mu);
                assert!(other >= best - 1e-9 * best, "mu {mu}: {other} < {best}");
            }
        }
    }

    #[test]
    fn the_fit_matches_a_dense_solve_of_the_normal_equations() {
        // (W + λ K) a = W v with K = Q R⁻¹ Qᵀ, assembled densely with nalgebra.
        use nalgebra::{DMatrix, DVector};
        let p = random_points(5, 21);
        let w = [0.5, 2.0, 0.1, 1.0, 0.04];
        let mu = 0.7;
        let s = SmoothingSpline::fit(&p, &w, mu).unwrap();
        let u = s.knots();
        let n = p.len();
        let h: Vec<f64> = u.windows(2).map(|x| x[1] - x[0]).collect();
        let mut q = DMatrix::zeros(n, n - 2);
        let mut r = DMatrix::zeros(n - 2, n - 2);
        for j in 0..n - 2 {
            let i = j + 1;
            q[(i - 1, j)] = 1.0 / h[i - 1];
            q[(i, j)] = -1.0 / h[i - 1] - 1.0 / h[i];
            q[(i + 1, j)] = 1.0 / h[i];
            r[(j, j)] = (h[i - 1] + h[i]) / 3.0;
            if j + 1 < n - 2 {
                r[(j, j + 1)] = h[i] / 6.0;
                r[(j + 1, j)] = h[i] / 6.0;
            }
        }
        let k = &q * r.try_inverse().unwrap() * q.transpose();
        let lambda = (1.0 - mu) / mu;
        let wm = DMatrix::from_diagonal(&DVector::from_column_slice(&w));
        let a = &wm + k * lambda;
        for c in 0..3 {
            let v = DVector::from_iterator(n, p.iter().map(|x| x[c]));
            let fitted = a.clone().lu().solve(&(&wm * v)).unwrap();
            for b in 0..n {
                assert!((fitted[b] - s.values_mm()[b][c]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn weights_pull_the_curve_towards_heavy_points() {
        let p = [
            [0.0, 0.0, 0.0],
            [10.0, 0.0, 10.0],
            [0.0, 0.0, 20.0],
            [-5.0, 0.0, 30.0],
        ];
        let mu = 0.5;
        let light = SmoothingSpline::fit(&p, &[1.0, 0.01, 1.0, 1.0], mu).unwrap();
        let heavy = SmoothingSpline::fit(&p, &[1.0, 100.0, 1.0, 1.0], mu).unwrap();
        let miss = |s: &SmoothingSpline| distance(&s.values_mm()[1], &p[1]);
        assert!(
            miss(&heavy) < 0.1 * miss(&light),
            "{} {}",
            miss(&heavy),
            miss(&light)
        );
        // Smaller mu smooths more.
        let smoother = SmoothingSpline::fit(&p, &[1.0; 4], 0.1).unwrap();
        let rougher = SmoothingSpline::fit(&p, &[1.0; 4], 0.9).unwrap();
        assert!(smoother.roughness() < rougher.roughness());
    }

    #[test]
    fn dense_samples_respect_the_spacing() {
        let p = random_points(4, 5);
        let s = SmoothingSpline::fit(&p, &[1.0; 4], 1.0).unwrap();
        let d = s.sample_dense(0.25);
        assert_eq!(d[0].0, 0.0);
        assert_eq!(d[d.len() - 1].0, 1.0);
        assert!(d.windows(2).all(|w| distance(&w[0].1, &w[1].1) <= 0.25));
        let len = s.length_mm();
        let chord: f64 = p.windows(2).map(|w| distance(&w[0], &w[1])).sum();
        assert!(len >= chord - 1e-9 && len < 1.5 * chord);
    }

    #[test]
    fn bad_input_is_refused() {
        let p = random_points(3, 1);
        assert!(SmoothingSpline::fit(&p, &[1.0, 0.0, 1.0], 0.5).is_err());
        assert!(SmoothingSpline::fit(&p, &[1.0, 1.0], 0.5).is_err());
        assert!(SmoothingSpline::fit(&p, &[1.0; 3], 0.0).is_err());
        assert!(SmoothingSpline::fit(&p, &[1.0; 3], 1.5).is_err());
        assert!(SmoothingSpline::fit_with_knots(&[0.0, 0.5, 0.5], &p, &[1.0; 3], 0.5).is_err());
    }
}
