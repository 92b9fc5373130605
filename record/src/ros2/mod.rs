//! ROS 2 topics over DDS, with no ROS installation: the recording source subscribes with
//! RustDDS (a pure-Rust RTPS stack) and stores each message as the CDR bytes that arrived, as
//! `ros2 bag record` does.
//!
//! Without I/O: ROS 2 names on DDS and the message types a session records ([`types`]), the
//! reader's QoS from what the publishers offer ([`qos`]). Over a [`Bus`]: the source that
//! follows the publishers of its topics and records what they send ([`source`]). The bus of a
//! session is a DDS participant on a domain ([`dds`]). Commands go out through a
//! [`CommandSink`], a DDS writer of its own ([`publish`]).

pub mod dds;
pub mod publish;
pub mod qos;
pub mod source;
pub mod types;

pub use dds::{Bus, DdsBus, Offer, Received};
pub use publish::{CommandSink, DdsPublisher};
pub use qos::ReaderQos;
pub use source::{Ros2Config, Ros2Source, Ros2Topic};
pub use types::Ros2Type;
