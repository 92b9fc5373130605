//! Random tip paths (Section IV-A with conventions.md, "Random B-spline paths"): path points
//! `v_0..v_{B−1}` with increasing z drawn from the workspace, the smoothing spline of eq. (17)
//! through them, rejection of splines that leave the workspace, and discretisation into
//! waypoints 0.9 ± 0.1 mm apart.
//!
//! Path `k` of seed `s` uses only the random stream `Rng::new(s, k)`, so it is the same whether
//! the paths are generated one by one or in parallel, and whatever the path count.

use ctr_robot::{JointLimits, Model};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::spline::{SmoothingSpline, distance};
use super::workspace::Workspace;
use crate::error::{ReplayError, Result};
use ctr_rng::Rng;

/// Largest distance between the spline samples checked against the workspace (mm).
pub const CONTAINMENT_SPACING_MM: f64 = 0.25;
/// Floor of the radial distance in the weights `ω_b = max(‖v_b,xy − c_xy‖, 0.1 mm)^ρ_b` (mm).
pub const WEIGHT_RADIUS_FLOOR_MM: f64 = 0.1;

/// How tip paths are drawn. Every field has a documented default (the paper's values); a
/// partial table loads with the rest defaulted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PathSettings {
    /// `B`, the path points in total including `v_0` (so `B − 1` z steps). Default 3.
    pub path_points: usize,
    /// `μ` of eq. (17), in `(0, 1]`. Default `1 / (6·10⁻⁴ + 1)`.
    pub mu: f64,
    /// `ρ_b` of the weights for every point but the last. Default −1.
    pub rho: f64,
    /// `ρ_B` of the weight of the last point. Default −0.5.
    pub rho_last: f64,
    /// Least distance between successive waypoints (mm). Default 0.8 mm.
    pub spacing_min_mm: f64,
    /// Greatest distance between successive waypoints (mm). Default 1.0 mm.
    pub spacing_max_mm: f64,
    /// Candidate splines drawn before giving up on a path. Default 10 000.
    pub max_attempts: u32,
    /// `q_init`, whose tip is `v_0` (mm, rad). Default `[15, 10, 5, 0, 0, 0]`.
    pub q_init: Vec<f64>,
}

impl Default for PathSettings {
    fn default() -> Self {
        Self {
            path_points: 3,
            mu: 1.0 / (6e-4 + 1.0),
            rho: -1.0,
            rho_last: -0.5,
            spacing_min_mm: 0.8,
            spacing_max_mm: 1.0,
            max_attempts: 10_000,
            q_init: vec![15.0, 10.0, 5.0, 0.0, 0.0, 0.0],
        }
    }
}

/// Why a waypoint spacing range `[min_mm, max_mm]` is unusable (it must be finite with
/// `0 < min <= max`), or `None`. The study's paths and the replayer's decimation share it.
pub(crate) fn spacing_range_error(min_mm: f64, max_mm: f64) -> Option<String> {
    let usable = min_mm.is_finite() && max_mm.is_finite() && min_mm > 0.0 && min_mm <= max_mm;
    (!usable).then(|| format!("spacing [{min_mm}, {max_mm}] mm must satisfy 0 < min <= max"))
}

impl PathSettings {
    /// Check every field (the length of `q_init` is checked against the model when paths are
    /// generated).
    ///
    /// # Errors
    ///
    /// [`ReplayError::BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad =
            |field: &str, m: String| Err(ReplayError::bad_setting(format!("paths.{field}"), m));
        if self.path_points < 2 {
            return bad(
                "path_points",
                format!("{} must be at least 2", self.path_points),
            );
        }
        if !(self.mu > 0.0 && self.mu <= 1.0) {
            return bad("mu", format!("{} must be in (0, 1]", self.mu));
        }
        if !self.rho.is_finite() {
            return bad("rho", format!("{} must be finite", self.rho));
        }
        if !self.rho_last.is_finite() {
            return bad("rho_last", format!("{} must be finite", self.rho_last));
        }
        if let Some(m) = spacing_range_error(self.spacing_min_mm, self.spacing_max_mm) {
            return bad("spacing_min_mm", m);
        }
        if self.max_attempts == 0 {
            return bad("max_attempts", "must be at least 1".into());
        }
        if self.q_init.is_empty() || self.q_init.iter().any(|x| !x.is_finite()) {
            return bad("q_init", format!("{:?} must be finite values", self.q_init));
        }
        Ok(())
    }
}

/// One random tip path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TipPath {
    /// The path's index `k` (its random stream).
    pub index: u32,
    /// The seed of the path set.
    pub seed: u64,
    /// The path points `v_0..v_{B−1}` (mm); `v_0` is the tip at `q_init`.
    pub path_points_mm: Vec<[f64; 3]>,
    /// The waypoints (mm): the first is the spline's first point, successive ones
    /// `[spacing_min, spacing_max]` apart (Euclidean).
    pub waypoints_mm: Vec<[f64; 3]>,
    /// Candidates drawn, the accepted one included (1 when the first was accepted).
    pub attempts: u32,
}

/// Why candidates were thrown away, for the error message.
#[derive(Default)]
struct Rejections {
    /// No z step left the next point inside the workspace.
    no_room: u32,
    /// The spline (or a waypoint) left the workspace.
    left_workspace: u32,
    /// Fewer than two waypoints.
    too_short: u32,
}

/// The tip at `settings.q_init` (mm): `v_0`.
///
/// # Errors
///
/// [`ReplayError::BadSetting`] if `q_init` has the wrong length or is outside the (default)
/// joint limits; [`ReplayError::Robot`] from the model; [`ReplayError::Paths`] if the shooting
/// does not converge.
pub fn start_tip_mm(model: &Model, settings: &PathSettings) -> Result<[f64; 3]> {
    let q = &settings.q_init;
    if q.len() != 2 * model.n_tubes() {
        return Err(ReplayError::bad_setting(
            "paths.q_init",
            format!(
                "{} values, the tube set needs {}",
                q.len(),
                2 * model.n_tubes()
            ),
        ));
    }
    JointLimits::new(model.tube_set())
        .check(q)
        .map_err(|e| ReplayError::bad_setting("paths.q_init", format!("{q:?}: {e}")))?;
    let shape = model.shape(q, None, &[])?;
    if !shape.converged() {
        return Err(ReplayError::Paths(format!(
            "the shooting does not converge at q_init {q:?}"
        )));
    }
    let t = shape.tip_mm;
    Ok([t.x, t.y, t.z])
}

/// Draw path `index` of `seed`: `v_0` = the tip at `q_init`; then for `b = 1..B−1` a z step
/// uniform in `[⌊(z_max − z_min)/B⌋, ⌊(z_max − z_min)/(B − 1)⌋]` (redrawn while the new z
/// would be above the workspace, i.e. uniform on the part of that range that stays inside), a
/// uniform azimuth, and a radius uniform between the workspace's bounds at that z; weights
/// `ω_b = max(‖v_b,xy − c_xy‖, 0.1 mm)^ρ_b` (`ρ_b = rho`, `rho_last` for the last point); the
/// smoothing spline of eq. (17); rejection unless its samples every ≤ 0.25 mm and its
/// waypoints are all inside the workspace; waypoints from the spline's first point with
/// successive Euclidean distances uniform in `[spacing_min, spacing_max]` (each placed on the
/// spline where the distance from the previous waypoint first reaches the drawn spacing; the
/// last partial spacing is dropped).
///
/// # Errors
///
/// [`ReplayError::BadSetting`] for bad settings; [`ReplayError::Robot`] from the model;
/// [`ReplayError::Paths`] if the workspace is too short for `B` points or no candidate was
/// accepted in `max_attempts` attempts.
pub fn generate_path(
    model: &Model,
    workspace: &Workspace,
    settings: &PathSettings,
    seed: u64,
    index: u32,
) -> Result<TipPath> {
    settings.validate()?;
    let v0 = start_tip_mm(model, settings)?;
    let b_total = settings.path_points;
    let span_mm = workspace.z_max_mm - workspace.z_min_mm;
    let step_lo_mm = (span_mm / b_total as f64).floor();
    let step_hi_mm = (span_mm / (b_total - 1) as f64).floor();
    if !(step_lo_mm >= 1.0 && step_hi_mm >= step_lo_mm) {
        return Err(ReplayError::Paths(format!(
            "the workspace spans {span_mm} mm in z: too little for {b_total} path points"
        )));
    }
    let center = workspace.center_xy_mm;
    let weight = |p: &[f64; 3], rho: f64| {
        let r = (p[0] - center[0]).hypot(p[1] - center[1]);
        r.max(WEIGHT_RADIUS_FLOOR_MM).powf(rho)
    };

    let mut rng = Rng::new(seed, u64::from(index));
    let mut why = Rejections::default();
    for attempt in 1..=settings.max_attempts {
        let Some(points) = draw_points(&mut rng, workspace, v0, b_total, step_lo_mm, step_hi_mm)
        else {
            why.no_room += 1;
            continue;
        };
        let weights: Vec<f64> = points
            .iter()
            .enumerate()
            .map(|(b, p)| {
                let rho = if b + 1 == b_total {
                    settings.rho_last
                } else {
                    settings.rho
                };
                weight(p, rho)
            })
            .collect();
        let spline = SmoothingSpline::fit(&points, &weights, settings.mu)?;
        let dense = spline.sample_dense(CONTAINMENT_SPACING_MM);
        if !dense.iter().all(|(_, p)| workspace.contains(*p)) {
            why.left_workspace += 1;
            continue;
        }
        let waypoints = discretise(&spline, &dense, &mut rng, settings);
        if waypoints.len() < 2 {
            why.too_short += 1;
            continue;
        }
        if !waypoints.iter().all(|p| workspace.contains(*p)) {
            why.left_workspace += 1;
            continue;
        }
        return Ok(TipPath {
            index,
            seed,
            path_points_mm: points,
            waypoints_mm: waypoints,
            attempts: attempt,
        });
    }
    Err(ReplayError::Paths(format!(
        "path {index} of seed {seed}: no acceptable path in {} attempts ({} left the workspace, \
         {} had no room for the next z step, {} were too short; the tip at q_init, {v0:?} mm, \
         is {} the workspace)",
        settings.max_attempts,
        why.left_workspace,
        why.no_room,
        why.too_short,
        if workspace.contains(v0) {
            "inside"
        } else {
            "outside"
        }
    )))
}

/// Paths `0..count` of `seed`, generated in parallel, in index order. Each is what
/// [`generate_path`] gives for its index.
///
/// # Errors
///
/// The first error of [`generate_path`] (in index order of the failing paths it met).
pub fn generate_paths(
    model: &Model,
    workspace: &Workspace,
    settings: &PathSettings,
    seed: u64,
    count: u32,
) -> Result<Vec<TipPath>> {
    settings.validate()?;
    (0..count)
        .into_par_iter()
        .map(|k| generate_path(model, workspace, settings, seed, k))
        .collect()
}

/// The path points of one candidate, or `None` when a z step cannot stay inside the workspace.
fn draw_points(
    rng: &mut Rng,
    workspace: &Workspace,
    v0: [f64; 3],
    b_total: usize,
    step_lo_mm: f64,
    step_hi_mm: f64,
) -> Option<Vec<[f64; 3]>> {
    let mut points = Vec::with_capacity(b_total);
    points.push(v0);
    let mut z = v0[2];
    for _ in 1..b_total {
        // Redrawing a step until z stays at most z_max is drawing it uniformly from the part
        // of the range that does.
        let hi = step_hi_mm.min(workspace.z_max_mm - z);
        if hi < step_lo_mm {
            return None;
        }
        z += rng.range(step_lo_mm, hi);
        let (inner, outer) = workspace.bounds_at(z)?;
        let azimuth = rng.range(0.0, std::f64::consts::TAU);
        let r = rng.range(inner, outer);
        let c = workspace.center_xy_mm;
        points.push([c[0] + r * azimuth.cos(), c[1] + r * azimuth.sin(), z]);
    }
    Some(points)
}

/// Waypoints along `spline` (densely sampled as `dense`, ascending in u): the first at `u_0`,
/// each next one where the distance from the previous first reaches a spacing drawn uniformly
/// in `[spacing_min, spacing_max]`, found by bisection on the spline; the last partial spacing
/// is dropped.
fn discretise(
    spline: &SmoothingSpline,
    dense: &[(f64, [f64; 3])],
    rng: &mut Rng,
    settings: &PathSettings,
) -> Vec<[f64; 3]> {
    let Some(&(u_first, p_first)) = dense.first() else {
        return Vec::new();
    };
    let mut waypoints = vec![p_first];
    let mut current = p_first;
    let mut spacing = rng.range(settings.spacing_min_mm, settings.spacing_max_mm);
    // Invariant: the spline at u_from is closer than `spacing` to `current`.
    let mut u_from = u_first;
    for &(u_to, p_to) in &dense[1..] {
        while distance(&current, &p_to) >= spacing {
            let u = crossing(spline, &current, spacing, u_from, u_to);
            current = spline.eval(u);
            waypoints.push(current);
            u_from = u;
            spacing = rng.range(settings.spacing_min_mm, settings.spacing_max_mm);
        }
        u_from = u_to;
    }
    waypoints
}

/// A `u` in `(lo, hi]` where `‖f(u) − from‖` reaches `d`, given it is below `d` at `lo` and at
/// least `d` at `hi`; the distance at the result is at least `d` and exceeds it by at most
/// about 1e-12 mm.
fn crossing(spline: &SmoothingSpline, from: &[f64; 3], d: f64, lo: f64, hi: f64) -> f64 {
    let (mut lo, mut hi) = (lo, hi);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if distance(&spline.eval(mid), from) >= d {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paths::workspace::WorkspaceSettings;
    use ctr_robot::{KinematicsSettings, TubeSet};
    use std::sync::OnceLock;

    struct Fixture {
        model: Model,
        workspace: Workspace,
    }

    fn fixture(name: &str) -> &'static Fixture {
        static SETS: [OnceLock<Fixture>; 2] = [OnceLock::new(), OnceLock::new()];
        let slot = if name == "1" { &SETS[0] } else { &SETS[1] };
        slot.get_or_init(|| {
            let tube_set = TubeSet::builtin(name).unwrap();
            let limits = JointLimits::new(&tube_set);
            // Enough uniform samples that the bins around the tip at q_init (z ≈ 15 mm, where
            // few admissible configurations reach) hold tips; a short refinement.
            let settings = WorkspaceSettings {
                samples: 50_000,
                refine_steps: 60,
                ..WorkspaceSettings::default()
            };
            let workspace = Workspace::compute(&tube_set, &limits, &settings).unwrap();
            let model = Model::new(tube_set, KinematicsSettings::default()).unwrap();
            Fixture { model, workspace }
        })
    }

    #[test]
    fn settings_defaults_and_validation() {
        let s = PathSettings::default();
        assert!(s.validate().is_ok());
        assert_eq!(s.path_points, 3);
        assert!((s.mu - 0.999_400_36).abs() < 1e-8);
        let partial: PathSettings = serde_json::from_str(r#"{"rho": -2.0}"#).unwrap();
        assert_eq!(partial.rho, -2.0);
        assert_eq!(partial.q_init, s.q_init);
        assert!(serde_json::from_str::<PathSettings>(r#"{"mue": 1.0}"#).is_err());
        let bad = |f: fn(&mut PathSettings)| {
            let mut s = PathSettings::default();
            f(&mut s);
            s.validate().is_err()
        };
        assert!(bad(|s| s.path_points = 1));
        assert!(bad(|s| s.mu = 0.0));
        assert!(bad(|s| s.mu = 1.1));
        assert!(bad(|s| s.rho = f64::NAN));
        assert!(bad(|s| s.spacing_min_mm = 1.1));
        assert!(bad(|s| s.spacing_min_mm = 0.0));
        assert!(bad(|s| s.max_attempts = 0));
        assert!(bad(|s| s.q_init[0] = f64::INFINITY));
        let f = fixture("1");
        let short = PathSettings {
            q_init: vec![15.0, 10.0, 5.0],
            ..PathSettings::default()
        };
        assert!(matches!(
            generate_path(&f.model, &f.workspace, &short, 1, 0),
            Err(ReplayError::BadSetting { .. })
        ));
        let outside = PathSettings {
            q_init: vec![15.0, 14.5, 5.0, 0.0, 0.0, 0.0],
            ..PathSettings::default()
        };
        assert!(matches!(
            generate_path(&f.model, &f.workspace, &outside, 1, 0),
            Err(ReplayError::BadSetting { .. })
        ));
    }

    #[test]
    fn paths_are_reproducible_and_depend_on_seed_and_index() {
        let f = fixture("1");
        let s = PathSettings::default();
        let all = generate_paths(&f.model, &f.workspace, &s, 42, 6).unwrap();
        assert_eq!(all.len(), 6);
        let again = generate_paths(&f.model, &f.workspace, &s, 42, 6).unwrap();
        assert_eq!(all, again);
        for (k, p) in all.iter().enumerate() {
            assert_eq!(p.index, k as u32);
            assert_eq!(p.seed, 42);
            // Path k depends only on (seed, k).
            let alone = generate_path(&f.model, &f.workspace, &s, 42, k as u32).unwrap();
            assert_eq!(&alone, p);
        }
        assert_ne!(all[0].waypoints_mm, all[1].waypoints_mm);
        let other = generate_path(&f.model, &f.workspace, &s, 43, 0).unwrap();
        assert_ne!(other.path_points_mm, all[0].path_points_mm);
    }

    #[test]
    fn paths_have_the_required_properties() {
        let s = PathSettings::default();
        for name in ["1", "2"] {
            let f = fixture(name);
            let v0 = start_tip_mm(&f.model, &s).unwrap();
            let span = f.workspace.z_max_mm - f.workspace.z_min_mm;
            let (lo, hi) = ((span / 3.0).floor(), (span / 2.0).floor());
            let paths = generate_paths(&f.model, &f.workspace, &s, 7, 12).unwrap();
            for p in &paths {
                let what = format!("set {name}, path {}", p.index);
                assert_eq!(p.path_points_mm.len(), 3, "{what}");
                assert_eq!(p.path_points_mm[0], v0, "{what}");
                for pair in p.path_points_mm.windows(2) {
                    let dz = pair[1][2] - pair[0][2];
                    assert!(dz >= lo && dz <= hi + 1e-9, "{what}: z step {dz}");
                }
                for v in &p.path_points_mm[1..] {
                    assert!(f.workspace.contains(*v), "{what}: {v:?}");
                }
                assert!(p.attempts >= 1 && p.attempts <= s.max_attempts);
                // The first waypoint is the spline's first point: near the tip at q_init (the
                // smoothing moves it by a few tenths of a millimetre; `mu = 1` pins it, see
                // `interpolating_paths_start_exactly_at_the_tip`).
                let first = p.waypoints_mm[0];
                assert!(distance(&first, &v0) < 1.0, "{what}: {first:?} vs {v0:?}");
                assert!(p.waypoints_mm.len() > 50, "{what}");
                for w in &p.waypoints_mm {
                    assert!(f.workspace.contains(*w), "{what}: {w:?}");
                }
                for pair in p.waypoints_mm.windows(2) {
                    let d = distance(&pair[0], &pair[1]);
                    assert!(
                        (0.8 - 1e-9..=1.0 + 1e-9).contains(&d),
                        "{what}: spacing {d}"
                    );
                }
            }
        }
    }

    #[test]
    fn interpolating_paths_start_exactly_at_the_tip() {
        let s = PathSettings {
            mu: 1.0,
            ..PathSettings::default()
        };
        for name in ["1", "2"] {
            let f = fixture(name);
            let v0 = start_tip_mm(&f.model, &s).unwrap();
            for p in generate_paths(&f.model, &f.workspace, &s, 3, 4).unwrap() {
                assert!(distance(&p.waypoints_mm[0], &v0) < 1e-9);
                // With mu = 1 the spline passes through every path point.
                let spline = SmoothingSpline::fit(&p.path_points_mm, &[1.0; 3], 1.0).unwrap();
                for (u, v) in spline.knots().iter().zip(&p.path_points_mm) {
                    assert!(distance(&spline.eval(*u), v) < 1e-9);
                }
            }
        }
    }

    #[test]
    fn discretisation_spacings_and_last_partial_spacing() {
        // A straight spline 10.5 mm long with fixed spacing 1 mm: 11 waypoints, the last
        // 0.5 mm dropped.
        let p = [[0.0, 0.0, 0.0], [0.0, 0.0, 5.0], [0.0, 0.0, 10.5]];
        let spline = SmoothingSpline::fit(&p, &[1.0; 3], 1.0).unwrap();
        let dense = spline.sample_dense(CONTAINMENT_SPACING_MM);
        let settings = PathSettings {
            spacing_min_mm: 1.0,
            spacing_max_mm: 1.0,
            ..PathSettings::default()
        };
        let w = discretise(&spline, &dense, &mut Rng::new(0, 0), &settings);
        assert_eq!(w.len(), 11);
        for (k, x) in w.iter().enumerate() {
            assert!((x[2] - k as f64).abs() < 1e-9, "{x:?}");
        }
    }

    #[test]
    fn giving_up_says_how_many_attempts() {
        let f = fixture("1");
        // A workspace that every spline leaves: bounds shrunk to a thin shell.
        let mut ws = f.workspace.clone();
        for (i, o) in ws.inner_mm.iter_mut().zip(&mut ws.outer_mm) {
            *i = 50.0;
            *o = 50.1;
        }
        let s = PathSettings {
            max_attempts: 25,
            ..PathSettings::default()
        };
        let err = generate_path(&f.model, &ws, &s, 1, 0).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, ReplayError::Paths(_)));
        assert!(
            msg.contains("25 attempts") && msg.contains("outside"),
            "{msg}"
        );
    }
}
