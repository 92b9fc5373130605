//! Camera geometry: closed-form projections, the pixel-centre convention, messages, and a
//! recorded projection reproducing the camera.

use ctr_bench::{CameraConfig, CameraGeometry, CameraView, Scenario, SimCamera};
use nalgebra::Vector3;

fn config(view: CameraView) -> CameraConfig {
    CameraConfig {
        view,
        width: 640,
        height: 360,
        ..CameraConfig::default()
    }
}

fn close(a: (f64, f64), b: (f64, f64), tol: f64) -> bool {
    (a.0 - b.0).abs() < tol && (a.1 - b.1).abs() < tol
}

#[test]
fn points_on_the_optical_axis_map_to_the_principal_point() {
    for view in [CameraView::Yz, CameraView::Xz] {
        let mut cfg = config(view);
        cfg.pan_deg = 3.0;
        cfg.tilt_deg = -2.0;
        cfg.roll_deg = 5.0;
        let cam = CameraGeometry::from_config(&cfg);
        // Pixel-centre convention: the image centre of a 640x360 image is (319.5, 179.5).
        let centre = (319.5, 179.5);
        assert_eq!((cam.intrinsics.cx_px, cam.intrinsics.cy_px), centre);
        let axis = cam.pose.robot_from_optical.column(2).into_owned();
        let look_at = Vector3::from(cfg.look_at_mm);
        for along_mm in [-100.0, 0.0, 50.0, 200.0] {
            let p = look_at + axis * along_mm;
            assert!(
                close(cam.project_mm(&p).unwrap(), centre, 1e-9),
                "{view:?} {along_mm}"
            );
        }
        // Behind the camera: nothing.
        assert!(cam.project_mm(&(look_at - axis * 400.0)).is_none());
    }
}

#[test]
fn image_axes_follow_the_views() {
    let f = 640.0 * 300.0 / 120.0;
    let yz = CameraGeometry::from_config(&config(CameraView::Yz));
    assert_eq!(yz.intrinsics.fx_px, f);
    let at = |cam: &CameraGeometry, p: [f64; 3]| cam.project_mm(&Vector3::from(p)).unwrap();
    // In the look-at plane (x = 0 for cam_yz): u = cx + f dz / d, v = cy + f dy / d.
    assert!(close(
        at(&yz, [0.0, 0.0, 45.0]),
        (319.5 + f * 10.0 / 300.0, 179.5),
        1e-9
    ));
    assert!(close(
        at(&yz, [0.0, 6.0, 35.0]),
        (319.5, 179.5 + f * 6.0 / 300.0),
        1e-9
    ));
    // A point 30 mm nearer the camera (+x) is magnified by 300 / 270.
    assert!(close(
        at(&yz, [30.0, 0.0, 45.0]),
        (319.5 + f * 10.0 / 270.0, 179.5),
        1e-9
    ));
    let xz = CameraGeometry::from_config(&config(CameraView::Xz));
    // cam_xz: image down is -x.
    assert!(close(
        at(&xz, [-6.0, 0.0, 35.0]),
        (319.5, 179.5 + f * 6.0 / 300.0),
        1e-9
    ));
    assert!(close(
        at(&xz, [0.0, 0.0, 25.0]),
        (319.5 - f * 10.0 / 300.0, 179.5),
        1e-9
    ));
}

#[test]
fn the_insertion_point_the_workspace_and_targets_are_in_view() {
    let scenario = Scenario::default();
    for cfg in &scenario.cameras {
        let cam = CameraGeometry::from_config(cfg);
        let base = cam.project_mm(&Vector3::zeros()).unwrap();
        assert!(cam.in_image(base.0, base.1));
        assert!(
            base.0 < 0.25 * f64::from(cam.width),
            "base near the left edge: {base:?}"
        );
        for p in [
            [0.0, 0.0, -20.0],
            [15.0, 15.0, 85.0],
            [-15.0, -15.0, 85.0],
            [7.0, -9.0, 62.0],
            [-8.0, 5.0, 70.0],
        ] {
            let (x, y) = cam.project_mm(&Vector3::from(p)).unwrap();
            assert!(cam.in_image(x, y), "{} {p:?} -> {x} {y}", cam.name);
        }
    }
}

#[test]
fn messages_carry_the_camera() {
    let cam = CameraGeometry::from_config(&config(CameraView::Yz));
    let info = cam.camera_info(5);
    assert_eq!((info.width, info.height), (640, 360));
    assert_eq!(info.header.frame_id, "cam_yz_optical");
    assert_eq!(info.k[2], 319.5);
    assert_eq!(info.p[0], info.k[0]);
    let cal = cam.calibration(5);
    assert_eq!(cal.source, "true");
    assert_eq!(cal.camera, "cam_yz");
    assert_eq!(cal.header.frame_id, "robot");
    // The calibration projects robot-frame metres.
    let p = [0.004, -0.002, 0.05];
    let row = |r: usize| {
        cal.projection[4 * r] * p[0]
            + cal.projection[4 * r + 1] * p[1]
            + cal.projection[4 * r + 2] * p[2]
            + cal.projection[4 * r + 3]
    };
    let px = (row(0) / row(2), row(1) / row(2));
    assert!(close(
        px,
        cam.project_mm(&Vector3::new(4.0, -2.0, 50.0)).unwrap(),
        1e-9
    ));
    let tf = cam.transform(5);
    assert_eq!(tf.child_frame_id, "cam_yz_optical");
    // The camera sits 300 mm from the look-at point along +x.
    assert!((tf.transform.translation.x - 0.3).abs() < 1e-12);
}

#[test]
fn a_camera_from_a_recorded_projection_projects_and_sizes_the_same() {
    let cam = SimCamera::from_config(&config(CameraView::Xz), 3);
    let cal = cam.model.calibration(0);
    let back =
        SimCamera::from_projection("cam_xz", cal.width, cal.height, &cal.projection).unwrap();
    let p = Vector3::new(3.0, -4.0, 60.0);
    assert!(close(
        back.model.project_mm(&p).unwrap(),
        cam.model.project_mm(&p).unwrap(),
        1e-6
    ));
    let r = |c: &SimCamera| c.model.pixel_radius(&p, &Vector3::z(), 1.0).unwrap();
    assert!((r(&back) - r(&cam)).abs() < 1e-6);
    // About f * 1 mm / depth.
    let expected = cam.model.intrinsics.fx_px / (300.0 + 4.0); // f * 1 mm / depth (camera at +y)
    assert!(
        (r(&cam) - expected).abs() < 0.01 * expected,
        "{} vs {expected}",
        r(&cam)
    );
    assert!(SimCamera::from_projection("bad", 10, 10, &[1.0; 12]).is_err());
}
