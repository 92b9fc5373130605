//! Rendering one camera frame and encoding it as JPEG, at 1920x1080 and 640x360, with the
//! robot at a bent configuration of tube set 1 (`render/jpeg_1920x1080`,
//! `render/jpeg_640x360`; `render/rgb_*` without the encoder).
#![allow(clippy::unwrap_used, missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ctr_bench::{Backbone, CameraConfig, Scene, SimCamera};
use ctr_robot::{Model, TubeSet};

fn render(c: &mut Criterion) {
    let model = Model::new(TubeSet::builtin("1").unwrap(), Default::default()).unwrap();
    let q = [75.0, 55.0, 30.0, 0.8, -0.5, 0.3];
    let scene = Scene::Robot(Backbone::from_model(&model, &q, None, 1.0).unwrap().0);
    let mut group = c.benchmark_group("render");
    for (w, h) in [(1920, 1080), (640, 360)] {
        let config = CameraConfig {
            width: w,
            height: h,
            ..CameraConfig::default()
        };
        let camera = SimCamera::from_config(&config, 1);
        let mut frame = 0u64;
        group.bench_function(format!("jpeg_{w}x{h}"), |b| {
            b.iter(|| {
                frame += 1;
                black_box(camera.render_jpeg(black_box(&scene), frame).unwrap())
            })
        });
        group.bench_function(format!("rgb_{w}x{h}"), |b| {
            b.iter(|| {
                frame += 1;
                black_box(camera.render_rgb_noisy(black_box(&scene), frame))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
