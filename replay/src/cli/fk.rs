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
            if ctr_cli_support::is_broken_pipe(&source) =>
        {
            return Ok(ExitCode::SUCCESS);
        }
        Err(e) => {
            return Err(super::in_flags(e, |setting| {
                (setting == "samples").then(|| format!("--samples {}", args.samples))
            }));
        }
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

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use crate::cli::{Cli, Command};

    fn parse(args: &[&str]) -> Result<FkArgs, clap::Error> {
        let mut all = vec!["ctr-replay", "fk"];
        all.extend_from_slice(args);
        match Cli::try_parse_from(all)?.command {
            Command::Fk(a) => Ok(a),
            other => panic!("not fk: {other:?}"),
        }
    }

    #[test]
    fn defaults() {
        let a = parse(&["--tube-set", "1"]).unwrap();
        assert_eq!(a.tube_set, "1");
        assert_eq!(a.joints, None);
        assert_eq!(a.samples, 21);
        assert_eq!(a.min_gap_mm, ctr_robot::JointLimits::DEFAULT_MIN_GAP_MM);
        let a = parse(&["--tube-set", "2", "--joints", "-", "--samples", "5"]).unwrap();
        assert_eq!(a.joints.as_deref(), Some(std::path::Path::new("-")));
        assert_eq!(a.samples, 5);
    }

    #[test]
    fn errors() {
        use clap::error::ErrorKind;
        let kind = |args: &[&str]| parse(args).unwrap_err().kind();
        assert_eq!(kind(&[]), ErrorKind::MissingRequiredArgument);
        assert_eq!(
            kind(&["--tube-set", "1", "--samples", "many"]),
            ErrorKind::ValueValidation
        );
        assert_eq!(
            kind(&["--tube-set", "1", "--samples", "-3"]),
            ErrorKind::UnknownArgument
        );
        assert_eq!(
            kind(&["--tube-set", "1", "--rows", "3"]),
            ErrorKind::UnknownArgument
        );
        // Values clap accepts but the configuration refuses.
        let err = FkConfig::try_from(&parse(&["--tube-set", "1", "--samples", "1"]).unwrap())
            .unwrap_err();
        assert!(err.to_string().contains("--samples 1"), "{err}");
        let err = FkConfig::try_from(&parse(&["--tube-set", "1", "--min-gap-mm", "nan"]).unwrap())
            .unwrap_err();
        assert!(err.to_string().contains("--min-gap-mm"), "{err}");
        let err =
            FkConfig::try_from(&parse(&["--tube-set", "/no/such/set.toml"]).unwrap()).unwrap_err();
        assert!(format!("{err:#}").contains("/no/such/set.toml"), "{err:#}");
    }
}
