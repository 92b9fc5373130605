//! `ctr-bench serve`: every device of the bench on its protocol, each on its own thread, until
//! the stop signal: the stylus and the motor node on DDS, the tracker on a pseudo-terminal,
//! the cameras over HTTP.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use ctr_record::StopSignal;

use crate::cameras::CameraServer;
use crate::dds::{DdsCounts, run_motor, run_stylus};
use crate::tracker::Tracker;
use crate::world::World;

/// Where the bench's devices are.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Addresses {
    /// The DDS domain of the stylus and the motor node (discovery on this host only).
    pub domain: u16,
    /// The first camera's HTTP port on 127.0.0.1; the next cameras take the next ports.
    pub http_port: u16,
    /// The symbolic link to the tracker's pseudo-terminal.
    pub ndi_link: PathBuf,
}

impl Default for Addresses {
    fn default() -> Self {
        Self {
            domain: 77,
            http_port: 8181,
            ndi_link: PathBuf::from("/tmp/ctr-bench-aurora"),
        }
    }
}

impl Addresses {
    /// Camera `i`'s address.
    pub fn camera(&self, i: usize) -> SocketAddr {
        let port = self.http_port.saturating_add(i as u16);
        SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port)
    }
}

/// What the devices did, for the status line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Progress {
    /// Scenario time (ms), 0 before it starts.
    pub t_ms: u64,
    /// Whether the scenario's clock runs.
    pub started: bool,
    /// Stylus samples published.
    pub stylus: u64,
    /// Joint commands applied and refused (malformed, out of limits, undecodable).
    pub commands: (u64, u64),
    /// Frames sent per camera.
    pub frames: Vec<u64>,
    /// Tracker frames sent.
    pub tracker_frames: u64,
}

/// Serves `world` at `addr` until `stop` (or, with `exit_at_end`, a second after the scenario
/// ended); `progress` is called about once a second.
///
/// # Errors
///
/// A device cannot start (a port in use, no pseudo-terminal, no DDS participant); or a device
/// thread fails while serving (the others are stopped first).
pub fn serve(
    world: &Arc<World>,
    addr: &Addresses,
    stop: &StopSignal,
    exit_at_end: bool,
    mut progress: impl FnMut(&Progress),
) -> anyhow::Result<()> {
    let cameras: Vec<CameraServer> = (0..world.cameras().len())
        .map(|i| CameraServer::bind(i, addr.camera(i)))
        .collect::<anyhow::Result<_>>()?;
    let tracker = Tracker::open(world, &addr.ndi_link)?;
    let counts = DdsCounts::default();
    let frames: Vec<_> = cameras.iter().map(|c| Arc::clone(&c.frames)).collect();
    let tracker_frames = Arc::clone(&tracker.frames);
    let counts = &counts;
    std::thread::scope(|scope| {
        let mut threads = vec![
            scope.spawn(move || stop_on_error(stop, run_stylus(world, addr.domain, stop, counts))),
            scope.spawn(move || stop_on_error(stop, run_motor(world, addr.domain, stop, counts))),
            scope.spawn(move || stop_on_error(stop, tracker.run(stop))),
        ];
        for c in cameras {
            threads.push(scope.spawn(|| {
                c.run(world, stop);
                Ok(())
            }));
        }
        let mut ended_at: Option<Instant> = None;
        while !stop.is_stopped() {
            std::thread::sleep(Duration::from_millis(200));
            if world.ended() && exit_at_end {
                let at = *ended_at.get_or_insert_with(Instant::now);
                if at.elapsed() > Duration::from_secs(1) {
                    stop.stop();
                }
            }
            progress(&Progress {
                t_ms: world.t_ms(),
                started: world.started(),
                stylus: counts.stylus.load(Ordering::Relaxed),
                commands: {
                    let (ok, refused) = world.command_counts();
                    (ok, refused + counts.bad_commands.load(Ordering::Relaxed))
                },
                frames: frames.iter().map(|f| f.load(Ordering::Relaxed)).collect(),
                tracker_frames: tracker_frames.load(Ordering::Relaxed),
            });
        }
        let mut first_error = None;
        for t in threads {
            match t.join() {
                Ok(Ok(())) => {}
                Ok(Err(e)) => {
                    first_error.get_or_insert(e);
                }
                Err(_) => {
                    first_error.get_or_insert(anyhow::anyhow!("a device thread panicked"));
                }
            }
        }
        first_error.map_or(Ok(()), Err)
    })
}

/// A device's result; a failure stops the others.
fn stop_on_error(stop: &StopSignal, r: anyhow::Result<()>) -> anyhow::Result<()> {
    if r.is_err() {
        stop.stop();
    }
    r
}
