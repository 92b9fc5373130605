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
            "50000",
            "--workspace-refine-steps",
            "60",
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
        assert!(s["fallback_pct"]["mean"].is_number());
        assert!(s["max_shape_error_mm"]["sem"].is_number());
        assert_eq!(s["paths"].as_u64(), Some(2));
    }
    let r = &summary["qp-shape"]["shape_reduction_pct"];
    assert!(r["mean"].is_number() && r["sem"].is_number());
    // Two paths make no complete block of 100.
    assert_eq!(r["block_paths"].as_u64(), Some(100));
    assert_eq!(r["blocks"].as_array().map(Vec::len), Some(0));
    assert!(r["block_min"].is_null());
    assert_eq!(
        summary["meta"]["workspace"]["samples"].as_u64(),
        Some(50_000)
    );
    assert_eq!(
        summary["meta"]["workspace"]["refine_steps"].as_u64(),
        Some(60)
    );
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
            "50000",
            "--workspace-refine-steps",
            "60",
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

#[test]
fn the_workspace_command_compares_sample_counts() {
    let _cpu = ctr_tests::shared_cpu();
    let out = scratch_dir("workspace_small");
    let o = run(
        "ctr-replay",
        &[
            "workspace",
            "--tube-set",
            "1",
            "--samples",
            "20000,40000",
            "--refine-steps",
            "20",
            "--no-cache",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("20000 ->    40000 tips"),
        "{}",
        stderr(&o)
    );
    for f in [
        "workspace.parquet",
        "workspace.csv",
        "convergence.md",
        "convergence.json",
        "workspace.png",
        "workspace.svg",
    ] {
        let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{f} missing or empty");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("convergence.json")).unwrap())
            .unwrap();
    let ws = json["workspaces"].as_array().unwrap();
    assert_eq!(ws.len(), 2);
    assert_eq!(ws[1]["samples"].as_u64(), Some(40_000));
    let shifts = json["shifts"].as_array().unwrap();
    assert_eq!(shifts.len(), 1);
    // More samples (nested) and a search from more extreme starts: the bounds moved, but by
    // less than the workspace is wide.
    let moved = shifts[0]["max_outer_shift_mm"].as_f64().unwrap();
    assert!((0.0..20.0).contains(&moved), "{moved}");
    assert!(shifts[0]["bins_compared"].as_u64().unwrap() > 100);
    let csv = std::fs::read_to_string(out.join("workspace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "z_lo_mm,z_hi_mm,tips_20000,inner_20000_mm,outer_20000_mm,tips_40000,inner_40000_mm,\
         outer_40000_mm"
    );

    let o = run(
        "ctr-replay",
        &[
            "workspace",
            "--tube-set",
            "1",
            "--samples",
            "40000,20000",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("must increase"), "{}", stderr(&o));
}
