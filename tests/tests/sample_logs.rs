//! The bundled runs are what their scenarios make, as `sample_logs/regenerate.sh` makes them:
//! per scenario, `ctr-record sim` from the bundled file's start time, `ctr-replay bag
//! --controllers dls --render` on the result, and `ctr-analyze report` on the pair, compared
//! with the bundled session, its bundled replay and the report on those two.
//!
//! What must be equal: the session's metadata; every topic's messages, in order, with their
//! log and publish times and bytes (camera frames included); and the report's reduction table.
//! What may differ, and why the files are not byte for byte the same: the controllers' measured
//! computation time (`solve_time` of `/ctr/controller_step`, compared with it set aside), the
//! replay's metadata (its command line and wall time), the recording statistics, and where
//! messages of different topics at one instant fall in the file (the bench and each camera
//! record from a thread of their own), so where chunks close.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ctr_formats::SessionReader;
use ctr_formats::msgs::ControllerStep;
use ctr_tests::{run, scratch_dir, stderr};

fn sample_logs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs")
}

/// Per topic: (sequence, log time, publish time, bytes) in file order, `solve_time` zeroed in
/// controller steps.
type Messages = BTreeMap<String, Vec<(u32, u64, u64, Vec<u8>)>>;

fn messages(path: &Path) -> Messages {
    let reader = SessionReader::open(path).unwrap();
    let mut out = Messages::new();
    for m in reader.raw_messages(&[]).unwrap() {
        let data = if m.type_name.ends_with("ControllerStep") {
            let mut step: ControllerStep = ctr_formats::decode(&m.data).unwrap();
            step.solve_time = 0.0;
            ctr_formats::encode(&step).unwrap()
        } else {
            m.data
        };
        out.entry(m.topic).or_default().push((
            m.sequence,
            m.log_time_nanos,
            m.publish_time_nanos,
            data,
        ));
    }
    for v in out.values_mut() {
        v.sort_by_key(|m| (m.0, m.1));
    }
    out
}

fn assert_same_messages(made: &Path, bundled: &Path) {
    let (a, b) = (messages(made), messages(bundled));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "{}: topics",
        made.display()
    );
    for (topic, ours) in &a {
        let theirs = &b[topic];
        assert_eq!(
            ours.len(),
            theirs.len(),
            "{}: {topic} count",
            made.display()
        );
        if let Some(k) = ours.iter().zip(theirs).position(|(x, y)| x != y) {
            let (x, y) = (&ours[k], &theirs[k]);
            panic!(
                "{}: {topic} message {k} differs from {}'s (sequence {} / {}, log time {} / {}, \
                 {} / {} bytes)",
                made.display(),
                bundled.display(),
                x.0,
                y.0,
                x.1,
                y.1,
                x.3.len(),
                y.3.len()
            );
        }
    }
}

fn reduction_table(report_dir: &Path) -> String {
    std::fs::read_to_string(report_dir.join("reduction.csv")).unwrap()
}

fn regenerate(target: &str) {
    let _cpu = ctr_tests::shared_cpu();
    let logs = sample_logs();
    let dir = scratch_dir(&format!("sample-logs-{target}"));
    let bundled = logs.join(format!("{target}.mcap"));
    let bundled_dls = logs.join(format!("{target}.dls.mcap"));
    let reader = SessionReader::open(&bundled).unwrap();
    let meta = reader.metadata("session").unwrap().clone();
    let start = meta["start_time_nanos"].clone();

    let made = dir.join(format!("{target}.mcap"));
    let scenario = logs.join(format!("scenarios/{target}.toml"));
    ctr_tests::simulate(&scenario, &start, &made);
    let ours = SessionReader::open(&made).unwrap();
    assert_eq!(ours.metadata("session").unwrap(), &meta, "session metadata");
    assert_eq!(
        ours.metadata("calibration"),
        reader.metadata("calibration"),
        "calibration metadata"
    );
    assert_same_messages(&made, &bundled);

    let replays = dir.join("replay");
    let o = run(
        "ctr-replay",
        &[
            "bag",
            made.to_str().unwrap(),
            "--controllers",
            "dls",
            "--render",
            "--out",
            replays.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let made_dls = replays.join(format!("{target}.dls.mcap"));
    assert_same_messages(&made_dls, &bundled_dls);

    let report = |inputs: [&Path; 2], out: &Path| {
        let o = run(
            "ctr-analyze",
            &[
                "report",
                inputs[0].to_str().unwrap(),
                inputs[1].to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            "",
        );
        assert!(o.status.success(), "{}", stderr(&o));
        reduction_table(out)
    };
    let ours = report([&made, &made_dls], &dir.join("report"));
    let theirs = report([&bundled, &bundled_dls], &dir.join("report-bundled"));
    assert_eq!(ours, theirs, "{target}: the reduction tables");
    // Both phases, both cameras, with numbers.
    assert_eq!(ours.lines().count(), 1 + 4, "{ours}");
}

#[test]
fn target1_is_regenerated_from_its_scenario() {
    regenerate("target1");
}

#[test]
fn target2_is_regenerated_from_its_scenario() {
    regenerate("target2");
}

#[test]
fn target3_is_regenerated_from_its_scenario() {
    regenerate("target3");
}

#[test]
fn target4_is_regenerated_from_its_scenario() {
    regenerate("target4");
}

#[test]
fn sample_logs_stays_under_30_mb() {
    fn size(dir: &Path) -> u64 {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| {
                let p = e.unwrap().path();
                if p.is_dir() {
                    size(&p)
                } else {
                    p.metadata().unwrap().len()
                }
            })
            .sum()
    }
    let bytes = size(&sample_logs());
    println!("sample_logs: {:.2} MB", bytes as f64 * 1e-6);
    assert!(bytes < 30_000_000, "{bytes} bytes");
}

#[test]
fn every_bundled_scenario_has_its_runs_and_a_test_here() {
    let source = include_str!("sample_logs.rs");
    for entry in std::fs::read_dir(sample_logs().join("scenarios")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        for f in [format!("{name}.mcap"), format!("{name}.dls.mcap")] {
            assert!(sample_logs().join(&f).is_file(), "sample_logs/{f}");
        }
        assert!(
            source.contains(&format!("regenerate(\"{name}\")")),
            "no test regenerates {name}"
        );
        let script = std::fs::read_to_string(sample_logs().join("regenerate.sh")).unwrap();
        assert!(
            script.lines().any(|l| l.starts_with(&format!("{name} "))),
            "regenerate.sh does not make {name}"
        );
    }
}

/// The mean colour of the pixels of `img` within `[r0, r1)` px of `c`.
fn mean_colour(img: &ctr_analyze::RgbImage, c: [f64; 2], r0: f64, r1: f64) -> [f64; 3] {
    let (mut sum, mut n) = ([0.0; 3], 0.0);
    for y in 0..img.height {
        for x in 0..img.width {
            let d = (x as f64 - c[0]).hypot(y as f64 - c[1]);
            if d >= r0 && d < r1 {
                let i = 3 * (y * img.width + x) as usize;
                for k in 0..3 {
                    sum[k] += f64::from(img.data[i + k]);
                }
                n += 1.0;
            }
        }
    }
    assert!(n > 0.0, "no pixels within {r0}-{r1} px of {c:?}");
    sum.map(|s| s / n)
}

#[test]
fn the_nodules_are_drawn_in_the_sessions_and_in_their_replays() {
    let _cpu = ctr_tests::shared_cpu();
    // Yellowish (the bench draws them in 236, 214, 176, shaded) against the pink tissue (about
    // 220, 164, 147): green is near red on a nodule, well below it around one.
    let pale = |c: [f64; 3]| c[1] - c[0];
    for target in ["target3", "target4"] {
        let scenario =
            ctr_bench::Scenario::load(sample_logs().join(format!("scenarios/{target}.toml")))
                .unwrap();
        assert!(!scenario.obstacles.is_empty());
        for file in [format!("{target}.mcap"), format!("{target}.dls.mcap")] {
            let session = ctr_analyze::Session::open(&sample_logs().join(&file)).unwrap();
            for camera in session.cameras() {
                let cal = session.recorded_calibration(&camera).unwrap().unwrap();
                let frames = session.frames(&camera).unwrap();
                let img = ctr_analyze::RgbImage::decode(&file, &frames[0].msg.data).unwrap();
                for o in &scenario.obstacles {
                    let m = |p: [f64; 3]| cal.projection.project(p.map(|v| v * 1e-3)).unwrap();
                    let c = m(o.center_mm);
                    let r_px = (0..3)
                        .map(|k| {
                            let mut p = o.center_mm;
                            p[k] += o.radius_mm;
                            let q = m(p);
                            (q[0] - c[0]).hypot(q[1] - c[1])
                        })
                        .fold(0.0, f64::max);
                    let inside = mean_colour(&img, c, 0.0, 0.4 * r_px);
                    let around = mean_colour(&img, c, 1.6 * r_px, 2.2 * r_px);
                    println!(
                        "{file} {camera}: {} at ({:.0}, {:.0}) px, radius {r_px:.1} px: inside \
                         {inside:.0?}, around {around:.0?}",
                        o.name, c[0], c[1]
                    );
                    assert!(r_px > 3.0, "{file} {camera}: {r_px} px");
                    assert!(
                        pale(inside) > pale(around) + 20.0,
                        "{file} {camera}: no nodule at {c:?}: {inside:?} against {around:?}"
                    );
                }
            }
        }
    }
}
