//! The bench's cameras as IP cameras: each serves MJPEG over HTTP on its own loopback port
//! (`multipart/x-mixed-replace`, as mjpg-streamer and most IP cameras do), rendering what the
//! world shows at the scenario's frame rate for every client that connects.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use ctr_record::StopSignal;

use crate::world::World;

const BOUNDARY: &str = "ctrbenchframe";

/// One camera's server.
#[derive(Debug)]
pub struct CameraServer {
    listener: TcpListener,
    camera: usize,
    /// Frames sent (to every client together).
    pub frames: Arc<AtomicU64>,
}

impl CameraServer {
    /// Binds camera `camera` (its index in the scenario) on `addr` (a loopback address).
    ///
    /// # Errors
    ///
    /// Not loopback, or the port cannot be bound.
    pub fn bind(camera: usize, addr: SocketAddr) -> anyhow::Result<Self> {
        anyhow::ensure!(addr.ip().is_loopback(), "{addr} is not a loopback address");
        let listener = TcpListener::bind(addr)
            .map_err(|e| anyhow::anyhow!("camera {camera} at {addr}: {e}"))?;
        listener.set_nonblocking(true)?;
        Ok(Self {
            listener,
            camera,
            frames: Arc::default(),
        })
    }

    /// The address it serves on.
    pub fn addr(&self) -> Option<SocketAddr> {
        self.listener.local_addr().ok()
    }

    /// Accepts clients and streams to each on its own thread until `stop`.
    pub fn run(self, world: &Arc<World>, stop: &StopSignal) {
        std::thread::scope(|scope| {
            while !stop.is_stopped() {
                match self.listener.accept() {
                    Ok((stream, _)) => {
                        let frames = Arc::clone(&self.frames);
                        scope.spawn(move || {
                            // A client that goes away ends its stream; nothing else to do.
                            let _ = stream_to(stream, world, self.camera, stop, &frames);
                        });
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(20)),
                }
            }
        });
    }
}

/// Streams frames to one client: the request is read (any path is the stream), the
/// multipart head sent, then one JPEG part per frame period.
fn stream_to(
    mut s: TcpStream,
    world: &World,
    camera: usize,
    stop: &StopSignal,
    frames: &AtomicU64,
) -> anyhow::Result<()> {
    s.set_nonblocking(false)?;
    s.set_read_timeout(Some(Duration::from_secs(5)))?;
    s.set_write_timeout(Some(Duration::from_secs(5)))?;
    let mut request = Vec::new();
    let mut buf = [0u8; 1024];
    while !request.windows(4).any(|w| w == b"\r\n\r\n") && request.len() < 16 * 1024 {
        let n = s.read(&mut buf)?;
        if n == 0 {
            return Ok(());
        }
        request.extend_from_slice(&buf[..n]);
    }
    let head = format!(
        "HTTP/1.0 200 OK\r\nServer: ctr-bench\r\nCache-Control: no-cache\r\n\
         Content-Type: multipart/x-mixed-replace;boundary={BOUNDARY}\r\n\r\n"
    );
    s.write_all(head.as_bytes())?;
    let sim = &world.cameras()[camera];
    let fps = world.scenario().cameras[camera].fps;
    let period = Duration::from_secs_f64(1.0 / fps);
    let start = Instant::now();
    let mut index: u64 = 0;
    while !stop.is_stopped() {
        let due = start + period.mul_f64(index as f64);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let jpeg = sim.render_jpeg(&world.scene()?, index)?;
        let part = format!(
            "--{BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {}\r\n\r\n",
            jpeg.len()
        );
        s.write_all(part.as_bytes())?;
        s.write_all(&jpeg)?;
        s.write_all(b"\r\n")?;
        frames.fetch_add(1, Ordering::Relaxed);
        index += 1;
    }
    Ok(())
}
