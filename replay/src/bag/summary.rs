//! A replay's tables and summary: `steps.parquet` and `steps.csv` (one row per controller and
//! waypoint) and `summary.json` (per controller key: waypoints, tip and shape error maximum
//! and mean, fallbacks, time per waypoint, also split by phase; plus the replay speed and the
//! shape-error reduction against DLS; `meta`: what was replayed, from which file, with which
//! settings, how fast).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use polars::prelude::{Column, DataFrame};
use serde::Serialize;

use super::input::Session;
use super::run::{ControllerRun, Waypoint};
use super::{BagConfig, ReplayOutput};
use crate::error::Result;
use crate::study::output::{mean, median, output_error, write_frame, write_text};
use crate::study::records::MeanMedian;

/// Maximum and mean.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MaxMean {
    /// Maximum (NaN, `null` in JSON, when there is nothing).
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

/// One controller over some waypoints (all, or one phase's).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseSummary {
    /// Waypoints.
    pub waypoints: u64,
    /// Tip error after each step (mm), over the steps that ran.
    pub tip_error_mm: MaxMean,
    /// Evaluation shape error after each step (mm), over the steps that ran.
    pub shape_error_mm: MaxMean,
    /// Waypoints at which Algorithm 1 fell back to DLS, in percent.
    pub fallback_pct: f64,
    /// Step wall time (ms).
    pub time_per_waypoint_ms: MeanMedian,
    /// Steps the controller refused (status `error: …`).
    pub failed_steps: u64,
    /// `(max shape error of DLS − this one's) / DLS's · 100` over the same waypoints; `None`
    /// for DLS itself or when DLS was not replayed.
    pub shape_reduction_pct: Option<f64>,
}

/// One controller's summary: over every waypoint, by phase, and the replay's speed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerSummary {
    /// Over every waypoint.
    #[serde(flatten)]
    pub all: PhaseSummary,
    /// By phase (`navigation`, `manipulation`, ...).
    pub phases: BTreeMap<String, PhaseSummary>,
    /// Waypoints per second of wall time (the controller run alone).
    pub waypoints_per_s: f64,
    /// Camera frames rendered per second of wall time (with `--render`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames_per_s: Option<f64>,
}

fn summarize_steps(runs: &ControllerRun, indices: &[usize]) -> PhaseSummary {
    let steps: Vec<_> = indices.iter().filter_map(|&k| runs.steps.get(k)).collect();
    let ran: Vec<_> = steps
        .iter()
        .filter(|s| !s.status.starts_with("error"))
        .collect();
    let max_mean = |f: &dyn Fn(&&&super::run::StepRecord) -> f64| {
        let v: Vec<f64> = ran.iter().map(f).filter(|x| x.is_finite()).collect();
        MaxMean {
            max: v.iter().copied().fold(f64::NAN, f64::max),
            mean: mean(&v),
        }
    };
    let times: Vec<f64> = ran.iter().map(|s| s.solve_time_ms).collect();
    let fallbacks = steps.iter().filter(|s| s.fallback).count();
    PhaseSummary {
        waypoints: steps.len() as u64,
        tip_error_mm: max_mean(&|s| s.tip_error_mm),
        shape_error_mm: max_mean(&|s| s.shape_error_mm),
        fallback_pct: if steps.is_empty() {
            f64::NAN
        } else {
            100.0 * fallbacks as f64 / steps.len() as f64
        },
        time_per_waypoint_ms: MeanMedian {
            mean: mean(&times),
            median: median(&times),
        },
        failed_steps: (steps.len() - ran.len()) as u64,
        shape_reduction_pct: None,
    }
}

fn reduction(dls: &PhaseSummary, s: &PhaseSummary) -> Option<f64> {
    let (d, e) = (dls.shape_error_mm.max, s.shape_error_mm.max);
    (d.is_finite() && e.is_finite() && d > 0.0).then(|| (d - e) / d * 100.0)
}

/// The summary of every run over `waypoints`; `frames_per_s` per controller key when
/// rendered.
pub fn summarize(
    runs: &[ControllerRun],
    waypoints: &[Waypoint],
    frames_per_s: &BTreeMap<String, f64>,
) -> BTreeMap<String, ControllerSummary> {
    let mut by_phase: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (k, w) in waypoints.iter().enumerate() {
        by_phase.entry(w.command.phase).or_default().push(k);
    }
    let all: Vec<usize> = (0..waypoints.len()).collect();
    let mut out: BTreeMap<String, ControllerSummary> = runs
        .iter()
        .map(|run| {
            let key = run.kind.key().to_owned();
            let summary = ControllerSummary {
                all: summarize_steps(run, &all),
                phases: by_phase
                    .iter()
                    .map(|(p, idx)| ((*p).to_owned(), summarize_steps(run, idx)))
                    .collect(),
                waypoints_per_s: run.waypoints_per_s(),
                frames_per_s: frames_per_s.get(&key).copied(),
            };
            (key, summary)
        })
        .collect();
    if let Some(dls) = out.get(ctr_robot::ControllerKind::Dls.key()).cloned() {
        for (key, s) in out.iter_mut() {
            if key == ctr_robot::ControllerKind::Dls.key() {
                continue;
            }
            s.all.shape_reduction_pct = reduction(&dls.all, &s.all);
            for (phase, p) in s.phases.iter_mut() {
                p.shape_reduction_pct = dls.phases.get(phase).and_then(|d| reduction(d, p));
            }
        }
    }
    out
}

/// The steps table: one row per run and waypoint.
///
/// Columns: `controller waypoint phase log_time_nanos session_time_s status used fallback
/// dls_iterations tip_error_mm shape_error_points_mm shape_error_mm solve_time_ms target_x_mm
/// target_y_mm target_z_mm desired_x_mm desired_y_mm desired_z_mm tip_x_mm tip_y_mm tip_z_mm`,
/// then `l1_mm .. ln_mm a1_rad .. an_rad`.
pub fn steps_frame(
    runs: &[ControllerRun],
    waypoints: &[Waypoint],
    start_time_nanos: u64,
) -> polars::prelude::PolarsResult<DataFrame> {
    let rows: Vec<(&ControllerRun, usize)> = runs
        .iter()
        .flat_map(|r| (0..r.steps.len().min(waypoints.len())).map(move |k| (r, k)))
        .collect();
    let f64s = |name: &str, f: &dyn Fn(&ControllerRun, usize) -> f64| {
        Column::new(
            name.into(),
            rows.iter().map(|(r, k)| f(r, *k)).collect::<Vec<f64>>(),
        )
    };
    let strs = |name: &str, f: &dyn Fn(&ControllerRun, usize) -> String| {
        Column::new(
            name.into(),
            rows.iter().map(|(r, k)| f(r, *k)).collect::<Vec<String>>(),
        )
    };
    let mut columns = vec![
        strs("controller", &|r, _| r.kind.key().into()),
        Column::new(
            "waypoint".into(),
            rows.iter().map(|(_, k)| *k as u32).collect::<Vec<u32>>(),
        ),
        strs("phase", &|_, k| waypoints[k].command.phase.into()),
        Column::new(
            "log_time_nanos".into(),
            rows.iter()
                .map(|(_, k)| waypoints[*k].command.log_time_nanos)
                .collect::<Vec<u64>>(),
        ),
        f64s("session_time_s", &|_, k| {
            waypoints[k].command.log_time_nanos as f64 * 1e-9 - start_time_nanos as f64 * 1e-9
        }),
        strs("status", &|r, k| r.steps[k].status.clone()),
        strs("used", &|r, k| r.steps[k].used.clone()),
        Column::new(
            "fallback".into(),
            rows.iter()
                .map(|(r, k)| r.steps[*k].fallback)
                .collect::<Vec<bool>>(),
        ),
        Column::new(
            "dls_iterations".into(),
            rows.iter()
                .map(|(r, k)| r.steps[*k].dls_iterations)
                .collect::<Vec<u32>>(),
        ),
        f64s("tip_error_mm", &|r, k| r.steps[k].tip_error_mm),
        f64s("shape_error_points_mm", &|r, k| {
            r.steps[k].shape_error_points_mm
        }),
        f64s("shape_error_mm", &|r, k| r.steps[k].shape_error_mm),
        f64s("solve_time_ms", &|r, k| r.steps[k].solve_time_ms),
    ];
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        columns.push(f64s(&format!("target_{name}_mm"), &|_, k| {
            waypoints[k].command.point_mm[axis]
        }));
    }
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        columns.push(f64s(&format!("desired_{name}_mm"), &|_, k| {
            waypoints[k].desired_mm[axis]
        }));
    }
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        columns.push(f64s(&format!("tip_{name}_mm"), &|r, k| {
            r.steps[k].tip_mm[axis]
        }));
    }
    let n = rows
        .iter()
        .map(|(r, k)| r.steps[*k].q.len() / 2)
        .max()
        .unwrap_or(0);
    for (offset, letter, unit) in [(0, "l", "mm"), (n, "a", "rad")] {
        for i in 0..n {
            let values: Vec<Option<f64>> = rows
                .iter()
                .map(|(r, k)| r.steps[*k].q.get(offset + i).copied())
                .collect();
            columns.push(Column::new(
                format!("{letter}{}_{unit}", i + 1).as_str().into(),
                values,
            ));
        }
    }
    DataFrame::new(rows.len(), columns)
}

/// Writes `steps.parquet`, `steps.csv` and `summary.json` into `dir`; `meta` goes under the
/// key `"meta"` of the summary. Non-finite numbers are written as `null`.
///
/// # Errors
///
/// [`crate::ReplayError::Output`] naming the file that could not be written.
pub fn write_tables_and_summary(
    dir: &Path,
    runs: &[ControllerRun],
    waypoints: &[Waypoint],
    start_time_nanos: u64,
    summaries: &BTreeMap<String, ControllerSummary>,
    meta: &serde_json::Value,
) -> Result<()> {
    let mut frame = steps_frame(runs, waypoints, start_time_nanos)
        .map_err(|e| output_error(&dir.join("steps.parquet"), e))?;
    write_frame(dir, "steps", &mut frame)?;
    let path = dir.join("summary.json");
    let mut object = serde_json::Map::new();
    for (key, s) in summaries {
        object.insert(
            key.clone(),
            serde_json::to_value(s).map_err(|e| output_error(&path, e))?,
        );
    }
    object.insert("meta".into(), meta.clone());
    let mut text = serde_json::to_string_pretty(&serde_json::Value::Object(object))
        .map_err(|e| output_error(&path, e))?;
    text.push('\n');
    write_text(&path, &text)
}

/// The `"meta"` entry of `summary.json`: what was replayed, from which file, with which
/// settings, and how fast.
pub fn summary_meta(
    config: &BagConfig,
    session: &Session,
    outputs: &[ReplayOutput],
    waypoints: usize,
    frames_per_run: usize,
    span_s: f64,
    wall: Duration,
) -> serde_json::Value {
    serde_json::json!({
        "input": config.input.display().to_string(),
        "input_session_id": session.metadata.as_ref().map(|m| m.session_id.clone()),
        "input_controller": session.metadata.as_ref().map(|m| m.controller.clone()),
        "controllers": config.controllers.iter().map(|c| c.key()).collect::<Vec<_>>(),
        "outputs": outputs.iter().map(|o| o.path.display().to_string()).collect::<Vec<_>>(),
        "desired": config.desired.key(),
        "bandwidth_mm": config.desired.bandwidth_mm(),
        "decimation": config.decimation.map(|d| serde_json::json!({"spacing_min_mm": d.spacing_min_mm, "spacing_max_mm": d.spacing_max_mm, "seed": d.seed})),
        "phases": config.input_options.phases,
        "tip_commands": session.command_source,
        "commands_by_phase": session.commands_by_phase,
        "waypoints": waypoints,
        "tube_set": session.tube_set.0.name,
        "tube_set_source": session.tube_set.1,
        "controller_settings_source": session.settings.1,
        "q_init": session.q_init.0,
        "q_init_source": session.q_init.1,
        "render": config.render,
        "frames_per_controller": frames_per_run,
        "truncated": session.truncation.as_ref().map(|t| serde_json::json!({"bytes_readable": t.bytes_readable, "bytes_total": t.bytes_total, "reason": t.reason})),
        "warnings": session.warnings,
        "span_s": span_s,
        "wall_s": wall.as_secs_f64(),
        "real_time_factor": span_s / wall.as_secs_f64().max(1e-9),
        "software": concat!("ctr-replay ", env!("CARGO_PKG_VERSION")),
        "command": config.command_line,
    })
}
