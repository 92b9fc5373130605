//! A whole lab session through the real protocols, from a bench session's data: the last 10 s
//! of `sample_logs/target1.mcap` (navigation and manipulation under the QP shape controller)
//! played back as a lab would produce them. Two MJPEG cameras over HTTP (a server of ours)
//! serve its frames at their times, the Cyclone DDS peer (independent) publishes its stylus
//! (`OmniState`) and its joints (as a motor node's measured `JointState`), and the fake Aurora
//! (ours) answers on a pseudo-terminal. `ctr-record session` records them, with the cameras'
//! calibration given as files; `ctr-record mark` adds the phases; `ctr-replay bag` replays the
//! stylus through the QP shape controller with rendered frames; `ctr-analyze report` measures
//! the recorded frames against the replay's desired shape. As the frames and the stylus are
//! the bench session's, the recorded session measures what the bench session measures itself.

use std::io::{Read, Write};
use std::net::TcpListener;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use ctr_formats::events::EventKind;
use ctr_formats::msgs::{CameraCalibration, CompressedImage, JointState, OmniState, SessionEvent};
use ctr_formats::{SessionReader, Stamped};
use ctr_record::clock::system_now_nanos;
use ctr_tests::python::{reference_python, run_json_script};
use ctr_tests::{finish, run, scratch_dir, start_session, stderr};
use serde_json::{Value, json};

use crate::ndi_fake::{FakeAurora, serve_on_pty};

/// Serves one client: the `background` frames (the phantom before the robot goes in) in a loop
/// at 10 fps until `at_nanos`, then each of `frames` (offset from the start in ns, JPEG) at
/// `at_nanos` + its offset, with `X-Timestamp` the time it went out; then stays open until
/// `stop`.
fn camera(
    background: Vec<Vec<u8>>,
    frames: Vec<(u64, Vec<u8>)>,
    at_nanos: u64,
    stop: Arc<AtomicBool>,
) -> String {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/?action=stream", listener.local_addr().unwrap());
    std::thread::spawn(move || {
        let Ok((mut s, _)) = listener.accept() else {
            return;
        };
        let mut req = [0u8; 1024];
        let _ = s.read(&mut req);
        let head = "HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace;\
                    boundary=boundarydonotcross\r\n\r\n";
        s.write_all(head.as_bytes()).unwrap();
        let send = |s: &mut std::net::TcpStream, f: &[u8]| {
            let t = system_now_nanos();
            let part = format!(
                "--boundarydonotcross\r\nContent-Type: image/jpeg\r\nContent-Length: {}\r\n\
                 X-Timestamp: {}.{:09}\r\n\r\n",
                f.len(),
                t / 1_000_000_000,
                t % 1_000_000_000
            );
            s.write_all(part.as_bytes()).is_ok()
                && s.write_all(f).is_ok()
                && s.write_all(b"\r\n").is_ok()
        };
        for f in background.iter().cycle() {
            if system_now_nanos() + 100_000_000 >= at_nanos {
                break;
            }
            if !send(&mut s, f) {
                return;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        for (offset, f) in &frames {
            let due = at_nanos + offset;
            let now = system_now_nanos();
            if due > now {
                std::thread::sleep(Duration::from_nanos(due - now));
            }
            if !send(&mut s, f) {
                return;
            }
        }
        while !stop.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(20));
        }
    });
    url
}

/// The messages of `topic` logged in `[from, to)`.
fn window<M: ctr_formats::RosMessage>(
    r: &SessionReader,
    topic: &str,
    from: u64,
    to: u64,
) -> Vec<Stamped<M>> {
    r.decoded::<M>(topic)
        .unwrap()
        .into_iter()
        .filter(|m| (from..to).contains(&m.log_time_nanos))
        .collect()
}

/// `session` replayed from its stylus through the QP shape controller with rendered frames into
/// `replays`, then reported with that replay into `report`.
fn replay_and_report(session: &Path, replays: &Path, report: &Path) {
    let o = run(
        "ctr-replay",
        &[
            "bag",
            session.to_str().unwrap(),
            "--out",
            replays.to_str().unwrap(),
            "--stylus-topic",
            "/phantom/state",
            "--controllers",
            "qp-shape",
            "--render",
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let stem = session.file_stem().unwrap().to_str().unwrap();
    let replay = replays.join(format!("{stem}.qp-shape.mcap"));
    let o = run(
        "ctr-analyze",
        &[
            "report",
            session.to_str().unwrap(),
            replay.to_str().unwrap(),
            "--out",
            report.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// The `runs.csv` rows of `run` for `camera` as (phase, frames, measured, mean px, max px).
fn rows(report: &Path, run: &str, camera: &str) -> Vec<(String, u64, u64, f64, f64)> {
    let text = std::fs::read_to_string(report.join("runs.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (c_run, c_cam, c_phase) = (col("run"), col("camera"), col("phase"));
    let (c_frames, c_measured, c_mean, c_max) = (
        col("frames"),
        col("measured"),
        col("mean_px"),
        col("max_px"),
    );
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[c_run] == run && f[c_cam] == camera)
        .map(|f| {
            (
                f[c_phase].to_owned(),
                f[c_frames].parse().unwrap(),
                f[c_measured].parse().unwrap(),
                f[c_mean].parse().unwrap_or(f64::NAN),
                f[c_max].parse().unwrap_or(f64::NAN),
            )
        })
        .collect()
}

#[test]
fn a_lab_session_over_http_cameras_dds_and_ndi_is_recorded_replayed_and_measured() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_lab_report");
    reference_python().unwrap_or_else(|e| panic!("{e}"));
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs/target1.mcap");
    let bench = SessionReader::open(&sample).unwrap();
    let events = bench.decoded::<SessionEvent>("/session/event").unwrap();
    let event = |k: EventKind| {
        events
            .iter()
            .find(|e| e.msg.event == k.name())
            .unwrap()
            .log_time_nanos
    };
    let (insertion, nav, manip, end) = (
        event(EventKind::Insertion),
        event(EventKind::NavigationStart),
        event(EventKind::ManipulationStart),
        event(EventKind::SessionEnd),
    );
    // From half a second before navigation to the end: about 10 s.
    let from = nav - 500_000_000;
    let span_s = (end - from) as f64 * 1e-9;
    assert!((9.0..11.0).contains(&span_s), "{span_s}");

    // The stylus at 1 kHz and the joints at 100 Hz, for the peer.
    let t = |ns: u64| (ns - from) as f64 * 1e-9;
    let omni: Vec<Value> = window::<OmniState>(&bench, "/phantom/state", from, end)
        .iter()
        .map(|m| {
            let (p, q) = (&m.msg.pose.position, &m.msg.pose.orientation);
            json!([t(m.log_time_nanos), p.x, p.y, p.z, q.x, q.y, q.z, q.w])
        })
        .collect();
    let joint: Vec<Value> = window::<JointState>(&bench, "/ctr/joint_command", from, end)
        .iter()
        .step_by(10)
        .map(|m| {
            let mut row = vec![json!(t(m.log_time_nanos))];
            row.extend(m.msg.position.iter().map(|v| json!(v)));
            Value::Array(row)
        })
        .collect();
    let script = dir.join("play.json");
    std::fs::write(&script, json!({"omni": omni, "joint": joint}).to_string()).unwrap();

    // The cameras: their frames and their calibration files.
    let mut cameras = String::new();
    let stop = Arc::new(AtomicBool::new(false));
    let start_in = Duration::from_secs(8);
    let at = system_now_nanos() + start_in.as_nanos() as u64;
    let mut served = Vec::new();
    for name in ["cam_xz", "cam_yz"] {
        let frames: Vec<(u64, Vec<u8>)> =
            window::<CompressedImage>(&bench, &format!("/{name}/image/compressed"), from, end)
                .into_iter()
                .map(|m| (m.log_time_nanos - from, m.msg.data))
                .collect();
        served.push(frames.len());
        let background: Vec<Vec<u8>> =
            window::<CompressedImage>(&bench, &format!("/{name}/image/compressed"), 0, insertion)
                .into_iter()
                .map(|m| m.msg.data)
                .collect();
        assert!(background.len() >= 5);
        let calibration = &bench
            .decoded::<CameraCalibration>(&format!("/{name}/calibration"))
            .unwrap()[0]
            .msg;
        let file = format!("{name}.calibration.toml");
        std::fs::write(
            dir.join(&file),
            ctr_formats::calibration_file::calibration_file_text(calibration, "from target1"),
        )
        .unwrap();
        let url = camera(background, frames, at, Arc::clone(&stop));
        cameras.push_str(&format!(
            "[[source]]\nkind = \"camera\"\nname = \"{name}\"\nurl = \"{url}\"\ncalibration = \
             \"{file}\"\n\n"
        ));
    }
    let (port, _fake, stop_ndi, ndi) = serve_on_pty(FakeAurora::new("AURORA Rev 009"));
    let domain = 100 + (std::process::id() + 7) % 120;
    let config = format!(
        "[session]\noperator = \"rehearsal\"\nphantom = \"bench\"\ntarget = \"target1\"\n\
         stylus_scale_xy = 0.2\nstylus_scale_z = 1.0\n\n[[source]]\nkind = \"ndi\"\nname = \
         \"aurora\"\nport = \"{}\"\ntools = [\"tip\", \"base\"]\nreply = \"bx\"\n\n{cameras}\
         [[source]]\nkind = \"ros2\"\ntopic = \"/phantom/state\"\ntype = \
         \"omni_msgs/msg/OmniState\"\ndomain_id = {domain}\n\n[[source]]\nkind = \"ros2\"\n\
         topic = \"/ctr/joint_state\"\ntype = \"sensor_msgs/msg/JointState\"\ndomain_id = \
         {domain}\n",
        port.display()
    );
    let seconds = start_in.as_secs_f64() + span_s + 1.0;
    let (session, out) = start_session(&dir, &config, seconds);
    let played = run_json_script(
        "ros2_peer.py",
        &[
            domain.to_string(),
            "--play".into(),
            script.display().to_string(),
            "--at".into(),
            at.to_string(),
        ],
    );
    // The peer matched and started on time.
    assert!(played["late_s"].as_f64().unwrap() < 0.05, "{played}");
    finish(session);
    stop.store(true, Ordering::SeqCst);
    stop_ndi.store(true, Ordering::SeqCst);
    ndi.join().unwrap();

    // Everything played arrived: every served frame of both cameras, in order, byte for byte.
    let rec = SessionReader::open(&out).unwrap();
    for (name, n) in ["cam_xz", "cam_yz"].iter().zip(&served) {
        let got =
            window::<CompressedImage>(&rec, &format!("/{name}/image/compressed"), at, u64::MAX);
        let want =
            window::<CompressedImage>(&bench, &format!("/{name}/image/compressed"), from, end);
        assert_eq!(got.len(), *n, "{name}");
        assert!(
            got.iter().zip(&want).all(|(g, w)| g.msg.data == w.msg.data),
            "{name}"
        );
        let cal = rec
            .decoded::<CameraCalibration>(&format!("/{name}/calibration"))
            .unwrap();
        assert_eq!(cal.len(), 1);
        assert_eq!(cal[0].msg.source, "configured");
    }
    assert_eq!(
        rec.decoded::<OmniState>("/phantom/state").unwrap().len(),
        omni.len()
    );
    assert_eq!(
        rec.decoded::<JointState>("/ctr/joint_state").unwrap().len(),
        joint.len()
    );
    assert!(
        !rec.decoded::<ctr_formats::msgs::EmSample>("/aurora/tip/raw")
            .unwrap()
            .is_empty()
    );
    assert_eq!(rec.recording_stats().unwrap().unwrap().dropped_total(), 0);

    // The phases at the bench session's times, on the recording's clock: the background from
    // 5 s before the played part, the robot in at its start.
    let start = ctr_formats::mark::session_start_nanos(&rec).unwrap();
    let at_s = |bench_ns: u64| format!("{:.3}", (at + (bench_ns - from) - start) as f64 * 1e-9);
    let background_at = format!("{:.3}", (at - start) as f64 * 1e-9 - 5.0);
    let marked = dir.join("marked.mcap");
    let o = run(
        "ctr-record",
        &[
            "mark",
            out.to_str().unwrap(),
            marked.to_str().unwrap(),
            "--event",
            "background_start",
            "--at",
            &background_at,
            "--event",
            "insertion",
            "--at",
            &at_s(from),
            "--event",
            "navigation_start",
            "--at",
            &at_s(nav),
            "--event",
            "manipulation_start",
            "--at",
            &at_s(manip),
            "--event",
            "session_end",
            "--at",
            &at_s(end),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));

    let report = dir.join("report");
    replay_and_report(&marked, &dir.join("replays"), &report);
    // The bench session measured the same way: its stylus replayed through the same
    // controller, its frames against that replay's desired shape.
    let own = dir.join("report_bench");
    replay_and_report(&sample, &dir.join("bench_replays"), &own);
    for camera in ["cam_xz", "cam_yz"] {
        let lab = rows(&report, "marked.mcap", camera);
        let reference = rows(&own, "target1.mcap", camera);
        eprintln!("{camera}: lab {lab:?}; bench {reference:?}");
        assert_eq!(lab.len(), 2, "{lab:?}");
        for ((phase, frames, measured, mean, max), r) in lab.iter().zip(&reference) {
            assert_eq!(phase, &r.0);
            // The same frames, all measured (a frame on a phase boundary may fall either side).
            assert!(
                frames.abs_diff(r.1) <= 1,
                "{camera} {phase}: {frames} vs {}",
                r.1
            );
            assert!(
                measured + 1 >= *frames,
                "{camera} {phase}: {measured} of {frames}"
            );
            // The stylus went through DDS and the frames through HTTP with real-time jitter of
            // a millisecond or so, so the replayed desired shape differs from the bench's
            // replay a little (seen: 0.005 px in the means, 0.3 px in the maxima).
            assert!(
                (mean - r.3).abs() <= 0.05 * r.3 + 0.2,
                "{camera} {phase}: mean {mean} vs {}",
                r.3
            );
            assert!(
                (max - r.4).abs() <= 0.1 * r.4 + 1.0,
                "{camera} {phase}: max {max} vs {}",
                r.4
            );
        }
    }
}
