//! Small pieces of the bench loop's state: the joint command's current motion (a hold, a
//! linear move over one controller period, or a minimum-jerk homing move) and the causal
//! smoother of the tip commands that feeds the desired shape.

use nalgebra::Vector3;

use crate::operator::minimum_jerk;

/// How the joint command moves between two configurations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Profile {
    Linear,
    MinimumJerk,
}

/// The joint command over time: from `from` at `start_ms` to `to` at `start_ms + duration_ms`,
/// then held.
#[derive(Clone, Debug, PartialEq)]
pub struct JointMotion {
    from: Vec<f64>,
    to: Vec<f64>,
    start_ms: u64,
    duration_ms: u64,
    profile: Profile,
}

impl JointMotion {
    /// Hold `q`.
    pub fn hold(q: &[f64]) -> Self {
        Self::linear(q.to_vec(), q.to_vec(), 0, 0)
    }

    /// Linear interpolation (the 1 kHz joint command between controller outputs).
    pub fn linear(from: Vec<f64>, to: Vec<f64>, start_ms: u64, duration_ms: u64) -> Self {
        Self {
            from,
            to,
            start_ms,
            duration_ms,
            profile: Profile::Linear,
        }
    }

    /// A minimum-jerk move (homing).
    pub fn minimum_jerk(from: Vec<f64>, to: Vec<f64>, start_ms: u64, duration_ms: u64) -> Self {
        Self {
            profile: Profile::MinimumJerk,
            ..Self::linear(from, to, start_ms, duration_ms)
        }
    }

    /// The joint values at `t_ms`.
    pub fn at(&self, t_ms: u64) -> Vec<f64> {
        if self.duration_ms == 0 || t_ms >= self.start_ms + self.duration_ms {
            return self.to.clone();
        }
        let tau = t_ms.saturating_sub(self.start_ms) as f64 / self.duration_ms as f64;
        let w = match self.profile {
            Profile::Linear => tau,
            Profile::MinimumJerk => minimum_jerk(tau),
        };
        self.from
            .iter()
            .zip(&self.to)
            .map(|(a, b)| a + (b - a) * w)
            .collect()
    }
}

/// A causal two-pole low-pass (two cascaded exponential averages) of the tip commands, one
/// update per controller step; time constant 0 passes the commands through.
#[derive(Clone, Debug, PartialEq)]
pub struct Smoother {
    alpha: f64,
    first: Vector3<f64>,
    second: Vector3<f64>,
}

impl Smoother {
    /// Starting at `start_mm`, time constant `tau_s`, updated every `period_ms`.
    pub fn new(start_mm: Vector3<f64>, tau_s: f64, period_ms: u64) -> Self {
        let dt = period_ms as f64 / 1000.0;
        Self {
            alpha: if tau_s > 0.0 { dt / (tau_s + dt) } else { 1.0 },
            first: start_mm,
            second: start_mm,
        }
    }

    /// Restart at `start_mm`.
    pub fn reset(&mut self, start_mm: Vector3<f64>) {
        self.first = start_mm;
        self.second = start_mm;
    }

    /// Adds a command; returns the smoothed point.
    pub fn push(&mut self, command_mm: Vector3<f64>) -> Vector3<f64> {
        self.first += (command_mm - self.first) * self.alpha;
        self.second += (self.first - self.second) * self.alpha;
        self.second
    }
}
