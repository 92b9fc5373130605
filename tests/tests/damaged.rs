//! A user's damaged file (issue 18): `sample_logs/target1.mcap` with one byte in the middle of
//! a chunk's data XORed with 0x10, so that chunk's CRC fails. `ctr-record info` lists the
//! chunk with its time range and topics and exits 1 (`--no-verify` skips the check);
//! `ctr-replay bag` and `ctr-analyze report` go round it with one warning and record it;
//! `--strict` refuses the file; `ctr-record recover` keeps every other message.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ctr_formats::SessionReader;
use ctr_tests::{run, scratch_dir, stderr, stdout};

/// The damaged copy, and the damaged chunk's offset and messages per topic as the mcap crate
/// reads the intact file's summary.
fn damaged_copy(dir: &Path) -> (PathBuf, u64, BTreeMap<String, u64>) {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs/target1.mcap");
    let mut bytes = std::fs::read(sample).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    // The chunk in the middle of the file.
    let mid = bytes.len() as u64 / 2;
    let idx = summary
        .chunk_indexes
        .iter()
        .find(|c| c.chunk_start_offset + c.chunk_length > mid)
        .unwrap()
        .clone();
    let held: BTreeMap<String, u64> = summary
        .read_message_indexes(&bytes, &idx)
        .unwrap()
        .into_iter()
        .map(|(ch, e)| (ch.topic.clone(), e.len() as u64))
        .collect();
    let at = (idx.chunk_start_offset + idx.chunk_length - idx.compressed_size / 2) as usize;
    bytes[at] ^= 0x10;
    let path = dir.join("target1.mcap");
    std::fs::write(&path, bytes).unwrap();
    (path, idx.chunk_start_offset, held)
}

#[test]
fn info_lists_the_damaged_chunk_and_exits_1() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("damaged-info");
    let (path, offset, held) = damaged_copy(&dir);
    let p = path.to_str().unwrap();
    let o = run("ctr-record", &["info", p], "");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("DAMAGED:  1 of 22 chunks"), "{text}");
    let line = text
        .lines()
        .find(|l| l.contains(&format!("chunk at offset {offset}")))
        .unwrap_or_else(|| panic!("{text}"));
    // A second or so of the session, and every topic it held with its count.
    for (topic, n) in &held {
        assert!(line.contains(&format!("{topic} {n}")), "{line}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&stdout(&run("ctr-record", &["info", p, "--json"], ""))).unwrap();
    let chunks = json["damaged_chunks"].as_array().unwrap();
    assert_eq!(chunks.len(), 1);
    assert_eq!(chunks[0]["offset"], offset);
    let span = chunks[0]["end_time_nanos"].as_u64().unwrap()
        - chunks[0]["start_time_nanos"].as_u64().unwrap();
    // About a second of messages: the chunk closes a second of log time after its first
    // message, and camera frames that reach the writer late join the chunk open then.
    assert!(span < 2_000_000_000, "{span} ns");
    for (topic, n) in &held {
        assert_eq!(chunks[0]["messages"][topic], *n, "{topic}");
    }
    // Not checked: exit 0, and it says so.
    let o = run("ctr-record", &["info", p, "--no-verify"], "");
    assert_eq!(o.status.code(), Some(0));
    assert!(stdout(&o).contains("not checked (--no-verify)"));
    // A truncated copy (a crash) is not damaged: exit 0, and it says what recover does.
    let cut = dir.join("cut.mcap");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let o = run("ctr-record", &["info", cut.to_str().unwrap()], "");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("TRUNCATED"));
    // The intact file exits 0 with no damage line.
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs/target1.mcap");
    let o = run("ctr-record", &["info", sample.to_str().unwrap()], "");
    assert_eq!(o.status.code(), Some(0));
    assert!(!stdout(&o).contains("DAMAGED"));
}

#[test]
fn the_replay_and_the_report_go_round_the_damage_unless_strict() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("damaged-replay");
    let (path, offset, held) = damaged_copy(&dir);
    let p = path.to_str().unwrap();
    let out = dir.join("replay");
    let o = run(
        "ctr-replay",
        &[
            "bag",
            p,
            "--controllers",
            "dls",
            "--render",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let warning = format!("skipped the damaged chunk at offset {offset}");
    assert_eq!(err.matches(&warning).count(), 1, "warned once: {err}");
    assert!(err.contains("s into the session"), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let chunks = summary["meta"]["damaged_chunks"].as_array().unwrap();
    assert_eq!(chunks.len(), 1);
    assert_eq!(chunks[0]["offset"], offset);
    let replay = SessionReader::open(&out.join("target1.dls.mcap")).unwrap();
    let meta = replay.metadata("replay").unwrap();
    assert!(
        meta["damaged_chunks"].contains(&format!("damaged chunk at offset {offset}")),
        "{meta:?}"
    );

    // The report on the damaged session and its replay: a note, and the figures.
    let report = dir.join("report");
    let replayed = out.join("target1.dls.mcap");
    let o = run(
        "ctr-analyze",
        &[
            "report",
            p,
            replayed.to_str().unwrap(),
            "--out",
            report.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(md.contains(&warning), "no note in report.md");
    assert!(report.join("reduction.csv").is_file());

    // Strict: both refuse the file, naming the chunk.
    for (program, args) in [
        (
            "ctr-replay",
            vec!["bag", p, "--strict", "--out", out.to_str().unwrap()],
        ),
        (
            "ctr-analyze",
            vec!["report", p, "--strict", "--out", report.to_str().unwrap()],
        ),
    ] {
        let o = run(program, &args, "");
        assert_eq!(o.status.code(), Some(2), "{program}: {}", stdout(&o));
        let err = stderr(&o);
        assert!(
            err.contains("strict") && err.contains(&offset.to_string()),
            "{err}"
        );
    }

    // recover keeps everything but the damaged chunk.
    let fixed = dir.join("fixed.mcap");
    let o = run(
        "ctr-record",
        &["recover", p, fixed.to_str().unwrap(), "--force"],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let ours = SessionReader::open(&fixed).unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs/target1.mcap");
    let intact = SessionReader::open(&sample).unwrap();
    for c in &intact.info().channels {
        let kept = ours.info().channel(&c.topic).map_or(0, |k| k.message_count);
        let lost = held.get(&c.topic).copied().unwrap_or(0);
        assert_eq!(kept + lost, c.message_count, "{}", c.topic);
    }
}
