//! Publishing on a ROS 2 topic over DDS (what the live loop sends a motor node): messages
//! already encoded as CDR (the bytes the file stores) go out as they are, with the writer's
//! source timestamp set to the message's stamp. The writer's QoS is ROS 2's default for
//! commands: reliable, volatile, keep last 10. [`CommandSink`] is the seam the loop publishes
//! through; [`DdsPublisher`] is it on a DDS participant of its own.

use std::convert::Infallible;
use std::io;
use std::time::Duration;

use rustdds::no_key::{DataWriter, SerializerAdapter};
use rustdds::policy::{Durability, History, Reliability};
use rustdds::{
    DataWriterStatus, DomainParticipant, QosPolicyBuilder, RepresentationIdentifier, StatusEvented,
    TopicKind,
};

use super::dds::{DiscoveryRange, participant};
use super::types::{dds_topic_name, dds_type_name};

/// Where the loop's commands go.
pub trait CommandSink: Send {
    /// Sends one message (CDR with its 4-byte encapsulation header, as encoded for the file)
    /// stamped `stamp_nanos`.
    ///
    /// # Errors
    ///
    /// Not little-endian plain CDR, or the writer failed.
    fn send(&mut self, cdr: &[u8], stamp_nanos: u64) -> io::Result<()>;

    /// Subscribers matched now.
    fn subscribers(&mut self) -> usize;
}

/// A message's CDR body (after the encapsulation header).
#[derive(Debug, Clone)]
pub struct CdrBody(Vec<u8>);

/// Hands the body to RustDDS as it is, little-endian plain CDR.
#[derive(Debug)]
pub struct RawSerializer;

impl SerializerAdapter<CdrBody> for RawSerializer {
    type Error = Infallible;

    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }

    fn to_bytes(value: &CdrBody) -> Result<bytes::Bytes, Infallible> {
        Ok(bytes::Bytes::copy_from_slice(&value.0))
    }
}

/// A publisher of one topic on a DDS participant of its own.
pub struct DdsPublisher {
    topic: String,
    writer: DataWriter<CdrBody, RawSerializer>,
    /// Matched subscribers, from the writer's status events.
    matched: usize,
    // Kept alive with the writer.
    _participant: DomainParticipant,
}

impl std::fmt::Debug for DdsPublisher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DdsPublisher")
            .field("topic", &self.topic)
            .finish_non_exhaustive()
    }
}

fn other(what: &str, e: impl std::fmt::Display) -> io::Error {
    io::Error::other(format!("{what}: {e}"))
}

/// `nanos` since the epoch as an RTPS timestamp (seconds and 2^-32 fractions).
fn rtps_time(nanos: u64) -> rustdds::Timestamp {
    let secs = nanos / 1_000_000_000;
    let frac = ((nanos % 1_000_000_000) << 32) / 1_000_000_000;
    rustdds::Timestamp::from_ticks((secs << 32) | frac)
}

impl DdsPublisher {
    /// Advertises ROS 2 `topic` of ROS type `type_name` on `domain`, discovering over `range`.
    ///
    /// # Errors
    ///
    /// The participant, topic or writer could not be created.
    pub fn new(
        domain: u16,
        range: DiscoveryRange,
        topic: &str,
        type_name: &str,
    ) -> io::Result<Self> {
        let participant = participant(domain, range)?;
        let policies = QosPolicyBuilder::new()
            .reliability(Reliability::Reliable {
                max_blocking_time: rustdds::Duration::from_millis(100),
            })
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: 10 })
            .build();
        let t = participant
            .create_topic(
                dds_topic_name(topic),
                dds_type_name(type_name),
                &policies,
                TopicKind::NoKey,
            )
            .map_err(|e| other(&format!("cannot create topic {topic}"), e))?;
        let publisher = participant
            .create_publisher(&policies)
            .map_err(|e| other("cannot create a publisher", e))?;
        let writer = publisher
            .create_datawriter_no_key::<CdrBody, RawSerializer>(&t, Some(policies))
            .map_err(|e| other(&format!("cannot advertise {topic}"), e))?;
        Ok(Self {
            topic: topic.to_owned(),
            writer,
            matched: 0,
            _participant: participant,
        })
    }

    /// Waits up to `timeout` until every matched subscriber acknowledged what was sent.
    pub fn wait_for_acks(&self, timeout: Duration) -> bool {
        self.writer
            .wait_for_acknowledgments(timeout)
            .unwrap_or(false)
    }
}

impl CommandSink for DdsPublisher {
    fn send(&mut self, cdr: &[u8], stamp_nanos: u64) -> io::Result<()> {
        let Some(body) = cdr.strip_prefix(&[0x00, 0x01, 0x00, 0x00]) else {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{}: not little-endian plain CDR", self.topic),
            ));
        };
        self.writer
            .write(CdrBody(body.to_vec()), Some(rtps_time(stamp_nanos)))
            .map_err(|e| other(&format!("cannot publish on {}", self.topic), e))
    }

    fn subscribers(&mut self) -> usize {
        while let Some(status) = self.writer.try_recv_status() {
            if let DataWriterStatus::PublicationMatched { current, .. } = status {
                self.matched = usize::try_from(current.count()).unwrap_or(0);
            }
        }
        self.matched
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_become_rtps_time() {
        let t = rtps_time(12_500_000_000);
        assert_eq!(t.to_ticks(), (12u64 << 32) | (1u64 << 31));
    }
}
