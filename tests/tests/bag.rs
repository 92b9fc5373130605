//! End-to-end tests of `ctr-replay bag`: a short session recorded by `ctr-record sim` is
//! replayed through qp-shape and dls with `--render` (outputs, summary keys per controller and
//! phase, one table row per controller and waypoint, the replay files open in the reference
//! readers, the input is not touched); a truncated copy replays what is readable with a
//! warning; a bag without tip commands and a bag without a tube set give clear errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use ctr_formats::{SessionReader, SessionWriter, WriteSettings, topics};
use ctr_tests::{binary, python, scratch_dir};
use serde_json::Value;

/// target1 with a short background, calibration and navigation: navigation starts at 4.1 s,
/// manipulation at 6.1 s, the session ends at 10.1 s (600 waypoints at 100 Hz), so that the
/// first half of the file reaches into navigation.
fn short_scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs/scenarios/target1.toml"),
    )
    .unwrap();
    let text = text
        .replace("background_s = 1.0", "background_s = 0.5")
        .replace("homing_s = 1.0", "homing_s = 0.5")
        .replace("dwell_s = 0.5", "dwell_s = 0.1")
        .replace("travel_s = 0.5", "travel_s = 0.2")
        .replace("navigation_s = 4.0", "navigation_s = 1.5")
        .replace("manipulation_s = 5.0", "manipulation_s = 4.0")
        .replace("lead_in_s = 1.0", "lead_in_s = 0.5");
    let path = dir.join("short.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The recorded session, made once per test process.
fn session() -> &'static Path {
    static SESSION: OnceLock<PathBuf> = OnceLock::new();
    SESSION.get_or_init(|| {
        let dir = scratch_dir("bag_session");
        let out = dir.join("short.mcap");
        let o = Command::new(binary("ctr-record"))
            .args(["sim", "--quiet", "--force", "--scenario"])
            .arg(short_scenario(&dir))
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    })
}

fn replay(input: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(binary("ctr-replay"))
        .arg("bag")
        .arg(input)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn keys(v: &Value) -> Vec<String> {
    let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    k.sort_unstable();
    k
}

#[test]
fn a_session_replays_through_qp_shape_and_dls_with_rendered_frames() {
    let _cpu = ctr_tests::shared_cpu();
    let input = session();
    let before = std::fs::read(input).unwrap();
    let out = scratch_dir("bag_render");
    let o = replay(input, &out, &["--render"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("waypoints/s") && err.contains("frames/s"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(input).unwrap(),
        before,
        "the input is never written"
    );

    for name in [
        "short.qp-shape.mcap",
        "short.dls.mcap",
        "steps.parquet",
        "steps.csv",
        "summary.json",
    ] {
        assert!(out.join(name).is_file(), "{name}");
    }
    let s = summary(&out);
    let waypoints = s["qp-shape"]["waypoints"].as_u64().unwrap();
    assert!((595..=605).contains(&waypoints), "{waypoints}");
    let phase_keys = [
        "failed_steps",
        "fallback_pct",
        "shape_error_mm",
        "shape_reduction_pct",
        "time_per_waypoint_ms",
        "tip_error_mm",
        "waypoints",
    ];
    for key in ["qp-shape", "dls"] {
        let c = &s[key];
        assert_eq!(c["waypoints"], waypoints, "{key}");
        let mut want: Vec<String> = phase_keys.iter().map(|k| (*k).to_owned()).collect();
        want.extend(["frames_per_s", "phases", "waypoints_per_s"].map(String::from));
        want.sort_unstable();
        assert_eq!(keys(c), want, "{key}");
        for phase in ["navigation", "manipulation"] {
            let p = &c["phases"][phase];
            assert_eq!(keys(p), phase_keys, "{key} {phase}");
            assert!(p["waypoints"].as_u64().unwrap() > 100, "{key} {phase}");
            assert_eq!(keys(&p["tip_error_mm"]), ["max", "mean"]);
            assert_eq!(keys(&p["shape_error_mm"]), ["max", "mean"]);
            assert_eq!(keys(&p["time_per_waypoint_ms"]), ["mean", "median"]);
            assert!(
                p["tip_error_mm"]["max"].as_f64().unwrap() < 3.0,
                "{key} {phase}"
            );
        }
        assert!(c["waypoints_per_s"].as_f64().unwrap() > 100.0);
        assert!(c["frames_per_s"].as_f64().unwrap() > 0.0);
    }
    assert!(s["qp-shape"]["phases"]["navigation"]["shape_reduction_pct"].is_number());
    assert_eq!(s["meta"]["input_controller"], "qp-shape");
    let csv = std::fs::read_to_string(out.join("steps.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, 1 + 2 * waypoints);

    let recorded = SessionReader::open(input).unwrap();
    let replayed_path = out.join("short.qp-shape.mcap");
    let replayed = SessionReader::open(&replayed_path).unwrap();
    let count = |r: &SessionReader, t: &str| r.info().channel(t).map_or(0, |c| c.message_count);
    for t in [
        topics::TIP_COMMAND,
        topics::JOINT_COMMAND,
        topics::CONTROLLER_STEP,
    ] {
        assert_eq!(count(&replayed, t), waypoints, "{t}");
    }
    for t in [
        topics::SESSION_EVENT,
        topics::TF_STATIC,
        "/cam_yz/calibration",
    ] {
        assert_eq!(count(&replayed, t), count(&recorded, t), "{t} is copied");
    }
    for camera in topics::CAMERAS {
        let t = topics::camera_image_topic(camera);
        let (r, all) = (count(&replayed, &t), count(&recorded, &t));
        // The frames from navigation on, and those of the background phase.
        assert!(r > 30 && r < all, "{t}: {r} of {all}");
    }
    assert!(count(&replayed, topics::BACKBONE) > 30);
    assert!(count(&replayed, topics::DESIRED_SHAPE) > 5);
    let meta = replayed.metadata("replay").unwrap();
    assert_eq!(meta["controller"], "qp-shape");
    assert_eq!(meta["desired"], "smoothed");
    assert_eq!(meta["bandwidth_mm"], "5");
    assert!(meta["input_file"].ends_with("short.mcap"));
    assert!(replayed.metadata("calibration").is_some());
    assert_eq!(
        replayed.session_metadata().unwrap().unwrap().controller,
        "qp-shape"
    );
    let dls = SessionReader::open(&out.join("short.dls.mcap")).unwrap();
    assert_eq!(dls.session_metadata().unwrap().unwrap().controller, "dls");

    python::assert_readers_decode_all(&replayed_path);
}

#[test]
fn a_truncated_session_replays_what_is_readable_with_a_warning() {
    let _cpu = ctr_tests::shared_cpu();
    let input = session();
    let dir = scratch_dir("bag_truncated");
    let full = std::fs::read(input).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &full[..full.len() / 2]).unwrap();
    let out = dir.join("out");
    let o = replay(&cut, &out, &["--controllers", "dls"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("warning") && err.contains("truncated"),
        "{err}"
    );
    assert!(err.contains("complete records up to byte"), "{err}");
    let s = summary(&out);
    let n = s["dls"]["waypoints"].as_u64().unwrap();
    assert!(n > 0 && n < 595, "{n} of about 600 waypoints");
    assert!(s["meta"]["truncated"]["bytes_readable"].as_u64().unwrap() < full.len() as u64);
}

/// `input` rewritten without the topics `drop`, and without metadata if `metadata` is false.
fn rewrite(input: &Path, output: &Path, drop: &[&str], metadata: bool) {
    let r = SessionReader::open(input).unwrap();
    let mut w = SessionWriter::create(output, &WriteSettings::default()).unwrap();
    if metadata {
        for (name, entries) in &r.info().metadata {
            w.write_metadata(name, entries).unwrap();
        }
    }
    for m in r.raw_messages(&[]).unwrap() {
        if drop.contains(&m.topic.as_str()) {
            continue;
        }
        let ch = w.add_channel_for_type(&m.topic, &m.type_name).unwrap();
        w.write_encoded(ch, m.log_time_nanos, m.publish_time_nanos, &m.data)
            .unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn bags_without_tip_commands_or_tube_set_give_clear_errors() {
    let _cpu = ctr_tests::shared_cpu();
    let input = session();
    let dir = scratch_dir("bag_errors");
    let images = topics::CAMERAS.map(topics::camera_image_topic);
    let mut drop: Vec<&str> = images.iter().map(String::as_str).collect();
    drop.push(topics::TIP_COMMAND);
    let no_tips = dir.join("no_tips.mcap");
    rewrite(input, &no_tips, &drop, true);
    let o = replay(&no_tips, &dir.join("out1"), &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("no tip commands") && err.contains("/ctr/tip_command"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // The commands can be made from the stylus instead (the session's scales and scenario).
    let o = replay(
        &no_tips,
        &dir.join("out2"),
        &["--controllers", "dls", "--stylus-topic", "/phantom/state"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        summary(&dir.join("out2"))["dls"]["waypoints"]
            .as_u64()
            .unwrap()
            > 395
    );

    let no_meta = dir.join("no_tube_set.mcap");
    rewrite(input, &no_meta, &drop[..2], false);
    let o = replay(&no_meta, &dir.join("out3"), &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("no tube set") && err.contains("--tube-set"),
        "{err}"
    );
    let o = replay(
        &no_meta,
        &dir.join("out4"),
        &["--controllers", "dls", "--tube-set", "1"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&dir.join("out4"));
    assert_eq!(s["meta"]["tube_set_source"], "--tube-set");
    assert_eq!(s["meta"]["controller_settings_source"], "paper");
}
