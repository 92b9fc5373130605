//! The `Source` trait that every device (real or simulated) implements, and the `Publisher`
//! through which a source hands its messages to the pipeline: it stamps the log time, encodes
//! CDR on the source's own thread, and queues the bytes for the writer.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use ctr_formats::events::EventKind;
use ctr_formats::msgs::{Header, RosMessage, SessionEvent};

use crate::clock::Clock;
use crate::error::{RecordError, Result};
use crate::queue::{ChannelCounters, Encoded, Overflow, Queue, bump};

/// One channel a source publishes on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    /// Topic name, e.g. `/phantom/state`.
    pub topic: String,
    /// Full ROS 2 type name, e.g. `omni_msgs/msg/OmniState`.
    pub type_name: &'static str,
}

impl ChannelSpec {
    /// The channel `topic` of message type `M`.
    pub fn of<M: RosMessage>(topic: &str) -> Self {
        Self {
            topic: topic.to_owned(),
            type_name: M::TYPE_NAME,
        }
    }
}

/// Asks sources to stop (SIGINT, SIGTERM, the end of a `--duration`, or a failing writer).
#[derive(Debug, Clone, Default)]
pub struct StopSignal(Arc<AtomicBool>);

impl StopSignal {
    /// A signal that is not raised.
    pub fn new() -> Self {
        Self::default()
    }

    /// Raise it.
    pub fn stop(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether it is raised.
    pub fn is_stopped(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }

    /// The flag itself (for signal handlers).
    pub fn flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.0)
    }
}

/// Faults a source counts by kind (a bad CRC, a timeout, a sample that does not decode): never
/// written as data, shared with the recorder, which writes them into `recording_stats` as
/// `faults.<source>.<kind>`.
#[derive(Debug, Clone, Default)]
pub struct FaultCounts(Arc<Mutex<BTreeMap<String, u64>>>);

impl FaultCounts {
    /// Counts `n` more faults of `kind`.
    pub fn add(&self, kind: &str, n: u64) {
        if n == 0 {
            return;
        }
        let mut map = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        *map.entry(kind.to_owned()).or_default() += n;
    }

    /// The count of `kind` so far.
    pub fn get(&self, kind: &str) -> u64 {
        let map = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        map.get(kind).copied().unwrap_or(0)
    }

    /// Every kind counted so far.
    pub fn snapshot(&self) -> BTreeMap<String, u64> {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }
}

/// Sleeps `d`, waking early when `stop` is raised.
pub(crate) fn sleep_unless(stop: &StopSignal, d: Duration) {
    let end = Instant::now() + d;
    while !stop.is_stopped() {
        let now = Instant::now();
        if now >= end {
            return;
        }
        std::thread::sleep((end - now).min(Duration::from_millis(50)));
    }
}

/// Calls `attempt` until it gives a value or `stop` is raised, waiting between attempts with
/// back-off: `retry.0` first, doubling up to `retry.1` (how a lost device is reopened).
pub(crate) fn retry_with_backoff<T>(
    stop: &StopSignal,
    retry: (Duration, Duration),
    mut attempt: impl FnMut() -> Option<T>,
) -> Option<T> {
    let mut wait = retry.0;
    while !stop.is_stopped() {
        if let Some(v) = attempt() {
            return Some(v);
        }
        sleep_unless(stop, wait);
        wait = (wait * 2).min(retry.1);
    }
    None
}

/// A device that produces messages on its own thread.
pub trait Source: Send {
    /// A short name for messages and counters, e.g. `bench` or `cam_yz`.
    fn name(&self) -> &str;

    /// The channels it publishes on; `Publisher::publish` takes an index into this list.
    fn channels(&self) -> Vec<ChannelSpec>;

    /// How a full queue treats this source: real devices drop (and the drop is counted),
    /// simulated ones may block.
    fn overflow(&self) -> Overflow {
        Overflow::DropNewest
    }

    /// Queue capacity in bytes (default 64 MiB).
    fn queue_bytes(&self) -> usize {
        64 << 20
    }

    /// The faults it counts, if it counts any (written into `recording_stats`).
    fn fault_counts(&self) -> Option<FaultCounts> {
        None
    }

    /// Produce messages until the device has no more or `stop` is raised.
    fn run(&mut self, out: &mut Publisher, stop: &StopSignal) -> Result<()>;
}

/// The recorder's own `/session/event` channel, which every source may publish on
/// ([`Publisher::session_event`]).
#[derive(Debug, Clone)]
pub(crate) struct EventSink {
    /// The global channel index.
    pub channel: usize,
    pub counters: Arc<ChannelCounters>,
    pub queue: Arc<Queue>,
}

/// A source's handle on the pipeline.
#[derive(Debug)]
pub struct Publisher {
    source_name: String,
    /// Global channel index and topic for each of the source's local channels.
    channels: Vec<(usize, String)>,
    counters: Vec<Arc<ChannelCounters>>,
    queue: Arc<Queue>,
    clock: Clock,
    /// Size of the last encoded message, to size the next buffer.
    last_len: usize,
    /// The session's events, when the recorder owns them.
    events: Option<EventSink>,
}

impl Publisher {
    pub(crate) fn new(
        source_name: String,
        channels: Vec<(usize, String)>,
        counters: Vec<Arc<ChannelCounters>>,
        queue: Arc<Queue>,
        clock: Clock,
        events: Option<EventSink>,
    ) -> Self {
        Self {
            source_name,
            channels,
            counters,
            queue,
            clock,
            last_len: 0,
            events,
        }
    }

    /// The clock stamping log times (a device's time is mapped onto it once).
    pub fn clock(&self) -> &Clock {
        &self.clock
    }

    /// Publish a session event (`device_lost`, `device_back`, an operator's mark) on the
    /// recorder's `/session/event` channel at `publish_time_nanos`, `detail` prefixed with the
    /// source's name. Returns false if it was dropped (and counted).
    ///
    /// # Errors
    ///
    /// The recorder does not own `/session/event` (a simulated session, whose bench writes
    /// its own), or encoding failed.
    pub fn session_event(
        &mut self,
        publish_time_nanos: u64,
        kind: EventKind,
        detail: &str,
    ) -> Result<bool> {
        let Some(sink) = &self.events else {
            return Err(RecordError::Source {
                source_name: self.source_name.clone(),
                reason: format!(
                    "event {kind}: this recording has no session-event channel of its own"
                ),
            });
        };
        let msg = SessionEvent {
            header: Header::new(publish_time_nanos, ""),
            event: kind.name().to_owned(),
            detail: format!("{}: {detail}", self.source_name),
        };
        let mut data = Vec::with_capacity(64 + msg.detail.len());
        ctr_formats::encode_into(&msg, &mut data).map_err(|source| RecordError::Encode {
            topic: ctr_formats::topics::SESSION_EVENT.to_owned(),
            source,
        })?;
        Ok(enqueue(
            &sink.queue,
            &sink.counters,
            &self.clock,
            sink.channel,
            publish_time_nanos,
            data,
        ))
    }

    /// Publish `msg` on local channel `index`, produced by the device at `publish_time_nanos`.
    /// Returns false if the queue was full and the message was dropped (and counted).
    pub fn publish<M: RosMessage>(
        &mut self,
        index: usize,
        publish_time_nanos: u64,
        msg: &M,
    ) -> Result<bool> {
        let Some((channel, topic)) = self.channels.get(index) else {
            return Err(RecordError::UndeclaredChannel {
                source_name: self.source_name.clone(),
                index,
            });
        };
        let mut data = Vec::with_capacity(self.last_len + 64);
        ctr_formats::encode_into(msg, &mut data).map_err(|source| RecordError::Encode {
            topic: topic.clone(),
            source,
        })?;
        self.last_len = data.len();
        Ok(self.push(index, *channel, publish_time_nanos, data))
    }

    /// Publish already-encoded CDR bytes on local channel `index`.
    pub fn publish_encoded(
        &mut self,
        index: usize,
        publish_time_nanos: u64,
        data: Vec<u8>,
    ) -> Result<bool> {
        let Some((channel, _)) = self.channels.get(index) else {
            return Err(RecordError::UndeclaredChannel {
                source_name: self.source_name.clone(),
                index,
            });
        };
        Ok(self.push(index, *channel, publish_time_nanos, data))
    }

    /// Count a message the device lost before it reached the recorder (e.g. a frame the
    /// camera could not deliver in time).
    pub fn count_drop(&self, index: usize) {
        self.count_drops(index, 1);
    }

    /// Count `n` messages the device lost (a camera driver's sequence numbers skipping `n`).
    pub fn count_drops(&self, index: usize, n: u64) {
        if let Some(c) = self.counters.get(index) {
            bump(&c.dropped, n);
        }
    }

    fn push(
        &mut self,
        index: usize,
        channel: usize,
        publish_time_nanos: u64,
        data: Vec<u8>,
    ) -> bool {
        enqueue(
            &self.queue,
            &self.counters[index],
            &self.clock,
            channel,
            publish_time_nanos,
            data,
        )
    }
}

/// Stamps `data` with its log time, queues it on global `channel` and counts it as queued or
/// dropped; whether it was queued.
fn enqueue(
    queue: &Queue,
    counters: &ChannelCounters,
    clock: &Clock,
    channel: usize,
    publish_time_nanos: u64,
    data: Vec<u8>,
) -> bool {
    let ok = queue.push(Encoded {
        channel,
        publish_time_nanos,
        log_time_nanos: clock.log_time(publish_time_nanos),
        data,
    });
    bump(
        if ok {
            &counters.queued
        } else {
            &counters.dropped
        },
        1,
    );
    ok
}
