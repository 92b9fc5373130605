//! Helpers for the end-to-end tests: locating the workspace's binaries, running them, and the
//! guard that keeps timing-sensitive tests from sharing the machine with the others.
//!
//! The binary-level tests of the whole workspace live in this crate's one test binary
//! (`tests/main.rs`); the stage crates' own integration tests (`<crate>/tests/main.rs`) test
//! their libraries. `cargo test --workspace` still builds every binary of the workspace into the
//! target directory before it runs any test: cargo builds a package's binaries whenever one of
//! its integration-test targets is selected, and each package with a binary keeps one (the
//! `integration` target of `ctr-record`: `pipeline`; of `ctr-replay`: `bag`; of `ctr-analyze`:
//! `report`, `segment`, `session`). So [`binary`] finds them next to the test executable's
//! `deps/` folder. A package that lost its integration tests would leave its binary unbuilt
//! (or stale); `cargo test -p ctr-tests` alone builds none of them.

pub mod control_loop;
pub mod mjpeg;
pub mod node;
pub mod python;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{PoisonError, RwLock, RwLockReadGuard, RwLockWriteGuard};

/// `ctr-record sim --scenario SCENARIO --start-nanos START --out OUT --quiet`, which must
/// succeed: a bench session starting at a given time (the bench is deterministic, so the same
/// scenario and start make the same messages).
pub fn simulate(scenario: &Path, start_nanos: &str, out: &Path) {
    let o = run(
        "ctr-record",
        &[
            "sim",
            "--scenario",
            scenario.to_str().expect("a UTF-8 path"),
            "--start-nanos",
            start_nanos,
            "--out",
            out.to_str().expect("a UTF-8 path"),
            "--quiet",
        ],
        "",
    );
    assert!(o.status.success(), "ctr-record sim: {}", stderr(&o));
}

/// The path of workspace binary `name` (e.g. `ctr-replay`).
pub fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable has a path");
    // target/<profile>/deps/<test> -> target/<profile>/<name>
    let dir = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("test executable inside target/<profile>/deps");
    let path = dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(
        path.exists(),
        "{} is not built: run the tests with `cargo test --workspace`, which builds every binary \
         (`cargo test -p ctr-tests` alone does not)",
        path.display()
    );
    path
}

/// Run `name args...` with `stdin` as its standard input; returns its output.
pub fn run(name: &str, args: &[&str], stdin: &str) -> Output {
    use std::io::Write;
    let mut child = Command::new(binary(name))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let mut input = child.stdin.take().expect("stdin is piped");
    input
        .write_all(stdin.as_bytes())
        .expect("stdin accepts the input");
    drop(input);
    child
        .wait_with_output()
        .expect("the binary runs to the end")
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh, empty scratch directory under the target directory for test `name`.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = binary_dir().join("e2e-scratch").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("the scratch directory can be made");
    dir
}

fn binary_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable has a path");
    exe.parent()
        .and_then(|d| d.parent())
        .expect("inside target/<profile>/deps")
        .to_path_buf()
}

/// The tests of this crate share one process and run concurrently on the test harness's
/// threads. Most of them only need a fair share of the machine; a few are timing-sensitive
/// (a `--realtime` recording signalled after a wall-clock delay, whose recovered file must reach
/// to within about a second of the kill) and must not compete with a replay, a study or a report
/// that keeps every core busy. Every test takes one guard of this lock for its whole run, once
/// (taking it twice in one test can deadlock): [`shared_cpu`] normally, [`exclusive_cpu`] when
/// timing-sensitive.
static CPU: RwLock<()> = RwLock::new(());

/// The guard of a test that may run beside the others (see [`exclusive_cpu`]); hold it for the
/// whole test: `let _cpu = ctr_tests::shared_cpu();`.
pub fn shared_cpu() -> RwLockReadGuard<'static, ()> {
    // A test that failed while holding the lock poisons it; the lock guards no data.
    CPU.read().unwrap_or_else(PoisonError::into_inner)
}

/// The guard of a timing-sensitive test: it waits until the running tests that hold
/// [`shared_cpu`] have finished, and no other test starts until it is dropped.
pub fn exclusive_cpu() -> RwLockWriteGuard<'static, ()> {
    CPU.write().unwrap_or_else(PoisonError::into_inner)
}

/// Starts `ctr-record session` on `config` (written to `dir/LAB.toml`) into
/// `dir/session.mcap` for `duration_s`, quiet, with DDS discovery on loopback only
/// (`ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`, no `ROS_DOMAIN_ID` from the caller). The child
/// (output piped) and the file it writes.
pub fn start_session(dir: &Path, config: &str, duration_s: f64) -> (Child, PathBuf) {
    start_session_with(dir, config, duration_s, &[])
}

/// [`start_session`] with more options of `ctr-record session` (`--live ADDR`, say).
pub fn start_session_with(
    dir: &Path,
    config: &str,
    duration_s: f64,
    extra: &[&str],
) -> (Child, PathBuf) {
    let path = dir.join("LAB.toml");
    std::fs::write(&path, config).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let out = dir.join("session.mcap");
    let child = Command::new(binary("ctr-record"))
        .args(["session", "--config"])
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .args(["--duration", &duration_s.to_string(), "-q"])
        .args(extra)
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env_remove("ROS_DOMAIN_ID")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start ctr-record: {e}"));
    (child, out)
}

/// Ends a session as an operator does, with Ctrl-C (SIGINT), and waits for it to succeed.
pub fn interrupt(child: Child) {
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap_or_else(|e| panic!("cannot run kill: {e}"));
    assert!(k.success());
    finish(child);
}

/// Waits for a session; it must succeed (its stderr shown otherwise).
pub fn finish(child: Child) {
    let o = child
        .wait_with_output()
        .unwrap_or_else(|e| panic!("ctr-record: {e}"));
    assert!(o.status.success(), "ctr-record: {}", stderr(&o));
}
