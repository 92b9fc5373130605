//! The seam between V4L2 capture and the hardware: [`CaptureDevice`], what a video device
//! does for the recorder (negotiate a format, map buffers and stream, hand out filled buffers
//! with the driver's metadata), and the plain types it speaks. The logic over it is
//! [`super::source`]; the one implementation on a real `/dev/videoN` is [`super::backend`]
//! (feature `v4l2`); the tests drive a mock.

use std::fmt;
use std::io;
use std::time::Duration;

/// A four-character pixel format code (`MJPG`, `YUYV`).
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct FourCc(pub [u8; 4]);

impl FourCc {
    /// Motion JPEG: each buffer holds one JPEG (what the recorder stores as it is).
    pub const MJPG: FourCc = FourCc(*b"MJPG");
    /// Plain JPEG, which some drivers report for the same stream.
    pub const JPEG: FourCc = FourCc(*b"JPEG");

    /// Whether each buffer of this format is a JPEG.
    pub fn is_jpeg(self) -> bool {
        self == Self::MJPG || self == Self::JPEG
    }
}

impl fmt::Debug for FourCc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

impl fmt::Display for FourCc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for &b in &self.0 {
            let c = if b.is_ascii_graphic() || b == b' ' {
                char::from(b)
            } else {
                '?'
            };
            write!(f, "{c}")?;
        }
        Ok(())
    }
}

/// What the recorder asks the camera for: MJPEG, and the size and rate when given (else the
/// camera's current ones).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FormatRequest {
    /// Frame width and height (px).
    pub size: Option<(u32, u32)>,
    /// Frames per second.
    pub fps: Option<u32>,
}

/// What the driver set (`VIDIOC_S_FMT` and `VIDIOC_S_PARM` answer with the format they chose,
/// which may differ from the request).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Format {
    /// Pixel format.
    pub fourcc: FourCc,
    /// Frame width (px).
    pub width: u32,
    /// Frame height (px).
    pub height: u32,
    /// The frame interval as `(numerator, denominator)` seconds, when the driver gives one.
    pub interval: Option<(u32, u32)>,
}

impl Format {
    /// Frames per second, when the interval is known.
    pub fn fps(&self) -> Option<f64> {
        match self.interval {
            Some((n, d)) if n > 0 => Some(f64::from(d) / f64::from(n)),
            _ => None,
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}x{}", self.fourcc, self.width, self.height)?;
        match self.fps() {
            Some(fps) => write!(f, " at {fps:.3} fps"),
            None => write!(f, " (rate unknown)"),
        }
    }
}

/// The clock the driver stamps buffers with (`V4L2_BUF_FLAG_TIMESTAMP_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimestampClock {
    /// `CLOCK_MONOTONIC`, when the frame was captured (UVC: its first packet).
    Monotonic,
    /// Copied from elsewhere or unknown: only the spacing is trusted.
    Other,
}

/// A filled buffer's metadata (`struct v4l2_buffer`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BufferMeta {
    /// The driver's frame counter; a jump of more than one means frames were lost.
    pub sequence: u32,
    /// The capture time on [`BufferMeta::clock`] (ns).
    pub timestamp_nanos: u64,
    /// Which clock `timestamp_nanos` is on.
    pub clock: TimestampClock,
    /// `V4L2_BUF_FLAG_ERROR`: the driver says the data may be corrupt.
    pub error: bool,
}

/// A filled buffer: its metadata and a copy of the bytes the driver used (the buffer itself
/// goes back to the driver on the next [`CaptureDevice::next_frame`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// The metadata.
    pub meta: BufferMeta,
    /// `bytesused` bytes of the buffer.
    pub data: Vec<u8>,
}

/// A video capture device, as far as the recorder uses one.
pub trait CaptureDevice: Send {
    /// The device's name for messages (`/dev/video0 (HD USB Camera)`).
    fn describe(&self) -> String;

    /// Asks for MJPEG at `request`; what the driver set.
    ///
    /// # Errors
    ///
    /// The device refused the request outright.
    fn negotiate(&mut self, request: &FormatRequest) -> io::Result<Format>;

    /// Maps `buffers` buffers, queues them all and starts streaming; how many the driver gave.
    ///
    /// # Errors
    ///
    /// The device cannot stream.
    fn start(&mut self, buffers: u32) -> io::Result<u32>;

    /// Waits up to `timeout` for the next filled buffer, copies it out and gives the previous
    /// one back to the driver; `Ok(None)` if none came in time.
    ///
    /// # Errors
    ///
    /// The device is gone (unplugged: `ENODEV`) or failed.
    fn next_frame(&mut self, timeout: Duration) -> io::Result<Option<Frame>>;

    /// `CLOCK_MONOTONIC` now (ns): what [`TimestampClock::Monotonic`] stamps are mapped with.
    fn monotonic_now_nanos(&self) -> u64;
}
