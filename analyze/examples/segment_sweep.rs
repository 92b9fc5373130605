//! The segmentation's accuracy over many random configurations of tube set 1, on the test
//! frames of `tests/segment.rs` (640x360, JPEG q80, noise and clutter): for each the largest
//! distance from the segmented centerline to the true one, and the configurations above
//! 1.5 px. The property test runs 12 fixed configurations; this measures the rate.
//!
//! `cargo run --release -p ctr-analyze --example segment_sweep -- [COUNT] [SEED]`
//! (default 1000 configurations, seed 1).
//!
//! With `--mode NAME|all` first, it measures instead the hard cases of `tests/common/hard.rs`
//! (the ways real photographs defeated the segmenter, issue 13), `COUNT` per mode (default
//! 100): per mode the rate of frames traced whole (status `ok`, every point within 2 px of the
//! true centerline and the tip within 5 px of the true end), the frames with status `ok` whose
//! trace is wrong, and those not segmented. With `SEGMENT_SWEEP_SAVE=DIR` in the environment
//! the first five frames of each mode, and the first five after those not traced whole, are
//! written there with their overlays (`<mode>-<k>.png`, `<mode>-<k>-overlay.png`); with
//! `SEGMENT_SWEEP_VERBOSE=1`, each frame's errors and bridged spans are printed. Without
//! `--mode`, `SEGMENT_SWEEP_SAVE=DIR` saves the configurations above 1.5 px
//! (`bench-<k>.png`, `bench-<k>-overlay.png`).
#![allow(clippy::unwrap_used, missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "../tests/common/hard.rs"]
mod hard;

use common::{background, base_hint, camera, frame, max_distance, random_q, robot, truth};
use ctr_analyze::segment::overlay;
use ctr_analyze::{SegmentSettings, SegmentStatus, Segmenter};
use ctr_bench::{CameraView, Scene};
use hard::{Hard, hard_case};

/// The hard-case sweep of `modes`, `count` random configurations each.
fn hard_sweep(modes: &[Hard], count: usize, seed: u64, uniform: &mut dyn FnMut() -> f64) {
    let views = [CameraView::Yz, CameraView::Xz];
    let cameras: Vec<_> = views.iter().map(|&v| camera(v, 640, 360, 80, 21)).collect();
    let verbose = std::env::var_os("SEGMENT_SWEEP_VERBOSE").is_some();
    let save = std::env::var_os("SEGMENT_SWEEP_SAVE").map(std::path::PathBuf::from);
    println!(
        "| mode | traced whole | ok but wrong | not ok (low confidence: right) | median line error [px] | median tip error [px] |"
    );
    println!("|---|---:|---:|---:|---:|---:|");
    for &mode in modes {
        let (mut whole, mut wrong, mut failed, mut low, mut low_right) = (0, 0, 0, 0, 0);
        let mut saved_wrong = 0;
        let mut line_errors = Vec::new();
        let mut tip_errors = Vec::new();
        for k in 0..count {
            let q = random_q(&mut *uniform);
            let v = usize::from(uniform() < 0.5);
            let mut case = hard_case(mode, &cameras[v], &q, seed * 1_000_003 + k as u64);
            let seg = match case.background.take() {
                Some(bg) => Segmenter::new(bg, SegmentSettings::default()),
                None => Segmenter::without_background(SegmentSettings::default()),
            }
            .unwrap();
            let s = seg.segment(case.frame.view(), &case.hint);
            let keep =
                k < SAVED_PER_MODE || (!case.traced_whole(&s) && saved_wrong < SAVED_PER_MODE);
            if let Some(dir) = save.as_ref().filter(|_| keep) {
                saved_wrong += usize::from(k >= SAVED_PER_MODE);
                std::fs::create_dir_all(dir).unwrap();
                let name = |what: &str| dir.join(format!("{}-{k}{what}.png", mode.name()));
                case.frame.save_png(&name("")).unwrap();
                overlay(case.frame.view(), &s)
                    .save_png(&name("-overlay"))
                    .unwrap();
            }
            let (line, tip) = case.errors(&s);
            if s.status == SegmentStatus::LowConfidence {
                low += 1;
                // Whether the trace would have been right.
                if line <= hard::TRACED_LINE_PX
                    && tip <= hard::TRACED_TIP_PX
                    && case.misbridged(&s) == 0
                {
                    low_right += 1;
                }
            }
            if verbose {
                // The tip's offset along the true end tangent (+: past the end).
                let n = case.truth.len();
                let (e, b) = (case.truth[n - 1], case.truth[n.saturating_sub(6)]);
                let l = (e[0] - b[0]).hypot(e[1] - b[1]).max(1e-9);
                let along = s.tip.map_or(f64::NAN, |t| {
                    ((t[0] - e[0]) * (e[0] - b[0]) + (t[1] - e[1]) * (e[1] - b[1])) / l
                });
                println!(
                    "  {} #{k} ({:?}) {} {:?}: line {line:.1} px, tip {tip:.1} px ({along:+.1} along), {} points, confidence {:.2}, bridged {:?} \
                     ({} misbridged), base {:?} at {:?} (enters at {:?})",
                    mode.name(),
                    views[v],
                    s.status.key(),
                    case.hint,
                    s.centerline.len(),
                    s.confidence,
                    s.bridged,
                    case.misbridged(&s),
                    s.base_choice,
                    s.base_border,
                    case.entry
                );
            }
            if !s.is_ok() {
                failed += 1;
                continue;
            }
            line_errors.push(line);
            tip_errors.push(tip);
            if case.traced_whole(&s) {
                whole += 1;
            } else {
                wrong += 1;
            }
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2)
                .map_or("–".to_owned(), |m| format!("{m:.1}"))
        };
        println!(
            "| {} | {whole} / {count} | {wrong} | {failed} ({low}: {low_right}) | {} | {} |",
            mode.name(),
            median(&mut line_errors),
            median(&mut tip_errors)
        );
    }
}

/// Frames (with their overlays) saved per mode with `SEGMENT_SWEEP_SAVE`.
const SAVED_PER_MODE: usize = 5;

/// The goal of the segmentation (px).
const GOAL_PX: f64 = 1.5;

fn main() {
    let mut args = std::env::args().skip(1).peekable();
    let modes: Option<Vec<Hard>> = if args.peek().map(String::as_str) == Some("--mode") {
        args.next();
        let name = args.next().expect("--mode NAME|all");
        Some(if name == "all" {
            Hard::ALL.to_vec()
        } else {
            vec![Hard::from_name(&name).expect("--mode: a mode of tests/common/hard.rs or all")]
        })
    } else {
        None
    };
    let count: usize = args
        .next()
        .map_or(if modes.is_some() { 100 } else { 1000 }, |a| {
            a.parse().expect("COUNT: a number")
        });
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
    if let Some(modes) = modes {
        hard_sweep(&modes, count, seed, &mut uniform);
        return;
    }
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
    let save = std::env::var_os("SEGMENT_SWEEP_SAVE").map(std::path::PathBuf::from);
    for k in 0..count {
        // The ranges of the property test.
        let q = random_q(&mut uniform);
        let v = usize::from(uniform() < 0.5);
        let (cam, seg) = &cameras[v];
        let b = robot(&q);
        let t = truth(cam, &b);
        let image = frame(cam, &Scene::Robot(b), 9);
        let s = seg.segment(image.view(), &base_hint(cam));
        let above = !s.is_ok() || max_distance(&s.centerline, &t) > GOAL_PX;
        if let Some(dir) = save.as_ref().filter(|_| above) {
            std::fs::create_dir_all(dir).unwrap();
            let name = |what: &str| dir.join(format!("bench-{k}{what}.png"));
            image.save_png(&name("")).unwrap();
            overlay(image.view(), &s)
                .save_png(&name("-overlay"))
                .unwrap();
        }
        if !s.is_ok() {
            failed += 1;
            println!("#{k} {:?} {q:?}: {:?}", views[v], s.status);
            continue;
        }
        let d = max_distance(&s.centerline, &t);
        if d > GOAL_PX {
            println!("#{k} {:?} {q:?}: {d:.2} px", views[v]);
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
