//! Algorithm 1 of the paper: per waypoint, append `p_k*` to the desired shape, solve the QP,
//! evaluate the tip error with the full model, fall back to the DLS tip controller above
//! `ẽ_tip`, update `q`. The DLS tip controller runs on its own through the same interface, so
//! every controller reports the same step record.

use std::time::{Duration, Instant};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::desired::{BACKBONE_SAMPLING_MM, DesiredShape};
use super::dls::{DlsSettings, dls_to_target, project_into_limits};
use super::qp::{QpController, QpProblem, QpSettings, QpStatus};
use super::shape_points::{dense_arclengths, evaluation_arclengths};
use crate::error::{Result, RobotError};
use crate::kinematics::{BackbonePoint, Model};
use crate::limits::JointLimits;

/// Which controller drives the robot. The variants are declared in the order every table,
/// plot and command line shows them (Table II's: QP shape, QP tip, DLS), so the derived
/// `Ord` is that order too.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The QP shape controller.
    QpShape,
    /// The QP controller without the shape term (`c2 = 0`).
    QpTip,
    /// The DLS tip controller (eq. 18).
    Dls,
}

impl ControllerKind {
    /// All three, in the order tables and plots show them (Table II's rows).
    pub const ALL: [ControllerKind; 3] = [
        ControllerKind::QpShape,
        ControllerKind::QpTip,
        ControllerKind::Dls,
    ];

    /// The key used in files and on the command line: `qp-shape`, `qp-tip`, `dls`.
    pub const fn key(self) -> &'static str {
        match self {
            ControllerKind::QpShape => "qp-shape",
            ControllerKind::QpTip => "qp-tip",
            ControllerKind::Dls => "dls",
        }
    }

    /// The name tables and figures show, as in the paper's Table II: `QP Shape`, `QP Tip`,
    /// `DLS Tip`.
    pub const fn display_name(self) -> &'static str {
        match self {
            ControllerKind::QpShape => "QP Shape",
            ControllerKind::QpTip => "QP Tip",
            ControllerKind::Dls => "DLS Tip",
        }
    }

    /// The colour of the controller in every plot (sRGB), after the paper's Fig. 9: QP shape
    /// mint/teal, QP tip orange, DLS purple.
    pub const fn color_rgb(self) -> [u8; 3] {
        match self {
            ControllerKind::QpShape => [0x1b, 0x9e, 0x77],
            ControllerKind::QpTip => [0xe6, 0x7e, 0x00],
            ControllerKind::Dls => [0x75, 0x54, 0xb3],
        }
    }

    /// The controller whose key is `key`, if any (keys read from files may be of controllers
    /// this build does not know).
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.key() == key)
    }

    /// The display name of a controller key; an unknown key as it is.
    pub fn display_name_of(key: &str) -> &str {
        match Self::from_key(key) {
            Some(kind) => kind.display_name(),
            None => key,
        }
    }

    /// The sort position of a controller key in tables and plots: [`ControllerKind::ALL`]'s
    /// order, unknown keys after them (sort those by the key itself).
    pub fn order_of(key: &str) -> usize {
        Self::ALL
            .iter()
            .position(|k| k.key() == key)
            .unwrap_or(Self::ALL.len())
    }
}

impl std::fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

impl std::str::FromStr for ControllerKind {
    type Err = RobotError;

    fn from_str(s: &str) -> Result<Self> {
        Self::from_key(s).ok_or_else(|| {
            RobotError::BadRequest(format!(
                "unknown controller `{s}`: expected qp-shape, qp-tip or dls"
            ))
        })
    }
}

/// Settings of Algorithm 1 itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AlgorithmSettings {
    /// `ẽ_tip`: fall back to DLS when the QP step leaves a larger tip error (mm). Default 3.
    pub fallback_tip_error_mm: f64,
    /// Spacing of the backbone samples of the evaluation shape error (mm). Default 1.
    pub evaluation_spacing_mm: f64,
}

impl Default for AlgorithmSettings {
    fn default() -> Self {
        Self {
            fallback_tip_error_mm: 3.0,
            evaluation_spacing_mm: 1.0,
        }
    }
}

/// Every controller's settings: one TOML file with `[dls]`, `[qp]`, `[algorithm]` tables, each
/// optional and partial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerSettings {
    /// The DLS tip controller (also the fallback).
    pub dls: DlsSettings,
    /// The QP controllers (`qp-tip` uses these with `c2 = 0`).
    pub qp: QpSettings,
    /// Algorithm 1.
    pub algorithm: AlgorithmSettings,
}

impl ControllerSettings {
    /// The paper's settings for a built-in tube set name (its DLS weights), for `n` tubes.
    pub fn paper(tube_set: &str, n: usize) -> Self {
        Self {
            dls: DlsSettings::paper(tube_set, n),
            ..Self::default()
        }
    }

    /// Check everything for an `n`-tube robot.
    pub fn validate(&self, n: usize) -> Result<()> {
        self.dls.validate(n)?;
        self.qp.validate()?;
        let a = &self.algorithm;
        if !(a.fallback_tip_error_mm.is_finite() && a.fallback_tip_error_mm > 0.0) {
            return Err(RobotError::BadSetting {
                setting: "algorithm.fallback_tip_error_mm".into(),
                reason: format!("{} must be positive", a.fallback_tip_error_mm),
            });
        }
        if !(a.evaluation_spacing_mm.is_finite() && a.evaluation_spacing_mm > 0.0) {
            return Err(RobotError::BadSetting {
                setting: "algorithm.evaluation_spacing_mm".into(),
                reason: format!("{} must be positive", a.evaluation_spacing_mm),
            });
        }
        Ok(())
    }
}

/// What one waypoint's step did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepReport {
    /// The controller being run.
    pub controller: ControllerKind,
    /// The controller whose step was applied (DLS on a fallback).
    pub used: ControllerKind,
    /// Whether Algorithm 1 fell back to DLS.
    pub fallback: bool,
    /// The QP's status (None for the DLS controller).
    pub qp_status: Option<QpStatus>,
    /// DLS iterations (0 when DLS did not run).
    pub dls_iterations: u32,
    /// The QP's tip error before any fallback (mm); None for DLS.
    pub qp_tip_error_mm: Option<f64>,
    /// Tip error after the step, full model (mm).
    pub tip_error_mm: f64,
    /// Mean distance at the controller's shape points after the step (at the new tube ends'
    /// placement) (mm).
    pub shape_error_points_mm: f64,
    /// The evaluation metric: mean distance over the backbone every 1 mm, base included (mm).
    pub shape_error_mm: f64,
    /// Wall time of the control step: model, Jacobians, QP, full-model check, fallback.
    pub solve_time: Duration,
    /// Joint values after the step.
    pub q: Vec<f64>,
    /// Tip after the step (mm).
    pub tip_mm: Vector3<f64>,
    /// The backbone after the step at the evaluation arclengths, from the base (mm).
    pub backbone_mm: Vec<Vector3<f64>>,
}

/// One controller following waypoints from `q_init` (Algorithm 1).
#[derive(Debug)]
pub struct ShapeControl<'m> {
    model: &'m Model,
    limits: JointLimits,
    kind: ControllerKind,
    settings: ControllerSettings,
    qp: Option<QpController>,
    q: Vec<f64>,
    guess: Vec<f64>,
    desired: DesiredShape,
}

impl<'m> ShapeControl<'m> {
    /// Start at `q_init` (inside `limits`), with the desired shape initialised to the backbone
    /// there.
    pub fn new(
        model: &'m Model,
        limits: JointLimits,
        kind: ControllerKind,
        settings: ControllerSettings,
        q_init: &[f64],
    ) -> Result<Self> {
        settings.validate(model.n_tubes())?;
        limits.check(q_init)?;
        let qp = match kind {
            ControllerKind::Dls => None,
            ControllerKind::QpTip => {
                Some(QpController::new(settings.qp.tip_only(), limits.clone())?)
            }
            ControllerKind::QpShape => {
                Some(QpController::new(settings.qp.clone(), limits.clone())?)
            }
        };
        let initial = dense_arclengths(q_init[0], BACKBONE_SAMPLING_MM);
        let shape = model.shape(q_init, None, &initial)?;
        let mut points = vec![Vector3::zeros()];
        points.extend(shape.samples.iter().map(|p| p.position_mm));
        Ok(Self {
            model,
            limits,
            kind,
            settings,
            qp,
            q: q_init.to_vec(),
            guess: shape.torsion.torsion_base_rad_per_mm,
            desired: DesiredShape::from_points(&points),
        })
    }

    /// The current joint values.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Continues from `q` (inside the limits) instead of where the last step left the robot: a
    /// live loop whose command was slowed or held by its safety checks tells the controller
    /// what was actually sent. The desired shape is kept.
    ///
    /// # Errors
    ///
    /// `q` is outside the limits (nothing changes then).
    pub fn set_q(&mut self, q: &[f64]) -> Result<()> {
        self.limits.check(q)?;
        self.q = q.to_vec();
        Ok(())
    }

    /// The desired shape so far.
    pub fn desired(&self) -> &DesiredShape {
        &self.desired
    }

    /// Drive to the next waypoint, with `desired_point_mm` appended to the desired shape
    /// (the waypoint itself in the simulation study; a smoothed command when replaying).
    pub fn step_with_desired(
        &mut self,
        target_mm: Vector3<f64>,
        desired_point_mm: Vector3<f64>,
    ) -> Result<StepReport> {
        self.desired.push(desired_point_mm);
        let start = Instant::now();
        let n = self.model.n_tubes();
        let mut report_qp = None;
        let mut qp_tip_error = None;
        let mut dls_iterations = 0;
        let mut fallback = false;
        // The DLS step from q_k: the DLS controller's own, or Algorithm 1's fallback.
        let dls_from_current = || {
            dls_to_target(
                self.model,
                &self.limits,
                &self.settings.dls,
                &self.q,
                Some(&self.guess),
                &target_mm,
            )
        };
        let (q_next, warm) = match self.qp.as_mut() {
            Some(qp) => {
                let s_fixed = qp.settings().shape_points.arclengths_mm(&self.q[..n]);
                let (shape, jac) =
                    self.model
                        .shape_with_jacobians(&self.q, Some(&self.guess), &s_fixed)?;
                let points: Vec<Vector3<f64>> =
                    shape.samples.iter().map(|p| p.position_mm).collect();
                let targets: Vec<Vector3<f64>> =
                    s_fixed.iter().map(|&s| self.desired.point_at(s)).collect();
                let problem = QpProblem {
                    q: &self.q,
                    tip_mm: shape.tip_mm,
                    tip_jacobian: &jac.tip,
                    target_mm,
                    points_mm: &points,
                    point_jacobians: &jac.samples,
                    point_targets_mm: &targets,
                };
                let step = qp.solve(&problem)?;
                report_qp = Some(step.status);
                let mut q_try: Vec<f64> = self.q.iter().zip(&step.dq).map(|(a, b)| a + b).collect();
                project_into_limits(&mut q_try, &self.limits);
                let check =
                    self.model
                        .shape(&q_try, Some(&shape.torsion.torsion_base_rad_per_mm), &[])?;
                let err = (check.tip_mm - target_mm).norm();
                qp_tip_error = Some(err);
                let usable = step.status.is_solved()
                    && check.converged()
                    && err <= self.settings.algorithm.fallback_tip_error_mm;
                if usable {
                    (q_try, check.torsion.torsion_base_rad_per_mm)
                } else {
                    fallback = true;
                    let out = dls_from_current()?;
                    dls_iterations = out.iterations;
                    (out.q, out.torsion_guess)
                }
            }
            None => {
                let out = dls_from_current()?;
                dls_iterations = out.iterations;
                (out.q, out.torsion_guess)
            }
        };
        let solve_time = start.elapsed();
        // Evaluation (not timed), in one solve at q_{k+1}: the backbone every 1 mm from the
        // base, then the m points at the new tube ends.
        let eval_s =
            evaluation_arclengths(q_next[0], self.settings.algorithm.evaluation_spacing_mm);
        let point_s = self.settings.qp.shape_points.arclengths_mm(&q_next[..n]);
        let all_s: Vec<f64> = eval_s.iter().chain(&point_s).copied().collect();
        let mut shape = self.model.shape(&q_next, Some(&warm), &all_s)?;
        let point_samples = shape.samples.split_off(eval_s.len());
        let shape_error_mm = mean_distance(&shape.samples, &eval_s, &self.desired);
        let shape_error_points_mm = mean_distance(&point_samples, &point_s, &self.desired);
        let used = if fallback || self.kind == ControllerKind::Dls {
            ControllerKind::Dls
        } else {
            self.kind
        };
        self.q = q_next;
        self.guess = shape.torsion.torsion_base_rad_per_mm.clone();
        Ok(StepReport {
            controller: self.kind,
            used,
            fallback,
            qp_status: report_qp,
            dls_iterations,
            qp_tip_error_mm: qp_tip_error,
            tip_error_mm: (shape.tip_mm - target_mm).norm(),
            shape_error_points_mm,
            shape_error_mm,
            solve_time,
            q: self.q.clone(),
            tip_mm: shape.tip_mm,
            backbone_mm: shape.samples.iter().map(|p| p.position_mm).collect(),
        })
    }

    /// Drive to the next waypoint, appending it to the desired shape (Algorithm 1 line 3).
    pub fn step(&mut self, target_mm: Vector3<f64>) -> Result<StepReport> {
        self.step_with_desired(target_mm, target_mm)
    }
}

/// Mean distance between backbone samples (at arclengths `s`) and the desired shape at the same
/// arclengths.
fn mean_distance(samples: &[BackbonePoint], s: &[f64], desired: &DesiredShape) -> f64 {
    if s.is_empty() {
        return 0.0;
    }
    samples
        .iter()
        .zip(s)
        .map(|(p, &si)| (p.position_mm - desired.point_at(si)).norm())
        .sum::<f64>()
        / s.len() as f64
}
