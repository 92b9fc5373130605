//! Write throughput of `SessionWriter` to a file in a temporary directory (page cache): one
//! session second (two cameras of ~250 KB JPEG-like incompressible frames at 30 fps, 1000
//! OmniState, 1000 JointState, 40 EM poses and samples), zstd and lz4 chunks; and the check
//! `ctr-record info` makes of such a file (open, then every chunk decompressed and its CRC
//! checked: `SessionReader::damaged_chunks`), per byte of file.
#![allow(clippy::unwrap_used, missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ctr_formats::msgs::*;
use ctr_formats::{ChunkCompression, SessionReader, SessionWriter, WriteSettings, cdr, topics};

/// xorshift64*: incompressible bytes without a dependency.
fn random_bytes(seed: u64, n: usize) -> Vec<u8> {
    let mut s = seed | 1;
    (0..n)
        .map(|_| {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            (s.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 56) as u8
        })
        .collect()
}

struct Second {
    images: Vec<(&'static str, CompressedImage)>,
    omni: Vec<OmniState>,
    joints: Vec<JointState>,
    em_pose: Vec<PoseStamped>,
    em_sample: Vec<EmSample>,
}

fn one_second() -> Second {
    let mut images = Vec::new();
    for frame in 0..30u64 {
        for (i, cam) in ["/cam_yz/image/compressed", "/cam_xz/image/compressed"]
            .into_iter()
            .enumerate()
        {
            let t = frame * 33_333_333;
            images.push((
                cam,
                CompressedImage {
                    header: Header::new(t, "cam_optical"),
                    format: "jpeg".into(),
                    data: random_bytes(frame * 2 + i as u64 + 1, 250_000),
                },
            ));
        }
    }
    let omni = (0..1000u64)
        .map(|k| OmniState {
            header: Header::new(k * 1_000_000, "stylus"),
            pose: Pose {
                position: Point {
                    x: k as f64 * 1e-6,
                    y: 0.0,
                    z: 0.1,
                },
                ..Default::default()
            },
            ..Default::default()
        })
        .collect();
    let joints = (0..1000u64)
        .map(|k| JointState {
            header: Header::new(k * 1_000_000, ""),
            name: topics::JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: vec![k as f64 * 1e-6; 6],
            velocity: vec![0.0; 6],
            effort: vec![],
        })
        .collect();
    let em_pose = (0..40u64)
        .map(|k| PoseStamped {
            header: Header::new(k * 25_000_000, "robot"),
            pose: Pose::default(),
        })
        .collect();
    let em_sample = (0..40u64)
        .map(|k| EmSample {
            header: Header::new(k * 25_000_000, "em"),
            sensor: "tip".into(),
            rms_error: 1e-4,
            ..Default::default()
        })
        .collect();
    Second {
        images,
        omni,
        joints,
        em_pose,
        em_sample,
    }
}

fn bytes_of(s: &Second) -> u64 {
    let img: usize = s
        .images
        .iter()
        .map(|(_, m)| cdr::encode(m).unwrap().len())
        .sum();
    let omni: usize = s.omni.iter().map(|m| cdr::encode(m).unwrap().len()).sum();
    let joints: usize = s.joints.iter().map(|m| cdr::encode(m).unwrap().len()).sum();
    let em: usize = s
        .em_pose
        .iter()
        .map(|m| cdr::encode(m).unwrap().len())
        .sum::<usize>()
        + s.em_sample
            .iter()
            .map(|m| cdr::encode(m).unwrap().len())
            .sum::<usize>();
    (img + omni + joints + em) as u64
}

fn write_second(path: &std::path::Path, settings: &WriteSettings, s: &Second) {
    let mut w = SessionWriter::create(path, settings).unwrap();
    let yz = w
        .add_channel::<CompressedImage>("/cam_yz/image/compressed")
        .unwrap();
    let xz = w
        .add_channel::<CompressedImage>("/cam_xz/image/compressed")
        .unwrap();
    let omni = w.add_channel::<OmniState>(topics::PHANTOM_STATE).unwrap();
    let joints = w.add_channel::<JointState>(topics::JOINT_COMMAND).unwrap();
    let pose = w.add_channel::<PoseStamped>(topics::EM_TIP_POSE).unwrap();
    let sample = w.add_channel::<EmSample>(topics::EM_TIP_SAMPLE).unwrap();
    // Interleave as a recorder would: 1 ms ticks, images every 33 ms, EM every 25 ms.
    let mut img = s.images.iter();
    for k in 0..1000usize {
        let t = k as u64 * 1_000_000;
        w.write(omni, t, t, &s.omni[k]).unwrap();
        w.write(joints, t, t, &s.joints[k]).unwrap();
        if k % 25 == 0 {
            w.write(pose, t, t, &s.em_pose[k / 25]).unwrap();
            w.write(sample, t, t, &s.em_sample[k / 25]).unwrap();
        }
        if k % 33 == 0 && k / 33 < 30 {
            for _ in 0..2 {
                if let Some((topic, m)) = img.next() {
                    w.write(if topic.contains("yz") { yz } else { xz }, t, t, m)
                        .unwrap();
                }
            }
        }
    }
    w.finish().unwrap();
}

fn bench(c: &mut Criterion) {
    let second = one_second();
    let bytes = bytes_of(&second);
    let dir = tempfile::tempdir().unwrap();
    let mut group = c.benchmark_group("session_second");
    group.throughput(Throughput::Bytes(bytes));
    group.sample_size(10);
    for compression in [
        ChunkCompression::Zstd,
        ChunkCompression::Lz4,
        ChunkCompression::None,
    ] {
        let settings = WriteSettings {
            compression,
            ..Default::default()
        };
        let path = dir.path().join(format!("{compression}.mcap"));
        group.bench_function(compression.name(), |b| {
            b.iter(|| write_second(&path, &settings, &second))
        });
    }
    group.finish();

    let mut group = c.benchmark_group("verify_chunks");
    group.sample_size(10);
    for compression in [ChunkCompression::Zstd, ChunkCompression::Lz4] {
        let path = dir.path().join(format!("verify-{compression}.mcap"));
        let settings = WriteSettings {
            compression,
            ..Default::default()
        };
        write_second(&path, &settings, &second);
        group.throughput(Throughput::Bytes(std::fs::metadata(&path).unwrap().len()));
        group.bench_function(compression.name(), |b| {
            b.iter(|| {
                let reader = SessionReader::open(&path).unwrap();
                assert!(reader.damaged_chunks().is_empty());
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
