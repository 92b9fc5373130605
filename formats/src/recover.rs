//! `recover`: rewrites a damaged or truncated session file (after a crash: header, complete
//! chunks, a partial chunk, no summary) into a complete MCAP file with the same profile,
//! schemas, channels (ids and order), metadata, attachments and every readable message with
//! its sequence and times, including the complete messages at the start of an incomplete
//! last chunk.

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::{FormatsError, Result};
use crate::read::{ReadOptions, SessionReader};
use crate::write::{LIBRARY, WriteSettings};

/// What [`recover`] kept and lost.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecoverReport {
    /// Messages written to the output.
    pub messages_kept: u64,
    /// Complete chunks read from the input.
    pub chunks_kept: u64,
    /// Of `messages_kept`, those read from an incomplete last chunk.
    pub messages_from_incomplete_chunk: u64,
    /// Input size (bytes).
    pub bytes_total: u64,
    /// Bytes after the last complete record of the input.
    pub bytes_lost: u64,
    /// Whether the input ended early.
    pub truncated: bool,
    /// Messages kept per topic, in channel order.
    pub per_topic: Vec<(String, u64)>,
    /// What was lost, in words.
    pub lost_note: String,
}

impl fmt::Display for RecoverReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "kept {} messages on {} topics from {} complete chunks",
            self.messages_kept,
            self.per_topic.len(),
            self.chunks_kept
        )?;
        if self.messages_from_incomplete_chunk > 0 {
            write!(
                f,
                " and {} from the incomplete last chunk",
                self.messages_from_incomplete_chunk
            )?;
        }
        write!(f, "; {}", self.lost_note)
    }
}

fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.canonicalize().ok()?,
        _ => std::env::current_dir().ok()?,
    };
    Some(parent.join(path.file_name()?))
}

/// A new file at `output` with `reader`'s profile, library, schemas, channels (same ids),
/// metadata and attachments, ready for its messages.
pub(crate) fn start_copy(
    reader: &SessionReader,
    output: &Path,
    settings: &WriteSettings,
) -> Result<mcap::Writer<BufWriter<File>>> {
    let layout = reader.layout();
    let context = output.display().to_string();
    let mcap_err = |what: &str| {
        let context = format!("{what} {context}");
        move |e| FormatsError::mcap(context, e)
    };
    let file = File::create(output).map_err(|e| FormatsError::io(output, e))?;
    let library = if layout.library.is_empty() {
        LIBRARY
    } else {
        &layout.library
    };
    let mut w = mcap::WriteOptions::new()
        .profile(layout.profile.as_str())
        .library(library)
        .compression(settings.compression.to_mcap())
        .chunk_size(Some(settings.chunk_size_bytes))
        .create(BufWriter::with_capacity(1 << 20, file))
        .map_err(mcap_err("starting"))?;

    for s in layout.schemas.values().filter(|s| s.id != 0) {
        w.add_schema_with_id(s.id, &s.name, &s.encoding, &s.data)
            .map_err(mcap_err("writing schemas to"))?;
    }
    for c in &layout.channels {
        let schema_id = if layout.schemas.contains_key(&c.schema_id) {
            c.schema_id
        } else {
            0
        };
        w.add_channel_with_id(c.id, schema_id, &c.topic, &c.message_encoding, &c.metadata)
            .map_err(mcap_err("writing channels to"))?;
    }
    for (name, entries) in &layout.metadata {
        w.write_metadata(&mcap::records::Metadata {
            name: name.clone(),
            metadata: entries.clone(),
        })
        .map_err(mcap_err("writing metadata to"))?;
    }
    for a in &layout.attachments {
        w.attach(&mcap::Attachment {
            log_time: a.log_time,
            create_time: a.create_time,
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            data: std::borrow::Cow::Borrowed(reader.attachment_bytes(a.data.clone())),
        })
        .map_err(mcap_err("writing attachments to"))?;
    }

    Ok(w)
}

/// Whether `output` names the same file as `input` (which exists).
pub(crate) fn same_file(input: &Path, output: &Path) -> Result<bool> {
    let input_resolved = input
        .canonicalize()
        .map_err(|e| FormatsError::io(input, e))?;
    Ok(resolved(output).is_some_and(|o| o == input_resolved))
}

/// Rewrites `input` into a complete file at `output` (which must be another file).
pub fn recover(input: &Path, output: &Path, settings: &WriteSettings) -> Result<RecoverReport> {
    settings.validate()?;
    if same_file(input, output)? {
        return Err(FormatsError::SamePath {
            path: input.to_owned(),
        });
    }
    let reader = SessionReader::open_with(
        input,
        ReadOptions {
            force_scan: true,
            ..ReadOptions::default()
        },
    )?;
    let layout = reader.layout();
    let context = output.display().to_string();
    let mcap_err = |what: &str| {
        let context = format!("{what} {context}");
        move |e| FormatsError::mcap(context, e)
    };

    let mut w = start_copy(&reader, output, settings)?;

    let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
    let mut orphans = 0u64;
    let mut failure = None;
    reader.for_each_message(None, &mut |m| {
        if failure.is_some() {
            return;
        }
        if !layout.channels.iter().any(|c| c.id == m.header.channel_id) {
            orphans += 1;
            return;
        }
        match w.write_to_known_channel(&m.header, &m.data) {
            Ok(()) => *counts.entry(m.header.channel_id).or_default() += 1,
            Err(e) => failure = Some(e),
        }
    })?;
    if let Some(e) = failure {
        return Err(FormatsError::mcap(
            format!("writing messages to {context}"),
            e,
        ));
    }
    w.finish().map_err(mcap_err("finishing"))?;
    drop(w);

    let messages_kept = counts.values().sum();
    let per_topic = layout
        .channels
        .iter()
        .map(|c| (c.topic.clone(), counts.get(&c.id).copied().unwrap_or(0)))
        .collect();
    let bytes_total = reader.info().file_size;
    let truncation = layout.truncation.as_ref();
    let bytes_lost = truncation.map_or(0, |t| t.bytes_lost());
    let mut notes = Vec::new();
    if let Some(t) = truncation {
        if layout.data_end_seen {
            notes.push(format!(
                "the summary section was incomplete ({}); no messages were lost",
                t.reason
            ));
        } else {
            notes.push(format!(
                "lost the last {bytes_lost} bytes ({}); how many messages they held is unknowable, \
                 as the file has no summary",
                t.reason
            ));
        }
    }
    for d in &layout.damaged {
        notes.push(format!("skipped the damaged {d}: its contents are lost"));
    }
    if orphans > 0 {
        notes.push(format!(
            "dropped {orphans} messages whose channel record was lost"
        ));
    }
    let lost_note = if notes.is_empty() {
        "nothing was lost".to_owned()
    } else {
        notes.join("; ")
    };
    Ok(RecoverReport {
        messages_kept,
        chunks_kept: layout.chunk_count,
        messages_from_incomplete_chunk: layout.partial_messages,
        bytes_total,
        bytes_lost,
        truncated: truncation.is_some(),
        per_topic,
        lost_note,
    })
}
