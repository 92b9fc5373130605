//! The NDI tracker as a recording [`Source`]: each new tracker frame (by its frame number,
//! however often it is polled) becomes, per tool, an `EmSample` in the tracker's frame
//! (`/<name>/<tool>/raw`), the same sample registered into the robot frame
//! (`/<name>/<tool>/sample`, as the bench writes it) and, where the tool was measured within
//! the volume, its registered `PoseStamped` (`/<name>/<tool>/pose`). A missing, out-of-volume
//! or disabled tool gets its samples with that status, so gaps show; no pose is written for a
//! frame that has none.
//!
//! Device time comes from the frame number at the tracker's frame rate, anchored once (per
//! connection) to the host clock: it is the messages' `publish_time` and header stamp; the
//! log time is the host's. A lost device (the port gone, or polls unanswered for a while) is a
//! `device_lost` session event; the source reopens it with back-off and says `device_back`
//! when it answers, while the other sources keep recording.

use std::io;
use std::time::{Duration, Instant};

use ctr_formats::events::EventKind;
use ctr_formats::msgs::{EmSample, Header, Point, Pose, PoseStamped, Quaternion};

use super::tracker::{Faults, NdiError, Tracker, TrackerSettings, Transport};
use super::tracking::{HandleState, TrackingFrame, port_status};
use crate::error::{RecordError, Result};
use crate::source::{ChannelSpec, FaultCounts, Publisher, Source, StopSignal, retry_with_backoff};

/// A rigid transform `robot_from_em`: registered = rotation * tracker + translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Registration {
    /// Translation (m).
    pub translation_m: [f64; 3],
    /// Rotation as a unit quaternion `(x, y, z, w)`.
    pub rotation_xyzw: [f64; 4],
}

impl Default for Registration {
    fn default() -> Self {
        Self {
            translation_m: [0.0; 3],
            rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
        }
    }
}

/// Hamilton product of `(x, y, z, w)` quaternions.
fn qmul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

impl Registration {
    /// `pose` (in the tracker's frame) in the robot frame.
    pub fn apply(&self, pose: &Pose) -> Pose {
        let q = self.rotation_xyzw;
        let p = pose.position;
        // q p q*
        let r = qmul(qmul(q, [p.x, p.y, p.z, 0.0]), [-q[0], -q[1], -q[2], q[3]]);
        let t = self.translation_m;
        let o = pose.orientation;
        let qo = qmul(q, [o.x, o.y, o.z, o.w]);
        Pose {
            position: Point {
                x: r[0] + t[0],
                y: r[1] + t[1],
                z: r[2] + t[2],
            },
            orientation: Quaternion {
                x: qo[0],
                y: qo[1],
                z: qo[2],
                w: qo[3],
            },
        }
    }
}

/// What an NDI source records and how it talks to the tracker.
#[derive(Debug, Clone)]
pub struct NdiConfig {
    /// The source's name and topic prefix (`aurora`: `/aurora/<tool>/pose`), also the
    /// tracker's frame id.
    pub name: String,
    /// Names of the enabled port handles, in ascending handle order.
    pub tools: Vec<String>,
    /// Start-up and reply timing.
    pub tracker: TrackerSettings,
    /// The tracker's frame rate (Hz): device time from frame numbers (Aurora: 40).
    pub frame_hz: f64,
    /// How often a frame is asked for (faster than `frame_hz`: each frame is written once).
    pub poll_interval: Duration,
    /// `robot_from_em`.
    pub registration: Registration,
    /// How long polls may fail in a row (timeouts, bad replies; at least 3 of them) before
    /// the tracker counts as lost and is reopened.
    pub lost_after: Duration,
    /// First and longest wait between attempts to reopen a lost tracker.
    pub retry: (Duration, Duration),
}

impl NdiConfig {
    /// Defaults for an Aurora: 40 Hz frames, a poll every 10 ms, lost after 2 s of failed
    /// polls, reopened after 0.5 s, then up to every 8 s.
    pub fn new(name: &str, tools: Vec<String>) -> Self {
        Self {
            name: name.to_owned(),
            tools,
            tracker: TrackerSettings::default(),
            frame_hz: 40.0,
            poll_interval: Duration::from_millis(10),
            registration: Registration::default(),
            lost_after: Duration::from_secs(2),
            retry: (Duration::from_millis(500), Duration::from_secs(8)),
        }
    }
}

/// Local channel indices of tool `k`: pose, registered sample, raw sample.
fn channel_indices(k: usize) -> (usize, usize, usize) {
    (3 * k, 3 * k + 1, 3 * k + 2)
}

/// Maps the tracker's frame numbers onto the host clock, anchored at the first frame.
#[derive(Debug, Clone, Copy)]
struct DeviceClock {
    frame0: u32,
    host0_nanos: u64,
}

impl DeviceClock {
    fn nanos(&self, frame: u32, frame_hz: f64) -> u64 {
        let frames = i64::from(frame.wrapping_sub(self.frame0) as i32);
        let dt = frames as f64 * 1e9 / frame_hz;
        (self.host0_nanos as f64 + dt).max(0.0) as u64
    }
}

/// Adds the faults counted between `before` and `now` to `total`.
fn add_faults(total: &FaultCounts, before: &Faults, now: &Faults) {
    total.add("bad_crc", now.bad_crc - before.bad_crc);
    total.add("timeouts", now.timeouts - before.timeouts);
    total.add("garbage", now.garbage - before.garbage);
    total.add("device_errors", now.device_errors - before.device_errors);
}

/// The NDI tracker as a source; `open` (re)opens its transport (the serial port).
pub struct NdiSource<T: Transport, F: FnMut() -> io::Result<T> + Send> {
    config: NdiConfig,
    open: F,
    tracker: Option<Tracker<T>>,
    faults: FaultCounts,
}

impl<T: Transport, F: FnMut() -> io::Result<T> + Send> NdiSource<T, F> {
    /// Opens and starts the tracker now, so that an unreachable device or a tool count that
    /// does not match fails before the recording starts.
    pub fn connect(config: NdiConfig, mut open: F) -> Result<Self> {
        let fail = |reason: String| RecordError::Source {
            source_name: config.name.clone(),
            reason,
        };
        if !(config.frame_hz.is_finite() && config.frame_hz > 0.0) {
            return Err(fail(format!(
                "frame rate {} Hz: must be positive",
                config.frame_hz
            )));
        }
        let transport = open().map_err(|e| fail(format!("cannot open the port: {e}")))?;
        let tracker = Tracker::start(transport, config.tracker.clone())
            .map_err(|e| fail(format!("the tracker did not start: {e}")))?;
        check_tools(&config, tracker.handles()).map_err(fail)?;
        let faults = FaultCounts::default();
        add_faults(&faults, &Faults::default(), &tracker.faults());
        Ok(Self {
            faults,
            config,
            open,
            tracker: Some(tracker),
        })
    }

    /// The faults counted over every connection (`bad_crc`, `timeouts`, `garbage`,
    /// `device_errors`; shared with the recorder, which writes them into the file).
    pub fn fault_counter(&self) -> FaultCounts {
        self.faults.clone()
    }

    /// Adds the live tracker's faults to the total, from `before` (its count when last added).
    fn account(&self, tracker: &Tracker<T>, before: &mut Faults) {
        let now = tracker.faults();
        add_faults(&self.faults, before, &now);
        *before = now;
    }

    /// Tries to reopen the tracker until it starts or `stop`; waits with back-off between.
    fn reconnect(&mut self, stop: &StopSignal) -> Option<Tracker<T>> {
        let (open, config) = (&mut self.open, &self.config);
        retry_with_backoff(stop, config.retry, || {
            let t = open()
                .map_err(NdiError::Lost)
                .and_then(|t| Tracker::start(t, config.tracker.clone()))
                .ok()?;
            check_tools(config, t.handles()).is_ok().then_some(t)
        })
    }

    /// Writes one frame's samples and poses.
    fn publish(
        &self,
        out: &mut Publisher,
        handles: &[u8],
        frame: &TrackingFrame,
        stamp_nanos: u64,
    ) -> Result<()> {
        let name = &self.config.name;
        for (k, tool) in self.config.tools.iter().enumerate() {
            let (pose_ch, sample_ch, raw_ch) = channel_indices(k);
            let handle = handles[k];
            let reading = frame.handles.iter().find(|r| r.handle == handle);
            let (status, pose, rms_m, port) = match reading.map(|r| (r.state, r.port_status)) {
                Some((
                    HandleState::Valid {
                        q_wxyz,
                        position_mm,
                        rms_mm,
                    },
                    port,
                )) => {
                    let pose = Pose {
                        position: Point {
                            x: position_mm[0] * 1e-3,
                            y: position_mm[1] * 1e-3,
                            z: position_mm[2] * 1e-3,
                        },
                        orientation: Quaternion {
                            x: q_wxyz[1],
                            y: q_wxyz[2],
                            z: q_wxyz[3],
                            w: q_wxyz[0],
                        },
                    };
                    let status = if port & port_status::OUT_OF_VOLUME != 0 {
                        EmSample::STATUS_OUT_OF_VOLUME
                    } else {
                        EmSample::STATUS_OK
                    };
                    (status, Some(pose), rms_mm * 1e-3, port)
                }
                Some((HandleState::Missing, port)) => {
                    let status = if port & port_status::OUT_OF_VOLUME != 0 {
                        EmSample::STATUS_OUT_OF_VOLUME
                    } else {
                        EmSample::STATUS_MISSING
                    };
                    (status, None, 0.0, port)
                }
                // Disabled, or not reported at all.
                Some((HandleState::Disabled, port)) => (EmSample::STATUS_DISABLED, None, 0.0, port),
                None => (EmSample::STATUS_MISSING, None, 0.0, 0),
            };
            let frame_number = reading.and_then(|r| r.frame).or(frame.frame_number());
            let raw = EmSample {
                header: Header::new(stamp_nanos, name),
                sensor: tool.clone(),
                pose: pose.unwrap_or_default(),
                rms_error: rms_m,
                status,
                port_status: port,
                frame_number: frame_number.unwrap_or(0),
            };
            let registered_pose = pose.map(|p| self.config.registration.apply(&p));
            let registered = EmSample {
                header: Header::new(stamp_nanos, "robot"),
                pose: registered_pose.unwrap_or_default(),
                ..raw.clone()
            };
            out.publish(raw_ch, stamp_nanos, &raw)?;
            out.publish(sample_ch, stamp_nanos, &registered)?;
            if let (Some(p), EmSample::STATUS_OK) = (registered_pose, status) {
                let msg = PoseStamped {
                    header: Header::new(stamp_nanos, "robot"),
                    pose: p,
                };
                out.publish(pose_ch, stamp_nanos, &msg)?;
            }
        }
        Ok(())
    }
}

/// The configured tools must name the enabled handles one to one.
fn check_tools(config: &NdiConfig, handles: &[u8]) -> std::result::Result<(), String> {
    if handles.len() == config.tools.len() {
        return Ok(());
    }
    let list: Vec<String> = handles.iter().map(|h| format!("{h:02X}")).collect();
    Err(format!(
        "tools = {:?} names {} tool(s), but the tracker enabled {} port handle(s) ({}): name \
         one tool per plugged-in sensor, in ascending handle order",
        config.tools,
        config.tools.len(),
        handles.len(),
        list.join(", ")
    ))
}

impl<T: Transport, F: FnMut() -> io::Result<T> + Send> Source for NdiSource<T, F> {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        let name = &self.config.name;
        self.config
            .tools
            .iter()
            .flat_map(|tool| {
                [
                    ChannelSpec::of::<PoseStamped>(&format!("/{name}/{tool}/pose")),
                    ChannelSpec::of::<EmSample>(&format!("/{name}/{tool}/sample")),
                    ChannelSpec::of::<EmSample>(&format!("/{name}/{tool}/raw")),
                ]
            })
            .collect()
    }

    fn fault_counts(&self) -> Option<FaultCounts> {
        Some(self.faults.clone())
    }

    fn run(&mut self, out: &mut Publisher, stop: &StopSignal) -> Result<()> {
        let mut tracker = self.tracker.take();
        // The faults already in the total: the first tracker's start-up ones (counted by
        // `connect`); none of a reopened tracker's.
        let mut counted = tracker.as_ref().map(Tracker::faults).unwrap_or_default();
        while !stop.is_stopped() {
            let Some(mut t) = tracker.take() else {
                match self.reconnect(stop) {
                    Some(t) => {
                        out.session_event(
                            out.clock().log_time(0),
                            EventKind::DeviceBack,
                            "answering",
                        )?;
                        tracker = Some(t);
                        counted = Faults::default();
                        continue;
                    }
                    None => break,
                }
            };
            let handles = t.handles().to_vec();
            let mut clock: Option<DeviceClock> = None;
            let mut last_frame: Option<u32> = None;
            let mut failed = 0usize;
            let mut last_ok = Instant::now();
            let mut next = Instant::now();
            let lost_because = loop {
                if stop.is_stopped() {
                    break None;
                }
                match t.poll() {
                    Ok(frame) => {
                        (failed, last_ok) = (0, Instant::now());
                        // Once per tracker frame, however often it is polled.
                        if let Some(f) = frame.frame_number().filter(|&f| last_frame != Some(f)) {
                            // A frame number that runs backwards (a restarted counter)
                            // re-anchors the clock.
                            if last_frame.is_some_and(|l| f.wrapping_sub(l) as i32 <= 0) {
                                clock = None;
                            }
                            let c = *clock.get_or_insert_with(|| DeviceClock {
                                frame0: f,
                                host0_nanos: out.clock().log_time(0),
                            });
                            let stamp = c.nanos(f, self.config.frame_hz);
                            self.publish(out, &handles, &frame, stamp)?;
                            last_frame = Some(f);
                        }
                    }
                    Err(e) if e.is_lost() => break Some(ctr_formats::error_chain(&e)),
                    Err(e) => {
                        failed += 1;
                        let quiet = last_ok.elapsed();
                        if failed >= 3 && quiet >= self.config.lost_after {
                            break Some(format!(
                                "{failed} polls in a row failed over {:.1} s, the last: {e}",
                                quiet.as_secs_f64()
                            ));
                        }
                    }
                }
                self.account(&t, &mut counted);
                next += self.config.poll_interval;
                let now = Instant::now();
                if next > now {
                    std::thread::sleep(next - now);
                } else {
                    next = now;
                }
            };
            self.account(&t, &mut counted);
            match lost_because {
                None => {
                    // The session ends: TSTOP, the tracker left idle.
                    let (_, stopped) = t.stop();
                    stopped.map_err(|e| RecordError::Source {
                        source_name: self.config.name.clone(),
                        reason: format!("TSTOP: {e}"),
                    })?;
                }
                Some(why) => {
                    out.session_event(out.clock().log_time(0), EventKind::DeviceLost, &why)?;
                }
            }
        }
        Ok(())
    }
}
