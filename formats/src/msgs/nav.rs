//! `nav_msgs/msg/Path`: the desired shape and the modelled backbone as pose sequences.

use serde::{Deserialize, Serialize};

use super::{Header, PoseStamped};

/// `nav_msgs/msg/Path`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Path {
    /// Stamp and frame of the whole path.
    pub header: Header,
    /// The poses along the path.
    pub poses: Vec<PoseStamped>,
}
