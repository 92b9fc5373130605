//! Corrupted files: bytes flipped anywhere (a seeded sweep and proptest) never panic the
//! reader or `recover`; a chunk with a bad CRC is reported with what it held (its time range,
//! its messages per topic as the mcap crate counts them) and skipped, whether the file is
//! scanned or read through its summary, and only its messages are lost; `strict` refuses it.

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
        if let Ok(r) = SessionReader::from_bytes_with(
            "bad",
            bytes.clone(),
            ReadOptions {
                force_scan,
                ..ReadOptions::default()
            },
        ) {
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
fn a_bad_chunk_is_reported_and_skipped_with_what_it_held() {
    let full = session(ChunkCompression::Lz4, 120);
    let chunks = complete_chunks(&full);
    let all = SessionReader::from_bytes("ok", full.clone())
        .unwrap()
        .raw_messages(&[])
        .unwrap();
    // Flip a byte in the middle of the fifth chunk's data.
    let (end, held) = &chunks[4];
    let mut bytes = full.clone();
    bytes[*end as usize - 20] ^= 0x55;
    let count = |msgs: &[RawMessage]| {
        let mut c = std::collections::BTreeMap::<String, u64>::new();
        for m in msgs {
            *c.entry(m.topic.clone()).or_default() += 1;
        }
        c
    };
    let lost = |msgs: &[RawMessage]| {
        let (a, b) = (count(&all), count(msgs));
        a.into_iter()
            .map(|(t, n)| (t.clone(), n - b.get(&t).copied().unwrap_or(0)))
            .filter(|(_, n)| *n > 0)
            .collect::<std::collections::BTreeMap<_, _>>()
    };
    for force_scan in [true, false] {
        let r = SessionReader::from_bytes_with(
            "bad.mcap",
            bytes.clone(),
            ReadOptions {
                force_scan,
                ..ReadOptions::default()
            },
        )
        .unwrap();
        if force_scan {
            assert_eq!(r.info().damaged.len(), 1, "{:?}", r.info().damaged);
            assert_eq!(r.info().damaged[0].record, "chunk");
        }
        let d = r.damaged_chunks();
        assert_eq!(d.len(), 1, "force_scan {force_scan}: {d:?}");
        // What it held, as the mcap crate's reader counts the original chunk's messages.
        assert_eq!(&d[0].messages, held, "force_scan {force_scan}");
        let (t0, t1) = (d[0].start_time_nanos.unwrap(), d[0].end_time_nanos.unwrap());
        assert!(t0 <= t1);
        // Only its messages are lost, and the rest is read.
        let msgs = r.raw_messages(&[]).unwrap();
        assert_eq!(&lost(&msgs), held, "force_scan {force_scan}");
        let gone: Vec<&RawMessage> = all
            .iter()
            .filter(|m| {
                !msgs
                    .iter()
                    .any(|k| k.topic == m.topic && k.sequence == m.sequence)
            })
            .collect();
        assert!(gone.iter().all(|m| (t0..=t1).contains(&m.log_time_nanos)));
        let text = d[0].describe(Some(all[0].log_time_nanos));
        assert!(
            text.contains("offset") && text.contains("s into the session"),
            "{text}"
        );

        // Strict: refused, the chunk named.
        let strict = SessionReader::from_bytes_with(
            "bad.mcap",
            bytes.clone(),
            ReadOptions {
                force_scan,
                strict: true,
            },
        )
        .unwrap();
        let e = strict.raw_messages(&[]).unwrap_err().to_string();
        assert!(
            e.contains("bad.mcap") && e.contains("offset") && e.contains("strict"),
            "{e}"
        );
    }
    // An intact file has no damaged chunks, strict or not.
    let ok = SessionReader::from_bytes_with(
        "ok",
        full,
        ReadOptions {
            strict: true,
            ..ReadOptions::default()
        },
    )
    .unwrap();
    assert!(ok.damaged_chunks().is_empty());
    assert_eq!(ok.raw_messages(&[]).unwrap().len(), all.len());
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
