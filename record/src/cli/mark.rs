//! `ctr-record mark`: a copy of a recording with phase events added afterwards (a real
//! session's phases, when the operator did not mark them live). The input is never edited.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::Args;
use ctr_formats::events::EventKind;
use ctr_formats::{Mark, SessionReader, WriteSettings};

/// Arguments of `ctr-record mark`.
#[derive(Debug, Args)]
#[command(
    after_help = "Events: background_start, insertion, calibration_start, \
calibration_point, calibration_end, navigation_start, manipulation_start, session_end (the \
bench's names; the replayer and the report take their phases from them).\n\nExample:\n  \
ctr-record mark lab.mcap lab.marked.mcap --event navigation_start --at 12.5 \
--event manipulation_start --at 40"
)]
pub struct MarkCli {
    /// The recording (only read).
    input: PathBuf,
    /// The copy to write, with the events added on /session/event.
    output: PathBuf,
    /// An event to add; give one --at per --event, in the same order.
    #[arg(long = "event", value_name = "NAME", required = true)]
    events: Vec<String>,
    /// When the event happened: seconds after the session's start (its `session` metadata's
    /// start time, else its first message).
    #[arg(
        long = "at",
        value_name = "SECONDS",
        required = true,
        allow_negative_numbers = true
    )]
    at_s: Vec<f64>,
    /// The events' detail text.
    #[arg(long, default_value = "marked afterwards with ctr-record mark")]
    detail: String,
    /// Replace the output file if it exists.
    #[arg(long)]
    force: bool,
}

/// The marks asked for, checked against the session's span `[start, end]` (ns).
fn marks(a: &MarkCli, start_nanos: u64, end_nanos: u64) -> anyhow::Result<Vec<Mark>> {
    if a.events.len() != a.at_s.len() {
        bail!(
            "{} --event but {} --at: give one --at per --event",
            a.events.len(),
            a.at_s.len()
        );
    }
    let span_s = end_nanos.saturating_sub(start_nanos) as f64 * 1e-9;
    a.events
        .iter()
        .zip(&a.at_s)
        .map(|(name, &at)| {
            let kind = EventKind::from_name(name)
                .filter(|k| !matches!(k, EventKind::DeviceLost | EventKind::DeviceBack))
                .with_context(|| {
                    let known: Vec<&str> = EventKind::ALL
                        .iter()
                        .filter(|k| k.starts().is_some() || **k == EventKind::CalibrationPoint)
                        .map(|k| k.name())
                        .collect();
                    format!(
                        "--event {name}: not a session event; known: {}",
                        known.join(", ")
                    )
                })?;
            if !(at.is_finite() && (0.0..=span_s).contains(&at)) {
                bail!("--at {at}: the session runs from 0 to {span_s:.3} s");
            }
            Ok(Mark {
                kind,
                time_nanos: start_nanos + (at * 1e9).round() as u64,
                detail: a.detail.clone(),
            })
        })
        .collect()
}

/// Run `ctr-record mark`.
pub fn run(a: MarkCli) -> anyhow::Result<ExitCode> {
    if a.output.exists() && !a.force {
        bail!("{} exists; pass --force to replace it", a.output.display());
    }
    let reader =
        SessionReader::open(&a.input).with_context(|| format!("reading {}", a.input.display()))?;
    let (Some(start), Some(end)) = (
        ctr_formats::session_start_nanos(&reader),
        reader.info().end_time_nanos,
    ) else {
        bail!("{}: the file has no messages", a.input.display());
    };
    let marks = marks(&a, start, end)?;
    drop(reader);
    let written = ctr_formats::add_events(&a.input, &a.output, &WriteSettings::default(), &marks)
        .with_context(|| {
        format!("marking {} into {}", a.input.display(), a.output.display())
    })?;
    for m in &marks {
        println!(
            "{:>10.3} s  {}",
            (m.time_nanos - start) as f64 * 1e-9,
            m.kind.name()
        );
    }
    println!(
        "wrote {} ({written} messages, {} events added)",
        a.output.display(),
        marks.len()
    );
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use clap::Parser;

    use super::super::{Cli, Command};
    use super::*;

    fn parse(args: &[&str]) -> Result<MarkCli, clap::Error> {
        let argv = ["ctr-record", "mark"].iter().chain(args);
        match Cli::try_parse_from(argv)?.command {
            Command::Mark(a) => Ok(a),
            other => panic!("not mark: {other:?}"),
        }
    }

    #[test]
    fn events_pair_with_times_inside_the_session() {
        let a = parse(&[
            "in.mcap",
            "out.mcap",
            "--event",
            "navigation_start",
            "--at",
            "1.5",
            "--event",
            "session_end",
            "--at",
            "10",
        ])
        .unwrap();
        let m = marks(&a, 1_000, 1_000 + 10_000_000_000).unwrap();
        assert_eq!(m[0].kind, EventKind::NavigationStart);
        assert_eq!(m[0].time_nanos, 1_000 + 1_500_000_000);
        assert_eq!(m[1].time_nanos, 1_000 + 10_000_000_000);
        let err = |args: &[&str]| {
            marks(&parse(args).unwrap(), 0, 5_000_000_000)
                .unwrap_err()
                .to_string()
        };
        let e = err(&["i", "o", "--event", "navigation_start", "--at", "6"]);
        assert!(e.contains("--at 6") && e.contains("5.000 s"), "{e}");
        let e = err(&["i", "o", "--event", "navigation_start", "--at", "-1"]);
        assert!(e.contains("--at -1"), "{e}");
        let e = err(&["i", "o", "--event", "navigation", "--at", "1"]);
        assert!(
            e.contains("--event navigation") && e.contains("navigation_start"),
            "{e}"
        );
        let e = err(&["i", "o", "--event", "device_lost", "--at", "1"]);
        assert!(e.contains("not a session event"), "{e}");
        let e = err(&[
            "i",
            "o",
            "--event",
            "session_end",
            "--event",
            "insertion",
            "--at",
            "1",
        ]);
        assert!(e.contains("2 --event but 1 --at"), "{e}");
        assert!(parse(&["i", "o", "--at", "1"]).is_err());
    }
}
