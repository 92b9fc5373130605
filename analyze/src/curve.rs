//! Plane polylines in pixels (`[x, y]`): arclength, resampling by arclength, Gaussian smoothing
//! along the curve (ends kept in place by point reflection), tangents, the closest point on a
//! polyline and the point-to-polyline distance (point to segment). The segmentation uses them
//! and so can the shape-error metrics.

/// A point in pixels, `[x, y]`.
pub type Point = [f64; 2];

#[inline]
fn sub(a: Point, b: Point) -> Point {
    [a[0] - b[0], a[1] - b[1]]
}

#[inline]
fn norm(a: Point) -> f64 {
    a[0].hypot(a[1])
}

/// The length of a polyline (px).
pub fn length(points: &[Point]) -> f64 {
    points.windows(2).map(|w| norm(sub(w[1], w[0]))).sum()
}

/// The cumulative arclength at each point (the first is 0).
pub fn cumulative_length(points: &[Point]) -> Vec<f64> {
    let mut s = Vec::with_capacity(points.len());
    let mut acc = 0.0;
    for (k, p) in points.iter().enumerate() {
        if k > 0 {
            acc += norm(sub(*p, points[k - 1]));
        }
        s.push(acc);
    }
    s
}

/// The point at arclength `s` (clamped to the curve); `cum` from [`cumulative_length`].
pub fn point_at(points: &[Point], cum: &[f64], s: f64) -> Point {
    match points.len() {
        0 => [f64::NAN, f64::NAN],
        1 => points[0],
        n => {
            let s = s.clamp(0.0, cum[n - 1]);
            let k = cum.partition_point(|&c| c <= s).clamp(1, n - 1);
            let (a, b) = (points[k - 1], points[k]);
            let seg = cum[k] - cum[k - 1];
            let t = if seg > 0.0 {
                (s - cum[k - 1]) / seg
            } else {
                0.0
            };
            [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]
        }
    }
}

/// The polyline resampled every `spacing` px along its arclength, both ends included (the
/// last step is shorter). Consecutive duplicate points are harmless.
pub fn resample(points: &[Point], spacing: f64) -> Vec<Point> {
    if points.len() < 2 || spacing <= 0.0 {
        return points.to_vec();
    }
    let cum = cumulative_length(points);
    let total = cum[cum.len() - 1];
    let n = (total / spacing).floor() as usize;
    let mut out: Vec<Point> = (0..=n)
        .map(|k| point_at(points, &cum, k as f64 * spacing))
        .collect();
    if total - n as f64 * spacing > 1e-6 * spacing.max(1.0) {
        out.push(points[points.len() - 1]);
    }
    out
}

/// Gaussian smoothing of points spaced about `spacing` px apart, `sigma` px along the curve.
/// Beyond each end the curve is continued by point reflection about the end point, so ends
/// stay where they are and straight lines stay straight.
pub fn smooth(points: &[Point], spacing: f64, sigma: f64) -> Vec<Point> {
    let n = points.len();
    if n < 3 || sigma <= 0.0 || spacing <= 0.0 {
        return points.to_vec();
    }
    let s = sigma / spacing;
    let half = ((3.0 * s).ceil() as usize).clamp(1, n - 1);
    let weights: Vec<f64> = (0..=half)
        .map(|k| (-0.5 * (k as f64 / s).powi(2)).exp())
        .collect();
    let at = |i: isize| -> Point {
        let last = n as isize - 1;
        if i < 0 {
            let q = points[(-i).min(last) as usize];
            [2.0 * points[0][0] - q[0], 2.0 * points[0][1] - q[1]]
        } else if i > last {
            let q = points[(2 * last - i).max(0) as usize];
            let e = points[last as usize];
            [2.0 * e[0] - q[0], 2.0 * e[1] - q[1]]
        } else {
            points[i as usize]
        }
    };
    (0..n as isize)
        .map(|i| {
            let (mut x, mut y, mut wsum) = (0.0, 0.0, 0.0);
            for k in -(half as isize)..=half as isize {
                let w = weights[k.unsigned_abs()];
                let p = at(i + k);
                x += w * p[0];
                y += w * p[1];
                wsum += w;
            }
            [x / wsum, y / wsum]
        })
        .collect()
}

/// Unit tangents by central differences over `half_window` points each way (one-sided at the
/// ends).
pub fn tangents(points: &[Point], half_window: usize) -> Vec<Point> {
    let n = points.len();
    (0..n)
        .map(|i| {
            let a = points[i.saturating_sub(half_window)];
            let b = points[(i + half_window).min(n.saturating_sub(1))];
            let d = sub(b, a);
            let l = norm(d);
            if l > 0.0 {
                [d[0] / l, d[1] / l]
            } else {
                [1.0, 0.0]
            }
        })
        .collect()
}

/// The closest point of a polyline to `q`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// Index of the segment's first point.
    pub segment: usize,
    /// Position along the segment, 0-1.
    pub t: f64,
    /// The point.
    pub point: Point,
    /// Its distance from `q` (px).
    pub distance: f64,
}

/// The closest point of `poly` to `q` (point to segment); `None` for an empty polyline.
pub fn closest_point(poly: &[Point], q: Point) -> Option<Closest> {
    match poly.len() {
        0 => None,
        1 => Some(Closest {
            segment: 0,
            t: 0.0,
            point: poly[0],
            distance: norm(sub(q, poly[0])),
        }),
        _ => {
            let mut best: Option<Closest> = None;
            for (k, w) in poly.windows(2).enumerate() {
                let (a, b) = (w[0], w[1]);
                let d = sub(b, a);
                let len2 = d[0] * d[0] + d[1] * d[1];
                let t = if len2 > 0.0 {
                    (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let p = [a[0] + t * d[0], a[1] + t * d[1]];
                let dist = norm(sub(q, p));
                if best.is_none_or(|b| dist < b.distance) {
                    best = Some(Closest {
                        segment: k,
                        t,
                        point: p,
                        distance: dist,
                    });
                }
            }
            best
        }
    }
}

/// The distance (px) from `q` to the polyline `poly` (point to segment); infinite for an
/// empty polyline.
pub fn distance_to_polyline(poly: &[Point], q: Point) -> f64 {
    closest_point(poly, q).map_or(f64::INFINITY, |c| c.distance)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resampling_keeps_both_ends_and_the_spacing() {
        let p = [[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]];
        let r = resample(&p, 2.0);
        assert_eq!(r.first(), Some(&[0.0, 0.0]));
        assert_eq!(r.last(), Some(&[10.0, 5.0]));
        assert_eq!(r.len(), 9);
        assert!((r[5][0] - 10.0).abs() < 1e-12 && r[5][1].abs() < 1e-12);
        assert!((length(&r) - 15.0).abs() < 1e-9);
    }

    #[test]
    fn smoothing_keeps_lines_straight_and_ends_fixed() {
        let p: Vec<Point> = (0..30).map(|k| [k as f64, 0.5 * k as f64]).collect();
        let s = smooth(&p, 1.0, 3.0);
        for (a, b) in p.iter().zip(&s) {
            assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
        }
    }

    #[test]
    fn distances_are_point_to_segment() {
        let poly = [[0.0, 0.0], [10.0, 0.0]];
        assert!((distance_to_polyline(&poly, [5.0, 3.0]) - 3.0).abs() < 1e-12);
        assert!((distance_to_polyline(&poly, [13.0, 4.0]) - 5.0).abs() < 1e-12);
        let c = closest_point(&poly, [2.5, -1.0]).unwrap();
        assert!((c.t - 0.25).abs() < 1e-12);
        assert!(distance_to_polyline(&[], [0.0, 0.0]).is_infinite());
    }
}
