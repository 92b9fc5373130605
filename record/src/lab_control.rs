//! `[control]` of `LAB.toml`: the controller in the loop of a live session. Every key is
//! checked here and an unknown key is an error (a typo must never turn a safety setting off);
//! what needs the tube set (`q_init`, `max_speed`) is checked again when the session starts.
//!
//! ```toml
//! [control]
//! controller = "qp-shape"              # qp-shape | qp-tip | dls
//! stylus_topic = "/phantom/state"      # a ros2 source of type omni_msgs/msg/OmniState
//! joint_command_topic = "/ctr/joint_command"   # published over DDS (sensor_msgs/msg/JointState)
//! rate_hz = 100                        # control steps per second (1 to 1000)
//! q_init = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0]   # mm, rad: where the robot is when it starts
//! stylus_to_robot_xyzw = [0.0, 0.0, 0.0, 1.0]  # rotation of stylus motion into robot axes
//! scale_xy = 0.2                       # stylus motion to tip motion in x-y
//! scale_z = 1.0                        # and in z
//! clutch_button = "grey"               # motion passes only while held (grey or white)
//! clutch_topic = "/phantom/button"     # its OmniButtonEvent source (default: the only one)
//! max_speed = [10, 10, 10, 1, 1, 1]    # per joint, mm/s and rad/s (default: these)
//! stall_ms = 50                        # a stylus silent this long holds the robot
//! joint_state_topic = "/ctr/joint_state"   # the robot's measured joints, compared with the
//!                                      # commands (default: that topic if it is a source)
//! ```

use std::path::Path;

use ctr_robot::ControllerKind;
use toml::{Table, Value};

use crate::error::Result;
use crate::lab::{Fields, SourceConfig};
use crate::marks::Button;

/// `[control]`, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlConfig {
    /// The controller.
    pub controller: ControllerKind,
    /// The stylus topic (one of the config's `ros2` sources, `OmniState`).
    pub stylus_topic: String,
    /// The DDS domain of the stylus source (`None`: `ROS_DOMAIN_ID`, else 0): the commands
    /// are published there.
    pub domain_id: Option<u32>,
    /// Where the joint commands are published over DDS.
    pub joint_command_topic: String,
    /// Steps per second.
    pub rate_hz: f64,
    /// Where the robot starts (mm, rad); checked against the tube set at start.
    pub q_init: Vec<f64>,
    /// Rotation of stylus motion into robot axes, unit `[x, y, z, w]`.
    pub stylus_to_robot_xyzw: [f64; 4],
    /// Stylus to tip scale in x-y.
    pub scale_xy: f64,
    /// In z.
    pub scale_z: f64,
    /// The clutch: its `OmniButtonEvent` topic and button.
    pub clutch: Option<(String, Button)>,
    /// Per-joint speed limits (mm/s, rad/s); `None`: the defaults.
    pub max_speed: Option<Vec<f64>>,
    /// A stylus silent this long (ms) holds the robot.
    pub stall_ms: f64,
    /// The robot's measured joints (a `JointState` source), compared with the commands.
    pub joint_state_topic: Option<String>,
}

/// A list of finite numbers.
fn list(f: &mut Fields<'_>, key: &'static str) -> Result<Option<Vec<f64>>> {
    let Some(v) = f.get(key) else {
        return Ok(None);
    };
    let Value::Array(a) = v else {
        return Err(f.bad(key, "must be an array of numbers"));
    };
    a.iter()
        .map(|v| match v {
            Value::Float(x) if x.is_finite() => Ok(*x),
            Value::Integer(n) => Ok(*n as f64),
            _ => Err(f.bad(key, "must be an array of finite numbers")),
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// The ros2 sources of type `type_name`: topic and domain.
fn ros2_of(sources: &[SourceConfig], type_name: &str) -> Vec<(String, Option<u32>)> {
    sources
        .iter()
        .filter_map(|s| match s {
            SourceConfig::Ros2(r) if r.type_name == type_name => {
                Some((r.topic.clone(), r.domain_id))
            }
            _ => None,
        })
        .collect()
}

/// Parses `[control]` (table `t` of file `path`) against the config's `sources`.
pub(crate) fn control(path: &Path, t: &Table, sources: &[SourceConfig]) -> Result<ControlConfig> {
    let mut f = Fields::new(path, "control", t);
    let key = f.required("controller")?;
    let controller = ControllerKind::from_key(&key)
        .ok_or_else(|| f.bad("controller", format!("{key:?}: qp-shape, qp-tip or dls")))?;
    let stylus_topic = f.required("stylus_topic")?;
    let styli = ros2_of(sources, "omni_msgs/msg/OmniState");
    let Some((_, domain_id)) = styli.iter().find(|(t, _)| *t == stylus_topic).cloned() else {
        return Err(f.bad(
            "stylus_topic",
            format!("{stylus_topic:?} is not a ros2 source of type omni_msgs/msg/OmniState"),
        ));
    };
    let joint_command_topic = f
        .string("joint_command_topic")?
        .unwrap_or_else(|| ctr_formats::topics::JOINT_COMMAND.to_owned());
    if !joint_command_topic.starts_with('/') || joint_command_topic.len() < 2 {
        return Err(f.bad(
            "joint_command_topic",
            format!("{joint_command_topic:?}: must start with /"),
        ));
    }
    if sources
        .iter()
        .any(|s| matches!(s, SourceConfig::Ros2(r) if r.topic == joint_command_topic))
    {
        return Err(f.bad(
            "joint_command_topic",
            format!("{joint_command_topic:?} is also recorded as a source; the loop publishes it"),
        ));
    }
    let rate_hz = f.number("rate_hz")?.unwrap_or(100.0);
    if !(1.0..=1000.0).contains(&rate_hz) {
        return Err(f.bad("rate_hz", format!("{rate_hz}: must be 1 to 1000")));
    }
    let q_init = list(&mut f, "q_init")?.ok_or_else(|| f.bad("q_init", "is missing"))?;
    let stylus_to_robot_xyzw = f
        .numbers::<4>("stylus_to_robot_xyzw")?
        .unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let norm = stylus_to_robot_xyzw
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt();
    if (norm - 1.0).abs() > 1e-6 {
        return Err(f.bad(
            "stylus_to_robot_xyzw",
            format!("not a unit quaternion (norm {norm})"),
        ));
    }
    let mut scale = |key: &'static str, default: f64| -> Result<f64> {
        match f.number(key)? {
            None => Ok(default),
            Some(v) if v.is_finite() && v > 0.0 => Ok(v),
            Some(v) => Err(f.bad(key, format!("{v}: must be positive"))),
        }
    };
    let scale_xy = scale("scale_xy", 0.2)?;
    let scale_z = scale("scale_z", 1.0)?;
    let stall_ms = scale("stall_ms", 50.0)?;
    let button = match f.string("clutch_button")?.as_deref() {
        None => None,
        Some("grey") => Some(Button::Grey),
        Some("white") => Some(Button::White),
        Some(other) => {
            return Err(f.bad("clutch_button", format!("{other:?}: grey or white")));
        }
    };
    let clutch_topic = f.string("clutch_topic")?;
    let buttons = ros2_of(sources, "omni_msgs/msg/OmniButtonEvent");
    let clutch = match (button, clutch_topic) {
        (None, None) => None,
        (None, Some(_)) => return Err(f.bad("clutch_topic", "without clutch_button")),
        (Some(b), Some(t)) => {
            if !buttons.iter().any(|(x, _)| *x == t) {
                return Err(f.bad(
                    "clutch_topic",
                    format!("{t:?} is not a ros2 source of type omni_msgs/msg/OmniButtonEvent"),
                ));
            }
            Some((t, b))
        }
        (Some(b), None) => match buttons.as_slice() {
            [(t, _)] => Some((t.clone(), b)),
            [] => {
                return Err(f.bad(
                    "clutch_button",
                    "needs a ros2 source of type omni_msgs/msg/OmniButtonEvent",
                ));
            }
            _ => {
                return Err(f.bad(
                    "clutch_button",
                    "several OmniButtonEvent sources: say which with clutch_topic",
                ));
            }
        },
    };
    let joints = ros2_of(sources, "sensor_msgs/msg/JointState");
    let joint_state_topic = match f.string("joint_state_topic")? {
        Some(t) if joints.iter().any(|(x, _)| *x == t) => Some(t),
        Some(t) => {
            return Err(f.bad(
                "joint_state_topic",
                format!("{t:?} is not a ros2 source of type sensor_msgs/msg/JointState"),
            ));
        }
        None => joints
            .iter()
            .find(|(t, _)| t == ctr_formats::topics::JOINT_STATE)
            .map(|(t, _)| t.clone()),
    };
    let max_speed = list(&mut f, "max_speed")?;
    if let Some(v) = &max_speed
        && v.iter().any(|x| *x <= 0.0)
    {
        return Err(f.bad("max_speed", "every speed must be positive"));
    }
    f.finish()?;
    Ok(ControlConfig {
        controller,
        stylus_topic,
        domain_id,
        joint_command_topic,
        rate_hz,
        q_init,
        stylus_to_robot_xyzw,
        scale_xy,
        scale_z,
        clutch,
        max_speed,
        stall_ms,
        joint_state_topic,
    })
}

/// The taps a loop needs on the ROS 2 sources: `(topic, tap)`.
pub(crate) type Taps = Vec<(String, crate::ros2::source::Tap)>;

/// Starts the loop `[control]` describes for `tube_set`: the controller at `q_init`, the DDS
/// publisher of its commands (on the stylus source's domain), and the taps the ROS 2 sources
/// must feed it (stylus, clutch).
///
/// # Errors
///
/// `q_init` or `max_speed` that do not fit the tube set, a DDS domain that cannot be joined
/// (`BadConfig` naming the `control.` field).
pub(crate) fn start_control(
    file: &Path,
    tube_set_name: &str,
    c: &ControlConfig,
    tube_set: &ctr_robot::TubeSet,
) -> Result<(Box<dyn crate::source::Source>, Taps)> {
    use crate::control::{ControlSource, LiveController, LiveSettings, StylusTap, TeleopSettings};
    let bad = |field: &str, reason: String| crate::error::RecordError::BadConfig {
        file: file.to_owned(),
        field: format!("control.{field}"),
        reason,
    };
    let n = tube_set.tubes.len();
    if c.q_init.len() != 2 * n {
        return Err(bad(
            "q_init",
            format!(
                "{} values for a robot of {n} tubes (l1..l{n} mm, a1..a{n} rad)",
                c.q_init.len()
            ),
        ));
    }
    let mut s = LiveSettings::new(c.controller, tube_set_name, n);
    s.rate_hz = c.rate_hz;
    let [x, y, z, w] = c.stylus_to_robot_xyzw;
    s.teleop = TeleopSettings {
        stylus_to_robot: nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            w, x, y, z,
        )),
        scale_xy: c.scale_xy,
        scale_z: c.scale_z,
        clutch: c.clutch.is_some(),
        stall_after: std::time::Duration::from_secs_f64(c.stall_ms / 1e3),
    };
    s.max_speed = c.max_speed.clone();
    let live = LiveController::new(tube_set, &c.q_init, s).map_err(|e| {
        let field = if e.starts_with("q_init") {
            "q_init"
        } else if e.contains("speed") {
            "max_speed"
        } else {
            "controller"
        };
        bad(field, e)
    })?;
    let domain = match c.domain_id {
        Some(d) => u16::try_from(d).map_err(|_| bad("stylus_topic", format!("domain {d}")))?,
        None => crate::ros2::dds::domain_from_env().map_err(|e| bad("stylus_topic", e))?,
    };
    let sink = crate::ros2::DdsPublisher::new(
        domain,
        crate::ros2::dds::DiscoveryRange::from_env(),
        &c.joint_command_topic,
        "sensor_msgs/msg/JointState",
    )
    .map_err(|e| bad("joint_command_topic", e.to_string()))?;
    let tap = StylusTap::default();
    let mut taps = vec![(c.stylus_topic.clone(), tap.stylus())];
    if let Some((topic, button)) = &c.clutch {
        taps.push((topic.clone(), tap.clutch(*button)));
    }
    if let Some(topic) = &c.joint_state_topic {
        taps.push((topic.clone(), tap.measured(n)));
    }
    Ok((
        Box::new(ControlSource::new(live, c.rate_hz, tap, sink)),
        taps,
    ))
}
