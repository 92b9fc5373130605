//! `[[cameras]]` tables of a scenario: which plane a camera views, its image, placement and
//! rendering settings, with their defaults.

use serde::{Deserialize, Serialize};

/// Which plane a camera views (its ideal orientation; `pan_deg`, `tilt_deg`, `roll_deg` turn it
/// away from that).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CameraView {
    /// Views the y-z plane, looking along -x; image right = +z, image down = +y.
    Yz,
    /// Views the x-z plane, looking along -y; image right = +z, image down = -x.
    Xz,
}

impl CameraView {
    /// `"yz"` or `"xz"`.
    pub fn key(self) -> &'static str {
        match self {
            CameraView::Yz => "yz",
            CameraView::Xz => "xz",
        }
    }
}

/// `[[cameras]]`: one camera. The optical axis passes through `look_at_mm`, the camera sits
/// `distance_mm` from it; the robot is drawn over a textured phantom background.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    /// Name (topic prefix, frame `<name>_optical`). Default `cam_<view>`.
    pub name: Option<String>,
    /// The plane viewed. Default `yz`.
    pub view: CameraView,
    /// Image width (px). Default 1920.
    pub width: u32,
    /// Image height (px). Default 1080.
    pub height: u32,
    /// Frame rate (Hz). Default 30.
    pub fps: f64,
    /// Focal length (px). Default: `width * distance_mm / field_width_mm`.
    pub focal_length_px: Option<f64>,
    /// Width of the field of view at the look-at point (mm), used when `focal_length_px` is
    /// not given. Default 120 (with the default look-at, z from -25 to 95 mm is in view).
    pub field_width_mm: f64,
    /// Distance from the camera centre to the look-at point (mm). Default 300.
    pub distance_mm: f64,
    /// The point on the optical axis (robot frame, mm), imaged at the principal point.
    /// Default `[0, 0, 35]`.
    pub look_at_mm: [f64; 3],
    /// Rotation of the camera about its own vertical axis (deg). Default 0.
    pub pan_deg: f64,
    /// Rotation about its own horizontal axis (deg). Default 0.
    pub tilt_deg: f64,
    /// Rotation about its optical axis (deg). Default 0.
    pub roll_deg: f64,
    /// JPEG quality, 1-100. Default 85.
    pub jpeg_quality: u8,
    /// Pixel noise, standard deviation (8-bit grey levels). Default 2.
    pub noise_sigma_levels: f64,
    /// Number of thin dark clutter lines (vessels, marker lines) on the background, kept away
    /// from the robot's base. Default 10.
    pub clutter_count: u32,
    /// Strength of the specular highlight stripe along the tubes, 0-1. Default 0.6.
    pub highlight_strength: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            name: None,
            view: CameraView::Yz,
            width: 1920,
            height: 1080,
            fps: 30.0,
            focal_length_px: None,
            field_width_mm: 120.0,
            distance_mm: 300.0,
            look_at_mm: [0.0, 0.0, 35.0],
            pan_deg: 0.0,
            tilt_deg: 0.0,
            roll_deg: 0.0,
            jpeg_quality: 85,
            noise_sigma_levels: 2.0,
            clutter_count: 10,
            highlight_strength: 0.6,
        }
    }
}

impl CameraConfig {
    /// The camera's name: `name`, or `cam_<view>`.
    pub fn name(&self) -> String {
        self.name
            .clone()
            .unwrap_or_else(|| format!("cam_{}", self.view.key()))
    }

    /// The focal length (px): `focal_length_px`, or `width * distance_mm / field_width_mm`.
    pub fn focal_length_px(&self) -> f64 {
        self.focal_length_px
            .unwrap_or(f64::from(self.width) * self.distance_mm / self.field_width_mm)
    }
}
