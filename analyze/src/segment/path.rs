//! Ordering a skeleton: the skeleton pixels as a graph (8-neighbours, steps of 1 and about
//! sqrt 2, as integer weights 5 and 7), Dijkstra from the pixel nearest a start hint to the
//! farthest pixel, then from there to the farthest again: the longest geodesic path (the
//! skeleton's diameter, which drops every spur), returned end to end.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::mask::Grid;

const STEP: u32 = 5;
const DIAGONAL: u32 = 7;

/// Dijkstra over the skeleton from `start`: the distances (`u32::MAX` unreached) and the
/// predecessors.
fn dijkstra(g: &Grid, start: usize, dist: &mut [u32], pred: &mut [u32]) -> usize {
    dist.fill(u32::MAX);
    let w = g.w as isize;
    let mut heap = BinaryHeap::new();
    dist[start] = 0;
    pred[start] = start as u32;
    heap.push(Reverse((0u32, start)));
    let mut farthest = start;
    while let Some(Reverse((d, i))) = heap.pop() {
        if d > dist[i] {
            continue;
        }
        if d > dist[farthest] {
            farthest = i;
        }
        for (dx, dy) in [
            (-1, -1),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ] {
            let j = (i as isize + dy * w + dx) as usize;
            if g.data[j] == 0 {
                continue;
            }
            let nd = d + if dx != 0 && dy != 0 { DIAGONAL } else { STEP };
            if nd < dist[j] {
                dist[j] = nd;
                pred[j] = i as u32;
                heap.push(Reverse((nd, j)));
            }
        }
    }
    farthest
}

/// The longest geodesic path of the skeleton component containing the skeleton pixel nearest
/// to `hint` (grid coordinates), as grid pixels `(x, y)` from one end to the other; the end
/// found first (farthest from the hint) comes last. Empty if the grid has no skeleton pixel.
/// The grid must have a border of zeros.
pub(crate) fn longest_path(g: &Grid, hint: [f64; 2]) -> Vec<(usize, usize)> {
    let mut start = None;
    let mut best = f64::INFINITY;
    for (i, &v) in g.data.iter().enumerate() {
        if v == 0 {
            continue;
        }
        let (x, y) = ((i % g.w) as f64, (i / g.w) as f64);
        let d = (x - hint[0]).powi(2) + (y - hint[1]).powi(2);
        if d < best {
            best = d;
            start = Some(i);
        }
    }
    let Some(start) = start else {
        return Vec::new();
    };
    let mut dist = vec![u32::MAX; g.data.len()];
    let mut pred = vec![0u32; g.data.len()];
    let far = dijkstra(g, start, &mut dist, &mut pred);
    let other = dijkstra(g, far, &mut dist, &mut pred);
    let mut path = Vec::new();
    let mut i = other;
    loop {
        path.push((i % g.w, i / g.w));
        if i == far {
            break;
        }
        i = pred[i] as usize;
    }
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_longest_path_drops_spurs() {
        // A horizontal line from x = 2 to 20 at y = 5, a spur up at x = 10 of length 3.
        let mut g = Grid::new(24, 10);
        for x in 2..=20 {
            g.data[5 * 24 + x] = 1;
        }
        for y in 2..5 {
            g.data[y * 24 + 10] = 1;
        }
        let p = longest_path(&g, [3.0, 5.0]);
        assert_eq!(p.len(), 19);
        assert_eq!(p.last(), Some(&(20, 5)));
        assert_eq!(p.first(), Some(&(2, 5)));
        assert!(p.iter().all(|&(_, y)| y == 5));
        assert!(longest_path(&Grid::new(5, 5), [0.0, 0.0]).is_empty());
    }
}
