//! `ctr-replay`: the thin command-line layer over the `ctr_replay` library.

mod cli;

fn main() -> std::process::ExitCode {
    ctr_cli_support::main::<cli::Cli>("ctr-replay", cli::run)
}
