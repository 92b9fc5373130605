//! The live loop's timing: `LiveController` steps on the schedule `ControlSource` keeps (sleep
//! to each period's start, whole missed periods skipped), fed a stylus moving towards target 1
//! of the bundled sessions and back at the operator's speed, for SECONDS per case. Printed per
//! controller and rate: each step's computation time and its lateness against the schedule
//! (median, p99, max), and the steps held because the computation overran the period.
//!
//! ```text
//! cargo run --release -p ctr-record --example control_timing -- 10
//! ```
#![allow(clippy::unwrap_used, clippy::expect_used)] // A measurement script: fail loudly.

use std::time::{Duration, Instant};

use ctr_record::control::{LiveController, LiveSettings, TeleopSettings};
use ctr_robot::{ControllerKind, TubeSet};
use nalgebra::Vector3;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map_or(10.0, |s| s.parse().expect("SECONDS"));
    let tubes = TubeSet::builtin("1").unwrap();
    println!(
        "| controller | rate | steps | compute p50 / p99 / max (ms) | lateness p50 / p99 / max \
         (ms) | overrun holds | skipped |"
    );
    println!("|---|---|---|---|---|---|---|");
    for rate_hz in [100.0, 1000.0] {
        for kind in [ControllerKind::QpShape, ControllerKind::Dls] {
            let mut s = LiveSettings::new(kind, "1", 3);
            s.rate_hz = rate_hz;
            s.teleop = TeleopSettings::default();
            s.max_speed = Some(vec![200.0, 200.0, 200.0, 100.0, 100.0, 100.0]);
            let mut c = LiveController::new(&tubes, &[45.0, 35.0, 25.0, 0.0, 0.0, 0.0], s).unwrap();
            let period = Duration::from_secs_f64(1.0 / rate_hz);
            let start = Instant::now();
            let (mut compute, mut late) = (Vec::new(), Vec::new());
            let (mut k, mut skipped) = (0u64, 0u64);
            while start.elapsed().as_secs_f64() < seconds {
                let due = start + period.mul_f64(k as f64);
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
                let lateness = Instant::now().saturating_duration_since(due);
                let missed = (lateness.as_nanos() / period.as_nanos()) as u64;
                skipped += missed;
                k += 1 + missed;
                // 7.5, -5, 8 mm of stylus out over 4 s and back over 4 s.
                let t = start.elapsed().as_secs_f64();
                let phase = (t % 8.0) / 4.0;
                let f = if phase < 1.0 { phase } else { 2.0 - phase };
                let stylus = Vector3::new(7.5, -5.0, 8.0) * f;
                let now_ns = (t * 1e9) as u64;
                let step = c.step(now_ns, Some((now_ns, stylus)), false);
                compute.push(step.compute.as_secs_f64() * 1e3);
                late.push(lateness.as_secs_f64() * 1e3);
            }
            compute.sort_by(f64::total_cmp);
            late.sort_by(f64::total_cmp);
            let overruns = c.holds().get("overrun").copied().unwrap_or(0);
            println!(
                "| {} | {rate_hz} Hz | {} | {:.3} / {:.3} / {:.3} | {:.3} / {:.3} / {:.3} | {overruns} \
                 | {skipped} |",
                kind.key(),
                compute.len(),
                percentile(&compute, 0.5),
                percentile(&compute, 0.99),
                compute[compute.len() - 1],
                percentile(&late, 0.5),
                percentile(&late, 0.99),
                late[late.len() - 1],
            );
        }
    }
}
