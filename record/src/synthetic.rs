//! A load-generating source: fixed-rate channels with payloads of a chosen size, for
//! throughput benchmarks and pipeline tests (e.g. two 1080p30 JPEG streams, the 1 kHz stylus,
//! 40 Hz EM and 1 kHz joint commands).

use std::time::{Duration, Instant};

use ctr_formats::msgs::{
    CompressedImage, EmSample, Header, JointState, OmniState, PoseStamped, RosMessage,
};

use crate::error::Result;
use crate::queue::Overflow;
use crate::source::{ChannelSpec, Publisher, Source, StopSignal};

/// One fixed-rate channel of a synthetic source.
#[derive(Debug, Clone)]
pub struct SyntheticChannel {
    /// Topic and type.
    pub spec: ChannelSpec,
    /// Messages per second.
    pub rate_hz: f64,
    /// The encoded message (the same bytes every time).
    pub cdr: Vec<u8>,
}

impl SyntheticChannel {
    /// A channel publishing `msg` at `rate_hz`.
    pub fn new<M: RosMessage>(topic: &str, rate_hz: f64, msg: &M) -> Result<Self> {
        let cdr = ctr_formats::encode(msg)?;
        Ok(Self {
            spec: ChannelSpec::of::<M>(topic),
            rate_hz,
            cdr,
        })
    }
}

/// Publishes its channels at their rates for `duration` of device time.
#[derive(Debug, Clone)]
pub struct SyntheticSource {
    /// Source name.
    pub name: String,
    /// The channels.
    pub channels: Vec<SyntheticChannel>,
    /// Device time to cover.
    pub duration: Duration,
    /// Device time of the first message (ns since the epoch).
    pub epoch_nanos: u64,
    /// Pace to the wall clock (and drop on a full queue) instead of running flat out
    /// (blocking on a full queue).
    pub realtime: bool,
    /// Queue capacity in bytes.
    pub queue_bytes: usize,
}

/// Deterministic bytes that do not compress (a stand-in for JPEG data).
pub fn incompressible(len: usize, seed: u64) -> Vec<u8> {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..len)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 24) as u8
        })
        .collect()
}

impl SyntheticSource {
    /// The full load as two sources' worth of channels in one: two 1080p30 JPEG
    /// streams of `jpeg_bytes` each, the 1 kHz stylus, 1 kHz joint commands, 40 Hz EM.
    pub fn session_load(duration: Duration, jpeg_bytes: usize, realtime: bool) -> Result<Self> {
        let image = |seed| CompressedImage {
            header: Header::new(0, "cam_optical"),
            format: "jpeg".into(),
            data: incompressible(jpeg_bytes, seed),
        };
        let joints = JointState {
            header: Header::new(0, "robot"),
            name: ["l1", "l2", "l3", "a1", "a2", "a3"]
                .map(String::from)
                .to_vec(),
            position: vec![0.045, 0.035, 0.025, 0.1, 0.2, 0.3],
            velocity: vec![],
            effort: vec![],
        };
        let channels = vec![
            SyntheticChannel::new("/cam_yz/image/compressed", 30.0, &image(1))?,
            SyntheticChannel::new("/cam_xz/image/compressed", 30.0, &image(2))?,
            SyntheticChannel::new("/phantom/state", 1000.0, &OmniState::default())?,
            SyntheticChannel::new("/ctr/joint_command", 1000.0, &joints)?,
            SyntheticChannel::new("/aurora/tip/pose", 40.0, &PoseStamped::default())?,
            SyntheticChannel::new("/aurora/tip/sample", 40.0, &EmSample::default())?,
        ];
        Ok(Self {
            name: "synthetic".into(),
            channels,
            duration,
            epoch_nanos: 1_700_000_000_000_000_000,
            realtime,
            queue_bytes: 64 << 20,
        })
    }

    /// Bytes of payload per second of device time.
    pub fn bytes_per_second(&self) -> f64 {
        self.channels
            .iter()
            .map(|c| c.rate_hz * c.cdr.len() as f64)
            .sum()
    }
}

impl Source for SyntheticSource {
    fn name(&self) -> &str {
        &self.name
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        self.channels.iter().map(|c| c.spec.clone()).collect()
    }

    fn overflow(&self) -> Overflow {
        if self.realtime {
            Overflow::DropNewest
        } else {
            Overflow::Block
        }
    }

    fn queue_bytes(&self) -> usize {
        self.queue_bytes
    }

    fn run(&mut self, out: &mut Publisher, stop: &StopSignal) -> Result<()> {
        let end = self.duration.as_nanos() as u64;
        let rates: Vec<f64> = self.channels.iter().map(|c| c.rate_hz.max(1e-3)).collect();
        // Message k of a channel is due at k / rate (computed, not accumulated, so rounding
        // never adds a message).
        let due = |k: u64, rate: f64| (k as f64 * 1e9 / rate).round() as u64;
        let mut count = vec![0u64; self.channels.len()];
        let start = Instant::now();
        while !stop.is_stopped() {
            // The channel due first.
            let Some((k, t)) = count
                .iter()
                .zip(&rates)
                .map(|(&n, &r)| due(n, r))
                .enumerate()
                .min_by_key(|(_, t)| *t)
            else {
                break;
            };
            if t >= end {
                break;
            }
            if self.realtime {
                let due = Duration::from_nanos(t);
                let now = start.elapsed();
                if due > now + Duration::from_micros(500) {
                    std::thread::sleep(due - now);
                }
            }
            out.publish_encoded(k, self.epoch_nanos + t, self.channels[k].cdr.clone())?;
            count[k] += 1;
        }
        Ok(())
    }
}
