//! V4L2 cameras (`device = "/dev/videoN"`): the seam over a capture device ([`device`]), the
//! recording logic over it ([`source`]: format negotiation, buffer cycling, sequence gaps as
//! drops, the driver's timestamps), and the hardware layer on a real device ([`backend`],
//! behind the cargo feature `v4l2`; without it, [`open_device`] says how to get it).

#[cfg(feature = "v4l2")]
pub mod backend;
pub mod device;
pub mod source;

pub use device::{BufferMeta, CaptureDevice, Format, FormatRequest, FourCc, Frame, TimestampClock};
pub use source::{DEFAULT_BUFFERS, SequenceGaps, V4l2Config, V4l2Source};

/// Whether this build can capture from V4L2 devices (the feature `v4l2`).
pub const AVAILABLE: bool = cfg!(feature = "v4l2");

/// Opens the V4L2 device at `path`.
///
/// # Errors
///
/// It cannot be opened or does not stream video; or this build has no V4L2 capture.
#[cfg(feature = "v4l2")]
pub fn open_device(path: &std::path::Path) -> std::io::Result<backend::V4l2Device> {
    backend::V4l2Device::open(path)
}

/// Without the feature `v4l2` there is no device to open.
///
/// # Errors
///
/// Always: this build has no V4L2 capture.
#[cfg(not(feature = "v4l2"))]
pub fn open_device(path: &std::path::Path) -> std::io::Result<NoDevice> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        format!(
            "{}: this ctr-record was built without V4L2 capture; build it with `cargo build \
             --release -p ctr-record --features v4l2` (no system library needed), or serve the \
             camera as MJPEG over HTTP (url = ...)",
            path.display()
        ),
    ))
}

/// The device type of a build without the feature `v4l2`: never constructed.
#[cfg(not(feature = "v4l2"))]
#[derive(Debug)]
pub enum NoDevice {}

#[cfg(not(feature = "v4l2"))]
impl CaptureDevice for NoDevice {
    fn describe(&self) -> String {
        match *self {}
    }
    fn negotiate(&mut self, _: &FormatRequest) -> std::io::Result<Format> {
        match *self {}
    }
    fn start(&mut self, _: u32) -> std::io::Result<u32> {
        match *self {}
    }
    fn next_frame(&mut self, _: std::time::Duration) -> std::io::Result<Option<Frame>> {
        match *self {}
    }
    fn monotonic_now_nanos(&self) -> u64 {
        match *self {}
    }
}
