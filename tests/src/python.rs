//! The reference Python readers: `mcap` (with CRC validation), `mcap-ros2-support` and
//! `rosbags`, run through `tests/py/check_mcap.py`.
//!
//! [`reference_python`] finds an interpreter that has the pinned packages of
//! `tests/py/requirements.txt`: `$CTR_PYTHON` when it is set, otherwise the venv
//! `<target dir>/pyref-venv`, which it creates (`python3 -m venv` + `pip install -r`) when it is
//! missing, broken or built from other requirements. All of the crate's tests run as threads of
//! one test binary: they share one answer per process (the first caller builds the venv, the
//! others wait for it), and test processes (e.g. two `cargo test` runs at once) take a lock
//! directory beside the venv while one of them builds it.
//!
//! [`assert_readers_decode_all`] is the one call an end-to-end test needs on an MCAP file it
//! made: it panics, printing the readers' report, unless every reader read every message.

use std::collections::BTreeMap;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant, SystemTime};

use serde_json::Value;

/// Environment variable naming an interpreter that already has the reference packages; when set,
/// no venv is made.
pub const PYTHON_ENV: &str = "CTR_PYTHON";

/// How long a test process waits for another one that is building the venv.
const LOCK_WAIT: Duration = Duration::from_secs(20 * 60);
/// A lock older than this is taken to be left behind by a process that died.
const LOCK_STALE: Duration = Duration::from_secs(30 * 60);

/// `tests/py/`: the harness's Python scripts and requirements.
pub fn py_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("py")
}

/// The Python interpreter with the reference readers installed (see the module docs).
///
/// The first call in a process does the work (a few seconds when the venv is up to date, about
/// half a minute when it has to be made); calls from other threads meanwhile wait for it, and
/// later calls return the same answer, so the venv is never built twice at once.
pub fn reference_python() -> Result<PathBuf, String> {
    static PYTHON: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    PYTHON.get_or_init(find_or_make_python).clone()
}

/// Run `tests/py/check_mcap.py` on `file` and return its JSON report:
///
/// ```text
/// {"file", "versions": {dist: version}, "message_count",
///  "mcap": {"profile", "library", "summary", "crc_validated", "crcs": {...},
///           "topics": {topic: {"count", "schema", "message_encoding", "schema_encoding"}},
///           "statistics_message_count", "metadata": {name: {k: v}}, "attachments": [name]},
///  "ros2": {topic: {"decoded", "sample"}},
///  "rosbags": {topic: {"count", "msgtype", "deserialized", "sample"}},
///  "errors": [{"stage", "error", "traceback"?}]}
/// ```
///
/// A file the readers reject is still `Ok`, with its `errors` filled in; `Err` means the script
/// could not run or printed no report.
pub fn check_mcap(file: &Path) -> Result<Value, String> {
    let out = run_script("check_mcap.py", &[file.as_os_str()])?;
    let code = out.status.code();
    let report: Value = serde_json::from_slice(&out.stdout).map_err(|e| {
        format!(
            "check_mcap.py {} printed no JSON report ({e}; exit {code:?})\n{}",
            file.display(),
            output_tails(&out)
        )
    })?;
    let has_errors = report["errors"].as_array().is_some_and(|e| !e.is_empty());
    match code {
        Some(0) if !has_errors => Ok(report),
        Some(1) if has_errors => Ok(report),
        _ => Err(format!(
            "check_mcap.py {} exited with {code:?} but reports errors={has_errors}\n{}",
            file.display(),
            output_tails(&out)
        )),
    }
}

/// Check `file` with every reference reader and panic, printing the whole report, unless:
/// no reader raised, the header profile is `ros2`, the CRCs were validated, every topic has
/// `ros2msg` schemas and `cdr` messages, and `mcap`, `mcap-ros2-support` and `rosbags` each read
/// every one of the file's messages (at least one). Returns the report (see [`check_mcap`]).
pub fn assert_readers_decode_all(file: &Path) -> Value {
    let report = check_mcap(file).unwrap_or_else(|e| panic!("{e}"));
    let problems = readers_problems(&report);
    assert!(
        problems.is_empty(),
        "the reference readers do not all read {}:\n  {}\nreport: {}",
        file.display(),
        problems.join("\n  "),
        serde_json::to_string_pretty(&report).unwrap_or_default()
    );
    report
}

/// What [`assert_readers_decode_all`] objects to in a report (empty when all is well).
pub fn readers_problems(report: &Value) -> Vec<String> {
    let mut problems = Vec::new();
    if let Some(errors) = report["errors"].as_array() {
        for e in errors {
            problems.push(format!("{} stage: {}", e["stage"], e["error"]));
        }
    }
    let mcap = &report["mcap"];
    if mcap["profile"] != "ros2" {
        problems.push(format!(
            "header profile is {}, not \"ros2\"",
            mcap["profile"]
        ));
    }
    if mcap["crc_validated"] != true {
        problems.push("CRCs were not validated".into());
    }
    let topics = topic_counts(report);
    if topics.values().sum::<u64>() == 0 {
        problems.push("the file has no messages".into());
    }
    for (topic, &count) in &topics {
        let t = &mcap["topics"][topic];
        if t["schema_encoding"] != "ros2msg" || t["message_encoding"] != "cdr" {
            problems.push(format!(
                "{topic}: schema encoding {}, message encoding {} (want \"ros2msg\", \"cdr\")",
                t["schema_encoding"], t["message_encoding"]
            ));
        }
        let decoded = report["ros2"][topic]["decoded"].as_u64().unwrap_or(0);
        if decoded != count {
            problems.push(format!(
                "{topic}: mcap-ros2-support decoded {decoded} of {count}"
            ));
        }
        let deserialized = report["rosbags"][topic]["deserialized"]
            .as_u64()
            .unwrap_or(0);
        if deserialized != count {
            problems.push(format!(
                "{topic}: rosbags deserialized {deserialized} of {count}"
            ));
        }
    }
    problems
}

/// Messages per topic as the `mcap` reader counted them in `report`.
pub fn topic_counts(report: &Value) -> BTreeMap<String, u64> {
    report["mcap"]["topics"]
        .as_object()
        .map(|topics| {
            topics
                .iter()
                .map(|(topic, t)| (topic.clone(), t["count"].as_u64().unwrap_or(0)))
                .collect()
        })
        .unwrap_or_default()
}

/// A command that runs `tests/py/<script>` with the reference interpreter (add its
/// arguments, then run or spawn it); `Err` when there is no interpreter.
pub fn script_command(script: &str) -> Result<Command, String> {
    let python = reference_python()?;
    let mut cmd = python_command(&python);
    cmd.arg(py_dir().join(script));
    Ok(cmd)
}

/// Runs `tests/py/<script> args...` to its end and reads the one JSON line it prints; panics,
/// with its output, when it fails or prints no JSON.
pub fn run_json_script<S: AsRef<OsStr>>(script: &str, args: &[S]) -> Value {
    let out = script_command(script)
        .unwrap_or_else(|e| panic!("{e}"))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run tests/py/{script}: {e}"));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{script} failed ({:?}): {text}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(text.trim()).unwrap_or_else(|e| panic!("{script}: {e}: {text}"))
}

/// Run `tests/py/<script> args...` with the reference interpreter; returns its output whatever
/// its exit status (`Err` only when it cannot be started).
pub fn run_script(script: &str, args: &[&OsStr]) -> Result<Output, String> {
    script_command(script)?
        .args(args)
        .output()
        .map_err(|e| format!("cannot run tests/py/{script}: {e}"))
}

/// A command for `python` that ignores the caller's PYTHONPATH/PYTHONHOME and leaves no
/// `__pycache__` in the source tree.
fn python_command(python: &Path) -> Command {
    let mut cmd = Command::new(python);
    cmd.env_remove("PYTHONPATH")
        .env_remove("PYTHONHOME")
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .env("PYTHONUTF8", "1");
    cmd
}

const IMPORT_CHECK: &str = "import mcap.reader, mcap_ros2.decoder, rosbags.highlevel";

fn find_or_make_python() -> Result<PathBuf, String> {
    if let Some(python) = std::env::var_os(PYTHON_ENV).filter(|p| !p.is_empty()) {
        let python = PathBuf::from(python);
        check_imports(&python).map_err(|e| {
            format!(
                "${PYTHON_ENV}={} lacks the reference packages (pip install -r {}): {e}",
                python.display(),
                py_dir().join("requirements.txt").display()
            )
        })?;
        return Ok(python);
    }
    let venv = target_dir()?.join("pyref-venv");
    ensure_venv(&venv)
}

/// The target directory: the test executable is in `<target>/<profile>/deps/` (or
/// `<target>/<triple>/<profile>/deps/`; then the venv goes in `<target>/<triple>/`).
pub(crate) fn target_dir() -> Result<PathBuf, String> {
    if let Ok(exe) = std::env::current_exe() {
        let mut dir = exe.parent();
        while let Some(d) = dir {
            if d.file_name() == Some(OsStr::new("deps")) {
                if let Some(target) = d.parent().and_then(Path::parent) {
                    return Ok(target.to_path_buf());
                }
            }
            dir = d.parent();
        }
    }
    if let Some(dir) = std::env::var_os("CARGO_TARGET_DIR").filter(|d| !d.is_empty()) {
        let dir = PathBuf::from(dir);
        let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        return Ok(if dir.is_absolute() {
            dir
        } else {
            workspace.join(dir)
        });
    }
    Err("cannot find the target directory: the test executable is not under <target>/<profile>/deps and CARGO_TARGET_DIR is not set".into())
}

fn venv_python(venv: &Path) -> PathBuf {
    if cfg!(windows) {
        venv.join("Scripts").join("python.exe")
    } else {
        venv.join("bin").join("python")
    }
}

/// The stamp the venv must carry: a hash of the requirements file.
fn wanted_stamp(requirements: &[u8]) -> String {
    // FNV-1a 64: stable across Rust versions, unlike `DefaultHasher`.
    let h = ctr_rng::fnv1a64(requirements);
    format!("requirements.txt fnv1a64 {h:016x}\n")
}

fn venv_is_ready(venv: &Path, stamp: &str) -> bool {
    std::fs::read_to_string(venv.join(STAMP)).is_ok_and(|s| s == stamp)
        && check_imports(&venv_python(venv)).is_ok()
}

const STAMP: &str = "ctr-requirements.stamp";

fn ensure_venv(venv: &Path) -> Result<PathBuf, String> {
    let requirements = py_dir().join("requirements.txt");
    let text = std::fs::read(&requirements)
        .map_err(|e| format!("cannot read {}: {e}", requirements.display()))?;
    let stamp = wanted_stamp(&text);
    let python = venv_python(venv);
    if venv_is_ready(venv, &stamp) {
        return Ok(python);
    }
    let _lock = DirLock::acquire(&venv.with_extension("lock"))?;
    // Another process may have made it while this one waited.
    if venv_is_ready(venv, &stamp) {
        return Ok(python);
    }
    let started = Instant::now();
    eprintln!(
        "ctr-tests: making the reference-reader venv {} (pip install -r {})",
        venv.display(),
        requirements.display()
    );
    if venv.exists() {
        std::fs::remove_dir_all(venv)
            .map_err(|e| format!("cannot remove the stale venv {}: {e}", venv.display()))?;
    }
    let base = base_python()?;
    run_checked(
        Command::new(&base).arg("-m").arg("venv").arg(venv),
        "create the venv",
    )?;
    run_checked(
        python_command(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--disable-pip-version-check",
                "--no-input",
            ])
            // Wheels only: a missing wheel fails at once instead of compiling for minutes.
            // crcmod (pyigtl's CRC) is published as source only; it builds in seconds.
            .arg("--only-binary=:all:")
            .arg("--no-binary=crcmod")
            .arg("-r")
            .arg(&requirements),
        "install the reference packages",
    )?;
    check_imports(&python)?;
    std::fs::write(venv.join(STAMP), &stamp)
        .map_err(|e| format!("cannot write {}: {e}", venv.join(STAMP).display()))?;
    eprintln!(
        "ctr-tests: reference-reader venv ready in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    Ok(python)
}

/// `python3` (or `python`) from PATH, checked to be Python 3.
fn base_python() -> Result<PathBuf, String> {
    let mut tried = Vec::new();
    for name in ["python3", "python"] {
        match Command::new(name)
            .args(["-c", "import sys, venv; assert sys.version_info >= (3, 10)"])
            .output()
        {
            Ok(o) if o.status.success() => return Ok(PathBuf::from(name)),
            Ok(o) => tried.push(format!("{name}: {}", tail(&o.stderr, 5))),
            Err(e) => tried.push(format!("{name}: {e}")),
        }
    }
    Err(format!(
        "no Python >= 3.10 with the venv module on PATH (set ${PYTHON_ENV} to an interpreter \
         with the packages of tests/py/requirements.txt instead):\n{}",
        tried.join("\n")
    ))
}

fn check_imports(python: &Path) -> Result<(), String> {
    run_checked(
        python_command(python).args(["-c", IMPORT_CHECK]),
        "import the reference packages",
    )
}

pub(crate) fn run_checked(cmd: &mut Command, what: &str) -> Result<(), String> {
    let shown = format!("{cmd:?}");
    let out = cmd
        .output()
        .map_err(|e| format!("cannot {what}: `{shown}` did not start: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "cannot {what}: `{shown}` failed ({})\n{}",
            out.status,
            output_tails(&out)
        ))
    }
}

fn output_tails(out: &Output) -> String {
    format!(
        "--- stderr (tail) ---\n{}\n--- stdout (tail) ---\n{}",
        tail(&out.stderr, 30),
        tail(&out.stdout, 15)
    )
}

fn tail(bytes: &[u8], lines: usize) -> String {
    let text = String::from_utf8_lossy(bytes);
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}

/// A lock held while the directory exists: `create_dir` is atomic, so one process wins. The
/// winner's pid is written inside so that a lock left by a dead process can be taken over.
pub(crate) struct DirLock {
    dir: PathBuf,
}

impl DirLock {
    pub(crate) fn acquire(dir: &Path) -> Result<Self, String> {
        let deadline = Instant::now() + LOCK_WAIT;
        let mut told = false;
        loop {
            match std::fs::create_dir(dir) {
                Ok(()) => {
                    // Best effort: without the pid the lock can still go stale by age.
                    let _ = std::fs::write(dir.join("pid"), std::process::id().to_string());
                    return Ok(Self {
                        dir: dir.to_path_buf(),
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    if Self::is_stale(dir) {
                        eprintln!("ctr-tests: removing the stale lock {}", dir.display());
                        let _ = std::fs::remove_dir_all(dir);
                        continue;
                    }
                    if Instant::now() > deadline {
                        return Err(format!(
                            "gave up after {} s waiting for the lock {} (another test process \
                             is making the venv; remove the directory if none is)",
                            LOCK_WAIT.as_secs(),
                            dir.display()
                        ));
                    }
                    if !told {
                        eprintln!(
                            "ctr-tests: waiting for another process to make the venv ({})",
                            dir.display()
                        );
                        told = true;
                    }
                    std::thread::sleep(Duration::from_millis(250));
                }
                Err(e) => {
                    if let Some(parent) = dir.parent() {
                        if !parent.exists() {
                            std::fs::create_dir_all(parent)
                                .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
                            continue;
                        }
                    }
                    return Err(format!("cannot create the lock {}: {e}", dir.display()));
                }
            }
        }
    }

    /// Left by a process that is gone (Linux: no `/proc/<pid>`), or too old.
    fn is_stale(dir: &Path) -> bool {
        let age = std::fs::metadata(dir)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| SystemTime::now().duration_since(t).ok());
        let Some(age) = age else {
            return false; // just removed, or unreadable: try again
        };
        if age > LOCK_STALE {
            return true;
        }
        let pid = std::fs::read_to_string(dir.join("pid"))
            .ok()
            .and_then(|p| p.trim().parse::<u32>().ok());
        match pid {
            Some(pid) if Path::new("/proc/self").exists() => {
                !Path::new("/proc").join(pid.to_string()).exists()
            }
            // No pid yet: the owner may be just writing it; give it a few seconds.
            None => age > Duration::from_secs(10),
            Some(_) => false,
        }
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
