//! The background model of a camera: an RGB image of the scene without the robot, either a
//! given image or the per-pixel median of frames taken before the robot moved. Also the
//! difference measure the segmentation thresholds: half the sum of the absolute channel
//! differences, saturated at 255, scaled down where the frame is the background under other
//! light (`shadow.rs`).

use rayon::prelude::*;

use crate::error::{AnalyzeError, Result};
use crate::image_io::{ImageRef, RgbImage};

/// Most frames a median is taken over (evenly spread among those given).
pub const MAX_MEDIAN_FRAMES: usize = 31;

/// A camera's background (8-bit RGB, row-major).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Background {
    image: RgbImage,
    frames: usize,
}

impl Background {
    /// A given background image.
    pub fn from_image(image: RgbImage) -> Self {
        Self { image, frames: 1 }
    }

    /// The per-pixel, per-channel median of `frames` (at most [`MAX_MEDIAN_FRAMES`], evenly
    /// spread, are used; for an even count the lower middle value).
    ///
    /// # Errors
    ///
    /// [`AnalyzeError::Image`] (`background`) for no frames,
    /// [`AnalyzeError::SizeMismatch`] if the frames differ in size.
    pub fn median(frames: &[ImageRef<'_>]) -> Result<Self> {
        let first = frames.first().ok_or_else(|| AnalyzeError::Image {
            name: "background".into(),
            reason: "no frames to take the median of".into(),
        })?;
        for f in frames {
            if (f.width, f.height) != (first.width, first.height) {
                return Err(AnalyzeError::SizeMismatch {
                    what: "background frame".into(),
                    width: first.width,
                    height: first.height,
                    found_width: f.width,
                    found_height: f.height,
                });
            }
        }
        let used: Vec<&[u8]> = if frames.len() <= MAX_MEDIAN_FRAMES {
            frames.iter().map(|f| f.data).collect()
        } else {
            (0..MAX_MEDIAN_FRAMES)
                .map(|k| frames[k * (frames.len() - 1) / (MAX_MEDIAN_FRAMES - 1)].data)
                .collect()
        };
        let n = used.len();
        let mut data = vec![0u8; first.data.len()];
        const CHUNK: usize = 1 << 14;
        data.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
            let start = c * CHUNK;
            let mut values = [0u8; MAX_MEDIAN_FRAMES];
            for (k, o) in out.iter_mut().enumerate() {
                for (v, f) in values.iter_mut().zip(&used) {
                    *v = f[start + k];
                }
                let (_, median, _) = values[..n].select_nth_unstable((n - 1) / 2);
                *o = *median;
            }
        });
        Ok(Self {
            image: RgbImage {
                width: first.width,
                height: first.height,
                data,
            },
            frames: n,
        })
    }

    /// Width (px).
    pub fn width(&self) -> u32 {
        self.image.width
    }

    /// Height (px).
    pub fn height(&self) -> u32 {
        self.image.height
    }

    /// How many frames the median was taken over (1 for a given image).
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The background image.
    pub fn image(&self) -> &RgbImage {
        &self.image
    }

    /// Checks that `image` has the background's size.
    ///
    /// # Errors
    ///
    /// [`AnalyzeError::SizeMismatch`] otherwise.
    pub fn check_size(&self, image: &ImageRef<'_>) -> Result<()> {
        if (image.width, image.height) != (self.image.width, self.image.height) {
            return Err(AnalyzeError::SizeMismatch {
                what: "image against the background".into(),
                width: self.image.width,
                height: self.image.height,
                found_width: image.width,
                found_height: image.height,
            });
        }
        Ok(())
    }
}

/// The difference of two RGB pixels: half the sum of the absolute channel differences,
/// saturated at 255.
#[inline]
pub(crate) fn plain_difference(a: &[u8], b: &[u8]) -> u8 {
    let s = u16::from(a[0].abs_diff(b[0]))
        + u16::from(a[1].abs_diff(b[1]))
        + u16::from(a[2].abs_diff(b[2]));
    (s / 2).min(255) as u8
}

/// Differences below this are not looked at for shadows (noise; below any threshold).
const SHADOW_CHECK_FROM: u8 = 8;

/// The difference of frame pixel `a` from background pixel `b` as the segmentation thresholds
/// it, given the plain difference `d` and `plain_near(n)`, whether the pixel `n` of those
/// within [`RESCUE_PX`] along rows and columns (see [`Difference::neighbour`]) is
/// `shadow::plainly_not_light` (`None` outside the image): `d` scaled by `shadow::kept`, and
/// kept whole near a pixel that is plainly not light. The tube's anti-aliased edge, a blend of
/// grey and the background's colour, looks like light by its colour alone; it borders the
/// tube's grey core.
#[inline]
fn shadowed_difference(
    a: &[u8],
    b: &[u8],
    d: u8,
    plain_near: impl Fn(usize) -> Option<bool>,
) -> u8 {
    if d < SHADOW_CHECK_FROM {
        return d;
    }
    let k = super::shadow::kept(a, b);
    if k >= 1.0 || (0..4 * RESCUE_PX).any(|n| plain_near(n) == Some(true)) {
        return d;
    }
    (f32::from(d) * k).round() as u8
}

/// The directions (dx, dy) along which `plain_near` looks, in the order it takes them.
const NEIGHBOURS: [[i64; 2]; 4] = [[-1, 0], [1, 0], [0, -1], [0, 1]];

/// How far (px, along rows and columns) from a pixel that is plainly not light a pixel is
/// kept whole. At 1 the tube's last few px, whose colour JPEG has smeared with the
/// background's, are taken for a shadow: on the bundled `target1.mcap` a tip then runs 4 px
/// along the highlight past the end, and 4 of 1000 random bench configurations end more than
/// 1.5 px off (1 at 2). At 3 the shadow folds of the hard cases closest to the tube are kept
/// and pull the centerline (73 of 100 traced whole, against 96 to 100 at 2).
pub(crate) const RESCUE_PX: usize = 2;

/// `v` scaled by the fixed-point gain `g` (256 = 1), rounded, saturated at 255.
#[inline]
pub(crate) fn scale(v: u8, g: u32) -> u8 {
    ((u32::from(v) * g + 128) >> 8).min(255) as u8
}

/// The difference image sampler at full resolution (computed on demand, never stored whole),
/// against the background registered to the frame: its content moved by `shift` (edges
/// repeated) and each channel scaled by `gain` (fixed point, 256 = 1).
#[derive(Clone, Copy)]
pub(crate) struct Difference<'a> {
    pub image: &'a [u8],
    pub background: &'a [u8],
    pub width: usize,
    pub height: usize,
    pub shift: [i64; 2],
    pub gain: [u32; 3],
    /// A gain per [`super::register::GAIN_BLOCK`] block (row by row) instead of `gain`.
    pub block_gain: Option<&'a [[u32; 3]]>,
}

impl<'a> Difference<'a> {
    /// `image` against `background` as it is.
    pub fn plain(image: &'a [u8], background: &'a [u8], width: usize, height: usize) -> Self {
        Self {
            image,
            background,
            width,
            height,
            shift: [0, 0],
            gain: [256; 3],
            block_gain: None,
        }
    }

    /// `image` against `background` registered to it by `r`.
    pub fn registered(
        image: &'a [u8],
        background: &'a [u8],
        width: usize,
        height: usize,
        r: &super::Registration,
    ) -> Self {
        Self {
            shift: r.shift_px.map(i64::from),
            gain: r.gain_fixed(),
            ..Self::plain(image, background, width, height)
        }
    }

    /// With a gain per block (`Registration::block_gains` of the same size), used instead
    /// of the one gain.
    pub fn with_block_gains(self, blocks: Option<&'a [[u32; 3]]>) -> Self {
        Self {
            block_gain: blocks,
            ..self
        }
    }

    /// Whether the background is used as it is (the fast path).
    #[inline]
    pub fn is_plain(&self) -> bool {
        self.shift == [0, 0] && self.gain == [256; 3] && self.block_gain.is_none()
    }

    /// The gain at column `x`, row `y`.
    #[inline]
    fn gain_at(&self, x: usize, y: usize) -> [u32; 3] {
        use super::register::GAIN_BLOCK;
        match self.block_gain {
            Some(b) => b[(y / GAIN_BLOCK) * self.width.div_ceil(GAIN_BLOCK) + x / GAIN_BLOCK],
            None => self.gain,
        }
    }

    /// The registered background's pixel at column `x`, row `y`.
    #[inline]
    pub fn background_at(&self, x: usize, y: usize) -> [u8; 3] {
        let (w, h) = (self.width as i64, self.height as i64);
        let sx = (x as i64 - self.shift[0]).clamp(0, w - 1) as usize;
        let sy = (y as i64 - self.shift[1]).clamp(0, h - 1) as usize;
        let j = 3 * (sy * self.width + sx);
        let g = self.gain_at(x, y);
        [
            scale(self.background[j], g[0]),
            scale(self.background[j + 1], g[1]),
            scale(self.background[j + 2], g[2]),
        ]
    }

    /// The frame's pixel at column `x`, row `y`.
    #[inline]
    fn image_at(&self, x: usize, y: usize) -> &'a [u8] {
        let i = 3 * (y * self.width + x);
        &self.image[i..i + 3]
    }

    /// The pixel `n / 4 + 1` px from (x, y) in the direction `NEIGHBOURS[n % 4]`, if it is in
    /// the image.
    #[inline]
    fn neighbour(&self, x: usize, y: usize, n: usize) -> Option<(usize, usize)> {
        let [dx, dy] = NEIGHBOURS[n % 4];
        let r = (n / 4 + 1) as i64;
        let (dx, dy) = (dx * r, dy * r);
        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
        (nx >= 0 && ny >= 0 && (nx as usize) < self.width && (ny as usize) < self.height)
            .then_some((nx as usize, ny as usize))
    }

    /// The difference at column `x`, row `y`: the plain difference of frame and registered
    /// background, scaled down where they differ by light alone (`shadowed_difference`).
    #[inline]
    pub fn at(&self, x: usize, y: usize) -> u8 {
        let i = 3 * (y * self.width + x);
        let a = &self.image[i..i + 3];
        if self.is_plain() {
            let b = &self.background[i..i + 3];
            self.plain_at(x, y, a, b, plain_difference(a, b))
        } else {
            let b = self.background_at(x, y);
            self.registered_at(x, y, a, &b, plain_difference(a, &b))
        }
    }

    /// [`Difference::at`] against the registered background, given the frame's pixel `a`, the
    /// registered background's `b` and their plain difference `d`.
    #[inline]
    fn registered_at(&self, x: usize, y: usize, a: &[u8], b: &[u8], d: u8) -> u8 {
        shadowed_difference(a, b, d, |n| {
            self.neighbour(x, y, n).map(|(nx, ny)| {
                super::shadow::plainly_not_light(self.image_at(nx, ny), &self.background_at(nx, ny))
            })
        })
    }

    /// [`Difference::at`] on the fast path (the background as it is), given the frame's pixel
    /// `a`, the background's `b` and their plain difference `d`.
    #[inline]
    fn plain_at(&self, x: usize, y: usize, a: &[u8], b: &[u8], d: u8) -> u8 {
        shadowed_difference(a, b, d, |n| {
            self.neighbour(x, y, n).map(|(nx, ny)| {
                let j = 3 * (ny * self.width + nx);
                super::shadow::plainly_not_light(&self.image[j..j + 3], &self.background[j..j + 3])
            })
        })
    }

    /// Bilinear interpolation at (x, y) in the pixel-centre convention; `None` outside the
    /// image's pixel centres. (Reference for [`CachedDifference::sample`].)
    #[cfg(test)]
    pub fn sample(&self, x: f64, y: f64) -> Option<f64> {
        if !(x >= 0.0 && y >= 0.0) {
            return None;
        }
        let (x0, y0) = (x as usize, y as usize);
        if x0 + 1 >= self.width || y0 + 1 >= self.height {
            return None;
        }
        let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let a = f32::from(self.at(x0, y0));
        let b = f32::from(self.at(x0 + 1, y0));
        let c = f32::from(self.at(x0, y0 + 1));
        let d = f32::from(self.at(x0 + 1, y0 + 1));
        let top = a + (b - a) * fx;
        let bottom = c + (d - c) * fx;
        Some(f64::from(top + (bottom - top) * fy))
    }
}

/// Side of the blocks [`CachedDifference`] computes at a time (px).
const BLOCK: usize = super::register::GAIN_BLOCK;

/// The difference image computed lazily, a 16x16 block at a time, into a byte buffer: probes
/// across the tube revisit the same pixels many times, and one byte per pixel instead of six
/// keeps them in cache.
pub(crate) struct CachedDifference<'a> {
    diff: Difference<'a>,
    values: Vec<u8>,
    done: Vec<bool>,
    blocks_x: usize,
}

impl<'a> CachedDifference<'a> {
    pub fn new(diff: Difference<'a>) -> Self {
        let blocks_x = diff.width.div_ceil(BLOCK);
        let blocks_y = diff.height.div_ceil(BLOCK);
        Self {
            diff,
            // Zeroed allocations of this size are mapped lazily: untouched pages cost nothing.
            values: vec![0; diff.width * diff.height],
            done: vec![false; blocks_x * blocks_y],
            blocks_x,
        }
    }

    /// The image's width (px).
    pub fn width(&self) -> usize {
        self.diff.width
    }

    /// The image's height (px).
    pub fn height(&self) -> usize {
        self.diff.height
    }

    #[inline]
    fn ensure(&mut self, bx: usize, by: usize) {
        let k = by * self.blocks_x + bx;
        if self.done[k] {
            return;
        }
        self.done[k] = true;
        let d = &self.diff;
        let (x0, y0) = (bx * BLOCK, by * BLOCK);
        let (x1, y1) = ((x0 + BLOCK).min(d.width), (y0 + BLOCK).min(d.height));
        if !d.is_plain() {
            // The registered background read row by row (its source row clamped once per
            // row), with one gain for the block (the cache's blocks are the gain's).
            let (w, h) = (d.width as i64, d.height as i64);
            let g = d.gain_at(x0, y0);
            for y in y0..y1 {
                let sy = (y as i64 - d.shift[1]).clamp(0, h - 1) as usize;
                let src = &d.background[3 * sy * d.width..3 * (sy + 1) * d.width];
                let row = y * d.width;
                let img = &d.image[(row + x0) * 3..(row + x1) * 3];
                let out = &mut self.values[row + x0..row + x1];
                for (x, (o, a)) in (x0..).zip(out.iter_mut().zip(img.chunks_exact(3))) {
                    let sx = (x as i64 - d.shift[0]).clamp(0, w - 1) as usize;
                    let b = &src[3 * sx..3 * sx + 3];
                    let b = [scale(b[0], g[0]), scale(b[1], g[1]), scale(b[2], g[2])];
                    *o = d.registered_at(x, y, a, &b, plain_difference(a, &b));
                }
            }
            return;
        }
        for y in y0..y1 {
            let row = y * d.width;
            let img = &d.image[(row + x0) * 3..(row + x1) * 3];
            let bg = &d.background[(row + x0) * 3..(row + x1) * 3];
            let out = &mut self.values[row + x0..row + x1];
            for (x, ((o, a), b)) in (x0..).zip(
                out.iter_mut()
                    .zip(img.chunks_exact(3))
                    .zip(bg.chunks_exact(3)),
            ) {
                *o = d.plain_at(x, y, a, b, plain_difference(a, b));
            }
        }
    }

    /// Bilinear interpolation at (x, y) in the pixel-centre convention; `None` outside the
    /// image's pixel centres.
    #[inline]
    pub fn sample(&mut self, x: f64, y: f64) -> Option<f64> {
        if !(x >= 0.0 && y >= 0.0) {
            return None;
        }
        let (x0, y0) = (x as usize, y as usize);
        let w = self.diff.width;
        if x0 + 1 >= w || y0 + 1 >= self.diff.height {
            return None;
        }
        let (bx0, by0) = (x0 / BLOCK, y0 / BLOCK);
        let (bx1, by1) = ((x0 + 1) / BLOCK, (y0 + 1) / BLOCK);
        self.ensure(bx0, by0);
        if bx1 != bx0 {
            self.ensure(bx1, by0);
        }
        if by1 != by0 {
            self.ensure(bx0, by1);
            if bx1 != bx0 {
                self.ensure(bx1, by1);
            }
        }
        let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let i = y0 * w + x0;
        let top = &self.values[i..i + 2];
        let bottom = &self.values[i + w..i + w + 2];
        let (a, b) = (f32::from(top[0]), f32::from(top[1]));
        let (c, d) = (f32::from(bottom[0]), f32::from(bottom[1]));
        let t = a + (b - a) * fx;
        let u = c + (d - c) * fx;
        Some(f64::from(t + (u - t) * fy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_ignores_a_frame_that_differs() {
        let a = vec![10u8; 12];
        let b = vec![12u8; 12];
        let mut c = vec![11u8; 12];
        c[4] = 250;
        let frames = [
            ImageRef::new(2, 2, &a).unwrap(),
            ImageRef::new(2, 2, &c).unwrap(),
            ImageRef::new(2, 2, &b).unwrap(),
        ];
        let bg = Background::median(&frames).unwrap();
        assert_eq!(bg.image().data[4], 12);
        assert_eq!(bg.image().data[0], 11);
        assert_eq!(bg.frames(), 3);
        let small = vec![0u8; 3];
        let frames = [frames[0], ImageRef::new(1, 1, &small).unwrap()];
        assert!(Background::median(&frames).is_err());
        assert!(Background::median(&[]).is_err());
    }

    #[test]
    fn the_cache_interpolates_like_the_direct_sampler() {
        let (w, h) = (40usize, 23usize);
        let img: Vec<u8> = (0..w * h * 3).map(|i| (i * 37 % 251) as u8).collect();
        let bg: Vec<u8> = (0..w * h * 3).map(|i| (i * 11 % 241) as u8).collect();
        let plain = Difference::plain(&img, &bg, w, h);
        let moved = Difference {
            shift: [2, -1],
            gain: [300, 256, 200],
            ..plain
        };
        for diff in [plain, moved] {
            let mut cache = CachedDifference::new(diff);
            for k in 0..500 {
                let (x, y) = ((k * 7 % 400) as f64 / 10.0, (k * 13 % 230) as f64 / 10.0);
                let (a, b) = (diff.sample(x, y), cache.sample(x, y));
                match (a, b) {
                    (Some(a), Some(b)) => assert!((a - b).abs() < 1e-3, "{x} {y}: {a} {b}"),
                    (None, None) => {}
                    _ => panic!("{x} {y}: {a:?} {b:?}"),
                }
            }
            assert_eq!(cache.sample(-0.1, 3.0), None);
            assert_eq!(cache.sample(39.0, 3.0), None);
        }
        // The moved background: pixel (5, 5) of the frame against (3, 6) of the background.
        let i = 3 * (5 * w + 5);
        let j = 3 * (6 * w + 3);
        let scaled = [
            ((u32::from(bg[j]) * 300 + 128) >> 8).min(255) as u8,
            bg[j + 1],
            ((u32::from(bg[j + 2]) * 200 + 128) >> 8) as u8,
        ];
        let plain = plain_difference(&img[i..i + 3], &scaled);
        let k = super::super::shadow::kept(&img[i..i + 3], &scaled);
        assert!(moved.at(5, 5) >= (f32::from(plain) * k).round() as u8);
        assert!(moved.at(5, 5) <= plain);
    }

    #[test]
    fn difference_is_half_the_channel_sum() {
        let one = |a: [u8; 3], b: [u8; 3]| Difference::plain(&a, &b, 1, 1).at(0, 0);
        assert_eq!(one([0, 0, 0], [10, 20, 30]), 30);
        assert_eq!(one([255, 255, 255], [0, 0, 0]), 255);
        // A shadow on a coloured background is not a difference; a grey tube on it is.
        assert_eq!(plain_difference(&[100, 75, 70], &[200, 150, 140]), 122);
        assert_eq!(one([100, 75, 70], [200, 150, 140]), 0);
        assert_eq!(one([100, 100, 100], [200, 150, 140]), 95);
    }

    #[test]
    fn a_shadow_pixel_near_a_grey_one_is_kept_and_a_shadow_region_is_not() {
        // A row of pink: a shadow 9 px wide, and a grey pixel at its right end.
        let pink = [200u8, 150, 140];
        let shade = [110u8, 82, 77];
        let mut frame: Vec<u8> = (0..12).flat_map(|_| pink).collect();
        for x in 1..10 {
            frame[3 * x..3 * x + 3].copy_from_slice(&shade);
        }
        frame[30..33].copy_from_slice(&[120, 120, 120]);
        let background: Vec<u8> = (0..12).flat_map(|_| pink).collect();
        let d = Difference::plain(&frame, &background, 12, 1);
        for x in 1..10 - RESCUE_PX {
            assert_eq!(d.at(x, 0), 0, "{x}");
        }
        // Within RESCUE_PX of the grey pixel: kept whole.
        for x in 10 - RESCUE_PX..10 {
            assert_eq!(d.at(x, 0), plain_difference(&shade, &pink), "{x}");
        }
        assert_eq!(d.at(10, 0), plain_difference(&[120, 120, 120], &pink));
        // The cached sampler agrees.
        let mut cache = CachedDifference::new(d);
        assert_eq!(cache.sample(3.0, 0.0), None);
        let moved = Difference {
            gain: [257, 256, 256],
            ..d
        };
        assert_eq!(moved.at(4, 0), 0);
    }
}
