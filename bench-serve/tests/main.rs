//! Tests of `ctr-bench-serve`'s library: the rehearsal files against the shipped ones, the
//! world's clock and its refusals. (The served devices are tested end to end with the recorder
//! in `tests/tests/rehearsal.rs`.)
#![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

use std::path::Path;
use std::time::Duration;

use ctr_bench_serve::{Addresses, World, rehearsal};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[test]
fn the_shipped_rehearsal_is_what_rehearsal_files_writes() {
    let scenario = Path::new("sample_logs/scenarios/target1.toml");
    let world = World::load(&root().join(scenario), Duration::ZERO).unwrap();
    let files = rehearsal::files(&world, scenario, &Addresses::default());
    assert_eq!(files.len(), 5);
    for (name, text) in files {
        let shipped = root().join("sample_logs/rehearsal").join(&name);
        let on_disk = std::fs::read_to_string(&shipped)
            .unwrap_or_else(|e| panic!("{}: {e}", shipped.display()));
        assert!(
            on_disk == text,
            "{} is stale: run `cargo run -p ctr-bench-serve --bin ctr-bench -- rehearsal-files \
             --scenario sample_logs/scenarios/target1.toml --out sample_logs/rehearsal`",
            shipped.display()
        );
    }
}

#[test]
fn the_world_waits_for_the_first_command_and_refuses_bad_ones() {
    let world = World::load(
        &root().join("sample_logs/scenarios/target1.toml"),
        Duration::from_millis(50),
    )
    .unwrap();
    assert!(!world.started() && !world.inserted());
    assert_eq!(world.t_ms(), 0);
    assert_eq!(world.buttons(), (false, false));
    assert!(world.em_tip().is_none());
    assert!(matches!(
        world.scene().unwrap(),
        ctr_bench::Scene::NotInserted
    ));
    let q_init = world.scenario().q_init.clone();
    assert!(world.command(&[1.0, 2.0]).is_err());
    assert!(world.command(&[f64::NAN; 6]).is_err());
    // l1 beyond its tube's length.
    assert!(world.command(&[1e4, 35.0, 25.0, 0.0, 0.0, 0.0]).is_err());
    assert_eq!(world.command_counts(), (0, 3));
    assert_eq!(world.q_mm_rad(), q_init);
    assert!(!world.started(), "refused commands do not start the clock");
    world.command(&q_init).unwrap();
    assert!(!world.started());
    std::thread::sleep(Duration::from_millis(60));
    assert!(world.started());
    // Not inserted before the background phase is over; the white button marks insertion.
    let insertion = world.timeline().insertion_ms;
    assert!(world.t_ms() < insertion);
    assert!(!world.inserted());
    assert_eq!(world.mark_times_ms()[..2], [0, insertion]);
    std::thread::sleep(Duration::from_millis(insertion + 20 - world.t_ms()));
    assert!(world.inserted());
    assert_eq!(world.buttons(), (true, true));
    let tip = world.em_tip().unwrap();
    // The tip of q_init, within the EM noise (0.1 mm per axis in target1).
    let model = ctr_robot::Model::new(world_tube_set(), Default::default()).unwrap();
    let expected = model.shape(&q_init, None, &[]).unwrap().tip_mm;
    let got = nalgebra::Vector3::from(tip.position_mm);
    assert!((got - expected).norm() < 1.0, "{got} vs {expected}");
    let q_norm: f64 = tip.q_wxyz.iter().map(|v| v * v).sum();
    assert!((q_norm - 1.0).abs() < 1e-9);
}

fn world_tube_set() -> ctr_robot::TubeSet {
    ctr_robot::TubeSet::builtin("1").unwrap()
}
