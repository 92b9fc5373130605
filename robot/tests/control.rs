//! Controller tests: the DLS controller reaches every waypoint within its tolerance and inside
//! the limits, the QP steps respect their bounds, Algorithm 1 falls back when told to, the QP
//! shape controller follows the leader better than DLS on a curved path, and settings load
//! from partial TOML.

use ctr_robot::control::{QpSettings, ShapePoints};
use ctr_robot::{
    ControllerKind, ControllerSettings, JointLimits, KinematicsSettings, Model, ShapeControl,
    TubeSet,
};
use nalgebra::Vector3;

fn setup(set: &str) -> (Model, JointLimits) {
    let ts = TubeSet::builtin(set).unwrap();
    let limits = JointLimits::new(&ts);
    (
        Model::new(ts, KinematicsSettings::default()).unwrap(),
        limits,
    )
}

const Q_INIT: [f64; 6] = [15.0, 10.0, 5.0, 0.0, 0.0, 0.0];

/// Waypoints about 0.9 mm apart along a quadratic Bézier from the tip at q_init.
fn curved_path(model: &Model, mid: Vector3<f64>, end: Vector3<f64>) -> Vec<Vector3<f64>> {
    let p0 = model.shape(&Q_INIT, None, &[]).unwrap().tip_mm;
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
    pts
}

struct Run {
    max_tip_mm: f64,
    max_shape_mm: f64,
    fallbacks: usize,
}

fn run(
    model: &Model,
    limits: &JointLimits,
    kind: ControllerKind,
    settings: ControllerSettings,
    path: &[Vector3<f64>],
) -> Run {
    let mut c = ShapeControl::new(model, limits.clone(), kind, settings, &Q_INIT).unwrap();
    let mut r = Run {
        max_tip_mm: 0.0,
        max_shape_mm: 0.0,
        fallbacks: 0,
    };
    let mut prev = Q_INIT.to_vec();
    for p in path {
        let s = c.step(*p).unwrap();
        assert!(limits.check(&s.q).is_ok(), "{:?}", s.q);
        if kind != ControllerKind::Dls && !s.fallback {
            for k in 0..3 {
                assert!(
                    (s.q[k] - prev[k]).abs() <= 2.0 + 1e-6,
                    "length step {}",
                    s.q[k] - prev[k]
                );
                assert!((s.q[3 + k] - prev[3 + k]).abs() <= std::f64::consts::FRAC_PI_4 + 1e-6);
            }
        }
        prev = s.q.clone();
        r.max_tip_mm = r.max_tip_mm.max(s.tip_error_mm);
        r.max_shape_mm = r.max_shape_mm.max(s.shape_error_mm);
        r.fallbacks += s.fallback as usize;
        // The base and then every (at most) 1 mm to the tip.
        assert_eq!(s.backbone_mm.len(), s.q[0].ceil() as usize + 1);
        assert!(s.backbone_mm[0].norm() < 1e-12);
    }
    r
}

#[test]
fn qp_shape_follows_the_leader_better_than_dls() {
    for set in ["1", "2"] {
        let (model, limits) = setup(set);
        let path = curved_path(
            &model,
            Vector3::new(-8.0, 10.0, 60.0),
            Vector3::new(15.0, 12.0, 110.0),
        );
        let dls = run(
            &model,
            &limits,
            ControllerKind::Dls,
            ControllerSettings::paper(set, 3),
            &path,
        );
        let qp = run(
            &model,
            &limits,
            ControllerKind::QpShape,
            ControllerSettings::paper(set, 3),
            &path,
        );
        let tip = run(
            &model,
            &limits,
            ControllerKind::QpTip,
            ControllerSettings::paper(set, 3),
            &path,
        );
        assert!(
            dls.max_tip_mm <= 0.1 + 1e-9,
            "set {set}: DLS tip {}",
            dls.max_tip_mm
        );
        assert!(qp.max_tip_mm < 3.0 && tip.max_tip_mm < 3.0);
        assert!(
            qp.max_shape_mm < 0.7 * dls.max_shape_mm,
            "set {set}: {} vs {}",
            qp.max_shape_mm,
            dls.max_shape_mm
        );
        assert!(
            qp.max_shape_mm < tip.max_shape_mm,
            "set {set}: shape term must help"
        );
    }
}

#[test]
fn a_tiny_threshold_makes_every_step_a_fallback_equal_to_dls() {
    let (model, limits) = setup("1");
    let path = curved_path(
        &model,
        Vector3::new(3.0, 2.0, 25.0),
        Vector3::new(5.0, 4.0, 35.0),
    );
    let mut settings = ControllerSettings::paper("1", 3);
    settings.algorithm.fallback_tip_error_mm = 1e-6;
    let mut qp = ShapeControl::new(
        &model,
        limits.clone(),
        ControllerKind::QpShape,
        settings.clone(),
        &Q_INIT,
    )
    .unwrap();
    let mut dls =
        ShapeControl::new(&model, limits, ControllerKind::Dls, settings, &Q_INIT).unwrap();
    for p in &path {
        let a = qp.step(*p).unwrap();
        let b = dls.step(*p).unwrap();
        assert!(a.fallback && a.used == ControllerKind::Dls);
        assert!(a.qp_status.is_some() && b.qp_status.is_none());
        assert!(a.q.iter().zip(&b.q).all(|(x, y)| (x - y).abs() < 1e-12));
    }
}

/// The evaluation metric is the mean distance over the backbone every (at most) 1 mm from the
/// base, the base included (conventions.md): recomputed here from the reported backbone, whose
/// first point is the base, and the desired shape.
#[test]
fn the_shape_metric_averages_from_the_base() {
    use ctr_robot::control::shape_points::evaluation_arclengths;
    let (model, limits) = setup("1");
    let mut c = ShapeControl::new(
        &model,
        limits,
        ControllerKind::Dls,
        ControllerSettings::paper("1", 3),
        &Q_INIT,
    )
    .unwrap();
    let path = curved_path(
        &model,
        Vector3::new(3.0, 2.0, 25.0),
        Vector3::new(5.0, 4.0, 35.0),
    );
    for w in &path[..8] {
        let r = c.step(*w).unwrap();
        let s = evaluation_arclengths(r.q[0], 1.0);
        assert_eq!(s[0], 0.0);
        assert_eq!(s.len(), r.backbone_mm.len());
        let d = c.desired();
        let distances: Vec<f64> = r
            .backbone_mm
            .iter()
            .zip(&s)
            .map(|(p, &si)| (p - d.point_at(si)).norm())
            .collect();
        assert!(distances[0] < 1e-12);
        let with_base = distances.iter().sum::<f64>() / distances.len() as f64;
        let without = distances[1..].iter().sum::<f64>() / (distances.len() - 1) as f64;
        assert!((r.shape_error_mm - with_base).abs() < 1e-12, "{r:?}");
        if without > 0.0 {
            assert!(r.shape_error_mm < without);
        }
    }
}

#[test]
fn first_waypoint_starts_from_zero_shape_error() {
    let (model, limits) = setup("2");
    let mut c = ShapeControl::new(
        &model,
        limits,
        ControllerKind::QpShape,
        ControllerSettings::paper("2", 3),
        &Q_INIT,
    )
    .unwrap();
    // The desired shape is the backbone at q_init: its own backbone matches it.
    let d = c.desired().clone();
    let shape = model.shape(&Q_INIT, None, &[2.0, 7.5, 14.9]).unwrap();
    for (p, s) in shape.samples.iter().zip([2.0, 7.5, 14.9]) {
        assert!((p.position_mm - d.point_at(s)).norm() < 1e-4);
    }
    let tip = shape.tip_mm + Vector3::new(0.0, 0.0, 0.9);
    let r = c.step(tip).unwrap();
    assert!(r.tip_error_mm < 0.5 && r.shape_error_mm < 0.5, "{r:?}");
}

#[test]
fn settings_load_from_partial_toml_and_validate() {
    let s: ControllerSettings = toml::from_str("[qp]\nc4 = 0.1\nshape_points = { per-section = 2 }\n[algorithm]\nfallback_tip_error_mm = 2.5\n").unwrap();
    assert_eq!(
        s.qp,
        QpSettings {
            c4: 0.1,
            shape_points: ShapePoints::PerSection(2),
            ..Default::default()
        }
    );
    assert_eq!(s.algorithm.fallback_tip_error_mm, 2.5);
    assert_eq!(s.dls.max_iterations, 50);
    assert!(s.validate(3).is_ok());
    assert!(toml::from_str::<ControllerSettings>("[qp]\nc5 = 1\n").is_err());
    let mut bad = ControllerSettings::default();
    bad.dls.w1 = vec![0.1; 5];
    assert!(bad.validate(3).unwrap_err().to_string().contains("w1"));
    assert_eq!(
        ControllerSettings::paper("2", 3).dls.w1,
        vec![0.25, 0.25, 0.25, 0.98, 0.98, 0.98]
    );
    assert_eq!(
        "qp-shape".parse::<ControllerKind>().unwrap(),
        ControllerKind::QpShape
    );
    assert!("qp".parse::<ControllerKind>().is_err());
}
