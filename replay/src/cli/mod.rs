//! Command-line arguments of `ctr-replay` and their translation into the library's checked
//! configurations.

mod bag;
mod fk;
mod paths;

use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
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
}

/// A progress bar on stderr when it is a terminal (hidden otherwise), drawn with `template`.
fn progress_bar(len: Option<u64>, template: &str) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    use std::io::IsTerminal;
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(len, ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// Run the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Fk(args) => fk::run(&args),
        Command::Paths(args) => paths::run(&args),
        Command::Bag(args) => bag::run(&args),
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
