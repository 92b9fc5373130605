//! The coarse mask: the difference image sampled on a coarse grid, Otsu's threshold, a 3x3
//! closing, 8-connected components, and one component cut out (padded by a pixel of
//! background) with its holes filled, ready for thinning.

use super::background::Difference;

/// A small row-major grid of bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Grid {
    pub w: usize,
    pub h: usize,
    pub data: Vec<u8>,
}

impl Grid {
    pub fn new(w: usize, h: usize) -> Self {
        Self {
            w,
            h,
            data: vec![0; w * h],
        }
    }

    #[cfg(test)]
    pub fn get(&self, x: usize, y: usize) -> u8 {
        self.data[y * self.w + x]
    }
}

/// The difference at the centre pixel of each `step` x `step` cell: cell (cx, cy) samples
/// pixel (cx * step + step / 2, cy * step + step / 2). Also the histogram.
pub(crate) fn coarse_difference(diff: &Difference<'_>, step: usize) -> (Grid, [u32; 256]) {
    let (w, h) = (diff.width / step, diff.height / step);
    let mut grid = Grid::new(w, h);
    let mut hist = [0u32; 256];
    let half = step / 2;
    for cy in 0..h {
        for cx in 0..w {
            let d = diff.at(cx * step + half, cy * step + half);
            grid.data[cy * w + cx] = d;
            hist[d as usize] += 1;
        }
    }
    (grid, hist)
}

/// Otsu's threshold of a histogram: the level `t` maximizing the between-class variance of
/// `< t` and `>= t`.
pub(crate) fn otsu(hist: &[u32; 256]) -> u8 {
    let total: f64 = hist.iter().map(|&c| f64::from(c)).sum();
    if total == 0.0 {
        return 128;
    }
    let sum_all: f64 = hist
        .iter()
        .enumerate()
        .map(|(v, &c)| v as f64 * f64::from(c))
        .sum();
    let (mut w0, mut sum0) = (0.0, 0.0);
    let (mut best, mut best_t) = (-1.0, 128u8);
    for t in 1..256 {
        w0 += f64::from(hist[t - 1]);
        sum0 += (t - 1) as f64 * f64::from(hist[t - 1]);
        let w1 = total - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let (m0, m1) = (sum0 / w0, (sum_all - sum0) / w1);
        let between = w0 * w1 * (m0 - m1) * (m0 - m1);
        if between > best {
            best = between;
            best_t = t as u8;
        }
    }
    best_t
}

/// `1` where `grid >= t`.
pub(crate) fn binarize(grid: &Grid, t: u8) -> Grid {
    Grid {
        w: grid.w,
        h: grid.h,
        data: grid.data.iter().map(|&d| u8::from(d >= t)).collect(),
    }
}

/// A 3x3 closing (dilation, then erosion; edges replicated).
pub(crate) fn close3(mask: &mut Grid) {
    let mut tmp = vec![0u8; mask.data.len()];
    filter3(&mask.data, &mut tmp, mask.w, mask.h, true);
    filter3(&tmp, &mut mask.data, mask.w, mask.h, false);
}

/// 3x3 max (`dilate`) or min filter, separable.
fn filter3(src: &[u8], dst: &mut [u8], w: usize, h: usize, dilate: bool) {
    let pick = |a: u8, b: u8| if dilate { a.max(b) } else { a.min(b) };
    let mut rows = vec![0u8; src.len()];
    for y in 0..h {
        let r = &src[y * w..(y + 1) * w];
        let o = &mut rows[y * w..(y + 1) * w];
        for x in 0..w {
            let l = r[x.saturating_sub(1)];
            let rr = r[(x + 1).min(w - 1)];
            o[x] = pick(pick(l, r[x]), rr);
        }
    }
    for y in 0..h {
        let up = &rows[y.saturating_sub(1) * w..][..w];
        let mid = &rows[y * w..][..w];
        let down = &rows[(y + 1).min(h - 1) * w..][..w];
        let o = &mut dst[y * w..(y + 1) * w];
        for x in 0..w {
            o[x] = pick(pick(up[x], mid[x]), down[x]);
        }
    }
}

/// An 8-connected component of a mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Component {
    /// Its label in the label image (from 1).
    pub label: u32,
    /// Pixels.
    pub area: usize,
    /// Bounding box, inclusive: x0, y0, x1, y1.
    pub bbox: [usize; 4],
}

/// The 8-connected components of `mask` (label 0 is the background).
pub(crate) fn components(mask: &Grid) -> (Vec<u32>, Vec<Component>) {
    let (w, h) = (mask.w, mask.h);
    let mut labels = vec![0u32; w * h];
    let mut comps = Vec::new();
    let mut stack = Vec::new();
    for start in 0..w * h {
        if mask.data[start] == 0 || labels[start] != 0 {
            continue;
        }
        let label = comps.len() as u32 + 1;
        let mut c = Component {
            label,
            area: 0,
            bbox: [usize::MAX, usize::MAX, 0, 0],
        };
        labels[start] = label;
        stack.push(start);
        while let Some(i) = stack.pop() {
            let (x, y) = (i % w, i / w);
            c.area += 1;
            c.bbox = [
                c.bbox[0].min(x),
                c.bbox[1].min(y),
                c.bbox[2].max(x),
                c.bbox[3].max(y),
            ];
            for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    let j = ny * w + nx;
                    if mask.data[j] != 0 && labels[j] == 0 {
                        labels[j] = label;
                        stack.push(j);
                    }
                }
            }
        }
        comps.push(c);
    }
    (labels, comps)
}

/// The component `c` as a 0/1 grid over its bounding box padded by one background pixel on
/// each side, and the coarse position of the grid's (0, 0); holes (background not connected
/// to the border) are filled.
pub(crate) fn extract(labels: &[u32], w: usize, c: &Component) -> (Grid, [usize; 2]) {
    let [x0, y0, x1, y1] = c.bbox;
    let (gw, gh) = (x1 - x0 + 3, y1 - y0 + 3);
    let mut g = Grid::new(gw, gh);
    for y in y0..=y1 {
        let src = &labels[y * w + x0..=y * w + x1];
        let dst = &mut g.data[(y - y0 + 1) * gw + 1..][..src.len()];
        for (d, &l) in dst.iter_mut().zip(src) {
            *d = u8::from(l == c.label);
        }
    }
    fill_holes(&mut g);
    (g, [x0, y0])
}

/// Sets to 1 every 0 pixel not 4-connected to the grid's border.
fn fill_holes(g: &mut Grid) {
    let (w, h) = (g.w, g.h);
    // 0: background unvisited, 1: foreground, 2: background reached from the border.
    let mut stack: Vec<usize> = Vec::new();
    for x in 0..w {
        stack.push(x);
        stack.push((h - 1) * w + x);
    }
    for y in 0..h {
        stack.push(y * w);
        stack.push(y * w + w - 1);
    }
    while let Some(i) = stack.pop() {
        if g.data[i] != 0 {
            continue;
        }
        g.data[i] = 2;
        let (x, y) = (i % w, i / w);
        if x > 0 {
            stack.push(i - 1);
        }
        if x + 1 < w {
            stack.push(i + 1);
        }
        if y > 0 {
            stack.push(i - w);
        }
        if y + 1 < h {
            stack.push(i + w);
        }
    }
    for v in &mut g.data {
        *v = u8::from(*v != 2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> Grid {
        let w = rows[0].len();
        Grid {
            w,
            h: rows.len(),
            data: rows
                .iter()
                .flat_map(|r| r.bytes().map(|b| u8::from(b == b'#')))
                .collect(),
        }
    }

    #[test]
    fn otsu_splits_two_modes() {
        let mut hist = [0u32; 256];
        hist[3] = 1000;
        hist[5] = 800;
        hist[90] = 30;
        hist[110] = 20;
        let t = otsu(&hist);
        assert!(t > 5 && t <= 90, "{t}");
    }

    #[test]
    fn components_are_8_connected_and_holes_fill() {
        let g = grid(&[
            "#....", //
            ".#..#", //
            ".....", //
            "###..", //
            "#.#..", //
            "###..",
        ]);
        let (labels, comps) = components(&g);
        assert_eq!(comps.len(), 3);
        assert_eq!(comps[0].area, 2);
        let ring = comps.iter().find(|c| c.area == 8).unwrap();
        let (e, origin) = extract(&labels, g.w, ring);
        assert_eq!(origin, [0, 3]);
        assert_eq!((e.w, e.h), (5, 5));
        assert_eq!(e.data.iter().filter(|&&v| v == 1).count(), 9);
        assert_eq!(e.get(0, 0), 0);
    }

    #[test]
    fn closing_fills_a_one_pixel_gap() {
        let mut g = grid(&[
            "..........", //
            "..........", //
            "####.#####", //
            "####.#####", //
            "..........", //
            "..........",
        ]);
        close3(&mut g);
        assert_eq!(g.get(4, 2), 1);
        assert_eq!(g.get(4, 0), 0);
        assert_eq!(g.get(4, 4), 0);
    }
}
