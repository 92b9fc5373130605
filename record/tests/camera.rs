//! The MJPEG camera source against an HTTP server written here (a fake of ours, serving what
//! mjpg-streamer serves: `multipart/x-mixed-replace` parts with and without Content-Length and
//! an `X-Timestamp`) on loopback, with the bench's JPEG frames: every complete frame recorded
//! with exactly the served bytes, in order; a part cut short counted, not recorded; a
//! connection dropped mid-part reported lost, reconnected and back.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use ctr_formats::SessionReader;
use ctr_formats::msgs::{CompressedImage, SessionEvent};
use ctr_record::camera::{CameraConfig, CameraSource, HttpUrl, MjpegStream};
use ctr_record::{Clock, PipelineSettings, Recorder, StopSignal};

/// Real JPEG frames: the first `n` of a bundled session's camera.
pub(crate) fn frames(n: usize) -> Vec<Vec<u8>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs/target1.mcap");
    let reader = SessionReader::open(&path).unwrap();
    reader
        .decoded::<CompressedImage>("/cam_yz/image/compressed")
        .unwrap()
        .into_iter()
        .take(n)
        .map(|m| m.msg.data)
        .collect()
}

fn part(body: &[u8], length: bool, stamp_s: f64) -> Vec<u8> {
    let mut p = b"--boundarydonotcross\r\nContent-Type: image/jpeg\r\n".to_vec();
    if length {
        p.extend(format!("Content-Length: {}\r\n", body.len()).bytes());
    }
    p.extend(format!("X-Timestamp: {stamp_s:.6}\r\n\r\n").bytes());
    p.extend(body);
    p.extend(b"\r\n");
    p
}

/// Reads a request's head (so that closing the socket later sends a FIN, not a reset for
/// unread bytes).
fn read_request(s: &mut TcpStream) {
    let mut head = Vec::new();
    let mut b = [0u8; 256];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") {
        match s.read(&mut b) {
            Ok(0) | Err(_) => return,
            Ok(n) => head.extend_from_slice(&b[..n]),
        }
    }
}

/// Serves connection k the bytes of `script[k]`, then closes it (the last one stays open
/// until `stop`).
fn serve(script: Vec<Vec<u8>>, stop: Arc<AtomicBool>) -> (String, Arc<AtomicUsize>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/stream", listener.local_addr().unwrap());
    let served = Arc::new(AtomicUsize::new(0));
    let count = Arc::clone(&served);
    std::thread::spawn(move || {
        for (k, body) in script.iter().enumerate() {
            let Ok((mut s, _)) = listener.accept() else {
                return;
            };
            read_request(&mut s);
            let head = "HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace;\
                        boundary=boundarydonotcross\r\nCache-Control: no-cache\r\n\r\n";
            s.write_all(head.as_bytes()).unwrap();
            // In pieces, as a network delivers them.
            for piece in body.chunks(7000) {
                if s.write_all(piece).is_err() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            count.fetch_add(1, Ordering::SeqCst);
            if k + 1 == script.len() {
                while !stop.load(Ordering::SeqCst) {
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
            drop(s);
        }
    });
    (url, served)
}

#[test]
fn every_complete_frame_is_recorded_as_served_and_the_bad_ones_counted() {
    let f = frames(8);
    let mut first = part(&f[0], true, 100.0);
    first.extend(part(&f[1], false, 100.1));
    // Cut short: its Content-Length says what was sent, but the JPEG has no end.
    first.extend(part(&f[2][..f[2].len() / 2], true, 100.2));
    first.extend(part(&f[3], true, 100.3));
    // Dropped mid-part.
    let half = part(&f[4], true, 100.4);
    first.extend(&half[..half.len() / 2]);
    let mut second = part(&f[5], false, 200.0);
    second.extend(part(&f[6], true, 200.1));
    second.extend(part(&f[7], true, 200.2));
    let stop_server = Arc::new(AtomicBool::new(false));
    let (url, served) = serve(vec![first, second], Arc::clone(&stop_server));

    let url = HttpUrl::parse(&url).unwrap();
    let mut config = CameraConfig::new("cam_yz");
    config.retry = (Duration::from_millis(20), Duration::from_millis(100));
    let source = CameraSource::connect(config, move || {
        MjpegStream::connect(&url, Duration::from_millis(200), 8 << 20)
    })
    .unwrap();
    let faults = source.fault_counter();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cam.mcap");
    let mut rec = Recorder::create(&path, PipelineSettings::default(), Clock::wall()).unwrap();
    rec.add_session_events().unwrap();
    rec.add_source(Box::new(source)).unwrap();
    let stop = StopSignal::new();
    let (s, done) = (stop.clone(), Arc::clone(&served));
    let watcher = std::thread::spawn(move || {
        while done.load(Ordering::SeqCst) < 2 {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(200));
        s.stop();
    });
    rec.run(&stop, |_| {}).unwrap();
    watcher.join().unwrap();
    stop_server.store(true, Ordering::SeqCst);

    let reader = SessionReader::open(&path).unwrap();
    let images = reader
        .decoded::<CompressedImage>("/cam_yz/image/compressed")
        .unwrap();
    let got: Vec<&[u8]> = images.iter().map(|m| m.msg.data.as_slice()).collect();
    let want: Vec<&[u8]> = [0, 1, 3, 5, 6, 7]
        .iter()
        .map(|&i| f[i].as_slice())
        .collect();
    assert_eq!(got.len(), want.len());
    assert!(
        got == want,
        "the recorded bytes differ from the served ones"
    );
    assert!(images.iter().all(|m| m.msg.format == "jpeg"));
    assert_eq!(
        ctr_record::camera::multipart::jpeg_size(&f[0]),
        Some((640, 360))
    );
    assert_eq!(images[0].msg.header.frame_id, "cam_yz_optical");
    // Capture times from X-Timestamp, mapped once per connection: 100 ms apart.
    let dt = images[1].publish_time_nanos - images[0].publish_time_nanos;
    assert_eq!(dt, 100_000_000);
    let dt = images[4].publish_time_nanos - images[3].publish_time_nanos;
    assert_eq!(dt, 100_000_000);
    assert_eq!(faults.get("incomplete_jpeg"), 1);
    let stats = reader.recording_stats().unwrap().unwrap();
    assert_eq!(stats.faults.get("cam_yz.incomplete_jpeg"), Some(&1));
    let events = reader.decoded::<SessionEvent>("/session/event").unwrap();
    let kinds: Vec<&str> = events.iter().map(|e| e.msg.event.as_str()).collect();
    assert_eq!(kinds, ["device_lost", "device_back"], "{events:?}");
    // The server closed the connection mid-part (a FIN, or a reset, depending on timing).
    assert!(
        events[0].msg.detail.contains("the stream is gone"),
        "{events:?}"
    );
}

#[test]
fn a_camera_that_is_not_there_or_not_mjpeg_fails_at_connect() {
    // Nothing listens on this port (bound, then closed).
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let url = HttpUrl::parse(&format!("http://127.0.0.1:{port}/")).unwrap();
    let e = CameraSource::connect(CameraConfig::new("cam"), || {
        MjpegStream::connect(&url, Duration::from_millis(200), 1 << 20)
    })
    .unwrap_err();
    assert!(e.to_string().contains("cannot open the stream"), "{e}");
    // A server that answers with a single image.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    std::thread::spawn(move || {
        if let Ok((mut s, _)) = listener.accept() {
            let mut req = [0u8; 512];
            let _ = s.read(&mut req);
            let _ = s.write_all(b"HTTP/1.1 200 OK\r\nContent-Type: image/jpeg\r\n\r\n\xff\xd8");
        }
    });
    let url = HttpUrl::parse(&format!("http://{addr}/snapshot")).unwrap();
    let e = MjpegStream::connect(&url, Duration::from_millis(500), 1 << 20).unwrap_err();
    assert!(e.to_string().contains("image/jpeg"), "{e}");
    let _ = TcpStream::connect(addr);
}
