//! The scenario file: one TOML file describing a simulated bench session (robot, controller
//! rate, stylus mapping, phases, operator, EM tracker, cameras, target). Every table and key is
//! optional; the defaults below make a complete session. Loading (`Scenario::load`,
//! `Scenario::from_toml_str`) rejects unknown keys and names the offending key path in errors;
//! [`Scenario::validate`] checks the values.
//!
//! Units: mm and rad for joint values (`q_init`), mm for positions in the robot frame, seconds
//! for durations (rounded to the bench's 1 ms tick), Hz for rates, 8-bit grey levels for pixel
//! noise.

mod camera;

mod validate;

use std::path::Path;

use ctr_robot::TubeSet;
use serde::{Deserialize, Serialize};
use toml::de::DeTable;

use crate::error::{BenchError, Result};
pub use camera::{CameraConfig, CameraView};
use ctr_robot::toml_errors::{locate_error, toml_reason};

/// The default initial joint values `[l1, l2, l3, a1, a2, a3]` (mm, rad): the paper's Section V.
pub const DEFAULT_Q_INIT: [f64; 6] = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0];

/// The default target (robot frame, mm): reachable by tube set 1 from [`DEFAULT_Q_INIT`]
/// (the target of `sample_logs/scenarios/target1.toml`).
pub const DEFAULT_TARGET_MM: [f64; 3] = [7.0, -9.0, 62.0];

/// A simulated bench session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Name of the session. Default `"scenario"`.
    pub name: String,
    /// Seed of every random stream (operator tremor, EM noise, camera textures, pixel noise).
    /// Default 1.
    pub seed: u64,
    /// Tube set: a built-in name (`"1"`, `"2"`) or the path of a tube-set TOML file.
    /// Default `"1"`.
    pub tube_set: String,
    /// Initial joint values `[l1..ln, a1..an]` (mm, rad), inside the joint limits.
    /// Default [`DEFAULT_Q_INIT`].
    pub q_init: Vec<f64>,
    /// The navigation target in the robot frame (mm). Default [`DEFAULT_TARGET_MM`].
    pub target_mm: [f64; 3],
    /// Phase 1, background: the robot is not yet inserted (not rendered) (s). Default 1.
    pub background_s: f64,
    /// After insertion, the operator holds still before calibration starts (s). Default 0.5.
    pub settle_s: f64,
    /// After calibration, the robot is driven back to `q_init` in joint space and the
    /// controller restarts there (s). Default 1.
    pub homing_s: f64,
    /// The controller loop.
    pub controller: ControllerConfig,
    /// The stylus-to-tip mapping.
    pub stylus: StylusConfig,
    /// Phase 2, calibration: the EM-tracked tip visits spread-out points.
    pub calibration: CalibrationConfig,
    /// Phases 3 and 4 (navigation, manipulation) and the operator's hand.
    pub operator: OperatorConfig,
    /// The EM tracker.
    pub em: EmConfig,
    /// The cameras. Default: `cam_yz` (views the y-z plane, looking along -x) and `cam_xz`
    /// (views the x-z plane, looking along -y), both with [`CameraConfig`]'s defaults.
    pub cameras: Vec<CameraConfig>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "scenario".into(),
            seed: 1,
            tube_set: "1".into(),
            q_init: DEFAULT_Q_INIT.to_vec(),
            target_mm: DEFAULT_TARGET_MM,
            background_s: 1.0,
            settle_s: 0.5,
            homing_s: 1.0,
            controller: ControllerConfig::default(),
            stylus: StylusConfig::default(),
            calibration: CalibrationConfig::default(),
            operator: OperatorConfig::default(),
            em: EmConfig::default(),
            cameras: vec![
                CameraConfig::default(),
                CameraConfig {
                    view: CameraView::Xz,
                    ..CameraConfig::default()
                },
            ],
        }
    }
}

/// `[controller]`: the control loop. Each step takes the current tip command as its waypoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Control rate (Hz); `1000 / rate_hz` must be a whole number of ms. Default 100.
    pub rate_hz: f64,
    /// Rate at which the desired shape is published (Hz). Default 5.
    pub desired_rate_hz: f64,
    /// Time constant of the causal two-pole low-pass applied to the tip commands before they
    /// are appended to the desired shape (s); 0 appends the raw commands. It keeps the
    /// operator's tremor out of the desired shape (the paper smooths the user input with a
    /// kernel estimator). Default 0.1.
    pub desired_smoothing_s: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            desired_rate_hz: 5.0,
            desired_smoothing_s: 0.1,
        }
    }
}

/// `[stylus]`: tip command (robot frame, mm) `= tip(q_init) + S (stylus_mm - origin_mm)`
/// with `S = diag(scale_xy, scale_xy, scale_z)`; the stylus frame's axes are parallel to the
/// robot frame's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StylusConfig {
    /// Scale from stylus to tip motion in x and y. Default 0.2 (1:5, as in the paper).
    pub scale_xy: f64,
    /// Scale in z. Default 1 (1:1).
    pub scale_z: f64,
    /// The stylus position (stylus frame, mm) that maps to the tip at `q_init`; the stylus
    /// rests there. Default `[0, 0, 0]`.
    pub origin_mm: [f64; 3],
}

impl Default for StylusConfig {
    fn default() -> Self {
        Self {
            scale_xy: 0.2,
            scale_z: 1.0,
            origin_mm: [0.0; 3],
        }
    }
}

/// `[calibration]`: the tip visits `points` points (the tips of joint configurations near
/// `q_init`, so they are reachable; chosen spread out and not coplanar), dwelling at each,
/// then returns to its start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrationConfig {
    /// Number of points (>= 8). Default 8.
    pub points: u32,
    /// Time spent still at each point (s). Default 0.6.
    pub dwell_s: f64,
    /// Travel time between points (minimum jerk) (s). Default 0.6.
    pub travel_s: f64,
    /// Candidate configurations extend tubes 1 and 2 by up to this much beyond `q_init` (mm).
    /// Default 20.
    pub extension_mm: f64,
    /// ... and retract them by up to this much (mm). Default 8.
    pub retraction_mm: f64,
}

impl Default for CalibrationConfig {
    fn default() -> Self {
        Self {
            points: 8,
            dwell_s: 0.6,
            travel_s: 0.6,
            extension_mm: 20.0,
            retraction_mm: 8.0,
        }
    }
}

/// `[operator]`: navigation (minimum jerk from the tip at `q_init` to the target), then
/// manipulation (a circle around the target in the plane normal to z), and the hand's tremor
/// and drift (in the stylus frame, before the mapping scales them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OperatorConfig {
    /// Duration of the move to the target (s). Default 5.
    pub navigation_s: f64,
    /// Hold at the target before manipulation (s). Default 0.5.
    pub navigation_hold_s: f64,
    /// Radius of the circle drawn around the target (mm). Default 3.
    pub circle_radius_mm: f64,
    /// Duration of manipulation, lead-in included (s). Default 6.
    pub manipulation_s: f64,
    /// Lead-in: minimum-jerk move from the target out to the circle (s). Default 1.
    pub lead_in_s: f64,
    /// Revolutions of the circle (minimum-jerk timing over the rest of manipulation).
    /// Default 1.
    pub revolutions: f64,
    /// Physiological tremor amplitude at the stylus (mm). Default 0.1.
    pub tremor_amplitude_mm: f64,
    /// Tremor frequency (Hz), typically 8-12. Default 9.
    pub tremor_frequency_hz: f64,
    /// Slow drift amplitude at the stylus (mm). Default 0.3.
    pub drift_mm: f64,
    /// Period of the slow drift (s). Default 6.
    pub drift_period_s: f64,
}

impl Default for OperatorConfig {
    fn default() -> Self {
        Self {
            navigation_s: 5.0,
            navigation_hold_s: 0.5,
            circle_radius_mm: 3.0,
            manipulation_s: 6.0,
            lead_in_s: 1.0,
            revolutions: 1.0,
            tremor_amplitude_mm: 0.1,
            tremor_frequency_hz: 9.0,
            drift_mm: 0.3,
            drift_period_s: 6.0,
        }
    }
}

/// `[em]`: the EM tracker, registered to the robot frame, with its sensor at the tip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EmConfig {
    /// Sample rate (Hz); `1000 / rate_hz` must be a whole number of ms. Default 40.
    pub rate_hz: f64,
    /// Position noise, standard deviation per axis (mm). Default 0.1.
    pub position_noise_mm: f64,
    /// Orientation noise, standard deviation per axis of a small rotation (deg). Default 0.3.
    pub orientation_noise_deg: f64,
    /// The RMS fit error the tracker reports (mm). Default 0.1.
    pub rms_error_mm: f64,
    /// Sensor name. Default `"tip"`.
    pub sensor: String,
}

impl Default for EmConfig {
    fn default() -> Self {
        Self {
            rate_hz: 40.0,
            position_noise_mm: 0.1,
            orientation_noise_deg: 0.3,
            rms_error_mm: 0.1,
            sensor: "tip".into(),
        }
    }
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    ///
    /// [`BenchError::Io`] if the file cannot be read, [`BenchError::BadScenario`] (naming the
    /// file and the key path) if it is not a valid scenario.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| BenchError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates a scenario from TOML text; `origin` (a path or name) is used in
    /// errors.
    ///
    /// # Errors
    ///
    /// [`BenchError::BadScenario`] for a TOML syntax error (field `file`), an unknown or
    /// mistyped key (field = its key path, e.g. `cameras[2].fps`, 1-based index), or a value
    /// that fails [`Scenario::validate`].
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let document =
            DeTable::parse(text).map_err(|err| bad(origin, "file", toml_reason(&err)))?;
        let scenario: Scenario = toml::from_str(text).map_err(|err| {
            let field = locate_error(document.get_ref(), &err).unwrap_or_else(|| "file".into());
            bad(origin, &field, toml_reason(&err))
        })?;
        scenario.validate(origin)?;
        Ok(scenario)
    }

    /// Loads the scenario's tube set (a built-in name or a file path).
    ///
    /// # Errors
    ///
    /// [`BenchError::BadScenario`] with field `tube_set` if it does not load.
    pub fn load_tube_set(&self, origin: &str) -> Result<TubeSet> {
        TubeSet::load(&self.tube_set).map_err(|err| bad(origin, "tube_set", err.to_string()))
    }
}

/// A `BadScenario` error.
pub(crate) fn bad(origin: &str, field: &str, reason: impl Into<String>) -> BenchError {
    BenchError::BadScenario {
        origin: origin.to_owned(),
        field: field.to_owned(),
        reason: reason.into(),
    }
}
