//! Where the QP controller's m shape points sit along the backbone (Section IV-D): at least
//! one point at the end of each tube, then the midpoints of each tube's exposed section, then
//! regular intervals along them; or every point of a dense discretisation (`m = M`).

use serde::{Deserialize, Serialize};

use crate::error::{Result, RobotError};

/// The shape points' placement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShapePoints {
    /// `k` points per exposed tube section (`m = k n`): the section of tube `i` is
    /// `[l_{i+1}, l_i]` (`[0, l_n]` for the outermost); its points are at `j/k` of it,
    /// `j = 1..k`. `k = 1` is the three tube ends (the default), `k = 2` adds the midpoints.
    PerSection(usize),
    /// Every `spacing_mm` along `[0, l_1]`, ending at the tip (`m = M`).
    Dense {
        /// Largest spacing (mm); the points are equally spaced, the base excluded.
        spacing_mm: f64,
    },
}

impl Default for ShapePoints {
    fn default() -> Self {
        ShapePoints::PerSection(1)
    }
}

impl ShapePoints {
    /// The placement for `m` points of an `n`-tube robot (`m` a multiple of `n`).
    pub fn for_count(m: usize, n: usize) -> Result<Self> {
        if m == 0 || n == 0 || m % n != 0 {
            return Err(RobotError::BadRequest(format!(
                "m = {m} shape points: must be a positive multiple of the {n} tubes"
            )));
        }
        Ok(ShapePoints::PerSection(m / n))
    }

    /// Check the placement.
    pub fn validate(&self) -> Result<()> {
        match *self {
            ShapePoints::PerSection(0) => Err(RobotError::BadSetting {
                setting: "qp.shape_points".into(),
                reason: "the per-section count must be at least 1".into(),
            }),
            ShapePoints::Dense { spacing_mm } if !(spacing_mm.is_finite() && spacing_mm > 0.0) => {
                Err(RobotError::BadSetting {
                    setting: "qp.shape_points.spacing_mm".into(),
                    reason: format!("{spacing_mm} must be positive"),
                })
            }
            _ => Ok(()),
        }
    }

    /// The arclengths (mm) for deployed lengths `l = [l_1..l_n]`, ascending.
    pub fn arclengths_mm(&self, l: &[f64]) -> Vec<f64> {
        let n = l.len();
        match *self {
            ShapePoints::PerSection(k) => {
                let mut s = Vec::with_capacity(k * n);
                // Outermost section first so the result ascends.
                for i in (0..n).rev() {
                    let start = if i + 1 < n { l[i + 1] } else { 0.0 };
                    for j in 1..=k {
                        s.push(start + (l[i] - start) * j as f64 / k as f64);
                    }
                }
                s
            }
            ShapePoints::Dense { spacing_mm } => {
                dense_arclengths(l.first().copied().unwrap_or(0.0), spacing_mm)
            }
        }
    }
}

/// `N = ceil(l1 / spacing)` equally spaced arclengths `l1 j / N`, `j = 1..N` (the base, where
/// every shape agrees, excluded; the tip included): the controller's dense shape points.
pub fn dense_arclengths(l1_mm: f64, spacing_mm: f64) -> Vec<f64> {
    if l1_mm.is_nan() || l1_mm <= 0.0 {
        return Vec::new();
    }
    let count = (l1_mm / spacing_mm).ceil().max(1.0) as usize;
    (1..=count)
        .map(|j| l1_mm * j as f64 / count as f64)
        .collect()
}

/// The evaluation metric's arclengths (conventions.md, "the backbone sampled every 1 mm from
/// the base"): the base `s = 0` and then [`dense_arclengths`], `l1 j / N` for `j = 0..N`;
/// empty when `l1` is not positive.
pub fn evaluation_arclengths(l1_mm: f64, spacing_mm: f64) -> Vec<f64> {
    let dense = dense_arclengths(l1_mm, spacing_mm);
    if dense.is_empty() {
        return dense;
    }
    std::iter::once(0.0).chain(dense).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placements() {
        let l = [45.0, 35.0, 25.0];
        assert_eq!(
            ShapePoints::default().arclengths_mm(&l),
            vec![25.0, 35.0, 45.0]
        );
        assert_eq!(
            ShapePoints::for_count(6, 3).unwrap().arclengths_mm(&l),
            vec![12.5, 25.0, 30.0, 35.0, 40.0, 45.0]
        );
        assert_eq!(
            ShapePoints::for_count(9, 3)
                .unwrap()
                .arclengths_mm(&l)
                .len(),
            9
        );
        assert!(ShapePoints::for_count(4, 3).is_err());
        let eval = evaluation_arclengths(10.5, 1.0);
        assert_eq!(eval.len(), 12);
        assert_eq!((eval[0], eval[11]), (0.0, 10.5));
        assert!(
            eval.windows(2)
                .all(|w| w[1] - w[0] <= 1.0 + 1e-12 && w[1] > w[0])
        );
        assert!(evaluation_arclengths(0.0, 1.0).is_empty());
        let dense = ShapePoints::Dense { spacing_mm: 1.0 }.arclengths_mm(&[10.5, 5.0, 2.0]);
        assert_eq!(dense.len(), 11);
        assert_eq!(*dense.last().unwrap(), 10.5);
        assert!(dense.windows(2).all(|w| w[1] - w[0] <= 1.0 + 1e-12));
    }
}
