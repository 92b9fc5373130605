//! The operator model: the phases' plan, the mapping 1:5 in x-y and 1:1 in z, reaching the
//! target in navigation and drawing the circle in manipulation.

use ctr_bench::{Operator, Scenario, Timeline};
use ctr_formats::Phase;
use nalgebra::Vector3;

fn operator(scenario: &Scenario) -> Operator {
    let points: Vec<Vector3<f64>> = (0..scenario.calibration.points)
        .map(|k| Vector3::new(f64::from(k), -2.0, 50.0 + f64::from(k)))
        .collect();
    let timeline = Timeline::new(scenario, points.len());
    Operator::new(scenario, timeline, Vector3::new(0.0, -4.24, 44.67), points)
}

fn samples(
    op: &Operator,
    from_ms: u64,
    to_ms: u64,
) -> impl Iterator<Item = (u64, Vector3<f64>)> + '_ {
    (from_ms..to_ms).map(move |t| (t, op.tip_command_mm(t as f64 / 1000.0)))
}

#[test]
fn the_mapping_scales_x_y_by_a_fifth_and_z_one_to_one() {
    let op = operator(&Scenario::default());
    let home = op.home_mm();
    let stylus = op.to_stylus_mm(&(home + Vector3::new(1.0, -2.0, 3.0)));
    assert!((stylus - Vector3::new(5.0, -10.0, 3.0)).norm() < 1e-12);
    assert!((op.to_tip_mm(&stylus) - home - Vector3::new(1.0, -2.0, 3.0)).norm() < 1e-12);
}

#[test]
fn the_operator_reaches_the_target_and_draws_the_circle() {
    let scenario = Scenario::default();
    let op = operator(&scenario);
    let tl = op.timeline().clone();
    let target = Vector3::from(scenario.target_mm);
    let bound = 0.1 + 0.3; // tremor + drift at the stylus, scaled by at most 1
    // Navigation starts at the tip at q_init and ends, held, at the target.
    let start = op.tip_command_mm(tl.navigation_start_ms as f64 / 1000.0);
    assert!((start - op.home_mm()).norm() < 1.5 * bound);
    let mut hold_max: f64 = 0.0;
    for (_, p) in samples(&op, tl.navigation_move_end_ms, tl.manipulation_start_ms) {
        hold_max = hold_max.max((p - target).norm());
    }
    assert!(
        hold_max < 1.5 * bound,
        "hold: {hold_max} mm from the target"
    );
    // Monotone approach in the plan.
    let plan: Vec<f64> = (tl.navigation_start_ms..tl.navigation_move_end_ms)
        .step_by(10)
        .map(|t| (op.planned_tip_mm(t as f64 / 1000.0) - target).norm())
        .collect();
    assert!(plan.windows(2).all(|w| w[1] <= w[0] + 1e-12));
    // The circle: radius r about the target in the plane normal to z, all the way round.
    let r = scenario.operator.circle_radius_mm;
    let mut angles = Vec::new();
    for (_, p) in samples(&op, tl.circle_start_ms, tl.end_ms) {
        let d = p - target;
        let radial = (d.x * d.x + d.y * d.y).sqrt();
        assert!((radial - r).abs() < 1.5 * bound, "radius {radial}");
        assert!(d.z.abs() < 1.5 * bound, "dz {}", d.z);
        angles.push(d.y.atan2(d.x));
    }
    let mut turned = 0.0;
    for w in angles.windows(2) {
        let mut da = w[1] - w[0];
        if da > std::f64::consts::PI {
            da -= std::f64::consts::TAU;
        } else if da < -std::f64::consts::PI {
            da += std::f64::consts::TAU;
        }
        turned += da;
    }
    assert!(
        (turned.abs() - std::f64::consts::TAU).abs() < 0.3,
        "turned {turned} rad"
    );
}

#[test]
fn calibration_visits_dwell_at_their_points() {
    let scenario = Scenario::default();
    let op = operator(&scenario);
    let tl = op.timeline().clone();
    assert_eq!(tl.visits.len(), 8);
    for (visit, point) in tl.visits.iter().zip(op.calibration_points_mm()) {
        for t in [
            visit.arrive_ms,
            (visit.arrive_ms + visit.depart_ms) / 2,
            visit.depart_ms - 1,
        ] {
            assert!((op.planned_tip_mm(t as f64 / 1000.0) - point).norm() < 1e-9);
            assert_eq!(tl.phase(t), Phase::Calibration);
        }
    }
    // Back at the start when calibration ends, held through homing.
    for t in [tl.calibration_end_ms, tl.navigation_start_ms - 1] {
        assert!((op.planned_tip_mm(t as f64 / 1000.0) - op.home_mm()).norm() < 1e-9);
    }
}

#[test]
fn the_hand_trembles_near_the_configured_frequency() {
    let mut scenario = Scenario::default();
    scenario.operator.drift_mm = 0.0;
    let op = operator(&scenario);
    // Zero crossings of the x tremor over 4 s: about 2 * 9 Hz * 4 s.
    let xs: Vec<f64> = (0..4000)
        .map(|t| op.hand_offset_mm(f64::from(t) / 1000.0).x)
        .collect();
    let crossings = xs
        .windows(2)
        .filter(|w| w[0].signum() != w[1].signum())
        .count();
    assert!((60..=85).contains(&crossings), "{crossings} crossings");
    let peak = xs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(peak > 0.08 && peak <= 0.13 + 1e-12, "peak {peak}");
    // The grey button is held from insertion until the end.
    let tl = op.timeline().clone();
    assert!(!op.grey_button(tl.insertion_ms - 1));
    assert!(op.grey_button(tl.insertion_ms) && op.grey_button(tl.end_ms - 1));
    assert!(!op.grey_button(tl.end_ms));
    let state = op.omni_state(tl.navigation_start_ms + 2000, 7);
    assert_eq!(state.header.frame_id, "stylus");
    // Metres: the stylus is within a few cm of its origin.
    assert!(state.pose.position.z.abs() < 0.05 && state.velocity.z.abs() < 0.1);
}
