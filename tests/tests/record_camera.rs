//! `ctr-record session` and `probe` with an MJPEG camera: an HTTP server of ours on loopback
//! (a fake, `ctr_tests::mjpeg`, serving what mjpg-streamer serves) streaming the bench's JPEG frames at 30 fps.

use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use ctr_formats::SessionReader;
use ctr_formats::msgs::{CameraInfo, CompressedImage};
use ctr_tests::{binary, scratch_dir, stderr};

/// The first `n` JPEG frames of `camera` in the bundled `sample_logs/target1.mcap`.
pub fn sample_frames(camera: &str, n: usize) -> Vec<Vec<u8>> {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs/target1.mcap");
    SessionReader::open(&sample)
        .unwrap()
        .decoded::<CompressedImage>(&format!("/{camera}/image/compressed"))
        .unwrap()
        .into_iter()
        .take(n)
        .map(|m| m.msg.data)
        .collect()
}

/// Every recorded frame is the next of the looped `frames`, byte for byte: none lost, none
/// reordered.
pub fn assert_served_in_order(
    images: &[ctr_formats::Stamped<CompressedImage>],
    frames: &[Vec<u8>],
) {
    let first = frames
        .iter()
        .position(|f| *f == images[0].msg.data)
        .expect("the first recorded frame is one of the served ones");
    for (k, m) in images.iter().enumerate() {
        assert!(
            m.msg.data == frames[(first + k) % frames.len()],
            "frame {k}"
        );
    }
}

#[test]
fn a_session_records_an_mjpeg_camera_and_probe_sees_it() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("record_camera");
    let frames = sample_frames("cam_xz", 10);
    let stop = Arc::new(AtomicBool::new(false));
    let url = ctr_tests::mjpeg::serve_loop(Arc::new(frames.clone()), Arc::clone(&stop));
    let config = dir.join("LAB.toml");
    let lab = format!(
        "[session]\noperator = \"A\"\nphantom = \"P\"\ntarget = \"T\"\n\n[[source]]\nkind = \
         \"camera\"\nname = \"cam_xz\"\nurl = \"{url}\"\nintrinsics = \"cam_xz.yaml\"\n"
    );
    std::fs::write(&config, &lab).unwrap();
    // As ROS's camera_calibration writes it.
    let yaml = "image_width: 640\nimage_height: 360\ncamera_name: cam_xz\ncamera_matrix:\n  rows: \
                3\n  cols: 3\n  data: [500.5, 0, 320, 0, 501, 180, 0, 0, 1]\ndistortion_model: \
                plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, \
                0]\n";
    // A wrong file first: named with its key, and no recording.
    std::fs::write(dir.join("cam_xz.yaml"), yaml.replace("501,", "501")).unwrap();
    let o = Command::new(binary("ctr-record"))
        .args(["session", "--config", config.to_str().unwrap(), "--out"])
        .arg(dir.join("never.mcap"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("source[1].intrinsics") && err.contains("camera_matrix.data"),
        "{err}"
    );
    assert!(!dir.join("never.mcap").exists());
    std::fs::write(dir.join("cam_xz.yaml"), yaml).unwrap();
    let probe = Command::new(binary("ctr-record"))
        .args(["probe", "--config", config.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&probe.stdout).into_owned();
    assert_eq!(probe.status.code(), Some(0), "{text}");
    assert!(text.contains("streaming MJPEG: a 640x360 frame"), "{text}");

    let out = dir.join("camera.mcap");
    let o = Command::new(binary("ctr-record"))
        .args(["session", "--config", config.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--duration", "2", "-q"])
        .output()
        .unwrap();
    stop.store(true, Ordering::SeqCst);
    assert!(o.status.success(), "{}", stderr(&o));
    let reader = SessionReader::open(&out).unwrap();
    let info = reader.decoded::<CameraInfo>("/cam_xz/camera_info").unwrap();
    assert_eq!(info.len(), 1);
    assert_eq!(
        info[0].msg.k,
        [500.5, 0.0, 320.0, 0.0, 501.0, 180.0, 0.0, 0.0, 1.0]
    );
    assert_eq!((info[0].msg.width, info[0].msg.height), (640, 360));
    assert_eq!(info[0].msg.header.frame_id, "cam_xz_optical");
    let images = reader
        .decoded::<CompressedImage>("/cam_xz/image/compressed")
        .unwrap();
    // About 2 s at 30 fps, each one of the served frames byte for byte, in the served order.
    assert!(images.len() >= 40, "{}", images.len());
    assert_served_in_order(&images, &frames);
}

#[test]
fn a_v4l2_camera_in_a_build_without_v4l2_says_how_to_get_it() {
    let dir = scratch_dir("record_camera_v4l2");
    let config = dir.join("LAB.toml");
    std::fs::write(
        &config,
        "[session]\noperator = \"A\"\nphantom = \"P\"\ntarget = \"T\"\n\n[[source]]\nkind = \
         \"camera\"\nname = \"cam_usb\"\ndevice = \"/dev/video0\"\nwidth = 1920\nheight = \
         1080\nfps = 30\n",
    )
    .unwrap();
    let out = dir.join("never.mcap");
    let o = Command::new(binary("ctr-record"))
        .args(["session", "--config", config.to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("source[1]") && err.contains("/dev/video0") && err.contains("--features v4l2"),
        "{err}"
    );
    assert!(!out.exists());
    let o = Command::new(binary("ctr-record"))
        .args(["probe", "--config", config.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("cam_usb") && text.contains("--features v4l2"),
        "{text}"
    );
}
