//! A recorded session (`sample_logs/target1.mcap`, 640x360 JPEG at quality 60): every frame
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
    let session = Session::open(&sample("target1.mcap")).unwrap();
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
        assert_eq!(seg.background_frames, 10);
        let (mut worst, mut worst_body, mut worst_tip, mut over) = (0.0f64, 0.0f64, 0.0f64, 0);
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
            worst_tip = worst_tip.max((tip[0] - t[0]).hypot(tip[1] - t[1]));
            over += usize::from(max > 1.5);
        }
        let n = seg.frames.len();
        println!(
            "{camera}: {n} frames, worst {worst:.2} px ({over} frames over 1.5 px), without the \
             last 16 px {worst_body:.2} px, tip {worst_tip:.2} px"
        );
        assert!(worst_body <= 1.5, "{camera}: {worst_body:.2} px");
        assert!(
            worst <= 3.0 && worst_tip <= 3.0,
            "{camera}: {worst:.2} {worst_tip:.2}"
        );
        assert!(over * 20 <= n, "{camera}: {over} of {n} frames over 1.5 px");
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
