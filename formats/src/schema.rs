//! The schema registry: the embedded `.msg` definitions (`formats/msg/`) and the concatenated
//! `ros2msg` schema text of each type, exactly as `ros2 bag record` writes it: the type's own
//! text, then for each dependency (depth first, dependencies of a type in sorted order, each
//! type once) a newline, a line of 80 `=`, a line `MSG: pkg/Type` and that type's text.

use std::collections::{BTreeSet, HashMap};
use std::sync::OnceLock;

use crate::dynamic::MsgSchema;
use crate::dynamic::parse::{dependencies, normalize_type_name};

/// The MCAP schema encoding of the schemas here.
pub const SCHEMA_ENCODING: &str = "ros2msg";

/// The separator line between sections of a concatenated schema.
pub const SEPARATOR: &str =
    "================================================================================";

macro_rules! defs {
    ($($pkg:literal / $ty:literal => $path:literal),* $(,)?) => {
        &[$((concat!($pkg, "/", $ty), include_str!(concat!("../msg/", $path)))),*]
    };
}

/// Every embedded definition: `(pkg/Type, .msg text)`.
const DEFINITIONS: &[(&str, &str)] = defs! {
    "builtin_interfaces" / "Time" => "std/builtin_interfaces/msg/Time.msg",
    "std_msgs" / "Header" => "std/std_msgs/msg/Header.msg",
    "geometry_msgs" / "Point" => "std/geometry_msgs/msg/Point.msg",
    "geometry_msgs" / "Vector3" => "std/geometry_msgs/msg/Vector3.msg",
    "geometry_msgs" / "Quaternion" => "std/geometry_msgs/msg/Quaternion.msg",
    "geometry_msgs" / "Pose" => "std/geometry_msgs/msg/Pose.msg",
    "geometry_msgs" / "Transform" => "std/geometry_msgs/msg/Transform.msg",
    "geometry_msgs" / "PoseStamped" => "std/geometry_msgs/msg/PoseStamped.msg",
    "geometry_msgs" / "PointStamped" => "std/geometry_msgs/msg/PointStamped.msg",
    "geometry_msgs" / "TransformStamped" => "std/geometry_msgs/msg/TransformStamped.msg",
    "sensor_msgs" / "CompressedImage" => "std/sensor_msgs/msg/CompressedImage.msg",
    "sensor_msgs" / "RegionOfInterest" => "std/sensor_msgs/msg/RegionOfInterest.msg",
    "sensor_msgs" / "CameraInfo" => "std/sensor_msgs/msg/CameraInfo.msg",
    "sensor_msgs" / "JointState" => "std/sensor_msgs/msg/JointState.msg",
    "nav_msgs" / "Path" => "std/nav_msgs/msg/Path.msg",
    "tf2_msgs" / "TFMessage" => "std/tf2_msgs/msg/TFMessage.msg",
    "omni_msgs" / "OmniState" => "std/omni_msgs/msg/OmniState.msg",
    "omni_msgs" / "OmniButtonEvent" => "std/omni_msgs/msg/OmniButtonEvent.msg",
    "ctr_msgs" / "EmSample" => "ctr_msgs/msg/EmSample.msg",
    "ctr_msgs" / "ControllerStep" => "ctr_msgs/msg/ControllerStep.msg",
    "ctr_msgs" / "SessionEvent" => "ctr_msgs/msg/SessionEvent.msg",
    "ctr_msgs" / "CameraCalibration" => "ctr_msgs/msg/CameraCalibration.msg",
    "ctr_msgs" / "LoopStep" => "ctr_msgs/msg/LoopStep.msg",
};

/// The registered types as ROS 2 names (`pkg/msg/Type`).
pub fn registered_types() -> impl Iterator<Item = String> {
    DEFINITIONS
        .iter()
        .map(|(name, _)| name.replacen('/', "/msg/", 1))
}

/// The `.msg` text of one type (`pkg/Type` or `pkg/msg/Type`) alone, without dependencies.
pub fn definition_text(type_name: &str) -> Option<&'static str> {
    let name = normalize_type_name(type_name)?;
    DEFINITIONS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// The concatenated `ros2msg` schema of `type_name` (`pkg/Type` or `pkg/msg/Type`), or `None`
/// if it or one of its dependencies is not registered.
pub fn schema_text(type_name: &str) -> Option<String> {
    let root = normalize_type_name(type_name)?;
    let mut out = String::from(definition_text(&root)?);
    let mut seen = BTreeSet::from([root.clone()]);
    append_dependencies(&root, &mut seen, &mut out)?;
    Some(out)
}

fn append_dependencies(name: &str, seen: &mut BTreeSet<String>, out: &mut String) -> Option<()> {
    let text = definition_text(name)?;
    for dep in dependencies(name, text) {
        if !seen.insert(dep.clone()) {
            continue;
        }
        let dep_text = definition_text(&dep)?;
        // As rosbag2: a newline, then the two-line delimiter, whatever the text ended with.
        out.push('\n');
        out.push_str(SEPARATOR);
        out.push_str("\nMSG: ");
        out.push_str(&dep);
        out.push('\n');
        out.push_str(dep_text);
        append_dependencies(&dep, seen, out)?;
    }
    Some(())
}

/// The parsed schema of a registered type (cached), for decoding and checking CDR.
pub fn parsed_schema(type_name: &str) -> Option<&'static MsgSchema> {
    static CACHE: OnceLock<HashMap<String, MsgSchema>> = OnceLock::new();
    let cache = CACHE.get_or_init(|| {
        DEFINITIONS
            .iter()
            .filter_map(|(name, _)| {
                let text = schema_text(name)?;
                MsgSchema::parse(name, &text)
                    .ok()
                    .map(|s| ((*name).to_owned(), s))
            })
            .collect()
    });
    cache.get(&normalize_type_name(type_name)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_type_has_a_complete_parseable_schema() {
        for name in registered_types() {
            let text = schema_text(&name).expect("schema text");
            MsgSchema::parse(&name, &text).expect("parses");
            assert!(parsed_schema(&name).is_some(), "{name}");
        }
    }

    #[test]
    fn path_schema_lists_dependencies_depth_first_in_sorted_order() {
        let text = schema_text("nav_msgs/msg/Path").expect("registered");
        let sections: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .collect();
        assert_eq!(
            sections,
            [
                "geometry_msgs/PoseStamped",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion",
                "std_msgs/Header",
                "builtin_interfaces/Time",
            ]
        );
        assert_eq!(text.matches(SEPARATOR).count(), 6);
        assert!(text.lines().any(|l| l == SEPARATOR));
    }

    #[test]
    fn names_with_and_without_msg_are_the_same_type() {
        assert_eq!(
            schema_text("std_msgs/msg/Header"),
            schema_text("std_msgs/Header")
        );
        assert!(schema_text("std_msgs/msg/Nope").is_none());
        assert!(schema_text("garbage").is_none());
    }
}
