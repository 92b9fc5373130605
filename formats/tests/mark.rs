//! `add_events`: the copy keeps every message byte for byte and adds the marks in log-time
//! order, on the file's `/session/event` or on one it adds; the input is refused as output.

use std::path::Path;

use ctr_formats::events::EventKind;
use ctr_formats::msgs::{Header, Point, PointStamped, SessionEvent};
use ctr_formats::{Mark, SessionReader, SessionWriter, WriteSettings, add_events, topics};

fn write_session(path: &Path, with_events: bool) {
    let mut w = SessionWriter::create(path, &WriteSettings::default()).unwrap();
    let tip = w.add_channel::<PointStamped>(topics::TIP_COMMAND).unwrap();
    let events = with_events.then(|| {
        w.add_channel::<SessionEvent>(topics::SESSION_EVENT)
            .unwrap()
    });
    for i in 0..100u64 {
        let t = 1_000_000_000 + i * 10_000_000;
        let msg = PointStamped {
            header: Header::new(t, "robot"),
            point: Point {
                x: i as f64,
                y: 0.0,
                z: 0.1,
            },
        };
        w.write(tip, t, t, &msg).unwrap();
        if let (Some(ch), 50) = (events, i) {
            let e = SessionEvent {
                header: Header::new(t, ""),
                event: "calibration_start".into(),
                detail: String::new(),
            };
            w.write(ch, t, t, &e).unwrap();
        }
    }
    w.finish().unwrap();
}

fn mark(kind: EventKind, time_nanos: u64) -> Mark {
    Mark {
        kind,
        time_nanos,
        detail: "by hand".into(),
    }
}

#[test]
fn marks_join_the_messages_in_time_order_and_nothing_else_changes() {
    for with_events in [true, false] {
        let dir = tempfile::tempdir().unwrap();
        let (input, output) = (dir.path().join("in.mcap"), dir.path().join("out.mcap"));
        write_session(&input, with_events);
        let marks = [
            mark(EventKind::SessionEnd, 1_900_000_000),
            mark(EventKind::NavigationStart, 1_205_000_000),
        ];
        let written = add_events(&input, &output, &WriteSettings::default(), &marks).unwrap();
        let before = SessionReader::open(&input).unwrap();
        let after = SessionReader::open(&output).unwrap();
        assert_eq!(written, before.info().message_count + 2);
        assert_eq!(
            before.raw_messages(&[topics::TIP_COMMAND]).unwrap(),
            after.raw_messages(&[topics::TIP_COMMAND]).unwrap()
        );
        let events = after
            .decoded::<SessionEvent>(topics::SESSION_EVENT)
            .unwrap();
        let names: Vec<&str> = events.iter().map(|e| e.msg.event.as_str()).collect();
        let want: &[&str] = if with_events {
            &["navigation_start", "calibration_start", "session_end"]
        } else {
            &["navigation_start", "session_end"]
        };
        assert_eq!(names, want);
        let nav = events
            .iter()
            .find(|e| e.msg.event == "navigation_start")
            .unwrap();
        assert_eq!(
            (nav.log_time_nanos, nav.publish_time_nanos),
            (1_205_000_000, 1_205_000_000)
        );
        assert_eq!(nav.msg.detail, "by hand");
        // In log-time order in the file itself, not only once sorted.
        let all = after
            .raw_messages(&[topics::TIP_COMMAND, topics::SESSION_EVENT])
            .unwrap();
        assert!(
            all.windows(2)
                .all(|w| w[0].log_time_nanos <= w[1].log_time_nanos)
        );
    }
}

#[test]
fn the_input_is_never_the_output() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.mcap");
    write_session(&input, true);
    let len = std::fs::metadata(&input).unwrap().len();
    let e = add_events(&input, &input, &WriteSettings::default(), &[]).unwrap_err();
    assert!(e.to_string().contains("same file"), "{e}");
    assert_eq!(std::fs::metadata(&input).unwrap().len(), len);
}
