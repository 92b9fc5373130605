//! The paper's Fig. 9: the segmented robot shape at a few instants in every camera plane,
//! one panel per camera and controller, with the projected desired shape ([`plot_shapes`]).

use super::*;

/// How many instants of the shapes are drawn.
pub(super) const SHAPE_INSTANTS: usize = 6;
/// Width of one column of the shapes figure (px).
const SHAPE_COLUMN_PX: u32 = 800;
/// Height of the caption strip over each shape panel (px).
const SHAPE_CAPTION_PX: u32 = PANEL_TITLE_PX + 24;
/// Colour of the desired curve.
const DESIRED_COLOR: RGBColor = RGBColor(0x20, 0x20, 0x20);

/// A frame's centerline is drawn if it has at least two finite points.
pub(super) fn has_centerline(frame: &FrameSample) -> bool {
    frame
        .centerline_px
        .iter()
        .filter(|p| image_point(p).is_some())
        .count()
        >= 2
}

/// The instants to draw: evenly spaced over the target's time span.
pub(crate) fn shape_instants(data: &TargetData) -> Vec<f64> {
    match time_span(data) {
        None => Vec::new(),
        Some((lo, hi)) if hi - lo < 1e-9 => vec![lo],
        Some((lo, hi)) => (0..SHAPE_INSTANTS)
            .map(|k| lo + (hi - lo) * k as f64 / (SHAPE_INSTANTS - 1) as f64)
            .collect(),
    }
}

/// The frames of `run` drawn for `instants`: for each, the nearest frame with a centerline,
/// with the index of the instant (a frame nearest to several instants is drawn once, for the
/// last of them).
pub(crate) fn frames_at<'a>(run: &'a RunSeries, instants: &[f64]) -> Vec<(usize, &'a FrameSample)> {
    let candidates: Vec<&FrameSample> = run
        .frames
        .iter()
        .filter(|f| f.time_s.is_finite() && has_centerline(f))
        .collect();
    let mut chosen: Vec<(usize, &FrameSample)> = Vec::new();
    for (k, t) in instants.iter().enumerate() {
        let nearest = candidates
            .iter()
            .min_by(|a, b| (a.time_s - t).abs().total_cmp(&(b.time_s - t).abs()));
        if let Some(frame) = nearest {
            match chosen.last_mut() {
                Some(last) if std::ptr::eq(last.1, *frame) => last.0 = k,
                _ => chosen.push((k, frame)),
            }
        }
    }
    chosen
}

/// The pixel bounding box `((x_lo, x_hi), (y_lo, y_hi))` of every centerline and desired curve
/// of a camera, padded; the image itself if there are none.
fn camera_bounds(camera: &CameraData) -> ((f64, f64), (f64, f64)) {
    let points = || {
        camera
            .runs
            .iter()
            .flat_map(|r| &r.frames)
            .flat_map(|f| f.centerline_px.iter().chain(&f.desired_px))
            .filter(|p| image_point(p).is_some())
    };
    match (
        finite_bounds(points().map(|p| p[0])),
        finite_bounds(points().map(|p| p[1])),
    ) {
        (Some((x_lo, x_hi)), Some((y_lo, y_hi))) => {
            let pad = 0.06 * (x_hi - x_lo).max(y_hi - y_lo) + 12.0;
            ((x_lo - pad, x_hi + pad), (y_lo - pad, y_hi + pad))
        }
        _ if camera.width > 0 && camera.height > 0 => (
            (0.0, f64::from(camera.width)),
            (0.0, f64::from(camera.height)),
        ),
        _ => ((0.0, 1.0), (0.0, 1.0)),
    }
}

/// `bounds` grown on one axis so that a `(width, height)` px plotting area shows them at one
/// scale on both axes.
pub(super) fn equal_aspect(
    ((x_lo, x_hi), (y_lo, y_hi)): ((f64, f64), (f64, f64)),
    (width, height): (u32, u32),
) -> ((f64, f64), (f64, f64)) {
    let (x_lo, x_hi) = widen(x_lo, x_hi);
    let (y_lo, y_hi) = widen(y_lo, y_hi);
    let (w, h) = (f64::from(width.max(1)), f64::from(height.max(1)));
    let per_px = ((x_hi - x_lo) / w).max((y_hi - y_lo) / h);
    let centred = |lo: f64, hi: f64, px: f64| {
        let (c, half) = (0.5 * (lo + hi), 0.5 * px * per_px);
        (c - half, c + half)
    };
    (centred(x_lo, x_hi, w), centred(y_lo, y_hi, h))
}

/// Room kept right of the data for the time label at the tip (px).
const TIME_LABEL_ROOM_PX: u32 = 120;

/// The ranges of a shape panel whose plotting area is `plot_px`: `bounds` at one scale on
/// both axes ([`equal_aspect`]), with [`TIME_LABEL_ROOM_PX`] more on the right.
fn panel_ranges(bounds: ((f64, f64), (f64, f64)), plot_px: (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let data_w = plot_px
        .0
        .saturating_sub(TIME_LABEL_ROOM_PX)
        .max(plot_px.0 / 2)
        .max(1);
    let ((x_lo, x_hi), y) = equal_aspect(bounds, (data_w, plot_px.1));
    let per_px = (x_hi - x_lo) / f64::from(data_w);
    ((x_lo, x_hi + per_px * f64::from(plot_px.0 - data_w)), y)
}

/// Fig. 9's data.
struct ShapesFigure<'a> {
    data: &'a TargetData,
    controllers: Vec<String>,
    instants: Vec<f64>,
}

impl ShapesFigure<'_> {
    /// One panel: one camera, one controller.
    fn draw_panel<DB: DrawingBackend>(
        &self,
        panel: &DrawingArea<DB, Shift>,
        camera: &CameraData,
        controller: &str,
        plot_px: (u32, u32),
    ) -> DrawResult {
        let title = format!("{} · {}", camera_title(camera), controller_name(controller));
        let body = caption(panel, &title, SHAPE_CAPTION_PX)?;
        let ((x_lo, x_hi), (y_lo, y_hi)) = panel_ranges(camera_bounds(camera), plot_px);
        let mut chart = chart_2d(&body, None, (x_lo, x_hi), (-y_hi, -y_lo))?;
        draw_mesh(
            &mut chart,
            "image x (px)",
            "image y (px)",
            8,
            &decimal_label,
            &image_y_label,
        )?;
        let Some(run) = camera.runs.iter().find(|r| r.controller == controller) else {
            return draw_no_data(&body);
        };
        let frames = frames_at(run, &self.instants);
        if frames.is_empty() {
            return draw_no_data(&body);
        }
        let color = controller_color(controller);
        let last_instant = self.instants.len().saturating_sub(1).max(1) as f64;
        for (k, frame) in &frames {
            let strength = 0.25 + 0.75 * *k as f64 / last_instant;
            for line in image_polylines(&frame.centerline_px) {
                txt(
                    chart.draw_series(LineSeries::new(line, fade(color, strength).stroke_width(4)))
                )?;
            }
        }
        // The desired curves on top, thin and dashed, so both stay visible where they meet.
        for (k, frame) in &frames {
            let strength = 0.25 + 0.75 * *k as f64 / last_instant;
            for line in image_polylines(&frame.desired_px) {
                txt(chart.draw_series(DashedLineSeries::new(
                    line,
                    7,
                    5,
                    fade(DESIRED_COLOR, strength).stroke_width(2),
                )))?;
            }
        }
        if let Some((_, last)) = frames.last() {
            let tip = last
                .centerline_px
                .iter()
                .rev()
                .find_map(image_point)
                .unwrap_or_default();
            let style = font(TICK_LABEL_PX).pos(Pos::new(HPos::Left, VPos::Center));
            txt(chart.draw_series(std::iter::once(
                EmptyElement::at(tip)
                    + Circle::new((0, 0), 5, color.filled())
                    + Text::new(format!("t = {:.1} s", last.time_s), (12, 0), style),
            )))?;
        }
        Ok(())
    }
}

impl Figure for ShapesFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let mut legend: Vec<(String, Symbol)> = self
            .controllers
            .iter()
            .map(|c| {
                (
                    format!("{} centerline", controller_name(c)),
                    Symbol::Fading(controller_color(c), 4),
                )
            })
            .collect();
        legend.push(("desired shape".to_owned(), Symbol::Dashed(DESIRED_COLOR)));
        if let (Some(first), Some(last)) = (self.instants.first(), self.instants.last()) {
            legend.push((
                format!(
                    "light → dark: {} instants, {first:.1} to {last:.1} s",
                    self.instants.len()
                ),
                Symbol::Fading(RGBColor(0x60, 0x60, 0x60), 4),
            ));
        }
        let chosen = self.data.cameras.iter().find(|c| c.chosen);
        let title = match chosen {
            Some(c) => format!(
                "{}: robot shape over time ({} chosen)",
                self.data.target, c.camera
            ),
            None => format!("{}: robot shape over time", self.data.target),
        };
        let body = title_and_legend(root, &title, &legend)?;
        if self.data.cameras.is_empty() || self.controllers.is_empty() {
            return draw_no_data(&body);
        }
        let (rows, columns) = (self.data.cameras.len(), self.controllers.len());
        let panels = body.split_evenly((rows, columns));
        // Every panel has the same layout: measure one plotting area for the scales.
        let probe = panels[0].split_vertically(SHAPE_CAPTION_PX).1;
        let plot_px = chart_2d(&probe, None, (0.0, 1.0), (0.0, 1.0))?
            .plotting_area()
            .dim_in_pixel();
        for (r, camera) in self.data.cameras.iter().enumerate() {
            for (c, controller) in self.controllers.iter().enumerate() {
                self.draw_panel(&panels[r * columns + c], camera, controller, plot_px)?;
            }
        }
        Ok(())
    }
}

/// The size of the shapes figure (px): columns [`SHAPE_COLUMN_PX`] wide, rows as tall as the
/// tallest camera view (by its padded bounding box's aspect, within limits) needs.
fn shapes_size(data: &TargetData, columns: usize) -> (u32, u32) {
    let rows = data.cameras.len().max(1) as u32;
    let aspect = data
        .cameras
        .iter()
        .map(|c| {
            let ((x_lo, x_hi), (y_lo, y_hi)) = camera_bounds(c);
            (y_hi - y_lo) / (x_hi - x_lo).max(1e-9)
        })
        .filter(|a| a.is_finite())
        .fold(0.0, f64::max)
        .clamp(0.45, 0.8);
    let width = SHAPE_COLUMN_PX * columns.max(2) as u32;
    let plot_w = (width / columns.max(1) as u32).saturating_sub(CHART_FRAME_PX.0);
    let row = SHAPE_CAPTION_PX + CHART_FRAME_PX.1 + (f64::from(plot_w) * aspect).round() as u32;
    (width, TITLE_STRIP_PX + LEGEND_STRIP_PX + rows * row)
}

/// The paper's Fig. 9: the robot's shape over time in each camera (one row each, in the plot
/// data's order) under each controller (one column each, QP Shape first, DLS Tip last), in
/// image pixels (y down, one scale on both axes; a camera with several runs of a controller
/// shows the first). Six instants evenly spaced over the measured phases are drawn, each the
/// frame nearest to it with a centerline, light (early) to full colour (late); the desired
/// curve at the same instants is dashed; the last instant's time is written at the tip.
/// Written as `<dir>/<stem>.png` and `.svg`.
pub fn plot_shapes(dir: &Path, stem: &str, data: &TargetData) -> Result<()> {
    let controllers = target_controllers(data);
    let figure = ShapesFigure {
        data,
        instants: shape_instants(data),
        controllers,
    };
    let size = shapes_size(data, figure.controllers.len());
    render(dir, stem, size, &figure)
}
