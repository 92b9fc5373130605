//! The NDI tracker's start-up, polling and faults against the fake Aurora of `ndi_fake.rs`
//! (written from the protocol's documentation; agreement proves only that the crate and my
//! reading of the protocol agree: no real tracker ran).

use std::time::Duration;

use ctr_record::ndi::tracking::port_status;
use ctr_record::ndi::{
    Baud, HandleReading, HandleState, NdiError, ReplyChoice, ReplyMode, Tracker, TrackerSettings,
};

use crate::ndi_fake::{FakeAurora, FakePose, Script};

fn settings(reply: ReplyChoice) -> TrackerSettings {
    TrackerSettings {
        baud: Baud::B115200,
        reply,
        reply_timeout: Duration::from_millis(30),
        probe_timeout: Duration::from_millis(30),
        reset_timeout: Duration::from_millis(30),
        comm_settle: Duration::ZERO,
        tool_info: false,
    }
}

fn start(fake: FakeAurora, reply: ReplyChoice) -> Tracker<FakeAurora> {
    Tracker::start(fake, settings(reply)).unwrap()
}

#[test]
fn start_up_runs_the_documented_sequence() {
    let t = start(FakeAurora::new("AURORA Rev 008"), ReplyChoice::Auto);
    assert_eq!(
        t.transport().log,
        [
            "INIT:",
            "COMM:50000",
            "PHSR:01",
            "PHSR:02",
            "PINIT:0A",
            "PINIT:0B",
            "PHSR:02",
            "PHSR:03",
            "PENA:0AD",
            "PENA:0BD",
            "PHSR:04",
            "VER:0",
            "TSTART:"
        ]
    );
    assert_eq!(t.handles(), [0x0A, 0x0B]);
    assert_eq!(t.transport().device_baud(), 115_200);
    assert!(t.transport().tracking());
    assert!(t.firmware().contains("FAKE-0001"));
    // scikit-surgerynditracker's rule: TX on Aurora Rev 007 and 008, BX otherwise.
    assert_eq!(t.mode(), ReplyMode::Text);
    let t = start(FakeAurora::new("AURORA Rev 009"), ReplyChoice::Auto);
    assert_eq!(t.mode(), ReplyMode::Binary);
    let t = start(FakeAurora::new("AURORA Rev 008"), ReplyChoice::Binary);
    assert_eq!(t.mode(), ReplyMode::Binary);
    let (fake, stopped) = t.stop();
    stopped.unwrap();
    assert_eq!(fake.log.last().map(String::as_str), Some("TSTOP:"));
    assert!(!fake.tracking());
}

#[test]
fn tool_information_is_asked_for_before_tracking_starts() {
    let t = Tracker::start(
        FakeAurora::new("AURORA Rev 009"),
        TrackerSettings {
            tool_info: true,
            ..settings(ReplyChoice::Auto)
        },
    )
    .unwrap();
    let log = &t.transport().log;
    let at = |c: &str| log.iter().position(|l| l == c).unwrap();
    assert!(at("PHINF:0A0001") < at("TSTART:") && at("PHINF:0B0001") < at("TSTART:"));
    let tools = t.tools();
    assert_eq!(tools.len(), 2);
    let tip = tools[0].as_ref().unwrap();
    assert_eq!(
        (tip.tool_type.as_str(), tip.manufacturer.as_str()),
        ("0B010000", "NDI")
    );
    assert_eq!(tip.serial, "FA4E000A");
    assert_eq!(tip.port_status, 0x31);
    // Without the setting, no PHINF.
    let t = start(FakeAurora::new("AURORA Rev 009"), ReplyChoice::Auto);
    assert!(t.tools().is_empty());
    assert!(!t.transport().log.iter().any(|l| l.starts_with("PHINF")));
}

#[test]
fn a_tracker_left_at_another_rate_is_reset_by_a_break() {
    let t = start(FakeAurora::new("X").left_at(115_200), ReplyChoice::Auto);
    // The first INIT went unheard (at 9600 the device saw only framing errors).
    assert_eq!(t.transport().log[..2], ["INIT:", "COMM:50000"]);
    assert_eq!(t.faults().timeouts, 1);
    assert_eq!(t.handles(), [0x0A, 0x0B]);
}

fn close(p: &FakePose, q: [f64; 4], t: [f64; 3], rms: f64, tol: f64) -> bool {
    let near = |a: f32, b: f64| (f64::from(a) - b).abs() <= tol;
    p.q_wxyz.iter().zip(q).all(|(&a, b)| near(a, b))
        && p.position_mm.iter().zip(t).all(|(&a, b)| near(a, b))
        && near(p.rms_mm, rms)
}

/// Polls `n` times; returns every reading with its handle and frame, and the errors.
fn poll_all(t: &mut Tracker<FakeAurora>, n: usize) -> (Vec<HandleReading>, Vec<NdiError>) {
    let (mut readings, mut errors) = (Vec::new(), Vec::new());
    for _ in 0..n {
        match t.poll() {
            Ok(f) => readings.extend(f.handles),
            Err(e) => errors.push(e),
        }
    }
    (readings, errors)
}

#[test]
fn binary_and_text_polls_carry_the_fakes_poses_and_gaps() {
    for (reply, tol) in [(ReplyChoice::Binary, 0.0), (ReplyChoice::Text, 0.006)] {
        let mut fake = FakeAurora::new("X");
        fake.script.missing_frames = 1010..1020;
        fake.script.out_of_volume_frames = 1004..1007;
        let mut t = start(fake, reply);
        let (readings, errors) = poll_all(&mut t, 40);
        assert!(errors.is_empty(), "{errors:?}");
        assert_eq!(readings.len(), 80);
        for r in readings {
            let (h, f) = (r.handle, r.frame.unwrap_or(0));
            let missing = h == 0x0B && (1010..1020).contains(&f);
            let out = h == 0x0A && (1004..1007).contains(&f);
            assert_eq!(
                r.port_status & port_status::OUT_OF_VOLUME != 0,
                out,
                "{h:02X} {f}"
            );
            assert!(r.port_status & port_status::ENABLED != 0);
            match r.state {
                HandleState::Valid {
                    q_wxyz,
                    position_mm,
                    rms_mm,
                } => {
                    assert!(!missing, "{h:02X} {f}");
                    // BX carries the fake's float32 exactly; TX rounds to its fixed digits
                    // (1e-4 for rotations and errors, 0.01 mm for positions).
                    let sent = t.transport().reported[&(h, f)];
                    assert!(
                        close(&sent, q_wxyz, position_mm, rms_mm, tol),
                        "{h:02X} {f}"
                    );
                }
                HandleState::Missing => assert!(missing, "{h:02X} {f}"),
                HandleState::Disabled => panic!("no handle is disabled"),
            }
        }
    }
}

#[test]
fn a_corrupt_reply_and_a_stall_lose_one_poll_each_and_are_counted() {
    for reply in [ReplyChoice::Binary, ReplyChoice::Text] {
        let mut fake = FakeAurora::new("X");
        fake.script = Script {
            corrupt: vec![3],
            stalled: vec![7, 8],
            polls_per_frame: 1,
            ..Script::default()
        };
        let mut t = start(fake, reply);
        let (readings, errors) = poll_all(&mut t, 20);
        assert_eq!(errors.len(), 3, "{errors:?}");
        assert!(matches!(errors[0], NdiError::Reply { .. }));
        assert!(matches!(errors[1], NdiError::Timeout { .. }));
        let faults = t.faults();
        assert_eq!((faults.bad_crc, faults.timeouts), (1, 2));
        // Every frame the fake sent intact arrived, none of the others.
        let mut frames: Vec<u32> = readings.iter().filter_map(|r| r.frame).collect();
        frames.dedup();
        assert_eq!(frames, t.transport().frames_sent);
        assert_eq!(frames.len(), 17);
    }
}

#[test]
fn an_unplugged_adapter_is_lost_and_a_restart_starts_over() {
    let mut fake = FakeAurora::new("X");
    fake.script.unplugged = Some((5, 3));
    let mut t = start(fake, ReplyChoice::Binary);
    let (readings, errors) = poll_all(&mut t, 6);
    assert_eq!(readings.len(), 10);
    assert!(errors.len() == 1 && errors[0].is_lost(), "{errors:?}");
    let (fake, _) = t.stop();
    // Still unplugged: starting fails as lost.
    let Err(e) = Tracker::start(fake, settings(ReplyChoice::Binary)) else {
        panic!("started while unplugged")
    };
    assert!(e.is_lost(), "{e}");
}

#[test]
fn a_replugged_adapter_finds_the_tracker_still_tracking_and_starts_it_over() {
    let mut fake = FakeAurora::new("X");
    // Unplugged for the poll and the TSTOP after it.
    fake.script.unplugged = Some((3, 2));
    let mut t = start(fake, ReplyChoice::Binary);
    let (_, errors) = poll_all(&mut t, 4);
    assert!(errors.len() == 1 && errors[0].is_lost(), "{errors:?}");
    let (fake, stopped) = t.stop();
    assert!(stopped.is_err_and(|e| e.is_lost()));
    // The tracker kept tracking at 115200 bit/s: INIT at 9600 goes unheard, a break resets it.
    assert!(fake.tracking());
    let mut t = Tracker::start(fake, settings(ReplyChoice::Binary)).unwrap();
    assert_eq!(t.faults().timeouts, 1);
    assert_eq!(t.handles(), [0x0A, 0x0B]);
    assert!(t.poll().is_ok());
}

#[test]
fn a_power_cycled_tracker_answers_nothing_until_started_again() {
    let mut fake = FakeAurora::new("X");
    fake.script.restart_at = Some(4);
    let mut t = start(fake, ReplyChoice::Binary);
    let (readings, errors) = poll_all(&mut t, 6);
    assert_eq!(readings.len(), 8);
    // Back at 9600 while the host is at 115200: the polls go unanswered.
    assert!(
        errors.iter().all(|e| matches!(e, NdiError::Timeout { .. })),
        "{errors:?}"
    );
    let (fake, _) = t.stop();
    let mut t = Tracker::start(fake, settings(ReplyChoice::Binary)).unwrap();
    assert_eq!(t.handles(), [0x0A, 0x0B]);
    assert!(t.poll().is_ok());
}
