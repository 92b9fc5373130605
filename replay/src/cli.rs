//! Command-line arguments of `ctr-replay` and their translation into the library's checked
//! configurations.

use std::io::{BufRead, BufReader, IsTerminal};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::{Args, Parser, Subcommand};
use ctr_replay::fk::{FkConfig, run_fk};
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
    Fk(FkArgs),
}

#[derive(Debug, Args)]
struct FkArgs {
    /// Tube set: a built-in name (`1` or `2`, the paper's Table I) or a TOML file.
    #[arg(long, value_name = "1|2|PATH")]
    tube_set: String,
    /// CSV file of joint values; `-` or absent reads stdin.
    #[arg(long, value_name = "FILE|-")]
    joints: Option<PathBuf>,
    /// Backbone points per row, equally spaced on [0, l1].
    #[arg(long, default_value_t = 21, value_name = "N")]
    samples: usize,
    /// Least distance between consecutive deployed tube ends for the joint-limit check (mm).
    #[arg(long, default_value_t = ctr_robot::JointLimits::DEFAULT_MIN_GAP_MM, value_name = "MM")]
    min_gap_mm: f64,
}

impl TryFrom<&FkArgs> for FkConfig {
    type Error = anyhow::Error;

    fn try_from(args: &FkArgs) -> anyhow::Result<Self> {
        let tube_set = TubeSet::load(&args.tube_set).with_context(|| {
            format!(
                "--tube-set {}: not a built-in tube set ({}) nor a valid tube-set file",
                args.tube_set,
                ctr_robot::tube_set::BUILTIN_TUBE_SETS.join(", ")
            )
        })?;
        if args.samples < 2 {
            bail!(
                "--samples {} must be at least 2 (the base and the tip)",
                args.samples
            );
        }
        if !(args.min_gap_mm.is_finite() && args.min_gap_mm >= 0.0) {
            bail!(
                "--min-gap-mm {} must be a non-negative number",
                args.min_gap_mm
            );
        }
        Ok(FkConfig {
            tube_set,
            samples: args.samples,
            min_gap_mm: args.min_gap_mm,
        })
    }
}

/// Run the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Fk(args) => fk(&args),
    }
}

fn fk(args: &FkArgs) -> anyhow::Result<ExitCode> {
    let config = FkConfig::try_from(args)?;
    let (reader, name): (Box<dyn BufRead>, String) = match &args.joints {
        None => {
            if std::io::stdin().is_terminal() {
                eprintln!(
                    "ctr-replay fk: reading joint values (CSV) from the terminal; end with Ctrl-D"
                );
            }
            (Box::new(std::io::stdin().lock()), "<stdin>".into())
        }
        Some(p) if p.as_os_str() == "-" => (Box::new(std::io::stdin().lock()), "<stdin>".into()),
        Some(p) => {
            let f = std::fs::File::open(p)
                .with_context(|| format!("cannot open --joints {}", p.display()))?;
            (Box::new(BufReader::new(f)), p.display().to_string())
        }
    };
    let stdout = std::io::stdout().lock();
    let summary = match run_fk(&config, reader, &name, std::io::BufWriter::new(stdout)) {
        Ok(s) => s,
        // A closed pipe (`| head`) is the reader's choice, not an error.
        Err(ctr_replay::ReplayError::Io { source, .. })
            if source.kind() == std::io::ErrorKind::BrokenPipe =>
        {
            return Ok(ExitCode::SUCCESS);
        }
        Err(e) => return Err(e.into()),
    };
    if summary.failed > 0 {
        eprintln!(
            "ctr-replay fk: {} of {} rows failed",
            summary.failed,
            summary.failed + summary.succeeded
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
