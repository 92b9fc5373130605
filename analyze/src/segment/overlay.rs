//! Drawing a segmentation over its frame for a person to check: the centerline in green
//! (dashed in yellow where it is bridged across a gap in the evidence), the base as a blue
//! ring and the tip as a red ring.

use super::Segmentation;
use crate::image_io::{ImageRef, RgbImage};

const LINE: [u8; 3] = [40, 255, 60];
const BASE: [u8; 3] = [40, 120, 255];
const TIP: [u8; 3] = [255, 40, 40];
const BRIDGED: [u8; 3] = [255, 220, 40];
/// Length of a dash and of the space after it (px).
const DASH_PX: f64 = 4.0;

/// The frame with `seg` drawn on it.
pub fn overlay(image: ImageRef<'_>, seg: &Segmentation) -> RgbImage {
    let mut out = RgbImage {
        width: image.width,
        height: image.height,
        data: image.data.to_vec(),
    };
    draw_centerline(&mut out, &seg.centerline, &seg.bridged, LINE);
    let r = (f64::from(image.width) / 160.0).max(4.0);
    for (p, colour) in [(seg.base, BASE), (seg.tip, TIP)] {
        if let Some(p) = p {
            let n = (r * 8.0) as usize;
            for k in 0..n {
                let a = k as f64 / n as f64 * std::f64::consts::TAU;
                put(&mut out, p[0] + r * a.cos(), p[1] + r * a.sin(), colour);
            }
        }
    }
    out
}

/// Draws `line` on `img` in `colour`, its `bridged` spans (index ranges, inclusive) dashed
/// in yellow.
pub fn draw_centerline(
    img: &mut RgbImage,
    line: &[[f64; 2]],
    bridged: &[[usize; 2]],
    colour: [u8; 3],
) {
    // Arclength along the bridged spans, for the dashes.
    let mut dash_s = 0.0;
    for (i, w) in line.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let is_bridged = bridged.iter().any(|s| s[0] <= i && i < s[1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let n = (len * 4.0).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let c = if !is_bridged {
                colour
            } else if (dash_s + t * len).rem_euclid(2.0 * DASH_PX) < DASH_PX {
                BRIDGED
            } else {
                continue;
            };
            put(img, a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, c);
        }
        if is_bridged {
            dash_s += len;
        }
    }
}

fn put(img: &mut RgbImage, x: f64, y: f64, colour: [u8; 3]) {
    let (xi, yi) = (x.round(), y.round());
    if xi < 0.0 || yi < 0.0 || xi >= f64::from(img.width) || yi >= f64::from(img.height) {
        return;
    }
    let i = ((yi as usize) * img.width as usize + xi as usize) * 3;
    img.data[i..i + 3].copy_from_slice(&colour);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::{SegmentStatus, Segmentation};

    #[test]
    fn bridged_spans_are_dashed_and_the_rest_solid() {
        let data = vec![0u8; 60 * 10 * 3];
        let image = ImageRef::new(60, 10, &data).unwrap();
        let seg = Segmentation {
            status: SegmentStatus::Ok,
            centerline: (0..=25).map(|k| [2.0 * f64::from(k) + 5.0, 5.0]).collect(),
            bridged: vec![[10, 20]],
            ..Segmentation::failed(SegmentStatus::Ok, "")
        };
        let out = overlay(image, &seg);
        let at = |x: usize| &out.data[(5 * 60 + x) * 3..(5 * 60 + x) * 3 + 3];
        // Solid before the span (x = 5..25), dashes of 4 px along it (x = 25..45).
        assert!((5..25).all(|x| at(x) == LINE));
        let dashed: Vec<bool> = (26..45).map(|x| at(x) == BRIDGED).collect();
        assert!(dashed.iter().any(|&d| d) && dashed.iter().any(|&d| !d));
        assert!((26..45).all(|x| at(x) == BRIDGED || at(x) == [0, 0, 0]));
    }
}
