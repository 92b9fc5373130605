//! The figures' look: font sizes, the strips above the plots, and how each controller is drawn
//! (colour, marker, order).

use ctr_robot::ControllerKind;
use plotters::prelude::*;

/// Figure title font size (px), readable with the PNG shown at half size.
pub const TITLE_PX: u32 = 40;
/// Panel title font size (px).
pub const PANEL_TITLE_PX: u32 = 32;
/// Axis description font size (px).
pub const AXIS_DESC_PX: u32 = 30;
/// Tick label font size (px).
pub const TICK_LABEL_PX: u32 = 26;
/// Legend font size (px).
pub const LEGEND_PX: u32 = 28;

/// Height of the title strip at the top of a figure (px).
pub const TITLE_STRIP_PX: u32 = 64;
/// Height of one legend row under the title (px).
pub const LEGEND_STRIP_PX: u32 = 56;

/// The embedded `sans-serif` font at `size_px`, black.
pub fn font(size_px: u32) -> TextStyle<'static> {
    ("sans-serif", size_px).into_font().color(&BLACK)
}

/// The colour of a controller key in every plot: [`ControllerKind::color_rgb`] (QP shape
/// mint/teal, QP tip orange, DLS purple, after the paper's Fig. 9), an unknown key grey.
pub fn controller_color(controller: &str) -> RGBColor {
    match ControllerKind::from_key(controller) {
        Some(kind) => {
            let [r, g, b] = kind.color_rgb();
            RGBColor(r, g, b)
        }
        None => RGBColor(0x60, 0x60, 0x60),
    }
}

/// `color` blended with white: `strength` 1 gives the colour, 0 white (clamped to `[0, 1]`).
pub fn fade(color: RGBColor, strength: f64) -> RGBColor {
    let s = if strength.is_finite() {
        strength.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let blend = |c: u8| (255.0 - (255.0 - f64::from(c)) * s).round() as u8;
    RGBColor(blend(color.0), blend(color.1), blend(color.2))
}

/// A marker shape, so series differ without colour too.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// A filled circle.
    Circle,
    /// A filled triangle.
    Triangle,
    /// A filled square.
    Square,
}

/// The marker of a controller key: QP shape circles, QP tip triangles, others squares.
pub fn controller_marker(controller: &str) -> Marker {
    match ControllerKind::from_key(controller) {
        Some(ControllerKind::QpShape) => Marker::Circle,
        Some(ControllerKind::QpTip) => Marker::Triangle,
        Some(ControllerKind::Dls) | None => Marker::Square,
    }
}

/// The distinct controllers in `keys`, in plot order ([`ControllerKind::ALL`], then unknown
/// keys alphabetically).
pub fn ordered_controllers<'a>(keys: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut present: Vec<String> = Vec::new();
    for key in keys {
        if !present.iter().any(|k| k == key) {
            present.push(key.to_owned());
        }
    }
    present.sort_by_key(|k| (ControllerKind::order_of(k), k.clone()));
    present
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controllers_are_ordered_and_faded() {
        let keys = ["dls", "other", "qp-shape", "dls", "qp-tip", "abc"];
        assert_eq!(
            ordered_controllers(keys.into_iter()),
            ["qp-shape", "qp-tip", "dls", "abc", "other"]
        );
        let c = RGBColor(0x1b, 0x9e, 0x77);
        assert_eq!(fade(c, 1.0), c);
        assert_eq!(fade(c, 0.0), WHITE);
        assert_eq!(fade(c, f64::NAN), c);
        assert_eq!(controller_marker("qp-tip"), Marker::Triangle);
    }
}
