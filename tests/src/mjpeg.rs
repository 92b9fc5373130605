//! A fake MJPEG-over-HTTP camera for the recorder's tests: what mjpg-streamer serves
//! (`multipart/x-mixed-replace`), written from that format, not an independent implementation.

use std::io::{Read, Write};
use std::net::TcpListener;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Serves `frames` in a loop at 30 fps to every client until `stop`; the stream's URL (on
/// 127.0.0.1, a port the system chose).
pub fn serve_loop(frames: Arc<Vec<Vec<u8>>>, stop: Arc<AtomicBool>) -> String {
    let listener = TcpListener::bind("127.0.0.1:0").expect("a loopback port for the camera");
    let url = format!(
        "http://{}/?action=stream",
        listener
            .local_addr()
            .expect("a bound listener has an address")
    );
    std::thread::spawn(move || {
        for conn in listener.incoming() {
            let Ok(mut s) = conn else { return };
            let (frames, stop) = (Arc::clone(&frames), Arc::clone(&stop));
            std::thread::spawn(move || {
                let mut req = [0u8; 1024];
                let _ = s.read(&mut req);
                let head = "HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace;\
                            boundary=boundarydonotcross\r\n\r\n";
                if s.write_all(head.as_bytes()).is_err() {
                    return;
                }
                for f in frames.iter().cycle() {
                    if stop.load(Ordering::SeqCst) {
                        return;
                    }
                    let part = format!(
                        "--boundarydonotcross\r\nContent-Type: image/jpeg\r\nContent-Length: \
                         {}\r\n\r\n",
                        f.len()
                    );
                    if s.write_all(part.as_bytes()).is_err()
                        || s.write_all(f).is_err()
                        || s.write_all(b"\r\n").is_err()
                    {
                        return;
                    }
                    std::thread::sleep(Duration::from_millis(33));
                }
            });
        }
    });
    url
}
