//! The desired shape `xi*_k` (conventions.md): the backbone at `q_init` followed by the
//! waypoints commanded so far, one polyline from the insertion point parametrised by arclength
//! from `s = 0`; past its end it continues along its last tangent.

use nalgebra::Vector3;

/// Spacing at which the initial backbone is sampled into the polyline (mm); the chord error
/// of the robot's curvatures (< 0.02 /mm) is then below 1e-6 mm.
pub const BACKBONE_SAMPLING_MM: f64 = 0.25;

/// A polyline parametrised by arclength.
#[derive(Clone, Debug, PartialEq)]
pub struct DesiredShape {
    points_mm: Vec<Vector3<f64>>,
    /// Arclength at each point (mm), starting at 0.
    s_mm: Vec<f64>,
}

impl DesiredShape {
    /// A desired shape that starts with the given backbone points (base first, `s = 0` at the
    /// first). Needs at least one point; an empty list starts at the origin.
    pub fn from_points(points_mm: &[Vector3<f64>]) -> Self {
        let mut shape = Self {
            points_mm: Vec::new(),
            s_mm: Vec::new(),
        };
        if points_mm.is_empty() {
            shape.points_mm.push(Vector3::zeros());
            shape.s_mm.push(0.0);
        }
        for p in points_mm {
            shape.push(*p);
        }
        shape
    }

    /// Append a point (a waypoint, or a smoothed command).
    pub fn push(&mut self, p_mm: Vector3<f64>) {
        let s = match (self.points_mm.last(), self.s_mm.last()) {
            (Some(last), Some(s)) => s + (p_mm - last).norm(),
            _ => 0.0,
        };
        self.points_mm.push(p_mm);
        self.s_mm.push(s);
    }

    /// Total arclength (mm).
    pub fn length_mm(&self) -> f64 {
        self.s_mm.last().copied().unwrap_or(0.0)
    }

    /// The points, base first.
    pub fn points_mm(&self) -> &[Vector3<f64>] {
        &self.points_mm
    }

    /// The point at arclength `s_mm`: on the polyline, or past its end along the last non-zero
    /// segment's direction; `s < 0` gives the first point.
    pub fn point_at(&self, s_mm: f64) -> Vector3<f64> {
        let n = self.points_mm.len();
        if n == 1 || s_mm <= 0.0 {
            return self.points_mm[0];
        }
        let total = self.length_mm();
        if s_mm >= total {
            // The last segment of non-zero length gives the tangent.
            let last = self.points_mm[n - 1];
            let dir = (1..n)
                .rev()
                .map(|k| last - self.points_mm[k - 1])
                .find(|d| d.norm() > 1e-12)
                .map_or(Vector3::zeros(), |d| d.normalize());
            return last + dir * (s_mm - total);
        }
        // First index with s_mm[k] > s_mm (exists since s_mm < total).
        let k = self.s_mm.partition_point(|&s| s <= s_mm).clamp(1, n - 1);
        let (s0, s1) = (self.s_mm[k - 1], self.s_mm[k]);
        let t = if s1 > s0 {
            (s_mm - s0) / (s1 - s0)
        } else {
            0.0
        };
        self.points_mm[k - 1] + (self.points_mm[k] - self.points_mm[k - 1]) * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arclength_interpolation_and_extension() {
        let mut d = DesiredShape::from_points(&[Vector3::zeros(), Vector3::new(0.0, 0.0, 10.0)]);
        d.push(Vector3::new(0.0, 3.0, 14.0)); // a 5 mm segment
        assert_eq!(d.length_mm(), 15.0);
        assert_eq!(d.point_at(-1.0), Vector3::zeros());
        assert!((d.point_at(4.0) - Vector3::new(0.0, 0.0, 4.0)).norm() < 1e-12);
        assert!((d.point_at(12.5) - Vector3::new(0.0, 1.5, 12.0)).norm() < 1e-12);
        // Past the end: along the last tangent (0, 0.6, 0.8).
        assert!((d.point_at(20.0) - Vector3::new(0.0, 6.0, 18.0)).norm() < 1e-12);
        // A repeated point does not break the tangent.
        d.push(Vector3::new(0.0, 3.0, 14.0));
        assert!((d.point_at(20.0) - Vector3::new(0.0, 6.0, 18.0)).norm() < 1e-12);
        assert!((d.point_at(10.0) - Vector3::new(0.0, 0.0, 10.0)).norm() < 1e-12);
    }
}
