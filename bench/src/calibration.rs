//! Choosing the calibration points: tips of joint configurations near `q_init` (so they are
//! reachable), picked spread out by farthest-point sampling among random candidates inside
//! the joint limits, then ordered by azimuth about the z axis so that the tip travels around
//! them rather than across.

use ctr_robot::{JointLimits, Model};
use nalgebra::{Matrix3, Vector3};

use crate::error::{BenchError, Result};
use crate::scenario::CalibrationConfig;
use ctr_rng::Rng;

/// Candidate configurations drawn.
const CANDIDATES: usize = 400;

/// `count` calibration points (robot frame, mm) for a robot starting at `q_init`.
///
/// # Errors
///
/// [`BenchError::BadScenario`] (field `calibration`) if too few candidate configurations
/// are inside the joint limits or the points come out (nearly) coplanar; the model's error if
/// it fails.
pub fn calibration_points(
    model: &Model,
    limits: &JointLimits,
    q_init: &[f64],
    config: &CalibrationConfig,
    seed: u64,
    origin: &str,
) -> Result<Vec<Vector3<f64>>> {
    let n = model.n_tubes();
    let count = config.points as usize;
    let mut rng = Rng::new(seed, 0xCA1B);
    let mut candidates: Vec<Vector3<f64>> = Vec::with_capacity(CANDIDATES);
    let mut attempts = 0;
    while candidates.len() < CANDIDATES && attempts < 20 * CANDIDATES {
        attempts += 1;
        let mut q = q_init.to_vec();
        // Extend or retract the two innermost tubes (tube 1 more), turn the whole robot and
        // the tubes against each other.
        for (i, weight) in [(0usize, 1.0), (1, 0.6)] {
            if i < n {
                q[i] += weight * rng.range(-config.retraction_mm, config.extension_mm);
            }
        }
        let common = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
        for i in 0..n {
            let relative = if i + 1 < n { rng.range(-0.8, 0.8) } else { 0.0 };
            q[n + i] += common + relative;
        }
        if limits.check(&q).is_err() {
            continue;
        }
        let shape = model.shape(&q, None, &[])?;
        if shape.converged() {
            candidates.push(shape.tip_mm);
        }
    }
    let fail = |reason: String| BenchError::BadScenario {
        origin: origin.to_owned(),
        field: "calibration".into(),
        reason,
    };
    if candidates.len() < count {
        return Err(fail(format!(
            "only {} of {attempts} candidate configurations near q_init are inside the joint \
             limits: too few for {count} points (change q_init, extension_mm, retraction_mm)",
            candidates.len()
        )));
    }
    let points = farthest_points(&candidates, count);
    let spread = smallest_spread_mm(&points);
    if spread < 1.0 {
        return Err(fail(format!(
            "the points are nearly coplanar (spread {spread:.2} mm normal to their best plane); \
             increase extension_mm or retraction_mm"
        )));
    }
    Ok(points)
}

/// Farthest-point sampling from the candidate farthest from the centroid, ordered by azimuth.
fn farthest_points(candidates: &[Vector3<f64>], count: usize) -> Vec<Vector3<f64>> {
    let centroid = candidates.iter().sum::<Vector3<f64>>() / candidates.len() as f64;
    let first = (0..candidates.len())
        .max_by(|&a, &b| {
            (candidates[a] - centroid)
                .norm()
                .total_cmp(&(candidates[b] - centroid).norm())
        })
        .unwrap_or(0);
    let mut chosen = vec![first];
    let mut nearest: Vec<f64> = candidates
        .iter()
        .map(|c| (c - candidates[first]).norm())
        .collect();
    while chosen.len() < count {
        let next = (0..candidates.len())
            .max_by(|&a, &b| nearest[a].total_cmp(&nearest[b]))
            .unwrap_or(0);
        chosen.push(next);
        for (d, c) in nearest.iter_mut().zip(candidates) {
            *d = d.min((c - candidates[next]).norm());
        }
    }
    let mut points: Vec<Vector3<f64>> = chosen.into_iter().map(|k| candidates[k]).collect();
    points.sort_by(|a, b| a.y.atan2(a.x).total_cmp(&b.y.atan2(b.x)));
    points
}

/// The RMS distance of the points from their best-fit plane (mm).
pub fn smallest_spread_mm(points: &[Vector3<f64>]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    let centroid = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let scatter: Matrix3<f64> = points
        .iter()
        .map(|p| (p - centroid) * (p - centroid).transpose())
        .sum();
    let eigen = scatter.symmetric_eigenvalues();
    (eigen.min().max(0.0) / points.len() as f64).sqrt()
}
