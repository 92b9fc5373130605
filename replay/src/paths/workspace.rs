//! The robot's tip workspace (the paper's ref. \[26\], Section IV-A): sampled joint values inside
//! the joint limits, their tips tabulated per z bin as the least and greatest radial distance
//! from the workspace axis, and a JSON cache of the result keyed by a fingerprint of the tube
//! set, the limits and the settings.
//!
//! The kinematics are rotationally symmetric about z (adding one angle to every `a_i` rotates
//! the shape about z), so the workspace is a solid of revolution about the z axis: its centre
//! is `c_xy = (0, 0)` and at each height it is the annulus `inner(z) ≤ ‖p_xy‖ ≤ outer(z)`.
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

use std::path::{Path, PathBuf};

use ctr_robot::{JointLimits, KinematicsSettings, Model, TubeSet};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{ReplayError, Result};
use ctr_rng::Rng;

/// Version of the workspace computation and cache format; part of the fingerprint, so a change
/// of method invalidates old cache files.
const FORMAT_VERSION: &str = "ctr-workspace v1";
/// Joint samples per parallel chunk (each chunk has its own random stream, so the result does
/// not depend on the thread count).
const CHUNK_SAMPLES: usize = 1024;

/// How the workspace is sampled. Every field has a documented default; a partial table loads
/// with the rest defaulted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorkspaceSettings {
    /// Joint configurations sampled. Default 60 000 (about 0.2 s of kinematics).
    pub samples: usize,
    /// Requested height of a z bin (mm); the bins tile `[z_min, z_max]` exactly, so the actual
    /// height ([`Workspace::bin_mm`]) is the nearest that fits, at most this. Default 1 mm.
    pub bin_mm: f64,
    /// Seed of the joint samples. Default 1.
    pub seed: u64,
}

impl Default for WorkspaceSettings {
    fn default() -> Self {
        Self {
            samples: 60_000,
            bin_mm: 1.0,
            seed: 1,
        }
    }
}

impl WorkspaceSettings {
    /// The fewest samples accepted.
    pub const MIN_SAMPLES: usize = 100;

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

/// The tip workspace: per z bin, the least and greatest distance of a reachable tip from the
/// axis through `center_xy_mm`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Workspace {
    /// Lowest sampled tip height (mm).
    pub z_min_mm: f64,
    /// Highest sampled tip height (mm).
    pub z_max_mm: f64,
    /// Height of each bin (mm); `z_max − z_min = bins × bin_mm`.
    pub bin_mm: f64,
    /// Least radial distance per bin, lowest bin first (mm).
    pub inner_mm: Vec<f64>,
    /// Greatest radial distance per bin, lowest bin first (mm).
    pub outer_mm: Vec<f64>,
    /// The workspace axis in the x-y plane, `c_xy` (mm): the z axis, `(0, 0)`.
    pub center_xy_mm: [f64; 2],
    /// Tips tabulated (converged joint samples).
    pub samples: usize,
    /// Fingerprint of what the workspace was computed from (see [`Workspace::fingerprint_of`]).
    pub fingerprint: u64,
}

impl Workspace {
    /// Sample `settings.samples` joint configurations inside `limits`, compute their tips with
    /// the default kinematics settings, and tabulate them per z bin.
    ///
    /// Lengths are drawn from the innermost tube out, `l_1` uniform in `[(n−1) eps, L_1]`, then
    /// `l_i` uniform in `[(n−i) eps, min(L_i, l_{i−1} − eps)]`: this covers the whole feasible set
    /// and puts about equally many tips in every z bin (the tip height is close to `l_1`).
    /// Angles are uniform in `[−π, π)`. Samples whose shooting does not converge are left out.
    /// A bin without samples gets bounds interpolated linearly from the nearest bins that have.
    ///
    /// # Errors
    ///
    /// [`ReplayError::BadSetting`] for bad settings, or limits that do not match the tube set
    /// or leave no feasible lengths; [`ReplayError::Robot`] from the model;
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
        let tips: Vec<Vec<(f64, f64)>> = (0..chunks)
            .into_par_iter()
            .map(|k| {
                let count = CHUNK_SAMPLES.min(settings.samples - k * CHUNK_SAMPLES);
                sample_chunk(&model, limits, settings.seed, k as u64, count)
            })
            .collect::<Result<_>>()?;
        let tips: Vec<(f64, f64)> = tips.into_iter().flatten().collect();
        let fingerprint = Self::fingerprint_of(tube_set, limits, settings);
        tabulate(&tips, settings.bin_mm, fingerprint)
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
        h.finish()
    }

    /// Number of z bins.
    pub fn bins(&self) -> usize {
        self.inner_mm.len()
    }

    /// The height of the centre of every bin (mm), lowest first.
    pub fn bin_centers_mm(&self) -> Vec<f64> {
        (0..self.bins()).map(|k| self.bin_center_mm(k)).collect()
    }

    fn bin_center_mm(&self, k: usize) -> f64 {
        self.z_min_mm + (k as f64 + 0.5) * self.bin_mm
    }

    /// The greatest outer bound over all bins (mm).
    pub fn max_outer_mm(&self) -> f64 {
        self.outer_mm.iter().copied().fold(0.0, f64::max)
    }

    /// `(inner, outer)` radial bounds at height `z_mm` (mm), interpolated linearly between bin
    /// centres (constant below the first centre and above the last); `None` outside
    /// `[z_min, z_max]`.
    pub fn bounds_at(&self, z_mm: f64) -> Option<(f64, f64)> {
        let bins = self.inner_mm.len().min(self.outer_mm.len());
        if !(z_mm >= self.z_min_mm && z_mm <= self.z_max_mm && self.bin_mm > 0.0) || bins == 0 {
            return None;
        }
        let last = bins - 1;
        let t = (z_mm - self.z_min_mm) / self.bin_mm - 0.5;
        if t.is_nan() {
            return None;
        }
        if t <= 0.0 {
            return Some((self.inner_mm[0], self.outer_mm[0]));
        }
        if t >= last as f64 {
            return Some((self.inner_mm[last], self.outer_mm[last]));
        }
        // Here last ≥ 1 and 0 < t < last.
        let k = (t.floor() as usize).min(last - 1);
        let f = t - k as f64;
        let lerp = |v: &[f64]| v[k] + f * (v[k + 1] - v[k]);
        Some((lerp(&self.inner_mm), lerp(&self.outer_mm)))
    }

    /// The distance of `p_mm` from the workspace axis (mm).
    pub fn radial_distance_mm(&self, p_mm: [f64; 3]) -> f64 {
        (p_mm[0] - self.center_xy_mm[0]).hypot(p_mm[1] - self.center_xy_mm[1])
    }

    /// Whether `p_mm` is inside: its height in `[z_min, z_max]` and its radial distance within
    /// the bounds at that height.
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
    /// finite values, `0 ≤ inner ≤ outer`, and `bins × bin_mm = z_max − z_min`.
    pub fn is_consistent(&self) -> bool {
        let n = self.inner_mm.len();
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        n > 0
            && self.outer_mm.len() == n
            && finite(&self.inner_mm)
            && finite(&self.outer_mm)
            && self.center_xy_mm.iter().all(|x| x.is_finite())
            && self
                .inner_mm
                .iter()
                .zip(&self.outer_mm)
                .all(|(i, o)| *i >= 0.0 && i <= o)
            && self.z_min_mm.is_finite()
            && self.z_max_mm.is_finite()
            && self.z_max_mm > self.z_min_mm
            && self.bin_mm.is_finite()
            && self.bin_mm > 0.0
            && ((n as f64 * self.bin_mm) - (self.z_max_mm - self.z_min_mm)).abs()
                <= 1e-9 * (self.z_max_mm - self.z_min_mm).max(1.0)
    }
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

/// The limits must match the tube set and leave feasible lengths: `L_i ≥ (n − i) eps`.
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

/// Random joint values inside `limits` (see [`Workspace::compute`]).
fn sample_joints(rng: &mut Rng, limits: &JointLimits) -> Vec<f64> {
    let n = limits.tube_lengths_mm.len();
    let eps = limits.min_gap_mm;
    let mut q = vec![0.0; 2 * n];
    for i in 0..n {
        let lo = (n - 1 - i) as f64 * eps;
        let mut hi = limits.tube_lengths_mm[i];
        if i > 0 {
            hi = hi.min(q[i - 1] - eps);
        }
        q[i] = rng.range(lo, hi.max(lo));
    }
    for a in &mut q[n..] {
        *a = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
    }
    q
}

/// `count` samples of stream `stream`: `(z, r)` of every converged tip.
fn sample_chunk(
    model: &Model,
    limits: &JointLimits,
    seed: u64,
    stream: u64,
    count: usize,
) -> Result<Vec<(f64, f64)>> {
    let mut rng = Rng::new(seed, stream);
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        let q = sample_joints(&mut rng, limits);
        limits.check(&q)?;
        let shape = model.shape(&q, None, &[])?;
        if shape.converged() {
            let t = shape.tip_mm;
            out.push((t.z, t.x.hypot(t.y)));
        }
    }
    Ok(out)
}

/// Bin `(z, r)` tips into a workspace.
fn tabulate(tips: &[(f64, f64)], bin_mm: f64, fingerprint: u64) -> Result<Workspace> {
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
    let span = z_max - z_min;
    if span <= 1e-9 {
        return Err(ReplayError::Paths(format!(
            "workspace: every sampled tip is at z = {z_min} mm"
        )));
    }
    let bins = ((span / bin_mm).ceil() as usize).max(1);
    let width = span / bins as f64;
    let mut inner = vec![f64::INFINITY; bins];
    let mut outer = vec![f64::NEG_INFINITY; bins];
    for &(z, r) in &tips {
        let k = (((z - z_min) / width).floor() as usize).min(bins - 1);
        inner[k] = inner[k].min(r);
        outer[k] = outer[k].max(r);
    }
    fill_empty_bins(&mut inner, &mut outer);
    Ok(Workspace {
        z_min_mm: z_min,
        z_max_mm: z_max,
        bin_mm: width,
        inner_mm: inner,
        outer_mm: outer,
        center_xy_mm: [0.0, 0.0],
        samples: tips.len(),
        fingerprint,
    })
}

/// Bins without samples (infinite bounds) get bounds interpolated linearly between the nearest
/// filled bins on either side (copied from the one side at the ends).
fn fill_empty_bins(inner: &mut [f64], outer: &mut [f64]) {
    let filled: Vec<usize> = (0..inner.len()).filter(|&k| inner[k].is_finite()).collect();
    let (Some(&first), Some(&last)) = (filled.first(), filled.last()) else {
        return;
    };
    for k in 0..first {
        inner[k] = inner[first];
        outer[k] = outer[first];
    }
    for k in last + 1..inner.len() {
        inner[k] = inner[last];
        outer[k] = outer[last];
    }
    for pair in filled.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        for k in a + 1..b {
            let f = (k - a) as f64 / (b - a) as f64;
            inner[k] = inner[a] + f * (inner[b] - inner[a]);
            outer[k] = outer[a] + f * (outer[b] - outer[a]);
        }
    }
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
        assert_eq!(s.samples, 60_000);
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
    fn joint_samples_are_inside_the_limits_and_cover_them() {
        let (_, limits) = set("1");
        let mut rng = Rng::new(3, 0);
        let mut max_l = [0.0f64; 3];
        let mut min_l = [f64::INFINITY; 3];
        for _ in 0..20_000 {
            let q = sample_joints(&mut rng, &limits);
            limits.check(&q).unwrap();
            for i in 0..3 {
                max_l[i] = max_l[i].max(q[i]);
                min_l[i] = min_l[i].min(q[i]);
            }
        }
        for i in 0..3 {
            assert!(max_l[i] > limits.tube_lengths_mm[i] - 1.0, "{max_l:?}");
            assert!(min_l[i] < (2 - i) as f64 + 1.0, "{min_l:?}");
        }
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
            assert!(ws.z_min_mm >= 0.0 && ws.z_min_mm < 5.0, "{}", ws.z_min_mm);
            assert!(ws.samples > 4_900);
            assert!((ws.bin_mm - 1.0).abs() < 0.05 && ws.bin_mm <= 1.0);
            assert!(ws.inner_mm.iter().zip(&ws.outer_mm).all(|(i, o)| i <= o));
            assert!(ws.max_outer_mm() > 10.0, "{}", ws.max_outer_mm());
            // Tips near the axis are reachable (the tubes' curvatures can cancel): the inner
            // bound is small against the outer one at mid heights.
            let (inner, outer) = ws.bounds_at(0.5 * (ws.z_min_mm + ws.z_max_mm)).unwrap();
            assert!(inner < 0.2 * outer && outer > 20.0, "{inner} {outer}");
            // The tip at q_init is inside.
            let model = Model::new(tube_set, KinematicsSettings::default()).unwrap();
            let tip = model
                .shape(&[15.0, 10.0, 5.0, 0.0, 0.0, 0.0], None, &[])
                .unwrap()
                .tip_mm;
            assert!(ws.contains([tip.x, tip.y, tip.z]), "set {name}: {tip:?}");
            assert!(!ws.contains([0.0, 0.0, ws.z_max_mm + 0.1]));
            assert!(!ws.contains([ws.max_outer_mm() + 1.0, 0.0, tip.z]));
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

    fn toy() -> Workspace {
        Workspace {
            z_min_mm: 0.0,
            z_max_mm: 3.0,
            bin_mm: 1.0,
            inner_mm: vec![0.0, 1.0, 2.0],
            outer_mm: vec![10.0, 20.0, 30.0],
            center_xy_mm: [0.0, 0.0],
            samples: 3,
            fingerprint: 0,
        }
    }

    #[test]
    fn bounds_interpolate_between_bin_centres() {
        let ws = toy();
        assert!(ws.is_consistent());
        assert_eq!(ws.bounds_at(-0.01), None);
        assert_eq!(ws.bounds_at(3.01), None);
        assert_eq!(ws.bounds_at(f64::NAN), None);
        assert_eq!(ws.bounds_at(0.0), Some((0.0, 10.0)));
        assert_eq!(ws.bounds_at(0.5), Some((0.0, 10.0)));
        assert_eq!(ws.bounds_at(1.0), Some((0.5, 15.0)));
        assert_eq!(ws.bounds_at(2.5), Some((2.0, 30.0)));
        assert_eq!(ws.bounds_at(3.0), Some((2.0, 30.0)));
        assert!(ws.contains([3.0, 4.0, 1.0]));
        assert!(!ws.contains([0.3, 0.0, 1.0]));
        assert!(!ws.contains([16.0, 0.0, 1.0]));
        assert_eq!(ws.bin_centers_mm(), vec![0.5, 1.5, 2.5]);
        let one = Workspace {
            inner_mm: vec![1.0],
            outer_mm: vec![2.0],
            ..toy()
        };
        assert_eq!(one.bounds_at(1.7), Some((1.0, 2.0)));
        assert_eq!(one.bounds_at(0.2), Some((1.0, 2.0)));
        let flat = Workspace {
            bin_mm: 0.0,
            ..toy()
        };
        assert_eq!(flat.bounds_at(1.0), None);
    }

    #[test]
    fn empty_bins_are_interpolated() {
        let tips = [(0.0, 1.0), (0.2, 3.0), (3.5, 5.0), (4.0, 9.0)];
        let ws = tabulate(&tips, 1.0, 7).unwrap();
        assert_eq!(ws.bins(), 4);
        let expected = [1.0, 1.0 + 4.0 / 3.0, 1.0 + 8.0 / 3.0, 5.0];
        assert!(
            ws.inner_mm
                .iter()
                .zip(expected)
                .all(|(a, b)| (a - b).abs() < 1e-12)
        );
        assert_eq!(ws.outer_mm[0], 3.0);
        assert_eq!(ws.outer_mm[3], 9.0);
        assert!((ws.outer_mm[1] - 5.0).abs() < 1e-12);
        assert!(tabulate(&[(1.0, 1.0)], 1.0, 0).is_err());
        assert!(tabulate(&[(1.0, 1.0), (1.0, 2.0)], 1.0, 0).is_err());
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
