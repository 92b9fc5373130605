//! Pushing the workspace's sampled bounds out to the reachable ones: a local search from the
//! extreme tips of each z bin.
//!
//! The greatest radius among uniform samples approaches the true greatest radius slowly (the
//! extreme lies at a corner of a 5-dimensional set of lengths and relative rotations, so the gap
//! shrinks about as `N^(-1/5)`: doubling the samples closes only an eighth of it). So, for each
//! bin and each bound, a (1+1) evolution strategy with the one-fifth success rule starts from
//! the most extreme configurations sampled in the bin and its two neighbours and keeps a step
//! only if the configuration stays admissible, its shooting converges, its tip stays in the bin
//! and its radius is further out (outer) or in (inner). Every bound it reports is the tip of an
//! admissible configuration in that bin, so the refined bounds are still inside the reachable
//! set, only closer to its edge.

use ctr_robot::{JointLimits, Model};
use rayon::prelude::*;

use super::workspace::Workspace;
use ctr_rng::Rng;

/// First random stream of the search (the sampling uses streams `0..chunks`).
const STREAM_BASE: u64 = 1 << 40;
/// Step scale of the lengths (mm) and of the rotations (rad) at multiplier 1.
const LENGTH_STEP_MM: f64 = 2.0;
const ANGLE_STEP_RAD: f64 = 0.2;
/// Growth of the step multiplier after a success, and its shrinking after a failure (the
/// one-fifth rule: four failures undo one success).
const GROW: f64 = 1.5;
/// The search from one start stops when its multiplier falls below this.
const MIN_MULTIPLIER: f64 = 1e-3;

/// The most extreme configuration seen so far in one bin, for one bound.
#[derive(Clone, Debug, PartialEq)]
pub struct Extreme {
    /// Its tip's radial distance (mm).
    pub r_mm: f64,
    /// Its joint values.
    pub q: Vec<f64>,
}

/// Which bound a search pushes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// The least radius (pushed in).
    Inner,
    /// The greatest radius (pushed out).
    Outer,
}

impl Bound {
    /// Whether radius `a` is further out (outer) or in (inner) than `b`.
    pub fn better(self, a: f64, b: f64) -> bool {
        match self {
            Bound::Inner => a < b,
            Bound::Outer => a > b,
        }
    }
}

/// Whether `q`'s lengths are admissible: `0 ≤ l_i ≤ L_i`, `l_i ≥ l_{i+1} + eps`.
pub(crate) fn admissible(q: &[f64], limits: &JointLimits) -> bool {
    let n = limits.tube_lengths_mm.len();
    let eps = limits.min_gap_mm;
    (0..n).all(|i| {
        let l = q[i];
        l >= 0.0 && l <= limits.tube_lengths_mm[i] && (i + 1 == n || l >= q[i + 1] + eps)
    })
}

/// The tip `(z, r)` of `q`, if its shooting converges.
fn tip(model: &Model, q: &[f64]) -> Option<(f64, f64)> {
    let shape = model.shape(q, None, &[]).ok()?;
    let t = shape.tip_mm;
    (shape.converged() && t.z.is_finite()).then(|| (t.z, t.x.hypot(t.y)))
}

/// Search `steps` evaluations from each of `starts` (which need not be in the bin
/// `[z_lo, z_hi)`) for a configuration whose tip is in the bin and more extreme for `bound`
/// than `best` (the bound so far, with the configuration that attains it if known), and keep
/// it there.
#[allow(clippy::too_many_arguments)]
pub fn refine_bin(
    model: &Model,
    limits: &JointLimits,
    (z_lo, z_hi): (f64, f64),
    bound: Bound,
    best: &mut (f64, Option<Vec<f64>>),
    starts: &[&[f64]],
    steps: u32,
    rng: &mut Rng,
) {
    let n = limits.tube_lengths_mm.len();
    let in_bin = |z: f64| z >= z_lo && z < z_hi;
    // How far a tip is from the bin (0 inside).
    let distance = |z: f64| (z_lo - z).max(z - z_hi).max(0.0);
    for start in starts {
        if start.len() != 2 * n {
            continue;
        }
        let Some(mut here) = tip(model, start) else {
            continue;
        };
        let mut q = start.to_vec();
        let mut multiplier = 1.0;
        for _ in 0..steps {
            if multiplier < MIN_MULTIPLIER {
                break;
            }
            let mut trial = q.clone();
            for (k, x) in trial.iter_mut().enumerate() {
                let scale = if k < n {
                    LENGTH_STEP_MM
                } else {
                    ANGLE_STEP_RAD
                };
                *x += multiplier * scale * rng.normal();
            }
            // A start outside the bin (a neighbour's) is first walked into it: until then a
            // step is kept when it brings the tip closer.
            let kept = admissible(&trial, limits)
                .then(|| tip(model, &trial))
                .flatten()
                .filter(|&(z, r)| {
                    let (d_new, d_old) = (distance(z), distance(here.0));
                    if d_old > 0.0 {
                        d_new < d_old
                    } else {
                        d_new == 0.0 && bound.better(r, here.1)
                    }
                });
            match kept {
                Some(t) => {
                    here = t;
                    q = trial;
                    if in_bin(here.0) && bound.better(here.1, best.0) {
                        *best = (here.1, Some(q.clone()));
                    }
                    multiplier *= GROW;
                }
                None => multiplier *= GROW.powf(-0.25),
            }
        }
    }
}

/// Refine the inner and outer bound of every bin of `ws` with tips (bin `k` is
/// `[z0 + k h, z0 + (k+1) h)`; `extremes` are the sampled extremes per bin):
/// first each bin from the sampled extremes of the bin and its neighbours (in parallel), then
/// two sweeps up the bins and down again, each bin starting from the best configuration of the bin
/// before it (the edge of the workspace changes little from one bin to the next, so a good
/// configuration for one bin leads to one for the next). Every bin and pass has its own random
/// stream of `seed`, so the result does not depend on the thread count.
pub fn refine_bounds(
    model: &Model,
    limits: &JointLimits,
    ws: &mut Workspace,
    extremes: &[(Option<Extreme>, Option<Extreme>)],
    steps: u32,
    seed: u64,
) {
    let (z0_mm, bin_mm) = (ws.z0_mm, ws.bin_mm);
    let tips = &ws.tips;
    let bins = tips.len();
    if steps == 0 || bins == 0 {
        return;
    }
    let z_range = |k: usize| (z0_mm + k as f64 * bin_mm, z0_mm + (k + 1) as f64 * bin_mm);
    for (bound, values) in [
        (Bound::Inner, &mut ws.inner_mm),
        (Bound::Outer, &mut ws.outer_mm),
    ] {
        let side = |e: &(Option<Extreme>, Option<Extreme>)| match bound {
            Bound::Inner => e.0.as_ref().map(|x| x.q.clone()),
            Bound::Outer => e.1.as_ref().map(|x| x.q.clone()),
        };
        let which = u64::from(bound == Bound::Outer);
        let stream = |pass: u64, k: usize| STREAM_BASE + 16 * k as u64 + 2 * pass + which;
        // Pass 0: every bin from the samples around it.
        let mut best: Vec<(f64, Option<Vec<f64>>)> = (0..bins)
            .into_par_iter()
            .map(|k| {
                let mut best = (values[k], None);
                if tips[k] == 0 {
                    return best;
                }
                let starts: Vec<Vec<f64>> = (k.saturating_sub(1)..(k + 2).min(bins))
                    .filter_map(|j| extremes.get(j).and_then(side))
                    .collect();
                let starts: Vec<&[f64]> = starts.iter().map(Vec::as_slice).collect();
                let mut rng = Rng::new(seed, stream(0, k));
                refine_bin(
                    model,
                    limits,
                    z_range(k),
                    bound,
                    &mut best,
                    &starts,
                    steps,
                    &mut rng,
                );
                best
            })
            .collect();
        // Passes 1 to 4: up the bins, down, up and down again.
        let up: Vec<(usize, usize)> = (1..bins).map(|k| (k - 1, k)).collect();
        let down: Vec<(usize, usize)> = (0..bins - 1).rev().map(|k| (k + 1, k)).collect();
        for (pass, order) in [(1, &up), (2, &down), (3, &up), (4, &down)] {
            for &(from, k) in order {
                if tips[k] == 0 {
                    continue;
                }
                let Some(start) = best[from].1.clone() else {
                    continue;
                };
                let mut rng = Rng::new(seed, stream(pass, k));
                refine_bin(
                    model,
                    limits,
                    z_range(k),
                    bound,
                    &mut best[k],
                    &[&start],
                    steps,
                    &mut rng,
                );
            }
        }
        for (v, (b, _)) in values.iter_mut().zip(best) {
            *v = b;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ctr_robot::{KinematicsSettings, TubeSet};

    #[test]
    fn the_search_only_improves_and_stays_reachable() {
        let tube_set = TubeSet::builtin("1").unwrap();
        let limits = JointLimits::new(&tube_set);
        let model = Model::new(tube_set, KinematicsSettings::default()).unwrap();
        // A start with the tubes' curvatures partly opposed: far from the greatest radius.
        let q = vec![100.0, 80.0, 40.0, 0.0, 1.5, 0.5];
        let (z, r) = tip(&model, &q).unwrap();
        let q = q.as_slice();
        let bin = (z.floor(), z.floor() + 1.0);
        let run = |bound: Bound, starts: &[&[f64]], steps: u32, stream: u64| {
            let mut best = (r, None);
            let mut rng = Rng::new(1, stream);
            refine_bin(
                &model, &limits, bin, bound, &mut best, starts, steps, &mut rng,
            );
            best
        };
        for (bound, stream) in [(Bound::Outer, 0), (Bound::Inner, 1)] {
            let (found, at) = run(bound, &[q], 300, stream);
            assert!(
                bound.better(found, r) && (found - r).abs() > 1.0,
                "{found} vs {r}"
            );
            // The bound is the tip of an admissible configuration in the bin.
            let at = at.unwrap();
            assert!(admissible(&at, &limits));
            let (z_at, r_at) = tip(&model, &at).unwrap();
            assert!(z_at >= bin.0 && z_at < bin.1, "{z_at}");
            assert_eq!(r_at, found);
        }
        // Nothing to start from, or no steps: the bound as it was.
        assert_eq!(run(Bound::Outer, &[], 300, 2), (r, None));
        assert_eq!(run(Bound::Outer, &[q], 0, 2), (r, None));
    }

    #[test]
    fn admissibility_is_the_joint_limits() {
        let limits = JointLimits {
            tube_lengths_mm: vec![100.0, 80.0, 40.0],
            min_gap_mm: 1.0,
        };
        assert!(admissible(&[50.0, 49.0, 38.0, 0.0, 0.0, 0.0], &limits));
        assert!(!admissible(&[50.0, 49.5, 38.0, 0.0, 0.0, 0.0], &limits));
        assert!(!admissible(&[50.0, 49.0, 48.0, 0.0, 0.0, 0.0], &limits));
        assert!(!admissible(&[101.0, 49.0, 48.0, 0.0, 0.0, 0.0], &limits));
        assert!(!admissible(&[50.0, 49.0, -0.1, 0.0, 0.0, 0.0], &limits));
        assert!(Bound::Outer.better(2.0, 1.0) && Bound::Inner.better(1.0, 2.0));
    }
}
