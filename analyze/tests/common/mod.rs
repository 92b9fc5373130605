//! Rendered test frames: bench cameras at a chosen size and view, robot shapes from the
//! kinematics, the background as the median of JPEG frames without the robot, the true
//! centerline, and the distance of a segmented centerline from it.
#![allow(dead_code)]

use ctr_analyze::curve::distance_to_polyline;
use ctr_analyze::{Background, BaseHint, RgbImage};
use ctr_bench::{Backbone, CameraConfig, CameraView, Scene, SimCamera};
use ctr_robot::{Model, TubeSet};
use nalgebra::Vector3;

/// A bench camera `width` x `height` viewing `view`, slightly turned, with many clutter
/// lines, pixel noise and JPEG at `quality`.
pub fn camera(view: CameraView, width: u32, height: u32, quality: u8, seed: u64) -> SimCamera {
    let cfg = CameraConfig {
        view,
        width,
        height,
        clutter_count: 20,
        noise_sigma_levels: 2.0,
        jpeg_quality: quality,
        pan_deg: 1.5,
        roll_deg: -0.8,
        tilt_deg: 0.7,
        ..CameraConfig::default()
    };
    SimCamera::from_config(&cfg, seed)
}

/// Random joint values of the segmentation's sweeps and property tests, from six draws of
/// `uniform` (in [0, 1)): tube 3 exposed 10-40 mm, each further tube 6-20 mm beyond the next,
/// any rotation.
pub fn random_q(mut uniform: impl FnMut() -> f64) -> [f64; 6] {
    let l3 = 10.0 + 30.0 * uniform();
    let d2 = 6.0 + 14.0 * uniform();
    let d1 = 6.0 + 14.0 * uniform();
    let a: [f64; 3] = std::array::from_fn(|_| -3.1 + 6.2 * uniform());
    [l3 + d2 + d1, l3 + d2, l3, a[0], a[1], a[2]]
}

/// The robot (tube set 1) at `q`.
pub fn robot(q: &[f64]) -> Backbone {
    let model = Model::new(TubeSet::builtin("1").unwrap(), Default::default()).unwrap();
    Backbone::from_model(&model, q, None, 1.0).unwrap().0
}

/// Decoded noisy JPEG frame `index` of `scene`.
pub fn frame(cam: &SimCamera, scene: &Scene, index: u64) -> RgbImage {
    let jpeg = cam.render_jpeg(scene, index).unwrap();
    RgbImage::decode("frame", &jpeg).unwrap()
}

/// The median of `n` JPEG frames without the robot (as a session's background phase).
pub fn background(cam: &SimCamera, n: u64) -> Background {
    let frames: Vec<RgbImage> = (0..n)
        .map(|k| frame(cam, &Scene::NotInserted, 1000 + k))
        .collect();
    let views: Vec<_> = frames.iter().map(RgbImage::view).collect();
    Background::median(&views).unwrap()
}

/// The base hint the calibration gives: the insertion point and the image direction of +z.
pub fn base_hint(cam: &SimCamera) -> BaseHint {
    let (x, y) = cam.model.project_mm(&Vector3::zeros()).unwrap();
    let (x1, y1) = cam.model.project_mm(&Vector3::new(0.0, 0.0, 1.0)).unwrap();
    BaseHint::Pixel {
        x,
        y,
        direction: Some([x1 - x, y1 - y]),
    }
}

/// The true centerline (px, base first).
pub fn truth(cam: &SimCamera, backbone: &Backbone) -> Vec<[f64; 2]> {
    cam.model
        .project_backbone(backbone)
        .into_iter()
        .map(|(x, y)| [x, y])
        .collect()
}

/// The largest distance (px) from a point of `line` to `truth`.
pub fn max_distance(line: &[[f64; 2]], truth: &[[f64; 2]]) -> f64 {
    line.iter()
        .map(|p| distance_to_polyline(truth, *p))
        .fold(0.0, f64::max)
}
