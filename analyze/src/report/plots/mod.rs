//! The report's figures, each written as `<dir>/<stem>.png` and `<dir>/<stem>.svg` through
//! `ctr-figures` (so they look like the replay study's): the robot's shape over time in every
//! camera under every controller (the paper's Fig. 9, [`plot_shapes`]), the pixel shape error
//! over time ([`plot_error_over_time`]) and the commanded tip positions with the desired
//! shapes in 3D (the paper's Fig. 8, [`plot_commands_3d`]).
//!
//! Controllers keep their colours and names everywhere (`ControllerKind`: QP Shape teal, QP Tip
//! orange, DLS Tip purple); targets get colours of their own. Missing data gives a panel saying
//! "no data"; non-finite values are left out (a line is split where one was).

use std::path::Path;

use ctr_figures::axis::{decimal_label, finite_max, widen};
use ctr_figures::draw::{
    CHART_FRAME_PX, caption, chart_2d, draw_markers, draw_mesh, draw_no_data, title_and_legend,
    title_and_legend_rows,
};
use ctr_figures::plotters::coord::Shift;
use ctr_figures::plotters::prelude::*;
use ctr_figures::plotters::style::text_anchor::{HPos, Pos, VPos};
use ctr_figures::style::{
    LEGEND_STRIP_PX, PANEL_TITLE_PX, TICK_LABEL_PX, TITLE_STRIP_PX, controller_color,
    controller_marker, fade, font, ordered_controllers,
};
use ctr_figures::{DrawResult, Figure, FigureError, Symbol, txt};
use ctr_robot::ControllerKind;

use super::plot_data::{CameraData, FrameSample, RunSeries, TargetData};
use crate::error::{AnalyzeError, Result};

/// The name a figure shows for a controller key.
fn controller_name(controller: &str) -> &str {
    ControllerKind::display_name_of(controller)
}

/// Draws `figure` into `<dir>/<stem>.png` and `.svg`, failures naming the file.
fn render(dir: &Path, stem: &str, size_px: (u32, u32), figure: &impl Figure) -> Result<()> {
    ctr_figures::render(dir, stem, size_px, figure)
        .map_err(|FigureError { path, reason }| AnalyzeError::Output { path, reason })
}

/// The stretches of consecutive `Some` items: a `None` (a missing or non-finite value) splits.
fn split_at_gaps<P>(items: impl IntoIterator<Item = Option<P>>) -> Vec<Vec<P>> {
    let mut stretches = Vec::new();
    let mut current = Vec::new();
    for item in items {
        match item {
            Some(p) => current.push(p),
            None if !current.is_empty() => stretches.push(std::mem::take(&mut current)),
            None => {}
        }
    }
    if !current.is_empty() {
        stretches.push(current);
    }
    stretches
}

/// A pixel point as plotted: y negated, so that it grows downwards as in the image.
fn image_point(p: &[f64; 2]) -> Option<(f64, f64)> {
    (p[0].is_finite() && p[1].is_finite()).then_some((p[0], -p[1]))
}

/// The finite stretches of a pixel polyline, as plotted ([`image_point`]).
fn image_polylines(points: &[[f64; 2]]) -> Vec<Vec<(f64, f64)>> {
    split_at_gaps(points.iter().map(image_point))
}

/// Tick label of a negated (image y) axis.
fn image_y_label(v: &f64) -> String {
    decimal_label(&-v)
}

/// Min and max of the finite values, if any.
fn finite_bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// The time span of a target: its phases, and every frame time.
fn time_span(data: &TargetData) -> Option<(f64, f64)> {
    let phase_times = data.phases.iter().flat_map(|p| [p.start_s, p.end_s]);
    let frame_times = data
        .cameras
        .iter()
        .flat_map(|c| &c.runs)
        .flat_map(|r| &r.frames)
        .map(|f| f.time_s);
    finite_bounds(phase_times.chain(frame_times))
}

/// The controllers of a target's runs over every camera, in plot order.
fn target_controllers(data: &TargetData) -> Vec<String> {
    ordered_controllers(
        data.cameras
            .iter()
            .flat_map(|c| &c.runs)
            .map(|r| r.controller.as_str()),
    )
}

/// The panel title of a camera: its name, and "(chosen)" if it is the report's camera.
fn camera_title(camera: &CameraData) -> String {
    if camera.chosen {
        format!("{} (chosen)", camera.camera)
    } else {
        camera.camera.clone()
    }
}

mod commands;
mod error;
mod shapes;

pub use commands::plot_commands_3d;
pub use error::plot_error_over_time;
pub use shapes::plot_shapes;
pub(crate) use shapes::{frames_at, shape_instants};

#[cfg(test)]
mod tests {
    use super::commands::short;
    use super::shapes::{SHAPE_INSTANTS, equal_aspect, frames_at, has_centerline, shape_instants};
    use super::*;
    use crate::report::plot_data::PhaseSpan;
    use ctr_formats::events::Phase;

    /// A target as two cameras see it under QP Shape and DLS Tip, `frames` frames over 0-9.5 s
    /// (navigation to 4.5 s): the robot enters at (60, 180) px and grows to the right, bending;
    /// the desired curve within a few px; frame 3 not segmented.
    fn synthetic_target(frames: usize) -> TargetData {
        let phases = vec![
            PhaseSpan {
                phase: Phase::Navigation,
                start_s: 0.0,
                end_s: 4.5,
            },
            PhaseSpan {
                phase: Phase::Manipulation,
                start_s: 4.5,
                end_s: 9.5,
            },
        ];
        let run = |camera: usize, controller: &str| {
            let (error_scale, bend_sign) = match controller {
                "qp-shape" => (1.0, 1.0),
                _ => (2.5, 1.0),
            };
            let frames = (0..frames)
                .map(|i| {
                    let t = 9.5 * i as f64 / (frames.max(2) - 1) as f64;
                    let phase = if t < 4.5 {
                        Phase::Navigation
                    } else {
                        Phase::Manipulation
                    };
                    let length = 300.0 + 150.0 * (t / 4.5).min(1.0);
                    let bend = if camera == 0 {
                        bend_sign * (-40.0 + 100.0 * (t / 4.5).min(1.0))
                            + 20.0 * (std::f64::consts::TAU * (t - 4.5).max(0.0) / 5.0).sin()
                    } else {
                        -30.0 - 10.0 * (t / 9.5)
                    };
                    let error = error_scale * (1.0 + 2.2 * (0.7 * t).sin().abs());
                    let samples = 40;
                    let centerline: Vec<[f64; 2]> = (0..=samples)
                        .map(|k| {
                            let s = k as f64 / samples as f64;
                            [60.0 + length * s, 180.0 + bend * s * s]
                        })
                        .collect();
                    let desired = centerline
                        .iter()
                        .enumerate()
                        .map(|(k, p)| {
                            let s = k as f64 / samples as f64;
                            [p[0], p[1] + error * (std::f64::consts::PI * s).sin()]
                        })
                        .collect();
                    let segmented = i != 3;
                    FrameSample {
                        index: i,
                        bridged: Vec::new(),
                        time_s: t,
                        phase,
                        error_px: segmented.then_some(error),
                        centerline_px: if segmented { centerline } else { Vec::new() },
                        desired_px: desired,
                    }
                })
                .collect();
            RunSeries {
                controller: controller.to_owned(),
                run: format!("{controller}.mcap"),
                frames,
            }
        };
        let camera = |index: usize, name: &str| CameraData {
            camera: name.to_owned(),
            width: 640,
            height: 360,
            chosen: index == 0,
            runs: vec![run(index, "qp-shape"), run(index, "dls")],
        };
        let (tip_commands_mm, desired_mm) = commands([7.0, -9.0, 62.0]);
        TargetData {
            target: "target1".to_owned(),
            target_mm: Some([7.0, -9.0, 62.0]),
            tip_commands_mm,
            desired_mm,
            phases,
            cameras: vec![camera(0, "cam_xz"), camera(1, "cam_yz")],
        }
    }

    /// Tip commands from z = 25 mm to the target, then a 3 mm circle around it; the desired
    /// shape from the origin along z, bending to the target.
    fn commands(target: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
        let mut tips: Vec<[f64; 3]> = (0..=90)
            .map(|i| {
                let s = f64::from(i) / 90.0;
                let lateral = s * s * (3.0 - 2.0 * s);
                [
                    target[0] * lateral,
                    target[1] * lateral,
                    25.0 + (target[2] - 25.0) * s,
                ]
            })
            .collect();
        tips.extend((1..=100).map(|i| {
            let a = std::f64::consts::TAU * f64::from(i) / 100.0;
            [
                target[0] + 3.0 * a.sin(),
                target[1] + 3.0 * (1.0 - a.cos()),
                target[2],
            ]
        }));
        let desired = (0..=60)
            .map(|i| {
                let s = f64::from(i) / 60.0;
                [target[0] * s * s, target[1] * s * s, target[2] * s]
            })
            .collect();
        (tips, desired)
    }

    fn second_target() -> TargetData {
        let (tip_commands_mm, desired_mm) = commands([-8.0, 5.0, 70.0]);
        TargetData {
            target: "target2".to_owned(),
            target_mm: Some([-8.0, 5.0, 70.0]),
            tip_commands_mm,
            desired_mm,
            phases: Vec::new(),
            cameras: Vec::new(),
        }
    }

    fn empty_target() -> TargetData {
        TargetData {
            target: "target9".to_owned(),
            target_mm: None,
            tip_commands_mm: Vec::new(),
            desired_mm: Vec::new(),
            phases: Vec::new(),
            cameras: Vec::new(),
        }
    }

    /// Both files exist, the PNG decodes to an image of some size, the SVG is an SVG.
    fn assert_written(dir: &Path, stem: &str) {
        let png = dir.join(format!("{stem}.png"));
        let image = image::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        assert!(image.width() > 100 && image.height() > 100);
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.len() > 300, "{stem}.svg");
    }

    fn render_all(dir: &Path, frames: usize) {
        let target = synthetic_target(frames);
        plot_shapes(dir, "shapes", &target).unwrap();
        plot_error_over_time(dir, "errors", &target).unwrap();
        plot_commands_3d(dir, "commands", &[target, second_target()]).unwrap();
        for stem in ["shapes", "errors", "commands"] {
            assert_written(dir, stem);
        }
    }

    #[test]
    fn writes_every_figure() {
        let dir = tempfile::tempdir().unwrap();
        render_all(dir.path(), 8);
    }

    fn render_degenerate(d: &Path) {
        let empty = empty_target();
        plot_shapes(d, "shapes_empty", &empty).unwrap();
        plot_error_over_time(d, "errors_empty", &empty).unwrap();
        plot_commands_3d(d, "commands_empty", &[]).unwrap();
        plot_commands_3d(d, "commands_none", &[empty]).unwrap();
        // Cameras without frames, a run without a centerline, NaN everywhere.
        let mut odd = synthetic_target(3);
        odd.cameras[0].runs[0].frames.clear();
        for frame in &mut odd.cameras[1].runs[1].frames {
            frame.error_px = Some(f64::NAN);
            frame.centerline_px = vec![[f64::NAN, 1.0], [2.0, f64::INFINITY]];
            frame.desired_px[0] = [f64::NAN, f64::NAN];
            frame.time_s = f64::NAN;
        }
        odd.cameras[1].runs.remove(0);
        odd.tip_commands_mm.push([f64::NAN, 0.0, 0.0]);
        odd.target_mm = Some([f64::INFINITY, 0.0, 0.0]);
        plot_shapes(d, "shapes_odd", &odd).unwrap();
        plot_error_over_time(d, "errors_odd", &odd).unwrap();
        plot_commands_3d(d, "commands_odd", &[odd]).unwrap();
        for stem in [
            "shapes_empty",
            "errors_empty",
            "commands_empty",
            "commands_none",
            "shapes_odd",
            "errors_odd",
            "commands_odd",
        ] {
            assert_written(d, stem);
        }
    }

    #[test]
    fn empty_and_non_finite_data_give_valid_figures() {
        let dir = tempfile::tempdir().unwrap();
        render_degenerate(dir.path());
    }

    #[test]
    fn unwritable_directory_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, "x").unwrap();
        let err = plot_shapes(&blocker, "x", &empty_target()).unwrap_err();
        assert!(matches!(err, AnalyzeError::Output { ref path, .. } if path == &blocker));
    }

    #[test]
    fn helpers_split_select_and_scale() {
        let stretches = split_at_gaps([Some(1), None, None, Some(2), Some(3), None]);
        assert_eq!(stretches, vec![vec![1], vec![2, 3]]);
        let target = synthetic_target(20);
        let instants = shape_instants(&target);
        assert_eq!(instants.len(), SHAPE_INSTANTS);
        assert_eq!((instants[0], instants[5]), (0.0, 9.5));
        let frames = frames_at(&target.cameras[0].runs[0], &instants);
        assert_eq!(frames.len(), SHAPE_INSTANTS);
        assert!(frames.iter().all(|(_, f)| has_centerline(f)));
        let ((x_lo, x_hi), (y_lo, y_hi)) = equal_aspect(((0.0, 100.0), (0.0, 10.0)), (200, 100));
        assert_eq!((x_lo, x_hi), (0.0, 100.0));
        assert_eq!((y_lo, y_hi), (-20.0, 30.0));
        assert_eq!(short(62.0), "62");
    }

    /// Writes the figures of a realistic target to `/tmp/plots_preview/` to look at:
    /// `cargo test -p ctr-analyze --lib report::plots -- --ignored`.
    #[test]
    #[ignore]
    fn preview() {
        let dir = Path::new("/tmp/plots_preview");
        render_all(dir, 96);
        render_degenerate(dir);
    }
}
