//! The report on the bundled target1 runs (the recorded QP shape session and its DLS replay):
//! every measured frame's pixel error agrees with the error of the true robot shape (the
//! `/ctr/backbone` each run recorded at the frame's time, projected through the true
//! calibration) to within the segmentation's accuracy; the recorded run is measured against
//! the replay's desired shape; the camera chosen is the one in the plane of the motion; the
//! tables have a row per target, phase and camera; and an input that is not a run is named.

use std::path::{Path, PathBuf};

use ctr_analyze::metrics::shape_errors;
use ctr_analyze::report::build::build;
use ctr_analyze::report::measure::{path_points_m, project_curve};
use ctr_analyze::report::{CalibrationMode, ReportConfig, make_report};
use ctr_formats::msgs::Path as PathMsg;
use ctr_formats::{SessionReader, Warnings, topics};

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sample_logs")
        .join(name)
}

fn config(inputs: Vec<PathBuf>, out: &Path) -> ReportConfig {
    ReportConfig {
        inputs,
        out_dir: out.to_path_buf(),
        calibration: CalibrationMode::Auto,
        segment: Default::default(),
        session_calibration: Default::default(),
        cameras: Vec::new(),
        include_low_confidence: false,
        strict: false,
    }
}

/// The backbone (m) each run published, by log time.
fn backbones(path: &Path) -> Vec<(u64, Vec<[f64; 3]>)> {
    let reader = SessionReader::open(path).unwrap();
    reader
        .decoded::<PathMsg>(topics::BACKBONE)
        .unwrap()
        .into_iter()
        .map(|m| (m.log_time_nanos, path_points_m(&m.msg)))
        .collect()
}

#[test]
fn pixel_errors_agree_with_the_true_shape_and_the_tables_are_complete() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = vec![sample("target1.mcap"), sample("target1.dls.mcap")];
    let report = make_report(&config(inputs, dir.path()), &|_| {}).unwrap();
    assert_eq!(report.runs.len(), 2);

    let mut compared = 0;
    let mut worst: f64 = 0.0;
    for r in &report.runs {
        // The recorded QP run is measured against the replay's desired shape.
        assert_eq!(
            r.measure.desired_source, "target1.dls.mcap",
            "{}",
            r.run.name
        );
        let truth = backbones(&r.run.path);
        for cam in &r.measure.cameras {
            assert!(cam.calibration.source.starts_with("recorded"));
            assert!(cam.frames.len() >= 90, "{} {}", r.run.name, cam.camera);
            for f in &cam.frames {
                let measured = f.errors.unwrap_or_else(|| {
                    panic!(
                        "{} {} frame {}: {}",
                        r.run.name, cam.camera, f.index, f.status
                    )
                });
                let (t, backbone) = truth
                    .iter()
                    .rev()
                    .find(|(t, _)| *t <= f.log_time_nanos)
                    .unwrap();
                assert_eq!(*t, f.log_time_nanos, "a backbone at every frame");
                let projected = project_curve(&cam.calibration.projection, backbone);
                let true_error = shape_errors(&projected, &f.desired_px).unwrap();
                let d = (measured.max_px - true_error.max_px).abs();
                worst = worst.max(d);
                compared += 1;
            }
        }
    }
    assert!(compared >= 360, "{compared} frames compared");
    eprintln!("{compared} frames: worst difference from the true shape's error {worst:.2} px");
    // Segmentation is within ~1.1 px along the tube and ~2.3 px at the tip on these q60 JPEGs.
    assert!(
        worst < 2.5,
        "worst difference from the true shape's error: {worst} px"
    );

    let b = &report.content;
    assert_eq!(b.cameras_chosen.len(), 1);
    // Target 1 lies towards -y (9 mm) more than +x (7 mm): the y-z camera shows more motion.
    assert_eq!(b.cameras_chosen[0].camera, "cam_yz");
    assert_eq!(b.cameras_chosen[0].chosen_by, "lateral motion");
    assert_eq!(b.reduction.len(), 4, "2 phases x 2 cameras");
    // --camera overrides the choice; one that matches nothing is a note.
    let mut notes = Warnings::new();
    let given = [
        ("target1".to_owned(), "cam_xz".to_owned()),
        ("target9".to_owned(), "cam_xz".to_owned()),
    ];
    let b2 = build(&report.runs, &given, &mut notes);
    assert_eq!(b2.cameras_chosen[0].camera, "cam_xz");
    assert_eq!(b2.cameras_chosen[0].chosen_by, "--camera");
    assert!(
        b2.reduction
            .iter()
            .all(|r| r.chosen == (r.camera == "cam_xz"))
    );
    assert!(
        notes
            .lines()
            .iter()
            .any(|n| n == "--camera target9=cam_xz: no run has target target9"),
        "{notes:?}"
    );
    let mut notes = Warnings::new();
    let b3 = build(
        &report.runs,
        &[("target1".into(), "cam_top".into())],
        &mut notes,
    );
    assert_eq!(b3.cameras_chosen[0].camera, "cam_yz");
    assert!(
        notes
            .lines()
            .iter()
            .any(|n| n.contains("no camera cam_top")),
        "{notes:?}"
    );
    for row in &b.reduction {
        let (q, d) = (row.e_qp_px.unwrap(), row.e_dls_px.unwrap());
        let r = row.reduction_pct.unwrap();
        assert!(((d - q) / d * 100.0 - r).abs() < 1e-9);
        assert!(row.frames_qp > 40 && row.frames_dls > 40, "{row:?}");
        assert!(row.hausdorff_qp_px.unwrap() >= q - 1e-9);
    }
    assert_eq!(b.timing.len(), 2);
    for t in &b.timing {
        assert_eq!(t.waypoints, 950, "{t:?}");
        assert!(t.mean_solve_ms.unwrap() > 0.0);
    }

    for f in [
        "reduction.csv",
        "reduction.parquet",
        "reduction.md",
        "runs.csv",
        "frames.csv",
        "timing.csv",
        "summary.json",
        "report.md",
        "index.html",
        "fig8_commands_3d.png",
        "fig9_shapes_target1.svg",
        "pixel_error_target1.png",
    ] {
        let meta = std::fs::metadata(dir.path().join(f)).unwrap_or_else(|_| panic!("{f}"));
        assert!(meta.len() > 100, "{f} is {} bytes", meta.len());
    }
    let csv = std::fs::read_to_string(dir.path().join("reduction.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("target,phase,camera,chosen,e_qp_px,e_dls_px,reduction_pct"));
    assert_eq!(csv.lines().count(), 5);
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    for img in [
        "fig8_commands_3d.png",
        "fig9_shapes_target1.png",
        "pixel_error_target1.png",
    ] {
        assert!(html.contains(&format!("src=\"{img}\"")), "{img}");
    }
    // Every table scrolls in its own box rather than widening the page.
    assert!(html.contains(".table-scroll { overflow-x: auto;"));
    assert_eq!(
        html.matches("<table>").count(),
        html.matches("<div class=\"table-scroll\"><table>").count()
    );
    assert!(html.matches("<table>").count() >= 3);
    // What was measured, on the images: a strip per target, camera and run, shown in the page;
    // each frame reduced to 320 px wide (640 / 2) and 7 frames at most (6 instants and the
    // frame with the largest error), 4 px apart.
    for cam in ["cam_xz", "cam_yz"] {
        for controller in ["qp-shape", "dls"] {
            let stem = format!("frames_target1_{cam}_{controller}");
            assert!(html.contains(&format!("src=\"{stem}.png\"")), "{stem}");
            let img = ctr_analyze::RgbImage::load(&dir.path().join(format!("{stem}.png"))).unwrap();
            assert_eq!(img.height, 180, "{stem}");
            let tiles = (img.width + 4) / 324;
            assert!(
                (6..=7).contains(&tiles) && (img.width + 4) % 324 == 0,
                "{stem}: {}",
                img.width
            );
        }
    }
    assert!(html.contains("largest error"));
}

#[test]
fn an_input_that_is_not_a_run_is_named_and_a_folder_skips_it() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"not an mcap file").unwrap();
    let err = make_report(
        &config(vec![junk.clone()], &dir.path().join("out")),
        &|_| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("junk.mcap"), "{err}");
    // In a folder it is skipped with a note, and with nothing else there is no run at all.
    let err = make_report(
        &config(vec![dir.path().to_path_buf()], &dir.path().join("out")),
        &|_| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("no runs"), "{err}");
}
