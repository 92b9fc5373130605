//! Reference models for the kinematics tests, written independently of the crate's integrator:
//! closed-form arcs for the planar and torsionally rigid cases, and a brute-force fine-step RK4
//! of the full torsionally compliant model with a finite-difference shooting.

#![allow(dead_code)]

use ctr_robot::{Tube, TubeSet};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// Sorted break points of `[0, l_1]`.
fn break_points(ts: &TubeSet, l: &[f64]) -> Vec<f64> {
    let mut pts = vec![0.0, l[0]];
    for (i, t) in ts.tubes.iter().enumerate() {
        for b in [l[i], l[i] - t.curved_length_mm] {
            if b > 0.0 && b < l[0] {
                pts.push(b);
            }
        }
    }
    pts.sort_by(f64::total_cmp);
    pts.dedup();
    pts
}

fn present(l: &[f64], i: usize, s_mid: f64) -> bool {
    s_mid < l[i]
}

fn curved(t: &Tube, l: &[f64], i: usize, s_mid: f64) -> bool {
    s_mid >= l[i] - t.curved_length_mm
}

/// Bending curvature of the rigid model (every `psi_i = a_i`) on the segment around `s_mid`.
fn rigid_curvature(ts: &TubeSet, q: &[f64], s_mid: f64) -> Vector3<f64> {
    let n = ts.len();
    let (l, a) = q.split_at(n);
    let kb: f64 = (0..n)
        .filter(|&i| present(l, i, s_mid))
        .map(|i| ts.tubes[i].bending_stiffness_n_mm2())
        .sum();
    let mut u = Vector3::zeros();
    for (j, t) in ts.tubes.iter().enumerate() {
        if present(l, j, s_mid) && curved(t, l, j, s_mid) {
            let w = t.bending_stiffness_n_mm2() * t.kappa_per_mm / kb;
            u.x += w * (a[j] - a[0]).cos();
            u.y += w * (a[j] - a[0]).sin();
        }
    }
    u
}

/// Tip of the torsionally rigid model: piecewise constant curvature, each segment an exact
/// helix-free arc `R exp(s û)`, translation integrated in closed form about the arc's axis.
pub fn rigid_tip(ts: &TubeSet, q: &[f64]) -> Vector3<f64> {
    let n = ts.len();
    let pts = break_points(ts, &q[..n]);
    let mut r = Rotation3::from_axis_angle(&Vector3::z_axis(), q[n]).into_inner();
    let mut p = Vector3::zeros();
    for w in pts.windows(2) {
        let len = w[1] - w[0];
        let u = rigid_curvature(ts, q, 0.5 * (w[0] + w[1]));
        let k = u.norm();
        // In a frame whose x axis is u's direction the arc bends in its y-z plane.
        let (dp, dr) = if k < 1e-15 {
            (Vector3::new(0.0, 0.0, len), Matrix3::identity())
        } else {
            let e = u / k;
            let th = k * len;
            // Arc: tangent e3 rotating about e; e ⟂ e3 because u_z = 0.
            let b = e.cross(&Vector3::z());
            let dp = Vector3::z() * (th.sin() / k) + b * ((1.0 - th.cos()) / k);
            (
                dp,
                Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(e), th).into_inner(),
            )
        };
        p += r * dp;
        r *= dr;
    }
    p
}

/// Tip of the planar case (every `a_i = 0`), by composing arcs in the y-z plane.
pub fn planar_tip(ts: &TubeSet, l: &[f64]) -> Vector3<f64> {
    let mut q = l.to_vec();
    q.extend(std::iter::repeat_n(0.0, l.len()));
    let pts = break_points(ts, l);
    let (mut th, mut y, mut z) = (0.0f64, 0.0f64, 0.0f64);
    for w in pts.windows(2) {
        let len = w[1] - w[0];
        let k = rigid_curvature(ts, &q, 0.5 * (w[0] + w[1])).x;
        if k.abs() < 1e-15 {
            y -= th.sin() * len;
            z += th.cos() * len;
        } else {
            y += ((th + k * len).cos() - th.cos()) / k;
            z += ((th + k * len).sin() - th.sin()) / k;
        }
        th += k * len;
    }
    Vector3::new(0.0, y, z)
}

/// State of the brute-force model.
#[derive(Clone)]
struct State {
    psi: Vec<f64>,
    dpsi: Vec<f64>,
    r: Matrix3<f64>,
    p: Vector3<f64>,
}

fn rhs(ts: &TubeSet, l: &[f64], s_mid: f64, y: &State) -> State {
    let n = ts.len();
    let kb: f64 = (0..n)
        .filter(|&i| present(l, i, s_mid))
        .map(|i| ts.tubes[i].bending_stiffness_n_mm2())
        .sum();
    let kappa = |i: usize| {
        if present(l, i, s_mid) && curved(&ts.tubes[i], l, i, s_mid) {
            ts.tubes[i].kappa_per_mm
        } else {
            0.0
        }
    };
    let mut d = State {
        psi: vec![0.0; n],
        dpsi: vec![0.0; n],
        r: Matrix3::zeros(),
        p: Vector3::zeros(),
    };
    for i in 0..n {
        if !present(l, i, s_mid) {
            continue;
        }
        d.psi[i] = y.dpsi[i];
        let ti = &ts.tubes[i];
        let mut sum = 0.0;
        for j in 0..n {
            if present(l, j, s_mid) {
                sum += ts.tubes[j].bending_stiffness_n_mm2()
                    * kappa(i)
                    * kappa(j)
                    * (y.psi[i] - y.psi[j]).sin();
            }
        }
        d.dpsi[i] = ti.bending_stiffness_n_mm2() / (ti.torsional_stiffness_n_mm2() * kb) * sum;
    }
    let mut u = Vector3::new(0.0, 0.0, y.dpsi[0]);
    for j in 0..n {
        if present(l, j, s_mid) {
            let w = ts.tubes[j].bending_stiffness_n_mm2() * kappa(j) / kb;
            u.x += w * (y.psi[j] - y.psi[0]).cos();
            u.y += w * (y.psi[j] - y.psi[0]).sin();
        }
    }
    d.r = y.r * u.cross_matrix();
    d.p = y.r * Vector3::z();
    d
}

fn axpy(y: &State, h: f64, k: &State) -> State {
    State {
        psi: y.psi.iter().zip(&k.psi).map(|(a, b)| a + h * b).collect(),
        dpsi: y.dpsi.iter().zip(&k.dpsi).map(|(a, b)| a + h * b).collect(),
        r: y.r + k.r * h,
        p: y.p + k.p * h,
    }
}

/// Integrate the full model with classical RK4 at step `h` (hitting every break point) for
/// the base torsion `v`; returns `(psi_i'(l_i) for each tube, tip)`.
fn integrate(ts: &TubeSet, q: &[f64], v: &[f64], h: f64) -> (Vec<f64>, Vector3<f64>) {
    let n = ts.len();
    let (l, a) = q.split_at(n);
    let psi0: Vec<f64> = (0..n)
        .map(|i| a[i] - (l[i] - ts.tubes[i].length_mm()) * v[i])
        .collect();
    let mut y = State {
        r: Rotation3::from_axis_angle(&Vector3::z_axis(), psi0[0]).into_inner(),
        psi: psi0,
        dpsi: v.to_vec(),
        p: Vector3::zeros(),
    };
    let pts = break_points(ts, l);
    let mut end_dpsi = vec![f64::NAN; n];
    for (i, e) in end_dpsi.iter_mut().enumerate() {
        if l[i] <= 0.0 {
            *e = v[i];
        }
    }
    for w in pts.windows(2) {
        let mid = 0.5 * (w[0] + w[1]);
        let steps = ((w[1] - w[0]) / h).ceil().max(1.0) as usize;
        let hh = (w[1] - w[0]) / steps as f64;
        for _ in 0..steps {
            let k1 = rhs(ts, l, mid, &y);
            let k2 = rhs(ts, l, mid, &axpy(&y, hh / 2.0, &k1));
            let k3 = rhs(ts, l, mid, &axpy(&y, hh / 2.0, &k2));
            let k4 = rhs(ts, l, mid, &axpy(&y, hh, &k3));
            let mut k = axpy(&k1, 2.0, &k2);
            k = axpy(&k, 2.0, &k3);
            k = axpy(&k, 1.0, &k4);
            y = axpy(&y, hh / 6.0, &k);
        }
        for i in 0..n {
            if (l[i] - w[1]).abs() < 1e-12 || (i == 0 && w[1] == l[0]) {
                end_dpsi[i] = y.dpsi[i];
            }
        }
    }
    for (i, e) in end_dpsi.iter_mut().enumerate() {
        if e.is_nan() {
            *e = y.dpsi[i];
        }
    }
    (end_dpsi, y.p)
}

/// The brute-force torsionally compliant model: shooting with a finite-difference Newton
/// from zero, fine RK4. Returns `(tip, psi'(0))`.
pub fn brute_force_tip(ts: &TubeSet, q: &[f64], h: f64) -> (Vector3<f64>, Vec<f64>) {
    let n = ts.len();
    let mut v = vec![0.0; n];
    for _ in 0..30 {
        let (r, _) = integrate(ts, q, &v, h);
        if r.iter().all(|x| x.abs() < 1e-13) {
            break;
        }
        let mut jac = nalgebra::DMatrix::zeros(n, n);
        for m in 0..n {
            let mut vp = v.clone();
            vp[m] += 1e-7;
            let (rp, _) = integrate(ts, q, &vp, h);
            for i in 0..n {
                jac[(i, m)] = (rp[i] - r[i]) / 1e-7;
            }
        }
        let dv = jac
            .lu()
            .solve(&nalgebra::DVector::from_vec(r))
            .expect("nonsingular shooting");
        for m in 0..n {
            v[m] -= dv[m];
        }
    }
    (integrate(ts, q, &v, h).1, v)
}

/// A single-tube set: `straight_mm` straight then `curved_mm` at `kappa`.
pub fn single_tube(kappa: f64, straight_mm: f64, curved_mm: f64) -> TubeSet {
    TubeSet {
        name: "single".into(),
        tubes: vec![Tube {
            kappa_per_mm: kappa,
            straight_length_mm: straight_mm,
            curved_length_mm: curved_mm,
            inner_diameter_mm: 0.5,
            outer_diameter_mm: 0.8,
            youngs_modulus_gpa: 80.0,
            shear_modulus_gpa: 80.0 / 2.6,
        }],
    }
}

/// Random joint values inside the limits of `ts` (gap 1 mm), from fractions in [0, 1).
pub fn joints_from_fractions(ts: &TubeSet, f: &[f64]) -> Vec<f64> {
    let n = ts.len();
    let mut l = vec![0.0; n];
    // Outermost first: l_n in [0, L_n], then each inner tube beyond the next by >= 1 mm.
    for i in (0..n).rev() {
        let lo = if i + 1 < n { l[i + 1] + 1.0 } else { 0.0 };
        let hi = ts.tubes[i].length_mm();
        l[i] = lo + f[i] * (hi - lo).max(0.0);
    }
    let a = (0..n).map(|i| (f[n + i] * 2.0 - 1.0) * std::f64::consts::PI);
    l.into_iter().chain(a).collect()
}

/// Configurations of tube sets 1 and 2 inside the joint limits where the curved parts of
/// several tubes overlap, so the torsion really couples the tubes (round numbers avoided, so
/// no two break points coincide).
pub fn coupled_configs(set: &str) -> Vec<[f64; 6]> {
    match set {
        "1" => vec![
            [60.3, 45.2, 30.7, 0.9, -1.7, 2.3],
            [100.5, 70.2, 40.1, 2.5, 0.3, -1.2],
            [58.1, 52.3, 30.2, -3.0, 2.9, 0.4],
        ],
        _ => vec![
            [70.3, 60.2, 35.1, 0.9, -1.7, 2.3],
            [101.7, 70.4, 45.9, -2.2, 1.1, 3.0],
            [66.6, 48.3, 20.9, 1.4, -2.8, -0.3],
        ],
    }
}
