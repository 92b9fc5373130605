//! Drawing helpers: a title with legend rows, 2D charts with labelled axes, markers at pixel or
//! data coordinates, and "no data".

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::render::{DrawResult, txt};
use crate::style::{
    AXIS_DESC_PX, LEGEND_PX, LEGEND_STRIP_PX, Marker, PANEL_TITLE_PX, TICK_LABEL_PX, TITLE_PX,
    TITLE_STRIP_PX, fade, font,
};

/// One legend entry's symbol.
#[derive(Clone, Copy, Debug)]
pub enum Symbol {
    /// A series' line with its marker.
    Series(RGBColor, Marker),
    /// A dashed line.
    Dashed(RGBColor),
    /// A plain line of the given width (px).
    Line(RGBColor, u32),
    /// A line of the given width (px) going from light to full colour (shapes over time).
    Fading(RGBColor, u32),
    /// A filled dot.
    Dot(RGBColor),
    /// A marker of the given radius (px).
    Marker(RGBColor, Marker, i32),
}

/// Draws a filled marker centred at a pixel position of `area`.
pub fn draw_marker_px<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    marker: Marker,
    color: RGBColor,
    radius_px: i32,
) -> DrawResult {
    let style = color.filled();
    match marker {
        Marker::Circle => txt(area.draw(&Circle::new(at, radius_px, style))),
        Marker::Triangle => txt(area.draw(&TriangleMarker::new(at, radius_px + 1, style))),
        Marker::Square => txt(area.draw(&Rectangle::new(
            [
                (at.0 - radius_px + 1, at.1 - radius_px + 1),
                (at.0 + radius_px - 1, at.1 + radius_px - 1),
            ],
            style,
        ))),
    }
}

/// Draws a one-line legend centred in `area`.
pub fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Symbol)],
) -> DrawResult {
    const SYMBOL_PX: i32 = 48;
    const GAP_PX: i32 = 10;
    const SPACING_PX: i32 = 44;
    let style = font(LEGEND_PX).pos(Pos::new(HPos::Left, VPos::Center));
    let widths: Vec<i32> = entries
        .iter()
        .map(|(label, _)| {
            txt(area.estimate_text_size(label, &style)).map(|(w, _)| i32::try_from(w).unwrap_or(0))
        })
        .collect::<DrawResult<_>>()?;
    let total: i32 = widths.iter().map(|w| SYMBOL_PX + GAP_PX + w).sum::<i32>()
        + SPACING_PX * (entries.len() as i32 - 1).max(0);
    let (width, height) = area.dim_in_pixel();
    let mut x = ((width as i32 - total) / 2).max(4);
    let y = height as i32 / 2;
    for ((label, symbol), w) in entries.iter().zip(&widths) {
        let line = [(x, y), (x + SYMBOL_PX, y)];
        match symbol {
            Symbol::Series(color, marker) => {
                txt(area.draw(&PathElement::new(line, color.stroke_width(2))))?;
                draw_marker_px(area, (x + SYMBOL_PX / 2, y), *marker, *color, 8)?;
            }
            Symbol::Dashed(color) => {
                txt(area.draw(&DashedPathElement::new(line, 10, 6, color.stroke_width(3))))?;
            }
            Symbol::Line(color, width_px) => {
                txt(area.draw(&PathElement::new(line, color.stroke_width(*width_px))))?;
            }
            Symbol::Fading(color, width_px) => {
                const STEPS: i32 = 4;
                let step = SYMBOL_PX / STEPS;
                for k in 0..STEPS {
                    let strength = 0.3 + 0.7 * f64::from(k) / f64::from(STEPS - 1);
                    let x0 = x + k * step;
                    txt(area.draw(&PathElement::new(
                        [(x0, y), (x0 + step, y)],
                        fade(*color, strength).stroke_width(*width_px),
                    )))?;
                }
            }
            Symbol::Dot(color) => {
                txt(area.draw(&Circle::new((x + SYMBOL_PX / 2, y), 8, color.filled())))?;
            }
            Symbol::Marker(color, marker, radius_px) => {
                draw_marker_px(area, (x + SYMBOL_PX / 2, y), *marker, *color, *radius_px)?;
            }
        }
        txt(area.draw(&Text::new(
            label.clone(),
            (x + SYMBOL_PX + GAP_PX, y),
            style.clone(),
        )))?;
        x += SYMBOL_PX + GAP_PX + w + SPACING_PX;
    }
    Ok(())
}

/// Writes "no data" in grey in the middle of `area`.
pub fn draw_no_data<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> DrawResult {
    let grey = font(PANEL_TITLE_PX).color(&RGBColor(0x80, 0x80, 0x80));
    draw_centred(area, "no data", grey, 0)
}

/// Draws `text` centred in `area`, its anchor `dy_px` below the middle.
fn draw_centred<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: TextStyle<'_>,
    dy_px: i32,
) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    txt(area.draw(&Text::new(
        text.to_owned(),
        (w as i32 / 2, h as i32 / 2 + dy_px),
        style.pos(Pos::new(HPos::Center, VPos::Center)),
    )))
}

/// A 2D chart with `f64` axes.
pub type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Margin of a [`chart_2d`] on every side but the right (px).
const CHART_MARGIN_PX: u32 = 14;
/// Margin of a [`chart_2d`] on the right, where the last tick label overhangs (px).
const CHART_MARGIN_RIGHT_PX: u32 = 36;
/// Height of a [`chart_2d`]'s x label area (tick labels and description) (px).
const CHART_X_LABELS_PX: u32 = 78;
/// Width of a [`chart_2d`]'s y label area (px).
const CHART_Y_LABELS_PX: u32 = 104;

/// What a [`chart_2d`] without a title puts around its plotting area, `(horizontally,
/// vertically)` (px): its margins and label areas, so figures can be sized for a plotting area.
pub const CHART_FRAME_PX: (u32, u32) = (
    CHART_MARGIN_PX + CHART_MARGIN_RIGHT_PX + CHART_Y_LABELS_PX,
    2 * CHART_MARGIN_PX + CHART_X_LABELS_PX,
);

/// A 2D chart on `area` with room for tick labels and axis descriptions, and an optional
/// panel title.
pub fn chart_2d<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: Option<&str>,
    x_range: (f64, f64),
    y_range: (f64, f64),
) -> DrawResult<Chart2d<'a, DB>> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(CHART_MARGIN_PX)
        .margin_right(CHART_MARGIN_RIGHT_PX)
        .x_label_area_size(CHART_X_LABELS_PX)
        .y_label_area_size(CHART_Y_LABELS_PX);
    if let Some(title) = title {
        builder.caption(title, font(PANEL_TITLE_PX));
    }
    txt(builder.build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1))
}

/// Draws the mesh of a 2D chart: light grid lines at the labelled ticks (`x_labels` on x, 8
/// on y), the axis descriptions and the tick labels.
pub fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    x_desc: &str,
    y_desc: &str,
    x_labels: usize,
    x_formatter: &dyn Fn(&f64) -> String,
    y_formatter: &dyn Fn(&f64) -> String,
) -> DrawResult {
    txt(chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(x_labels)
        .y_labels(8)
        .x_label_formatter(x_formatter)
        .y_label_formatter(y_formatter)
        .label_style(font(TICK_LABEL_PX))
        .axis_desc_style(font(AXIS_DESC_PX))
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(0xe0, 0xe0, 0xe0))
        .draw())
}

/// Draws filled markers (radius 7 px) at data coordinates.
pub fn draw_markers<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    points: &[(f64, f64)],
    marker: Marker,
    color: RGBColor,
) -> DrawResult {
    const R: i32 = 7;
    let style = color.filled();
    match marker {
        Marker::Circle => {
            txt(chart.draw_series(points.iter().map(|&p| Circle::new(p, R, style))))?;
        }
        Marker::Triangle => {
            txt(chart.draw_series(points.iter().map(|&p| TriangleMarker::new(p, R + 1, style))))?;
        }
        Marker::Square => {
            txt(chart.draw_series(points.iter().map(|&p| {
                EmptyElement::at(p) + Rectangle::new([(1 - R, 1 - R), (R - 1, R - 1)], style)
            })))?;
        }
    }
    Ok(())
}

/// Draws `title` in a strip at the top of `root` and `legend` in one row under it; returns
/// the rest of `root`.
pub fn title_and_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    legend: &[(String, Symbol)],
) -> DrawResult<DrawingArea<DB, Shift>> {
    title_and_legend_rows(root, title, &[legend])
}

/// Like [`title_and_legend`] with several legend rows, one strip each.
pub fn title_and_legend_rows<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    rows: &[&[(String, Symbol)]],
) -> DrawResult<DrawingArea<DB, Shift>> {
    // Drawn by hand: `DrawingArea::titled` leaves too little room above the glyphs.
    let (title_area, mut body) = root.split_vertically(TITLE_STRIP_PX);
    draw_centred(&title_area, title, font(TITLE_PX), 4)?;
    for row in rows {
        let (legend_area, rest) = body.split_vertically(LEGEND_STRIP_PX);
        draw_legend(&legend_area, row)?;
        body = rest;
    }
    Ok(body)
}

/// Writes `text` centred at the top of `area` in the panel-title font (a caption drawn by hand,
/// e.g. over a group of charts); returns the rest of `area` under a strip of `strip_px`.
pub fn caption<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    strip_px: u32,
) -> DrawResult<DrawingArea<DB, Shift>> {
    let (caption_area, rest) = area.split_vertically(strip_px);
    draw_centred(&caption_area, text, font(PANEL_TITLE_PX), 6)?;
    Ok(rest)
}
