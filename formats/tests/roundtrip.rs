//! Writer to reader round trips in memory and on disk: every message type, per-channel
//! sequences, log-time merging across topics, metadata and attachments, type checks and the
//! errors that name topics and files.

use std::collections::BTreeMap;
use std::fmt::Debug;
use std::io::Cursor;

use crate::common::{SampleVisitor, sample_count, visit_all};
use ctr_formats::msgs::*;
use ctr_formats::*;
use serde::Serialize;

type MemWriter = SessionWriter<Cursor<Vec<u8>>>;

struct WriteAll<'a> {
    w: &'a mut MemWriter,
    t: u64,
}

impl SampleVisitor for WriteAll<'_> {
    fn visit<M: RosMessage + PartialEq + Debug + Serialize + Clone>(
        &mut self,
        topic: &str,
        msg: M,
    ) {
        let ch = self.w.add_channel::<M>(topic).unwrap();
        for k in 0..3 {
            self.t += 1000;
            self.w.write(ch, self.t, self.t - 1, &msg).unwrap();
            if k == 1 {
                self.w.end_chunk().unwrap();
            }
        }
    }
}

struct ReadAll<'a> {
    r: &'a SessionReader,
    seen: usize,
}

impl SampleVisitor for ReadAll<'_> {
    fn visit<M: RosMessage + PartialEq + Debug + Serialize + Clone>(
        &mut self,
        topic: &str,
        msg: M,
    ) {
        let got = self.r.decoded::<M>(topic).unwrap();
        assert_eq!(got.len(), 3, "{topic}");
        for (i, s) in got.iter().enumerate() {
            assert_eq!(s.msg, msg, "{topic}");
            assert_eq!(s.sequence, i as u32);
            assert_eq!(s.publish_time_nanos + 1, s.log_time_nanos);
        }
        let ch = self.r.info().channel(topic).unwrap();
        assert_eq!(ch.type_name, M::TYPE_NAME);
        assert_eq!(
            (ch.schema_encoding.as_str(), ch.message_encoding.as_str()),
            ("ros2msg", "cdr")
        );
        assert_eq!(ch.message_count, 3);
        assert_eq!(ch.first_log_time_nanos, got[0].log_time_nanos);
        assert_eq!(ch.last_log_time_nanos, got[2].log_time_nanos);
        // The dynamic decoder reads the file's own schema.
        let dynamic = self.r.decoded_dynamic(topic).unwrap();
        assert_eq!(
            serde_json::to_value(&dynamic[0].msg).unwrap(),
            serde_json::to_value(&msg).unwrap()
        );
        self.seen += 1;
    }
}

fn finish(w: MemWriter) -> Vec<u8> {
    w.finish_into_inner().unwrap().1.into_inner()
}

#[test]
fn every_type_round_trips_through_a_file_in_memory() {
    for compression in [
        ChunkCompression::Zstd,
        ChunkCompression::Lz4,
        ChunkCompression::None,
    ] {
        let settings = WriteSettings {
            compression,
            chunk_size_bytes: 2048,
        };
        let mut w = SessionWriter::new(Cursor::new(Vec::new()), &settings).unwrap();
        visit_all(&mut WriteAll { w: &mut w, t: 0 });
        assert_eq!(w.messages_written(), 3 * sample_count() as u64);
        let (summary, cursor) = w.finish_into_inner().unwrap();
        assert_eq!(summary.messages, 3 * sample_count() as u64);
        assert!(summary.per_channel.iter().all(|(_, n)| *n == 3));
        for force_scan in [false, true] {
            let r = SessionReader::from_bytes_with(
                "mem",
                cursor.get_ref().clone(),
                ReadOptions {
                    force_scan,
                    ..ReadOptions::default()
                },
            )
            .unwrap();
            let info = r.info();
            assert_eq!(info.from_summary, !force_scan);
            assert_eq!(info.profile, "ros2");
            assert!(info.library.starts_with("ctr-formats "));
            assert_eq!(info.truncation, None);
            assert!(
                info.damaged.is_empty() && info.unknown_schemas.is_empty(),
                "{info:?}"
            );
            assert_eq!(info.message_count, 3 * sample_count() as u64);
            assert_eq!(info.compressions, vec![compression.name().to_owned()]);
            assert!(info.chunk_count > sample_count() as u64);
            assert_eq!(info.start_time_nanos, Some(1000));
            let mut ra = ReadAll { r: &r, seen: 0 };
            visit_all(&mut ra);
            assert_eq!(ra.seen, sample_count());
        }
    }
}

#[test]
fn topics_merge_in_log_time_order_stably() {
    let mut w = SessionWriter::new(Cursor::new(Vec::new()), &WriteSettings::default()).unwrap();
    let a = w.add_channel::<OmniButtonEvent>("/a").unwrap();
    let b = w.add_channel::<OmniButtonEvent>("/b").unwrap();
    let c = w.add_channel::<SessionEvent>("/c").unwrap();
    let ev = |g| OmniButtonEvent {
        grey_button: g,
        white_button: 0,
    };
    w.write(a, 30, 0, &ev(1)).unwrap();
    w.write(b, 10, 0, &ev(2)).unwrap();
    w.end_chunk().unwrap();
    w.write(a, 20, 0, &ev(3)).unwrap();
    w.write(b, 20, 0, &ev(4)).unwrap();
    w.write(c, 5, 0, &SessionEvent::default()).unwrap();
    w.write(a, 20, 0, &ev(5)).unwrap();
    let r = SessionReader::from_bytes("mem", finish(w)).unwrap();
    let all = r.raw_messages(&[]).unwrap();
    let order: Vec<(String, u32, u64)> = all
        .iter()
        .map(|m| (m.topic.clone(), m.sequence, m.log_time_nanos))
        .collect();
    let expect = [
        ("/c", 0, 5),
        ("/b", 0, 10),
        ("/a", 1, 20),
        ("/b", 1, 20),
        ("/a", 2, 20),
        ("/a", 0, 30),
    ];
    assert_eq!(order, expect.map(|(t, s, l)| (t.to_owned(), s, l)));
    let ab = r.raw_messages(&["/a", "/b"]).unwrap();
    assert_eq!(ab.len(), 5);
    assert!(
        ab.windows(2)
            .all(|w| w[0].log_time_nanos <= w[1].log_time_nanos)
    );
    assert_eq!(
        r.decoded::<OmniButtonEvent>("/a")
            .unwrap()
            .iter()
            .map(|s| s.msg.grey_button)
            .collect::<Vec<_>>(),
        [3, 5, 1]
    );
}

#[test]
fn metadata_and_attachments_round_trip() {
    let session = SessionMetadata {
        session_id: "2024-05-01-a".into(),
        operator: "op1".into(),
        phantom: "aorta-v2".into(),
        target: "left-renal".into(),
        controller: "qp-shape".into(),
        controller_settings: "[qp]\nweight = 1.0\n".into(),
        tube_set: "[[tubes]]\nname = \"inner\"\n".into(),
        software_version: "0.1.0".into(),
        start_time_nanos: 1_714_550_400_000_000_000,
        clock: CLOCK_WALL.into(),
        scenario: String::new(),
        stylus_scale_xy: 0.2,
        stylus_scale_z: 0.5,
    };
    let mut stats = RecordingStats::default();
    stats.per_topic.insert(
        "/phantom/state".into(),
        TopicCounts {
            messages: 10,
            dropped: 1,
        },
    );
    let mut w = SessionWriter::new(Cursor::new(Vec::new()), &WriteSettings::default()).unwrap();
    w.write_metadata(SESSION_METADATA, &session.to_entries())
        .unwrap();
    let ch = w
        .add_channel::<OmniButtonEvent>(topics::PHANTOM_BUTTON)
        .unwrap();
    w.write(ch, 1, 1, &OmniButtonEvent::default()).unwrap();
    let tube_bytes: Vec<u8> = (0..5000u32).map(|i| (i % 251) as u8).collect();
    w.attach("tube_set.toml", "application/toml", 7, &tube_bytes)
        .unwrap();
    w.attach("empty", "application/octet-stream", 8, &[])
        .unwrap();
    w.write_metadata(RECORDING_STATS, &stats.to_entries())
        .unwrap();
    let bytes = finish(w);
    for force_scan in [false, true] {
        let r = SessionReader::from_bytes_with(
            "mem",
            bytes.clone(),
            ReadOptions {
                force_scan,
                ..ReadOptions::default()
            },
        )
        .unwrap();
        assert_eq!(r.session_metadata().unwrap().unwrap(), session);
        assert_eq!(r.recording_stats().unwrap().unwrap(), stats);
        assert_eq!(
            r.info()
                .metadata
                .iter()
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>(),
            [SESSION_METADATA, RECORDING_STATS]
        );
        assert_eq!(r.attachment("tube_set.toml").unwrap(), tube_bytes);
        assert_eq!(r.attachment("empty").unwrap(), Vec::<u8>::new());
        assert!(r.attachment("nope").is_none());
        let a = &r.info().attachments[0];
        assert_eq!(
            (
                a.name.as_str(),
                a.media_type.as_str(),
                a.log_time_nanos,
                a.len
            ),
            ("tube_set.toml", "application/toml", 7, 5000)
        );
        assert!(r.metadata("missing").is_none());
    }
}

#[test]
fn type_and_topic_errors_name_the_topic() {
    let mut w = SessionWriter::new(Cursor::new(Vec::new()), &WriteSettings::default()).unwrap();
    let ch = w.add_channel::<PoseStamped>(topics::EM_TIP_POSE).unwrap();
    assert_eq!(
        w.add_channel::<PoseStamped>(topics::EM_TIP_POSE).unwrap(),
        ch
    );
    let e = w
        .add_channel::<PointStamped>(topics::EM_TIP_POSE)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(topics::EM_TIP_POSE) && e.contains("PointStamped"),
        "{e}"
    );
    let e = w
        .add_channel_for_type("/x", "nope_msgs/msg/Nope")
        .unwrap_err()
        .to_string();
    assert!(e.contains("/x") && e.contains("nope_msgs/msg/Nope"), "{e}");
    let e = w
        .write(ch, 0, 0, &PointStamped::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains(topics::EM_TIP_POSE), "{e}");
    assert!(w.write_encoded(ChannelId(99), 0, 0, &[0, 1, 0, 0]).is_err());
    let by_name = w
        .add_channel_for_type("/tip", "geometry_msgs/PointStamped")
        .unwrap();
    w.write(by_name, 0, 0, &PointStamped::default()).unwrap();
    w.write(ch, 0, 0, &PoseStamped::default()).unwrap();
    // Garbage written through write_encoded is stored, and reading it names topic and sequence.
    w.write_encoded(ch, 1, 1, &[0, 1, 0, 0, 1]).unwrap();
    let r = SessionReader::from_bytes("session.mcap", finish(w)).unwrap();
    let e = r
        .decoded::<PointStamped>(topics::EM_TIP_POSE)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(topics::EM_TIP_POSE) && e.contains("PoseStamped"),
        "{e}"
    );
    let e = r
        .decoded::<PoseStamped>(topics::EM_TIP_POSE)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(topics::EM_TIP_POSE) && e.contains("sequence 1"),
        "{e}"
    );
    let e = r.raw_messages(&["/nope"]).unwrap_err().to_string();
    assert!(e.contains("/nope") && e.contains("session.mcap"), "{e}");
    assert_eq!(r.decoded::<PointStamped>("/tip").unwrap().len(), 1);
}

#[test]
fn files_on_disk_and_errors_naming_paths() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.mcap");
    let mut w = SessionWriter::create(&path, &WriteSettings::default()).unwrap();
    let ch = w.add_channel::<OmniState>(topics::PHANTOM_STATE).unwrap();
    for k in 0..100 {
        w.write(ch, k, k, &OmniState::default()).unwrap();
    }
    let s = w.finish().unwrap();
    assert_eq!(s.per_channel, vec![(topics::PHANTOM_STATE.to_owned(), 100)]);
    let r = SessionReader::open(&path).unwrap();
    assert_eq!(
        r.decoded::<OmniState>(topics::PHANTOM_STATE).unwrap().len(),
        100
    );

    let missing = dir.path().join("missing.mcap");
    let e = SessionReader::open(&missing).err().unwrap().to_string();
    assert!(e.contains("missing.mcap"), "{e}");
    let e = SessionWriter::create(
        &dir.path().join("no/such/dir.mcap"),
        &WriteSettings::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("no/such/dir.mcap"), "{e}");
    let not_mcap = dir.path().join("text.mcap");
    std::fs::write(&not_mcap, "hello, world").unwrap();
    let e = SessionReader::open(&not_mcap).err().unwrap().to_string();
    assert!(e.contains("text.mcap") && e.contains("not an MCAP"), "{e}");
}

#[test]
fn settings_parse_and_validate() {
    assert_eq!(
        "lz4".parse::<ChunkCompression>().unwrap(),
        ChunkCompression::Lz4
    );
    assert!(
        "brotli"
            .parse::<ChunkCompression>()
            .unwrap_err()
            .to_string()
            .contains("brotli")
    );
    let s: WriteSettings = serde_json::from_str(r#"{"compression": "none"}"#).unwrap();
    assert_eq!(s.compression, ChunkCompression::None);
    assert_eq!(s.chunk_size_bytes, 4 * 1024 * 1024);
    assert_eq!(WriteSettings::default().compression, ChunkCompression::Zstd);
    let bad = WriteSettings {
        chunk_size_bytes: 0,
        ..Default::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("chunk_size_bytes")
    );
    assert!(SessionWriter::new(Cursor::new(Vec::new()), &bad).is_err());
}

#[test]
fn foreign_schemas_are_listed_not_fatal() {
    let mut buf = Cursor::new(Vec::new());
    {
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .create(&mut buf)
            .unwrap();
        let json = w.add_schema("Thing", "jsonschema", b"{}").unwrap();
        let ch = w
            .add_channel(json, "/json", "json", &BTreeMap::new())
            .unwrap();
        let hdr = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 0,
            log_time: 1,
            publish_time: 1,
        };
        w.write_to_known_channel(&hdr, b"{}").unwrap();
        let bad = w
            .add_schema("x_msgs/msg/Bad", "ros2msg", b"int32[ broken")
            .unwrap();
        w.add_channel(bad, "/bad", "cdr", &BTreeMap::new()).unwrap();
        w.finish().unwrap();
    }
    let r = SessionReader::from_bytes("foreign.mcap", buf.into_inner()).unwrap();
    let unknown: Vec<&str> = r
        .info()
        .unknown_schemas
        .iter()
        .map(|u| u.topic.as_str())
        .collect();
    assert_eq!(unknown, ["/json", "/bad"]);
    assert_eq!(r.raw_messages(&["/json"]).unwrap()[0].data, b"{}");
    assert!(r.decoded_dynamic("/json").is_err());
}
