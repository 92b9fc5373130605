//! An MJPEG camera as a recording source: every complete JPEG part goes to
//! `/<name>/image/compressed` byte for byte (`format = "jpeg"`, frame `<name>_optical`). Its
//! `header.stamp` is the capture time the server gives (`X-Timestamp`, as mjpg-streamer and
//! ustreamer send it; mapped once per connection onto the host clock), else the host's time
//! when the part arrived; `log_time` is the host's. A part that is not a complete JPEG, or that
//! is too large, is counted and skipped. A dropped connection, or no frame for a while, is a
//! `device_lost` event; the source reconnects with back-off and writes `device_back`. Given
//! the camera's intrinsics, it writes `/<name>/camera_info` once at the start, and given its
//! calibration (the projection from the robot frame), `/<name>/calibration`; both as every
//! camera source does ([`camera_channels`], [`publish_camera_info`]).

use std::io;
use std::time::{Duration, Instant};

use ctr_formats::events::EventKind;
use ctr_formats::msgs::{CameraCalibration, CameraInfo, CompressedImage, Header};
use ctr_formats::topics;

use super::http::MjpegStream;
use super::multipart::{Part, PartError};
use crate::clock::DeviceOffset;
use crate::error::{RecordError, Result};
use crate::source::{ChannelSpec, FaultCounts, Publisher, Source, StopSignal, retry_with_backoff};

/// A stream of multipart parts (the seam between the source and the network).
pub trait FrameStream: Send {
    /// The next part, or what was wrong; `Ok(None)` when nothing arrived for a moment.
    ///
    /// # Errors
    ///
    /// The stream is gone.
    fn next_part(&mut self) -> io::Result<Option<std::result::Result<Part, PartError>>>;
}

impl FrameStream for MjpegStream {
    fn next_part(&mut self) -> io::Result<Option<std::result::Result<Part, PartError>>> {
        MjpegStream::next_part(self)
    }
}

/// A camera source's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraConfig {
    /// The camera's name: topics `/<name>/...`.
    pub name: String,
    /// No frame for this long and the camera counts as lost.
    pub lost_after: Duration,
    /// First and longest wait between attempts to reconnect.
    pub retry: (Duration, Duration),
    /// Its intrinsics, written once to `/<name>/camera_info` when the recording starts.
    pub camera_info: Option<CameraInfo>,
    /// Its calibration, written once to `/<name>/calibration` when the recording starts.
    pub calibration: Option<CameraCalibration>,
}

impl CameraConfig {
    /// Camera `name`: lost after 2 s without a frame, reconnected after 0.5 s, then up to
    /// every 8 s.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            lost_after: Duration::from_secs(2),
            retry: (Duration::from_millis(500), Duration::from_secs(8)),
            camera_info: None,
            calibration: None,
        }
    }
}

/// A camera's channels: its images, then its intrinsics and its calibration when known.
pub(crate) fn camera_channels(config: &CameraConfig) -> Vec<ChannelSpec> {
    let mut c = vec![ChannelSpec::of::<CompressedImage>(
        &topics::camera_image_topic(&config.name),
    )];
    if config.camera_info.is_some() {
        c.push(ChannelSpec::of::<CameraInfo>(&topics::camera_info_topic(
            &config.name,
        )));
    }
    if config.calibration.is_some() {
        c.push(ChannelSpec::of::<CameraCalibration>(
            &topics::camera_calibration_topic(&config.name),
        ));
    }
    c
}

/// Writes the intrinsics and the calibration the camera was configured with (the channels of
/// [`camera_channels`] after the images), stamped now.
///
/// # Errors
///
/// Encoding failed.
pub(crate) fn publish_camera_info(config: &CameraConfig, out: &mut Publisher) -> Result<()> {
    let stamp = out.clock().log_time(0);
    let mut index = 1;
    if let Some(info) = &config.camera_info {
        let msg = CameraInfo {
            header: Header::new(stamp, &format!("{}_optical", config.name)),
            ..info.clone()
        };
        out.publish(index, stamp, &msg)?;
        index += 1;
    }
    if let Some(calibration) = &config.calibration {
        let msg = CameraCalibration {
            header: Header::new(stamp, "robot"),
            camera: config.name.clone(),
            ..calibration.clone()
        };
        out.publish(index, stamp, &msg)?;
    }
    Ok(())
}

/// The camera as a source; `open` (re)connects its stream.
pub struct CameraSource<S: FrameStream, F: FnMut() -> io::Result<S> + Send> {
    config: CameraConfig,
    open: F,
    stream: Option<S>,
    faults: FaultCounts,
}

impl<S: FrameStream, F: FnMut() -> io::Result<S> + Send> std::fmt::Debug for CameraSource<S, F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraSource")
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

/// Seconds in an `X-Timestamp` header (`1600000000.123456`) as nanoseconds.
fn parse_timestamp(text: &str) -> Option<u64> {
    let (secs, frac) = text.trim().split_once('.').unwrap_or((text.trim(), ""));
    let secs: u64 = secs.parse().ok()?;
    let digits: String = frac.chars().take(9).collect();
    let nanos: u64 = if digits.is_empty() {
        0
    } else {
        digits.parse::<u64>().ok()? * 10u64.pow(9 - u32::try_from(digits.len()).ok()?)
    };
    secs.checked_mul(1_000_000_000)?.checked_add(nanos)
}

impl<S: FrameStream, F: FnMut() -> io::Result<S> + Send> CameraSource<S, F> {
    /// Connects now, so an unreachable camera fails before the recording starts.
    ///
    /// # Errors
    ///
    /// The stream cannot be opened.
    pub fn connect(config: CameraConfig, mut open: F) -> Result<Self> {
        let stream = open().map_err(|e| RecordError::Source {
            source_name: config.name.clone(),
            reason: format!("cannot open the stream: {e}"),
        })?;
        Ok(Self {
            config,
            open,
            stream: Some(stream),
            faults: FaultCounts::default(),
        })
    }

    /// The faults counted (`incomplete_jpeg`, `bad_part`, `too_large`).
    pub fn fault_counter(&self) -> FaultCounts {
        self.faults.clone()
    }

    /// Reconnects until the stream opens or `stop`; waits with back-off between.
    fn reconnect(&mut self, stop: &StopSignal) -> Option<S> {
        let open = &mut self.open;
        retry_with_backoff(stop, self.config.retry, || open().ok())
    }

    /// Records from `stream` until it fails, stalls or `stop`; why it ended, if it failed.
    fn follow(
        &mut self,
        stream: &mut S,
        out: &mut Publisher,
        stop: &StopSignal,
    ) -> Result<Option<String>> {
        let frame = format!("{}_optical", self.config.name);
        let mut map = DeviceOffset::default();
        let mut last_frame = Instant::now();
        while !stop.is_stopped() {
            let part = match stream.next_part() {
                Err(e) => return Ok(Some(e.to_string())),
                Ok(None) => {
                    if last_frame.elapsed() >= self.config.lost_after {
                        return Ok(Some(format!(
                            "no frame for {:.1} s",
                            self.config.lost_after.as_secs_f64()
                        )));
                    }
                    continue;
                }
                Ok(Some(Err(PartError::TooLarge { .. }))) => {
                    self.faults.add("too_large", 1);
                    continue;
                }
                Ok(Some(Err(PartError::BadHeaders(_)))) => {
                    self.faults.add("bad_part", 1);
                    continue;
                }
                Ok(Some(Ok(part))) => part,
            };
            if !part.is_complete_jpeg() {
                self.faults.add("incomplete_jpeg", 1);
                continue;
            }
            last_frame = Instant::now();
            let host = out.clock().log_time(0);
            let stamp = match part.header("x-timestamp").and_then(parse_timestamp) {
                Some(device) => map.map(device, host),
                None => host,
            };
            let msg = CompressedImage {
                header: Header::new(stamp, &frame),
                format: "jpeg".into(),
                data: part.body,
            };
            out.publish(0, stamp, &msg)?;
        }
        Ok(None)
    }
}

impl<S: FrameStream, F: FnMut() -> io::Result<S> + Send> Source for CameraSource<S, F> {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        camera_channels(&self.config)
    }

    fn fault_counts(&self) -> Option<FaultCounts> {
        Some(self.faults.clone())
    }

    fn run(&mut self, out: &mut Publisher, stop: &StopSignal) -> Result<()> {
        publish_camera_info(&self.config, out)?;
        let mut stream = self.stream.take();
        while !stop.is_stopped() {
            let Some(mut s) = stream.take() else {
                match self.reconnect(stop) {
                    Some(s) => {
                        out.session_event(
                            out.clock().log_time(0),
                            EventKind::DeviceBack,
                            "streaming",
                        )?;
                        stream = Some(s);
                        continue;
                    }
                    None => break,
                }
            };
            if let Some(why) = self.follow(&mut s, out, stop)? {
                out.session_event(
                    out.clock().log_time(0),
                    EventKind::DeviceLost,
                    &format!("the stream is gone: {why}"),
                )?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn server_timestamps_are_seconds_with_a_fraction() {
        assert_eq!(parse_timestamp("12.5"), Some(12_500_000_000));
        assert_eq!(
            parse_timestamp("1600000000.000123"),
            Some(1_600_000_000_000_123_000)
        );
        assert_eq!(parse_timestamp("7"), Some(7_000_000_000));
        assert_eq!(parse_timestamp("x"), None);
    }
}
