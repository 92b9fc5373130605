//! The clutch and the joint limits of the loop in `ctr-record session`, between the same two
//! independent Cyclone DDS peers as `record_control` (`ctr_tests::control_loop`): a stylus
//! with its grey button as the clutch, and a motor node.
//!
//! The script: the stylus moves 20 mm with the clutch released (the tip must not move), then
//! with it held (the tip follows, scaled), released again while it moves 30 mm up (held), then
//! held while it pulls 300 mm up, far out of the workspace (every command stays inside the
//! joint limits, at the motor node too).

use ctr_formats::SessionReader;
use ctr_formats::msgs::{JointState, LoopStep, PointStamped};
use ctr_robot::{JointLimits, Model, TubeSet};
use ctr_tests::python::reference_python;
use ctr_tests::scratch_dir;
use nalgebra::Vector3;

use crate::record_control::q_of;
use serde_json::{Value, json};

/// The stylus (mm, stylus frame) at `t` s of the script.
fn stylus_mm(t: f64) -> Vector3<f64> {
    let ramp = |from: f64, to: f64| ((t - from) / (to - from)).clamp(0.0, 1.0);
    Vector3::new(100.0, -20.0, 30.0)
        + Vector3::new(20.0, 0.0, 0.0) * ramp(0.5, 1.5)
        + Vector3::new(-10.0, 10.0, 5.0) * ramp(2.0, 3.5)
        + Vector3::new(0.0, 0.0, 30.0) * ramp(4.0, 4.5)
        + Vector3::new(0.0, 0.0, 300.0) * ramp(5.5, 8.0)
}

#[test]
fn the_clutch_holds_the_tip_and_a_path_out_of_the_workspace_stays_inside_the_limits() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_clutch");
    reference_python().unwrap_or_else(|e| panic!("{e}"));
    let domain = 100 + (std::process::id() + 97) % 120;
    let omni: Vec<Value> = (0..9000)
        .map(|i| {
            let t = f64::from(i) * 1e-3;
            let p = stylus_mm(t) * 1e-3;
            json!([t, p.x, p.y, p.z, 0.0, 0.0, 0.0, 1.0])
        })
        .collect();
    // Grey held over [1.7, 3.7) and from 5.0 on; the white button is never pressed.
    let button = json!([[0.0, 0, 0], [1.7, 1, 0], [3.7, 0, 0], [5.0, 1, 0]]);
    let joint: Vec<Value> = (0..90)
        .map(|i| json!([f64::from(i) * 0.1, 0.045, 0.035, 0.025, 0.0, 0.0, 0.0]))
        .collect();
    let script = dir.join("play.json");
    std::fs::write(
        &script,
        json!({"omni": omni, "joint": joint, "button": button}).to_string(),
    )
    .unwrap();
    let source = |topic: &str, ty: &str| {
        format!(
            "[[source]]\nkind = \"ros2\"\ntopic = \"{topic}\"\ntype = \"{ty}\"\ndomain_id = {domain}\n\n"
        )
    };
    let config = format!(
        "[session]\noperator = \"rehearsal\"\nphantom = \"none\"\ntarget = \"path\"\n\n{}{}{}\
         [control]\ncontroller = \"qp-shape\"\nstylus_topic = \"/phantom/state\"\nrate_hz = \
         50\nq_init = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0]\nclutch_button = \"grey\"\n\
         clutch_topic = \"/phantom/button\"\nmax_speed = [200, 200, 200, 100, 100, 100]\n",
        source("/phantom/state", "omni_msgs/msg/OmniState"),
        source("/phantom/button", "omni_msgs/msg/OmniButtonEvent"),
        source("/ctr/joint_state", "sensor_msgs/msg/JointState"),
    );
    let run = ctr_tests::control_loop::drive(&dir, domain, &config, &script);

    let reader = SessionReader::open(&run.out).unwrap();
    let tips = reader.decoded::<PointStamped>("/ctr/tip_command").unwrap();
    let steps = reader.decoded::<LoopStep>("/ctr/loop_step").unwrap();
    let commands = reader.decoded::<JointState>("/ctr/joint_command").unwrap();
    assert_eq!(tips.len(), steps.len());
    let at = |t: f64| run.at_nanos + (t * 1e9) as u64;
    let mm = |p: &PointStamped| Vector3::new(p.point.x, p.point.y, p.point.z) * 1e3;
    let window = |from: f64, to: f64| {
        tips.iter()
            .zip(&steps)
            .filter(move |(p, _)| p.log_time_nanos >= at(from) && p.log_time_nanos < at(to))
    };
    let tip_at = |t: f64| {
        let k = tips.partition_point(|p| p.log_time_nanos < at(t));
        mm(&tips[k.min(tips.len() - 1)].msg)
    };
    let model = Model::new(TubeSet::builtin("1").unwrap(), Default::default()).unwrap();
    let home = model
        .shape(&[45.0, 35.0, 25.0, 0.0, 0.0, 0.0], None, &[])
        .unwrap()
        .tip_mm;

    // Released while the stylus moves 20 mm: held at home, each step saying why.
    let released: Vec<_> = window(0.3, 1.6).collect();
    assert!(released.len() > 50, "{}", released.len());
    for (p, s) in &released {
        assert!((mm(&p.msg) - home).norm() < 1e-9, "{}", mm(&p.msg));
        assert_eq!(s.msg.hold, "clutch");
    }
    // Held: the motion after the press, scaled 1:5 in x-y and 1:1 in z.
    let moved = tip_at(3.6) - home;
    let want = Vector3::new(-2.0, 2.0, 5.0);
    assert!((moved - want).norm() < 0.05, "{moved} vs {want}");
    assert!(window(2.2, 3.4).all(|(_, s)| s.msg.hold.is_empty()));
    // Released again while the stylus rises 30 mm: held where it was.
    let second: Vec<_> = window(3.8, 4.9).collect();
    assert!(second.len() > 40);
    for (p, s) in &second {
        assert!((mm(&p.msg) - (home + want)).norm() < 0.05);
        assert_eq!(s.msg.hold, "clutch");
    }
    // Held again: 300 mm up from there, out of the workspace.
    let end = tip_at(9.0);
    assert!(
        (end - (home + want + Vector3::new(0.0, 0.0, 300.0))).norm() < 0.05,
        "{end}"
    );

    // Every command inside the limits, in the file and at the motor node, though the tip
    // command is far outside the workspace.
    let limits = JointLimits::new(&TubeSet::builtin("1").unwrap());
    for c in &commands {
        limits.check(&q_of(&c.msg.position)).unwrap();
    }
    let received = run.received["messages"].as_array().unwrap();
    assert!(received.len() > 300, "{}", received.len());
    for r in received {
        let position: Vec<f64> = r["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        limits.check(&q_of(&position)).unwrap();
    }
    let last = q_of(&commands.last().unwrap().msg.position);
    let reached = model.shape(&last, None, &[]).unwrap().tip_mm;
    eprintln!(
        "out of the workspace: tip command {:.1} mm above the last command's tip; last joints {last:?}",
        end.z - reached.z
    );
    assert!((end - reached).norm() > 100.0, "{reached} vs {end}");
    let stats = reader.recording_stats().unwrap().unwrap();
    assert!(
        stats.faults.get("control.clutch").copied().unwrap_or(0) > 80,
        "{stats:?}"
    );
}
