//! `tf2_msgs/msg/TFMessage`: the frames robot, em and the cameras.

use serde::{Deserialize, Serialize};

use super::TransformStamped;

/// `tf2_msgs/msg/TFMessage`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}
