//! Truncated and corrupted files: the reader never panics, reports what is missing, and
//! `recover` writes a complete file holding a per-channel prefix of the original messages
//! (sequences contiguous from 0) with at least every message of the chunks that were complete.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use crate::common::files::*;
use ctr_formats::msgs::*;
use ctr_formats::*;

/// Checks one cut; returns how many messages came from the incomplete last chunk.
fn check_cut(
    dir: &Path,
    full: &[u8],
    cut: usize,
    original: &PerChannel,
    chunks: &[(u64, BTreeMap<String, u64>)],
) -> u64 {
    let bytes = full[..cut].to_vec();
    let r = match SessionReader::from_bytes("cut", bytes.clone()) {
        Ok(r) => r,
        Err(e) => {
            assert!(cut < 8, "cut {cut}: {e}");
            return 0;
        }
    };
    let info = r.info();
    assert_eq!(info.truncation.is_some(), cut < full.len(), "cut {cut}");
    let read = per_channel(&r);
    check_prefix(&format!("reader, cut {cut}"), &read, original);

    let input = dir.join("in.mcap");
    let output = dir.join("out.mcap");
    std::fs::write(&input, &bytes).unwrap();
    let report = recover(&input, &output, &WriteSettings::default()).unwrap();
    let fixed = SessionReader::open(&output).unwrap();
    let fi = fixed.info();
    assert!(
        fi.from_summary && fi.truncation.is_none() && fi.damaged.is_empty(),
        "cut {cut}: {fi:?}"
    );
    assert_eq!(fi.profile, info.profile);
    assert_eq!(fi.metadata, info.metadata, "cut {cut}");
    assert_eq!(fi.attachments, info.attachments, "cut {cut}");
    let recovered = per_channel(&fixed);
    check_prefix(&format!("recovered, cut {cut}"), &recovered, original);
    assert_eq!(recovered, read, "cut {cut}");
    assert_eq!(report.messages_kept, fi.message_count);
    assert_eq!(report.truncated, cut < full.len());
    assert_eq!(report.bytes_total, cut as u64);
    let mut at_least: BTreeMap<String, u64> = BTreeMap::new();
    for (end, counts) in chunks.iter().filter(|(end, _)| *end as usize <= cut) {
        let _ = end;
        for (t, n) in counts {
            *at_least.entry(t.clone()).or_default() += n;
        }
    }
    for (topic, n) in at_least {
        let got = recovered.get(&topic).map_or(0, Vec::len) as u64;
        assert!(
            got >= n,
            "cut {cut}: {topic} has {got} < {n} messages of complete chunks"
        );
    }
    // Channels keep their ids and order.
    let ids = |i: &SessionInfo| {
        i.channels
            .iter()
            .map(|c| (c.id, c.topic.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(ids(fi), ids(info), "cut {cut}");
    report.messages_from_incomplete_chunk
}

#[test]
fn every_cut_recovers_a_prefix_of_every_channel() {
    let dir = tempfile::tempdir().unwrap();
    for compression in [
        ChunkCompression::Zstd,
        ChunkCompression::Lz4,
        ChunkCompression::None,
    ] {
        let full = session(compression, 120);
        let original = per_channel(&SessionReader::from_bytes("full", full.clone()).unwrap());
        let chunks = complete_chunks(&full);
        assert!(chunks.len() > 10, "{} chunks", chunks.len());
        let mut cuts: Vec<usize> = (0..400).chain((0..full.len()).step_by(173)).collect();
        for (end, _) in &chunks {
            let end = *end as usize;
            cuts.extend([end - 1, end, end + 1]);
        }
        cuts.push(full.len());
        cuts.retain(|&c| c <= full.len());
        let salvaged: u64 = cuts
            .into_iter()
            .map(|cut| check_cut(dir.path(), &full, cut, &original, &chunks))
            .sum();
        // A 3000-byte zstd chunk is one zstd block: a prefix of it decodes to nothing.
        if compression != ChunkCompression::Zstd {
            assert!(
                salvaged > 0,
                "{compression}: no message was read from an incomplete chunk"
            );
        }
    }
}

#[test]
fn an_intact_file_is_copied_whole() {
    let dir = tempfile::tempdir().unwrap();
    let full = session(ChunkCompression::Zstd, 60);
    let input = dir.path().join("in.mcap");
    std::fs::write(&input, &full).unwrap();
    let report = recover(
        &input,
        &dir.path().join("out.mcap"),
        &WriteSettings::default(),
    )
    .unwrap();
    assert!(!report.truncated && report.bytes_lost == 0, "{report}");
    assert_eq!(report.lost_note, "nothing was lost");
    assert!(
        report
            .to_string()
            .starts_with(&format!("kept {} messages", report.messages_kept))
    );
    let original = SessionReader::from_bytes("full", full).unwrap();
    assert_eq!(report.messages_kept, original.info().message_count);
    let e = recover(&input, &input, &WriteSettings::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("same file"), "{e}");
    let e = recover(
        &input,
        &dir.path().join(".").join("in.mcap"),
        &WriteSettings::default(),
    )
    .unwrap_err();
    assert!(matches!(e, FormatsError::SamePath { .. }));
}

#[test]
fn a_report_says_what_was_lost() {
    let dir = tempfile::tempdir().unwrap();
    let full = session(ChunkCompression::Zstd, 120);
    let input = dir.path().join("in.mcap");
    std::fs::write(&input, &full[..full.len() * 2 / 3]).unwrap();
    let report = recover(
        &input,
        &dir.path().join("out.mcap"),
        &WriteSettings::default(),
    )
    .unwrap();
    let text = report.to_string();
    assert!(report.truncated && report.bytes_lost > 0, "{text}");
    assert!(
        text.contains(&format!("lost the last {} bytes", report.bytes_lost))
            && text.contains("unknowable"),
        "{text}"
    );
}

#[test]
fn complete_zstd_blocks_of_an_incomplete_chunk_are_salvaged() {
    let settings = WriteSettings {
        compression: ChunkCompression::Zstd,
        chunk_size_bytes: 8 << 20,
    };
    let mut w = SessionWriter::new(Cursor::new(Vec::new()), &settings).unwrap();
    let ch = w
        .add_channel::<CompressedImage>("/cam_xz/image/compressed")
        .unwrap();
    for k in 0..40u64 {
        let img = CompressedImage {
            format: "jpeg".into(),
            data: noise(k, 100_000),
            ..Default::default()
        };
        w.write(ch, k, k, &img).unwrap();
    }
    let full = w.finish_into_inner().unwrap().1.into_inner();
    let r = SessionReader::from_bytes("cut", full[..full.len() / 2].to_vec()).unwrap();
    let n = r
        .info()
        .channel("/cam_xz/image/compressed")
        .unwrap()
        .message_count;
    assert!(
        n > 5,
        "{n} messages from half a 4 MB zstd chunk: {:?}",
        r.info().truncation
    );
    let got = r
        .decoded::<CompressedImage>("/cam_xz/image/compressed")
        .unwrap();
    assert!(
        got.iter()
            .enumerate()
            .all(|(k, s)| s.msg.data == noise(k as u64, 100_000))
    );
}

/// What a SIGKILL leaves: the bytes the OS has at that moment.
#[test]
fn everything_before_the_last_end_chunk_survives_a_kill() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("live.mcap");
    let settings = WriteSettings {
        compression: ChunkCompression::Zstd,
        chunk_size_bytes: 1 << 20,
    };
    let mut w = SessionWriter::create(&path, &settings).unwrap();
    w.write_metadata(
        SESSION_METADATA,
        &BTreeMap::from([("session_id".to_owned(), "k".to_owned())]),
    )
    .unwrap();
    let ch = w.add_channel::<JointState>(topics::JOINT_COMMAND).unwrap();
    for k in 0..500u64 {
        w.write(
            ch,
            k,
            k,
            &JointState {
                position: vec![k as f64; 6],
                ..Default::default()
            },
        )
        .unwrap();
    }
    w.end_chunk().unwrap();
    let snapshot = std::fs::read(&path).unwrap();
    for k in 500..700u64 {
        w.write(ch, k, k, &JointState::default()).unwrap();
    }
    let later = std::fs::read(&path).unwrap();
    w.finish().unwrap();
    for (name, bytes) in [("snapshot", snapshot), ("later", later)] {
        let input = dir.path().join(format!("{name}.mcap"));
        std::fs::write(&input, bytes).unwrap();
        let out = dir.path().join(format!("{name}-fixed.mcap"));
        let report = recover(&input, &out, &WriteSettings::default()).unwrap();
        assert!(report.messages_kept >= 500, "{name}: {report}");
        let r = SessionReader::open(&out).unwrap();
        let got = r.decoded::<JointState>(topics::JOINT_COMMAND).unwrap();
        assert!(
            got.iter()
                .take(500)
                .enumerate()
                .all(|(i, s)| s.msg.position == vec![i as f64; 6])
        );
        assert!(r.metadata(SESSION_METADATA).is_some());
    }
}
