//! The study's written results: the per-controller summary behind Table II ([`summarize`]),
//! the waypoint and path tables as Parquet and CSV ([`write_tables`], through
//! `ctr_tables::Table`), the summary as JSON ([`write_summary_json`]) and as a Markdown table
//! in Table II's layout ([`write_summary_md`]). Controllers are shown by
//! [`ControllerKind::display_name_of`] and in [`ControllerKind::ALL`]'s order.

use std::collections::BTreeMap;
use std::path::Path;

use ctr_robot::ControllerKind;
use ctr_tables::Table;

use super::records::{
    ControllerSummary, MeanMedian, MeanStdSem, PathRecord, Reduction, WaypointRecord,
};
use crate::error::Result;
use crate::files::{output_error, write_table, write_text};
use crate::steps::{StepRecord, joint_columns, metric_columns, xyz_columns};

/// Paths per block of the reduction's spread (the paper's studies have 100 paths).
pub const BLOCK_PATHS: u32 = 100;

/// Table II per controller key: one [`ControllerSummary`] for every controller that has path
/// records.
///
/// - `paths`: the controller's path records;
/// - `max_tip_error_mm`, `max_shape_error_mm`, `fallback_pct`: mean, population std and
///   standard error over the controller's paths of the per-path values;
/// - `shape_reduction_pct`: mean, std and standard error over the paths where it is `Some`
///   (`None` if there are none), and the mean of each complete block of `block_paths` path
///   indices (block `b` is `[b B, (b + 1) B)`, complete when the controller ran all of them),
///   with the least and greatest block mean;
/// - `time_per_waypoint_ms`: mean and median of `solve_time_ms` over all of the controller's
///   waypoint records (NaN when there are none); `time_per_waypoint_sem_ms` the standard error
///   of the per-path `mean_time_ms`;
/// - `waypoints`: the number of the controller's waypoint records.
///
/// Waypoint records of a controller without path records are ignored.
pub fn summarize(
    paths: &[PathRecord],
    steps: &[WaypointRecord],
) -> BTreeMap<String, ControllerSummary> {
    summarize_in_blocks(paths, steps, BLOCK_PATHS)
}

/// The reduction of `records` over paths and over complete blocks of `block_paths` indices.
fn reduction_of(records: &[&PathRecord], block_paths: u32) -> Reduction {
    let values: Vec<f64> = records
        .iter()
        .filter_map(|r| r.shape_reduction_pct)
        .collect();
    let stats = MeanStdSem::of(&values);
    let some = |x: f64| x.is_finite().then_some(x);
    let mut blocks: BTreeMap<u32, (u32, Vec<f64>)> = BTreeMap::new();
    for r in records {
        let entry = blocks.entry(r.path / block_paths.max(1)).or_default();
        entry.0 += 1;
        entry.1.extend(r.shape_reduction_pct);
    }
    let block_means: Vec<f64> = blocks
        .values()
        .filter(|(count, values)| *count == block_paths && !values.is_empty())
        .map(|(_, values)| ctr_tables::stats::mean(values))
        .collect();
    Reduction {
        mean: some(stats.mean),
        std: some(stats.std),
        sem: some(stats.sem),
        paths: values.len() as u32,
        block_paths,
        block_min: block_means.iter().copied().reduce(f64::min),
        block_max: block_means.iter().copied().reduce(f64::max),
        blocks: block_means,
    }
}

/// [`summarize`] with blocks of `block_paths` paths.
pub fn summarize_in_blocks(
    paths: &[PathRecord],
    steps: &[WaypointRecord],
    block_paths: u32,
) -> BTreeMap<String, ControllerSummary> {
    let mut by_controller: BTreeMap<&str, Vec<&PathRecord>> = BTreeMap::new();
    for record in paths {
        by_controller
            .entry(record.controller.as_str())
            .or_default()
            .push(record);
    }
    by_controller
        .into_iter()
        .map(|(controller, records)| {
            let tip: Vec<f64> = records.iter().map(|r| r.max_tip_error_mm).collect();
            let shape: Vec<f64> = records.iter().map(|r| r.max_shape_error_mm).collect();
            let fallbacks: Vec<f64> = records.iter().map(|r| r.fallback_pct).collect();
            let path_times: Vec<f64> = records.iter().map(|r| r.mean_time_ms).collect();
            let times: Vec<f64> = steps
                .iter()
                .filter(|s| s.controller == controller)
                .map(|s| s.step.solve_time_ms)
                .collect();
            let summary = ControllerSummary {
                paths: records.len() as u32,
                max_tip_error_mm: MeanStdSem::of(&tip),
                max_shape_error_mm: MeanStdSem::of(&shape),
                shape_reduction_pct: reduction_of(&records, block_paths),
                fallback_pct: MeanStdSem::of(&fallbacks),
                time_per_waypoint_ms: MeanMedian::of(&times),
                time_per_waypoint_sem_ms: ctr_tables::stats::standard_error(&path_times),
                waypoints: times.len() as u64,
            };
            (controller.to_owned(), summary)
        })
        .collect()
}

/// The waypoint table: one row per [`WaypointRecord`], vectors split into scalar columns (see
/// [`write_tables`]).
pub fn waypoints_table(records: &[WaypointRecord]) -> Table {
    let steps: Vec<&StepRecord> = records.iter().map(|r| &r.step).collect();
    let table = Table::new()
        .u32("path", records.iter().map(|r| r.path))
        .u32("waypoint", steps.iter().map(|s| s.waypoint))
        .str("controller", records.iter().map(|r| r.controller.clone()))
        .str("used", steps.iter().map(|s| s.used_key().to_owned()))
        .bool("fallback", steps.iter().map(|s| s.fallback))
        .str(
            "qp_status",
            steps.iter().map(|s| s.qp_status_name().to_owned()),
        );
    let table = metric_columns(table, &steps);
    let targets: Vec<[f64; 3]> = records.iter().map(|r| r.target_mm).collect();
    let table = xyz_columns(table, "target", &targets);
    let tips: Vec<[f64; 3]> = steps.iter().map(|s| s.tip_mm).collect();
    let table = xyz_columns(table, "tip", &tips);
    joint_columns(table, &steps)
}

/// The path table: one row per [`PathRecord`], its fields in order; `shape_reduction_pct`
/// empty where `None`.
pub fn paths_table(paths: &[PathRecord]) -> Table {
    let exact = |f: fn(&PathRecord) -> f64| paths.iter().map(move |p| Some(f(p)));
    Table::new()
        .u32("path", paths.iter().map(|p| p.path))
        .str("controller", paths.iter().map(|p| p.controller.clone()))
        .u32("waypoints", paths.iter().map(|p| p.waypoints))
        .f64_exact("max_tip_error_mm", exact(|p| p.max_tip_error_mm))
        .f64_exact("max_shape_error_mm", exact(|p| p.max_shape_error_mm))
        .u32("fallbacks", paths.iter().map(|p| p.fallbacks))
        .f64_exact("fallback_pct", exact(|p| p.fallback_pct))
        .f64_exact("mean_time_ms", exact(|p| p.mean_time_ms))
        .f64_exact("median_time_ms", exact(|p| p.median_time_ms))
        .f64(
            "shape_reduction_pct",
            paths.iter().map(|p| p.shape_reduction_pct),
        )
}

/// Writes `waypoints.parquet`, `waypoints.csv`, `paths.parquet` and `paths.csv` into `dir`
/// (created if missing).
///
/// Waypoint columns: `path waypoint controller used fallback qp_status dls_iterations
/// tip_error_mm shape_error_points_mm shape_error_mm solve_time_ms target_x_mm target_y_mm
/// target_z_mm tip_x_mm tip_y_mm tip_z_mm`, then `l1_mm .. ln_mm a1_rad .. an_rad` for joint
/// vectors of `2n` entries (empty where a record's `q` is shorter); `qp_status` is `-` for
/// DLS. Path columns: the fields of [`PathRecord`] in order, `shape_reduction_pct` empty
/// where `None`.
///
/// # Errors
///
/// [`crate::ReplayError::Output`] naming the folder or file that could not be written.
pub fn write_tables(dir: &Path, steps: &[WaypointRecord], paths: &[PathRecord]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| output_error(dir, e))?;
    write_table(dir, "waypoints", &waypoints_table(steps))?;
    write_table(dir, "paths", &paths_table(paths))
}

/// Writes the summaries as one pretty-printed JSON object: each controller key maps to the
/// serde form of its [`ControllerSummary`] (`max_tip_error_mm: {mean, std}`,
/// `max_shape_error_mm: {mean, std}`, `shape_reduction_pct: {mean}`, `fallback_pct`,
/// `time_per_waypoint_ms: {mean, median}`, `waypoints`), and `"meta"` maps to `meta` (tube
/// set, path count, seed, m, command line, ...). Non-finite numbers are written as `null`.
///
/// # Errors
///
/// [`crate::ReplayError::Output`] naming the file.
pub fn write_summary_json(
    path: &Path,
    summaries: &BTreeMap<String, ControllerSummary>,
    meta: &serde_json::Value,
) -> Result<()> {
    crate::files::write_summary_json(path, summaries, meta)
}

/// `value` with `decimals` decimals, `–` when not finite.
fn fixed(value: f64, decimals: usize) -> String {
    if value.is_finite() {
        format!("{value:.decimals$}")
    } else {
        "–".to_owned()
    }
}

/// `mean ± std (SE sem)`, with `decimals` decimals; the SE left out where it is not finite.
fn with_spread(m: &MeanStdSem, decimals: usize) -> String {
    let base = format!("{} ± {}", fixed(m.mean, decimals), fixed(m.std, decimals));
    if m.sem.is_finite() {
        format!("{base} (SE {})", fixed(m.sem, decimals))
    } else {
        base
    }
}

/// `value (SE sem)`, the SE left out where it is not finite.
fn with_sem(value: f64, sem: f64, decimals: usize) -> String {
    if sem.is_finite() {
        format!("{} (SE {})", fixed(value, decimals), fixed(sem, decimals))
    } else {
        fixed(value, decimals)
    }
}

/// The Markdown form of Table II (see [`write_summary_md`]).
pub fn summary_markdown(
    tube_set_label: &str,
    summaries: &BTreeMap<String, ControllerSummary>,
) -> String {
    // Table II's rows (QP shape, QP tip, DLS), then other keys in key order.
    let mut rows: Vec<(&str, &ControllerSummary)> = summaries
        .iter()
        .map(|(key, summary)| (key.as_str(), summary))
        .collect();
    rows.sort_by_key(|(key, _)| (ControllerKind::order_of(key), *key));
    let paths = rows.iter().map(|(_, s)| s.paths).max().unwrap_or(0);
    let mut md = String::new();
    md.push_str(&format!(
        "## Maximum tip and shape errors, tube set {tube_set_label} ({paths} paths)\n\n"
    ));
    md.push_str(
        "| Controller | Tube set | Mean Tip Error [mm] | Mean Shape Error [mm] \
         | Avg. Shape Reduction % | Fallbacks % | Time per waypoint [ms] (mean / median) |\n",
    );
    md.push_str("|---|---|---:|---:|---:|---:|---:|\n");
    for (key, s) in &rows {
        let r = &s.shape_reduction_pct;
        let reduction = r.mean.map_or_else(
            || "–".to_owned(),
            |m| with_sem(m, r.sem.unwrap_or(f64::NAN), 2),
        );
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} / {} |\n",
            ControllerKind::display_name_of(key),
            tube_set_label,
            with_spread(&s.max_tip_error_mm, 2),
            with_spread(&s.max_shape_error_mm, 2),
            reduction,
            with_sem(s.fallback_pct.mean, s.fallback_pct.sem, 2),
            fixed(s.time_per_waypoint_ms.mean, 3),
            fixed(s.time_per_waypoint_ms.median, 3),
        ));
    }
    md.push_str(
        "\nTip and shape errors are the maximum over each path (the paper's ē_tip and \
         ē_shape; the shape error is the mean distance over the backbone sampled every 1 mm \
         from the base), then mean ± population standard deviation over paths, with the \
         standard error of the mean (SE). Shape reduction is \
         r = (ē_shape,DLS − ē_shape) / ē_shape,DLS · 100 per path against DLS on the same path, \
         averaged over paths (– for DLS itself). Fallbacks are the waypoints at which \
         Algorithm 1 fell back to the DLS step, in percent of each path's waypoints, averaged \
         over paths. Time is the wall time of one waypoint's step over all waypoints.\n",
    );
    let blocks: Vec<(&str, &Reduction)> = rows
        .iter()
        .map(|(key, s)| (*key, &s.shape_reduction_pct))
        .filter(|(_, r)| !r.blocks.is_empty())
        .collect();
    if let Some((_, first)) = blocks.first() {
        md.push_str(&format!(
            "\n### Shape reduction per block of {} paths\n\n\
             | Controller | blocks | min [%] | max [%] | per block [%] |\n|---|---:|---:|---:|---|\n",
            first.block_paths
        ));
        for (key, r) in &blocks {
            let each: Vec<String> = r.blocks.iter().map(|b| fixed(*b, 1)).collect();
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} |\n",
                ControllerKind::display_name_of(key),
                r.blocks.len(),
                fixed(r.block_min.unwrap_or(f64::NAN), 2),
                fixed(r.block_max.unwrap_or(f64::NAN), 2),
                each.join(", ")
            ));
        }
    }
    let counts: Vec<String> = rows
        .iter()
        .map(|(key, s)| format!("{} {}", ControllerKind::display_name_of(key), s.waypoints))
        .collect();
    if !counts.is_empty() {
        md.push_str(&format!("\nWaypoints: {}.\n", counts.join(", ")));
    }
    md
}

/// Writes Table II as Markdown: columns Controller | Tube set | Mean Tip Error [mm] |
/// Mean Shape Error [mm] | Avg. Shape Reduction % | Fallbacks % | Time per waypoint [ms]
/// (mean / median); rows `qp-shape`, `qp-tip`, `dls` (as "QP Shape", "QP Tip", "DLS Tip"),
/// then any other controller; a note under the table says what the columns mean.
pub fn write_summary_md(
    path: &Path,
    tube_set_label: &str,
    summaries: &BTreeMap<String, ControllerSummary>,
) -> Result<()> {
    write_text(path, &summary_markdown(tube_set_label, summaries))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ReplayError;

    fn path_record(path: u32, controller: &str, tip: f64, shape: f64) -> PathRecord {
        PathRecord {
            path,
            controller: controller.to_owned(),
            waypoints: 2,
            max_tip_error_mm: tip,
            max_shape_error_mm: shape,
            fallbacks: 0,
            fallback_pct: 0.0,
            mean_time_ms: 1.0,
            median_time_ms: 1.0,
            shape_reduction_pct: None,
        }
    }

    fn step(path: u32, waypoint: u32, controller: &str, time_ms: f64) -> WaypointRecord {
        WaypointRecord {
            path,
            controller: controller.to_owned(),
            target_mm: [1.0, 2.0, 3.0],
            step: StepRecord {
                waypoint,
                used: ControllerKind::from_key(controller),
                fallback: false,
                qp_status: Some(ctr_robot::control::QpStatus::Solved),
                dls_iterations: 0,
                tip_error_mm: 0.5,
                shape_error_points_mm: 0.25,
                shape_error_mm: 0.75,
                solve_time_ms: time_ms,
                tip_mm: [1.5, 2.5, 3.5],
                q: vec![45.0, 35.0, 25.0, 0.1, 0.2, 0.3],
                error: None,
            },
        }
    }

    fn synthetic() -> (Vec<PathRecord>, Vec<WaypointRecord>) {
        let mut a = path_record(0, "qp-shape", 1.0, 2.0);
        a.shape_reduction_pct = Some(50.0);
        a.fallback_pct = 10.0;
        let mut b = path_record(1, "qp-shape", 3.0, 4.0);
        b.shape_reduction_pct = Some(20.0);
        b.fallback_pct = 0.0;
        let mut c = path_record(2, "qp-shape", 2.0, 6.0);
        c.shape_reduction_pct = None;
        c.fallback_pct = 5.0;
        let d = path_record(0, "dls", 0.1, 4.0);
        let e = path_record(1, "dls", 0.3, 8.0);
        let paths = vec![a, b, c, d, e];
        let steps = vec![
            step(0, 0, "qp-shape", 4.0),
            step(0, 1, "qp-shape", 1.0),
            step(1, 0, "qp-shape", 3.0),
            step(1, 1, "qp-shape", 2.0),
            step(0, 0, "dls", 0.5),
            step(0, 1, "dls", 0.2),
            step(1, 0, "dls", 0.9),
        ];
        (paths, steps)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn summarize_matches_hand_computed_values() {
        let (paths, steps) = synthetic();
        let s = summarize(&paths, &steps);
        assert_eq!(s.keys().collect::<Vec<_>>(), ["dls", "qp-shape"]);

        let qp = &s["qp-shape"];
        assert_eq!(qp.paths, 3);
        // tip 1, 3, 2: mean 2, population variance (1 + 1 + 0) / 3, sample variance 1, so the
        // standard error is 1 / sqrt(3).
        assert!(close(qp.max_tip_error_mm.mean, 2.0));
        assert!(close(qp.max_tip_error_mm.std, (2.0f64 / 3.0).sqrt()));
        assert!(close(qp.max_tip_error_mm.sem, 1.0 / 3.0f64.sqrt()));
        // shape 2, 4, 6: mean 4, variance (4 + 0 + 4) / 3.
        assert!(close(qp.max_shape_error_mm.mean, 4.0));
        assert!(close(qp.max_shape_error_mm.std, (8.0f64 / 3.0).sqrt()));
        // Reductions 50, 20 (the third path has none): std 15, sample std sqrt(450), SE 15.
        let r = &qp.shape_reduction_pct;
        assert_eq!(r.mean, Some(35.0));
        assert_eq!(r.std, Some(15.0));
        assert!(close(r.sem.unwrap(), 15.0));
        assert_eq!(r.paths, 2);
        // Three paths make no complete block of 100.
        assert_eq!(r.block_paths, BLOCK_PATHS);
        assert!(r.blocks.is_empty() && r.block_min.is_none());
        // Fallbacks 10, 0, 5.
        assert!(close(qp.fallback_pct.mean, 5.0));
        // Per-path mean times are all 1.
        assert!(close(qp.time_per_waypoint_sem_ms, 0.0));
        // Times 4, 1, 3, 2: mean 2.5, median (2 + 3) / 2.
        assert!(close(qp.time_per_waypoint_ms.mean, 2.5));
        assert!(close(qp.time_per_waypoint_ms.median, 2.5));
        assert_eq!(qp.waypoints, 4);

        let dls = &s["dls"];
        assert!(close(dls.max_tip_error_mm.mean, 0.2));
        assert!(close(dls.max_tip_error_mm.std, 0.1));
        assert!(close(dls.max_shape_error_mm.mean, 6.0));
        assert!(close(dls.max_shape_error_mm.std, 2.0));
        assert_eq!(dls.shape_reduction_pct.mean, None);
        assert_eq!(dls.shape_reduction_pct.sem, None);
        assert!(close(dls.fallback_pct.mean, 0.0));
        assert!(close(dls.time_per_waypoint_ms.mean, 1.6 / 3.0));
        assert!(close(dls.time_per_waypoint_ms.median, 0.5));
        assert_eq!(dls.waypoints, 3);
    }

    #[test]
    fn reductions_are_summarised_per_complete_block() {
        // 7 paths in blocks of 3: blocks {0,1,2} and {3,4,5} complete, {6} not.
        let paths: Vec<PathRecord> = (0..7)
            .map(|k| {
                let mut p = path_record(k, "qp-shape", 1.0, 2.0);
                p.shape_reduction_pct = Some(f64::from(10 * k));
                p
            })
            .collect();
        let s = summarize_in_blocks(&paths, &[], 3);
        let r = &s["qp-shape"].shape_reduction_pct;
        assert_eq!(r.block_paths, 3);
        assert_eq!(r.blocks, vec![10.0, 40.0]);
        assert_eq!((r.block_min, r.block_max), (Some(10.0), Some(40.0)));
        assert_eq!(r.mean, Some(30.0));
        assert_eq!(r.paths, 7);
        // A block missing a path is not complete.
        let gappy: Vec<PathRecord> = paths.into_iter().filter(|p| p.path != 4).collect();
        let s = summarize_in_blocks(&gappy, &[], 3);
        assert_eq!(s["qp-shape"].shape_reduction_pct.blocks, vec![10.0]);
        let md = summary_markdown("1", &summarize_in_blocks(&gappy, &[], 3));
        assert!(
            md.contains("### Shape reduction per block of 3 paths"),
            "{md}"
        );
        assert!(
            md.contains("| QP Shape | 1 | 10.00 | 10.00 | 10.0 |"),
            "{md}"
        );
    }

    #[test]
    fn summarize_of_nothing_is_empty() {
        assert!(summarize(&[], &[]).is_empty());
    }

    #[test]
    fn tables_have_the_columns_and_values() {
        let (mut paths, mut steps) = synthetic();
        steps[1].step.fallback = true;
        steps[1].step.used = Some(ControllerKind::Dls);
        steps[2].step.q = vec![40.0, 30.0, 20.0, 1.0, 2.0]; // short: a3 empty
        steps[4].step.qp_status = None; // DLS
        paths[0].fallbacks = 1;

        let wp = waypoints_table(&steps);
        assert_eq!(
            wp.names(),
            [
                "path",
                "waypoint",
                "controller",
                "used",
                "fallback",
                "qp_status",
                "dls_iterations",
                "tip_error_mm",
                "shape_error_points_mm",
                "shape_error_mm",
                "solve_time_ms",
                "target_x_mm",
                "target_y_mm",
                "target_z_mm",
                "tip_x_mm",
                "tip_y_mm",
                "tip_z_mm",
                "l1_mm",
                "l2_mm",
                "l3_mm",
                "a1_rad",
                "a2_rad",
                "a3_rad",
            ]
        );
        assert_eq!(wp.rows(), steps.len());
        let cell = |name: &str, row: usize| wp.cell(name, row).unwrap();
        assert_eq!(cell("used", 1), "dls");
        assert_eq!(cell("fallback", 1), "yes");
        assert_eq!(cell("fallback", 0), "no");
        assert_eq!(cell("qp_status", 0), "solved");
        assert_eq!(cell("qp_status", 4), "-");
        assert_eq!(cell("a3_rad", 0), "0.30");
        assert_eq!(cell("a3_rad", 2), "–");
        assert_eq!(cell("a2_rad", 2), "2.00");
        assert_eq!(cell("path", 2), "1");

        let pt = paths_table(&paths);
        assert_eq!(pt.rows(), paths.len());
        assert_eq!(pt.names().len(), 10);
        assert_eq!(pt.cell("shape_reduction_pct", 0).unwrap(), "50.00");
        assert_eq!(pt.cell("shape_reduction_pct", 2).unwrap(), "–");
        assert_eq!(pt.cell("controller", 4).unwrap(), "dls");

        let dir = tempfile::tempdir().unwrap();
        write_tables(dir.path(), &steps, &paths).unwrap();
        let text = std::fs::read_to_string(dir.path().join("paths.csv")).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some(
                "path,controller,waypoints,max_tip_error_mm,max_shape_error_mm,fallbacks,\
                 fallback_pct,mean_time_ms,median_time_ms,shape_reduction_pct"
            )
        );
        assert_eq!(
            lines.next(),
            Some("0,qp-shape,2,1.0,2.0,1,10.0,1.0,1.0,50.0")
        );
        assert_eq!(lines.nth(1), Some("2,qp-shape,2,2.0,6.0,0,5.0,1.0,1.0,"));
        let text = std::fs::read_to_string(dir.path().join("waypoints.csv")).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 1 + steps.len());
        assert_eq!(
            lines[1],
            "0,0,qp-shape,qp-shape,false,solved,0,0.5,0.25,0.75,4.0,1.0,2.0,3.0,1.5,2.5,3.5,\
             45.0,35.0,25.0,0.1,0.2,0.3"
        );
        assert!(
            lines[3].ends_with(",40.0,30.0,20.0,1.0,2.0,"),
            "{}",
            lines[3]
        );
        assert!(lines[5].contains(",dls,false,-,"), "{}", lines[5]);
        for stem in ["waypoints", "paths"] {
            let pq = std::fs::read(dir.path().join(format!("{stem}.parquet"))).unwrap();
            assert_eq!(&pq[..4], b"PAR1", "{stem}");
        }
    }

    #[test]
    fn empty_tables_are_written() {
        let dir = tempfile::tempdir().unwrap();
        let sub = dir.path().join("nested");
        write_tables(&sub, &[], &[]).unwrap();
        for name in [
            "waypoints.parquet",
            "waypoints.csv",
            "paths.parquet",
            "paths.csv",
        ] {
            assert!(sub.join(name).is_file(), "{name}");
        }
        let text = std::fs::read_to_string(sub.join("paths.csv")).unwrap();
        assert_eq!(text.lines().count(), 1);
        assert_eq!(text.lines().next().unwrap().split(',').count(), 10);
    }

    #[test]
    fn unwritable_directory_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, "x").unwrap();
        let err = write_tables(&blocker, &[], &[]).unwrap_err();
        assert!(matches!(err, ReplayError::Output { ref path, .. } if path == &blocker));
        let json = blocker.join("summary.json");
        let err = write_summary_json(&json, &BTreeMap::new(), &serde_json::Value::Null);
        assert!(matches!(err, Err(ReplayError::Output { ref path, .. }) if path == &json));
    }

    #[test]
    fn json_has_the_exact_keys() {
        let (paths, steps) = synthetic();
        let s = summarize(&paths, &steps);
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("summary.json");
        let meta = serde_json::json!({"tube_set": "1", "paths": 3, "seed": 7, "m": 3,
            "command": "ctr-replay study"});
        write_summary_json(&file, &s, &meta).unwrap();
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(text.contains("\n  \"dls\": {"), "pretty-printed:\n{text}");
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        let object = value.as_object().unwrap();
        let mut keys: Vec<&str> = object.keys().map(String::as_str).collect();
        keys.sort_unstable();
        assert_eq!(keys, ["dls", "meta", "qp-shape"]);
        assert_eq!(object["meta"], meta);
        let keys_of = |v: &serde_json::Value| {
            let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
            k.sort_unstable();
            k
        };
        let qp = &object["qp-shape"];
        assert_eq!(
            keys_of(qp),
            [
                "fallback_pct",
                "max_shape_error_mm",
                "max_tip_error_mm",
                "paths",
                "shape_reduction_pct",
                "time_per_waypoint_ms",
                "time_per_waypoint_sem_ms",
                "waypoints",
            ]
        );
        assert_eq!(keys_of(&qp["max_tip_error_mm"]), ["mean", "sem", "std"]);
        assert_eq!(keys_of(&qp["max_shape_error_mm"]), ["mean", "sem", "std"]);
        assert_eq!(keys_of(&qp["fallback_pct"]), ["mean", "sem", "std"]);
        assert_eq!(
            keys_of(&qp["shape_reduction_pct"]),
            [
                "block_max",
                "block_min",
                "block_paths",
                "blocks",
                "mean",
                "paths",
                "sem",
                "std"
            ]
        );
        assert_eq!(keys_of(&qp["time_per_waypoint_ms"]), ["mean", "median"]);
        assert_eq!(qp["shape_reduction_pct"]["mean"], 35.0);
        assert_eq!(qp["waypoints"], 4);
        assert!(object["dls"]["shape_reduction_pct"]["mean"].is_null());
        // The controller entries read back as ControllerSummary.
        let back: ControllerSummary = serde_json::from_value(qp.clone()).unwrap();
        assert_eq!(back, s["qp-shape"]);
    }

    #[test]
    fn markdown_has_table_two_rows_in_order() {
        let (mut paths, mut steps) = synthetic();
        let mut tip = path_record(0, "qp-tip", 1.5, 5.0);
        tip.shape_reduction_pct = Some(-3.25);
        paths.push(tip);
        steps.push(step(0, 0, "qp-tip", 1.2346));
        let s = summarize(&paths, &steps);
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("summary.md");
        write_summary_md(&file, "2", &s).unwrap();
        let md = std::fs::read_to_string(&file).unwrap();
        assert!(md.contains(
            "| Controller | Tube set | Mean Tip Error [mm] | Mean Shape Error [mm] \
             | Avg. Shape Reduction % | Fallbacks % | Time per waypoint [ms] (mean / median) |"
        ));
        // Tip 1, 3, 2: SE 1/sqrt(3) = 0.577; shape 2, 4, 6: SE 2/sqrt(3) = 1.155; reductions
        // 50, 20: SE 15; fallbacks 10, 0, 5: SE 2.89. One path: no SE.
        let qp_shape = md.find(
            "| QP Shape | 2 | 2.00 ± 0.82 (SE 0.58) | 4.00 ± 1.63 (SE 1.15) | 35.00 (SE 15.00) \
             | 5.00 (SE 2.89) | 2.500 / 2.500 |",
        );
        let qp_tip =
            md.find("| QP Tip | 2 | 1.50 ± 0.00 | 5.00 ± 0.00 | -3.25 | 0.00 | 1.235 / 1.235 |");
        let dls = md.find(
            "| DLS Tip | 2 | 0.20 ± 0.10 (SE 0.10) | 6.00 ± 2.00 (SE 2.00) | – | 0.00 (SE 0.00) \
             | 0.533 / 0.500 |",
        );
        assert!(
            qp_shape.is_some() && qp_tip.is_some() && dls.is_some(),
            "{md}"
        );
        assert!(qp_shape < qp_tip && qp_tip < dls, "row order:\n{md}");
        assert!(md.contains("maximum over each path"));
    }
}
