//! The study's figures, each written as `<stem>.png` and `<stem>.svg`: the maximum errors per
//! path (Fig. 4, [`plot_max_errors_per_path`]), their distributions (Fig. 6,
//! [`plot_error_distributions`]) and the backbone's evolution along one path (Fig. 5,
//! [`plot_backbone_evolution`]).
//!
//! The primitives (embedded font, controller colours and markers, legends, axes) are
//! `ctr-figures`'; colours follow the paper's Fig. 9: QP shape mint/teal, QP tip orange, DLS
//! purple. Empty input gives a valid plot saying "no data"; non-finite values are left out.

use std::path::Path;

use ctr_figures::axis::{decimal_label, error_axis, finite_max, integer_label, widen};
use ctr_figures::draw::{
    caption, chart_2d, draw_markers, draw_mesh, draw_no_data, title_and_legend,
};
use ctr_figures::plotters::coord::Shift;
use ctr_figures::plotters::prelude::*;
use ctr_figures::style::{
    AXIS_DESC_PX, PANEL_TITLE_PX, TICK_LABEL_PX, controller_color, controller_marker, font,
    ordered_controllers,
};
use ctr_figures::{DrawResult, Figure, FigureError, Symbol, txt};
use ctr_robot::ControllerKind;

use super::records::{BackboneTrace, PathRecord};
use crate::error::{ReplayError, Result};

/// Size of Fig. 4, two panels stacked (px).
const SIZE_TALL_PX: (u32, u32) = (1600, 1100);
/// Size of Figs. 5 and 6, panels side by side (px).
const SIZE_WIDE_PX: (u32, u32) = (1600, 900);

/// The fallback threshold of Algorithm 1, drawn in the tip-error panel (mm).
const FALLBACK_THRESHOLD_MM: f64 = 3.0;

/// Draws `figure` into `<dir>/<stem>.png` and `<dir>/<stem>.svg` (`dir` created if missing).
fn render(dir: &Path, stem: &str, size_px: (u32, u32), figure: &impl Figure) -> Result<()> {
    ctr_figures::render(dir, stem, size_px, figure)
        .map_err(|FigureError { path, reason }| ReplayError::Output { path, reason })
}

/// Fig. 4's data.
struct MaxErrorsFigure<'a> {
    title: String,
    paths: &'a [PathRecord],
    max_paths: usize,
}

impl Figure for MaxErrorsFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let mut indices: Vec<u32> = self.paths.iter().map(|p| p.path).collect();
        indices.sort_unstable();
        indices.dedup();
        indices.truncate(self.max_paths);
        let chosen: Vec<&PathRecord> = self
            .paths
            .iter()
            .filter(|p| indices.binary_search(&p.path).is_ok())
            .collect();
        let controllers = ordered_controllers(chosen.iter().map(|p| p.controller.as_str()));

        let mut legend: Vec<(String, Symbol)> = controllers
            .iter()
            .map(|c| {
                (
                    ControllerKind::display_name_of(c).to_owned(),
                    Symbol::Series(controller_color(c), controller_marker(c)),
                )
            })
            .collect();
        legend.push((
            format!("fallback threshold ({FALLBACK_THRESHOLD_MM} mm)"),
            Symbol::Dashed(BLACK),
        ));
        let body = title_and_legend(root, &self.title, &legend)?;
        let panels = body.split_evenly((2, 1));

        let (x_lo, x_hi) = match (indices.first(), indices.last()) {
            (Some(&a), Some(&b)) => (f64::from(a) - 0.6, f64::from(b) + 0.6),
            _ => (-0.6, 0.6),
        };
        let x_labels = (indices.len() + 1).clamp(2, 26);
        // Side-by-side offsets so markers at one path index do not hide each other.
        let n = controllers.len().max(1) as f64;
        let offset = |i: usize| (i as f64 - (n - 1.0) / 2.0) * 0.14;

        type Metric = fn(&PathRecord) -> f64;
        let metrics: [(&str, Metric, f64); 2] = [
            (
                "max. tip error [mm]",
                |p| p.max_tip_error_mm,
                FALLBACK_THRESHOLD_MM,
            ),
            ("max. shape error [mm]", |p| p.max_shape_error_mm, 0.0),
        ];
        for (panel, (y_desc, metric, at_least)) in panels.iter().zip(metrics) {
            let y_range = error_axis(finite_max(chosen.iter().map(|p| metric(p))), at_least * 1.1);
            let mut chart = chart_2d(panel, None, (x_lo, x_hi), y_range)?;
            draw_mesh(
                &mut chart,
                "path index",
                y_desc,
                x_labels,
                &integer_label,
                &decimal_label,
            )?;
            if at_least > 0.0 {
                txt(chart.draw_series(DashedLineSeries::new(
                    [(x_lo, at_least), (x_hi, at_least)],
                    10,
                    6,
                    BLACK.stroke_width(2),
                )))?;
            }
            for (i, controller) in controllers.iter().enumerate() {
                let mut points: Vec<(f64, f64)> = chosen
                    .iter()
                    .filter(|p| &p.controller == controller)
                    .map(|p| (f64::from(p.path) + offset(i), metric(p)))
                    .filter(|(_, y)| y.is_finite())
                    .collect();
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                let color = controller_color(controller);
                txt(chart.draw_series(LineSeries::new(
                    points.iter().copied(),
                    color.mix(0.7).stroke_width(2),
                )))?;
                draw_markers(&mut chart, &points, controller_marker(controller), color)?;
            }
            if chosen.is_empty() {
                draw_no_data(panel)?;
            }
        }
        Ok(())
    }
}

/// Fig. 4: the maximum tip error (top, with the 3 mm fallback threshold dashed) and the
/// maximum shape error (bottom) of each path under each controller, for the first `max_paths`
/// path indices; written as `<dir>/<stem>.png` and `.svg`.
pub fn plot_max_errors_per_path(
    dir: &Path,
    stem: &str,
    tube_set_label: &str,
    paths: &[PathRecord],
    max_paths: usize,
) -> Result<()> {
    let count = {
        let mut indices: Vec<u32> = paths.iter().map(|p| p.path).collect();
        indices.sort_unstable();
        indices.dedup();
        indices.len().min(max_paths)
    };
    let figure = MaxErrorsFigure {
        title: format!("Maximum errors per path, tube set {tube_set_label} ({count} paths)"),
        paths,
        max_paths,
    };
    render(dir, stem, SIZE_TALL_PX, &figure)
}

/// A "nice" bin width near `span / target_bins`: the nearest (on a log scale) of 1, 2, 2.5 and
/// 5 times a power of ten.
fn nice_bin_width(span: f64, target_bins: usize) -> f64 {
    let raw = span / target_bins.max(1) as f64;
    let power = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * power)
        .min_by(|a, b| (a / raw).ln().abs().total_cmp(&(b / raw).ln().abs()))
        .unwrap_or(power)
}

/// Shared histogram bins over every controller's values: `(first edge, width, count)`.
fn shared_bins(values: &[f64], target_bins: usize) -> (f64, f64, usize) {
    let lo = values
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .min(0.0);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = widen(lo, hi);
    let width = nice_bin_width(hi - lo, target_bins);
    let start = (lo / width).floor() * width;
    let count = (((hi - start) / width).floor() as usize + 1).max(1);
    (start, width, count)
}

/// Fig. 6's data.
struct DistributionsFigure<'a> {
    title: String,
    paths: &'a [PathRecord],
}

impl Figure for DistributionsFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let controllers = ordered_controllers(self.paths.iter().map(|p| p.controller.as_str()));
        let legend: Vec<(String, Symbol)> = controllers
            .iter()
            .map(|c| {
                (
                    ControllerKind::display_name_of(c).to_owned(),
                    Symbol::Line(controller_color(c), 14),
                )
            })
            .collect();
        let body = title_and_legend(root, &self.title, &legend)?;
        let panels = body.split_evenly((1, 2));

        type Metric = fn(&PathRecord) -> f64;
        let metrics: [(&str, &str, Metric); 2] = [
            (
                "(a) maximum tip error",
                "max. tip error per path [mm]",
                |p| p.max_tip_error_mm,
            ),
            (
                "(b) maximum shape error",
                "max. shape error per path [mm]",
                |p| p.max_shape_error_mm,
            ),
        ];
        let per_controller = controllers
            .iter()
            .map(|c| self.paths.iter().filter(|p| &p.controller == c).count())
            .max()
            .unwrap_or(0);
        let target_bins = ((1.5 * (per_controller as f64).sqrt()).ceil() as usize).clamp(8, 25);
        for (panel, (title, x_desc, metric)) in panels.iter().zip(metrics) {
            let values: Vec<f64> = self
                .paths
                .iter()
                .map(metric)
                .filter(|v| v.is_finite())
                .collect();
            let (start, width, bins) = shared_bins(&values, target_bins);
            let counts: Vec<Vec<usize>> = controllers
                .iter()
                .map(|c| {
                    let mut counts = vec![0usize; bins];
                    for p in self.paths.iter().filter(|p| &p.controller == c) {
                        let v = metric(p);
                        if v.is_finite() {
                            let bin = ((v - start) / width).floor().max(0.0) as usize;
                            counts[bin.min(bins - 1)] += 1;
                        }
                    }
                    counts
                })
                .collect();
            let top = counts.iter().flatten().copied().max().unwrap_or(0).max(1) as f64;
            let x_range = (start, start + width * bins as f64);
            let mut chart = chart_2d(panel, Some(title), x_range, (0.0, top * 1.12))?;
            draw_mesh(
                &mut chart,
                x_desc,
                "number of paths",
                (bins + 1).clamp(4, 12),
                &decimal_label,
                &integer_label,
            )?;
            // Overlaid histograms on the shared bins: translucent fills first, then every
            // controller's outline (a step line), so no outline hides behind a fill.
            let edge = |b: usize| start + width * b as f64;
            for (controller, counts) in controllers.iter().zip(&counts) {
                let fill = controller_color(controller).mix(0.22).filled();
                txt(
                    chart.draw_series(counts.iter().enumerate().filter(|(_, c)| **c > 0).map(
                        |(b, c)| Rectangle::new([(edge(b), 0.0), (edge(b + 1), *c as f64)], fill),
                    )),
                )?;
            }
            for (controller, counts) in controllers.iter().zip(&counts) {
                // From the first to the last non-empty bin, not along the whole axis.
                let (Some(first), Some(last)) = (
                    counts.iter().position(|c| *c > 0),
                    counts.iter().rposition(|c| *c > 0),
                ) else {
                    continue;
                };
                let mut outline = vec![(edge(first), 0.0)];
                for (b, c) in counts.iter().enumerate().take(last + 1).skip(first) {
                    outline.push((edge(b), *c as f64));
                    outline.push((edge(b + 1), *c as f64));
                }
                outline.push((edge(last + 1), 0.0));
                txt(chart.draw_series(LineSeries::new(
                    outline,
                    controller_color(controller).stroke_width(3),
                )))?;
            }
            if values.is_empty() {
                draw_no_data(panel)?;
            }
        }
        Ok(())
    }
}

/// Fig. 6: histograms of the per-path maximum tip error (left) and maximum shape error
/// (right), one translucent, outlined histogram per controller, overlaid on bins every
/// controller shares; written as `<dir>/<stem>.png` and `.svg`.
pub fn plot_error_distributions(
    dir: &Path,
    stem: &str,
    tube_set_label: &str,
    paths: &[PathRecord],
) -> Result<()> {
    let mut indices: Vec<u32> = paths.iter().map(|p| p.path).collect();
    indices.sort_unstable();
    indices.dedup();
    let figure = DistributionsFigure {
        title: format!(
            "Distributions of the maximum errors, tube set {tube_set_label} ({} paths)",
            indices.len()
        ),
        paths,
    };
    render(dir, stem, SIZE_WIDE_PX, &figure)
}

/// Fig. 5's data.
struct BackboneFigure<'a> {
    title: String,
    traces: &'a [BackboneTrace],
}

/// Finite points only.
fn finite_points(points: &[[f64; 3]]) -> Vec<[f64; 3]> {
    points
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .copied()
        .collect()
}

/// Every `step`-th backbone but the last (~25 shapes), then the last.
fn backbone_stride(count: usize) -> usize {
    count.div_ceil(25).max(1)
}

/// The bounding box of every finite point and the origin, `[(lo, hi); 3]` per robot axis (mm).
fn bounds_mm(traces: &[BackboneTrace]) -> [(f64, f64); 3] {
    let mut bounds = [(0.0f64, 0.0f64); 3];
    for trace in traces {
        let all = trace
            .backbones_mm
            .iter()
            .flatten()
            .chain(trace.waypoints_mm.iter());
        for p in all.filter(|p| p.iter().all(|v| v.is_finite())) {
            for (axis, (lo, hi)) in bounds.iter_mut().enumerate() {
                *lo = lo.min(p[axis]);
                *hi = hi.max(p[axis]);
            }
        }
    }
    bounds
}

/// Axis ranges `(horizontal x, horizontal y, vertical z)` (mm) for projection panels whose
/// plot areas are `(width, height)` px: one scale in mm per pixel for every axis, so shapes
/// keep their proportions, with the data centred horizontally and the base near the bottom.
fn projection_ranges(bounds: [(f64, f64); 3], (width, height): (u32, u32)) -> [(f64, f64); 3] {
    let (width, height) = (f64::from(width.max(1)), f64::from(height.max(1)));
    let span = |(lo, hi): (f64, f64)| (hi - lo).max(1.0);
    // mm per pixel that fits every axis, with 5 % padding.
    let mm_per_px = (span(bounds[0]) / width)
        .max(span(bounds[1]) / width)
        .max(span(bounds[2]) / height)
        * 1.05;
    let centred = |(lo, hi): (f64, f64)| {
        let half = 0.5 * width * mm_per_px;
        let centre = 0.5 * (lo + hi);
        (centre - half, centre + half)
    };
    let z_pad = 0.5 * (height * mm_per_px - span(bounds[2]));
    let z_lo = bounds[2].0 - z_pad.min(0.05 * height * mm_per_px);
    [
        centred(bounds[0]),
        centred(bounds[1]),
        (z_lo, z_lo + height * mm_per_px),
    ]
}

/// About one tick label per `spacing_px` pixels.
fn label_count(length_px: u32, spacing_px: u32) -> usize {
    (length_px / spacing_px.max(1)).max(2) as usize
}

impl BackboneFigure<'_> {
    /// One projection of one trace: robot axis `horizontal` (0 = x, 1 = y) against z.
    #[allow(clippy::too_many_arguments)]
    fn draw_projection<DB: DrawingBackend>(
        &self,
        panel: &DrawingArea<DB, Shift>,
        trace: &BackboneTrace,
        horizontal: usize,
        h_range: (f64, f64),
        z_range: (f64, f64),
        plot_px: (u32, u32),
    ) -> DrawResult {
        let grey = RGBColor(0xb4, 0xb4, 0xb4);
        let color = controller_color(&trace.controller);
        let mut chart = chart_2d(panel, None, h_range, z_range)?;
        let h_name = if horizontal == 0 { "x [mm]" } else { "y [mm]" };
        txt(chart
            .configure_mesh()
            .x_desc(h_name)
            .y_desc("z [mm]")
            .x_labels(label_count(plot_px.0, 60))
            .y_labels(label_count(plot_px.1, 45))
            .x_label_formatter(&decimal_label)
            .y_label_formatter(&decimal_label)
            .label_style(font(TICK_LABEL_PX))
            .axis_desc_style(font(AXIS_DESC_PX))
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(0xe8, 0xe8, 0xe8))
            .draw())?;
        let view = |p: &[f64; 3]| (p[horizontal], p[2]);
        let count = trace.backbones_mm.len();
        let stride = backbone_stride(count);
        for (k, backbone) in trace.backbones_mm.iter().enumerate() {
            if k + 1 < count && k % stride == 0 {
                let points = finite_points(backbone);
                txt(chart.draw_series(LineSeries::new(
                    points.iter().map(view),
                    grey.stroke_width(2),
                )))?;
            }
        }
        let waypoints = finite_points(&trace.waypoints_mm);
        txt(chart.draw_series(LineSeries::new(
            waypoints.iter().map(view),
            BLACK.stroke_width(2),
        )))?;
        if let Some(last) = trace.backbones_mm.last() {
            let points = finite_points(last);
            txt(chart.draw_series(LineSeries::new(
                points.iter().map(view),
                color.stroke_width(5),
            )))?;
        }
        txt(chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 8, BLACK.filled()))))?;
        Ok(())
    }
}

impl Figure for BackboneFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let mut legend = vec![(
            format!(
                "earlier backbones (every {})",
                ordinal(backbone_stride(
                    self.traces
                        .iter()
                        .map(|t| t.backbones_mm.len())
                        .max()
                        .unwrap_or(0)
                ))
            ),
            Symbol::Line(RGBColor(0xb4, 0xb4, 0xb4), 2),
        )];
        for c in ordered_controllers(self.traces.iter().map(|t| t.controller.as_str())) {
            legend.push((
                format!("final, {}", ControllerKind::display_name_of(&c)),
                Symbol::Line(controller_color(&c), 5),
            ));
        }
        legend.push(("waypoints".to_owned(), Symbol::Line(BLACK, 2)));
        legend.push(("base".to_owned(), Symbol::Dot(BLACK)));
        let body = title_and_legend(root, &self.title, &legend)?;
        if self.traces.is_empty() {
            return draw_no_data(&body);
        }
        let columns = body.split_evenly((1, self.traces.len()));
        // Every panel has the same layout: measure one plot area to fix the common scale.
        let caption_px = PANEL_TITLE_PX + 24;
        let probe_panels = columns[0]
            .split_vertically(caption_px)
            .1
            .split_evenly((1, 2));
        let plot_px = chart_2d(&probe_panels[0], None, (0.0, 1.0), (0.0, 1.0))?
            .plotting_area()
            .dim_in_pixel();
        let [x_range, y_range, z_range] = projection_ranges(bounds_mm(self.traces), plot_px);
        for (column, trace) in columns.iter().zip(self.traces) {
            let views = caption(
                column,
                &format!(
                    "{}: x–z and y–z views",
                    ControllerKind::display_name_of(&trace.controller)
                ),
                caption_px,
            )?;
            let views = views.split_evenly((1, 2));
            self.draw_projection(&views[0], trace, 0, x_range, z_range, plot_px)?;
            self.draw_projection(&views[1], trace, 1, y_range, z_range, plot_px)?;
        }
        Ok(())
    }
}

/// "2nd", "5th", ...: which backbones are drawn in grey.
fn ordinal(n: usize) -> String {
    match n {
        1 => "one".to_owned(),
        2 => "2nd".to_owned(),
        3 => "3rd".to_owned(),
        _ => format!("{n}th"),
    }
}

/// Fig. 5: one column per trace (in the order given, e.g. DLS left and QP shape right), each
/// two orthogonal projections (x–z and y–z) at one common scale and the same axis ranges (mm)
/// in every panel: every k-th backbone in light grey (about 25 shapes), the final backbone in
/// the controller's colour, the waypoints as a thin black line and the base at the origin;
/// written as `<dir>/<stem>.png` and `.svg`. (Projections read better than plotters' 3D view,
/// whose axis labels cannot be placed clearly.)
pub fn plot_backbone_evolution(
    dir: &Path,
    stem: &str,
    tube_set_label: &str,
    traces: &[BackboneTrace],
) -> Result<()> {
    let title = match traces.first() {
        Some(t) => format!(
            "Backbone evolution along path {}, tube set {tube_set_label}",
            t.path
        ),
        None => format!("Backbone evolution, tube set {tube_set_label}"),
    };
    let figure = BackboneFigure { title, traces };
    render(dir, stem, SIZE_WIDE_PX, &figure)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (no dependency needed).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn path_record(path: u32, controller: &str, tip: f64, shape: f64) -> PathRecord {
        PathRecord {
            path,
            controller: controller.to_owned(),
            waypoints: 120,
            max_tip_error_mm: tip,
            max_shape_error_mm: shape,
            fallbacks: 0,
            fallback_pct: 0.0,
            mean_time_ms: 1.0,
            median_time_ms: 1.0,
            shape_reduction_pct: None,
        }
    }

    /// 20 paths (or `count`), errors in 0-8 mm like the paper's Fig. 4.
    fn synthetic_paths(count: u32) -> Vec<PathRecord> {
        let mut rng = Lcg(7);
        let mut records = Vec::new();
        for path in 0..count {
            let dls_shape = 3.0 + 5.0 * rng.next();
            records.push(path_record(
                path,
                "dls",
                0.08 + 0.05 * rng.next(),
                dls_shape,
            ));
            records.push(path_record(
                path,
                "qp-tip",
                0.5 + 2.0 * rng.next(),
                dls_shape * (0.8 + 0.3 * rng.next()),
            ));
            records.push(path_record(
                path,
                "qp-shape",
                1.0 + 2.4 * rng.next(),
                dls_shape * (0.3 + 0.4 * rng.next()),
            ));
        }
        records
    }

    /// A circular arc from the origin (tangent +z) to `tip`, plus a lateral bulge that
    /// vanishes at both ends, sampled every ~1 mm.
    fn arc_to(tip: [f64; 3], bulge_mm: f64) -> Vec<[f64; 3]> {
        let r = tip[0].hypot(tip[1]);
        let h = tip[2];
        let (ux, uy) = if r > 1e-9 {
            (tip[0] / r, tip[1] / r)
        } else {
            (1.0, 0.0)
        };
        let theta_end = 2.0 * r.atan2(h);
        let length = if theta_end.abs() < 1e-9 {
            h
        } else {
            theta_end * (r * r + h * h) / (2.0 * r)
        };
        let samples = (length.ceil() as usize).max(2);
        (0..=samples)
            .map(|i| {
                let s = i as f64 / samples as f64;
                let (radial, z) = if theta_end.abs() < 1e-9 {
                    (0.0, s * h)
                } else {
                    let k = 2.0 * r / (r * r + h * h);
                    let t = s * theta_end;
                    ((1.0 - t.cos()) / k, t.sin() / k)
                };
                let side = bulge_mm * (std::f64::consts::PI * s).sin();
                [radial * ux - side * uy, radial * uy + side * ux, z]
            })
            .collect()
    }

    fn synthetic_traces() -> Vec<BackboneTrace> {
        let waypoints: Vec<[f64; 3]> = (0..=105)
            .map(|i| {
                let t = f64::from(i) / 105.0;
                [
                    2.0 + 28.0 * (1.5 * t).sin(),
                    -12.0 * (std::f64::consts::PI * t).sin(),
                    15.0 + 105.0 * t,
                ]
            })
            .collect();
        let trace = |controller: &str, bulge: &dyn Fn(usize) -> f64| BackboneTrace {
            path: 3,
            controller: controller.to_owned(),
            waypoints_mm: waypoints.clone(),
            backbones_mm: waypoints
                .iter()
                .enumerate()
                .map(|(k, w)| arc_to(*w, bulge(k)))
                .collect(),
        };
        vec![
            trace("dls", &|k| 30.0 * (k as f64 * 0.07).sin()),
            trace("qp-shape", &|k| 4.0 * (k as f64 * 0.07).sin()),
        ]
    }

    fn assert_written(dir: &Path, stem: &str) {
        for ext in ["png", "svg"] {
            let file = dir.join(format!("{stem}.{ext}"));
            let len = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} missing or empty", file.display());
        }
    }

    fn render_all(dir: &Path) {
        let paths = synthetic_paths(20);
        plot_max_errors_per_path(dir, "fig4_max_errors", "1", &paths, 20).unwrap();
        plot_error_distributions(dir, "fig6_distributions", "1", &synthetic_paths(100)).unwrap();
        plot_backbone_evolution(dir, "fig5_backbones", "2", &synthetic_traces()).unwrap();
        for stem in ["fig4_max_errors", "fig6_distributions", "fig5_backbones"] {
            assert_written(dir, stem);
        }
    }

    #[test]
    fn renders_all_three_figures() {
        let dir = tempfile::tempdir().unwrap();
        render_all(dir.path());
        // `CTR_PLOTS_PREVIEW=/tmp/plots-preview cargo test -p ctr-replay plots` keeps a copy
        // to look at.
        if let Some(preview) = std::env::var_os("CTR_PLOTS_PREVIEW") {
            render_all(Path::new(&preview));
        }
    }

    #[test]
    fn empty_and_non_finite_inputs_give_valid_plots() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        plot_max_errors_per_path(d, "empty4", "1", &[], 20).unwrap();
        plot_error_distributions(d, "empty6", "1", &[]).unwrap();
        plot_backbone_evolution(d, "empty5", "1", &[]).unwrap();
        let nan = vec![
            path_record(0, "dls", f64::NAN, f64::INFINITY),
            path_record(0, "qp-shape", 1.0, f64::NAN),
            path_record(1, "qp-shape", 1.0, 1.0),
            path_record(1, "other", 1.0, 1.0),
        ];
        plot_max_errors_per_path(d, "nan4", "1", &nan, 0).unwrap();
        plot_max_errors_per_path(d, "nan4b", "1", &nan, 5).unwrap();
        plot_error_distributions(d, "nan6", "1", &nan).unwrap();
        let degenerate = BackboneTrace {
            path: 0,
            controller: "dls".to_owned(),
            waypoints_mm: vec![[f64::NAN, 0.0, 1.0]],
            backbones_mm: vec![vec![], vec![[0.0, 0.0, 0.0]], vec![[f64::NAN; 3]]],
        };
        let empty = BackboneTrace {
            path: 0,
            controller: "qp-shape".to_owned(),
            waypoints_mm: vec![],
            backbones_mm: vec![],
        };
        plot_backbone_evolution(d, "nan5", "1", &[degenerate, empty]).unwrap();
        for stem in [
            "empty4", "empty6", "empty5", "nan4", "nan4b", "nan6", "nan5",
        ] {
            assert_written(d, stem);
        }
    }

    #[test]
    fn unwritable_directory_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, "x").unwrap();
        let err = plot_error_distributions(&blocker, "x", "1", &[]).unwrap_err();
        assert!(matches!(err, ReplayError::Output { ref path, .. } if path == &blocker));
    }

    #[test]
    fn bins_and_ranges_are_sane() {
        assert_eq!(nice_bin_width(8.0, 10), 1.0);
        assert_eq!(nice_bin_width(7.3, 10), 1.0);
        assert_eq!(nice_bin_width(0.3, 6), 0.05);
        let (start, width, count) = shared_bins(&[0.1, 7.9], 8);
        assert_eq!((start, width, count), (0.0, 1.0, 8));
        let (_, _, count) = shared_bins(&[], 8);
        assert!(count >= 1);
        assert_eq!(backbone_stride(106), 5);
        assert_eq!(backbone_stride(3), 1);
    }
}
