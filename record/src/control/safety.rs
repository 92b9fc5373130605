//! The last check before a joint command leaves the recorder, without I/O: the tube set's joint
//! limits and a speed limit per joint. A step faster than its limits allow is shortened along
//! its own direction (so the tip keeps its course, only slower); a command outside the joint
//! limits is refused and the previous one held. The joint limits are linear constraints, so a
//! shortened step between two admissible commands is admissible too.

use ctr_robot::JointLimits;

/// Default speed limits: 10 mm/s for each tube's translation, 1 rad/s for its rotation (the
/// paper's phantom motions need a few mm/s and tenths of a rad/s).
pub const DEFAULT_MAX_MM_S: f64 = 10.0;
/// See [`DEFAULT_MAX_MM_S`].
pub const DEFAULT_MAX_RAD_S: f64 = 1.0;

/// What the check made of a command.
#[derive(Debug, Clone, PartialEq)]
pub enum Checked {
    /// Within every limit: sent as it is.
    Pass(Vec<f64>),
    /// Too fast: shortened to this (the factor it was shortened by, > 1).
    Slowed(Vec<f64>, f64),
    /// Outside the joint limits (why): the previous command is held.
    Refused(String),
}

/// The limits a command is checked against.
#[derive(Debug, Clone, PartialEq)]
pub struct Safety {
    limits: JointLimits,
    /// Per joint: mm/s for `l1..ln`, rad/s for `a1..an`.
    max_speed: Vec<f64>,
}

impl Safety {
    /// `limits` with per-joint speed limits `max_speed` (`l1..ln` in mm/s, `a1..an` in rad/s).
    ///
    /// # Errors
    ///
    /// The wrong number of speeds, or one that is not a positive finite number.
    pub fn new(limits: JointLimits, max_speed: Vec<f64>) -> Result<Self, String> {
        let n = limits.tube_lengths_mm.len();
        if max_speed.len() != 2 * n {
            return Err(format!(
                "{} speed limits for {} joints",
                max_speed.len(),
                2 * n
            ));
        }
        if let Some(k) = max_speed.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(format!(
                "{}: {} is not a positive speed",
                ctr_robot::limits::joint_name(k, n),
                max_speed[k]
            ));
        }
        Ok(Self { limits, max_speed })
    }

    /// The default speeds for `limits`' tubes.
    pub fn default_speeds(limits: &JointLimits) -> Vec<f64> {
        let n = limits.tube_lengths_mm.len();
        (0..2 * n)
            .map(|k| {
                if k < n {
                    DEFAULT_MAX_MM_S
                } else {
                    DEFAULT_MAX_RAD_S
                }
            })
            .collect()
    }

    /// Checks the step from `last` (the command sent before, admissible) to `next`, `dt_s`
    /// seconds later.
    pub fn check(&self, last: &[f64], next: &[f64], dt_s: f64) -> Checked {
        if let Err(e) = self.limits.check(next) {
            return Checked::Refused(e.to_string());
        }
        if last.len() != next.len() || !(dt_s.is_finite() && dt_s > 0.0) {
            return Checked::Refused(format!("no step of {dt_s} s from {last:?}"));
        }
        let factor = last
            .iter()
            .zip(next)
            .zip(&self.max_speed)
            .map(|((a, b), v)| (b - a).abs() / (v * dt_s))
            .fold(0.0, f64::max);
        if factor <= 1.0 {
            return Checked::Pass(next.to_vec());
        }
        let slowed = last
            .iter()
            .zip(next)
            .map(|(a, b)| a + (b - a) / factor)
            .collect();
        Checked::Slowed(slowed, factor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn safety() -> Safety {
        let limits = JointLimits {
            tube_lengths_mm: vec![100.0, 80.0, 60.0],
            min_gap_mm: 1.0,
        };
        let speeds = Safety::default_speeds(&limits);
        Safety::new(limits, speeds).unwrap()
    }

    #[test]
    fn slow_steps_pass_and_fast_ones_keep_their_direction() {
        let s = safety();
        let q = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0];
        // 0.05 mm and 0.005 rad in 10 ms: 5 mm/s and 0.5 rad/s.
        let slow = [45.05, 35.0, 25.0, 0.005, 0.0, 0.0];
        assert_eq!(s.check(&q, &slow, 0.01), Checked::Pass(slow.to_vec()));
        // 0.4 mm and 0.02 rad in 10 ms: 40 mm/s (4x) and 2 rad/s (2x): shortened 4 times.
        let fast = [45.4, 35.0, 25.0, 0.02, 0.0, 0.0];
        let Checked::Slowed(q2, f) = s.check(&q, &fast, 0.01) else {
            panic!()
        };
        assert!((f - 4.0).abs() < 1e-12);
        let want = [45.1, 35.0, 25.0, 0.005, 0.0, 0.0];
        assert!(
            q2.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12),
            "{q2:?}"
        );
    }

    #[test]
    fn commands_outside_the_joint_limits_are_refused() {
        let s = safety();
        let q = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0];
        for (bad, why) in [
            ([101.0, 35.0, 25.0, 0.0, 0.0, 0.0], "l1"),
            ([45.0, 44.5, 25.0, 0.0, 0.0, 0.0], "l1"),
            ([45.0, 35.0, 25.0, f64::NAN, 0.0, 0.0], "a1"),
        ] {
            let Checked::Refused(reason) = s.check(&q, &bad, 0.01) else {
                panic!("{bad:?}")
            };
            assert!(reason.contains(why), "{reason}");
        }
        assert!(Safety::new(s.limits.clone(), vec![1.0; 5]).is_err());
        let e = Safety::new(s.limits.clone(), vec![1.0, 1.0, 1.0, 0.0, 1.0, 1.0]).unwrap_err();
        assert!(e.contains("a1"), "{e}");
    }
}
