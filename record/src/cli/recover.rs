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
