//! The recording pipeline: one thread per source, a bounded queue per source, and the writer on
//! the calling thread, which closes a chunk at least every `chunk_interval` of wall time and
//! of log time (a simulated session runs faster than the wall clock), so that a crash or a
//! damaged chunk loses at most about that much of the session, and finishes the file cleanly
//! when the sources stop.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread::{Scope, ScopedJoinHandle};
use std::time::{Duration, Instant};

use ctr_formats::{ChannelId, RecordingStats, SessionWriter, WriteSettings};

use crate::clock::Clock;
use crate::error::{RecordError, Result};
use crate::live::{LiveBinding, LiveChannel, LiveServer};
use crate::queue::{ChannelCounters, Doorbell, Encoded, Queue, bump};
use crate::source::{ChannelSpec, EventSink, FaultCounts, Publisher, Source, StopSignal};

/// Capacity of the recorder's own session-event queue (events are rare and small).
const EVENT_QUEUE_BYTES: usize = 1 << 20;

/// Pipeline settings.
#[derive(Debug, Clone)]
pub struct PipelineSettings {
    /// MCAP compression and chunk size.
    pub write: WriteSettings,
    /// A chunk is closed at least this often, in wall time and in log time.
    pub chunk_interval: Duration,
    /// How often the progress callback runs.
    pub progress_interval: Duration,
}

impl Default for PipelineSettings {
    fn default() -> Self {
        Self {
            write: WriteSettings::default(),
            chunk_interval: Duration::from_secs(1),
            progress_interval: Duration::from_millis(500),
        }
    }
}

/// Counters of one channel at a moment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSnapshot {
    /// Topic.
    pub topic: String,
    /// Messages written so far.
    pub written: u64,
    /// Messages dropped so far.
    pub dropped: u64,
    /// Payload bytes written so far.
    pub bytes: u64,
}

/// The pipeline's state for a progress display.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Wall time since the pipeline started.
    pub elapsed: Duration,
    /// Per channel, in registration order.
    pub channels: Vec<ChannelSnapshot>,
    /// Bytes waiting in queues.
    pub queued_bytes: usize,
    /// Chunks closed so far.
    pub chunks: u64,
}

/// What a finished recording contains.
#[derive(Debug, Clone)]
pub struct RecordingReport {
    /// The file written.
    pub path: PathBuf,
    /// Final counters.
    pub snapshot: Snapshot,
    /// Errors of sources that failed (the file is still finished with everything written).
    pub source_errors: Vec<String>,
    /// Whether the recording ended because the stop signal was raised.
    pub stopped: bool,
}

struct Registered {
    source: Box<dyn Source>,
    queue: Arc<Queue>,
    publisher: Publisher,
}

/// A recording in preparation: the output file is open, sources are added, then `run`.
pub struct Recorder {
    path: PathBuf,
    writer: SessionWriter<BufWriter<File>>,
    settings: PipelineSettings,
    clock: Clock,
    doorbell: Arc<Doorbell>,
    channels: Vec<(ChannelSpec, ChannelId)>,
    counters: Vec<Arc<ChannelCounters>>,
    sources: Vec<Registered>,
    /// Each source's fault counts, by source name.
    faults: Vec<(String, FaultCounts)>,
    /// `/session/event`, when the recorder owns it ([`Recorder::add_session_events`]).
    events: Option<EventSink>,
    /// The live view's listener until `run` starts it, then the server.
    live: Option<LiveBinding>,
    live_server: Option<LiveServer>,
    /// Log time of the open chunk's first message.
    chunk_start_log_nanos: Option<u64>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl Recorder {
    /// Create the output file (so an unwritable path fails before any device starts).
    pub fn create(path: &Path, settings: PipelineSettings, clock: Clock) -> Result<Self> {
        if settings.chunk_interval.is_zero() {
            return Err(RecordError::BadSetting {
                setting: "chunk_interval".into(),
                reason: "must be positive".into(),
            });
        }
        let writer = SessionWriter::create(path, &settings.write)?;
        Ok(Self {
            path: path.to_owned(),
            writer,
            settings,
            clock,
            doorbell: Arc::default(),
            channels: Vec::new(),
            counters: Vec::new(),
            sources: Vec::new(),
            faults: Vec::new(),
            events: None,
            live: None,
            live_server: None,
            chunk_start_log_nanos: None,
        })
    }

    /// The clock stamping log times.
    pub fn clock(&self) -> &Clock {
        &self.clock
    }

    /// Write a metadata record now (before the first chunk, so a recovered file keeps it).
    pub fn write_metadata(&mut self, name: &str, entries: &BTreeMap<String, String>) -> Result<()> {
        self.writer.write_metadata(name, entries)?;
        Ok(())
    }

    /// Store an attachment now.
    pub fn attach(
        &mut self,
        name: &str,
        media_type: &str,
        log_time_nanos: u64,
        data: &[u8],
    ) -> Result<()> {
        self.writer.attach(name, media_type, log_time_nanos, data)?;
        Ok(())
    }

    /// Serve the recording live on `binding` while it runs ([`crate::live`]): every message
    /// written is offered to the viewers after it is in the file's buffer.
    pub fn serve_live(&mut self, binding: LiveBinding) {
        self.live = Some(binding);
    }

    /// Register `/session/event` as the recorder's own channel, on which every source added
    /// after may publish ([`Publisher::session_event`]): a real session's devices report
    /// dropping out and returning there. A source may then not declare it itself.
    pub fn add_session_events(&mut self) -> Result<()> {
        if self.events.is_some() {
            return Ok(());
        }
        let spec =
            ChannelSpec::of::<ctr_formats::msgs::SessionEvent>(ctr_formats::topics::SESSION_EVENT);
        if self.channels.iter().any(|(c, _)| c.topic == spec.topic) {
            return Err(RecordError::Source {
                source_name: "recorder".into(),
                reason: format!("topic {} is already published by a source", spec.topic),
            });
        }
        let id = self
            .writer
            .add_channel_for_type(&spec.topic, spec.type_name)?;
        let counters = Arc::new(ChannelCounters::default());
        self.events = Some(EventSink {
            channel: self.channels.len(),
            counters: Arc::clone(&counters),
            queue: Arc::new(Queue::new(
                EVENT_QUEUE_BYTES,
                crate::queue::Overflow::DropNewest,
                Arc::clone(&self.doorbell),
            )),
        });
        self.counters.push(counters);
        self.channels.push((spec, id));
        Ok(())
    }

    /// Register a source and its channels. A topic may be published by one source only.
    pub fn add_source(&mut self, source: Box<dyn Source>) -> Result<()> {
        let name = source.name().to_owned();
        let mut local = Vec::new();
        let mut counters = Vec::new();
        for spec in source.channels() {
            if self.channels.iter().any(|(c, _)| c.topic == spec.topic) {
                return Err(RecordError::Source {
                    source_name: name,
                    reason: format!(
                        "topic {} is already published by another source",
                        spec.topic
                    ),
                });
            }
            let id = self
                .writer
                .add_channel_for_type(&spec.topic, spec.type_name)?;
            let counter = Arc::new(ChannelCounters::default());
            local.push((self.channels.len(), spec.topic.clone()));
            counters.push(Arc::clone(&counter));
            self.counters.push(counter);
            self.channels.push((spec, id));
        }
        let queue = Arc::new(Queue::new(
            source.queue_bytes(),
            source.overflow(),
            Arc::clone(&self.doorbell),
        ));
        if let Some(f) = source.fault_counts() {
            self.faults.push((name.clone(), f));
        }
        let publisher = Publisher::new(
            name,
            local,
            counters,
            Arc::clone(&queue),
            self.clock.clone(),
            self.events.clone(),
        );
        self.sources.push(Registered {
            source,
            queue,
            publisher,
        });
        Ok(())
    }

    fn snapshot(&self, start: Instant, chunks: u64) -> Snapshot {
        Snapshot {
            elapsed: start.elapsed(),
            channels: self
                .channels
                .iter()
                .zip(&self.counters)
                .map(|((spec, _), c)| ChannelSnapshot {
                    topic: spec.topic.clone(),
                    written: c.written.load(Ordering::Relaxed),
                    dropped: c.dropped.load(Ordering::Relaxed),
                    bytes: c.bytes.load(Ordering::Relaxed),
                })
                .collect(),
            queued_bytes: self
                .sources
                .iter()
                .map(|s| s.queue.queued_bytes())
                .sum::<usize>()
                + self.events.as_ref().map_or(0, |e| e.queue.queued_bytes()),
            chunks,
        }
    }

    /// Run every source on its own thread and write until all have finished (or `stop` is
    /// raised and they have wound down), then finish the file with the recording statistics.
    ///
    /// # Errors
    ///
    /// A failure to write the file (the sources are stopped first). A failing source is not
    /// an error: it ends the session and is listed in [`RecordingReport::source_errors`].
    pub fn run(
        mut self,
        stop: &StopSignal,
        mut progress: impl FnMut(&Snapshot),
    ) -> Result<RecordingReport> {
        let start = Instant::now();
        let mut sources = std::mem::take(&mut self.sources);
        let queues: Vec<Arc<Queue>> = sources.iter().map(|s| Arc::clone(&s.queue)).collect();
        let event_queue = self.events.as_ref().map(|e| Arc::clone(&e.queue));
        if let Some(binding) = self.live.take() {
            let channels = self.channels.iter().map(|(c, _)| live_channel(c)).collect();
            let addr = binding.addr();
            let server = binding
                .start(channels)
                .map_err(|source| RecordError::Live { addr, source })?;
            self.live_server = Some(server);
        }
        let (written, source_errors) = std::thread::scope(|scope| {
            let threads = spawn_sources(scope, &mut sources, stop);
            let written =
                self.write_until_done(&queues, event_queue.as_ref(), stop, start, &mut progress);
            (written, join_sources(threads))
        });
        let chunks = written?;
        let snapshot = self.snapshot(start, chunks);
        let path = self.finish(&snapshot)?;
        progress(&snapshot);
        Ok(RecordingReport {
            path,
            snapshot,
            source_errors,
            stopped: stop.is_stopped(),
        })
    }

    /// The writer's loop: drains the queues in log-time order into the file, closes a chunk
    /// every `chunk_interval` and reports progress, until every source is done (the session
    /// events, which sources publish before they finish, are drained with them). Returns the
    /// number of chunks closed, or the first write error (after which the sources are stopped
    /// and the queues drained without writing).
    fn write_until_done(
        &mut self,
        queues: &[Arc<Queue>],
        events: Option<&Arc<Queue>>,
        stop: &StopSignal,
        start: Instant,
        progress: &mut impl FnMut(&Snapshot),
    ) -> Result<u64> {
        let mut write_error: Option<RecordError> = None;
        let mut chunks = 0u64;
        let mut batch: Vec<Encoded> = Vec::new();
        let mut last_chunk = Instant::now();
        let mut last_progress = Instant::now();
        loop {
            self.doorbell.wait(Duration::from_millis(20));
            // Done is checked before draining so nothing queued after the check is missed.
            let all_done = queues.iter().all(|q| q.is_done());
            for q in queues.iter().chain(events) {
                q.drain_into(&mut batch);
            }
            batch.sort_by_key(|m| m.log_time_nanos);
            if write_error.is_none() {
                write_error = self.write_batch(&batch, &mut chunks).err();
            }
            // After a batch, let the next one gather for a moment: a 1 kHz source would
            // otherwise wake the writer for every message (log times are stamped at the
            // queue, so waiting here changes nothing in the file).
            let wrote = !batch.is_empty();
            batch.clear();
            if wrote && !all_done {
                std::thread::sleep(WRITER_GATHER);
            }
            if write_error.is_none() && last_chunk.elapsed() >= self.settings.chunk_interval {
                match self.writer.end_chunk() {
                    Ok(()) => chunks += 1,
                    Err(e) => write_error = Some(e.into()),
                }
                last_chunk = Instant::now();
                self.chunk_start_log_nanos = None;
            }
            if write_error.is_some() {
                stop.stop();
            }
            if last_progress.elapsed() >= self.settings.progress_interval {
                progress(&self.snapshot(start, chunks));
                last_progress = Instant::now();
            }
            if all_done {
                break;
            }
        }
        write_error.map_or(Ok(chunks), Err)
    }

    /// Writes `batch` (sorted by log time) and counts it, closing the open chunk (counted in
    /// `chunks`) before a message `chunk_interval` of log time after its first; stops at the
    /// first error.
    fn write_batch(&mut self, batch: &[Encoded], chunks: &mut u64) -> Result<()> {
        let interval_nanos =
            u64::try_from(self.settings.chunk_interval.as_nanos()).unwrap_or(u64::MAX);
        for m in batch {
            match self.chunk_start_log_nanos {
                Some(start) if m.log_time_nanos >= start.saturating_add(interval_nanos) => {
                    self.writer.end_chunk()?;
                    *chunks += 1;
                    self.chunk_start_log_nanos = Some(m.log_time_nanos);
                }
                None => self.chunk_start_log_nanos = Some(m.log_time_nanos),
                Some(_) => {}
            }
            let id = self.channels[m.channel].1;
            self.writer
                .write_encoded(id, m.log_time_nanos, m.publish_time_nanos, &m.data)?;
            let c = &self.counters[m.channel];
            bump(&c.written, 1);
            bump(&c.bytes, m.data.len() as u64);
            if let Some(live) = &self.live_server {
                live.offer(m.channel, m.log_time_nanos, &m.data);
            }
        }
        Ok(())
    }

    /// Writes the recording statistics of `snapshot` and finishes the file; returns its path.
    fn finish(mut self, snapshot: &Snapshot) -> Result<PathBuf> {
        let mut stats = RecordingStats::default();
        for ch in &snapshot.channels {
            stats.record(&ch.topic, ch.written, ch.dropped);
        }
        // The viewers' counts so far; they are said goodbye once the file is finished.
        let live = self.live_server.take();
        if let Some(live) = &live {
            self.faults.push(("live".into(), live.counts().clone()));
        }
        for (source, counts) in &self.faults {
            for (kind, n) in counts.snapshot() {
                stats.faults.insert(format!("{source}.{kind}"), n);
            }
        }
        self.writer
            .write_metadata(ctr_formats::RECORDING_STATS, &stats.to_entries())?;
        self.writer.finish()?;
        if let Some(live) = live {
            live.shutdown();
        }
        Ok(self.path)
    }
}

/// A channel as the live view advertises it: the file's type and schema; the topics the table
/// publishes once are latched.
fn live_channel(spec: &ChannelSpec) -> LiveChannel {
    use ctr_formats::topics::Rate;
    let schema_name = ctr_formats::dynamic::parse::split_type_name(spec.type_name).map_or_else(
        || spec.type_name.to_owned(),
        |(p, t)| format!("{p}/msg/{t}"),
    );
    let schema = ctr_formats::schema::schema_text(&schema_name).unwrap_or_default();
    let latched = ctr_formats::topics::topic_spec(&spec.topic)
        .is_some_and(|t| matches!(t.rate, Rate::Once | Rate::OnceAndOnChange));
    LiveChannel {
        topic: spec.topic.clone(),
        schema_name,
        schema,
        latched,
    }
}

/// How long the writer lets messages gather after writing a batch.
const WRITER_GATHER: Duration = Duration::from_millis(5);

/// A source's thread: its name and handle (or why it could not start).
type SourceThread<'scope> = (
    String,
    std::io::Result<ScopedJoinHandle<'scope, Result<()>>>,
);

/// Starts each source on its own named thread. A source that fails (or whose thread cannot
/// start) raises `stop`, so the others wind down; each closes its queue when it returns.
fn spawn_sources<'scope, 'env>(
    scope: &'scope Scope<'scope, 'env>,
    sources: &'scope mut [Registered],
    stop: &'env StopSignal,
) -> Vec<SourceThread<'scope>> {
    sources
        .iter_mut()
        .map(|reg| {
            let source_stop = stop.clone();
            let name = reg.source.name().to_owned();
            let queue = Arc::clone(&reg.queue);
            let spawned =
                std::thread::Builder::new()
                    .name(name.clone())
                    .spawn_scoped(scope, move || {
                        let result = reg.source.run(&mut reg.publisher, &source_stop);
                        if result.is_err() {
                            // One failing device ends the session; the others wind down.
                            source_stop.stop();
                        }
                        reg.queue.close();
                        result
                    });
            if spawned.is_err() {
                stop.stop();
                queue.close();
            }
            (name, spawned)
        })
        .collect()
}

/// Waits for every source and lists the errors of those that failed (with their causes).
fn join_sources(threads: Vec<SourceThread<'_>>) -> Vec<String> {
    let mut errors = Vec::new();
    for (name, handle) in threads {
        match handle {
            Err(e) => errors.push(format!("{name}: could not start its thread: {e}")),
            Ok(h) => match h.join() {
                Ok(Ok(())) => {}
                Ok(Err(e)) => errors.push(ctr_formats::error_chain(&e)),
                Err(_) => errors.push(RecordError::ThreadPanicked(name).to_string()),
            },
        }
    }
    errors
}
