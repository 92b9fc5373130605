//! Camera calibration: a camera's 3x4 projection from the robot frame (metres) to pixels
//! ([`Projection`]: its normalisation and base hint; the pinhole projection itself is
//! [`ctr_formats::projection::project_m`]), estimated from point–pixel correspondences
//! ([`estimate_projection`]): Hartley-normalized DLT, then Levenberg–Marquardt on the 11
//! degrees of freedom (the 12 entries on the unit sphere, steps in its tangent space)
//! minimizing the reprojection error.
//! Degenerate sets (too few points, coplanar, no unique solution) are refused with the
//! figures that show why. `session.rs` pairs a session's EM tip positions with segmented tips.

mod lm;
pub mod session;

use ctr_formats::projection::project_m;
use nalgebra::{DMatrix, Matrix3, Matrix3x4, Matrix4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::error::{AnalyzeError, Result};
use crate::segment::BaseHint;

/// A 3x4 projection: `[u v w]^T = P [x y z 1]^T` with `(x, y, z)` in the robot frame (m) and
/// the pixel `(u / w, v / w)` (x right, y down, pixel centres at integers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// The matrix.
    pub matrix: Matrix3x4<f64>,
}

impl Projection {
    /// From 12 row-major values (as `ctr_msgs/CameraCalibration.projection`).
    pub fn from_row_major(values: &[f64; 12]) -> Self {
        Self {
            matrix: Matrix3x4::from_row_slice(values),
        }
    }

    /// The 12 row-major values.
    pub fn to_row_major(&self) -> [f64; 12] {
        let mut out = [0.0; 12];
        for r in 0..3 {
            for c in 0..4 {
                out[4 * r + c] = self.matrix[(r, c)];
            }
        }
        out
    }

    /// The same projection scaled so that the left 3x3 block's last row is a unit vector and
    /// its determinant positive (then `w` is the depth along the optical axis).
    pub fn normalized(&self) -> Self {
        let m: Matrix3<f64> = self.matrix.fixed_view::<3, 3>(0, 0).into_owned();
        let n = m.row(2).norm();
        let sign = if m.determinant() < 0.0 { -1.0 } else { 1.0 };
        if n == 0.0 {
            return *self;
        }
        Self {
            matrix: self.matrix * (sign / n),
        }
    }

    /// The pixel of a point (m), or `None` if it is behind the camera: the one pinhole
    /// projection, [`ctr_formats::projection::project_m`] (cut off at `w <=`
    /// [`ctr_formats::projection::MIN_DEPTH`]), which the bench renders through too.
    pub fn project(&self, p_m: [f64; 3]) -> Option<[f64; 2]> {
        project_m(&self.to_row_major(), p_m)
    }

    /// The base hint this calibration gives: the insertion point (the robot frame's origin)
    /// and the image direction of the base tangent (+z).
    pub fn base_hint(&self) -> BaseHint {
        match (self.project([0.0; 3]), self.project([0.0, 0.0, 1e-3])) {
            (Some(b), Some(a)) => BaseHint::Pixel {
                x: b[0],
                y: b[1],
                direction: Some([a[0] - b[0], a[1] - b[1]]),
            },
            (Some(b), None) => BaseHint::Pixel {
                x: b[0],
                y: b[1],
                direction: None,
            },
            _ => BaseHint::Border,
        }
    }
}

/// A robot-frame point (m) and the pixel it was seen at.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Correspondence {
    /// The point in the robot frame (m).
    pub point_m: [f64; 3],
    /// Its pixel.
    pub pixel: [f64; 2],
}

/// Settings of [`estimate_projection`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrationSettings {
    /// Fewest correspondences accepted. Default 6 (the DLT's minimum); at least 6.
    pub min_points: usize,
    /// The points' spread normal to their best plane, over their spread along their widest
    /// direction (smallest over largest singular value of the centred points), below which
    /// they count as coplanar. Default 0.01.
    pub min_non_planarity: f64,
    /// Most Levenberg–Marquardt iterations. Default 100.
    pub max_iterations: usize,
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        Self {
            min_points: 6,
            min_non_planarity: 0.01,
            max_iterations: 100,
        }
    }
}

impl CalibrationSettings {
    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`AnalyzeError::BadSetting`] naming the bad setting.
    pub fn validate(&self) -> Result<()> {
        if self.min_points < 6 {
            return Err(AnalyzeError::bad_setting(
                "min_points",
                "must be at least 6",
            ));
        }
        if !(self.min_non_planarity.is_finite() && (0.0..1.0).contains(&self.min_non_planarity)) {
            return Err(AnalyzeError::bad_setting(
                "min_non_planarity",
                "must be in [0, 1)",
            ));
        }
        Ok(())
    }
}

/// An estimated projection and how well it fits.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationEstimate {
    /// The projection ([`Projection::normalized`]).
    pub projection: Projection,
    /// Reprojection RMS over the correspondences (px).
    pub rms_px: f64,
    /// Largest reprojection error (px).
    pub max_px: f64,
    /// Reprojection error of each correspondence (px).
    pub residuals_px: Vec<f64>,
    /// Reprojection RMS of the DLT alone, before refinement (px).
    pub dlt_rms_px: f64,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: usize,
    /// Whether the refinement converged (relative cost change below 1e-12) within the
    /// iteration limit.
    pub converged: bool,
}

/// The reprojection error (px) of each correspondence under `p` (infinite behind the camera).
pub fn reprojection_errors(p: &Projection, points: &[Correspondence]) -> Vec<f64> {
    points
        .iter()
        .map(|c| {
            p.project(c.point_m).map_or(f64::INFINITY, |q| {
                (q[0] - c.pixel[0]).hypot(q[1] - c.pixel[1])
            })
        })
        .collect()
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn degenerate(reason: String) -> AnalyzeError {
    AnalyzeError::DegenerateCalibration {
        camera: None,
        reason,
    }
}

/// Estimates a projection from at least [`CalibrationSettings::min_points`] non-coplanar
/// correspondences.
///
/// # Errors
///
/// [`AnalyzeError::DegenerateCalibration`] for too few points, values that are not finite,
/// (nearly) coplanar points or a DLT without a unique solution;
/// [`AnalyzeError::BadSetting`] for invalid settings.
pub fn estimate_projection(
    points: &[Correspondence],
    settings: &CalibrationSettings,
) -> Result<CalibrationEstimate> {
    settings.validate()?;
    let n = points.len();
    if n < settings.min_points {
        return Err(degenerate(format!(
            "{n} point{} given, at least {} needed",
            if n == 1 { "" } else { "s" },
            settings.min_points
        )));
    }
    if points
        .iter()
        .any(|c| c.point_m.iter().chain(&c.pixel).any(|v| !v.is_finite()))
    {
        return Err(degenerate("a point or pixel is not finite".into()));
    }
    let (t3, t2) = normalizing_transforms(points, settings.min_non_planarity)?;
    let pts3: Vec<Vector3<f64>> = points
        .iter()
        .map(|c| {
            let h = t3 * Vector4::new(c.point_m[0], c.point_m[1], c.point_m[2], 1.0);
            Vector3::new(h.x, h.y, h.z)
        })
        .collect();
    let pts2: Vec<[f64; 2]> = points
        .iter()
        .map(|c| {
            let h = t2 * Vector3::new(c.pixel[0], c.pixel[1], 1.0);
            [h.x, h.y]
        })
        .collect();
    let p_norm = dlt(&pts3, &pts2)?;
    let denormalize = |p: &Matrix3x4<f64>| -> Projection {
        let t2_inv = t2.try_inverse().unwrap_or_else(Matrix3::identity);
        Projection {
            matrix: t2_inv * p * t3,
        }
        .normalized()
    };
    let dlt_p = orient(denormalize(&p_norm), points);
    let dlt_rms_px = rms(&reprojection_errors(&dlt_p, points));
    let refined = lm::refine(&p_norm, &pts3, &pts2, settings.max_iterations);
    let projection = orient(denormalize(&refined.p), points);
    let residuals_px = reprojection_errors(&projection, points);
    // Keep the DLT if the refinement did not improve on it (it never should).
    let (projection, residuals_px) = if rms(&residuals_px) <= dlt_rms_px {
        (projection, residuals_px)
    } else {
        (dlt_p, reprojection_errors(&dlt_p, points))
    };
    Ok(CalibrationEstimate {
        projection,
        rms_px: rms(&residuals_px),
        max_px: residuals_px.iter().copied().fold(0.0, f64::max),
        residuals_px,
        dlt_rms_px,
        iterations: refined.iterations,
        converged: refined.converged,
    })
}

/// `P` or `-P`, whichever puts most points in front of the camera (those
/// [`Projection::project`] gives a pixel).
fn orient(p: Projection, points: &[Correspondence]) -> Projection {
    let in_front = points
        .iter()
        .filter(|c| p.project(c.point_m).is_some())
        .count();
    if 2 * in_front >= points.len() {
        p
    } else {
        Projection { matrix: -p.matrix }
    }
}

/// Hartley's normalizing similarities: points to centroid 0 and mean distance sqrt 3, pixels
/// to centroid 0 and mean distance sqrt 2. Refuses coplanar points.
fn normalizing_transforms(
    points: &[Correspondence],
    min_non_planarity: f64,
) -> Result<(Matrix4<f64>, Matrix3<f64>)> {
    let n = points.len() as f64;
    let c3 = points
        .iter()
        .map(|c| Vector3::from(c.point_m))
        .sum::<Vector3<f64>>()
        / n;
    let c2 = points.iter().fold([0.0, 0.0], |a, c| {
        [a[0] + c.pixel[0] / n, a[1] + c.pixel[1] / n]
    });
    let scatter: Matrix3<f64> = points
        .iter()
        .map(|c| {
            let d = Vector3::from(c.point_m) - c3;
            d * d.transpose()
        })
        .sum();
    let eig = scatter.symmetric_eigenvalues();
    let (lo, hi) = (eig.min().max(0.0).sqrt(), eig.max().max(0.0).sqrt());
    if hi <= 0.0 {
        return Err(degenerate("all points are the same".into()));
    }
    if lo / hi < min_non_planarity {
        return Err(degenerate(format!(
            "the points are (nearly) coplanar: their spread normal to their best plane is \
             {:.3} mm RMS against {:.3} mm along their widest direction (ratio {:.2e}, at \
             least {:.2e} needed); a projection needs points off a plane",
            1e3 * lo / n.sqrt(),
            1e3 * hi / n.sqrt(),
            lo / hi,
            min_non_planarity
        )));
    }
    let d3 = points
        .iter()
        .map(|c| (Vector3::from(c.point_m) - c3).norm())
        .sum::<f64>()
        / n;
    let d2 = points
        .iter()
        .map(|c| (c.pixel[0] - c2[0]).hypot(c.pixel[1] - c2[1]))
        .sum::<f64>()
        / n;
    if d2 <= 0.0 {
        return Err(degenerate("all pixels are the same".into()));
    }
    let s3 = 3f64.sqrt() / d3;
    let s2 = 2f64.sqrt() / d2;
    #[rustfmt::skip]
    let t3 = Matrix4::new(
        s3, 0.0, 0.0, -s3 * c3.x,
        0.0, s3, 0.0, -s3 * c3.y,
        0.0, 0.0, s3, -s3 * c3.z,
        0.0, 0.0, 0.0, 1.0,
    );
    #[rustfmt::skip]
    let t2 = Matrix3::new(
        s2, 0.0, -s2 * c2[0],
        0.0, s2, -s2 * c2[1],
        0.0, 0.0, 1.0,
    );
    Ok((t3, t2))
}

/// The DLT on normalized data: the right singular vector of the smallest singular value.
fn dlt(pts3: &[Vector3<f64>], pts2: &[[f64; 2]]) -> Result<Matrix3x4<f64>> {
    let n = pts3.len();
    let mut a = DMatrix::<f64>::zeros(2 * n, 12);
    for (k, (x, u)) in pts3.iter().zip(pts2).enumerate() {
        let xh = [x.x, x.y, x.z, 1.0];
        for j in 0..4 {
            a[(2 * k, j)] = xh[j];
            a[(2 * k, 8 + j)] = -u[0] * xh[j];
            a[(2 * k + 1, 4 + j)] = xh[j];
            a[(2 * k + 1, 8 + j)] = -u[1] * xh[j];
        }
    }
    let svd = a.svd(false, true);
    let v_t = svd
        .v_t
        .ok_or_else(|| degenerate("the DLT's singular value decomposition failed".into()))?;
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]));
    let (smallest, next) = (order[0], order[1]);
    let (s0, s1) = (svd.singular_values[smallest], svd.singular_values[next]);
    let largest = svd.singular_values.max();
    if s1 <= 1e-10 * largest {
        return Err(degenerate(format!(
            "the DLT has no unique solution (two singular values near zero: {s0:.2e}, \
             {s1:.2e}); the points and pixels are in a degenerate configuration"
        )));
    }
    let p: Vec<f64> = (0..12).map(|j| v_t[(smallest, j)]).collect();
    Ok(Matrix3x4::from_row_slice(&p))
}

#[cfg(test)]
mod tests;
