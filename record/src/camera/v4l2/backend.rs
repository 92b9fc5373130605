//! The hardware layer (feature `v4l2`): [`CaptureDevice`] on a real `/dev/videoN` through the
//! `moq-v4l` bindings (the kernel's `videodev2.h` checked in: no libclang, no system library).
//! Everything else of V4L2 capture is in [`super::source`] and tested against a mock; this file
//! is what only a camera can test.
//!
//! - Open: `VIDIOC_QUERYCAP` must show video capture and streaming I/O.
//! - Negotiate: `VIDIOC_S_FMT` with `MJPG` at the requested size (else the current size), then
//!   `VIDIOC_S_PARM` with the requested rate; the answers are the format reported.
//! - Stream: memory-mapped buffers. `moq-v4l` gives a buffer back to the driver when the next
//!   one is asked for, so the device waits for a filled buffer with `poll` first and only then
//!   dequeues: a timeout never leaves the queue in a state the next call cannot continue from.

use std::io;
use std::path::{Path, PathBuf};
use std::time::Duration;

use moq_v4l::buffer::{Flags, Type};
use moq_v4l::capability::Flags as CapFlags;
use moq_v4l::format::FourCC;
use moq_v4l::io::mmap::Stream;
use moq_v4l::io::traits::CaptureStream;
use moq_v4l::video::Capture;
use moq_v4l::video::capture::Parameters;
use moq_v4l::{Device, Fraction};

use super::device::{
    BufferMeta, CaptureDevice, Format, FormatRequest, FourCc, Frame, TimestampClock,
};

/// A V4L2 capture device.
pub struct V4l2Device {
    path: PathBuf,
    card: String,
    device: Device,
    stream: Option<Stream<'static>>,
    /// Whether a dequeued buffer is held (the stream gives it back on the next `next`).
    held: bool,
}

impl V4l2Device {
    /// Opens `path` and checks that it captures video by streaming I/O.
    ///
    /// # Errors
    ///
    /// It cannot be opened, or is not a streaming capture device.
    pub fn open(path: &Path) -> io::Result<Self> {
        let device = Device::with_path(path)
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
        let caps = device.query_caps()?;
        for (flag, what) in [
            (CapFlags::VIDEO_CAPTURE, "video capture"),
            (CapFlags::STREAMING, "streaming I/O"),
        ] {
            if !caps.capabilities.contains(flag) {
                return Err(io::Error::new(
                    io::ErrorKind::Unsupported,
                    format!("{} ({}) has no {what}", path.display(), caps.card),
                ));
            }
        }
        Ok(Self {
            path: path.to_path_buf(),
            card: caps.card,
            device,
            stream: None,
            held: false,
        })
    }
}

impl CaptureDevice for V4l2Device {
    fn describe(&self) -> String {
        format!("{} ({})", self.path.display(), self.card)
    }

    fn negotiate(&mut self, request: &FormatRequest) -> io::Result<Format> {
        let mut want = self.device.format()?;
        if let Some((w, h)) = request.size {
            want.width = w;
            want.height = h;
        }
        want.fourcc = FourCC::new(&FourCc::MJPG.0);
        let got = self.device.set_format(&want)?;
        let interval = match request.fps {
            Some(fps) => Some(self.device.set_params(&Parameters::with_fps(fps))?.interval),
            None => self.device.params().ok().map(|p| p.interval),
        };
        let interval = interval
            .map(|f: Fraction| (f.numerator, f.denominator))
            .filter(|&(n, d)| n > 0 && d > 0);
        Ok(Format {
            fourcc: FourCc(got.fourcc.repr),
            width: got.width,
            height: got.height,
            interval,
        })
    }

    fn start(&mut self, buffers: u32) -> io::Result<u32> {
        // Mapped here; queued and streamed on the first frame (as the bindings do it).
        self.stream = Some(Stream::with_buffers(
            &self.device,
            Type::VideoCapture,
            buffers,
        )?);
        self.held = false;
        Ok(buffers)
    }

    fn next_frame(&mut self, timeout: Duration) -> io::Result<Option<Frame>> {
        let Some(stream) = self.stream.as_mut() else {
            return Err(io::Error::other("the device is not streaming"));
        };
        let wait_ms = i32::try_from(timeout.as_millis()).unwrap_or(i32::MAX);
        if !self.held {
            // The first frame: `next` queues every buffer, starts the stream and waits.
            stream.set_timeout(timeout);
            match CaptureStream::next(stream).map(|(d, m)| frame_of(d, m)) {
                Ok(frame) => {
                    self.held = true;
                    return Ok(Some(frame));
                }
                Err(e) if e.kind() == io::ErrorKind::TimedOut => {
                    // Streaming with every buffer queued and none held; `next` would queue one
                    // twice. When a buffer fills, hold it (its frame is lost, and the sequence
                    // numbers say so) so that `next` can go on as usual.
                    if stream.handle().poll(POLLIN, wait_ms)? == 0 {
                        return Ok(None);
                    }
                    CaptureStream::dequeue(stream)?;
                    self.held = true;
                }
                Err(e) => return Err(e),
            }
        }
        // Wait for a filled buffer before the held one goes back, so `next` does not block.
        if stream.handle().poll(POLLIN, wait_ms)? == 0 {
            return Ok(None);
        }
        CaptureStream::next(stream).map(|(d, m)| Some(frame_of(d, m)))
    }

    fn monotonic_now_nanos(&self) -> u64 {
        let t = rustix::time::clock_gettime(rustix::time::ClockId::Monotonic);
        u64::try_from(t.tv_sec).unwrap_or(0) * 1_000_000_000 + u64::try_from(t.tv_nsec).unwrap_or(0)
    }
}

/// `POLLIN`, as the bindings' `poll` takes it.
const POLLIN: i16 = 1;

/// A dequeued buffer's bytes (`bytesused` of them) and metadata, copied out.
fn frame_of(data: &[u8], meta: &moq_v4l::buffer::Metadata) -> Frame {
    let used = (meta.bytesused as usize).min(data.len());
    let clock = if meta.flags.contains(Flags::TIMESTAMP_MONOTONIC) {
        TimestampClock::Monotonic
    } else {
        TimestampClock::Other
    };
    let secs = u64::try_from(meta.timestamp.sec).unwrap_or(0);
    let micros = u64::try_from(meta.timestamp.usec).unwrap_or(0);
    Frame {
        meta: BufferMeta {
            sequence: meta.sequence,
            timestamp_nanos: secs
                .saturating_mul(1_000_000_000)
                .saturating_add(micros * 1000),
            clock,
            error: meta.flags.contains(Flags::ERROR),
        },
        data: data[..used].to_vec(),
    }
}
