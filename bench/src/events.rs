//! When the session events ([`ctr_formats::EventKind`]) happen on the bench, and their
//! details (JSON objects): `background_start` (the scenario name), `insertion` (`q_init`),
//! `calibration_start` (the number of points), one `calibration_point` per dwell (index, point
//! in mm, dwell time), `calibration_end`, `navigation_start` (the target in mm),
//! `manipulation_start` (circle centre and radius in mm), `session_end`. The analyzer segments
//! the session by them.

use ctr_formats::EventKind;
use nalgebra::Vector3;

use crate::scenario::Scenario;
use crate::timeline::Timeline;

/// An event at a tick.
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduledEvent {
    /// Time since the session start (ms).
    pub t_ms: u64,
    /// The event (its `name` in the file is `kind.name()`).
    pub kind: EventKind,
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
    let event = |t_ms, kind, detail: String| ScheduledEvent { t_ms, kind, detail };
    let target = Vector3::from(scenario.target_mm);
    let q: Vec<String> = q_init.iter().map(|v| format!("{v:?}")).collect();
    let mut events = vec![
        event(
            0,
            EventKind::BackgroundStart,
            format!("{{\"scenario\": {:?}}}", scenario.name),
        ),
        event(
            timeline.insertion_ms,
            EventKind::Insertion,
            format!("{{\"q_init\": [{}]}}", q.join(", ")),
        ),
        event(
            timeline.calibration_start_ms,
            EventKind::CalibrationStart,
            format!("{{\"points\": {}}}", calibration_mm.len()),
        ),
    ];
    for (index, (visit, point)) in timeline.visits.iter().zip(calibration_mm).enumerate() {
        events.push(event(
            visit.arrive_ms,
            EventKind::CalibrationPoint,
            format!(
                "{{\"index\": {index}, \"point_mm\": {}, \"dwell_s\": {:?}}}",
                json_point(point),
                (visit.depart_ms - visit.arrive_ms) as f64 / 1000.0
            ),
        ));
    }
    events.push(event(
        timeline.calibration_end_ms,
        EventKind::CalibrationEnd,
        "{}".into(),
    ));
    events.push(event(
        timeline.navigation_start_ms,
        EventKind::NavigationStart,
        format!("{{\"target_mm\": {}}}", json_point(&target)),
    ));
    events.push(event(
        timeline.manipulation_start_ms,
        EventKind::ManipulationStart,
        format!(
            "{{\"center_mm\": {}, \"circle_radius_mm\": {:?}}}",
            json_point(&target),
            scenario.operator.circle_radius_mm
        ),
    ));
    events.push(event(timeline.end_ms, EventKind::SessionEnd, "{}".into()));
    events.sort_by_key(|e| e.t_ms);
    events
}
