//! End-to-end tests of `ctr-replay fk`: output schema, values, per-row errors, exit codes.

use ctr_tests::{run, scratch_dir, stderr, stdout};
use serde_json::Value;

fn json_lines(text: &str) -> Vec<Value> {
    text.lines()
        .map(|l| serde_json::from_str(l).expect("every line is JSON"))
        .collect()
}

#[test]
fn planar_configuration_gives_the_reference_tip() {
    let _cpu = ctr_tests::shared_cpu();
    let o = run(
        "ctr-replay",
        &["fk", "--tube-set", "1"],
        "l1,l2,l3,a1,a2,a3\n45,35,25,0,0,0\n",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json_lines(&stdout(&o));
    assert_eq!(v.len(), 1);
    let r = &v[0];
    let tip: Vec<f64> = r["tip"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        tip[0].abs() < 1e-9 && (tip[1] + 4.23679).abs() < 1e-5 && (tip[2] - 44.67235).abs() < 1e-5
    );
    assert_eq!(r["q"].as_array().unwrap().len(), 6);
    assert_eq!(r["tube_ends"].as_array().unwrap().len(), 3);
    assert_eq!(r["tube_ends"][0], r["tip"]);
    let backbone = r["backbone"].as_array().unwrap();
    assert_eq!(backbone.len(), 21);
    assert_eq!(backbone[0], serde_json::json!([0.0, 0.0, 0.0, 0.0]));
    assert_eq!(backbone[20][0].as_f64(), Some(45.0));
    assert_eq!(
        &backbone[20].as_array().unwrap()[1..],
        r["tip"].as_array().unwrap().as_slice()
    );
    let jac = r["jacobian"].as_array().unwrap();
    assert_eq!(jac.len(), 3);
    assert!(jac.iter().all(|row| row.as_array().unwrap().len() == 6));
    assert_eq!(r["torsion_base"].as_array().unwrap().len(), 3);
    assert_eq!(r["converged"], true);
}

#[test]
fn bad_rows_are_reported_and_the_rest_go_on() {
    let _cpu = ctr_tests::shared_cpu();
    let csv = "l1,l2,l3,a1,a2,a3\n60.3,45.2,30.7,0.9,-1.7,2.3\n200,1,0,0,0,0\n1,2,three,0,0,0\n70,60,35,1,2,3\n";
    let o = run(
        "ctr-replay",
        &["fk", "--tube-set", "2", "--samples", "4"],
        csv,
    );
    assert_eq!(o.status.code(), Some(1), "some rows failed");
    let v = json_lines(&stdout(&o));
    assert_eq!(v.len(), 4);
    assert_eq!(v[0]["converged"], true);
    assert_eq!(v[0]["backbone"].as_array().unwrap().len(), 4);
    assert_eq!(v[1]["row"], 2);
    assert!(
        v[1]["error"]
            .as_str()
            .unwrap()
            .contains("l1 = 200 mm is outside [0, L1 = 145] mm")
    );
    assert_eq!(v[2]["row"], 3);
    assert!(v[2]["error"].as_str().unwrap().contains("l3 = `three`"));
    assert_eq!(v[3]["converged"], true);
    assert!(stderr(&o).contains("2 of 4 rows failed"));
}

#[test]
fn joints_from_a_file_and_a_tube_set_file() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("fk_files");
    let joints = dir.join("q.csv");
    std::fs::write(&joints, "a1,a2,a3,l1,l2,l3\n0,0,0,45,35,25\n").unwrap();
    let set = dir.join("set.toml");
    let builtin = ctr_robot_toml();
    std::fs::write(&set, builtin).unwrap();
    let o = run(
        "ctr-replay",
        &[
            "fk",
            "--tube-set",
            set.to_str().unwrap(),
            "--joints",
            joints.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json_lines(&stdout(&o));
    assert!((v[0]["tip"][1].as_f64().unwrap() + 4.23679).abs() < 1e-5);
}

fn ctr_robot_toml() -> &'static str {
    include_str!("../../robot/tube_sets/set1.toml")
}

#[test]
fn unreadable_inputs_are_clear_errors() {
    let _cpu = ctr_tests::shared_cpu();
    let o = run(
        "ctr-replay",
        &["fk", "--tube-set", "1", "--joints", "/no/such/file.csv"],
        "",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/no/such/file.csv"), "{}", stderr(&o));

    let o = run("ctr-replay", &["fk", "--tube-set", "/no/such/set.toml"], "");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/no/such/set.toml"));

    let dir = scratch_dir("fk_bad_set");
    let set = dir.join("bad.toml");
    std::fs::write(
        &set,
        ctr_robot_toml().replacen("outer_diameter_mm = 0.880", "outer_diameter_mm = 0.6", 1),
    )
    .unwrap();
    let o = run(
        "ctr-replay",
        &["fk", "--tube-set", set.to_str().unwrap()],
        "l1,l2,l3,a1,a2,a3\n",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("tube[1].outer_diameter_mm"),
        "{}",
        stderr(&o)
    );

    let o = run(
        "ctr-replay",
        &["fk", "--tube-set", "1"],
        "l1,l2,l3,a1,a2\n45,35,25,0,0\n",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("<stdin>, line 1: missing column(s) a3"),
        "{}",
        stderr(&o)
    );

    let o = run(
        "ctr-replay",
        &["fk", "--tube-set", "1", "--samples", "1"],
        "l1,l2,l3,a1,a2,a3\n",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--samples 1"));
}

#[test]
fn binaries_answer_help_and_version() {
    let _cpu = ctr_tests::shared_cpu();
    for name in ["ctr-record", "ctr-replay", "ctr-analyze"] {
        let o = run(name, &["--help"], "");
        assert!(o.status.success(), "{name} --help");
        assert!(stdout(&o).contains("Usage"));
        let o = run(name, &["--version"], "");
        assert!(stdout(&o).contains(env!("CARGO_PKG_VERSION")));
    }
    let o = run("ctr-replay", &["--help"], "");
    assert!(stdout(&o).contains("fk"));
}
