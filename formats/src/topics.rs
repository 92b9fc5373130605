//! The topic table: every topic a session file holds, with its type, rate, frame and meaning
//! (the record of the message layout; `formats/README.md` shows the same table), plus the
//! frame and joint names.

use std::fmt;

/// The robot base frame (REP 103: x forward, z up; metres).
pub const FRAME_ROBOT: &str = "robot";
/// The haptic stylus frame (Geomagic Touch).
pub const FRAME_STYLUS: &str = "stylus";
/// The EM tracker's field-generator frame.
pub const FRAME_EM: &str = "em";

/// The two cameras of the phantom bench.
pub const CAMERAS: [&str; 2] = ["cam_yz", "cam_xz"];
/// Joint names of `/ctr/joint_command`: translations `l1..l3` (m), rotations `a1..a3` (rad).
pub const JOINT_NAMES: [&str; 6] = ["l1", "l2", "l3", "a1", "a2", "a3"];

/// Stylus state (`omni_msgs/msg/OmniState`).
pub const PHANTOM_STATE: &str = "/phantom/state";
/// Stylus buttons (`omni_msgs/msg/OmniButtonEvent`).
pub const PHANTOM_BUTTON: &str = "/phantom/button";
/// The commanded tip position (`geometry_msgs/msg/PointStamped`).
pub const TIP_COMMAND: &str = "/ctr/tip_command";
/// The measured tip pose in the robot frame (`geometry_msgs/msg/PoseStamped`).
pub const EM_TIP_POSE: &str = "/aurora/tip/pose";
/// The raw EM sample with its quality (`ctr_msgs/msg/EmSample`).
pub const EM_TIP_SAMPLE: &str = "/aurora/tip/sample";
/// Joint commands (`sensor_msgs/msg/JointState`).
pub const JOINT_COMMAND: &str = "/ctr/joint_command";
/// The robot's measured joints in a real session (`sensor_msgs/msg/JointState`, from its motor
/// node; recorded as a `ros2` source).
pub const JOINT_STATE: &str = "/ctr/joint_state";
/// One record per control step (`ctr_msgs/msg/ControllerStep`).
pub const CONTROLLER_STEP: &str = "/ctr/controller_step";
/// The desired shape (`nav_msgs/msg/Path`).
pub const DESIRED_SHAPE: &str = "/ctr/desired_shape";
/// One record per step of the live control loop (`ctr_msgs/msg/LoopStep`).
pub const LOOP_STEP: &str = "/ctr/loop_step";
/// The modelled backbone (`nav_msgs/msg/Path`).
pub const BACKBONE: &str = "/ctr/backbone";
/// Phase boundaries and operator actions (`ctr_msgs/msg/SessionEvent`).
pub const SESSION_EVENT: &str = "/session/event";
/// Static transforms (`tf2_msgs/msg/TFMessage`).
pub const TF_STATIC: &str = "/tf_static";
/// Changing transforms (`tf2_msgs/msg/TFMessage`).
pub const TF: &str = "/tf";

/// `/<camera>/image/compressed`.
pub fn camera_image_topic(camera: &str) -> String {
    format!("/{camera}/image/compressed")
}

/// `/<camera>/camera_info`.
pub fn camera_info_topic(camera: &str) -> String {
    format!("/{camera}/camera_info")
}

/// `/<camera>/calibration`.
pub fn camera_calibration_topic(camera: &str) -> String {
    format!("/{camera}/calibration")
}

/// `<camera>_optical`: the camera's optical frame (x right, y down, z into the image).
pub fn camera_optical_frame(camera: &str) -> String {
    format!("{camera}_optical")
}

/// How often a topic is published.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// At a fixed rate (Hz).
    Hz(f64),
    /// Once per control step (the controller rate).
    ControlStep,
    /// When the value changes.
    OnChange,
    /// Once at the start.
    Once,
    /// Once at the start, again whenever it changes.
    OnceAndOnChange,
}

impl fmt::Display for Rate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rate::Hz(hz) if *hz >= 1000.0 => write!(f, "{} kHz", hz / 1000.0),
            Rate::Hz(hz) => write!(f, "{hz} Hz"),
            Rate::ControlStep => f.write_str("per control step"),
            Rate::OnChange => f.write_str("on change"),
            Rate::Once => f.write_str("once"),
            Rate::OnceAndOnChange => f.write_str("once, then on change"),
        }
    }
}

/// One row of the topic table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopicSpec {
    /// The topic name.
    pub topic: &'static str,
    /// The ROS 2 type, `pkg/msg/Type`.
    pub type_name: &'static str,
    /// How often it is published.
    pub rate: Rate,
    /// `header.frame_id` of its messages, `None` where the type has no header or the header's
    /// frame is empty (joint space, events, tf which names frames per transform).
    pub frame: Option<&'static str>,
    /// What it holds.
    pub description: &'static str,
}

macro_rules! spec {
    ($topic:expr, $ty:literal, $rate:expr, $frame:expr, $desc:literal) => {
        TopicSpec {
            topic: $topic,
            type_name: $ty,
            rate: $rate,
            frame: $frame,
            description: $desc,
        }
    };
}

/// Every topic of a session file.
pub const TOPICS: &[TopicSpec] = &[
    spec!(
        PHANTOM_STATE,
        "omni_msgs/msg/OmniState",
        Rate::Hz(1000.0),
        Some(FRAME_STYLUS),
        "Stylus pose (m), motor currents (A), velocity (m/s), lock and gripper flags"
    ),
    spec!(
        PHANTOM_BUTTON,
        "omni_msgs/msg/OmniButtonEvent",
        Rate::OnChange,
        None,
        "Grey and white stylus buttons, 1 while held"
    ),
    spec!(
        TIP_COMMAND,
        "geometry_msgs/msg/PointStamped",
        Rate::ControlStep,
        Some(FRAME_ROBOT),
        "Commanded tip position (m): the scaled stylus motion"
    ),
    spec!(
        EM_TIP_POSE,
        "geometry_msgs/msg/PoseStamped",
        Rate::Hz(40.0),
        Some(FRAME_ROBOT),
        "Measured tip pose, registered into the robot frame (m)"
    ),
    spec!(
        EM_TIP_SAMPLE,
        "ctr_msgs/msg/EmSample",
        Rate::Hz(40.0),
        Some(FRAME_ROBOT),
        "EM-tracker sample registered into the robot frame, with RMS error (m), status, and the \
         tracker's port status and frame number (0 from the bench)"
    ),
    spec!(
        "/cam_yz/image/compressed",
        "sensor_msgs/msg/CompressedImage",
        Rate::Hz(30.0),
        Some("cam_yz_optical"),
        "JPEG frames of the camera looking along x (the y-z plane)"
    ),
    spec!(
        "/cam_xz/image/compressed",
        "sensor_msgs/msg/CompressedImage",
        Rate::Hz(30.0),
        Some("cam_xz_optical"),
        "JPEG frames of the camera looking along y (the x-z plane)"
    ),
    spec!(
        "/cam_yz/camera_info",
        "sensor_msgs/msg/CameraInfo",
        Rate::OnceAndOnChange,
        Some("cam_yz_optical"),
        "Pinhole intrinsics k and projection p (px) of cam_yz"
    ),
    spec!(
        "/cam_xz/camera_info",
        "sensor_msgs/msg/CameraInfo",
        Rate::OnceAndOnChange,
        Some("cam_xz_optical"),
        "Pinhole intrinsics k and projection p (px) of cam_xz"
    ),
    spec!(
        "/cam_yz/calibration",
        "ctr_msgs/msg/CameraCalibration",
        Rate::Once,
        Some(FRAME_ROBOT),
        "3x4 projection robot frame (m) to cam_yz pixels"
    ),
    spec!(
        "/cam_xz/calibration",
        "ctr_msgs/msg/CameraCalibration",
        Rate::Once,
        Some(FRAME_ROBOT),
        "3x4 projection robot frame (m) to cam_xz pixels"
    ),
    spec!(
        JOINT_COMMAND,
        "sensor_msgs/msg/JointState",
        Rate::Hz(1000.0),
        None,
        "Joint commands l1 l2 l3 (m) a1 a2 a3 (rad) in position (velocity if known)"
    ),
    spec!(
        CONTROLLER_STEP,
        "ctr_msgs/msg/ControllerStep",
        Rate::ControlStep,
        None,
        "What each control step did: errors (m), fallback, solve time (s), status"
    ),
    spec!(
        LOOP_STEP,
        "ctr_msgs/msg/LoopStep",
        Rate::ControlStep,
        None,
        "Live sessions: each loop step's lateness and compute time (s), hold reason, measured minus commanded joints"
    ),
    spec!(
        DESIRED_SHAPE,
        "nav_msgs/msg/Path",
        Rate::OnChange,
        Some(FRAME_ROBOT),
        "The desired backbone shape as poses along it (m)"
    ),
    spec!(
        BACKBONE,
        "nav_msgs/msg/Path",
        Rate::ControlStep,
        Some(FRAME_ROBOT),
        "The modelled backbone after the step as poses along it (m)"
    ),
    spec!(
        SESSION_EVENT,
        "ctr_msgs/msg/SessionEvent",
        Rate::OnChange,
        None,
        "Phase boundaries and operator actions; in a real session also `device_lost` / \
         `device_back` (detail: the source)"
    ),
    spec!(
        TF_STATIC,
        "tf2_msgs/msg/TFMessage",
        Rate::Once,
        None,
        "Fixed transforms: robot to em, robot to the camera optical frames"
    ),
    spec!(
        TF,
        "tf2_msgs/msg/TFMessage",
        Rate::OnChange,
        None,
        "Transforms that change during the session (re-registrations)"
    ),
];

/// The table row of `topic`.
pub fn topic_spec(topic: &str) -> Option<&'static TopicSpec> {
    TOPICS.iter().find(|s| s.topic == topic)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_helpers_match_the_table() {
        for cam in CAMERAS {
            let frame = camera_optical_frame(cam);
            for topic in [camera_image_topic(cam), camera_info_topic(cam)] {
                assert_eq!(
                    topic_spec(&topic).and_then(|s| s.frame),
                    Some(frame.as_str())
                );
            }
            assert!(topic_spec(&camera_calibration_topic(cam)).is_some());
        }
    }

    #[test]
    fn the_readme_table_matches() {
        let readme = include_str!("../README.md");
        for s in TOPICS {
            let frame = s.frame.map_or("–".to_owned(), |f| format!("`{f}`"));
            let row = format!(
                "| `{}` | `{}` | {} | {} | {} |",
                s.topic, s.type_name, s.rate, frame, s.description
            );
            assert!(readme.contains(&row), "README lacks the row\n{row}");
        }
    }

    #[test]
    fn every_topic_is_unique_and_has_a_registered_schema() {
        for (i, s) in TOPICS.iter().enumerate() {
            assert!(
                TOPICS[..i].iter().all(|o| o.topic != s.topic),
                "{}",
                s.topic
            );
            assert!(
                crate::schema::schema_text(s.type_name).is_some(),
                "{}",
                s.type_name
            );
        }
    }
}
