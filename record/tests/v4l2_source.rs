//! The V4L2 camera source over a mock capture device (a fake of ours, written from the V4L2
//! documentation: a driver that picks the nearest format it has, fills queued buffers and
//! hands them out with sequence numbers and timestamps, and vanishes with `ENODEV` when
//! unplugged). What it shows: format negotiation (the camera's choice reported, no MJPEG
//! refused, intrinsics of another size refused), one buffer held at a time and every one given
//! back, sequence gaps counted as drops, error buffers and cut JPEGs counted and skipped,
//! `CLOCK_MONOTONIC` stamps mapped onto the host clock exactly, other stamps anchored once, an
//! unplugged camera lost, reopened and back. No real device or driver took part.

use std::collections::VecDeque;
use std::io;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ctr_formats::SessionReader;
use ctr_formats::msgs::{CompressedImage, SessionEvent};
use ctr_record::camera::CameraConfig;
use ctr_record::camera::v4l2::{
    BufferMeta, CaptureDevice, Format, FormatRequest, FourCc, Frame, TimestampClock, V4l2Config,
    V4l2Source,
};
use ctr_record::{Clock, PipelineSettings, Recorder, StopSignal};

/// What the mock driver does at each `next_frame`.
#[derive(Clone)]
enum Step {
    Frame(Frame),
    /// Unplugged: this and every later call fail with `ENODEV`.
    Gone,
}

/// What the mock saw of how it was used, across reopenings.
#[derive(Default, Debug)]
struct Seen {
    buffers_asked: Vec<u32>,
    /// Buffers handed out and not yet given back, at most.
    most_held: usize,
    given_back: usize,
    handed_out: usize,
}

struct MockDevice {
    /// (fourcc, width, height, fps) the camera has.
    modes: Vec<(FourCc, u32, u32, u32)>,
    steps: VecDeque<Step>,
    buffers: u32,
    held: usize,
    gone: bool,
    monotonic_nanos: u64,
    seen: Arc<Mutex<Seen>>,
}

impl MockDevice {
    fn new(modes: &[(FourCc, u32, u32, u32)], steps: Vec<Step>, seen: &Arc<Mutex<Seen>>) -> Self {
        Self {
            modes: modes.to_vec(),
            steps: steps.into(),
            buffers: 0,
            held: 0,
            gone: false,
            monotonic_nanos: 5_000_000_000,
            seen: Arc::clone(seen),
        }
    }
}

impl CaptureDevice for MockDevice {
    fn describe(&self) -> String {
        "/dev/video9 (Mock Camera)".into()
    }

    fn negotiate(&mut self, request: &FormatRequest) -> io::Result<Format> {
        // As VIDIOC_S_FMT: MJPEG at the size asked if offered, else its first MJPEG size, else
        // whatever the camera has.
        let mjpeg: Vec<_> = self.modes.iter().filter(|m| m.0 == FourCc::MJPG).collect();
        let mode = request
            .size
            .and_then(|(w, h)| mjpeg.iter().find(|m| (m.1, m.2) == (w, h)).copied())
            .or_else(|| mjpeg.first().copied())
            .unwrap_or(&self.modes[0]);
        Ok(Format {
            fourcc: mode.0,
            width: mode.1,
            height: mode.2,
            interval: Some((1, mode.3)),
        })
    }

    fn start(&mut self, buffers: u32) -> io::Result<u32> {
        self.seen.lock().unwrap().buffers_asked.push(buffers);
        self.buffers = buffers;
        Ok(buffers)
    }

    fn next_frame(&mut self, timeout: Duration) -> io::Result<Option<Frame>> {
        if self.gone {
            return Err(io::Error::from_raw_os_error(19));
        }
        let mut seen = self.seen.lock().unwrap();
        // The previous buffer goes back to the driver first.
        if self.held > 0 {
            self.held -= 1;
            seen.given_back += 1;
        }
        match self.steps.pop_front() {
            None => {
                drop(seen);
                std::thread::sleep(timeout.min(Duration::from_millis(5)));
                Ok(None)
            }
            Some(Step::Gone) => {
                self.gone = true;
                Err(io::Error::from_raw_os_error(19))
            }
            Some(Step::Frame(f)) => {
                assert!(self.buffers > 0, "a frame before start");
                self.held += 1;
                seen.handed_out += 1;
                seen.most_held = seen.most_held.max(self.held);
                Ok(Some(f))
            }
        }
    }

    fn monotonic_now_nanos(&self) -> u64 {
        self.monotonic_nanos
    }
}

fn frame(sequence: u32, timestamp_nanos: u64, clock: TimestampClock, data: &[u8]) -> Step {
    Step::Frame(Frame {
        meta: BufferMeta {
            sequence,
            timestamp_nanos,
            clock,
            error: false,
        },
        data: data.to_vec(),
    })
}

const MODES: [(FourCc, u32, u32, u32); 3] = [
    (FourCc(*b"YUYV"), 640, 480, 30),
    (FourCc::MJPG, 1280, 720, 30),
    (FourCc::MJPG, 640, 360, 60),
];

fn config(request: FormatRequest) -> V4l2Config {
    let mut camera = CameraConfig::new("cam_usb");
    camera.retry = (Duration::from_millis(10), Duration::from_millis(40));
    camera.lost_after = Duration::from_secs(5);
    V4l2Config {
        camera,
        request,
        buffers: 4,
    }
}

/// Records `source` until `done` says the device has nothing more to give.
fn record<S: ctr_record::Source + 'static>(
    source: S,
    path: &Path,
    done: impl Fn() -> bool + Send + 'static,
) {
    let mut rec = Recorder::create(path, PipelineSettings::default(), Clock::wall()).unwrap();
    rec.add_session_events().unwrap();
    rec.add_source(Box::new(source)).unwrap();
    let stop = StopSignal::new();
    let s = stop.clone();
    let watcher = std::thread::spawn(move || {
        while !done() {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(100));
        s.stop();
    });
    rec.run(&stop, |_| {}).unwrap();
    watcher.join().unwrap();
}

#[test]
fn frames_are_recorded_as_the_driver_gave_them_with_drops_and_faults_counted() {
    let f = crate::camera::frames(8);
    let mono = TimestampClock::Monotonic;
    let mut padded = f[3].clone();
    padded.extend([0u8; 100]);
    let steps = vec![
        frame(10, 4_000_000_000, mono, &f[0]),
        frame(11, 4_033_333_000, mono, &f[1]),
        // The driver lost 12..=14 (no buffer was free).
        frame(15, 4_166_666_000, mono, &f[2]),
        // Zero padding after the image, as some UVC cameras leave.
        frame(16, 4_200_000_000, mono, &padded),
        Step::Frame(Frame {
            meta: BufferMeta {
                sequence: 17,
                timestamp_nanos: 4_233_333_000,
                clock: mono,
                error: true,
            },
            data: f[4].clone(),
        }),
        // Cut short.
        frame(18, 4_266_666_000, mono, &f[5][..f[5].len() / 2]),
        frame(19, 4_300_000_000, mono, &f[6]),
    ];
    let seen = Arc::new(Mutex::new(Seen::default()));
    let devices = Arc::new(Mutex::new(vec![MockDevice::new(&MODES, steps, &seen)]));
    let request = FormatRequest {
        size: Some((1920, 1080)),
        fps: Some(30),
    };
    let d = Arc::clone(&devices);
    let before = ctr_record::clock::system_now_nanos();
    let source = V4l2Source::connect(config(request), move || {
        d.lock()
            .unwrap()
            .pop()
            .ok_or_else(|| io::Error::from_raw_os_error(2))
    })
    .unwrap();
    let after = ctr_record::clock::system_now_nanos();
    // The camera has no 1920x1080: its choice is what is reported.
    let format = source.format().unwrap();
    assert_eq!(
        (format.fourcc, format.width, format.height),
        (FourCc::MJPG, 1280, 720)
    );
    assert_eq!(format.fps(), Some(30.0));
    assert_eq!(format.to_string(), "MJPG 1280x720 at 30.000 fps");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v4l2.mcap");
    let s = Arc::clone(&seen);
    record(source, &path, move || s.lock().unwrap().handed_out == 7);

    let reader = SessionReader::open(&path).unwrap();
    let images = reader
        .decoded::<CompressedImage>("/cam_usb/image/compressed")
        .unwrap();
    let got: Vec<&[u8]> = images.iter().map(|m| m.msg.data.as_slice()).collect();
    let want: Vec<&[u8]> = [0, 1, 2, 3, 6].iter().map(|&i| f[i].as_slice()).collect();
    assert!(got == want, "{} frames, not the driver's bytes", got.len());
    // Monotonic stamps: the offset to the host clock read at stream start (the mock's
    // monotonic clock reads 5 s then), the spacing kept to the nanosecond.
    let stamps: Vec<u64> = images
        .iter()
        .map(|m| m.msg.header.stamp.to_nanos())
        .collect();
    assert_eq!(stamps[1] - stamps[0], 33_333_000);
    assert_eq!(stamps[4] - stamps[0], 300_000_000);
    // The first frame was captured 1 s before the stream started on the mock's clock.
    let start_host = stamps[0] + 1_000_000_000;
    assert!(
        start_host >= before && start_host <= after,
        "{before} {start_host} {after}"
    );
    assert!(
        images
            .iter()
            .all(|m| m.publish_time_nanos == m.msg.header.stamp.to_nanos())
    );
    let stats = reader.recording_stats().unwrap().unwrap();
    assert_eq!(
        stats.per_topic["/cam_usb/image/compressed"].dropped, 3,
        "{stats:?}"
    );
    assert_eq!(stats.faults.get("cam_usb.buffer_error"), Some(&1));
    assert_eq!(stats.faults.get("cam_usb.incomplete_jpeg"), Some(&1));
    // Four buffers asked for; one held at a time, each given back before the next.
    let seen = seen.lock().unwrap();
    assert_eq!(seen.buffers_asked, [4]);
    assert_eq!(seen.most_held, 1);
    assert!(seen.given_back >= 6, "{seen:?}");
}

#[test]
fn negotiation_refuses_a_camera_without_mjpeg_and_intrinsics_of_another_size() {
    let seen = Arc::new(Mutex::new(Seen::default()));
    let yuyv_only = [(FourCc(*b"YUYV"), 640, 480, 30)];
    let s = Arc::clone(&seen);
    let e = V4l2Source::connect(config(FormatRequest::default()), move || {
        Ok(MockDevice::new(&yuyv_only, vec![], &s))
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("YUYV 640x480") && e.contains("only MJPEG"),
        "{e}"
    );
    let mut c = config(FormatRequest {
        size: Some((640, 360)),
        fps: None,
    });
    let mut info = ctr_formats::msgs::CameraInfo::default();
    (info.width, info.height) = (1280, 720);
    c.camera.camera_info = Some(info);
    let s = Arc::clone(&seen);
    let e = V4l2Source::connect(c, move || Ok(MockDevice::new(&MODES, vec![], &s)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("640x360") && e.contains("1280x720"), "{e}");
    // Neither started streaming.
    assert!(seen.lock().unwrap().buffers_asked.is_empty());
    // A device that cannot be opened names why.
    let e = V4l2Source::connect(config(FormatRequest::default()), || {
        Err::<MockDevice, _>(io::Error::from_raw_os_error(2))
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("No such file"), "{e}");
}

#[test]
fn an_unplugged_camera_is_lost_reopened_and_back() {
    let f = crate::camera::frames(4);
    let other = TimestampClock::Other;
    let seen = Arc::new(Mutex::new(Seen::default()));
    let first = MockDevice::new(
        &MODES,
        vec![frame(0, 10_000, other, &f[0]), Step::Gone],
        &seen,
    );
    // After the replug its sequence starts again at 0, its clock elsewhere.
    let second = MockDevice::new(
        &MODES,
        vec![
            frame(0, 900_000_000, other, &f[1]),
            frame(1, 950_000_000, other, &f[2]),
            frame(3, 1_050_000_000, other, &f[3]),
        ],
        &seen,
    );
    // Opened, then the first reopening fails (not there yet), the second succeeds.
    let opens: Arc<Mutex<Vec<io::Result<MockDevice>>>> = Arc::new(Mutex::new(vec![
        Ok(second),
        Err(io::Error::from_raw_os_error(2)),
        Ok(first),
    ]));
    let o = Arc::clone(&opens);
    let request = FormatRequest {
        size: Some((640, 360)),
        fps: Some(60),
    };
    let source = V4l2Source::connect(config(request), move || {
        o.lock()
            .unwrap()
            .pop()
            .unwrap_or_else(|| Err(io::Error::from_raw_os_error(2)))
    })
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("replug.mcap");
    let s = Arc::clone(&seen);
    record(source, &path, move || s.lock().unwrap().handed_out == 4);
    let reader = SessionReader::open(&path).unwrap();
    let images = reader
        .decoded::<CompressedImage>("/cam_usb/image/compressed")
        .unwrap();
    assert_eq!(images.len(), 4);
    assert!(images.iter().zip(&f).all(|(m, f)| m.msg.data == *f));
    // Another clock: anchored at each stream's first frame, spacing kept.
    let stamps: Vec<u64> = images
        .iter()
        .map(|m| m.msg.header.stamp.to_nanos())
        .collect();
    assert_eq!(stamps[2] - stamps[1], 50_000_000);
    assert_eq!(stamps[3] - stamps[1], 150_000_000);
    assert!(stamps[1] > stamps[0]);
    let events = reader.decoded::<SessionEvent>("/session/event").unwrap();
    let kinds: Vec<&str> = events.iter().map(|e| e.msg.event.as_str()).collect();
    assert_eq!(kinds, ["device_lost", "device_back"], "{events:?}");
    assert!(events[0].msg.detail.contains("unplugged"), "{events:?}");
    assert!(
        events[1].msg.detail.contains("MJPG 640x360 at 60.000 fps"),
        "{events:?}"
    );
    // The restart of the sequence is not a loss; the gap after it is.
    let stats = reader.recording_stats().unwrap().unwrap();
    assert_eq!(stats.per_topic["/cam_usb/image/compressed"].dropped, 1);
    assert_eq!(seen.lock().unwrap().buffers_asked, [4, 4]);
}
