//! `ctr-record recover`: rewrite a truncated recording into a complete file.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use ctr_formats::{ChunkCompression, WriteSettings};

/// Arguments of `ctr-record recover`.
#[derive(Debug, Args)]
pub struct RecoverCli {
    /// The truncated MCAP file (never written to).
    input: PathBuf,
    /// Where to write the recovered file.
    output: PathBuf,
    /// Chunk compression of the output.
    #[arg(long, default_value = "zstd", value_parser = ["zstd", "lz4", "none"])]
    compression: String,
    /// Replace the output file if it exists.
    #[arg(long)]
    force: bool,
}

/// Run `ctr-record recover`.
pub fn run(a: RecoverCli) -> anyhow::Result<ExitCode> {
    if a.output.exists() && !a.force {
        anyhow::bail!("{} exists; pass --force to replace it", a.output.display());
    }
    let compression: ChunkCompression = a.compression.parse().map_err(anyhow::Error::msg)?;
    let settings = WriteSettings {
        compression,
        ..WriteSettings::default()
    };
    let report = ctr_formats::recover(&a.input, &a.output, &settings).with_context(|| {
        format!(
            "recovering {} into {}",
            a.input.display(),
            a.output.display()
        )
    })?;
    println!("{report}");
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use clap::Parser;
    use clap::error::ErrorKind;

    use super::super::{Cli, Command};
    use super::*;

    fn parse(args: &[&str]) -> Result<RecoverCli, clap::Error> {
        let argv = ["ctr-record", "recover"].iter().chain(args);
        match Cli::try_parse_from(argv)?.command {
            Command::Recover(a) => Ok(a),
            other => panic!("not recover: {other:?}"),
        }
    }

    #[test]
    fn defaults_and_options() {
        let a = parse(&["in.mcap", "out.mcap"]).unwrap();
        assert_eq!(
            (a.input, a.output),
            (PathBuf::from("in.mcap"), PathBuf::from("out.mcap"))
        );
        assert_eq!(a.compression, "zstd");
        assert!(!a.force);
        let a = parse(&["in.mcap", "out.mcap", "--compression", "none", "--force"]).unwrap();
        assert_eq!(a.compression, "none");
        assert!(a.force);
    }

    #[test]
    fn bad_arguments_are_refused() {
        let kind = |args: &[&str]| parse(args).unwrap_err().kind();
        assert_eq!(kind(&["in.mcap"]), ErrorKind::MissingRequiredArgument);
        assert_eq!(
            kind(&["in.mcap", "out.mcap", "--compression", "bz2"]),
            ErrorKind::InvalidValue
        );
        assert_eq!(kind(&["a", "b", "c"]), ErrorKind::UnknownArgument);
    }
}
