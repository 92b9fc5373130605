//! The scenario a simulated session was recorded from, as the `session` metadata carries it
//! (`SessionMetadata::scenario`, the bench scenario's TOML text): [`RecordedScenario`], a
//! lenient typed view of the few values the replay and the report read back (name, seed,
//! initial joints, target, controller rates, stylus mapping), and [`StylusMapping`], the
//! stylus-to-tip mapping, which the bench's scenario uses for its `[stylus]` table.
//!
//! The view reads only its own keys and ignores every other key and table, so a scenario
//! written by another version of the bench still reads; a key it reads must have the right
//! type and a usable value. A missing key takes the bench's default (the constants below,
//! which the bench's `Scenario` uses too).
//!
//! ```
//! use ctr_formats::scenario::{DEFAULT_Q_INIT, RecordedScenario};
//!
//! let text = "name = \"target1\"\n[controller]\nrate_hz = 50\n[stylus]\norigin_mm = [1, 2, 3]\n\
//!             [[cameras]]\nfps = 10\n";
//! let s = RecordedScenario::from_toml_str(text, "session metadata")?;
//! assert_eq!(s.name.as_deref(), Some("target1"));
//! assert_eq!(s.q_init, DEFAULT_Q_INIT);
//! assert_eq!(s.controller_rate_hz, 50.0);
//! assert_eq!(s.stylus.origin_mm, [1.0, 2.0, 3.0]);
//! assert_eq!(s.stylus.scale_xy, 0.2);
//!
//! let err = RecordedScenario::from_toml_str("[controller]\nrate_hz = \"fast\"", "s.toml");
//! assert_eq!(
//!     err.unwrap_err().to_string(),
//!     "scenario s.toml: controller.rate_hz: \"fast\" is not a number"
//! );
//! # Ok::<(), ctr_formats::FormatsError>(())
//! ```

use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::error::{FormatsError, Result};

/// The name of a scenario that does not give one.
pub const DEFAULT_SCENARIO_NAME: &str = "scenario";
/// The seed of a scenario that does not give one.
pub const DEFAULT_SEED: u64 = 1;
/// The default initial joint values `[l1, l2, l3, a1, a2, a3]` (mm, rad): the paper's
/// Section V.
pub const DEFAULT_Q_INIT: [f64; 6] = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0];
/// The default target (robot frame, mm): reachable by tube set 1 from [`DEFAULT_Q_INIT`]
/// (the target of `sample_logs/scenarios/target1.toml`).
pub const DEFAULT_TARGET_MM: [f64; 3] = [7.0, -9.0, 62.0];
/// The default control rate, `[controller] rate_hz` (Hz).
pub const DEFAULT_CONTROLLER_RATE_HZ: f64 = 100.0;
/// The default rate at which the desired shape is published, `[controller] desired_rate_hz`
/// (Hz).
pub const DEFAULT_DESIRED_RATE_HZ: f64 = 5.0;

/// `[stylus]`: tip command (robot frame, mm) `= home_mm + S (stylus_mm - origin_mm)` with
/// `S = diag(scale_xy, scale_xy, scale_z)`, where `home_mm` is the tip at the initial joints;
/// the stylus frame's axes are parallel to the robot frame's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StylusMapping {
    /// Scale from stylus to tip motion in x and y. Default 0.2 (1:5, as in the paper).
    pub scale_xy: f64,
    /// Scale in z. Default 1 (1:1).
    pub scale_z: f64,
    /// The stylus position (stylus frame, mm) that maps to the tip at the initial joints; the
    /// stylus rests there. Default `[0, 0, 0]`.
    pub origin_mm: [f64; 3],
}

impl Default for StylusMapping {
    fn default() -> Self {
        Self {
            scale_xy: 0.2,
            scale_z: 1.0,
            origin_mm: [0.0; 3],
        }
    }
}

impl StylusMapping {
    /// The tip command (robot frame, mm) of the stylus at `stylus_mm` (stylus frame, mm),
    /// `home_mm` being the tip where the stylus is at `origin_mm`.
    #[inline]
    pub fn tip_mm(&self, home_mm: [f64; 3], stylus_mm: [f64; 3]) -> [f64; 3] {
        let d = sub(stylus_mm, self.origin_mm);
        [
            home_mm[0] + d[0] * self.scale_xy,
            home_mm[1] + d[1] * self.scale_xy,
            home_mm[2] + d[2] * self.scale_z,
        ]
    }

    /// The inverse of [`StylusMapping::tip_mm`]: the stylus position (stylus frame, mm) that
    /// commands the tip to `tip_mm`.
    #[inline]
    pub fn stylus_mm(&self, home_mm: [f64; 3], tip_mm: [f64; 3]) -> [f64; 3] {
        let d = sub(tip_mm, home_mm);
        [
            self.origin_mm[0] + d[0] / self.scale_xy,
            self.origin_mm[1] + d[1] / self.scale_xy,
            self.origin_mm[2] + d[2] / self.scale_z,
        ]
    }
}

#[inline]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The values of a recorded scenario that are read back from a session file.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedScenario {
    /// The top-level `name`, as written (`None` when the text has none or it is empty; the
    /// bench calls such a scenario [`DEFAULT_SCENARIO_NAME`], see
    /// [`RecordedScenario::name_or_default`]).
    pub name: Option<String>,
    /// `seed`: the seed of every random stream of the bench. Default [`DEFAULT_SEED`].
    pub seed: u64,
    /// `q_init`: the initial joint values `[l1..ln, a1..an]` (mm, rad), `2n` finite values,
    /// not checked against any joint limits. Default [`DEFAULT_Q_INIT`].
    pub q_init: Vec<f64>,
    /// `target_mm`: the navigation target (robot frame, mm). Default [`DEFAULT_TARGET_MM`].
    pub target_mm: [f64; 3],
    /// `[controller] rate_hz`: the control rate (Hz, > 0). Default
    /// [`DEFAULT_CONTROLLER_RATE_HZ`].
    pub controller_rate_hz: f64,
    /// `[controller] desired_rate_hz`: the rate at which the desired shape was published
    /// (Hz, > 0). Default [`DEFAULT_DESIRED_RATE_HZ`].
    pub desired_rate_hz: f64,
    /// `[stylus]`: the stylus-to-tip mapping (scales > 0, origin finite). Default
    /// [`StylusMapping::default`]. (The `session` record's `stylus_scale_xy` and
    /// `stylus_scale_z` hold the same scales.)
    pub stylus: StylusMapping,
}

impl Default for RecordedScenario {
    /// The view of an empty scenario: every default.
    fn default() -> Self {
        Self {
            name: None,
            seed: DEFAULT_SEED,
            q_init: DEFAULT_Q_INIT.to_vec(),
            target_mm: DEFAULT_TARGET_MM,
            controller_rate_hz: DEFAULT_CONTROLLER_RATE_HZ,
            desired_rate_hz: DEFAULT_DESIRED_RATE_HZ,
            stylus: StylusMapping::default(),
        }
    }
}

impl RecordedScenario {
    /// Reads the view from a scenario's TOML text; `origin` (a file or `"session metadata"`)
    /// names it in errors. Keys the view does not read are ignored.
    ///
    /// # Errors
    ///
    /// [`FormatsError::BadScenario`] for a TOML syntax error (field `file`), or a key the view
    /// reads that has the wrong type or an unusable value (field = its key path, e.g.
    /// `controller.rate_hz`, `q_init[2]` with a 1-based index).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let root: Table = text
            .parse()
            .map_err(|err: toml::de::Error| bad(origin, "file", err.to_string().trim_end()))?;
        let keys = Keys { origin };
        let mut view = Self::default();
        if let Some(value) = root.get("name") {
            let name = keys.string(value, "name")?;
            view.name = (!name.is_empty()).then(|| name.to_owned());
        }
        if let Some(value) = root.get("seed") {
            view.seed = keys.seed(value, "seed")?;
        }
        if let Some(value) = root.get("q_init") {
            view.q_init = keys.joints(value, "q_init")?;
        }
        if let Some(value) = root.get("target_mm") {
            view.target_mm = keys.point(value, "target_mm")?;
        }
        if let Some(controller) = keys.table(&root, "controller")? {
            if let Some(value) = controller.get("rate_hz") {
                view.controller_rate_hz = keys.rate(value, "controller.rate_hz")?;
            }
            if let Some(value) = controller.get("desired_rate_hz") {
                view.desired_rate_hz = keys.rate(value, "controller.desired_rate_hz")?;
            }
        }
        if let Some(stylus) = keys.table(&root, "stylus")? {
            if let Some(value) = stylus.get("scale_xy") {
                view.stylus.scale_xy = keys.scale(value, "stylus.scale_xy")?;
            }
            if let Some(value) = stylus.get("scale_z") {
                view.stylus.scale_z = keys.scale(value, "stylus.scale_z")?;
            }
            if let Some(value) = stylus.get("origin_mm") {
                view.stylus.origin_mm = keys.point(value, "stylus.origin_mm")?;
            }
        }
        Ok(view)
    }

    /// The scenario's name, or [`DEFAULT_SCENARIO_NAME`] when it gives none.
    pub fn name_or_default(&self) -> &str {
        self.name.as_deref().unwrap_or(DEFAULT_SCENARIO_NAME)
    }
}

/// Reads typed values of the keys of one scenario text, naming the key in errors.
struct Keys<'a> {
    origin: &'a str,
}

impl Keys<'_> {
    fn bad(&self, field: &str, reason: impl Into<String>) -> FormatsError {
        bad(self.origin, field, reason)
    }

    fn table<'t>(&self, root: &'t Table, key: &str) -> Result<Option<&'t Table>> {
        match root.get(key) {
            None => Ok(None),
            Some(Value::Table(table)) => Ok(Some(table)),
            Some(other) => Err(self.bad(key, format!("{} is not a table", describe(other)))),
        }
    }

    fn string<'v>(&self, value: &'v Value, field: &str) -> Result<&'v str> {
        value
            .as_str()
            .ok_or_else(|| self.bad(field, format!("{} is not a string", describe(value))))
    }

    fn seed(&self, value: &Value, field: &str) -> Result<u64> {
        value
            .as_integer()
            .and_then(|i| u64::try_from(i).ok())
            .ok_or_else(|| {
                self.bad(
                    field,
                    format!("{} is not a whole number >= 0", describe(value)),
                )
            })
    }

    /// A finite number (a TOML integer or float).
    fn number(&self, value: &Value, field: &str) -> Result<f64> {
        let number = match value {
            Value::Float(f) => *f,
            Value::Integer(i) => *i as f64,
            other => return Err(self.bad(field, format!("{} is not a number", describe(other)))),
        };
        if number.is_finite() {
            Ok(number)
        } else {
            Err(self.bad(field, format!("{number} must be a finite number")))
        }
    }

    fn numbers(&self, value: &Value, field: &str) -> Result<Vec<f64>> {
        let array = value.as_array().ok_or_else(|| {
            self.bad(
                field,
                format!("{} is not an array of numbers", describe(value)),
            )
        })?;
        array
            .iter()
            .enumerate()
            .map(|(k, item)| self.number(item, &format!("{field}[{}]", k + 1)))
            .collect()
    }

    fn point(&self, value: &Value, field: &str) -> Result<[f64; 3]> {
        let numbers = self.numbers(value, field)?;
        <[f64; 3]>::try_from(numbers.as_slice()).map_err(|_| {
            self.bad(
                field,
                format!("{} values given: expected [x, y, z] (mm)", numbers.len()),
            )
        })
    }

    fn joints(&self, value: &Value, field: &str) -> Result<Vec<f64>> {
        let q = self.numbers(value, field)?;
        let n = q.len();
        if n >= 2 && n % 2 == 0 {
            Ok(q)
        } else {
            Err(self.bad(
                field,
                format!("{n} values given: expected [l1..ln, a1..an] (mm, rad), 2n values"),
            ))
        }
    }

    fn positive(&self, value: &Value, field: &str) -> Result<f64> {
        let number = self.number(value, field)?;
        if number > 0.0 {
            Ok(number)
        } else {
            Err(self.bad(field, format!("{number} must be > 0")))
        }
    }

    fn rate(&self, value: &Value, field: &str) -> Result<f64> {
        self.positive(value, field)
    }

    fn scale(&self, value: &Value, field: &str) -> Result<f64> {
        self.positive(value, field)
    }
}

/// A value as written, for errors (a scalar in TOML syntax, else its type).
fn describe(value: &Value) -> String {
    match value {
        Value::String(s) => format!("{s:?}"),
        Value::Integer(i) => i.to_string(),
        Value::Float(f) => f.to_string(),
        Value::Boolean(b) => b.to_string(),
        other => format!(
            "a{} {}",
            if other.is_array() { "n" } else { "" },
            other.type_str()
        ),
    }
}

fn bad(origin: &str, field: &str, reason: impl Into<String>) -> FormatsError {
    FormatsError::BadScenario {
        origin: origin.to_owned(),
        field: field.to_owned(),
        reason: reason.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(text: &str) -> Result<RecordedScenario> {
        RecordedScenario::from_toml_str(text, "t.toml")
    }

    #[test]
    fn an_empty_scenario_has_every_default() {
        let v = view("").unwrap();
        assert_eq!(v, RecordedScenario::default());
        assert_eq!(v.name_or_default(), DEFAULT_SCENARIO_NAME);
        assert_eq!(view("name = \"\"").unwrap().name, None);
    }

    #[test]
    fn unknown_keys_and_tables_are_ignored() {
        let v = view(
            "name = \"x\"\nfuture_key = [1, \"a\"]\nseed = 7\n[controller]\nnew = true\n\
             desired_rate_hz = 2.5\n[stylus]\nscale_z = 0.5\nextra = 1\n[camera_rig]\nk = 1\n",
        )
        .unwrap();
        assert_eq!(v.name.as_deref(), Some("x"));
        assert_eq!(v.seed, 7);
        assert_eq!(v.desired_rate_hz, 2.5);
        assert_eq!(v.controller_rate_hz, DEFAULT_CONTROLLER_RATE_HZ);
        assert_eq!(v.stylus.scale_z, 0.5);
        assert_eq!(v.stylus.scale_xy, 0.2);
    }

    #[test]
    fn bad_values_of_read_keys_name_the_key() {
        let err = |text: &str| view(text).unwrap_err().to_string();
        assert_eq!(
            err("seed = -1"),
            "scenario t.toml: seed: -1 is not a whole number >= 0"
        );
        assert_eq!(
            err("q_init = [1, 2, 3]"),
            "scenario t.toml: q_init: 3 values given: expected [l1..ln, a1..an] (mm, rad), 2n \
             values"
        );
        assert_eq!(
            err("q_init = [1, nan]"),
            "scenario t.toml: q_init[2]: NaN must be a finite number"
        );
        assert_eq!(
            err("[stylus]\norigin_mm = [0, 0]"),
            "scenario t.toml: stylus.origin_mm: 2 values given: expected [x, y, z] (mm)"
        );
        assert_eq!(
            err("[controller]\nrate_hz = 0"),
            "scenario t.toml: controller.rate_hz: 0 must be > 0"
        );
        assert_eq!(
            err("stylus = 3"),
            "scenario t.toml: stylus: 3 is not a table"
        );
        assert!(err("name = ").starts_with("scenario t.toml: file: "));
    }

    #[test]
    fn the_mapping_and_its_inverse_agree() {
        let m = StylusMapping {
            scale_xy: 0.25,
            scale_z: 0.5,
            origin_mm: [1.0, -2.0, 3.0],
        };
        let home = [7.0, -9.0, 62.0];
        assert_eq!(m.tip_mm(home, m.origin_mm), home);
        let tip = m.tip_mm(home, [5.0, 2.0, 7.0]);
        assert_eq!(tip, [8.0, -8.0, 64.0]);
        assert_eq!(m.stylus_mm(home, tip), [5.0, 2.0, 7.0]);
    }
}
