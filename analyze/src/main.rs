//! `ctr-analyze`: the thin command-line layer over the `ctr_analyze` library (its arguments
//! and printing are in `cli/`).

mod cli;

fn main() -> std::process::ExitCode {
    ctr_cli_support::main::<cli::Cli>("ctr-analyze", cli::run)
}
