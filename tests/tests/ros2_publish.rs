//! Publishing over DDS (`ctr_record::ros2::DdsPublisher`, what the live loop sends a motor
//! node) against an independent subscriber: Cyclone DDS (PyPI `cyclonedds`,
//! `tests/py/ros2_sub.py`) on loopback with no multicast. Once both sides have matched, the
//! `JointState`s sent arrive in order, each equal to what was encoded, with the message's stamp
//! as the DDS source timestamp; the newest always, the oldest lost only by a reader more than
//! the writer's history (10) behind.

use std::io::{BufRead, BufReader, Read};
use std::process::Stdio;
use std::time::{Duration, Instant};

use ctr_formats::msgs::{Header, JointState};
use ctr_record::ros2::dds::DiscoveryRange;
use ctr_record::ros2::{CommandSink, DdsPublisher};
use ctr_tests::python::script_command;
use serde_json::Value;

#[test]
fn a_cyclone_dds_subscriber_gets_the_joint_commands_as_sent_in_order() {
    let _cpu = ctr_tests::shared_cpu();
    let domain = 100 + (std::process::id() + 11) % 120;
    let mut sub = script_command("ros2_sub.py")
        .unwrap_or_else(|e| panic!("{e}"))
        .args([domain.to_string(), "200".into(), "30".into()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(sub.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    assert_eq!(line.trim(), "ready");
    let domain = u16::try_from(domain).unwrap();
    let mut publisher = DdsPublisher::new(
        domain,
        DiscoveryRange::Localhost,
        "/ctr/joint_command",
        "sensor_msgs/msg/JointState",
    )
    .unwrap();
    let start = Instant::now();
    while publisher.subscribers() == 0 {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "no subscriber matched"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // Matched on its side too (volatile: what is sent before that is not for it).
    line.clear();
    out.read_line(&mut line).unwrap();
    assert_eq!(line.trim(), "matched");
    let base = 1_800_000_000_000_000_000u64;
    let sent: Vec<JointState> = (0..200u32)
        .map(|i| JointState {
            header: Header::new(base + u64::from(i) * 1_000_000, ""),
            name: ["l1", "l2", "l3", "a1", "a2", "a3"]
                .map(String::from)
                .to_vec(),
            position: vec![0.045, 0.035, 0.025, 1e-3 * f64::from(i), -0.5, 0.25],
            velocity: vec![],
            effort: vec![],
        })
        .collect();
    for m in &sent {
        let mut cdr = Vec::new();
        ctr_formats::encode_into(m, &mut cdr).unwrap();
        publisher.send(&cdr, m.header.stamp.to_nanos()).unwrap();
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(publisher.wait_for_acks(Duration::from_secs(10)));
    // Big-endian is refused, not sent wrong.
    assert!(publisher.send(&[0, 0, 0, 0, 1], base).is_err());
    let mut rest = String::new();
    out.read_to_string(&mut rest).unwrap();
    let status = sub.wait().unwrap();
    let mut err = String::new();
    sub.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(status.success(), "{rest}{err}");
    let got: Value = serde_json::from_str(rest.trim()).unwrap_or_else(|e| panic!("{e}: {rest}"));
    let got = got["messages"].as_array().unwrap();
    // The writer keeps the last 10 samples (ROS 2's default for commands): a reader more than
    // 10 behind loses the oldest rather than getting stale commands late. This reader keeps up
    // unless the machine is loaded (CI lost 1 of 200 once). What arrives is in order, each
    // message once, and the newest always.
    assert!(
        got.len() >= sent.len() * 95 / 100,
        "{} of {}",
        got.len(),
        sent.len()
    );
    let mut next = 0;
    let matched: Vec<&JointState> = got
        .iter()
        .map(|g| {
            let stamp = g["stamp"].as_u64().unwrap();
            let k = sent[next..]
                .iter()
                .position(|s| s.header.stamp.to_nanos() == stamp)
                .unwrap_or_else(|| panic!("{stamp}: not sent, or out of order"));
            next += k + 1;
            &sent[next - 1]
        })
        .collect();
    assert_eq!(next, sent.len(), "the last command sent arrived");
    for (g, s) in got.iter().zip(matched) {
        let stamp = s.header.stamp.to_nanos();
        assert_eq!(g["stamp"].as_u64(), Some(stamp));
        // RTPS time has 2^-32 s steps: within a nanosecond.
        assert!(g["source_ns"].as_u64().unwrap().abs_diff(stamp) <= 1, "{g}");
        let names: Vec<&str> = g["name"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        assert_eq!(names, s.name);
        let pos: Vec<f64> = g["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(pos, s.position);
    }
}
