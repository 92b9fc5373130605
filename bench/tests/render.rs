//! Rendered frames: the true centerline is drawn in the robot's colours, pixels far from the
//! robot are background, the robot's base region is free of clutter, frames are deterministic
//! and the JPEG decodes to the camera's size.

use ctr_bench::{Backbone, CameraConfig, CameraView, RgbFrame, Scene, SimCamera};
use ctr_robot::{Model, TubeSet};
use nalgebra::Vector3;

fn camera(view: CameraView, clutter: u32) -> SimCamera {
    let cfg = CameraConfig {
        view,
        width: 640,
        height: 360,
        clutter_count: clutter,
        ..CameraConfig::default()
    };
    SimCamera::from_config(&cfg, 11)
}

fn robot(q: &[f64]) -> Backbone {
    let model = Model::new(TubeSet::builtin("1").unwrap(), Default::default()).unwrap();
    Backbone::from_model(&model, q, None, 1.0).unwrap().0
}

fn background_pixel(cam: &SimCamera, x: u32, y: u32) -> [u8; 3] {
    let i = ((y * cam.model.width + x) * 3) as usize;
    let bg = cam.background_rgb();
    [bg[i], bg[i + 1], bg[i + 2]]
}

/// Distance (px) from a point to a polyline.
fn distance_to(poly: &[(f64, f64)], p: (f64, f64)) -> f64 {
    poly.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let d = (b.0 - a.0, b.1 - a.1);
            let len2 = (d.0 * d.0 + d.1 * d.1).max(1e-12);
            let t = (((p.0 - a.0) * d.0 + (p.1 - a.1) * d.1) / len2).clamp(0.0, 1.0);
            ((p.0 - a.0 - t * d.0).powi(2) + (p.1 - a.1 - t * d.1).powi(2)).sqrt()
        })
        .fold(f64::MAX, f64::min)
}

fn is_metal(px: [u8; 3]) -> bool {
    // Grey with a slight blue tint; the phantom is pink (red well above blue).
    let [r, _, b] = px.map(i32::from);
    b >= r - 4
}

#[test]
fn the_centerline_is_robot_coloured_and_far_pixels_are_background() {
    let backbone = robot(&[60.0, 45.0, 30.0, 0.6, -0.4, 0.2]);
    for view in [CameraView::Yz, CameraView::Xz] {
        let cam = camera(view, 10);
        let scene = Scene::Robot(backbone.clone());
        let frame = cam.render_rgb(&scene);
        let line = cam.model.project_backbone(&backbone);
        assert!(line.len() > 50);
        // Base first, at the insertion point.
        let base = cam.model.project_mm(&Vector3::zeros()).unwrap();
        assert!((line[0].0 - base.0).abs() < 1e-9 && (line[0].1 - base.1).abs() < 1e-9);
        let mut metal = 0;
        for &(x, y) in &line[..line.len() - 1] {
            let px = frame.pixel(x.round() as u32, y.round() as u32);
            assert_ne!(
                px,
                background_pixel(&cam, x.round() as u32, y.round() as u32)
            );
            metal += usize::from(is_metal(px));
        }
        assert!(
            metal >= line.len() - 2,
            "{view:?}: {metal} of {} centreline pixels grey",
            line.len()
        );
        // Every pixel more than the tube radius (<= 6 px here) + 2 px from the centreline is
        // untouched background.
        let mut checked = 0;
        for y in (0..cam.model.height).step_by(3) {
            for x in (0..cam.model.width).step_by(3) {
                let d = distance_to(&line, (f64::from(x), f64::from(y)));
                if d > 8.0 {
                    // The straight section behind the base is drawn too.
                    let behind = cam
                        .model
                        .project_mm(&Vector3::new(0.0, 0.0, -20.0))
                        .unwrap();
                    if distance_to(&[behind, line[0]], (f64::from(x), f64::from(y))) > 8.0 {
                        assert_eq!(frame.pixel(x, y), background_pixel(&cam, x, y), "{x} {y}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 20_000);
    }
}

#[test]
fn the_tube_is_as_wide_as_its_outer_diameter() {
    let cam = camera(CameraView::Yz, 0);
    let backbone = robot(&[45.0, 35.0, 25.0, 0.0, 0.0, 0.0]);
    let frame = cam.render_rgb(&Scene::Robot(backbone.clone()));
    // Count covered pixels across the tube at s = 10 mm (tube 3, OD 2.18 mm) and s = 40 mm
    // (tube 1, OD 0.88 mm), along the image column (the tube runs nearly horizontally).
    for (s, od) in [(10.0, 2.18), (40.0, 0.88)] {
        let k = backbone.s_mm.iter().position(|&v| v >= s).unwrap();
        let (x, y) = cam.model.project_mm(&backbone.points_mm[k]).unwrap();
        let expected = cam
            .model
            .pixel_radius(&backbone.points_mm[k], &backbone.tangents[k], od / 2.0)
            .unwrap()
            * 2.0;
        let xi = x.round() as u32;
        let covered = (0..cam.model.height)
            .filter(|&r| {
                (f64::from(r) - y).abs() < 20.0
                    && frame.pixel(xi, r) != background_pixel(&cam, xi, r)
            })
            .count() as f64;
        assert!(
            (covered - expected).abs() <= 2.0,
            "s = {s}: {covered} px covered, {expected:.1} expected"
        );
    }
}

#[test]
fn the_base_region_is_free_of_clutter_and_the_guide_block_is_drawn() {
    for view in [CameraView::Yz, CameraView::Xz] {
        let clean = camera(view, 0);
        let busy = camera(view, 150);
        let m = &clean.model;
        let corner = |p: [f64; 3]| m.project_mm(&Vector3::from(p)).unwrap();
        let (a, b) = (corner([0.0, 0.0, -20.0]), corner([0.0, 0.0, 12.0]));
        let r = 30.0;
        let (w, h) = (m.width, m.height);
        let mut same = 0;
        let x0 = (a.0.min(b.0) - r).max(0.0) as u32;
        let x1 = ((a.0.max(b.0) + r) as u32).min(w - 1);
        let y0 = (a.1.min(b.1) - r).max(0.0) as u32;
        let y1 = ((a.1.max(b.1) + r) as u32).min(h - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                assert_eq!(
                    background_pixel(&clean, x, y),
                    background_pixel(&busy, x, y)
                );
                same += 1;
            }
        }
        assert!(same > 1000);
        let differ = (0..w * h * 3)
            .filter(|&i| clean.background_rgb()[i as usize] != busy.background_rgb()[i as usize])
            .count();
        assert!(differ > 5000, "clutter drawn elsewhere: {differ}");
        // The guide block: dark, just left of the straight section's start.
        let block = corner([0.0, 0.0, -22.0]);
        let [r8, g8, b8] = background_pixel(&clean, block.0.round() as u32, block.1.round() as u32);
        assert!(r8 < 90 && g8 < 90 && b8 < 90, "{r8} {g8} {b8}");
    }
}

#[test]
fn frames_are_deterministic_noisy_and_decode_to_the_camera_size() {
    let cam = camera(CameraView::Xz, 10);
    let scene = Scene::Robot(robot(&[45.0, 35.0, 25.0, 0.0, 0.0, 0.0]));
    let a = cam.render_rgb_noisy(&scene, 7);
    assert_eq!(a, cam.render_rgb_noisy(&scene, 7));
    assert_ne!(a, cam.render_rgb_noisy(&scene, 8));
    let clean = cam.render_rgb(&scene);
    let diff: Vec<f64> = a
        .data
        .iter()
        .zip(&clean.data)
        .map(|(x, y)| f64::from(*x) - f64::from(*y))
        .collect();
    let rms = (diff.iter().map(|d| d * d).sum::<f64>() / diff.len() as f64).sqrt();
    assert!((rms - 2.0).abs() < 0.3, "noise rms {rms}");
    let jpeg = cam.render_jpeg(&scene, 7).unwrap();
    let decoded = image::load_from_memory_with_format(&jpeg, image::ImageFormat::Jpeg)
        .unwrap()
        .to_rgb8();
    assert_eq!((decoded.width(), decoded.height()), (640, 360));
    let err: f64 = decoded
        .as_raw()
        .iter()
        .zip(&a.data)
        .map(|(x, y)| (f64::from(*x) - f64::from(*y)).abs())
        .sum::<f64>()
        / a.data.len() as f64;
    assert!(err < 4.0, "mean JPEG error {err}");
    let msg = cam.compressed_image(&scene, 7, 42).unwrap();
    assert_eq!(
        (msg.format.as_str(), msg.header.frame_id.as_str()),
        ("jpeg", "cam_xz_optical")
    );
    assert_eq!(msg.data, jpeg);
}

#[test]
fn nothing_but_the_background_before_insertion() {
    let cam = camera(CameraView::Yz, 10);
    let frame: RgbFrame = cam.render_rgb(&Scene::NotInserted);
    assert_eq!(frame.data, cam.background_rgb());
}
