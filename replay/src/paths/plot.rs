//! The workspace figure of `ctr-replay workspace` (`workspace.png` and `.svg`): the bounds as
//! a side view of the solid of revolution (radius across, height up), one outline per
//! sample count, and beside it how far the outer bound moved from one count to the next, with
//! the tolerance marked.

use std::path::Path;

use ctr_figures::axis::{decimal_label, error_axis, widen};
use ctr_figures::draw::{chart_2d, draw_mesh, draw_no_data, title_and_legend};
use ctr_figures::plotters::coord::Shift;
use ctr_figures::plotters::element::DashedPathElement;
use ctr_figures::plotters::prelude::*;
use ctr_figures::{DrawResult, Figure, FigureError, Symbol, txt};

use super::convergence::Convergence;
use crate::error::{ReplayError, Result};

/// Size of the figure (px).
const SIZE_PX: (u32, u32) = (1600, 1000);

/// Light to dark blues, one per sample count (the last, darkest, is the largest count).
fn count_color(i: usize, count: usize) -> RGBColor {
    let t = if count <= 1 {
        1.0
    } else {
        i as f64 / (count - 1) as f64
    };
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(mix(150.0, 8.0), mix(190.0, 48.0), mix(230.0, 107.0))
}

struct WorkspaceFigure<'a> {
    title: String,
    convergence: &'a Convergence<'a>,
    tolerance_mm: f64,
}

/// A step outline through bins `(z_lo, value)` of height `h`, broken where a bin is missing.
fn step_segments(bins: &[(f64, Option<f64>)], h: f64) -> Vec<Vec<(f64, f64)>> {
    let mut segments = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for &(z, v) in bins {
        match v {
            Some(v) if v.is_finite() => {
                current.push((v, z));
                current.push((v, z + h));
            }
            _ => {
                if !current.is_empty() {
                    segments.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        segments.push(current);
    }
    segments
}

impl Figure for WorkspaceFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let c = self.convergence;
        let n = c.workspaces.len();
        let mut legend: Vec<(String, Symbol)> = c
            .workspaces
            .iter()
            .enumerate()
            .map(|(i, ws)| {
                (
                    format!("{} samples", ws.settings.samples),
                    Symbol::Line(count_color(i, n), 3),
                )
            })
            .collect();
        legend.push((
            format!("tolerance {} mm", self.tolerance_mm),
            Symbol::Dashed(BLACK),
        ));
        let body = title_and_legend(root, &self.title, &legend)?;
        let (left, right) = body.split_horizontally(body.dim_in_pixel().0 * 3 / 5);
        let rows = c.rows();
        let h = c.workspaces.first().map_or(1.0, |w| w.bin_mm);
        let z_range = widen(
            rows.first().map_or(0.0, |r| r.0),
            rows.last().map_or(1.0, |r| r.0 + h),
        );

        // Left: the bounds.
        let r_max = c
            .workspaces
            .iter()
            .map(|w| w.max_outer_mm())
            .fold(0.0, f64::max);
        let mut chart = chart_2d(
            &left,
            Some("Inner and outer bound"),
            error_axis(Some(r_max), 1.0),
            z_range,
        )?;
        draw_mesh(
            &mut chart,
            "radius from the axis [mm]",
            "z [mm]",
            8,
            &decimal_label,
            &decimal_label,
        )?;
        for i in 0..n {
            let color = count_color(i, n);
            for pick in [1, 2] {
                let bins: Vec<(f64, Option<f64>)> = rows
                    .iter()
                    .map(|(z, per)| (*z, per[i].map(|b| if pick == 1 { b.1 } else { b.2 })))
                    .collect();
                for seg in step_segments(&bins, h) {
                    txt(chart.draw_series(LineSeries::new(seg, color.stroke_width(2))))?;
                }
            }
        }
        if rows.is_empty() {
            draw_no_data(&left)?;
        }

        // Right: the outer bound's shift from the previous count, where both are dense.
        let shift_bins: Vec<Vec<(f64, Option<f64>)>> = (1..n)
            .map(|i| c.compared(i).map(|(z, d)| (z, d.map(|d| d.1))).collect())
            .collect();
        let shift_max = shift_bins
            .iter()
            .flatten()
            .filter_map(|b| b.1)
            .fold(0.0, f64::max);
        let mut chart = chart_2d(
            &right,
            Some("Outer bound: shift from the previous count"),
            error_axis(Some(shift_max), 2.0 * self.tolerance_mm),
            z_range,
        )?;
        draw_mesh(
            &mut chart,
            "|Δ outer| [mm]",
            "z [mm]",
            5,
            &decimal_label,
            &decimal_label,
        )?;
        for (i, bins) in shift_bins.iter().enumerate() {
            let color = count_color(i + 1, n);
            for seg in step_segments(bins, h) {
                txt(chart.draw_series(LineSeries::new(seg, color.stroke_width(2))))?;
            }
        }
        txt(chart.draw_series(std::iter::once(DashedPathElement::new(
            vec![
                (self.tolerance_mm, z_range.0),
                (self.tolerance_mm, z_range.1),
            ],
            10,
            6,
            BLACK.stroke_width(2),
        ))))?;
        if shift_bins.is_empty() {
            draw_no_data(&right)?;
        }
        Ok(())
    }
}

/// Draws the workspace figure of `convergence` into `<dir>/<stem>.png` and `.svg`.
///
/// # Errors
///
/// [`ReplayError::Output`] naming the file that could not be written.
pub fn plot_workspace(
    dir: &Path,
    stem: &str,
    label: &str,
    convergence: &Convergence<'_>,
    tolerance_mm: f64,
) -> Result<()> {
    let figure = WorkspaceFigure {
        title: format!("Tip workspace of tube set {label}: radial bounds per z bin"),
        convergence,
        tolerance_mm,
    };
    ctr_figures::render(dir, stem, SIZE_PX, &figure)
        .map_err(|FigureError { path, reason }| ReplayError::Output { path, reason })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outlines_break_at_missing_bins() {
        let bins = [
            (0.0, Some(1.0)),
            (1.0, None),
            (2.0, Some(3.0)),
            (3.0, Some(4.0)),
        ];
        let segs = step_segments(&bins, 1.0);
        assert_eq!(
            segs,
            vec![
                vec![(1.0, 0.0), (1.0, 1.0)],
                vec![(3.0, 2.0), (3.0, 3.0), (4.0, 3.0), (4.0, 4.0)]
            ]
        );
        assert!(step_segments(&[], 1.0).is_empty());
        assert_eq!(count_color(0, 1), count_color(3, 1));
        assert_ne!(count_color(0, 3), count_color(2, 3));
    }
}
