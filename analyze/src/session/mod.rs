//! A recorded session as the analyzer reads it ([`Session`]): its events (the phases), the
//! cameras and their frames, the background of each camera (the median of its frames before
//! the `insertion` event), the calibration the session recorded, and segmenting every frame
//! of a camera in parallel ([`Session::segment_camera`], [`segment_frames`]). Times are log
//! times (ns), which the recorder takes from the session's clock.

use std::path::Path;

use ctr_formats::events::EventKind;
use ctr_formats::msgs::{CameraCalibration, CompressedImage, SessionEvent};
use ctr_formats::{ReadOptions, RosMessage, SessionReader, Stamped, topics};
use rayon::prelude::*;
use serde::Serialize;

use crate::calibrate::Projection;
use crate::error::{AnalyzeError, Result};
use crate::image_io::RgbImage;
use crate::segment::{
    Background, BaseHint, SegmentSettings, SegmentStatus, Segmentation, Segmenter,
};

/// One `/session/event` message.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Event {
    /// Log time (ns).
    pub log_time_nanos: u64,
    /// Name, e.g. `insertion`, `calibration_point` ([`EventKind::name`]; a name this build
    /// does not know is kept as it is).
    pub name: String,
    /// Detail (JSON text).
    pub detail: String,
}

/// The calibration a session recorded for a camera (`/<camera>/calibration`).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedCalibration {
    /// The projection (robot frame m to pixels).
    pub projection: Projection,
    /// Image size (px).
    pub width: u32,
    /// Image size (px).
    pub height: u32,
    /// `true` (the simulated bench's), `estimated` or `configured`.
    pub source: String,
}

/// Where the base of the robot is taken from when segmenting a session.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BaseSource {
    /// The insertion point through the calibration the session recorded (the robot entering
    /// from an image border if there is none).
    Recorded,
    /// The insertion point through this projection.
    Projection(Projection),
    /// This hint.
    Hint(BaseHint),
}

/// The segmentation of one frame of a session.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameSegmentation {
    /// Index of the frame on its topic.
    pub index: usize,
    /// Log time (ns).
    pub log_time_nanos: u64,
    /// The image's header stamp (ns).
    pub stamp_nanos: u64,
    /// The result.
    #[serde(flatten)]
    pub segmentation: Segmentation,
}

/// Every frame of one camera, segmented.
#[derive(Clone, Debug)]
pub struct CameraSegmentation {
    /// The camera.
    pub camera: String,
    /// How many frames the background median was taken over.
    pub background_frames: usize,
    /// The base hint used.
    pub base: BaseHint,
    /// One result per frame, in log-time order.
    pub frames: Vec<FrameSegmentation>,
}

/// A session file opened for analysis.
#[derive(Debug)]
pub struct Session {
    reader: SessionReader,
    name: String,
    events: Vec<Event>,
}

impl Session {
    /// Opens a session file.
    ///
    /// # Errors
    ///
    /// The reader's error if it is not a readable MCAP file; [`AnalyzeError::Session`] if its
    /// events do not decode.
    pub fn open(path: &Path) -> Result<Self> {
        Self::open_with(path, ReadOptions::default())
    }

    /// [`Session::open`] with reading `options` (a strict reader refuses a damaged chunk).
    ///
    /// # Errors
    ///
    /// As [`Session::open`].
    pub fn open_with(path: &Path, options: ReadOptions) -> Result<Self> {
        Self::from_reader(
            SessionReader::open_with(path, options)?,
            &path.display().to_string(),
        )
    }

    /// A session from an opened reader; `name` names it in errors.
    ///
    /// # Errors
    ///
    /// As [`Session::open`].
    pub fn from_reader(reader: SessionReader, name: &str) -> Result<Self> {
        // In log-time order, as the reader returns them.
        let events: Vec<Event> = decoded_or_empty::<SessionEvent>(&reader, topics::SESSION_EVENT)?
            .into_iter()
            .map(|m| Event {
                log_time_nanos: m.log_time_nanos,
                name: m.msg.event,
                detail: m.msg.detail,
            })
            .collect();
        Ok(Self {
            reader,
            name: name.to_owned(),
            events,
        })
    }

    /// The messages of `topic` decoded as `M` in log-time order, none if the file has no such
    /// topic.
    ///
    /// # Errors
    ///
    /// The reader's error if the topic has another type or does not decode.
    pub fn decoded_or_empty<M: RosMessage>(&self, topic: &str) -> Result<Vec<Stamped<M>>> {
        decoded_or_empty(&self.reader, topic)
    }

    /// The file's name as given.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The reader.
    pub fn reader(&self) -> &SessionReader {
        &self.reader
    }

    /// The events, in time order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The log time of the first event of `kind`.
    pub fn event_time(&self, kind: EventKind) -> Option<u64> {
        self.events
            .iter()
            .find(|e| e.name == kind.name())
            .map(|e| e.log_time_nanos)
    }

    pub(crate) fn error(&self, reason: impl Into<String>) -> AnalyzeError {
        AnalyzeError::Session {
            session: self.name.clone(),
            reason: reason.into(),
        }
    }

    /// The cameras: every `<name>` with a `/<name>/image/compressed` topic, sorted.
    pub fn cameras(&self) -> Vec<String> {
        let mut cams: Vec<String> = self
            .reader
            .info()
            .channels
            .iter()
            .filter_map(|c| {
                c.topic
                    .strip_prefix('/')
                    .and_then(|t| t.strip_suffix("/image/compressed"))
                    .map(str::to_owned)
            })
            .collect();
        cams.sort();
        cams.dedup();
        cams
    }

    /// The last calibration recorded for `camera`, if any.
    ///
    /// # Errors
    ///
    /// The reader's error if the topic does not decode.
    pub fn recorded_calibration(&self, camera: &str) -> Result<Option<RecordedCalibration>> {
        let topic = topics::camera_calibration_topic(camera);
        let msgs = self.decoded_or_empty::<CameraCalibration>(&topic)?;
        Ok(msgs.into_iter().last().map(|m| RecordedCalibration {
            projection: Projection::from_row_major(&m.msg.projection),
            width: m.msg.width,
            height: m.msg.height,
            source: m.msg.source,
        }))
    }

    /// The frames of `camera`, in log-time order (still compressed).
    ///
    /// # Errors
    ///
    /// [`AnalyzeError::Session`] if the camera has no image topic; the reader's error if the
    /// messages do not decode.
    pub fn frames(&self, camera: &str) -> Result<Vec<Stamped<CompressedImage>>> {
        let topic = topics::camera_image_topic(camera);
        if self.reader.info().channel(&topic).is_none() {
            return Err(self.error(format!(
                "no topic {topic} (cameras: {})",
                self.cameras().join(", ")
            )));
        }
        Ok(self.reader.decoded::<CompressedImage>(&topic)?)
    }

    /// The background of `camera`: the median of its frames logged before the `insertion`
    /// event (frames that do not decode are skipped).
    ///
    /// # Errors
    ///
    /// [`AnalyzeError::Session`] if there is no `insertion` event or no decodable frame before
    /// it.
    pub fn background(
        &self,
        camera: &str,
        frames: &[Stamped<CompressedImage>],
    ) -> Result<Background> {
        let insertion = EventKind::Insertion;
        let insertion_nanos = self.event_time(insertion).ok_or_else(|| {
            self.error(format!(
                "no `{insertion}` event: the background frames are unknown"
            ))
        })?;
        let decoded: Vec<RgbImage> = frames
            .par_iter()
            .filter(|f| f.log_time_nanos < insertion_nanos)
            .filter_map(|f| RgbImage::decode(camera, &f.msg.data).ok())
            .collect();
        if decoded.is_empty() {
            return Err(self.error(format!(
                "no decodable frame of {camera} before the `{insertion}` event"
            )));
        }
        let views: Vec<_> = decoded.iter().map(RgbImage::view).collect();
        Background::median(&views)
    }

    /// The base hint for `camera` from `source`.
    ///
    /// # Errors
    ///
    /// The reader's error if the recorded calibration does not decode.
    pub fn base_hint(&self, camera: &str, source: &BaseSource) -> Result<BaseHint> {
        Ok(match source {
            BaseSource::Recorded => self
                .recorded_calibration(camera)?
                .map_or(BaseHint::Border, |c| c.projection.base_hint()),
            BaseSource::Projection(p) => p.base_hint(),
            BaseSource::Hint(h) => *h,
        })
    }

    /// Segments every frame of `camera` (in parallel) against the background of its
    /// pre-insertion frames.
    ///
    /// # Errors
    ///
    /// As [`Session::frames`], [`Session::background`]; [`AnalyzeError::BadSetting`].
    pub fn segment_camera(
        &self,
        camera: &str,
        settings: &SegmentSettings,
        base: &BaseSource,
    ) -> Result<CameraSegmentation> {
        let frames = self.frames(camera)?;
        let background = self.background(camera, &frames)?;
        let background_frames = background.frames();
        let segmenter = Segmenter::new(background, settings.clone())?;
        let base = self.base_hint(camera, base)?;
        Ok(CameraSegmentation {
            camera: camera.to_owned(),
            background_frames,
            base,
            frames: segment_frames(&segmenter, &frames, &base),
        })
    }
}

/// The messages of `topic` decoded as `M` in log-time order, none if `reader` has no such
/// topic (see [`Session::decoded_or_empty`]).
fn decoded_or_empty<M: RosMessage>(reader: &SessionReader, topic: &str) -> Result<Vec<Stamped<M>>> {
    if reader.info().channel(topic).is_none() {
        return Ok(Vec::new());
    }
    Ok(reader.decoded::<M>(topic)?)
}

/// Decodes and segments `frames` in parallel (rayon); a frame that does not decode gets
/// [`SegmentStatus::DecodeFailed`].
pub fn segment_frames(
    segmenter: &Segmenter,
    frames: &[Stamped<CompressedImage>],
    base: &BaseHint,
) -> Vec<FrameSegmentation> {
    frames
        .par_iter()
        .enumerate()
        .map(|(index, f)| {
            let segmentation = match RgbImage::decode("frame", &f.msg.data) {
                Ok(img) => segmenter.segment(img.view(), base),
                Err(e) => Segmentation::failed(SegmentStatus::DecodeFailed, e.to_string()),
            };
            FrameSegmentation {
                index,
                log_time_nanos: f.log_time_nanos,
                stamp_nanos: f.msg.header.stamp.to_nanos(),
                segmentation,
            }
        })
        .collect()
}
