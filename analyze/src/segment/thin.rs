//! Thinning a binary grid to a one-pixel, 8-connected skeleton: Zhang–Suen (1984) with its two
//! sub-iterations as 256-entry lookup tables over the 8-neighbourhood code, run only over a
//! work list of border pixels (a pixel can only become deletable when a neighbour was deleted),
//! so the cost is proportional to the object's area rather than to passes x grid size.

use super::mask::Grid;

/// Neighbour offsets in code-bit order: P2 (north), P3 (north-east), P4 (east), P5, P6
/// (south), P7, P8 (west), P9 (north-west).
const OFFSETS: [(isize, isize); 8] = [
    (0, -1),
    (1, -1),
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
];

/// `TABLES[sub][code]`: whether a pixel with neighbourhood `code` is deleted in sub-iteration
/// `sub`.
const TABLES: [[bool; 256]; 2] = build_tables();

const fn bit(code: usize, k: usize) -> usize {
    (code >> k) & 1
}

const fn build_tables() -> [[bool; 256]; 2] {
    let mut t = [[false; 256]; 2];
    let mut code = 0usize;
    while code < 256 {
        let b = (code as u32).count_ones();
        let mut a = 0;
        let mut k = 0;
        while k < 8 {
            if bit(code, k) == 0 && bit(code, (k + 1) % 8) == 1 {
                a += 1;
            }
            k += 1;
        }
        if b >= 2 && b <= 6 && a == 1 {
            // P2 P4 P6 = 0 and P4 P6 P8 = 0.
            t[0][code] = bit(code, 0) * bit(code, 2) * bit(code, 4) == 0
                && bit(code, 2) * bit(code, 4) * bit(code, 6) == 0;
            // P2 P4 P8 = 0 and P2 P6 P8 = 0.
            t[1][code] = bit(code, 0) * bit(code, 2) * bit(code, 6) == 0
                && bit(code, 0) * bit(code, 4) * bit(code, 6) == 0;
        }
        code += 1;
    }
    t
}

#[inline]
fn code(g: &Grid, i: usize) -> usize {
    let w = g.w as isize;
    let mut c = 0usize;
    for (k, (dx, dy)) in OFFSETS.iter().enumerate() {
        let j = (i as isize + dy * w + dx) as usize;
        c |= usize::from(g.data[j] != 0) << k;
    }
    c
}

/// Thins `g` (0/1, with a border row and column of zeros all round) in place.
pub(crate) fn thin(g: &mut Grid) {
    let (w, h) = (g.w, g.h);
    if w < 3 || h < 3 {
        return;
    }
    // The work list: foreground pixels with a background 8-neighbour.
    let mut queued = vec![false; w * h];
    let mut list: Vec<usize> = Vec::new();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            if g.data[i] != 0 && code(g, i) != 0xFF {
                list.push(i);
                queued[i] = true;
            }
        }
    }
    let mut deleted: Vec<usize> = Vec::new();
    loop {
        let mut any = false;
        for table in &TABLES {
            deleted.clear();
            for &i in &list {
                if g.data[i] != 0 && table[code(g, i)] {
                    deleted.push(i);
                }
            }
            if deleted.is_empty() {
                continue;
            }
            any = true;
            for &i in &deleted {
                g.data[i] = 0;
            }
            // Keep the remaining list, add the foreground neighbours of deleted pixels.
            list.retain(|&i| {
                let keep = g.data[i] != 0;
                if !keep {
                    queued[i] = false;
                }
                keep
            });
            for &i in &deleted {
                for (dx, dy) in OFFSETS {
                    let j = (i as isize + dy * w as isize + dx) as usize;
                    if g.data[j] != 0 && !queued[j] {
                        queued[j] = true;
                        list.push(j);
                    }
                }
            }
        }
        if !any {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn full_scan_zhang_suen(g: &mut Grid) {
        loop {
            let mut any = false;
            for table in &TABLES {
                let del: Vec<usize> = (0..g.data.len())
                    .filter(|&i| {
                        let (x, y) = (i % g.w, i / g.w);
                        x > 0
                            && y > 0
                            && x + 1 < g.w
                            && y + 1 < g.h
                            && g.data[i] != 0
                            && table[code(g, i)]
                    })
                    .collect();
                any |= !del.is_empty();
                for i in del {
                    g.data[i] = 0;
                }
            }
            if !any {
                break;
            }
        }
    }

    fn disc_and_bar(w: usize, h: usize) -> Grid {
        let mut g = Grid::new(w, h);
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let (fx, fy) = (x as f64, y as f64);
                let bar = (fy - 0.3 * fx - 10.0).abs() < 4.0 && fx > 5.0 && fx < 70.0;
                let disc = (fx - 60.0).powi(2) + (fy - 40.0).powi(2) < 64.0;
                if bar || disc {
                    g.data[y * w + x] = 1;
                }
            }
        }
        g
    }

    #[test]
    fn the_work_list_gives_the_same_skeleton_as_full_scans() {
        let mut a = disc_and_bar(80, 60);
        let mut b = a.clone();
        thin(&mut a);
        full_scan_zhang_suen(&mut b);
        assert_eq!(a, b);
        let n = a.data.iter().filter(|&&v| v != 0).count();
        assert!(n > 50 && n < 120, "{n}");
    }

    #[test]
    fn a_thick_bar_thins_to_a_one_pixel_line() {
        let mut g = Grid::new(40, 12);
        for y in 3..9 {
            for x in 3..37 {
                g.data[y * 40 + x] = 1;
            }
        }
        thin(&mut g);
        for x in 8..32 {
            let col: usize = (0..12).map(|y| usize::from(g.get(x, y))).sum();
            assert_eq!(col, 1, "column {x}");
        }
    }
}
