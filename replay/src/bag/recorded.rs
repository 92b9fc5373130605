//! What a replay carries over from the session besides the commands: the messages copied
//! verbatim into every replay (events, `/tf_static`, camera info and calibration channels) and
//! the cameras (each calibration channel with its image topic's frame times).

use std::path::Path;

use ctr_formats::msgs::{CameraCalibration, CameraInfo, CompressedImage};
use ctr_formats::{RawMessage, RosMessage, SessionReader, Warnings, topics};

use super::commands::decoded_if_present;
use crate::error::Result;

/// One recorded camera frame's times.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameTime {
    /// MCAP log time (ns).
    pub log_time_nanos: u64,
    /// MCAP publish time (ns).
    pub publish_time_nanos: u64,
    /// Header stamp (ns).
    pub stamp_nanos: u64,
    /// The frame's number (its sequence on the image topic).
    pub frame_index: u64,
}

/// A camera of the session: its recorded calibration and when it took frames.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedCamera {
    /// The last calibration message of the camera.
    pub calibration: CameraCalibration,
    /// Its image topic (`/<camera>/image/compressed`).
    pub image_topic: String,
    /// Its recorded frames, in time order (empty when the image topic is missing).
    pub frames: Vec<FrameTime>,
}

/// The messages every replay copies (events, `/tf_static`, camera info and calibration
/// channels) and the cameras (calibration channels with their image topics' frame times); a
/// camera without an image topic is kept without frames, with a warning.
pub(crate) fn copies_and_cameras(
    reader: &SessionReader,
    file: &Path,
    event_topic: &str,
    warnings: &mut Warnings,
) -> Result<(Vec<RawMessage>, Vec<RecordedCamera>)> {
    let channels = &reader.info().channels;
    let of_type = |ty: &str| -> Vec<&str> {
        channels
            .iter()
            .filter(|c| c.type_name == ty)
            .map(|c| c.topic.as_str())
            .collect()
    };
    let calibration_topics = of_type(CameraCalibration::TYPE_NAME);
    let mut copied: Vec<&str> = of_type(CameraInfo::TYPE_NAME);
    copied.extend(&calibration_topics);
    copied.extend(
        [event_topic, topics::TF_STATIC]
            .into_iter()
            .filter(|t| reader.info().channel(t).is_some()),
    );
    let copies = if copied.is_empty() {
        Vec::new()
    } else {
        reader.raw_messages(&copied)?
    };
    let mut cameras = Vec::new();
    for topic in calibration_topics {
        let Some(calibration) = decoded_if_present::<CameraCalibration>(reader, file, topic)?
            .and_then(|msgs| msgs.into_iter().last())
        else {
            continue;
        };
        let prefix = topic.strip_suffix("/calibration").unwrap_or(topic);
        let image_topic = format!("{prefix}/image/compressed");
        let frames = match decoded_if_present::<CompressedImage>(reader, file, &image_topic)? {
            Some(images) => images
                .into_iter()
                .map(|m| FrameTime {
                    log_time_nanos: m.log_time_nanos,
                    publish_time_nanos: m.publish_time_nanos,
                    stamp_nanos: m.msg.header.stamp.to_nanos(),
                    frame_index: u64::from(m.sequence),
                })
                .collect(),
            None => {
                warnings.push(
                    format!("camera {}", calibration.msg.camera),
                    format!("no image topic {image_topic}; no frame times for it"),
                );
                Vec::new()
            }
        };
        cameras.push(RecordedCamera {
            calibration: calibration.msg,
            image_topic,
            frames,
        });
    }
    Ok((copies, cameras))
}
