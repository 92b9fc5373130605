//! `ctr-analyze`: the 2D pixel shape-error report of CTR sessions (the paper's Section V-B),
//! and the segmentation and camera calibration it is built on.
//!
//! The main job is [`report`]: [`report::make_report`] takes runs (recorded sessions and
//! `ctr-replay bag --render` replays of them), segments the robot in every frame of the
//! measured phases, compares each centerline with the desired shape of its instant projected
//! through the camera's calibration, and writes per target, phase and camera the maximum pixel
//! shape error of QP Shape and DLS Tip and their reduction ratio, the per-run and per-frame
//! tables, the computation time per waypoint, the paper's Figs. 8 and 9 and `index.html`.
//! Its steps, each usable on its own:
//!
//! - [`segment`]: the robot's centerline in a frame, in pixels (x right, y down, the centre of
//!   pixel column c, row r at (c, r)), base first ([`Segmenter::segment`]).
//! - [`session`]: a session's events, cameras, frames and backgrounds, and every frame of a
//!   camera segmented in parallel ([`Session::segment_camera`]).
//! - [`calibrate`]: a camera's 3x4 projection from robot-frame points (m) and pixels
//!   (normalized DLT, then Levenberg–Marquardt), from a session's calibration phase
//!   ([`calibrate::session::calibrate_camera`]) or as the session recorded it.
//! - [`metrics`]: the pixel shape errors of one frame; [`curve`]: polyline helpers
//!   (resampling, point-to-polyline distance); [`image_io`]: decoding and writing images.
//!
//! Segmenting one frame: a grey tube on a pink background, entering from the left.
//!
//! ```
//! use ctr_analyze::{Background, BaseHint, RgbImage, SegmentSettings, Segmenter};
//!
//! let (w, h) = (320u32, 180u32);
//! let pink = [208u8, 146, 134];
//! let mut background = RgbImage { width: w, height: h, data: pink.repeat((w * h) as usize) };
//! let mut frame = background.clone();
//! for y in 0..h {
//!     for x in 0..250 {
//!         // A tube of radius 4 px along y = 90.3, anti-aliased at its edges.
//!         let coverage = (4.5 - (y as f64 - 90.3).abs()).clamp(0.0, 1.0);
//!         let i = ((y * w + x) * 3) as usize;
//!         for c in 0..3 {
//!             let v = pink[c] as f64 + (120.0 - pink[c] as f64) * coverage;
//!             frame.data[i + c] = v.round() as u8;
//!         }
//!     }
//! }
//! background.data[0] = 207; // any image of the scene without the robot
//! let segmenter = Segmenter::new(Background::from_image(background), SegmentSettings::default())?;
//! let seg = segmenter.segment(frame.view(), &BaseHint::Pixel { x: 20.0, y: 90.0, direction: None });
//! assert!(seg.is_ok());
//! let [x0, y0] = seg.centerline[0];
//! assert!((x0 - 20.0).abs() < 1.0 && (y0 - 90.3).abs() < 0.2);
//! let tip = seg.tip.unwrap();
//! assert!((tip[0] - 249.5).abs() < 1.0, "{tip:?}");
//! assert!(seg.centerline.iter().all(|p| (p[1] - 90.3).abs() < 0.2));
//! # Ok::<(), ctr_analyze::AnalyzeError>(())
//! ```
//!
//! For a session, [`Session::segment_camera`] builds the background from the frames before
//! the `insertion` event and takes the base from the recorded calibration; for one frame at a
//! time, keep a [`Segmenter`] per camera and call [`Segmenter::segment`] (it is `Sync`).

pub mod calibrate;
pub mod curve;
pub mod error;
pub mod image_io;
pub mod metrics;
pub mod report;
pub mod segment;
pub mod session;

pub use calibrate::{
    CalibrationEstimate, CalibrationSettings, Correspondence, Projection, estimate_projection,
};
pub use error::{AnalyzeError, Result};
pub use image_io::{ImageRef, RgbImage};
pub use segment::{
    Background, BaseChoice, BaseHint, ImageBorder, SegmentSettings, SegmentStatus, Segmentation,
    Segmenter, Threshold, TracedBy,
};
pub use session::{BaseSource, CameraSegmentation, FrameSegmentation, Session};
