//! Throughput of the recording pipeline: one second of the full session load (two
//! 1080p30 JPEG streams, 1 kHz stylus, 1 kHz joint commands, 40 Hz EM) through queues, the
//! writer thread and an MCAP file in the page cache. Below 1 s per iteration means the
//! pipeline keeps up in real time; the CPU time per session second is printed at the end.
#![allow(clippy::unwrap_used, missing_docs)]

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ctr_formats::{ChunkCompression, WriteSettings};
use ctr_record::synthetic::SyntheticSource;
use ctr_record::{Clock, PipelineSettings, Recorder, StopSignal};

/// A 1080p JPEG of a textured scene at quality 85 is about 250 kB.
const JPEG_BYTES: usize = 250_000;

fn record_once(dir: &std::path::Path, compression: ChunkCompression) {
    let path = dir.join("bench.mcap");
    let _ = std::fs::remove_file(&path);
    let settings = PipelineSettings {
        write: WriteSettings {
            compression,
            ..WriteSettings::default()
        },
        ..PipelineSettings::default()
    };
    let mut rec = Recorder::create(&path, settings, Clock::simulated()).unwrap();
    let load = SyntheticSource::session_load(Duration::from_secs(1), JPEG_BYTES, false).unwrap();
    rec.add_source(Box::new(load)).unwrap();
    let report = rec.run(&StopSignal::new(), |_| {}).unwrap();
    assert_eq!(
        report
            .snapshot
            .channels
            .iter()
            .map(|c| c.dropped)
            .sum::<u64>(),
        0
    );
}

/// User + system CPU seconds of this process so far (from /proc; None elsewhere).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn pipeline(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let bytes = SyntheticSource::session_load(Duration::from_secs(1), JPEG_BYTES, false)
        .unwrap()
        .bytes_per_second();
    let mut g = c.benchmark_group("pipeline");
    g.throughput(Throughput::Bytes(bytes as u64));
    g.sample_size(10);
    for (name, comp) in [
        ("zstd", ChunkCompression::Zstd),
        ("lz4", ChunkCompression::Lz4),
    ] {
        g.bench_function(format!("session_second_1080p/{name}"), |b| {
            b.iter(|| record_once(dir.path(), comp))
        });
    }
    g.finish();
    for (name, comp) in [
        ("zstd", ChunkCompression::Zstd),
        ("lz4", ChunkCompression::Lz4),
    ] {
        if let Some(before) = cpu_seconds() {
            let n = 5;
            for _ in 0..n {
                record_once(dir.path(), comp);
            }
            if let Some(after) = cpu_seconds() {
                println!(
                    "pipeline/{name}: {:.3} CPU s per session second ({:.1} MB/s of payload)",
                    (after - before) / n as f64,
                    bytes / 1e6
                );
            }
        }
    }
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
