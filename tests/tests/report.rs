//! End-to-end tests of `ctr-analyze report`: the README's main job on the bundled runs
//! (`sample_logs`: four recorded QP shape sessions and their DLS replays) writes every table,
//! plot and page with one reduction row per target, phase and camera; estimated calibrations
//! work from the sessions' calibration phases; a recorded session alone is reported with a
//! note that the DLS run is missing; an input that is not a run is named with exit status 2;
//! and the bundled replays open in the reference readers.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ctr_tests::{binary, python, scratch_dir};

fn sample_logs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs")
}

fn report(args: &[&str]) -> Output {
    Command::new(binary("ctr-analyze"))
        .arg("report")
        .args(args)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The rows of a CSV file as maps from column name to cell.
fn csv_rows(path: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let body = std::fs::read_to_string(path).unwrap();
    let mut lines = body.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

#[test]
fn the_main_job_reports_the_bundled_runs() {
    let _cpu = ctr_tests::shared_cpu();
    let out = scratch_dir("report-main");
    let o = report(&[
        sample_logs().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains("8 runs, 4 targets"), "{stdout}");
    // The camera each target is measured in: the one its tip moves farthest from the
    // insertion axis in, which the scenarios draw their manipulation circles face on to.
    for (target, camera) in [
        ("target1", "cam_yz"),
        ("target2", "cam_xz"),
        ("target3", "cam_yz"),
        ("target4", "cam_xz"),
    ] {
        assert!(
            stdout.contains(&format!("target {target}: camera {camera}")),
            "{stdout}"
        );
    }

    let rows = csv_rows(&out.join("reduction.csv"));
    assert_eq!(rows.len(), 16, "4 targets x 2 phases x 2 cameras");
    for r in &rows {
        let q: f64 = r["e_qp_px"].parse().unwrap();
        let d: f64 = r["e_dls_px"].parse().unwrap();
        let pct: f64 = r["reduction_pct"].parse().unwrap();
        assert!(q > 0.0 && d > 0.0, "{r:?}");
        assert!(((d - q) / d * 100.0 - pct).abs() < 1e-6, "{r:?}");
    }
    // Target 2 lies off the insertion axis mostly in x: the x-z camera sees DLS drift from the
    // desired shape and QP shape reduce it in both phases.
    for r in rows
        .iter()
        .filter(|r| r["target"] == "target2" && r["chosen"] == "true")
    {
        assert!(r["camera"] == "cam_xz", "{r:?}");
        assert!(r["reduction_pct"].parse::<f64>().unwrap() > 10.0, "{r:?}");
    }
    let timing = csv_rows(&out.join("timing.csv"));
    assert_eq!(timing.len(), 8);
    let frames = csv_rows(&out.join("frames.csv"));
    assert!(
        frames.len() >= 4 * 2 * 90 + 4 * 2 * 60,
        "{} frames",
        frames.len()
    );
    assert!(frames.iter().all(|f| f["status"] == "ok"));

    for f in [
        "reduction.parquet",
        "reduction.md",
        "runs.csv",
        "runs.parquet",
        "frames.parquet",
        "timing.parquet",
        "summary.json",
        "report.md",
        "index.html",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for stem in [
        "fig8_commands_3d",
        "fig9_shapes_target1",
        "fig9_shapes_target2",
        "fig9_shapes_target3",
        "fig9_shapes_target4",
        "pixel_error_target1",
        "pixel_error_target2",
        "pixel_error_target3",
        "pixel_error_target4",
    ] {
        for ext in ["png", "svg"] {
            let f = out.join(format!("{stem}.{ext}"));
            assert!(
                std::fs::metadata(&f).unwrap().len() > 1000,
                "{}",
                f.display()
            );
        }
        assert!(html.contains(&format!("<img src=\"{stem}.png\"")), "{stem}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["reduction"].as_array().unwrap().len(), 16);
    assert_eq!(summary["calibration_mode"], "auto");
}

#[test]
fn estimated_calibrations_and_a_missing_controller_are_reported() {
    let _cpu = ctr_tests::shared_cpu();
    let logs = sample_logs();
    let out = scratch_dir("report-estimated");
    let o = report(&[
        logs.join("target2.mcap").to_str().unwrap(),
        logs.join("target2.dls.mcap").to_str().unwrap(),
        "--calibration",
        "estimated",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let runs = csv_rows(&out.join("runs.csv"));
    assert_eq!(runs.len(), 2 * 2 * 2, "2 runs x 2 cameras x 2 phases");
    for r in &runs {
        assert_eq!(r["calibration"], "estimated from target2.mcap", "{r:?}");
        assert_eq!(r["desired_source"], "target2.dls.mcap", "{r:?}");
    }

    let out = scratch_dir("report-qp-only");
    let o = report(&[
        logs.join("target1.mcap").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains("no dls run"), "{stdout}");
    let rows = csv_rows(&out.join("reduction.csv"));
    assert_eq!(rows.len(), 4);
    assert!(
        rows.iter()
            .all(|r| r["e_dls_px"].is_empty() && r["reduction_pct"].is_empty())
    );
    // Without a replay, the recorded session is measured against its own desired shape.
    let runs = csv_rows(&out.join("runs.csv"));
    assert!(runs.iter().all(|r| r["desired_source"] == "target1.mcap"));
}

#[test]
fn an_input_that_is_not_a_run_is_named() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("report-bad");
    let bad = dir.join("notes.mcap");
    std::fs::write(&bad, "not mcap").unwrap();
    let o = report(&[
        bad.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = text(&o.stderr);
    assert!(stderr.contains("notes.mcap"), "{stderr}");
    assert!(!dir.join("out").exists(), "nothing written");

    let o = report(&[
        dir.join("missing.mcap").to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("missing.mcap"));

    let o = report(&[
        sample_logs().to_str().unwrap(),
        "--camera",
        "target1",
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("TARGET=CAMERA"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn the_bundled_replays_open_in_the_reference_readers() {
    let _cpu = ctr_tests::shared_cpu();
    for f in [
        "target1.dls.mcap",
        "target2.dls.mcap",
        "target3.dls.mcap",
        "target4.dls.mcap",
    ] {
        python::assert_readers_decode_all(&sample_logs().join(f));
    }
}
