//! [`SegmentSettings`]: every knob of the segmentation with its documented default, a
//! `validate()`, and serde with `#[serde(default)]` so a partial TOML/JSON file loads.

use serde::{Deserialize, Serialize};

use crate::error::{AnalyzeError, Result};

/// How the difference image is thresholded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Threshold {
    /// Otsu's threshold of the (coarse) difference histogram times
    /// [`SegmentSettings::otsu_scale`], clamped to [`SegmentSettings::otsu_min`,
    /// `SegmentSettings::otsu_max`]. Otsu's level splits the robot's classes about midway
    /// between the background and the tube's mean difference; the tube's interior (where the
    /// metal's shade is closest to the phantom's) falls below it, hence the scale.
    Otsu,
    /// A fixed threshold on the difference (0-255).
    Fixed(u8),
}

/// Settings of [`crate::Segmenter`].
///
/// The difference of a pixel from the background is half the sum of the absolute differences
/// of its three channels, saturated at 255.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentSettings {
    /// The threshold on the difference. Default Otsu.
    pub threshold: Threshold,
    /// Factor applied to Otsu's level. Default 0.5.
    pub otsu_scale: f64,
    /// Lower bound of an Otsu threshold. Default 16 (sensor noise and JPEG artefacts reach it
    /// in under 0.05 % of the pixels, as isolated specks; the metal differs from the phantom
    /// by 35 or more).
    pub otsu_min: u8,
    /// Upper bound of an Otsu threshold. Default 60.
    pub otsu_max: u8,
    /// Step (px) of the coarse grid on which the mask is found and thinned; 0 picks
    /// the image's longer side / 480 clamped to 1..=4. Tubes must be at least about 2.5 steps wide.
    pub coarse_step_px: u32,
    /// The robot's component must cover at least this fraction of the image. Default 2e-4.
    pub min_area_fraction: f64,
    /// How far (px) from the base hint the robot's component may start; 0 picks 2 % of the
    /// image's longer side.
    pub base_tolerance_px: f64,
    /// Spacing (px) of the reported centerline points along the curve. Default 2.
    pub spacing_px: f64,
    /// Gaussian smoothing of the centre points along the curve (sigma, px). Default 2.5.
    pub smoothing_px: f64,
    /// Largest half-width (px) of the tube searched across the curve; 0 picks 3 % of the
    /// image's longer side.
    pub max_half_width_px: f64,
    /// A centerline shorter than this (px) is reported as `too_short`. Default 8.
    pub min_length_px: f64,
    /// Largest shift (px, each axis) of the background searched when registering it to a
    /// frame (a camera that drifted between the background frames and the session); 0 turns
    /// the shift search off. Default 4.
    pub register_max_shift_px: u32,
    /// Whether the background's exposure is matched to the frame's (per channel) before
    /// differencing. Default true.
    pub register_gain: bool,
    /// Longest gap (px of arclength) in the tube's evidence that the trace bridges (the tube
    /// behind an occluder, or before a background of its own colour): past the end of the
    /// evidence the curve is continued by its position, direction and curvature, and the far
    /// side is accepted only where the tube can be followed from there in that direction, with
    /// its width. Bridged spans are reported (`bridged`) and are not measured. 0 turns
    /// bridging off. Default 80.
    pub max_gap_px: f64,
    /// The threshold (on the difference, 0-255) at which the tube is followed past the end of
    /// its ordinary evidence, where it goes on fainter (a 2 px light tube over a white board
    /// differs from it by about 15 grey levels): the continuation must start right at the end
    /// and be followed for at least 10 px with a consistent width and direction. 0 turns it
    /// off; a value at or above the ordinary threshold does nothing. Default 10 (sensor noise
    /// of a few grey levels stays under it).
    pub faint_threshold: u8,
    /// A centerline whose confidence (the mean evidence of its points, 0 to 1; bridged points
    /// count 0) is below this gets status `low_confidence` instead of `ok`. Default 0.6.
    pub min_confidence: f64,
    /// The threshold on the frame's own contrast (0-255: half the sum of the absolute RGB
    /// differences from the colour beside the tube) when the robot is traced in the frame
    /// alone (no background, or none that differs at the base). Default 20.
    pub contrast_threshold: u8,
}

impl Default for SegmentSettings {
    fn default() -> Self {
        Self {
            threshold: Threshold::Otsu,
            otsu_scale: 0.5,
            otsu_min: 16,
            otsu_max: 60,
            coarse_step_px: 0,
            min_area_fraction: 2e-4,
            base_tolerance_px: 0.0,
            spacing_px: 2.0,
            smoothing_px: 2.5,
            max_half_width_px: 0.0,
            min_length_px: 8.0,
            register_max_shift_px: 4,
            register_gain: true,
            max_gap_px: 80.0,
            faint_threshold: 10,
            min_confidence: 0.6,
            contrast_threshold: 20,
        }
    }
}

impl SegmentSettings {
    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`AnalyzeError::BadSetting`] naming the first bad setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |setting: &str, reason: String| AnalyzeError::bad_setting(setting, reason);
        if self.otsu_min > self.otsu_max {
            return Err(bad("otsu_min", "must not exceed otsu_max".into()));
        }
        if self.otsu_min == 0 {
            return Err(bad("otsu_min", "must be at least 1".into()));
        }
        if let Threshold::Fixed(0) = self.threshold {
            return Err(bad(
                "threshold",
                "a fixed threshold must be at least 1".into(),
            ));
        }
        if !(self.otsu_scale > 0.0 && self.otsu_scale <= 2.0) {
            return Err(bad(
                "otsu_scale",
                format!("must be in (0, 2], got {}", self.otsu_scale),
            ));
        }
        if self.coarse_step_px > 16 {
            return Err(bad("coarse_step_px", "must be 0 (auto) or 1..=16".into()));
        }
        if self.register_max_shift_px > 32 {
            return Err(bad(
                "register_max_shift_px",
                format!(
                    "must be 0 (off) or 1..=32, got {}",
                    self.register_max_shift_px
                ),
            ));
        }
        let positive = [
            ("spacing_px", self.spacing_px),
            ("smoothing_px", self.smoothing_px),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0 && v <= 100.0) {
                return Err(bad(field, format!("must be in (0, 100], got {v}")));
            }
        }
        let non_negative = [
            ("min_area_fraction", self.min_area_fraction),
            ("base_tolerance_px", self.base_tolerance_px),
            ("max_half_width_px", self.max_half_width_px),
            ("min_length_px", self.min_length_px),
            ("max_gap_px", self.max_gap_px),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(field, format!("must be finite and >= 0, got {v}")));
            }
        }
        if self.contrast_threshold == 0 {
            return Err(bad("contrast_threshold", "must be at least 1".into()));
        }
        if !(0.0..=1.0).contains(&self.min_confidence) {
            return Err(bad(
                "min_confidence",
                format!("must be in [0, 1], got {}", self.min_confidence),
            ));
        }
        if self.min_area_fraction >= 1.0 {
            return Err(bad("min_area_fraction", "must be below 1".into()));
        }
        Ok(())
    }

    /// The coarse step for an image whose longer side is `size` px.
    pub fn coarse_step_for(&self, size: u32) -> usize {
        if self.coarse_step_px > 0 {
            self.coarse_step_px as usize
        } else {
            (size as usize / 480).clamp(1, 4)
        }
    }

    /// The base tolerance (px) for an image whose longer side is `size` px.
    pub fn base_tolerance_for(&self, size: u32) -> f64 {
        if self.base_tolerance_px > 0.0 {
            self.base_tolerance_px
        } else {
            0.02 * f64::from(size)
        }
    }

    /// The largest half-width searched (px) for an image whose longer side is `size` px.
    pub fn max_half_width_for(&self, size: u32) -> f64 {
        if self.max_half_width_px > 0.0 {
            self.max_half_width_px
        } else {
            (0.03 * f64::from(size)).max(6.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_name_their_field() {
        assert!(SegmentSettings::default().validate().is_ok());
        let s = SegmentSettings {
            spacing_px: 0.0,
            ..Default::default()
        };
        assert!(s.validate().unwrap_err().to_string().contains("spacing_px"));
        let s = SegmentSettings {
            otsu_min: 90,
            ..Default::default()
        };
        assert!(s.validate().unwrap_err().to_string().contains("otsu_min"));
    }

    #[test]
    fn a_partial_json_file_loads() {
        let s: SegmentSettings =
            serde_json::from_str(r#"{"threshold": {"fixed": 30}, "spacing_px": 1.0}"#).unwrap();
        assert_eq!(s.threshold, Threshold::Fixed(30));
        assert_eq!(s.spacing_px, 1.0);
        assert_eq!(s.otsu_max, 60);
        assert_eq!(SegmentSettings::default().coarse_step_for(1920), 4);
        assert_eq!(SegmentSettings::default().coarse_step_for(640), 1);
    }
}
