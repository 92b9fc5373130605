//! The scenario file: one TOML file describing a simulated bench session (robot, controller
//! rate, stylus mapping, phases, operator, EM tracker, cameras, target). Every table and key is
//! optional; the defaults below make a complete session. Loading (`Scenario::load`,
//! `Scenario::from_toml_str`) rejects unknown keys and names the offending key path in errors;
//! [`Scenario::validate`] checks the values. The `[stylus]` table is
//! [`ctr_formats::StylusMapping`], and the defaults a session's reader needs too (initial
//! joints, target, controller rates) are `ctr_formats::scenario`'s constants: the session
//! metadata carries this file's text, and `ctr_formats::RecordedScenario` reads those values
//! back from it with the same defaults.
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
use crate::obstacle::Obstacle;
pub use camera::{CameraConfig, CameraView};
use ctr_robot::toml_errors::{locate_error, toml_reason};

// The defaults that a session file's reader needs too (the initial joints, the target, the
// controller rates, the stylus mapping) are defined once, beside the recorded scenario's view.
pub use ctr_formats::scenario::{
    DEFAULT_CONTROLLER_RATE_HZ, DEFAULT_DESIRED_RATE_HZ, DEFAULT_Q_INIT, DEFAULT_SCENARIO_NAME,
    DEFAULT_SEED, DEFAULT_TARGET_MM, StylusMapping,
};

/// A simulated bench session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Name of the session. Default [`DEFAULT_SCENARIO_NAME`].
    pub name: String,
    /// Seed of every random stream (operator tremor, EM noise, camera textures, pixel noise).
    /// Default [`DEFAULT_SEED`].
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
    /// The stylus-to-tip mapping (`home_mm` is the tip at `q_init`).
    pub stylus: StylusMapping,
    /// Phase 2, calibration: the EM-tracked tip visits spread-out points.
    pub calibration: CalibrationConfig,
    /// Phases 3 and 4 (navigation, manipulation) and the operator's hand.
    pub operator: OperatorConfig,
    /// The EM tracker.
    pub em: EmConfig,
    /// The cameras. Default: `cam_yz` (views the y-z plane, looking along -x) and `cam_xz`
    /// (views the x-z plane, looking along -y), both with [`CameraConfig`]'s defaults.
    pub cameras: Vec<CameraConfig>,
    /// `[[obstacles]]`: spheres of the phantom the cameras render (`name`, `center_mm`,
    /// `radius_mm`). Default none.
    pub obstacles: Vec<Obstacle>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: DEFAULT_SCENARIO_NAME.into(),
            seed: DEFAULT_SEED,
            tube_set: "1".into(),
            q_init: DEFAULT_Q_INIT.to_vec(),
            target_mm: DEFAULT_TARGET_MM,
            background_s: 1.0,
            settle_s: 0.5,
            homing_s: 1.0,
            controller: ControllerConfig::default(),
            stylus: StylusMapping::default(),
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
            obstacles: Vec::new(),
        }
    }
}

/// `[controller]`: the control loop. Each step takes the current tip command as its waypoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Control rate (Hz); `1000 / rate_hz` must be a whole number of ms. Default
    /// [`DEFAULT_CONTROLLER_RATE_HZ`] (100).
    pub rate_hz: f64,
    /// Rate at which the desired shape is published (Hz). Default
    /// [`DEFAULT_DESIRED_RATE_HZ`] (5).
    pub desired_rate_hz: f64,
    /// Time constant of the causal two-pole low-pass applied to the tip commands before they
    /// are appended to the desired shape (s); 0 appends the raw commands. It keeps the
    /// operator's tremor out of the desired shape (the paper smooths the user input with a
    /// kernel estimator). Default 0.1.
    pub desired_smoothing_s: f64,
    /// Rate the joint commands are recorded at (Hz): the commanded joint trajectory runs at
    /// the 1 kHz tick, and a lower rate records every n-th of it (a smaller file);
    /// `1000 / rate` must be a whole number of ms. Default 1000.
    pub command_rate_hz: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            rate_hz: DEFAULT_CONTROLLER_RATE_HZ,
            desired_rate_hz: DEFAULT_DESIRED_RATE_HZ,
            desired_smoothing_s: 0.1,
            command_rate_hz: 1000.0,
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
    /// Rate the stylus is published at (Hz; the Touch driver's is 1000); `1000 / rate` must be
    /// a whole number of ms. A lower rate makes a smaller file. Default 1000.
    pub stylus_rate_hz: f64,
    /// Via-points of the navigation in the robot frame (mm), passed in order between the tip at
    /// `q_init` and the target: a curved approach, one minimum-jerk segment between each two
    /// (the hand slows at each point). Default none: one straight minimum-jerk move.
    pub via_mm: Vec<[f64; 3]>,
    /// Pause at each via-point (s). Default 0.
    pub via_pause_s: f64,
    /// How much the segments' mean speeds differ: each is scaled by a seeded factor in
    /// `[1 - v, 1 + v]` (the segments' durations share `navigation_s`). Default 0.
    pub speed_variation: f64,
    /// Course corrections: the hand first arrives at each via-point off by this much (mm, in a
    /// seeded direction across the approach), then corrects onto it. Default 0.
    pub correction_mm: f64,
    /// How long each correction takes (s). Default 0.3.
    pub correction_s: f64,
    /// Normal of the manipulation circle's plane (robot frame): `[0, 0, 1]` draws it in x-y,
    /// `[0, 1, 0]` in x-z (what `cam_xz` sees face on), `[1, 0, 0]` in y-z. The lead-in goes
    /// out along x projected into the plane (along y when x is the normal). Default `[0, 0, 1]`.
    pub circle_normal: [f64; 3],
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
            stylus_rate_hz: 1000.0,
            via_mm: Vec::new(),
            via_pause_s: 0.0,
            speed_variation: 0.0,
            correction_mm: 0.0,
            correction_s: 0.3,
            circle_normal: [0.0, 0.0, 1.0],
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use ctr_formats::RecordedScenario;

    use super::*;

    /// The recorded-scenario view reads what the bench reads, with the same defaults.
    fn assert_view_agrees(text: &str, origin: &str) {
        let scenario = Scenario::from_toml_str(text, origin).unwrap();
        let view = RecordedScenario::from_toml_str(text, origin).unwrap();
        assert_eq!(view.name_or_default(), scenario.name, "{origin}");
        assert_eq!(view.seed, scenario.seed, "{origin}");
        assert_eq!(view.q_init, scenario.q_init, "{origin}");
        assert_eq!(view.target_mm, scenario.target_mm, "{origin}");
        assert_eq!(
            view.controller_rate_hz, scenario.controller.rate_hz,
            "{origin}"
        );
        assert_eq!(
            view.desired_rate_hz, scenario.controller.desired_rate_hz,
            "{origin}"
        );
        assert_eq!(view.stylus, scenario.stylus, "{origin}");
    }

    #[test]
    fn the_recorded_view_agrees_on_every_bundled_scenario() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample_logs/scenarios");
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|entry| entry.unwrap().path())
            .filter(|path| path.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        assert!(files.len() >= 2, "{files:?}");
        for path in files {
            let text = std::fs::read_to_string(&path).unwrap();
            assert_view_agrees(&text, &path.display().to_string());
        }
    }

    #[test]
    fn the_recorded_view_agrees_on_defaults_and_other_values() {
        assert_view_agrees("", "empty");
        assert_view_agrees(
            "name = \"n\"\nseed = 9\nq_init = [40, 30, 20, 0.1, 0.2, 0.3]\n\
             target_mm = [1, 2, 70]\n[controller]\nrate_hz = 50\ndesired_rate_hz = 2\n\
             [stylus]\nscale_xy = 0.5\nscale_z = 2\norigin_mm = [1, -2, 3.5]\n",
            "values",
        );
    }
}
