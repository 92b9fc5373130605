//! Closed-form cases of the calibration: exact correspondences recover the projection up to
//! scale, noisy ones stay close on held-out points, degenerate sets are refused.

use nalgebra::{Matrix3, Matrix3x4, Rotation3, Vector3};

use super::*;

/// A camera like the bench's: 300 mm away looking along -x at the robot, focal 1600 px.
fn camera(turn: [f64; 3]) -> Projection {
    let k = Matrix3::new(1600.0, 0.0, 319.5, 0.0, 1600.0, 179.5, 0.0, 0.0, 1.0);
    let ideal = Matrix3::from_columns(&[Vector3::z(), Vector3::y(), -Vector3::x()]);
    let r = ideal * Rotation3::from_euler_angles(turn[0], turn[1], turn[2]).matrix();
    let centre = Vector3::new(0.3, 0.0, 0.035);
    let rt = r.transpose();
    let mut ext = Matrix3x4::zeros();
    ext.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
    ext.set_column(3, &(-rt * centre));
    Projection { matrix: k * ext }
}

/// Deterministic points in a 30 x 30 x 60 mm box (m).
fn points(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            [
                0.03 * (next() - 0.5),
                0.03 * (next() - 0.5),
                0.01 + 0.06 * next(),
            ]
        })
        .collect()
}

fn correspondences(p: &Projection, pts: &[[f64; 3]], noise_px: f64) -> Vec<Correspondence> {
    pts.iter()
        .enumerate()
        .map(|(k, x)| {
            let q = p.project(*x).unwrap();
            let e = noise_px * ((k as f64 * 1.7).sin(), (k as f64 * 2.3).cos()).0;
            let f = noise_px * (k as f64 * 0.9).cos();
            Correspondence {
                point_m: *x,
                pixel: [q[0] + e, q[1] + f],
            }
        })
        .collect()
}

fn same_up_to_scale(a: &Projection, b: &Projection) -> f64 {
    let (a, b) = (a.normalized().matrix, b.normalized().matrix);
    (a - b).norm() / b.norm()
}

#[test]
fn exact_correspondences_recover_the_projection() {
    for (turn, n) in [
        ([0.02, -0.03, 0.01], 6),
        ([0.0, 0.0, 0.0], 8),
        ([0.1, 0.05, -0.2], 30),
    ] {
        let truth = camera(turn);
        let c = correspondences(&truth, &points(n, n as u64), 0.0);
        let est = estimate_projection(&c, &CalibrationSettings::default()).unwrap();
        assert!(est.rms_px < 1e-6, "rms {}", est.rms_px);
        assert!(
            same_up_to_scale(&est.projection, &truth) < 1e-7,
            "{n} points: {}",
            same_up_to_scale(&est.projection, &truth)
        );
        // Row-major round trip.
        let back = Projection::from_row_major(&est.projection.to_row_major());
        assert_eq!(back, est.projection);
    }
}

#[test]
fn noisy_correspondences_reproject_held_out_points_closely() {
    let truth = camera([0.02, -0.03, 0.01]);
    let c = correspondences(&truth, &points(20, 3), 0.5);
    let est = estimate_projection(&c, &CalibrationSettings::default()).unwrap();
    assert!(est.rms_px > 0.1 && est.rms_px < 0.8, "rms {}", est.rms_px);
    assert!(est.rms_px <= est.dlt_rms_px + 1e-9);
    assert!(est.converged);
    let held_out = points(200, 99);
    let errors: Vec<f64> = held_out
        .iter()
        .map(|x| {
            let (a, b) = (
                est.projection.project(*x).unwrap(),
                truth.project(*x).unwrap(),
            );
            (a[0] - b[0]).hypot(a[1] - b[1])
        })
        .collect();
    let worst = errors.iter().copied().fold(0.0, f64::max);
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(
        mean < 0.5 && worst < 1.5,
        "held-out error mean {mean} max {worst} px"
    );
}

#[test]
fn the_refinement_lowers_the_dlt_error() {
    // Noise only on some points: the algebraic (DLT) fit is not the geometric optimum.
    let truth = camera([0.05, 0.02, -0.1]);
    let mut c = correspondences(&truth, &points(10, 5), 0.0);
    c[0].pixel[0] += 3.0;
    c[3].pixel[1] -= 2.0;
    let est = estimate_projection(&c, &CalibrationSettings::default()).unwrap();
    assert!(
        est.rms_px < est.dlt_rms_px,
        "{} vs {}",
        est.rms_px,
        est.dlt_rms_px
    );
    assert!(est.iterations >= 1);
}

#[test]
fn degenerate_sets_are_refused_with_a_reason() {
    let truth = camera([0.0, 0.0, 0.0]);
    let few = correspondences(&truth, &points(5, 1), 0.0);
    let e = estimate_projection(&few, &CalibrationSettings::default()).unwrap_err();
    assert!(
        e.to_string().contains("5 points given, at least 6 needed"),
        "{e}"
    );
    let flat: Vec<[f64; 3]> = points(10, 2).iter().map(|p| [p[0], p[1], 0.05]).collect();
    let e =
        estimate_projection(&correspondences(&truth, &flat, 0.0), &Default::default()).unwrap_err();
    assert!(e.to_string().contains("coplanar"), "{e}");
    let e = e.for_camera("cam_yz");
    assert!(e.to_string().starts_with("calibration of cam_yz:"), "{e}");
    let mut bad = correspondences(&truth, &points(8, 2), 0.0);
    bad[2].pixel[0] = f64::NAN;
    assert!(estimate_projection(&bad, &Default::default()).is_err());
    let settings = CalibrationSettings {
        min_points: 4,
        ..Default::default()
    };
    assert!(estimate_projection(&few, &settings).is_err());
}

#[test]
fn the_base_hint_is_the_projected_origin_along_z() {
    let p = camera([0.0, 0.0, 0.0]);
    let BaseHint::Pixel { x, y, direction } = p.base_hint() else {
        panic!("no base");
    };
    let o = p.project([0.0; 3]).unwrap();
    assert_eq!([x, y], o);
    let d = direction.unwrap();
    // z points right in this view.
    assert!(d[0] > 0.0 && d[1].abs() < 1e-9 * d[0].abs().max(1.0));
}
