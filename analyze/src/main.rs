//! `ctr-analyze`: the thin command-line layer over the `ctr_analyze` library. It has no subcommands
//! yet; it says so rather than pretending.

use std::process::ExitCode;

use clap::Parser;

/// Segments camera images and computes pixel shape errors for CTR sessions.
///
/// No subcommands are built yet; see the README for what the toolchain does today.
#[derive(Debug, Parser)]
#[command(name = "ctr-analyze", version, about)]
struct Cli {}

fn main() -> ExitCode {
    let _ = Cli::parse();
    eprintln!("ctr-analyze: no subcommands are built yet (see README.md); try --help");
    ExitCode::from(2)
}
