//! End-to-end tests of `ctr-record`: a simulated session opens in the reference readers
//! (Python `mcap` with CRC validation, `mcap-ros2-support`, `rosbags`), a `--realtime`
//! recording killed with SIGKILL is recovered with every message older than about a second,
//! and SIGINT finishes the file cleanly.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use ctr_formats::SessionReader;
use ctr_tests::{binary, python, scratch_dir};

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sample_logs/scenarios")
        .join(name)
}

fn now_nanos() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
}

/// Start a `--realtime` recording of a bundled scenario into `out`.
fn spawn_realtime(name: &str, out: &Path) -> std::process::Child {
    Command::new(binary("ctr-record"))
        .args(["sim", "--quiet", "--force", "--realtime", "--scenario"])
        .arg(scenario(name))
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Per topic: the sequence numbers are 0, 1, 2, ... (nothing missing in the middle).
fn assert_contiguous(reader: &SessionReader) {
    for ch in &reader.info().channels {
        let msgs = reader.raw_messages(&[ch.topic.as_str()]).unwrap();
        let mut seq: Vec<u32> = msgs.iter().map(|m| m.sequence).collect();
        seq.sort_unstable();
        assert_eq!(
            seq,
            (0..seq.len() as u32).collect::<Vec<_>>(),
            "{}",
            ch.topic
        );
    }
}

/// The reference readers agree with our reader on every topic's count, and decode everything.
fn assert_reference_readers_agree(path: &Path) {
    let report = python::check_mcap(path).unwrap();
    assert_eq!(
        report["errors"].as_array().map_or(0, |e| e.len()),
        0,
        "{report:#}"
    );
    assert_eq!(report["mcap"]["profile"], "ros2");
    assert_eq!(report["mcap"]["crc_validated"], true);
    let reader = SessionReader::open(path).unwrap();
    for ch in &reader.info().channels {
        let t = ch.topic.as_str();
        let n = ch.message_count;
        assert_eq!(report["mcap"]["topics"][t]["count"], n, "mcap count of {t}");
        assert_eq!(
            report["mcap"]["topics"][t]["message_encoding"], "cdr",
            "{t}"
        );
        assert_eq!(
            report["mcap"]["topics"][t]["schema_encoding"], "ros2msg",
            "{t}"
        );
        assert_eq!(
            report["ros2"][t]["decoded"], n,
            "mcap-ros2-support decoded {t}"
        );
        assert_eq!(
            report["rosbags"][t]["deserialized"], n,
            "rosbags deserialized {t}"
        );
        assert_eq!(report["rosbags"][t]["msgtype"], ch.type_name, "{t}");
    }
}

#[test]
fn a_simulated_session_opens_in_the_reference_readers() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_sim");
    let out = dir.join("target1.mcap");
    let o = Command::new(binary("ctr-record"))
        .args(["sim", "--quiet", "--force", "--duration", "6", "--scenario"])
        .arg(scenario("target1.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let reader = SessionReader::open(&out).unwrap();
    let count = |t: &str| {
        reader
            .info()
            .channels
            .iter()
            .find(|c| c.topic == t)
            .map_or(0, |c| c.message_count)
    };
    // Rates: 1 kHz stylus, the scenario's 10 fps cameras over the 6 s; joint commands (1 kHz)
    // and EM (40 Hz) from the robot's insertion after target1's 1 s of background.
    assert!(
        (5999..=6001).contains(&count("/phantom/state")),
        "{}",
        count("/phantom/state")
    );
    let joints = count("/ctr/joint_command");
    assert!((4999..=5001).contains(&joints), "{joints}");
    assert!(
        (199..=201).contains(&count("/aurora/tip/pose")),
        "{}",
        count("/aurora/tip/pose")
    );
    assert!((58..=62).contains(&count("/cam_yz/image/compressed")));
    assert!((58..=62).contains(&count("/cam_xz/image/compressed")));
    assert!(reader.session_metadata().unwrap().is_ok());
    assert_contiguous(&reader);
    assert_reference_readers_agree(&out);

    let info = Command::new(binary("ctr-record"))
        .arg("info")
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(info.status.success());
    for needle in [
        "/phantom/state",
        "omni_msgs/msg/OmniState",
        "metadata `session`",
        "recording_stats",
    ] {
        assert!(text.contains(needle), "{needle} missing from:\n{text}");
    }
}

#[test]
fn a_killed_realtime_recording_is_recovered_up_to_about_the_last_second() {
    // Timing-sensitive: a realtime recording signalled after a wall-clock delay.
    let _cpu = ctr_tests::exclusive_cpu();
    let dir = scratch_dir("record_kill");
    let out = dir.join("killed.mcap");
    let recovered = dir.join("recovered.mcap");
    let _ = std::fs::remove_file(&recovered);
    let mut child = spawn_realtime("target1.toml", &out);
    // Let it record for a few seconds of wall time, then SIGKILL it mid-session.
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(4500) {
        std::thread::sleep(Duration::from_millis(100));
        assert!(
            child.try_wait().unwrap().is_none(),
            "the recording ended before it was killed"
        );
    }
    let killed_at = now_nanos();
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();

    let truncated = SessionReader::open(&out).unwrap();
    assert!(
        truncated.truncation().is_some(),
        "a killed recording has no summary"
    );

    let o = Command::new(binary("ctr-record"))
        .arg("recover")
        .arg(&out)
        .arg(&recovered)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("kept"), "{said}");

    let reader = SessionReader::open(&recovered).unwrap();
    assert!(reader.truncation().is_none());
    assert!(reader.session_metadata().unwrap().is_ok(), "metadata kept");
    assert_contiguous(&reader);
    // Every stream's messages are a gap-free prefix, so "everything older than about a
    // second is kept" means each 1 kHz/40 Hz stream reaches within ~1.5 s of the kill.
    for topic in ["/phantom/state", "/ctr/joint_command", "/aurora/tip/pose"] {
        let msgs = reader.raw_messages(&[topic]).unwrap();
        let last = msgs.iter().map(|m| m.log_time_nanos).max().unwrap();
        let lag_s = killed_at.saturating_sub(last) as f64 * 1e-9;
        assert!(
            lag_s < 1.5,
            "{topic}: the last recovered message is {lag_s:.2} s before the kill"
        );
    }
    assert_reference_readers_agree(&recovered);
}

#[test]
fn sigint_finishes_a_realtime_recording_cleanly() {
    // Timing-sensitive: a realtime recording signalled after a wall-clock delay.
    let _cpu = ctr_tests::exclusive_cpu();
    let dir = scratch_dir("record_sigint");
    let out = dir.join("interrupted.mcap");
    let child = spawn_realtime("target2.toml", &out);
    std::thread::sleep(Duration::from_millis(2500));
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let reader = SessionReader::open(&out).unwrap();
    assert!(
        reader.truncation().is_none(),
        "SIGINT leaves a complete file"
    );
    assert!(reader.metadata("recording_stats").is_some());
    let events = reader
        .decoded::<ctr_formats::msgs::SessionEvent>("/session/event")
        .unwrap();
    let last = &events.last().unwrap().msg;
    assert_eq!(last.event, "session_end");
    assert!(last.detail.contains("signal"), "{}", last.detail);
}
