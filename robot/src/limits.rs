//! Joint limits of a tube set (conventions.md): `0 ≤ l_i ≤ L_i` and deployed ends at least
//! `eps` apart, `l_i ≥ l_{i+1} + eps` (the paper's eq. (9) prints this reversed).

use serde::{Deserialize, Serialize};

use crate::error::{Result, RobotError};
use crate::tube_set::TubeSet;

/// Slack allowed on every limit, for values that went through arithmetic (mm).
const SLACK_MM: f64 = 1e-9;

/// The joint limits of a tube set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// `L_i`, the length of each tube (mm), innermost first.
    pub tube_lengths_mm: Vec<f64>,
    /// `eps`, the least distance between consecutive deployed tube ends (mm). Default 1 mm.
    pub min_gap_mm: f64,
}

impl JointLimits {
    /// The default gap between deployed tube ends, 1 mm.
    pub const DEFAULT_MIN_GAP_MM: f64 = 1.0;

    /// The limits of `tube_set` with the default gap.
    pub fn new(tube_set: &TubeSet) -> Self {
        Self::with_gap(tube_set, Self::DEFAULT_MIN_GAP_MM)
    }

    /// The limits of `tube_set` with gap `min_gap_mm`.
    pub fn with_gap(tube_set: &TubeSet, min_gap_mm: f64) -> Self {
        Self {
            tube_lengths_mm: tube_set.tubes.iter().map(|t| t.length_mm()).collect(),
            min_gap_mm,
        }
    }

    /// Check `q = [l_1..l_n, a_1..a_n]`; the error names the first violated limit.
    pub fn check(&self, q: &[f64]) -> Result<()> {
        let n = self.tube_lengths_mm.len();
        let out = |reason: String| Err(RobotError::OutOfLimits { reason });
        if q.len() != 2 * n {
            return out(format!("expected {} joint values, got {}", 2 * n, q.len()));
        }
        if let Some(k) = q.iter().position(|x| !x.is_finite()) {
            return out(format!("{} is not finite", joint_name(k, n)));
        }
        for i in 0..n {
            let (l, len) = (q[i], self.tube_lengths_mm[i]);
            if l < -SLACK_MM || l > len + SLACK_MM {
                return out(format!(
                    "l{} = {l} mm is outside [0, L{} = {len}] mm",
                    i + 1,
                    i + 1
                ));
            }
            if i + 1 < n && q[i] < q[i + 1] + self.min_gap_mm - SLACK_MM {
                return out(format!(
                    "l{} = {} mm must exceed l{} = {} mm by at least {} mm",
                    i + 1,
                    q[i],
                    i + 2,
                    q[i + 1],
                    self.min_gap_mm
                ));
            }
        }
        Ok(())
    }
}

/// `l1`.. `ln`, `a1`.. `an` for index `k` of `q`.
pub fn joint_name(k: usize, n: usize) -> String {
    if k < n {
        format!("l{}", k + 1)
    } else {
        format!("a{}", k - n + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_of_tube_set_1() {
        let lim = JointLimits::new(&TubeSet::builtin("1").unwrap());
        assert_eq!(lim.tube_lengths_mm, vec![177.0, 121.0, 65.0]);
        assert!(lim.check(&[45.0, 35.0, 25.0, 0.0, 0.0, 0.0]).is_ok());
        assert!(lim.check(&[3.0, 2.0, 1.0, 9.0, -9.0, 0.0]).is_ok());
        let err = |q: &[f64]| lim.check(q).unwrap_err().to_string();
        assert!(err(&[178.0, 35.0, 25.0, 0.0, 0.0, 0.0]).contains("l1 = 178"));
        assert!(err(&[45.0, 35.0, -1.0, 0.0, 0.0, 0.0]).contains("l3 = -1"));
        assert!(err(&[45.0, 44.5, 25.0, 0.0, 0.0, 0.0]).contains("at least 1 mm"));
        assert!(err(&[45.0, 35.0, 25.0, 0.0, f64::NAN, 0.0]).contains("a2 is not finite"));
        assert!(err(&[45.0, 35.0]).contains("expected 6"));
    }
}
