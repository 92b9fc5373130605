//! `ctr-record session --config LAB.toml`: a real session, the NDI tracker being the fake
//! Aurora of `record/tests/ndi_fake.rs` (written from the protocol's documentation; no real
//! tracker ran) on a pseudo-terminal whose path the config names as its serial port. Bad
//! configs and unreachable devices fail before any file is written.

use std::path::Path;
use std::sync::atomic::Ordering;

use ctr_formats::SessionReader;
use ctr_formats::msgs::{EmSample, PoseStamped, TfMessage};
use ctr_tests::{run, scratch_dir, stderr};

use crate::ndi_fake::{FakeAurora, serve_on_pty};

fn lab(port: &str, extra: &str) -> String {
    format!(
        r#"
[session]
operator = "A. Surgeon"
phantom = "heart-v2"
target = "target1"

[[source]]
kind = "ndi"
name = "aurora"
port = "{port}"
tools = ["tip", "base"]
reply = "bx"
{extra}
[registration]
translation_m = [0.1, 0.0, 0.0]
"#
    )
}

fn session(dir: &Path, config: &str, out: &Path) -> (i32, String) {
    let path = dir.join("LAB.toml");
    std::fs::write(&path, config).unwrap();
    let o = run(
        "ctr-record",
        &[
            "session",
            "--config",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "1",
            "-q",
        ],
        "",
    );
    (o.status.code().unwrap_or(-1), stderr(&o))
}

#[test]
fn a_session_records_the_tracker_behind_its_serial_port() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_session_ndi");
    let (port, fake, stop, server) = serve_on_pty(FakeAurora::new("AURORA Rev 009"));
    let out = dir.join("session.mcap");
    let (code, err) = session(&dir, &lab(port.to_str().unwrap(), ""), &out);
    assert_eq!(code, 0, "{err}");
    stop.store(true, Ordering::SeqCst);
    server.join().unwrap();
    let reader = SessionReader::open(&out).unwrap();
    let meta = reader.session_metadata().unwrap().unwrap();
    assert_eq!(
        (meta.operator.as_str(), meta.target.as_str()),
        ("A. Surgeon", "target1")
    );
    let sent = fake.lock().unwrap().reported.clone();
    for (tool, handle) in [("tip", 0x0Au8), ("base", 0x0B)] {
        let raw = reader
            .decoded::<EmSample>(&format!("/aurora/{tool}/raw"))
            .unwrap();
        let poses = reader
            .decoded::<PoseStamped>(&format!("/aurora/{tool}/pose"))
            .unwrap();
        // About 1 s of polls every 10 ms, each a new frame of the fake's.
        assert!(raw.len() >= 20, "{tool}: {}", raw.len());
        assert_eq!(poses.len(), raw.len());
        for (r, p) in raw.iter().zip(&poses) {
            let s = sent[&(handle, r.msg.frame_number)];
            assert_eq!(r.msg.pose.position.x, f64::from(s.position_mm[0]) * 1e-3);
            // Registered: 10 cm along x.
            let dx = p.msg.pose.position.x - r.msg.pose.position.x;
            assert!((dx - 0.1).abs() < 1e-12, "{dx}");
        }
    }
    let tf = reader.decoded::<TfMessage>("/tf_static").unwrap();
    assert_eq!(tf.len(), 1);
    assert_eq!(tf[0].msg.transforms[0].child_frame_id, "aurora");
    assert_eq!(tf[0].msg.transforms[0].transform.translation.x, 0.1);
    // The tracker was left stopped.
    let fake = fake.lock().unwrap();
    assert_eq!(fake.log.last().map(String::as_str), Some("TSTOP:"));
}

#[test]
fn a_bad_config_or_an_unreachable_device_fails_before_any_file() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_session_bad");
    let out = dir.join("never.mcap");
    let (code, err) = session(&dir, &lab("/dev/nonexistent-ttyUSB9", ""), &out);
    assert_ne!(code, 0);
    assert!(
        err.contains("source[1]") && err.contains("/dev/nonexistent-ttyUSB9"),
        "{err}"
    );
    let ros2 =
        "[[source]]\nkind = \"ros2\"\ntopic = \"/chatter\"\ntype = \"std_msgs/msg/String\"\n";
    let (code, err) = session(&dir, &lab("/dev/null", ros2), &out);
    assert_ne!(code, 0);
    assert!(
        err.contains("LAB.toml: source[2].type") && err.contains("omni_msgs/msg/OmniState"),
        "{err}"
    );
    let (code, err) = session(&dir, &lab("/dev/null", "bogus = 1\n"), &out);
    assert_ne!(code, 0);
    assert!(err.contains("source[1].bogus: unknown key"), "{err}");
    assert!(!out.exists());
}

/// A terminal for the recorder's standard input: the test types on the master side.
fn terminal() -> (std::os::fd::OwnedFd, std::fs::File) {
    let (master, path) = crate::ndi_fake::open_pty();
    let slave = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .unwrap();
    (master, slave)
}

#[test]
fn keys_typed_on_the_recording_terminal_mark_the_phases() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_session_keys");
    let (port, _fake, stop, server) = serve_on_pty(FakeAurora::new("AURORA Rev 009"));
    let config = dir.join("LAB.toml");
    std::fs::write(&config, lab(port.to_str().unwrap(), "")).unwrap();
    let out = dir.join("keys.mcap");
    let (master, slave) = terminal();
    let check = slave.try_clone().unwrap();
    let child = std::process::Command::new(ctr_tests::binary("ctr-record"))
        .args(["session", "--config", config.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--duration", "4", "-q"])
        .stdin(slave)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Once the session runs (the terminal in non-canonical mode), a key each, and one that
    // marks nothing.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    for key in [b"n", b"x", b"M"] {
        rustix::io::write(&master, key).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(300));
    }
    let o = child.wait_with_output().unwrap();
    stop.store(true, Ordering::SeqCst);
    server.join().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let reader = SessionReader::open(&out).unwrap();
    let events = reader
        .decoded::<ctr_formats::msgs::SessionEvent>("/session/event")
        .unwrap();
    let got: Vec<(&str, &str)> = events
        .iter()
        .map(|e| (e.msg.event.as_str(), e.msg.detail.as_str()))
        .collect();
    assert_eq!(
        got,
        [
            ("navigation_start", "keyboard: key n"),
            ("manipulation_start", "keyboard: key m")
        ]
    );
    assert!(events[0].log_time_nanos < events[1].log_time_nanos);
    // The terminal is left as it was found.
    let t = rustix::termios::tcgetattr(&check).unwrap();
    assert!(
        t.local_modes
            .contains(rustix::termios::LocalModes::ICANON | rustix::termios::LocalModes::ECHO)
    );
}
