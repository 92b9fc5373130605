//! `ctr-record`: the thin command-line layer over the `ctr_record` library. It has no subcommands
//! yet; it says so rather than pretending.

use std::process::ExitCode;

use clap::Parser;

/// Records teleoperated CTR sessions into MCAP.
///
/// No subcommands are built yet; see the README for what the toolchain does today.
#[derive(Debug, Parser)]
#[command(name = "ctr-record", version, about)]
struct Cli {}

fn main() -> ExitCode {
    let _ = Cli::parse();
    eprintln!("ctr-record: no subcommands are built yet (see README.md); try --help");
    ExitCode::from(2)
}
