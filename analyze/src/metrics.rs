//! The 2D shape-error metrics of Section V-B, in pixels: the paper's error (the maximum
//! distance from the segmented centerline to the projected desired curve, point to segment),
//! and as secondary figures the symmetric Hausdorff distance (point to segment both ways) and
//! the discrete Fréchet distance between the two point sequences. (The reduction ratio
//! `r = (e_DLS - e_QP) / e_DLS x 100` between two such errors is [`ctr_robot::reduction_pct`],
//! shared with the replay study.)

use crate::curve::{Point, distance_to_polyline};

/// The pixel shape errors of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeErrors {
    /// Max over centerline points of the distance to the desired curve (px): the paper's error.
    pub max_px: f64,
    /// Mean of the same distances (px).
    pub mean_px: f64,
    /// Symmetric Hausdorff distance (px).
    pub hausdorff_px: f64,
    /// Discrete Fréchet distance between the vertex sequences (px).
    pub frechet_px: f64,
}

/// Largest distance from a point of `from` to the polyline `to` (infinite if `to` is empty,
/// 0 if `from` is).
pub fn directed_max_px(from: &[Point], to: &[Point]) -> f64 {
    from.iter()
        .map(|&p| distance_to_polyline(to, p))
        .fold(0.0, f64::max)
}

/// The symmetric Hausdorff distance between two polylines (point to segment both ways).
pub fn hausdorff_px(a: &[Point], b: &[Point]) -> f64 {
    directed_max_px(a, b).max(directed_max_px(b, a))
}

/// The discrete Fréchet distance between the vertex sequences `a` and `b` (Eiter & Mannila),
/// in O(|a| |b|) time and O(|b|) memory; infinite if either is empty.
pub fn discrete_frechet_px(a: &[Point], b: &[Point]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::INFINITY;
    }
    let d = |p: Point, q: Point| (p[0] - q[0]).hypot(p[1] - q[1]);
    let mut prev = vec![0.0_f64; b.len()];
    let mut row = vec![0.0_f64; b.len()];
    for (i, &p) in a.iter().enumerate() {
        for (j, &q) in b.iter().enumerate() {
            let here = d(p, q);
            row[j] = match (i, j) {
                (0, 0) => here,
                (0, _) => row[j - 1].max(here),
                (_, 0) => prev[0].max(here),
                _ => prev[j].min(prev[j - 1]).min(row[j - 1]).max(here),
            };
        }
        std::mem::swap(&mut prev, &mut row);
    }
    prev[b.len() - 1]
}

/// All the errors of a segmented `centerline` against the projected `desired` curve, both in
/// pixels and base first. None if either is empty.
pub fn shape_errors(centerline: &[Point], desired: &[Point]) -> Option<ShapeErrors> {
    if centerline.is_empty() || desired.is_empty() {
        return None;
    }
    let distances: Vec<f64> = centerline
        .iter()
        .map(|&p| distance_to_polyline(desired, p))
        .collect();
    let max_px = distances.iter().copied().fold(0.0, f64::max);
    let mean_px = distances.iter().sum::<f64>() / distances.len() as f64;
    Some(ShapeErrors {
        max_px,
        mean_px,
        hausdorff_px: hausdorff_px(centerline, desired),
        frechet_px: discrete_frechet_px(centerline, desired),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(y: f64, n: usize) -> Vec<Point> {
        (0..n).map(|i| [i as f64, y]).collect()
    }

    #[test]
    fn parallel_lines_are_their_offset_apart_in_every_metric() {
        let a = line(0.0, 11);
        let b = line(3.0, 11);
        let e = shape_errors(&a, &b).unwrap();
        assert!((e.max_px - 3.0).abs() < 1e-12);
        assert!((e.mean_px - 3.0).abs() < 1e-12);
        assert!((e.hausdorff_px - 3.0).abs() < 1e-12);
        assert!((e.frechet_px - 3.0).abs() < 1e-12);
    }

    #[test]
    fn the_error_is_point_to_segment_not_point_to_vertex() {
        // Desired: two vertices 10 px apart; the centerline point sits over the middle.
        let desired = [[0.0, 0.0], [10.0, 0.0]];
        let e = shape_errors(&[[5.0, 2.0]], &desired).unwrap();
        assert!((e.max_px - 2.0).abs() < 1e-12);
        // Fréchet works on vertices: from (5, 2) the far vertex is sqrt(29) away.
        assert!((e.frechet_px - 29f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn hausdorff_sees_a_desired_curve_longer_than_the_robot() {
        let robot = line(0.0, 6); // 0..5
        let desired = line(0.0, 11); // 0..10
        assert_eq!(directed_max_px(&robot, &desired), 0.0);
        assert!((hausdorff_px(&robot, &desired) - 5.0).abs() < 1e-12);
        assert!((discrete_frechet_px(&robot, &desired) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn frechet_respects_order_where_hausdorff_does_not() {
        let a = [[0.0, 0.0], [10.0, 0.0]];
        let reversed = [[10.0, 0.0], [0.0, 0.0]];
        assert_eq!(hausdorff_px(&a, &reversed), 0.0);
        assert!((discrete_frechet_px(&a, &reversed) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn empty_inputs_give_none_or_infinity() {
        assert!(shape_errors(&[], &line(0.0, 3)).is_none());
        assert!(shape_errors(&line(0.0, 3), &[]).is_none());
        assert_eq!(discrete_frechet_px(&[], &line(0.0, 3)), f64::INFINITY);
    }
}
