//! Session files for the truncation and corruption tests: a session with metadata,
//! attachments, four channels and many small chunks, and helpers to compare messages.
#![allow(dead_code, clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::io::Cursor;

use ctr_formats::msgs::*;
use ctr_formats::*;

/// Deterministic incompressible bytes.
pub fn noise(seed: u64, n: usize) -> Vec<u8> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s as u8
        })
        .collect()
}

/// A session with metadata, attachments, four channels and many small chunks.
pub fn session(compression: ChunkCompression, messages: u64) -> Vec<u8> {
    let settings = WriteSettings {
        compression,
        chunk_size_bytes: 3000,
    };
    let mut w = SessionWriter::new(Cursor::new(Vec::new()), &settings).unwrap();
    let meta = SessionMetadata {
        session_id: "cut".into(),
        stylus_scale_xy: 1.0,
        stylus_scale_z: 1.0,
        ..Default::default()
    };
    w.write_metadata(SESSION_METADATA, &meta.to_entries())
        .unwrap();
    let omni = w.add_channel::<OmniState>(topics::PHANTOM_STATE).unwrap();
    let img = w
        .add_channel::<CompressedImage>("/cam_yz/image/compressed")
        .unwrap();
    let joints = w.add_channel::<JointState>(topics::JOINT_COMMAND).unwrap();
    let events = w
        .add_channel::<SessionEvent>(topics::SESSION_EVENT)
        .unwrap();
    for k in 0..messages {
        let t = 1_000_000 * k;
        w.write(
            omni,
            t,
            t,
            &OmniState {
                header: Header::new(t, "stylus"),
                locked: k % 2 == 0,
                ..Default::default()
            },
        )
        .unwrap();
        w.write(
            joints,
            t,
            t,
            &JointState {
                position: vec![k as f64; 6],
                ..Default::default()
            },
        )
        .unwrap();
        if k % 10 == 0 {
            let data = noise(k, 1500);
            w.write(
                img,
                t,
                t,
                &CompressedImage {
                    format: "jpeg".into(),
                    data,
                    ..Default::default()
                },
            )
            .unwrap();
        }
        if k % 50 == 25 {
            w.write(
                events,
                t,
                t,
                &SessionEvent {
                    event: format!("e{k}"),
                    ..Default::default()
                },
            )
            .unwrap();
            w.end_chunk().unwrap();
        }
        if k == messages / 2 {
            w.attach("notes.txt", "text/plain", t, b"halfway").unwrap();
        }
    }
    w.write_metadata(RECORDING_STATS, &RecordingStats::default().to_entries())
        .unwrap();
    w.finish_into_inner().unwrap().1.into_inner()
}

pub type PerChannel = BTreeMap<String, Vec<RawMessage>>;

pub fn per_channel(r: &SessionReader) -> PerChannel {
    let mut out = PerChannel::new();
    for m in r.raw_messages(&[]).unwrap() {
        out.entry(m.topic.clone()).or_default().push(m);
    }
    for msgs in out.values_mut() {
        msgs.sort_by_key(|m| m.sequence);
    }
    out
}

/// Per topic, how many messages lie in chunks that end at or before each offset.
pub fn complete_chunks(full: &[u8]) -> Vec<(u64, BTreeMap<String, u64>)> {
    let summary = mcap::Summary::read(full).unwrap().unwrap();
    let mut out = Vec::new();
    for idx in &summary.chunk_indexes {
        let mut counts = BTreeMap::new();
        if let Ok(indexes) = summary.read_message_indexes(full, idx) {
            for (ch, entries) in indexes {
                counts.insert(ch.topic.clone(), entries.len() as u64);
            }
        }
        out.push((idx.chunk_start_offset + idx.chunk_length, counts));
    }
    out
}

pub fn check_prefix(what: &str, got: &PerChannel, original: &PerChannel) {
    for (topic, msgs) in got {
        let orig = &original[topic];
        assert!(msgs.len() <= orig.len(), "{what}: {topic}");
        for (i, (m, o)) in msgs.iter().zip(orig).enumerate() {
            assert_eq!(m.sequence, i as u32, "{what}: {topic} sequence");
            assert_eq!(
                (m.log_time_nanos, m.publish_time_nanos, &m.data),
                (o.log_time_nanos, o.publish_time_nanos, &o.data),
                "{what}: {topic} #{i}"
            );
        }
    }
}
