//! Command-line arguments of `ctr-replay` and their translation into the library's checked
//! configurations; the library's errors in the command line's words ([`in_flags`]: the flag of
//! a bad setting in front).

mod bag;
mod fk;
mod paths;
mod workspace;

use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use ctr_replay::ReplayError;
use ctr_robot::TubeSet;

/// Replay logged CTR sessions through the controllers, and evaluate the robot model.
#[derive(Debug, Parser)]
#[command(name = "ctr-replay", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Forward kinematics: tip, tube ends, backbone, tip Jacobian and base torsion of joint
    /// values read as CSV, one JSON object per row on stdout.
    ///
    /// Input: a header `l1,l2,l3,a1,a2,a3` (any order; mm and rad), then one configuration per
    /// line; blank lines and lines starting with `#` are skipped. A row that fails to parse, is
    /// outside the joint limits or does not converge prints `{"row":k,"line":n,"error":...}` (or
    /// `"converged":false`) and the other rows go on. Exit status: 0 if every row succeeded,
    /// 1 if some row failed, 2 if the input could not be read at all.
    Fk(fk::FkArgs),
    /// The simulation study (Section IV): random B-spline tip paths in the workspace, every
    /// chosen controller on the same paths, Table II (`summary.md`, `summary.json`), per-waypoint
    /// and per-path tables (Parquet and CSV) and Figures 4-6 (PNG and SVG) in --out.
    Paths(paths::PathsArgs),
    /// Replay a logged session (Section V-B): its tip commands sent one by one to each chosen
    /// controller from the session's initial joint values, with the desired shape smoothed by
    /// a Gaussian kernel estimator. Writes per controller <stem>.<controller>.mcap (tip
    /// commands, desired shape, joint commands, backbone, controller steps, the session's
    /// events and calibration, with --render camera frames), steps.parquet, steps.csv and
    /// summary.json (per controller and phase) into --out.
    Bag(bag::BagArgs),
    /// The tip workspace the study's paths are drawn from (joint samples uniform over the
    /// admissible set, the least and greatest tip radius per z bin) at several sample counts,
    /// and how far its bounds still move between them: workspace.parquet, workspace.csv,
    /// convergence.md, convergence.json and workspace.png / .svg in --out. The workspaces are
    /// cached as the study's are.
    Workspace(workspace::WorkspaceArgs),
}

/// Run the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Fk(args) => fk::run(&args),
        Command::Paths(args) => paths::run(&args),
        Command::Bag(args) => bag::run(&args),
        Command::Workspace(args) => workspace::run(&args),
    }
}

/// Load `--tube-set`: a built-in name or a file, with an error that says which were tried.
fn load_tube_set(spec: &str) -> anyhow::Result<TubeSet> {
    TubeSet::load(spec).with_context(|| {
        format!(
            "--tube-set {spec}: not a built-in tube set ({}) nor a valid tube-set file",
            ctr_robot::tube_set::BUILTIN_TUBE_SETS.join(", ")
        )
    })
}

/// `err` with the flag of the setting it is about in front, when `flag_of` knows one (the
/// library names its settings, the command line its flags).
fn in_flags(err: ReplayError, flag_of: impl FnOnce(&str) -> Option<String>) -> anyhow::Error {
    let flag = match &err {
        ReplayError::BadSetting { setting, .. } => flag_of(setting),
        _ => None,
    };
    match flag {
        Some(flag) => anyhow::Error::new(err).context(flag),
        None => err.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_subcommand_parses_and_a_missing_one_is_an_error() {
        for (args, name) in [
            (&["ctr-replay", "fk", "--tube-set", "1"][..], "fk"),
            (
                &["ctr-replay", "paths", "--tube-set", "1", "--out", "o"],
                "paths",
            ),
            (&["ctr-replay", "bag", "in.mcap", "--out", "o"], "bag"),
            (
                &["ctr-replay", "workspace", "--tube-set", "2", "--out", "o"],
                "workspace",
            ),
        ] {
            let cli = Cli::try_parse_from(args).unwrap();
            let parsed = match cli.command {
                Command::Fk(_) => "fk",
                Command::Paths(_) => "paths",
                Command::Bag(_) => "bag",
                Command::Workspace(_) => "workspace",
            };
            assert_eq!(parsed, name);
        }
        assert!(Cli::try_parse_from(["ctr-replay"]).is_err());
        assert!(Cli::try_parse_from(["ctr-replay", "replay"]).is_err());
    }

    #[test]
    fn a_bad_setting_gets_its_flag() {
        let err = in_flags(ReplayError::bad_setting("threads", "too many"), |s| {
            (s == "threads").then(|| "--threads 9".to_owned())
        });
        assert_eq!(format!("{err:#}"), "--threads 9: setting threads: too many");
        let err = in_flags(ReplayError::bad_setting("other", "no"), |_| None);
        assert_eq!(format!("{err:#}"), "setting other: no");
    }
}
