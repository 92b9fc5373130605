//! Scalars the kinematics integrator is generic over: `f64`, and forward-mode dual numbers
//! `Dual<D>` carrying `D` directional derivatives.
//!
//! Running the same discrete integrator on dual numbers differentiates the discrete forward map
//! exactly, including the motion of break points (tube ends, starts of curved parts) and of the
//! step sizes with the joint values, so Jacobians agree with finite differences of the same code.

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// The arithmetic the integrator needs.
pub trait Scalar:
    Copy
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign<f64>
{
    /// A constant (all derivatives zero).
    fn cst(x: f64) -> Self;
    /// The value (real part).
    fn re(self) -> f64;
    /// Sine and cosine.
    fn sin_cos(self) -> (Self, Self);
    /// Square root (for positive arguments).
    fn sqrt(self) -> Self;
}

impl Scalar for f64 {
    #[inline(always)]
    fn cst(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// A dual number `v + Σ_k d[k] ε_k` with `D` independent infinitesimal directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const D: usize> {
    /// The value.
    pub v: f64,
    /// The derivative along each direction.
    pub d: [f64; D],
}

impl<const D: usize> Dual<D> {
    /// The seed `x + ε_k`: value `x` with derivative 1 along direction `k`.
    #[inline]
    pub fn seed(x: f64, k: usize) -> Self {
        let mut d = [0.0; D];
        d[k] = 1.0;
        Self { v: x, d }
    }

    /// A value with the given derivatives.
    #[inline]
    pub fn new(v: f64, d: [f64; D]) -> Self {
        Self { v, d }
    }

    /// Apply a scalar function with value `f` and derivative `df` at `self.v` (chain rule).
    #[inline(always)]
    fn chain(self, f: f64, df: f64) -> Self {
        let mut d = self.d;
        for x in &mut d {
            *x *= df;
        }
        Self { v: f, d }
    }
}

impl<const D: usize> Add for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        for k in 0..D {
            self.d[k] += o.d[k];
        }
        self
    }
}

impl<const D: usize> Sub for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: Self) -> Self {
        self.v -= o.v;
        for k in 0..D {
            self.d[k] -= o.d[k];
        }
        self
    }
}

impl<const D: usize> Mul for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut d = [0.0; D];
        for k in 0..D {
            d[k] = self.d[k] * o.v + self.v * o.d[k];
        }
        Self { v: self.v * o.v, d }
    }
}

impl<const D: usize> Div for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.v;
        let v = self.v * inv;
        let mut d = [0.0; D];
        for k in 0..D {
            d[k] = (self.d[k] - v * o.d[k]) * inv;
        }
        Self { v, d }
    }
}

impl<const D: usize> Neg for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn neg(mut self) -> Self {
        self.v = -self.v;
        for x in &mut self.d {
            *x = -*x;
        }
        self
    }
}

impl<const D: usize> Add<f64> for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: f64) -> Self {
        self.v += o;
        self
    }
}

impl<const D: usize> Sub<f64> for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: f64) -> Self {
        self.v -= o;
        self
    }
}

impl<const D: usize> Mul<f64> for Dual<D> {
    type Output = Self;
    #[inline(always)]
    fn mul(mut self, o: f64) -> Self {
        self *= o;
        self
    }
}

impl<const D: usize> AddAssign for Dual<D> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<const D: usize> SubAssign for Dual<D> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl<const D: usize> MulAssign<f64> for Dual<D> {
    #[inline(always)]
    fn mul_assign(&mut self, o: f64) {
        self.v *= o;
        for x in &mut self.d {
            *x *= o;
        }
    }
}

impl<const D: usize> Scalar for Dual<D> {
    #[inline(always)]
    fn cst(x: f64) -> Self {
        Self { v: x, d: [0.0; D] }
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self.v
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        self.chain(r, 0.5 / r)
    }
}

impl<const D: usize> From<f64> for Dual<D> {
    fn from(x: f64) -> Self {
        Self::cst(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_rules_match_calculus() {
        let x = Dual::<2>::seed(0.7, 0);
        let y = Dual::<2>::seed(1.3, 1);
        let f = (x * y + x.sin_cos().0) / y - x.sqrt() * 2.0 + 1.0;
        let v = (0.7 * 1.3 + 0.7f64.sin()) / 1.3 - 2.0 * 0.7f64.sqrt() + 1.0;
        let dfdx = (1.3 + 0.7f64.cos()) / 1.3 - 1.0 / 0.7f64.sqrt();
        let dfdy = 0.7 / 1.3 - (0.7 * 1.3 + 0.7f64.sin()) / (1.3 * 1.3);
        assert!((f.v - v).abs() < 1e-15);
        assert!((f.d[0] - dfdx).abs() < 1e-14);
        assert!((f.d[1] - dfdy).abs() < 1e-14);
        let (s, c) = y.sin_cos();
        assert!((c.d[1] + 1.3f64.sin()).abs() < 1e-15);
        assert!((s.d[1] - 1.3f64.cos()).abs() < 1e-15);
        assert_eq!((x - x).d, [0.0, 0.0]);
        assert_eq!((-x).d, [-1.0, 0.0]);
    }
}
