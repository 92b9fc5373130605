//! Tracing the centre of the tube at full resolution from the ordered coarse skeleton: two
//! passes of probes across (the first from the smoothed skeleton, the second from the first's
//! centres, each searching out to the local width), outliers dropped, smoothing by arclength;
//! then following the tube past the skeleton's end (which may stop short of the tip or turn
//! into a spur at the flat end), across gaps in the evidence (`bridge.rs`), and finding the
//! tip along the end tangent.

use super::background::Difference;
use super::bridge::{self, Gap};
use super::refine::{Probe, Prober, reject_outliers};
use crate::curve::{self, Point};

/// Probe spacing along the curve in the first refinement pass (px, at least 1.5 coarse steps).
const PASS1_SPACING_PX: f64 = 3.0;
/// Profile sampling step of the first pass (px).
const PASS1_PROFILE_STEP_PX: f64 = 1.0;
/// Profile sampling step of the second pass and after (px).
const PROFILE_STEP_PX: f64 = 0.5;
/// Probe spacing in the second pass (px).
const PASS2_SPACING_PX: f64 = 1.5;
/// Running-median half window of the outlier test (probes).
const OUTLIER_HALF_WINDOW: usize = 6;
/// How far past the end of the evidence a faint continuation is looked for (px).
const FAINT_SEARCH_PX: f64 = 4.0;
/// How many times its flanks' level a faint continuation's peak must be.
const FAINT_LINE_CONTRAST: f64 = 2.5;
/// How many times its own (median) level a faint tube stands out where it crosses a dark mark.
const MARK_CONTRAST: f64 = 4.0;
/// Past a dark mark, a faint tube followed for no more than this (px) did not go on: it ended
/// on the mark, and what was followed is the JPEG ringing around the mark's far edge.
const MARK_TAIL_PX: usize = 8;
/// Most gaps bridged along one curve.
const MAX_BRIDGES: usize = 4;

/// What [`trace`] needs besides the image.
pub(crate) struct Tracing {
    /// Gaussian smoothing along the curve (px).
    pub sigma_px: f64,
    /// Largest half-width searched (px).
    pub max_half_px: f64,
    /// The difference threshold.
    pub threshold: f64,
    /// The coarse grid step (px).
    pub step_px: f64,
    /// The tube's mean width estimated from the coarse component (area / length, px).
    pub width_estimate_px: f64,
    /// Longest gap in the evidence bridged (px; 0: none).
    pub max_gap_px: f64,
    /// The threshold a faint continuation of the tube is followed at (0: not followed).
    pub faint_threshold: f64,
    /// The narrowest far side of a gap accepted, as a share of the near side's width.
    pub min_far_width_ratio: f64,
}

/// What [`trace`] found.
pub(crate) struct Traced {
    /// The centre curve (1 px spacing, base first).
    pub line: Vec<Point>,
    /// The tube's mean width (px).
    pub mean_width_px: f64,
    /// The spans interpolated across gaps in the evidence ([`bridge::FarSide::span`]).
    pub bridges: Vec<Vec<Point>>,
}

/// The two refinement passes, the tube followed past the skeleton (across gaps) and the tip.
pub(crate) fn trace(diff: &Difference<'_>, skeleton: &[Point], t: &Tracing) -> Option<Traced> {
    let (sigma, max_half, threshold, step) = (t.sigma_px, t.max_half_px, t.threshold, t.step_px);
    let width_estimate = t.width_estimate_px;
    // The first pass searches across out to the mean width (area / length) plus the
    // coarse path's error, within the configured bound.
    let range1 = (width_estimate + 2.0 * step + 3.0).min(max_half);
    let mut prober = Prober::new(*diff);
    // The skeleton smoothed at its own scale.
    let coarse = curve::resample(skeleton, step);
    let coarse = curve::smooth(&coarse, step, sigma.max(step));
    let pts1 = curve::resample(&coarse, PASS1_SPACING_PX.max(1.5 * step));
    // The first pass only needs the centre to a fraction of the width: profiles every 1 px.
    prober.set_step(PASS1_PROFILE_STEP_PX);
    let ranges1 = vec![range1; pts1.len()];
    let probes1 = probe_all(&mut prober, &pts1, &ranges1, 2.0 * step + 2.0, threshold);
    let (centres1, widths1) = accepted(probes1);
    if centres1.len() < 2 {
        return None;
    }
    let tip_width = median(&widths1[widths1.len().saturating_sub(5)..]);
    let line1 = curve::smooth(&curve::resample(&centres1, 1.0), 1.0, sigma);
    // Drop the last half-width: a skeleton may end in a spur into a corner of the
    // tube's flat end.
    let line1 = cut_end(&line1, 0.5 * tip_width);
    let pts2 = curve::resample(&line1, PASS2_SPACING_PX);
    // Each probe of the second pass searches out to 3/4 of the widest first-pass width
    // within 8 px along the curve, plus 3 px.
    let ranges2 = local_ranges(&centres1, &widths1, pts2.len(), PASS2_SPACING_PX, 8.0)
        .into_iter()
        .map(|w| (0.75 * w + 3.0).min(max_half))
        .collect::<Vec<_>>();
    prober.set_step(PROFILE_STEP_PX);
    let probes2 = probe_all(&mut prober, &pts2, &ranges2, 1.5, threshold);
    let (centres2, widths2) = accepted(probes2);
    if centres2.len() < 2 {
        return None;
    }
    let mean_width = widths2.iter().sum::<f64>() / widths2.len() as f64;
    let tip_width = median(&widths2[widths2.len().saturating_sub(5)..]);
    // Past the end of the skeleton (which may stop short of the tip, or turn into a spur
    // at the flat end): drop the last half-width and follow the tube across.
    let line2 = curve::smooth(&curve::resample(&centres2, 1.0), 1.0, sigma);
    let line2 = cut_end(&line2, 0.5 * tip_width);
    let (line, bridges) = follow_to_tip(&mut prober, line2, tip_width, t)?;
    Some(Traced {
        line,
        mean_width_px: mean_width,
        bridges,
    })
}

/// From the end of `line` (the traced centres, base first, 1 px apart; tube `tip_width` wide
/// there): the tube followed on (onto a faint continuation, across gaps), then the tip found
/// along the end tangent. Returns the centre curve and the bridges.
pub(crate) fn follow_to_tip(
    prober: &mut Prober<'_>,
    line2: Vec<Point>,
    tip_width: f64,
    t: &Tracing,
) -> Option<(Vec<Point>, Vec<Vec<Point>>)> {
    let (sigma, max_half, threshold) = (t.sigma_px, t.max_half_px, t.threshold);
    let (width, height) = prober.size();
    let (mut end, mut dir) = end_direction(&line2, (2.0 * tip_width).max(6.0))?;
    let max_steps = 2 * (width + height);
    let mut centres = line2;
    let mut tip_width = tip_width;
    let mut bridges: Vec<Vec<Point>> = Vec::new();
    let mut threshold_now = threshold;
    // The peaks of every probe of the faint continuation followed so far.
    let mut faint_peaks: Vec<f64> = Vec::new();
    loop {
        let mut tracked = prober.track(end, dir, tip_width, max_half, threshold_now, max_steps);
        if threshold_now < threshold {
            let peaks: Vec<f64> = tracked.iter().map(|p| p.peak).collect();
            faint_peaks.extend_from_slice(&peaks);
            tracked.truncate(off_the_mark(&peaks, median(&faint_peaks)));
        }
        centres.extend(tracked.iter().map(|p| p.centre));
        tip_width = tracked.last().map_or(tip_width, |p| p.width);
        // Where the evidence ends, the tube may go on fainter (a thin light tube on a light
        // background): followed at the lower threshold from right there.
        if t.faint_threshold > 0.0 && t.faint_threshold < threshold_now {
            let faint = Gap {
                width_px: tip_width,
                max_half_px: max_half,
                threshold: t.faint_threshold,
                max_gap_px: FAINT_SEARCH_PX.max(tip_width),
                cut_px: 0.0,
                line_contrast: FAINT_LINE_CONTRAST,
                min_width_ratio: bridge::MIN_WIDTH_RATIO,
            };
            prober.set_line_contrast(FAINT_LINE_CONTRAST);
            let found = bridge::far_side(prober, &centres, &faint);
            prober.set_line_contrast(0.0);
            if let Some(far) = found {
                prober.set_line_contrast(FAINT_LINE_CONTRAST);
                centres.extend_from_slice(&far.span);
                (end, dir, tip_width) = (far.start, far.direction, far.width_px);
                threshold_now = t.faint_threshold;
                continue;
            }
        }
        if t.max_gap_px <= 0.0 || bridges.len() >= MAX_BRIDGES {
            break;
        }
        // Or it goes on behind something: look for its far side.
        let gap = Gap {
            width_px: tip_width,
            max_half_px: max_half,
            threshold: threshold_now,
            max_gap_px: t.max_gap_px,
            cut_px: tip_width,
            line_contrast: prober_contrast(threshold_now, threshold),
            min_width_ratio: t.min_far_width_ratio,
        };
        let Some(far) = bridge::far_side(prober, &centres, &gap) else {
            break;
        };
        centres = cut_end(&centres, far.replaces_px);
        centres.extend_from_slice(&far.span);
        bridges.push(far.span);
        (end, dir, tip_width) = (far.start, far.direction, far.width_px);
    }
    // Probes within a half-width of the flat end see its corners (and JPEG ringing around
    // them): cut them, then find the end along the tangent.
    let line = curve::smooth(&curve::resample(&centres, 1.0), 1.0, sigma);
    let mut line = cut_end(&line, 0.5 * tip_width + 1.0);
    let faint = threshold_now < threshold;
    // The tip: where the profile along the end tangent falls to half the inside level.
    if let Some((end, dir)) = end_direction(&line, (2.0 * tip_width).max(6.0)) {
        let back = tip_width.max(3.0);
        if let Some(t) = prober.end_along(
            end,
            dir,
            (back, tip_width + 4.0),
            0.5 * tip_width,
            threshold_now,
            faint,
        ) {
            if t > 0.0 {
                line.push([end[0] + t * dir[0], end[1] + t * dir[1]]);
            } else if t < 0.0 {
                line = cut_end(&line, -t);
            }
        }
    }
    Some((line, bridges))
}

/// How many of a faint tube's tracked probes (1 px apart, with these `peaks`) to keep, the
/// faint tube's own level being `level` (the median peak of its probes): all, unless the last
/// that stands out [`MARK_CONTRAST`] times above it (the tube over a dark mark) is followed by
/// no more than [`MARK_TAIL_PX`] more, which are dropped.
fn off_the_mark(peaks: &[f64], level: f64) -> usize {
    if level <= 0.0 {
        return peaks.len();
    }
    match peaks.iter().rposition(|&p| p >= MARK_CONTRAST * level) {
        Some(j) if peaks.len() - 1 - j <= MARK_TAIL_PX => j + 1,
        _ => peaks.len(),
    }
}

/// The line contrast asked of a far side: that of a faint continuation once the trace has
/// gone faint.
fn prober_contrast(threshold_now: f64, threshold: f64) -> f64 {
    if threshold_now < threshold {
        FAINT_LINE_CONTRAST
    } else {
        0.0
    }
}

fn probe_all(
    prober: &mut Prober<'_>,
    points: &[Point],
    half_ranges: &[f64],
    search: f64,
    threshold: f64,
) -> Vec<Option<Probe>> {
    let tangents = curve::tangents(points, 2);
    let mut probes: Vec<Option<Probe>> = points
        .iter()
        .zip(&tangents)
        .zip(half_ranges)
        .map(|((p, t), r)| prober.across(*p, [-t[1], t[0]], *r, search, threshold))
        .collect();
    reject_outliers(&mut probes, OUTLIER_HALF_WINDOW);
    probes
}

fn accepted(probes: Vec<Option<Probe>>) -> (Vec<Point>, Vec<f64>) {
    probes
        .into_iter()
        .flatten()
        .map(|p| (p.centre, p.width))
        .unzip()
}

/// For `count` points `spacing` px apart along a curve through `centres`, the largest of
/// `widths` (one per centre) within `window` px of arclength; the largest overall where none
/// is near.
fn local_ranges(
    centres: &[Point],
    widths: &[f64],
    count: usize,
    spacing: f64,
    window: f64,
) -> Vec<f64> {
    let cum = curve::cumulative_length(centres);
    let widest = widths.iter().copied().fold(0.0, f64::max);
    let (mut lo, mut hi) = (0usize, 0usize);
    (0..count)
        .map(|j| {
            let s = j as f64 * spacing;
            while lo < cum.len() && cum[lo] < s - window {
                lo += 1;
            }
            hi = hi.max(lo);
            while hi < cum.len() && cum[hi] <= s + window {
                hi += 1;
            }
            let w = widths[lo..hi].iter().copied().fold(0.0, f64::max);
            if w > 0.0 { w } else { widest }
        })
        .collect()
}

/// The last point of `line` and the unit direction to it from `back` px before it.
fn end_direction(line: &[Point], back: f64) -> Option<(Point, Point)> {
    let cum = curve::cumulative_length(line);
    let total = *cum.last()?;
    let end = *line.last()?;
    let from = curve::point_at(line, &cum, total - back);
    let d = [end[0] - from[0], end[1] - from[1]];
    let n = d[0].hypot(d[1]);
    (n > 0.0).then(|| (end, [d[0] / n, d[1] / n]))
}

fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The polyline without its last `by` px (at least two points are kept).
fn cut_end(line: &[Point], by: f64) -> Vec<Point> {
    let cum = curve::cumulative_length(line);
    let total = cum[cum.len() - 1];
    if total <= 2.0 * by || line.len() < 3 {
        return line.to_vec();
    }
    let keep = total - by;
    let k = cum.partition_point(|&c| c < keep);
    let mut out = line[..k].to_vec();
    out.push(curve::point_at(line, &cum, keep));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_faint_tube_is_cut_back_to_the_mark_it_ends_on() {
        // A faint tube (level 20) over a dark mark (up to 250: 4 probes at 80 or more), then
        // 3 px of ringing: cut after the mark's last probe.
        let mut peaks = vec![20.0; 30];
        peaks.extend([120.0, 240.0, 250.0, 130.0, 40.0, 28.0, 26.0]);
        let level = 20.0;
        assert_eq!(off_the_mark(&peaks, level), 34);
        // The tube goes on past the mark for more than 8 px: nothing cut.
        peaks.extend([20.0; 6]);
        assert_eq!(off_the_mark(&peaks, level), peaks.len());
        // No mark at all, or no level: nothing cut.
        assert_eq!(off_the_mark(&[20.0; 10], level), 10);
        assert_eq!(off_the_mark(&[250.0, 20.0], 0.0), 2);
    }
}
