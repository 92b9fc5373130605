//! Phases of a session from its events, and the waypoints of a replay: the tip commands of the
//! chosen phases, optionally decimated to the simulation study's spacing (0.9 ± 0.1 mm).
//!
//! A phase starts at its event (`calibration_start` → `calibration`, `navigation_start` →
//! `navigation`, …: [`ctr_formats::events::EventKind::starts`]) and lasts until the next phase
//! event; a command at the same time as an event belongs to the phase the event starts. A
//! session without phase events is one phase, [`Phase::Session`]. The phases are the typed
//! [`Phase`] of `ctr-formats` here; their names appear only in the outputs (JSON keys, table
//! cells) and on the command line.

use ctr_formats::events::Phase;
use nalgebra::Vector3;

use crate::paths::PathSettings;
use ctr_rng::Rng;

/// When each phase starts (log time, ns), in time order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PhaseTimeline {
    starts: Vec<(u64, Phase)>,
}

impl PhaseTimeline {
    /// The phases started by the phase events among `events` (`(log time, event name)`);
    /// other events are ignored.
    pub fn from_events<'a>(events: impl IntoIterator<Item = (u64, &'a str)>) -> Self {
        let mut starts: Vec<(u64, Phase)> = events
            .into_iter()
            .filter_map(|(t, name)| Phase::started_by(name).map(|phase| (t, phase)))
            .collect();
        starts.sort_by_key(|(t, _)| *t);
        Self { starts }
    }

    /// Whether there are no phase events (the whole session is [`Phase::Session`]).
    pub fn is_empty(&self) -> bool {
        self.starts.is_empty()
    }

    /// The phase at log time `t_nanos`.
    pub fn phase_at(&self, t_nanos: u64) -> Phase {
        let k = self.starts.partition_point(|(t, _)| *t <= t_nanos);
        match k {
            0 => Phase::Session,
            _ => self.starts[k - 1].1,
        }
    }

    /// The first start of `phase`, if it has one.
    pub fn start_of(&self, phase: Phase) -> Option<u64> {
        self.starts
            .iter()
            .find(|(_, p)| *p == phase)
            .map(|(t, _)| *t)
    }

    /// The phase starts, in time order.
    pub fn starts(&self) -> &[(u64, Phase)] {
        &self.starts
    }
}

/// A tip command (robot frame, mm) with its times.
#[derive(Clone, Debug, PartialEq)]
pub struct TimedPoint {
    /// MCAP log time (ns).
    pub log_time_nanos: u64,
    /// MCAP publish time (ns).
    pub publish_time_nanos: u64,
    /// Header stamp (ns).
    pub stamp_nanos: u64,
    /// The position (mm).
    pub point_mm: Vector3<f64>,
    /// Its phase.
    pub phase: Phase,
}

/// Decimation of the commands to the simulation study's waypoint spacing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decimation {
    /// Least spacing (mm). Default 0.8, the study's.
    pub spacing_min_mm: f64,
    /// Greatest spacing (mm). Default 1.0, the study's.
    pub spacing_max_mm: f64,
    /// Seed of the spacings.
    pub seed: u64,
}

impl Decimation {
    /// The study's spacing, `[0.8, 1.0]` mm, with `seed`.
    pub fn study(seed: u64) -> Self {
        let study = PathSettings::default();
        Self {
            spacing_min_mm: study.spacing_min_mm,
            spacing_max_mm: study.spacing_max_mm,
            seed,
        }
    }
}

/// The random stream of the spacings.
const DECIMATION_STREAM: u64 = 0xDEC1_3A7E;

/// `a + (b − a) t` for `t` in `[0, 1]`, exact to the nanosecond (times near 1.8·10¹⁸ ns do
/// not survive a round trip through `f64`; their difference does).
fn lerp_u64(a: u64, b: u64, t: f64) -> u64 {
    if b >= a {
        a + ((b - a) as f64 * t).round() as u64
    } else {
        a - ((a - b) as f64 * t).round() as u64
    }
}

/// The waypoints at the study's spacing along the command polyline: the first command, then
/// each next waypoint where the straight-line distance from the previous one first reaches a
/// spacing drawn uniformly in `[spacing_min_mm, spacing_max_mm]`, placed on the polyline (times
/// interpolated linearly; the phase is that of the segment's end). The last partial spacing is
/// dropped, as in the study.
pub fn decimate(points: &[TimedPoint], d: &Decimation) -> Vec<TimedPoint> {
    let Some(first) = points.first() else {
        return Vec::new();
    };
    let mut rng = Rng::new(d.seed, DECIMATION_STREAM);
    let mut out = vec![first.clone()];
    let mut current = first.point_mm;
    let mut spacing = rng.range(d.spacing_min_mm, d.spacing_max_mm);
    for pair in points.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let v = b.point_mm - a.point_mm;
        let vv = v.norm_squared();
        // f(t) = |a + t v − current|² − spacing² is convex; f < 0 where the segment starts
        // (or at the last waypoint on it), so a crossing is its larger root.
        while (b.point_mm - current).norm() >= spacing && vv > 0.0 {
            let u = a.point_mm - current;
            let uv = u.dot(&v);
            let disc = (uv * uv - vv * (u.norm_squared() - spacing * spacing)).max(0.0);
            let t = ((-uv + disc.sqrt()) / vv).clamp(0.0, 1.0);
            let p = a.point_mm + v * t;
            out.push(TimedPoint {
                log_time_nanos: lerp_u64(a.log_time_nanos, b.log_time_nanos, t),
                publish_time_nanos: lerp_u64(a.publish_time_nanos, b.publish_time_nanos, t),
                stamp_nanos: lerp_u64(a.stamp_nanos, b.stamp_nanos, t),
                point_mm: p,
                phase: b.phase,
            });
            current = p;
            spacing = rng.range(d.spacing_min_mm, d.spacing_max_mm);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(t: u64, x: f64) -> TimedPoint {
        TimedPoint {
            log_time_nanos: t,
            publish_time_nanos: t,
            stamp_nanos: t,
            point_mm: Vector3::new(x, 0.0, 0.0),
            phase: Phase::Navigation,
        }
    }

    #[test]
    fn decimation_spaces_a_straight_line_like_the_study() {
        let line: Vec<TimedPoint> = (0..=100).map(|k| point(k * 10, k as f64 * 0.1)).collect();
        let fixed = Decimation {
            spacing_min_mm: 1.0,
            spacing_max_mm: 1.0,
            seed: 1,
        };
        let out = decimate(&line, &fixed);
        // 10 mm long, 1 mm apart: 11 waypoints at x = 0, 1, ..., 10, at the matching times.
        assert_eq!(out.len(), 11);
        for (k, w) in out.iter().enumerate() {
            assert!(
                (w.point_mm.x - k as f64).abs() < 1e-9,
                "{k}: {}",
                w.point_mm.x
            );
            assert!(w.log_time_nanos.abs_diff(k as u64 * 100) <= 1);
        }
        let study = decimate(&line, &Decimation::study(7));
        assert!(study.windows(2).all(|w| {
            let d = (w[1].point_mm - w[0].point_mm).norm();
            (0.8 - 1e-9..=1.0 + 1e-9).contains(&d)
        }));
        assert_eq!(study, decimate(&line, &Decimation::study(7)));
        assert!(decimate(&[], &fixed).is_empty());
        let epoch = 1_797_288_937_888_361_424;
        assert_eq!(lerp_u64(epoch, epoch + 10_000_000, 0.25), epoch + 2_500_000);
        assert_eq!(lerp_u64(epoch + 10, epoch, 0.5), epoch + 5);
        // A long segment holds several waypoints.
        let jump = [point(0, 0.0), point(100, 3.5)];
        assert_eq!(decimate(&jump, &fixed).len(), 4);
    }

    #[test]
    fn phases_start_at_their_events() {
        let tl = PhaseTimeline::from_events([
            (50, "navigation_start"),
            (10, "calibration_start"),
            (30, "calibration_point"),
            (80, "manipulation_start"),
        ]);
        assert_eq!(tl.phase_at(5), Phase::Session);
        assert_eq!(tl.phase_at(10), Phase::Calibration);
        assert_eq!(tl.phase_at(49), Phase::Calibration);
        assert_eq!(tl.phase_at(50), Phase::Navigation);
        assert_eq!(tl.phase_at(1000), Phase::Manipulation);
        assert_eq!(tl.start_of(Phase::Navigation), Some(50));
        assert_eq!(tl.start_of(Phase::Homing), None);
        assert!(PhaseTimeline::from_events([(1, "calibration_point")]).is_empty());
    }
}
