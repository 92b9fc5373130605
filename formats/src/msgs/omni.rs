//! `omni_msgs` types of the ROS 2 Geomagic Touch driver: stylus state and button events.

use serde::{Deserialize, Serialize};

use super::{Header, Pose, Vector3};

/// `omni_msgs/msg/OmniState`: the stylus pose (m), motor currents (A) and velocity (m/s).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct OmniState {
    pub header: Header,
    pub locked: bool,
    pub close_gripper: bool,
    pub pose: Pose,
    pub current: Vector3,
    pub velocity: Vector3,
}

/// `omni_msgs/msg/OmniButtonEvent`: 1 while a button is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct OmniButtonEvent {
    pub grey_button: i32,
    pub white_button: i32,
}
