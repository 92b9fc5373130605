//! Recorded sessions (`sample_logs/target1.mcap`, 640x360 JPEG at quality 60, and
//! `target3.mcap`, 320x180 with a nodule in the phantom): every frame
//! of both cameras segmented against the pre-insertion background and compared with the
//! modelled backbone (`/ctr/backbone`) projected through the recorded true calibration; the
//! cameras calibrated from the calibration phase and compared with the true calibration.

use std::path::PathBuf;

use ctr_analyze::calibrate::session::{SessionCalibrationSettings, calibrate_camera};
use ctr_analyze::curve::distance_to_polyline;
use ctr_analyze::{BaseSource, SegmentSettings, SegmentStatus, Session};
use ctr_formats::events::EventKind;
use ctr_formats::msgs::Path as NavPath;

fn sample(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sample_logs")
        .join(name)
}

#[test]
fn every_session_frame_is_segmented_on_the_modelled_backbone() {
    // 1 s of background at 10 fps; at most 1 frame in 20 over 1.5 px, none over 3 px.
    segmented_on_the_modelled_backbone("target1.mcap", 10, 20, 3.0);
}

#[test]
fn smaller_frames_past_a_nodule_are_segmented_on_the_modelled_backbone_too() {
    // Target 3: 320x180 at 5 fps, a nodule drawn in the background. The body holds as at
    // 640x360, but the thin tube's last few pixels are lost more often: where its end crosses
    // the nodule's edge (cam_xz frame 28, in calibration) the tip is found 3.7 px short, and
    // where it crosses two dark clutter lines (cam_yz frame 96, in the circle) 9.2 px short,
    // the end beyond the lines cut off. At most 1 frame in 10 over 1.5 px, none over 10 px.
    segmented_on_the_modelled_backbone("target3.mcap", 5, 10, 10.0);
}

/// Every frame of `name` segmented within 1.5 px of the modelled backbone without the last
/// 16 px; with them, at most 1 frame in `one_in` over 1.5 px, and the whole centerline and
/// the tip within `worst_px`.
fn segmented_on_the_modelled_backbone(
    name: &str,
    background_frames: usize,
    one_in: usize,
    worst_px: f64,
) {
    let session = Session::open(&sample(name)).unwrap();
    assert_eq!(session.cameras(), ["cam_xz", "cam_yz"]);
    let insertion = session.event_time(EventKind::Insertion).unwrap();
    let backbones = session
        .reader()
        .decoded::<NavPath>("/ctr/backbone")
        .unwrap();
    for camera in session.cameras() {
        let cal = session.recorded_calibration(&camera).unwrap().unwrap();
        assert_eq!(cal.source, "true");
        let seg = session
            .segment_camera(&camera, &SegmentSettings::default(), &BaseSource::Recorded)
            .unwrap();
        assert_eq!(seg.background_frames, background_frames);
        let (mut worst, mut worst_body, mut worst_tip, mut over) = (0.0f64, 0.0f64, 0.0f64, 0);
        let mut worst_tip_frame = (0, [0.0; 2], [0.0; 2]);
        for f in &seg.frames {
            let s = &f.segmentation;
            if f.log_time_nanos < insertion {
                assert_eq!(
                    s.status,
                    SegmentStatus::NoRobot,
                    "{camera} frame {}",
                    f.index
                );
                continue;
            }
            assert!(s.is_ok(), "{camera} frame {}: {s:?}", f.index);
            let b = backbones
                .iter()
                .find(|b| b.log_time_nanos == f.log_time_nanos)
                .unwrap();
            let truth: Vec<[f64; 2]> = b
                .msg
                .poses
                .iter()
                .filter_map(|p| {
                    let q = &p.pose.position;
                    cal.projection.project([q.x, q.y, q.z])
                })
                .collect();
            let d: Vec<f64> = s
                .centerline
                .iter()
                .map(|p| distance_to_polyline(&truth, *p))
                .collect();
            let max = d.iter().copied().fold(0.0, f64::max);
            // Without the last 16 px (the thin tube's end, blurred by JPEG).
            let body = d[..d.len() - 8].iter().copied().fold(0.0, f64::max);
            let t = truth.last().unwrap();
            let tip = s.tip.unwrap();
            worst = worst.max(max);
            worst_body = worst_body.max(body);
            let tip_px = (tip[0] - t[0]).hypot(tip[1] - t[1]);
            if tip_px > worst_tip {
                worst_tip_frame = (f.index, tip, *t);
            }
            worst_tip = worst_tip.max(tip_px);
            over += usize::from(max > 1.5);
        }
        let n = seg.frames.len();
        println!(
            "{camera}: {n} frames, worst {worst:.2} px ({over} frames over 1.5 px), without the \
             last 16 px {worst_body:.2} px, tip {worst_tip:.2} px (frame {}: {:.1?} against \
             {:.1?})",
            worst_tip_frame.0, worst_tip_frame.1, worst_tip_frame.2
        );
        assert!(worst_body <= 1.5, "{camera}: {worst_body:.2} px");
        assert!(
            worst <= worst_px && worst_tip <= worst_px,
            "{camera}: {worst:.2} {worst_tip:.2}"
        );
        assert!(
            over * one_in <= n,
            "{camera}: {over} of {n} frames over 1.5 px"
        );
    }
}

#[test]
fn the_cameras_calibrate_close_to_the_true_calibration() {
    let session = Session::open(&sample("target1.mcap")).unwrap();
    for camera in session.cameras() {
        let r =
            calibrate_camera(&session, &camera, &SessionCalibrationSettings::default()).unwrap();
        assert_eq!(r.points.len(), 8);
        for p in &r.points {
            assert!(p.em_samples >= 10 && p.frames >= 3, "{p:?}");
            // The EM mean is near the commanded point (the robot tracks it).
            let (c, e) = (p.commanded_mm.unwrap(), p.em_m.unwrap());
            let off = (0..3)
                .map(|k| (c[k] - 1e3 * e[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(off < 1.0, "{off} mm");
        }
        let est = r.estimate.unwrap();
        let v = r.versus_recorded.unwrap();
        println!(
            "{camera}: RMS {:.3} px (DLT {:.3}); vs true: calibration points mean {:.3} max \
             {:.3} px, grid mean {:.3} max {:.3} px",
            est.rms_px,
            est.dlt_rms_px,
            v.calibration_points.mean_px,
            v.calibration_points.max_px,
            v.workspace_grid.mean_px,
            v.workspace_grid.max_px
        );
        assert!(est.rms_px < 1.0);
        assert!(v.calibration_points.mean_px < 1.5 && v.calibration_points.max_px < 2.0);
        assert!(v.workspace_grid.mean_px < 2.5);
        assert_eq!(v.workspace_grid.points, 216);
    }
}

#[test]
fn a_missing_camera_is_an_error_naming_it() {
    let session = Session::open(&sample("target1.mcap")).unwrap();
    let e = session.frames("cam_top").unwrap_err().to_string();
    assert!(
        e.contains("/cam_top/image/compressed") && e.contains("cam_xz"),
        "{e}"
    );
}
