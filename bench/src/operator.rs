//! The operator model: where the operator means the tip to be (a plan through the phases:
//! hold, calibration visits with dwell, minimum-jerk navigation to the target, hold, lead-in
//! and a circle around the target in the plane normal to z), the stylus position that
//! realises it (the inverse of the mapping) plus the hand's tremor and slow drift, and the tip
//! command the mapping makes of the stylus. Stylus positions are in the stylus frame (mm
//! inside, m in `OmniState`); tip commands in the robot frame.

use std::f64::consts::TAU;

use ctr_formats::msgs::{Header, OmniState, Point, Pose, Vector3 as MsgVector3};
use nalgebra::Vector3;

use crate::scenario::{OperatorConfig, Scenario, StylusMapping};
use crate::timeline::Timeline;
use ctr_rng::Rng;
use ctr_robot::msgs::M_PER_MM;

/// The stylus frame's name.
pub const STYLUS_FRAME: &str = "stylus";

/// Minimum-jerk profile `10 t^3 - 15 t^4 + 6 t^5` on `[0, 1]` (clamped).
pub fn minimum_jerk(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

/// The operator.
#[derive(Clone, Debug)]
pub struct Operator {
    config: OperatorConfig,
    stylus: StylusMapping,
    timeline: Timeline,
    home_mm: Vector3<f64>,
    target_mm: Vector3<f64>,
    calibration_mm: Vec<Vector3<f64>>,
    /// Per axis: tremor phase, tremor frequency factor, modulation phase, two drift phases.
    hand: [[f64; 5]; 3],
}

impl Operator {
    /// The operator of `scenario`: `home_mm` is the tip at `q_init`, `calibration_mm` the
    /// points to visit (one per visit of `timeline`).
    pub fn new(
        scenario: &Scenario,
        timeline: Timeline,
        home_mm: Vector3<f64>,
        calibration_mm: Vec<Vector3<f64>>,
    ) -> Self {
        let mut rng = Rng::new(scenario.seed, 0x0BE7);
        let hand = std::array::from_fn(|axis| {
            [
                rng.range(0.0, TAU),
                1.0 + 0.05 * (axis as f64 - 1.0) + rng.range(-0.02, 0.02),
                rng.range(0.0, TAU),
                rng.range(0.0, TAU),
                rng.range(0.0, TAU),
            ]
        });
        Self {
            config: scenario.operator.clone(),
            stylus: scenario.stylus.clone(),
            timeline,
            home_mm,
            target_mm: Vector3::from(scenario.target_mm),
            calibration_mm,
            hand,
        }
    }

    /// The schedule.
    pub fn timeline(&self) -> &Timeline {
        &self.timeline
    }

    /// The tip at `q_init` (robot frame, mm): where the plan starts.
    pub fn home_mm(&self) -> Vector3<f64> {
        self.home_mm
    }

    /// The calibration points (robot frame, mm).
    pub fn calibration_points_mm(&self) -> &[Vector3<f64>] {
        &self.calibration_mm
    }

    /// Where the operator means the tip to be at `t_s` (robot frame, mm), without tremor.
    pub fn planned_tip_mm(&self, t_s: f64) -> Vector3<f64> {
        let tl = &self.timeline;
        let t_ms = t_s * 1000.0;
        let seg = |from: Vector3<f64>, to: Vector3<f64>, start: u64, end: u64| {
            let span = (end.saturating_sub(start)).max(1) as f64;
            from + (to - from) * minimum_jerk((t_ms - start as f64) / span)
        };
        if t_ms < tl.calibration_start_ms as f64 {
            return self.home_mm;
        }
        if t_ms < tl.calibration_end_ms as f64 {
            let mut previous = self.home_mm;
            for (visit, point) in tl.visits.iter().zip(&self.calibration_mm) {
                if t_ms < visit.arrive_ms as f64 {
                    return seg(previous, *point, visit.travel_start_ms, visit.arrive_ms);
                }
                if t_ms < visit.depart_ms as f64 {
                    return *point;
                }
                previous = *point;
            }
            let last = tl
                .visits
                .last()
                .map_or(tl.calibration_start_ms, |v| v.depart_ms);
            return seg(previous, self.home_mm, last, tl.calibration_end_ms);
        }
        if t_ms < tl.navigation_start_ms as f64 {
            return self.home_mm;
        }
        if t_ms < tl.manipulation_start_ms as f64 {
            return seg(
                self.home_mm,
                self.target_mm,
                tl.navigation_start_ms,
                tl.navigation_move_end_ms,
            );
        }
        let r = self.config.circle_radius_mm;
        if t_ms < tl.circle_start_ms as f64 {
            let out = self.target_mm + Vector3::new(r, 0.0, 0.0);
            return seg(
                self.target_mm,
                out,
                tl.manipulation_start_ms,
                tl.circle_start_ms,
            );
        }
        let span = (tl.end_ms.saturating_sub(tl.circle_start_ms)).max(1) as f64;
        let angle =
            TAU * self.config.revolutions * minimum_jerk((t_ms - tl.circle_start_ms as f64) / span);
        self.target_mm + Vector3::new(r * angle.cos(), r * angle.sin(), 0.0)
    }

    /// The hand's tremor and drift at `t_s` (stylus frame, mm): per axis, a tremor near the
    /// configured frequency with a slowly modulated amplitude, plus a drift of two slow
    /// sinusoids.
    pub fn hand_offset_mm(&self, t_s: f64) -> Vector3<f64> {
        let c = &self.config;
        Vector3::from_fn(|axis, _| {
            let [phase, factor, modulation, d1, d2] = self.hand[axis];
            let amplitude =
                c.tremor_amplitude_mm * (1.0 + 0.3 * (TAU * t_s / 1.7 + modulation).sin());
            let tremor = amplitude * (TAU * c.tremor_frequency_hz * factor * t_s + phase).sin();
            let drift = c.drift_mm
                * (0.6 * (TAU * t_s / c.drift_period_s + d1).sin()
                    + 0.4 * (TAU * t_s / (0.37 * c.drift_period_s) + d2).sin());
            tremor + drift
        })
    }

    /// The stylus position at `t_s` (stylus frame, mm).
    pub fn stylus_mm(&self, t_s: f64) -> Vector3<f64> {
        self.to_stylus_mm(&self.planned_tip_mm(t_s)) + self.hand_offset_mm(t_s)
    }

    /// The tip command at `t_s` (robot frame, mm): the mapping of the stylus position.
    pub fn tip_command_mm(&self, t_s: f64) -> Vector3<f64> {
        self.to_tip_mm(&self.stylus_mm(t_s))
    }

    /// The mapping: `tip = home + S (stylus - origin)`, `S = diag(scale_xy, scale_xy, scale_z)`.
    pub fn to_tip_mm(&self, stylus_mm: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from(self.stylus.tip_mm(self.home_mm.into(), (*stylus_mm).into()))
    }

    /// The inverse of [`Operator::to_tip_mm`].
    pub fn to_stylus_mm(&self, tip_mm: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from(self.stylus.stylus_mm(self.home_mm.into(), (*tip_mm).into()))
    }

    /// Whether the grey button (teleoperation engaged) is held at `t_ms`: from insertion until
    /// the session end.
    pub fn grey_button(&self, t_ms: u64) -> bool {
        t_ms >= self.timeline.insertion_ms && t_ms < self.timeline.end_ms
    }

    /// The stylus state at `t_ms` (pose in m, velocity in m/s by a central difference over
    /// 1 ms), stamped `stamp_nanos`.
    pub fn omni_state(&self, t_ms: u64, stamp_nanos: u64) -> OmniState {
        let t_s = t_ms as f64 / 1000.0;
        let p = self.stylus_mm(t_s) * M_PER_MM;
        let v = (self.stylus_mm(t_s + 0.0005) - self.stylus_mm(t_s - 0.0005)) * M_PER_MM / 0.001;
        OmniState {
            header: Header::new(stamp_nanos, STYLUS_FRAME),
            locked: false,
            close_gripper: false,
            pose: Pose {
                position: Point {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                },
                orientation: Default::default(),
            },
            current: MsgVector3::default(),
            velocity: MsgVector3 {
                x: v.x,
                y: v.y,
                z: v.z,
            },
        }
    }
}
