//! Scenario files: defaults, the bundled scenarios, and errors that name the field.

use std::path::PathBuf;

use ctr_bench::{BenchError, CameraView, Scenario};

fn scenarios_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../sample_logs/scenarios")
}

/// The field and reason of a `BadScenario` error.
fn error_of(text: &str) -> (String, String) {
    match Scenario::from_toml_str(text, "test.toml") {
        Err(BenchError::BadScenario {
            origin,
            field,
            reason,
        }) => {
            assert_eq!(origin, "test.toml");
            (field, reason)
        }
        other => panic!("expected BadScenario for {text:?}, got {other:?}"),
    }
}

#[test]
fn an_empty_file_is_the_default_scenario() {
    let s = Scenario::from_toml_str("", "empty").unwrap();
    assert_eq!(s, Scenario::default());
    assert_eq!(s.q_init, vec![45.0, 35.0, 25.0, 0.0, 0.0, 0.0]);
    assert_eq!(s.controller.rate_hz, 100.0);
    assert_eq!((s.stylus.scale_xy, s.stylus.scale_z), (0.2, 1.0));
    assert_eq!(s.em.rate_hz, 40.0);
    assert_eq!(s.cameras.len(), 2);
    assert_eq!(s.cameras[0].name(), "cam_yz");
    assert_eq!(s.cameras[1].name(), "cam_xz");
    assert_eq!(s.cameras[1].view, CameraView::Xz);
    assert_eq!((s.cameras[0].width, s.cameras[0].height), (1920, 1080));
    assert_eq!((s.cameras[0].fps, s.cameras[0].jpeg_quality), (30.0, 85));
}

#[test]
fn a_partial_table_keeps_the_other_defaults() {
    let s = Scenario::from_toml_str("[operator]\ncircle_radius_mm = 4.5\n", "x").unwrap();
    assert_eq!(s.operator.circle_radius_mm, 4.5);
    assert_eq!(s.operator.navigation_s, 5.0);
    let s = Scenario::from_toml_str("[[cameras]]\nview = \"xz\"\nfps = 15\n", "x").unwrap();
    assert_eq!(s.cameras.len(), 1);
    assert_eq!(
        (s.cameras[0].name(), s.cameras[0].fps),
        ("cam_xz".to_string(), 15.0)
    );
}

#[test]
fn the_bundled_scenarios_parse() {
    // Targets 1 and 2 straight in at 640x360 and 10 fps; 3 and 4 on a curved approach around
    // an obstacle, with smaller and fewer frames (sample_logs/ stays under 30 MB).
    for (name, tube_set, size, curved) in [
        ("target1", "1", (640, 360, 10.0), false),
        ("target2", "1", (640, 360, 10.0), false),
        ("target3", "1", (320, 180, 5.0), true),
        ("target4", "2", (320, 180, 5.0), true),
    ] {
        let path = scenarios_dir().join(format!("{name}.toml"));
        let s = Scenario::load(&path).unwrap();
        assert_eq!(s.name, name);
        assert_eq!(s.tube_set, tube_set);
        assert_eq!(s.cameras.len(), 2);
        for c in &s.cameras {
            assert_eq!((c.width, c.height, c.fps), size);
        }
        assert_eq!(!s.operator.via_mm.is_empty(), curved, "{name}");
        assert_eq!(!s.obstacles.is_empty(), curved, "{name}");
        s.load_tube_set(name).unwrap();
    }
    let t1 = Scenario::load(scenarios_dir().join("target1.toml")).unwrap();
    let t2 = Scenario::load(scenarios_dir().join("target2.toml")).unwrap();
    assert_ne!(t1.target_mm, t2.target_mm);
}

#[test]
fn unknown_keys_are_named_with_their_path() {
    let (field, reason) = error_of("[[cameras]]\nfps = 10\n[[cameras]]\nfsp = 10\n");
    assert_eq!(field, "cameras[2].fsp");
    assert!(reason.contains("fsp"), "{reason}");
    let (field, _) = error_of("[operator]\ncircle_radius = 3.0\n");
    assert_eq!(field, "operator.circle_radius");
    let (field, _) = error_of("colour = 3\n");
    assert_eq!(field, "colour");
}

#[test]
fn mistyped_values_are_named() {
    let (field, reason) = error_of("[operator]\ncircle_radius_mm = \"big\"\n");
    assert_eq!(field, "operator.circle_radius_mm");
    assert!(
        reason.contains("float") || reason.contains("invalid type"),
        "{reason}"
    );
    let (field, _) = error_of("[[cameras]]\nwidth = -5\n");
    assert_eq!(field, "cameras[1].width");
    let (field, _) = error_of("[[cameras]]\nview = \"top\"\n");
    assert_eq!(field, "cameras[1].view");
}

#[test]
fn bad_values_are_named() {
    let cases = [
        (
            "[operator]\ncircle_radius_mm = -1.0\n",
            "operator.circle_radius_mm",
        ),
        (
            "[[cameras]]\nfps = 10\n[[cameras]]\nfps = 0\n",
            "cameras[2].fps",
        ),
        ("[[cameras]]\njpeg_quality = 0\n", "cameras[1].jpeg_quality"),
        ("[[cameras]]\nwidth = 8\n", "cameras[1].width"),
        ("[[cameras]]\nname = \"a b\"\n", "cameras[1].name"),
        ("[[cameras]]\n[[cameras]]\n", "cameras[2].name"),
        ("[calibration]\npoints = 5\n", "calibration.points"),
        ("[controller]\nrate_hz = 300.0\n", "controller.rate_hz"),
        ("[em]\nrate_hz = 0.0\n", "em.rate_hz"),
        ("[stylus]\nscale_xy = 0.0\n", "stylus.scale_xy"),
        ("[operator]\nlead_in_s = 7.0\n", "operator.lead_in_s"),
        (
            "[operator]\ntremor_frequency_hz = nan\n",
            "operator.tremor_frequency_hz",
        ),
        ("background_s = -1.0\n", "background_s"),
        ("q_init = [45.0, 35.0, 25.0]\n", "q_init"),
        ("target_mm = [1.0, inf, 2.0]\n", "target_mm"),
    ];
    for (text, expected) in cases {
        let (field, reason) = error_of(text);
        assert_eq!(field, expected, "{text:?}: {reason}");
        assert!(!reason.is_empty());
    }
    let message = Scenario::from_toml_str("[[cameras]]\nfps = -2\n", "a/b.toml")
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("a/b.toml") && message.contains("cameras[1].fps"),
        "{message}"
    );
}

#[test]
fn syntax_errors_and_missing_files() {
    let (field, _) = error_of("name = \n");
    assert_eq!(field, "file");
    let err = Scenario::load("/nonexistent/scenario.toml").unwrap_err();
    assert!(matches!(err, BenchError::Io { .. }));
    assert!(err.to_string().contains("/nonexistent/scenario.toml"));
    let s = Scenario {
        tube_set: "no-such-tube-set.toml".into(),
        ..Scenario::default()
    };
    match s.load_tube_set("x.toml") {
        Err(BenchError::BadScenario { field, .. }) => assert_eq!(field, "tube_set"),
        other => panic!("{other:?}"),
    }
}
