//! An OpenIGTLink server (PLUS Server, 3D Slicer) as a recording source: a TCP client that
//! reads its messages and records the configured devices. A TRANSFORM or POSITION of a device
//! in `transforms` goes to its topic as a `PoseStamped` in metres (OpenIGTLink lengths are
//! millimetres by the convention of PLUS and Slicer), frame `<name>` (the server's reference
//! frame); an IMAGE of a device in `images` goes to `/<camera>/image/compressed` as PNG
//! (lossless, so the pixels are kept, and what the report decodes like the cameras' JPEG). The
//! stamp is the message header's timestamp, mapped once per connection onto the host clock.
//! A bad CRC, a message that does not parse, a device not configured and an image PNG cannot
//! hold are counted; a body above the limit drops the connection (nothing allocated); a lost
//! connection is `device_lost`, reconnected with back-off, `device_back`.

use std::collections::BTreeMap;
use std::io::{self, Read};
use std::net::TcpStream;
use std::time::Duration;

use ctr_formats::events::EventKind;
use ctr_formats::msgs::{CompressedImage, Header, Point, Pose, PoseStamped, Quaternion};
use ctr_formats::topics;

use super::message::{Content, IgtlError, IgtlReader, ImageContent, Message};
use crate::clock::DeviceOffset;
use crate::error::{RecordError, Result};
use crate::net::connect_tcp;
use crate::source::{ChannelSpec, FaultCounts, Publisher, Source, StopSignal, retry_with_backoff};

/// An OpenIGTLink source's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct IgtlConfig {
    /// The source's name (the poses' frame).
    pub name: String,
    /// The server's host.
    pub host: String,
    /// Its port (18944 by OpenIGTLink's convention).
    pub port: u16,
    /// Device name → topic, for TRANSFORM and POSITION.
    pub transforms: BTreeMap<String, String>,
    /// Device name → camera name, for IMAGE.
    pub images: BTreeMap<String, String>,
    /// The largest body accepted (bytes).
    pub max_body: u64,
    /// First and longest wait between attempts to reconnect.
    pub retry: (Duration, Duration),
}

impl IgtlConfig {
    /// `name` at `host:port`, bodies up to 64 MiB, reconnected after 0.5 s, then up to every 8 s.
    pub fn new(name: &str, host: &str, port: u16) -> Self {
        Self {
            name: name.to_owned(),
            host: host.to_owned(),
            port,
            transforms: BTreeMap::new(),
            images: BTreeMap::new(),
            max_body: 64 << 20,
            retry: (Duration::from_millis(500), Duration::from_secs(8)),
        }
    }
}

/// A connection to the server.
struct Connection {
    stream: TcpStream,
    reader: IgtlReader,
    /// The sender's clock on the host's, anchored at the connection's first stamped message.
    clock: DeviceOffset,
}

fn connect(config: &IgtlConfig) -> io::Result<Connection> {
    let stream = connect_tcp(
        &config.host,
        config.port,
        Duration::from_secs(2),
        Duration::from_millis(100),
    )?;
    Ok(Connection {
        stream,
        reader: IgtlReader::new(config.max_body),
        clock: DeviceOffset::default(),
    })
}

/// The OpenIGTLink client as a source.
pub struct IgtlSource {
    config: IgtlConfig,
    connection: Option<Connection>,
    faults: FaultCounts,
    /// Local channel of each transform device and each image device.
    transform_channels: BTreeMap<String, usize>,
    image_channels: BTreeMap<String, usize>,
}

impl std::fmt::Debug for IgtlSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("IgtlSource")
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

/// The rotation (column by column, as TRANSFORM sends it) as a unit quaternion (x, y, z, w).
fn quaternion(m: &[f32; 12]) -> [f64; 4] {
    let r = |row: usize, col: usize| f64::from(m[col * 3 + row]);
    let (m00, m11, m22) = (r(0, 0), r(1, 1), r(2, 2));
    let trace = m00 + m11 + m22;
    let q = if trace > 0.0 {
        let s = (trace + 1.0).sqrt() * 2.0;
        [
            (r(2, 1) - r(1, 2)) / s,
            (r(0, 2) - r(2, 0)) / s,
            (r(1, 0) - r(0, 1)) / s,
            s / 4.0,
        ]
    } else if m00 > m11 && m00 > m22 {
        let s = (1.0 + m00 - m11 - m22).sqrt() * 2.0;
        [
            s / 4.0,
            (r(0, 1) + r(1, 0)) / s,
            (r(0, 2) + r(2, 0)) / s,
            (r(2, 1) - r(1, 2)) / s,
        ]
    } else if m11 > m22 {
        let s = (1.0 + m11 - m00 - m22).sqrt() * 2.0;
        [
            (r(0, 1) + r(1, 0)) / s,
            s / 4.0,
            (r(1, 2) + r(2, 1)) / s,
            (r(0, 2) - r(2, 0)) / s,
        ]
    } else {
        let s = (1.0 + m22 - m00 - m11).sqrt() * 2.0;
        [
            (r(0, 2) + r(2, 0)) / s,
            (r(1, 2) + r(2, 1)) / s,
            s / 4.0,
            (r(1, 0) - r(0, 1)) / s,
        ]
    };
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if n > 0.0 {
        q.map(|v| v / n)
    } else {
        [0.0, 0.0, 0.0, 1.0]
    }
}

/// A 2D uint8 or uint16 image of 1, 3 or 4 components as PNG; why not, otherwise.
fn png(img: &ImageContent) -> std::result::Result<Vec<u8>, String> {
    use image::ImageEncoder;
    let [i, j, k] = img.sub_size.map(u32::from);
    // A 2D frame is (w, h, 1); pyigtl sends a 2D array as (1, w, h).
    let (w, h) = match (i, j, k) {
        (w, h, 1) => (w, h),
        (1, w, h) => (w, h),
        _ => return Err(format!("a volume of {i}x{j}x{k}")),
    };
    let color = match (img.scalar_type, img.components) {
        (3, 1) => image::ExtendedColorType::L8,
        (3, 3) => image::ExtendedColorType::Rgb8,
        (3, 4) => image::ExtendedColorType::Rgba8,
        (5, 1) => image::ExtendedColorType::L16,
        (t, c) => return Err(format!("scalar type {t} with {c} component(s)")),
    };
    // PNG's 16-bit samples are big-endian.
    let pixels: std::borrow::Cow<'_, [u8]> = if img.scalar_type == 5 && !img.big_endian {
        img.pixels
            .chunks_exact(2)
            .flat_map(|b| [b[1], b[0]])
            .collect::<Vec<u8>>()
            .into()
    } else {
        img.pixels.as_slice().into()
    };
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(&pixels, w, h, color)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

impl IgtlSource {
    /// Connects now, so an unreachable server fails before the recording starts.
    ///
    /// # Errors
    ///
    /// No connection.
    pub fn connect(config: IgtlConfig) -> Result<Self> {
        let connection = connect(&config).map_err(|e| RecordError::Source {
            source_name: config.name.clone(),
            reason: format!("cannot connect to {}:{}: {e}", config.host, config.port),
        })?;
        let mut transform_channels = BTreeMap::new();
        let mut image_channels = BTreeMap::new();
        let mut k = 0;
        for device in config.transforms.keys() {
            transform_channels.insert(device.clone(), k);
            k += 1;
        }
        for device in config.images.keys() {
            image_channels.insert(device.clone(), k);
            k += 1;
        }
        Ok(Self {
            config,
            connection: Some(connection),
            faults: FaultCounts::default(),
            transform_channels,
            image_channels,
        })
    }

    /// The faults counted.
    pub fn fault_counter(&self) -> FaultCounts {
        self.faults.clone()
    }

    fn stamp(c: &mut Connection, m: &Message, host_nanos: u64) -> u64 {
        match m.header.timestamp_nanos {
            Some(sent) => c.clock.map(sent, host_nanos),
            None => host_nanos,
        }
    }

    /// Records one message.
    fn record(&self, out: &mut Publisher, c: &mut Connection, m: Message) -> Result<()> {
        let device = m.header.device_name.clone();
        let host = out.clock().log_time(0);
        let stamp = Self::stamp(c, &m, host);
        match &m.content {
            Content::Transform(t) => {
                let Some(&ch) = self.transform_channels.get(&device) else {
                    self.faults.add("unconfigured_device", 1);
                    return Ok(());
                };
                let [x, y, z, w] = quaternion(t);
                let pose = Pose {
                    position: Point {
                        x: f64::from(t[9]) * 1e-3,
                        y: f64::from(t[10]) * 1e-3,
                        z: f64::from(t[11]) * 1e-3,
                    },
                    orientation: Quaternion { x, y, z, w },
                };
                let msg = PoseStamped {
                    header: Header::new(stamp, &self.config.name),
                    pose,
                };
                out.publish(ch, stamp, &msg)?;
            }
            Content::Position {
                position,
                quaternion,
            } => {
                let Some(&ch) = self.transform_channels.get(&device) else {
                    self.faults.add("unconfigured_device", 1);
                    return Ok(());
                };
                let [x, y, z, w] = quaternion.unwrap_or([0.0, 0.0, 0.0, 1.0]).map(f64::from);
                let msg = PoseStamped {
                    header: Header::new(stamp, &self.config.name),
                    pose: Pose {
                        position: Point {
                            x: f64::from(position[0]) * 1e-3,
                            y: f64::from(position[1]) * 1e-3,
                            z: f64::from(position[2]) * 1e-3,
                        },
                        orientation: Quaternion { x, y, z, w },
                    },
                };
                out.publish(ch, stamp, &msg)?;
            }
            Content::Image(img) => {
                let Some((&ch, camera)) = self
                    .image_channels
                    .get(&device)
                    .zip(self.config.images.get(&device))
                else {
                    self.faults.add("unconfigured_device", 1);
                    return Ok(());
                };
                match png(img) {
                    Ok(data) => {
                        let msg = CompressedImage {
                            header: Header::new(stamp, &format!("{camera}_optical")),
                            format: "png".into(),
                            data,
                        };
                        out.publish(ch, stamp, &msg)?;
                    }
                    Err(_) => self.faults.add("image_not_recordable", 1),
                }
            }
            Content::Status { .. } | Content::Other(_) => {}
        }
        Ok(())
    }

    /// Reads `c` until it fails or `stop`; why it ended, if it failed.
    fn follow(
        &self,
        c: &mut Connection,
        out: &mut Publisher,
        stop: &StopSignal,
    ) -> Result<Option<String>> {
        let mut buf = vec![0u8; 256 << 10];
        while !stop.is_stopped() {
            while let Some(m) = c.reader.next_message() {
                match m {
                    Ok(m) => self.record(out, c, m)?,
                    Err(e @ IgtlError::TooLarge { .. }) => {
                        self.faults.add("too_large", 1);
                        return Ok(Some(e.to_string()));
                    }
                    Err(IgtlError::BadCrc { .. }) => self.faults.add("bad_crc", 1),
                    Err(IgtlError::Malformed { .. }) => self.faults.add("malformed", 1),
                }
            }
            match c.stream.read(&mut buf) {
                Ok(0) => return Ok(Some("the server closed the connection".into())),
                Ok(n) => c.reader.push(&buf[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock
                            | io::ErrorKind::TimedOut
                            | io::ErrorKind::Interrupted
                    ) => {}
                Err(e) => return Ok(Some(e.to_string())),
            }
        }
        Ok(None)
    }
}

impl Source for IgtlSource {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        let mut c: Vec<ChannelSpec> = self
            .config
            .transforms
            .values()
            .map(|t| ChannelSpec::of::<PoseStamped>(t))
            .collect();
        c.extend(
            self.config
                .images
                .values()
                .map(|cam| ChannelSpec::of::<CompressedImage>(&topics::camera_image_topic(cam))),
        );
        c
    }

    fn fault_counts(&self) -> Option<FaultCounts> {
        Some(self.faults.clone())
    }

    fn run(&mut self, out: &mut Publisher, stop: &StopSignal) -> Result<()> {
        let mut connection = self.connection.take();
        while !stop.is_stopped() {
            let Some(mut c) = connection.take() else {
                let config = &self.config;
                match retry_with_backoff(stop, config.retry, || connect(config).ok()) {
                    Some(c) => {
                        out.session_event(
                            out.clock().log_time(0),
                            EventKind::DeviceBack,
                            "connected",
                        )?;
                        connection = Some(c);
                        continue;
                    }
                    None => break,
                }
            };
            if let Some(why) = self.follow(&mut c, out, stop)? {
                out.session_event(
                    out.clock().log_time(0),
                    EventKind::DeviceLost,
                    &format!("the connection is gone: {why}"),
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
    fn rotations_become_unit_quaternions() {
        // 90 degrees about z, column by column: (0,1,0), (-1,0,0), (0,0,1).
        let m = [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 3.0];
        let q = quaternion(&m);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for (a, b) in q.iter().zip([0.0, 0.0, h, h]) {
            assert!((a - b).abs() < 1e-6, "{q:?}");
        }
        // 180 degrees about x (trace -1).
        let m = [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0];
        let q = quaternion(&m);
        assert!((q[0].abs() - 1.0).abs() < 1e-6, "{q:?}");
    }
}
