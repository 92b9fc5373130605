//! Rasterizing the robot's tubes in image space: each backbone segment becomes a 2D tube piece
//! (its end radii projected, round joints, flat tube ends), anti-aliased, written into a
//! coverage buffer over the robot's bounding box only. Each pixel keeps its largest coverage
//! and the across-tube coordinate `u ∈ [-1, 1]` of the segment it is most central in (so
//! joints between segments show no seams); the renderer shades from `u`.

/// One projected tube piece (px).
#[derive(Clone, Copy, Debug)]
pub(crate) struct TubePiece {
    pub a: [f32; 2],
    pub b: [f32; 2],
    pub radius_a: f32,
    pub radius_b: f32,
    pub flat_start: bool,
    pub flat_end: bool,
}

/// Coverage and shading coordinate over a pixel rectangle.
#[derive(Debug)]
pub(crate) struct Coverage {
    pub x0: usize,
    pub y0: usize,
    pub width: usize,
    pub height: usize,
    /// Coverage in [0, 1], row-major over the rectangle.
    pub coverage: Vec<f32>,
    /// Across-tube coordinate (`|u| > 1` where nothing was drawn).
    pub across: Vec<f32>,
}

/// Pieces from projected points (px) and radii (px): consecutive points make a piece;
/// zero-length pieces (the two sides of a tube end) are skipped, and a piece followed by a
/// thinner one ends flat, as does the last piece; the first starts flat.
pub(crate) fn pieces(points: &[[f32; 2]], radii: &[f32]) -> Vec<TubePiece> {
    let mut out: Vec<TubePiece> = Vec::with_capacity(points.len());
    for k in 0..points.len().saturating_sub(1) {
        let (a, b) = (points[k], points[k + 1]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        if len < 1e-3 {
            continue;
        }
        let piece = TubePiece {
            a,
            b,
            radius_a: radii[k],
            radius_b: radii[k + 1],
            flat_start: out.is_empty(),
            flat_end: false,
        };
        if let Some(last) = out.last_mut() {
            if piece.radius_a < last.radius_b - 1e-4 {
                last.flat_end = true;
            }
        }
        out.push(piece);
    }
    if let Some(last) = out.last_mut() {
        last.flat_end = true;
    }
    out
}

/// Rasterizes `pieces` into a coverage buffer clipped to a `width` x `height` image; `None`
/// when nothing falls inside.
pub(crate) fn rasterize(pieces: &[TubePiece], width: usize, height: usize) -> Option<Coverage> {
    let bounds = |p: &TubePiece| {
        let r = p.radius_a.max(p.radius_b) + 1.5;
        [
            p.a[0].min(p.b[0]) - r,
            p.a[1].min(p.b[1]) - r,
            p.a[0].max(p.b[0]) + r,
            p.a[1].max(p.b[1]) + r,
        ]
    };
    let mut bb = [f32::MAX, f32::MAX, f32::MIN, f32::MIN];
    for p in pieces {
        let b = bounds(p);
        bb = [
            bb[0].min(b[0]),
            bb[1].min(b[1]),
            bb[2].max(b[2]),
            bb[3].max(b[3]),
        ];
    }
    let x0 = bb[0].floor().max(0.0);
    let y0 = bb[1].floor().max(0.0);
    let x1 = bb[2].ceil().min(width as f32 - 1.0);
    let y1 = bb[3].ceil().min(height as f32 - 1.0);
    if !(x1 >= x0 && y1 >= y0) {
        return None;
    }
    let (x0, y0) = (x0 as usize, y0 as usize);
    let (w, h) = (x1 as usize - x0 + 1, y1 as usize - y0 + 1);
    let mut cov = Coverage {
        x0,
        y0,
        width: w,
        height: h,
        coverage: vec![0.0; w * h],
        across: vec![2.0; w * h],
    };
    for piece in pieces {
        draw_piece(&mut cov, piece, bounds(piece));
    }
    Some(cov)
}

fn draw_piece(cov: &mut Coverage, p: &TubePiece, b: [f32; 4]) {
    let d = [p.b[0] - p.a[0], p.b[1] - p.a[1]];
    let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let dir = [d[0] / len, d[1] / len];
    // The across direction points to the upper left of the image, where the light is.
    let mut n = [-dir[1], dir[0]];
    if n[1] > 0.0 || (n[1] == 0.0 && n[0] > 0.0) {
        n = [-n[0], -n[1]];
    }
    let (cx0, cy0) = (cov.x0 as f32, cov.y0 as f32);
    let sx0 = (b[0].floor() - cx0).max(0.0) as usize;
    let sy0 = (b[1].floor() - cy0).max(0.0) as usize;
    let sx1 = ((b[2].ceil() - cx0) as usize).min(cov.width.saturating_sub(1));
    let sy1 = ((b[3].ceil() - cy0) as usize).min(cov.height.saturating_sub(1));
    if b[2] < cx0 || b[3] < cy0 {
        return;
    }
    let dr = p.radius_b - p.radius_a;
    let reach = p.radius_a.max(p.radius_b) + 1.0;
    // Along the piece: a pixel past a flat end, a few past a joint (the next piece covers
    // the rest; joints only need to fill the small wedge between pieces).
    let ext = |flat: bool| if flat { 1.0 } else { reach.min(3.0) };
    let (along_lo, along_hi) = (-ext(p.flat_start), len + ext(p.flat_end));
    for y in sy0..=sy1 {
        let py = cy0 + y as f32 - p.a[1];
        let row = y * cov.width;
        // Only the run of this row within `reach` of the piece's line and along its length
        // (a diagonal piece covers a small part of its bounding box).
        let Some((lo, hi)) = span(py, n, -reach, reach)
            .and_then(|a| span(py, dir, along_lo, along_hi).map(|b| (a.0.max(b.0), a.1.min(b.1))))
        else {
            continue;
        };
        let x_lo = ((lo + p.a[0] - cx0).floor().max(sx0 as f32)) as usize;
        let x_hi = ((hi + p.a[0] - cx0).ceil().min(sx1 as f32)).max(-1.0);
        if x_hi < x_lo as f32 {
            continue;
        }
        for x in x_lo..=x_hi as usize {
            let px = cx0 + x as f32 - p.a[0];
            let along = px * dir[0] + py * dir[1];
            let across = px * n[0] + py * n[1];
            let t = (along / len).clamp(0.0, 1.0);
            let r = p.radius_a + dr * t;
            // Flat ends cut the tube at the end point (anti-aliased over a pixel); round
            // joints continue it as a disc.
            let mut axial: f32 = 1.0;
            if p.flat_start {
                axial = axial.min((along + 0.5).clamp(0.0, 1.0));
            }
            if p.flat_end {
                axial = axial.min((len - along + 0.5).clamp(0.0, 1.0));
            }
            let outside = if along < 0.0 && !p.flat_start {
                -along
            } else if along > len && !p.flat_end {
                along - len
            } else {
                0.0
            };
            let dist = if outside == 0.0 {
                across.abs()
            } else {
                (across * across + outside * outside).sqrt()
            };
            let c = (r - dist + 0.5).clamp(0.0, 1.0) * axial;
            if c <= 0.0 {
                continue;
            }
            let i = row + x;
            if c > cov.coverage[i] {
                cov.coverage[i] = c;
            }
            let u = (across / r.max(0.25)).clamp(-1.0, 1.0);
            if u.abs() < cov.across[i].abs() {
                cov.across[i] = u;
            }
        }
    }
}

/// The x range (relative to the piece's start) where `lo <= px * axis[0] + py * axis[1] <= hi`
/// on the row at `py`, or `None` if empty; unbounded (a large range) when `axis[0]` is 0.
fn span(py: f32, axis: [f32; 2], lo: f32, hi: f32) -> Option<(f32, f32)> {
    let rest = py * axis[1];
    if axis[0].abs() < 1e-6 {
        return (lo <= rest && rest <= hi).then_some((-1e9, 1e9));
    }
    let (a, b) = ((lo - rest) / axis[0], (hi - rest) / axis[0]);
    Some((a.min(b), a.max(b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_horizontal_tube_covers_its_width_and_ends_flat() {
        let p = pieces(&[[10.0, 20.0], [50.0, 20.0]], &[4.0, 4.0]);
        assert_eq!(p.len(), 1);
        assert!(p[0].flat_start && p[0].flat_end);
        let c = rasterize(&p, 100, 100).unwrap();
        let at = |x: usize, y: usize| c.coverage[(y - c.y0) * c.width + (x - c.x0)];
        assert_eq!(at(30, 20), 1.0);
        assert_eq!(at(30, 23), 1.0);
        assert!((at(30, 24) - 0.5).abs() < 1e-6);
        assert_eq!(at(30, 25), 0.0);
        // Flat ends: half coverage at the end points, none a pixel beyond.
        assert!((at(50, 20) - 0.5).abs() < 1e-6);
        assert_eq!(at(51, 20), 0.0);
        assert!(c.across[(20 - c.y0) * c.width + (30 - c.x0)].abs() < 1e-6);
    }

    #[test]
    fn a_thinner_tube_after_a_thick_one_makes_a_flat_step() {
        let p = pieces(
            &[[0.0, 0.0], [10.0, 0.0], [10.0, 0.0], [20.0, 0.0]],
            &[3.0, 3.0, 1.0, 1.0],
        );
        assert_eq!(p.len(), 2);
        assert!(p[0].flat_end && !p[1].flat_start && p[1].flat_end);
    }
}
