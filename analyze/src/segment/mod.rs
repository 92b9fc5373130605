//! Segmenting the robot's centerline in one camera frame ([`Segmenter::segment`]):
//!
//! 1. the background registered to the frame (exposure gain per channel, per region where the
//!    light changed over part of the scene, and a whole-pixel shift of up to a few pixels,
//!    `register.rs`); the difference from it sampled on a coarse grid
//!    (`mask.rs`), Otsu's threshold, a 3x3 closing, 8-connected components;
//! 2. the component holding the base ([`BaseHint`]; without a base, the thinnest of the
//!    largest), holes filled, thinned (Zhang–Suen with lookup tables and a work list,
//!    `thin.rs`);
//! 3. the longest geodesic path of the skeleton (spurs dropped), ordered base first
//!    (`path.rs`);
//! 4. at full resolution, twice: probes across the smoothed path place the centre between the
//!    tube's half-peak edges (`refine.rs`), outliers dropped, smoothed by arclength; the tube
//!    followed past the skeleton's end, across gaps in its evidence (`bridge.rs`), and the tip
//!    found along the end tangent (`trace.rs`);
//! 5. the curve cut at the base and resampled, each point's evidence and the confidence.
//!
//! Where nothing differs from the background at the base (the background shows the robot
//! there), or there is no background, the robot is traced in the frame alone from the base by
//! its contrast (`contrast.rs`), and by the difference from where that shows the tube.
//!
//! A frame in which no robot is found gets a [`SegmentStatus`], never an error or a panic.

mod background;
mod bridge;
mod contrast;
mod mask;
mod overlay;
mod path;
mod refine;
mod register;
mod settings;
mod shadow;
mod thin;
mod trace;

use std::time::Instant;

use serde::{Deserialize, Serialize};

pub use background::{Background, MAX_MEDIAN_FRAMES};
pub use overlay::{draw_centerline, overlay};
pub use register::{GAIN_TILES, Registration};
pub use settings::{SegmentSettings, Threshold};

use crate::curve::{self, Point};
use crate::error::Result;
use crate::image_io::ImageRef;
use background::Difference;

/// A component's skeleton: the origin of its grid (coarse px) and its longest path.
type Skeleton = ([usize; 2], Vec<(usize, usize)>);

/// Components whose skeletons are compared when the base is not given
/// ([`BaseHint::Border`]).
const BORDER_CANDIDATES: usize = 4;

/// Without a base, the end of the robot's skeleton at least this many times as wide as the
/// other is its base (a CTR's outer tube is at its base); ends nearer in width are told apart
/// by which is nearer an image border.
const BASE_WIDTH_RATIO: f64 = 1.2;

/// How near (px) a centerline point must lie to a bridge, and how far from its measured ends,
/// to count as bridged.
const BRIDGE_TOLERANCE_PX: f64 = 2.0;

/// Where the robot's base is in the image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BaseHint {
    /// Not known: the robot enters from an image border (on the bench, the left one). Of the
    /// four largest foreground components, the thinnest (least area per length of skeleton)
    /// is the robot. Its base is the end at least [`BASE_WIDTH_RATIO`] times as wide as the
    /// other (a CTR's outer tube is at its base), or, with ends about as wide, the end nearer
    /// an image border ([`BaseChoice`]). The centerline is not cut (it starts where the tube
    /// leaves the insertion guide, or the image).
    Border,
    /// The base (the insertion point, `s = 0`) at pixel `(x, y)`, and the image direction the
    /// robot leaves it in, if known. The robot is the component nearest the base (within
    /// [`SegmentSettings::base_tolerance_px`]); the centerline starts at the point of the
    /// curve nearest the base.
    Pixel {
        /// x (px).
        x: f64,
        /// y (px).
        y: f64,
        /// The direction of the robot's base tangent in the image (need not be unit).
        direction: Option<[f64; 2]>,
    },
}

/// How the robot's base was found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BaseChoice {
    /// Given ([`BaseHint::Pixel`]: `--base`, or the insertion point through the calibration):
    /// the robot is the component nearest it.
    #[default]
    Given,
    /// Not given ([`BaseHint::Border`]): the thinnest of the largest components, base at its
    /// clearly wider end.
    ThickerEnd,
    /// Not given ([`BaseHint::Border`]): the thinnest of the largest components, whose ends
    /// are about as wide; base at the end nearer an image border.
    #[serde(alias = "left_edge_thinnest")]
    NearerBorder,
    /// Neither a base nor a background given ([`BaseHint::Border`] on the frame alone): of
    /// the thin structures (2 px to twice the largest half-width) that cross lines 4, 16, 32
    /// and 48 px inside each image border, the one traced inward with the greatest width
    /// times the square root of its length; its base is where it crosses the line.
    WidestEntry,
}

/// An image border.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImageBorder {
    /// x = 0.
    Left,
    /// x = width - 1.
    Right,
    /// y = 0.
    Top,
    /// y = height - 1.
    Bottom,
}

impl ImageBorder {
    /// The border nearest `p` in a `width` x `height` image, and the distance to it (px).
    pub fn nearest(p: [f64; 2], width: usize, height: usize) -> (Self, f64) {
        let (w, h) = ((width.max(1) - 1) as f64, (height.max(1) - 1) as f64);
        [
            (Self::Left, p[0]),
            (Self::Right, w - p[0]),
            (Self::Top, p[1]),
            (Self::Bottom, h - p[1]),
        ]
        .into_iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((Self::Left, p[0]))
    }
}

/// What a centerline was traced by.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TracedBy {
    /// The difference from the background (where the frame differs, the robot is).
    #[default]
    Difference,
    /// The frame alone: the tube's contrast against its surroundings, followed from the base
    /// (no background given, or none that differs at the base). Each point's evidence is at
    /// most 0.5, so such a trace is `low_confidence` at the default `min_confidence`.
    Contrast,
    /// The frame alone from the base (the background already shows the robot there), then
    /// the difference from the background from where it shows the tube.
    ContrastThenDifference,
}

/// How the segmentation of a frame ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentStatus {
    /// A centerline was found.
    Ok,
    /// Nothing large enough differs from the background (at the base).
    NoRobot,
    /// Something was found, but its centerline is shorter than
    /// [`SegmentSettings::min_length_px`] or could not be traced across.
    TooShort,
    /// The image's size is not the background's.
    SizeMismatch,
    /// The frame could not be decoded (session frames only).
    DecodeFailed,
    /// A centerline was found, but its evidence is weak
    /// ([`Segmentation::confidence`] below [`SegmentSettings::min_confidence`]): much of it
    /// bridged, or faint. The centerline is given; the report leaves such frames out unless
    /// told otherwise.
    LowConfidence,
}

impl SegmentStatus {
    /// The status as written in JSON (`ok`, `no_robot`, ...).
    pub fn key(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::NoRobot => "no_robot",
            Self::TooShort => "too_short",
            Self::SizeMismatch => "size_mismatch",
            Self::DecodeFailed => "decode_failed",
            Self::LowConfidence => "low_confidence",
        }
    }
}

/// The segmentation of one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segmentation {
    /// How it ended.
    pub status: SegmentStatus,
    /// Why it failed, for a status other than `ok`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// The centerline (px, x right, y down, pixel centres at integers), base first, spaced
    /// [`SegmentSettings::spacing_px`] apart; empty unless `ok` or `low_confidence`.
    pub centerline: Vec<[f64; 2]>,
    /// The evidence of each centerline point, 0 to 1: the largest difference from the
    /// background across the tube there over the threshold, capped at 1; 0 on a bridged span.
    #[serde(default)]
    pub evidence: Vec<f64>,
    /// The mean of `evidence` (0 without a centerline).
    #[serde(default)]
    pub confidence: f64,
    /// Its length (px).
    pub length_px: f64,
    /// The first centerline point.
    pub base: Option<[f64; 2]>,
    /// The last centerline point (the tube's end).
    pub tip: Option<[f64; 2]>,
    /// Mean width of the tube across the centerline (px).
    pub mean_width_px: Option<f64>,
    /// The threshold used on the difference (0-255).
    pub threshold: u8,
    /// The coarse grid step (px).
    pub coarse_step_px: usize,
    /// Area of the robot's component (px, from the coarse grid).
    pub component_px: usize,
    /// How the background was aligned to the frame before differencing (the identity when
    /// the camera neither moved nor changed its exposure).
    #[serde(default)]
    pub registration: Registration,
    /// How the base was found.
    #[serde(default)]
    pub base_choice: BaseChoice,
    /// The image border nearest the base, where it was found without a hint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_border: Option<ImageBorder>,
    /// What the centerline was traced by.
    #[serde(default)]
    pub traced_by: TracedBy,
    /// The spans of `centerline` interpolated across gaps in the evidence (index ranges,
    /// inclusive): the tube is hidden there or indistinguishable from its background, so these
    /// points are not measurements.
    #[serde(default)]
    pub bridged: Vec<[usize; 2]>,
    /// Time taken (ms).
    pub elapsed_ms: f64,
}

impl Segmentation {
    /// A result without a centerline.
    pub fn failed(status: SegmentStatus, detail: impl Into<String>) -> Self {
        Self {
            status,
            detail: Some(detail.into()),
            centerline: Vec::new(),
            evidence: Vec::new(),
            confidence: 0.0,
            length_px: 0.0,
            base: None,
            tip: None,
            mean_width_px: None,
            threshold: 0,
            coarse_step_px: 0,
            component_px: 0,
            registration: Registration::IDENTITY,
            base_choice: BaseChoice::Given,
            base_border: None,
            traced_by: TracedBy::Difference,
            bridged: Vec::new(),
            elapsed_ms: 0.0,
        }
    }

    /// Whether a centerline was found with enough evidence (status `ok`).
    pub fn is_ok(&self) -> bool {
        self.status == SegmentStatus::Ok
    }

    /// Whether a centerline was found at all (`ok` or `low_confidence`).
    pub fn has_centerline(&self) -> bool {
        matches!(
            self.status,
            SegmentStatus::Ok | SegmentStatus::LowConfidence
        )
    }

    /// The centerline points not in a bridged span (the measured ones).
    pub fn measured_points(&self) -> Vec<[f64; 2]> {
        self.centerline
            .iter()
            .enumerate()
            .filter(|(i, _)| !self.bridged.iter().any(|b| b[0] <= *i && *i <= b[1]))
            .map(|(_, p)| *p)
            .collect()
    }
}

/// Segments frames of one camera against its background. Read-only once built, so one
/// segmenter serves every thread.
#[derive(Clone, Debug)]
pub struct Segmenter {
    background: Option<Background>,
    settings: SegmentSettings,
}

impl Segmenter {
    /// A segmenter with `background` and `settings`.
    ///
    /// # Errors
    ///
    /// [`crate::AnalyzeError::BadSetting`] for invalid settings.
    pub fn new(background: Background, settings: SegmentSettings) -> Result<Self> {
        settings.validate()?;
        Ok(Self {
            background: Some(background),
            settings,
        })
    }

    /// A segmenter without a background: the robot is traced in each frame alone, from the
    /// base (which must be given with its direction, [`BaseHint::Pixel`]), by its contrast
    /// against its surroundings, at lower confidence.
    ///
    /// # Errors
    ///
    /// [`crate::AnalyzeError::BadSetting`] for invalid settings.
    pub fn without_background(settings: SegmentSettings) -> Result<Self> {
        settings.validate()?;
        Ok(Self {
            background: None,
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &SegmentSettings {
        &self.settings
    }

    /// The background, if one was given.
    pub fn background(&self) -> Option<&Background> {
        self.background.as_ref()
    }

    /// Segments one frame.
    pub fn segment(&self, image: ImageRef<'_>, base: &BaseHint) -> Segmentation {
        let start = Instant::now();
        let checked = match &self.background {
            Some(bg) => bg.check_size(&image),
            None => Ok(()),
        };
        let mut out = match checked {
            Ok(()) => self.run(image, base),
            Err(e) => Segmentation::failed(SegmentStatus::SizeMismatch, e.to_string()),
        };
        out.elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
        out
    }

    fn run(&self, image: ImageRef<'_>, base: &BaseHint) -> Segmentation {
        let Some(background) = &self.background else {
            return self.run_contrast(image, base);
        };
        let seg = self.run_difference(image, base, background);
        // Nothing differs from the background at the base (it may show the robot there):
        // the robot traced in the frame itself from the base, and by the difference from
        // where that shows it.
        if seg.status == SegmentStatus::NoRobot
            && matches!(
                base,
                BaseHint::Pixel {
                    direction: Some(_),
                    ..
                }
            )
        {
            let traced = self.run_contrast(image, base);
            if traced.has_centerline() {
                let joined = self.join_difference(image, background, &seg, &traced);
                return Segmentation {
                    registration: seg.registration,
                    ..joined.unwrap_or(traced)
                };
            }
        }
        seg
    }

    /// The contrast trace `traced` (from the base) continued by the difference from
    /// `background` (registered and thresholded as in `diff_run`) from where the difference
    /// shows the tube; `None` if it does not.
    fn join_difference(
        &self,
        image: ImageRef<'_>,
        background: &Background,
        diff_run: &Segmentation,
        traced: &Segmentation,
    ) -> Option<Segmentation> {
        let s = &self.settings;
        let (w, h) = (image.width as usize, image.height as usize);
        let bg = background.image();
        let blocks = diff_run.registration.block_gains(w, h);
        let diff = Difference::registered(image.data, &bg.data, w, h, &diff_run.registration)
            .with_block_gains(blocks.as_deref());
        let threshold = f64::from(diff_run.threshold);
        let width = traced.mean_width_px?;
        let line_c = curve::resample(&traced.centerline, 1.0);
        let mut prober = refine::Prober::new(diff);
        let (k, width_d) = contrast::switch_point(&mut prober, &line_c, width, threshold)?;
        let tracing = trace::Tracing {
            sigma_px: s.smoothing_px,
            max_half_px: s.max_half_width_for(image.width.max(image.height)),
            threshold,
            step_px: 1.0,
            width_estimate_px: width_d,
            max_gap_px: s.max_gap_px,
            faint_threshold: f64::from(s.faint_threshold),
            min_far_width_ratio: bridge::MIN_WIDTH_RATIO,
        };
        let (line, bridges) =
            trace::follow_to_tip(&mut prober, line_c[..=k.max(1)].to_vec(), width_d, &tracing)?;
        let line = curve::resample(&line, s.spacing_px);
        if line.len() < 2 || curve::length(&line) < s.min_length_px {
            return None;
        }
        // The contrast trace's bridges before the switch, and the difference trace's after.
        let mut all: Vec<Vec<Point>> = contrast_bridges(traced)
            .into_iter()
            .filter(|b| {
                b.iter()
                    .all(|p| curve::distance_to_polyline(&line_c[..=k], *p) < 1.0)
            })
            .collect();
        all.extend(bridges);
        let bridged = bridge::bridged_spans(&line, &all, BRIDGE_TOLERANCE_PX);
        let by_difference = evidence(&diff, &line, &bridged, width_d, threshold);
        let by_contrast = contrast::evidence(
            image,
            &line,
            &bridged,
            width,
            f64::from(s.contrast_threshold),
        );
        let evidence = by_difference
            .iter()
            .zip(&by_contrast)
            .map(|(a, b)| a.max(*b))
            .collect();
        Some(Segmentation {
            mean_width_px: Some(width_d),
            threshold: diff_run.threshold,
            coarse_step_px: diff_run.coarse_step_px,
            traced_by: TracedBy::ContrastThenDifference,
            ..self.found(line, bridged, evidence)
        })
    }

    /// The robot traced by its contrast in the frame alone, from the base ([`contrast.rs`]).
    fn run_contrast(&self, image: ImageRef<'_>, base: &BaseHint) -> Segmentation {
        let s = &self.settings;
        let threshold = f64::from(s.contrast_threshold);
        let max_half_px = s.max_half_width_for(image.width.max(image.height));
        let tracing = trace::Tracing {
            sigma_px: s.smoothing_px,
            max_half_px,
            threshold,
            step_px: 1.0,
            width_estimate_px: 0.0,
            max_gap_px: s.max_gap_px,
            // In the frame alone every thin line of the scene is a faint continuation and a far
            // side: none is followed, and the far side must be about as wide as the tube.
            faint_threshold: 0.0,
            min_far_width_ratio: contrast::MIN_FAR_WIDTH_RATIO,
        };
        let fail = |status, detail: &str| Segmentation {
            threshold: s.contrast_threshold,
            traced_by: TracedBy::Contrast,
            ..Segmentation::failed(status, detail)
        };
        let (traced, base_choice, base_border) = match base {
            BaseHint::Pixel {
                x,
                y,
                direction: Some(direction),
            } => (
                contrast::trace_from_base(image, [*x, *y], *direction, &tracing),
                BaseChoice::Given,
                None,
            ),
            BaseHint::Pixel {
                direction: None, ..
            } => {
                return Segmentation::failed(
                    SegmentStatus::NoRobot,
                    "no background difference at the base, and tracing the frame alone needs \
                     the base and its direction (the insertion point through a calibration)",
                );
            }
            BaseHint::Border => {
                // Where the robot enters: of the thin structures crossing lines along the
                // borders, the one traced farthest inward at the greatest width.
                let min_length = s.min_length_px;
                let best = contrast::entries(image, threshold, 2.0 * max_half_px)
                    .into_iter()
                    .filter_map(|e| {
                        let t = contrast::trace_from_base(image, e.point, e.direction, &tracing)?;
                        (curve::length(&t.0) >= min_length).then_some((t, e.border))
                    })
                    .max_by(|a, b| {
                        let score = |t: &(Vec<Point>, Vec<Vec<Point>>, f64)| {
                            t.2 * curve::length(&t.0).sqrt()
                        };
                        score(&a.0).total_cmp(&score(&b.0))
                    });
                match best {
                    Some((t, border)) => (Some(t), BaseChoice::WidestEntry, Some(border)),
                    None => {
                        return fail(
                            SegmentStatus::NoRobot,
                            "without a background or a base, no thin structure entering from \
                             an image border could be traced",
                        );
                    }
                }
            }
        };
        let Some((line, bridges, width)) = traced else {
            return fail(
                SegmentStatus::NoRobot,
                "no tube leaves the base along its direction in the frame",
            );
        };
        let line = curve::resample(&line, s.spacing_px);
        let length_px = curve::length(&line);
        if line.len() < 2 || length_px < s.min_length_px {
            return fail(
                SegmentStatus::TooShort,
                "the tube traced from the base is too short",
            );
        }
        let bridged = bridge::bridged_spans(&line, &bridges, BRIDGE_TOLERANCE_PX);
        let evidence = contrast::evidence(image, &line, &bridged, width, threshold);
        Segmentation {
            mean_width_px: Some(width),
            threshold: s.contrast_threshold,
            traced_by: TracedBy::Contrast,
            base_choice,
            base_border,
            ..self.found(line, bridged, evidence)
        }
    }

    /// A centerline with its evidence: status `ok`, or `low_confidence` below
    /// [`SegmentSettings::min_confidence`].
    fn found(
        &self,
        line: Vec<Point>,
        bridged: Vec<[usize; 2]>,
        evidence: Vec<f64>,
    ) -> Segmentation {
        let confidence = if evidence.is_empty() {
            0.0
        } else {
            evidence.iter().sum::<f64>() / evidence.len() as f64
        };
        let min = self.settings.min_confidence;
        let (status, detail) = if confidence < min {
            (
                SegmentStatus::LowConfidence,
                Some(format!(
                    "confidence {confidence:.2} below min_confidence {min}"
                )),
            )
        } else {
            (SegmentStatus::Ok, None)
        };
        Segmentation {
            status,
            detail,
            evidence,
            confidence,
            bridged,
            base: line.first().copied(),
            tip: line.last().copied(),
            length_px: curve::length(&line),
            centerline: line,
            ..Segmentation::failed(SegmentStatus::Ok, "")
        }
    }

    fn run_difference(
        &self,
        image: ImageRef<'_>,
        base: &BaseHint,
        background: &Background,
    ) -> Segmentation {
        let s = &self.settings;
        let (w, h) = (image.width as usize, image.height as usize);
        let bg = background.image();
        let mut registration = if s.register_gain || s.register_max_shift_px > 0 {
            register::register(image, bg, s.register_max_shift_px)
        } else {
            Registration::IDENTITY
        };
        if !s.register_gain {
            registration.gain = [1.0; 3];
            registration.regional_gain = None;
        }
        let blocks = registration.block_gains(w, h);
        let diff = Difference::registered(image.data, &bg.data, w, h, &registration)
            .with_block_gains(blocks.as_deref());
        let size = image.width.max(image.height);
        let max_half_px = s.max_half_width_for(size);
        let step = s.coarse_step_for(size);
        let (coarse, hist) = mask::coarse_difference(&diff, step);
        let threshold = match s.threshold {
            Threshold::Otsu => (f64::from(mask::otsu(&hist)) * s.otsu_scale)
                .round()
                .clamp(f64::from(s.otsu_min), f64::from(s.otsu_max))
                as u8,
            Threshold::Fixed(t) => t,
        };
        let mut base_choice = match base {
            BaseHint::Border => BaseChoice::NearerBorder,
            BaseHint::Pixel { .. } => BaseChoice::Given,
        };
        let mut base_border = None;
        let fail = |status, detail: &str, component_px| Segmentation {
            threshold,
            coarse_step_px: step,
            component_px,
            registration,
            ..Segmentation::failed(status, detail)
        };
        let mut bin = mask::binarize(&coarse, threshold);
        mask::close3(&mut bin);
        let (labels, comps) = mask::components(&bin);
        let stepf = step as f64;
        let half = (step / 2) as f64;
        let min_area = (s.min_area_fraction * (w * h) as f64 / (stepf * stepf)).max(3.0);
        let large = comps.iter().filter(|c| c.area as f64 >= min_area);
        // The component's skeleton: its grid (thinned), the grid's origin and the longest path.
        let skeleton = |comp: &mask::Component| {
            let (mut grid, origin) = mask::extract(&labels, bin.w, comp);
            thin::thin(&mut grid);
            let hint = match base {
                BaseHint::Border => [-1e9, grid.h as f64 / 2.0],
                BaseHint::Pixel { x, y, .. } => [
                    (x - half) / stepf - origin[0] as f64 + 1.0,
                    (y - half) / stepf - origin[1] as f64 + 1.0,
                ],
            };
            let path = path::longest_path(&grid, hint);
            (origin, path)
        };
        let mut skeletons: Vec<(mask::Component, Skeleton)> = Vec::new();
        let chosen = match base {
            BaseHint::Border => {
                // The robot is thin: of the largest few components, the one whose area per
                // length of skeleton (its mean width) is least, so that a dark blob (a shadow
                // at the image border) does not pass for it.
                let mut candidates: Vec<mask::Component> = large.copied().collect();
                candidates.sort_by_key(|c| std::cmp::Reverse(c.area));
                candidates.truncate(BORDER_CANDIDATES);
                let mut best: Option<(f64, usize)> = None;
                for (k, comp) in candidates.iter().enumerate() {
                    let sk = skeleton(comp);
                    let length: f64 =
                        sk.1.windows(2)
                            .map(|w| {
                                let dx = w[1].0 as f64 - w[0].0 as f64;
                                let dy = w[1].1 as f64 - w[0].1 as f64;
                                dx.hypot(dy)
                            })
                            .sum::<f64>()
                            + 1.0;
                    let width = comp.area as f64 / length;
                    if best.is_none_or(|(b, _)| width < b) {
                        best = Some((width, k));
                    }
                    skeletons.push((*comp, sk));
                }
                best.map(|(_, k)| candidates[k])
            }
            BaseHint::Pixel { x, y, .. } => {
                let b = [(x - half) / stepf, (y - half) / stepf];
                let mut nearest = vec![f64::INFINITY; comps.len() + 1];
                for (i, &l) in labels.iter().enumerate() {
                    if l != 0 {
                        let (cx, cy) = ((i % bin.w) as f64, (i / bin.w) as f64);
                        let d = (cx - b[0]).hypot(cy - b[1]);
                        let n = &mut nearest[l as usize];
                        *n = n.min(d);
                    }
                }
                let tol = s.base_tolerance_for(size) / stepf;
                large
                    .filter(|c| nearest[c.label as usize] <= tol)
                    .min_by(|a, b| nearest[a.label as usize].total_cmp(&nearest[b.label as usize]))
                    .copied()
            }
        };
        let Some(comp) = chosen else {
            return fail(
                SegmentStatus::NoRobot,
                "nothing large enough differs from the background at the base",
                0,
            );
        };
        let component_px = comp.area * step * step;
        let (origin, path) = match skeletons.into_iter().find(|(c, _)| c.label == comp.label) {
            Some((_, sk)) => sk,
            None => skeleton(&comp),
        };
        let mut points: Vec<Point> = path
            .iter()
            .map(|&(gx, gy)| {
                [
                    (gx + origin[0]) as f64 * stepf - stepf + half,
                    (gy + origin[1]) as f64 * stepf - stepf + half,
                ]
            })
            .collect();
        if points.len() < 2 || curve::length(&points) < s.min_length_px {
            return Segmentation {
                base_choice,
                ..fail(
                    SegmentStatus::TooShort,
                    "the skeleton is too short",
                    component_px,
                )
            };
        }
        match base {
            BaseHint::Border => {
                let (choice, border) = orient_from_border(
                    &mut points,
                    diff,
                    f64::from(threshold),
                    max_half_px,
                    (w, h),
                );
                base_choice = choice;
                base_border = Some(border);
            }
            BaseHint::Pixel { x, y, direction } => orient(&mut points, [*x, *y], *direction, stepf),
        }
        let fail = |status, detail: &str, component_px| Segmentation {
            base_choice,
            base_border,
            ..fail(status, detail, component_px)
        };
        let width_estimate = component_px as f64 / curve::length(&points);
        let tracing = trace::Tracing {
            sigma_px: s.smoothing_px,
            max_half_px,
            threshold: f64::from(threshold),
            step_px: stepf,
            width_estimate_px: width_estimate,
            max_gap_px: s.max_gap_px,
            faint_threshold: f64::from(s.faint_threshold),
            min_far_width_ratio: bridge::MIN_WIDTH_RATIO,
        };
        let refined = trace::trace(&diff, &points, &tracing);
        match refined {
            Some(trace::Traced {
                mut line,
                mean_width_px: mean_width,
                bridges,
            }) => {
                if let BaseHint::Pixel { x, y, .. } = base {
                    if let Some(c) = curve::closest_point(&line, [*x, *y]) {
                        let mut cut = vec![c.point];
                        cut.extend_from_slice(&line[c.segment + 1..]);
                        line = cut;
                    }
                }
                let line = curve::resample(&line, s.spacing_px);
                let length_px = curve::length(&line);
                if line.len() < 2 || length_px < s.min_length_px {
                    return fail(
                        SegmentStatus::TooShort,
                        "the centerline beyond the base is too short",
                        component_px,
                    );
                }
                let bridged = bridge::bridged_spans(&line, &bridges, BRIDGE_TOLERANCE_PX);
                let evidence = evidence(&diff, &line, &bridged, mean_width, f64::from(threshold));
                Segmentation {
                    mean_width_px: Some(mean_width),
                    threshold,
                    coarse_step_px: step,
                    component_px,
                    registration,
                    base_choice,
                    base_border,
                    ..self.found(line, bridged, evidence)
                }
            }
            None => fail(
                SegmentStatus::TooShort,
                "the tube's edges could not be found across the skeleton",
                component_px,
            ),
        }
    }
}

/// The bridged spans of a segmentation as curves.
fn contrast_bridges(seg: &Segmentation) -> Vec<Vec<Point>> {
    seg.bridged
        .iter()
        .filter_map(|b| seg.centerline.get(b[0]..=b[1]).map(<[Point]>::to_vec))
        .collect()
}

/// The evidence of each point of `line` (0 to 1): the largest difference across the tube
/// there (five samples over its `width`) over `threshold`, capped at 1; 0 on `bridged` spans.
fn evidence(
    diff: &Difference<'_>,
    line: &[Point],
    bridged: &[[usize; 2]],
    width: f64,
    threshold: f64,
) -> Vec<f64> {
    let tangents = curve::tangents(line, 2);
    line.iter()
        .zip(&tangents)
        .enumerate()
        .map(|(i, (p, t))| {
            if bridged.iter().any(|b| b[0] <= i && i <= b[1]) {
                return 0.0;
            }
            let peak = [-0.5, -0.25, 0.0, 0.25, 0.5]
                .iter()
                .filter_map(|f| {
                    let o = f * width;
                    let (x, y) = (p[0] - o * t[1], p[1] + o * t[0]);
                    let (xi, yi) = (x.round(), y.round());
                    (xi >= 0.0 && yi >= 0.0 && xi < diff.width as f64 && yi < diff.height as f64)
                        .then(|| f64::from(diff.at(xi as usize, yi as usize)))
                })
                .fold(0.0, f64::max);
            ((peak / threshold).min(1.0) * 100.0).round() / 100.0
        })
        .collect()
}

/// Base first, for a base given at `base`: by its `direction`, or the tip being the end
/// farther from it.
fn orient(points: &mut [Point], base: Point, direction: Option<[f64; 2]>, step: f64) {
    let n = points.len();
    if n < 2 {
        return;
    }
    let Some(c) = curve::closest_point(points, base) else {
        return;
    };
    let reverse = match direction {
        Some(d) => {
            let m = ((10.0 / step).ceil() as usize).max(2);
            let a = points[c.segment.saturating_sub(m)];
            let b = points[(c.segment + 1 + m).min(n - 1)];
            (b[0] - a[0]) * d[0] + (b[1] - a[1]) * d[1] < 0.0
        }
        None => {
            let cum = curve::cumulative_length(points);
            let at = cum[c.segment];
            at > cum[n - 1] - at
        }
    };
    if reverse {
        points.reverse();
    }
}

/// Distances from an end of the skeleton (px) at which the tube's width is probed to tell
/// the base from the tip, at most a third of the skeleton's length.
const END_WIDTH_AT_PX: [f64; 3] = [6.0, 10.0, 14.0];

/// Base first, for a robot entering from an image border ([`BaseHint::Border`]): the end at
/// least [`BASE_WIDTH_RATIO`] times as wide as the other (widths probed across the skeleton
/// near each end in the difference), else the end nearer an image border. Returns how the
/// base was chosen and the border nearest it.
fn orient_from_border(
    points: &mut [Point],
    diff: Difference<'_>,
    threshold: f64,
    max_half_px: f64,
    (w, h): (usize, usize),
) -> (BaseChoice, ImageBorder) {
    let line = curve::resample(points, 1.0);
    let tangents = curve::tangents(&line, 3);
    let mut prober = refine::Prober::new(diff);
    let limit = curve::length(&line) / 3.0;
    let mut width_at = |from_start: bool| {
        let mut widths: Vec<f64> = END_WIDTH_AT_PX
            .iter()
            .filter(|&&d| d <= limit)
            .filter_map(|&d| {
                let k = (d.round() as usize).min(line.len() - 1);
                let i = if from_start { k } else { line.len() - 1 - k };
                let t = tangents[i];
                prober
                    .across_smoothed(line[i], [-t[1], t[0]], max_half_px, 3.0, threshold, true)
                    .map(|p| p.width)
            })
            .collect();
        widths.sort_by(f64::total_cmp);
        widths.get(widths.len() / 2).copied()
    };
    let (first, last) = (width_at(true), width_at(false));
    let n = points.len();
    let (b0, d0) = ImageBorder::nearest(points[0], w, h);
    let (b1, d1) = ImageBorder::nearest(points[n - 1], w, h);
    let (choice, reverse) = match (first, last) {
        (Some(a), Some(b)) if a >= BASE_WIDTH_RATIO * b => (BaseChoice::ThickerEnd, false),
        (Some(a), Some(b)) if b >= BASE_WIDTH_RATIO * a => (BaseChoice::ThickerEnd, true),
        _ => (BaseChoice::NearerBorder, d1 < d0),
    };
    if reverse {
        points.reverse();
        (choice, b1)
    } else {
        (choice, b0)
    }
}
