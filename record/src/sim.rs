//! The simulated phantom bench as recorder sources: one source steps the bench (stylus, tip
//! commands, controller, joint commands, EM tracker, events, static calibration) and one source
//! per camera renders and JPEG-encodes the frames the bench asks for, on its own thread.
//!
//! Run as fast as possible, the bench blocks on full queues and the log time is simulated;
//! with `realtime`, it is paced to the wall clock as hardware would be, a camera that falls
//! behind drops frames, and every drop is counted.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::time::{Duration, Instant};

use ctr_bench::{Bench, FrameRequest, Output, SimCamera};
use ctr_formats::msgs::{
    CameraCalibration, CameraInfo, CompressedImage, ControllerStep, EmSample, Header, JointState,
    OmniButtonEvent, OmniState, Path, PointStamped, PoseStamped, SessionEvent, TfMessage,
};
use ctr_formats::topics;

use crate::error::{RecordError, Result};
use crate::queue::Overflow;
use crate::source::{ChannelSpec, Publisher, Source, StopSignal};

/// Local channel indices of the bench source (the order of `BenchSource::channels`).
mod ch {
    pub const STYLUS: usize = 0;
    pub const BUTTON: usize = 1;
    pub const TIP_COMMAND: usize = 2;
    pub const JOINT_COMMAND: usize = 3;
    pub const CONTROLLER_STEP: usize = 4;
    pub const EM_POSE: usize = 5;
    pub const EM_SAMPLE: usize = 6;
    pub const BACKBONE: usize = 7;
    pub const DESIRED_SHAPE: usize = 8;
    pub const EVENT: usize = 9;
    pub const TF_STATIC: usize = 10;
    /// Then two per camera: camera info, calibration.
    pub const CAMERAS: usize = 11;
}

/// Shared progress of the simulated session (for the progress display).
#[derive(Debug, Default)]
pub struct SimProgress {
    /// Session time reached (ns since the session start).
    pub session_nanos: AtomicU64,
}

/// The source that steps the bench.
pub struct BenchSource {
    bench: Bench,
    epoch_nanos: u64,
    realtime: bool,
    end_nanos: u64,
    cameras: Vec<SyncSender<FrameRequest>>,
    late_frames: Vec<Arc<AtomicU64>>,
    progress: Arc<SimProgress>,
}

/// One camera's renderer.
pub struct CameraSource {
    name: String,
    camera: SimCamera,
    requests: Receiver<FrameRequest>,
    late_frames: Arc<AtomicU64>,
    realtime: bool,
}

/// Build the bench source and its camera sources. `epoch_nanos` is the session start (ns
/// since the Unix epoch); `duration_nanos` cuts the session short if given.
pub fn bench_sources(
    mut bench: Bench,
    epoch_nanos: u64,
    realtime: bool,
    duration_nanos: Option<u64>,
    progress: Arc<SimProgress>,
) -> (BenchSource, Vec<CameraSource>) {
    bench.set_epoch_nanos(epoch_nanos);
    let mut cameras = Vec::new();
    let mut senders = Vec::new();
    let mut late = Vec::new();
    for camera in bench.cameras() {
        // A few frames of slack: enough to absorb jitter, small enough that a camera that
        // cannot keep up in real time shows as drops rather than growing latency.
        let (tx, rx) = sync_channel(4);
        let late_frames = Arc::new(AtomicU64::new(0));
        senders.push(tx);
        late.push(Arc::clone(&late_frames));
        cameras.push(CameraSource {
            name: camera.model.name.clone(),
            camera: camera.clone(),
            requests: rx,
            late_frames,
            realtime,
        });
    }
    let full = bench.duration_nanos();
    let end_nanos = duration_nanos.map_or(full, |d| d.min(full));
    let source = BenchSource {
        bench,
        epoch_nanos,
        realtime,
        end_nanos,
        cameras: senders,
        late_frames: late,
        progress,
    };
    (source, cameras)
}

impl BenchSource {
    /// Session length that will be simulated (ns).
    pub fn end_nanos(&self) -> u64 {
        self.end_nanos
    }

    fn publish_output(&mut self, out: &mut Publisher, t: u64, o: Output) -> Result<()> {
        match o {
            Output::Stylus(m) => out.publish(ch::STYLUS, t, &m)?,
            Output::Button(m) => out.publish(ch::BUTTON, t, &m)?,
            Output::TipCommand(m) => out.publish(ch::TIP_COMMAND, t, &m)?,
            Output::JointCommand(m) => out.publish(ch::JOINT_COMMAND, t, &m)?,
            Output::ControllerStep(m) => out.publish(ch::CONTROLLER_STEP, t, &m)?,
            Output::EmPose(m) => out.publish(ch::EM_POSE, t, &m)?,
            Output::EmSample(m) => out.publish(ch::EM_SAMPLE, t, &m)?,
            Output::Backbone(m) => out.publish(ch::BACKBONE, t, &m)?,
            Output::DesiredShape(m) => out.publish(ch::DESIRED_SHAPE, t, &m)?,
            Output::Event(m) => out.publish(ch::EVENT, t, &m)?,
            Output::Tf(m) => out.publish(ch::TF_STATIC, t, &m)?,
            Output::CameraInfo(i, m) => out.publish(ch::CAMERAS + 2 * i, t, &m)?,
            Output::Calibration(i, m) => out.publish(ch::CAMERAS + 2 * i + 1, t, &m)?,
            Output::Frame(req) => {
                let i = req.camera;
                let Some(tx) = self.cameras.get(i) else {
                    return Err(RecordError::Source {
                        source_name: "bench".into(),
                        reason: format!("frame request for unknown camera {i}"),
                    });
                };
                if self.realtime {
                    match tx.try_send(req) {
                        Ok(()) => {}
                        Err(TrySendError::Full(_)) => {
                            self.late_frames[i].fetch_add(1, Ordering::Relaxed);
                        }
                        Err(TrySendError::Disconnected(_)) => {}
                    }
                } else {
                    // A camera thread that has gone reports its own error.
                    let _ = tx.send(req);
                }
                true
            }
        };
        Ok(())
    }
}

impl Source for BenchSource {
    fn name(&self) -> &str {
        "bench"
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        let mut c = vec![
            ChannelSpec::of::<OmniState>(topics::PHANTOM_STATE),
            ChannelSpec::of::<OmniButtonEvent>(topics::PHANTOM_BUTTON),
            ChannelSpec::of::<PointStamped>(topics::TIP_COMMAND),
            ChannelSpec::of::<JointState>(topics::JOINT_COMMAND),
            ChannelSpec::of::<ControllerStep>(topics::CONTROLLER_STEP),
            ChannelSpec::of::<PoseStamped>(topics::EM_TIP_POSE),
            ChannelSpec::of::<EmSample>(topics::EM_TIP_SAMPLE),
            ChannelSpec::of::<Path>(topics::BACKBONE),
            ChannelSpec::of::<Path>(topics::DESIRED_SHAPE),
            ChannelSpec::of::<SessionEvent>(topics::SESSION_EVENT),
            ChannelSpec::of::<TfMessage>(topics::TF_STATIC),
        ];
        for cam in self.bench.cameras() {
            let name = &cam.model.name;
            c.push(ChannelSpec::of::<CameraInfo>(&topics::camera_info_topic(
                name,
            )));
            c.push(ChannelSpec::of::<CameraCalibration>(
                &topics::camera_calibration_topic(name),
            ));
        }
        c
    }

    fn overflow(&self) -> Overflow {
        if self.realtime {
            Overflow::DropNewest
        } else {
            Overflow::Block
        }
    }

    fn run(&mut self, out: &mut Publisher, stop: &StopSignal) -> Result<()> {
        let started = Instant::now();
        for o in self.bench.static_outputs(self.epoch_nanos) {
            self.publish_output(out, self.epoch_nanos, o)?;
        }
        let mut last_time = 0;
        while !stop.is_stopped() {
            let Some(tick) = self.bench.tick()? else {
                break;
            };
            if tick.time_nanos > self.end_nanos {
                break;
            }
            last_time = tick.time_nanos;
            if self.realtime {
                let due = Duration::from_nanos(tick.time_nanos);
                let now = started.elapsed();
                if due > now + Duration::from_millis(1) {
                    std::thread::sleep(due - now);
                }
            }
            let t = self.epoch_nanos + tick.time_nanos;
            for o in tick.outputs {
                self.publish_output(out, t, o)?;
            }
            self.progress
                .session_nanos
                .store(tick.time_nanos, Ordering::Relaxed);
        }
        if last_time < self.bench.duration_nanos() {
            let why = if stop.is_stopped() {
                "stopped by a signal"
            } else {
                "cut by --duration"
            };
            let t = self.epoch_nanos + last_time;
            let event = SessionEvent {
                header: Header::new(t, "robot"),
                event: "session_end".into(),
                detail: format!("{why} at {:.3} s", last_time as f64 * 1e-9),
            };
            out.publish(ch::EVENT, t, &event)?;
        }
        // Dropping the senders ends the camera threads once they have rendered what is queued.
        self.cameras.clear();
        Ok(())
    }
}

impl Source for CameraSource {
    fn name(&self) -> &str {
        &self.name
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        vec![ChannelSpec::of::<CompressedImage>(
            &topics::camera_image_topic(&self.name),
        )]
    }

    fn overflow(&self) -> Overflow {
        if self.realtime {
            Overflow::DropNewest
        } else {
            Overflow::Block
        }
    }

    fn queue_bytes(&self) -> usize {
        256 << 20
    }

    fn run(&mut self, out: &mut Publisher, _stop: &StopSignal) -> Result<()> {
        let mut reported_late = 0;
        // Runs until the bench source hangs up, so every frame it asked for is rendered.
        while let Ok(req) = self.requests.recv() {
            let t = req.stamp_nanos;
            let jpeg = self.camera.render_jpeg(&req.scene, req.frame_index)?;
            let msg = CompressedImage {
                header: Header::new(t, &self.camera.model.optical_frame()),
                format: "jpeg".into(),
                data: jpeg,
            };
            out.publish(0, t, &msg)?;
            let late = self.late_frames.load(Ordering::Relaxed);
            for _ in reported_late..late {
                out.count_drop(0);
            }
            reported_late = late;
        }
        let late = self.late_frames.load(Ordering::Relaxed);
        for _ in reported_late..late {
            out.count_drop(0);
        }
        Ok(())
    }
}
