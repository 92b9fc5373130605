//! The bundled scenarios (`sample_logs/scenarios/*.toml`) against the robot they drive: every
//! commanded tip position of a session (the operator's plan with the hand's tremor and drift,
//! calibration to the end) lies inside its tube set's tip workspace; a curved approach is
//! 40-70 mm long; and each phantom obstacle keeps clear of the modelled backbone along the
//! bundled recording of the scenario (the reference run, `sample_logs/<name>.mcap`, its
//! backbone computed from the recorded joint commands with each tube's outer radius).

use std::path::{Path, PathBuf};

use ctr_bench::bench::shared_model;
use ctr_bench::obstacle::clearance_mm;
use ctr_bench::scene::BACKBONE_SPACING_MM;
use ctr_bench::{Backbone, Bench, Scenario};
use ctr_formats::SessionReader;
use ctr_formats::msgs::JointState;
use ctr_replay::paths::{Workspace, WorkspaceSettings};
use ctr_robot::{ControllerKind, ControllerSettings, JointLimits, TubeSet};
use nalgebra::Vector3;

fn sample_logs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs")
}

/// Every bundled scenario, by name, in name order.
fn scenarios() -> Vec<(String, Scenario)> {
    let mut out: Vec<(String, Scenario)> = std::fs::read_dir(sample_logs().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            (name, Scenario::load(&p).unwrap())
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() >= 4, "{} scenarios", out.len());
    out
}

fn bench(scenario: &Scenario, tube_set: &TubeSet) -> Bench {
    let settings = ControllerSettings::paper(&tube_set.name, tube_set.len());
    Bench::new(scenario, tube_set, ControllerKind::QpShape, settings).unwrap()
}

#[test]
fn every_commanded_tip_lies_in_the_tube_sets_workspace() {
    // Fewer samples than the study's 400 000: the bounds are then, if anything, tighter.
    let settings = WorkspaceSettings {
        samples: 100_000,
        ..WorkspaceSettings::default()
    };
    let mut workspaces: Vec<(String, Workspace)> = Vec::new();
    for (name, scenario) in scenarios() {
        let tube_set = TubeSet::load(&scenario.tube_set).unwrap();
        if !workspaces.iter().any(|(n, _)| *n == scenario.tube_set) {
            let limits = JointLimits::new(&tube_set);
            let ws = Workspace::compute(&tube_set, &limits, &settings).unwrap();
            workspaces.push((scenario.tube_set.clone(), ws));
        }
        let ws = &workspaces
            .iter()
            .find(|(n, _)| *n == scenario.tube_set)
            .unwrap()
            .1;
        let bench = bench(&scenario, &tube_set);
        let op = bench.operator();
        let tl = op.timeline();
        let (mut n, mut nearest) = (0, f64::INFINITY);
        for t_ms in (tl.calibration_start_ms..=tl.end_ms).step_by(5) {
            let p = op.tip_command_mm(t_ms as f64 * 1e-3);
            let p = [p.x, p.y, p.z];
            assert!(
                ws.contains(p),
                "{name}: the tip command {p:?} at {t_ms} ms is outside tube set {}'s \
                 workspace (bounds at that height {:?})",
                scenario.tube_set,
                ws.bounds_at(p[2])
            );
            let (inner, outer) = ws.bounds_at(p[2]).unwrap();
            let r = ws.radial_distance_mm(p);
            nearest = nearest.min((r - inner).min(outer - r));
            n += 1;
        }
        println!("{name}: {n} tip commands inside, at least {nearest:.2} mm from a bound");
    }
}

#[test]
fn a_curved_approach_is_40_to_70_mm_long() {
    let mut curved = 0;
    for (name, scenario) in scenarios() {
        if scenario.operator.via_mm.is_empty() {
            continue;
        }
        curved += 1;
        let tube_set = TubeSet::load(&scenario.tube_set).unwrap();
        let bench = bench(&scenario, &tube_set);
        let op = bench.operator();
        let tl = op.timeline();
        // The planned path (no tremor), corrections included, at 1 ms.
        let mut length_mm = 0.0;
        let mut last = op.planned_tip_mm(tl.navigation_start_ms as f64 * 1e-3);
        for t_ms in tl.navigation_start_ms + 1..=tl.navigation_move_end_ms {
            let p = op.planned_tip_mm(t_ms as f64 * 1e-3);
            length_mm += (p - last).norm();
            last = p;
        }
        let target = Vector3::from(scenario.target_mm);
        assert!((last - target).norm() < 1e-6, "{name}: ends at {last:?}");
        let straight_mm = (target - op.home_mm()).norm();
        println!("{name}: path {length_mm:.1} mm, {straight_mm:.1} mm straight");
        assert!(
            (40.0..=70.0).contains(&length_mm),
            "{name}: {length_mm:.1} mm"
        );
        assert!(length_mm > 1.1 * straight_mm, "{name}: hardly curved");
    }
    assert!(curved >= 2, "{curved} curved scenarios");
}

/// The modelled backbone at each recorded joint command of `file`, every `every`-th.
fn recorded_backbones(file: &Path, tube_set: &TubeSet, every: usize) -> Vec<Backbone> {
    let model = shared_model(tube_set).unwrap();
    let n = tube_set.len();
    let reader = SessionReader::open(file).unwrap();
    let commands = reader.decoded::<JointState>("/ctr/joint_command").unwrap();
    let mut guess: Option<Vec<f64>> = None;
    commands
        .iter()
        .step_by(every)
        .map(|c| {
            let q: Vec<f64> = c
                .msg
                .position
                .iter()
                .enumerate()
                .map(|(k, v)| if k < n { v * 1e3 } else { *v })
                .collect();
            let (b, shape) =
                Backbone::from_model(model, &q, guess.as_deref(), BACKBONE_SPACING_MM).unwrap();
            guess = Some(shape.torsion.torsion_base_rad_per_mm);
            b
        })
        .collect()
}

#[test]
fn the_obstacles_keep_clear_of_the_reference_runs_backbone() {
    let mut checked = 0;
    for (name, scenario) in scenarios() {
        if scenario.obstacles.is_empty() {
            continue;
        }
        let tube_set = TubeSet::load(&scenario.tube_set).unwrap();
        let file = sample_logs().join(format!("{name}.mcap"));
        let backbones = recorded_backbones(&file, &tube_set, 5);
        assert!(
            backbones.len() > 300,
            "{name}: {} backbones",
            backbones.len()
        );
        let (gap, k) = backbones
            .iter()
            .filter_map(|b| clearance_mm(&scenario.obstacles, b))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap();
        println!(
            "{name}: {} backbones, {:?} keeps {gap:.2} mm clear",
            backbones.len(),
            scenario.obstacles[k].name
        );
        assert!(gap >= 1.0, "{name}: {gap:.2} mm from obstacle {}", k + 1);
        // The DLS replay of the same commands is not held to it: it shows what shape control
        // buys (the README's table quotes it).
        let dls = recorded_backbones(
            &sample_logs().join(format!("{name}.dls.mcap")),
            &tube_set,
            5,
        );
        let dls_gap = dls
            .iter()
            .filter_map(|b| clearance_mm(&scenario.obstacles, b))
            .map(|(g, _)| g)
            .fold(f64::INFINITY, f64::min);
        println!("{name}: the DLS replay's backbone keeps {dls_gap:.2} mm clear");
        checked += 1;
    }
    assert!(checked >= 2, "{checked} scenarios with obstacles");
}
