//! The session's schedule on the bench's 1 ms tick: background (robot not inserted),
//! insertion and settle, calibration (travel to each point, dwell, return), homing (joint
//! space back to `q_init`), navigation (move, hold), manipulation (lead-in, circle), end.
//! Durations from the scenario are rounded to whole ms. The phases are the file format's
//! ([`ctr_formats::Phase`]); [`Timeline::phase`] never gives [`Phase::Session`].

use ctr_formats::Phase;

use crate::scenario::Scenario;

/// Milliseconds from seconds (rounded).
pub(crate) fn ms(seconds: f64) -> u64 {
    (seconds * 1000.0).round().max(0.0) as u64
}

/// One calibration visit: the tip dwells at the point during `[arrive_ms, depart_ms)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Visit {
    /// Start of the travel to the point (ms since session start).
    pub travel_start_ms: u64,
    /// Arrival: start of the dwell (ms).
    pub arrive_ms: u64,
    /// End of the dwell (ms).
    pub depart_ms: u64,
}

/// Phase boundaries (ms since session start).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Timeline {
    /// Insertion: the robot appears at `q_init`, the grey button is pressed.
    pub insertion_ms: u64,
    /// Calibration starts.
    pub calibration_start_ms: u64,
    /// The calibration visits.
    pub visits: Vec<Visit>,
    /// Calibration ends (the tip is back at its start); homing starts.
    pub calibration_end_ms: u64,
    /// Navigation starts (the controller restarts at `q_init`).
    pub navigation_start_ms: u64,
    /// The move to the target ends (the hold starts).
    pub navigation_move_end_ms: u64,
    /// Manipulation starts.
    pub manipulation_start_ms: u64,
    /// The lead-in ends and the circle starts.
    pub circle_start_ms: u64,
    /// The session ends.
    pub end_ms: u64,
}

impl Timeline {
    /// The schedule of `scenario` with `points` calibration points.
    pub fn new(scenario: &Scenario, points: usize) -> Self {
        let insertion_ms = ms(scenario.background_s);
        let calibration_start_ms = insertion_ms + ms(scenario.settle_s);
        let (travel, dwell) = (
            ms(scenario.calibration.travel_s),
            ms(scenario.calibration.dwell_s),
        );
        let visits: Vec<Visit> = (0..points as u64)
            .map(|k| {
                let travel_start_ms = calibration_start_ms + k * (travel + dwell);
                Visit {
                    travel_start_ms,
                    arrive_ms: travel_start_ms + travel,
                    depart_ms: travel_start_ms + travel + dwell,
                }
            })
            .collect();
        let last = visits.last().map_or(calibration_start_ms, |v| v.depart_ms);
        let calibration_end_ms = last + travel;
        let navigation_start_ms = calibration_end_ms + ms(scenario.homing_s);
        let op = &scenario.operator;
        let navigation_move_end_ms = navigation_start_ms + ms(op.navigation_s);
        let manipulation_start_ms = navigation_move_end_ms + ms(op.navigation_hold_s);
        let circle_start_ms = manipulation_start_ms + ms(op.lead_in_s);
        let end_ms = manipulation_start_ms + ms(op.manipulation_s).max(ms(op.lead_in_s) + 1);
        Self {
            insertion_ms,
            calibration_start_ms,
            visits,
            calibration_end_ms,
            navigation_start_ms,
            navigation_move_end_ms,
            manipulation_start_ms,
            circle_start_ms,
            end_ms,
        }
    }

    /// The phase at `t_ms` (one of the bench's phases, never [`Phase::Session`]).
    pub fn phase(&self, t_ms: u64) -> Phase {
        if t_ms >= self.end_ms {
            Phase::Ended
        } else if t_ms >= self.manipulation_start_ms {
            Phase::Manipulation
        } else if t_ms >= self.navigation_start_ms {
            Phase::Navigation
        } else if t_ms >= self.calibration_end_ms {
            Phase::Homing
        } else if t_ms >= self.calibration_start_ms {
            Phase::Calibration
        } else if t_ms >= self.insertion_ms {
            Phase::Settle
        } else {
            Phase::Background
        }
    }

    /// Whether the robot is inserted at `t_ms`.
    pub fn inserted(&self, t_ms: u64) -> bool {
        t_ms >= self.insertion_ms
    }

    /// The start of the controller run that is active at `t_ms` (insertion for settle and
    /// calibration, navigation start for navigation and manipulation), or `None` when the
    /// controller does not run (background, homing, ended).
    pub fn controller_run_start(&self, t_ms: u64) -> Option<u64> {
        match self.phase(t_ms) {
            Phase::Settle | Phase::Calibration => Some(self.insertion_ms),
            Phase::Navigation | Phase::Manipulation => Some(self.navigation_start_ms),
            Phase::Background | Phase::Homing | Phase::Ended | Phase::Session => None,
        }
    }
}
