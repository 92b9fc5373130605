//! Test frames that reproduce, on the bench's renderer, the ways real photographs defeated the
//! segmenter (issue 13): the tube crossing a black band or a band of its own colour, a
//! background that already holds the base of the robot, a faint 2 px distal tube over a dotted
//! white board ending on a dot, shadow folds beside the tube, a background shifted by a few
//! pixels with another exposure, no background at all, a dark object at the image border, and
//! a background lit unevenly against the frame.
//!
//! Each case is composited from the bench's clean renders: the robot's pixels are those where
//! the frame with the robot differs from the one without, the scene's additions are painted
//! behind them (in the background frames too where they are part of the scene), then pixel
//! noise and JPEG as the camera has. The true centerline is the projected backbone (extended by
//! the faint tube where there is one). Used by `examples/segment_sweep.rs --mode`.
#![allow(dead_code)]

use ctr_analyze::{Background, BaseHint, ImageBorder, RgbImage, Segmentation};
use ctr_bench::{RgbFrame, Scene, SimCamera};
use ctr_rng::Rng;
use nalgebra::Vector3;

use crate::common::{base_hint, max_distance, robot, truth};

/// A hard case is traced whole when every centerline point is within this of the true
/// centerline (px) ...
pub const TRACED_LINE_PX: f64 = 2.0;
/// ... and the tip within this of the true end (px).
pub const TRACED_TIP_PX: f64 = 5.0;

/// A way real frames differ from the bench's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hard {
    /// A black band (tape) 30-60 px wide across the middle of the tube, in the scene
    /// (background too).
    DarkBand,
    /// A band of the tube's own (median) colour, 30-60 px wide, across it, in the scene: inside
    /// it the tube cannot be told from the band (a gap in the evidence to bridge).
    OwnColourBand,
    /// The background frames already show the outer tube's first 15 mm.
    BaseInBackground,
    /// A 2 px light grey distal tube, 15 grey levels below a white board with black dots,
    /// ending on a dot.
    FaintTip,
    /// Soft dark shadow folds beside the tube, in the frame only.
    ShadowFolds,
    /// The background shifted by (2, -3) px and 15 % brighter than the frame.
    ShiftedBackground,
    /// No background frames.
    NoBackground,
    /// No background frames and no base given: where the robot enters is found in the frame
    /// alone; the frame turned as for [`Hard::DarkBorderObject`].
    BareFrame,
    /// The background 5 % darker than the frame at one side and 35 % brighter at the other,
    /// evenly across (the light over part of the scene changed between them).
    UnevenExposure,
    /// A dark object at the border the robot enters from, apart from the robot, and no base
    /// given; the frame turned (one in four each: as rendered, mirrored, turned clockwise or
    /// anticlockwise) so that the robot enters from the left, right, top or bottom border.
    DarkBorderObject,
}

impl Hard {
    /// Every mode, in the order.
    pub const ALL: [Hard; 10] = [
        Hard::DarkBand,
        Hard::OwnColourBand,
        Hard::BaseInBackground,
        Hard::FaintTip,
        Hard::ShadowFolds,
        Hard::ShiftedBackground,
        Hard::NoBackground,
        Hard::DarkBorderObject,
        Hard::BareFrame,
        Hard::UnevenExposure,
    ];

    /// The mode's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Hard::DarkBand => "dark_band",
            Hard::OwnColourBand => "own_colour_band",
            Hard::BaseInBackground => "base_in_background",
            Hard::FaintTip => "faint_tip",
            Hard::ShadowFolds => "shadow_folds",
            Hard::ShiftedBackground => "shifted_background",
            Hard::NoBackground => "no_background",
            Hard::DarkBorderObject => "dark_border_object",
            Hard::UnevenExposure => "uneven_exposure",
            Hard::BareFrame => "bare_frame",
        }
    }

    /// The mode called `name`.
    pub fn from_name(name: &str) -> Option<Hard> {
        Hard::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// One rendered case.
pub struct HardCase {
    /// The decoded JPEG frame.
    pub frame: RgbImage,
    /// The background (median of five frames of the scene without the robot), if the mode has
    /// one.
    pub background: Option<Background>,
    /// What the segmenter is told about the base.
    pub hint: BaseHint,
    /// The image border the robot enters from.
    pub entry: ImageBorder,
    /// The true centerline (px, base first).
    pub truth: Vec<[f64; 2]>,
    /// Where the tube is hidden (`own_colour_band`): the band's centre, unit normal (along
    /// the tube) and half-width (px).
    pub hidden: Option<([f64; 2], [f64; 2], f64)>,
}

/// How far (px) inside a hidden band's edges a measured point may lie: the probes at its
/// edge still see the tube beside it.
pub const BRIDGE_MARGIN_PX: f64 = 5.0;

/// How far (px) a bridged point may lie from the true centerline.
pub const BRIDGED_OFF_PX: f64 = 3.0;

impl HardCase {
    /// `(line, tip)` errors of a segmentation (px): the largest distance of its measured
    /// centerline points (those not in a bridged span, nor within [`TRACED_TIP_PX`] of the
    /// segmented tip, which the tip error judges) from the true centerline, and of its tip
    /// from the true end (infinite without a tip).
    pub fn errors(&self, s: &Segmentation) -> (f64, f64) {
        let near_tip = |p: &[f64; 2]| {
            s.tip
                .is_some_and(|t| (p[0] - t[0]).hypot(p[1] - t[1]) <= TRACED_TIP_PX)
        };
        let measured: Vec<[f64; 2]> = s
            .centerline
            .iter()
            .enumerate()
            .filter(|(i, p)| !s.bridged.iter().any(|b| b[0] <= *i && *i <= b[1]) && !near_tip(p))
            .map(|(_, p)| *p)
            .collect();
        let line = max_distance(&measured, &self.truth);
        let tip = match (s.tip, self.truth.last()) {
            (Some(t), Some(e)) => (t[0] - e[0]).hypot(t[1] - e[1]),
            _ => f64::INFINITY,
        };
        (line, tip)
    }

    /// Whether `s` traced the whole robot: status `ok`, the line within [`TRACED_LINE_PX`] and
    /// the tip within [`TRACED_TIP_PX`].
    pub fn traced_whole(&self, s: &Segmentation) -> bool {
        let (line, tip) = self.errors(s);
        s.is_ok() && line <= TRACED_LINE_PX && tip <= TRACED_TIP_PX && self.misbridged(s) == 0
    }

    /// The points of `s` that misstate the evidence: bridged points more than
    /// [`BRIDGED_OFF_PX`] from the true centerline (an interpolation that went wrong), and
    /// measured points (not bridged) deep inside a band that hides the tube (more than
    /// [`BRIDGE_MARGIN_PX`] inside its edges).
    pub fn misbridged(&self, s: &Segmentation) -> usize {
        let is_bridged = |i: usize| s.bridged.iter().any(|b| b[0] <= i && i <= b[1]);
        s.centerline
            .iter()
            .enumerate()
            .filter(|&(i, p)| {
                if is_bridged(i) {
                    max_distance(&[*p], &self.truth) > BRIDGED_OFF_PX
                } else {
                    self.hidden.is_some_and(|(c, n, half)| {
                        let along = (p[0] - c[0]) * n[0] + (p[1] - c[1]) * n[1];
                        along.abs() < half - BRIDGE_MARGIN_PX
                    })
                }
            })
            .count()
    }
}

/// A clean frame as a mutable RGB buffer.
struct Canvas {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl Canvas {
    fn of(frame: RgbFrame) -> Self {
        Self {
            width: frame.width,
            height: frame.height,
            data: frame.data,
        }
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height))
            .then(|| 3 * (y as usize * self.width as usize + x as usize))
    }

    /// Blend `colour` into the pixel at `(x, y)` with weight `w` in [0, 1].
    fn blend(&mut self, x: i64, y: i64, colour: [f64; 3], w: f64) {
        if let Some(i) = self.index(x, y) {
            for c in 0..3 {
                let v = f64::from(self.data[i + c]);
                self.data[i + c] = (v + (colour[c] - v) * w.clamp(0.0, 1.0)).round() as u8;
            }
        }
    }

    /// Scale every pixel by `gain`.
    /// Each pixel scaled by a gain from `left` at the left edge to `right` at the right one
    /// (rounded, saturated).
    fn gain_across(&mut self, left: f64, right: f64) {
        let w = self.width as usize;
        let span = (w.max(2) - 1) as f64;
        for (k, px) in self.data.chunks_exact_mut(3).enumerate() {
            let g = left + (right - left) * (k % w) as f64 / span;
            for v in px {
                *v = (f64::from(*v) * g).round().clamp(0.0, 255.0) as u8;
            }
        }
    }

    /// The image moved by `(dx, dy)` px (edges repeated).
    fn shifted(&self, dx: i64, dy: i64) -> Canvas {
        let mut out = Canvas {
            width: self.width,
            height: self.height,
            data: self.data.clone(),
        };
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        for y in 0..h {
            for x in 0..w {
                let sx = (x - dx).clamp(0, w - 1);
                let sy = (y - dy).clamp(0, h - 1);
                let (Some(d), Some(s)) = (out.index(x, y), self.index(sx, sy)) else {
                    continue;
                };
                out.data[d..d + 3].copy_from_slice(&self.data[s..s + 3]);
            }
        }
        out
    }

    /// Pixel noise (sigma grey levels) and the camera's JPEG, decoded.
    fn finish(mut self, rng: &mut Rng, sigma: f64, quality: u8) -> RgbImage {
        for v in &mut self.data {
            *v = (f64::from(*v) + sigma * rng.normal())
                .round()
                .clamp(0.0, 255.0) as u8;
        }
        let frame = RgbFrame {
            width: self.width,
            height: self.height,
            data: self.data,
        };
        let jpeg = frame.to_jpeg(quality, "hard").unwrap();
        RgbImage::decode("hard", &jpeg).unwrap()
    }
}

/// The pixels where `with` differs from `without` (the robot's, anti-aliased edges included).
fn robot_mask(with: &Canvas, without: &Canvas) -> Vec<bool> {
    with.data
        .chunks_exact(3)
        .zip(without.data.chunks_exact(3))
        .map(|(a, b)| a.iter().zip(b).any(|(x, y)| x.abs_diff(*y) > 2))
        .collect()
}

/// Paint `paint` onto `scene` (a clean frame) everywhere but at the robot's pixels: the
/// additions lie behind the robot.
fn behind(scene: &mut Canvas, mask: Option<&[bool]>, paint: &dyn Fn(&mut Canvas)) {
    let before = scene.data.clone();
    paint(scene);
    if let Some(mask) = mask {
        for (k, &m) in mask.iter().enumerate() {
            if m {
                scene.data[3 * k..3 * k + 3].copy_from_slice(&before[3 * k..3 * k + 3]);
            }
        }
    }
}

/// Distance from `p` to the segment `a`-`b`.
fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// The point at `fraction` of the polyline's length and the unit tangent there.
fn at_fraction(line: &[[f64; 2]], fraction: f64) -> ([f64; 2], [f64; 2]) {
    let lengths: Vec<f64> = line
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .collect();
    let total: f64 = lengths.iter().sum();
    let mut left = fraction * total;
    for (w, len) in line.windows(2).zip(&lengths) {
        if left <= *len && *len > 0.0 {
            let t = left / len;
            let p = [
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ];
            return (p, [(w[1][0] - w[0][0]) / len, (w[1][1] - w[0][1]) / len]);
        }
        left -= len;
    }
    let n = line.len();
    let (a, b) = (line[n - 2], line[n - 1]);
    let len = (b[0] - a[0]).hypot(b[1] - a[1]).max(1e-9);
    (b, [(b[0] - a[0]) / len, (b[1] - a[1]) / len])
}

/// A band `width_px` wide through `centre` across `tangent`, in `colour`.
fn band(canvas: &mut Canvas, centre: [f64; 2], tangent: [f64; 2], width_px: f64, colour: [f64; 3]) {
    for y in 0..i64::from(canvas.height) {
        for x in 0..i64::from(canvas.width) {
            let along = (x as f64 - centre[0]) * tangent[0] + (y as f64 - centre[1]) * tangent[1];
            let w = (0.5 * width_px + 0.5 - along.abs()).clamp(0.0, 1.0);
            if w > 0.0 {
                canvas.blend(x, y, colour, w);
            }
        }
    }
}

/// The median colour of the robot's pixels in a clean frame (per channel).
fn robot_colour(frame: &Canvas, mask: &[bool]) -> [f64; 3] {
    let mut channels: [Vec<u8>; 3] = Default::default();
    for (k, &m) in mask.iter().enumerate() {
        if m {
            for (c, v) in channels.iter_mut().enumerate() {
                v.push(frame.data[3 * k + c]);
            }
        }
    }
    channels.map(|mut v| {
        v.sort_unstable();
        v.get(v.len() / 2).map_or(128.0, |&x| f64::from(x))
    })
}

/// Render case `mode` of the robot at `q` (tube set 1) on `cam`, with its noise and the board,
/// band or shadow placement drawn from `seed`.
pub fn hard_case(mode: Hard, cam: &SimCamera, q: &[f64; 6], seed: u64) -> HardCase {
    let mut rng = Rng::new(seed, 13);
    let backbone = robot(q);
    let mut line = truth(cam, &backbone);
    let with = Canvas::of(cam.render_rgb(&Scene::Robot(backbone.clone())));
    let without = Canvas::of(cam.render_rgb(&Scene::NotInserted));
    let mask = robot_mask(&with, &without);
    let mut frame = with;
    // The background frames: the scene without the robot (or with its base), each with its own
    // noise.
    let mut bg_scene = without;
    let mut hint = base_hint(cam);
    let mut exposure = (1.0, 1.0);
    let mut background_shift = (0, 0);
    let mut with_background = true;
    let mut hidden = None;
    let mut turn = Turn::None;
    match mode {
        Hard::DarkBand | Hard::OwnColourBand => {
            let (centre, tangent) = at_fraction(&line, rng.range(0.35, 0.65));
            let colour = if mode == Hard::DarkBand {
                [18.0, 18.0, 20.0]
            } else {
                robot_colour(&frame, &mask)
            };
            let width = rng.range(30.0, 60.0);
            let paint = |c: &mut Canvas| band(c, centre, tangent, width, colour);
            // The dark band lies behind the tube; in a band of its own colour the tube cannot
            // be told from the band at all, as if hidden: painted over it too.
            let keep = (mode == Hard::DarkBand).then_some(mask.as_slice());
            if mode == Hard::OwnColourBand {
                hidden = Some((centre, tangent, 0.5 * width));
            }
            behind(&mut frame, keep, &paint);
            behind(&mut bg_scene, None, &paint);
        }
        Hard::BaseInBackground => {
            let base_q = [17.0, 16.0, 15.0, q[3], q[4], q[5]];
            bg_scene = Canvas::of(cam.render_rgb(&Scene::Robot(robot(&base_q))));
        }
        Hard::FaintTip => {
            // The faint tube leaves the robot's tip along its end tangent, 40-70 px long.
            let (tip, tangent) = at_fraction(&line, 1.0);
            let length = rng.range(40.0, 70.0);
            let end = [tip[0] + length * tangent[0], tip[1] + length * tangent[1]];
            // A white board with black dots around it, one dot at the faint tube's end.
            let normal = [-tangent[1], tangent[0]];
            let spacing = 24.0;
            let board = |c: &mut Canvas| {
                let (cx, cy) = (
                    tip[0] + 0.5 * length * tangent[0],
                    tip[1] + 0.5 * length * tangent[1],
                );
                let half = 0.5 * length + 40.0;
                for y in (cy - half) as i64..=(cy + half) as i64 {
                    for x in (cx - half) as i64..=(cx + half) as i64 {
                        c.blend(x, y, [235.0, 235.0, 232.0], 1.0);
                    }
                }
                for i in -8..=8 {
                    for j in -8..=8 {
                        let p = [
                            end[0]
                                + f64::from(i) * spacing * tangent[0]
                                + f64::from(j) * spacing * normal[0],
                            end[1]
                                + f64::from(i) * spacing * tangent[1]
                                + f64::from(j) * spacing * normal[1],
                        ];
                        if (p[0] - cx).abs() > half || (p[1] - cy).abs() > half {
                            continue;
                        }
                        for y in (p[1] - 5.0) as i64..=(p[1] + 5.0) as i64 {
                            for x in (p[0] - 5.0) as i64..=(p[0] + 5.0) as i64 {
                                let d = (x as f64 - p[0]).hypot(y as f64 - p[1]);
                                c.blend(x, y, [25.0, 25.0, 25.0], (4.5 - d).clamp(0.0, 1.0));
                            }
                        }
                    }
                }
            };
            behind(&mut frame, Some(&mask), &board);
            behind(&mut bg_scene, None, &board);
            // The 2 px tube itself, 15 grey levels below the board, drawn over the dot.
            let grey = [220.0, 220.0, 218.0];
            let lo = (tip[0].min(end[0]) - 3.0) as i64..=(tip[0].max(end[0]) + 3.0) as i64;
            for y in (tip[1].min(end[1]) - 3.0) as i64..=(tip[1].max(end[1]) + 3.0) as i64 {
                for x in lo.clone() {
                    let d = segment_distance([x as f64, y as f64], tip, end);
                    frame.blend(x, y, grey, (1.5 - d).clamp(0.0, 1.0));
                }
            }
            let steps = length.ceil() as usize;
            for k in 1..=steps {
                let t = k as f64 / steps as f64;
                line.push([
                    tip[0] + t * (end[0] - tip[0]),
                    tip[1] + t * (end[1] - tip[1]),
                ]);
            }
        }
        Hard::ShadowFolds => {
            // Two soft dark folds 7-12 px beside the middle third of the tube, on one side.
            let side = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
            let offset = rng.range(7.0, 12.0);
            let (from, to) = (rng.range(0.2, 0.4), rng.range(0.6, 0.8));
            let fold: Vec<[f64; 2]> = (0..=60)
                .map(|k| {
                    let (p, t) = at_fraction(&line, from + (to - from) * f64::from(k) / 60.0);
                    [p[0] - side * offset * t[1], p[1] + side * offset * t[0]]
                })
                .collect();
            let shadow = |c: &mut Canvas| {
                let (x0, x1) = fold
                    .iter()
                    .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p[0]), a.1.max(p[0])));
                let (y0, y1) = fold
                    .iter()
                    .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p[1]), a.1.max(p[1])));
                for y in (y0 - 8.0) as i64..=(y1 + 8.0) as i64 {
                    for x in (x0 - 8.0) as i64..=(x1 + 8.0) as i64 {
                        let d = fold
                            .windows(2)
                            .map(|w| segment_distance([x as f64, y as f64], w[0], w[1]))
                            .fold(f64::MAX, f64::min);
                        let w = 0.45 * (-(d * d) / (2.0 * 2.5 * 2.5)).exp();
                        c.blend(x, y, [10.0, 10.0, 10.0], w);
                    }
                }
            };
            behind(&mut frame, Some(&mask), &shadow);
        }
        Hard::ShiftedBackground => {
            background_shift = (2, -3);
            exposure = (1.15, 1.15);
        }
        Hard::NoBackground => with_background = false,
        Hard::UnevenExposure => {
            exposure = if rng.uniform() < 0.5 {
                (0.95, 1.35)
            } else {
                (1.35, 0.95)
            };
        }
        Hard::BareFrame => {
            with_background = false;
            hint = BaseHint::Border;
            line.splice(0..0, behind_base(cam, frame.width, frame.height));
            turn = Turn::random(&mut rng);
        }
        Hard::DarkBorderObject => {
            line.splice(0..0, behind_base(cam, frame.width, frame.height));
            // Apart from the robot (a shadow of something else): above or below its base, at
            // least 25 px clear of the tube's first 60 px.
            let (rx, ry) = (rng.range(20.0, 40.0), rng.range(30.0, 60.0));
            let near: Vec<f64> = line
                .iter()
                .filter(|p| p[0] < rx + 60.0)
                .map(|p| p[1])
                .collect();
            let (lo, hi) = near
                .iter()
                .fold((f64::MAX, f64::MIN), |a, &y| (a.0.min(y), a.1.max(y)));
            let height = f64::from(frame.height);
            let above = lo - 25.0 - ry;
            let below = hi + 25.0 + ry;
            let cy = if above > ry && (rng.uniform() < 0.5 || below > height - ry) {
                above - rng.range(0.0, (above - ry).min(40.0))
            } else {
                below + rng.range(0.0, (height - ry - below).clamp(0.0, 40.0))
            };

            let blob = |c: &mut Canvas| {
                for y in (cy - ry) as i64..=(cy + ry) as i64 {
                    for x in 0..=rx as i64 {
                        let d = (x as f64 / rx).hypot((y as f64 - cy) / ry);
                        c.blend(x, y, [15.0, 15.0, 15.0], ((1.0 - d) * 8.0).clamp(0.0, 1.0));
                    }
                }
            };
            behind(&mut frame, Some(&mask), &blob);
            hint = BaseHint::Border;
            turn = Turn::random(&mut rng);
        }
    }
    let sigma = 2.0;
    let quality = 80;
    let background = with_background.then(|| {
        let frames: Vec<RgbImage> = (0..5)
            .map(|_| {
                let mut b = bg_scene.shifted(background_shift.0, background_shift.1);
                b.gain_across(exposure.0, exposure.1);
                turn.image(&b.finish(&mut rng, sigma, quality))
            })
            .collect();
        let views: Vec<_> = frames.iter().map(RgbImage::view).collect();
        Background::median(&views).unwrap()
    });
    let (w, h) = (frame.width, frame.height);
    HardCase {
        frame: turn.image(&frame.finish(&mut rng, sigma, quality)),
        background,
        hint,
        entry: turn.entry(),
        truth: line.iter().map(|&p| turn.point(p, w, h)).collect(),
        hidden,
    }
}

/// Without a base the centerline is not cut at the insertion point: it starts where the tube
/// leaves the guide, so the truth runs back along the base's straight part (s < 0, along -z)
/// as far as the image shows it. Those points of a `width` x `height` frame, base last.
fn behind_base(cam: &SimCamera, width: u32, height: u32) -> Vec<[f64; 2]> {
    (1..=160)
        .rev()
        .filter_map(|k| {
            let p = Vector3::new(0.0, 0.0, -0.5 * f64::from(k));
            cam.model.project_mm(&p).map(|(x, y)| [x, y])
        })
        .filter(|p| {
            p[0] >= 0.0 && p[1] >= 0.0 && p[0] < f64::from(width) && p[1] < f64::from(height)
        })
        .collect()
}

/// How a rendered frame is turned, so that the robot enters from another border.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Turn {
    /// As rendered (from the left).
    None,
    /// Mirrored left to right (from the right).
    Mirror,
    /// A quarter turn clockwise (from the top).
    Clockwise,
    /// A quarter turn anticlockwise (from the bottom).
    Anticlockwise,
}

impl Turn {
    /// One of the four, equally likely.
    fn random(rng: &mut Rng) -> Turn {
        [
            Turn::None,
            Turn::Mirror,
            Turn::Clockwise,
            Turn::Anticlockwise,
        ][((rng.uniform() * 4.0) as usize).min(3)]
    }

    /// The border the bench's robot enters from, turned.
    fn entry(self) -> ImageBorder {
        match self {
            Turn::None => ImageBorder::Left,
            Turn::Mirror => ImageBorder::Right,
            Turn::Clockwise => ImageBorder::Top,
            Turn::Anticlockwise => ImageBorder::Bottom,
        }
    }

    /// Where pixel `p` of a `w` x `h` frame goes (pixel centres at integers).
    fn point(self, p: [f64; 2], w: u32, h: u32) -> [f64; 2] {
        let (w, h) = (f64::from(w) - 1.0, f64::from(h) - 1.0);
        match self {
            Turn::None => p,
            Turn::Mirror => [w - p[0], p[1]],
            Turn::Clockwise => [h - p[1], p[0]],
            Turn::Anticlockwise => [p[1], w - p[0]],
        }
    }

    /// The frame turned.
    fn image(self, img: &RgbImage) -> RgbImage {
        let (w, h) = (img.width, img.height);
        let (tw, th) = match self {
            Turn::None | Turn::Mirror => (w, h),
            Turn::Clockwise | Turn::Anticlockwise => (h, w),
        };
        let mut data = vec![0u8; img.data.len()];
        for y in 0..h {
            for x in 0..w {
                let q = self.point([f64::from(x), f64::from(y)], w, h);
                let (tx, ty) = (q[0] as usize, q[1] as usize);
                let (from, to) = (3 * (y * w + x) as usize, 3 * (ty * tw as usize + tx));
                data[to..to + 3].copy_from_slice(&img.data[from..from + 3]);
            }
        }
        RgbImage {
            width: tw,
            height: th,
            data,
        }
    }
}
