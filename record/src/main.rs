//! `ctr-record`: the thin command-line layer over the `ctr_record` library.

mod cli;

fn main() -> std::process::ExitCode {
    ctr_cli_support::main::<cli::Cli>("ctr-record", cli::run)
}
