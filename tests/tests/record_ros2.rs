//! `ctr-record session` with ROS 2 sources, against an independent peer: Cyclone DDS (PyPI
//! `cyclonedds`, written by other people; `tests/py/ros2_peer.py`) publishing the Touch
//! driver's `OmniState` at 1 kHz and a motor node's `JointState` at 100 Hz on loopback, with
//! no multicast (`ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` on our side, unicast peers on its).
//! The NDI tracker beside it is the fake Aurora of `record/tests/ndi_fake.rs` (written from the
//! protocol's documentation) on a pseudo-terminal. The recorded file then goes through the
//! reference readers, `ctr-replay bag` and `ctr-analyze report`.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::Ordering;

use ctr_formats::SessionReader;
use ctr_formats::msgs::{
    EmSample, Header, JointState, OmniState, Point, Pose, Quaternion, Time, Vector3,
};
use ctr_tests::python::{
    assert_readers_decode_all, reference_python, run_json_script, script_command,
};
use ctr_tests::{binary, finish, interrupt, run, scratch_dir, start_session, stderr};
use serde_json::Value;

use crate::ndi_fake::{FakeAurora, serve_on_pty};

/// A DDS domain of this test process's own, so that two test runs at once do not meet.
fn domain(offset: u32) -> u32 {
    100 + (std::process::id() + offset) % 120
}

/// `OmniState` number `i` as the peer sends it (`omni_state` in `ros2_peer.py`), but the stamp.
fn omni_state(i: u32, stamp: Time) -> OmniState {
    OmniState {
        header: Header {
            stamp,
            frame_id: "stylus".into(),
        },
        locked: i % 7 == 0,
        close_gripper: i % 2 == 1,
        pose: Pose {
            position: Point {
                x: 1e-6 * f64::from(i % 1000),
                y: -2e-6 * f64::from(i % 500),
                z: 0.05,
            },
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            },
        },
        current: Vector3 {
            x: f64::from(i),
            y: 0.25,
            z: -0.5,
        },
        velocity: Vector3 {
            x: 0.001,
            y: 0.002,
            z: 0.003,
        },
    }
}

/// `JointState` number `i` as the peer sends it (`joint_state` in `ros2_peer.py`).
fn joint_state(i: u32, stamp: Time) -> JointState {
    JointState {
        header: Header {
            stamp,
            frame_id: String::new(),
        },
        name: ["l1", "l2", "l3", "a1", "a2", "a3"]
            .map(String::from)
            .to_vec(),
        position: vec![0.045, 0.035, 0.025, 0.001 * f64::from(i), 0.2, 0.3],
        velocity: vec![],
        effort: vec![],
    }
}

fn nanos(t: &Time) -> u64 {
    u64::try_from(t.sec).unwrap() * 1_000_000_000 + u64::from(t.nanosec)
}

fn lab(domain: u32, port: Option<&Path>) -> String {
    let ndi = port.map_or(String::new(), |p| {
        format!(
            "[[source]]\nkind = \"ndi\"\nname = \"aurora\"\nport = \"{}\"\ntools = [\"tip\", \
             \"base\"]\nreply = \"bx\"\n\n",
            p.display()
        )
    });
    format!(
        r#"
[session]
operator = "A. Surgeon"
phantom = "heart-v2"
target = "target1"

{ndi}[[source]]
kind = "ros2"
topic = "/phantom/state"
type = "omni_msgs/msg/OmniState"
domain_id = {domain}

[[source]]
kind = "ros2"
topic = "/ctr/joint_state"
type = "sensor_msgs/msg/JointState"
domain_id = {domain}
"#
    )
}

/// The interpreter with Cyclone DDS (the venv is made on first use, which may take minutes:
/// before the session starts).
fn python() -> std::path::PathBuf {
    reference_python().unwrap_or_else(|e| panic!("{e}"))
}

/// The Cyclone DDS peer on `domain` for `seconds`, started.
fn spawn_peer(domain: u32, seconds: u32, extra: &[&str]) -> Child {
    script_command("ros2_peer.py")
        .unwrap_or_else(|e| panic!("{e}"))
        .args([domain.to_string(), seconds.to_string()])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Runs the Cyclone DDS peer on `domain` for `seconds`; its JSON summary.
fn run_peer(domain: u32, seconds: u32, extra: &[&str]) -> Value {
    let mut args = vec![domain.to_string(), seconds.to_string()];
    args.extend(extra.iter().map(|a| (*a).to_owned()));
    run_json_script("ros2_peer.py", &args)
}

#[test]
fn every_message_of_a_reliable_cyclone_dds_peer_is_recorded_as_sent() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_ros2_reliable");
    python();
    let (port, fake, stop, server) = serve_on_pty(FakeAurora::new("AURORA Rev 009"));
    let d = domain(0);
    // Stopped with Ctrl-C once the peer has every message acknowledged (60 s at most).
    let (child, out) = start_session(&dir, &lab(d, Some(&port)), 60.0);
    let peer = run_peer(d, 10, &[]);
    interrupt(child);
    stop.store(true, Ordering::SeqCst);
    server.join().unwrap();

    let reader = SessionReader::open(&out).unwrap();
    let omni = reader.decoded::<OmniState>("/phantom/state").unwrap();
    let joints = reader.decoded::<JointState>("/ctr/joint_state").unwrap();
    assert_eq!(omni.len() as u64, peer["omni"].as_u64().unwrap(), "{peer}");
    assert_eq!(
        joints.len() as u64,
        peer["joint"].as_u64().unwrap(),
        "{peer}"
    );
    assert_eq!(omni.len(), 10_000);
    for (i, m) in omni.iter().enumerate() {
        let i = u32::try_from(i).unwrap();
        assert_eq!(m.msg, omni_state(i, m.msg.header.stamp), "message {i}");
        // publish_time is the header stamp; log_time the host's, after it.
        assert_eq!(m.publish_time_nanos, nanos(&m.msg.header.stamp));
        assert!(m.log_time_nanos >= m.publish_time_nanos);
    }
    for (i, m) in joints.iter().enumerate() {
        let i = u32::try_from(i).unwrap();
        assert_eq!(m.msg, joint_state(i, m.msg.header.stamp), "joint state {i}");
    }
    let stamps = &peer["omni_stamps"];
    assert_eq!(
        nanos(&omni[0].msg.header.stamp),
        stamps[0].as_u64().unwrap()
    );
    assert_eq!(
        nanos(&omni.last().unwrap().msg.header.stamp),
        stamps[1].as_u64().unwrap()
    );
    // The tracker was recorded beside it, as the fake sent it.
    let raw = reader.decoded::<EmSample>("/aurora/tip/raw").unwrap();
    assert!(raw.len() > 100, "{}", raw.len());
    let sent = fake.lock().unwrap().reported.clone();
    for r in &raw {
        let s = sent[&(0x0A, r.msg.frame_number)];
        assert_eq!(r.msg.pose.position.x, f64::from(s.position_mm[0]) * 1e-3);
    }
    let stats = reader.recording_stats().unwrap().unwrap();
    assert_eq!(stats.dropped_total(), 0);

    // The operator marks the phases afterwards, into a copy.
    let marked = dir.join("marked.mcap");
    let o = run(
        "ctr-record",
        &[
            "mark",
            out.to_str().unwrap(),
            marked.to_str().unwrap(),
            "--event",
            "navigation_start",
            "--at",
            "3",
            "--event",
            "manipulation_start",
            "--at",
            "7",
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let copy = SessionReader::open(&marked).unwrap();
    assert_eq!(copy.info().message_count, reader.info().message_count + 2);
    assert_readers_decode_all(&marked);

    // The replayer takes the stylus and, as there are no joint commands in a session without
    // a controller, the measured joints, and the marked phases; the report says the cameras are missing,
    // and fakes none.
    let rep = dir.join("replay");
    let args = [
        "bag",
        marked.to_str().unwrap(),
        "--out",
        rep.to_str().unwrap(),
        "--stylus-topic",
        "/phantom/state",
    ];
    let o = run("ctr-replay", &args, "");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("starting from the measured joints on /ctr/joint_state"),
        "{}",
        stderr(&o)
    );
    let summary = std::fs::read_to_string(rep.join("summary.json")).unwrap();
    assert!(
        summary.contains("navigation") && summary.contains("manipulation"),
        "{summary}"
    );
    let report = dir.join("report");
    let o = run(
        "ctr-analyze",
        &[
            "report",
            out.to_str().unwrap(),
            "--out",
            report.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no camera frames"), "{}", stderr(&o));
}

#[test]
fn a_best_effort_peer_is_matched_with_a_best_effort_reader() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_ros2_best_effort");
    python();
    let d = domain(1);
    let (child, out) = start_session(&dir, &lab(d, None), 6.0);
    let peer = run_peer(d, 2, &["--best-effort"]);
    finish(child);
    let reader = SessionReader::open(&out).unwrap();
    let omni = reader.decoded::<OmniState>("/phantom/state").unwrap();
    // Best effort may lose a sample; on loopback it hardly does. A reliable reader would match
    // none at all.
    let sent = peer["omni"].as_u64().unwrap();
    assert!(
        omni.len() as u64 >= sent * 9 / 10,
        "{} of {sent}",
        omni.len()
    );
    for m in &omni {
        let i = m.msg.current.x as u32;
        assert_eq!(m.msg, omni_state(i, m.msg.header.stamp));
    }
    // The publisher left before the end: a device_lost event says so.
    let events = reader
        .decoded::<ctr_formats::msgs::SessionEvent>("/session/event")
        .unwrap();
    assert!(
        events
            .iter()
            .any(|e| e.msg.event == "device_lost" && e.msg.detail.contains("/phantom/state")),
        "{events:?}"
    );
}

/// `ctr-record probe --config`: the tracker's firmware and port handles with their tools, the
/// ROS 2 topics the peer publishes; exit 0. A tracker that is not there and a topic nobody
/// publishes: exit 1, each named.
#[test]
fn probe_asks_each_configured_source_once() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_ros2_probe");
    python();
    let (port, fake, stop, server) = serve_on_pty(FakeAurora::new("AURORA Rev 009"));
    let d = domain(2);
    let config = dir.join("LAB.toml");
    std::fs::write(&config, lab(d, Some(&port))).unwrap();
    let mut peer = spawn_peer(d, 8, &["--unmatched"]);
    let probe = |config: &Path| {
        Command::new(binary("ctr-record"))
            .args(["probe", "--config", config.to_str().unwrap(), "--wait", "6"])
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .output()
            .unwrap()
    };
    let o = probe(&config);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let _ = peer.kill();
    let _ = peer.wait();
    stop.store(true, Ordering::SeqCst);
    server.join().unwrap();
    assert_eq!(o.status.code(), Some(0), "{text}\n{}", stderr(&o));
    assert!(text.contains("firmware: AURORA Rev 009"), "{text}");
    assert!(
        text.contains("port handle 0A (tool \"tip\"): type 0B010000, NDI rev 001, serial FA4E000A"),
        "{text}"
    );
    assert!(text.contains("port handle 0B (tool \"base\")"), "{text}");
    assert!(
        text.contains("/phantom/state  omni_msgs/msg/OmniState  1 publisher(s), 1 reliable"),
        "{text}"
    );
    assert!(
        text.contains("/ctr/joint_state (sensor_msgs/msg/JointState): published"),
        "{text}"
    );
    assert!(text.contains("2 of 2 source(s) answered"), "{text}");
    // The tracker was stopped again after the one frame.
    assert_eq!(
        fake.lock().unwrap().log.last().map(String::as_str),
        Some("TSTOP:")
    );

    // Nothing there: each source named, exit 1.
    std::fs::write(
        &config,
        lab(domain(3), Some(Path::new("/dev/nonexistent-ttyUSB9"))),
    )
    .unwrap();
    let o = Command::new(binary("ctr-record"))
        .args([
            "probe",
            "--config",
            config.to_str().unwrap(),
            "--wait",
            "0.5",
        ])
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("/dev/nonexistent-ttyUSB9): NOT READY"),
        "{text}"
    );
    assert!(
        text.contains("/phantom/state (omni_msgs/msg/OmniState): not seen"),
        "{text}"
    );
    assert!(text.contains("0 of 2 source(s) answered"), "{text}");
}
