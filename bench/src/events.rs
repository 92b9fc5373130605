//! The session events and when they happen: `background_start`, `insertion`,
//! `calibration_start`, one `calibration_point` per dwell (detail: index, point in mm, dwell
//! time, as JSON), `calibration_end`, `navigation_start`, `manipulation_start`, `session_end`.
//! The analyzer segments the session by them.

use nalgebra::Vector3;

use crate::scenario::Scenario;
use crate::timeline::Timeline;

/// An event at a tick.
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduledEvent {
    /// Time since the session start (ms).
    pub t_ms: u64,
    /// Event name.
    pub name: &'static str,
    /// Detail (JSON object).
    pub detail: String,
}

fn json_point(p: &Vector3<f64>) -> String {
    format!("[{:?}, {:?}, {:?}]", p.x, p.y, p.z)
}

/// Every event of the session, in time order.
pub fn schedule(
    scenario: &Scenario,
    timeline: &Timeline,
    calibration_mm: &[Vector3<f64>],
    q_init: &[f64],
) -> Vec<ScheduledEvent> {
    let event = |t_ms, name, detail: String| ScheduledEvent { t_ms, name, detail };
    let target = Vector3::from(scenario.target_mm);
    let q: Vec<String> = q_init.iter().map(|v| format!("{v:?}")).collect();
    let mut events = vec![
        event(
            0,
            "background_start",
            format!("{{\"scenario\": {:?}}}", scenario.name),
        ),
        event(
            timeline.insertion_ms,
            "insertion",
            format!("{{\"q_init\": [{}]}}", q.join(", ")),
        ),
        event(
            timeline.calibration_start_ms,
            "calibration_start",
            format!("{{\"points\": {}}}", calibration_mm.len()),
        ),
    ];
    for (index, (visit, point)) in timeline.visits.iter().zip(calibration_mm).enumerate() {
        events.push(event(
            visit.arrive_ms,
            "calibration_point",
            format!(
                "{{\"index\": {index}, \"point_mm\": {}, \"dwell_s\": {:?}}}",
                json_point(point),
                (visit.depart_ms - visit.arrive_ms) as f64 / 1000.0
            ),
        ));
    }
    events.push(event(
        timeline.calibration_end_ms,
        "calibration_end",
        "{}".into(),
    ));
    events.push(event(
        timeline.navigation_start_ms,
        "navigation_start",
        format!("{{\"target_mm\": {}}}", json_point(&target)),
    ));
    events.push(event(
        timeline.manipulation_start_ms,
        "manipulation_start",
        format!(
            "{{\"center_mm\": {}, \"circle_radius_mm\": {:?}}}",
            json_point(&target),
            scenario.operator.circle_radius_mm
        ),
    ));
    events.push(event(timeline.end_ms, "session_end", "{}".into()));
    events.sort_by_key(|e| e.t_ms);
    events
}
