//! `Scenario::validate`: the value rules of every scenario field. Errors name the key path
//! (`cameras[2].fps`, 1-based array index as in tube-set errors).

use super::{CameraConfig, Scenario, bad};
use crate::error::Result;

/// The longest phase or duration accepted (s).
const MAX_DURATION_S: f64 = 3600.0;
/// The bench's tick rate (Hz): rates must divide it.
const TICK_HZ: f64 = 1000.0;

/// Collects the first failing rule.
struct Check<'a> {
    origin: &'a str,
}

impl Check<'_> {
    fn rule(&self, ok: bool, field: &str, reason: impl FnOnce() -> String) -> Result<()> {
        if ok {
            Ok(())
        } else {
            Err(bad(self.origin, field, reason()))
        }
    }

    fn finite(&self, value: f64, field: &str) -> Result<()> {
        self.rule(value.is_finite(), field, || {
            format!("{value} must be a finite number")
        })
    }

    /// `lo <= value <= hi` (finite).
    fn range(&self, value: f64, lo: f64, hi: f64, field: &str) -> Result<()> {
        self.finite(value, field)?;
        self.rule((lo..=hi).contains(&value), field, || {
            format!("{value} must be in [{lo}, {hi}]")
        })
    }

    /// `0 < value <= hi` (finite).
    fn positive(&self, value: f64, hi: f64, field: &str) -> Result<()> {
        self.finite(value, field)?;
        self.rule(value > 0.0 && value <= hi, field, || {
            format!("{value} must be > 0 and <= {hi}")
        })
    }

    fn duration(&self, value: f64, field: &str) -> Result<()> {
        self.range(value, 0.0, MAX_DURATION_S, field)
    }

    /// A rate whose period is a whole number of 1 ms ticks.
    fn tick_rate(&self, value: f64, field: &str) -> Result<()> {
        self.positive(value, TICK_HZ, field)?;
        let ticks = TICK_HZ / value;
        self.rule((ticks - ticks.round()).abs() < 1e-9, field, || {
            format!(
                "{value} Hz: the period must be a whole number of ms (the bench ticks at \
                 1 kHz), e.g. 1000, 500, 250, 200, 100, 50, 40 Hz"
            )
        })
    }

    fn point(&self, value: &[f64; 3], field: &str) -> Result<()> {
        self.rule(value.iter().all(|v| v.is_finite()), field, || {
            format!("{value:?} must be three finite numbers (mm)")
        })
    }
}

impl Scenario {
    /// Checks every value: durations in `[0, 3600]` s, rates positive (the controller and EM
    /// periods a whole number of ms), scales positive, at least 8 calibration points, camera
    /// sizes 16..=8192 px, JPEG quality 1..=100, unique camera names, ... `origin` is used in
    /// errors. (Whether `q_init` is inside the tube set's joint limits is checked when the
    /// bench is built, since it depends on the tube set.)
    ///
    /// # Errors
    ///
    /// [`crate::BenchError::BadScenario`] for the first rule that fails, naming the field.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let c = Check { origin };
        c.rule(!self.tube_set.trim().is_empty(), "tube_set", || {
            "must name a built-in tube set (\"1\", \"2\") or a tube-set file".into()
        })?;
        let n = self.q_init.len();
        c.rule(n >= 2 && n % 2 == 0, "q_init", || {
            format!("{n} values given: expected [l1..ln, a1..an] (mm, rad), 2n values")
        })?;
        for (k, q) in self.q_init.iter().enumerate() {
            c.finite(*q, &format!("q_init[{}]", k + 1))?;
        }
        c.point(&self.target_mm, "target_mm")?;
        c.duration(self.background_s, "background_s")?;
        c.duration(self.settle_s, "settle_s")?;
        c.positive(self.homing_s, MAX_DURATION_S, "homing_s")?;

        let ctl = &self.controller;
        c.tick_rate(ctl.rate_hz, "controller.rate_hz")?;
        c.tick_rate(ctl.command_rate_hz, "controller.command_rate_hz")?;
        c.tick_rate(self.operator.stylus_rate_hz, "operator.stylus_rate_hz")?;
        c.positive(ctl.desired_rate_hz, TICK_HZ, "controller.desired_rate_hz")?;
        c.range(
            ctl.desired_smoothing_s,
            0.0,
            10.0,
            "controller.desired_smoothing_s",
        )?;

        let st = &self.stylus;
        c.positive(st.scale_xy, 1e3, "stylus.scale_xy")?;
        c.positive(st.scale_z, 1e3, "stylus.scale_z")?;
        c.point(&st.origin_mm, "stylus.origin_mm")?;

        let cal = &self.calibration;
        c.rule((8..=64).contains(&cal.points), "calibration.points", || {
            format!(
                "{} points: between 8 and 64 (a camera calibration needs at least 6 \
                 non-coplanar points; 8 leave margin)",
                cal.points
            )
        })?;
        c.duration(cal.dwell_s, "calibration.dwell_s")?;
        c.positive(cal.travel_s, MAX_DURATION_S, "calibration.travel_s")?;
        c.range(cal.extension_mm, 0.0, 500.0, "calibration.extension_mm")?;
        c.range(cal.retraction_mm, 0.0, 500.0, "calibration.retraction_mm")?;
        c.rule(
            cal.extension_mm + cal.retraction_mm > 0.0,
            "calibration.extension_mm",
            || "extension_mm + retraction_mm must be > 0 to spread the points".into(),
        )?;

        let op = &self.operator;
        c.positive(op.navigation_s, MAX_DURATION_S, "operator.navigation_s")?;
        c.duration(op.navigation_hold_s, "operator.navigation_hold_s")?;
        c.range(op.circle_radius_mm, 0.0, 100.0, "operator.circle_radius_mm")?;
        c.positive(op.manipulation_s, MAX_DURATION_S, "operator.manipulation_s")?;
        c.duration(op.lead_in_s, "operator.lead_in_s")?;
        c.rule(
            op.lead_in_s < op.manipulation_s,
            "operator.lead_in_s",
            || {
                format!(
                    "{} s must be shorter than operator.manipulation_s = {} s",
                    op.lead_in_s, op.manipulation_s
                )
            },
        )?;
        c.range(op.revolutions, 0.0, 1000.0, "operator.revolutions")?;
        c.range(
            op.tremor_amplitude_mm,
            0.0,
            20.0,
            "operator.tremor_amplitude_mm",
        )?;
        c.positive(
            op.tremor_frequency_hz,
            100.0,
            "operator.tremor_frequency_hz",
        )?;
        c.range(op.drift_mm, 0.0, 100.0, "operator.drift_mm")?;
        c.positive(op.drift_period_s, MAX_DURATION_S, "operator.drift_period_s")?;
        for (i, p) in op.via_mm.iter().enumerate() {
            for v in p {
                c.range(*v, -1000.0, 1000.0, &format!("operator.via_mm[{}]", i + 1))?;
            }
        }
        c.duration(op.via_pause_s, "operator.via_pause_s")?;
        c.range(op.speed_variation, 0.0, 0.9, "operator.speed_variation")?;
        c.range(op.correction_mm, 0.0, 50.0, "operator.correction_mm")?;
        c.positive(op.correction_s, MAX_DURATION_S, "operator.correction_s")?;
        let fixed_s = op.via_mm.len() as f64
            * (op.via_pause_s
                + if op.correction_mm > 0.0 {
                    op.correction_s
                } else {
                    0.0
                });
        c.rule(fixed_s < 0.8 * op.navigation_s, "operator.via_pause_s", || {
            format!(
                "pauses and corrections take {fixed_s} s of operator.navigation_s = {} s;                  leave at least a fifth of it for moving",
                op.navigation_s
            )
        })?;
        for v in op.circle_normal {
            c.finite(v, "operator.circle_normal")?;
        }
        let n2: f64 = op.circle_normal.iter().map(|v| v * v).sum();
        c.rule(n2 > 1e-12, "operator.circle_normal", || {
            "must not be the zero vector".into()
        })?;

        for (i, o) in self.obstacles.iter().enumerate() {
            let field = format!("obstacles[{}]", i + 1);
            for v in o.center_mm {
                c.range(v, -1000.0, 1000.0, &format!("{field}.center_mm"))?;
            }
            c.positive(o.radius_mm, 100.0, &format!("{field}.radius_mm"))?;
        }

        let em = &self.em;
        c.tick_rate(em.rate_hz, "em.rate_hz")?;
        c.range(em.position_noise_mm, 0.0, 100.0, "em.position_noise_mm")?;
        c.range(
            em.orientation_noise_deg,
            0.0,
            90.0,
            "em.orientation_noise_deg",
        )?;
        c.range(em.rms_error_mm, 0.0, 100.0, "em.rms_error_mm")?;
        c.rule(!em.sensor.trim().is_empty(), "em.sensor", || {
            "must not be empty".into()
        })?;

        c.rule(self.cameras.len() <= 16, "cameras", || {
            format!("{} cameras: at most 16", self.cameras.len())
        })?;
        for (index, camera) in self.cameras.iter().enumerate() {
            validate_camera(&c, camera, &format!("cameras[{}]", index + 1))?;
            let name = camera.name();
            if let Some(first) = self.cameras[..index].iter().position(|o| o.name() == name) {
                return Err(bad(
                    origin,
                    &format!("cameras[{}].name", index + 1),
                    format!("`{name}` is also the name of cameras[{}]", first + 1),
                ));
            }
        }
        Ok(())
    }
}

fn validate_camera(c: &Check<'_>, cam: &CameraConfig, path: &str) -> Result<()> {
    let field = |name: &str| format!("{path}.{name}");
    let name = cam.name();
    c.rule(
        !name.is_empty()
            && name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || ch == '_'),
        &field("name"),
        || format!("`{name}`: use letters, digits and `_` (it names topics and frames)"),
    )?;
    for (value, key) in [(cam.width, "width"), (cam.height, "height")] {
        c.rule((16..=8192).contains(&value), &field(key), || {
            format!("{value} px must be in [16, 8192]")
        })?;
    }
    c.positive(cam.fps, TICK_HZ, &field("fps"))?;
    if let Some(f) = cam.focal_length_px {
        c.positive(f, 1e6, &field("focal_length_px"))?;
    }
    c.positive(cam.field_width_mm, 1e5, &field("field_width_mm"))?;
    c.range(cam.distance_mm, 20.0, 1e5, &field("distance_mm"))?;
    c.point(&cam.look_at_mm, &field("look_at_mm"))?;
    c.range(cam.pan_deg, -60.0, 60.0, &field("pan_deg"))?;
    c.range(cam.tilt_deg, -60.0, 60.0, &field("tilt_deg"))?;
    c.range(cam.roll_deg, -180.0, 180.0, &field("roll_deg"))?;
    c.rule(
        (1..=100).contains(&cam.jpeg_quality),
        &field("jpeg_quality"),
        || format!("{} must be in [1, 100]", cam.jpeg_quality),
    )?;
    c.range(
        cam.noise_sigma_levels,
        0.0,
        50.0,
        &field("noise_sigma_levels"),
    )?;
    c.rule(cam.clutter_count <= 200, &field("clutter_count"), || {
        format!("{} must be <= 200", cam.clutter_count)
    })?;
    c.range(
        cam.highlight_strength,
        0.0,
        1.0,
        &field("highlight_strength"),
    )?;
    Ok(())
}
