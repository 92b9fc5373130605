//! Damaged recordings (issue 18): 240 mutated copies of a short simulated session
//! (fixed seeds: bit flips anywhere, bit flips inside one chunk's data, truncations, garbage
//! blocks, record length fields set to 0xFF..) through the reader, `recover`, the bag
//! replay's input and waypoints, in-process; and every eighth copy through the binaries
//! (`ctr-record info` and `recover`, `ctr-replay bag`, `ctr-analyze report`).
//!
//! What must hold: nothing panics; each copy is dealt with within a minute (a hang fails the
//! test); the binaries exit 0, 1 (info: damaged) or 2 (an error that names the problem); and
//! when the damage is confined to one chunk's data, exactly that chunk is reported damaged,
//! with the messages per topic the mcap crate's reader (an independent implementation) finds
//! in the intact file's chunk, and every other message is read as it was written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ctr_formats::{ReadOptions, SessionReader, WriteSettings};
use ctr_rng::Rng;
use ctr_tests::{binary, scratch_dir};

/// Mutated copies (every eighth also through the binaries).
const COPIES: usize = 240;

/// How long one copy may take (in-process or one binary) before it counts as a hang.
const HANG: Duration = Duration::from_secs(60);

/// A short session: 8 calibration points, 1.5 s of navigation and of manipulation, small
/// cameras, chunks of at most a second of log time (about 8 of them).
const SCENARIO: &str = r#"
name = "mutation"
seed = 18
target_mm = [7.0, -9.0, 62.0]
background_s = 0.5
settle_s = 0.2
homing_s = 0.5
[controller]
command_rate_hz = 100
[calibration]
points = 8
dwell_s = 0.2
travel_s = 0.2
[operator]
navigation_s = 1.5
navigation_hold_s = 0.2
manipulation_s = 1.5
lead_in_s = 0.5
stylus_rate_hz = 100
[[cameras]]
name = "cam_yz"
view = "yz"
width = 160
height = 90
fps = 5
[[cameras]]
name = "cam_xz"
view = "xz"
width = 160
height = 90
fps = 5
"#;

/// One chunk of the intact file as the mcap crate reads its summary: where its record is and
/// where its compressed data starts, and its messages per topic.
struct RefChunk {
    start: usize,
    end: usize,
    data_start: usize,
    counts: BTreeMap<String, u64>,
}

fn reference_chunks(bytes: &[u8]) -> Vec<RefChunk> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    summary
        .chunk_indexes
        .iter()
        .map(|idx| {
            // A chunk of channel records alone has no message indexes.
            let counts = if idx.message_index_offsets.is_empty() {
                BTreeMap::new()
            } else {
                summary
                    .read_message_indexes(bytes, idx)
                    .unwrap()
                    .into_iter()
                    .map(|(ch, entries)| (ch.topic.clone(), entries.len() as u64))
                    .collect()
            };
            let start = idx.chunk_start_offset as usize;
            // opcode, length, start and end times, uncompressed size and CRC, the
            // compression's name, the data's length.
            let data_start = start + 1 + 8 + 8 + 8 + 8 + 4 + 4 + idx.compression.len() + 8;
            RefChunk {
                start,
                end: start + idx.chunk_length as usize,
                data_start,
                counts,
            }
        })
        .collect()
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// One bit flipped anywhere.
    Flip,
    /// One bit flipped inside the compressed data of chunk `k`.
    FlipInChunk(usize),
    /// The file cut at some length.
    Truncate,
    /// A block of random bytes written over the file.
    Garbage,
    /// A chunk record's length field set to all ones.
    HugeLength(usize),
}

fn mutate(bytes: &[u8], chunks: &[RefChunk], rng: &mut Rng, i: usize) -> (Vec<u8>, Kind) {
    let mut out = bytes.to_vec();
    let below = |rng: &mut Rng, n: usize| (rng.next_u64() % n.max(1) as u64) as usize;
    let kind = match i % 5 {
        0 => Kind::Flip,
        1 | 2 => Kind::FlipInChunk(below(rng, chunks.len())),
        3 => {
            if i % 2 == 0 {
                Kind::Truncate
            } else {
                Kind::Garbage
            }
        }
        _ => Kind::HugeLength(below(rng, chunks.len())),
    };
    match kind {
        Kind::Flip => {
            let at = below(rng, out.len());
            out[at] ^= 1 << below(rng, 8);
        }
        Kind::FlipInChunk(k) => {
            let c = &chunks[k];
            let at = c.data_start + below(rng, c.end - c.data_start);
            out[at] ^= 1 << below(rng, 8);
        }
        Kind::Truncate => out.truncate(below(rng, out.len())),
        Kind::Garbage => {
            let len = 16 + below(rng, 4096);
            let at = below(rng, out.len());
            for b in out.iter_mut().skip(at).take(len) {
                *b = rng.next_u64() as u8;
            }
        }
        Kind::HugeLength(k) => {
            let at = chunks[k].start + 1;
            out[at..at + 8].copy_from_slice(&[0xFF; 8]);
        }
    }
    (out, kind)
}

/// Per topic: sequence -> (log time, bytes).
type Messages = BTreeMap<String, BTreeMap<u32, (u64, Vec<u8>)>>;

fn messages(reader: &SessionReader) -> Messages {
    let mut out = Messages::new();
    for m in reader.raw_messages(&[]).unwrap() {
        out.entry(m.topic)
            .or_default()
            .insert(m.sequence, (m.log_time_nanos, m.data));
    }
    out
}

/// The in-process checks of one copy; panics (in its thread) on a broken property.
fn check_in_process(
    copy: Vec<u8>,
    kind: Kind,
    dir: &Path,
    chunks: &[RefChunk],
    original: &Messages,
) -> (String, bool) {
    let path = dir.join("copy.mcap");
    std::fs::write(&path, &copy).unwrap();
    let mut seen = String::new();
    let mut one_damaged = false;
    for force_scan in [false, true] {
        let options = ReadOptions {
            force_scan,
            ..ReadOptions::default()
        };
        let Ok(reader) = SessionReader::from_bytes_with("copy.mcap", copy.clone(), options) else {
            seen.push_str("unreadable; ");
            continue;
        };
        let damaged = reader.damaged_chunks().to_vec();
        // Reading goes round the damage: it never fails for a damaged chunk.
        let read = reader.raw_messages(&[]);
        if let (Kind::FlipInChunk(_), true) = (kind, damaged.is_empty()) {
            // A bit the decompressor never looks at: nothing may be lost then.
            assert_eq!(&messages(&reader), original, "{kind:?}: undetected damage");
        } else if let Kind::FlipInChunk(k) = kind {
            let c = &chunks[k];
            assert_eq!(damaged.len(), 1, "{kind:?}: {damaged:?}");
            one_damaged = true;
            assert_eq!(damaged[0].offset, c.start as u64, "{kind:?}");
            assert_eq!(damaged[0].messages, c.counts, "{kind:?}");
            let got = messages(&reader);
            for (topic, orig) in original {
                let kept = got.get(topic).map_or(0, |m| m.len() as u64);
                let lost = c.counts.get(topic).copied().unwrap_or(0);
                assert_eq!(kept + lost, orig.len() as u64, "{kind:?}: {topic}");
                for (seq, m) in got.get(topic).into_iter().flatten() {
                    assert_eq!(Some(m), orig.get(seq), "{kind:?}: {topic} #{seq}");
                }
            }
        }
        if let Ok(msgs) = &read {
            // Every message through the schema-driven decoder, in the first pass (it is most
            // of the time).
            if !force_scan {
                for c in &reader.info().channels {
                    let _ = reader.decoded_dynamic(&c.topic);
                }
            }
            seen.push_str(&format!(
                "{} messages, {} damaged; ",
                msgs.len(),
                damaged.len()
            ));
        }
        let _ = reader.session_metadata();
    }
    if ctr_formats::recover(&path, &dir.join("fixed.mcap"), &WriteSettings::default()).is_ok() {
        let fixed = SessionReader::open(&dir.join("fixed.mcap")).unwrap();
        assert!(
            fixed.damaged_chunks().is_empty(),
            "{kind:?}: recovered still damaged"
        );
        fixed.raw_messages(&[]).unwrap();
    }
    let options = ctr_replay::bag::InputOptions::default();
    if let Ok(session) = ctr_replay::bag::Session::load(&path, &options) {
        // Each damaged chunk is warned about.
        assert!(
            session.warnings.len() >= session.damaged_chunks.len(),
            "{kind:?}"
        );
        let _ = ctr_replay::bag::waypoints(
            &session,
            ctr_replay::bag::DesiredMode::Smoothed { bandwidth_mm: 5.0 },
            None,
        );
    }
    (seen, one_damaged)
}

/// Runs `program args` with a deadline; its exit code (None: it was killed by a signal).
fn run_bounded(program: &str, args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(binary(program))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.code(), err);
        }
        if started.elapsed() > HANG {
            let _ = child.kill();
            panic!("{program} {args:?} took over {HANG:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `one_damaged`: the reader found exactly one damaged chunk (info must then exit 1).
fn check_binaries(path: &Path, dir: &Path, kind: Kind, one_damaged: bool) {
    let p = path.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let fixed = dir.join("fixed-cli.mcap");
    for (program, args) in [
        ("ctr-record", vec!["info", p]),
        (
            "ctr-record",
            vec!["recover", p, fixed.to_str().unwrap(), "--force"],
        ),
        (
            "ctr-replay",
            vec!["bag", p, "--controllers", "dls", "--out", o],
        ),
        ("ctr-analyze", vec!["report", p, "--out", o]),
    ] {
        let (code, err) = run_bounded(program, &args);
        assert!(
            !err.contains("panicked"),
            "{kind:?}: {program} {args:?}: {err}"
        );
        let allowed: &[i32] = if args[0] == "info" {
            &[0, 1, 2]
        } else {
            &[0, 2]
        };
        assert!(
            code.is_some_and(|c| allowed.contains(&c)),
            "{kind:?}: {program} {args:?} exited {code:?}: {err}"
        );
        if code == Some(2) {
            assert!(err.contains("error"), "{kind:?}: {program}: {err}");
        }
        if one_damaged && args[0] == "info" {
            assert_eq!(code, Some(1), "{kind:?}: info on a damaged chunk: {err}");
        }
    }
}

#[test]
fn mutated_sessions_lose_only_their_damaged_chunks_and_never_panic() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("mutation");
    let scenario = dir.join("mutation.toml");
    std::fs::write(&scenario, SCENARIO).unwrap();
    let intact: PathBuf = dir.join("intact.mcap");
    ctr_tests::simulate(&scenario, "1800000000000000000", &intact);
    let bytes = std::fs::read(&intact).unwrap();
    let chunks = reference_chunks(&bytes);
    assert!(chunks.len() >= 6, "{} chunks", chunks.len());
    let original = messages(&SessionReader::open(&intact).unwrap());
    // The intact file: nothing damaged, info exits 0.
    let (code, err) = run_bounded("ctr-record", &["info", intact.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");

    let mut rng = Rng::new(18, 0xDA3A);
    let mut kinds: BTreeMap<String, usize> = BTreeMap::new();
    let (mut t_in, mut t_bin) = (Duration::ZERO, Duration::ZERO);
    // Flips inside a chunk's data that the reader found (the rest changed nothing).
    let mut detected = 0;
    for i in 0..COPIES {
        let t0 = Instant::now();
        let (copy, kind) = mutate(&bytes, &chunks, &mut rng, i);
        *kinds
            .entry(format!("{kind:?}").split('(').next().unwrap().to_owned())
            .or_default() += 1;
        let copy_dir = dir.join(format!("copy{}", i % 4));
        std::fs::create_dir_all(&copy_dir).unwrap();
        let (tx, rx) = mpsc::channel();
        let mut one_damaged = false;
        let (d, c, orig) = (copy_dir.clone(), copy.clone(), &original);
        let chunks = &chunks;
        std::thread::scope(|s| {
            s.spawn(move || {
                let seen = check_in_process(c, kind, &d, chunks, orig);
                let _ = tx.send(seen);
            });
            match rx.recv_timeout(HANG) {
                Ok((_, found)) => one_damaged = found,
                Err(mpsc::RecvTimeoutError::Timeout) => panic!("copy {i} ({kind:?}) hangs"),
                // The checking thread panicked: the scope re-raises its panic.
                Err(mpsc::RecvTimeoutError::Disconnected) => {}
            }
        });
        t_in += t0.elapsed();
        detected += usize::from(one_damaged);
        if i % 8 == 0 {
            let t0 = Instant::now();
            let path = copy_dir.join("copy.mcap");
            std::fs::write(&path, &copy).unwrap();
            check_binaries(&path, &copy_dir, kind, one_damaged);
            t_bin += t0.elapsed();
        }
    }
    println!(
        "{COPIES} copies: {kinds:?}; {detected} one-chunk flips found damaged; in-process \
         {t_in:?}, binaries {t_bin:?}"
    );
    let in_chunk = kinds.get("FlipInChunk").copied().unwrap_or(0);
    assert!(
        detected * 10 >= in_chunk * 9,
        "{detected} of {in_chunk} in-chunk flips found"
    );
}
