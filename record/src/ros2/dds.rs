//! The bus a ROS 2 source reads: the [`Bus`] seam (what the publishers on the domain offer,
//! subscribe, wait, take), and [`DdsBus`], a RustDDS participant on one domain.
//!
//! Samples are taken as the serialized payload that arrived: the 4-byte encapsulation header
//! (representation id, options) is rebuilt in front of the data, so the bytes stored are what a
//! ROS 2 node would hand `ros2 bag`. RustDDS does not pass the header's options on; they are
//! written as 0 (in XCDR1 they only count trailing padding, which readers ignore).

use std::convert::Infallible;
use std::io;
use std::net::IpAddr;
use std::time::Duration;

use rustdds::mio1;
use rustdds::no_key::{Decode, DefaultDecoder, DeserializerAdapter};
use rustdds::policy::{Durability, History, Reliability};
use rustdds::{
    DomainParticipant, DomainParticipantBuilder, QosPolicyBuilder, ReadCondition,
    RepresentationIdentifier, Subscriber, TopicKind,
};

use super::qos::{Offered, ReaderQos};

/// One publisher (DDS writer) discovered on the domain.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Offer {
    /// The DDS topic (`rt/phantom/state`).
    pub topic: String,
    /// The DDS type (`omni_msgs::msg::dds_::OmniState_`).
    pub type_name: String,
    /// What it offers.
    pub offered: Offered,
    /// The writer's GUID, to tell publishers apart.
    pub writer: String,
}

/// One sample as it arrived.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Received {
    /// The CDR bytes with their 4-byte encapsulation header.
    pub cdr: Vec<u8>,
    /// When the writer says it wrote it (its clock, ns since 1970), if it says.
    pub source_time_nanos: Option<u64>,
}

/// A DDS domain as a source sees it.
pub trait Bus: Send {
    /// The publishers known now (discovery runs in the background).
    fn offers(&mut self) -> Vec<Offer>;

    /// Subscribes to DDS `topic` of DDS type `type_name`; the reader's index for `take`.
    ///
    /// # Errors
    ///
    /// The reader could not be created.
    fn subscribe(&mut self, topic: &str, type_name: &str, qos: ReaderQos) -> io::Result<usize>;

    /// Waits until a reader may have samples, or `timeout`.
    ///
    /// # Errors
    ///
    /// The bus failed.
    fn wait(&mut self, timeout: Duration) -> io::Result<()>;

    /// The next sample of reader `reader`, if one is waiting.
    ///
    /// # Errors
    ///
    /// The reader failed.
    fn take(&mut self, reader: usize) -> io::Result<Option<Received>>;
}

/// Where discovery looks for peers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// This host only: the loopback interface, no multicast beyond it, discovery by unicast to
    /// the well-known ports on 127.0.0.1 (`ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`, or the
    /// older `ROS_LOCALHOST_ONLY=1`).
    Localhost,
    /// The lab's network: multicast discovery on every interface (ROS 2's default).
    Subnet,
}

impl DiscoveryRange {
    /// From the environment, as ROS 2 reads it.
    pub fn from_env() -> Self {
        let range = std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE").unwrap_or_default();
        let localhost_only = std::env::var("ROS_LOCALHOST_ONLY").unwrap_or_default();
        if range.eq_ignore_ascii_case("localhost") || localhost_only == "1" {
            Self::Localhost
        } else {
            Self::Subnet
        }
    }
}

/// The domain from `ROS_DOMAIN_ID`, else 0.
///
/// # Errors
///
/// `ROS_DOMAIN_ID` is set to something that is not a domain (0 to 232).
pub fn domain_from_env() -> Result<u16, String> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => match v.trim().parse::<u16>() {
            Ok(d) if d <= 232 => Ok(d),
            _ => Err(format!("ROS_DOMAIN_ID={v:?}: must be 0 to 232")),
        },
    }
}

/// A sample's payload, kept as bytes.
#[derive(Debug)]
pub struct RawSample {
    representation: [u8; 2],
    data: Vec<u8>,
}

/// Keeps payloads as bytes (RustDDS's decoding seam).
#[derive(Debug, Clone, Copy)]
pub struct RawAdapter;

impl<'de> Decode<'de, RawSample> for RawAdapter {
    type Error = Infallible;

    fn decode_bytes(
        self,
        input_bytes: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<RawSample, Infallible> {
        Ok(RawSample {
            representation: encoding.to_bytes(),
            data: input_bytes.to_vec(),
        })
    }
}

impl DeserializerAdapter<RawSample> for RawAdapter {
    type Error = Infallible;
    type Decoded = RawSample;

    /// Plain CDR (XCDR1), either byte order: what ROS 2 middlewares put on the wire.
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[
            RepresentationIdentifier::CDR_LE,
            RepresentationIdentifier::CDR_BE,
        ]
    }

    fn transform_decoded(decoded: RawSample) -> RawSample {
        decoded
    }
}

impl DefaultDecoder<RawSample> for RawAdapter {
    type Decoder = RawAdapter;
    const DECODER: RawAdapter = RawAdapter;
}

type Reader = rustdds::no_key::DataReader<RawSample, RawAdapter>;

/// A RustDDS participant on one domain, with its readers.
pub struct DdsBus {
    participant: DomainParticipant,
    subscriber: Subscriber,
    readers: Vec<Reader>,
    /// Samples taken from each reader but not yet handed out (taken in batches).
    taken: Vec<std::collections::VecDeque<Received>>,
    poll: mio1::Poll,
    events: mio1::Events,
}

impl std::fmt::Debug for DdsBus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DdsBus")
            .field("domain", &self.participant.domain_id())
            .field("readers", &self.readers.len())
            .finish_non_exhaustive()
    }
}

fn other(what: &str, e: impl std::fmt::Display) -> io::Error {
    io::Error::other(format!("{what}: {e}"))
}

/// A participant on `domain` that discovers peers over `range` (the readers' and the
/// publisher's alike).
///
/// # Errors
///
/// The participant could not be created (no free port, no network interface).
pub(crate) fn participant(domain: u16, range: DiscoveryRange) -> io::Result<DomainParticipant> {
    let mut builder = DomainParticipantBuilder::new(domain);
    if range == DiscoveryRange::Localhost {
        builder = builder.with_only_networks([IpAddr::from([127, 0, 0, 1])]);
    }
    builder
        .build()
        .map_err(|e| other("cannot join the DDS domain", e))
}

impl DdsBus {
    /// Joins `domain` (0 to 232), discovering peers over `range`.
    ///
    /// # Errors
    ///
    /// The participant could not be created (no free port, no network interface).
    pub fn join(domain: u16, range: DiscoveryRange) -> io::Result<Self> {
        let participant = participant(domain, range)?;
        let subscriber = participant
            .create_subscriber(&QosPolicyBuilder::new().build())
            .map_err(|e| other("cannot create a subscriber", e))?;
        Ok(Self {
            participant,
            subscriber,
            readers: Vec::new(),
            taken: Vec::new(),
            poll: mio1::Poll::new()?,
            events: mio1::Events::with_capacity(64),
        })
    }
}

fn ticks_to_nanos(t: rustdds::Timestamp) -> u64 {
    let ticks = t.to_ticks();
    let (secs, fraction) = (ticks >> 32, ticks & 0xFFFF_FFFF);
    secs * 1_000_000_000 + ((fraction * 1_000_000_000) >> 32)
}

impl Bus for DdsBus {
    fn offers(&mut self) -> Vec<Offer> {
        self.participant
            .discovered_writers()
            .into_iter()
            .map(|w| {
                let p = w.publication_topic_data;
                Offer {
                    offered: Offered {
                        // A writer that does not say is best-effort (the DDS default for writers
                        // is reliable, but an absent policy must not make us ask for more).
                        reliable: matches!(p.reliability, Some(Reliability::Reliable { .. })),
                        transient_local: matches!(
                            p.durability,
                            Some(
                                Durability::TransientLocal
                                    | Durability::Transient
                                    | Durability::Persistent
                            )
                        ),
                    },
                    topic: p.topic_name,
                    type_name: p.type_name,
                    writer: format!("{:?}", p.key),
                }
            })
            .collect()
    }

    fn subscribe(&mut self, topic: &str, type_name: &str, qos: ReaderQos) -> io::Result<usize> {
        let policies = QosPolicyBuilder::new()
            .reliability(if qos.reliable {
                Reliability::Reliable {
                    max_blocking_time: rustdds::Duration::from_millis(100),
                }
            } else {
                Reliability::BestEffort
            })
            .durability(if qos.transient_local {
                Durability::TransientLocal
            } else {
                Durability::Volatile
            })
            .history(History::KeepLast { depth: qos.depth })
            .build();
        let t = self
            .participant
            .create_topic(
                topic.to_owned(),
                type_name.to_owned(),
                &policies,
                TopicKind::NoKey,
            )
            .map_err(|e| other(&format!("cannot create topic {topic}"), e))?;
        let mut reader = self
            .subscriber
            .create_datareader_no_key::<RawSample, RawAdapter>(&t, Some(policies))
            .map_err(|e| other(&format!("cannot subscribe to {topic}"), e))?;
        let index = self.readers.len();
        self.poll
            .registry()
            .register(&mut reader, mio1::Token(index), mio1::Interest::READABLE)?;
        self.readers.push(reader);
        self.taken.push(std::collections::VecDeque::new());
        Ok(index)
    }

    fn wait(&mut self, timeout: Duration) -> io::Result<()> {
        if self.readers.is_empty() {
            std::thread::sleep(timeout);
            return Ok(());
        }
        match self.poll.poll(&mut self.events, Some(timeout)) {
            Err(e) if e.kind() == io::ErrorKind::Interrupted => Ok(()),
            r => r,
        }
    }

    fn take(&mut self, reader: usize) -> io::Result<Option<Received>> {
        let (Some(r), Some(taken)) = (self.readers.get_mut(reader), self.taken.get_mut(reader))
        else {
            return Err(io::Error::other(format!("no reader {reader}")));
        };
        if taken.is_empty() {
            // One call for all that is waiting: taking one sample at a time costs RustDDS a
            // search of its cache per sample.
            let samples = r
                .take(TAKE_BATCH, ReadCondition::not_read())
                .map_err(|e| other("cannot take samples", e))?;
            taken.extend(samples.into_iter().map(|s| {
                let source_time_nanos = s.sample_info().source_timestamp().map(ticks_to_nanos);
                let raw = s.into_value();
                let mut cdr = Vec::with_capacity(raw.data.len() + 4);
                cdr.extend_from_slice(&raw.representation);
                cdr.extend_from_slice(&[0, 0]);
                cdr.extend_from_slice(&raw.data);
                Received {
                    cdr,
                    source_time_nanos,
                }
            }));
        }
        Ok(taken.pop_front())
    }
}

/// Most samples taken from a reader at once.
const TAKE_BATCH: usize = 256;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rtps_time_converts_to_nanoseconds() {
        let t = rustdds::Timestamp::from_ticks((12u64 << 32) | (1u64 << 31));
        assert_eq!(ticks_to_nanos(t), 12_500_000_000);
    }
}
