//! Foxglove's own JavaScript code for the live view's tests: `tests/js/foxglove_client.cjs` on
//! the pinned packages of `tests/js/package.json` (`package-lock.json`), which [`foxglove_js`]
//! installs with `npm ci` under `<target dir>/foxglove-js` when they are missing or were
//! installed from another lock file (as `python.rs` keeps its venv).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use crate::python::{DirLock, run_checked, target_dir};

/// `tests/js/`.
pub fn js_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("js")
}

const STAMP: &str = "ctr-lock.stamp";

/// Whether `program --version` runs.
fn runs(program: &str) -> bool {
    Command::new(program)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The folder whose `node_modules` has the packages, or `None` when this machine has no
/// Node.js and npm (the caller says it skipped). One answer per process.
pub fn foxglove_js() -> Result<Option<PathBuf>, String> {
    static DIR: OnceLock<Result<Option<PathBuf>, String>> = OnceLock::new();
    DIR.get_or_init(install).clone()
}

fn install() -> Result<Option<PathBuf>, String> {
    if !runs("node") || !runs("npm") {
        return Ok(None);
    }
    let dir = target_dir()?.join("foxglove-js");
    let read = |name: &str| {
        let p = js_dir().join(name);
        std::fs::read(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))
    };
    let (manifest, lock) = (read("package.json")?, read("package-lock.json")?);
    let stamp = format!(
        "fnv1a64 {:016x} {:016x}\n",
        ctr_rng::fnv1a64(&manifest),
        ctr_rng::fnv1a64(&lock)
    );
    let ready = |d: &Path| {
        std::fs::read_to_string(d.join(STAMP)).is_ok_and(|s| s == stamp)
            && d.join("node_modules/@foxglove/ws-protocol").is_dir()
    };
    if ready(&dir) {
        return Ok(Some(dir));
    }
    let _lock = DirLock::acquire(&dir.with_extension("lock"))?;
    if ready(&dir) {
        return Ok(Some(dir));
    }
    eprintln!(
        "ctr-tests: installing Foxglove's client packages into {} (npm ci)",
        dir.display()
    );
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for (name, bytes) in [("package.json", &manifest), ("package-lock.json", &lock)] {
        std::fs::write(dir.join(name), bytes).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    run_checked(
        Command::new("npm")
            .args(["ci", "--no-audit", "--no-fund", "--silent"])
            .current_dir(&dir),
        "install Foxglove's client packages",
    )?;
    std::fs::write(dir.join(STAMP), &stamp).map_err(|e| format!("{}: {e}", dir.display()))?;
    Ok(Some(dir))
}

/// `node tests/js/<script> args...` with the installed packages on its module path.
pub fn script_command(packages: &Path, script: &str) -> Command {
    let mut cmd = Command::new("node");
    cmd.arg(js_dir().join(script))
        .env("NODE_PATH", packages.join("node_modules"));
    cmd
}
