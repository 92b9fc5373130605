//! Library tests of `ctr-replay bag`: the Gaussian kernel estimator against closed forms, the
//! phases and initial joints of in-memory sessions, the errors for sessions that cannot be
//! replayed, the summary's keys, and a replay of a simulated bench session that reproduces the
//! bench's own controller steps when given the bench's desired shape.

use std::io::Cursor;
use std::path::Path;

use ctr_bench::motion::Smoother;
use ctr_bench::{Bench, Output, Scenario};
use ctr_formats::events::Phase;
use ctr_formats::msgs::{ControllerStep, Header, JointState, Point, PointStamped, SessionEvent};
use ctr_formats::{SessionMetadata, SessionReader, SessionWriter, WriteSettings, topics};
use ctr_replay::ReplayError;
use ctr_replay::bag::phases::PhaseTimeline;
use ctr_replay::bag::run::{RunSetup, Waypoint, run_controller};
use ctr_replay::bag::smoothing::{DesiredMode, KernelSmoother};
use ctr_replay::bag::{BagConfig, InputOptions, Session, run_bag};
use ctr_replay::error::Remedy;
use ctr_robot::{ControllerKind, ControllerSettings, JointLimits, Model, TubeSet};
use nalgebra::Vector3;

const EPOCH_NANOS: u64 = 1_700_000_000_000_000_000;
const MS: u64 = 1_000_000;

fn smooth(bandwidth_mm: f64, points: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    DesiredMode::Smoothed { bandwidth_mm }
        .desired_points(points)
        .unwrap()
}

/// Commands along a wavy path whose z goes back and forth.
fn wavy(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 0.1;
            Vector3::new(
                3.0 * t.sin(),
                2.0 * (1.3 * t).cos(),
                40.0 + 8.0 * (0.4 * t).sin(),
            )
        })
        .collect()
}

#[test]
fn kernel_estimator_closed_forms() {
    // Constant x and y: the estimate is that constant, whatever z does; z is kept.
    let constant: Vec<_> = wavy(200)
        .iter()
        .map(|p| Vector3::new(1.5, -2.0, p.z))
        .collect();
    for (s, p) in smooth(5.0, &constant).iter().zip(&constant) {
        assert!((s.x - 1.5).abs() < 1e-12 && (s.y + 2.0).abs() < 1e-12);
        assert_eq!(s.z, p.z);
    }
    // A single point is its own estimate.
    let one = [Vector3::new(0.3, 0.4, 50.0)];
    assert_eq!(smooth(5.0, &one), one.to_vec());
    // An infinite bandwidth weighs every command alike: the running mean of x and y.
    let points = wavy(100);
    let mut sum = Vector3::zeros();
    for (k, (s, p)) in smooth(f64::INFINITY, &points)
        .iter()
        .zip(&points)
        .enumerate()
    {
        sum += p;
        let mean = sum / (k + 1) as f64;
        assert!(
            (s.x - mean.x).abs() < 1e-12 && (s.y - mean.y).abs() < 1e-12,
            "{k}"
        );
        assert_eq!(s.z, p.z);
    }
    // A huge finite bandwidth tends to the same.
    let big = smooth(1e6, &points);
    assert!((big[99].x - sum.x / 100.0).abs() < 1e-9);
    // Bad bandwidths are refused.
    for bad in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            KernelSmoother::new(bad),
            Err(ReplayError::BadSetting { .. })
        ));
    }
    // Raw mode passes the commands through.
    assert_eq!(DesiredMode::Raw.desired_points(&points).unwrap(), points);
}

#[test]
fn kernel_estimator_is_causal_and_matches_the_full_sum() {
    let points = wavy(400);
    let lambda = 5.0;
    let all = smooth(lambda, &points);
    // Causal: the estimate at k depends on the commands up to k only.
    let prefix = smooth(lambda, &points[..150]);
    assert_eq!(&all[..150], &prefix[..]);
    // The Nadaraya–Watson sum over every earlier command (no cut-off), within the cut-off's
    // bound: weights beyond 4 λ are below exp(-8) of the command's own.
    for k in [0, 1, 37, 150, 399] {
        let (mut w, mut x, mut y) = (0.0, 0.0, 0.0);
        for p in &points[..=k] {
            let u = (points[k].z - p.z) / lambda;
            let kw = (-0.5 * u * u).exp();
            w += kw;
            x += kw * p.x;
            y += kw * p.y;
        }
        let spread = 6.0; // |x|, |y| <= 3: a left-out weight moves the mean by at most this much
        let bound = spread * (-8.0f64).exp() * k as f64;
        assert!((all[k].x - x / w).abs() <= bound + 1e-12, "x at {k}");
        assert!((all[k].y - y / w).abs() <= bound + 1e-12, "y at {k}");
    }
    let mut s = KernelSmoother::new(lambda).unwrap();
    assert!(s.is_empty());
    let nan = Vector3::new(f64::NAN, 0.0, 1.0);
    assert!(s.push(nan).x.is_nan());
    assert!(s.is_empty(), "a non-finite command is not kept");
}

/// A small session file in memory.
#[derive(Clone, Copy)]
struct Synthetic {
    events: bool,
    tube_set: bool,
    tips: bool,
}

/// 1 s of settle, calibration at 1 s, navigation at 2 s, manipulation at 3 s, end at 4 s;
/// commands every 10 ms from 0.5 s, joint commands every 1 ms (l1 moves during calibration,
/// is back at 45 mm at 2 s).
fn synthetic(s: Synthetic) -> SessionReader {
    let mut w = SessionWriter::new(Cursor::new(Vec::new()), &WriteSettings::default()).unwrap();
    let tube_set = TubeSet::builtin("1").unwrap();
    let metadata = SessionMetadata {
        session_id: "synthetic".into(),
        controller: "qp-shape".into(),
        tube_set: if s.tube_set {
            tube_set.to_toml()
        } else {
            String::new()
        },
        start_time_nanos: EPOCH_NANOS,
        ..Default::default()
    };
    w.write_metadata(ctr_formats::SESSION_METADATA, &metadata.to_entries())
        .unwrap();
    let ev = w
        .add_channel::<SessionEvent>(topics::SESSION_EVENT)
        .unwrap();
    let tip = w.add_channel::<PointStamped>(topics::TIP_COMMAND).unwrap();
    let joints = w.add_channel::<JointState>(topics::JOINT_COMMAND).unwrap();
    let events = [
        (0, "background_start"),
        (500, "insertion"),
        (1000, "calibration_start"),
        (1500, "calibration_end"),
        (2000, "navigation_start"),
        (3000, "manipulation_start"),
        (4000, "session_end"),
    ];
    for t_ms in 500..4000u64 {
        let t = EPOCH_NANOS + t_ms * MS;
        if s.events {
            for (_, name) in events.iter().filter(|(te, _)| *te == t_ms) {
                let msg = SessionEvent {
                    header: Header::new(t, ""),
                    event: (*name).into(),
                    detail: "{}".into(),
                };
                w.write(ev, t, t, &msg).unwrap();
            }
        }
        let l1 = if (1000..1500).contains(&t_ms) {
            50.0
        } else {
            45.0
        };
        let js = JointState {
            header: Header::new(t, ""),
            name: topics::JOINT_NAMES.map(String::from).to_vec(),
            position: vec![l1 * 1e-3, 0.035, 0.025, 0.0, 0.0, 0.0],
            ..Default::default()
        };
        w.write(joints, t, t, &js).unwrap();
        if s.tips && t_ms % 10 == 0 {
            let x = (t_ms as f64 - 2000.0).max(0.0) * 1e-6;
            let msg = PointStamped {
                header: Header::new(t, "robot"),
                point: Point {
                    x,
                    y: -0.004,
                    z: 0.044,
                },
            };
            w.write(tip, t, t, &msg).unwrap();
        }
    }
    let (_, cursor) = w.finish_into_inner().unwrap();
    SessionReader::from_bytes("synthetic.mcap", cursor.into_inner()).unwrap()
}

const ALL: Synthetic = Synthetic {
    events: true,
    tube_set: true,
    tips: true,
};

#[test]
fn phases_select_the_commands_and_the_initial_joints() {
    let reader = synthetic(ALL);
    let file = Path::new("synthetic.mcap");
    let session = Session::from_reader(&reader, file, &InputOptions::default()).unwrap();
    // Navigation and manipulation: commands from 2 s to 3.99 s, phases from the events.
    assert_eq!(session.commands.len(), 200);
    assert_eq!(session.commands[0].log_time_nanos, EPOCH_NANOS + 2000 * MS);
    assert!(
        session.commands[..100]
            .iter()
            .all(|c| c.phase == Phase::Navigation)
    );
    assert!(
        session.commands[100..]
            .iter()
            .all(|c| c.phase == Phase::Manipulation)
    );
    assert_eq!(session.commands_by_phase[&Phase::Settle], 50);
    assert_eq!(session.commands_by_phase[&Phase::Calibration], 50);
    assert_eq!(session.commands_by_phase[&Phase::Homing], 50);
    // The joint command at navigation start, not the calibration's or the first.
    let q = &session.q_init.0;
    assert!(
        (q[0] - 45.0).abs() < 1e-9 && (q[1] - 35.0).abs() < 1e-9,
        "{q:?}"
    );
    assert!(session.q_init.1.contains(topics::JOINT_COMMAND));
    assert!((session.commands[0].point_mm - Vector3::new(0.0, -4.0, 44.0)).norm() < 1e-12);
    assert_eq!(session.tube_set.1, "session");
    assert_eq!(session.settings.1, "paper");
    assert!(session.truncation.is_none() && session.warnings.is_empty());

    // Calibration alone: its commands, and the joint command then (l1 = 50 mm).
    let options = InputOptions {
        phases: vec![Phase::Calibration],
        ..Default::default()
    };
    let cal = Session::from_reader(&reader, file, &options).unwrap();
    assert_eq!(cal.commands.len(), 50);
    assert!((cal.q_init.0[0] - 50.0).abs() < 1e-9);
    // --q-init wins, and is checked against the limits.
    let options = InputOptions {
        q_init: Some(vec![40.0, 30.0, 20.0, 0.1, 0.0, 0.0]),
        ..Default::default()
    };
    let s = Session::from_reader(&reader, file, &options).unwrap();
    assert_eq!(s.q_init.0[0], 40.0);
    let options = InputOptions {
        q_init: Some(vec![40.0, 45.0, 20.0, 0.0, 0.0, 0.0]),
        ..Default::default()
    };
    let err = Session::from_reader(&reader, file, &options).unwrap_err();
    assert!(
        matches!(&err, ReplayError::BadSetting { setting, .. } if setting == "q_init"),
        "{err}"
    );
}

#[test]
fn a_session_without_events_is_one_phase() {
    let reader = synthetic(Synthetic {
        events: false,
        ..ALL
    });
    let session =
        Session::from_reader(&reader, Path::new("x.mcap"), &InputOptions::default()).unwrap();
    assert_eq!(session.commands.len(), 350);
    assert!(session.commands.iter().all(|c| c.phase == Phase::Session));
    assert!(session.phases.is_empty());
    // The first joint command (the one at the first command).
    assert!((session.q_init.0[0] - 45.0).abs() < 1e-9);
    assert!(
        session
            .warnings
            .iter()
            .any(|w| w.message.contains("no phase events"))
    );
    let tl = PhaseTimeline::from_events([]);
    assert_eq!(tl.phase_at(0), Phase::Session);
}

#[test]
fn sessions_that_cannot_be_replayed_say_why() {
    let file = Path::new("x.mcap");
    let no_tips = synthetic(Synthetic { tips: false, ..ALL });
    let err = Session::from_reader(&no_tips, file, &InputOptions::default()).unwrap_err();
    let text = err.to_string();
    assert!(
        matches!(
            err,
            ReplayError::BadSession {
                remedy: Some(Remedy::TipSource),
                ..
            }
        ),
        "{text}"
    );
    assert!(
        text.contains("no tip commands") && text.contains(topics::TIP_COMMAND),
        "{text}"
    );
    // The library names no flag; the binary adds them.
    assert!(!text.contains("--"), "{text}");

    let no_tube_set = synthetic(Synthetic {
        tube_set: false,
        ..ALL
    });
    let err = Session::from_reader(&no_tube_set, file, &InputOptions::default()).unwrap_err();
    assert!(matches!(err, ReplayError::NoTubeSet { .. }), "{err}");
    assert!(err.to_string().contains("no tube set"), "{err}");
    let options = InputOptions {
        tube_set: Some(TubeSet::builtin("1").unwrap()),
        ..Default::default()
    };
    let s = Session::from_reader(&no_tube_set, file, &options).unwrap();
    assert_eq!(s.tube_set.1, "--tube-set");

    // Phases without commands.
    let options = InputOptions {
        phases: vec![Phase::Background],
        ..Default::default()
    };
    let err = Session::from_reader(&synthetic(ALL), file, &options).unwrap_err();
    assert!(
        err.to_string()
            .contains("no tip commands in the phases background"),
        "{err}"
    );
}

/// A simulated bench session (qp-shape in the loop, no camera frames) as MCAP bytes, with the
/// recorded controller steps from navigation start.
fn bench_session() -> (Vec<u8>, Vec<ControllerStep>, Scenario) {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs/scenarios/target1.toml"),
    )
    .unwrap();
    let mut scenario = Scenario::from_toml_str(&text, "target1.toml").unwrap();
    scenario.calibration.dwell_s = 0.1;
    scenario.calibration.travel_s = 0.2;
    scenario.operator.navigation_s = 1.0;
    scenario.operator.manipulation_s = 1.5;
    scenario.operator.lead_in_s = 0.3;
    let tube_set = scenario.load_tube_set("target1.toml").unwrap();
    let settings = ControllerSettings::paper("1", 3);
    let mut bench = Bench::new(
        &scenario,
        &tube_set,
        ControllerKind::QpShape,
        settings.clone(),
    )
    .unwrap();
    bench.set_epoch_nanos(EPOCH_NANOS);
    let mut w = SessionWriter::new(Cursor::new(Vec::new()), &WriteSettings::default()).unwrap();
    let metadata = SessionMetadata {
        session_id: "bench".into(),
        controller: "qp-shape".into(),
        controller_settings: toml::to_string(&settings).unwrap(),
        tube_set: tube_set.to_toml(),
        scenario: toml::to_string(&scenario).unwrap(),
        start_time_nanos: EPOCH_NANOS,
        ..Default::default()
    };
    w.write_metadata(ctr_formats::SESSION_METADATA, &metadata.to_entries())
        .unwrap();
    let ev = w
        .add_channel::<SessionEvent>(topics::SESSION_EVENT)
        .unwrap();
    let tip = w.add_channel::<PointStamped>(topics::TIP_COMMAND).unwrap();
    let joints = w.add_channel::<JointState>(topics::JOINT_COMMAND).unwrap();
    let step = w
        .add_channel::<ControllerStep>(topics::CONTROLLER_STEP)
        .unwrap();
    let mut steps = Vec::new();
    let mut navigating = false;
    while let Some(tick) = bench.tick().unwrap() {
        let t = EPOCH_NANOS + tick.time_nanos;
        for output in tick.outputs {
            match output {
                Output::Event(e) => {
                    navigating |= e.event == "navigation_start";
                    w.write(ev, t, t, &e).unwrap();
                }
                Output::TipCommand(m) => w.write(tip, t, t, &m).unwrap(),
                Output::JointCommand(m) => w.write(joints, t, t, &m).unwrap(),
                Output::ControllerStep(m) => {
                    w.write(step, t, t, &m).unwrap();
                    if navigating {
                        steps.push(m);
                    }
                }
                _ => {}
            }
        }
    }
    let (_, cursor) = w.finish_into_inner().unwrap();
    (cursor.into_inner(), steps, scenario)
}

#[test]
fn replaying_a_bench_session_with_its_desired_shape_reproduces_its_steps() {
    let (bytes, recorded, scenario) = bench_session();
    let reader = SessionReader::from_bytes("bench.mcap", bytes.clone()).unwrap();
    let session =
        Session::from_reader(&reader, Path::new("bench.mcap"), &InputOptions::default()).unwrap();
    assert_eq!(session.commands.len(), recorded.len());
    assert_eq!(session.settings.1, "session");
    let tube_set = &session.tube_set.0;
    let model = Model::new(tube_set.clone(), Default::default()).unwrap();
    let limits = JointLimits::new(tube_set);
    assert_eq!(
        session.q_init.0, scenario.q_init,
        "the joint command at navigation start"
    );
    // The bench's desired shape: its low-pass of the commands, restarted at the tip at q_init.
    let home = model.shape(&session.q_init.0, None, &[]).unwrap().tip_mm;
    let period_ms = (1000.0 / scenario.controller.rate_hz).round() as u64;
    let mut smoother = Smoother::new(home, scenario.controller.desired_smoothing_s, period_ms);
    let waypoints: Vec<Waypoint> = session
        .commands
        .iter()
        .map(|c| Waypoint {
            command: c.clone(),
            desired_mm: smoother.push(c.point_mm),
        })
        .collect();
    let setup = RunSetup {
        model: &model,
        limits: &limits,
        settings: &session.settings.0,
        q_init: &session.q_init.0,
        desired_period_nanos: 200 * MS,
        desired_at_nanos: &[],
    };
    let run = run_controller(&setup, ControllerKind::QpShape, &waypoints, &|| {}).unwrap();
    assert_eq!(run.messages.len(), recorded.len());
    for (k, (a, b)) in run.messages.iter().zip(&recorded).enumerate() {
        assert_eq!(a.status, b.status, "waypoint {k}");
        assert_eq!(a.fallback, b.fallback, "waypoint {k}");
        assert!((a.tip_error - b.tip_error).abs() < 1e-9, "tip error at {k}");
        assert!(
            (a.shape_error - b.shape_error).abs() < 1e-9,
            "shape error at {k}"
        );
        assert_eq!(a.header.stamp, b.header.stamp, "waypoint {k}");
    }
    assert_eq!(
        run.desired.last().map(|(k, _)| *k),
        Some(waypoints.len() - 1)
    );

    // The whole command on a file: the outputs and the summary's keys.
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("bench.mcap");
    std::fs::write(&input, &bytes).unwrap();
    let config = BagConfig {
        input: input.clone(),
        out_dir: dir.path().join("out"),
        controllers: vec![ControllerKind::QpShape, ControllerKind::Dls],
        render: false,
        desired: DesiredMode::Smoothed { bandwidth_mm: 5.0 },
        decimation: None,
        input_options: InputOptions::default(),
        command_line: "test".into(),
    };
    let report = run_bag(&config, &|_| {}).unwrap();
    let n = report.waypoints.len();
    assert_eq!(n, recorded.len());
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap(),
    )
    .unwrap();
    for key in ["qp-shape", "dls"] {
        let s = &summary[key];
        assert_eq!(s["waypoints"], n as u64, "{key}");
        for field in ["tip_error_mm", "shape_error_mm"] {
            assert!(s[field]["max"].as_f64().unwrap() >= s[field]["mean"].as_f64().unwrap());
        }
        assert!(s["fallback_pct"].is_number());
        assert!(s["time_per_waypoint_ms"]["mean"].is_number());
        assert!(s["time_per_waypoint_ms"]["median"].is_number());
        assert!(s["waypoints_per_s"].as_f64().unwrap() > 0.0);
        let nav = s["phases"]["navigation"]["waypoints"].as_u64().unwrap();
        let man = s["phases"]["manipulation"]["waypoints"].as_u64().unwrap();
        assert_eq!(nav + man, n as u64);
    }
    assert!(summary["qp-shape"]["shape_reduction_pct"].is_number());
    assert!(summary["dls"]["shape_reduction_pct"].is_null());
    let csv = std::fs::read_to_string(dir.path().join("out/steps.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * n);
    for out in &report.outputs {
        let r = SessionReader::open(&out.path).unwrap();
        let count = |t: &str| r.info().channel(t).map_or(0, |c| c.message_count);
        assert_eq!(count(topics::TIP_COMMAND), n as u64);
        assert_eq!(count(topics::JOINT_COMMAND), n as u64);
        assert_eq!(count(topics::CONTROLLER_STEP), n as u64);
        assert!(count(topics::BACKBONE) > 0 && count(topics::DESIRED_SHAPE) > 0);
        assert_eq!(
            count(topics::SESSION_EVENT),
            reader
                .info()
                .channel(topics::SESSION_EVENT)
                .unwrap()
                .message_count
        );
        let replay = r.metadata("replay").unwrap();
        assert_eq!(replay["controller"], out.controller.key());
        assert_eq!(replay["input_session_id"], "bench");
        let session = r.session_metadata().unwrap().unwrap();
        assert_eq!(session.controller, out.controller.key());
    }
}

#[test]
fn the_desired_shape_is_current_at_every_frame_time() {
    let (bytes, _, _) = bench_session();
    let reader = SessionReader::from_bytes("bench.mcap", bytes).unwrap();
    let session =
        Session::from_reader(&reader, Path::new("bench.mcap"), &InputOptions::default()).unwrap();
    let tube_set = &session.tube_set.0;
    let model = Model::new(tube_set.clone(), Default::default()).unwrap();
    let limits = JointLimits::new(tube_set);
    let waypoints: Vec<Waypoint> = session
        .commands
        .iter()
        .take(100)
        .map(|c| Waypoint {
            command: c.clone(),
            desired_mm: c.point_mm,
        })
        .collect();
    let times: Vec<u64> = waypoints.iter().map(|w| w.command.log_time_nanos).collect();
    // Frame times halfway between waypoints 10 and 11 and between 40 and 41, exactly at 70,
    // and one before the first waypoint (it sees nothing new).
    let at = [
        times[0] - 1,
        (times[10] + times[11]) / 2,
        (times[40] + times[41]) / 2,
        times[70],
    ];
    let setup = RunSetup {
        model: &model,
        limits: &limits,
        settings: &session.settings.0,
        q_init: &session.q_init.0,
        desired_period_nanos: u64::MAX / 4,
        desired_at_nanos: &at,
    };
    let run = run_controller(&setup, ControllerKind::Dls, &waypoints, &|| {}).unwrap();
    let published: Vec<usize> = run.desired.iter().map(|(k, _)| *k).collect();
    assert_eq!(published, vec![0, 10, 40, 70, 99]);
}
