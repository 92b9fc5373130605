//! A V4L2 camera as a recording source, over any [`CaptureDevice`]: MJPEG negotiated when the
//! device opens (the format the driver chose is what is reported, and a camera that will not
//! give JPEG is refused), its memory-mapped buffers cycled one frame at a time (each frame is
//! copied out and its buffer given back), every complete JPEG written byte for byte to
//! `/<name>/image/compressed` (zero padding after the end-of-image marker, which some UVC
//! cameras leave, is cut off).
//!
//! - Stamps: `header.stamp` is the driver's capture time. A `CLOCK_MONOTONIC` stamp is mapped
//!   onto the host's wall clock with the offset between the two clocks read when the stream
//!   starts (the same clock, so the mapping is exact); a stamp on another clock is anchored at
//!   the first frame. `log_time` is the host's.
//! - Drops: a jump in the driver's sequence numbers counts the missing frames as dropped on
//!   the image channel (`recording_stats`); a sequence that goes back (the driver restarted)
//!   starts counting afresh.
//! - Faults: a buffer the driver flags as an error (`buffer_error`) and data that is not a
//!   complete JPEG (`incomplete_jpeg`) are counted and skipped.
//! - An unplugged device (`ENODEV`), or no frame for `lost_after`, is a `device_lost` event;
//!   the source reopens it with back-off, negotiates again, and writes `device_back`.

use std::io;
use std::time::{Duration, Instant};

use ctr_formats::events::EventKind;
use ctr_formats::msgs::{CompressedImage, Header};

use super::device::{CaptureDevice, Format, FormatRequest, TimestampClock};
use crate::camera::multipart::is_complete_jpeg;
use crate::camera::source::{CameraConfig, camera_channels, publish_camera_info};
use crate::clock::{DeviceOffset, system_now_nanos};
use crate::error::{RecordError, Result};
use crate::source::{ChannelSpec, FaultCounts, Publisher, Source, StopSignal, retry_with_backoff};

/// How long one wait for a frame lasts before the stop flag is looked at again.
const POLL: Duration = Duration::from_millis(200);

/// Buffers asked of the driver: enough that a frame being copied never makes the driver wait.
pub const DEFAULT_BUFFERS: u32 = 4;

/// A V4L2 camera's settings beyond the common ones.
#[derive(Debug, Clone, PartialEq)]
pub struct V4l2Config {
    /// Name, intrinsics, calibration, lost and retry times.
    pub camera: CameraConfig,
    /// The format asked for.
    pub request: FormatRequest,
    /// Buffers asked of the driver.
    pub buffers: u32,
}

/// An open, streaming device and what it was opened with.
struct Streaming<D> {
    device: D,
    format: Format,
    /// Host wall time minus `CLOCK_MONOTONIC`, read when the stream started (ns).
    monotonic_offset: i128,
}

/// Opens `device` for recording: MJPEG negotiated, buffers mapped, streaming started.
fn start<D: CaptureDevice>(mut device: D, config: &V4l2Config) -> io::Result<Streaming<D>> {
    let format = device.negotiate(&config.request)?;
    if !format.fourcc.is_jpeg() {
        return Err(io::Error::new(
            io::ErrorKind::Unsupported,
            format!(
                "{} gives {format} when asked for MJPEG; only MJPEG is recorded (choose a size \
                 and rate at which it offers MJPG: v4l2-ctl --list-formats-ext)",
                device.describe()
            ),
        ));
    }
    if let Some(info) = &config.camera.camera_info
        && (info.width, info.height) != (format.width, format.height)
    {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{} gives {}x{} frames, but the intrinsics are for {}x{}",
                device.describe(),
                format.width,
                format.height,
                info.width,
                info.height
            ),
        ));
    }
    let granted = device.start(config.buffers.max(2))?;
    if granted == 0 {
        return Err(io::Error::other(format!(
            "{} mapped no buffers",
            device.describe()
        )));
    }
    let host = system_now_nanos();
    let mono = device.monotonic_now_nanos();
    Ok(Streaming {
        device,
        format,
        monotonic_offset: i128::from(host) - i128::from(mono),
    })
}

/// Counts the frames missing between driver sequence numbers.
#[derive(Debug, Default, Clone, Copy)]
pub struct SequenceGaps {
    last: Option<u32>,
}

impl SequenceGaps {
    /// The frames lost before `sequence` (0 for the first, the next, or a restart).
    pub fn missing_before(&mut self, sequence: u32) -> u64 {
        let missing = match self.last {
            Some(last) => {
                let step = sequence.wrapping_sub(last);
                // A step back (or a jump of half the counter) is a restart, not a loss.
                if step == 0 || step >= 1 << 31 {
                    0
                } else {
                    u64::from(step - 1)
                }
            }
            None => 0,
        };
        self.last = Some(sequence);
        missing
    }
}

/// `data` without zero bytes after its last end-of-image marker.
fn trim_padding(data: &mut Vec<u8>) {
    let end = data.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    data.truncate(end);
}

/// The camera as a source; `open` (re)opens the device.
pub struct V4l2Source<D: CaptureDevice, F: FnMut() -> io::Result<D> + Send> {
    config: V4l2Config,
    open: F,
    streaming: Option<Streaming<D>>,
    faults: FaultCounts,
}

impl<D: CaptureDevice, F: FnMut() -> io::Result<D> + Send> std::fmt::Debug for V4l2Source<D, F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("V4l2Source")
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl<D: CaptureDevice, F: FnMut() -> io::Result<D> + Send> V4l2Source<D, F> {
    /// Opens and starts the device now, so a missing camera or one without MJPEG fails before
    /// the recording starts.
    ///
    /// # Errors
    ///
    /// The device cannot be opened, gives no MJPEG, or cannot stream.
    pub fn connect(config: V4l2Config, mut open: F) -> Result<Self> {
        let streaming =
            open()
                .and_then(|d| start(d, &config))
                .map_err(|e| RecordError::Source {
                    source_name: config.camera.name.clone(),
                    reason: e.to_string(),
                })?;
        Ok(Self {
            config,
            open,
            streaming: Some(streaming),
            faults: FaultCounts::default(),
        })
    }

    /// The format the driver set when the device was last opened.
    pub fn format(&self) -> Option<Format> {
        self.streaming.as_ref().map(|s| s.format)
    }

    /// The device's name, when open.
    pub fn describe(&self) -> Option<String> {
        self.streaming.as_ref().map(|s| s.device.describe())
    }

    /// Reopens until the device streams again or `stop`, with back-off.
    fn reopen(&mut self, stop: &StopSignal) -> Option<Streaming<D>> {
        let (open, config) = (&mut self.open, &self.config);
        retry_with_backoff(stop, config.camera.retry, || {
            open().and_then(|d| start(d, config)).ok()
        })
    }

    /// Records from `s` until it fails, stalls or `stop`; why it ended, if it failed.
    fn follow(
        &mut self,
        s: &mut Streaming<D>,
        out: &mut Publisher,
        stop: &StopSignal,
    ) -> Result<Option<String>> {
        let frame_id = format!("{}_optical", self.config.camera.name);
        let mut anchor = DeviceOffset::default();
        let mut gaps = SequenceGaps::default();
        let mut last_frame = Instant::now();
        while !stop.is_stopped() {
            let frame = match s.device.next_frame(POLL) {
                Err(e) if e.raw_os_error() == Some(19) => {
                    return Ok(Some("the device is gone (unplugged)".into()));
                }
                Err(e) => return Ok(Some(e.to_string())),
                Ok(None) => {
                    if last_frame.elapsed() >= self.config.camera.lost_after {
                        return Ok(Some(format!(
                            "no frame for {:.1} s",
                            self.config.camera.lost_after.as_secs_f64()
                        )));
                    }
                    continue;
                }
                Ok(Some(f)) => f,
            };
            last_frame = Instant::now();
            let meta = frame.meta;
            let missing = gaps.missing_before(meta.sequence);
            if missing > 0 {
                out.count_drops(0, missing);
            }
            if meta.error {
                self.faults.add("buffer_error", 1);
                continue;
            }
            let mut data = frame.data;
            trim_padding(&mut data);
            if !is_complete_jpeg(&data) {
                self.faults.add("incomplete_jpeg", 1);
                continue;
            }
            let host = out.clock().log_time(0);
            let stamp = match meta.clock {
                TimestampClock::Monotonic => {
                    u64::try_from(i128::from(meta.timestamp_nanos) + s.monotonic_offset)
                        .unwrap_or(host)
                }
                TimestampClock::Other => anchor.map(meta.timestamp_nanos, host),
            };
            let msg = CompressedImage {
                header: Header::new(stamp, &frame_id),
                format: "jpeg".into(),
                data,
            };
            out.publish(0, stamp, &msg)?;
        }
        Ok(None)
    }
}

impl<D: CaptureDevice, F: FnMut() -> io::Result<D> + Send> Source for V4l2Source<D, F> {
    fn name(&self) -> &str {
        &self.config.camera.name
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        camera_channels(&self.config.camera)
    }

    fn fault_counts(&self) -> Option<FaultCounts> {
        Some(self.faults.clone())
    }

    fn run(&mut self, out: &mut Publisher, stop: &StopSignal) -> Result<()> {
        publish_camera_info(&self.config.camera, out)?;
        let mut streaming = self.streaming.take();
        while !stop.is_stopped() {
            let Some(mut s) = streaming.take() else {
                match self.reopen(stop) {
                    Some(s) => {
                        let detail = format!("streaming {}", s.format);
                        out.session_event(out.clock().log_time(0), EventKind::DeviceBack, &detail)?;
                        streaming = Some(s);
                        continue;
                    }
                    None => break,
                }
            };
            if let Some(why) = self.follow(&mut s, out, stop)? {
                out.session_event(out.clock().log_time(0), EventKind::DeviceLost, &why)?;
            } else {
                streaming = Some(s);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequence_jumps_count_the_frames_between() {
        let mut g = SequenceGaps::default();
        assert_eq!(g.missing_before(7), 0);
        assert_eq!(g.missing_before(8), 0);
        assert_eq!(g.missing_before(11), 2);
        // Around the counter's end.
        let mut g = SequenceGaps::default();
        g.missing_before(u32::MAX - 1);
        assert_eq!(g.missing_before(1), 2);
        // A restart is not a loss, and counting goes on from it.
        assert_eq!(g.missing_before(0), 0);
        assert_eq!(g.missing_before(2), 1);
        assert_eq!(g.missing_before(2), 0);
    }

    #[test]
    fn zero_padding_after_the_image_is_cut() {
        let mut v = vec![0xFF, 0xD8, 1, 0xFF, 0xD9, 0, 0];
        trim_padding(&mut v);
        assert_eq!(v, [0xFF, 0xD8, 1, 0xFF, 0xD9]);
        let mut v = vec![0, 0];
        trim_padding(&mut v);
        assert!(v.is_empty());
    }
}
