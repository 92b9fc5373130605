//! Command-line arguments of `ctr-record` and dispatch to one module per subcommand.

mod info;
mod mark;
mod probe;
mod recover;
mod session;
mod sim;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Records teleoperated CTR sessions into MCAP files that ROS 2 tools and Foxglove open as they
/// are (profile ros2, schemas ros2msg, messages cdr).
#[derive(Debug, Parser)]
#[command(name = "ctr-record", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Record a session on the simulated phantom bench (robot model, controller, operator, EM
    /// tracker and two cameras).
    Sim(sim::SimCli),
    /// Record a real phantom session from the lab's devices, as LAB.toml lists them (NDI
    /// trackers over their serial ports, ROS 2 topics over DDS).
    Session(session::SessionCli),
    /// Check the lab's devices before a session: the serial ports, and each source of a
    /// LAB.toml asked once (NDI firmware and port handles, the ROS 2 topics seen).
    Probe(probe::ProbeCli),
    /// Print a recording's topics, types, counts, rates and metadata, and check its chunks.
    ///
    /// Every chunk is decompressed and its CRC checked (`--no-verify` skips this); damaged
    /// chunks are listed with the time range and the messages per topic they held, and other
    /// records that could not be used (a damaged summary, say) are named. Exit status: 0 when
    /// nothing is damaged (a truncated file, which `recover` completes, included), 1 when
    /// something is, 2 on an error (not a file, not MCAP).
    Info(info::InfoCli),
    /// Rewrite a truncated recording (after a crash) into a complete file.
    Recover(recover::RecoverCli),
    /// Write a copy of a recording with phase events added (the operator's marks, made
    /// afterwards); the input is never edited.
    Mark(mark::MarkCli),
}

/// Run the chosen subcommand.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Sim(a) => sim::run(a),
        Command::Session(a) => session::run(a),
        Command::Probe(a) => probe::run(a),
        Command::Info(a) => info::run(a),
        Command::Recover(a) => recover::run(a),
        Command::Mark(a) => mark::run(a),
    }
}

/// An existing output, named with the flag that replaces it.
fn output_exists(path: &std::path::Path) -> anyhow::Error {
    anyhow::anyhow!(
        "--out {} exists; pass --force to replace it",
        path.display()
    )
}

/// After a recording: the per-channel table, the file written (`stopped_early`: say it was
/// cut short, and complete), drops and source errors on stderr; exit status 1 if a source
/// failed.
fn summary(report: &ctr_record::RecordingReport, stopped_early: bool) -> ExitCode {
    for l in ctr_record::status::StatusDisplay::table(&report.snapshot, None, "recorded") {
        eprintln!("{l}");
    }
    let dropped: u64 = report.snapshot.channels.iter().map(|c| c.dropped).sum();
    eprintln!(
        "wrote {}{}{}",
        report.path.display(),
        if stopped_early {
            " (stopped early; the file is complete)"
        } else {
            ""
        },
        if dropped > 0 {
            format!("; {dropped} messages dropped (counted in recording_stats)")
        } else {
            String::new()
        },
    );
    for e in &report.source_errors {
        eprintln!("ctr-record: source error: {e}");
    }
    if report.source_errors.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;
    use clap::error::ErrorKind;

    use super::Cli;

    #[test]
    fn a_subcommand_is_required_and_must_exist() {
        let kind = |args: &[&str]| Cli::try_parse_from(args).unwrap_err().kind();
        assert_eq!(
            kind(&["ctr-record"]),
            ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
        );
        assert_eq!(kind(&["ctr-record", "play"]), ErrorKind::InvalidSubcommand);
        assert_eq!(kind(&["ctr-record", "--help"]), ErrorKind::DisplayHelp);
        assert_eq!(
            kind(&["ctr-record", "--version"]),
            ErrorKind::DisplayVersion
        );
    }
}
