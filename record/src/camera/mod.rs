//! Cameras: MJPEG over HTTP (mjpg-streamer, ustreamer, IP cameras). Without I/O: the multipart
//! stream and the JPEG check ([`multipart`]). Over TCP: the stream's `GET` ([`http`]). The
//! recording source wraps it ([`source`]): each complete JPEG goes out byte for byte as a
//! `CompressedImage`, never decoded. V4L2 devices: [`v4l2`]. A camera's known calibration is
//! read with `ctr_formats::calibration_file`.

pub mod http;
pub mod intrinsics;
pub mod multipart;
pub mod source;
pub mod v4l2;

pub use http::{HttpUrl, MjpegStream};
pub use multipart::{MultipartParser, Part, PartError};
pub use source::{CameraConfig, CameraSource, FrameStream};
