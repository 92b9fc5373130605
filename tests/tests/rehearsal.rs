//! The rehearsal: `ctr-bench serve` plays the simulated bench over the real protocols (stylus
//! and motor node on DDS, the tracker on a pseudo-terminal, the cameras over HTTP) and
//! `ctr-record session --config sample_logs/rehearsal/rehearsal.toml` records it with the
//! controller in the loop, exactly as in a lab; then `ctr-replay bag` and `ctr-analyze report`
//! run on the result, and the reference readers decode it.
//!
//! Both ends are this project's (the bench's devices are fakes of ours, the tracker the tests'
//! fake Aurora): this shows the hardware path holds together, not that it matches a real
//! device. What it checks is the loop: the operator's stylus, through the recorder's
//! controller and the bench's motor node, moves the robot the EM tracker and the cameras see.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ctr_formats::SessionReader;
use ctr_formats::msgs::{JointState, PointStamped, PoseStamped, SessionEvent};
use ctr_robot::{JointLimits, TubeSet};
use ctr_tests::python::assert_readers_decode_all;
use ctr_tests::{binary, run, scratch_dir, stderr};

#[test]
fn a_rehearsal_on_the_served_bench_is_recorded_replayed_and_reported() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("rehearsal");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scenario = root.join("sample_logs/scenarios/target1.toml");
    let config = root.join("sample_logs/rehearsal/rehearsal.toml");
    // The shipped config's tracker link; a stale one from an earlier run is replaced.
    let link = Path::new("/tmp/ctr-bench-aurora");
    if link.exists() {
        let _ = std::fs::remove_file(link);
    }
    let serve = Command::new(binary("ctr-bench"))
        .args(["serve", "--scenario"])
        .arg(&scenario)
        .args(["--exit-at-end", "-q"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let ready = Instant::now();
    while std::fs::symlink_metadata(link).is_err() {
        assert!(
            ready.elapsed() < Duration::from_secs(20),
            "ctr-bench serve did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = dir.join("rehearsal.mcap");
    // 2 s lead + 20.5 s of scenario + a margin.
    let session = Command::new(binary("ctr-record"))
        .args(["session", "--config"])
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .args(["--duration", "25", "-q", "--no-keys", "--force"])
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env_remove("ROS_DOMAIN_ID")
        .output()
        .unwrap();
    let served = serve.wait_with_output().unwrap();
    assert!(session.status.success(), "ctr-record: {}", stderr(&session));
    assert!(served.status.success(), "ctr-bench: {}", stderr(&served));
    let served_err = stderr(&served);
    assert!(served_err.contains("0 refused"), "{served_err}");

    let reader = SessionReader::open(&out).unwrap();
    // The operator's white-button presses marked every phase, in order.
    let events: Vec<String> = reader
        .decoded::<SessionEvent>("/session/event")
        .unwrap()
        .into_iter()
        .map(|e| e.msg.event)
        .filter(|e| !e.starts_with("device_"))
        .collect();
    assert_eq!(
        events,
        [
            "background_start",
            "insertion",
            "calibration_start",
            "calibration_end",
            "navigation_start",
            "manipulation_start",
            "session_end"
        ]
    );
    let stats = reader.recording_stats().unwrap().unwrap();
    for (topic, c) in &stats.per_topic {
        assert_eq!(c.dropped, 0, "{topic}");
    }
    for camera in ["cam_yz", "cam_xz"] {
        let n = stats.per_topic[&format!("/{camera}/image/compressed")].messages;
        // 10 fps for 25 s.
        assert!(n > 200, "{camera}: {n} frames");
    }
    // Every command inside the tube set's limits.
    let limits = JointLimits::new(&TubeSet::builtin("1").unwrap());
    let commands = reader.decoded::<JointState>("/ctr/joint_command").unwrap();
    assert!(commands.len() > 2000, "{}", commands.len());
    for c in &commands {
        limits
            .check(&crate::record_control::q_of(&c.msg.position))
            .unwrap();
    }
    // The loop closes: from navigation on, the EM tip (what the robot did, with 0.1 mm of
    // tracker noise) is at the tip command of the step before it.
    let nav = reader
        .decoded::<SessionEvent>("/session/event")
        .unwrap()
        .into_iter()
        .find(|e| e.msg.event == "navigation_start")
        .unwrap()
        .log_time_nanos;
    let tips = reader.decoded::<PointStamped>("/ctr/tip_command").unwrap();
    let em = reader.decoded::<PoseStamped>("/aurora/tip/pose").unwrap();
    let mut gaps_mm: Vec<f64> = em
        .iter()
        .filter(|e| e.log_time_nanos > nav)
        .filter_map(|e| {
            let k = tips.partition_point(|t| t.log_time_nanos < e.log_time_nanos);
            let t = &tips[k.checked_sub(2)?].msg.point;
            let p = &e.msg.pose.position;
            Some(((p.x - t.x).powi(2) + (p.y - t.y).powi(2) + (p.z - t.z).powi(2)).sqrt() * 1e3)
        })
        .collect();
    gaps_mm.sort_by(f64::total_cmp);
    assert!(gaps_mm.len() > 300, "{}", gaps_mm.len());
    let median = gaps_mm[gaps_mm.len() / 2];
    let p95 = gaps_mm[gaps_mm.len() * 95 / 100];
    eprintln!("EM tip to tip command from navigation on: median {median:.3} mm, p95 {p95:.3} mm");
    assert!(
        median < 0.4 && p95 < 0.8,
        "median {median} mm, p95 {p95} mm"
    );

    assert_readers_decode_all(&out);

    let replays = dir.join("replays");
    let o = run(
        "ctr-replay",
        &[
            "bag",
            out.to_str().unwrap(),
            "--out",
            replays.to_str().unwrap(),
            "--stylus-topic",
            "/phantom/state",
            "--controllers",
            "qp-shape,dls",
            "--render",
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let report = dir.join("report");
    let o = run(
        "ctr-analyze",
        &[
            "report",
            out.to_str().unwrap(),
            replays.join("rehearsal.qp-shape.mcap").to_str().unwrap(),
            replays.join("rehearsal.dls.mcap").to_str().unwrap(),
            "--out",
            report.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let table = std::fs::read_to_string(report.join("runs.csv")).unwrap();
    for phase in ["navigation", "manipulation"] {
        assert!(
            table
                .lines()
                .any(|l| l.contains("target1") && l.contains(phase)),
            "{phase} missing:\n{table}"
        );
    }
    assert!(report.join("index.html").exists());
}
