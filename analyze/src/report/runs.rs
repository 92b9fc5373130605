//! The runs a report takes ([`Run`]): files given or found in folders, each a recorded session
//! (`session` metadata) or a replay of one (`replay` metadata as `ctr-replay bag` writes it),
//! with its controller, the session whose commands it ran, and its target (the label the
//! report groups by and the target's position, from the session record).

use std::path::{Path, PathBuf};

use ctr_formats::{ReadOptions, SESSION_METADATA, SessionMetadata};

use crate::error::{AnalyzeError, Result};
use crate::session::Session;

/// The `replay` metadata record's name.
pub const REPLAY_METADATA: &str = "replay";

/// Whether a run was recorded or replayed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunKind {
    /// Recorded by `ctr-record` (the session's own controller drove the robot).
    Recorded,
    /// Written by `ctr-replay bag` (the session's commands through another controller).
    Replay,
}

impl RunKind {
    /// `recorded` or `replay`.
    pub fn key(self) -> &'static str {
        match self {
            Self::Recorded => "recorded",
            Self::Replay => "replay",
        }
    }
}

/// One run of a report: one measured recording (a recorded session, or a replay of one).
#[derive(Debug)]
pub struct Run {
    /// The file.
    pub path: PathBuf,
    /// Its file name.
    pub name: String,
    /// Recorded or replayed.
    pub kind: RunKind,
    /// Controller key (`qp-shape`, `qp-tip`, `dls`).
    pub controller: String,
    /// The session id whose commands the run executed (its own for a recorded session, the
    /// input's for a replay).
    pub commands_id: String,
    /// The target's label, which the report groups by: the scenario's `name` when the session
    /// has a scenario, else the session record's `target`, else the commands' session id.
    pub target: String,
    /// The target's position (robot frame, mm) when the session record's `target` starts
    /// with `[x, y, z] mm`.
    pub target_mm: Option<[f64; 3]>,
    /// The opened file.
    pub session: Session,
}

/// The `.mcap` files of `paths`: files as given, folders' `*.mcap` files (not recursive),
/// sorted by path within each folder.
///
/// # Errors
///
/// A path that does not exist or a folder that cannot be listed.
pub fn discover(paths: &[PathBuf]) -> Result<Vec<(PathBuf, bool)>> {
    let mut out = Vec::new();
    for p in paths {
        let meta = std::fs::metadata(p).map_err(|source| AnalyzeError::Io {
            path: p.clone(),
            source,
        })?;
        if meta.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|source| AnalyzeError::Io {
                    path: p.clone(),
                    source,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && f.extension().is_some_and(|x| x == "mcap"))
                .collect();
            found.sort();
            out.extend(found.into_iter().map(|f| (f, false)));
        } else {
            out.push((p.clone(), true));
        }
    }
    Ok(out)
}

/// Opens `path` as a run.
///
/// # Errors
///
/// The file is not a readable MCAP session, or it has no `session` metadata record (so its
/// controller and target are unknown), or no camera frames.
pub fn open_run(path: &Path, strict: bool) -> Result<Run> {
    let read = ReadOptions {
        strict,
        ..ReadOptions::default()
    };
    let session = Session::open_with(path, read)?;
    let bad = |reason: String| session.error(reason);
    let meta: SessionMetadata = match session.reader().session_metadata() {
        Some(m) => m?,
        None => {
            return Err(bad(format!(
                "no `{SESSION_METADATA}` metadata record: the controller and target are unknown \
                 (is it a ctr-record session or a ctr-replay bag output?)"
            )));
        }
    };
    if meta.controller.is_empty() {
        return Err(bad(format!(
            "metadata `{SESSION_METADATA}` has an empty `controller`"
        )));
    }
    if session.cameras().is_empty() {
        return Err(bad(
            "no camera frames (/<camera>/image/compressed); replays need `ctr-replay bag --render`"
                .into(),
        ));
    }
    let replay = session.reader().metadata(REPLAY_METADATA);
    let kind = if replay.is_some() {
        RunKind::Replay
    } else {
        RunKind::Recorded
    };
    let commands_id = replay
        .and_then(|r| r.get("input_session_id"))
        .filter(|s| !s.is_empty())
        .cloned()
        .unwrap_or_else(|| meta.session_id.clone());
    let target = scenario_name(&meta.scenario)
        .or_else(|| (!meta.target.is_empty()).then(|| meta.target.clone()))
        .unwrap_or_else(|| commands_id.clone());
    Ok(Run {
        name: path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into(),
        ),
        path: path.to_path_buf(),
        kind,
        controller: meta.controller.clone(),
        commands_id,
        target,
        target_mm: parse_target_mm(&meta.target),
        session,
    })
}

/// The top-level `name = "..."` of a scenario's TOML text (the recorded scenario's view;
/// `None` for a scenario without a name or one that cannot be read).
fn scenario_name(scenario: &str) -> Option<String> {
    ctr_formats::RecordedScenario::from_toml_str(scenario, "session metadata")
        .ok()?
        .name
}

/// `[x, y, z] mm ...` as three numbers.
pub fn parse_target_mm(target: &str) -> Option<[f64; 3]> {
    let rest = target.trim().strip_prefix('[')?;
    let (inside, after) = rest.split_once(']')?;
    if !after.trim_start().starts_with("mm") {
        return None;
    }
    let v: Vec<f64> = inside
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .ok()?;
    (v.len() == 3 && v.iter().all(|x| x.is_finite())).then(|| [v[0], v[1], v[2]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_positions_parse_from_the_session_record() {
        assert_eq!(
            parse_target_mm("[7, -9, 62] mm (robot frame)"),
            Some([7.0, -9.0, 62.0])
        );
        assert_eq!(parse_target_mm("[-8.5,5,70]mm"), Some([-8.5, 5.0, 70.0]));
        assert_eq!(parse_target_mm("[7, -9] mm"), None);
        assert_eq!(parse_target_mm("[7, -9, 62] m"), None);
        assert_eq!(parse_target_mm("liver lesion"), None);
    }

    #[test]
    fn the_scenario_name_labels_the_target() {
        assert_eq!(
            scenario_name("# c\nname = \"target1\"\nseed = 1\n[x]\nname = \"no\"\n"),
            Some("target1".into())
        );
        assert_eq!(scenario_name("seed = 1"), None);
        assert_eq!(scenario_name("not toml ["), None);
    }

    #[test]
    fn folders_give_their_mcap_files_sorted() {
        let dir = tempfile::tempdir().unwrap();
        for f in ["b.mcap", "a.mcap", "notes.txt"] {
            std::fs::write(dir.path().join(f), b"").unwrap();
        }
        let found = discover(&[dir.path().to_path_buf()]).unwrap();
        let names: Vec<_> = found
            .iter()
            .map(|(p, explicit)| (p.file_name().unwrap().to_str().unwrap(), *explicit))
            .collect();
        assert_eq!(names, [("a.mcap", false), ("b.mcap", false)]);
        let missing = discover(&[dir.path().join("nope")]).unwrap_err();
        assert!(missing.to_string().contains("nope"), "{missing}");
    }
}
