//! Running the study ([`run_study`]): every variant (a controller with its settings) on the
//! same tip paths, in parallel over paths. Following one path (`follow_path`) gives a
//! `PathOutcome`: one *run* per variant, a controller's pass over the path's waypoints
//! (`run_variant`), with its per-waypoint and per-path records and, on the traced path, the
//! backbone traces for Fig. 5. Then the per-path shape reduction against DLS.

use std::path::PathBuf;

use ctr_robot::{
    ControllerKind, ControllerSettings, JointLimits, KinematicsSettings, Model, ShapeControl,
    TubeSet, reduction_pct,
};
use ctr_tables::stats;
use nalgebra::Vector3;
use rayon::prelude::*;

use super::records::{BackboneTrace, PathRecord, WaypointRecord};
use crate::error::{ReplayError, Result};
use crate::paths::{PathSettings, TipPath, Workspace, WorkspaceSettings, generate_paths};
use crate::steps::StepRecord;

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

/// Runs the study: draws the tip paths, then follows each path with every variant (in
/// parallel over paths); `on_path_done` is called once per finished path
/// (from worker threads).
///
/// # Errors
///
/// [`ReplayError::BadSetting`] for no paths, no variants or a thread pool that cannot be
/// built; the workspace's and the paths' errors; a controller that cannot start or refuses a
/// step.
pub fn run_study(config: &StudyConfig, on_path_done: &(dyn Fn() + Sync)) -> Result<StudyResult> {
    if config.count == 0 {
        return Err(ReplayError::bad_setting("count", "must be at least 1"));
    }
    if config.variants.is_empty() {
        return Err(ReplayError::bad_setting(
            "variants",
            "choose at least one controller",
        ));
    }
    let limits = JointLimits::new(&config.tube_set);
    let model = Model::new(config.tube_set.clone(), KinematicsSettings::default())?;
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = config.threads {
            b = b.num_threads(t);
        }
        b.build()
            .map_err(|e| ReplayError::bad_setting("threads", e.to_string()))?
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
        let outcomes: Vec<Result<PathOutcome>> = tip_paths
            .par_iter()
            .map(|path| {
                let outcome = follow_path(&model, &limits, config, path);
                on_path_done();
                outcome
            })
            .collect();
        let mut steps = Vec::new();
        let mut paths = Vec::new();
        let mut traces = Vec::new();
        for outcome in outcomes {
            let outcome = outcome?;
            steps.extend(outcome.steps);
            paths.extend(outcome.paths);
            traces.extend(outcome.traces);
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

/// What the study gets from one tip path: every variant's run over it.
struct PathOutcome {
    /// One record per variant and waypoint, by variant then waypoint.
    steps: Vec<WaypointRecord>,
    /// One record per variant.
    paths: Vec<PathRecord>,
    /// The backbone traces, when this is the traced path.
    traces: Vec<BackboneTrace>,
}

/// One variant's run over one tip path: its records, and the trace when it is traced.
struct VariantRun {
    steps: Vec<WaypointRecord>,
    path: PathRecord,
    trace: Option<BackboneTrace>,
}

/// Follows `path` with every variant of `config`, one after the other.
fn follow_path(
    model: &Model,
    limits: &JointLimits,
    config: &StudyConfig,
    path: &TipPath,
) -> Result<PathOutcome> {
    let mut outcome = PathOutcome {
        steps: Vec::new(),
        paths: Vec::new(),
        traces: Vec::new(),
    };
    for variant in &config.variants {
        let traced = path.index == config.trace_path
            && matches!(variant.kind, ControllerKind::Dls | ControllerKind::QpShape);
        let run = run_variant(model, limits, config, variant, path, traced)?;
        outcome.steps.extend(run.steps);
        outcome.paths.push(run.path);
        outcome.traces.extend(run.trace);
    }
    Ok(outcome)
}

/// Runs `variant` over the waypoints of `path` from the study's `q_init`: a step per waypoint,
/// its record, the path's maxima and times, and (when `traced`) the backbone at every step.
fn run_variant(
    model: &Model,
    limits: &JointLimits,
    config: &StudyConfig,
    variant: &Variant,
    path: &TipPath,
    traced: bool,
) -> Result<VariantRun> {
    // The controllers start at q_init and are given every waypoint, the first (the smoothing
    // spline's start, within a fraction of a mm of the tip at q_init) included.
    let waypoints = &path.waypoints_mm[..];
    let mut ctl = ShapeControl::new(
        model,
        limits.clone(),
        variant.kind,
        variant.settings.clone(),
        &config.paths.q_init,
    )?;
    let mut backbones = Vec::new();
    let mut times = Vec::with_capacity(waypoints.len());
    let mut steps = Vec::with_capacity(waypoints.len());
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
        let report = ctl.step(Vector3::from(*w))?;
        if traced {
            backbones.push(report.backbone_mm.iter().map(|p| [p.x, p.y, p.z]).collect());
        }
        let step = StepRecord::from_report(k as u32, report);
        times.push(step.solve_time_ms);
        rec.max_tip_error_mm = rec.max_tip_error_mm.max(step.tip_error_mm);
        rec.max_shape_error_mm = rec.max_shape_error_mm.max(step.shape_error_mm);
        rec.fallbacks += u32::from(step.fallback);
        steps.push(WaypointRecord {
            path: path.index,
            controller: variant.key.clone(),
            target_mm: *w,
            step,
        });
    }
    if !waypoints.is_empty() {
        rec.fallback_pct = 100.0 * f64::from(rec.fallbacks) / waypoints.len() as f64;
        rec.mean_time_ms = stats::mean(&times);
        rec.median_time_ms = stats::median(&times);
    }
    let trace = traced.then(|| BackboneTrace {
        path: path.index,
        controller: variant.key.clone(),
        waypoints_mm: path.waypoints_mm.clone(),
        backbones_mm: backbones,
    });
    Ok(VariantRun {
        steps,
        path: rec,
        trace,
    })
}

/// Per-path reduction of the maximum shape error against the DLS run of the same path
/// ([`ctr_robot::reduction_pct`]).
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
            .and_then(|&e_dls| reduction_pct(p.max_shape_error_mm, e_dls));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reductions_against_dls_on_the_same_path() {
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
