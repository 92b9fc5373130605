//! `ctr-replay fk`: arguments and their translation into [`FkConfig`].

use std::io::{BufRead, BufReader, IsTerminal};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::Args;
use ctr_replay::fk::{FkConfig, run_fk};

use super::load_tube_set;

#[derive(Debug, Args)]
pub struct FkArgs {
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
        let tube_set = load_tube_set(&args.tube_set)?;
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

/// Run `ctr-replay fk`.
pub fn run(args: &FkArgs) -> anyhow::Result<ExitCode> {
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
