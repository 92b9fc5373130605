//! Criterion benchmarks of one controller step along a curved path from q_init (walked out and
//! back so the state stays typical): `control/set{1,2}/qp_shape_step` (model, Jacobians, QP,
//! full-model check) and `control/set{1,2}/dls_waypoint` (Newton iterations to 0.1 mm).
//! The step's evaluation metric (backbone every 1 mm) is included, as in the study.
//!
//! Run: `cargo bench -p ctr-robot --bench control`.

#![allow(clippy::unwrap_used)] // Benchmarks fail loudly on purpose.

use criterion::{Criterion, criterion_group, criterion_main};
use ctr_robot::{
    ControllerKind, ControllerSettings, JointLimits, KinematicsSettings, Model, ShapeControl,
    TubeSet,
};
use nalgebra::Vector3;
use std::hint::black_box;

const Q_INIT: [f64; 6] = [15.0, 10.0, 5.0, 0.0, 0.0, 0.0];

fn path(model: &Model) -> Vec<Vector3<f64>> {
    let p0 = model.shape(&Q_INIT, None, &[]).unwrap().tip_mm;
    let (mid, end) = (
        Vector3::new(-8.0, 10.0, 60.0),
        Vector3::new(15.0, 12.0, 110.0),
    );
    let mut pts = vec![];
    let mut last = p0;
    let mut t: f64 = 0.0;
    while t < 1.0 {
        t = (t + 2e-4).min(1.0);
        let p = p0 * (1.0 - t).powi(2) + mid * (2.0 * (1.0 - t) * t) + end * (t * t);
        if (p - last).norm() >= 0.9 {
            pts.push(p);
            last = p;
        }
    }
    let back: Vec<_> = pts.iter().rev().copied().collect();
    pts.extend(back);
    pts
}

fn bench(c: &mut Criterion) {
    for set in ["1", "2"] {
        let ts = TubeSet::builtin(set).unwrap();
        let limits = JointLimits::new(&ts);
        let model = Model::new(ts, KinematicsSettings::default()).unwrap();
        let waypoints = path(&model);
        let mut group = c.benchmark_group(format!("control/set{set}"));
        for (name, kind) in [
            ("qp_shape_step", ControllerKind::QpShape),
            ("dls_waypoint", ControllerKind::Dls),
        ] {
            let mut ctl = ShapeControl::new(
                &model,
                limits.clone(),
                kind,
                ControllerSettings::paper(set, 3),
                &Q_INIT,
            )
            .unwrap();
            let mut k = 0;
            group.bench_function(name, |b| {
                b.iter(|| {
                    k = (k + 1) % waypoints.len();
                    black_box(ctl.step(black_box(waypoints[k])).unwrap().tip_error_mm)
                })
            });
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
