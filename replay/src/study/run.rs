//! Running the study: every chosen controller on the same tip paths (in parallel over paths),
//! the per-waypoint and per-path records, the per-path shape reduction against DLS, and the
//! backbone traces of one path for Fig. 5.

use std::path::PathBuf;

use ctr_robot::{
    ControllerKind, ControllerSettings, JointLimits, KinematicsSettings, Model, ShapeControl,
    TubeSet,
};
use nalgebra::Vector3;
use rayon::prelude::*;

use super::output::median;
use super::records::{BackboneTrace, PathRecord, WaypointRecord};
use crate::error::{ReplayError, Result};
use crate::paths::{PathSettings, TipPath, Workspace, WorkspaceSettings, generate_paths};

/// One controller variant of the study: a controller with its settings, under a key.
#[derive(Clone, Debug)]
pub struct Variant {
    /// The key in the records (`dls`, `qp-tip`, `qp-shape`, or `qp-shape-m6`.. in the sweep).
    pub key: String,
    /// The controller.
    pub kind: ControllerKind,
    /// Its settings.
    pub settings: ControllerSettings,
}

/// A checked study configuration.
#[derive(Clone, Debug)]
pub struct StudyConfig {
    /// The tube set.
    pub tube_set: TubeSet,
    /// How the tube set was named (`1`, `2` or a path), for labels.
    pub tube_set_label: String,
    /// Number of paths.
    pub count: u32,
    /// Seed of the path set.
    pub seed: u64,
    /// The controller variants, each run on every path.
    pub variants: Vec<Variant>,
    /// Worker threads (None: rayon's default, one per core).
    pub threads: Option<usize>,
    /// The path whose backbones are traced for Fig. 5.
    pub trace_path: u32,
    /// Workspace sampling.
    pub workspace: WorkspaceSettings,
    /// Path drawing.
    pub paths: PathSettings,
    /// Where the workspace is cached (None: not cached).
    pub cache_dir: Option<PathBuf>,
}

/// Everything a study produced.
#[derive(Clone, Debug)]
pub struct StudyResult {
    /// The tip paths.
    pub tip_paths: Vec<TipPath>,
    /// The workspace they were drawn in.
    pub workspace: Workspace,
    /// One record per variant and waypoint, by path then variant then waypoint.
    pub steps: Vec<WaypointRecord>,
    /// One record per variant and path.
    pub paths: Vec<PathRecord>,
    /// Backbone traces of `trace_path` for the DLS and QP shape variants.
    pub traces: Vec<BackboneTrace>,
}

/// Run the study; `on_path_done` is called once per finished path (from worker threads).
pub fn run_study(config: &StudyConfig, on_path_done: &(dyn Fn() + Sync)) -> Result<StudyResult> {
    if config.count == 0 {
        return Err(ReplayError::BadSetting("--count must be at least 1".into()));
    }
    if config.variants.is_empty() {
        return Err(ReplayError::BadSetting("no controllers chosen".into()));
    }
    let limits = JointLimits::new(&config.tube_set);
    let model = Model::new(config.tube_set.clone(), KinematicsSettings::default())?;
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = config.threads {
            b = b.num_threads(t);
        }
        b.build()
            .map_err(|e| ReplayError::BadSetting(format!("--threads: {e}")))?
    };
    pool.install(|| {
        let workspace = Workspace::load_or_compute(
            &config.tube_set,
            &limits,
            &config.workspace,
            config.cache_dir.as_deref(),
        )?;
        let tip_paths =
            generate_paths(&model, &workspace, &config.paths, config.seed, config.count)?;
        let per_path: Vec<Result<PathOutput>> = tip_paths
            .par_iter()
            .map(|path| {
                let out = run_path(&model, &limits, config, path);
                on_path_done();
                out
            })
            .collect();
        let mut steps = Vec::new();
        let mut paths = Vec::new();
        let mut traces = Vec::new();
        for out in per_path {
            let out = out?;
            steps.extend(out.steps);
            paths.extend(out.paths);
            traces.extend(out.traces);
        }
        add_reductions(&mut paths);
        Ok(StudyResult {
            tip_paths,
            workspace,
            steps,
            paths,
            traces,
        })
    })
}

struct PathOutput {
    steps: Vec<WaypointRecord>,
    paths: Vec<PathRecord>,
    traces: Vec<BackboneTrace>,
}

fn run_path(
    model: &Model,
    limits: &JointLimits,
    config: &StudyConfig,
    path: &TipPath,
) -> Result<PathOutput> {
    let mut out = PathOutput {
        steps: Vec::new(),
        paths: Vec::new(),
        traces: Vec::new(),
    };
    // The controllers start at q_init and are given every waypoint, the first (the smoothing
    // spline's start, within a fraction of a mm of the tip at q_init) included.
    let waypoints = &path.waypoints_mm[..];
    for variant in &config.variants {
        let mut ctl = ShapeControl::new(
            model,
            limits.clone(),
            variant.kind,
            variant.settings.clone(),
            &config.paths.q_init,
        )?;
        let traced = path.index == config.trace_path
            && matches!(variant.kind, ControllerKind::Dls | ControllerKind::QpShape);
        let mut backbones = Vec::new();
        let mut times = Vec::with_capacity(waypoints.len());
        let mut rec = PathRecord {
            path: path.index,
            controller: variant.key.clone(),
            waypoints: waypoints.len() as u32,
            max_tip_error_mm: 0.0,
            max_shape_error_mm: 0.0,
            fallbacks: 0,
            fallback_pct: 0.0,
            mean_time_ms: 0.0,
            median_time_ms: 0.0,
            shape_reduction_pct: None,
        };
        for (k, w) in waypoints.iter().enumerate() {
            let target = Vector3::from(*w);
            let r = ctl.step(target)?;
            let time_ms = r.solve_time.as_secs_f64() * 1e3;
            times.push(time_ms);
            rec.max_tip_error_mm = rec.max_tip_error_mm.max(r.tip_error_mm);
            rec.max_shape_error_mm = rec.max_shape_error_mm.max(r.shape_error_mm);
            rec.fallbacks += u32::from(r.fallback);
            if traced {
                let mut b = vec![[0.0; 3]];
                b.extend(r.backbone_mm.iter().map(|p| [p.x, p.y, p.z]));
                backbones.push(b);
            }
            out.steps.push(WaypointRecord {
                path: path.index,
                waypoint: k as u32,
                controller: variant.key.clone(),
                used: r.used.key().into(),
                fallback: r.fallback,
                qp_status: r.qp_status.map_or("-", |s| s.as_str()).into(),
                dls_iterations: r.dls_iterations,
                tip_error_mm: r.tip_error_mm,
                shape_error_points_mm: r.shape_error_points_mm,
                shape_error_mm: r.shape_error_mm,
                solve_time_ms: time_ms,
                target_mm: *w,
                tip_mm: [r.tip_mm.x, r.tip_mm.y, r.tip_mm.z],
                q: r.q,
            });
        }
        if !waypoints.is_empty() {
            rec.fallback_pct = 100.0 * f64::from(rec.fallbacks) / waypoints.len() as f64;
            rec.mean_time_ms = times.iter().sum::<f64>() / times.len() as f64;
            rec.median_time_ms = median(&times);
        }
        out.paths.push(rec);
        if traced {
            out.traces.push(BackboneTrace {
                path: path.index,
                controller: variant.key.clone(),
                waypoints_mm: path.waypoints_mm.clone(),
                backbones_mm: backbones,
            });
        }
    }
    Ok(out)
}

/// Per-path reduction of the maximum shape error against the DLS run of the same path.
fn add_reductions(paths: &mut [PathRecord]) {
    let dls: std::collections::HashMap<u32, f64> = paths
        .iter()
        .filter(|p| p.controller == ControllerKind::Dls.key())
        .map(|p| (p.path, p.max_shape_error_mm))
        .collect();
    for p in paths.iter_mut() {
        if p.controller == ControllerKind::Dls.key() {
            continue;
        }
        p.shape_reduction_pct = dls
            .get(&p.path)
            .filter(|&&e| e > 0.0)
            .map(|e| (e - p.max_shape_error_mm) / e * 100.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_reductions() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        let rec = |path, c: &str, e| PathRecord {
            path,
            controller: c.into(),
            waypoints: 1,
            max_tip_error_mm: 0.0,
            max_shape_error_mm: e,
            fallbacks: 0,
            fallback_pct: 0.0,
            mean_time_ms: 0.0,
            median_time_ms: 0.0,
            shape_reduction_pct: None,
        };
        let mut v = vec![
            rec(0, "dls", 4.0),
            rec(0, "qp-shape", 1.0),
            rec(1, "qp-shape", 2.0),
        ];
        add_reductions(&mut v);
        assert_eq!(v[0].shape_reduction_pct, None);
        assert_eq!(v[1].shape_reduction_pct, Some(75.0));
        assert_eq!(v[2].shape_reduction_pct, None);
    }
}
