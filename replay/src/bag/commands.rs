//! The tip commands and joint values of a session: commands read from a `PointStamped` topic
//! (`/ctr/tip_command`, metres) or made from the stylus (`OmniState`) through the teleoperation
//! mapping `tip = home + S (stylus − origin)`, `S = diag(scale_xy, scale_xy, scale_z)`, and
//! joint values from `JointState` messages (`l` in m, `a` in rad) in the model's mm and rad.

use std::path::Path;

use ctr_bench::Scenario;
use ctr_formats::msgs::{JointState, OmniState, PointStamped};
use ctr_formats::{SessionReader, Stamped};
use ctr_robot::JointLimits;
use nalgebra::Vector3;

use super::phases::{SESSION_PHASE, TimedPoint};
use crate::error::{ReplayError, Result};

/// Millimetres per metre.
pub(crate) const MM_PER_M: f64 = 1e3;

/// A [`ReplayError::BadSession`] naming `file`.
pub(crate) fn bad(file: &Path, reason: impl Into<String>) -> ReplayError {
    ReplayError::BadSession {
        file: file.to_path_buf(),
        reason: reason.into(),
    }
}

/// The topics of `reader`, for error messages.
pub(crate) fn topic_list(reader: &SessionReader) -> String {
    let topics: Vec<&str> = reader
        .info()
        .channels
        .iter()
        .map(|c| c.topic.as_str())
        .collect();
    if topics.is_empty() {
        "none".into()
    } else {
        topics.join(", ")
    }
}

/// Decodes `topic` as `M`; a missing topic is `Ok(None)`, a topic of another type or a
/// message that does not decode is an error naming the file and topic.
pub(crate) fn decoded_if_present<M: ctr_formats::RosMessage>(
    reader: &SessionReader,
    file: &Path,
    topic: &str,
) -> Result<Option<Vec<Stamped<M>>>> {
    if reader.info().channel(topic).is_none() {
        return Ok(None);
    }
    reader
        .decoded::<M>(topic)
        .map(Some)
        .map_err(|e| bad(file, format!("{topic}: {e}")))
}

fn finite(p: &Vector3<f64>) -> bool {
    p.iter().all(|v| v.is_finite())
}

/// The tip commands on `topic` (`geometry_msgs/msg/PointStamped`, m) in mm, in log-time
/// order, with the number of non-finite ones left out. Phases are not yet set.
///
/// # Errors
///
/// [`ReplayError::BadSession`] when the topic is missing, of another type, or holds no usable
/// (finite) command.
pub fn tip_commands(
    reader: &SessionReader,
    file: &Path,
    topic: &str,
) -> Result<(Vec<TimedPoint>, usize)> {
    let hint = "choose the topic with --tip-topic, or make the commands from the stylus with \
                --stylus-topic /phantom/state";
    let msgs = decoded_if_present::<PointStamped>(reader, file, topic)?.ok_or_else(|| {
        bad(
            file,
            format!(
                "no tip commands: the file has no topic {topic} (topics: {}); {hint}",
                topic_list(reader)
            ),
        )
    })?;
    let total = msgs.len();
    let points: Vec<TimedPoint> = msgs
        .into_iter()
        .map(|m| TimedPoint {
            log_time_nanos: m.log_time_nanos,
            publish_time_nanos: m.publish_time_nanos,
            stamp_nanos: m.msg.header.stamp.to_nanos(),
            point_mm: Vector3::new(m.msg.point.x, m.msg.point.y, m.msg.point.z) * MM_PER_M,
            phase: SESSION_PHASE,
        })
        .filter(|p| finite(&p.point_mm))
        .collect();
    if total == 0 {
        return Err(bad(
            file,
            format!("no tip commands: {topic} has no messages; {hint}"),
        ));
    }
    if points.is_empty() {
        return Err(bad(
            file,
            format!(
                "no usable tip commands on {topic}: none of its {total} messages has a finite \
                 point; {hint}"
            ),
        ));
    }
    let dropped = total - points.len();
    Ok((points, dropped))
}

/// The teleoperation mapping from the stylus (stylus frame) to tip commands (robot frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StylusMapping {
    /// The tip where the stylus is at `origin_mm` (robot frame, mm): the tip at `q_init` on
    /// the bench.
    pub home_mm: Vector3<f64>,
    /// The stylus origin (stylus frame, mm).
    pub origin_mm: Vector3<f64>,
    /// Scale in x and y (mm of tip per mm of stylus).
    pub scale_xy: f64,
    /// Scale in z.
    pub scale_z: f64,
}

impl StylusMapping {
    /// The tip command of a stylus position (mm).
    pub fn tip_mm(&self, stylus_mm: &Vector3<f64>) -> Vector3<f64> {
        let d = stylus_mm - self.origin_mm;
        self.home_mm + Vector3::new(d.x * self.scale_xy, d.y * self.scale_xy, d.z * self.scale_z)
    }
}

/// The stylus positions on `topic` (`omni_msgs/msg/OmniState`, m) in mm, sampled at the
/// controller period: among the messages whose log time passes `keep`, the first, then each
/// first one at least `period_nanos` after the previous sample.
///
/// # Errors
///
/// [`ReplayError::BadSession`] when the topic is missing, of another type, or holds no usable
/// (finite) position that `keep` accepts.
pub fn stylus_samples(
    reader: &SessionReader,
    file: &Path,
    topic: &str,
    period_nanos: u64,
    keep: &dyn Fn(u64) -> bool,
) -> Result<Vec<TimedPoint>> {
    let msgs = decoded_if_present::<OmniState>(reader, file, topic)?.ok_or_else(|| {
        bad(
            file,
            format!(
                "no stylus states: the file has no topic {topic} (topics: {})",
                topic_list(reader)
            ),
        )
    })?;
    let mut out: Vec<TimedPoint> = Vec::new();
    for m in msgs {
        let p = &m.msg.pose.position;
        let point_mm = Vector3::new(p.x, p.y, p.z) * MM_PER_M;
        if !finite(&point_mm) || !keep(m.log_time_nanos) {
            continue;
        }
        let due = out
            .last()
            .is_none_or(|last| m.log_time_nanos >= last.log_time_nanos + period_nanos);
        if due {
            out.push(TimedPoint {
                log_time_nanos: m.log_time_nanos,
                publish_time_nanos: m.publish_time_nanos,
                stamp_nanos: m.msg.header.stamp.to_nanos(),
                point_mm,
                phase: SESSION_PHASE,
            });
        }
    }
    if out.is_empty() {
        return Err(bad(
            file,
            format!("no usable stylus positions on {topic} in the replayed phases"),
        ));
    }
    Ok(out)
}

/// The joint values of a `JointState` for an `n`-tube robot, `[l1..ln (mm), a1..an (rad)]`:
/// by the names `l1`.. `a<n>` when they are all there, else by position when there are `2n`
/// positions; `None` otherwise or when a value is not finite.
pub fn joint_values(js: &JointState, n: usize) -> Option<Vec<f64>> {
    let by_name: Option<Vec<f64>> = (0..2 * n)
        .map(|k| {
            let name = ctr_robot::limits::joint_name(k, n);
            js.name
                .iter()
                .position(|s| *s == name)
                .and_then(|i| js.position.get(i).copied())
        })
        .collect();
    let values = match by_name {
        Some(v) => v,
        None if js.position.len() == 2 * n => js.position.clone(),
        None => return None,
    };
    let q: Vec<f64> = values
        .iter()
        .enumerate()
        .map(|(k, &v)| if k < n { v * MM_PER_M } else { v })
        .collect();
    q.iter().all(|v| v.is_finite()).then_some(q)
}

/// The joint values in force at log time `t_nanos`: those of the last message on `topic` at or
/// before it, else of the first message; with the log time of the message used.
/// `Ok(None)` when the topic is missing or has no message that converts.
///
/// # Errors
///
/// [`ReplayError::BadSession`] when the topic is not `sensor_msgs/msg/JointState` or a message
/// does not decode.
pub fn joint_values_at(
    reader: &SessionReader,
    file: &Path,
    topic: &str,
    n: usize,
    t_nanos: u64,
) -> Result<Option<(u64, Vec<f64>)>> {
    let Some(msgs) = decoded_if_present::<JointState>(reader, file, topic)? else {
        return Ok(None);
    };
    let converted = || {
        msgs.iter()
            .filter_map(|m| joint_values(&m.msg, n).map(|q| (m.log_time_nanos, q)))
    };
    Ok(converted()
        .take_while(|(t, _)| *t <= t_nanos)
        .last()
        .or_else(|| converted().next()))
}

/// The joint values to start from: the joint command in force at the first waypoint, else
/// the scenario's `q_init`.
pub(crate) fn initial_joints(
    reader: &SessionReader,
    file: &Path,
    topic: &str,
    limits: &JointLimits,
    scenario: Option<&Scenario>,
    first_nanos: u64,
    warnings: &mut Vec<String>,
) -> Result<(Vec<f64>, String)> {
    let n = limits.tube_lengths_mm.len();
    if let Some((t, q)) = joint_values_at(reader, file, topic, n, first_nanos)? {
        limits.check(&q).map_err(|e| {
            bad(
                file,
                format!(
                    "the joint command on {topic} at log time {t} ns is outside the joint \
                     limits ({e}); give the initial joint values with --q-init"
                ),
            )
        })?;
        return Ok((q, format!("{topic} at log time {t} ns")));
    }
    if let Some(s) = scenario {
        warnings.push(format!(
            "no joint commands on {topic}: starting from the scenario's q_init"
        ));
        limits
            .check(&s.q_init)
            .map_err(|e| bad(file, format!("the scenario's q_init: {e}")))?;
        return Ok((s.q_init.clone(), "scenario q_init".into()));
    }
    Err(bad(
        file,
        format!(
            "no joint values to start from: no usable joint commands on {topic} and no \
             scenario; give them with --q-init l1,l2,l3,a1,a2,a3 (mm, rad)"
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_values_by_name_or_position() {
        let js = JointState {
            name: ["a1", "a2", "a3", "l1", "l2", "l3"]
                .map(String::from)
                .to_vec(),
            position: vec![0.1, 0.2, 0.3, 0.045, 0.035, 0.025],
            ..Default::default()
        };
        let q = joint_values(&js, 3).unwrap();
        let want = [45.0, 35.0, 25.0, 0.1, 0.2, 0.3];
        assert!(
            q.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12),
            "{q:?}"
        );
        let unnamed = JointState {
            position: vec![0.045, 0.035, 0.025, 0.0, 0.0, 0.0],
            ..Default::default()
        };
        assert_eq!(joint_values(&unnamed, 3).unwrap()[1], 35.0);
        assert!(joint_values(&unnamed, 2).is_none());
        let nan = JointState {
            position: vec![f64::NAN; 6],
            ..Default::default()
        };
        assert!(joint_values(&nan, 3).is_none());
    }

    #[test]
    fn stylus_mapping_scales_about_the_origin() {
        let m = StylusMapping {
            home_mm: Vector3::new(1.0, 2.0, 3.0),
            origin_mm: Vector3::new(10.0, 0.0, 0.0),
            scale_xy: 0.2,
            scale_z: 1.0,
        };
        assert_eq!(m.tip_mm(&Vector3::new(10.0, 0.0, 0.0)), m.home_mm);
        let p = m.tip_mm(&Vector3::new(15.0, -5.0, 2.0));
        assert!((p - Vector3::new(2.0, 1.0, 5.0)).norm() < 1e-12);
    }
}
