//! The live view of `ctr-record session --live` against an independent viewer:
//! `tests/py/foxglove_view.py` speaks the Foxglove WebSocket protocol v1 from its spec on the
//! `websockets` library (not the Foxglove SDK, not our code). The session records an MJPEG
//! camera (the fake of `ctr_tests::mjpeg`) and runs the controller in the loop (its stylus
//! silent, so it holds), while one viewer reads and a second one stops reading.
//!
//! What the reading viewer gets is byte for byte what the file has, in the file's order and with
//! the file's log times; a channel published once (camera info) reaches it although it
//! subscribed later. The stalled viewer is dropped while the session goes on, and the file
//! still has every camera frame and no drops.
//!
//! Where the machine has Node.js, a third viewer is Foxglove's own code
//! (`tests/js/foxglove_client.cjs`: `@foxglove/ws-protocol`'s client, `@foxglove/rosmsg`'s
//! schema parser and `@foxglove/rosmsg2-serialization`'s CDR reader, as the app uses them): it
//! parses every advertised schema and decodes every message to the file's values.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::Stdio;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use ctr_formats::SessionReader;
use ctr_formats::msgs::CompressedImage;
use ctr_tests::python::{reference_python, run_json_script, script_command};
use ctr_tests::{scratch_dir, start_session_with};
use serde_json::Value;

/// The records of the viewer's file: (subscription id, receive time, payload).
fn records(path: &Path) -> Vec<(u32, u64, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    let mut out = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let sub = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        let stamp = u64::from_le_bytes(bytes[at + 4..at + 12].try_into().unwrap());
        let len = u32::from_le_bytes(bytes[at + 12..at + 16].try_into().unwrap()) as usize;
        out.push((sub, stamp, bytes[at + 16..at + 16 + len].to_vec()));
        at += 16 + len;
    }
    out
}

#[test]
fn a_viewer_gets_the_files_bytes_and_a_stalled_one_is_dropped_without_a_loss() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("live_view");
    reference_python().unwrap_or_else(|e| panic!("{e}"));
    let frames = crate::record_camera::sample_frames("cam_xz", 30);
    let stop = Arc::new(AtomicBool::new(false));
    let url = ctr_tests::mjpeg::serve_loop(Arc::new(frames.clone()), Arc::clone(&stop));
    std::fs::write(
        dir.join("cam_xz.yaml"),
        "image_width: 640\nimage_height: 360\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: \
         [500, 0, 320, 0, 500, 180, 0, 0, 1]\n",
    )
    .unwrap();
    let domain = 100 + (std::process::id() + 61) % 120;
    let config = format!(
        "[session]\noperator = \"A\"\nphantom = \"P\"\ntarget = \"T\"\n\n[[source]]\nkind = \
         \"camera\"\nname = \"cam_xz\"\nurl = \"{url}\"\nintrinsics = \"cam_xz.yaml\"\n\n\
         [[source]]\nkind = \"ros2\"\ntopic = \"/phantom/state\"\ntype = \
         \"omni_msgs/msg/OmniState\"\ndomain_id = {domain}\n\n[control]\ncontroller = \
         \"qp-shape\"\nstylus_topic = \"/phantom/state\"\nrate_hz = 100\nq_init = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0]\n"
    );
    let (mut session, out) = start_session_with(&dir, &config, 9.0, &["--live", "127.0.0.1:0"]);
    let mut session_err = BufReader::new(session.stderr.take().unwrap());
    let mut line = String::new();
    session_err.read_line(&mut line).unwrap();
    let ws = line
        .strip_prefix("live view: ")
        .and_then(|l| l.split_whitespace().next())
        .unwrap_or_else(|| panic!("no live view address: {line}"))
        .to_owned();
    assert!(ws.starts_with("ws://127.0.0.1:"), "{ws}");

    // The viewer that stops reading: subscribed to everything, asleep for 6 s.
    let stalled = script_command("foxglove_view.py")
        .unwrap_or_else(|e| panic!("{e}"))
        .args([ws.as_str(), "6", "--stall"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(1));
    // Foxglove's own client, parser and reader, where this machine has Node.js.
    let packages = ctr_tests::node::foxglove_js().unwrap_or_else(|e| panic!("{e}"));
    let foxglove = packages.as_ref().map(|p| {
        ctr_tests::node::script_command(p, "foxglove_client.cjs")
            .args([ws.as_str(), "4"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    });
    let received = dir.join("viewer.bin");
    let view = run_json_script(
        "foxglove_view.py",
        &[
            ws.as_str(),
            "4",
            received.to_str().unwrap(),
            "/ctr/tip_command",
            "/cam_xz/image/compressed",
            "/cam_xz/camera_info",
        ],
    );
    let foxglove: Option<Value> = foxglove.map(|c| {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    });
    let stalled = stalled.wait_with_output().unwrap();
    assert!(
        stalled.status.success(),
        "{}",
        String::from_utf8_lossy(&stalled.stderr)
    );
    let stalled: Value = serde_json::from_slice(&stalled.stdout).unwrap();
    let mut rest = String::new();
    session_err.read_to_string(&mut rest).unwrap();
    let status = session.wait().unwrap();
    stop.store(true, Ordering::SeqCst);
    assert!(status.success(), "ctr-record: {rest}");

    // The stalled viewer was cut off (no close frame: dropped, not the session's goodbye).
    assert_eq!(stalled["closed_by_server"], true, "{stalled}");
    assert_eq!(stalled["close_code"], Value::Null, "{stalled}");

    // The viewer saw the file's channels with the file's types.
    assert_eq!(
        view["channels"]["/ctr/tip_command"],
        "geometry_msgs/msg/PointStamped"
    );
    assert_eq!(
        view["channels"]["/cam_xz/image/compressed"],
        "sensor_msgs/msg/CompressedImage"
    );
    assert_eq!(view["statuses"], Value::Array(vec![]), "{view}");
    let reader = SessionReader::open(&out).unwrap();
    let topics = [
        "/ctr/tip_command",
        "/cam_xz/image/compressed",
        "/cam_xz/camera_info",
    ];
    let mut got: BTreeMap<&str, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for (sub, stamp, payload) in records(&received) {
        got.entry(topics[sub as usize])
            .or_default()
            .push((stamp, payload));
    }
    for topic in topics {
        let file: Vec<(u64, Vec<u8>)> = reader
            .raw_messages(&[topic])
            .unwrap()
            .into_iter()
            .map(|m| (m.log_time_nanos, m.data))
            .collect();
        let seen = got.get(topic).map_or(&[][..], Vec::as_slice);
        assert!(!seen.is_empty(), "{topic}: nothing received");
        // A run of the file's messages: same bytes, same log times, none skipped.
        let from = file
            .iter()
            .position(|m| m.0 == seen[0].0)
            .unwrap_or_else(|| panic!("{topic}: first message is not in the file"));
        assert!(from + seen.len() <= file.len(), "{topic}");
        for (k, (s, f)) in seen.iter().zip(&file[from..]).enumerate() {
            assert_eq!(s.0, f.0, "{topic} message {k}: log time");
            assert!(s.1 == f.1, "{topic} message {k}: payload differs");
        }
    }
    // About 4 s of 100 Hz tip commands and 30 fps frames.
    assert!(
        got["/ctr/tip_command"].len() > 300,
        "{}",
        got["/ctr/tip_command"].len()
    );
    assert!(got["/cam_xz/image/compressed"].len() > 90);
    // Camera info is written once at the start, before the viewer subscribed; it came anyway.
    let info = &got["/cam_xz/camera_info"];
    assert_eq!(info.len(), 1);
    assert!(info[0].0 < view["subscribed_ns"].as_u64().unwrap());

    match &foxglove {
        Some(f) => foxglove_decodes_what_the_file_has(f, &reader),
        None => eprintln!("live_view: no Node.js here, Foxglove's own client was not run"),
    }

    // The file lost nothing: no drops, and every served frame in order.
    let stats = reader.recording_stats().unwrap().unwrap();
    for (topic, c) in &stats.per_topic {
        assert_eq!(c.dropped, 0, "{topic}");
    }
    let viewers = 2 + u64::from(foxglove.is_some());
    assert_eq!(
        stats.faults.get("live.viewers"),
        Some(&viewers),
        "{:?}",
        stats.faults
    );
    assert_eq!(
        stats.faults.get("live.viewers_dropped"),
        Some(&1),
        "{:?}",
        stats.faults
    );
    let images = reader
        .decoded::<CompressedImage>("/cam_xz/image/compressed")
        .unwrap();
    assert!(images.len() > 200, "{}", images.len());
    crate::record_camera::assert_served_in_order(&images, &frames);
}

/// What Foxglove's client made of the session (see `tests/js/foxglove_client.cjs`): every
/// channel's schema parsed, every message decoded, and the tip commands' and frames' values
/// those of the file's messages with the same log times.
fn foxglove_decodes_what_the_file_has(f: &Value, reader: &SessionReader) {
    use ctr_formats::msgs::PointStamped;
    assert_eq!(f["server"], "ctr-record", "{f}");
    assert_eq!(f["errors"], serde_json::json!({}), "{f}");
    let channels = f["channels"].as_object().unwrap();
    assert!(channels.len() >= 8, "{channels:?}");
    for (topic, c) in channels {
        assert_eq!(c["parsed"], true, "{topic}: {c}");
    }
    for topic in [
        "/ctr/tip_command",
        "/cam_xz/image/compressed",
        "/ctr/backbone",
        "/ctr/loop_step",
    ] {
        assert!(
            f["decoded"][topic].as_u64().unwrap_or(0) > 0,
            "{topic}: {f}"
        );
    }
    let by_time = |topic: &str| -> BTreeMap<u64, Vec<u8>> {
        reader
            .raw_messages(&[topic])
            .unwrap()
            .into_iter()
            .map(|m| (m.log_time_nanos, m.data))
            .collect()
    };
    let tips: BTreeMap<u64, PointStamped> = by_time("/ctr/tip_command")
        .into_iter()
        .map(|(t, d)| (t, ctr_formats::decode(&d).unwrap()))
        .collect();
    let decoded = f["tip_command"].as_array().unwrap();
    assert!(decoded.len() > 300, "{}", decoded.len());
    for row in decoded {
        let time: u64 = row[0].as_str().unwrap().parse().unwrap();
        let file = &tips[&time];
        assert_eq!(
            row[1].as_str().unwrap(),
            file.header.stamp.to_nanos().to_string()
        );
        let p = [row[2].as_f64(), row[3].as_f64(), row[4].as_f64()];
        assert_eq!(
            p,
            [Some(file.point.x), Some(file.point.y), Some(file.point.z)]
        );
    }
    let frames: BTreeMap<u64, CompressedImage> = by_time("/cam_xz/image/compressed")
        .into_iter()
        .map(|(t, d)| (t, ctr_formats::decode(&d).unwrap()))
        .collect();
    for row in f["images"]["/cam_xz/image/compressed"].as_array().unwrap() {
        let time: u64 = row[0].as_str().unwrap().parse().unwrap();
        let file = &frames[&time];
        assert_eq!(row[1].as_str(), Some(file.format.as_str()));
        assert_eq!(row[2].as_u64(), Some(file.data.len() as u64));
        assert_eq!(row[3], serde_json::json!([0xFF, 0xD8]));
    }
}

/// The message-field path `fields` (`point.x`) exists in `type_name` and ends at a number.
fn field_is_numeric(type_name: &str, fields: &str) -> bool {
    use ctr_formats::dynamic::parse::{ArrayKind, BaseType};
    let Some(schema) = ctr_formats::schema::parsed_schema(type_name) else {
        return false;
    };
    let mut def = schema.type_name().to_owned();
    let mut parts = fields.split('.').peekable();
    while let Some(name) = parts.next() {
        let Some(d) = schema.definitions().iter().find(|d| d.name == def) else {
            return false;
        };
        let Some(f) = d.fields.iter().find(|f| f.name == name) else {
            return false;
        };
        match (&f.base, parts.peek()) {
            (BaseType::Message(next), Some(_)) => def = next.clone(),
            (BaseType::Message(_) | BaseType::String | BaseType::WString, _) | (_, Some(_)) => {
                return false;
            }
            _ => return f.array == ArrayKind::Single,
        }
    }
    false
}

#[test]
fn the_shipped_foxglove_layout_names_only_the_files_topics_and_fields() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../foxglove/ctr-session.json");
    let layout: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let panels = layout["configById"].as_object().unwrap();
    let type_of = |topic: &str| {
        ctr_formats::topics::topic_spec(topic)
            .unwrap_or_else(|| panic!("{topic} is not a topic of the session files"))
            .type_name
    };
    let mut images = Vec::new();
    let mut plotted = Vec::new();
    for (id, panel) in panels {
        // Every panel the tree shows is configured, and the other way round.
        assert!(
            layout["layout"].to_string().contains(&format!("\"{id}\"")),
            "{id}"
        );
        if id.starts_with("Image!") {
            let topic = panel["imageMode"]["imageTopic"].as_str().unwrap();
            assert_eq!(type_of(topic), "sensor_msgs/msg/CompressedImage");
            let info = panel["imageMode"]["calibrationTopic"].as_str().unwrap();
            assert_eq!(type_of(info), "sensor_msgs/msg/CameraInfo");
            images.push(topic.to_owned());
        } else if id.starts_with("3D!") {
            assert_eq!(panel["followTf"], ctr_formats::topics::FRAME_ROBOT);
            let shown: Vec<&str> = panel["topics"]
                .as_object()
                .unwrap()
                .keys()
                .map(String::as_str)
                .collect();
            for topic in &shown {
                assert!(
                    ["nav_msgs/msg/Path", "geometry_msgs/msg/PoseStamped"]
                        .contains(&type_of(topic)),
                    "{topic}: not a type the 3D panel draws"
                );
            }
            for topic in ["/ctr/backbone", "/ctr/desired_shape", "/aurora/tip/pose"] {
                assert!(shown.contains(&topic), "3D panel lacks {topic}");
            }
        } else if id.starts_with("Plot!") {
            for p in panel["paths"].as_array().unwrap() {
                let value = p["value"].as_str().unwrap();
                let (topic, fields) = value[1..]
                    .split_once('.')
                    .map(|(t, f)| (format!("/{t}"), f))
                    .unwrap();
                assert!(
                    field_is_numeric(type_of(&topic), fields),
                    "{value}: no such number"
                );
                plotted.push(value.to_owned());
            }
        } else {
            panic!("{id}: an unexpected panel");
        }
    }
    images.sort();
    assert_eq!(
        images,
        ["/cam_xz/image/compressed", "/cam_yz/image/compressed"]
    );
    for v in [
        "/ctr/controller_step.tip_error",
        "/ctr/controller_step.shape_error",
    ] {
        assert!(plotted.iter().any(|p| p == v), "no plot of {v}");
    }
    // The checker itself rejects what is not there.
    assert!(!field_is_numeric(
        "geometry_msgs/msg/PointStamped",
        "point.w"
    ));
    assert!(!field_is_numeric("geometry_msgs/msg/PointStamped", "point"));
    assert!(!field_is_numeric("ctr_msgs/msg/ControllerStep", "status"));
}
