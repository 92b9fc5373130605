//! The segmentation's accuracy over many random configurations of tube set 1, on the test
//! frames of `tests/segment.rs` (640x360, JPEG q80, noise and clutter): for each the largest
//! distance from the segmented centerline to the true one, and the configurations above
//! 1.5 px. The property test runs 12 fixed configurations; this measures the rate.
//!
//! `cargo run --release -p ctr-analyze --example segment_sweep -- [COUNT] [SEED]`
//! (default 1000 configurations, seed 1).
#![allow(clippy::unwrap_used, missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;

use common::{background, base_hint, camera, frame, max_distance, robot, truth};
use ctr_analyze::{SegmentSettings, Segmenter};
use ctr_bench::{CameraView, Scene};

/// The goal of the segmentation (px).
const GOAL_PX: f64 = 1.5;

fn main() {
    let mut args = std::env::args().skip(1);
    let count: usize = args
        .next()
        .map_or(1000, |a| a.parse().expect("COUNT: a number"));
    let seed: u64 = args
        .next()
        .map_or(1, |a| a.parse().expect("SEED: a number"));
    // xorshift64*, uniform in [0, 1).
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut uniform = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    let views = [CameraView::Yz, CameraView::Xz];
    let cameras: Vec<_> = views
        .iter()
        .map(|&v| {
            let cam = camera(v, 640, 360, 80, 21);
            let seg = Segmenter::new(background(&cam, 5), SegmentSettings::default()).unwrap();
            (cam, seg)
        })
        .collect();
    let mut errors = Vec::with_capacity(count);
    let mut failed = 0;
    for _ in 0..count {
        // The ranges of the property test: tube 3's exposed length and the two steps, any
        // rotation.
        let l3 = 10.0 + 30.0 * uniform();
        let d2 = 6.0 + 14.0 * uniform();
        let d1 = 6.0 + 14.0 * uniform();
        let a: [f64; 3] = std::array::from_fn(|_| -3.1 + 6.2 * uniform());
        let v = usize::from(uniform() < 0.5);
        let q = [l3 + d2 + d1, l3 + d2, l3, a[0], a[1], a[2]];
        let (cam, seg) = &cameras[v];
        let b = robot(&q);
        let t = truth(cam, &b);
        let s = seg.segment(frame(cam, &Scene::Robot(b), 9).view(), &base_hint(cam));
        if !s.is_ok() {
            failed += 1;
            println!("{:?} {q:?}: {:?}", views[v], s.status);
            continue;
        }
        let d = max_distance(&s.centerline, &t);
        if d > GOAL_PX {
            println!("{:?} {q:?}: {d:.2} px", views[v]);
        }
        errors.push(d);
    }
    errors.sort_by(f64::total_cmp);
    let over = errors.iter().filter(|&&d| d > GOAL_PX).count();
    let pct = |p: f64| errors[((errors.len() - 1) as f64 * p).round() as usize];
    println!(
        "{count} configurations: {over} above {GOAL_PX} px, {failed} not segmented; \
         median {:.2} px, 99th percentile {:.2} px, max {:.2} px",
        pct(0.5),
        pct(0.99),
        errors.last().copied().unwrap_or(f64::NAN)
    );
}
