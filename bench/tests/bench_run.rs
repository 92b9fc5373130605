//! Running the bench: output rates, stamps, events, controller tracking, and frames that show
//! the robot where the model puts it.

use std::collections::BTreeMap;
use std::path::PathBuf;

use ctr_bench::{Bench, BenchError, Output, Scenario, Scene};
use ctr_robot::{ControllerKind, ControllerSettings, JointLimits};

fn scenario(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../sample_logs/scenarios/{name}.toml"));
    let mut s = Scenario::load(path).unwrap();
    for c in &mut s.cameras {
        c.width = 160;
        c.height = 90;
    }
    s
}

fn bench(s: &Scenario, kind: ControllerKind) -> Bench {
    let tube_set = s.load_tube_set(&s.name).unwrap();
    let settings = ControllerSettings::paper(&s.tube_set, tube_set.len());
    Bench::new(s, &tube_set, kind, settings).unwrap()
}

fn kind(o: &Output) -> &'static str {
    match o {
        Output::Stylus(_) => "stylus",
        Output::Button(_) => "button",
        Output::TipCommand(_) => "tip_command",
        Output::JointCommand(_) => "joint_command",
        Output::ControllerStep(_) => "controller_step",
        Output::EmPose(_) => "em_pose",
        Output::EmSample(_) => "em_sample",
        Output::Backbone(_) => "backbone",
        Output::DesiredShape(_) => "desired_shape",
        Output::Event(_) => "event",
        Output::CameraInfo(..) => "camera_info",
        Output::Calibration(..) => "calibration",
        Output::Tf(_) => "tf",
        Output::Frame(_) => "frame",
    }
}

#[test]
fn the_first_three_seconds_come_at_the_right_rates() {
    let s = scenario("target1");
    let mut b = bench(&s, ControllerKind::QpShape);
    let epoch = 1_700_000_000_000_000_000;
    b.set_epoch_nanos(epoch);
    let statics = b.static_outputs(epoch);
    assert_eq!(
        statics.iter().filter(|o| kind(o) == "camera_info").count(),
        2
    );
    assert_eq!(
        statics.iter().filter(|o| kind(o) == "calibration").count(),
        2
    );
    match statics.last() {
        Some(Output::Tf(tf)) => {
            let children: Vec<&str> = tf
                .transforms
                .iter()
                .map(|t| t.child_frame_id.as_str())
                .collect();
            assert_eq!(
                children,
                ["cam_yz_optical", "cam_xz_optical", "stylus", "em"]
            );
        }
        other => panic!("{other:?}"),
    }

    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut events = Vec::new();
    let (mut max_tip_m, mut sum_tip_m, mut steps) = (0.0f64, 0.0, 0);
    let mut max_em_dev_m = 0.0f64;
    let mut frames_per_camera = [0usize; 2];
    let mut rendered = 0;
    for expected_ms in 0..=3000u64 {
        let tick = b.tick().unwrap().unwrap();
        let (mut em_tip, mut model_tip) = (None, None);
        assert_eq!(tick.time_nanos, expected_ms * 1_000_000);
        for o in &tick.outputs {
            *counts.entry(kind(o)).or_default() += 1;
            match o {
                Output::Stylus(st) => {
                    assert_eq!(st.header.stamp.to_nanos(), epoch + tick.time_nanos)
                }
                Output::Event(e) => events.push((expected_ms, e.event.clone(), e.detail.clone())),
                Output::ControllerStep(c) => {
                    assert_eq!(c.controller, "qp-shape");
                    assert!(!c.status.starts_with("error"), "{}", c.status);
                    max_tip_m = max_tip_m.max(c.tip_error);
                    sum_tip_m += c.tip_error;
                    steps += 1;
                }
                Output::JointCommand(j) => {
                    assert_eq!(j.name, ["l1", "l2", "l3", "a1", "a2", "a3"]);
                    // Metres: l1 near 45 mm.
                    assert!(j.position[0] > 0.02 && j.position[0] < 0.1);
                }
                Output::Backbone(p) => {
                    let tip = p.poses.last().unwrap().pose.position;
                    model_tip = Some([tip.x, tip.y, tip.z]);
                }
                Output::EmSample(e) => {
                    assert_eq!((e.status, e.header.frame_id.as_str()), (0, "robot"));
                    assert!(e.rms_error > 0.0 && e.rms_error < 0.001);
                }
                Output::EmPose(p) => {
                    em_tip = Some([p.pose.position.x, p.pose.position.y, p.pose.position.z])
                }
                Output::Frame(f) => {
                    frames_per_camera[f.camera] += 1;
                    assert_eq!(f.time_nanos, tick.time_nanos);
                    assert_eq!(f.stamp_nanos, epoch + tick.time_nanos);
                    let inserted = expected_ms >= 1000;
                    assert_eq!(
                        matches!(f.scene, Scene::Robot(_)),
                        inserted,
                        "{expected_ms}"
                    );
                    if let Scene::Robot(backbone) = &f.scene {
                        let cam = &b.cameras()[f.camera].model;
                        for (x, y) in cam.project_backbone(backbone) {
                            assert!(
                                cam.in_image(x, y),
                                "{} at {expected_ms} ms: {x} {y}",
                                cam.name
                            );
                        }
                    }
                    if expected_ms % 1000 == 0 {
                        let jpeg = b.cameras()[f.camera]
                            .render_jpeg(&f.scene, f.frame_index)
                            .unwrap();
                        assert!(jpeg.len() > 1000);
                        rendered += 1;
                    }
                }
                _ => {}
            }
        }
        if let (Some(e), Some(m)) = (em_tip, model_tip) {
            // The EM sample and the backbone of the same tick: only the tracker's noise apart.
            let d = ((e[0] - m[0]).powi(2) + (e[1] - m[1]).powi(2) + (e[2] - m[2]).powi(2)).sqrt();
            max_em_dev_m = max_em_dev_m.max(d);
        }
    }
    let expect = [
        ("stylus", 3001),
        ("button", 2),
        ("joint_command", 2001),
        ("controller_step", 201),
        ("tip_command", 201),
        ("desired_shape", 11),
        ("em_pose", 81),
        ("em_sample", 81),
        ("backbone", 21),
        ("frame", 62),
    ];
    for (k, n) in expect {
        assert_eq!(counts.get(k).copied().unwrap_or(0), n, "{k}");
    }
    assert_eq!(frames_per_camera, [31, 31]);
    assert_eq!(rendered, 8);
    let names: Vec<&str> = events.iter().map(|(_, n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "background_start",
            "insertion",
            "calibration_start",
            "calibration_point",
            "calibration_point"
        ]
    );
    assert_eq!(events[1].0, 1000);
    assert_eq!(events[2].0, 1500);
    assert_eq!(events[3].0, 2000);
    assert!(
        events[3].2.starts_with("{\"index\": 0, \"point_mm\": ["),
        "{}",
        events[3].2
    );
    let mean_tip_mm = sum_tip_m / steps as f64 * 1e3;
    println!(
        "first 3 s: controller max tip error {:.3} mm, mean {mean_tip_mm:.3} mm; EM vs model tip {:.3} mm",
        max_tip_m * 1e3,
        max_em_dev_m * 1e3
    );
    assert!(max_tip_m < 1.0e-3, "max tip error {} mm", max_tip_m * 1e3);
    assert!(mean_tip_mm < 0.1);
    assert!(
        max_em_dev_m > 0.0 && max_em_dev_m < 0.6e-3,
        "5 sigma of 0.1 mm per axis"
    );
}

#[test]
fn a_whole_session_runs_its_phases_in_order_and_tracks_the_target() {
    let s = scenario("target2");
    for controller in [ControllerKind::Dls, ControllerKind::QpShape] {
        let mut b = bench(&s, controller);
        let tl = b.timeline().clone();
        let limits = JointLimits::new(&s.load_tube_set("t").unwrap());
        let mut events = Vec::new();
        let mut ticks = 0u64;
        let (mut nav_max, mut man_max) = (0.0f64, 0.0f64);
        let mut frames = 0;
        while let Some(tick) = b.tick().unwrap() {
            ticks += 1;
            let t_ms = tick.time_nanos / 1_000_000;
            for o in tick.outputs {
                match o {
                    Output::Event(e) => events.push(e.event),
                    Output::ControllerStep(c) => {
                        if t_ms >= tl.manipulation_start_ms {
                            man_max = man_max.max(c.tip_error);
                        } else if t_ms >= tl.navigation_start_ms {
                            nav_max = nav_max.max(c.tip_error);
                        } else {
                            assert!(t_ms < tl.calibration_end_ms, "no steps while homing");
                        }
                    }
                    Output::JointCommand(j) => {
                        let q: Vec<f64> = j
                            .position
                            .iter()
                            .enumerate()
                            .map(|(k, v)| if k < 3 { v * 1e3 } else { *v })
                            .collect();
                        limits.check(&q).unwrap();
                        if t_ms == tl.navigation_start_ms {
                            for (a, b) in q.iter().zip(&s.q_init) {
                                assert!((a - b).abs() < 1e-9, "homed to q_init");
                            }
                        }
                    }
                    Output::Frame(_) => frames += 1,
                    _ => {}
                }
            }
        }
        assert!(b.tick().unwrap().is_none());
        assert_eq!(ticks, b.duration_nanos() / 1_000_000 + 1);
        assert_eq!(b.duration_nanos(), 20_500_000_000);
        assert_eq!(frames, 2 * 206);
        let mut expected = vec!["background_start", "insertion", "calibration_start"];
        expected.extend(["calibration_point"; 8]);
        expected.extend([
            "calibration_end",
            "navigation_start",
            "manipulation_start",
            "session_end",
        ]);
        assert_eq!(events, expected);
        println!(
            "{}: max tip error navigation {:.3} mm, manipulation {:.3} mm",
            controller.key(),
            nav_max * 1e3,
            man_max * 1e3
        );
        assert!(nav_max < 0.5e-3 && man_max < 0.5e-3);
    }
}

#[test]
fn a_q_init_outside_the_limits_names_the_field() {
    let mut s = scenario("target1");
    s.q_init = vec![45.0, 45.0, 25.0, 0.0, 0.0, 0.0];
    let tube_set = s.load_tube_set("t").unwrap();
    let err = Bench::new(
        &s,
        &tube_set,
        ControllerKind::Dls,
        ControllerSettings::paper("1", 3),
    )
    .unwrap_err();
    match err {
        BenchError::BadScenario { field, .. } => assert_eq!(field, "q_init"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn benches_and_cameras_can_move_to_other_threads() {
    fn send<T: Send>() {}
    fn sync<T: Send + Sync>() {}
    send::<Bench>();
    sync::<ctr_bench::SimCamera>();
    sync::<ctr_bench::FrameRequest>();
}

#[test]
fn calibration_points_are_spread_out_and_not_coplanar() {
    for name in ["target1", "target2"] {
        let s = scenario(name);
        let b = bench(&s, ControllerKind::Dls);
        let tube_set = s.load_tube_set(name).unwrap();
        let points = ctr_bench::calibration::calibration_points(
            b.model(),
            &JointLimits::new(&tube_set),
            &s.q_init,
            &s.calibration,
            s.seed,
            name,
        )
        .unwrap();
        assert_eq!(points.len(), 8);
        let spread = ctr_bench::calibration::smallest_spread_mm(&points);
        let closest = points
            .iter()
            .enumerate()
            .flat_map(|(i, p)| points[i + 1..].iter().map(move |q| (p - q).norm()))
            .fold(f64::MAX, f64::min);
        println!(
            "{name}: calibration points {spread:.2} mm RMS off their best plane, closest pair {closest:.2} mm"
        );
        assert!(spread > 3.0 && closest > 5.0);
        // The same points as the operator visits.
        assert_eq!(points, b.operator().calibration_points_mm());
    }
}

#[test]
fn lower_stylus_and_command_rates_record_every_nth_sample_with_its_velocity() {
    let mut s = scenario("target1");
    s.operator.stylus_rate_hz = 250.0;
    s.controller.command_rate_hz = 200.0;
    s.validate("rates").unwrap();
    let mut b = bench(&s, ControllerKind::QpShape);
    let mut stylus_ms = Vec::new();
    let mut commands: Vec<(u64, Vec<f64>, Vec<f64>)> = Vec::new();
    for _ in 0..=3000u64 {
        let tick = b.tick().unwrap().unwrap();
        let t_ms = tick.time_nanos / 1_000_000;
        for o in &tick.outputs {
            match o {
                Output::Stylus(_) => stylus_ms.push(t_ms),
                Output::JointCommand(j) => {
                    commands.push((t_ms, j.position.clone(), j.velocity.clone()));
                }
                _ => {}
            }
        }
    }
    assert_eq!(stylus_ms, (0..=3000).step_by(4).collect::<Vec<u64>>());
    let insertion = b.timeline().insertion_ms;
    let want: Vec<u64> = (insertion..=3000).filter(|t| t % 5 == 0).collect();
    assert_eq!(commands.iter().map(|c| c.0).collect::<Vec<_>>(), want);
    // Velocity over the 5 ms since the previous recorded command.
    for w in commands.windows(2) {
        for k in 0..6 {
            let v = (w[1].1[k] - w[0].1[k]) / 0.005;
            assert!(
                (w[1].2[k] - v).abs() < 1e-9 * v.abs().max(1.0),
                "{k}: {} vs {v}",
                w[1].2[k]
            );
        }
    }
    let mut bad = scenario("target1");
    bad.operator.stylus_rate_hz = 300.0;
    let err = bad.validate("bad").unwrap_err().to_string();
    assert!(err.contains("operator.stylus_rate_hz"), "{err}");
}
