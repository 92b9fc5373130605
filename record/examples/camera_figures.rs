//! The figure of the camera recording path, end to end: `ctr-record session` (the release
//! binary, as a child process) records two MJPEG cameras served over HTTP on loopback by this
//! example (1920x1080 JPEG frames at 30 fps each, made here once, served in a loop as
//! mjpg-streamer serves them) for SECONDS. Printed: per camera the frames and MB per second,
//! drops and bad parts, and the recorder's CPU time per session second (from
//! `/proc/<pid>/stat`, user + system, all threads, by thread).
//!
//! ```text
//! cargo build --release -p ctr-record
//! cargo run --release -p ctr-record --example camera_figures -- 20 [zstd|lz4|none]
//! ```
//!
//! The chunk compression is the session's default, zstd, unless given.
#![allow(clippy::unwrap_used, clippy::expect_used)] // A measurement script: fail loudly.

#[path = "common/proc_cpu.rs"]
mod proc_cpu;

use std::io::{Read, Write};
use std::net::TcpListener;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use ctr_bench::render::RgbFrame;
use ctr_formats::SessionReader;

/// `n` distinct 1920x1080 frames: smooth shading with a moving bar and some texture, about the
/// size a lab camera's JPEG of a phantom has.
fn frames(n: usize) -> Vec<Vec<u8>> {
    let (w, h) = (1920u32, 1080u32);
    (0..n)
        .map(|k| {
            let mut data = Vec::with_capacity((w * h * 3) as usize);
            let mut seed = 0x9E37_79B9_u32.wrapping_mul(k as u32 + 1);
            for y in 0..h {
                for x in 0..w {
                    seed ^= seed << 13;
                    seed ^= seed >> 17;
                    seed ^= seed << 5;
                    let noise = (seed % 12) as u8;
                    let bar = if (x + 40 * k as u32) % 400 < 30 {
                        90
                    } else {
                        0
                    };
                    let base = ((x / 8 + y / 6) % 160) as u8;
                    data.extend([
                        base.saturating_add(noise).saturating_add(bar),
                        (base / 2).saturating_add(noise),
                        120u8.saturating_sub(base / 3).saturating_add(noise / 2),
                    ]);
                }
            }
            RgbFrame {
                width: w,
                height: h,
                data,
            }
            .to_jpeg(85, "figure")
            .unwrap()
        })
        .collect()
}

/// Serves `frames` at 30 fps to every client until `stop`; the stream's URL.
fn serve(frames: Arc<Vec<Vec<u8>>>, stop: Arc<AtomicBool>) -> String {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/?action=stream", listener.local_addr().unwrap());
    std::thread::spawn(move || {
        for conn in listener.incoming() {
            let Ok(mut s) = conn else { return };
            let (frames, stop) = (Arc::clone(&frames), Arc::clone(&stop));
            std::thread::spawn(move || {
                let mut req = [0u8; 1024];
                let _ = s.read(&mut req);
                let head = "HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace;\
                            boundary=boundarydonotcross\r\n\r\n";
                if s.write_all(head.as_bytes()).is_err() {
                    return;
                }
                let start = Instant::now();
                for (k, f) in frames.iter().cycle().enumerate() {
                    if stop.load(Ordering::SeqCst) {
                        return;
                    }
                    let due = start + Duration::from_secs_f64(k as f64 / 30.0);
                    if let Some(d) = due.checked_duration_since(Instant::now()) {
                        std::thread::sleep(d);
                    }
                    let t = std::time::SystemTime::now()
                        .duration_since(std::time::UNIX_EPOCH)
                        .unwrap()
                        .as_secs_f64();
                    let part = format!(
                        "--boundarydonotcross\r\nContent-Type: image/jpeg\r\nContent-Length: \
                         {}\r\nX-Timestamp: {t:.6}\r\n\r\n",
                        f.len()
                    );
                    if s.write_all(part.as_bytes()).is_err()
                        || s.write_all(f).is_err()
                        || s.write_all(b"\r\n").is_err()
                    {
                        return;
                    }
                }
            });
        }
    });
    url
}

fn main() {
    let seconds: u32 = std::env::args()
        .nth(1)
        .map_or(20, |s| s.parse().expect("SECONDS"));
    let compression = std::env::args().nth(2).unwrap_or_else(|| "zstd".into());
    let exe = std::env::current_exe().unwrap();
    let recorder = exe.parent().unwrap().parent().unwrap().join("ctr-record");
    assert!(
        recorder.exists(),
        "build it first: cargo build --release -p ctr-record"
    );
    let frames = Arc::new(frames(30));
    let mean_kb = frames.iter().map(Vec::len).sum::<usize>() as f64 / frames.len() as f64 / 1e3;
    println!("frames: 30 distinct 1920x1080 JPEGs, {mean_kb:.0} kB each on average");
    let stop = Arc::new(AtomicBool::new(false));
    let urls = [
        serve(Arc::clone(&frames), Arc::clone(&stop)),
        serve(Arc::clone(&frames), Arc::clone(&stop)),
    ];
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("LAB.toml");
    std::fs::write(
        &config,
        format!(
            "[session]\noperator = \"figures\"\nphantom = \"none\"\ntarget = \"none\"\n\n\
             [[source]]\nkind = \"camera\"\nname = \"cam_yz\"\nurl = \"{}\"\n\n\
             [[source]]\nkind = \"camera\"\nname = \"cam_xz\"\nurl = \"{}\"\n",
            urls[0], urls[1]
        ),
    )
    .unwrap();
    let out = dir.path().join("cameras.mcap");
    let mut child = Command::new(&recorder)
        .args(["session", "--config", config.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--duration", &seconds.to_string(), "-q", "--no-keys"])
        .args(["--compression", &compression])
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let (cpu_s, threads) = proc_cpu::cpu_until_exit(&mut child);
    stop.store(true, Ordering::SeqCst);
    println!(
        "recorder: {cpu_s:.2} s CPU over a {seconds} s session: {:.1} % of one core",
        100.0 * cpu_s / f64::from(seconds)
    );
    let per_thread: Vec<String> = threads
        .iter()
        .map(|(n, t)| format!("{n} {t:.2} s"))
        .collect();
    println!("by thread: {}", per_thread.join(", "));
    let reader = SessionReader::open(&out).unwrap();
    let stats = reader.recording_stats().unwrap().unwrap();
    println!("faults: {:?}", stats.faults);
    for cam in ["cam_yz", "cam_xz"] {
        let topic = format!("/{cam}/image/compressed");
        let raw = reader.raw_messages(&[topic.as_str()]).unwrap();
        let span_s = match (raw.first(), raw.last()) {
            (Some(a), Some(b)) => (b.log_time_nanos - a.log_time_nanos) as f64 * 1e-9,
            _ => f64::NAN,
        };
        let bytes: usize = raw.iter().map(|m| m.data.len()).sum();
        let dropped = stats.per_topic.get(&topic).map_or(0, |c| c.dropped);
        println!(
            "{topic}: {} frames, {:.1} fps, {:.1} MB/s, dropped {dropped}",
            raw.len(),
            (raw.len().saturating_sub(1)) as f64 / span_s,
            bytes as f64 / span_s / 1e6
        );
    }
}
