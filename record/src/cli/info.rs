//! `ctr-record info`: what a recording holds: topics, types, counts, rates, metadata and
//! attachments, whether the file is truncated, and (unless `--no-verify`) which chunks are
//! damaged, with what they held; the exit status is 1 when a chunk is damaged.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use ctr_cli_support::{emit, outln};
use ctr_formats::read::Damage;
use ctr_formats::{AttachmentInfo, ChannelInfo, DamagedChunk, SessionReader};
use serde_json::json;

/// Arguments of `ctr-record info`.
#[derive(Debug, Args)]
pub struct InfoCli {
    /// The MCAP file.
    file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Print metadata values in full (long values such as TOML texts are abbreviated).
    #[arg(long)]
    full: bool,
    /// Do not check the chunks (by default every chunk is decompressed and its CRC checked,
    /// and damaged ones are listed with the time range and messages they held).
    #[arg(long)]
    no_verify: bool,
}

/// `YYYY-MM-DDTHH:MM:SS.mmmZ` for nanoseconds since the Unix epoch.
pub fn utc(nanos: u64) -> String {
    let secs = nanos / 1_000_000_000;
    let ms = (nanos / 1_000_000) % 1000;
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{ms:03}Z",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

fn abbreviate(v: &str, full: bool) -> String {
    let lines = v.lines().count();
    if full || (lines <= 1 && v.len() <= 100) {
        return v.to_owned();
    }
    let first: String = v.lines().next().unwrap_or("").chars().take(60).collect();
    format!(
        "{first} … ({lines} lines, {} bytes; --full shows it)",
        v.len()
    )
}

/// Messages per second between the first and last log time (0 for fewer than two).
fn rate_hz(count: u64, first_nanos: u64, last_nanos: u64) -> f64 {
    if count > 1 && last_nanos > first_nanos {
        (count - 1) as f64 / ((last_nanos - first_nanos) as f64 * 1e-9)
    } else {
        0.0
    }
}

/// Run `ctr-record info`.
pub fn run(a: InfoCli) -> anyhow::Result<ExitCode> {
    let reader =
        SessionReader::open(&a.file).with_context(|| format!("reading {}", a.file.display()))?;
    let damaged = (!a.no_verify).then(|| reader.damaged_chunks());
    let text = if a.json {
        format!(
            "{}\n",
            serde_json::to_string_pretty(&json_report(&reader, &a.file, damaged))?
        )
    } else {
        text_report(&reader, &a.file, a.full, damaged)
    };
    emit(&text)?;
    let other_damage = other_damage(&reader).next().is_some();
    Ok(if other_damage || damaged.is_some_and(|d| !d.is_empty()) {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The records other than chunks that could not be used (a summary, a metadata record); the
/// damaged chunks are [`SessionReader::damaged_chunks`].
fn other_damage(reader: &SessionReader) -> impl Iterator<Item = &Damage> {
    reader.info().damaged.iter().filter(|d| d.record != "chunk")
}

fn damaged_json(d: &DamagedChunk) -> serde_json::Value {
    json!({
        "offset": d.offset, "reason": d.reason,
        "start_time_nanos": d.start_time_nanos, "end_time_nanos": d.end_time_nanos,
        "messages": d.messages,
    })
}

/// `--json`: the file, its topics with counts and rates, metadata, attachments, truncation,
/// and the damaged chunks (`null` with `--no-verify`).
fn json_report(
    reader: &SessionReader,
    file: &Path,
    damaged: Option<&[DamagedChunk]>,
) -> serde_json::Value {
    let info = reader.info();
    let topics: Vec<_> = info
        .channels
        .iter()
        .map(|c| {
            json!({
                "topic": c.topic, "type": c.type_name, "count": c.message_count,
                "rate_hz": rate_hz(c.message_count, c.first_log_time_nanos, c.last_log_time_nanos),
                "first_log_time_nanos": c.first_log_time_nanos,
                "last_log_time_nanos": c.last_log_time_nanos,
            })
        })
        .collect();
    let metadata: serde_json::Map<String, serde_json::Value> = info
        .metadata
        .iter()
        .map(|(n, m)| (n.clone(), json!(m)))
        .collect();
    let attachments: Vec<_> = info
        .attachments
        .iter()
        .map(|x| json!({"name": x.name, "media_type": x.media_type, "bytes": x.len}))
        .collect();
    let truncation = reader.truncation().map(|t| {
        json!({"bytes_readable": t.bytes_readable, "bytes_total": t.bytes_total, "reason": t.reason})
    });
    json!({
        "file": file.display().to_string(),
        "profile": info.profile, "library": info.library,
        "chunks": info.chunk_count,
        "topics": topics, "metadata": metadata, "attachments": attachments,
        "truncated": truncation,
        "damaged_chunks": damaged.map(|d| d.iter().map(damaged_json).collect::<Vec<_>>()),
        "damaged_records": other_damage(reader).map(|d| json!({
            "offset": d.offset, "record": d.record, "reason": d.reason,
        })).collect::<Vec<_>>(),
    })
}

/// The text report: the summary lines, the topic table, metadata, attachments.
fn text_report(
    reader: &SessionReader,
    file: &Path,
    full: bool,
    damaged: Option<&[DamagedChunk]>,
) -> String {
    let mut text = String::new();
    summary_lines(&mut text, reader, file);
    damage_lines(&mut text, reader, damaged);
    topic_table(&mut text, &reader.info().channels);
    metadata_lines(&mut text, &reader.info().metadata, full);
    attachment_lines(&mut text, &reader.info().attachments);
    text
}

/// File and size, profile, library and chunks, start and duration, truncation.
fn summary_lines(text: &mut String, reader: &SessionReader, file: &Path) {
    let info = reader.info();
    let size = std::fs::metadata(file).map(|m| m.len()).unwrap_or(0);
    outln!(
        text,
        "file:     {} ({:.1} MB)",
        file.display(),
        size as f64 / 1e6
    );
    outln!(
        text,
        "profile:  {}   library: {}   chunks: {}",
        info.profile,
        info.library,
        info.chunk_count
    );
    let first = info
        .channels
        .iter()
        .filter(|c| c.message_count > 0)
        .map(|c| c.first_log_time_nanos)
        .min();
    let last = info.channels.iter().map(|c| c.last_log_time_nanos).max();
    if let (Some(f), Some(l)) = (first, last) {
        outln!(
            text,
            "start:    {}   duration: {:.3} s",
            utc(f),
            l.saturating_sub(f) as f64 * 1e-9
        );
    }
    if let Some(t) = reader.truncation() {
        outln!(
            text,
            "TRUNCATED: {} of {} bytes readable ({}); `ctr-record recover` rewrites it",
            t.bytes_readable,
            t.bytes_total,
            t.reason
        );
    }
}

/// The damaged chunks, one line each with the time range and the messages it held; or that
/// the chunks were not checked.
fn damage_lines(text: &mut String, reader: &SessionReader, damaged: Option<&[DamagedChunk]>) {
    // Other records that could not be used (a summary, a metadata record): read around.
    for d in other_damage(reader) {
        outln!(
            text,
            "DAMAGED:  {d}; the rest of the file was read without it"
        );
    }
    let Some(damaged) = damaged else {
        outln!(text, "chunks:   not checked (--no-verify)");
        return;
    };
    if damaged.is_empty() {
        return;
    }
    let lost: u64 = damaged.iter().map(DamagedChunk::message_count).sum();
    outln!(
        text,
        "DAMAGED:  {} of {} chunks cannot be read; their {lost} messages are lost (the counts \
         below include them). `ctr-record recover` rewrites the rest; `ctr-replay bag` and \
         `ctr-analyze report` skip them",
        damaged.len(),
        reader.info().chunk_count
    );
    let start = reader.info().start_time_nanos;
    for d in damaged {
        let when = start
            .and_then(|s| d.span_s(s))
            .unwrap_or_else(|| "time range unknown".into());
        let held = d
            .topic_counts()
            .unwrap_or_else(|| "messages unknown (its index is lost too)".into());
        outln!(
            text,
            "  chunk at offset {}, {when}: {held} ({})",
            d.offset,
            d.reason
        );
    }
}

/// One row per topic: topic, type, messages, rate.
fn topic_table(text: &mut String, channels: &[ChannelInfo]) {
    let tw = channels
        .iter()
        .map(|c| c.topic.len())
        .max()
        .unwrap_or(5)
        .max(5);
    let yw = channels
        .iter()
        .map(|c| c.type_name.len())
        .max()
        .unwrap_or(4)
        .max(4);
    outln!(
        text,
        "\n{:tw$}  {:yw$}  {:>9}  {:>9}",
        "topic",
        "type",
        "messages",
        "rate Hz"
    );
    for c in channels {
        outln!(
            text,
            "{:tw$}  {:yw$}  {:>9}  {:>9.2}",
            c.topic,
            c.type_name,
            c.message_count,
            rate_hz(
                c.message_count,
                c.first_log_time_nanos,
                c.last_log_time_nanos
            )
        );
    }
}

/// Each metadata record with its entries (long values abbreviated unless `full`).
fn metadata_lines(text: &mut String, metadata: &[(String, BTreeMap<String, String>)], full: bool) {
    for (name, entries) in metadata {
        outln!(text, "\nmetadata `{name}`:");
        for (k, v) in entries {
            outln!(text, "  {k} = {}", abbreviate(v, full));
        }
    }
}

/// The attachments, if any.
fn attachment_lines(text: &mut String, attachments: &[AttachmentInfo]) {
    if !attachments.is_empty() {
        outln!(text, "\nattachments:");
        for x in attachments {
            outln!(text, "  {} ({}, {} bytes)", x.name, x.media_type, x.len);
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use clap::Parser;
    use clap::error::ErrorKind;

    use super::super::{Cli, Command};
    use super::*;

    fn parse(args: &[&str]) -> Result<InfoCli, clap::Error> {
        let argv = ["ctr-record", "info"].iter().chain(args);
        match Cli::try_parse_from(argv)?.command {
            Command::Info(a) => Ok(a),
            other => panic!("not info: {other:?}"),
        }
    }

    #[test]
    fn defaults_and_options() {
        let a = parse(&["f.mcap"]).unwrap();
        assert_eq!(a.file, PathBuf::from("f.mcap"));
        assert!(!a.json && !a.full && !a.no_verify);
        let a = parse(&["f.mcap", "--json", "--full", "--no-verify"]).unwrap();
        assert!(a.json && a.full && a.no_verify);
    }

    #[test]
    fn bad_arguments_are_refused() {
        let kind = |args: &[&str]| parse(args).unwrap_err().kind();
        assert_eq!(kind(&[]), ErrorKind::MissingRequiredArgument);
        assert_eq!(kind(&["f.mcap", "--yaml"]), ErrorKind::UnknownArgument);
        assert_eq!(kind(&["f.mcap", "--json=yes"]), ErrorKind::TooManyValues);
    }

    #[test]
    fn rates_need_two_messages_apart() {
        assert_eq!(rate_hz(0, 0, 0), 0.0);
        assert_eq!(rate_hz(1, 5, 5), 0.0);
        assert_eq!(rate_hz(11, 0, 1_000_000_000), 10.0);
    }

    #[test]
    fn long_values_are_abbreviated_unless_full() {
        let toml = "a = 1\nb = 2\n";
        assert_eq!(abbreviate("short", false), "short");
        assert_eq!(
            abbreviate(toml, false),
            "a = 1 … (2 lines, 12 bytes; --full shows it)"
        );
        assert_eq!(abbreviate(toml, true), toml);
    }

    #[test]
    fn utc_formats_known_instants() {
        assert_eq!(utc(0), "1970-01-01T00:00:00.000Z");
        // 2026-12-14T22:01:00Z
        assert_eq!(utc(1_797_285_660_000_000_000), "2026-12-14T22:01:00.000Z");
        assert_eq!(utc(951_782_400_500_000_000), "2000-02-29T00:00:00.500Z");
    }
}
