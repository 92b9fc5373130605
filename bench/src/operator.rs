//! The operator model: where the operator means the tip to be (a plan through the phases:
//! hold, calibration visits with dwell, navigation to the target, hold, lead-in and a circle
//! around the target in the plane normal to `circle_normal`), the stylus position that
//! realises it (the inverse of the mapping) plus the hand's tremor and slow drift, and the tip
//! command the mapping makes of the stylus. Stylus positions are in the stylus frame (mm
//! inside, m in `OmniState`); tip commands in the robot frame.
//!
//! Navigation is one straight minimum-jerk move, or, with via-points, a curved approach: one
//! minimum-jerk segment to each via-point and on to the target ([`NavSegment`]), their mean
//! speeds varied by a seeded factor, each via-point first reached off course and corrected
//! onto, with a pause there, as the scenario's `[operator]` says.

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

/// One minimum-jerk segment of the navigation plan (robot frame, mm; ms since the session
/// start, fractional).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavSegment {
    /// Where it starts.
    pub from_mm: Vector3<f64>,
    /// Where it ends.
    pub to_mm: Vector3<f64>,
    /// When it starts.
    pub start_ms: f64,
    /// When it ends (a pause may follow until the next starts).
    pub end_ms: f64,
}

impl NavSegment {
    /// The point at `t_ms` inside the segment.
    fn at(&self, t_ms: f64) -> Vector3<f64> {
        let span = (self.end_ms - self.start_ms).max(1e-9);
        self.from_mm + (self.to_mm - self.from_mm) * minimum_jerk((t_ms - self.start_ms) / span)
    }
}

/// The navigation through `points` (home, via-points, target) over `[start_ms, end_ms]`:
/// segment durations share the moving time in proportion to length over a seeded speed factor;
/// each via-point is first reached `correction_mm` off (across the approach, seeded) and
/// corrected onto in `correction_s`, then held `via_pause_s`.
fn navigation_plan(
    config: &OperatorConfig,
    points: &[Vector3<f64>],
    start_ms: f64,
    end_ms: f64,
    rng: &mut Rng,
) -> Vec<NavSegment> {
    let vias = points.len().saturating_sub(2);
    let correcting = config.correction_mm > 0.0;
    let correction_ms = if correcting {
        config.correction_s * 1000.0
    } else {
        0.0
    };
    let pause_ms = config.via_pause_s * 1000.0;
    let moving_ms = (end_ms - start_ms - vias as f64 * (correction_ms + pause_ms)).max(1.0);
    let v = config.speed_variation;
    let weights: Vec<f64> = points
        .windows(2)
        .map(|w| (w[1] - w[0]).norm().max(1e-6) / (1.0 + v * rng.range(-1.0, 1.0)))
        .collect();
    let total: f64 = weights.iter().sum();
    let mut plan = Vec::new();
    let mut t = start_ms;
    let mut from = points[0];
    for (k, w) in weights.iter().enumerate() {
        let to = points[k + 1];
        let last = k + 1 == points.len() - 1;
        let dur = moving_ms * w / total;
        // The off-course arrival: across the approach, in a seeded direction.
        let arrival = if correcting && !last {
            let dir = (to - from).try_normalize(1e-9).unwrap_or_else(Vector3::z);
            let seed_dir = Vector3::new(rng.normal(), rng.normal(), rng.normal());
            let across = (seed_dir - dir * dir.dot(&seed_dir))
                .try_normalize(1e-9)
                .unwrap_or_else(|| dir.cross(&Vector3::x()).normalize());
            to + across * config.correction_mm
        } else {
            to
        };
        plan.push(NavSegment {
            from_mm: from,
            to_mm: arrival,
            start_ms: t,
            end_ms: t + dur,
        });
        t += dur;
        if !last {
            if correcting {
                plan.push(NavSegment {
                    from_mm: arrival,
                    to_mm: to,
                    start_ms: t,
                    end_ms: t + correction_ms,
                });
                t += correction_ms;
            }
            t += pause_ms;
        }
        from = to;
    }
    plan
}

/// An orthonormal basis `(u, v)` of the plane normal to `n`: `u` is x projected into the plane
/// (y when x is the normal), `v = n × u`.
fn circle_basis(n: [f64; 3]) -> (Vector3<f64>, Vector3<f64>) {
    let n = Vector3::from(n)
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::z);
    let project = |a: Vector3<f64>| (a - n * a.dot(&n)).try_normalize(1e-6);
    let u = project(Vector3::x())
        .or_else(|| project(Vector3::y()))
        .unwrap_or_else(Vector3::x);
    (u, n.cross(&u))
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
    /// The curved navigation (empty: the straight move).
    navigation: Vec<NavSegment>,
    /// The manipulation circle's plane.
    circle: (Vector3<f64>, Vector3<f64>),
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
        let target_mm = Vector3::from(scenario.target_mm);
        let config = &scenario.operator;
        let navigation = if config.via_mm.is_empty() {
            Vec::new()
        } else {
            // Its own stream: adding via-points changes nothing else of the session.
            let mut rng = Rng::new(scenario.seed, 0x0A71);
            let mut points = vec![home_mm];
            points.extend(config.via_mm.iter().map(|p| Vector3::from(*p)));
            points.push(target_mm);
            navigation_plan(
                config,
                &points,
                timeline.navigation_start_ms as f64,
                timeline.navigation_move_end_ms as f64,
                &mut rng,
            )
        };
        Self {
            config: config.clone(),
            stylus: scenario.stylus.clone(),
            timeline,
            home_mm,
            target_mm,
            calibration_mm,
            hand,
            navigation,
            circle: circle_basis(config.circle_normal),
        }
    }

    /// The navigation's segments (empty when it is one straight move).
    pub fn navigation_plan(&self) -> &[NavSegment] {
        &self.navigation
    }

    /// The manipulation circle's plane: the lead-in direction and the second axis.
    pub fn circle_plane(&self) -> (Vector3<f64>, Vector3<f64>) {
        self.circle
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
            if self.navigation.is_empty() {
                return seg(
                    self.home_mm,
                    self.target_mm,
                    tl.navigation_start_ms,
                    tl.navigation_move_end_ms,
                );
            }
            // In a segment, or pausing at the end of the last one begun.
            let k = self
                .navigation
                .partition_point(|s| s.start_ms <= t_ms)
                .saturating_sub(1);
            let s = &self.navigation[k];
            return if t_ms >= s.end_ms {
                s.to_mm
            } else {
                s.at(t_ms)
            };
        }
        let r = self.config.circle_radius_mm;
        let (u, v) = self.circle;
        if t_ms < tl.circle_start_ms as f64 {
            let out = self.target_mm + u * r;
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
        self.target_mm + u * (r * angle.cos()) + v * (r * angle.sin())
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
