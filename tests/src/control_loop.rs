//! The controller in the loop of `ctr-record session` between two independent peers, Cyclone
//! DDS from PyPI: a motor node (`tests/py/ros2_sub.py`) taking the joint commands, and a
//! stylus played from a script (`tests/py/ros2_peer.py --play`).

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::Stdio;

use serde_json::Value;

use crate::python::{run_json_script, script_command};
use crate::{interrupt, start_session};

/// What a loop session left: the joint commands the motor node received
/// (`{"messages": [{"stamp", "position", ...}]}`), the session file, and the host time (ns)
/// of the script's t = 0.
pub struct LoopRun {
    /// The motor node's JSON.
    pub received: Value,
    /// The recording.
    pub out: PathBuf,
    /// When the script started (host clock, ns).
    pub at_nanos: u64,
}

/// Starts the motor node, then `ctr-record session` on `config` (in `dir`), plays `script`
/// (ros2_peer.py's JSON) from 6 s after the start on DDS `domain`, and stops the session with
/// Ctrl-C 1.5 s after the script ended.
pub fn drive(dir: &Path, domain: u32, config: &str, script: &Path) -> LoopRun {
    let mut sub = script_command("ros2_sub.py")
        .unwrap_or_else(|e| panic!("{e}"))
        .args([domain.to_string(), "1000000".into(), "40".into()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("ros2_sub.py: {e}"));
    let mut sub_out = BufReader::new(sub.stdout.take().expect("piped stdout"));
    let mut line = String::new();
    let _ = sub_out.read_line(&mut line);
    assert_eq!(line.trim(), "ready");
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH);
    let at_nanos = now.map_or(0, |d| d.as_nanos() as u64) + 6_000_000_000;
    let (session, out) = start_session(dir, config, 60.0);
    run_json_script(
        "ros2_peer.py",
        &[
            domain.to_string(),
            "--play".into(),
            script.display().to_string(),
            "--at".into(),
            at_nanos.to_string(),
        ],
    );
    // Stopped as an operator stops it, with Ctrl-C, after the stylus fell silent.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    interrupt(session);
    let mut rest = String::new();
    let _ = sub_out.read_to_string(&mut rest);
    let status = sub.wait().unwrap_or_else(|e| panic!("ros2_sub.py: {e}"));
    let mut err = String::new();
    if let Some(mut e) = sub.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    assert!(status.success(), "ros2_sub.py: {rest}{err}");
    let json_line = rest.lines().last().unwrap_or_default();
    let received = serde_json::from_str(json_line).unwrap_or_else(|e| panic!("{e}: {rest}"));
    LoopRun {
        received,
        out,
        at_nanos,
    }
}
