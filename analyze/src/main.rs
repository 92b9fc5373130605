//! `ctr-analyze`: the thin command-line layer over the `ctr_analyze` library.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(err) => {
            eprintln!(
                "ctr-analyze: error: {}",
                ctr_formats::error_chain(err.as_ref())
            );
            ExitCode::from(2)
        }
    }
}
