//! The live loop as a recording source: every period it steps the [`LiveController`] with the
//! newest stylus sample and the clutch (fed by taps on the ROS 2 source, [`StylusTap`]), writes
//! what the bench writes (`/ctr/tip_command`, `/ctr/controller_step`, `/ctr/desired_shape`,
//! `/ctr/backbone`, `/ctr/joint_command`) and sends the joint command to the robot through a
//! [`CommandSink`].
//! When the recording stops, the loop stops sending before the file is finished.
//!
//! Steps keep to a fixed schedule from the start (period `1 / rate_hz`). A step that starts
//! late is counted (`late`, and `skipped` for whole periods missed, which are not made up);
//! holds are counted by reason (`stalled`, `clutch`, `overrun`, `failed`, `refused`, and
//! `slowed` for shortened steps); a command the sink refuses is counted (`send_failed`).
//! Each step also writes `/ctr/loop_step` (`ctr_msgs/msg/LoopStep`): how late it started, the
//! controller's computation time, why the command was held if it was, how much it was slowed,
//! and the robot's newest measured joints (a `JointState` topic, when configured) minus the
//! command sent before them.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ctr_formats::msgs::{
    ControllerStep, Header, JointState, LoopStep, OmniButtonEvent, OmniState, Path, PointStamped,
};
use ctr_formats::topics;
use nalgebra::Vector3;

use super::live::LiveController;
use crate::error::{RecordError, Result};
use crate::marks::Button;
use crate::ros2::publish::CommandSink;
use crate::ros2::source::Tap;
use crate::source::{ChannelSpec, FaultCounts, Publisher, Source, StopSignal};

/// The newest stylus sample and clutch state, shared between the ROS 2 source and the loop.
#[derive(Debug, Clone, Default)]
pub struct StylusTap {
    latest: Arc<Mutex<Inputs>>,
}

#[derive(Debug, Clone, Default)]
struct Inputs {
    /// `(arrival ns, position mm)` of the newest stylus sample.
    stylus: Option<(u64, Vector3<f64>)>,
    clutch: bool,
    /// The newest measured joints (m, rad), in `l1..ln, a1..an` order.
    measured: Option<Vec<f64>>,
}

impl StylusTap {
    fn update(&self, f: impl FnOnce(&mut Inputs)) {
        let mut g = self.latest.lock().unwrap_or_else(|p| p.into_inner());
        f(&mut g);
    }

    fn get(&self) -> Inputs {
        self.latest
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// The tap for the robot's measured joints (`JointState`, m and rad), put in `l1..ln,
    /// a1..an` order by their names (in the order given when unnamed).
    pub fn measured(&self, n_tubes: usize) -> Tap {
        let me = self.clone();
        Tap(Arc::new(move |cdr: &[u8], _| {
            let Ok(j) = ctr_formats::decode::<JointState>(cdr) else {
                return;
            };
            let names: Vec<String> = (0..2 * n_tubes)
                .map(|k| ctr_robot::limits::joint_name(k, n_tubes))
                .collect();
            let q: Option<Vec<f64>> = if j.name.is_empty() {
                (j.position.len() == 2 * n_tubes).then(|| j.position.clone())
            } else {
                names
                    .iter()
                    .map(|want| {
                        j.name
                            .iter()
                            .position(|n| n == want)
                            .and_then(|i| j.position.get(i).copied())
                    })
                    .collect()
            };
            if let Some(q) = q {
                me.update(|i| i.measured = Some(q));
            }
        }))
    }

    /// The tap for the stylus topic (`OmniState`, pose in m): positions in mm.
    pub fn stylus(&self) -> Tap {
        let me = self.clone();
        Tap(Arc::new(move |cdr: &[u8], arrived: u64| {
            if let Ok(s) = ctr_formats::decode::<OmniState>(cdr) {
                let p = s.pose.position;
                me.update(|i| i.stylus = Some((arrived, Vector3::new(p.x, p.y, p.z) * 1e3)));
            }
        }))
    }

    /// The tap for the clutch's `OmniButtonEvent` topic.
    pub fn clutch(&self, button: Button) -> Tap {
        let me = self.clone();
        Tap(Arc::new(move |cdr: &[u8], _| {
            if let Ok(b) = ctr_formats::decode::<OmniButtonEvent>(cdr) {
                let down = match button {
                    Button::Grey => b.grey_button != 0,
                    Button::White => b.white_button != 0,
                };
                me.update(|i| i.clutch = down);
            }
        }))
    }
}

/// The loop as a source.
pub struct ControlSource<S: CommandSink> {
    live: LiveController,
    sink: S,
    inputs: StylusTap,
    period: Duration,
    faults: FaultCounts,
}

impl<S: CommandSink> std::fmt::Debug for ControlSource<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControlSource")
            .field("live", &self.live)
            .field("period", &self.period)
            .finish_non_exhaustive()
    }
}

const TIP_COMMAND: usize = 0;
const CONTROLLER_STEP: usize = 1;
const DESIRED_SHAPE: usize = 2;
const JOINT_COMMAND: usize = 3;
const LOOP_STEP: usize = 4;
const BACKBONE: usize = 5;

impl<S: CommandSink> ControlSource<S> {
    /// The loop of `live` at `rate_hz`, its inputs from `inputs`, its commands to `sink`.
    pub fn new(live: LiveController, rate_hz: f64, inputs: StylusTap, sink: S) -> Self {
        // The controller's holds and the loop's own faults, in one counter.
        let faults = live.hold_counter();
        Self {
            live,
            sink,
            inputs,
            period: Duration::from_secs_f64(1.0 / rate_hz),
            faults,
        }
    }

    /// The faults counted (holds by reason, late and skipped steps, failed sends).
    pub fn fault_counter(&self) -> FaultCounts {
        self.faults.clone()
    }
}

impl<S: CommandSink> Source for ControlSource<S> {
    fn name(&self) -> &str {
        "control"
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        vec![
            ChannelSpec::of::<PointStamped>(topics::TIP_COMMAND),
            ChannelSpec::of::<ControllerStep>(topics::CONTROLLER_STEP),
            ChannelSpec::of::<Path>(topics::DESIRED_SHAPE),
            ChannelSpec::of::<JointState>(topics::JOINT_COMMAND),
            ChannelSpec::of::<LoopStep>(topics::LOOP_STEP),
            ChannelSpec::of::<Path>(topics::BACKBONE),
        ]
    }

    fn fault_counts(&self) -> Option<FaultCounts> {
        Some(self.faults.clone())
    }

    fn run(&mut self, out: &mut Publisher, stop: &StopSignal) -> Result<()> {
        let start = Instant::now();
        let mut k: u64 = 0;
        let mut last_sent: Option<Vec<f64>> = None;
        while !stop.is_stopped() {
            let due = start + self.period.mul_f64(k as f64);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
                if stop.is_stopped() {
                    break;
                }
            }
            let late = Instant::now().saturating_duration_since(due);
            if late > self.period / 2 {
                self.faults.add("late", 1);
            }
            // Whole periods missed are not made up.
            let missed = (late.as_nanos() / self.period.as_nanos().max(1)) as u64;
            if missed > 0 {
                self.faults.add("skipped", missed);
            }
            k += 1 + missed;
            let inputs = self.inputs.get();
            let now_nanos = out.clock().log_time(0);
            let step = self.live.step(now_nanos, inputs.stylus, inputs.clutch);
            let measured_minus_command = match (&inputs.measured, &last_sent) {
                (Some(m), Some(c)) if m.len() == c.len() => {
                    m.iter().zip(c).map(|(a, b)| a - b).collect()
                }
                _ => Vec::new(),
            };
            last_sent = Some(step.joint_command.position.clone());
            out.publish(TIP_COMMAND, now_nanos, &step.tip_command)?;
            if let Some(s) = &step.controller_step {
                out.publish(CONTROLLER_STEP, now_nanos, s)?;
            }
            if let Some(d) = &step.desired_shape {
                out.publish(DESIRED_SHAPE, now_nanos, d)?;
            }
            if let Some(b) = &step.backbone {
                out.publish(BACKBONE, now_nanos, b)?;
            }
            let mut cdr = Vec::with_capacity(256);
            ctr_formats::encode_into(&step.joint_command, &mut cdr).map_err(|source| {
                RecordError::Encode {
                    topic: topics::JOINT_COMMAND.to_owned(),
                    source,
                }
            })?;
            if self.sink.send(&cdr, now_nanos).is_err() {
                self.faults.add("send_failed", 1);
            }
            out.publish_encoded(JOINT_COMMAND, now_nanos, cdr)?;
            let record = LoopStep {
                header: Header::new(now_nanos, ""),
                period: self.period.as_secs_f64(),
                lateness: late.as_secs_f64(),
                compute_time: step.compute.as_secs_f64(),
                hold: step.hold.clone().unwrap_or_default(),
                slowed_by: step.slowed_by.unwrap_or(1.0),
                measured_minus_command,
            };
            out.publish(LOOP_STEP, now_nanos, &record)?;
        }
        Ok(())
    }
}
