//! The serial transport on a pseudo-terminal: the fake Aurora of `ndi_fake.rs` on the master
//! side, `SerialPort` on the slave's path as on `/dev/ttyUSB0`. The fake reads the host's rate
//! from the line's settings (as a real line would garble at the wrong one). A pty carries no
//! serial break, so the fake starts at its power-on rate here; the break is tested with the
//! in-memory fake. No real tracker or serial adapter ran.

use std::sync::atomic::Ordering;
use std::time::Duration;

use ctr_record::ndi::{Baud, HandleState, ReplyChoice, SerialPort, Tracker, TrackerSettings};

use crate::ndi_fake::{FakeAurora, serve_on_pty as serve};

fn settings() -> TrackerSettings {
    TrackerSettings {
        baud: Baud::B115200,
        reply: ReplyChoice::Binary,
        reply_timeout: Duration::from_millis(500),
        probe_timeout: Duration::from_millis(500),
        reset_timeout: Duration::from_millis(500),
        comm_settle: Duration::from_millis(10),
        tool_info: false,
    }
}

#[test]
fn a_tracker_behind_a_serial_port_file_starts_polls_and_stops() {
    let (path, fake, stop, handle) = serve(FakeAurora::new("AURORA Rev 009"));
    let port = SerialPort::open(&path).unwrap();
    let mut t = Tracker::start(port, settings()).unwrap();
    assert_eq!(t.handles(), [0x0A, 0x0B]);
    for _ in 0..20 {
        let frame = t.poll().unwrap();
        for h in &frame.handles {
            let HandleState::Valid { position_mm, .. } = h.state else {
                panic!("{h:?}")
            };
            let f = h.frame.unwrap();
            let sent = fake.lock().unwrap().reported[&(h.handle, f)];
            assert_eq!(
                sent.position_mm.map(f64::from),
                position_mm,
                "{:02X} {f}",
                h.handle
            );
        }
    }
    assert_eq!(t.faults(), Default::default());
    let (_port, stopped) = t.stop();
    stopped.unwrap();
    {
        let fake = fake.lock().unwrap();
        assert_eq!(fake.device_baud(), 115_200);
        assert!(!fake.tracking());
        assert_eq!(fake.log.last().map(String::as_str), Some("TSTOP:"));
    }
    stop.store(true, Ordering::SeqCst);
    handle.join().unwrap();
}

#[test]
fn a_hung_up_line_is_the_device_lost() {
    let (path, _fake, stop, handle) = serve(FakeAurora::new("X"));
    let mut t = Tracker::start(SerialPort::open(&path).unwrap(), settings()).unwrap();
    assert!(t.poll().is_ok());
    // The master closes: as when the USB adapter is pulled.
    stop.store(true, Ordering::SeqCst);
    handle.join().unwrap();
    let e = t.poll().unwrap_err();
    assert!(e.is_lost(), "{e}");
}
