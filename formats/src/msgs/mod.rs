//! The message structs: one set of serde structs for every type the toolchain writes, laid out
//! field for field as their ROS 2 `.msg` definitions so that CDR (de)serialization through serde
//! matches what ROS 2 tools expect. SI units inside messages (REP 103).

mod bytes;
pub mod ctr;
pub mod geometry;
pub mod nav;
pub mod omni;
pub mod sensor;
pub mod std_msgs;
pub mod tf2;

pub use ctr::{CameraCalibration, ControllerStep, EmSample, LoopStep, SessionEvent};
pub use geometry::{
    Point, PointStamped, Pose, PoseStamped, Quaternion, Transform, TransformStamped, Vector3,
};
pub use nav::Path;
pub use omni::{OmniButtonEvent, OmniState};
pub use sensor::{CameraInfo, CompressedImage, JointState, RegionOfInterest};
pub use std_msgs::{Header, Time};
pub use tf2::TfMessage;

use serde::{Serialize, de::DeserializeOwned};

/// A message type with its ROS 2 name. The schema text (the `.msg` definition with its
/// dependencies in the concatenated form) comes from the schema registry.
pub trait RosMessage: Serialize + DeserializeOwned + Send + 'static {
    /// The full ROS 2 type name, e.g. `sensor_msgs/msg/CompressedImage`.
    const TYPE_NAME: &'static str;
}

macro_rules! ros_message {
    ($($ty:ty => $name:literal),* $(,)?) => {
        $(impl RosMessage for $ty {
            const TYPE_NAME: &'static str = $name;
        })*
    };
}

ros_message! {
    CompressedImage => "sensor_msgs/msg/CompressedImage",
    CameraInfo => "sensor_msgs/msg/CameraInfo",
    JointState => "sensor_msgs/msg/JointState",
    PoseStamped => "geometry_msgs/msg/PoseStamped",
    PointStamped => "geometry_msgs/msg/PointStamped",
    Path => "nav_msgs/msg/Path",
    TfMessage => "tf2_msgs/msg/TFMessage",
    OmniState => "omni_msgs/msg/OmniState",
    OmniButtonEvent => "omni_msgs/msg/OmniButtonEvent",
    EmSample => "ctr_msgs/msg/EmSample",
    ControllerStep => "ctr_msgs/msg/ControllerStep",
    SessionEvent => "ctr_msgs/msg/SessionEvent",
    CameraCalibration => "ctr_msgs/msg/CameraCalibration",
    LoopStep => "ctr_msgs/msg/LoopStep",
    // The nested types, which can be topics of their own too.
    Time => "builtin_interfaces/msg/Time",
    Header => "std_msgs/msg/Header",
    Point => "geometry_msgs/msg/Point",
    Vector3 => "geometry_msgs/msg/Vector3",
    Quaternion => "geometry_msgs/msg/Quaternion",
    Pose => "geometry_msgs/msg/Pose",
    Transform => "geometry_msgs/msg/Transform",
    TransformStamped => "geometry_msgs/msg/TransformStamped",
    RegionOfInterest => "sensor_msgs/msg/RegionOfInterest",
}
