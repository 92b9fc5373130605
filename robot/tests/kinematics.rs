//! Reference cases for the kinematics: closed forms, an independent brute-force model,
//! symmetry, the torsionally stiff limit, Jacobians against finite differences, and properties
//! over random joint values.

use crate::common;

use ctr_robot::{JacobianMethod, JointLimits, KinematicsSettings, Model, SolveStatus, TubeSet};
use nalgebra::{Matrix3xX, Rotation3, Vector3};
use proptest::prelude::*;

fn model(set: &str) -> Model {
    Model::new(
        TubeSet::builtin(set).unwrap(),
        KinematicsSettings::default(),
    )
    .unwrap()
}

fn model_with(ts: TubeSet, settings: KinematicsSettings) -> Model {
    Model::new(ts, settings).unwrap()
}

#[test]
fn planar_case_matches_the_published_tip() {
    let m = model("1");
    let s = m
        .shape(&[45.0, 35.0, 25.0, 0.0, 0.0, 0.0], None, &[])
        .unwrap();
    assert!(s.converged());
    let expect = Vector3::new(0.0, -4.23679, 44.67235);
    assert!((s.tip_mm - expect).norm() < 1e-5, "tip {:?}", s.tip_mm);
    // psi stays zero, torsion zero, for all a_i = 0.
    assert!(s.node_psi_rad.iter().all(|p| p.abs() < 1e-15));
    assert_eq!(s.torsion.torsion_base_rad_per_mm, vec![0.0; 3]);
}

#[test]
fn planar_case_matches_composed_arcs_everywhere() {
    for set in ["1", "2"] {
        let ts = TubeSet::builtin(set).unwrap();
        let m = model(set);
        for f in [
            [0.1, 0.2, 0.3],
            [0.9, 0.5, 0.7],
            [0.99, 0.99, 0.99],
            [0.5, 0.0, 0.0],
            [0.0, 0.0, 0.0],
        ] {
            let q = common::joints_from_fractions(&ts, &[f[0], f[1], f[2], 0.5, 0.5, 0.5]);
            let s = m.shape(&q, None, &[]).unwrap();
            let expect = common::planar_tip(&ts, &q[..3]);
            assert!(
                (s.tip_mm - expect).norm() < 1e-10,
                "set {set} q {q:?}: {:?} vs {expect:?}",
                s.tip_mm
            );
        }
    }
}

#[test]
fn single_tube_is_a_straight_segment_then_an_arc() {
    let (k, ls, lc) = (0.02, 30.0, 40.0);
    let m = model_with(
        common::single_tube(k, ls, lc),
        KinematicsSettings::default(),
    );
    for (l, a) in [(70.0, 0.0), (55.0, 0.7), (20.0, -1.0), (70.0, 2.5)] {
        let s = m.shape(&[l, a], None, &[]).unwrap();
        // The curved part is the tube's last lc mm; anything behind s = 0 is held straight.
        let arc = lc.min(l);
        let straight = l - arc;
        let th: f64 = k * arc;
        // In the tube's own frame (a = 0) the arc bends towards -y.
        let local = Vector3::new(0.0, -(1.0 - th.cos()) / k, straight + th.sin() / k);
        let expect = Rotation3::from_axis_angle(&Vector3::z_axis(), a) * local;
        assert!(
            (s.tip_mm - expect).norm() < 1e-10,
            "l {l} a {a}: {:?} vs {expect:?}",
            s.tip_mm
        );
        // A single tube has no torsional coupling.
        assert_eq!(s.torsion.iterations, 0);
    }
}

#[test]
fn brute_force_model_agrees_at_general_configurations() {
    for set in ["1", "2"] {
        let ts = TubeSet::builtin(set).unwrap();
        let m = model(set);
        for q in common::coupled_configs(set) {
            let s = m.shape(&q, None, &[]).unwrap();
            assert!(s.converged(), "{:?}", s.torsion);
            assert!(s.torsion.iterations >= 2, "the tubes should interact");
            let (tip, v) = common::brute_force_tip(&ts, &q, 0.05);
            assert!(
                (s.tip_mm - tip).norm() < 2e-5,
                "set {set} q {q:?}: {:?} vs {tip:?}",
                s.tip_mm
            );
            for (a, b) in s.torsion.torsion_base_rad_per_mm.iter().zip(&v) {
                assert!((a - b).abs() < 1e-7, "psi'(0) {a} vs {b}");
            }
        }
    }
}

#[test]
fn default_step_is_within_1e_4_mm_of_the_converged_solution() {
    for set in ["1", "2"] {
        let ts = TubeSet::builtin(set).unwrap();
        let coarse = model(set);
        let fine = model_with(
            ts.clone(),
            KinematicsSettings {
                step_mm: 0.05,
                ..Default::default()
            },
        );
        for k in 0..20 {
            let f: Vec<f64> = (0..6)
                .map(|i| ((k * 7 + i * 13) % 19) as f64 / 19.0 + 0.013)
                .collect();
            let q = common::joints_from_fractions(&ts, &f);
            let a = coarse.shape(&q, None, &[]).unwrap().tip_mm;
            let b = fine.shape(&q, None, &[]).unwrap().tip_mm;
            assert!(
                (a - b).norm() < 1e-4,
                "set {set} q {q:?}: {}",
                (a - b).norm()
            );
        }
    }
}

#[test]
fn rotating_every_tube_rotates_the_shape_about_z() {
    let m = model("2");
    let q = [101.7, 70.4, 45.9, 0.3, -1.1, 2.0];
    let base = m.shape(&q, None, &[10.0, 60.0]).unwrap();
    for th in [0.4, -2.0, 3.0] {
        let mut qr = q;
        for a in &mut qr[3..] {
            *a += th;
        }
        let s = m.shape(&qr, None, &[10.0, 60.0]).unwrap();
        let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), th);
        assert!((s.tip_mm - rot * base.tip_mm).norm() < 1e-10);
        for (a, b) in s.samples.iter().zip(&base.samples) {
            assert!((a.position_mm - rot * b.position_mm).norm() < 1e-10);
            assert!((a.rotation - rot.matrix() * b.rotation).norm() < 1e-12);
        }
        // The torsion depends on differences of rotations only.
        for (a, b) in s
            .torsion
            .torsion_base_rad_per_mm
            .iter()
            .zip(&base.torsion.torsion_base_rad_per_mm)
        {
            assert!((a - b).abs() < 1e-13);
        }
    }
}

#[test]
fn torsionally_stiff_limit_is_the_rigid_model() {
    for set in ["1", "2"] {
        let mut ts = TubeSet::builtin(set).unwrap();
        for t in &mut ts.tubes {
            t.shear_modulus_gpa = 1e9 * t.youngs_modulus_gpa;
        }
        let m = model_with(ts.clone(), KinematicsSettings::default());
        for q in common::coupled_configs(set) {
            let s = m.shape(&q, None, &[]).unwrap();
            let rigid = common::rigid_tip(&ts, &q);
            assert!(
                (s.tip_mm - rigid).norm() < 1e-6,
                "set {set}: {:?} vs {rigid:?}",
                s.tip_mm
            );
            // And the compliant model really differs from it.
            let compliant = model(set).shape(&q, None, &[]).unwrap().tip_mm;
            assert!((compliant - rigid).norm() > 1e-2);
        }
    }
}

#[test]
fn warm_and_cold_starts_converge_to_the_same_solution() {
    let m = model("2");
    let q0 = [101.7, 70.4, 45.9, -2.2, 1.1, 3.0];
    let s0 = m.shape(&q0, None, &[]).unwrap();
    assert!(s0.converged());
    let q1 = [102.2, 69.9, 46.4, -2.15, 1.05, 3.05];
    let warm = m
        .shape(&q1, Some(&s0.torsion.torsion_base_rad_per_mm), &[])
        .unwrap();
    let cold = m.shape(&q1, None, &[]).unwrap();
    assert!(warm.converged() && cold.converged());
    assert!(warm.torsion.iterations <= cold.torsion.iterations);
    assert!((warm.tip_mm - cold.tip_mm).norm() < 1e-9);
}

#[test]
fn non_convergence_is_a_status_with_the_residual() {
    let ts = TubeSet::builtin("2").unwrap();
    let m = model_with(
        ts,
        KinematicsSettings {
            max_iterations: 1,
            tolerance_rad_per_mm: 1e-300,
            ..Default::default()
        },
    );
    let s = m
        .shape(&[101.7, 70.4, 45.9, -2.2, 1.1, 3.0], None, &[])
        .unwrap();
    assert_eq!(s.torsion.status, SolveStatus::MaxIterations);
    assert!(s.torsion.residual_rad_per_mm > 0.0 && s.torsion.residual_rad_per_mm.is_finite());
}

#[test]
fn bad_requests_are_errors_not_panics() {
    let m = model("1");
    assert!(m.shape(&[45.0, 35.0, 25.0, 0.0, 0.0], None, &[]).is_err());
    assert!(
        m.shape(&[45.0, 35.0, 25.0, 0.0, f64::NAN, 0.0], None, &[])
            .is_err()
    );
    assert!(
        m.shape(&[45.0, 35.0, 25.0, 0.0, 0.0, 0.0], None, &[46.0])
            .is_err()
    );
    assert!(
        m.shape(&[45.0, 35.0, 25.0, 0.0, 0.0, 0.0], Some(&[0.0]), &[])
            .is_err()
    );
    assert!(
        m.shape(&[-1.0, 35.0, 25.0, 0.0, 0.0, 0.0], None, &[])
            .is_err()
    );
    assert!(
        Model::new(
            TubeSet::builtin("1").unwrap(),
            KinematicsSettings {
                step_mm: 0.0,
                ..Default::default()
            }
        )
        .is_err()
    );
}

#[test]
fn outputs_are_consistent() {
    let m = model("1");
    let q = [100.5, 70.2, 40.1, 2.5, 0.3, -1.2];
    let s = m.shape(&q, None, &[0.0, 40.1, 70.2, 100.5, 77.7]).unwrap();
    assert_eq!(s.tube_ends_mm[0], s.tip_mm);
    // Tube ends are nodes and equal the samples at the same arclengths.
    for (i, k) in [(2usize, 1usize), (1, 2), (0, 3)] {
        assert!((s.tube_ends_mm[i] - s.samples[k].position_mm).norm() < 1e-12);
    }
    assert_eq!(s.samples[0].position_mm, Vector3::zeros());
    // A sample between nodes agrees with a solve that has a node there (finer step).
    let fine = model_with(
        TubeSet::builtin("1").unwrap(),
        KinematicsSettings {
            step_mm: 0.05,
            ..Default::default()
        },
    );
    let sf = fine.shape(&q, None, &[77.7]).unwrap();
    assert!((s.samples[4].position_mm - sf.samples[0].position_mm).norm() < 1e-5);
    // Node arclengths increase from 0 to l1, frames are rotations, chords are shorter than arcs.
    assert_eq!(s.nodes[0].s_mm, 0.0);
    assert!((s.nodes.last().unwrap().s_mm - q[0]).abs() < 1e-12);
    for w in s.nodes.windows(2) {
        let ds = w[1].s_mm - w[0].s_mm;
        assert!(ds >= 0.0);
        assert!((w[1].position_mm - w[0].position_mm).norm() <= ds + 1e-12);
    }
    for n in &s.nodes {
        assert!(
            (n.rotation.transpose() * n.rotation - nalgebra::Matrix3::identity()).norm() < 1e-12
        );
        assert!((n.rotation.determinant() - 1.0).abs() < 1e-12);
    }
    assert_eq!(s.node_psi_rad.len(), 3 * s.nodes.len());
}

/// Column-wise relative agreement: `‖a_k − b_k‖ ≤ rel ‖b_k‖ + abs` for every column.
fn assert_columns_close(a: &Matrix3xX<f64>, b: &Matrix3xX<f64>, rel: f64, abs: f64, what: &str) {
    for k in 0..a.ncols() {
        let (ca, cb) = (a.column(k), b.column(k));
        let (va, vb): (Vec<f64>, Vec<f64>) =
            (ca.iter().copied().collect(), cb.iter().copied().collect());
        assert!(
            (ca - cb).norm() <= rel * cb.norm() + abs,
            "{what} column {k}: {va:?} vs {vb:?}"
        );
    }
}

fn central(ts: TubeSet) -> Model {
    model_with(
        ts,
        KinematicsSettings {
            jacobian: JacobianMethod::CentralDifference {
                length_step_mm: 1e-3,
                angle_step_rad: 1e-4,
            },
            tolerance_rad_per_mm: 1e-14,
            ..Default::default()
        },
    )
}

#[test]
fn sensitivities_match_central_differences() {
    for set in ["1", "2"] {
        let ts = TubeSet::builtin(set).unwrap();
        let m = model(set);
        let fd = central(ts.clone());
        for q in common::coupled_configs(set) {
            let samples = [q[2] * 0.5, 0.9 * q[1], 0.8 * q[0]];
            let (_, j) = m.shape_with_jacobians(&q, None, &samples).unwrap();
            let (_, jf) = fd.shape_with_jacobians(&q, None, &samples).unwrap();
            assert_columns_close(&j.tip, &jf.tip, 1e-4, 1e-7, "tip");
            for i in 0..3 {
                assert_columns_close(&j.tube_ends[i], &jf.tube_ends[i], 1e-4, 1e-7, "tube end");
            }
            for i in 0..3 {
                let what = format!("set {set} q {q:?} sample {i} at {} mm", samples[i]);
                assert_columns_close(&j.samples[i], &jf.samples[i], 1e-4, 1e-7, &what);
            }
        }
    }
}

#[test]
fn fixed_arclength_tip_jacobian_differs_by_the_tangent() {
    // d xi(l1)/dl1 = ∂xi(s)/∂l1 at s = l1 + the tangent there.
    let m = model("1");
    let q = [100.5, 70.2, 40.1, 2.5, 0.3, -1.2];
    let (s, j) = m.shape_with_jacobians(&q, None, &[q[0]]).unwrap();
    let tangent = s.nodes.last().unwrap().rotation.column(2).into_owned();
    let diff = j.tip.column(0) - j.samples[0].column(0);
    assert!((diff - tangent).norm() < 1e-10);
    for k in 1..6 {
        assert!((j.tip.column(k) - j.samples[0].column(k)).norm() < 1e-10);
    }
}

#[test]
fn paper_forward_differences_are_close_to_the_true_jacobian() {
    let ts = TubeSet::builtin("1").unwrap();
    let paper = model_with(
        ts,
        KinematicsSettings {
            jacobian: JacobianMethod::PAPER,
            ..Default::default()
        },
    );
    let q = [100.5, 70.2, 40.1, 2.5, 0.3, -1.2];
    let (_, jp) = paper.shape_with_jacobians(&q, None, &[]).unwrap();
    let (_, j) = model("1").shape_with_jacobians(&q, None, &[]).unwrap();
    // First-order differences with 0.1 steps: a few percent off, not more.
    assert!((&jp.tip - &j.tip).norm() < 0.1 * j.tip.norm());
    assert!((&jp.tip - &j.tip).norm() > 1e-6);
}

#[test]
fn torsion_base_sensitivity_predicts_the_next_solution() {
    let m = model("2");
    let q = [101.7, 70.4, 45.9, -2.2, 1.1, 3.0];
    let (s, j) = m.shape_with_jacobians(&q, None, &[]).unwrap();
    let v0 = nalgebra::DVector::from_vec(s.torsion.torsion_base_rad_per_mm.clone());
    let error = |scale: f64| {
        let dq: Vec<f64> = [0.4, -0.8, 0.6, 0.04, -0.08, 0.12]
            .iter()
            .map(|d| d * scale)
            .collect();
        let q1: Vec<f64> = q.iter().zip(&dq).map(|(a, b)| a + b).collect();
        let actual = nalgebra::DVector::from_vec(
            m.solve_torsion(&q1, None).unwrap().torsion_base_rad_per_mm,
        );
        let pred = &v0 + &j.torsion_base * nalgebra::DVector::from_vec(dq);
        ((pred - &actual).norm(), (actual - &v0).norm())
    };
    let (e1, change) = error(0.025);
    let (e2, _) = error(0.0125);
    // A first-order prediction: its error is small against the change and second order.
    assert!(
        e1 < 0.05 * change,
        "prediction error {e1:e}, change {change:e}"
    );
    assert!((3.0..5.0).contains(&(e1 / e2)), "error ratio {}", e1 / e2);
}

#[test]
fn fixed_arclength_jacobians_at_tube_ends() {
    // The controller's shape points sit at s = l_i (conventions.md). There xi(s) is C1 in l_i
    // but not C2, so central differences converge only linearly: use a small step.
    for set in ["1", "2"] {
        let ts = TubeSet::builtin(set).unwrap();
        let fd = model_with(
            ts.clone(),
            KinematicsSettings {
                jacobian: JacobianMethod::CentralDifference {
                    length_step_mm: 1e-5,
                    angle_step_rad: 1e-5,
                },
                tolerance_rad_per_mm: 1e-15,
                ..Default::default()
            },
        );
        for q in common::coupled_configs(set) {
            let ends = [q[2], q[1], q[0]];
            let (_, j) = model(set).shape_with_jacobians(&q, None, &ends).unwrap();
            let (_, jf) = fd.shape_with_jacobians(&q, None, &ends).unwrap();
            for i in 0..3 {
                assert_columns_close(&j.samples[i], &jf.samples[i], 1e-3, 1e-6, "tube-end sample");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn random_joints_converge_cold_and_warm(
        set in prop::sample::select(vec!["1", "2"]),
        f in prop::array::uniform6(0.0f64..1.0),
        dq in prop::array::uniform6(-1.0f64..1.0),
    ) {
        let ts = TubeSet::builtin(set).unwrap();
        let limits = JointLimits::new(&ts);
        let q = common::joints_from_fractions(&ts, &f);
        prop_assert!(limits.check(&q).is_ok());
        let m = model(set);
        let cold = m.shape(&q, None, &[]).unwrap();
        prop_assert!(cold.converged(), "{:?}", cold.torsion);
        prop_assert!(cold.torsion.residual_rad_per_mm <= 1e-10);
        // A step of 0.5 mm / 0.05 rad, warm-started, converges to the cold solution.
        let mut q1 = q.clone();
        for k in 0..6 {
            q1[k] += dq[k] * if k < 3 { 0.5 } else { 0.05 };
        }
        let warm = m.shape(&q1, Some(&cold.torsion.torsion_base_rad_per_mm), &[]).unwrap();
        let cold1 = m.shape(&q1, None, &[]).unwrap();
        prop_assert!(warm.converged() && cold1.converged());
        prop_assert!((warm.tip_mm - cold1.tip_mm).norm() < 1e-7);
        // The tip is never farther from the base than the arclength.
        prop_assert!(cold.tip_mm.norm() <= q[0] + 1e-9);
    }

    #[test]
    fn random_jacobians_match_central_differences(
        set in prop::sample::select(vec!["1", "2"]),
        f in prop::array::uniform6(0.02f64..0.98),
    ) {
        let ts = TubeSet::builtin(set).unwrap();
        let q = common::joints_from_fractions(&ts, &f);
        let (_, j) = model(set).shape_with_jacobians(&q, None, &[0.5 * q[0]]).unwrap();
        let (_, jf) = central(ts).shape_with_jacobians(&q, None, &[0.5 * q[0]]).unwrap();
        for k in 0..6 {
            for (a, b) in [(&j.tip, &jf.tip), (&j.samples[0], &jf.samples[0])] {
                let (ca, cb) = (a.column(k), b.column(k));
                prop_assert!((ca - cb).norm() <= 1e-3 * cb.norm() + 1e-6, "column {k}: {ca:?} vs {cb:?}");
            }
        }
    }
}
