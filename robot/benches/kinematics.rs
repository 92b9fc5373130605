//! Criterion benchmarks of the kinematics, per tube set over 16 configurations drawn uniformly
//! in the joint limits (seeded) and kept only where the curved parts of the tubes overlap, so
//! that the torsion couples them (the uncoupled rest solve in zero Newton iterations and would
//! flatter the figures): warm-started solve (guess from a configuration 0.5 mm / 0.05 rad
//! away), cold solve (from zero), tip + 3x6 Jacobian (warm), and tip plus the three fixed-
//! arclength tube-end Jacobians the QP controller needs (warm).
//!
//! Run: `cargo bench -p ctr-robot --bench kinematics`.

#![allow(clippy::unwrap_used)] // Benchmarks fail loudly on purpose.

use criterion::{Criterion, criterion_group, criterion_main};
use ctr_robot::{KinematicsSettings, Model, TubeSet};
use std::hint::black_box;

/// A small deterministic generator of fractions in [0, 1).
fn fractions(seed: u64, count: usize) -> Vec<f64> {
    let mut x = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..count)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

/// 16 coupled configurations inside the limits (1 mm gap) and, for each, the torsion guess
/// solved at a configuration 0.5 mm / 0.05 rad away.
fn configurations(model: &Model) -> Vec<(Vec<f64>, Vec<f64>)> {
    let ts = model.tube_set();
    (0..)
        .map(|k| {
            let f = fractions(k, 6);
            let mut l = [0.0; 3];
            for i in (0..3).rev() {
                let lo = if i < 2 { l[i + 1] + 1.0 } else { 0.0 };
                // Stay 0.5 mm inside the limits so the neighbour is inside too.
                l[i] = lo + 0.5 + f[i] * (ts.tubes[i].length_mm() - lo - 1.0);
            }
            let q: Vec<f64> = l
                .iter()
                .copied()
                .chain((3..6).map(|i| (2.0 * f[i] - 1.0) * 3.0))
                .collect();
            let near: Vec<f64> = q
                .iter()
                .enumerate()
                .map(|(i, x)| x - if i < 3 { 0.5 } else { 0.05 })
                .collect();
            let guess = model
                .solve_torsion(&near, None)
                .unwrap()
                .torsion_base_rad_per_mm;
            (q, guess)
        })
        .filter(|(q, _)| model.solve_torsion(q, None).unwrap().iterations >= 2)
        .take(16)
        .collect()
}

fn bench(c: &mut Criterion) {
    for set in ["1", "2"] {
        let model = Model::new(
            TubeSet::builtin(set).unwrap(),
            KinematicsSettings::default(),
        )
        .unwrap();
        let configs = configurations(&model);
        let mut group = c.benchmark_group(format!("kinematics/set{set}"));
        let mut k = 0;
        group.bench_function("warm_solve", |b| {
            b.iter(|| {
                k = (k + 1) % configs.len();
                let (q, g) = &configs[k];
                black_box(model.shape(black_box(q), Some(g), &[]).unwrap().tip_mm)
            })
        });
        group.bench_function("cold_solve", |b| {
            b.iter(|| {
                k = (k + 1) % configs.len();
                black_box(
                    model
                        .shape(black_box(&configs[k].0), None, &[])
                        .unwrap()
                        .tip_mm,
                )
            })
        });
        group.bench_function("tip_jacobian_warm", |b| {
            b.iter(|| {
                k = (k + 1) % configs.len();
                let (q, g) = &configs[k];
                black_box(
                    model
                        .shape_with_jacobians(black_box(q), Some(g), &[])
                        .unwrap()
                        .1
                        .tip,
                )
            })
        });
        group.bench_function("shape_jacobians_at_tube_ends_warm", |b| {
            b.iter(|| {
                k = (k + 1) % configs.len();
                let (q, g) = &configs[k];
                let ends = [q[2], q[1], q[0]];
                black_box(
                    model
                        .shape_with_jacobians(black_box(q), Some(g), &ends)
                        .unwrap()
                        .1
                        .samples,
                )
            })
        });
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(40).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
