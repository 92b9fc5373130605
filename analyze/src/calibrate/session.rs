//! Calibrating a session's cameras: the `calibration_point` dwells from the events, the mean
//! EM tip position (`/aurora/tip/pose`, robot frame, m) and the mean segmented tip pixel over
//! each dwell, the estimate from those pairs, and its difference from the calibration the
//! session recorded (over the calibration points and over a grid of workspace points).

use ctr_formats::events::EventKind;
use ctr_formats::msgs::PoseStamped;
use ctr_formats::topics;
use serde::{Deserialize, Serialize};

use super::{
    CalibrationEstimate, CalibrationSettings, Correspondence, Projection, estimate_projection,
};
use crate::error::Result;
use crate::segment::{BaseHint, SegmentSettings, Segmenter};
use crate::session::{RecordedCalibration, Session, segment_frames};

/// Settings of [`calibrate_camera`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SessionCalibrationSettings {
    /// Segmentation of the calibration frames.
    pub segment: SegmentSettings,
    /// The estimate.
    pub calibration: CalibrationSettings,
    /// Fraction of each dwell skipped at its start, while the robot settles. Default 0.2.
    pub dwell_skip_fraction: f64,
}

impl Default for SessionCalibrationSettings {
    fn default() -> Self {
        Self {
            segment: SegmentSettings::default(),
            calibration: CalibrationSettings::default(),
            dwell_skip_fraction: 0.2,
        }
    }
}

/// One calibration dwell and what was measured in it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CalibrationPoint {
    /// Index in the `calibration_point` events' detail.
    pub index: usize,
    /// The commanded point (robot frame, mm), from the event.
    pub commanded_mm: Option<[f64; 3]>,
    /// Start of the window averaged over (log time, ns).
    pub start_nanos: u64,
    /// End of the window (ns).
    pub end_nanos: u64,
    /// Mean EM tip position over the window (robot frame, m).
    pub em_m: Option<[f64; 3]>,
    /// EM samples averaged.
    pub em_samples: usize,
    /// Mean segmented tip pixel over the window.
    pub pixel: Option<[f64; 2]>,
    /// Frames segmented successfully in the window.
    pub frames: usize,
}

/// Pixel distances between two projections over a set of points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PixelDifference {
    /// Mean distance (px).
    pub mean_px: f64,
    /// Largest distance (px).
    pub max_px: f64,
    /// Points compared (those in front of both cameras).
    pub points: usize,
}

/// An estimate's difference from the recorded calibration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct VersusRecorded {
    /// Over the calibration points (the EM means).
    pub calibration_points: PixelDifference,
    /// Over a 6x6x6 grid spanning the calibration points' bounding box grown by a quarter of
    /// its size on every side.
    pub workspace_grid: PixelDifference,
}

/// The calibration of one camera from a session.
#[derive(Debug)]
pub struct CameraCalibrationResult {
    /// The camera.
    pub camera: String,
    /// The dwells.
    pub points: Vec<CalibrationPoint>,
    /// The estimate, or why there is none.
    pub estimate: Result<CalibrationEstimate>,
    /// The calibration the session recorded.
    pub recorded: Option<RecordedCalibration>,
    /// The estimate against the recorded calibration.
    pub versus_recorded: Option<VersusRecorded>,
}

/// The calibration dwells: `(index, commanded point mm, start ns, end ns)`, the start moved
/// `skip` of the way into the dwell.
fn dwells(session: &Session, skip: f64) -> Vec<(usize, Option<[f64; 3]>, u64, u64)> {
    session
        .events()
        .iter()
        .filter(|e| e.name == EventKind::CalibrationPoint.name())
        .enumerate()
        .map(|(k, e)| {
            let detail: serde_json::Value =
                serde_json::from_str(&e.detail).unwrap_or(serde_json::Value::Null);
            let index = detail["index"].as_u64().map_or(k, |i| i as usize);
            let point = detail["point_mm"].as_array().and_then(|a| {
                let v: Vec<f64> = a.iter().filter_map(serde_json::Value::as_f64).collect();
                (v.len() == 3).then(|| [v[0], v[1], v[2]])
            });
            let dwell_nanos = detail["dwell_s"].as_f64().unwrap_or(0.5).max(0.0) * 1e9;
            let start = e.log_time_nanos + (skip.clamp(0.0, 0.95) * dwell_nanos) as u64;
            (index, point, start, e.log_time_nanos + dwell_nanos as u64)
        })
        .collect()
}

/// Pixel distances between `a` and `b` over `points_m`.
pub fn compare(a: &Projection, b: &Projection, points_m: &[[f64; 3]]) -> PixelDifference {
    let d: Vec<f64> = points_m
        .iter()
        .filter_map(|p| {
            let (x, y) = (a.project(*p)?, b.project(*p)?);
            Some((x[0] - y[0]).hypot(x[1] - y[1]))
        })
        .collect();
    PixelDifference {
        mean_px: d.iter().sum::<f64>() / d.len().max(1) as f64,
        max_px: d.iter().copied().fold(0.0, f64::max),
        points: d.len(),
    }
}

/// A `per_axis`^3 grid over the bounding box of `points_m` grown by a quarter of its size on
/// every side.
pub fn workspace_grid(points_m: &[[f64; 3]], per_axis: usize) -> Vec<[f64; 3]> {
    if points_m.is_empty() || per_axis < 2 {
        return Vec::new();
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points_m {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut out = Vec::with_capacity(per_axis.pow(3));
    let at = |k: usize, i: usize| {
        let (a, b) = (
            lo[k] - 0.25 * (hi[k] - lo[k]),
            hi[k] + 0.25 * (hi[k] - lo[k]),
        );
        a + (b - a) * i as f64 / (per_axis - 1) as f64
    };
    for i in 0..per_axis {
        for j in 0..per_axis {
            for k in 0..per_axis {
                out.push([at(0, i), at(1, j), at(2, k)]);
            }
        }
    }
    out
}

/// Calibrates `camera` from the session's calibration dwells: EM means and tip pixels (tips
/// segmented against the pre-insertion background, the robot entering from an image border, so
/// that the estimate does not lean on the recorded calibration).
///
/// # Errors
///
/// The session's errors (no such camera, no background frames, undecodable messages). A
/// degenerate point set is not an error here: it is the result's `estimate`.
pub fn calibrate_camera(
    session: &Session,
    camera: &str,
    settings: &SessionCalibrationSettings,
) -> Result<CameraCalibrationResult> {
    let frames = session.frames(camera)?;
    let background = session.background(camera, &frames)?;
    let segmenter = Segmenter::new(background, settings.segment.clone())?;
    let em = session.decoded_or_empty::<PoseStamped>(topics::EM_TIP_POSE)?;
    let mut points = Vec::new();
    for (index, commanded_mm, start, end) in dwells(session, settings.dwell_skip_fraction) {
        let inside = |t: u64| t >= start && t <= end;
        let samples: Vec<[f64; 3]> = em
            .iter()
            .filter(|m| inside(m.log_time_nanos))
            .map(|m| {
                let p = &m.msg.pose.position;
                [p.x, p.y, p.z]
            })
            .collect();
        let window: Vec<_> = frames
            .iter()
            .filter(|f| inside(f.log_time_nanos))
            .cloned()
            .collect();
        let tips: Vec<[f64; 2]> = segment_frames(&segmenter, &window, &BaseHint::Border)
            .into_iter()
            .filter_map(|f| f.segmentation.tip)
            .collect();
        points.push(CalibrationPoint {
            index,
            commanded_mm,
            start_nanos: start,
            end_nanos: end,
            em_m: mean3(&samples),
            em_samples: samples.len(),
            pixel: mean2(&tips),
            frames: tips.len(),
        });
    }
    let pairs: Vec<Correspondence> = points
        .iter()
        .filter_map(|p| {
            Some(Correspondence {
                point_m: p.em_m?,
                pixel: p.pixel?,
            })
        })
        .collect();
    let estimate =
        estimate_projection(&pairs, &settings.calibration).map_err(|e| e.for_camera(camera));
    let recorded = session.recorded_calibration(camera)?;
    let versus_recorded = match (&estimate, &recorded) {
        (Ok(est), Some(rec)) => {
            let pts: Vec<[f64; 3]> = pairs.iter().map(|c| c.point_m).collect();
            Some(VersusRecorded {
                calibration_points: compare(&est.projection, &rec.projection, &pts),
                workspace_grid: compare(&est.projection, &rec.projection, &workspace_grid(&pts, 6)),
            })
        }
        _ => None,
    };
    Ok(CameraCalibrationResult {
        camera: camera.to_owned(),
        points,
        estimate,
        recorded,
        versus_recorded,
    })
}

fn mean3(v: &[[f64; 3]]) -> Option<[f64; 3]> {
    (!v.is_empty()).then(|| {
        let n = v.len() as f64;
        let s = v
            .iter()
            .fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]]);
        [s[0] / n, s[1] / n, s[2] / n]
    })
}

fn mean2(v: &[[f64; 2]]) -> Option<[f64; 2]> {
    (!v.is_empty()).then(|| {
        let n = v.len() as f64;
        let s = v.iter().fold([0.0; 2], |a, p| [a[0] + p[0], a[1] + p[1]]);
        [s[0] / n, s[1] / n]
    })
}
