//! The ROS 2 message types a session records, and how ROS 2 names them on DDS: topic
//! `/phantom/state` is DDS topic `rt/phantom/state`, type `omni_msgs/msg/OmniState` is DDS type
//! `omni_msgs::msg::dds_::OmniState_` (the rmw naming every ROS 2 middleware shares).
//!
//! A sample is checked against its type before it is recorded (a sample that does not decode
//! is a fault, never data), and its header stamp is read for `publish_time`.

use ctr_formats::msgs::{
    Header, JointState, OmniButtonEvent, OmniState, PointStamped, PoseStamped, RosMessage,
};

/// A message type a `ros2` source may record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ros2Type {
    /// `omni_msgs/msg/OmniState` (the Touch driver's stylus state).
    OmniState,
    /// `omni_msgs/msg/OmniButtonEvent` (its buttons; no header).
    OmniButtonEvent,
    /// `sensor_msgs/msg/JointState`.
    JointState,
    /// `geometry_msgs/msg/PoseStamped`.
    PoseStamped,
    /// `geometry_msgs/msg/PointStamped`.
    PointStamped,
}

/// Why a sample is not recorded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("does not decode as {type_name}: {reason}")]
pub struct Malformed {
    /// The type it should have been.
    pub type_name: &'static str,
    /// What the decoder said.
    pub reason: String,
}

fn stamp_of(h: &Header) -> Option<u64> {
    let t = &h.stamp;
    let nanos = i128::from(t.sec) * 1_000_000_000 + i128::from(t.nanosec);
    // An unset stamp (0) or one before 1970 is no time at all.
    (nanos > 0).then(|| u64::try_from(nanos).ok()).flatten()
}

fn check<M: RosMessage>(
    cdr: &[u8],
    header: impl Fn(&M) -> Option<u64>,
) -> Result<Option<u64>, Malformed> {
    ctr_formats::decode::<M>(cdr)
        .map(|m| header(&m))
        .map_err(|e| Malformed {
            type_name: M::TYPE_NAME,
            reason: e.to_string(),
        })
}

impl Ros2Type {
    /// Every type, in the order the issue names them.
    pub const ALL: [Ros2Type; 5] = [
        Self::OmniState,
        Self::OmniButtonEvent,
        Self::JointState,
        Self::PoseStamped,
        Self::PointStamped,
    ];

    /// The type of full ROS 2 name `name` (`sensor_msgs/msg/JointState`).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The full ROS 2 name.
    pub fn name(self) -> &'static str {
        match self {
            Self::OmniState => OmniState::TYPE_NAME,
            Self::OmniButtonEvent => OmniButtonEvent::TYPE_NAME,
            Self::JointState => JointState::TYPE_NAME,
            Self::PoseStamped => PoseStamped::TYPE_NAME,
            Self::PointStamped => PointStamped::TYPE_NAME,
        }
    }

    /// The DDS type name (`sensor_msgs::msg::dds_::JointState_`).
    pub fn dds_name(self) -> String {
        dds_type_name(self.name())
    }

    /// Checks that `cdr` (with its 4-byte encapsulation header) is a message of this type;
    /// its header stamp (ns since 1970) if it has one that is set.
    ///
    /// # Errors
    ///
    /// The bytes are not a message of this type.
    pub fn check(self, cdr: &[u8]) -> Result<Option<u64>, Malformed> {
        match self {
            Self::OmniState => check(cdr, |m: &OmniState| stamp_of(&m.header)),
            Self::OmniButtonEvent => check(cdr, |_: &OmniButtonEvent| None),
            Self::JointState => check(cdr, |m: &JointState| stamp_of(&m.header)),
            Self::PoseStamped => check(cdr, |m: &PoseStamped| stamp_of(&m.header)),
            Self::PointStamped => check(cdr, |m: &PointStamped| stamp_of(&m.header)),
        }
    }
}

/// The DDS topic of ROS 2 topic `topic` (`/phantom/state` → `rt/phantom/state`).
pub fn dds_topic_name(topic: &str) -> String {
    format!("rt{topic}")
}

/// The ROS 2 topic of DDS topic `name`, if it is a ROS 2 topic (`rt/...`).
pub fn ros_topic_name(name: &str) -> Option<&str> {
    name.strip_prefix("rt").filter(|t| t.starts_with('/'))
}

/// The DDS type of ROS 2 type `name` (`pkg/msg/T` → `pkg::msg::dds_::T_`).
pub fn dds_type_name(name: &str) -> String {
    match name.rsplit_once('/') {
        Some((ns, t)) => format!("{}::dds_::{t}_", ns.replace('/', "::")),
        None => name.to_owned(),
    }
}

/// The ROS 2 type of DDS type `name` (`pkg::msg::dds_::T_` → `pkg/msg/T`), if it follows
/// the rmw naming.
pub fn ros_type_name(name: &str) -> Option<String> {
    let (ns, t) = name.rsplit_once("::dds_::")?;
    let t = t.strip_suffix('_')?;
    Some(format!("{}/{t}", ns.replace("::", "/")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ctr_formats::msgs::{Point, Time};

    #[test]
    fn names_follow_the_rmw_convention_both_ways() {
        assert_eq!(dds_topic_name("/phantom/state"), "rt/phantom/state");
        assert_eq!(ros_topic_name("rt/phantom/state"), Some("/phantom/state"));
        assert_eq!(ros_topic_name("DCPSParticipant"), None);
        assert_eq!(ros_topic_name("rtx"), None);
        for t in Ros2Type::ALL {
            assert_eq!(ros_type_name(&t.dds_name()).as_deref(), Some(t.name()));
            assert_eq!(Ros2Type::from_name(t.name()), Some(t));
        }
        assert_eq!(
            Ros2Type::OmniState.dds_name(),
            "omni_msgs::msg::dds_::OmniState_"
        );
        assert_eq!(ros_type_name("Shape"), None);
        assert_eq!(Ros2Type::from_name("std_msgs/msg/String"), None);
    }

    #[test]
    fn check_reads_the_stamp_and_refuses_other_bytes() {
        let msg = PointStamped {
            header: Header {
                stamp: Time {
                    sec: 12,
                    nanosec: 345,
                },
                frame_id: "robot".into(),
            },
            point: Point {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
        };
        let cdr = ctr_formats::encode(&msg).unwrap();
        assert_eq!(Ros2Type::PointStamped.check(&cdr), Ok(Some(12_000_000_345)));
        // A stamp of zero is no stamp.
        let unset = PointStamped {
            header: Header::default(),
            ..msg.clone()
        };
        let cdr0 = ctr_formats::encode(&unset).unwrap();
        assert_eq!(Ros2Type::PointStamped.check(&cdr0), Ok(None));
        // Cut short, or a different type, is malformed.
        assert!(Ros2Type::PointStamped.check(&cdr[..cdr.len() - 4]).is_err());
        let button = ctr_formats::encode(&OmniButtonEvent::default()).unwrap();
        assert_eq!(Ros2Type::OmniButtonEvent.check(&button), Ok(None));
        let e = Ros2Type::JointState.check(&button).unwrap_err();
        assert_eq!(e.type_name, "sensor_msgs/msg/JointState");
    }
}
