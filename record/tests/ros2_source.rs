//! The ROS 2 source's logic over a scripted bus (a fake of ours, not DDS: the DDS transport is
//! tested against Cyclone DDS in `tests/tests/record_ros2.rs`): subscribed when the first
//! publisher appears, with the QoS the publishers offer; samples stored as the bytes that
//! arrived with the header stamp as publish time; malformed samples, publishers of another type
//! and publishers the reader cannot match counted in `recording_stats`; a topic whose
//! publishers leave reported lost and back.

use std::collections::VecDeque;
use std::io;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ctr_formats::SessionReader;
use ctr_formats::events::EventKind;
use ctr_formats::msgs::{Header, OmniButtonEvent, PointStamped, SessionEvent, Time};
use ctr_record::marks::{Button, ButtonMarks, MarkLog};
use ctr_record::ros2::qos::Offered;
use ctr_record::ros2::{
    Bus, Offer, ReaderQos, Received, Ros2Config, Ros2Source, Ros2Topic, Ros2Type,
};
use ctr_record::{Clock, FaultCounts, PipelineSettings, Recorder, StopSignal};

/// One `wait` of the scripted bus: the offers it shows from then on (None: unchanged) and the
/// samples it delivers, by DDS topic.
type Step = (Option<Vec<Offer>>, Vec<(String, Received)>);

/// What the scripted bus does at each `wait`.
#[derive(Default)]
struct Script {
    steps: VecDeque<Step>,
    offers: Vec<Offer>,
    /// Readers created: (topic, type, qos).
    subscribed: Vec<(String, String, ReaderQos)>,
    pending: Vec<VecDeque<Received>>,
    done: bool,
}

#[derive(Clone)]
struct ScriptedBus(Arc<Mutex<Script>>);

impl Bus for ScriptedBus {
    fn offers(&mut self) -> Vec<Offer> {
        self.0.lock().unwrap().offers.clone()
    }

    fn subscribe(&mut self, topic: &str, type_name: &str, qos: ReaderQos) -> io::Result<usize> {
        let mut s = self.0.lock().unwrap();
        s.subscribed.push((topic.into(), type_name.into(), qos));
        s.pending.push(VecDeque::new());
        Ok(s.pending.len() - 1)
    }

    fn wait(&mut self, _timeout: Duration) -> io::Result<()> {
        std::thread::sleep(Duration::from_millis(1));
        let mut s = self.0.lock().unwrap();
        let Some((offers, samples)) = s.steps.pop_front() else {
            s.done = true;
            return Ok(());
        };
        if let Some(o) = offers {
            s.offers = o;
        }
        for (topic, sample) in samples {
            // Only a subscribed reader gets samples, as on DDS.
            if let Some(k) = s.subscribed.iter().position(|(t, _, _)| *t == topic) {
                s.pending[k].push_back(sample);
            }
        }
        Ok(())
    }

    fn take(&mut self, reader: usize) -> io::Result<Option<Received>> {
        Ok(self.0.lock().unwrap().pending[reader].pop_front())
    }
}

/// Records a source for `config` on the scripted bus until the script is played out; the
/// file (in its temporary folder) and the source's fault counts.
fn record_script(
    config: Ros2Config,
    shared: &Arc<Mutex<Script>>,
) -> (tempfile::TempDir, PathBuf, FaultCounts) {
    let source = Ros2Source::new(config, ScriptedBus(Arc::clone(shared))).unwrap();
    let faults = source.fault_counter();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ros2.mcap");
    let mut rec = Recorder::create(&path, PipelineSettings::default(), Clock::wall()).unwrap();
    rec.add_session_events().unwrap();
    rec.add_source(Box::new(source)).unwrap();
    let stop = StopSignal::new();
    let (s, watched) = (stop.clone(), Arc::clone(shared));
    let watcher = std::thread::spawn(move || {
        while !watched.lock().unwrap().done {
            std::thread::sleep(Duration::from_millis(2));
        }
        s.stop();
    });
    rec.run(&stop, |_| {}).unwrap();
    watcher.join().unwrap();
    (dir, path, faults)
}

fn offer(topic: &str, ty: &str, reliable: bool, writer: &str) -> Offer {
    Offer {
        topic: topic.into(),
        type_name: ty.into(),
        offered: Offered {
            reliable,
            transient_local: false,
        },
        writer: writer.into(),
    }
}

fn point(sec: i32) -> Received {
    let msg = PointStamped {
        header: Header {
            stamp: Time { sec, nanosec: 5 },
            frame_id: "robot".into(),
        },
        ..PointStamped::default()
    };
    Received {
        cdr: ctr_formats::encode(&msg).unwrap(),
        source_time_nanos: Some(1),
    }
}

const POINT_TOPIC: &str = "rt/tip";
const POINT_TYPE: &str = "geometry_msgs::msg::dds_::PointStamped_";
const BUTTON_TOPIC: &str = "rt/phantom/button";
const BUTTON_TYPE: &str = "omni_msgs::msg::dds_::OmniButtonEvent_";

#[test]
fn the_source_follows_its_publishers_and_counts_what_is_not_data() {
    let mut script = Script::default();
    let button = Received {
        cdr: ctr_formats::encode(&OmniButtonEvent {
            grey_button: 1,
            white_button: 0,
        })
        .unwrap(),
        source_time_nanos: Some(7_000),
    };
    let garbage = Received {
        cdr: vec![0, 1, 0, 0, 1, 2],
        source_time_nanos: None,
    };
    let steps = [
        // Nobody yet: a sample sent now reaches no reader.
        (Some(vec![]), vec![(POINT_TOPIC.to_owned(), point(1))]),
        // A reliable and a best-effort publisher, and one of another type.
        (
            Some(vec![
                offer(POINT_TOPIC, POINT_TYPE, true, "w1"),
                offer(POINT_TOPIC, POINT_TYPE, false, "w2"),
                offer(POINT_TOPIC, "std_msgs::msg::dds_::String_", true, "w3"),
                offer(BUTTON_TOPIC, BUTTON_TYPE, true, "w4"),
            ]),
            vec![],
        ),
        (
            None,
            vec![
                (POINT_TOPIC.to_owned(), point(2)),
                (POINT_TOPIC.to_owned(), garbage),
                (BUTTON_TOPIC.to_owned(), button.clone()),
                (POINT_TOPIC.to_owned(), point(3)),
            ],
        ),
        // The point publishers leave, then one comes back.
        (
            Some(vec![offer(BUTTON_TOPIC, BUTTON_TYPE, true, "w4")]),
            vec![],
        ),
        (
            Some(vec![
                offer(POINT_TOPIC, POINT_TYPE, true, "w5"),
                offer(BUTTON_TOPIC, BUTTON_TYPE, true, "w4"),
            ]),
            vec![(POINT_TOPIC.to_owned(), point(4))],
        ),
    ];
    for (o, s) in steps {
        // Each step lasts a few waits, so that the source scans in between.
        script.steps.push_back((o, s));
        for _ in 0..40 {
            script.steps.push_back((None, vec![]));
        }
    }
    let shared = Arc::new(Mutex::new(script));
    let mut config = Ros2Config::new(
        "ros2",
        vec![
            Ros2Topic {
                topic: "/tip".into(),
                ty: Ros2Type::PointStamped,
            },
            Ros2Topic {
                topic: "/phantom/button".into(),
                ty: Ros2Type::OmniButtonEvent,
            },
        ],
    );
    config.rescan = Duration::from_millis(5);
    let (_dir, path, _) = record_script(config, &shared);

    let script = shared.lock().unwrap();
    // One reader per topic, best-effort for the points (one publisher offers no more).
    assert_eq!(script.subscribed.len(), 2);
    assert_eq!(script.subscribed[0].0, POINT_TOPIC);
    assert_eq!(script.subscribed[0].1, POINT_TYPE);
    assert!(!script.subscribed[0].2.reliable);
    assert!(script.subscribed[1].2.reliable);

    let reader = SessionReader::open(&path).unwrap();
    let points = reader.decoded::<PointStamped>("/tip").unwrap();
    let secs: Vec<i32> = points.iter().map(|p| p.msg.header.stamp.sec).collect();
    assert_eq!(secs, [2, 3, 4]);
    assert_eq!(points[0].publish_time_nanos, 2_000_000_005);
    // The stored bytes are the bytes that arrived.
    let raw = reader.raw_messages(&["/tip"]).unwrap();
    assert_eq!(raw[0].data, point(2).cdr);
    // No header: the writer's source time.
    let buttons = reader
        .decoded::<OmniButtonEvent>("/phantom/button")
        .unwrap();
    assert_eq!(buttons.len(), 1);
    assert_eq!(buttons[0].publish_time_nanos, 7_000);

    let stats = reader.recording_stats().unwrap().unwrap();
    assert_eq!(stats.faults.get("ros2.malformed"), Some(&1));
    assert_eq!(stats.faults.get("ros2.type_mismatch"), Some(&1));
    assert_eq!(stats.faults.get("ros2.qos_unmatched"), None);
    let events = reader.decoded::<SessionEvent>("/session/event").unwrap();
    let kinds: Vec<(&str, &str)> = events
        .iter()
        .map(|e| (e.msg.event.as_str(), e.msg.detail.as_str()))
        .collect();
    assert_eq!(
        kinds,
        [
            ("device_lost", "ros2: /tip: no publisher left"),
            ("device_back", "ros2: /tip: 1 publisher(s)"),
        ]
    );
}

#[test]
fn a_best_effort_publisher_after_a_reliable_reader_is_counted() {
    let mut script = Script::default();
    script.steps.push_back((
        Some(vec![offer(POINT_TOPIC, POINT_TYPE, true, "w1")]),
        vec![],
    ));
    for _ in 0..20 {
        script.steps.push_back((None, vec![]));
    }
    script.steps.push_back((
        Some(vec![
            offer(POINT_TOPIC, POINT_TYPE, true, "w1"),
            offer(POINT_TOPIC, POINT_TYPE, false, "w2"),
        ]),
        vec![],
    ));
    for _ in 0..20 {
        script.steps.push_back((None, vec![]));
    }
    let shared = Arc::new(Mutex::new(script));
    let mut config = Ros2Config::new(
        "ros2",
        vec![Ros2Topic {
            topic: "/tip".into(),
            ty: Ros2Type::PointStamped,
        }],
    );
    config.rescan = Duration::from_millis(2);
    let (_dir, _, faults) = record_script(config, &shared);
    assert!(shared.lock().unwrap().subscribed[0].2.reliable);
    assert_eq!(faults.get("qos_unmatched"), 1);
}

#[test]
fn a_source_needs_topics_each_once() {
    let bus = ScriptedBus(Arc::default());
    assert!(Ros2Source::new(Ros2Config::new("ros2", vec![]), bus.clone()).is_err());
    let t = Ros2Topic {
        topic: "/a".into(),
        ty: Ros2Type::JointState,
    };
    let e = Ros2Source::new(Ros2Config::new("ros2", vec![t.clone(), t]), bus).unwrap_err();
    assert!(e.to_string().contains("/a configured twice"), "{e}");
}

#[test]
fn presses_of_the_marking_button_write_the_next_phase() {
    let press = |grey: i32, t: u64| Received {
        cdr: ctr_formats::encode(&OmniButtonEvent {
            grey_button: grey,
            white_button: 0,
        })
        .unwrap(),
        source_time_nanos: Some(t),
    };
    let mut script = Script::default();
    script.steps.push_back((
        Some(vec![offer(BUTTON_TOPIC, BUTTON_TYPE, true, "w1")]),
        vec![],
    ));
    for _ in 0..20 {
        script.steps.push_back((None, vec![]));
    }
    let samples = [
        (1, 10),
        (1, 11),
        (0, 12),
        (1, 13),
        (0, 14),
        (1, 15),
        (0, 16),
    ];
    script.steps.push_back((
        None,
        samples
            .iter()
            .map(|&(g, t)| (BUTTON_TOPIC.to_owned(), press(g, t)))
            .collect(),
    ));
    for _ in 0..20 {
        script.steps.push_back((None, vec![]));
    }
    let shared = Arc::new(Mutex::new(script));
    let log = MarkLog::default();
    let mut config = Ros2Config::new(
        "ros2",
        vec![Ros2Topic {
            topic: "/phantom/button".into(),
            ty: Ros2Type::OmniButtonEvent,
        }],
    );
    config.rescan = Duration::from_millis(2);
    config.button_marks = Some(ButtonMarks {
        topic: "/phantom/button".into(),
        button: Button::Grey,
        sequence: vec![EventKind::NavigationStart, EventKind::ManipulationStart],
        log: log.clone(),
    });
    let (_dir, path, _) = record_script(config, &shared);
    let reader = SessionReader::open(&path).unwrap();
    // Every button sample is recorded; three presses, two events in the sequence.
    assert_eq!(
        reader
            .decoded::<OmniButtonEvent>("/phantom/button")
            .unwrap()
            .len(),
        7
    );
    let events = reader.decoded::<SessionEvent>("/session/event").unwrap();
    let got: Vec<(&str, u64)> = events
        .iter()
        .map(|e| (e.msg.event.as_str(), e.publish_time_nanos))
        .collect();
    assert_eq!(got, [("navigation_start", 10), ("manipulation_start", 13)]);
    assert_eq!(events[0].msg.detail, "ros2: grey button");
    assert_eq!(log.marks().len(), 2);
    // A button topic that is not among the source's button topics is refused.
    let mut bad = Ros2Config::new(
        "ros2",
        vec![Ros2Topic {
            topic: "/tip".into(),
            ty: Ros2Type::PointStamped,
        }],
    );
    bad.button_marks = Some(ButtonMarks {
        topic: "/tip".into(),
        button: Button::Grey,
        sequence: vec![EventKind::SessionEnd],
        log,
    });
    assert!(Ros2Source::new(bad, ScriptedBus(Arc::default())).is_err());
}
