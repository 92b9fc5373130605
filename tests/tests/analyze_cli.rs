//! The `ctr-analyze` binary: `segment` on image files and on a session frame (text, JSON,
//! overlay, exit statuses), errors that name the bad file, and `calibrate` on a session.

// The rendered-frame helpers of the analyzer's own integration tests, shared rather than
// copied: a bench camera, the robot's shape, the median background, the true centerline.
#[path = "../../analyze/tests/common/mod.rs"]
mod frames;

use std::path::{Path, PathBuf};
use std::process::Output;

use ctr_analyze::BaseHint;
use ctr_bench::{CameraView, Scene};
use ctr_tests::scratch_dir;
use frames::{background, base_hint, camera, robot, truth};

fn run(args: &[&str]) -> Output {
    ctr_tests::run("ctr-analyze", args, "")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn sample(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sample_logs")
        .join(name)
        .display()
        .to_string()
}

/// A rendered frame (JPEG) and a background (PNG) in `dir`; the true centerline and base.
fn files(dir: &Path, scene_robot: bool) -> (String, String, Vec<[f64; 2]>, [f64; 2]) {
    let cam = camera(CameraView::Yz, 640, 360, 80, 2);
    let b = robot(&[60.0, 45.0, 30.0, 0.6, -0.4, 0.2]);
    let t = truth(&cam, &b);
    let scene = if scene_robot {
        Scene::Robot(b)
    } else {
        Scene::NotInserted
    };
    let img = dir.join("frame.jpg");
    std::fs::write(&img, cam.render_jpeg(&scene, 4).unwrap()).unwrap();
    let bg = dir.join("background.png");
    background(&cam, 5).image().save_png(&bg).unwrap();
    let BaseHint::Pixel { x, y, .. } = base_hint(&cam) else {
        unreachable!()
    };
    (
        img.display().to_string(),
        bg.display().to_string(),
        t,
        [x, y],
    )
}

#[test]
fn segment_prints_a_base_first_centerline_as_json_and_draws_an_overlay() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("analyze_cli_segment_json");
    let (img, bg, t, base) = files(&dir, true);
    let overlay = dir.join("overlay.png");
    let base_arg = format!("{:.3},{:.3}", base[0], base[1]);
    let o = run(&[
        "segment",
        &img,
        "--background",
        &bg,
        "--base",
        &base_arg,
        "--json",
        "--overlay",
        overlay.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "ok");
    let line: Vec<[f64; 2]> = serde_json::from_value(v["centerline"].clone()).unwrap();
    assert!(line.len() > 100);
    assert!(frames::max_distance(&line, &t) <= 1.5);
    assert!((line[0][0] - t[0][0]).hypot(line[0][1] - t[0][1]) < 1.0);
    assert!(v["length_px"].as_f64().unwrap() > 300.0);
    assert!(v["elapsed_ms"].as_f64().is_some() && v["threshold"].as_u64().is_some());
    let png = ctr_analyze::RgbImage::load(&overlay).unwrap();
    assert_eq!((png.width, png.height), (640, 360));
    // Text output: a summary line, then one point per line.
    let o = run(&["segment", &img, "--background", &bg]);
    assert_eq!(o.status.code(), Some(0));
    let out = text(&o.stdout);
    assert!(out.lines().next().unwrap().contains(": ok ("), "{out}");
    assert!(out.lines().count() > 100);
    // Without a background, from the base along its direction: traced by the frame's own
    // contrast, at low confidence (exit 1), the centerline given with its evidence.
    let o = run(&[
        "segment",
        &img,
        "--base",
        &base_arg,
        "--direction",
        "1,0",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "low_confidence");
    assert_eq!(v["traced_by"], "contrast");
    let line: Vec<[f64; 2]> = serde_json::from_value(v["centerline"].clone()).unwrap();
    let evidence: Vec<f64> = serde_json::from_value(v["evidence"].clone()).unwrap();
    assert!(line.len() > 20 && evidence.len() == line.len());
    assert!(v["confidence"].as_f64().unwrap() <= 0.5);
    // Without a background or a base: from where the robot enters, at the left border (the
    // centerline starts where the tube leaves the guide, left of the insertion point).
    let o = run(&["segment", &img, "--json"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "low_confidence");
    assert_eq!(
        (&v["base_choice"], &v["base_border"]),
        (
            &serde_json::json!("widest_entry"),
            &serde_json::json!("left")
        )
    );
    let line: Vec<[f64; 2]> = serde_json::from_value(v["centerline"].clone()).unwrap();
    assert!(
        line.len() > 20 && line[0][0] < base[0],
        "{:?}",
        line.first()
    );
}

#[test]
fn a_frame_without_the_robot_exits_1_with_no_robot() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("analyze_cli_no_robot");
    let (img, bg, _, _) = files(&dir, false);
    let o = run(&["segment", &img, "--background", &bg, "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "no_robot");
    assert_eq!(v["centerline"], serde_json::json!([]));
}

#[test]
fn bad_inputs_exit_2_naming_the_file() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("analyze_cli_bad_inputs");
    let (img, bg, _, _) = files(&dir, true);
    let corrupt = dir.join("corrupt.jpg");
    std::fs::write(&corrupt, b"\xFF\xD8\xFF\xE0 not really a jpeg").unwrap();
    let corrupt = corrupt.display().to_string();
    let o = run(&["segment", &corrupt, "--background", &bg]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.starts_with("ctr-analyze: error:") && err.contains(&corrupt),
        "{err}"
    );
    let o = run(&["segment", &img, "--background", &corrupt]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains(&corrupt));
    let missing = dir.join("missing.png").display().to_string();
    let o = run(&["segment", &missing, "--background", &bg]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains(&missing));
    // No background, a base without its direction: nothing to trace the image alone from.
    let o = run(&["segment", &img, "--base", "100,100"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("--background") && err.contains("--direction"),
        "{err}"
    );
    // A background of another size.
    let small = dir.join("small.png");
    ctr_analyze::RgbImage {
        width: 10,
        height: 10,
        data: vec![0; 300],
    }
    .save_png(&small)
    .unwrap();
    let o = run(&["segment", &img, "--background", small.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("10x10"), "{}", text(&o.stderr));
    // A bad --base.
    let o = run(&["segment", &img, "--background", &bg, "--base", "1;2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("X,Y"));
    // No subcommand.
    assert_eq!(run(&[]).status.code(), Some(2));
}

#[test]
fn segment_takes_a_frame_from_a_session() {
    let _cpu = ctr_tests::shared_cpu();
    let session = sample("target1.mcap");
    let o = run(&[
        "segment",
        "--session",
        &session,
        "--camera",
        "cam_yz",
        "--frame",
        "150",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "ok");
    // Before insertion: no robot.
    let o = run(&[
        "segment",
        "--session",
        &session,
        "--camera",
        "cam_yz",
        "--frame",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stdout).contains("no_robot"));
    let o = run(&[
        "segment",
        "--session",
        &session,
        "--camera",
        "cam_yz",
        "--frame",
        "9999",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("206 frames"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn calibrate_reports_each_camera_against_the_true_calibration() {
    let _cpu = ctr_tests::shared_cpu();
    let session = sample("target1.mcap");
    let o = run(&["calibrate", &session, "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cams = v["cameras"].as_array().unwrap();
    assert_eq!(cams.len(), 2);
    for c in cams {
        assert_eq!(c["estimate"]["projection"].as_array().unwrap().len(), 12);
        assert!(c["estimate"]["reprojection_rms_px"].as_f64().unwrap() < 1.0);
        assert_eq!(c["recorded"]["source"], "true");
        assert!(
            c["versus_recorded"]["calibration_points"]["mean_px"]
                .as_f64()
                .unwrap()
                < 1.5
        );
        assert_eq!(c["points"].as_array().unwrap().len(), 8);
    }
    // Saved, each estimate is the file ctr-record session takes as a camera's calibration.
    let dir = scratch_dir("analyze_calibrate_save");
    let o = run(&["calibrate", &session, "--save", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for c in cams {
        let name = c["camera"].as_str().unwrap();
        let file = std::fs::read_to_string(dir.join(format!("{name}.calibration.toml"))).unwrap();
        let saved = ctr_formats::calibration_file::parse_calibration(&file, name).unwrap();
        let estimate: Vec<f64> = c["estimate"]["projection"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(saved.projection.to_vec(), estimate);
        assert_eq!((saved.width, saved.height), (640, 360));
    }
    let o = run(&["calibrate", &session, "--camera", "cam_yz"]);
    assert_eq!(o.status.code(), Some(0));
    let out = text(&o.stdout);
    assert!(out.contains("cam_yz: 8 calibration dwells") && out.contains("reprojection RMS"));
    assert!(!out.contains("cam_xz"));
    let o = run(&["calibrate", "/nonexistent/session.mcap"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("/nonexistent/session.mcap"));
}
