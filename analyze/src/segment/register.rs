//! Registering the background to a frame before differencing: a per-channel exposure gain (the
//! median ratio of frame to background over a sparse grid, which the robot, covering a small
//! part of the image, does not move) and then the whole-pixel shift, within
//! ±[`crate::SegmentSettings::register_max_shift_px`], that minimises the truncated absolute
//! difference over the grid (every shift on a grid twice as sparse, the best few on the full
//! one) (each sample's contribution capped, so the robot's pixels count as
//! a constant whatever the shift). A shift must beat no shift by [`SHIFT_MARGIN`] of its cost
//! to be taken, so a flat background, where every shift costs the same, stays where it is.
//! With the shift found, the gains again, also per tile of [`GAIN_TILES`]: where the light
//! changed over part of the scene, the tiles' gains, interpolated per 16 px block, replace the
//! one gain.
//! Real cameras drift and auto-expose between the background frames and the session; the
//! bench's do not, and their registration is the identity.

use serde::{Deserialize, Serialize};

#[cfg(test)]
use super::background::Difference;
use super::background::scale;
use crate::image_io::{ImageRef, RgbImage};

/// About this many grid samples are used (the grid's step follows from the image's size).
const SAMPLES: usize = 4_000;
/// Channel values below this are left out of the gain (their ratio is noise).
const DARK: u8 = 24;
/// A sample's contribution to the shift's cost is capped here (sum of three channels).
const CAP: u32 = 60;
/// A shift is taken only if it costs at most `1 - SHIFT_MARGIN` of no shift.
pub const SHIFT_MARGIN: f64 = 0.05;
/// Shifts that are best on the sparse grid and evaluated again on the full one.
const REFINED: usize = 4;
/// Gains within this of 1 are treated as 1.
const GAIN_TOLERANCE: f64 = 0.01;

/// Tiles (across, down) over which the exposure gain is also estimated region by region.
pub const GAIN_TILES: [usize; 2] = [4, 3];
/// A tile's gain is used only if some tile's differs from the whole image's by more than this
/// (a change of light over part of the scene, not only of exposure).
const REGIONAL_TOLERANCE: f64 = 0.03;
/// A tile's channel needs this many samples for its own gain (else the whole image's).
const MIN_TILE_SAMPLES: usize = 30;
/// Side (px) of the blocks over which a regional gain is constant (the difference cache's).
pub(crate) const GAIN_BLOCK: usize = 16;

/// How the background was aligned to a frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Registration {
    /// The background's content moved by this (px, x right, y down) to match the frame.
    pub shift_px: [i32; 2],
    /// Per channel (R, G, B), the frame's brightness over the background's.
    pub gain: [f64; 3],
    /// Where the light changed over part of the scene: the gain per tile of a
    /// [`GAIN_TILES`] grid (row by row, each R, G, B), interpolated between the tiles'
    /// centres (per 16 px block) and used instead of `gain`. `None` where every tile's gain is
    /// within 3 % of `gain`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regional_gain: Option<[[f64; 3]; GAIN_TILES[0] * GAIN_TILES[1]]>,
}

impl Default for Registration {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Registration {
    /// No shift, unit gain.
    pub const IDENTITY: Registration = Registration {
        shift_px: [0, 0],
        gain: [1.0; 3],
        regional_gain: None,
    };

    /// The gain in fixed point (256 = 1), as the difference sampler applies it.
    pub(crate) fn gain_fixed(&self) -> [u32; 3] {
        fixed(self.gain)
    }

    /// Whether the background is used as it is.
    pub fn is_identity(&self) -> bool {
        self.shift_px == [0, 0] && self.gain == [1.0; 3] && self.regional_gain.is_none()
    }

    /// With a regional gain, the fixed-point gain of each [`GAIN_BLOCK`] block of a `width` x
    /// `height` image (row by row), bilinear between the tiles' centres and constant beyond
    /// them.
    pub(crate) fn block_gains(&self, width: usize, height: usize) -> Option<Vec<[u32; 3]>> {
        let tiles = self.regional_gain.as_ref()?;
        let [tx, ty] = GAIN_TILES;
        let (bx, by) = (width.div_ceil(GAIN_BLOCK), height.div_ceil(GAIN_BLOCK));
        let (tw, th) = (width as f64 / tx as f64, height as f64 / ty as f64);
        let mut out = Vec::with_capacity(bx * by);
        for j in 0..by {
            let y = (j * GAIN_BLOCK) as f64 + 0.5 * GAIN_BLOCK as f64;
            let v = (y / th - 0.5).clamp(0.0, (ty - 1) as f64);
            let v0 = (v.floor() as usize).min(ty - 2);
            let fv = v - v0 as f64;
            for i in 0..bx {
                let x = (i * GAIN_BLOCK) as f64 + 0.5 * GAIN_BLOCK as f64;
                let u = (x / tw - 0.5).clamp(0.0, (tx - 1) as f64);
                let u0 = (u.floor() as usize).min(tx - 2);
                let fu = u - u0 as f64;
                let at = |a: usize, b: usize| tiles[b * tx + a];
                let g = [0, 1, 2].map(|c| {
                    let top = at(u0, v0)[c] * (1.0 - fu) + at(u0 + 1, v0)[c] * fu;
                    let bottom = at(u0, v0 + 1)[c] * (1.0 - fu) + at(u0 + 1, v0 + 1)[c] * fu;
                    top * (1.0 - fv) + bottom * fv
                });
                out.push(fixed(g));
            }
        }
        Some(out)
    }
}

/// A gain in fixed point (256 = 1).
fn fixed(gain: [f64; 3]) -> [u32; 3] {
    gain.map(|g| (g * 256.0).round().clamp(0.0, 65_535.0) as u32)
}

/// The grid step giving about [`SAMPLES`] samples of a `width` x `height` image.
fn grid_step(width: usize, height: usize) -> usize {
    (((width * height) as f64 / SAMPLES as f64).sqrt().floor() as usize).max(1)
}

/// The per-channel median of `frame / background` (the background's content moved by `shift`,
/// edges repeated) over the grid, each snapped to 1 when within
/// [`GAIN_TOLERANCE`]; 1 for a channel without enough bright samples. And the same per tile of
/// [`GAIN_TILES`] (a channel with fewer than [`MIN_TILE_SAMPLES`] takes the whole image's),
/// if some tile's differs from the whole image's by more than [`REGIONAL_TOLERANCE`].
#[allow(clippy::type_complexity)]
fn gain(
    frame: &[u8],
    background: &[u8],
    width: usize,
    height: usize,
    (dx, dy): (i32, i32),
) -> ([f64; 3], Option<[[f64; 3]; GAIN_TILES[0] * GAIN_TILES[1]]>) {
    let step = grid_step(width, height);
    let (w, h) = (width as i64, height as i64);
    let [tx, ty] = GAIN_TILES;
    let mut ratios: Vec<[Vec<f32>; 3]> = (0..tx * ty).map(|_| Default::default()).collect();
    for y in (0..height).step_by(step) {
        let row = (y * ty / height.max(1)).min(ty - 1) * tx;
        let sy = (y as i64 - i64::from(dy)).clamp(0, h - 1) as usize;
        for x in (0..width).step_by(step) {
            let tile = &mut ratios[row + (x * tx / width.max(1)).min(tx - 1)];
            let sx = (x as i64 - i64::from(dx)).clamp(0, w - 1) as usize;
            let (i, j) = (3 * (y * width + x), 3 * (sy * width + sx));
            for (c, r) in tile.iter_mut().enumerate() {
                let (f, b) = (frame[i + c], background[j + c]);
                if f >= DARK && b >= DARK && f < 255 && b < 255 {
                    r.push(f32::from(f) / f32::from(b));
                }
            }
        }
    }
    let median = |r: &mut Vec<f32>| {
        let mid = r.len() / 2;
        f64::from(*r.select_nth_unstable_by(mid, f32::total_cmp).1)
    };
    let whole = [0, 1, 2].map(|c| {
        let mut all: Vec<f32> = ratios.iter().flat_map(|t| t[c].iter().copied()).collect();
        if all.len() < 100 {
            return 1.0;
        }
        let g = median(&mut all);
        if (g - 1.0).abs() <= GAIN_TOLERANCE {
            1.0
        } else {
            g
        }
    });
    let mut tiles = [[1.0; 3]; GAIN_TILES[0] * GAIN_TILES[1]];
    let mut regional = false;
    for (tile, r) in tiles.iter_mut().zip(&mut ratios) {
        for c in 0..3 {
            tile[c] = if r[c].len() >= MIN_TILE_SAMPLES {
                median(&mut r[c])
            } else {
                whole[c]
            };
            regional |= (tile[c] - whole[c]).abs() > REGIONAL_TOLERANCE;
        }
    }
    (whole, regional.then_some(tiles))
}

/// The truncated L1 cost of matching `frame` with the background moved by `(dx, dy)` and scaled
/// by `gain` (fixed point), over the grid (inside the margin `m` that every shift keeps in the
/// image).
#[allow(clippy::too_many_arguments)]
fn cost(
    frame: &[u8],
    background: &[u8],
    width: usize,
    height: usize,
    g: [u32; 3],
    (dx, dy): (i32, i32),
    m: usize,
    step: usize,
) -> u64 {
    let mut total = 0u64;
    for y in (m..height - m).step_by(step) {
        let sy = (y as i64 - i64::from(dy)) as usize;
        for x in (m..width - m).step_by(step) {
            let sx = (x as i64 - i64::from(dx)) as usize;
            let i = 3 * (y * width + x);
            let j = 3 * (sy * width + sx);
            let mut d = 0u32;
            for c in 0..3 {
                let b = scale(background[j + c], g[c]);
                d += u32::from(frame[i + c].abs_diff(b));
            }
            total += u64::from(d.min(CAP));
        }
    }
    total
}

/// The registration of `background` to `frame` (same size), shifts within ±`max_shift_px`.
pub fn register(frame: ImageRef<'_>, background: &RgbImage, max_shift_px: u32) -> Registration {
    let (w, h) = (frame.width as usize, frame.height as usize);
    let (gain, regional_gain) = gain(frame.data, &background.data, w, h, (0, 0));
    let s = max_shift_px as i32;
    let m = max_shift_px as usize;
    if s == 0 || w <= 2 * m + 1 || h <= 2 * m + 1 {
        return Registration {
            shift_px: [0, 0],
            gain,
            regional_gain,
        };
    }
    // Every shift on a grid twice as sparse, then the few best and no shift on the full grid.
    let step = grid_step(w, h);
    let g = fixed(gain);
    let at = |d, step| cost(frame.data, &background.data, w, h, g, d, m, step);
    let mut coarse: Vec<((i32, i32), u64)> = (-s..=s)
        .flat_map(|dy| (-s..=s).map(move |dx| (dx, dy)))
        .map(|d| (d, at(d, 2 * step)))
        .collect();
    coarse.sort_by_key(|&((dx, dy), c)| (c, dx.abs() + dy.abs()));
    let unshifted = at((0, 0), step);
    let mut best: ((i32, i32), u64) = ((0, 0), unshifted);
    for &(d, _) in coarse.iter().take(REFINED) {
        if d == (0, 0) {
            continue;
        }
        let c = at(d, step);
        let closer = d.0.abs() + d.1.abs() < best.0.0.abs() + best.0.1.abs();
        if c < best.1 || (c == best.1 && closer) {
            best = (d, c);
        }
    }
    let shift = if (best.1 as f64) <= (1.0 - SHIFT_MARGIN) * unshifted as f64 {
        best.0
    } else {
        (0, 0)
    };
    // The gains again with the background aligned: a region's gain is misestimated where its
    // texture does not line up.
    let (gain, regional_gain) = if shift == (0, 0) {
        (gain, regional_gain)
    } else {
        self::gain(frame.data, &background.data, w, h, shift)
    };
    Registration {
        shift_px: [shift.0, shift.1],
        gain,
        regional_gain,
    }
}

/// `background` moved by the registration's shift (edges repeated) and scaled by its gain (the
/// segmentation samples the same lazily, through its difference sampler).
#[cfg(test)]
pub fn apply(background: &RgbImage, r: &Registration) -> Vec<u8> {
    let (w, h) = (background.width as usize, background.height as usize);
    let blocks = r.block_gains(w, h);
    let moved = Difference::registered(&background.data, &background.data, w, h, r)
        .with_block_gains(blocks.as_deref());
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .flat_map(|(x, y)| moved.background_at(x, y))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A textured image: smooth blobs and sharp lines, different per channel.
    fn texture(w: usize, h: usize) -> RgbImage {
        let mut data = vec![0u8; w * h * 3];
        for y in 0..h {
            for x in 0..w {
                let (fx, fy) = (x as f64, y as f64);
                let base = 120.0 + 40.0 * (fx / 13.0).sin() * (fy / 17.0).cos();
                let line = if (x + 2 * y) % 37 < 2 { -60.0 } else { 0.0 };
                let i = 3 * (y * w + x);
                data[i] = (base + line).clamp(0.0, 255.0) as u8;
                data[i + 1] = (base * 0.8 + line + 10.0).clamp(0.0, 255.0) as u8;
                data[i + 2] = (base * 0.6 + line + 30.0).clamp(0.0, 255.0) as u8;
            }
        }
        RgbImage {
            width: w as u32,
            height: h as u32,
            data,
        }
    }

    #[test]
    fn a_shift_and_a_gain_are_recovered_and_undone() {
        let bg = texture(200, 120);
        for (shift, gain) in [([2, -3], 1.15), ([-4, 1], 0.9), ([0, 0], 1.0)] {
            let truth = Registration {
                shift_px: shift,
                gain: [gain; 3],
                regional_gain: None,
            };
            let mut frame = apply(&bg, &truth);
            // A dark "robot" across a fifth of the frame does not move the estimate.
            for y in 50..60 {
                for x in 20..180 {
                    frame[3 * (y * 200 + x)..3 * (y * 200 + x) + 3].copy_from_slice(&[20, 20, 20]);
                }
            }
            let view = ImageRef::new(200, 120, &frame).unwrap();
            let r = register(view, &bg, 4);
            assert_eq!(r.shift_px, shift, "{r:?}");
            for g in r.gain {
                assert!((g - gain).abs() < 0.02, "{r:?}");
            }
            assert_eq!(r.is_identity(), shift == [0, 0] && gain == 1.0);
            assert_eq!(r.regional_gain, None, "one gain over the whole image");
            // The aligned background matches the frame away from the robot and the edges.
            let aligned = apply(&bg, &r);
            let (mut worst, mut n) = (0u8, 0);
            for y in 8..112 {
                for x in 8..192 {
                    if (48..62).contains(&y) {
                        continue;
                    }
                    let i = 3 * (y * 200 + x);
                    for c in 0..3 {
                        worst = worst.max(frame[i + c].abs_diff(aligned[i + c]));
                    }
                    n += 1;
                }
            }
            assert!(n > 10_000 && worst <= 5, "{shift:?} {gain}: {worst}");
        }
    }

    #[test]
    fn light_changed_over_part_of_the_scene_is_undone_region_by_region() {
        let (w, h) = (320, 192);
        let bg = texture(w, h);
        // The frame 5 % darker than the background at the left edge, 35 % brighter at the
        // right, and shifted by (1, 2).
        let moved = apply(
            &bg,
            &Registration {
                shift_px: [1, 2],
                ..Registration::IDENTITY
            },
        );
        let mut frame = moved.clone();
        for (k, v) in frame.iter_mut().enumerate() {
            let x = (k / 3) % w;
            let g = 0.95 + 0.4 * x as f64 / (w - 1) as f64;
            *v = (f64::from(*v) * g).round().min(255.0) as u8;
        }
        let view = ImageRef::new(w as u32, h as u32, &frame).unwrap();
        let r = register(view, &bg, 4);
        assert_eq!(r.shift_px, [1, 2], "{r:?}");
        let tiles = r.regional_gain.expect("a regional gain");
        // Each tile's gain is the ramp's at its centre (the texture's channels saturate
        // nowhere).
        for (k, t) in tiles.iter().enumerate() {
            let cx = ((k % GAIN_TILES[0]) as f64 + 0.5) / GAIN_TILES[0] as f64;
            for g in t {
                assert!((g - (0.95 + 0.4 * cx)).abs() < 0.02, "{k}: {t:?}");
            }
        }
        // Aligned by tile, the background matches the frame far better than by one gain.
        let mean_error = |r: &Registration| {
            let aligned = apply(&bg, r);
            let (mut sum, mut n) = (0u64, 0u64);
            for y in 8..h - 8 {
                for x in 8..w - 8 {
                    let i = 3 * (y * w + x);
                    for c in 0..3 {
                        sum += u64::from(frame[i + c].abs_diff(aligned[i + c]));
                        n += 1;
                    }
                }
            }
            sum as f64 / n as f64
        };
        let regional = mean_error(&r);
        let single = mean_error(&Registration {
            regional_gain: None,
            ..r
        });
        assert!(
            regional < 2.0 && single > 3.0 * regional,
            "{regional} {single}"
        );
    }

    #[test]
    fn a_flat_background_is_not_shifted_and_no_shift_is_the_identity() {
        let flat = RgbImage {
            width: 100,
            height: 80,
            data: vec![128; 100 * 80 * 3],
        };
        let view = ImageRef::new(100, 80, &flat.data).unwrap();
        let r = register(view, &flat, 4);
        assert!(r.is_identity(), "{r:?}");
        assert_eq!(apply(&flat, &Registration::IDENTITY), flat.data);
        // Registration disabled: only the gain.
        let bright: Vec<u8> = flat.data.iter().map(|&v| v + 26).collect();
        let view = ImageRef::new(100, 80, &bright).unwrap();
        let r = register(view, &flat, 0);
        assert_eq!(r.shift_px, [0, 0]);
        assert!((r.gain[0] - 154.0 / 128.0).abs() < 1e-6, "{r:?}");
    }
}
