//! The bench's EM tracker as an NDI Aurora on a pseudo-terminal: the recorder opens the
//! pseudo-terminal's slave side as the tracker's serial port (through a symbolic link at a
//! fixed path, so that `rehearsal.toml` can name it) and speaks the NDI Combined API to it.
//!
//! The device is the tests' fake Aurora (`record/tests/ndi_fake.rs`, included here), written
//! from the protocol's documentation independently of the recorder's parser, with one tool
//! (port handle 0x0A) whose pose is the world's EM tip: missing while the robot is out of view.

use std::os::fd::OwnedFd;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use ctr_record::StopSignal;
use ctr_record::ndi::Transport;
use rustix::event::{PollFd, PollFlags, Timespec, poll};
use rustix::pty::{OpenptFlags, grantpt, openpt, ptsname, unlockpt};

use crate::world::World;

#[path = "../../record/tests/ndi_fake.rs"]
#[allow(dead_code, missing_docs, clippy::unwrap_used)]
mod ndi_fake;

use ndi_fake::{FakeAurora, FakePose};

/// The tracker, ready to serve.
pub struct Tracker {
    master: OwnedFd,
    link: PathBuf,
    fake: FakeAurora,
    /// Tracking replies sent.
    pub frames: Arc<AtomicU64>,
}

impl std::fmt::Debug for Tracker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tracker")
            .field("link", &self.link)
            .finish_non_exhaustive()
    }
}

impl Tracker {
    /// A new pseudo-terminal, its slave linked from `link` (an old link there is replaced;
    /// any other file is not).
    ///
    /// # Errors
    ///
    /// No pseudo-terminal, or `link` is a file that is not a symbolic link, or cannot be made.
    pub fn open(world: &Arc<World>, link: &Path) -> anyhow::Result<Self> {
        let master: OwnedFd = openpt(OpenptFlags::RDWR | OpenptFlags::NOCTTY)?;
        grantpt(&master)?;
        unlockpt(&master)?;
        let slave = PathBuf::from(
            ptsname(&master, Vec::new())?
                .into_string()
                .map_err(|_| anyhow::anyhow!("the pseudo-terminal's name is not UTF-8"))?,
        );
        if let Ok(meta) = std::fs::symlink_metadata(link) {
            anyhow::ensure!(
                meta.file_type().is_symlink(),
                "{} exists and is not a symbolic link: choose another --ndi-link",
                link.display()
            );
            std::fs::remove_file(link)?;
        }
        std::os::unix::fs::symlink(&slave, link).map_err(|e| {
            anyhow::anyhow!("cannot link {} to {}: {e}", link.display(), slave.display())
        })?;
        let mut fake = FakeAurora::new("ctr-bench").one_tool();
        let w = Arc::clone(world);
        fake.poses = Some(Box::new(move |_handle, _frame| {
            w.em_tip().map(|p| FakePose {
                q_wxyz: p.q_wxyz.map(|v| v as f32),
                position_mm: p.position_mm.map(|v| v as f32),
                rms_mm: p.rms_mm as f32,
            })
        }));
        Ok(Self {
            master,
            link: link.to_owned(),
            fake,
            frames: Arc::default(),
        })
    }

    /// The serial port path to give the recorder (the link).
    pub fn port(&self) -> &Path {
        &self.link
    }

    /// Answers the host until `stop`, then removes the link.
    ///
    /// # Errors
    ///
    /// The pseudo-terminal fails (not a host hanging up, which is waited out).
    pub fn run(mut self, stop: &StopSignal) -> anyhow::Result<()> {
        let result = self.serve(stop);
        let _ = std::fs::remove_file(&self.link);
        result
    }

    fn serve(&mut self, stop: &StopSignal) -> anyhow::Result<()> {
        let mut buf = [0u8; 4096];
        let ts = Timespec {
            tv_sec: 0,
            tv_nsec: 5_000_000,
        };
        while !stop.is_stopped() {
            let mut fds = [PollFd::new(&self.master, PollFlags::IN)];
            // With no host on the slave side the master reports a hang-up: wait for one.
            if poll(&mut fds, Some(&ts)).unwrap_or(0) == 0
                || !fds[0].revents().contains(PollFlags::IN)
            {
                std::thread::sleep(Duration::from_millis(2));
                continue;
            }
            let Ok(n) = rustix::io::read(&self.master, &mut buf) else {
                continue;
            };
            // The host's rate, from the line's settings (a pseudo-terminal carries no break).
            if let Ok(t) = rustix::termios::tcgetattr(&self.master) {
                self.fake.set_baud(t.output_speed())?;
            }
            let before = self.fake.frames_sent.len();
            self.fake.write_all(&buf[..n])?;
            let sent = self.fake.frames_sent.len() - before;
            self.frames.fetch_add(sent as u64, Ordering::Relaxed);
            // Only the count is needed: the fake's per-frame logs would grow all day.
            self.fake.frames_sent.clear();
            self.fake.reported.clear();
            self.fake.sent_at_nanos.clear();
            self.fake.log.clear();
            let mut out = [0u8; 4096];
            loop {
                let m = self.fake.read(&mut out, Duration::ZERO)?;
                if m == 0 {
                    break;
                }
                let mut rest = &out[..m];
                while !rest.is_empty() && !stop.is_stopped() {
                    match rustix::io::write(&self.master, rest) {
                        Ok(k) => rest = &rest[k..],
                        Err(_) => std::thread::sleep(Duration::from_millis(1)),
                    }
                }
            }
        }
        Ok(())
    }
}
