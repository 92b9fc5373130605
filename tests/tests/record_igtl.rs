//! `ctr-record session` with an OpenIGTLink source against an independent server: pyigtl
//! (PyPI; the SlicerIGT project's; `tests/py/igtl_server.py`) on loopback, sending TRANSFORM at
//! 50 Hz in header versions 1 and 2 and IMAGE at 10 Hz, then a message with a wrong CRC and one
//! announcing a body of 2^60 bytes. The poses equal the sent matrices (in metres), the images
//! their pixels; the bad CRC and the huge body are counted, the huge one drops the connection
//! (nothing allocated) and the source reconnects.

use std::net::TcpListener;
use std::process::{Command, Stdio};
use std::time::Duration;

use ctr_formats::SessionReader;
use ctr_formats::msgs::{CompressedImage, PoseStamped, SessionEvent};
use ctr_tests::python::script_command;
use ctr_tests::{binary, scratch_dir, stderr};
use serde_json::Value;

/// The rotation matrix of unit quaternion (x, y, z, w).
fn rotation(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [x, y, z, w] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

#[test]
fn pyigtl_transforms_and_images_are_recorded_as_sent_and_the_bad_ones_counted() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_igtl");
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let server = script_command("igtl_server.py")
        .unwrap_or_else(|e| panic!("{e}"))
        .args([port.to_string(), "2".into()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let config = dir.join("LAB.toml");
    std::fs::write(
        &config,
        format!(
            "[session]\noperator = \"A\"\nphantom = \"P\"\ntarget = \"T\"\n\n[[source]]\nkind = \
             \"igtl\"\nname = \"plus\"\nhost = \"127.0.0.1\"\nport = {port}\ntransforms = {{ \
             \"StylusToTracker\" = \"/plus/stylus/pose\" }}\nimages = {{ \"Image_Reference\" = \
             \"cam_us\" }}\n"
        ),
    )
    .unwrap();
    let out = dir.join("igtl.mcap");
    // The server takes a moment to listen: the session refuses to start until it does.
    let mut recorder = None;
    for _ in 0..50 {
        let mut child = Command::new(binary("ctr-record"))
            .args(["session", "--config", config.to_str().unwrap(), "--out"])
            .arg(&out)
            .args(["--duration", "60", "-q", "--force"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(200));
        match child.try_wait().unwrap() {
            None => {
                recorder = Some(child);
                break;
            }
            Some(_) => std::thread::sleep(Duration::from_millis(100)),
        }
    }
    let recorder = recorder.expect("the session connected to the server");
    let sent = server.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&sent.stdout).into_owned();
    assert!(
        sent.status.success(),
        "igtl_server.py: {text}\n{}",
        String::from_utf8_lossy(&sent.stderr)
    );
    let k = Command::new("kill")
        .args(["-INT", &recorder.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = recorder.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let sent: Value = serde_json::from_str(text.trim()).unwrap();

    let reader = SessionReader::open(&out).unwrap();
    let poses = reader.decoded::<PoseStamped>("/plus/stylus/pose").unwrap();
    let transforms = sent["transforms"].as_array().unwrap();
    assert_eq!(poses.len(), transforms.len());
    for (p, t) in poses.iter().zip(transforms) {
        let m: Vec<Vec<f64>> = t["matrix"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap())
                    .collect()
            })
            .collect();
        let pos = &p.msg.pose.position;
        // Millimetres as float32, recorded in metres.
        for (got, want) in [pos.x, pos.y, pos.z]
            .iter()
            .zip([m[0][3], m[1][3], m[2][3]])
        {
            assert!((got - want * 1e-3).abs() < 1e-7, "{got} vs {want} mm");
        }
        let o = &p.msg.pose.orientation;
        let r = rotation([o.x, o.y, o.z, o.w]);
        for (i, row) in r.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                assert!(
                    (v - m[i][j]).abs() < 1e-6,
                    "R[{i}][{j}]: {v} vs {}",
                    m[i][j]
                );
            }
        }
        assert_eq!(p.msg.header.frame_id, "plus");
        let stamp_s = p.publish_time_nanos as f64 * 1e-9;
        let sent_s = t["t"].as_f64().unwrap();
        // Mapped once onto the host clock: the same host, so within a few ms.
        assert!((stamp_s - sent_s).abs() < 0.5, "{stamp_s} vs {sent_s}");
    }
    let images = reader
        .decoded::<CompressedImage>("/cam_us/image/compressed")
        .unwrap();
    let sent_images = sent["images"].as_array().unwrap();
    assert_eq!(images.len(), sent_images.len());
    for (img, s) in images.iter().zip(sent_images) {
        assert_eq!(img.msg.format, "png");
        let decoded = image::load_from_memory(&img.msg.data).unwrap().to_luma8();
        assert_eq!((decoded.width(), decoded.height()), (64, 48));
        let want: Vec<u8> = s["pixels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| u8::try_from(v.as_u64().unwrap()).unwrap())
            .collect();
        assert!(decoded.as_raw() == &want, "the pixels differ");
    }
    let stats = reader.recording_stats().unwrap().unwrap();
    assert_eq!(stats.faults.get("plus.bad_crc"), Some(&1), "{stats:?}");
    assert_eq!(stats.faults.get("plus.too_large"), Some(&1), "{stats:?}");
    let events = reader.decoded::<SessionEvent>("/session/event").unwrap();
    assert_eq!(events[0].msg.event, "device_lost");
    assert!(
        events[0].msg.detail.contains("1152921504606846976 bytes"),
        "{events:?}"
    );
}
