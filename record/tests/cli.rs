//! The `ctr-record` binary: its subcommands, and bad input named in the error before anything
//! is written (a wrong scenario field, an unwritable output, a file that is not MCAP).
#![allow(clippy::unwrap_used)]

use std::process::Command;

fn ctr_record(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_ctr-record"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn scenario(name: &str) -> String {
    format!(
        "{}/../sample_logs/scenarios/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn help_lists_the_subcommands() {
    let (code, out, _) = ctr_record(&["--help"]);
    assert_eq!(code, 0);
    for sub in ["sim", "info", "recover"] {
        assert!(out.contains(sub), "{out}");
    }
}

#[test]
fn a_wrong_scenario_field_is_named_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(scenario("target1.toml")).unwrap();
    std::fs::write(&bad, format!("{text}\n[operator_typo]\nx = 1\n")).unwrap();
    let out = dir.path().join("out.mcap");
    let (code, _, err) = ctr_record(&[
        "sim",
        "--scenario",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("operator_typo"), "{err}");
    assert!(err.contains("bad.toml"), "{err}");
    assert!(!out.exists());
}

#[test]
fn a_wrong_tube_set_field_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let tubes = dir.path().join("tubes.toml");
    std::fs::write(
        &tubes,
        "name = \"x\"\n[[tube]]\nkappa_per_mm = 0.01\nstraight_length_mm = 100.0\ncurved_length_mm = 50.0\ninner_diameter_mm = 0.5\nouter_diameter_mm = -1.0\nyoungs_modulus_gpa = 50.0\n",
    )
    .unwrap();
    let out = dir.path().join("out.mcap");
    let (code, _, err) = ctr_record(&[
        "sim",
        "--scenario",
        &scenario("target1.toml"),
        "--tube-set",
        tubes.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("tubes.toml"), "{err}");
    assert!(err.contains("outer_diameter_mm"), "{err}");
    assert!(!out.exists());
}

#[test]
fn an_unwritable_output_fails_before_the_bench_starts() {
    let (code, _, err) = ctr_record(&[
        "sim",
        "--scenario",
        &scenario("target1.toml"),
        "--out",
        "/nonexistent-dir/sub/out.mcap",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("/nonexistent-dir/sub/out.mcap"), "{err}");
    assert!(
        !err.contains("session "),
        "the bench must not have started: {err}"
    );
}

#[test]
fn info_on_a_file_that_is_not_mcap_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("notes.mcap");
    std::fs::write(&f, "this is not an MCAP file").unwrap();
    let (code, _, err) = ctr_record(&["info", f.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("notes.mcap"), "{err}");
}

#[test]
fn an_existing_output_is_not_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("keep.mcap");
    std::fs::write(&out, "precious").unwrap();
    let (code, _, err) = ctr_record(&[
        "sim",
        "--scenario",
        &scenario("target1.toml"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious");
}
