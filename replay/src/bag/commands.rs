//! The tip commands and joint values of a session: commands read from a `PointStamped` topic
//! (`/ctr/tip_command`, metres) or the stylus positions (`OmniState`) they are made from
//! (through the teleoperation mapping `tip = home + S (stylus − origin)`,
//! [`ctr_formats::StylusMapping`]), and joint values from `JointState` messages (`l` in m, `a`
//! in rad) in the model's mm and rad.

use std::path::Path;

use ctr_formats::events::Phase;
use ctr_formats::msgs::{JointState, OmniState, PointStamped};
use ctr_formats::{RecordedScenario, SessionReader, Stamped, Warnings};
use ctr_robot::JointLimits;
use nalgebra::Vector3;

use super::phases::TimedPoint;
use crate::error::{Remedy, ReplayError, Result};

/// Millimetres per metre.
pub(crate) const MM_PER_M: f64 = 1e3;

/// A [`ReplayError::BadSession`] naming `file`.
pub(crate) fn bad(file: &Path, reason: impl Into<String>) -> ReplayError {
    ReplayError::BadSession {
        file: file.to_path_buf(),
        reason: reason.into(),
        remedy: None,
    }
}

/// A [`ReplayError::BadSession`] naming `file` that `remedy` would get round.
pub(crate) fn bad_unless(file: &Path, reason: impl Into<String>, remedy: Remedy) -> ReplayError {
    ReplayError::BadSession {
        file: file.to_path_buf(),
        reason: reason.into(),
        remedy: Some(remedy),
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
/// [`ReplayError::BadSession`] ([`Remedy::TipSource`]) when the topic is missing, or holds no
/// usable (finite) command; when it is of another type.
pub fn tip_commands(
    reader: &SessionReader,
    file: &Path,
    topic: &str,
) -> Result<(Vec<TimedPoint>, usize)> {
    let msgs = decoded_if_present::<PointStamped>(reader, file, topic)?.ok_or_else(|| {
        bad_unless(
            file,
            format!(
                "no tip commands: the file has no topic {topic} (topics: {})",
                topic_list(reader)
            ),
            Remedy::TipSource,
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
            phase: Phase::Session,
        })
        .filter(|p| finite(&p.point_mm))
        .collect();
    if total == 0 {
        return Err(bad_unless(
            file,
            format!("no tip commands: {topic} has no messages"),
            Remedy::TipSource,
        ));
    }
    if points.is_empty() {
        return Err(bad_unless(
            file,
            format!(
                "no usable tip commands on {topic}: none of its {total} messages has a finite \
                 point"
            ),
            Remedy::TipSource,
        ));
    }
    let dropped = total - points.len();
    Ok((points, dropped))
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
                phase: Phase::Session,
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
/// (for the default topic) the measured joints on `/ctr/joint_state`, else the scenario's
/// `q_init` (each with a warning); with where they came from.
///
/// # Errors
///
/// [`ReplayError::BadSession`] ([`Remedy::InitialJoints`]) when the joint command is outside
/// the joint limits, or there is neither a joint command nor a scenario; for the scenario's
/// `q_init` outside the joint limits.
pub(crate) fn initial_joints(
    reader: &SessionReader,
    file: &Path,
    topic: &str,
    limits: &JointLimits,
    scenario: Option<&RecordedScenario>,
    first_nanos: u64,
    warnings: &mut Warnings,
) -> Result<(Vec<f64>, String)> {
    let n = limits.tube_lengths_mm.len();
    if let Some((t, q)) = joint_values_at(reader, file, topic, n, first_nanos)? {
        limits.check(&q).map_err(|e| {
            bad_unless(
                file,
                format!(
                    "the joint command on {topic} at log time {t} ns is outside the joint \
                     limits ({e})"
                ),
                Remedy::InitialJoints,
            )
        })?;
        return Ok((q, format!("{topic} at log time {t} ns")));
    }
    // A real session without a controller in the loop has no joint commands, but may have the
    // robot's measured joints.
    let measured = ctr_formats::topics::JOINT_STATE;
    if topic == ctr_formats::topics::JOINT_COMMAND {
        if let Some((t, q)) = joint_values_at(reader, file, measured, n, first_nanos)? {
            limits.check(&q).map_err(|e| {
                bad_unless(
                    file,
                    format!(
                        "the measured joints on {measured} at log time {t} ns are outside \
                         the joint limits ({e})"
                    ),
                    Remedy::InitialJoints,
                )
            })?;
            warnings.note(format!(
                "no joint commands on {topic}: starting from the measured joints on {measured}"
            ));
            return Ok((q, format!("{measured} at log time {t} ns")));
        }
    }
    if let Some(s) = scenario {
        warnings.note(format!(
            "no joint commands on {topic}: starting from the scenario's q_init"
        ));
        limits
            .check(&s.q_init)
            .map_err(|e| bad(file, format!("the scenario's q_init: {e}")))?;
        return Ok((s.q_init.clone(), "scenario q_init".into()));
    }
    Err(bad_unless(
        file,
        format!(
            "no joint values to start from: no usable joint commands on {topic} and no \
             scenario"
        ),
        Remedy::InitialJoints,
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
}
