//! [`add_events`]: a copy of a session file with session events added afterwards (the
//! operator's phase marks of a real session, `ctr-record mark`). The input is only read. The
//! copy has the input's profile, schemas, channels (same ids), metadata, attachments and every
//! message byte for byte; the new events go to `/session/event` (a channel added when the file
//! has none) among the other messages in log-time order.

use std::path::Path;

use mcap::records::MessageHeader;

use crate::error::{FormatsError, Result};
use crate::events::EventKind;
use crate::msgs::{Header, RosMessage, SessionEvent};
use crate::read::SessionReader;
use crate::recover::{same_file, start_copy};
use crate::schema::SCHEMA_ENCODING;
use crate::topics::SESSION_EVENT;
use crate::write::WriteSettings;

/// One event to add.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mark {
    /// What happened.
    pub kind: EventKind,
    /// When: its log and publish time (ns since 1970, the file's clock).
    pub time_nanos: u64,
    /// The event's detail text.
    pub detail: String,
}

/// The start of `reader`'s session: the `session` metadata's start time, else its first
/// message's log time.
pub fn session_start_nanos(reader: &SessionReader) -> Option<u64> {
    reader
        .session_metadata()
        .and_then(|m| m.ok())
        .map(|m| m.start_time_nanos)
        .filter(|t| *t > 0)
        .or(reader.info().start_time_nanos)
}

/// Writes `input` with `marks` added to `output` (another file); the number of messages written.
///
/// # Errors
///
/// `output` is `input`; `input` cannot be read or is damaged (recover it first); its
/// `/session/event` channel has another type; `output` cannot be written.
pub fn add_events(
    input: &Path,
    output: &Path,
    settings: &WriteSettings,
    marks: &[Mark],
) -> Result<u64> {
    settings.validate()?;
    if same_file(input, output)? {
        return Err(FormatsError::SamePath {
            path: input.to_owned(),
        });
    }
    let reader = SessionReader::open(input)?;
    let bad = |reason: String| FormatsError::BadInput {
        file: input.to_owned(),
        reason,
    };
    if let Some(t) = reader.truncation() {
        return Err(bad(format!(
            "the file is damaged ({}); run `ctr-record recover` on it first",
            t.reason
        )));
    }
    let layout = reader.layout();
    let existing = layout.channels.iter().find(|c| c.topic == SESSION_EVENT);
    if let Some(c) = existing {
        let schema = layout.schemas.get(&c.schema_id).map(|s| s.name.as_str());
        if schema != Some(SessionEvent::TYPE_NAME) {
            return Err(bad(format!(
                "{SESSION_EVENT} has type {}, not {}",
                schema.unwrap_or("(none)"),
                SessionEvent::TYPE_NAME
            )));
        }
    }
    let context = output.display().to_string();
    let mcap_err = |what: &str| {
        let context = format!("{what} {context}");
        move |e| FormatsError::mcap(context, e)
    };
    let mut w = start_copy(&reader, output, settings)?;
    let channel_id = match existing {
        Some(c) => c.id,
        None => {
            let schema_id = match layout
                .schemas
                .values()
                .find(|s| s.name == SessionEvent::TYPE_NAME)
            {
                Some(s) => s.id,
                None => {
                    let id = layout.schemas.keys().max().map_or(1, |m| m + 1);
                    let text =
                        crate::schema::schema_text(SessionEvent::TYPE_NAME).unwrap_or_default();
                    w.add_schema_with_id(
                        id,
                        SessionEvent::TYPE_NAME,
                        SCHEMA_ENCODING,
                        text.as_bytes(),
                    )
                    .map_err(mcap_err("writing schemas to"))?;
                    id
                }
            };
            let id = layout
                .channels
                .iter()
                .map(|c| c.id)
                .max()
                .map_or(0, |m| m + 1);
            w.add_channel_with_id(id, schema_id, SESSION_EVENT, "cdr", &Default::default())
                .map_err(mcap_err("writing channels to"))?;
            id
        }
    };
    let mut sequence = layout
        .stats
        .get(&channel_id)
        .map_or(0, |s| u32::try_from(s.count).unwrap_or(u32::MAX));
    let mut pending: Vec<(MessageHeader, Vec<u8>)> = Vec::with_capacity(marks.len());
    for m in marks {
        let msg = SessionEvent {
            header: Header::new(m.time_nanos, ""),
            event: m.kind.name().to_owned(),
            detail: m.detail.clone(),
        };
        sequence = sequence.saturating_add(1);
        pending.push((
            MessageHeader {
                channel_id,
                sequence,
                log_time: m.time_nanos,
                publish_time: m.time_nanos,
            },
            crate::encode(&msg)?,
        ));
    }
    pending.sort_by_key(|(h, _)| h.log_time);
    let mut pending = pending.into_iter().peekable();
    let mut written = 0u64;
    let mut failure = None;
    reader.for_each_message(None, &mut |m| {
        if failure.is_some() {
            return;
        }
        while let Some((h, data)) = pending.next_if(|(h, _)| h.log_time <= m.header.log_time) {
            if let Err(e) = w.write_to_known_channel(&h, &data) {
                failure = Some(e);
                return;
            }
            written += 1;
        }
        match w.write_to_known_channel(&m.header, &m.data) {
            Ok(()) => written += 1,
            Err(e) => failure = Some(e),
        }
    })?;
    if let Some(e) = failure {
        return Err(FormatsError::mcap(
            format!("writing messages to {context}"),
            e,
        ));
    }
    for (h, data) in pending {
        w.write_to_known_channel(&h, &data)
            .map_err(mcap_err("writing messages to"))?;
        written += 1;
    }
    w.finish().map_err(mcap_err("finishing"))?;
    Ok(written)
}
