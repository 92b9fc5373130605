//! The robot's tip workspace (the paper's ref. \[26\], Section IV-A, with conventions.md): joint
//! values drawn uniformly over the admissible joint set, their tips tabulated per 1 mm z bin as
//! the least and greatest radial distance from the workspace axis, the conservative containment
//! rule the paths are checked with, and a JSON cache of the result keyed by a fingerprint of the
//! tube set, the limits and the settings.
//!
//! The kinematics are rotationally symmetric about z (adding one angle to every `a_i` rotates
//! the shape about z), so the workspace is a solid of revolution about the z axis: its centre
//! is `c_xy = (0, 0)` and at each height it is the annulus `inner(z) ≤ ‖p_xy‖ ≤ outer(z)`.
//!
//! **Sampling.** Lengths are uniform over the admissible set `0 ≤ l_i ≤ L_i`,
//! `l_i ≥ l_{i+1} + eps` (drawn uniformly in the box that set implies and rejected outside it),
//! rotations uniform in `[−π, π)`. Tips whose shooting does not converge are left out.
//!
//! **Refinement.** The greatest (least) radius among uniform samples closes in on the reachable
//! one only slowly, so each bin's bounds are then pushed outwards by a local search from the
//! most extreme configurations sampled in and next to it ([`super::refine`]); every refined
//! bound is the tip of an admissible configuration in its bin. `refine_steps = 0` keeps the
//! plain sampled bounds.
//!
//! **Bins.** Bin `k` holds the tips with `z ∈ [k h, (k + 1) h)` (`h` = [`Workspace::bin_mm`],
//! 1 mm by default; the grid is anchored at the insertion point `z = 0`, so workspaces of
//! different sample counts share their bins). Each bin keeps its tip count and the least and
//! greatest radius among its tips; nothing is interpolated.
//!
//! **Containment** ([`Workspace::contains`], [`Workspace::bounds_at`]): a point is inside only
//! if its height is within the sampled `[z_min, z_max]`, its bin and both neighbouring bins hold
//! tips, and its radius is within the bounds of all three; nothing is interpolated. A bin's
//! bound is the most extreme radius found anywhere in its 1 mm of height, so on its own it
//! overstates the reach at heights where the bound is smaller (it changes by up to several
//! millimetres per bin near the top and the base). Where the bound changes monotonically over
//! three bins, the true bound at any height of the middle bin is at least the smaller of its
//! neighbours', so the intersection keeps the point inside the reachable set; the lowest and
//! the highest bin are never a middle bin, so they are outside. The bounds themselves are tips
//! of admissible configurations. (Intersecting only sparse bins, as first planned, let first
//! waypoints near the base and targets in the top bin lie beyond the reach: on 1000 paths of
//! tube set 2, DLS then missed its 0.15 mm goal on 39 paths, against 6 under this rule.)
//!
//! ```no_run
//! use ctr_replay::paths::{Workspace, WorkspaceSettings, default_cache_dir};
//! use ctr_robot::{JointLimits, TubeSet};
//!
//! let tube_set = TubeSet::load("1")?;
//! let limits = JointLimits::new(&tube_set);
//! let cache = default_cache_dir();
//! let ws = Workspace::load_or_compute(&tube_set, &limits, &WorkspaceSettings::default(),
//!     cache.as_deref())?;
//! println!("z in [{}, {}] mm; bounds at 100 mm: {:?}", ws.z_min_mm, ws.z_max_mm,
//!     ws.bounds_at(100.0));
//! # Ok::<(), ctr_replay::ReplayError>(())
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ctr_robot::{JointLimits, KinematicsSettings, Model, TubeSet};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::refine::{Bound, Extreme, admissible, refine_bounds};
use crate::error::{ReplayError, Result};
use ctr_rng::Rng;

/// Version of the workspace computation and cache format; part of the fingerprint, so a change
/// of method invalidates old cache files.
const FORMAT_VERSION: &str =
    "ctr-workspace v2 (uniform admissible set, fixed bins, refined by two sweeps)";
/// Joint samples per parallel chunk (each chunk has its own random stream, so the result does
/// not depend on the thread count).
const CHUNK_SAMPLES: usize = 1024;
/// Consecutive rejected length draws after which the admissible set is taken to have no volume.
const MAX_REJECTIONS: u32 = 100_000;
/// A bin with fewer tips than this is sparse: its sampled bounds are too few to compare between
/// sample counts ([`super::convergence`]).
pub const SPARSE_BIN_TIPS: u32 = 20;

/// How the workspace is sampled. Every field has a documented default; a partial table loads
/// with the rest defaulted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorkspaceSettings {
    /// Admissible joint configurations sampled. Default [`WorkspaceSettings::DEFAULT_SAMPLES`].
    pub samples: usize,
    /// Height of a z bin (mm). Default 1 mm.
    pub bin_mm: f64,
    /// Seed of the joint samples and of the refinement. Default 1.
    pub seed: u64,
    /// Evaluations of the local search per start, bin and bound ([`super::refine`]); 0 keeps
    /// the plain sampled bounds. Default [`WorkspaceSettings::DEFAULT_REFINE_STEPS`].
    pub refine_steps: u32,
}

impl Default for WorkspaceSettings {
    fn default() -> Self {
        Self {
            samples: Self::DEFAULT_SAMPLES,
            bin_mm: 1.0,
            seed: 1,
            refine_steps: Self::DEFAULT_REFINE_STEPS,
        }
    }
}

impl WorkspaceSettings {
    /// The fewest samples accepted.
    pub const MIN_SAMPLES: usize = 100;
    /// The default sample count: where the refined bounds stop moving (README, "The
    /// simulation study", and `ctr-replay workspace`: from 400 000 to 800 000 samples the outer
    /// bound moves by at most 0.26 mm on tube set 1, in 1 of 168 bins more than 0.2 mm, and by
    /// at most 0.19 mm on tube set 2).
    pub const DEFAULT_SAMPLES: usize = 400_000;
    /// The default evaluations of the local search per start, bin, bound and pass.
    pub const DEFAULT_REFINE_STEPS: u32 = 300;

    /// Check every field.
    ///
    /// # Errors
    ///
    /// [`ReplayError::BadSetting`] if `samples < 100` or `bin_mm` is not positive and finite.
    pub fn validate(&self) -> Result<()> {
        if self.samples < Self::MIN_SAMPLES {
            return Err(ReplayError::bad_setting(
                "workspace.samples",
                format!("{} must be at least {}", self.samples, Self::MIN_SAMPLES),
            ));
        }
        if !(self.bin_mm.is_finite() && self.bin_mm > 0.0) {
            return Err(ReplayError::bad_setting(
                "workspace.bin_mm",
                format!("{} must be positive", self.bin_mm),
            ));
        }
        Ok(())
    }
}

/// The tip workspace: per z bin, the tips sampled there and their least and greatest distance
/// from the axis through `center_xy_mm`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Workspace {
    /// Lowest sampled tip height (mm).
    pub z_min_mm: f64,
    /// Highest sampled tip height (mm).
    pub z_max_mm: f64,
    /// Height of each bin (mm).
    pub bin_mm: f64,
    /// Lower edge of the first bin (mm): `⌊z_min / bin_mm⌋ · bin_mm`.
    pub z0_mm: f64,
    /// Tips per bin, lowest bin first.
    pub tips: Vec<u32>,
    /// Least radial distance per bin, lowest bin first (mm); 0 in a bin without tips.
    pub inner_mm: Vec<f64>,
    /// Greatest radial distance per bin, lowest bin first (mm); 0 in a bin without tips.
    pub outer_mm: Vec<f64>,
    /// The workspace axis in the x-y plane, `c_xy` (mm): the z axis, `(0, 0)`.
    pub center_xy_mm: [f64; 2],
    /// Tips tabulated (the converged ones among the joint samples).
    pub samples: usize,
    /// What it was computed with (`settings.samples` joint samples were drawn).
    pub settings: WorkspaceSettings,
    /// Fingerprint of what the workspace was computed from (see [`Workspace::fingerprint_of`]).
    pub fingerprint: u64,
}

impl Workspace {
    /// Sample `settings.samples` admissible joint configurations (see the module
    /// documentation), compute their tips with the default kinematics settings, and tabulate
    /// them per z bin.
    ///
    /// # Errors
    ///
    /// [`ReplayError::BadSetting`] for bad settings, or limits that do not match the tube set
    /// or leave no admissible lengths; [`ReplayError::Robot`] from the model;
    /// [`ReplayError::Paths`] if fewer than two tips converged or they span no height.
    pub fn compute(
        tube_set: &TubeSet,
        limits: &JointLimits,
        settings: &WorkspaceSettings,
    ) -> Result<Workspace> {
        settings.validate()?;
        check_limits(tube_set, limits)?;
        let model = Model::new(tube_set.clone(), KinematicsSettings::default())?;
        let chunks = settings.samples.div_ceil(CHUNK_SAMPLES);
        let h = settings.bin_mm;
        let parts: Vec<Chunk> = (0..chunks)
            .into_par_iter()
            .map(|k| {
                let count = CHUNK_SAMPLES.min(settings.samples - k * CHUNK_SAMPLES);
                sample_chunk(&model, limits, h, settings.seed, k as u64, count)
            })
            .collect::<Result<_>>()?;
        let mut tips = Vec::with_capacity(settings.samples);
        let mut extremes = Extremes::new();
        for part in parts {
            tips.extend(part.tips);
            merge_extremes(&mut extremes, part.extremes);
        }
        let fingerprint = Self::fingerprint_of(tube_set, limits, settings);
        let mut ws = tabulate(&tips, settings, fingerprint)?;
        // Bin k of the workspace is grid bin first + k.
        let first = (ws.z0_mm / h).round() as i64;
        let per_bin: Vec<(Option<Extreme>, Option<Extreme>)> = (0..ws.bins())
            .map(|k| extremes.remove(&(first + k as i64)).unwrap_or((None, None)))
            .collect();
        refine_bounds(
            &model,
            limits,
            &mut ws,
            &per_bin,
            settings.refine_steps,
            settings.seed,
        );
        Ok(ws)
    }

    /// [`Workspace::compute`], cached: with `cache_dir`, the workspace is read from
    /// `cache_dir/workspace-<fingerprint>.json` when that file holds a consistent workspace with
    /// the same fingerprint; otherwise it is computed and the file (re)written. A corrupt or
    /// mismatched file is recomputed and overwritten. Without `cache_dir`, always computes.
    ///
    /// # Errors
    ///
    /// Those of [`Workspace::compute`], and [`ReplayError::Io`] if the cache directory or file
    /// cannot be written.
    pub fn load_or_compute(
        tube_set: &TubeSet,
        limits: &JointLimits,
        settings: &WorkspaceSettings,
        cache_dir: Option<&Path>,
    ) -> Result<Workspace> {
        settings.validate()?;
        let Some(dir) = cache_dir else {
            return Self::compute(tube_set, limits, settings);
        };
        let fingerprint = Self::fingerprint_of(tube_set, limits, settings);
        let path = Self::cache_path(dir, fingerprint);
        if let Some(ws) = read_cached(&path, fingerprint) {
            return Ok(ws);
        }
        let ws = Self::compute(tube_set, limits, settings)?;
        write_cache(dir, &path, &ws)?;
        Ok(ws)
    }

    /// The cache file for `fingerprint` in `dir`: `workspace-<16 hex digits>.json`.
    pub fn cache_path(dir: &Path, fingerprint: u64) -> PathBuf {
        dir.join(format!("workspace-{fingerprint:016x}.json"))
    }

    /// FNV-1a 64 of a format version, `tube_set.to_toml()`, the limits, the default kinematics
    /// settings and `settings`: what a cached workspace must match.
    pub fn fingerprint_of(
        tube_set: &TubeSet,
        limits: &JointLimits,
        settings: &WorkspaceSettings,
    ) -> u64 {
        let mut h = ctr_rng::Fnv1a::new();
        h.write_field(FORMAT_VERSION.as_bytes());
        h.write_field(tube_set.to_toml().as_bytes());
        h.write_field(&(limits.tube_lengths_mm.len() as u64).to_le_bytes());
        for l in &limits.tube_lengths_mm {
            h.write_field(&l.to_bits().to_le_bytes());
        }
        h.write_field(&limits.min_gap_mm.to_bits().to_le_bytes());
        h.write_field(
            serde_json::to_string(&KinematicsSettings::default())
                .unwrap_or_default()
                .as_bytes(),
        );
        h.write_field(&(settings.samples as u64).to_le_bytes());
        h.write_field(&settings.bin_mm.to_bits().to_le_bytes());
        h.write_field(&settings.seed.to_le_bytes());
        h.write_field(&settings.refine_steps.to_le_bytes());
        h.finish()
    }

    /// Number of z bins.
    pub fn bins(&self) -> usize {
        self.tips.len()
    }

    /// The height of the centre of every bin (mm), lowest first.
    pub fn bin_centers_mm(&self) -> Vec<f64> {
        (0..self.bins())
            .map(|k| self.z0_mm + (k as f64 + 0.5) * self.bin_mm)
            .collect()
    }

    /// The bin holding height `z_mm`: `⌊(z − z0) / bin_mm⌋`, or `None` outside the sampled
    /// `[z_min, z_max]`.
    pub fn bin_of(&self, z_mm: f64) -> Option<usize> {
        if !(z_mm >= self.z_min_mm && z_mm <= self.z_max_mm && self.bin_mm > 0.0) {
            return None;
        }
        let k = bin_index(z_mm, self.z0_mm, self.bin_mm)?;
        (k < self.bins()).then_some(k)
    }

    /// The greatest outer bound over all bins (mm).
    pub fn max_outer_mm(&self) -> f64 {
        self.outer_mm.iter().copied().fold(0.0, f64::max)
    }

    /// `(inner, outer)` radial bounds at height `z_mm` (mm) under the containment rule of the
    /// module documentation: the bounds of its bin intersected with those of both neighbouring
    /// bins. `None` outside `[z_min, z_max]`, where the bin or a neighbour holds no tips (the
    /// lowest and the highest bin among them), or where the intersection is empty.
    pub fn bounds_at(&self, z_mm: f64) -> Option<(f64, f64)> {
        let k = self.bin_of(z_mm)?;
        let below = self.sampled_bounds(k.checked_sub(1)?)?;
        let own = self.sampled_bounds(k)?;
        let above = self.sampled_bounds(k + 1)?;
        let inner = own.0.max(below.0).max(above.0);
        let outer = own.1.min(below.1).min(above.1);
        (inner <= outer).then_some((inner, outer))
    }

    /// The sampled bounds of bin `k`, if it exists and holds tips.
    fn sampled_bounds(&self, k: usize) -> Option<(f64, f64)> {
        let tips = *self.tips.get(k)?;
        (tips > 0).then(|| (self.inner_mm[k], self.outer_mm[k]))
    }

    /// The distance of `p_mm` from the workspace axis (mm).
    pub fn radial_distance_mm(&self, p_mm: [f64; 3]) -> f64 {
        (p_mm[0] - self.center_xy_mm[0]).hypot(p_mm[1] - self.center_xy_mm[1])
    }

    /// Whether `p_mm` is inside under the containment rule: its radial distance within
    /// [`Workspace::bounds_at`] its height.
    pub fn contains(&self, p_mm: [f64; 3]) -> bool {
        match self.bounds_at(p_mm[2]) {
            Some((inner, outer)) => {
                let r = self.radial_distance_mm(p_mm);
                r >= inner && r <= outer
            }
            None => false,
        }
    }

    /// Whether the fields are consistent (used on cache files): bins present, equal lengths,
    /// finite values, `0 ≤ inner ≤ outer` in bins with tips, the tips adding up to `samples`,
    /// and the bins covering `[z_min, z_max]` from `z0`.
    pub fn is_consistent(&self) -> bool {
        let n = self.tips.len();
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        n > 0
            && self.inner_mm.len() == n
            && self.outer_mm.len() == n
            && finite(&self.inner_mm)
            && finite(&self.outer_mm)
            && self.center_xy_mm.iter().all(|x| x.is_finite())
            && (0..n).all(|k| {
                self.tips[k] == 0
                    || (self.inner_mm[k] >= 0.0 && self.inner_mm[k] <= self.outer_mm[k])
            })
            && self.tips.iter().map(|&t| t as usize).sum::<usize>() == self.samples
            && self.z_min_mm.is_finite()
            && self.z_max_mm.is_finite()
            && self.z_max_mm > self.z_min_mm
            && self.bin_mm.is_finite()
            && self.bin_mm > 0.0
            && self.z0_mm.is_finite()
            && bin_index(self.z_min_mm, self.z0_mm, self.bin_mm) == Some(0)
            && bin_index(self.z_max_mm, self.z0_mm, self.bin_mm) == Some(n - 1)
    }
}

/// `⌊(z − z0) / h⌋` when that is a bin index (not negative, finite).
fn bin_index(z_mm: f64, z0_mm: f64, bin_mm: f64) -> Option<usize> {
    let k = ((z_mm - z0_mm) / bin_mm).floor();
    (k.is_finite() && k >= 0.0 && k < u32::MAX as f64).then_some(k as usize)
}

/// `$XDG_CACHE_HOME/ctr-toolchain`, else `$HOME/.cache/ctr-toolchain`, else `None`.
/// (A relative or empty `XDG_CACHE_HOME` is ignored, as the XDG specification says.)
pub fn default_cache_dir() -> Option<PathBuf> {
    let xdg = std::env::var_os("XDG_CACHE_HOME").map(PathBuf::from);
    if let Some(dir) = xdg.filter(|d| d.is_absolute()) {
        return Some(dir.join("ctr-toolchain"));
    }
    let home = std::env::var_os("HOME").map(PathBuf::from);
    home.filter(|h| !h.as_os_str().is_empty())
        .map(|h| h.join(".cache").join("ctr-toolchain"))
}

/// The limits must match the tube set and leave admissible lengths: `L_i ≥ (n − i) eps`.
fn check_limits(tube_set: &TubeSet, limits: &JointLimits) -> Result<()> {
    let n = tube_set.len();
    if limits.tube_lengths_mm.len() != n {
        return Err(ReplayError::bad_setting(
            "limits",
            format!(
                "joint limits for {} tubes, but the tube set has {n}",
                limits.tube_lengths_mm.len()
            ),
        ));
    }
    let eps = limits.min_gap_mm;
    if !(eps.is_finite() && eps >= 0.0) {
        return Err(ReplayError::bad_setting(
            "limits.min_gap_mm",
            format!("{eps} must be non-negative"),
        ));
    }
    for (i, &len) in limits.tube_lengths_mm.iter().enumerate() {
        let least = (n - 1 - i) as f64 * eps;
        if !(len.is_finite() && len >= least) {
            return Err(ReplayError::bad_setting(
                "limits",
                format!(
                    "tube {} of length {len} mm cannot keep {eps} mm gaps to the {} tubes \
                     outside it",
                    i + 1,
                    n - 1 - i
                ),
            ));
        }
    }
    Ok(())
}

/// The box the admissible lengths lie in: `l_i ∈ [(n−1−i) eps, min_{j≤i} (L_j − (i−j) eps)]`
/// (each tube end is at least `eps` beyond the next one out, which is not below 0, and at least
/// `eps` short of the one in, which is not beyond its length).
fn length_box(limits: &JointLimits) -> Vec<(f64, f64)> {
    let n = limits.tube_lengths_mm.len();
    let eps = limits.min_gap_mm;
    let mut hi_prev = f64::INFINITY;
    (0..n)
        .map(|i| {
            let lo = (n - 1 - i) as f64 * eps;
            let hi = limits.tube_lengths_mm[i].min(hi_prev - eps);
            hi_prev = hi;
            (lo, hi.max(lo))
        })
        .collect()
}

/// Joint values uniform over the admissible set of `limits` (see the module documentation):
/// lengths uniform in [`length_box`] until they keep the gaps, rotations uniform in `[−π, π)`.
///
/// # Errors
///
/// [`ReplayError::BadSetting`] if [`MAX_REJECTIONS`] draws in a row miss the admissible set
/// (it has no volume).
fn sample_joints(rng: &mut Rng, limits: &JointLimits, boxed: &[(f64, f64)]) -> Result<Vec<f64>> {
    let n = boxed.len();
    let eps = limits.min_gap_mm;
    let mut q = vec![0.0; 2 * n];
    let mut rejections = 0;
    loop {
        for (l, &(lo, hi)) in q.iter_mut().zip(boxed) {
            *l = rng.range(lo, hi);
        }
        // The box keeps every length within its limits; only the gaps can fail.
        if admissible(&q, limits) {
            break;
        }
        rejections += 1;
        if rejections >= MAX_REJECTIONS {
            return Err(ReplayError::bad_setting(
                "limits",
                format!(
                    "{MAX_REJECTIONS} random lengths in a row miss the admissible set of \
                     lengths {:?} mm with {eps} mm gaps: it has no volume",
                    limits.tube_lengths_mm
                ),
            ));
        }
    }
    for a in &mut q[n..] {
        *a = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
    }
    Ok(q)
}

/// Per grid bin `⌊z / bin_mm⌋`: the configurations with the least and the greatest tip radius.
type Extremes = BTreeMap<i64, (Option<Extreme>, Option<Extreme>)>;

/// One chunk of samples: `(z, r)` of every converged tip, and the extremes per grid bin.
struct Chunk {
    tips: Vec<(f64, f64)>,
    extremes: Extremes,
}

/// Keep `candidate` in `slot` if it is more extreme for `bound`.
fn keep_extreme(slot: &mut Option<Extreme>, candidate: Extreme, bound: Bound) {
    let better = slot
        .as_ref()
        .is_none_or(|e| bound.better(candidate.r_mm, e.r_mm));
    if better {
        *slot = Some(candidate);
    }
}

/// Merge the extremes of a later chunk into `into` (ties keep the earlier chunk's).
fn merge_extremes(into: &mut Extremes, from: Extremes) {
    for (g, (lo, hi)) in from {
        let slot = into.entry(g).or_insert((None, None));
        if let Some(lo) = lo {
            keep_extreme(&mut slot.0, lo, Bound::Inner);
        }
        if let Some(hi) = hi {
            keep_extreme(&mut slot.1, hi, Bound::Outer);
        }
    }
}

/// `count` samples of stream `stream`.
fn sample_chunk(
    model: &Model,
    limits: &JointLimits,
    bin_mm: f64,
    seed: u64,
    stream: u64,
    count: usize,
) -> Result<Chunk> {
    let mut rng = Rng::new(seed, stream);
    let boxed = length_box(limits);
    let mut tips = Vec::with_capacity(count);
    let mut extremes = Extremes::new();
    for _ in 0..count {
        let q = sample_joints(&mut rng, limits, &boxed)?;
        limits.check(&q)?;
        let shape = model.shape(&q, None, &[])?;
        if shape.converged() {
            let t = shape.tip_mm;
            let (z, r) = (t.z, t.x.hypot(t.y));
            if !(z.is_finite() && r.is_finite()) {
                continue;
            }
            tips.push((z, r));
            let g = (z / bin_mm).floor() as i64;
            let slot = extremes.entry(g).or_insert((None, None));
            let e = Extreme { r_mm: r, q };
            keep_extreme(&mut slot.0, e.clone(), Bound::Inner);
            keep_extreme(&mut slot.1, e, Bound::Outer);
        }
    }
    Ok(Chunk { tips, extremes })
}

/// Bin `(z, r)` tips into a workspace with bins of `settings.bin_mm` anchored at `z = 0`
/// (`settings` are recorded as what it was computed with).
fn tabulate(
    tips: &[(f64, f64)],
    settings: &WorkspaceSettings,
    fingerprint: u64,
) -> Result<Workspace> {
    let bin_mm = settings.bin_mm;
    let tips: Vec<(f64, f64)> = tips
        .iter()
        .copied()
        .filter(|(z, r)| z.is_finite() && r.is_finite())
        .collect();
    if tips.len() < 2 {
        return Err(ReplayError::Paths(format!(
            "workspace: only {} sampled tips converged",
            tips.len()
        )));
    }
    let z_min = tips.iter().map(|t| t.0).fold(f64::INFINITY, f64::min);
    let z_max = tips.iter().map(|t| t.0).fold(f64::NEG_INFINITY, f64::max);
    if z_max - z_min <= 1e-9 {
        return Err(ReplayError::Paths(format!(
            "workspace: every sampled tip is at z = {z_min} mm"
        )));
    }
    let z0 = (z_min / bin_mm).floor() * bin_mm;
    let index = |z: f64| {
        bin_index(z, z0, bin_mm).ok_or_else(|| {
            ReplayError::Paths(format!(
                "workspace: z = {z} mm is too far from z0 = {z0} mm for bins of {bin_mm} mm"
            ))
        })
    };
    let bins = index(z_max)? + 1;
    if index(z_min)? != 0 {
        return Err(ReplayError::Paths(format!(
            "workspace: z_min = {z_min} mm is not in the first bin from {z0} mm"
        )));
    }
    let mut count = vec![0u32; bins];
    let mut inner = vec![f64::INFINITY; bins];
    let mut outer = vec![f64::NEG_INFINITY; bins];
    for &(z, r) in &tips {
        let k = index(z)?.min(bins - 1);
        count[k] += 1;
        inner[k] = inner[k].min(r);
        outer[k] = outer[k].max(r);
    }
    for k in 0..bins {
        if count[k] == 0 {
            inner[k] = 0.0;
            outer[k] = 0.0;
        }
    }
    Ok(Workspace {
        z_min_mm: z_min,
        z_max_mm: z_max,
        bin_mm,
        z0_mm: z0,
        tips: count,
        inner_mm: inner,
        outer_mm: outer,
        center_xy_mm: [0.0, 0.0],
        samples: tips.len(),
        settings: *settings,
        fingerprint,
    })
}

/// The cached workspace at `path`, if the file exists, parses, is consistent and matches.
fn read_cached(path: &Path, fingerprint: u64) -> Option<Workspace> {
    let text = std::fs::read_to_string(path).ok()?;
    let ws: Workspace = serde_json::from_str(&text).ok()?;
    (ws.fingerprint == fingerprint && ws.is_consistent()).then_some(ws)
}

/// Write `ws` to `path` in `dir` through a temporary file and a rename, so that a reader never
/// sees half a file.
fn write_cache(dir: &Path, path: &Path, ws: &Workspace) -> Result<()> {
    let io = |what: String| move |source| ReplayError::Io { what, source };
    std::fs::create_dir_all(dir).map_err(io(format!(
        "creating the workspace cache directory {}",
        dir.display()
    )))?;
    let text = serde_json::to_string(ws).map_err(|e| {
        ReplayError::Paths(format!("workspace: cannot serialise the cache file: {e}"))
    })?;
    let tmp = path.with_extension(format!("json.tmp-{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(io(format!("writing {}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(io(format!("renaming {} into place", tmp.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> WorkspaceSettings {
        WorkspaceSettings {
            samples: 5_000,
            refine_steps: 0,
            ..WorkspaceSettings::default()
        }
    }

    fn set(name: &str) -> (TubeSet, JointLimits) {
        let t = TubeSet::builtin(name).unwrap();
        let l = JointLimits::new(&t);
        (t, l)
    }

    #[test]
    fn settings_are_validated_and_default_from_partial_json() {
        assert!(WorkspaceSettings::default().validate().is_ok());
        let s: WorkspaceSettings = serde_json::from_str(r#"{"seed": 9}"#).unwrap();
        assert_eq!(s.samples, WorkspaceSettings::DEFAULT_SAMPLES);
        assert_eq!(s.seed, 9);
        let bad = |s: WorkspaceSettings| s.validate().is_err();
        assert!(bad(WorkspaceSettings {
            samples: 10,
            ..small()
        }));
        assert!(bad(WorkspaceSettings {
            bin_mm: 0.0,
            ..small()
        }));
        assert!(bad(WorkspaceSettings {
            bin_mm: f64::NAN,
            ..small()
        }));
        assert!(serde_json::from_str::<WorkspaceSettings>(r#"{"sample": 9}"#).is_err());
    }

    #[test]
    fn the_length_box_is_implied_by_the_limits() {
        let (_, limits) = set("1");
        // L = 177, 121, 65; eps = 1.
        assert_eq!(
            length_box(&limits),
            vec![(2.0, 177.0), (1.0, 121.0), (0.0, 65.0)]
        );
        let tight = JointLimits {
            tube_lengths_mm: vec![50.0, 80.0, 90.0],
            min_gap_mm: 2.0,
        };
        assert_eq!(
            length_box(&tight),
            vec![(4.0, 50.0), (2.0, 48.0), (0.0, 46.0)]
        );
    }

    /// With `L_1 = L_2 = L_3 = L` and no gap the admissible lengths are the simplex
    /// `L ≥ l1 ≥ l2 ≥ l3 ≥ 0`, where (uniformly) `l1` has density `3 l1² / L³`, `l3` density
    /// `3 (L − l3)² / L³` and `l2` mean `L / 2`: `P(l1 < L/2) = P(l3 > L/2) = 1/8`. (Drawing
    /// the lengths one after another, `l1` first, would give `P(l1 < L/2) = 1/2`.)
    #[test]
    fn joint_samples_are_uniform_over_the_admissible_set() {
        let limits = JointLimits {
            tube_lengths_mm: vec![100.0; 3],
            min_gap_mm: 0.0,
        };
        let boxed = length_box(&limits);
        let mut rng = Rng::new(3, 0);
        let n = 40_000;
        let (mut low_l1, mut high_l3, mut sum_l2) = (0, 0, 0.0);
        let mut angles = [0usize; 4];
        for _ in 0..n {
            let q = sample_joints(&mut rng, &limits, &boxed).unwrap();
            limits.check(&q).unwrap();
            low_l1 += usize::from(q[0] < 50.0);
            high_l3 += usize::from(q[2] > 50.0);
            sum_l2 += q[1];
            let quadrant = ((q[3] + std::f64::consts::PI) / std::f64::consts::FRAC_PI_2) as usize;
            angles[quadrant.min(3)] += 1;
        }
        // Standard error of a fraction of 1/8 over 40 000 draws: 0.0017.
        let f = |c: usize| c as f64 / n as f64;
        assert!((f(low_l1) - 0.125).abs() < 0.008, "{}", f(low_l1));
        assert!((f(high_l3) - 0.125).abs() < 0.008, "{}", f(high_l3));
        assert!(
            (sum_l2 / n as f64 - 50.0).abs() < 0.6,
            "{}",
            sum_l2 / n as f64
        );
        assert!(
            angles.iter().all(|&a| (f(a) - 0.25).abs() < 0.01),
            "{angles:?}"
        );
    }

    #[test]
    fn joint_samples_keep_the_gaps_and_reach_the_corners() {
        let (_, limits) = set("1");
        let boxed = length_box(&limits);
        let mut rng = Rng::new(3, 0);
        let mut max_l = [0.0f64; 3];
        let mut min_l = [f64::INFINITY; 3];
        for _ in 0..20_000 {
            let q = sample_joints(&mut rng, &limits, &boxed).unwrap();
            limits.check(&q).unwrap();
            assert!(q[0] >= q[1] + 1.0 && q[1] >= q[2] + 1.0, "{q:?}");
            for i in 0..3 {
                max_l[i] = max_l[i].max(q[i]);
                min_l[i] = min_l[i].min(q[i]);
            }
        }
        for i in 0..3 {
            assert!(max_l[i] > limits.tube_lengths_mm[i] - 2.0, "{max_l:?}");
        }
        assert!(
            min_l[2] < 1.0 && min_l[1] < 5.0 && min_l[0] < 15.0,
            "{min_l:?}"
        );
    }

    #[test]
    fn a_set_without_volume_is_refused_not_looped_on() {
        // l1 must be exactly 2 and l2 exactly 1 and l3 0: a point, which uniform draws miss.
        let limits = JointLimits {
            tube_lengths_mm: vec![2.0, 5.0, 5.0],
            min_gap_mm: 1.0,
        };
        let boxed = length_box(&limits);
        assert_eq!(boxed, vec![(2.0, 2.0), (1.0, 1.0), (0.0, 0.0)]);
        // A degenerate box is a single point, which keeps the gaps exactly: accepted.
        let q = sample_joints(&mut Rng::new(1, 0), &limits, &boxed).unwrap();
        assert_eq!(&q[..3], &[2.0, 1.0, 0.0]);
        // A line segment inside a box whose other corner breaks a gap: l2 in [1, 3] but only
        // l2 = 1 keeps l1 = 2 at least 1 mm beyond it. Rejected every time: an error.
        let line = JointLimits {
            tube_lengths_mm: vec![2.0, 5.0, 0.0],
            min_gap_mm: 1.0,
        };
        let boxed = vec![(2.0, 2.0), (1.0, 3.0), (0.0, 0.0)];
        let err = sample_joints(&mut Rng::new(1, 0), &line, &boxed).unwrap_err();
        assert!(matches!(err, ReplayError::BadSetting { .. }), "{err}");
        assert!(err.to_string().contains("no volume"), "{err}");
    }

    #[test]
    fn workspaces_of_tube_sets_1_and_2_are_plausible() {
        for name in ["1", "2"] {
            let (tube_set, limits) = set(name);
            let ws = Workspace::compute(&tube_set, &limits, &small()).unwrap();
            let l1 = tube_set.tubes[0].length_mm();
            assert!(ws.is_consistent());
            assert!(
                ws.z_max_mm <= l1 + 1e-9 && ws.z_max_mm > l1 - 5.0,
                "{}",
                ws.z_max_mm
            );
            assert!(ws.z_min_mm >= 0.0 && ws.z_min_mm < 30.0, "{}", ws.z_min_mm);
            assert!(ws.samples > 4_900);
            assert_eq!(ws.bin_mm, 1.0);
            assert_eq!(ws.z0_mm, ws.z_min_mm.floor());
            assert!(ws.max_outer_mm() > 10.0, "{}", ws.max_outer_mm());
            // Tips near the axis are reachable (the tubes' curvatures can cancel): the inner
            // bound is small against the outer one at mid heights.
            let (inner, outer) = ws.bounds_at(0.5 * (ws.z_min_mm + ws.z_max_mm)).unwrap();
            assert!(inner < 0.2 * outer && outer > 20.0, "{inner} {outer}");
            // Uniform over the admissible set, most tips are high up: the upper half of the
            // height holds most of them.
            let half = ws.bins() / 2;
            let upper: u32 = ws.tips[half..].iter().sum();
            assert!(f64::from(upper) > 0.6 * ws.samples as f64, "{upper}");
            assert!(!ws.contains([0.0, 0.0, ws.z_max_mm + 0.1]));
            assert!(!ws.contains([ws.max_outer_mm() + 1.0, 0.0, 100.0]));
        }
    }

    #[test]
    fn more_samples_only_widen_the_bounds() {
        let (tube_set, limits) = set("2");
        let few = Workspace::compute(&tube_set, &limits, &small()).unwrap();
        let more = Workspace::compute(
            &tube_set,
            &limits,
            &WorkspaceSettings {
                samples: 20_000,
                ..small()
            },
        )
        .unwrap();
        // The samples are nested (the same streams, longer), so the bounds can only widen.
        assert!(more.z_min_mm <= few.z_min_mm && more.z_max_mm >= few.z_max_mm);
        let offset = ((few.z0_mm - more.z0_mm) / more.bin_mm).round() as usize;
        for k in 0..few.bins() {
            if few.tips[k] == 0 {
                continue;
            }
            let j = k + offset;
            assert!(more.tips[j] >= few.tips[k]);
            assert!(more.inner_mm[j] <= few.inner_mm[k] && more.outer_mm[j] >= few.outer_mm[k]);
        }
    }

    #[test]
    fn compute_is_reproducible_and_depends_on_the_seed() {
        let (tube_set, limits) = set("2");
        let a = Workspace::compute(&tube_set, &limits, &small()).unwrap();
        let b = Workspace::compute(&tube_set, &limits, &small()).unwrap();
        assert_eq!(a, b);
        let other = WorkspaceSettings { seed: 2, ..small() };
        let c = Workspace::compute(&tube_set, &limits, &other).unwrap();
        assert_ne!(a.outer_mm, c.outer_mm);
        assert_ne!(a.fingerprint, c.fingerprint);
    }

    /// Bins [10, 11) .. [15, 16) with 30, 30, 5, 30, 0 and 30 tips.
    fn toy() -> Workspace {
        Workspace {
            z_min_mm: 10.2,
            z_max_mm: 15.9,
            bin_mm: 1.0,
            z0_mm: 10.0,
            tips: vec![30, 30, 5, 30, 0, 30],
            inner_mm: vec![1.0, 1.5, 2.0, 0.5, 0.0, 0.2],
            outer_mm: vec![10.0, 12.0, 20.0, 30.0, 0.0, 5.0],
            center_xy_mm: [0.0, 0.0],
            samples: 125,
            settings: WorkspaceSettings::default(),
            fingerprint: 0,
        }
    }

    #[test]
    fn bounds_are_those_of_the_bin_and_both_its_neighbours() {
        let ws = toy();
        assert!(ws.is_consistent());
        assert_eq!(
            ws.bin_centers_mm(),
            vec![10.5, 11.5, 12.5, 13.5, 14.5, 15.5]
        );
        // Outside the sampled heights.
        assert_eq!(ws.bounds_at(10.1), None);
        assert_eq!(ws.bounds_at(15.95), None);
        assert_eq!(ws.bounds_at(f64::NAN), None);
        // The lowest and the highest bin have no neighbour on one side: outside.
        assert_eq!(ws.bin_of(10.5), Some(0));
        assert_eq!(ws.bounds_at(10.5), None);
        assert_eq!(ws.bounds_at(15.5), None);
        // A middle bin: the intersection of the three, the same over the whole bin (nothing
        // interpolated).
        assert_eq!(ws.bounds_at(11.0), Some((2.0, 10.0)));
        assert_eq!(ws.bounds_at(11.999), Some((2.0, 10.0)));
        assert_eq!(ws.bounds_at(12.5), Some((2.0, 12.0)));
        // Next to an empty bin, and the empty bin itself: outside.
        assert_eq!(ws.bounds_at(13.5), None);
        assert_eq!(ws.bounds_at(14.5), None);
        assert!(ws.contains([3.0, 4.0, 11.5]));
        assert!(!ws.contains([1.5, 0.0, 11.5]));
        assert!(!ws.contains([11.0, 0.0, 11.5]));
        assert!(ws.contains([0.0, 11.0, 12.5]));
        assert!(!ws.contains([1.0, 0.0, 13.5]));
        // A bin whose neighbours leave nothing.
        let disjoint = Workspace {
            inner_mm: vec![1.0, 1.5, 15.0, 0.5, 0.0, 0.2],
            ..toy()
        };
        assert_eq!(disjoint.bounds_at(11.5), None);
        let flat = Workspace {
            bin_mm: 0.0,
            ..toy()
        };
        assert_eq!(flat.bounds_at(11.0), None);
    }

    #[test]
    fn inconsistent_workspaces_are_recognised() {
        let bad = |f: fn(&mut Workspace)| {
            let mut ws = toy();
            f(&mut ws);
            !ws.is_consistent()
        };
        assert!(bad(|w| w.tips[0] += 1));
        assert!(bad(|w| w.inner_mm.truncate(3)));
        assert!(bad(|w| w.inner_mm[0] = 11.0));
        assert!(bad(|w| w.outer_mm[3] = f64::NAN));
        assert!(bad(|w| w.z0_mm = 9.0));
        assert!(bad(|w| w.z_max_mm = 14.5));
        // An empty bin's zeros are not bounds.
        assert!(!bad(|w| w.inner_mm[4] = 3.0));
    }

    #[test]
    fn tabulation_bins_from_the_insertion_point() {
        let tips = [(10.2, 1.0), (10.7, 3.0), (13.5, 5.0), (13.9, 9.0)];
        let bins = |bin_mm| WorkspaceSettings {
            bin_mm,
            ..WorkspaceSettings::default()
        };
        let ws = tabulate(&tips, &bins(1.0), 7).unwrap();
        assert_eq!(ws.z0_mm, 10.0);
        assert_eq!(ws.tips, vec![2, 0, 0, 2]);
        assert_eq!(ws.inner_mm, vec![1.0, 0.0, 0.0, 5.0]);
        assert_eq!(ws.outer_mm, vec![3.0, 0.0, 0.0, 9.0]);
        assert_eq!(ws.samples, 4);
        assert_eq!(ws.fingerprint, 7);
        assert!(ws.is_consistent());
        let half = tabulate(&tips, &bins(0.5), 7).unwrap();
        assert_eq!(half.z0_mm, 10.0);
        assert_eq!(half.bins(), 8);
        assert!(tabulate(&[(1.0, 1.0)], &bins(1.0), 0).is_err());
        assert!(tabulate(&[(1.0, 1.0), (1.0, 2.0)], &bins(1.0), 0).is_err());
        assert!(tabulate(&[(1.0, 1.0), (f64::NAN, 2.0)], &bins(1.0), 0).is_err());
    }

    #[test]
    fn bad_limits_are_refused() {
        let (tube_set, limits) = set("1");
        let wrong = JointLimits {
            tube_lengths_mm: vec![100.0, 50.0],
            ..limits.clone()
        };
        assert!(matches!(
            Workspace::compute(&tube_set, &wrong, &small()),
            Err(ReplayError::BadSetting { .. })
        ));
        let gap = JointLimits {
            min_gap_mm: 100.0,
            ..limits
        };
        assert!(matches!(
            Workspace::compute(&tube_set, &gap, &small()),
            Err(ReplayError::BadSetting { .. })
        ));
    }

    #[test]
    fn the_cache_is_used_and_a_bad_file_is_recomputed() {
        let dir = tempfile::tempdir().unwrap();
        let (tube_set, limits) = set("1");
        let s = WorkspaceSettings {
            samples: 1_000,
            ..small()
        };
        let fp = Workspace::fingerprint_of(&tube_set, &limits, &s);
        let path = Workspace::cache_path(dir.path(), fp);
        let nested = dir.path().join("a").join("b");
        let a = Workspace::load_or_compute(&tube_set, &limits, &s, Some(dir.path())).unwrap();
        assert!(path.exists());
        assert_eq!(a.fingerprint, fp);

        // A doctored but well-formed file with the right fingerprint is returned as is: the
        // cache really is read.
        let mut doctored = a.clone();
        doctored.outer_mm[0] += 1.0;
        std::fs::write(&path, serde_json::to_string(&doctored).unwrap()).unwrap();
        let b = Workspace::load_or_compute(&tube_set, &limits, &s, Some(dir.path())).unwrap();
        assert_eq!(b, doctored);

        // Corrupt, inconsistent, or mismatched files are recomputed and overwritten.
        let mut inconsistent = a.clone();
        inconsistent.inner_mm.pop();
        let mut mismatched = a.clone();
        mismatched.fingerprint ^= 1;
        for text in [
            "not json".to_string(),
            String::new(),
            serde_json::to_string(&inconsistent).unwrap(),
            serde_json::to_string(&mismatched).unwrap(),
        ] {
            std::fs::write(&path, text).unwrap();
            let c = Workspace::load_or_compute(&tube_set, &limits, &s, Some(dir.path())).unwrap();
            assert_eq!(c, a);
            let back: Workspace =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            assert_eq!(back, a);
        }

        // A missing directory is created; other settings use another file.
        let other = WorkspaceSettings { seed: 5, ..s };
        let d = Workspace::load_or_compute(&tube_set, &limits, &other, Some(&nested)).unwrap();
        assert_ne!(d.fingerprint, fp);
        assert!(Workspace::cache_path(&nested, d.fingerprint).exists());
        // No stray temporary files.
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
    }

    #[test]
    fn an_unwritable_cache_is_an_io_error() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("not-a-dir");
        std::fs::write(&file, "x").unwrap();
        let (tube_set, limits) = set("1");
        let s = WorkspaceSettings {
            samples: 200,
            ..small()
        };
        let err = Workspace::load_or_compute(&tube_set, &limits, &s, Some(&file)).unwrap_err();
        assert!(matches!(err, ReplayError::Io { .. }), "{err}");
    }

    #[test]
    fn default_cache_dir_ends_in_ctr_toolchain() {
        if let Some(dir) = default_cache_dir() {
            assert!(dir.ends_with("ctr-toolchain"));
        }
    }

    #[test]
    fn fingerprint_depends_on_every_input() {
        let (t1, l1) = set("1");
        let (t2, l2) = set("2");
        let s = small();
        let f = Workspace::fingerprint_of(&t1, &l1, &s);
        assert_eq!(f, Workspace::fingerprint_of(&t1, &l1, &s));
        assert_ne!(f, Workspace::fingerprint_of(&t2, &l2, &s));
        let gap = JointLimits::with_gap(&t1, 2.0);
        assert_ne!(f, Workspace::fingerprint_of(&t1, &gap, &s));
        let bin = WorkspaceSettings { bin_mm: 0.5, ..s };
        assert_ne!(f, Workspace::fingerprint_of(&t1, &l1, &bin));
        let n = WorkspaceSettings {
            samples: 6_000,
            ..s
        };
        assert_ne!(f, Workspace::fingerprint_of(&t1, &l1, &n));
    }
}
