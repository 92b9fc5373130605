//! Corrupted files: bytes flipped anywhere (a seeded sweep and proptest) never panic the
//! reader or `recover`; a chunk with a bad CRC is reported and skipped by the scan, and is an
//! error naming its offset when read through the summary.

use std::path::Path;

use crate::common::files::*;
use ctr_formats::msgs::*;
use ctr_formats::*;
use proptest::prelude::*;

fn corrupted_never_panic(full: &[u8], at: usize, byte: u8, dir: &Path) {
    let mut bytes = full.to_vec();
    let at = at % bytes.len();
    if bytes[at] == byte {
        return;
    }
    bytes[at] = byte;
    for force_scan in [false, true] {
        if let Ok(r) =
            SessionReader::from_bytes_with("bad", bytes.clone(), ReadOptions { force_scan })
        {
            let _ = r.info();
            if let Ok(msgs) = r.raw_messages(&[]) {
                for m in msgs.iter().filter(|m| m.topic == topics::PHANTOM_STATE) {
                    let _ = decode::<OmniState>(&m.data);
                }
            }
            let _ = r.decoded_dynamic(topics::JOINT_COMMAND);
            let _ = r.session_metadata();
        }
    }
    let input = dir.join("bad.mcap");
    std::fs::write(&input, &bytes).unwrap();
    if recover(&input, &dir.join("fixed.mcap"), &WriteSettings::default()).is_ok() {
        let fixed = SessionReader::open(&dir.join("fixed.mcap")).unwrap();
        assert!(fixed.info().truncation.is_none());
        fixed.raw_messages(&[]).unwrap();
    }
}

#[test]
fn a_bad_chunk_is_reported_and_skipped_by_the_scan() {
    let full = session(ChunkCompression::Lz4, 120);
    let chunks = complete_chunks(&full);
    // Flip a byte in the middle of the fifth chunk's data.
    let (end, _) = &chunks[4];
    let mut bytes = full.clone();
    bytes[*end as usize - 20] ^= 0x55;
    let r = SessionReader::from_bytes_with("bad", bytes.clone(), ReadOptions { force_scan: true })
        .unwrap();
    assert_eq!(r.info().damaged.len(), 1, "{:?}", r.info().damaged);
    assert_eq!(r.info().damaged[0].record, "chunk");
    assert!(
        r.info().message_count
            < SessionReader::from_bytes("ok", full)
                .unwrap()
                .info()
                .message_count
    );
    r.raw_messages(&[]).unwrap();
    // Read through the summary, the damage is an error naming the chunk's offset.
    let r = SessionReader::from_bytes("bad.mcap", bytes).unwrap();
    let e = r.raw_messages(&[]).unwrap_err().to_string();
    assert!(e.contains("bad.mcap") && e.contains("offset"), "{e}");
}

#[test]
fn a_sweep_of_corrupted_bytes_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    for compression in [ChunkCompression::Zstd, ChunkCompression::None] {
        let full = session(compression, 40);
        let mut seed = 0x1234_5678_u64;
        for _ in 0..300 {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            corrupted_never_panic(&full, (seed >> 20) as usize, (seed >> 8) as u8, dir.path());
        }
        // Every byte of the first records (magic, header, metadata, first chunk header).
        for at in 0..200 {
            corrupted_never_panic(&full, at, 0xff, dir.path());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_corruption_never_panics(at in any::<usize>(), byte in any::<u8>(), cut in 0usize..=100) {
        let dir = tempfile::tempdir().unwrap();
        let full = session(ChunkCompression::Lz4, 30);
        let keep = full.len() * cut / 100;
        let mut bytes = full[..keep.max(1)].to_vec();
        let at = at % bytes.len();
        bytes[at] = byte;
        corrupted_never_panic(&bytes, at, byte ^ 0x80, dir.path());
    }
}
