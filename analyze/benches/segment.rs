//! Segmentation per frame: one 1920x1080 frame (JPEG decoding excluded, then included) and one
//! 640x360 frame, rendered by the simulated bench with noise, clutter and JPEG, against the
//! median background of five frames without the robot. Frames per second = 1 / time.
#![allow(clippy::unwrap_used, missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ctr_analyze::{Background, BaseHint, RgbImage, SegmentSettings, Segmenter};
use ctr_bench::{Backbone, CameraConfig, CameraView, Scene, SimCamera};
use ctr_robot::{Model, TubeSet};
use nalgebra::Vector3;

struct Case {
    jpeg: Vec<u8>,
    frame: RgbImage,
    segmenter: Segmenter,
    base: BaseHint,
}

fn case(width: u32, height: u32) -> Case {
    let cfg = CameraConfig {
        view: CameraView::Yz,
        width,
        height,
        ..CameraConfig::default()
    };
    let cam = SimCamera::from_config(&cfg, 3);
    let model = Model::new(TubeSet::builtin("1").unwrap(), Default::default()).unwrap();
    let q = [60.0, 45.0, 30.0, 0.6, -0.4, 0.2];
    let backbone = Backbone::from_model(&model, &q, None, 1.0).unwrap().0;
    let decode = |jpeg: &[u8]| RgbImage::decode("frame", jpeg).unwrap();
    let empty: Vec<RgbImage> = (0..5)
        .map(|k| decode(&cam.render_jpeg(&Scene::NotInserted, k).unwrap()))
        .collect();
    let views: Vec<_> = empty.iter().map(RgbImage::view).collect();
    let background = Background::median(&views).unwrap();
    let jpeg = cam.render_jpeg(&Scene::Robot(backbone), 9).unwrap();
    let (x, y) = cam.model.project_mm(&Vector3::zeros()).unwrap();
    let (x1, y1) = cam.model.project_mm(&Vector3::new(0.0, 0.0, 1.0)).unwrap();
    Case {
        frame: decode(&jpeg),
        jpeg,
        segmenter: Segmenter::new(background, SegmentSettings::default()).unwrap(),
        base: BaseHint::Pixel {
            x,
            y,
            direction: Some([x1 - x, y1 - y]),
        },
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("segment");
    group.throughput(Throughput::Elements(1));
    let full = case(1920, 1080);
    assert!(
        full.segmenter
            .segment(full.frame.view(), &full.base)
            .is_ok()
    );
    group.bench_function("1920x1080/decoded", |b| {
        b.iter(|| full.segmenter.segment(full.frame.view(), &full.base))
    });
    // The same without registering the background (what it costs).
    let unregistered = Segmenter::new(
        full.segmenter.background().unwrap().clone(),
        SegmentSettings {
            register_max_shift_px: 0,
            register_gain: false,
            ..SegmentSettings::default()
        },
    )
    .unwrap();
    group.bench_function("1920x1080/decoded_without_registration", |b| {
        b.iter(|| unregistered.segment(full.frame.view(), &full.base))
    });
    // A frame from a camera that moved by (2, -3) px and brightened by 15 %: the background is
    // registered and rebuilt.
    let moved: Vec<u8> = {
        let f = &full.frame;
        let (w, h) = (f.width as i64, f.height as i64);
        let mut out = vec![0u8; f.data.len()];
        for y in 0..h {
            for x in 0..w {
                let (sx, sy) = ((x - 2).clamp(0, w - 1), (y + 3).clamp(0, h - 1));
                for c in 0..3 {
                    let v = f64::from(f.data[(3 * (sy * w + sx)) as usize + c]) * 1.15;
                    out[(3 * (y * w + x)) as usize + c] = v.min(255.0) as u8;
                }
            }
        }
        out
    };
    let moved = RgbImage {
        width: full.frame.width,
        height: full.frame.height,
        data: moved,
    };
    // Registered by one shift and one gain (the same over the whole image).
    let r = full
        .segmenter
        .segment(moved.view(), &full.base)
        .registration;
    assert_eq!(
        (r.shift_px, r.regional_gain.is_none()),
        ([2, -3], true),
        "{r:?}"
    );
    group.bench_function("1920x1080/decoded_moved_camera", |b| {
        b.iter(|| full.segmenter.segment(moved.view(), &full.base))
    });
    group.bench_function("1920x1080/with_jpeg_decode", |b| {
        b.iter(|| {
            let frame = RgbImage::decode("frame", &full.jpeg).unwrap();
            full.segmenter.segment(frame.view(), &full.base)
        })
    });
    let small = case(640, 360);
    assert!(
        small
            .segmenter
            .segment(small.frame.view(), &small.base)
            .is_ok()
    );
    group.bench_function("640x360/decoded", |b| {
        b.iter(|| small.segmenter.segment(small.frame.view(), &small.base))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
