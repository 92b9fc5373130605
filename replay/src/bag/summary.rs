//! A replay's tables and summary: `steps.parquet` and `steps.csv` (one row per controller and
//! waypoint, [`steps_table`]) and `summary.json` (per controller key: waypoints, tip and shape
//! error maximum and mean, fallbacks, time per waypoint, also split by phase; plus the replay
//! speed and the shape-error reduction against DLS; `meta`: what was replayed, from which
//! file, with which settings, how fast).
//!
//! The steps table's rows are the same [`StepRecord`]s as the study's waypoint table, so both
//! write the QP's status as `qp_status` (`-` for DLS). Since issue 11 the steps table has
//! `qp_status` and `error` where it had `status` (which was `dls` for DLS and `error: <reason>`
//! for a refused step): a refused step has `qp_status` `-` and its reason in `error`, which is
//! empty for every step that ran. Every other column is as before.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use ctr_robot::{ControllerKind, reduction_pct};
use ctr_tables::Table;
use serde::Serialize;

use super::input::Session;
use super::phases::TimedPoint;
use super::run::{ControllerRun, Waypoint};
use super::{BagConfig, ReplayOutput};
use crate::error::Result;
use crate::files::{write_summary_json, write_table};
pub use crate::stats::{MaxMean, MeanMedian};
use crate::steps::{StepRecord, joint_columns, metric_columns, xyz_columns};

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
    /// Steps the controller refused (a non-empty `error` in the steps table).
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

/// The summary of `run`'s steps at the waypoints `indices`.
fn summarize_steps(run: &ControllerRun, indices: &[usize]) -> PhaseSummary {
    let steps: Vec<&StepRecord> = indices.iter().filter_map(|&k| run.steps.get(k)).collect();
    let ran: Vec<&StepRecord> = steps.iter().copied().filter(|s| s.ran()).collect();
    let times: Vec<f64> = ran.iter().map(|s| s.solve_time_ms).collect();
    let fallbacks = steps.iter().filter(|s| s.fallback).count();
    PhaseSummary {
        waypoints: steps.len() as u64,
        tip_error_mm: MaxMean::of_finite(ran.iter().map(|s| s.tip_error_mm)),
        shape_error_mm: MaxMean::of_finite(ran.iter().map(|s| s.shape_error_mm)),
        fallback_pct: if steps.is_empty() {
            f64::NAN
        } else {
            100.0 * fallbacks as f64 / steps.len() as f64
        },
        time_per_waypoint_ms: MeanMedian::of(&times),
        failed_steps: (steps.len() - ran.len()) as u64,
        shape_reduction_pct: None,
    }
}

/// The reduction of `s`'s maximum shape error against DLS's over the same waypoints
/// ([`reduction_pct`]).
fn reduction(dls: &PhaseSummary, s: &PhaseSummary) -> Option<f64> {
    reduction_pct(s.shape_error_mm.max, dls.shape_error_mm.max)
}

/// The summary of every run over `waypoints`; `frames_per_s` per controller key when
/// rendered.
pub fn summarize(
    runs: &[ControllerRun],
    waypoints: &[Waypoint],
    frames_per_s: &BTreeMap<String, f64>,
) -> BTreeMap<String, ControllerSummary> {
    // By phase name, the order of the JSON keys.
    let mut by_phase: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (k, w) in waypoints.iter().enumerate() {
        by_phase.entry(w.command.phase.name()).or_default().push(k);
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
    if let Some(dls) = out.get(ControllerKind::Dls.key()).cloned() {
        for (key, s) in out.iter_mut() {
            if key == ControllerKind::Dls.key() {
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

/// The steps table: one row per controller run and waypoint.
///
/// Columns: `controller waypoint phase log_time_nanos session_time_s qp_status error used
/// fallback dls_iterations tip_error_mm shape_error_points_mm shape_error_mm solve_time_ms
/// target_x_mm target_y_mm target_z_mm desired_x_mm desired_y_mm desired_z_mm tip_x_mm
/// tip_y_mm tip_z_mm`, then `l1_mm .. ln_mm a1_rad .. an_rad`. `qp_status` is `-` for DLS
/// and for a refused step; `error` is the reason of a refused step, empty when it ran.
pub fn steps_table(runs: &[ControllerRun], waypoints: &[Waypoint], start_time_nanos: u64) -> Table {
    let rows: Vec<(&ControllerRun, usize)> = runs
        .iter()
        .flat_map(|r| (0..r.steps.len().min(waypoints.len())).map(move |k| (r, k)))
        .collect();
    let steps: Vec<&StepRecord> = rows.iter().map(|(r, k)| &r.steps[*k]).collect();
    let commands: Vec<&TimedPoint> = rows.iter().map(|(_, k)| &waypoints[*k].command).collect();
    let table = Table::new()
        .str(
            "controller",
            rows.iter().map(|(r, _)| r.kind.key().to_owned()),
        )
        .u32("waypoint", rows.iter().map(|(_, k)| *k as u32))
        .str("phase", commands.iter().map(|c| c.phase.name().to_owned()))
        .u64("log_time_nanos", commands.iter().map(|c| c.log_time_nanos))
        .f64_exact(
            "session_time_s",
            commands
                .iter()
                .map(|c| Some(c.log_time_nanos as f64 * 1e-9 - start_time_nanos as f64 * 1e-9)),
        )
        .str(
            "qp_status",
            steps.iter().map(|s| s.qp_status_name().to_owned()),
        )
        .str(
            "error",
            steps.iter().map(|s| s.error.clone().unwrap_or_default()),
        )
        .str("used", steps.iter().map(|s| s.used_key().to_owned()))
        .bool("fallback", steps.iter().map(|s| s.fallback));
    let table = metric_columns(table, &steps);
    let targets: Vec<[f64; 3]> = commands.iter().map(|c| c.point_mm.into()).collect();
    let table = xyz_columns(table, "target", &targets);
    let desired: Vec<[f64; 3]> = rows
        .iter()
        .map(|(_, k)| waypoints[*k].desired_mm.into())
        .collect();
    let table = xyz_columns(table, "desired", &desired);
    let tips: Vec<[f64; 3]> = steps.iter().map(|s| s.tip_mm).collect();
    let table = xyz_columns(table, "tip", &tips);
    joint_columns(table, &steps)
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
    write_table(
        dir,
        "steps",
        &steps_table(runs, waypoints, start_time_nanos),
    )?;
    write_summary_json(&dir.join("summary.json"), summaries, meta)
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
        "phases": config.input_options.phases.iter().map(|p| p.name()).collect::<Vec<_>>(),
        "tip_commands": session.command_source,
        "commands_by_phase": session.commands_by_phase_name(),
        "waypoints": waypoints,
        "tube_set": session.tube_set.0.name,
        "tube_set_source": session.tube_set.1,
        "controller_settings_source": session.settings.1,
        "q_init": session.q_init.0,
        "q_init_source": session.q_init.1,
        "render": config.render,
        "frames_per_controller": frames_per_run,
        "truncated": session.truncation.as_ref().map(|t| serde_json::json!({"bytes_readable": t.bytes_readable, "bytes_total": t.bytes_total, "reason": t.reason})),
        "damaged_chunks": session.damaged_chunks.iter().map(|d| serde_json::json!({
            "offset": d.offset, "reason": d.reason, "start_time_nanos": d.start_time_nanos,
            "end_time_nanos": d.end_time_nanos, "messages": d.messages,
        })).collect::<Vec<_>>(),
        "warnings": session.warnings.lines(),
        "span_s": span_s,
        "wall_s": wall.as_secs_f64(),
        "real_time_factor": span_s / wall.as_secs_f64().max(1e-9),
        "software": concat!("ctr-replay ", env!("CARGO_PKG_VERSION")),
        "command": config.command_line,
    })
}
