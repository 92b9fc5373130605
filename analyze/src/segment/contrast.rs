//! Tracing the robot in the frame alone, from its base, where the background cannot tell it
//! apart: no background was given, or the background already shows the robot near its base
//! (so nothing differs there). The probes sample the frame's own contrast, each profile's
//! colour against the median colour of its outer flanks (`refine::Field::Contrast`): the tube
//! is a ridge against its surroundings at its own width. From the base along the base
//! direction the tube is found across, then followed, across gaps and onto a faint
//! continuation, to its tip, as the difference trace is past its skeleton
//! (`trace::follow_to_tip`), keeping to probes no wider than the base and of its colour (the
//! tubes are of one material). Without a base the robot's entry is looked for on lines along
//! the image's borders ([`entries`]). A line of the scene is as much a ridge as the tube is,
//! so these points carry less evidence ([`CONTRAST_WEIGHT`]): such a trace is
//! `low_confidence` by default.

use super::ImageBorder;
use super::refine::Prober;
use super::trace::{self, Tracing};
use crate::curve::{self, Point};
use crate::image_io::ImageRef;

/// The evidence of a point found by contrast alone, relative to one found by the difference
/// from a background: below the default `min_confidence` (0.6), so that a trace of the frame
/// alone is `low_confidence` unless asked otherwise. On the test frames without a background
/// (`segment_sweep --mode no_background`) 41 to 51 of 100 are right: a line of the scene
/// that crosses the tube stops the trace, or takes it on.
pub(crate) const CONTRAST_WEIGHT: f64 = 0.5;
/// The narrowest far side of a gap accepted in the frame alone, as a share of the near
/// side's width (a line of the scene is thinner than the tube; 0.3 took them for it).
pub(crate) const MIN_FAR_WIDTH_RATIO: f64 = 0.6;
/// Distances from the base (px) at which the tube is looked for across the base direction.
const START_PX: [f64; 6] = [3.0, 5.0, 8.0, 12.0, 16.0, 24.0];
/// The widest probe followed, as a share of the tube's width at the base (plus 1 px): a CTR
/// is nowhere wider than there, and a scene line running beside the tube widens its profile.
const MAX_WIDTH_RATIO: f64 = 1.2;
/// How far a probe's mean colour inside the tube may be from the base's to be followed, as a
/// share of the base's contrast against its surroundings.
const APPEARANCE_TOLERANCE: f32 = 0.25;
/// Narrowest tube accepted at the base (px).
const MIN_BASE_WIDTH_PX: f64 = 2.0;

/// The centre curve (base first, 1 px apart), the bridges and the tube's width at the base,
/// traced from `base` along `direction` in `frame` alone; `None` if no tube leaves the base
/// that way.
pub(crate) fn trace_from_base(
    frame: ImageRef<'_>,
    base: Point,
    direction: Point,
    t: &Tracing,
) -> Option<(Vec<Point>, Vec<Vec<Point>>, f64)> {
    let n = direction[0].hypot(direction[1]);
    if n.is_nan() || n <= 0.0 {
        return None;
    }
    let d = [direction[0] / n, direction[1] / n];
    let normal = [-d[1], d[0]];
    let mut prober = Prober::contrast(frame.data, frame.width as usize, frame.height as usize);
    prober.set_step(0.5);
    let start = START_PX.iter().find_map(|&k| {
        let q = [base[0] + k * d[0], base[1] + k * d[1]];
        prober
            .across_smoothed(q, normal, t.max_half_px, 4.0, t.threshold, true)
            .filter(|p| p.width >= MIN_BASE_WIDTH_PX && p.width < 1.5 * t.max_half_px)
    })?;
    prober.set_max_width(MAX_WIDTH_RATIO * start.width + 1.0);
    if let Some(colour) = start.colour {
        prober.set_appearance(colour, (APPEARANCE_TOLERANCE * start.peak as f32).max(10.0));
    }
    let line = curve::resample(&[base, start.centre], 1.0);
    let (line, bridges) = trace::follow_to_tip(&mut prober, line, start.width, t)?;
    Some((line, bridges, start.width))
}

/// The evidence of each point of `line` (0 to [`CONTRAST_WEIGHT`]): its contrast across the
/// tube (`width` wide) over `threshold`, capped at 1, times [`CONTRAST_WEIGHT`]; 0 on
/// `bridged` spans and where no tube is found across.
pub(crate) fn evidence(
    frame: ImageRef<'_>,
    line: &[Point],
    bridged: &[[usize; 2]],
    width: f64,
    threshold: f64,
) -> Vec<f64> {
    let mut prober = Prober::contrast(frame.data, frame.width as usize, frame.height as usize);
    let tangents = curve::tangents(line, 2);
    line.iter()
        .zip(&tangents)
        .enumerate()
        .map(|(i, (p, tg))| {
            if bridged.iter().any(|b| b[0] <= i && i <= b[1]) {
                return 0.0;
            }
            let probe = prober.across_smoothed(
                *p,
                [-tg[1], tg[0]],
                0.75 * width + 3.0,
                1.5,
                threshold,
                true,
            );
            let e = probe.map_or(0.0, |q| (q.peak / threshold).min(1.0) * CONTRAST_WEIGHT);
            (e * 100.0).round() / 100.0
        })
        .collect()
}

/// Consecutive probes (2 px apart) that must find the tube in the difference for the trace to
/// go over to it.
const SWITCH_RUN: usize = 5;

/// Where along `line` (traced by contrast from the base, 1 px apart) the difference from the
/// background starts to show the tube: the first point of [`SWITCH_RUN`] consecutive probes
/// (every 2 px) that find it there, 0.5 to 1.5 times as wide as `width` (the tube's width by
/// contrast) and centred within a quarter width. Returns its index and the width there.
pub(crate) fn switch_point(
    prober: &mut Prober<'_>,
    line: &[Point],
    width: f64,
    threshold: f64,
) -> Option<(usize, f64)> {
    let tangents = curve::tangents(line, 2);
    let mut run: Vec<(usize, f64)> = Vec::new();
    for i in (0..line.len()).step_by(2) {
        let tg = tangents[i];
        let probe = prober
            .across_smoothed(
                line[i],
                [-tg[1], tg[0]],
                0.75 * width + 3.0,
                1.5,
                threshold,
                true,
            )
            .filter(|p| {
                p.width >= 0.5 * width
                    && p.width <= 1.5 * width
                    && p.offset.abs() <= 0.25 * width + 0.75
            });
        match probe {
            Some(p) => {
                run.push((i, p.width));
                if run.len() == SWITCH_RUN {
                    let mut widths: Vec<f64> = run.iter().map(|r| r.1).collect();
                    widths.sort_by(f64::total_cmp);
                    return Some((run[0].0, widths[SWITCH_RUN / 2]));
                }
            }
            None => run.clear(),
        }
    }
    None
}

/// Distances (px) inside each image border of the lines scanned for where the robot enters,
/// in a frame without a background or a base.
const SCAN_INSETS_PX: [usize; 4] = [4, 16, 32, 48];
/// Length (px) of the pieces of a scan line whose median colour a crossing is measured against.
const SCAN_PIECE_PX: usize = 48;
/// Narrowest crossing taken for the tube (px).
const MIN_ENTRY_WIDTH_PX: usize = 2;
/// Most entries traced (the widest).
const MAX_ENTRIES: usize = 12;
/// Entries nearer than this (px) to a wider one on the same border are the same structure
/// seen on another scan line.
const SAME_ENTRY_PX: f64 = 20.0;

/// Where a thin structure crosses a scan line along an image border: the crossing's centre,
/// the direction into the image, the border and the crossing's width (px).
pub(crate) struct Entry {
    pub point: Point,
    pub direction: Point,
    pub border: ImageBorder,
    pub width_px: f64,
}

/// The places where the robot may enter a frame without a background or a base: on lines
/// [`SCAN_INSETS_PX`] inside each border, the runs of pixels that differ from their piece's
/// median colour by `threshold` or more (half the sum of absolute RGB differences), from
/// [`MIN_ENTRY_WIDTH_PX`] to `max_width_px` wide; the widest [`MAX_ENTRIES`], one per
/// structure.
pub(crate) fn entries(frame: ImageRef<'_>, threshold: f64, max_width_px: f64) -> Vec<Entry> {
    let (w, h) = (frame.width as usize, frame.height as usize);
    let pixel = |x: usize, y: usize| {
        let i = 3 * (y * w + x);
        [frame.data[i], frame.data[i + 1], frame.data[i + 2]]
    };
    let mut found: Vec<Entry> = Vec::new();
    let borders = [
        (ImageBorder::Left, h, [1.0, 0.0]),
        (ImageBorder::Right, h, [-1.0, 0.0]),
        (ImageBorder::Top, w, [0.0, 1.0]),
        (ImageBorder::Bottom, w, [0.0, -1.0]),
    ];
    for (border, len, inward) in borders {
        for inset in SCAN_INSETS_PX {
            if 2 * inset >= w.min(h) {
                continue;
            }
            let at = |i: usize| match border {
                ImageBorder::Left => (inset, i),
                ImageBorder::Right => (w - 1 - inset, i),
                ImageBorder::Top => (i, inset),
                ImageBorder::Bottom => (i, h - 1 - inset),
            };
            let colours: Vec<[u8; 3]> = (0..len)
                .map(|i| {
                    let (x, y) = at(i);
                    pixel(x, y)
                })
                .collect();
            let mut contrast = vec![0.0f64; len];
            for start in (0..len).step_by(SCAN_PIECE_PX) {
                let piece = &colours[start..(start + SCAN_PIECE_PX).min(len)];
                let median = [0, 1, 2].map(|c| {
                    let mut v: Vec<u8> = piece.iter().map(|p| p[c]).collect();
                    let mid = v.len() / 2;
                    *v.select_nth_unstable(mid).1
                });
                for (k, p) in piece.iter().enumerate() {
                    let d: u32 = p
                        .iter()
                        .zip(&median)
                        .map(|(a, b)| u32::from(a.abs_diff(*b)))
                        .sum();
                    contrast[start + k] = 0.5 * f64::from(d);
                }
            }
            let mut i = 0;
            while i < len {
                if contrast[i] < threshold {
                    i += 1;
                    continue;
                }
                let run_start = i;
                while i < len && contrast[i] >= threshold {
                    i += 1;
                }
                let width = i - run_start;
                if width >= MIN_ENTRY_WIDTH_PX && width as f64 <= max_width_px {
                    let (x, y) = at(run_start);
                    let (x1, y1) = at(i - 1);
                    found.push(Entry {
                        point: [0.5 * (x + x1) as f64, 0.5 * (y + y1) as f64],
                        direction: inward,
                        border,
                        width_px: width as f64,
                    });
                }
            }
        }
    }
    found.sort_by(|a, b| b.width_px.total_cmp(&a.width_px));
    let mut kept: Vec<Entry> = Vec::new();
    for e in found {
        let same = kept.iter().any(|k| {
            k.border == e.border
                && (k.point[0] - e.point[0]).hypot(k.point[1] - e.point[1]) < SAME_ENTRY_PX
        });
        if !same {
            kept.push(e);
            if kept.len() == MAX_ENTRIES {
                break;
            }
        }
    }
    kept
}
