//! Telling a shadow from the robot by colour. A shadow on the scene, a fold of cloth that
//! darkens it, a region darker than when the background was taken: each scales the
//! background's colour, so the frame's colour there points the same way as the background's,
//! only shorter. The robot's tubes are metal, grey: their colour points along the grey axis,
//! away from a coloured background's by the angle between that colour and grey.
//!
//! So where the background has colour (at least [`MIN_BACKGROUND_CHROMA_RAD`] from grey), a
//! pixel whose colour lies within half that angle (at most [`MAX_SHADOW_RAD`]) of the
//! background's, and whose brightness is between [`MIN_GAIN`] and [`MAX_GAIN`] times it,
//! differs from the background by light, not by the robot: its difference is scaled down, to 0
//! below half that angle, linearly up to it. On a grey or white background (a calibration
//! board) colour cannot tell a shadow from a grey tube, and nothing is scaled. Brighter regions
//! are left whole: the tubes' highlights are brighter than the scene and can look like it, and
//! a global change of exposure is already taken out by the registered gain
//! (`background::Registration`).

/// The least angle (rad) between the background's colour and grey at which a shadow is told
/// by colour (saturation about 0.1). (The code uses its cosine; the tests check the two.)
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) const MIN_BACKGROUND_CHROMA_RAD: f32 = 0.1;
/// The largest angle (rad) between frame and background colours taken for a change of light.
/// (The code uses the cosine of its half.)
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) const MAX_SHADOW_RAD: f32 = 0.12;
/// The darkest shadow: the frame's brightness over the background's (darker, and it is
/// something else, as the robot's dark edges or its guide).
pub(crate) const MIN_GAIN: f32 = 0.35;
/// The brightest change of light: none brighter than the background. (Up to 2.5, shadow
/// folds come out as well, but on the bench's frames the thin tip's highlights are taken for
/// light and 11 of 1000 configurations end more than 1.5 px off, against 0 to 1 at 1.0.)
pub(crate) const MAX_GAIN: f32 = 1.0;

/// `cos(MIN_BACKGROUND_CHROMA_RAD)`.
const COS_MIN_BACKGROUND_CHROMA: f32 = 0.995_004_2;
/// `cos(MAX_SHADOW_RAD / 2)`.
const COS_HALF_MAX_SHADOW: f32 = 0.998_200_5;

/// A frame pixel that may be the background under other light: the cosine of the angle
/// between their colours, and that of half the largest angle taken for a change of light
/// there (the limit `L`). Cosines, not angles, so that the comparisons need no `acos` (the
/// limit's multiples by half-angle and triple-angle formulas).
struct Light {
    cos_angle: f32,
    cos_half_limit: f32,
}

impl Light {
    /// `None` where the frame cannot be the background under other light (too dark or
    /// bright against it, a grey background, a black pixel).
    #[inline]
    fn of(frame: &[u8], background: &[u8]) -> Option<Light> {
        let f = [0, 1, 2].map(|c| f32::from(frame[c]));
        let b = [0, 1, 2].map(|c| f32::from(background[c]));
        let bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
        let ff = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
        if bb < 1.0 || ff < 1.0 {
            return None;
        }
        let fb = f[0] * b[0] + f[1] * b[1] + f[2] * b[2];
        let gain = fb / bb;
        if !(MIN_GAIN..=MAX_GAIN).contains(&gain) {
            return None;
        }
        // The background's angle c from grey; L = min(c / 2, MAX_SHADOW_RAD).
        let cos_chroma = ((b[0] + b[1] + b[2]) / (3.0 * bb).sqrt()).clamp(-1.0, 1.0);
        if cos_chroma > COS_MIN_BACKGROUND_CHROMA {
            return None;
        }
        let cos_half_chroma = (0.5 * (1.0 + cos_chroma)).sqrt();
        let cos_quarter_chroma = (0.5 * (1.0 + cos_half_chroma)).sqrt();
        Some(Light {
            cos_angle: (fb / (ff * bb).sqrt()).clamp(-1.0, 1.0),
            cos_half_limit: cos_quarter_chroma.max(COS_HALF_MAX_SHADOW),
        })
    }

    /// The factor by which the difference is kept: 0 within `L / 2`, 1 beyond `L`, linear in
    /// the angle between.
    #[inline]
    fn kept(&self) -> f32 {
        let h = self.cos_half_limit;
        if self.cos_angle >= h {
            0.0
        } else if self.cos_angle <= 2.0 * h * h - 1.0 {
            1.0
        } else {
            (self.cos_angle.acos() / h.acos() - 1.0).clamp(0.0, 1.0)
        }
    }

    /// Whether the angle is at least `PLAIN_RATIO` (3/2) times `L`.
    #[inline]
    fn plain(&self) -> bool {
        let h = self.cos_half_limit;
        self.cos_angle <= (4.0 * h * h - 3.0) * h
    }
}

/// The factor (0 to 1) by which the difference of `frame` from `background` (RGB) is kept:
/// below 1 where the frame is the background under other light.
#[inline]
pub(crate) fn kept(frame: &[u8], background: &[u8]) -> f32 {
    Light::of(frame, background).map_or(1.0, |l| l.kept())
}

/// How far beyond the limit a pixel's colour must lie for it to be plainly not light: 3/2
/// (its cosine follows from the half limit's by the triple-angle formula). (On the hard cases
/// of `tests/common/hard.rs`, with `background::RESCUE_PX` 2, 1.35 to 1.8 do equally well on
/// shadow folds (98 to 100 of 100, `segment_sweep --mode shadow_folds 100 1` and `2`) and
/// leave the bench's frames as they were; at 1.1 to 1.2, 95 to 99 of 100.)
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) const PLAIN_RATIO: f32 = 1.5;

/// Whether `frame` is plainly not `background` under other light: its colour at least
/// [`PLAIN_RATIO`] times the limit from the background's (the core of a grey tube), or too
/// dark or bright for a change of light (its dark edge or highlight). A pixel near one is kept
/// whole (`background::shadowed_difference`): the tube's anti-aliased edge, a blend of grey and
/// the background, and the tube's pixels whose colour JPEG's halved chroma resolution has
/// smeared with the background's, look like light by their colour alone.
#[inline]
pub(crate) fn plainly_not_light(frame: &[u8], background: &[u8]) -> bool {
    Light::of(frame, background).is_none_or(|l| l.plain())
}

#[cfg(test)]
mod tests {
    use super::*;

    const PINK: [u8; 3] = [200, 150, 140];

    fn scaled(c: [u8; 3], g: f32) -> [u8; 3] {
        c.map(|v| (f32::from(v) * g).round().min(255.0) as u8)
    }

    #[test]
    fn a_shadow_on_a_coloured_background_is_light_and_a_brighter_region_is_not() {
        for g in [0.4, 0.55, 0.8, 0.9, 1.0] {
            assert_eq!(kept(&scaled(PINK, g), &PINK), 0.0, "gain {g}");
        }
        for g in [1.1, 1.2] {
            assert_eq!(kept(&scaled(PINK, g), &PINK), 1.0, "gain {g}");
        }
        // A darkened green cloth too.
        let green = [60, 120, 50];
        assert_eq!(kept(&scaled(green, 0.6), &green), 0.0);
    }

    /// The reference: the angles themselves.
    fn angle_over_limit(frame: &[u8], background: &[u8]) -> Option<f32> {
        let f = [0, 1, 2].map(|c| f64::from(frame[c]));
        let b = [0, 1, 2].map(|c| f64::from(background[c]));
        let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        let (ff, bb, fb) = (dot(f, f), dot(b, b), dot(f, b));
        let gain = fb / bb;
        if bb < 1.0 || ff < 1.0 || !(f64::from(MIN_GAIN)..=f64::from(MAX_GAIN)).contains(&gain) {
            return None;
        }
        let chroma = (dot(b, [1.0; 3]) / (3.0 * bb).sqrt()).min(1.0).acos();
        if chroma < f64::from(MIN_BACKGROUND_CHROMA_RAD) {
            return None;
        }
        let limit = (0.5 * chroma).min(f64::from(MAX_SHADOW_RAD));
        Some(((fb / (ff * bb).sqrt()).min(1.0).acos() / limit) as f32)
    }

    #[test]
    fn the_cosine_tests_agree_with_the_angles() {
        assert!((COS_MIN_BACKGROUND_CHROMA - MIN_BACKGROUND_CHROMA_RAD.cos()).abs() < 1e-7);
        assert!((COS_HALF_MAX_SHADOW - (0.5 * MAX_SHADOW_RAD).cos()).abs() < 1e-7);
        let mut rng = ctr_rng::Rng::new(31, 0);
        let mut byte = || (rng.uniform() * 255.0).round() as u8;
        let (mut light, mut plain) = (0, 0);
        for _ in 0..200_000 {
            let b = [byte(), byte(), byte()];
            // Frames near the background's colour (scaled, tinted), and anywhere.
            let g = f32::from(byte()) / 255.0;
            let f = if byte() < 200 {
                b.map(|v| {
                    (f32::from(v) * g + f32::from(byte() % 24) - 12.0).clamp(0.0, 255.0) as u8
                })
            } else {
                [byte(), byte(), byte()]
            };
            match angle_over_limit(&f, &b) {
                None => assert_eq!(kept(&f, &b), 1.0, "{f:?} {b:?}"),
                Some(r) => {
                    light += 1;
                    let want = ((r - 0.5) * 2.0).clamp(0.0, 1.0);
                    assert!((kept(&f, &b) - want).abs() < 0.02, "{f:?} {b:?}: {r}");
                    // Off by float rounding only within a hair of the ratio.
                    if (r - PLAIN_RATIO).abs() > 1e-3 {
                        assert_eq!(plainly_not_light(&f, &b), r >= PLAIN_RATIO, "{f:?} {b:?}");
                        plain += usize::from(r >= PLAIN_RATIO);
                    }
                }
            }
        }
        assert!(light > 10_000 && plain > 1_000, "{light} {plain}");
    }

    #[test]
    fn grey_tubes_on_colour_are_the_robot() {
        for grey in [80, 150, 230] {
            assert_eq!(kept(&[grey, grey, grey + 5], &PINK), 1.0, "grey {grey}");
            assert_eq!(kept(&[grey, grey, grey], &[60, 120, 50]), 1.0);
        }
    }

    #[test]
    fn nothing_is_scaled_on_grey_or_where_it_is_too_dark_for_a_shadow() {
        let white = [235, 235, 230];
        assert_eq!(kept(&scaled(white, 0.94), &white), 1.0);
        assert_eq!(kept(&scaled(white, 0.5), &white), 1.0);
        // The guide, nearly black, on pink.
        assert_eq!(kept(&scaled(PINK, 0.2), &PINK), 1.0);
        assert_eq!(kept(&[0, 0, 0], &PINK), 1.0);
        assert_eq!(kept(&PINK, &[0, 0, 0]), 1.0);
    }

    #[test]
    fn between_half_the_limit_and_the_limit_the_difference_is_scaled_linearly() {
        // Frame colours at growing angles from pink, at the same brightness.
        let mut last = 0.0;
        for k in 0..=40 {
            let t = k as f32 / 40.0;
            let f = [0, 1, 2].map(|c| {
                let p = f32::from(PINK[c]);
                (0.7 * (p + t * (170.0 - p))).round() as u8
            });
            let v = kept(&f, &PINK);
            assert!((0.0..=1.0).contains(&v));
            assert!(v >= last, "{t}: {v} < {last}");
            last = v;
        }
        assert_eq!(last, 1.0);
    }
}
