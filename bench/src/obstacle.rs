//! Phantom obstacles: spheres in the robot frame (anatomy the approach curves around). The
//! cameras render them into the phantom's background, so a viewer sees why a path bends, and
//! [`clearance_mm`] says how far a backbone keeps from them.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::camera::CameraGeometry;
use crate::scene::Backbone;

/// `[[obstacles]]`: one sphere of the phantom.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// What it stands for (a comment for the reader). Default empty.
    #[serde(default)]
    pub name: String,
    /// Centre in the robot frame (mm).
    pub center_mm: [f64; 3],
    /// Radius (mm).
    pub radius_mm: f64,
}

/// Its colour: pale, like cartilage or a fatty nodule against the tissue.
const COLOUR: [f32; 3] = [236.0, 214.0, 176.0];

/// The smallest gap between `backbone`'s surface (its outer radius at each point) and any of
/// `obstacles` (mm; negative where they intersect), with the obstacle's index; `None` without
/// obstacles or points.
pub fn clearance_mm(obstacles: &[Obstacle], backbone: &Backbone) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    for (k, o) in obstacles.iter().enumerate() {
        let c = Vector3::from(o.center_mm);
        for (p, r) in backbone.points_mm.iter().zip(&backbone.radius_mm) {
            let gap = (p - c).norm() - o.radius_mm - r;
            if best.is_none_or(|(g, _)| gap < g) {
                best = Some((gap, k));
            }
        }
    }
    best
}

/// Draws `obstacles` into `rgb` (row-major RGB, f32) as shaded spheres, the farthest first, with
/// anti-aliased edges; those behind the camera are left out.
pub(crate) fn draw_obstacles(rgb: &mut [f32], camera: &CameraGeometry, obstacles: &[Obstacle]) {
    let (w, h) = (camera.width as i64, camera.height as i64);
    let mut visible: Vec<(f64, (f64, f64), f64)> = obstacles
        .iter()
        .filter_map(|o| {
            let c = Vector3::from(o.center_mm);
            let ray = c * 1e-3 - camera.pose.centre_m;
            let centre = camera.project_mm(&c)?;
            let radius = camera.pixel_radius(&c, &ray, o.radius_mm)?;
            Some((ray.norm(), centre, radius))
        })
        .collect();
    visible.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, (cx, cy), r) in visible {
        let (x0, x1) = ((cx - r - 1.0).floor() as i64, (cx + r + 1.0).ceil() as i64);
        let (y0, y1) = ((cy - r - 1.0).floor() as i64, (cy + r + 1.0).ceil() as i64);
        for y in y0.max(0)..=y1.min(h - 1) {
            for x in x0.max(0)..=x1.min(w - 1) {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                let d = (dx * dx + dy * dy).sqrt();
                let cover = (r + 0.5 - d).clamp(0.0, 1.0) as f32;
                if cover <= 0.0 {
                    continue;
                }
                // Lit from the upper left: Lambert on the sphere's normal, a soft highlight.
                let q = (d / r).min(1.0);
                let nz = (1.0 - q * q).sqrt();
                let (nx, ny) = (dx / r, dy / r);
                let lambert = (0.55 * nz - 0.35 * nx - 0.35 * ny).max(0.0);
                let shade = (0.5 + 0.6 * lambert) as f32;
                let highlight = (lambert.powi(12) * 40.0) as f32;
                let i = ((y * w + x) * 3) as usize;
                for c in 0..3 {
                    let v = (COLOUR[c] * shade + highlight).min(255.0);
                    rgb[i + c] += (v - rgb[i + c]) * cover;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use super::*;

    #[test]
    fn an_obstacle_is_drawn_where_it_projects_and_nowhere_else() {
        let config = crate::scenario::CameraConfig {
            width: 320,
            height: 180,
            ..Default::default()
        };
        let camera = CameraGeometry::from_config(&config);
        let o = Obstacle {
            name: "nodule".into(),
            center_mm: [0.0, 0.0, 60.0],
            radius_mm: 4.0,
        };
        let plain = crate::background::render_background(&camera, 7, 0, &[]);
        let with = crate::background::render_background(&camera, 7, 0, std::slice::from_ref(&o));
        let c = Vector3::from(o.center_mm);
        let (cx, cy) = camera.project_mm(&c).unwrap();
        let r = camera
            .pixel_radius(&c, &(c * 1e-3 - camera.pose.centre_m), o.radius_mm)
            .unwrap();
        assert!(r > 5.0, "{r} px");
        let (mut inside, mut changed) = (0usize, 0usize);
        for y in 0..180usize {
            for x in 0..320usize {
                let d = ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)).sqrt();
                let i = (y * 320 + x) * 3;
                let differs = plain[i..i + 3] != with[i..i + 3];
                if d > r + 1.5 {
                    assert!(!differs, "({x}, {y}) changed, {d} px from the centre");
                } else if d < r - 1.0 {
                    inside += 1;
                    changed += usize::from(differs);
                }
            }
        }
        assert!(changed * 100 >= inside * 95, "{changed} of {inside}");
        let area = std::f64::consts::PI * (r - 1.0).powi(2);
        assert!(
            (inside as f64 - area).abs() < 0.1 * area,
            "{inside} vs {area}"
        );
    }

    #[test]
    fn the_clearance_of_a_straight_backbone_is_the_closed_form_gap() {
        let points: Vec<Vector3<f64>> = (0..=50)
            .map(|k| Vector3::new(0.0, 0.0, f64::from(k)))
            .collect();
        let backbone = Backbone::from_points(&points, &[0.5; 51]);
        let near = Obstacle {
            name: "near".into(),
            center_mm: [8.0, 0.0, 25.0],
            radius_mm: 3.0,
        };
        let far = Obstacle {
            name: String::new(),
            center_mm: [0.0, 30.0, 10.0],
            radius_mm: 5.0,
        };
        let (gap, k) = clearance_mm(&[far.clone(), near], &backbone).unwrap();
        assert_eq!(k, 1);
        assert!((gap - (8.0 - 3.0 - 0.5)).abs() < 1e-12, "{gap}");
        let touching = Obstacle {
            center_mm: [2.0, 0.0, 50.0],
            ..far
        };
        assert!(clearance_mm(&[touching], &backbone).unwrap().0 < 0.0);
        assert!(clearance_mm(&[], &backbone).is_none());
    }
}
