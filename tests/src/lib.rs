//! Helpers for the end-to-end tests: locating the workspace's binaries and running them.
//!
//! `cargo test --workspace` builds every binary of the workspace into the target directory
//! before it runs any test (each stage crate has an integration test of its own binary), so the
//! binaries are found next to the test executable's `deps/` folder.

pub mod python;

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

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
        "{} is not built: run the tests with `cargo test --workspace`, which builds every binary",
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
