//! `ctr-figures`: the plotting primitives every figure of the toolchain shares, so the replay
//! study's figures and the analyzer report's look alike.
//!
//! - [`render`]: a [`Figure`] drawn into `<dir>/<stem>.png` and `<dir>/<stem>.svg`, with the
//!   embedded DejaVu Sans (`assets/DejaVuSans.ttf`) registered as `sans-serif` first (plotters
//!   draws no text without a font; embedding it makes the text the same on every machine).
//!   Failures are a [`FigureError`] naming the file.
//! - [`style`]: font sizes readable with the PNG shown at half size, the controllers' colours
//!   (QP shape teal, QP tip orange, DLS purple, as in the paper's Fig. 9) and markers, and their
//!   plot order.
//! - [`draw`]: a title with a one-line legend, 2D charts with labelled axes, markers, "no data".
//! - [`axis`]: axis ranges and tick labels.
//!
//! Drawing code returns [`DrawResult`]: plotters' errors as text, which [`render`] turns into a
//! [`FigureError`] for the file being written.
//!
//! A figure with one chart:
//!
//! ```
//! use ctr_figures::plotters::coord::Shift;
//! use ctr_figures::plotters::prelude::*;
//! use ctr_figures::{DrawResult, Figure, Symbol, axis, draw, render, style, txt};
//!
//! struct Line(Vec<(f64, f64)>);
//!
//! impl Figure for Line {
//!     fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
//!         let color = style::controller_color("qp-shape");
//!         let legend = [("QP shape".to_owned(), Symbol::Line(color, 3))];
//!         let body = draw::title_and_legend(root, "A line", &legend)?;
//!         let y_max = axis::finite_max(self.0.iter().map(|p| p.1));
//!         let mut chart = draw::chart_2d(&body, None, (0.0, 3.0), axis::error_axis(y_max, 1.0))?;
//!         draw::draw_mesh(
//!             &mut chart,
//!             "time (s)",
//!             "error (px)",
//!             4,
//!             &axis::decimal_label,
//!             &axis::decimal_label,
//!         )?;
//!         txt(chart.draw_series(LineSeries::new(self.0.clone(), color.stroke_width(3))))?;
//!         Ok(())
//!     }
//! }
//!
//! let dir = tempfile::tempdir()?;
//! render(dir.path(), "line", (800, 600), &Line(vec![(0.0, 1.0), (1.0, 2.5), (3.0, 2.0)]))?;
//! assert!(dir.path().join("line.png").is_file() && dir.path().join("line.svg").is_file());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod axis;
pub mod draw;
mod render;
pub mod style;

/// The plotters version the primitives are built on (the workspace's), for figure bodies.
pub use plotters;

pub use draw::Symbol;
pub use render::{DrawResult, Figure, FigureError, render, txt};
pub use style::Marker;
