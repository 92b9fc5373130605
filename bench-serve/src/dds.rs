//! The bench's ROS 2 side over DDS, on this host only: the stylus (what the Touch driver
//! publishes: `OmniState` at 1 kHz on `/phantom/state`, `OmniButtonEvent` on `/phantom/button`
//! when a button changes) and the motor node (it takes `JointState` commands on
//! `/ctr/joint_command` and publishes the joints it reached on `/ctr/joint_state` at 100 Hz).
//! Built on the recorder's DDS participant, writer and reader.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use ctr_formats::msgs::{Header, JointState, OmniButtonEvent};
use ctr_formats::topics;
use ctr_record::StopSignal;
use ctr_record::clock::system_now_nanos;
use ctr_record::ros2::dds::DiscoveryRange;
use ctr_record::ros2::types::{dds_topic_name, dds_type_name};
use ctr_record::ros2::{Bus, CommandSink, DdsBus, DdsPublisher, ReaderQos};

use crate::world::World;

/// Counters of the DDS side, for the status line.
#[derive(Debug, Default)]
pub struct DdsCounts {
    /// Stylus samples published.
    pub stylus: AtomicU64,
    /// Joint commands received.
    pub commands: AtomicU64,
    /// Joint commands that did not decode.
    pub bad_commands: AtomicU64,
}

fn writer(domain: u16, topic: &str, type_name: &str) -> anyhow::Result<DdsPublisher> {
    DdsPublisher::new(domain, DiscoveryRange::Localhost, topic, type_name)
        .map_err(|e| anyhow::anyhow!("DDS domain {domain}: {topic}: {e}"))
}

/// Publishes the stylus at 1 kHz and its buttons on change until `stop`.
///
/// # Errors
///
/// The DDS writers cannot be created.
pub fn run_stylus(
    world: &World,
    domain: u16,
    stop: &StopSignal,
    counts: &DdsCounts,
) -> anyhow::Result<()> {
    let mut state = writer(domain, topics::PHANTOM_STATE, "omni_msgs/msg/OmniState")?;
    let mut buttons = writer(
        domain,
        topics::PHANTOM_BUTTON,
        "omni_msgs/msg/OmniButtonEvent",
    )?;
    let period = Duration::from_millis(1);
    let start = Instant::now();
    let mut k: u32 = 0;
    let mut last_buttons = None;
    while !stop.is_stopped() {
        k = k.wrapping_add(1);
        let due = start + period * k;
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let stamp = system_now_nanos();
        let cdr = ctr_formats::encode(&world.stylus(stamp))?;
        // A sample nobody takes yet is not an error: the recorder may not have joined.
        let _ = state.send(&cdr, stamp);
        counts.stylus.fetch_add(1, Ordering::Relaxed);
        let now = world.buttons();
        if last_buttons != Some(now) {
            last_buttons = Some(now);
            let event = OmniButtonEvent {
                grey_button: i32::from(now.0),
                white_button: i32::from(now.1),
            };
            let _ = buttons.send(&ctr_formats::encode(&event)?, stamp);
        }
    }
    Ok(())
}

/// The motor node: applies each joint command to the world and publishes the joints at
/// 100 Hz until `stop`.
///
/// # Errors
///
/// The DDS participant, reader or writer cannot be created, or the bus fails.
pub fn run_motor(
    world: &Arc<World>,
    domain: u16,
    stop: &StopSignal,
    counts: &DdsCounts,
) -> anyhow::Result<()> {
    let mut bus = DdsBus::join(domain, DiscoveryRange::Localhost)
        .map_err(|e| anyhow::anyhow!("DDS domain {domain}: {e}"))?;
    let reader = bus.subscribe(
        &dds_topic_name(topics::JOINT_COMMAND),
        &dds_type_name("sensor_msgs/msg/JointState"),
        ReaderQos {
            reliable: true,
            transient_local: false,
            depth: 100,
        },
    )?;
    let mut measured = writer(domain, topics::JOINT_STATE, "sensor_msgs/msg/JointState")?;
    let period = Duration::from_millis(10);
    let mut next = Instant::now();
    while !stop.is_stopped() {
        bus.wait(Duration::from_millis(2))?;
        while let Some(sample) = bus.take(reader)? {
            match ctr_formats::decode::<JointState>(&sample.cdr) {
                Ok(cmd) => {
                    counts.commands.fetch_add(1, Ordering::Relaxed);
                    let q: Vec<f64> = cmd
                        .position
                        .iter()
                        .enumerate()
                        .map(|(k, v)| if k < 3 { v * 1e3 } else { *v })
                        .collect();
                    if world.command(&q).is_err() {
                        counts.bad_commands.fetch_add(1, Ordering::Relaxed);
                    }
                }
                Err(_) => {
                    counts.bad_commands.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
        if Instant::now() >= next {
            next += period;
            let stamp = system_now_nanos();
            let q = world.q_mm_rad();
            let msg = JointState {
                header: Header::new(stamp, ""),
                name: topics::JOINT_NAMES.iter().map(|&n| n.to_owned()).collect(),
                position: q
                    .iter()
                    .enumerate()
                    .map(|(k, v)| if k < 3 { v * 1e-3 } else { *v })
                    .collect(),
                velocity: Vec::new(),
                effort: Vec::new(),
            };
            let _ = measured.send(&ctr_formats::encode(&msg)?, stamp);
        }
    }
    Ok(())
}
