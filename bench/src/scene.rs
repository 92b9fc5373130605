//! What a camera sees: [`Scene`] (nothing, before insertion, or the robot's [`Backbone`]) and
//! the backbone sampling: points about every 1 mm from the insertion point to the tip, with
//! the outer radius of the outermost tube present at each arclength (the backbone between
//! `s = l_{i+1}` and `l_i` has tube i's outer diameter). A tube end appears as two coincident
//! points, the thicker radius first.

use ctr_robot::{Model, Shape, TubeSet};
use nalgebra::{Matrix3, Vector3};

use crate::error::Result;

/// Length of the straight section drawn behind the insertion point, `s ∈ [-20, 0]` mm, between
/// the insertion guide block and the base.
pub const STRAIGHT_SECTION_MM: f64 = 20.0;

/// Default spacing of the backbone samples (mm).
pub const BACKBONE_SPACING_MM: f64 = 1.0;

/// The robot's backbone as the renderer draws it (robot frame, mm), base (`s = 0`) first.
#[derive(Clone, Debug, PartialEq)]
pub struct Backbone {
    /// Arclength of each point (mm).
    pub s_mm: Vec<f64>,
    /// The points (mm).
    pub points_mm: Vec<Vector3<f64>>,
    /// Unit tangent at each point.
    pub tangents: Vec<Vector3<f64>>,
    /// Outer radius of the tube drawn at each point (mm).
    pub radius_mm: Vec<f64>,
    /// Orientation of tube 1's material frame at each point (its third column is the
    /// tangent); identity-based frames along the tangent for [`Backbone::from_points`].
    pub rotations: Vec<Matrix3<f64>>,
}

/// What a camera frame shows.
#[derive(Clone, Debug, PartialEq)]
pub enum Scene {
    /// The robot is not inserted: only the background (and the insertion guide block).
    NotInserted,
    /// The robot.
    Robot(Backbone),
}

impl Scene {
    /// The backbone, if the robot is inserted.
    pub fn backbone(&self) -> Option<&Backbone> {
        match self {
            Scene::NotInserted => None,
            Scene::Robot(b) => Some(b),
        }
    }
}

impl Backbone {
    /// The backbone at `q` with the model (samples about every `spacing_mm`); also returns the
    /// model's shape (its samples are the backbone points). `guess` warm-starts the torsion.
    ///
    /// # Errors
    ///
    /// The model's error for an invalid `q`.
    pub fn from_model(
        model: &Model,
        q: &[f64],
        guess: Option<&[f64]>,
        spacing_mm: f64,
    ) -> Result<(Self, Shape)> {
        let (s_mm, radius_mm) = sampling(model.tube_set(), q, spacing_mm);
        let shape = model.shape(q, guess, &s_mm)?;
        let points_mm = shape.samples.iter().map(|p| p.position_mm).collect();
        let rotations: Vec<Matrix3<f64>> = shape.samples.iter().map(|p| p.rotation).collect();
        let tangents = rotations.iter().map(|r| r.column(2).normalize()).collect();
        Ok((
            Self {
                s_mm,
                points_mm,
                tangents,
                radius_mm,
                rotations,
            },
            shape,
        ))
    }

    /// A backbone from points (mm, base first) and radii (mm), tangents by differences. For
    /// tests and for rendering shapes that did not come from the model. Both lists are cut to
    /// the shorter one's length.
    pub fn from_points(points_mm: &[Vector3<f64>], radius_mm: &[f64]) -> Self {
        let n = points_mm.len().min(radius_mm.len());
        let points_mm = points_mm[..n].to_vec();
        let mut s_mm = Vec::with_capacity(n);
        let mut s = 0.0;
        for k in 0..n {
            if k > 0 {
                s += (points_mm[k] - points_mm[k - 1]).norm();
            }
            s_mm.push(s);
        }
        let tangents: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                let next = (k + 1..n).find(|&j| (points_mm[j] - points_mm[k]).norm() > 1e-9);
                let prev = (0..k)
                    .rev()
                    .find(|&j| (points_mm[k] - points_mm[j]).norm() > 1e-9);
                let d = match (prev, next) {
                    (_, Some(j)) => points_mm[j] - points_mm[k],
                    (Some(j), None) => points_mm[k] - points_mm[j],
                    (None, None) => Vector3::z(),
                };
                d.normalize()
            })
            .collect();
        let rotations = tangents.iter().map(ctr_robot::msgs::frame_along).collect();
        Self {
            s_mm,
            points_mm,
            tangents,
            radius_mm: radius_mm[..n].to_vec(),
            rotations,
        }
    }

    /// The tip (the last point), if any.
    pub fn tip_mm(&self) -> Option<Vector3<f64>> {
        self.points_mm.last().copied()
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points_mm.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.points_mm.is_empty()
    }

    /// The drawn polyline: a point [`STRAIGHT_SECTION_MM`] behind the base along the base
    /// tangent, then the backbone; with radii.
    pub fn with_straight_section(&self) -> (Vec<Vector3<f64>>, Vec<f64>) {
        let mut points = Vec::with_capacity(self.len() + 1);
        let mut radii = Vec::with_capacity(self.len() + 1);
        if let (Some(p0), Some(t0), Some(r0)) = (
            self.points_mm.first(),
            self.tangents.first(),
            self.radius_mm.first(),
        ) {
            points.push(p0 - t0 * STRAIGHT_SECTION_MM);
            radii.push(*r0);
        }
        points.extend_from_slice(&self.points_mm);
        radii.extend_from_slice(&self.radius_mm);
        (points, radii)
    }
}

/// The arclengths of the backbone samples of `q` and the drawn radius at each: uniform samples
/// about every `spacing_mm` on `[0, l1]`, plus each deployed tube end `l_i` (i >= 2) twice,
/// first with tube i's radius, then with the next inner tube's.
pub fn sampling(tube_set: &TubeSet, q: &[f64], spacing_mm: f64) -> (Vec<f64>, Vec<f64>) {
    let n = tube_set.len();
    let l = &q[..n.min(q.len())];
    let l1 = l.first().copied().unwrap_or(0.0).max(0.0);
    let radius = |i: usize| 0.5 * tube_set.tubes[i].outer_diameter_mm;
    // The outermost tube whose end is at or beyond s (tube 1 covers the whole backbone).
    let outermost = |s: f64, strict: bool| {
        (0..l.len())
            .rev()
            .find(|&i| if strict { l[i] > s } else { l[i] >= s })
            .unwrap_or(0)
    };
    let ends: Vec<(f64, usize)> = (1..l.len())
        .filter(|&i| l[i] > 0.0 && l[i] < l1)
        .map(|i| (l[i], i))
        .collect();
    let segments = (l1 / spacing_mm.max(1e-3)).ceil().max(1.0) as usize;
    let mut s_all: Vec<(f64, Option<usize>)> = (0..=segments)
        .map(|k| (l1 * k as f64 / segments as f64, None))
        .filter(|(s, _)| ends.iter().all(|(e, _)| (s - e).abs() > 1e-6))
        .collect();
    s_all.extend(ends.iter().map(|&(e, i)| (e, Some(i))));
    s_all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut s_out = Vec::with_capacity(s_all.len() + ends.len());
    let mut r_out = Vec::with_capacity(s_all.len() + ends.len());
    for (s, end) in s_all {
        match end {
            Some(i) => {
                s_out.push(s);
                r_out.push(radius(outermost(s, false).max(i)));
                s_out.push(s);
                r_out.push(radius(outermost(s, true)));
            }
            None => {
                s_out.push(s);
                r_out.push(radius(outermost(s, false)));
            }
        }
    }
    (s_out, r_out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_steps_the_radius_at_tube_ends() {
        let set = TubeSet::builtin("1").unwrap();
        let (s, r) = sampling(&set, &[45.0, 35.0, 25.0, 0.0, 0.0, 0.0], 1.0);
        assert_eq!(s.first(), Some(&0.0));
        assert_eq!(s.last(), Some(&45.0));
        let r3 = 2.18 / 2.0;
        let r2 = 1.296 / 2.0;
        let r1 = 0.88 / 2.0;
        for (si, ri) in s.iter().zip(&r) {
            if *si < 25.0 {
                assert_eq!(*ri, r3, "s = {si}");
            } else if *si > 25.0 && *si < 35.0 {
                assert_eq!(*ri, r2, "s = {si}");
            } else if *si > 35.0 {
                assert_eq!(*ri, r1, "s = {si}");
            }
        }
        let at = |x: f64| {
            s.iter()
                .zip(&r)
                .filter(|(si, _)| (**si - x).abs() < 1e-12)
                .map(|(_, ri)| *ri)
                .collect::<Vec<_>>()
        };
        assert_eq!(at(25.0), vec![r3, r2]);
        assert_eq!(at(35.0), vec![r2, r1]);
        assert!(
            s.windows(2)
                .all(|w| w[1] >= w[0] && w[1] - w[0] <= 1.0 + 1e-9)
        );
    }

    #[test]
    fn backbone_from_points_has_unit_tangents() {
        let pts: Vec<Vector3<f64>> = (0..5).map(|k| Vector3::new(0.0, 0.0, k as f64)).collect();
        let b = Backbone::from_points(&pts, &[1.0; 5]);
        assert!(b.tangents.iter().all(|t| (t - Vector3::z()).norm() < 1e-12));
        assert_eq!(b.s_mm[4], 4.0);
        let (p, r) = b.with_straight_section();
        assert_eq!(p[0], Vector3::new(0.0, 0.0, -STRAIGHT_SECTION_MM));
        assert_eq!(r.len(), 6);
    }
}
