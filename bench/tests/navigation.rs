//! The curved approach of the operator model (`[operator] via_mm` and friends): the via-points
//! are passed, course corrections end on them, speed and jerk stay within the minimum-jerk
//! bounds of each segment, the seed reproduces the path, the circle lies in its plane, and a
//! scenario without via-points keeps the straight move.

use ctr_bench::{Operator, Scenario, Timeline};
use nalgebra::Vector3;

fn operator(scenario: &Scenario) -> Operator {
    let timeline = Timeline::new(scenario, 0);
    Operator::new(
        scenario,
        timeline,
        Vector3::new(0.0, -4.24, 44.67),
        Vec::new(),
    )
}

/// A curved approach: around an obstacle in +x, then down to the target.
fn curved() -> Scenario {
    let mut s = Scenario {
        target_mm: [6.0, -20.0, 80.0],
        ..Scenario::default()
    };
    s.operator.navigation_s = 8.0;
    s.operator.via_mm = vec![[12.0, -6.0, 55.0], [14.0, -14.0, 68.0], [10.0, -22.0, 76.0]];
    s.operator.via_pause_s = 0.25;
    s.operator.speed_variation = 0.4;
    s.operator.correction_mm = 1.5;
    s.operator.correction_s = 0.3;
    s
}

#[test]
fn the_via_points_are_passed_and_corrections_end_on_them() {
    let scenario = curved();
    scenario.validate("curved").unwrap();
    let op = operator(&scenario);
    let plan = op.navigation_plan();
    // Per via-point an approach and a correction, then the last approach.
    assert_eq!(plan.len(), 2 * scenario.operator.via_mm.len() + 1);
    let tl = op.timeline();
    assert!((plan[0].start_ms - tl.navigation_start_ms as f64).abs() < 1e-9);
    assert!((plan.last().unwrap().end_ms - tl.navigation_move_end_ms as f64).abs() < 1e-6);
    for (k, via) in scenario.operator.via_mm.iter().enumerate() {
        let via = Vector3::from(*via);
        let (approach, correction) = (&plan[2 * k], &plan[2 * k + 1]);
        // Off course by correction_mm, across the approach.
        let off = approach.to_mm - via;
        assert!((off.norm() - scenario.operator.correction_mm).abs() < 1e-9);
        let dir = (via - approach.from_mm).normalize();
        assert!(off.dot(&dir).abs() < 1e-9);
        // Corrected onto the via-point in correction_s, then held for via_pause_s.
        assert_eq!(correction.from_mm, approach.to_mm);
        assert!((correction.end_ms - correction.start_ms - 300.0).abs() < 1e-9);
        let at_via = op.planned_tip_mm(correction.end_ms / 1000.0);
        assert!((at_via - via).norm() < 1e-9, "{at_via} vs {via}");
        let paused = op.planned_tip_mm((correction.end_ms + 200.0) / 1000.0);
        assert!((paused - via).norm() < 1e-9);
        assert!((plan[2 * k + 2].start_ms - correction.end_ms - 250.0).abs() < 1e-9);
    }
    let target = Vector3::from(scenario.target_mm);
    let end = op.planned_tip_mm(tl.navigation_move_end_ms as f64 / 1000.0);
    assert!((end - target).norm() < 1e-9);
    // The commanded tip (tremor and drift included) passes within 0.5 mm of each via-point.
    for via in &scenario.operator.via_mm {
        let via = Vector3::from(*via);
        let closest = (tl.navigation_start_ms..tl.navigation_move_end_ms)
            .map(|t| (op.tip_command_mm(t as f64 / 1000.0) - via).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(closest < 0.5, "{closest} mm from {via}");
    }
}

#[test]
fn speed_and_jerk_stay_within_each_segments_minimum_jerk_bounds() {
    let op = operator(&curved());
    let plan = op.navigation_plan();
    // Minimum jerk over length L in time T: peak speed 15/8 L/T, peak jerk 60 L/T^3.
    let bound = |f: &dyn Fn(f64, f64) -> f64| {
        plan.iter()
            .map(|s| {
                f(
                    (s.to_mm - s.from_mm).norm(),
                    (s.end_ms - s.start_ms) / 1000.0,
                )
            })
            .fold(0.0, f64::max)
    };
    let v_max = bound(&|l, t| 1.875 * l / t);
    let j_max = bound(&|l, t| 60.0 * l / t.powi(3));
    let h = 1e-3;
    let tl = op.timeline();
    let p = |t: f64| op.planned_tip_mm(t);
    let (mut v_seen, mut j_seen): (f64, f64) = (0.0, 0.0);
    for ms in tl.navigation_start_ms..tl.navigation_move_end_ms {
        let t = ms as f64 / 1000.0;
        v_seen = v_seen.max(((p(t + h) - p(t - h)) / (2.0 * h)).norm());
        let jerk =
            (p(t + 2.0 * h) - 2.0 * p(t + h) + 2.0 * p(t - h) - p(t - 2.0 * h)) / (2.0 * h.powi(3));
        j_seen = j_seen.max(jerk.norm());
    }
    assert!(v_seen <= v_max * 1.001, "speed {v_seen} > {v_max} mm/s");
    assert!(j_seen <= j_max * 1.05, "jerk {j_seen} > {j_max} mm/s^3");
    // The speed varies: the segments' mean speeds differ by more than 10 %.
    let speeds: Vec<f64> = plan
        .iter()
        .step_by(2)
        .map(|s| (s.to_mm - s.from_mm).norm() / (s.end_ms - s.start_ms))
        .collect();
    let (lo, hi) = speeds.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(*v), hi.max(*v))
    });
    assert!(hi > 1.1 * lo, "{speeds:?}");
}

#[test]
fn the_seed_reproduces_the_path_and_another_changes_it() {
    let a = operator(&curved());
    let b = operator(&curved());
    assert_eq!(a.navigation_plan(), b.navigation_plan());
    let mut other = curved();
    other.seed += 1;
    let c = operator(&other);
    assert_ne!(a.navigation_plan(), c.navigation_plan());
    // The via-points are the scenario's whatever the seed: only timing and corrections differ.
    for (x, y) in a
        .navigation_plan()
        .iter()
        .zip(c.navigation_plan())
        .skip(1)
        .step_by(2)
    {
        assert_eq!(x.to_mm, y.to_mm);
    }
}

#[test]
fn without_via_points_the_move_is_the_straight_minimum_jerk_one() {
    let mut scenario = curved();
    scenario.operator.via_mm.clear();
    let op = operator(&scenario);
    assert!(op.navigation_plan().is_empty());
    let tl = op.timeline();
    let (home, target) = (op.home_mm(), Vector3::from(scenario.target_mm));
    let span = (tl.navigation_move_end_ms - tl.navigation_start_ms) as f64;
    for ms in (tl.navigation_start_ms..tl.navigation_move_end_ms).step_by(37) {
        let s = ctr_bench::operator::minimum_jerk((ms - tl.navigation_start_ms) as f64 / span);
        let want = home + (target - home) * s;
        assert!((op.planned_tip_mm(ms as f64 / 1000.0) - want).norm() < 1e-12);
    }
}

#[test]
fn the_circle_lies_in_the_plane_of_its_normal() {
    for normal in [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 2.0]] {
        let mut scenario = curved();
        scenario.operator.circle_normal = normal;
        let op = operator(&scenario);
        let n = Vector3::from(normal).normalize();
        let (u, v) = op.circle_plane();
        assert!(u.dot(&n).abs() < 1e-12 && v.dot(&n).abs() < 1e-12 && u.dot(&v).abs() < 1e-12);
        let tl = op.timeline();
        let target = Vector3::from(scenario.target_mm);
        let r = scenario.operator.circle_radius_mm;
        for ms in (tl.circle_start_ms..tl.end_ms).step_by(50) {
            let d = op.planned_tip_mm(ms as f64 / 1000.0) - target;
            assert!(
                d.dot(&n).abs() < 1e-9,
                "{normal:?}: off the plane by {}",
                d.dot(&n)
            );
            assert!((d.norm() - r).abs() < 1e-9);
        }
    }
    let mut bad = curved();
    bad.operator.circle_normal = [0.0; 3];
    let err = bad.validate("bad").unwrap_err().to_string();
    assert!(err.contains("operator.circle_normal"), "{err}");
    let mut crowded = curved();
    crowded.operator.via_pause_s = 2.0;
    let err = crowded.validate("crowded").unwrap_err().to_string();
    assert!(err.contains("operator.via_pause_s"), "{err}");
}
