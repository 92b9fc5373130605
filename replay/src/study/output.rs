//! The study's written results: the per-controller summary behind Table II ([`summarize`]),
//! the waypoint and path tables as Parquet and CSV ([`write_tables`]), the summary as JSON
//! ([`write_summary_json`]) and as a Markdown table in Table II's layout
//! ([`write_summary_md`]).

use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;

use polars::prelude::{Column, CsvWriter, DataFrame, ParquetWriter, SerWriter};

use super::records::{ControllerSummary, Mean, MeanMedian, MeanStd, PathRecord, WaypointRecord};
use crate::error::{ReplayError, Result};

/// The controller keys of Table II in its row order, with their display names.
pub const TABLE_ROWS: [(&str, &str); 3] = [
    ("qp-shape", "QP Shape"),
    ("qp-tip", "QP Tip"),
    ("dls", "DLS Tip"),
];

/// The display name of a controller key (`qp-shape` → `QP Shape`); unknown keys as given.
pub fn display_name(controller: &str) -> &str {
    TABLE_ROWS
        .iter()
        .find(|(key, _)| *key == controller)
        .map_or(controller, |(_, name)| name)
}

/// Arithmetic mean; NaN for no values.
pub(crate) fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        f64::NAN
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

/// Mean and population standard deviation; NaN for no values.
fn mean_std(values: &[f64]) -> MeanStd {
    let m = mean(values);
    let variance = mean(&values.iter().map(|v| (v - m).powi(2)).collect::<Vec<_>>());
    MeanStd {
        mean: m,
        std: variance.sqrt(),
    }
}

/// Median (mean of the middle two for an even count); NaN for no values.
pub(crate) fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => sorted[n / 2],
        _ => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

/// Table II per controller key: one [`ControllerSummary`] for every controller that has path
/// records.
///
/// - `max_tip_error_mm`, `max_shape_error_mm`: mean and population std over the controller's
///   paths of the per-path maxima;
/// - `shape_reduction_pct`: mean over the paths where it is `Some` (`None` if there are none);
/// - `fallback_pct`: mean over paths of each path's `fallback_pct`;
/// - `time_per_waypoint_ms`: mean and median of `solve_time_ms` over all of the controller's
///   waypoint records (NaN when there are none);
/// - `waypoints`: the number of the controller's waypoint records.
///
/// Waypoint records of a controller without path records are ignored.
pub fn summarize(
    paths: &[PathRecord],
    steps: &[WaypointRecord],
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
            let reductions: Vec<f64> = records
                .iter()
                .filter_map(|r| r.shape_reduction_pct)
                .collect();
            let fallbacks: Vec<f64> = records.iter().map(|r| r.fallback_pct).collect();
            let times: Vec<f64> = steps
                .iter()
                .filter(|s| s.controller == controller)
                .map(|s| s.solve_time_ms)
                .collect();
            let summary = ControllerSummary {
                max_tip_error_mm: mean_std(&tip),
                max_shape_error_mm: mean_std(&shape),
                shape_reduction_pct: Mean {
                    mean: (!reductions.is_empty()).then(|| mean(&reductions)),
                },
                fallback_pct: mean(&fallbacks),
                time_per_waypoint_ms: MeanMedian {
                    mean: mean(&times),
                    median: median(&times),
                },
                waypoints: times.len() as u64,
            };
            (controller.to_owned(), summary)
        })
        .collect()
}

/// The number of tubes `n` behind joint vectors of `2n` entries (the longest one decides).
fn tube_count(steps: &[WaypointRecord]) -> usize {
    steps
        .iter()
        .map(|s| s.q.len().div_ceil(2))
        .max()
        .unwrap_or(0)
}

/// The waypoint table: one row per [`WaypointRecord`], vectors split into scalar columns.
fn waypoints_frame(steps: &[WaypointRecord]) -> polars::prelude::PolarsResult<DataFrame> {
    let n = tube_count(steps);
    let u32s = |name: &str, f: &dyn Fn(&WaypointRecord) -> u32| {
        Column::new(name.into(), steps.iter().map(f).collect::<Vec<u32>>())
    };
    let f64s = |name: &str, f: &dyn Fn(&WaypointRecord) -> f64| {
        Column::new(name.into(), steps.iter().map(f).collect::<Vec<f64>>())
    };
    let strs = |name: &str, f: &dyn Fn(&WaypointRecord) -> &str| {
        Column::new(name.into(), steps.iter().map(f).collect::<Vec<&str>>())
    };
    let mut columns = vec![
        u32s("path", &|s| s.path),
        u32s("waypoint", &|s| s.waypoint),
        strs("controller", &|s| &s.controller),
        strs("used", &|s| &s.used),
        Column::new(
            "fallback".into(),
            steps.iter().map(|s| s.fallback).collect::<Vec<bool>>(),
        ),
        strs("qp_status", &|s| &s.qp_status),
        u32s("dls_iterations", &|s| s.dls_iterations),
        f64s("tip_error_mm", &|s| s.tip_error_mm),
        f64s("shape_error_points_mm", &|s| s.shape_error_points_mm),
        f64s("shape_error_mm", &|s| s.shape_error_mm),
        f64s("solve_time_ms", &|s| s.solve_time_ms),
    ];
    for (prefix, field) in [("target", 0), ("tip", 1)] {
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            let values: Vec<f64> = steps
                .iter()
                .map(|s| if field == 0 { s.target_mm } else { s.tip_mm }[axis])
                .collect();
            columns.push(Column::new(
                format!("{prefix}_{name}_mm").as_str().into(),
                values,
            ));
        }
    }
    // q = [l1 .. ln, a1 .. an]; a shorter q leaves nulls.
    for (offset, unit) in [(0, "mm"), (n, "rad")] {
        let letter = if offset == 0 { "l" } else { "a" };
        for i in 0..n {
            let values: Vec<Option<f64>> =
                steps.iter().map(|s| s.q.get(offset + i).copied()).collect();
            columns.push(Column::new(
                format!("{letter}{}_{unit}", i + 1).as_str().into(),
                values,
            ));
        }
    }
    DataFrame::new(steps.len(), columns)
}

/// The path table: one row per [`PathRecord`]; `shape_reduction_pct` null where `None`.
fn paths_frame(paths: &[PathRecord]) -> polars::prelude::PolarsResult<DataFrame> {
    let u32s = |name: &str, f: &dyn Fn(&PathRecord) -> u32| {
        Column::new(name.into(), paths.iter().map(f).collect::<Vec<u32>>())
    };
    let f64s = |name: &str, f: &dyn Fn(&PathRecord) -> f64| {
        Column::new(name.into(), paths.iter().map(f).collect::<Vec<f64>>())
    };
    let columns = vec![
        u32s("path", &|p| p.path),
        Column::new(
            "controller".into(),
            paths
                .iter()
                .map(|p| p.controller.as_str())
                .collect::<Vec<&str>>(),
        ),
        u32s("waypoints", &|p| p.waypoints),
        f64s("max_tip_error_mm", &|p| p.max_tip_error_mm),
        f64s("max_shape_error_mm", &|p| p.max_shape_error_mm),
        u32s("fallbacks", &|p| p.fallbacks),
        f64s("fallback_pct", &|p| p.fallback_pct),
        f64s("mean_time_ms", &|p| p.mean_time_ms),
        f64s("median_time_ms", &|p| p.median_time_ms),
        Column::new(
            "shape_reduction_pct".into(),
            paths
                .iter()
                .map(|p| p.shape_reduction_pct)
                .collect::<Vec<Option<f64>>>(),
        ),
    ];
    DataFrame::new(paths.len(), columns)
}

/// An [`ReplayError::Output`] naming `path`.
pub(crate) fn output_error(path: &Path, reason: impl std::fmt::Display) -> ReplayError {
    ReplayError::Output {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// Writes `frame` as `<dir>/<stem>.parquet` and `<dir>/<stem>.csv`.
pub(crate) fn write_frame(dir: &Path, stem: &str, frame: &mut DataFrame) -> Result<()> {
    let parquet = dir.join(format!("{stem}.parquet"));
    let file = File::create(&parquet).map_err(|e| output_error(&parquet, e))?;
    ParquetWriter::new(file)
        .finish(frame)
        .map_err(|e| output_error(&parquet, e))?;
    let csv = dir.join(format!("{stem}.csv"));
    let file = File::create(&csv).map_err(|e| output_error(&csv, e))?;
    CsvWriter::new(file)
        .include_header(true)
        .finish(frame)
        .map_err(|e| output_error(&csv, e))?;
    Ok(())
}

/// Writes `waypoints.parquet`, `waypoints.csv`, `paths.parquet` and `paths.csv` into `dir`
/// (created if missing).
///
/// Waypoint columns: `path waypoint controller used fallback qp_status dls_iterations
/// tip_error_mm shape_error_points_mm shape_error_mm solve_time_ms target_x_mm target_y_mm
/// target_z_mm tip_x_mm tip_y_mm tip_z_mm`, then `l1_mm .. ln_mm a1_rad .. an_rad` for joint
/// vectors of `2n` entries (null where a record's `q` is shorter). Path columns: the fields of
/// [`PathRecord`] in order, `shape_reduction_pct` null where `None`.
pub fn write_tables(dir: &Path, steps: &[WaypointRecord], paths: &[PathRecord]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| output_error(dir, e))?;
    let mut waypoints =
        waypoints_frame(steps).map_err(|e| output_error(&dir.join("waypoints.parquet"), e))?;
    write_frame(dir, "waypoints", &mut waypoints)?;
    let mut path_table =
        paths_frame(paths).map_err(|e| output_error(&dir.join("paths.parquet"), e))?;
    write_frame(dir, "paths", &mut path_table)
}

/// Writes a text file, naming it in the error.
pub(crate) fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| output_error(path, e))
}

/// Writes the summaries as one pretty-printed JSON object: each controller key maps to the
/// serde form of its [`ControllerSummary`] (`max_tip_error_mm: {mean, std}`,
/// `max_shape_error_mm: {mean, std}`, `shape_reduction_pct: {mean}`, `fallback_pct`,
/// `time_per_waypoint_ms: {mean, median}`, `waypoints`), and `"meta"` maps to `meta` (tube
/// set, path count, seed, m, command line, ...). Non-finite numbers are written as `null`.
pub fn write_summary_json(
    path: &Path,
    summaries: &BTreeMap<String, ControllerSummary>,
    meta: &serde_json::Value,
) -> Result<()> {
    let mut object = serde_json::Map::new();
    for (controller, summary) in summaries {
        let value = serde_json::to_value(summary).map_err(|e| output_error(path, e))?;
        object.insert(controller.clone(), value);
    }
    object.insert("meta".to_owned(), meta.clone());
    let mut text = serde_json::to_string_pretty(&serde_json::Value::Object(object))
        .map_err(|e| output_error(path, e))?;
    text.push('\n');
    write_text(path, &text)
}

/// `value` with `decimals` decimals, `–` when not finite.
fn fixed(value: f64, decimals: usize) -> String {
    if value.is_finite() {
        format!("{value:.decimals$}")
    } else {
        "–".to_owned()
    }
}

/// The Markdown form of Table II (see [`write_summary_md`]).
pub fn summary_markdown(
    tube_set_label: &str,
    summaries: &BTreeMap<String, ControllerSummary>,
) -> String {
    let mut rows: Vec<(&str, &ControllerSummary)> = TABLE_ROWS
        .iter()
        .filter_map(|(key, _)| summaries.get_key_value(*key))
        .map(|(key, summary)| (key.as_str(), summary))
        .collect();
    rows.extend(
        summaries
            .iter()
            .filter(|(key, _)| TABLE_ROWS.iter().all(|(known, _)| known != key))
            .map(|(key, summary)| (key.as_str(), summary)),
    );
    let mut md = String::new();
    md.push_str(&format!(
        "## Maximum tip and shape errors, tube set {tube_set_label}\n\n"
    ));
    md.push_str(
        "| Controller | Tube set | Mean Tip Error [mm] | Mean Shape Error [mm] \
         | Avg. Shape Reduction % | Fallbacks % | Time per waypoint [ms] (mean / median) |\n",
    );
    md.push_str("|---|---|---:|---:|---:|---:|---:|\n");
    for (key, s) in &rows {
        let reduction = s
            .shape_reduction_pct
            .mean
            .map_or_else(|| "–".to_owned(), |r| fixed(r, 2));
        md.push_str(&format!(
            "| {} | {} | {} ± {} | {} ± {} | {} | {} | {} / {} |\n",
            display_name(key),
            tube_set_label,
            fixed(s.max_tip_error_mm.mean, 2),
            fixed(s.max_tip_error_mm.std, 2),
            fixed(s.max_shape_error_mm.mean, 2),
            fixed(s.max_shape_error_mm.std, 2),
            reduction,
            fixed(s.fallback_pct, 2),
            fixed(s.time_per_waypoint_ms.mean, 3),
            fixed(s.time_per_waypoint_ms.median, 3),
        ));
    }
    md.push_str(
        "\nTip and shape errors are the maximum over each path (the paper's ē_tip and \
         ē_shape; the shape error is the mean distance over the backbone sampled every 1 mm), \
         then mean ± population standard deviation over paths. Shape reduction is \
         r = (ē_shape,DLS − ē_shape) / ē_shape,DLS · 100 per path against DLS on the same path, \
         averaged over paths (– for DLS itself). Fallbacks are the waypoints at which \
         Algorithm 1 fell back to the DLS step, in percent of each path's waypoints, averaged \
         over paths. Time is the wall time of one waypoint's step over all waypoints.\n",
    );
    let counts: Vec<String> = rows
        .iter()
        .map(|(key, s)| format!("{} {}", display_name(key), s.waypoints))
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
    use polars::prelude::{CsvReadOptions, ParquetReader, SerReader};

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
            waypoint,
            controller: controller.to_owned(),
            used: controller.to_owned(),
            fallback: false,
            qp_status: "solved".to_owned(),
            dls_iterations: 0,
            tip_error_mm: 0.5,
            shape_error_points_mm: 0.25,
            shape_error_mm: 0.75,
            solve_time_ms: time_ms,
            target_mm: [1.0, 2.0, 3.0],
            tip_mm: [1.5, 2.5, 3.5],
            q: vec![45.0, 35.0, 25.0, 0.1, 0.2, 0.3],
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
        // tip 1, 3, 2: mean 2, population variance (1 + 1 + 0) / 3.
        assert!(close(qp.max_tip_error_mm.mean, 2.0));
        assert!(close(qp.max_tip_error_mm.std, (2.0f64 / 3.0).sqrt()));
        // shape 2, 4, 6: mean 4, variance (4 + 0 + 4) / 3.
        assert!(close(qp.max_shape_error_mm.mean, 4.0));
        assert!(close(qp.max_shape_error_mm.std, (8.0f64 / 3.0).sqrt()));
        // Reductions 50, 20 (the third path has none).
        assert_eq!(qp.shape_reduction_pct.mean, Some(35.0));
        // Fallbacks 10, 0, 5.
        assert!(close(qp.fallback_pct, 5.0));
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
        assert!(close(dls.fallback_pct, 0.0));
        assert!(close(dls.time_per_waypoint_ms.mean, 1.6 / 3.0));
        assert!(close(dls.time_per_waypoint_ms.median, 0.5));
        assert_eq!(dls.waypoints, 3);
    }

    #[test]
    fn summarize_of_nothing_is_empty() {
        assert!(summarize(&[], &[]).is_empty());
    }

    #[test]
    fn tables_round_trip_through_parquet_and_csv() {
        let (mut paths, mut steps) = synthetic();
        steps[1].fallback = true;
        steps[1].used = "dls".to_owned();
        steps[2].q = vec![40.0, 30.0, 20.0, 1.0, 2.0]; // short: a3 null
        paths[0].fallbacks = 1;
        let dir = tempfile::tempdir().unwrap();
        write_tables(dir.path(), &steps, &paths).unwrap();

        let file = File::open(dir.path().join("waypoints.parquet")).unwrap();
        let wp = ParquetReader::new(file).finish().unwrap();
        let names: Vec<String> = wp
            .get_column_names()
            .iter()
            .map(|n| n.to_string())
            .collect();
        assert_eq!(
            names,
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
        assert_eq!(wp.height(), steps.len());
        let time = wp.column("solve_time_ms").unwrap().f64().unwrap();
        assert_eq!(time.get(0), Some(4.0));
        assert_eq!(time.get(6), Some(0.9));
        let used = wp.column("used").unwrap().str().unwrap();
        assert_eq!(used.get(1), Some("dls"));
        let fallback = wp.column("fallback").unwrap().bool().unwrap();
        assert_eq!(fallback.get(1), Some(true));
        assert_eq!(fallback.get(0), Some(false));
        let a3 = wp.column("a3_rad").unwrap().f64().unwrap();
        assert_eq!(a3.get(0), Some(0.3));
        assert_eq!(a3.get(2), None);
        let a2 = wp.column("a2_rad").unwrap().f64().unwrap();
        assert_eq!(a2.get(2), Some(2.0));
        let tip_z = wp.column("tip_z_mm").unwrap().f64().unwrap();
        assert_eq!(tip_z.get(3), Some(3.5));
        let path_col = wp.column("path").unwrap().u32().unwrap();
        assert_eq!(path_col.get(2), Some(1));

        let file = File::open(dir.path().join("paths.parquet")).unwrap();
        let pt = ParquetReader::new(file).finish().unwrap();
        assert_eq!(pt.height(), paths.len());
        assert_eq!(pt.width(), 10);
        let red = pt.column("shape_reduction_pct").unwrap().f64().unwrap();
        assert_eq!(red.get(0), Some(50.0));
        assert_eq!(red.get(2), None);
        assert_eq!(red.get(3), None);
        let controller = pt.column("controller").unwrap().str().unwrap();
        assert_eq!(controller.get(4), Some("dls"));
        let tip = pt.column("max_tip_error_mm").unwrap().f64().unwrap();
        assert_eq!(tip.get(1), Some(3.0));
        let fallbacks = pt.column("fallbacks").unwrap().u32().unwrap();
        assert_eq!(fallbacks.get(0), Some(1));

        for (stem, rows, width) in [("waypoints", steps.len(), 23), ("paths", paths.len(), 10)] {
            let csv = CsvReadOptions::default()
                .with_has_header(true)
                .try_into_reader_with_file_path(Some(dir.path().join(format!("{stem}.csv"))))
                .unwrap()
                .finish()
                .unwrap();
            assert_eq!(csv.height(), rows, "{stem}.csv");
            assert_eq!(csv.width(), width, "{stem}.csv");
        }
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
        let csv = CsvReadOptions::default()
            .with_has_header(true)
            .try_into_reader_with_file_path(Some(dir.path().join("waypoints.csv")))
            .unwrap()
            .finish()
            .unwrap();
        let l1 = csv.column("l1_mm").unwrap().f64().unwrap();
        assert_eq!(l1.get(2), Some(40.0));
        assert_eq!(csv.column("a3_rad").unwrap().null_count(), 1);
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
        let file = File::open(sub.join("paths.parquet")).unwrap();
        let pt = ParquetReader::new(file).finish().unwrap();
        assert_eq!(pt.height(), 0);
        assert_eq!(pt.width(), 10);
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
                "shape_reduction_pct",
                "time_per_waypoint_ms",
                "waypoints",
            ]
        );
        assert_eq!(keys_of(&qp["max_tip_error_mm"]), ["mean", "std"]);
        assert_eq!(keys_of(&qp["max_shape_error_mm"]), ["mean", "std"]);
        assert_eq!(keys_of(&qp["shape_reduction_pct"]), ["mean"]);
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
        let qp_shape =
            md.find("| QP Shape | 2 | 2.00 ± 0.82 | 4.00 ± 1.63 | 35.00 | 5.00 | 2.500 / 2.500 |");
        let qp_tip =
            md.find("| QP Tip | 2 | 1.50 ± 0.00 | 5.00 ± 0.00 | -3.25 | 0.00 | 1.235 / 1.235 |");
        let dls = md.find("| DLS Tip | 2 | 0.20 ± 0.10 | 6.00 ± 2.00 | – | 0.00 | 0.533 / 0.500 |");
        assert!(
            qp_shape.is_some() && qp_tip.is_some() && dls.is_some(),
            "{md}"
        );
        assert!(qp_shape < qp_tip && qp_tip < dls, "row order:\n{md}");
        assert!(md.contains("maximum over each path"));
    }
}
