//! Tube sets: the geometry and material of the tubes of a concentric tube robot.
//!
//! This module owns the [`Tube`] and [`TubeSet`] types, the two built-in tube sets of
//! Xu et al. (RA-L 2024, Table I; bundled as `tube_sets/set1.toml` and `tube_sets/set2.toml`),
//! reading and writing the TOML tube-set format (documented in `tube_sets/README.md`) and
//! validating tube sets.
//!
//! Conventions: tube 1 is the innermost tube and tubes are listed innermost first. Tube `i`
//! has a straight part of length `L_s,i` followed by a curved part of length `L_c,i` with
//! constant curvature `kappa_i` (1/mm). Moduli are stored in GPa (as in the files); the
//! stiffnesses are computed in model units, N/mm^2 = MPa for moduli and N*mm^2 for
//! stiffnesses.

use std::f64::consts::PI;

use serde::Deserialize;
use toml::de::DeTable;

use crate::error::{Result, RobotError};
use crate::toml_errors::{locate_error, toml_reason};

/// The largest number of tubes the model supports (tube sets have 1..=`MAX_TUBES` tubes).
pub const MAX_TUBES: usize = 6;

/// The Poisson ratio used to derive the shear modulus, `G = E / (2 (1 + nu))`, when a tube
/// gives neither `shear_modulus_gpa` nor `poisson_ratio`.
pub const DEFAULT_POISSON_RATIO: f64 = 0.3;

/// Names of the built-in tube sets, accepted by [`TubeSet::builtin`] and [`TubeSet::load`].
pub const BUILTIN_TUBE_SETS: &[&str] = &["1", "2"];

/// MPa (N/mm^2) per GPa.
const MPA_PER_GPA: f64 = 1000.0;

const SET1_TOML: &str = include_str!("../tube_sets/set1.toml");
const SET2_TOML: &str = include_str!("../tube_sets/set2.toml");

/// One tube: a straight part followed by a curved part of constant curvature.
#[derive(Debug, Clone, PartialEq)]
pub struct Tube {
    /// Curvature `kappa` of the curved part, in 1/mm (>= 0).
    pub kappa_per_mm: f64,
    /// Length `L_s` of the straight (proximal) part, in mm.
    pub straight_length_mm: f64,
    /// Length `L_c` of the curved (distal) part, in mm.
    pub curved_length_mm: f64,
    /// Inner diameter, in mm.
    pub inner_diameter_mm: f64,
    /// Outer diameter, in mm.
    pub outer_diameter_mm: f64,
    /// Young's modulus `E`, in GPa.
    pub youngs_modulus_gpa: f64,
    /// Shear modulus `G`, in GPa (always resolved: given in the file or derived from `E` and
    /// the Poisson ratio).
    pub shear_modulus_gpa: f64,
}

impl Tube {
    /// Total length `L = L_s + L_c`, in mm.
    pub fn length_mm(&self) -> f64 {
        self.straight_length_mm + self.curved_length_mm
    }

    /// Second moment of area `I = pi (OD^4 - ID^4) / 64`, in mm^4.
    pub fn second_moment_mm4(&self) -> f64 {
        PI * (self.outer_diameter_mm.powi(4) - self.inner_diameter_mm.powi(4)) / 64.0
    }

    /// Bending stiffness `k_b = E I`, in N*mm^2 (with `E` in MPa).
    pub fn bending_stiffness_n_mm2(&self) -> f64 {
        self.youngs_modulus_gpa * MPA_PER_GPA * self.second_moment_mm4()
    }

    /// Torsional stiffness `k_t = G J` with `J = 2 I`, in N*mm^2 (with `G` in MPa).
    pub fn torsional_stiffness_n_mm2(&self) -> f64 {
        self.shear_modulus_gpa * MPA_PER_GPA * 2.0 * self.second_moment_mm4()
    }
}

/// A named set of tubes, innermost first.
#[derive(Debug, Clone, PartialEq)]
pub struct TubeSet {
    /// Human-readable name of the tube set.
    pub name: String,
    /// The tubes, innermost (tube 1) first.
    pub tubes: Vec<Tube>,
}

/// A tube-set file as written, before validation.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTubeSet {
    name: String,
    #[serde(default)]
    tube: Vec<RawTube>,
}

/// One `[[tube]]` table as written, before validation.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTube {
    kappa_per_mm: f64,
    straight_length_mm: f64,
    curved_length_mm: f64,
    inner_diameter_mm: f64,
    outer_diameter_mm: f64,
    youngs_modulus_gpa: f64,
    #[serde(default)]
    shear_modulus_gpa: Option<f64>,
    #[serde(default)]
    poisson_ratio: Option<f64>,
}

impl TubeSet {
    /// A built-in tube set by name (`"1"` or `"2"`, see [`BUILTIN_TUBE_SETS`]), or `None`.
    pub fn builtin(name: &str) -> Option<TubeSet> {
        let text = builtin_text(name)?;
        TubeSet::from_toml_str(text, name).ok()
    }

    /// Loads a tube set: `spec` is a built-in name (see [`BUILTIN_TUBE_SETS`]; built-in names
    /// take precedence), else the path of a TOML tube-set file.
    ///
    /// # Errors
    ///
    /// [`RobotError::Io`] (naming the path) if the file cannot be read,
    /// [`RobotError::BadTubeSet`] if it is not a valid tube set.
    pub fn load(spec: &str) -> Result<TubeSet> {
        if let Some(text) = builtin_text(spec) {
            return TubeSet::from_toml_str(text, spec);
        }
        let text = std::fs::read_to_string(spec).map_err(|source| RobotError::Io {
            path: spec.into(),
            source,
        })?;
        TubeSet::from_toml_str(&text, spec)
    }

    /// Parses and validates a tube set from TOML text; `origin` (a path or name) is used in
    /// errors.
    ///
    /// # Errors
    ///
    /// [`RobotError::BadTubeSet`] for a TOML syntax error (field `file`), an unknown, missing
    /// or mistyped key (field = the key path, e.g. `tube[2].kappa_per_mm`), or a value that
    /// fails validation (see [`TubeSet::validate`]).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<TubeSet> {
        let document =
            DeTable::parse(text).map_err(|err| bad(origin, "file", toml_reason(&err)))?;
        let raw: RawTubeSet = toml::from_str(text).map_err(|err| {
            let field = locate_error(document.get_ref(), &err).unwrap_or_else(|| "file".into());
            bad(origin, &field, toml_reason(&err))
        })?;

        check_tube_count(raw.tube.len(), origin)?;
        let mut tubes = Vec::with_capacity(raw.tube.len());
        for (index, tube) in raw.tube.iter().enumerate() {
            tubes.push(resolve_tube(tube, index, origin)?);
        }
        let set = TubeSet {
            name: raw.name,
            tubes,
        };
        set.validate(origin)?;
        Ok(set)
    }

    /// Writes the tube set as TOML in the format read by [`TubeSet::from_toml_str`] (the
    /// shear modulus is always written, so the result reads back to an equal tube set).
    pub fn to_toml(&self) -> String {
        let mut out = format!("name = {}\n", toml_string(&self.name));
        out.push_str("\n# innermost tube first\n");
        for (index, tube) in self.tubes.iter().enumerate() {
            out.push_str(&format!(
                "\n# tube {}\n\
                 [[tube]]\n\
                 kappa_per_mm = {}\n\
                 straight_length_mm = {}\n\
                 curved_length_mm = {}\n\
                 inner_diameter_mm = {}\n\
                 outer_diameter_mm = {}\n\
                 youngs_modulus_gpa = {}\n\
                 shear_modulus_gpa = {}\n",
                index + 1,
                toml_float(tube.kappa_per_mm),
                toml_float(tube.straight_length_mm),
                toml_float(tube.curved_length_mm),
                toml_float(tube.inner_diameter_mm),
                toml_float(tube.outer_diameter_mm),
                toml_float(tube.youngs_modulus_gpa),
                toml_float(tube.shear_modulus_gpa),
            ));
        }
        out
    }

    /// Checks the tube set: 1..=[`MAX_TUBES`] tubes; every number finite; `kappa >= 0`;
    /// straight and curved lengths `>= 0` with a positive sum; `0 <= ID < OD`; `E > 0`;
    /// `G > 0`; and the tubes nest (OD of tube i < ID of tube i+1). `origin` is used in errors.
    ///
    /// # Errors
    ///
    /// [`RobotError::BadTubeSet`] for the first rule that fails, naming the field
    /// (`tube`, or e.g. `tube[2].outer_diameter_mm` with 1-based tube index).
    pub fn validate(&self, origin: &str) -> Result<()> {
        check_tube_count(self.tubes.len(), origin)?;
        for (index, tube) in self.tubes.iter().enumerate() {
            validate_tube(tube, index, origin)?;
        }
        for (index, pair) in self.tubes.windows(2).enumerate() {
            let (inner, outer) = (&pair[0], &pair[1]);
            if inner.outer_diameter_mm >= outer.inner_diameter_mm {
                return Err(bad(
                    origin,
                    &field_name(index + 1, "inner_diameter_mm"),
                    format!(
                        "inner_diameter_mm = {} mm must exceed the outer diameter of tube {} \
                         ({} mm): the tubes must nest, innermost first",
                        outer.inner_diameter_mm,
                        index + 1,
                        inner.outer_diameter_mm
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Number of tubes.
    pub fn len(&self) -> usize {
        self.tubes.len()
    }

    /// Whether the set has no tubes (never true for a validated set).
    pub fn is_empty(&self) -> bool {
        self.tubes.is_empty()
    }
}

/// The bundled TOML text of a built-in tube set.
fn builtin_text(name: &str) -> Option<&'static str> {
    match name {
        "1" => Some(SET1_TOML),
        "2" => Some(SET2_TOML),
        _ => None,
    }
}

/// A `BadTubeSet` error.
fn bad(origin: &str, field: &str, reason: String) -> RobotError {
    RobotError::BadTubeSet {
        origin: origin.to_owned(),
        field: field.to_owned(),
        reason,
    }
}

/// `tube[i].field` with the 1-based index of the tube at 0-based `index`.
fn field_name(index: usize, field: &str) -> String {
    format!("tube[{}].{field}", index + 1)
}

fn check_tube_count(count: usize, origin: &str) -> Result<()> {
    if count == 0 || count > MAX_TUBES {
        return Err(bad(
            origin,
            "tube",
            format!(
                "{count} tubes given: the model supports 1..={MAX_TUBES} tubes \
                 (one [[tube]] table each)"
            ),
        ));
    }
    Ok(())
}

/// Checks the optional moduli of a raw tube and resolves its shear modulus.
fn resolve_tube(raw: &RawTube, index: usize, origin: &str) -> Result<Tube> {
    let shear_modulus_gpa = match (raw.shear_modulus_gpa, raw.poisson_ratio) {
        (Some(g), Some(nu)) => {
            return Err(bad(
                origin,
                &field_name(index, "poisson_ratio"),
                format!(
                    "both shear_modulus_gpa = {g} and poisson_ratio = {nu} given: give at most \
                     one of them"
                ),
            ));
        }
        (Some(g), None) => g,
        (None, nu) => {
            let nu = nu.unwrap_or(DEFAULT_POISSON_RATIO);
            if !(nu.is_finite() && nu > 0.0 && nu < 0.5) {
                return Err(bad(
                    origin,
                    &field_name(index, "poisson_ratio"),
                    format!("poisson_ratio = {nu} must satisfy 0 < poisson_ratio < 0.5"),
                ));
            }
            raw.youngs_modulus_gpa / (2.0 * (1.0 + nu))
        }
    };
    Ok(Tube {
        kappa_per_mm: raw.kappa_per_mm,
        straight_length_mm: raw.straight_length_mm,
        curved_length_mm: raw.curved_length_mm,
        inner_diameter_mm: raw.inner_diameter_mm,
        outer_diameter_mm: raw.outer_diameter_mm,
        youngs_modulus_gpa: raw.youngs_modulus_gpa,
        shear_modulus_gpa,
    })
}

/// Checks one tube on its own (nesting is checked by [`TubeSet::validate`]).
fn validate_tube(tube: &Tube, index: usize, origin: &str) -> Result<()> {
    let fail = |field: &str, reason: String| Err(bad(origin, &field_name(index, field), reason));
    let fields = [
        ("kappa_per_mm", tube.kappa_per_mm),
        ("straight_length_mm", tube.straight_length_mm),
        ("curved_length_mm", tube.curved_length_mm),
        ("inner_diameter_mm", tube.inner_diameter_mm),
        ("outer_diameter_mm", tube.outer_diameter_mm),
        ("youngs_modulus_gpa", tube.youngs_modulus_gpa),
        ("shear_modulus_gpa", tube.shear_modulus_gpa),
    ];
    for (field, value) in fields {
        if !value.is_finite() {
            return fail(field, format!("{field} = {value} must be a finite number"));
        }
    }
    if tube.kappa_per_mm < 0.0 {
        return fail(
            "kappa_per_mm",
            format!("kappa_per_mm = {} must be >= 0", tube.kappa_per_mm),
        );
    }
    if tube.straight_length_mm < 0.0 {
        return fail(
            "straight_length_mm",
            format!(
                "straight_length_mm = {} must be >= 0",
                tube.straight_length_mm
            ),
        );
    }
    if tube.curved_length_mm < 0.0 {
        return fail(
            "curved_length_mm",
            format!("curved_length_mm = {} must be >= 0", tube.curved_length_mm),
        );
    }
    if tube.length_mm() <= 0.0 {
        return fail(
            "curved_length_mm",
            format!(
                "straight_length_mm + curved_length_mm = {} + {} must be > 0",
                tube.straight_length_mm, tube.curved_length_mm
            ),
        );
    }
    if tube.inner_diameter_mm < 0.0 {
        return fail(
            "inner_diameter_mm",
            format!(
                "inner_diameter_mm = {} must be >= 0",
                tube.inner_diameter_mm
            ),
        );
    }
    if tube.inner_diameter_mm >= tube.outer_diameter_mm {
        return fail(
            "outer_diameter_mm",
            format!(
                "outer_diameter_mm = {} must exceed inner_diameter_mm = {}",
                tube.outer_diameter_mm, tube.inner_diameter_mm
            ),
        );
    }
    if tube.youngs_modulus_gpa <= 0.0 {
        return fail(
            "youngs_modulus_gpa",
            format!(
                "youngs_modulus_gpa = {} must be > 0",
                tube.youngs_modulus_gpa
            ),
        );
    }
    if tube.shear_modulus_gpa <= 0.0 {
        return fail(
            "shear_modulus_gpa",
            format!("shear_modulus_gpa = {} must be > 0", tube.shear_modulus_gpa),
        );
    }
    Ok(())
}

/// A TOML float literal that reads back to exactly `value`.
fn toml_float(value: f64) -> String {
    if value.is_nan() {
        "nan".into()
    } else if value.is_infinite() {
        if value > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        // Debug prints the shortest representation that round-trips, always with a `.` or an
        // exponent (e.g. `162.0`, `0.0061`, `1e-7`), so TOML reads it as a float.
        format!("{value:?}")
    }
}

/// A TOML basic string literal for `text`.
fn toml_string(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 2);
    out.push('"');
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '\u{8}' => out.push_str("\\b"),
            '\u{c}' => out.push_str("\\f"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", u32::from(c))),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A valid one-tube file body, for tests to extend.
    const ONE_TUBE: &str = "name = \"t\"\n\
        [[tube]]\n\
        kappa_per_mm = 0.01\n\
        straight_length_mm = 100.0\n\
        curved_length_mm = 20.0\n\
        inner_diameter_mm = 0.5\n\
        outer_diameter_mm = 0.8\n\
        youngs_modulus_gpa = 80\n";

    fn tube_toml(kappa: f64, ls: f64, lc: f64, id: f64, od: f64, extra: &str) -> String {
        format!(
            "[[tube]]\nkappa_per_mm = {kappa:?}\nstraight_length_mm = {ls:?}\n\
             curved_length_mm = {lc:?}\ninner_diameter_mm = {id:?}\n\
             outer_diameter_mm = {od:?}\nyoungs_modulus_gpa = 80.0\n{extra}"
        )
    }

    /// Parses `text` and returns the field and reason of the expected `BadTubeSet` error.
    fn bad_field(text: &str) -> (String, String) {
        match TubeSet::from_toml_str(text, "test.toml") {
            Err(RobotError::BadTubeSet {
                origin,
                field,
                reason,
            }) => {
                assert_eq!(origin, "test.toml");
                (field, reason)
            }
            other => panic!("expected BadTubeSet, got {other:?}"),
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
    }

    /// Check a built-in set against Table I: `(kappa, L_s, L_c, ID, OD)` per tube, E = 80 GPa.
    fn assert_table_i(name: &str, expected: [(f64, f64, f64, f64, f64); 3]) {
        let set = TubeSet::builtin(name).expect("built-in set");
        assert_eq!(
            set.name,
            format!("Tube set {name} (Xu et al., RA-L 2024, Table I)")
        );
        assert_eq!(set.len(), 3);
        assert!(!set.is_empty());
        for (tube, (kappa, ls, lc, id, od)) in set.tubes.iter().zip(expected) {
            assert_eq!(tube.kappa_per_mm, kappa);
            assert_eq!(tube.straight_length_mm, ls);
            assert_eq!(tube.curved_length_mm, lc);
            assert_eq!(tube.inner_diameter_mm, id);
            assert_eq!(tube.outer_diameter_mm, od);
            assert_eq!(tube.youngs_modulus_gpa, 80.0);
            assert!(close(tube.shear_modulus_gpa, 80.0 / 2.6));
            assert_eq!(tube.length_mm(), ls + lc);
        }
    }

    #[test]
    fn builtin_sets_have_table_i_values() {
        assert_table_i(
            "1",
            [
                (0.0061, 162.0, 15.0, 0.650, 0.880),
                (0.0131, 71.0, 50.0, 1.076, 1.296),
                (0.0021, 15.0, 50.0, 1.470, 2.180),
            ],
        );
        assert_table_i(
            "2",
            [
                (0.0030, 120.0, 25.0, 0.50, 1.00),
                (0.0090, 65.0, 50.0, 1.20, 1.60),
                (0.0160, 15.0, 50.0, 1.80, 2.50),
            ],
        );
    }

    #[test]
    fn every_builtin_name_loads() {
        for name in BUILTIN_TUBE_SETS {
            assert!(TubeSet::builtin(name).is_some(), "{name}");
            assert!(TubeSet::load(name).is_ok(), "{name}");
        }
        assert!(TubeSet::builtin("3").is_none());
        assert!(TubeSet::builtin("").is_none());
    }

    #[test]
    fn stiffness_of_set1_tube1_matches_formula() {
        let set = TubeSet::builtin("1").expect("built-in 1");
        let tube = &set.tubes[0];
        let i = PI * (0.880f64.powi(4) - 0.650f64.powi(4)) / 64.0;
        assert!(close(tube.second_moment_mm4(), i));
        let e_mpa = 80.0 * 1000.0;
        let g_mpa = e_mpa / (2.0 * 1.3);
        assert!(close(tube.bending_stiffness_n_mm2(), e_mpa * i));
        assert!(close(tube.torsional_stiffness_n_mm2(), g_mpa * 2.0 * i));
        // About 1654 N*mm^2 in bending and 1272 N*mm^2 in torsion.
        assert!((tube.bending_stiffness_n_mm2() - 1654.0).abs() < 0.5);
        assert!((tube.torsional_stiffness_n_mm2() - 1272.3).abs() < 0.5);
    }

    #[test]
    fn to_toml_round_trips() {
        for name in BUILTIN_TUBE_SETS {
            let set = TubeSet::builtin(name).expect("built-in");
            let text = set.to_toml();
            let back = TubeSet::from_toml_str(&text, "round trip").expect("reads back");
            assert_eq!(back, set, "{text}");
        }
        let odd = TubeSet {
            name: "quote \" backslash \\ tab \t newline \n bell \u{7} é".into(),
            tubes: vec![Tube {
                kappa_per_mm: 0.0,
                straight_length_mm: 0.0,
                curved_length_mm: 1e-7,
                inner_diameter_mm: 0.0,
                outer_diameter_mm: 0.1 + 0.2,
                youngs_modulus_gpa: 1e16,
                shear_modulus_gpa: 1.0 / 3.0,
            }],
        };
        let text = odd.to_toml();
        let back = TubeSet::from_toml_str(&text, "round trip").expect("reads back");
        assert_eq!(back, odd, "{text}");
    }

    #[test]
    fn moduli_options() {
        let (g, nu) = ("shear_modulus_gpa = 30\n", "poisson_ratio = 0.25\n");
        let set = TubeSet::from_toml_str(&format!("{ONE_TUBE}{g}"), "g").expect("G given");
        assert_eq!(set.tubes[0].shear_modulus_gpa, 30.0);
        let set = TubeSet::from_toml_str(&format!("{ONE_TUBE}{nu}"), "nu").expect("nu given");
        assert!(close(set.tubes[0].shear_modulus_gpa, 80.0 / 2.5));
        let (field, reason) = bad_field(&format!("{ONE_TUBE}{g}{nu}"));
        assert_eq!(field, "tube[1].poisson_ratio");
        assert!(
            reason.contains("not") || reason.contains("at most"),
            "{reason}"
        );
    }

    #[test]
    fn bad_poisson_ratio() {
        for nu in ["0.5", "0.0", "-0.1", "nan"] {
            let (field, reason) = bad_field(&format!("{ONE_TUBE}poisson_ratio = {nu}\n"));
            assert_eq!(field, "tube[1].poisson_ratio", "{nu}");
            assert!(reason.contains("0 < poisson_ratio < 0.5"), "{reason}");
        }
    }

    #[test]
    fn bad_shear_modulus() {
        let (field, _) = bad_field(&format!("{ONE_TUBE}shear_modulus_gpa = 0\n"));
        assert_eq!(field, "tube[1].shear_modulus_gpa");
    }

    #[test]
    fn inner_diameter_not_below_outer() {
        let text = format!(
            "name = \"x\"\n{}{}",
            tube_toml(0.01, 100.0, 20.0, 0.5, 0.8, ""),
            tube_toml(0.01, 50.0, 20.0, 1.2, 1.2, "")
        );
        let (field, reason) = bad_field(&text);
        assert_eq!(field, "tube[2].outer_diameter_mm");
        assert!(reason.contains("1.2"), "{reason}");
    }

    #[test]
    fn tubes_must_nest() {
        let text = format!(
            "name = \"x\"\n{}{}{}",
            tube_toml(0.01, 100.0, 20.0, 0.5, 0.8, ""),
            tube_toml(0.01, 60.0, 20.0, 1.0, 1.3, ""),
            tube_toml(0.01, 20.0, 20.0, 1.3, 1.6, "")
        );
        let (field, reason) = bad_field(&text);
        assert_eq!(field, "tube[3].inner_diameter_mm");
        assert!(reason.contains("nest"), "{reason}");
    }

    #[test]
    fn lengths_must_be_non_negative_and_positive_in_sum() {
        let text = format!(
            "name = \"x\"\n{}",
            tube_toml(0.01, -1.0, 20.0, 0.5, 0.8, "")
        );
        assert_eq!(bad_field(&text).0, "tube[1].straight_length_mm");
        let text = format!(
            "name = \"x\"\n{}",
            tube_toml(0.01, 10.0, -2.0, 0.5, 0.8, "")
        );
        assert_eq!(bad_field(&text).0, "tube[1].curved_length_mm");
        let text = format!("name = \"x\"\n{}", tube_toml(0.01, 0.0, 0.0, 0.5, 0.8, ""));
        assert_eq!(bad_field(&text).0, "tube[1].curved_length_mm");
    }

    #[test]
    fn other_value_rules() {
        let text = format!("name = \"x\"\n{}", tube_toml(-0.01, 1.0, 1.0, 0.5, 0.8, ""));
        assert_eq!(bad_field(&text).0, "tube[1].kappa_per_mm");
        let text = format!("name = \"x\"\n{}", tube_toml(0.01, 1.0, 1.0, -0.5, 0.8, ""));
        assert_eq!(bad_field(&text).0, "tube[1].inner_diameter_mm");
        let text = ONE_TUBE.replace("youngs_modulus_gpa = 80", "youngs_modulus_gpa = 0");
        assert_eq!(bad_field(&text).0, "tube[1].youngs_modulus_gpa");
        let text = ONE_TUBE.replace("kappa_per_mm = 0.01", "kappa_per_mm = inf");
        let (field, reason) = bad_field(&text);
        assert_eq!(field, "tube[1].kappa_per_mm");
        assert!(reason.contains("finite"), "{reason}");
        let text = ONE_TUBE.replace("curved_length_mm = 20.0", "curved_length_mm = nan");
        assert_eq!(bad_field(&text).0, "tube[1].curved_length_mm");
    }

    #[test]
    fn tube_count_limits() {
        let (field, reason) = bad_field("name = \"empty\"\n");
        assert_eq!(field, "tube");
        assert!(reason.contains("1..=6"), "{reason}");
        assert_eq!(bad_field("name = \"empty\"\ntube = []\n").0, "tube");
        let mut text = String::from("name = \"seven\"\n");
        for i in 0..7 {
            let id = 0.5 + i as f64;
            text.push_str(&tube_toml(0.01, 10.0, 10.0, id, id + 0.5, ""));
        }
        let (field, reason) = bad_field(&text);
        assert_eq!(field, "tube");
        assert!(reason.contains("1..=6"), "{reason}");
        let empty = TubeSet {
            name: "none".into(),
            tubes: Vec::new(),
        };
        assert!(empty.is_empty());
        assert!(empty.validate("none").is_err());
    }

    #[test]
    fn unknown_key_names_the_key() {
        let (field, reason) = bad_field(&format!("{ONE_TUBE}stiffness = 3\n"));
        assert_eq!(field, "tube[1].stiffness");
        assert!(reason.contains("unknown field `stiffness`"), "{reason}");
        assert!(reason.contains("line 9"), "{reason}");
        let (field, _) = bad_field(&format!("colour = \"red\"\n{ONE_TUBE}"));
        assert_eq!(field, "colour");
    }

    #[test]
    fn missing_key_names_the_key() {
        let text = format!(
            "{ONE_TUBE}{}",
            tube_toml(0.01, 10.0, 10.0, 1.0, 1.5, "").replace("kappa_per_mm = 0.01\n", "")
        );
        let (field, reason) = bad_field(&text);
        assert_eq!(field, "tube[2].kappa_per_mm");
        assert!(reason.contains("missing field `kappa_per_mm`"), "{reason}");
        let (field, _) = bad_field(&ONE_TUBE.replace("name = \"t\"\n", ""));
        assert_eq!(field, "name");
    }

    #[test]
    fn mistyped_values_name_the_key() {
        let text = ONE_TUBE.replace("inner_diameter_mm = 0.5", "inner_diameter_mm = \"0.5\"");
        let (field, reason) = bad_field(&text);
        assert_eq!(field, "tube[1].inner_diameter_mm");
        assert!(reason.contains("line 6"), "{reason}");
        assert_eq!(bad_field("name = 3\n").0, "name");
        assert_eq!(bad_field("name = \"x\"\ntube = 3\n").0, "tube");
        assert_eq!(bad_field("name = \"x\"\ntube = [1]\n").0, "tube[1]");
    }

    #[test]
    fn syntax_error_shows_line_info() {
        let text = ONE_TUBE.replace("curved_length_mm = 20.0", "curved_length_mm = ");
        let (field, reason) = bad_field(&text);
        assert_eq!(field, "file");
        assert!(reason.contains("line 5"), "{reason}");
        let (field, _) = bad_field(&format!("{ONE_TUBE}kappa_per_mm = 0.02\n"));
        assert_eq!(field, "file");
    }

    #[test]
    fn garbage_never_panics() {
        let inputs = [
            "",
            "\u{0}",
            "[[tube]]\n[[tube]]",
            "tube = [[1, 2], {a = 1}]",
            "name = \"x\"\n[tube]\nkappa_per_mm = 1",
            "name = \"x\"\n[[tube.inner]]\n",
            "name = \"x\"\ntube = [{kappa_per_mm = {deep = [1]}}]",
            "name = \"x\"\n[[tube]]\nkappa_per_mm = 99999999999999999999",
        ];
        for text in inputs {
            assert!(TubeSet::from_toml_str(text, "garbage").is_err(), "{text:?}");
        }
    }

    #[test]
    fn load_reads_files_and_names_missing_paths() {
        let set = TubeSet::load("1").expect("built-in 1");
        assert_eq!(Some(set), TubeSet::builtin("1"));

        let dir = std::env::temp_dir().join(format!("ctr-tube-set-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("set.toml");
        std::fs::write(&path, ONE_TUBE).expect("write");
        let spec = path.to_str().expect("utf-8 temp path");
        let set = TubeSet::load(spec).expect("file loads");
        assert_eq!(set.name, "t");
        assert_eq!(set.tubes[0].youngs_modulus_gpa, 80.0);

        std::fs::write(&path, "name = \"x\"\n").expect("write");
        match TubeSet::load(spec) {
            Err(RobotError::BadTubeSet { origin, .. }) => assert_eq!(origin, spec),
            other => panic!("expected BadTubeSet, got {other:?}"),
        }
        std::fs::remove_dir_all(&dir).expect("clean up");

        let missing = dir.join("no-such-file.toml");
        let missing_spec = missing.to_str().expect("utf-8 temp path");
        let err = TubeSet::load(missing_spec).expect_err("missing file");
        assert!(
            matches!(&err, RobotError::Io { path, .. } if *path == missing),
            "{err:?}"
        );
        assert!(err.to_string().contains(missing_spec), "{err}");
    }
}
