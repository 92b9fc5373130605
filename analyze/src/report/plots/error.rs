//! The pixel shape error over time, one panel per camera, one line per run, phase boundaries
//! marked ([`plot_error_over_time`]).

use super::*;

/// Width of the error figure, and height of one camera's panel (px).
const ERROR_SIZE_PX: (u32, u32) = (1600, 430);
/// About this many markers per run (the line joins every frame).
const MARKERS_PER_RUN: usize = 40;
/// Colour of the phase boundaries and names.
const PHASE_COLOR: RGBColor = RGBColor(0x55, 0x55, 0x55);

/// The error figure's data.
struct ErrorFigure<'a> {
    data: &'a TargetData,
    controllers: Vec<String>,
}

impl ErrorFigure<'_> {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        panel: &DrawingArea<DB, Shift>,
        camera: &CameraData,
        (t_lo, t_hi): (f64, f64),
    ) -> DrawResult {
        let errors = || {
            camera
                .runs
                .iter()
                .flat_map(|r| &r.frames)
                .filter(|f| f.time_s.is_finite())
                .filter_map(|f| f.error_px)
                .filter(|e| e.is_finite())
        };
        let top = finite_max(errors()).unwrap_or(0.0).max(1.0) * 1.25;
        let title = camera_title(camera);
        let mut chart = chart_2d(panel, Some(&title), (t_lo, t_hi), (0.0, top))?;
        draw_mesh(
            &mut chart,
            "time since navigation start (s)",
            "shape error (px)",
            12,
            &decimal_label,
            &decimal_label,
        )?;
        for phase in &self.data.phases {
            for t in [phase.start_s, phase.end_s] {
                if t.is_finite() {
                    txt(chart.draw_series(DashedLineSeries::new(
                        [(t, 0.0), (t, top)],
                        10,
                        6,
                        PHASE_COLOR.stroke_width(2),
                    )))?;
                }
            }
            let mid = 0.5 * (phase.start_s + phase.end_s);
            if mid.is_finite() {
                let style = font(TICK_LABEL_PX)
                    .color(&PHASE_COLOR)
                    .pos(Pos::new(HPos::Center, VPos::Top));
                txt(chart.draw_series(std::iter::once(
                    EmptyElement::at((mid, top)) + Text::new(phase.phase.name(), (0, 8), style),
                )))?;
            }
        }
        for run in &camera.runs {
            let color = controller_color(&run.controller);
            let segments = split_at_gaps(run.frames.iter().map(|f| {
                f.error_px
                    .filter(|e| e.is_finite() && f.time_s.is_finite())
                    .map(|e| (f.time_s, e))
            }));
            let count: usize = segments.iter().map(Vec::len).sum();
            let stride = count.div_ceil(MARKERS_PER_RUN).max(1);
            let mut markers = Vec::new();
            let mut i = 0;
            for segment in &segments {
                txt(chart.draw_series(LineSeries::new(
                    segment.iter().copied(),
                    color.stroke_width(3),
                )))?;
                for (j, p) in segment.iter().enumerate() {
                    // Every stride-th point, and isolated points (no line shows them).
                    if (i + j) % stride == 0 || segment.len() == 1 {
                        markers.push(*p);
                    }
                }
                i += segment.len();
            }
            draw_markers(
                &mut chart,
                &markers,
                controller_marker(&run.controller),
                color,
            )?;
        }
        if errors().next().is_none() {
            draw_no_data(panel)?;
        }
        Ok(())
    }
}

impl Figure for ErrorFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let mut legend: Vec<(String, Symbol)> = self
            .controllers
            .iter()
            .map(|c| {
                (
                    controller_name(c).to_owned(),
                    Symbol::Series(controller_color(c), controller_marker(c)),
                )
            })
            .collect();
        legend.push(("phase boundary".to_owned(), Symbol::Dashed(PHASE_COLOR)));
        let title = format!("{}: pixel shape error over time", self.data.target);
        let body = title_and_legend(root, &title, &legend)?;
        if self.data.cameras.is_empty() {
            return draw_no_data(&body);
        }
        let span = time_span(self.data).unwrap_or((0.0, 1.0));
        let span = widen(span.0, span.1);
        let panels = body.split_evenly((self.data.cameras.len(), 1));
        for (panel, camera) in panels.iter().zip(&self.data.cameras) {
            self.draw_panel(panel, camera, span)?;
        }
        Ok(())
    }
}

/// The pixel shape error over time: one panel per camera (stacked, in the plot data's order),
/// one line with markers per run in its controller's colour, split where a frame has no error
/// (not segmented); the phases' boundaries dashed with their names. Written as
/// `<dir>/<stem>.png` and `.svg`.
pub fn plot_error_over_time(dir: &Path, stem: &str, data: &TargetData) -> Result<()> {
    let figure = ErrorFigure {
        data,
        controllers: target_controllers(data),
    };
    let rows = data.cameras.len().max(1) as u32;
    let size = (
        ERROR_SIZE_PX.0,
        TITLE_STRIP_PX + LEGEND_STRIP_PX + rows * ERROR_SIZE_PX.1,
    );
    render(dir, stem, size, &figure)
}
