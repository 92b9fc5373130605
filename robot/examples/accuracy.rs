//! Measures the default integration step's accuracy and the shooting iterations over random
//! configurations inside the joint limits: `cargo run --release -p ctr-robot --example accuracy`.

#![allow(clippy::unwrap_used)]

use ctr_robot::{KinematicsSettings, Model, TubeSet};

fn main() {
    let mut x: u64 = 12345;
    let mut next = move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    println!(
        "tube set | configs | max tip error vs step 0.05 mm (mm) | mean | cold iterations mean/max | warm (0.5 mm, 0.05 rad) iterations mean/max"
    );
    for set in ["1", "2"] {
        let ts = TubeSet::builtin(set).unwrap();
        let coarse = Model::new(ts.clone(), KinematicsSettings::default()).unwrap();
        let fine = Model::new(
            ts.clone(),
            KinematicsSettings {
                step_mm: 0.05,
                ..Default::default()
            },
        )
        .unwrap();
        let (mut max_err, mut sum_err, mut cold_it, mut cold_max, mut warm_it, mut warm_max) =
            (0.0f64, 0.0, 0u32, 0u32, 0u32, 0u32);
        let count = 500;
        for _ in 0..count {
            let mut l = [0.0; 3];
            for i in (0..3).rev() {
                let lo = if i < 2 { l[i + 1] + 1.0 } else { 0.0 };
                l[i] = lo + 0.5 + next() * (ts.tubes[i].length_mm() - lo - 1.0);
            }
            let q: Vec<f64> = l
                .iter()
                .copied()
                .chain((0..3).map(|_| (2.0 * next() - 1.0) * std::f64::consts::PI))
                .collect();
            let a = coarse.shape(&q, None, &[]).unwrap();
            let b = fine.shape(&q, None, &[]).unwrap();
            let e = (a.tip_mm - b.tip_mm).norm();
            max_err = max_err.max(e);
            sum_err += e;
            cold_it += a.torsion.iterations;
            cold_max = cold_max.max(a.torsion.iterations);
            let near: Vec<f64> = q
                .iter()
                .enumerate()
                .map(|(i, v)| v - if i < 3 { 0.5 } else { 0.05 })
                .collect();
            let g = coarse
                .solve_torsion(&near, None)
                .unwrap()
                .torsion_base_rad_per_mm;
            let w = coarse.solve_torsion(&q, Some(&g)).unwrap();
            warm_it += w.iterations;
            warm_max = warm_max.max(w.iterations);
        }
        let n = count as f64;
        println!(
            "{set} | {count} | {max_err:.2e} | {:.2e} | {:.2}/{cold_max} | {:.2}/{warm_max}",
            sum_err / n,
            cold_it as f64 / n,
            warm_it as f64 / n
        );
    }
}
