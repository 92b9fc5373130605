//! The live loop's step (`ctr_record::control::LiveController`) on scripted stylus paths, no
//! I/O: the joint commands, put through the kinematics, bring the tip to the scaled stylus path;
//! a stalled stylus and a released clutch hold the command; a path that leaves the workspace
//! keeps every command inside the joint limits and the speed limits.

use ctr_formats::msgs::JointState;
use ctr_record::control::{LiveController, LiveSettings, TeleopSettings};
use ctr_robot::{ControllerKind, JointLimits, TubeSet};
use nalgebra::Vector3;

const Q_INIT: [f64; 6] = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0];
const MS: u64 = 1_000_000;

fn controller(kind: ControllerKind, teleop: TeleopSettings) -> (LiveController, TubeSet) {
    controller_with(kind, teleop, None)
}

fn controller_with(
    kind: ControllerKind,
    teleop: TeleopSettings,
    max_speed: Option<Vec<f64>>,
) -> (LiveController, TubeSet) {
    let tubes = TubeSet::builtin("1").unwrap();
    let mut s = LiveSettings::new(kind, "1", 3);
    s.rate_hz = 20.0;
    s.teleop = teleop;
    s.max_speed = max_speed;
    // The machine is shared: an overrun must not change what the test sees.
    s.hold_on_overrun = false;
    (LiveController::new(&tubes, &Q_INIT, s).unwrap(), tubes)
}

/// Joints (mm, rad) of a joint command (m, rad).
fn q_of(m: &JointState) -> Vec<f64> {
    m.position
        .iter()
        .enumerate()
        .map(|(k, v)| if k < 3 { v * 1e3 } else { *v })
        .collect()
}

fn tip(c: &LiveController, q: &[f64]) -> Vector3<f64> {
    c.model().shape(q, None, &[]).unwrap().tip_mm
}

#[test]
fn the_tip_follows_the_scaled_stylus_path() {
    // Motors fast enough for what the controllers ask (they turn a tube by up to 0.8 rad in
    // one step): the speed limits do not bind here (the next test is about them).
    let fast = Some(vec![200.0, 200.0, 200.0, 100.0, 100.0, 100.0]);
    for kind in [ControllerKind::QpShape, ControllerKind::Dls] {
        let (mut c, _) = controller_with(kind, TeleopSettings::default(), fast.clone());
        let home = tip(&c, &Q_INIT);
        // Towards target 1 of the bundled sessions, as its operator goes: 7.5, -5 and 8 mm of
        // stylus over 4 s at 20 Hz, 1.5, -1 and 8 mm of tip (1:5 in x-y, 1:1 in z).
        let mut worst: f64 = 0.0;
        for k in 0..=80u64 {
            let t = k * 50 * MS;
            let f = k as f64 / 80.0;
            let stylus = Vector3::new(100.0 + 7.5 * f, -20.0 - 5.0 * f, 30.0 + 8.0 * f);
            let step = c.step(t, Some((t, stylus)), false);
            assert_eq!(step.hold, None, "{kind:?} step {k}");
            let want = home + Vector3::new(1.5 * f, -f, 8.0 * f);
            let commanded = step.tip_command.point;
            assert!(
                (Vector3::new(commanded.x, commanded.y, commanded.z) * 1e3 - want).norm() < 1e-9
            );
            let reached = tip(&c, &q_of(&step.joint_command));
            worst = worst.max((reached - want).norm());
            assert_eq!(step.slowed_by, None);
            assert!(step.controller_step.is_some());
            assert_eq!(step.desired_shape.is_some(), k % 4 == 0, "5 Hz of 20");
        }
        // What the bundled scenarios hold the controllers to on such paths: below 0.5 mm.
        assert!(worst < 0.5, "{kind:?}: {worst} mm");
    }
}

#[test]
fn a_stalled_stylus_and_a_released_clutch_hold_the_command() {
    let (mut c, _) = controller(ControllerKind::QpShape, TeleopSettings::default());
    for k in 0..5u64 {
        let t = k * 50 * MS;
        c.step(t, Some((t, Vector3::new(k as f64, 0.0, 0.0))), false);
    }
    let q = c.q().to_vec();
    // The last sample was at 200 ms; 300 ms on it is stalled.
    let step = c.step(
        300 * MS,
        Some((200 * MS, Vector3::new(50.0, 0.0, 0.0))),
        false,
    );
    assert_eq!(step.hold.as_deref(), Some("stalled"));
    assert!(step.controller_step.is_none());
    assert_eq!(c.q(), q.as_slice());
    assert_eq!(q_of(&step.joint_command), q);
    assert!(step.joint_command.velocity.iter().all(|v| *v == 0.0));
    assert_eq!(c.holds()["stalled"], 1);

    let teleop = TeleopSettings {
        clutch: true,
        ..TeleopSettings::default()
    };
    let (mut c, _) = controller(ControllerKind::QpShape, teleop);
    for k in 0..20u64 {
        let t = k * 50 * MS;
        let step = c.step(t, Some((t, Vector3::new(2.0 * k as f64, 0.0, 0.0))), false);
        assert_eq!(step.hold.as_deref(), Some("clutch"));
    }
    assert_eq!(c.q(), Q_INIT.as_slice());
    // Held: motion from where the stylus is then.
    let step = c.step(
        1000 * MS,
        Some((1000 * MS, Vector3::new(40.0, 0.0, 0.0))),
        true,
    );
    assert_eq!(step.hold, None);
    let step = c.step(
        1050 * MS,
        Some((1050 * MS, Vector3::new(41.0, 0.0, 0.0))),
        true,
    );
    assert!((step.tip_command.point.x * 1e3 - (tip(&c, &Q_INIT).x)).abs() < 0.3);
}

#[test]
fn a_path_out_of_the_workspace_keeps_every_command_inside_the_limits() {
    let (mut c, tubes) = controller(ControllerKind::QpShape, TeleopSettings::default());
    let limits = JointLimits::new(&tubes);
    let mut last = Q_INIT.to_vec();
    // 300 mm up the stylus's z in 3 s: far beyond what the tubes reach, and fast.
    for k in 0..=60u64 {
        let t = k * 50 * MS;
        let stylus = Vector3::new(0.0, 0.0, 300.0 * k as f64 / 60.0);
        let step = c.step(t, Some((t, stylus)), false);
        let q = q_of(&step.joint_command);
        limits.check(&q).unwrap();
        for (j, (a, b)) in q.iter().zip(&last).enumerate() {
            let max = if j < 3 { 10.0 } else { 1.0 } * 0.05;
            assert!(
                (a - b).abs() <= max + 1e-9,
                "step {k} joint {j}: {b} -> {a}"
            );
        }
        last = q;
    }
    // The speed limit was what held it back.
    assert!(
        c.holds().get("slowed").copied().unwrap_or(0) > 0,
        "{:?}",
        c.holds()
    );
}
