//! End-to-end test of `ctr-replay paths`: a tiny study writes every output, the summary has
//! Table II's keys, and bad arguments are refused with a clear message.

use ctr_tests::{run, scratch_dir, stderr};

#[test]
fn a_small_study_writes_tables_summary_and_figures() {
    let _cpu = ctr_tests::shared_cpu();
    let out = scratch_dir("paths_small");
    let o = run(
        "ctr-replay",
        &[
            "paths",
            "--tube-set",
            "2",
            "--count",
            "2",
            "--seed",
            "7",
            "--workspace-samples",
            "3000",
            "--no-cache",
            "--threads",
            "2",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "waypoints.parquet",
        "waypoints.csv",
        "paths.parquet",
        "paths.csv",
        "summary.json",
        "summary.md",
        "tip_paths.json",
        "fig4_max_errors.png",
        "fig4_max_errors.svg",
        "fig5_backbone_evolution.png",
        "fig6_error_distributions.svg",
    ] {
        let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{f} missing or empty");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in ["dls", "qp-tip", "qp-shape"] {
        let s = &summary[key];
        assert!(s["max_tip_error_mm"]["mean"].is_number(), "{key}");
        assert!(s["max_shape_error_mm"]["std"].is_number());
        assert!(s["time_per_waypoint_ms"]["median"].is_number());
        assert!(s["waypoints"].as_u64().unwrap() > 100);
        assert!(s["fallback_pct"].is_number());
    }
    assert!(summary["qp-shape"]["shape_reduction_pct"]["mean"].is_number());
    // DLS reaches every waypoint to its 0.1 mm tolerance on these paths.
    assert!(summary["dls"]["max_tip_error_mm"]["mean"].as_f64().unwrap() <= 0.1 + 1e-9);
    let csv = std::fs::read_to_string(out.join("paths.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 2 * 3,
        "a header and one row per path and controller"
    );
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("QP Shape") && md.contains("DLS Tip"));
    // Same seed, same paths.
    let again = scratch_dir("paths_small_again");
    let o = run(
        "ctr-replay",
        &[
            "paths",
            "--tube-set",
            "2",
            "--count",
            "2",
            "--seed",
            "7",
            "--workspace-samples",
            "3000",
            "--no-cache",
            "--controllers",
            "dls",
            "--out",
            again.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let a = std::fs::read_to_string(out.join("tip_paths.json")).unwrap();
    let b = std::fs::read_to_string(again.join("tip_paths.json")).unwrap();
    assert_eq!(a, b);
}

#[test]
fn bad_study_arguments_are_refused() {
    let _cpu = ctr_tests::shared_cpu();
    let out = scratch_dir("paths_bad");
    let o = run(
        "ctr-replay",
        &[
            "paths",
            "--tube-set",
            "1",
            "--controllers",
            "pid",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown controller `pid`"),
        "{}",
        stderr(&o)
    );
    let o = run(
        "ctr-replay",
        &[
            "paths",
            "--tube-set",
            "1",
            "--m",
            "4",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("multiple of the 3 tubes"),
        "{}",
        stderr(&o)
    );
    let o = run(
        "ctr-replay",
        &[
            "paths",
            "--tube-set",
            "1",
            "--count",
            "0",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(o.status.code(), Some(2));
}
