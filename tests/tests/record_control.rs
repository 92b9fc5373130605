//! The controller in the loop of `ctr-record session` (`[control]`), between two independent
//! peers: a Cyclone DDS publisher (`tests/py/ros2_peer.py --play`) moves the stylus along a
//! scripted path and then stops, and a Cyclone DDS subscriber (`tests/py/ros2_sub.py`) takes
//! the joint commands as a motor node would. The commands it gets are the ones the file
//! records; put through the kinematics they bring the tip to the scaled stylus path; the
//! stylus's silence before and after holds the robot; Ctrl-C stops the sending with the file.

use ctr_formats::SessionReader;
use ctr_formats::msgs::{JointState, PointStamped};
use ctr_robot::{Model, TubeSet};
use ctr_tests::python::reference_python;
use ctr_tests::scratch_dir;
use nalgebra::Vector3;
use serde_json::{Value, json};

/// Joints (mm, rad) of a joint command's positions (m, rad).
pub fn q_of(position: &[f64]) -> Vec<f64> {
    position
        .iter()
        .enumerate()
        .map(|(k, v)| if k < 3 { v * 1e3 } else { *v })
        .collect()
}

#[test]
fn the_loop_drives_a_cyclone_dds_motor_node_along_the_scaled_stylus_path() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_control");
    reference_python().unwrap_or_else(|e| panic!("{e}"));
    let domain = 100 + (std::process::id() + 23) % 120;
    // The stylus: still for 0.5 s, then 7.5, -5 and 8 mm over 3.5 s (1.5, -1 and 8 mm of tip
    // at 1:5 and 1:1), still for 0.5 s, then silent.
    let start_mm = Vector3::new(100.0, -20.0, 30.0);
    let travel_mm = Vector3::new(7.5, -5.0, 8.0);
    let omni: Vec<Value> = (0..4500)
        .map(|i| {
            let t = f64::from(i) * 1e-3;
            let f = ((t - 0.5) / 3.5).clamp(0.0, 1.0);
            let p = (start_mm + travel_mm * f) * 1e-3;
            json!([t, p.x, p.y, p.z, 0.0, 0.0, 0.0, 1.0])
        })
        .collect();
    let joint: Vec<Value> = (0..45)
        .map(|i| json!([f64::from(i) * 0.1, 0.045, 0.035, 0.025, 0.0, 0.0, 0.0]))
        .collect();
    let script = dir.join("play.json");
    std::fs::write(&script, json!({"omni": omni, "joint": joint}).to_string()).unwrap();
    let config = format!(
        "[session]\noperator = \"rehearsal\"\nphantom = \"none\"\ntarget = \"path\"\n\n\
         [[source]]\nkind = \"ros2\"\ntopic = \"/phantom/state\"\ntype = \
         \"omni_msgs/msg/OmniState\"\ndomain_id = {domain}\n\n[[source]]\nkind = \"ros2\"\n\
         topic = \"/ctr/joint_state\"\ntype = \"sensor_msgs/msg/JointState\"\ndomain_id = \
         {domain}\n\n[control]\ncontroller = \"qp-shape\"\nstylus_topic = \"/phantom/state\"\n\
         rate_hz = 50\nq_init = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0]\nscale_xy = 0.2\nscale_z = \
         1.0\n# Motors fast enough for what the controller asks (it turns a tube by up to 0.8 \
         rad in one step).\nmax_speed = [200, 200, 200, 100, 100, 100]\n"
    );

    let run = ctr_tests::control_loop::drive(&dir, domain, &config, &script);
    let (got, out) = (run.received, run.out);

    let reader = SessionReader::open(&out).unwrap();
    let meta = reader.session_metadata().unwrap().unwrap();
    assert_eq!(meta.controller, "qp-shape");
    let commands = reader.decoded::<JointState>("/ctr/joint_command").unwrap();
    let tips = reader.decoded::<PointStamped>("/ctr/tip_command").unwrap();
    assert_eq!(commands.len(), tips.len());
    // 50 Hz from the start to Ctrl-C, about 11 s.
    assert!(commands.len() > 400, "{}", commands.len());
    assert!(
        !reader
            .decoded::<ctr_formats::msgs::Path>("/ctr/desired_shape")
            .unwrap()
            .is_empty()
    );

    // The motor node got the recorded commands, in order, from when it matched to the end:
    // nothing was sent after Ctrl-C that the file does not have.
    let received = got["messages"].as_array().unwrap();
    assert!(received.len() > 400, "{}", received.len());
    let first = received[0]["stamp"].as_u64().unwrap();
    let from = commands
        .iter()
        .position(|m| m.msg.header.stamp.to_nanos() == first)
        .unwrap();
    assert_eq!(received.len(), commands.len() - from);
    for (r, m) in received.iter().zip(&commands[from..]) {
        assert_eq!(r["stamp"].as_u64(), Some(m.msg.header.stamp.to_nanos()));
        let pos: Vec<f64> = r["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(pos, m.msg.position);
    }

    // Before the stylus spoke and after it fell silent the robot held at q_init's tip; while
    // it moved, the tip commands are the scaled path, and the commands reach them.
    let model = Model::new(TubeSet::builtin("1").unwrap(), Default::default()).unwrap();
    let tip_of = |q: &[f64]| model.shape(q, None, &[]).unwrap().tip_mm;
    let home = tip_of(&[45.0, 35.0, 25.0, 0.0, 0.0, 0.0]);
    let mm = |p: &PointStamped| Vector3::new(p.point.x, p.point.y, p.point.z) * 1e3;
    assert!((mm(&tips[0].msg) - home).norm() < 1e-9);
    let last = mm(&tips.last().unwrap().msg);
    let want_end = home + Vector3::new(1.5, -1.0, 8.0);
    assert!((last - want_end).norm() < 1e-6, "{last} vs {want_end}");
    let errors: Vec<f64> = commands
        .iter()
        .zip(&tips)
        .map(|(q, t)| (tip_of(&q_of(&q.msg.position)) - mm(&t.msg)).norm())
        .collect();
    let mut sorted = errors.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let p95 = sorted[sorted.len() * 95 / 100];
    eprintln!(
        "tip error of the commands: median {median:.3} mm, p95 {p95:.3} mm, max {:.3} mm",
        sorted[sorted.len() - 1]
    );
    assert!(p95 < 0.5, "p95 {p95} mm");
    // The held end: the last command's tip where the last tip command is.
    assert!(errors.last().unwrap() < &0.5, "{:?}", errors.last());
    // The modelled backbone, every other step at 50 Hz, ends at the tip of the command sent
    // with it.
    let backbones = reader
        .decoded::<ctr_formats::msgs::Path>("/ctr/backbone")
        .unwrap();
    assert_eq!(backbones.len(), commands.len().div_ceil(2));
    for (b, c) in backbones.iter().zip(commands.iter().step_by(2)) {
        assert_eq!(b.msg.header.stamp, c.msg.header.stamp);
        let end = &b.msg.poses.last().unwrap().pose.position;
        let end_mm = Vector3::new(end.x, end.y, end.z) * 1e3;
        assert!(
            (end_mm - tip_of(&q_of(&c.msg.position))).norm() < 0.01,
            "{end_mm}"
        );
    }
    // Each step's record: timing, hold, the measured joints (the peer's, constant) against
    // the command before them.
    let loop_steps = reader
        .decoded::<ctr_formats::msgs::LoopStep>("/ctr/loop_step")
        .unwrap();
    assert_eq!(loop_steps.len(), commands.len());
    assert_eq!(loop_steps[0].msg.hold, "no_stylus");
    assert_eq!(loop_steps.last().unwrap().msg.hold, "stalled");
    let ran: Vec<_> = loop_steps
        .iter()
        .filter(|s| s.msg.hold.is_empty())
        .collect();
    assert!(ran.len() > 100, "{}", ran.len());
    assert!(
        ran.iter()
            .all(|s| s.msg.compute_time > 0.0 && s.msg.lateness >= 0.0)
    );
    assert!(
        loop_steps
            .iter()
            .all(|s| (s.msg.period - 0.02).abs() < 1e-12)
    );
    let measured = [0.045, 0.035, 0.025, 0.0, 0.0, 0.0];
    let (k, with) = loop_steps
        .iter()
        .enumerate()
        .find(|(_, s)| !s.msg.measured_minus_command.is_empty())
        .unwrap();
    assert!(k > 0);
    for (j, d) in with.msg.measured_minus_command.iter().enumerate() {
        assert!((d - (measured[j] - commands[k - 1].msg.position[j])).abs() < 1e-12);
    }
    ctr_tests::python::assert_readers_decode_all(&out);
    let stats = reader.recording_stats().unwrap().unwrap();
    assert!(
        stats.faults.get("control.no_stylus").copied().unwrap_or(0) > 0,
        "{stats:?}"
    );
    assert!(
        stats.faults.get("control.stalled").copied().unwrap_or(0) > 0,
        "{stats:?}"
    );
}
