//! The static part of a camera's image, computed once per camera: a procedural phantom
//! background (smooth low-frequency shading and tint, mid-scale mottling, fine texture,
//! vignetting; deterministic per seed), thin dark clutter lines (vessels and marker lines) that
//! keep clear of the robot's base region, and the opaque insertion guide block at the base.

use crate::obstacle::{Obstacle, draw_obstacles};
use nalgebra::Vector3;

use crate::camera::CameraGeometry;
use crate::scene::STRAIGHT_SECTION_MM;
use ctr_rng::Rng;

/// Half the width of the insertion guide block (mm); the block is square across z.
pub const GUIDE_BLOCK_HALF_WIDTH_MM: f64 = 7.0;
/// Length of the guide block along z (mm); its front face is at `z = -STRAIGHT_SECTION_MM`.
pub const GUIDE_BLOCK_LENGTH_MM: f64 = 40.0;

/// The robot-frame box (mm) kept free of clutter: the guide block, the straight section and
/// the first 15 mm of the backbone, with margin.
const BASE_REGION_MM: ([f64; 3], [f64; 3]) = ([-12.0, -12.0, -70.0], [12.0, 12.0, 15.0]);

/// Phantom colours (RGB, 0-255): the base tint and the second tint mixed in by a smooth field.
const TISSUE: [f32; 3] = [208.0, 146.0, 134.0];
const TISSUE_ALT: [f32; 3] = [222.0, 176.0, 150.0];
/// The guide block's colour.
const BLOCK: [f32; 3] = [52.0, 56.0, 64.0];

/// Smooth value noise on a grid of `cell_px` cells (values in [-1, 1]).
struct ValueNoise {
    values: Vec<f32>,
    columns: usize,
    inv_cell: f32,
}

impl ValueNoise {
    fn new(rng: &mut Rng, width: u32, height: u32, cell_px: f32) -> Self {
        let cell_px = cell_px.max(1.0);
        let columns = (width as f32 / cell_px).ceil() as usize + 2;
        let rows = (height as f32 / cell_px).ceil() as usize + 2;
        let values = (0..columns * rows)
            .map(|_| rng.range(-1.0, 1.0) as f32)
            .collect();
        Self {
            values,
            columns,
            inv_cell: 1.0 / cell_px,
        }
    }

    fn at(&self, x: f32, y: f32) -> f32 {
        let (gx, gy) = (x * self.inv_cell, y * self.inv_cell);
        let (ix, iy) = (gx as usize, gy as usize);
        let smooth = |t: f32| t * t * (3.0 - 2.0 * t);
        let (tx, ty) = (smooth(gx - ix as f32), smooth(gy - iy as f32));
        let v = |i: usize, j: usize| self.values[j * self.columns + i];
        let top = v(ix, iy) + (v(ix + 1, iy) - v(ix, iy)) * tx;
        let bottom = v(ix, iy + 1) + (v(ix + 1, iy + 1) - v(ix, iy + 1)) * tx;
        top + (bottom - top) * ty
    }
}

/// The background image (RGB, row-major) of `camera` with `clutter_count` clutter lines.
pub(crate) fn render_background(
    camera: &CameraGeometry,
    seed: u64,
    clutter_count: u32,
    obstacles: &[Obstacle],
) -> Vec<u8> {
    let (w, h) = (camera.width, camera.height);
    let scale = w as f32 / 1280.0;
    let mut rng = Rng::new(seed, 0x0B6D);
    let low = ValueNoise::new(&mut rng, w, h, w as f32 / 3.5);
    let tint = ValueNoise::new(&mut rng, w, h, w as f32 / 5.0);
    let mid = ValueNoise::new(&mut rng, w, h, 40.0 * scale);
    let fine = ValueNoise::new(&mut rng, w, h, (3.0 * scale).max(2.5));
    let (cx, cy) = (w as f32 / 2.0, h as f32 / 2.0);
    let r2max = cx * cx + cy * cy;
    let mut rgb = vec![0f32; (w * h * 3) as usize];
    for y in 0..h {
        for x in 0..w {
            let (xf, yf) = (x as f32, y as f32);
            let mix = 0.5 + 0.5 * tint.at(xf, yf);
            let d2 = ((xf - cx).powi(2) + (yf - cy).powi(2)) / r2max;
            let shade = (1.0 + 0.10 * low.at(xf, yf) + 0.04 * mid.at(xf, yf)) * (1.0 - 0.22 * d2)
                + 0.02 * fine.at(xf, yf);
            let i = ((y * w + x) * 3) as usize;
            for c in 0..3 {
                rgb[i + c] = (TISSUE[c] + (TISSUE_ALT[c] - TISSUE[c]) * mix) * shade;
            }
        }
    }
    let exclusion = base_region_px(camera, 6.0 * scale.max(0.5));
    for _ in 0..clutter_count {
        draw_clutter_line(&mut rgb, w, h, scale, exclusion, &mut rng);
    }
    draw_obstacles(&mut rgb, camera, obstacles);
    draw_guide_block(&mut rgb, camera);
    rgb.iter()
        .map(|v| v.round().clamp(0.0, 255.0) as u8)
        .collect()
}

/// A pixel rectangle `[x0, x1] x [y0, y1]`.
type Rect = [f32; 4];

/// The pixel bounding box of the base region, grown by `margin_px`.
fn base_region_px(camera: &CameraGeometry, margin_px: f32) -> Option<Rect> {
    let (lo, hi) = BASE_REGION_MM;
    let mut rect = [f32::MAX, f32::MAX, f32::MIN, f32::MIN];
    for k in 0..8 {
        let corner = Vector3::new(
            if k & 1 == 0 { lo[0] } else { hi[0] },
            if k & 2 == 0 { lo[1] } else { hi[1] },
            if k & 4 == 0 { lo[2] } else { hi[2] },
        );
        let (x, y) = camera.project_mm(&corner)?;
        rect = [
            rect[0].min(x as f32),
            rect[1].min(y as f32),
            rect[2].max(x as f32),
            rect[3].max(y as f32),
        ];
    }
    Some([
        rect[0] - margin_px,
        rect[1] - margin_px,
        rect[2] + margin_px,
        rect[3] + margin_px,
    ])
}

/// Distance from a point to a rectangle (0 inside).
fn distance_to_rect(p: [f32; 2], r: &Rect) -> f32 {
    let dx = (r[0] - p[0]).max(p[0] - r[2]).max(0.0);
    let dy = (r[1] - p[1]).max(p[1] - r[3]).max(0.0);
    (dx * dx + dy * dy).sqrt()
}

/// One thin dark curve (a cubic Bézier), redrawn elsewhere up to 60 times if it would touch
/// the base region; dropped if it never fits.
fn draw_clutter_line(
    rgb: &mut [f32],
    w: u32,
    h: u32,
    scale: f32,
    keep_clear: Option<Rect>,
    rng: &mut Rng,
) {
    let (wf, hf) = (w as f32, h as f32);
    let vessel = rng.uniform() < 0.7;
    let (colour, alpha, width) = if vessel {
        let c = [118.0, 44.0, 50.0];
        (
            c,
            rng.range(0.35, 0.7) as f32,
            scale * rng.range(0.9, 2.6) as f32,
        )
    } else {
        (
            [46.0, 48.0, 70.0],
            rng.range(0.5, 0.8) as f32,
            scale * rng.range(0.8, 1.4) as f32,
        )
    };
    let width = width.max(0.8);
    for _ in 0..60 {
        // A gentle curve (vessel) or a straight line (marker) of 25-60 % of the image width.
        let p0 = [rng.uniform() as f32 * wf, rng.uniform() as f32 * hf];
        let angle = rng.range(0.0, std::f64::consts::TAU) as f32;
        let length = rng.range(0.25, 0.6) as f32 * wf;
        let (dir, perp) = ([angle.cos(), angle.sin()], [-angle.sin(), angle.cos()]);
        let bend = if vessel { 0.3 } else { 0.0 };
        let mut control = |along: f32| {
            let off = rng.range(-bend, bend) as f32 * length;
            [
                p0[0] + along * length * dir[0] + off * perp[0],
                p0[1] + along * length * dir[1] + off * perp[1],
            ]
        };
        let (p1, p2) = (control(1.0 / 3.0), control(2.0 / 3.0));
        let p3 = [p0[0] + length * dir[0], p0[1] + length * dir[1]];
        let samples = 200;
        let curve: Vec<[f32; 2]> = (0..=samples)
            .map(|k| {
                let t = k as f32 / samples as f32;
                let u = 1.0 - t;
                let b = [u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t];
                [
                    b[0] * p0[0] + b[1] * p1[0] + b[2] * p2[0] + b[3] * p3[0],
                    b[0] * p0[1] + b[1] * p1[1] + b[2] * p2[1] + b[3] * p3[1],
                ]
            })
            .collect();
        let clear =
            keep_clear.is_none_or(|r| curve.iter().all(|p| distance_to_rect(*p, &r) > width + 2.0));
        if !clear {
            continue;
        }
        stroke(rgb, w, h, &curve, width, colour, alpha);
        return;
    }
}

/// Draws a polyline of half-width `half_px` (anti-aliased), each pixel once at its maximum
/// coverage.
fn stroke(
    rgb: &mut [f32],
    w: u32,
    h: u32,
    curve: &[[f32; 2]],
    half_px: f32,
    colour: [f32; 3],
    alpha: f32,
) {
    let pad = half_px + 1.0;
    let x0 = curve.iter().map(|p| p[0]).fold(f32::MAX, f32::min) - pad;
    let y0 = curve.iter().map(|p| p[1]).fold(f32::MAX, f32::min) - pad;
    let x1 = curve.iter().map(|p| p[0]).fold(f32::MIN, f32::max) + pad;
    let y1 = curve.iter().map(|p| p[1]).fold(f32::MIN, f32::max) + pad;
    let (bx0, by0) = (x0.floor().max(0.0) as i64, y0.floor().max(0.0) as i64);
    let (bx1, by1) = (
        x1.ceil().min(w as f32 - 1.0) as i64,
        y1.ceil().min(h as f32 - 1.0) as i64,
    );
    if bx1 < bx0 || by1 < by0 {
        return;
    }
    let bw = (bx1 - bx0 + 1) as usize;
    let mut coverage = vec![0f32; bw * (by1 - by0 + 1) as usize];
    for seg in curve.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        let sx0 = (a[0].min(b[0]) - pad).floor().max(bx0 as f32) as i64;
        let sx1 = (a[0].max(b[0]) + pad).ceil().min(bx1 as f32) as i64;
        let sy0 = (a[1].min(b[1]) - pad).floor().max(by0 as f32) as i64;
        let sy1 = (a[1].max(b[1]) + pad).ceil().min(by1 as f32) as i64;
        let d = [b[0] - a[0], b[1] - a[1]];
        let len2 = (d[0] * d[0] + d[1] * d[1]).max(1e-12);
        for y in sy0..=sy1 {
            for x in sx0..=sx1 {
                let p = [x as f32 - a[0], y as f32 - a[1]];
                let t = ((p[0] * d[0] + p[1] * d[1]) / len2).clamp(0.0, 1.0);
                let dist = ((p[0] - t * d[0]).powi(2) + (p[1] - t * d[1]).powi(2)).sqrt();
                let cov = (half_px - dist + 0.5).clamp(0.0, 1.0);
                let i = (y - by0) as usize * bw + (x - bx0) as usize;
                coverage[i] = coverage[i].max(cov);
            }
        }
    }
    for (k, cov) in coverage.iter().enumerate() {
        if *cov > 0.0 {
            let (x, y) = (bx0 as usize + k % bw, by0 as usize + k / bw);
            let i = (y * w as usize + x) * 3;
            let a = cov * alpha;
            for c in 0..3 {
                rgb[i + c] += (colour[c] - rgb[i + c]) * a;
            }
        }
    }
}

/// The guide block: the convex hull of its projected corners, filled (anti-aliased) with a
/// slight vertical gradient.
fn draw_guide_block(rgb: &mut [f32], camera: &CameraGeometry) {
    let (hw, front) = (GUIDE_BLOCK_HALF_WIDTH_MM, -STRAIGHT_SECTION_MM);
    let mut corners = Vec::with_capacity(8);
    for k in 0..8 {
        let p = Vector3::new(
            if k & 1 == 0 { -hw } else { hw },
            if k & 2 == 0 { -hw } else { hw },
            if k & 4 == 0 {
                front
            } else {
                front - GUIDE_BLOCK_LENGTH_MM
            },
        );
        match camera.project_mm(&p) {
            Some((x, y)) => corners.push([x as f32, y as f32]),
            None => return,
        }
    }
    let hull = convex_hull(corners);
    if hull.len() < 3 {
        return;
    }
    let (w, h) = (camera.width as i64, camera.height as i64);
    let x0 = hull
        .iter()
        .map(|p| p[0])
        .fold(f32::MAX, f32::min)
        .floor()
        .max(0.0) as i64;
    let x1 = hull
        .iter()
        .map(|p| p[0])
        .fold(f32::MIN, f32::max)
        .ceil()
        .min(w as f32 - 1.0) as i64;
    let y0 = hull
        .iter()
        .map(|p| p[1])
        .fold(f32::MAX, f32::min)
        .floor()
        .max(0.0) as i64;
    let y1 = hull
        .iter()
        .map(|p| p[1])
        .fold(f32::MIN, f32::max)
        .ceil()
        .min(h as f32 - 1.0) as i64;
    let (ytop, ybottom) = (y0 as f32, (y1 as f32).max(y0 as f32 + 1.0));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let p = [x as f32, y as f32];
            // Signed distance inside the hull (every turn of the hull has a positive cross
            // product, so inside points are on the positive side of every edge).
            let inside = (0..hull.len())
                .map(|k| {
                    let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
                    let e = [b[0] - a[0], b[1] - a[1]];
                    let len = (e[0] * e[0] + e[1] * e[1]).sqrt().max(1e-6);
                    (e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / len
                })
                .fold(f32::MAX, f32::min);
            let cov = (inside + 0.5).clamp(0.0, 1.0);
            if cov > 0.0 {
                let g = 1.15 - 0.3 * (p[1] - ytop) / (ybottom - ytop);
                let i = ((y * w + x) * 3) as usize;
                for c in 0..3 {
                    rgb[i + c] += (BLOCK[c] * g - rgb[i + c]) * cov;
                }
            }
        }
    }
}

/// Convex hull (Andrew's monotone chain): consecutive vertices turn with a positive cross
/// product.
fn convex_hull(mut points: Vec<[f32; 2]>) -> Vec<[f32; 2]> {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: [f32; 2], a: [f32; 2], b: [f32; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f32; 2]> = Vec::with_capacity(2 * points.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f32; 2]>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}
