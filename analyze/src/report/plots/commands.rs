//! The paper's Fig. 8 in 3D: per target the commanded tip positions, the desired shape at the
//! end and the target ([`plot_commands_3d`]).

use super::*;

/// Size of the 3D figure without its legend rows (px).
const COMMANDS_SIZE_PX: (u32, u32) = (1600, 1200);
/// Colours of the targets, distinct from the controllers'.
const TARGET_COLORS: [RGBColor; 5] = [
    RGBColor(0x1f, 0x6f, 0xd0),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
];

/// A robot-frame point (mm) as plotted: (x, z, y), so that z (the insertion axis) points up.
fn robot_point(p: &[f64; 3]) -> Option<(f64, f64, f64)> {
    p.iter()
        .all(|v| v.is_finite())
        .then_some((p[0], p[2], p[1]))
}

/// A number for a legend, without a trailing `.0`.
pub(super) fn short(v: f64) -> String {
    decimal_label(&((v * 10.0).round() / 10.0))
}

/// The 3D figure's data.
struct CommandsFigure<'a> {
    targets: &'a [TargetData],
}

impl CommandsFigure<'_> {
    /// Every finite point of every target (plotted order: x, z, y).
    fn points(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        self.targets.iter().flat_map(|t| {
            t.tip_commands_mm
                .iter()
                .chain(&t.desired_mm)
                .chain(t.target_mm.as_ref())
                .filter_map(robot_point)
        })
    }
}

impl Figure for CommandsFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let rows: Vec<Vec<(String, Symbol)>> = self
            .targets
            .iter()
            .zip(TARGET_COLORS.iter().cycle())
            .map(|(t, &color)| {
                let mut row = vec![
                    (
                        format!("{}: commanded tip", t.target),
                        Symbol::Marker(color, ctr_figures::Marker::Circle, 6),
                    ),
                    (
                        format!("{}: desired shape", t.target),
                        Symbol::Line(color, 6),
                    ),
                ];
                if let Some(p) = t.target_mm.filter(|p| p.iter().all(|v| v.is_finite())) {
                    row.push((
                        format!(
                            "{} at ({}, {}, {}) mm",
                            t.target,
                            short(p[0]),
                            short(p[1]),
                            short(p[2])
                        ),
                        Symbol::Marker(color, ctr_figures::Marker::Circle, 12),
                    ));
                }
                row
            })
            .collect();
        let row_refs: Vec<&[(String, Symbol)]> = rows.iter().map(Vec::as_slice).collect();
        let body = title_and_legend_rows(
            root,
            "Commanded tip positions and desired shapes (robot frame)",
            &row_refs,
        )?;
        let (Some((x_lo, x_hi)), Some((z_lo, z_hi)), Some((y_lo, y_hi))) = (
            finite_bounds(self.points().map(|p| p.0)),
            finite_bounds(self.points().map(|p| p.1)),
            finite_bounds(self.points().map(|p| p.2)),
        ) else {
            return draw_no_data(&body);
        };
        // x and y at one scale (a circle stays round), z (up) its own, from the base.
        let lateral = ((x_hi - x_lo).max(y_hi - y_lo) * 1.15).max(10.0);
        let centred = |lo: f64, hi: f64| {
            let c = 0.5 * (lo + hi);
            (c - 0.5 * lateral, c + 0.5 * lateral)
        };
        let (x_lo, x_hi) = centred(x_lo, x_hi);
        let (y_lo, y_hi) = centred(y_lo, y_hi);
        let (z_lo, z_hi) = widen(z_lo.min(0.0), z_hi + 0.05 * (z_hi - z_lo.min(0.0)));
        let mut chart = txt(ChartBuilder::on(&body).margin(30).build_cartesian_3d(
            x_lo..x_hi,
            z_lo..z_hi,
            y_lo..y_hi,
        ))?;
        chart.with_projection(|mut pb| {
            pb.yaw = 0.6;
            pb.pitch = 0.25;
            pb.scale = 0.85;
            pb.into_matrix()
        });
        txt(chart
            .configure_axes()
            .label_style(font(TICK_LABEL_PX))
            .bold_grid_style(RGBColor(0xd8, 0xd8, 0xd8))
            .light_grid_style(TRANSPARENT)
            .axis_panel_style(RGBColor(0xf4, 0xf4, 0xf4))
            .max_light_lines(1)
            .x_labels(6)
            .y_labels(8)
            .z_labels(6)
            .x_formatter(&decimal_label)
            .y_formatter(&decimal_label)
            .z_formatter(&decimal_label)
            .draw())?;
        for (t, &color) in self.targets.iter().zip(TARGET_COLORS.iter().cycle()) {
            for line in split_at_gaps(t.desired_mm.iter().map(robot_point)) {
                // Segment by segment: a thick polyline's mitre joins draw long spikes where
                // the curve turns back on itself.
                txt(chart.draw_series(
                    line.windows(2)
                        .map(|w| PathElement::new(vec![w[0], w[1]], color.stroke_width(6))),
                ))?;
            }
            let commands: Vec<_> = t.tip_commands_mm.iter().filter_map(robot_point).collect();
            txt(chart.draw_series(
                commands
                    .iter()
                    .map(|&p| Circle::new(p, 3, color.mix(0.8).filled())),
            ))?;
            if let Some(p) = t.target_mm.as_ref().and_then(robot_point) {
                txt(chart.draw_series(std::iter::once(
                    EmptyElement::at(p)
                        + Circle::new((0, 0), 12, color.filled())
                        + Circle::new((0, 0), 12, BLACK.stroke_width(2)),
                )))?;
            }
        }
        // Axis names by the edges plotters labels at this projection: x along the front
        // bottom edge, y along the right bottom edge, z on top of the front left edge.
        let style = font(30).pos(Pos::new(HPos::Center, VPos::Center));
        let names = [
            ("x (mm)", (0.5 * (x_lo + x_hi), z_lo, y_hi), (-10, 80)),
            ("y (mm)", (x_hi, z_lo, 0.5 * (y_lo + y_hi)), (90, 45)),
            ("z (mm)", (x_lo, z_hi, y_hi), (0, -36)),
        ];
        for (name, at, offset) in names {
            txt(chart.draw_series(std::iter::once(
                EmptyElement::at(at) + Text::new(name, offset, style.clone()),
            )))?;
        }
        Ok(())
    }
}

/// The paper's Fig. 8: for each target, the commanded tip positions of the measured phases
/// (dots), the desired shape at the end (a thick line) and the target (a big marker), in the
/// robot frame (mm) with z, the insertion axis, up; one colour per target. Written as
/// `<dir>/<stem>.png` and `.svg`.
pub fn plot_commands_3d(dir: &Path, stem: &str, targets: &[TargetData]) -> Result<()> {
    let size = (
        COMMANDS_SIZE_PX.0,
        COMMANDS_SIZE_PX.1 + LEGEND_STRIP_PX * targets.len().saturating_sub(1) as u32,
    );
    render(dir, stem, size, &CommandsFigure { targets })
}
