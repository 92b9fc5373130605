//! The report's files ([`write_all`]): `reduction.{csv,parquet,md}` (per target, phase and
//! camera), `runs.{csv,parquet}` (per run, camera and phase), `frames.{csv,parquet}` (per
//! frame), `timing.{csv,parquet}` (computation time per waypoint), `summary.json`,
//! `report.md`, the plots (PNG and SVG) and `index.html` showing all of them. Controllers are
//! named by [`ControllerKind::display_name_of`] where a table shows a name, by key elsewhere;
//! the notes are the warnings' [`Warnings::lines`].

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use ctr_formats::Warnings;
use ctr_robot::ControllerKind;
use ctr_tables::Table;
use serde_json::json;

use super::build::{ReductionRow, ReportContent};
use super::plots;
use super::strips::{Strip, write_strips};
use super::{MeasuredRun, ReportConfig};
use crate::error::{AnalyzeError, Result};

/// `label` made safe for a file name.
pub fn file_stem(label: &str) -> String {
    label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn write_text(path: &Path, text: &str) -> Result<PathBuf> {
    std::fs::write(path, text).map_err(|e| AnalyzeError::Output {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    Ok(path.to_path_buf())
}

/// The reduction table (all rows).
pub fn reduction_table(rows: &[ReductionRow]) -> Table {
    Table::new()
        .str("target", rows.iter().map(|r| r.target.clone()))
        .str("phase", rows.iter().map(|r| r.phase.name().to_owned()))
        .str("camera", rows.iter().map(|r| r.camera.clone()))
        .bool("chosen", rows.iter().map(|r| r.chosen))
        .f64("e_qp_px", rows.iter().map(|r| r.e_qp_px))
        .f64("e_dls_px", rows.iter().map(|r| r.e_dls_px))
        .f64_with("reduction_pct", 1, rows.iter().map(|r| r.reduction_pct))
        .f64("hausdorff_qp_px", rows.iter().map(|r| r.hausdorff_qp_px))
        .f64("hausdorff_dls_px", rows.iter().map(|r| r.hausdorff_dls_px))
        .f64("frechet_qp_px", rows.iter().map(|r| r.frechet_qp_px))
        .f64("frechet_dls_px", rows.iter().map(|r| r.frechet_dls_px))
        .f64("mean_qp_px", rows.iter().map(|r| r.mean_qp_px))
        .f64("mean_dls_px", rows.iter().map(|r| r.mean_dls_px))
        .f64_with(
            "mean_reduction_pct",
            1,
            rows.iter().map(|r| r.mean_reduction_pct),
        )
        .u64("frames_qp", rows.iter().map(|r| r.frames_qp))
        .u64("frames_dls", rows.iter().map(|r| r.frames_dls))
}

fn runs_table(b: &ReportContent) -> Table {
    let r = &b.run_phases;
    Table::new()
        .str("target", r.iter().map(|r| r.target.clone()))
        .str("run", r.iter().map(|r| r.run.clone()))
        .str("kind", r.iter().map(|r| r.kind.clone()))
        .str("controller", r.iter().map(|r| r.controller.clone()))
        .str("camera", r.iter().map(|r| r.camera.clone()))
        .bool("chosen", r.iter().map(|r| r.chosen))
        .str("phase", r.iter().map(|r| r.phase.name().to_owned()))
        .u64("frames", r.iter().map(|r| r.frames))
        .u64("measured", r.iter().map(|r| r.measured))
        .f64("max_px", r.iter().map(|r| r.max_px))
        .f64("mean_px", r.iter().map(|r| r.mean_px))
        .f64("hausdorff_px", r.iter().map(|r| r.hausdorff_px))
        .f64("frechet_px", r.iter().map(|r| r.frechet_px))
        .str("calibration", r.iter().map(|r| r.calibration.clone()))
        .str("desired_source", r.iter().map(|r| r.desired_source.clone()))
}

fn frames_table(runs: &[MeasuredRun]) -> Table {
    let mut text: [Vec<String>; 6] = Default::default();
    let (mut index, mut time_s) = (Vec::new(), Vec::new());
    let mut e: [Vec<Option<f64>>; 4] = Default::default();
    for r in runs {
        let t0 = r.measure.start_nanos();
        for cam in &r.measure.cameras {
            for f in &cam.frames {
                for (col, v) in text.iter_mut().zip([
                    &r.run.target,
                    &r.run.name,
                    &r.run.controller,
                    &cam.camera,
                    f.phase.name(),
                    &f.status,
                ]) {
                    col.push(v.to_owned());
                }
                index.push(f.index as u64);
                time_s.push(Some((f.log_time_nanos as f64 - t0 as f64) * 1e-9));
                e[0].push(f.errors.map(|e| e.max_px));
                e[1].push(f.errors.map(|e| e.mean_px));
                e[2].push(f.errors.map(|e| e.hausdorff_px));
                e[3].push(f.errors.map(|e| e.frechet_px));
            }
        }
    }
    let [target, run, controller, camera, phase, status] = text;
    let [e0, e1, e2, e3] = e;
    Table::new()
        .str("target", target)
        .str("run", run)
        .str("controller", controller)
        .str("camera", camera)
        .str("phase", phase)
        .u64("frame", index)
        .f64_with("time_s", 3, time_s)
        .str("status", status)
        .f64("max_px", e0)
        .f64("mean_px", e1)
        .f64("hausdorff_px", e2)
        .f64("frechet_px", e3)
}

fn timing_table(b: &ReportContent) -> Table {
    let r = &b.timing;
    Table::new()
        .str("target", r.iter().map(|r| r.target.clone()))
        .str("run", r.iter().map(|r| r.run.clone()))
        .str("controller", r.iter().map(|r| r.controller.clone()))
        .u64("waypoints", r.iter().map(|r| r.waypoints))
        .f64_with("mean_solve_ms", 3, r.iter().map(|r| r.mean_solve_ms))
        .f64_with("max_solve_ms", 3, r.iter().map(|r| r.max_solve_ms))
        .u64("fallbacks", r.iter().map(|r| r.fallbacks))
}

fn controller_timing_table(b: &ReportContent) -> Table {
    let r = &b.controller_timing;
    Table::new()
        .str(
            "controller",
            r.iter()
                .map(|r| ControllerKind::display_name_of(&r.controller).to_owned()),
        )
        .u64("runs", r.iter().map(|r| r.runs))
        .u64("waypoints", r.iter().map(|r| r.waypoints))
        .f64_with(
            "mean computation time per waypoint (ms)",
            3,
            r.iter().map(|r| r.mean_solve_ms),
        )
}

/// The headline table: per target the chosen camera's errors in each phase, as the paper
/// reports them.
fn headline_table(b: &ReportContent) -> Table {
    let rows: Vec<&ReductionRow> = b.reduction.iter().filter(|r| r.chosen).collect();
    Table::new()
        .str("target", rows.iter().map(|r| r.target.clone()))
        .str("camera", rows.iter().map(|r| r.camera.clone()))
        .str("phase", rows.iter().map(|r| r.phase.name().to_owned()))
        .f64("QP shape e (px)", rows.iter().map(|r| r.e_qp_px))
        .f64("DLS e (px)", rows.iter().map(|r| r.e_dls_px))
        .f64_with("reduction (%)", 1, rows.iter().map(|r| r.reduction_pct))
        .f64("QP shape mean (px)", rows.iter().map(|r| r.mean_qp_px))
        .f64("DLS mean (px)", rows.iter().map(|r| r.mean_dls_px))
        .f64_with(
            "mean reduction (%)",
            1,
            rows.iter().map(|r| r.mean_reduction_pct),
        )
}

/// The plots: (file stem, caption).
fn plot_list(b: &ReportContent) -> Vec<(String, String)> {
    let mut out = vec![(
        "fig8_commands_3d".to_owned(),
        "Fig. 8: commanded tip positions, the smoothed desired shape at the end, and the targets \
         (robot frame)"
            .to_owned(),
    )];
    for t in &b.targets {
        let s = file_stem(&t.target);
        out.push((
            format!("fig9_shapes_{s}"),
            format!(
                "Fig. 9, {}: the segmented robot shape over time in each camera plane, {} and {}, \
                 with the projected desired shape",
                t.target,
                ControllerKind::QpShape.display_name(),
                ControllerKind::Dls.display_name()
            ),
        ));
        out.push((
            format!("pixel_error_{s}"),
            format!(
                "{}: pixel shape error per frame (max centerline-to-desired distance)",
                t.target
            ),
        ));
    }
    out
}

fn markdown(
    config: &ReportConfig,
    runs: &[MeasuredRun],
    b: &ReportContent,
    warnings: &Warnings,
) -> String {
    let mut s = String::from("# Shape-control report: 2D pixel shape error\n\n");
    let _ = writeln!(
        s,
        "Pixel shape error: per frame, the maximum distance from the segmented centerline to \
         the desired shape of that instant projected into the image (point to segment); per \
         run, camera and phase the maximum over frames. Reduction r = (e_DLS − e_QP) / e_DLS × \
         100. The chosen camera per target is the one showing the most lateral motion of the \
         commanded tip.\n"
    );
    let _ = writeln!(
        s,
        "## Reduction on the chosen camera\n\n{}",
        headline_table(b).markdown()
    );
    let _ = writeln!(
        s,
        "## Every camera\n\n{}",
        reduction_table(&b.reduction).markdown()
    );
    let choice = Table::new()
        .str("target", b.cameras_chosen.iter().map(|c| c.target.clone()))
        .str(
            "chosen camera",
            b.cameras_chosen.iter().map(|c| c.camera.clone()),
        )
        .str(
            "chosen by",
            b.cameras_chosen.iter().map(|c| c.chosen_by.clone()),
        )
        .str(
            "lateral motion of the commanded tip (RMS px)",
            b.cameras_chosen.iter().map(|c| {
                c.lateral_motion_px
                    .iter()
                    .map(|(n, m)| match m {
                        Some(m) => format!("{n}: {m:.1}"),
                        None => format!("{n}: –"),
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            }),
        );
    let _ = writeln!(s, "## Cameras\n\n{}", choice.markdown());
    let _ = writeln!(
        s,
        "## Computation time per waypoint\n\n{}\n{}",
        controller_timing_table(b).markdown(),
        timing_table(b).markdown()
    );
    let inputs = Table::new()
        .str("run", runs.iter().map(|r| r.run.name.clone()))
        .str("kind", runs.iter().map(|r| r.run.kind.key().to_owned()))
        .str("target", runs.iter().map(|r| r.run.target.clone()))
        .str("controller", runs.iter().map(|r| r.run.controller.clone()))
        .str(
            "desired shape from",
            runs.iter().map(|r| r.measure.desired_source.clone()),
        )
        .str(
            "calibration",
            runs.iter().map(|r| {
                r.measure
                    .cameras
                    .iter()
                    .map(|c| match c.calibration.rms_px {
                        Some(rms) => {
                            format!("{}: {} (RMS {rms:.2} px)", c.camera, c.calibration.source)
                        }
                        None => format!("{}: {}", c.camera, c.calibration.source),
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            }),
        );
    let _ = writeln!(
        s,
        "## Runs\n\nCalibration mode `{}`.\n\n{}",
        config.calibration.key(),
        inputs.markdown()
    );
    let _ = writeln!(
        s,
        "## Per run, camera and phase\n\n{}",
        runs_table(b).markdown()
    );
    if !warnings.is_empty() {
        let _ = writeln!(s, "## Notes\n");
        for w in warnings.lines() {
            let _ = writeln!(s, "- {w}");
        }
        s.push('\n');
    }
    let _ = writeln!(s, "## Plots\n");
    for (stem, caption) in plot_list(b) {
        let _ = writeln!(s, "![{caption}]({stem}.png)\n");
    }
    s
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `t` as an HTML table in a box that scrolls sideways when the table is wider than the page.
fn html_table(t: &Table) -> String {
    let mut s = String::from("<div class=\"table-scroll\"><table>\n<tr>");
    for n in t.names() {
        let _ = write!(s, "<th>{}</th>", html_escape(n));
    }
    s.push_str("</tr>\n");
    for row in 0..t.rows() {
        s.push_str("<tr>");
        for n in t.names() {
            let _ = write!(
                s,
                "<td>{}</td>",
                html_escape(&t.cell(n, row).unwrap_or_default())
            );
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</table></div>\n");
    s
}

fn html(b: &ReportContent, warnings: &Warnings, strips: &[Strip]) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>Shape-control report</title>\n<style>\n\
         body { font-family: sans-serif; max-width: 1300px; margin: 2em auto; color: #222; }\n\
         .table-scroll { overflow-x: auto; max-width: 100%; margin: 1em 0; }\n\
         table { border-collapse: collapse; font-size: 14px; }\n\
         th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: right; }\n\
         th { background: #f2f2f2; }\n\
         td:first-child, th:first-child { text-align: left; }\n\
         figure { margin: 2em 0; } img { max-width: 100%; border: 1px solid #ddd; }\n\
         img.strip { max-width: none; }\n\
         figcaption { font-size: 15px; margin-top: 0.4em; }\n\
         </style>\n</head>\n<body>\n<h1>Shape-control report: 2D pixel shape error</h1>\n",
    );
    s.push_str(
        "<p>Per frame, the maximum distance from the segmented centerline to the desired shape \
         of that instant projected into the image; per run, camera and phase the maximum over \
         frames. Reduction r = (e<sub>DLS</sub> − e<sub>QP</sub>) / e<sub>DLS</sub> × 100. \
         Tables: <a href=\"reduction.csv\">reduction.csv</a>, \
         <a href=\"runs.csv\">runs.csv</a>, <a href=\"frames.csv\">frames.csv</a>, \
         <a href=\"timing.csv\">timing.csv</a> (and .parquet), \
         <a href=\"report.md\">report.md</a>, <a href=\"summary.json\">summary.json</a>.</p>\n",
    );
    let _ = write!(
        s,
        "<h2>Reduction on the chosen camera</h2>\n{}<h2>Every camera</h2>\n{}\
         <h2>Computation time per waypoint</h2>\n{}",
        html_table(&headline_table(b)),
        html_table(&reduction_table(&b.reduction)),
        html_table(&controller_timing_table(b)),
    );
    if !warnings.is_empty() {
        s.push_str("<h2>Notes</h2>\n<ul>\n");
        for w in warnings.lines() {
            let _ = writeln!(s, "<li>{}</li>", html_escape(&w));
        }
        s.push_str("</ul>\n");
    }
    s.push_str("<h2>Plots</h2>\n");
    for (stem, caption) in plot_list(b) {
        let _ = writeln!(
            s,
            "<figure><a href=\"{stem}.svg\"><img src=\"{stem}.png\" alt=\"{c}\"></a>\
             <figcaption>{c} (<a href=\"{stem}.svg\">SVG</a>)</figcaption></figure>",
            c = html_escape(&caption)
        );
    }
    if !strips.is_empty() {
        s.push_str(
            "<h2>What was measured</h2>\n<p>Per target, camera and run: the frames of the \
             shapes figure's instants and the frame with the largest error, with the segmented \
             centerline and the projected desired shape drawn over them.</p>\n",
        );
        for strip in strips {
            let _ = writeln!(
                s,
                "<figure><div class=\"table-scroll\"><a href=\"{stem}.png\">\
                 <img class=\"strip\" src=\"{stem}.png\" alt=\"{c}\"></a></div>\
                 <figcaption>{c}</figcaption></figure>",
                stem = strip.stem,
                c = html_escape(&strip.caption)
            );
        }
    }
    s.push_str("</body>\n</html>\n");
    s
}

/// Writes every file of the report into `dir` (which exists); returns their paths.
///
/// # Errors
///
/// [`AnalyzeError::Output`] or [`AnalyzeError::Table`] naming the file that could not be
/// written.
pub fn write_all(
    dir: &Path,
    config: &ReportConfig,
    runs: &[MeasuredRun],
    b: &ReportContent,
    warnings: &Warnings,
) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    files.extend(reduction_table(&b.reduction).write(dir, "reduction")?);
    files.push(write_text(
        &dir.join("reduction.md"),
        &format!(
            "## Reduction on the chosen camera\n\n{}\n## Every camera\n\n{}",
            headline_table(b).markdown(),
            reduction_table(&b.reduction).markdown()
        ),
    )?);
    files.extend(runs_table(b).write(dir, "runs")?);
    files.extend(frames_table(runs).write(dir, "frames")?);
    files.extend(timing_table(b).write(dir, "timing")?);
    let summary = json!({
        "inputs": runs.iter().map(|r| json!({
            "run": r.run.name,
            "path": r.run.path.display().to_string(),
            "kind": r.run.kind.key(),
            "controller": r.run.controller,
            "target": r.run.target,
            "commands_session_id": r.run.commands_id,
            "desired_source": r.measure.desired_source,
        })).collect::<Vec<_>>(),
        "calibration_mode": config.calibration.key(),
        "reduction": b.reduction,
        "runs": b.run_phases,
        "timing": b.timing,
        "controller_timing": b.controller_timing,
        "cameras_chosen": b.cameras_chosen,
        "warnings": warnings.lines(),
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| AnalyzeError::Output {
        path: dir.join("summary.json"),
        reason: e.to_string(),
    })?;
    files.push(write_text(&dir.join("summary.json"), &(text + "\n"))?);
    files.push(write_text(
        &dir.join("report.md"),
        &markdown(config, runs, b, warnings),
    )?);
    plots::plot_commands_3d(dir, "fig8_commands_3d", &b.targets)?;
    for t in &b.targets {
        let s = file_stem(&t.target);
        plots::plot_shapes(dir, &format!("fig9_shapes_{s}"), t)?;
        plots::plot_error_over_time(dir, &format!("pixel_error_{s}"), t)?;
    }
    for (stem, _) in plot_list(b) {
        files.push(dir.join(format!("{stem}.png")));
        files.push(dir.join(format!("{stem}.svg")));
    }
    let strips = write_strips(dir, runs, &b.targets)?;
    files.extend(strips.iter().map(|s| dir.join(format!("{}.png", s.stem))));
    files.push(write_text(
        &dir.join("index.html"),
        &html(b, warnings, &strips),
    )?);
    Ok(files)
}
