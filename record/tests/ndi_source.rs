//! The NDI source in the recording pipeline, against the fake Aurora of `ndi_fake.rs` (written
//! from the protocol's documentation; no real tracker ran): every tracker frame written once
//! per tool however often it is polled, the poses registered, gaps with their status, faults
//! counted, an unplugged adapter reported lost and back.

use std::io;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ctr_formats::SessionReader;
use ctr_formats::msgs::{EmSample, Pose, PoseStamped, SessionEvent};
use ctr_record::ndi::{NdiConfig, NdiSource, Registration, ReplyChoice, Transport};
use ctr_record::{Clock, PipelineSettings, Recorder, RecordingReport, StopSignal};

use crate::ndi_fake::{FakeAurora, Script};

/// The fake behind a shared handle: the device outlives the port being closed and reopened.
struct Shared(Arc<Mutex<FakeAurora>>);

impl Transport for Shared {
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.0.lock().unwrap().write_all(bytes)
    }
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        self.0.lock().unwrap().read(buf, timeout)
    }
    fn send_break(&mut self) -> io::Result<()> {
        self.0.lock().unwrap().send_break()
    }
    fn set_baud(&mut self, bits_per_second: u32) -> io::Result<()> {
        self.0.lock().unwrap().set_baud(bits_per_second)
    }
    fn discard_input(&mut self) -> io::Result<()> {
        self.0.lock().unwrap().discard_input()
    }
}

fn config(reply: ReplyChoice) -> NdiConfig {
    let mut c = NdiConfig::new("aurora", vec!["tip".into(), "base".into()]);
    c.tracker.reply = reply;
    c.tracker.reply_timeout = Duration::from_millis(20);
    c.tracker.probe_timeout = Duration::from_millis(20);
    c.tracker.reset_timeout = Duration::from_millis(20);
    c.tracker.comm_settle = Duration::ZERO;
    c.poll_interval = Duration::from_millis(1);
    c.lost_after = Duration::from_millis(50);
    c.retry = (Duration::from_millis(5), Duration::from_millis(20));
    // 90 degrees about z, then 10 cm along x.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    c.registration = Registration {
        translation_m: [0.1, 0.0, 0.0],
        rotation_xyzw: [0.0, 0.0, h, h],
    };
    c
}

/// Records the fake until it has answered `polls` polls; returns the file's reader.
fn record(
    fake: FakeAurora,
    config: NdiConfig,
    polls: usize,
) -> (
    tempfile::TempDir,
    SessionReader,
    RecordingReport,
    Arc<Mutex<FakeAurora>>,
    ctr_record::ndi::Faults,
) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ndi.mcap");
    let fake = Arc::new(Mutex::new(fake));
    let f = Arc::clone(&fake);
    let source = NdiSource::connect(config, move || {
        f.lock().unwrap().open_attempt()?;
        Ok(Shared(Arc::clone(&f)))
    })
    .unwrap();
    let faults = source.fault_counter();
    let mut rec = Recorder::create(&path, PipelineSettings::default(), Clock::wall()).unwrap();
    rec.add_session_events().unwrap();
    rec.add_source(Box::new(source)).unwrap();
    let stop = StopSignal::new();
    let (s, watched) = (stop.clone(), Arc::clone(&fake));
    let watcher = std::thread::spawn(move || {
        while watched.lock().unwrap().frames_sent.len() < polls {
            std::thread::sleep(Duration::from_millis(2));
        }
        s.stop();
    });
    let report = rec.run(&stop, |_| {}).unwrap();
    watcher.join().unwrap();
    let faults = ctr_record::ndi::Faults {
        bad_crc: faults.get("bad_crc"),
        timeouts: faults.get("timeouts"),
        garbage: faults.get("garbage"),
        device_errors: faults.get("device_errors"),
    };
    (
        dir,
        SessionReader::open(&path).unwrap(),
        report,
        fake,
        faults,
    )
}

/// The frame numbers of the samples on `topic`.
fn frame_numbers(reader: &SessionReader, topic: &str) -> Vec<u32> {
    reader
        .decoded::<EmSample>(topic)
        .unwrap()
        .iter()
        .map(|m| m.msg.frame_number)
        .collect()
}

/// `frames` are the frames the fake sent intact, each once, in order, all but the last two at
/// most (sent as the recording stopped).
fn assert_every_sent_frame(frames: &[u32], fake: &FakeAurora, what: &str) {
    let mut sent = fake.frames_sent.clone();
    sent.dedup();
    assert!(frames.len() <= sent.len(), "{what}");
    assert_eq!(frames, &sent[..frames.len()], "{what}");
    assert!(frames.len() + 2 >= sent.len(), "{what}");
}

fn registered(c: &NdiConfig, h: u8, f: u32) -> Pose {
    let p = FakeAurora::pose(h, f);
    let raw = Pose {
        position: ctr_formats::msgs::Point {
            x: f64::from(p.position_mm[0]) * 1e-3,
            y: f64::from(p.position_mm[1]) * 1e-3,
            z: f64::from(p.position_mm[2]) * 1e-3,
        },
        orientation: ctr_formats::msgs::Quaternion {
            x: f64::from(p.q_wxyz[1]),
            y: f64::from(p.q_wxyz[2]),
            z: f64::from(p.q_wxyz[3]),
            w: f64::from(p.q_wxyz[0]),
        },
    };
    c.registration.apply(&raw)
}

#[test]
fn every_frame_is_written_once_with_its_status_and_registered_pose() {
    for reply in [ReplyChoice::Binary, ReplyChoice::Text] {
        let mut fake = FakeAurora::new("X");
        fake.script = Script {
            corrupt: vec![50],
            stalled: vec![61],
            missing_frames: 1010..1020,
            out_of_volume_frames: 1030..1033,
            polls_per_frame: 3,
            ..Script::default()
        };
        let c = config(reply);
        let (_dir, reader, report, fake, faults) = record(fake, c.clone(), 150);
        assert!(
            report.source_errors.is_empty(),
            "{:?}",
            report.source_errors
        );
        let fake = fake.lock().unwrap();
        for (tool, handle) in [("tip", 0x0Au8), ("base", 0x0B)] {
            let raw = reader
                .decoded::<EmSample>(&format!("/aurora/{tool}/raw"))
                .unwrap();
            let samples = reader
                .decoded::<EmSample>(&format!("/aurora/{tool}/sample"))
                .unwrap();
            let poses = reader
                .decoded::<PoseStamped>(&format!("/aurora/{tool}/pose"))
                .unwrap();
            // Each frame the fake sent, once (polled three times), in order, contiguous.
            let frames: Vec<u32> = raw.iter().map(|m| m.msg.frame_number).collect();
            assert_every_sent_frame(&frames, &fake, tool);
            assert!(frames.len() > 40, "{tool}");
            assert!(frames.windows(2).all(|w| w[1] == w[0] + 1), "{tool}");
            // Device time: 25 ms per frame (40 Hz), from the frame numbers.
            let t0 = raw[0].publish_time_nanos;
            for m in &raw {
                let expect = t0 as f64 + f64::from(m.msg.frame_number - frames[0]) * 25e6;
                assert!((m.publish_time_nanos as f64 - expect).abs() <= 1.0);
                assert_eq!(m.msg.header.frame_id, "aurora");
            }
            let mut n_poses = 0;
            for (r, s) in raw.iter().zip(&samples) {
                let f = r.msg.frame_number;
                let missing = handle == 0x0B && (1010..1020).contains(&f);
                let out = handle == 0x0A && (1030..1033).contains(&f);
                let status = if missing {
                    EmSample::STATUS_MISSING
                } else if out {
                    EmSample::STATUS_OUT_OF_VOLUME
                } else {
                    EmSample::STATUS_OK
                };
                assert_eq!(r.msg.status, status, "{tool} {f}");
                assert_eq!((s.msg.status, s.msg.frame_number), (status, f));
                assert_eq!(s.msg.header.frame_id, "robot");
                if status == EmSample::STATUS_OK {
                    let want = registered(&c, handle, f);
                    // TX rounds positions to 0.01 mm and rotations to 1e-4.
                    let tol = if reply == ReplyChoice::Text {
                        2e-4
                    } else {
                        1e-9
                    };
                    let got = s.msg.pose;
                    let d = (got.position.x - want.position.x).abs()
                        + (got.position.y - want.position.y).abs()
                        + (got.position.z - want.position.z).abs()
                        + (got.orientation.z - want.orientation.z).abs()
                        + (got.orientation.w - want.orientation.w).abs();
                    assert!(d <= tol, "{tool} {f}: {got:?} vs {want:?}");
                    n_poses += 1;
                }
            }
            // A pose for every measured frame in the volume, none for the others.
            assert_eq!(poses.len(), n_poses, "{tool}");
            assert!(poses.iter().all(|p| p.msg.header.frame_id == "robot"));
        }
        assert_eq!((faults.bad_crc, faults.timeouts), (1, 1), "{reply:?}");
        // And in the file, for whoever reads it later.
        let stats = reader.recording_stats().unwrap().unwrap();
        assert_eq!(stats.faults.get("aurora.bad_crc"), Some(&1), "{stats:?}");
        assert_eq!(stats.faults.get("aurora.timeouts"), Some(&1), "{stats:?}");
    }
}

#[test]
fn an_unplugged_adapter_is_lost_and_back_and_the_frames_go_on() {
    let mut fake = FakeAurora::new("X");
    fake.script.unplugged = Some((40, 4));
    let (_dir, reader, report, fake, _) = record(fake, config(ReplyChoice::Binary), 120);
    assert!(
        report.source_errors.is_empty(),
        "{:?}",
        report.source_errors
    );
    let events = reader.decoded::<SessionEvent>("/session/event").unwrap();
    let names: Vec<&str> = events.iter().map(|e| e.msg.event.as_str()).collect();
    assert_eq!(names, ["device_lost", "device_back"]);
    // The detail says why: the device is gone, and the transport's error.
    assert_eq!(
        events[0].msg.detail,
        "aurora: the device is gone: no such device"
    );
    let frames = frame_numbers(&reader, "/aurora/tip/raw");
    assert_every_sent_frame(&frames, &fake.lock().unwrap(), "tip");
    // The tracker was started again after the replug (a break, as it had been left tracking).
    let log = &fake.lock().unwrap().log;
    assert_eq!(log.iter().filter(|c| *c == "TSTART:").count(), 2);
}

#[test]
fn a_tool_count_that_does_not_match_fails_before_recording() {
    let fake = Arc::new(Mutex::new(FakeAurora::new("X")));
    let mut c = config(ReplyChoice::Binary);
    c.tools = vec!["tip".into()];
    let Err(e) = NdiSource::connect(c, move || Ok(Shared(Arc::clone(&fake)))) else {
        panic!("connected with one tool named for two handles")
    };
    let msg = e.to_string();
    assert!(msg.contains("aurora") && msg.contains("0A, 0B"), "{msg}");
    let Err(e) = NdiSource::connect(config(ReplyChoice::Binary), || -> io::Result<Shared> {
        Err(io::Error::new(
            io::ErrorKind::NotFound,
            "/dev/ttyUSB7: no such file",
        ))
    }) else {
        panic!("connected to nothing")
    };
    assert!(e.to_string().contains("/dev/ttyUSB7"), "{e}");
}

#[test]
fn a_tracker_that_stops_answering_is_lost_until_it_answers_again() {
    let mut fake = FakeAurora::new("X");
    // Polls 40 to 45 go unanswered (20 ms each): lost after 3 of them and 50 ms.
    fake.script.stalled = (40..46).collect();
    let (_dir, reader, report, fake, faults) = record(fake, config(ReplyChoice::Binary), 100);
    assert!(
        report.source_errors.is_empty(),
        "{:?}",
        report.source_errors
    );
    let events = reader.decoded::<SessionEvent>("/session/event").unwrap();
    let names: Vec<&str> = events.iter().map(|e| e.msg.event.as_str()).collect();
    // Lost and back, once or again if the restarted tracker was still stalled.
    assert!(names.len() >= 2 && names.len() % 2 == 0, "{names:?}");
    assert!(
        names.chunks(2).all(|p| p == ["device_lost", "device_back"]),
        "{names:?}"
    );
    assert!(
        events[0].msg.detail.contains("polls in a row failed"),
        "{:?}",
        events[0].msg.detail
    );
    assert_eq!(
        faults.timeouts as usize,
        6 + (names.len() / 2),
        "{faults:?}"
    );
    // Every answered frame is in the file.
    let frames = frame_numbers(&reader, "/aurora/base/raw");
    assert_every_sent_frame(&frames, &fake.lock().unwrap(), "base");
}
