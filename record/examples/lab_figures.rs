//! The figures of a real session's recording path, end to end: `ctr-record session` (the
//! release binary, as a child process) records the fake NDI Aurora of `tests/ndi_fake.rs` on a
//! pseudo-terminal (50 Hz frames, polled every 10 ms) and the Cyclone DDS peer of
//! `tests/py/ros2_peer.py` (`OmniState` at 1 kHz, `JointState` at 100 Hz, reliable, loopback
//! only) for SECONDS. Printed per topic: messages per second, drops, and the latency from the
//! device to the writer queue (the message's log time minus the time the device sent it: the
//! peer's header stamp, taken just before its DDS write; the fake's wall-clock time of the
//! reply), median and p99; and the recorder's CPU time per session second (from
//! `/proc/<pid>/stat`, user + system, all threads).
//!
//! ```text
//! cargo build --release -p ctr-record
//! cargo run --release -p ctr-record --example lab_figures -- 20
//! ```
//!
//! The peer needs Python with `cyclonedds`: `$CTR_PYTHON`, else the reference venv the
//! end-to-end tests build (`target/pyref-venv`, made by `cargo test -p ctr-tests`).
#![allow(clippy::unwrap_used, clippy::expect_used)] // A measurement script: fail loudly.

#[path = "common/proc_cpu.rs"]
mod proc_cpu;

#[path = "../tests/ndi_fake.rs"]
#[allow(dead_code)]
mod ndi_fake;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::Ordering;
use std::time::Instant;

use ctr_formats::SessionReader;
use ctr_formats::msgs::EmSample;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn python() -> PathBuf {
    std::env::var_os("CTR_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target/pyref-venv/bin/python"))
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

fn main() {
    let seconds: u32 = std::env::args()
        .nth(1)
        .map_or(20, |s| s.parse().expect("SECONDS"));
    let exe = std::env::current_exe().unwrap();
    let recorder = exe.parent().unwrap().parent().unwrap().join("ctr-record");
    assert!(
        recorder.exists(),
        "build it first: cargo build --release -p ctr-record"
    );
    let dir = tempfile::tempdir().unwrap();
    // 100 polls a second (the source's default), a new frame every second poll: 50 Hz frames,
    // above an Aurora's 40.
    let mut aurora = ndi_fake::FakeAurora::new("AURORA Rev 009");
    aurora.script.polls_per_frame = 2;
    let (port, fake, stop, server) = ndi_fake::serve_on_pty(aurora);
    let domain = 150 + std::process::id() % 50;
    let config = dir.path().join("LAB.toml");
    std::fs::write(
        &config,
        format!(
            "[session]\noperator = \"figures\"\nphantom = \"none\"\ntarget = \"none\"\n\n\
             [[source]]\nkind = \"ndi\"\nname = \"aurora\"\nport = \"{}\"\ntools = [\"tip\", \
             \"base\"]\nreply = \"bx\"\n\n[[source]]\nkind = \"ros2\"\ntopic = \
             \"/phantom/state\"\ntype = \"omni_msgs/msg/OmniState\"\ndomain_id = {domain}\n\n\
             [[source]]\nkind = \"ros2\"\ntopic = \"/ctr/joint_state\"\ntype = \
             \"sensor_msgs/msg/JointState\"\ndomain_id = {domain}\n",
            port.display()
        ),
    )
    .unwrap();
    let out = dir.path().join("figures.mcap");
    let session_s = seconds + 4;
    let mut child = Command::new(&recorder)
        .args(["session", "--config", config.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--duration", &session_s.to_string(), "-q", "--no-keys"])
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let peer = Command::new(python())
        .arg(workspace().join("tests/py/ros2_peer.py"))
        .args([domain.to_string(), seconds.to_string()])
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let (cpu_s, threads) = proc_cpu::cpu_until_exit(&mut child);
    let wall_s = started.elapsed().as_secs_f64();
    let peer = peer.wait_with_output().unwrap();
    stop.store(true, Ordering::SeqCst);
    server.join().unwrap();
    println!("peer: {}", String::from_utf8_lossy(&peer.stdout).trim());
    println!(
        "recorder: {cpu_s:.2} s CPU over a {session_s} s session ({wall_s:.1} s wall, start-up \
         included): {:.1} % of one core",
        100.0 * cpu_s / f64::from(session_s)
    );

    let reader = SessionReader::open(&out).unwrap();
    let stats = reader.recording_stats().unwrap().unwrap();
    let per_thread: Vec<String> = threads
        .iter()
        .map(|(n, t)| format!("{n} {t:.2} s"))
        .collect();
    println!("by thread: {}", per_thread.join(", "));
    println!("faults: {:?}", stats.faults);
    let sent = fake.lock().unwrap().sent_at_nanos.clone();
    println!(
        "{:<22} {:>8} {:>9} {:>8} {:>12} {:>12}",
        "topic", "messages", "msgs/s", "dropped", "latency p50", "latency p99"
    );
    for ch in &reader.info().channels {
        let raw = reader.raw_messages(&[ch.topic.as_str()]).unwrap();
        let span_s = match (raw.first(), raw.last()) {
            (Some(a), Some(b)) if raw.len() > 1 => {
                (b.log_time_nanos - a.log_time_nanos) as f64 * 1e-9
            }
            _ => f64::NAN,
        };
        let mut latency_ms: Vec<f64> =
            if ch.topic.starts_with("/aurora/") && ch.topic.ends_with("/raw") {
                reader
                    .decoded::<EmSample>(&ch.topic)
                    .unwrap()
                    .iter()
                    .filter_map(|m| {
                        let at = *sent.get(&m.msg.frame_number)?;
                        Some((m.log_time_nanos as f64 - at as f64) * 1e-6)
                    })
                    .collect()
            } else if ch.topic.starts_with("/phantom") || ch.topic.starts_with("/ctr/") {
                raw.iter()
                    .map(|m| (m.log_time_nanos as f64 - m.publish_time_nanos as f64) * 1e-6)
                    .collect()
            } else {
                Vec::new()
            };
        latency_ms.sort_by(f64::total_cmp);
        let dropped = stats.per_topic.get(&ch.topic).map_or(0, |c| c.dropped);
        let lat = |p| {
            if latency_ms.is_empty() {
                "-".to_owned()
            } else {
                format!("{:.3} ms", percentile(&latency_ms, p))
            }
        };
        println!(
            "{:<22} {:>8} {:>9.1} {:>8} {:>12} {:>12}",
            ch.topic,
            raw.len(),
            (raw.len().saturating_sub(1)) as f64 / span_s,
            dropped,
            lat(0.5),
            lat(0.99)
        );
    }
}
