//! `SessionWriter`: writes session MCAP files as `ros2 bag record` does (profile `ros2`,
//! `ros2msg` schemas, `cdr` messages, chunked with CRCs), with per-channel sequence numbers and
//! explicit chunk closing for crash safety.
//!
//! Schema and channel records go into chunks (as the mcap writers do); the chunk holding newly
//! added channels is closed and flushed before the first message after them, so a crash never
//! leaves messages whose channel is lost.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use crate::cdr;
use crate::error::{FormatsError, Result};
use crate::msgs::RosMessage;
use crate::schema::{self, SCHEMA_ENCODING};

mod settings;

pub use settings::{ChunkCompression, WriteSettings};

/// The MCAP profile of session files.
pub const PROFILE: &str = "ros2";
/// The message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "cdr";
/// The `library` field of the MCAP header.
pub const LIBRARY: &str = concat!("ctr-formats ", env!("CARGO_PKG_VERSION"));

/// A channel of a [`SessionWriter`] (the MCAP channel id).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ChannelId(pub u16);

/// What [`SessionWriter::finish`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WriteSummary {
    /// Messages in the file.
    pub messages: u64,
    /// Messages per topic, in the order the channels were added.
    pub per_channel: Vec<(String, u64)>,
}

struct ChannelState {
    id: u16,
    topic: String,
    type_name: String,
    next_sequence: u32,
    count: u64,
}

/// Writes one session file.
pub struct SessionWriter<W: Write + Seek> {
    mcap: mcap::Writer<W>,
    context: String,
    schemas: BTreeMap<String, u16>,
    channels: Vec<ChannelState>,
    by_id: BTreeMap<u16, usize>,
    channels_pending: bool,
    scratch: Vec<u8>,
    messages: u64,
}

impl<W: Write + Seek> std::fmt::Debug for SessionWriter<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SessionWriter")
            .field("file", &self.context)
            .field(
                "channels",
                &self.channels.iter().map(|c| &c.topic).collect::<Vec<_>>(),
            )
            .field("messages", &self.messages)
            .finish()
    }
}

impl SessionWriter<BufWriter<File>> {
    /// Creates (truncates) `path` and starts a session file in it.
    pub fn create(path: &Path, settings: &WriteSettings) -> Result<Self> {
        settings.validate()?;
        let file = File::create(path).map_err(|e| FormatsError::io(path, e))?;
        Self::with_context(
            BufWriter::with_capacity(1 << 20, file),
            settings,
            path.display().to_string(),
        )
    }
}

impl<W: Write + Seek> SessionWriter<W> {
    /// Starts a session file in `w`.
    pub fn new(w: W, settings: &WriteSettings) -> Result<Self> {
        Self::with_context(w, settings, "<writer>".into())
    }

    fn with_context(w: W, settings: &WriteSettings, context: String) -> Result<Self> {
        settings.validate()?;
        let mcap = mcap::WriteOptions::new()
            .profile(PROFILE)
            .library(LIBRARY)
            .compression(settings.compression.to_mcap())
            .chunk_size(Some(settings.chunk_size_bytes))
            .compression_level(settings.compression.level())
            .calculate_chunk_crcs(true)
            .create(w)
            .map_err(|e| FormatsError::mcap(format!("starting {context}"), e))?;
        Ok(Self {
            mcap,
            context,
            schemas: BTreeMap::new(),
            channels: Vec::new(),
            by_id: BTreeMap::new(),
            channels_pending: false,
            scratch: Vec::new(),
            messages: 0,
        })
    }

    fn mcap_err(&self, what: &str) -> impl FnOnce(mcap::McapError) -> FormatsError + use<W> {
        let context = format!("{what} in {}", self.context);
        move |e| FormatsError::mcap(context, e)
    }

    /// Adds a channel for `topic` carrying `M` (its schema is written once per type).
    pub fn add_channel<M: RosMessage>(&mut self, topic: &str) -> Result<ChannelId> {
        self.add_channel_for_type(topic, M::TYPE_NAME)
    }

    /// Adds a channel for `topic` carrying the registered type `type_name` (`pkg/msg/Type`).
    /// Adding the same topic with the same type again returns the same channel.
    pub fn add_channel_for_type(&mut self, topic: &str, type_name: &str) -> Result<ChannelId> {
        let unknown = || FormatsError::UnknownSchema {
            topic: topic.to_owned(),
            type_name: type_name.to_owned(),
            encoding: SCHEMA_ENCODING.to_owned(),
        };
        let (pkg, ty) = crate::dynamic::parse::split_type_name(type_name).ok_or_else(unknown)?;
        let ros_name = format!("{pkg}/msg/{ty}");
        if let Some(c) = self.channels.iter().find(|c| c.topic == topic) {
            if c.type_name == ros_name {
                return Ok(ChannelId(c.id));
            }
            return Err(FormatsError::TopicConflict {
                topic: topic.to_owned(),
                existing: c.type_name.clone(),
                requested: ros_name,
            });
        }
        let schema_id = match self.schemas.get(&ros_name) {
            Some(&id) => id,
            None => {
                let text = schema::schema_text(&ros_name).ok_or_else(unknown)?;
                let on_err = self.mcap_err("adding schema");
                let id = self
                    .mcap
                    .add_schema(&ros_name, SCHEMA_ENCODING, text.as_bytes())
                    .map_err(on_err)?;
                self.schemas.insert(ros_name.clone(), id);
                id
            }
        };
        let on_err = self.mcap_err(&format!("adding channel {topic}"));
        let id = self
            .mcap
            .add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(on_err)?;
        self.by_id.insert(id, self.channels.len());
        self.channels.push(ChannelState {
            id,
            topic: topic.to_owned(),
            type_name: ros_name,
            next_sequence: 0,
            count: 0,
        });
        self.channels_pending = true;
        Ok(ChannelId(id))
    }

    /// Encodes and writes `msg` on `ch`.
    pub fn write<M: RosMessage>(
        &mut self,
        ch: ChannelId,
        log_time_nanos: u64,
        publish_time_nanos: u64,
        msg: &M,
    ) -> Result<()> {
        let state = self.channel(ch)?;
        if state.type_name != M::TYPE_NAME {
            return Err(FormatsError::TypeMismatch {
                topic: state.topic.clone(),
                expected: state.type_name.clone(),
                found: M::TYPE_NAME.to_owned(),
            });
        }
        let sequence = state.next_sequence;
        let mut buf = std::mem::take(&mut self.scratch);
        let result = match cdr::encode_into(msg, &mut buf) {
            Ok(()) => self.write_encoded(ch, log_time_nanos, publish_time_nanos, &buf),
            Err(e) => {
                let topic = self
                    .channel(ch)
                    .map(|c| c.topic.clone())
                    .unwrap_or_default();
                Err(cdr::with_context(e, &topic, sequence))
            }
        };
        self.scratch = buf;
        result
    }

    /// Writes an already encoded CDR message on `ch` (same sequence counter as [`Self::write`]).
    pub fn write_encoded(
        &mut self,
        ch: ChannelId,
        log_time_nanos: u64,
        publish_time_nanos: u64,
        cdr: &[u8],
    ) -> Result<()> {
        let index = *self
            .by_id
            .get(&ch.0)
            .ok_or(FormatsError::UnknownChannel { id: ch.0 })?;
        if self.channels_pending {
            let on_err = self.mcap_err("closing the channel chunk");
            self.mcap.flush().map_err(on_err)?;
            self.channels_pending = false;
        }
        let sequence = self.channels[index].next_sequence;
        let header = mcap::records::MessageHeader {
            channel_id: ch.0,
            sequence,
            log_time: log_time_nanos,
            publish_time: publish_time_nanos,
        };
        let context = format!("writing {}", self.channels[index].topic);
        let on_err = self.mcap_err(&context);
        self.mcap
            .write_to_known_channel(&header, cdr)
            .map_err(on_err)?;
        let state = &mut self.channels[index];
        state.next_sequence = sequence.wrapping_add(1);
        state.count += 1;
        self.messages += 1;
        Ok(())
    }

    fn channel(&self, ch: ChannelId) -> Result<&ChannelState> {
        self.by_id
            .get(&ch.0)
            .map(|&i| &self.channels[i])
            .ok_or(FormatsError::UnknownChannel { id: ch.0 })
    }

    /// Writes a metadata record `name` (outside chunks; the open chunk is closed first).
    pub fn write_metadata(&mut self, name: &str, entries: &BTreeMap<String, String>) -> Result<()> {
        let on_err = self.mcap_err(&format!("writing metadata {name:?}"));
        self.mcap
            .write_metadata(&mcap::records::Metadata {
                name: name.to_owned(),
                metadata: entries.clone(),
            })
            .map_err(on_err)
    }

    /// Writes an attachment (outside chunks; the open chunk is closed first).
    pub fn attach(
        &mut self,
        name: &str,
        media_type: &str,
        log_time_nanos: u64,
        data: &[u8],
    ) -> Result<()> {
        let on_err = self.mcap_err(&format!("writing attachment {name:?}"));
        self.mcap
            .attach(&mcap::Attachment {
                log_time: log_time_nanos,
                create_time: log_time_nanos,
                name: name.to_owned(),
                media_type: media_type.to_owned(),
                data: std::borrow::Cow::Borrowed(data),
            })
            .map_err(on_err)
    }

    /// Closes the open chunk and flushes the underlying writer, so that everything written so
    /// far reaches the OS and survives the process being killed.
    pub fn end_chunk(&mut self) -> Result<()> {
        let on_err = self.mcap_err("closing a chunk");
        self.mcap.flush().map_err(on_err)?;
        self.channels_pending = false;
        Ok(())
    }

    /// Messages written so far.
    pub fn messages_written(&self) -> u64 {
        self.messages
    }

    /// Writes the summary and footer, flushes, and says what was written.
    pub fn finish(self) -> Result<WriteSummary> {
        self.finish_into_inner().map(|(summary, _)| summary)
    }

    /// Like [`Self::finish`], and hands back the underlying writer (e.g. a `Cursor`).
    pub fn finish_into_inner(mut self) -> Result<(WriteSummary, W)> {
        let on_err = self.mcap_err("finishing");
        self.mcap.finish().map_err(on_err)?;
        let summary = WriteSummary {
            messages: self.messages,
            per_channel: self
                .channels
                .iter()
                .map(|c| (c.topic.clone(), c.count))
                .collect(),
        };
        Ok((summary, self.mcap.into_inner()))
    }
}
