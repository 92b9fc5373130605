//! One step of the live loop without I/O ([`LiveController::step`]): the newest stylus sample
//! through [`Teleop`] to a tip command, Algorithm 1 ([`ShapeControl`], the controller the bench
//! and the replayer run) towards it with the desired shape from the smoothed commands, and the
//! result through [`Safety`] before it may be sent. Each step gives the messages the bench
//! writes: `/ctr/tip_command`, `/ctr/controller_step` (when the controller ran),
//! `/ctr/joint_command`, at the desired-shape rate `/ctr/desired_shape`, and at the backbone
//! rate `/ctr/backbone` (the model at the joints sent, sampled as the bench samples it).
//!
//! The robot holds (the last command is sent again) when the stylus has not started or has
//! stalled, the clutch is released, the controller fails, its step took longer than the
//! period, or safety refuses the result; a slowed step is sent shortened. The controller then
//! continues from what was actually sent. Each hold is counted by its reason.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use ctr_bench::Backbone;
use ctr_bench::motion::Smoother;
use ctr_bench::outputs::backbone_path;
use ctr_bench::scene::BACKBONE_SPACING_MM;
use ctr_formats::msgs::{ControllerStep, Header, JointState, Path, PointStamped};
use ctr_formats::topics::FRAME_ROBOT;
use ctr_robot::msgs::{desired_path, failed_step_message, joint_state, point_m, step_message};
use ctr_robot::{ControllerKind, ControllerSettings, JointLimits, Model, ShapeControl, TubeSet};
use nalgebra::Vector3;

use super::safety::{Checked, Safety};
use super::teleop::{Teleop, TeleopSettings};
use crate::source::FaultCounts;

/// The live loop's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveSettings {
    /// Which controller runs.
    pub controller: ControllerKind,
    /// Its settings.
    pub settings: ControllerSettings,
    /// Steps per second.
    pub rate_hz: f64,
    /// `/ctr/desired_shape` messages per second.
    pub desired_rate_hz: f64,
    /// `/ctr/backbone` messages per second, at least (the modelled backbone at the joints
    /// sent, every whole number of steps).
    pub backbone_rate_hz: f64,
    /// Time constant of the smoothing of the commands into the desired shape (s).
    pub desired_smoothing_s: f64,
    /// Stylus to tip.
    pub teleop: TeleopSettings,
    /// Speed limit per joint (`l` mm/s, `a` rad/s); `None`: [`Safety::default_speeds`].
    pub max_speed: Option<Vec<f64>>,
    /// Hold when a step's computation takes longer than the period.
    pub hold_on_overrun: bool,
}

impl LiveSettings {
    /// `controller` with the paper's settings for tube set `tube_set` of `n` tubes, at 100 Hz,
    /// the desired shape at 5 Hz smoothed over 0.1 s (the bench's defaults).
    pub fn new(controller: ControllerKind, tube_set: &str, n: usize) -> Self {
        Self {
            controller,
            settings: ControllerSettings::paper(tube_set, n),
            rate_hz: 100.0,
            desired_rate_hz: 5.0,
            backbone_rate_hz: 20.0,
            desired_smoothing_s: 0.1,
            teleop: TeleopSettings::default(),
            max_speed: None,
            hold_on_overrun: true,
        }
    }
}

/// What one step gives.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveStep {
    /// `/ctr/tip_command`.
    pub tip_command: PointStamped,
    /// `/ctr/controller_step`, when the controller ran.
    pub controller_step: Option<ControllerStep>,
    /// `/ctr/joint_command` (SI), what is sent to the robot.
    pub joint_command: JointState,
    /// `/ctr/desired_shape`, when one is due.
    pub desired_shape: Option<Path>,
    /// `/ctr/backbone` at the joints sent (as the bench writes it), when one is due.
    pub backbone: Option<Path>,
    /// Why the robot held, if it did (`stalled`, `clutch`, `overrun`, `failed: ...`).
    pub hold: Option<String>,
    /// How many times the step was shortened to keep to the speed limits, if it was.
    pub slowed_by: Option<f64>,
    /// The controller's computation time.
    pub compute: Duration,
}

/// The live loop's state.
pub struct LiveController {
    model: &'static Model,
    control: ShapeControl<'static>,
    kind: ControllerKind,
    smoother: Smoother,
    teleop: Teleop,
    safety: Safety,
    period_s: f64,
    desired_every: u64,
    backbone_every: u64,
    hold_on_overrun: bool,
    q_sent: Vec<f64>,
    /// What the previous step sent, for the joint velocities.
    last_sent: Option<Vec<f64>>,
    waypoint: u32,
    steps: u64,
    /// Holds by reason, shared with whoever reports them (the loop's source).
    holds: FaultCounts,
}

impl std::fmt::Debug for LiveController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveController")
            .field("kind", &self.kind)
            .field("q_sent", &self.q_sent)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl LiveController {
    /// Starts at `q_init` (mm, rad) with the tip held there.
    ///
    /// # Errors
    ///
    /// `q_init` outside the tube set's limits, settings the controller refuses, a rate that
    /// is not positive, speed limits of the wrong count.
    pub fn new(tube_set: &TubeSet, q_init: &[f64], s: LiveSettings) -> Result<Self, String> {
        if !(s.rate_hz.is_finite() && s.rate_hz > 0.0) {
            return Err(format!("rate_hz: {} is not a positive rate", s.rate_hz));
        }
        let model = ctr_bench::bench::shared_model(tube_set).map_err(|e| e.to_string())?;
        let limits = JointLimits::new(tube_set);
        let speeds = s
            .max_speed
            .clone()
            .unwrap_or_else(|| Safety::default_speeds(&limits));
        let safety = Safety::new(limits.clone(), speeds)?;
        let control = ShapeControl::new(model, limits, s.controller, s.settings, q_init)
            .map_err(|e| format!("q_init: {e}"))?;
        let tip = model
            .shape(q_init, None, &[])
            .map_err(|e| format!("q_init: {e}"))?
            .tip_mm;
        let period_ms = (1000.0 / s.rate_hz).round().max(1.0) as u64;
        Ok(Self {
            model,
            control,
            kind: s.controller,
            smoother: Smoother::new(tip, s.desired_smoothing_s, period_ms),
            teleop: Teleop::new(s.teleop, tip),
            safety,
            period_s: 1.0 / s.rate_hz,
            desired_every: (s.rate_hz / s.desired_rate_hz).round().max(1.0) as u64,
            // At least the rate asked for (every other step at 50 Hz, every fifth at 100).
            backbone_every: (s.rate_hz / s.backbone_rate_hz).floor().max(1.0) as u64,
            hold_on_overrun: s.hold_on_overrun,
            q_sent: q_init.to_vec(),
            last_sent: None,
            waypoint: 0,
            steps: 0,
            holds: FaultCounts::default(),
        })
    }

    /// The joints last sent (mm, rad).
    pub fn q(&self) -> &[f64] {
        &self.q_sent
    }

    /// The model the controller runs on.
    pub fn model(&self) -> &'static Model {
        self.model
    }

    /// Holds so far by reason (`stalled`, `clutch`, `overrun`, `failed`, `refused`, `slowed`).
    pub fn holds(&self) -> BTreeMap<String, u64> {
        self.holds.snapshot()
    }

    /// The counter of the holds, shared: it goes on counting as the controller steps.
    pub fn hold_counter(&self) -> FaultCounts {
        self.holds.clone()
    }

    fn count(&self, reason: &str) {
        self.holds
            .add(reason.split(':').next().unwrap_or(reason), 1);
    }

    /// One step at `now_nanos` with the newest stylus sample (`(stamp ns, position mm)`, stylus
    /// frame) and the clutch.
    pub fn step(
        &mut self,
        now_nanos: u64,
        stylus: Option<(u64, Vector3<f64>)>,
        clutch_held: bool,
    ) -> LiveStep {
        let header = Header::new(now_nanos, FRAME_ROBOT);
        let command = self.teleop.command(now_nanos, stylus, clutch_held);
        let tip_command = PointStamped {
            header: header.clone(),
            point: point_m(&command.tip_mm),
        };
        let mut hold = command.hold.map(|h| h.name().to_owned());
        let mut slowed_by = None;
        let mut controller_step = None;
        let mut compute = Duration::ZERO;
        if hold.is_none() {
            let desired = self.smoother.push(command.tip_mm);
            let start = Instant::now();
            let result = self.control.step_with_desired(command.tip_mm, desired);
            compute = start.elapsed();
            match result {
                Ok(report) => {
                    controller_step = Some(step_message(&report, header.clone(), self.waypoint));
                    if self.hold_on_overrun && compute.as_secs_f64() > self.period_s {
                        hold = Some(format!("overrun: {:.1} ms", compute.as_secs_f64() * 1e3));
                    } else {
                        match self.safety.check(&self.q_sent, &report.q, self.period_s) {
                            Checked::Pass(q) => self.q_sent = q,
                            Checked::Slowed(q, f) => {
                                self.q_sent = q;
                                slowed_by = Some(f);
                                self.count("slowed");
                            }
                            Checked::Refused(why) => hold = Some(format!("refused: {why}")),
                        }
                    }
                }
                Err(e) => {
                    let tip_error = self
                        .model
                        .shape(&self.q_sent, None, &[])
                        .map_or(f64::NAN, |s| (s.tip_mm - command.tip_mm).norm() * 1e-3);
                    let why = e.to_string();
                    controller_step = Some(failed_step_message(
                        self.kind,
                        &why,
                        tip_error,
                        header.clone(),
                        self.waypoint,
                    ));
                    hold = Some(format!("failed: {why}"));
                }
            }
            self.waypoint += 1;
            // The controller goes on from what was sent (q_sent is inside the limits).
            if self.control.q() != self.q_sent.as_slice() {
                let _ = self.control.set_q(&self.q_sent);
            }
        }
        if let Some(h) = &hold {
            self.count(h);
        }
        let mut joint_command = joint_state(&self.q_sent, None, now_nanos);
        if let Some(prev) = &self.last_sent {
            let n = self.q_sent.len() / 2;
            joint_command.velocity = self
                .q_sent
                .iter()
                .zip(prev)
                .enumerate()
                .map(|(k, (a, b))| (a - b) / self.period_s * if k < n { 1e-3 } else { 1.0 })
                .collect();
        }
        self.last_sent = Some(self.q_sent.clone());
        let desired_shape = (self.steps % self.desired_every == 0)
            .then(|| desired_path(self.control.desired(), now_nanos));
        // The model at the joints sent (not evaluable: none this time, the loop goes on).
        let backbone = (self.steps % self.backbone_every == 0)
            .then(|| Backbone::from_model(self.model, &self.q_sent, None, BACKBONE_SPACING_MM))
            .and_then(Result::ok)
            .map(|(b, _)| backbone_path(&b, now_nanos));
        self.steps += 1;
        LiveStep {
            tip_command,
            controller_step,
            joint_command,
            desired_shape,
            backbone,
            hold,
            slowed_by,
            compute,
        }
    }
}
