//! One controller's run over a replay's waypoints ([`run_controller`], a [`ControllerRun`]:
//! Algorithm 1 from the session's initial joint values): a step per waypoint with the target
//! and the desired-shape point given, the step records ([`StepRecord`]), the `ControllerStep`
//! messages, and the desired shape as a path at the session's desired-shape rate, before every
//! camera frame and at the last waypoint. A step the controller refuses is recorded (its
//! reason in the record's `error`, status `error: …` in the message; the robot stays where it
//! is) and the replay goes on, as on the bench.

use std::time::{Duration, Instant};

use ctr_formats::msgs::{ControllerStep, Header, Path as PathMsg};
use ctr_robot::msgs::{desired_path, failed_step_message, step_message};
use ctr_robot::{ControllerKind, ControllerSettings, JointLimits, Model, ShapeControl};
use nalgebra::Vector3;

use super::phases::TimedPoint;
use crate::error::Result;
pub use crate::steps::StepRecord;

/// One waypoint of a replay: a tip command and the desired-shape point appended with it.
#[derive(Clone, Debug, PartialEq)]
pub struct Waypoint {
    /// The command, its times and phase.
    pub command: TimedPoint,
    /// The point appended to the desired shape (mm).
    pub desired_mm: Vector3<f64>,
}

/// One controller's run: its pass over the replay's waypoints.
#[derive(Clone, Debug)]
pub struct ControllerRun {
    /// The controller.
    pub kind: ControllerKind,
    /// One record per waypoint.
    pub steps: Vec<StepRecord>,
    /// One message per waypoint (errors in m, time in s).
    pub messages: Vec<ControllerStep>,
    /// The desired shape after waypoint `.0`, as published.
    pub desired: Vec<(usize, PathMsg)>,
    /// Wall time of the whole run.
    pub wall: Duration,
}

impl ControllerRun {
    /// Waypoints per second of wall time.
    pub fn waypoints_per_s(&self) -> f64 {
        self.steps.len() as f64 / self.wall.as_secs_f64().max(1e-9)
    }

    /// The joint values in force at log time `t_nanos` (those after the last step at or before
    /// it), `None` before the first waypoint.
    pub fn q_at(&self, waypoints: &[Waypoint], t_nanos: u64) -> Option<&[f64]> {
        let k = waypoints.partition_point(|w| w.command.log_time_nanos <= t_nanos);
        k.checked_sub(1)
            .and_then(|k| self.steps.get(k))
            .map(|s| s.q.as_slice())
    }
}

/// What a controller run needs besides the controller and the waypoints.
#[derive(Clone, Copy, Debug)]
pub struct RunSetup<'a> {
    /// The robot model.
    pub model: &'a Model,
    /// Its joint limits.
    pub limits: &'a JointLimits,
    /// Controller settings.
    pub settings: &'a ControllerSettings,
    /// Initial joint values.
    pub q_init: &'a [f64],
    /// The desired shape is published when at least this long has passed since the last time
    /// (ns), and at the last waypoint.
    pub desired_period_nanos: u64,
    /// Times (log time, ns, sorted) at which the desired shape must be current: it is also
    /// published at the last waypoint at or before each (the camera frames, so that the
    /// analyzer compares every frame with the desired shape of its instant).
    pub desired_at_nanos: &'a [u64],
}

/// Runs `kind` over `waypoints`; `on_step` is called after each one.
///
/// # Errors
///
/// A robot error when the controller cannot start (settings, `q_init` outside the limits).
pub fn run_controller(
    setup: &RunSetup<'_>,
    kind: ControllerKind,
    waypoints: &[Waypoint],
    on_step: &(dyn Fn() + Sync),
) -> Result<ControllerRun> {
    let started = Instant::now();
    let mut ctl = ShapeControl::new(
        setup.model,
        setup.limits.clone(),
        kind,
        setup.settings.clone(),
        setup.q_init,
    )?;
    let mut steps = Vec::with_capacity(waypoints.len());
    let mut messages = Vec::with_capacity(waypoints.len());
    let mut desired = Vec::new();
    let mut last_desired: Option<u64> = None;
    let mut next_at = 0;
    for (k, w) in waypoints.iter().enumerate() {
        let header = Header::new(w.command.stamp_nanos, ctr_formats::topics::FRAME_ROBOT);
        let index = k as u32;
        let target = w.command.point_mm;
        match ctl.step_with_desired(target, w.desired_mm) {
            Ok(r) => {
                messages.push(step_message(&r, header, index));
                steps.push(StepRecord::from_report(index, r));
            }
            Err(err) => {
                let tip = setup.model.shape(ctl.q(), None, &[]).ok().map(|s| s.tip_mm);
                let tip_error_mm = tip.map_or(f64::NAN, |p| (p - target).norm());
                let reason = err.to_string();
                messages.push(failed_step_message(
                    kind,
                    &reason,
                    tip_error_mm * 1e-3,
                    header,
                    index,
                ));
                steps.push(StepRecord::refused(
                    index,
                    reason,
                    tip,
                    tip_error_mm,
                    ctl.q().to_vec(),
                ));
            }
        }
        let t = w.command.log_time_nanos;
        let due = last_desired.is_none_or(|last| t >= last + setup.desired_period_nanos);
        // A frame between this waypoint and the next sees the desired shape after this one.
        let next_t = waypoints
            .get(k + 1)
            .map_or(u64::MAX, |n| n.command.log_time_nanos);
        let mut frame_due = false;
        while let Some(&at) = setup.desired_at_nanos.get(next_at) {
            if at >= next_t {
                break;
            }
            frame_due |= at >= t;
            next_at += 1;
        }
        if due || frame_due || k + 1 == waypoints.len() {
            desired.push((k, desired_path(ctl.desired(), w.command.stamp_nanos)));
            last_desired = Some(t);
        }
        on_step();
    }
    Ok(ControllerRun {
        kind,
        steps,
        messages,
        desired,
        wall: started.elapsed(),
    })
}
