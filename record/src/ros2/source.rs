//! The ROS 2 source: one DDS participant (a [`Bus`]) for the configured topics of one domain.
//!
//! Each topic is subscribed once its first publisher is discovered, with the QoS the
//! publishers offer ([`ReaderQos::matching`]); so the recorder may start before the stylus
//! driver. A sample is checked against its type (one that does not decode is counted as
//! `malformed`, never written) and stored as the bytes that arrived, `publish_time` from its
//! header stamp (else the writer's source time, else the host's). A topic whose publishers
//! all go away is a `device_lost` event, and `device_back` when one returns. A publisher of
//! another type on the topic, or one the reader's QoS cannot match, is counted, once.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use ctr_formats::events::EventKind;

use super::dds::{Bus, Offer, Received};
use super::qos::ReaderQos;
use super::types::{Ros2Type, dds_topic_name};
use crate::error::{RecordError, Result};
use crate::marks::{Button, ButtonMarks, ButtonState};
use crate::source::{ChannelSpec, FaultCounts, Publisher, Source, StopSignal};

/// One topic to record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Ros2Topic {
    /// The ROS 2 topic (`/phantom/state`), also the recorded topic.
    pub topic: String,
    /// Its type.
    pub ty: Ros2Type,
}

/// A ROS 2 source's settings.
#[derive(Debug, Clone)]
pub struct Ros2Config {
    /// The source's name (in events and faults), e.g. `ros2` or `ros2-domain7`.
    pub name: String,
    /// The topics, each recorded under its own name.
    pub topics: Vec<Ros2Topic>,
    /// How often the discovered publishers are looked at.
    pub rescan: Duration,
    /// The longest wait for samples before looking again.
    pub wait: Duration,
    /// A stylus button among the topics that marks the session's phases.
    pub button_marks: Option<ButtonMarks>,
    /// Listeners of topics (the live loop's stylus and clutch): called with each sample's CDR
    /// bytes and the host time it arrived, after it was checked and before it is recorded.
    pub taps: Vec<(String, Tap)>,
}

/// What a [`Tap`] calls: `(cdr, arrival ns on the host clock)`.
pub type TapFn = dyn Fn(&[u8], u64) + Send + Sync;

/// A listener of a topic's samples.
#[derive(Clone)]
pub struct Tap(pub std::sync::Arc<TapFn>);

impl std::fmt::Debug for Tap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Tap")
    }
}

impl Ros2Config {
    /// `topics` under `name`, publishers looked at every 200 ms.
    pub fn new(name: &str, topics: Vec<Ros2Topic>) -> Self {
        Self {
            name: name.to_owned(),
            topics,
            rescan: Duration::from_millis(200),
            wait: Duration::from_millis(50),
            button_marks: None,
            taps: Vec::new(),
        }
    }
}

#[derive(Debug)]
struct TopicState {
    spec: Ros2Topic,
    dds_topic: String,
    dds_type: String,
    reader: Option<(usize, ReaderQos)>,
    /// Publishers of the right type seen at the last scan.
    publishers: usize,
    /// Whether a `device_lost` was written and no `device_back` yet.
    lost: bool,
    /// Writers already counted as not matching (by GUID).
    counted: BTreeSet<String>,
}

/// Records ROS 2 topics from a [`Bus`].
pub struct Ros2Source<B: Bus> {
    config: Ros2Config,
    bus: B,
    topics: Vec<TopicState>,
    faults: FaultCounts,
    /// The marking button and the topic index it is on.
    button: Option<(usize, ButtonState)>,
}

impl<B: Bus> std::fmt::Debug for Ros2Source<B> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Source")
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl<B: Bus> Ros2Source<B> {
    /// A source for `config` on `bus` (already joined).
    ///
    /// # Errors
    ///
    /// No topics, one topic twice, a marking button on a topic that is not one of them as an
    /// `OmniButtonEvent`.
    pub fn new(config: Ros2Config, bus: B) -> Result<Self> {
        let fail = |reason: String| RecordError::Source {
            source_name: config.name.clone(),
            reason,
        };
        if config.topics.is_empty() {
            return Err(fail("no topics to record".into()));
        }
        let mut seen = BTreeSet::new();
        for t in &config.topics {
            if !seen.insert(&t.topic) {
                return Err(fail(format!("topic {} configured twice", t.topic)));
            }
        }
        let topics = config
            .topics
            .iter()
            .map(|t| TopicState {
                spec: t.clone(),
                dds_topic: dds_topic_name(&t.topic),
                dds_type: t.ty.dds_name(),
                reader: None,
                publishers: 0,
                lost: false,
                counted: BTreeSet::new(),
            })
            .collect();
        let button = match &config.button_marks {
            None => None,
            Some(b) => {
                let index = config
                    .topics
                    .iter()
                    .position(|t| t.topic == b.topic && t.ty == Ros2Type::OmniButtonEvent)
                    .ok_or_else(|| {
                        fail(format!(
                            "the marking button's topic {} is not one of the source's \
                             omni_msgs/msg/OmniButtonEvent topics",
                            b.topic
                        ))
                    })?;
                Some((index, ButtonState::new(b.clone())))
            }
        };
        Ok(Self {
            config,
            bus,
            topics,
            faults: FaultCounts::default(),
            button,
        })
    }

    /// The faults counted (shared with the recorder, which writes them into the file).
    pub fn fault_counter(&self) -> FaultCounts {
        self.faults.clone()
    }

    /// Follows the publishers: subscribes where the first appeared, reports topics whose
    /// publishers are gone or back, counts publishers that cannot be matched.
    fn scan(&mut self, out: &mut Publisher) -> Result<()> {
        let offers = self.bus.offers();
        for t in &mut self.topics {
            let on_topic: Vec<&Offer> = offers.iter().filter(|o| o.topic == t.dds_topic).collect();
            let mut good: Vec<&Offer> = Vec::new();
            for o in on_topic {
                if o.type_name != t.dds_type {
                    if t.counted.insert(o.writer.clone()) {
                        self.faults.add("type_mismatch", 1);
                    }
                } else {
                    good.push(o);
                }
            }
            if t.reader.is_none() {
                let offered: Vec<_> = good.iter().map(|o| o.offered).collect();
                if let Some(qos) = ReaderQos::matching(&offered) {
                    let r = self
                        .bus
                        .subscribe(&t.dds_topic, &t.dds_type, qos)
                        .map_err(|e| RecordError::Source {
                            source_name: self.config.name.clone(),
                            reason: format!("{}: {e}", t.spec.topic),
                        })?;
                    t.reader = Some((r, qos));
                }
            }
            if let Some((_, qos)) = t.reader {
                for o in &good {
                    if qos.reliable && !o.offered.reliable && t.counted.insert(o.writer.clone()) {
                        self.faults.add("qos_unmatched", 1);
                    }
                }
            }
            let now = out.clock().log_time(0);
            if t.publishers > 0 && good.is_empty() {
                out.session_event(
                    now,
                    EventKind::DeviceLost,
                    &format!("{}: no publisher left", t.spec.topic),
                )?;
                t.lost = true;
            } else if t.lost && !good.is_empty() {
                out.session_event(
                    now,
                    EventKind::DeviceBack,
                    &format!("{}: {} publisher(s)", t.spec.topic, good.len()),
                )?;
                t.lost = false;
            }
            t.publishers = good.len();
        }
        Ok(())
    }

    /// Writes one sample of topic `index` (or counts it as malformed), and the phase it marks
    /// if it is a press of the marking button.
    fn record(&mut self, out: &mut Publisher, index: usize, sample: Received) -> Result<()> {
        let stamp = match self.topics[index].spec.ty.check(&sample.cdr) {
            Ok(stamp) => stamp,
            Err(_) => {
                self.faults.add("malformed", 1);
                return Ok(());
            }
        };
        let publish = stamp
            .or(sample.source_time_nanos)
            .unwrap_or_else(|| out.clock().log_time(0));
        let topic = &self.topics[index].spec.topic;
        if !self.config.taps.is_empty() {
            let arrived = out.clock().log_time(0);
            for (t, tap) in &self.config.taps {
                if t == topic {
                    (tap.0)(&sample.cdr, arrived);
                }
            }
        }
        let mark = match &mut self.button {
            Some((i, state)) if *i == index => {
                ctr_formats::decode::<ctr_formats::msgs::OmniButtonEvent>(&sample.cdr)
                    .ok()
                    .and_then(|b| state.press(b.grey_button, b.white_button))
                    .map(|kind| (kind, state.marks.button, state.marks.log.clone()))
            }
            _ => None,
        };
        out.publish_encoded(index, publish, sample.cdr)?;
        if let Some((kind, button, log)) = mark {
            let how = match button {
                Button::Grey => "grey button",
                Button::White => "white button",
            };
            out.session_event(publish, kind, how)?;
            log.push(kind, how);
        }
        Ok(())
    }
}

impl<B: Bus> Ros2Source<B> {
    /// Records every sample waiting in the readers.
    fn take_all(&mut self, out: &mut Publisher) -> Result<()> {
        for i in 0..self.topics.len() {
            let Some((reader, _)) = self.topics[i].reader else {
                continue;
            };
            loop {
                let taken = self.bus.take(reader).map_err(|e| RecordError::Source {
                    source_name: self.config.name.clone(),
                    reason: format!("{}: {e}", self.topics[i].spec.topic),
                })?;
                match taken {
                    Some(sample) => self.record(out, i, sample)?,
                    None => break,
                }
            }
        }
        Ok(())
    }
}

impl<B: Bus> Source for Ros2Source<B> {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        self.topics
            .iter()
            .map(|t| ChannelSpec {
                topic: t.spec.topic.clone(),
                type_name: t.spec.ty.name(),
            })
            .collect()
    }

    fn fault_counts(&self) -> Option<FaultCounts> {
        Some(self.faults.clone())
    }

    fn run(&mut self, out: &mut Publisher, stop: &StopSignal) -> Result<()> {
        let mut next_scan = Instant::now();
        while !stop.is_stopped() {
            let now = Instant::now();
            if now >= next_scan {
                self.scan(out)?;
                next_scan = now + self.config.rescan;
            }
            let wait = self
                .config
                .wait
                .min(next_scan.saturating_duration_since(now));
            self.bus.wait(wait).map_err(|e| RecordError::Source {
                source_name: self.config.name.clone(),
                reason: format!("the DDS participant failed: {e}"),
            })?;
            self.take_all(out)?;
        }
        // What arrived before the stop is recorded too.
        self.take_all(out)
    }
}
