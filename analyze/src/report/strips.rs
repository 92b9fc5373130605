//! What was measured, shown on the images: per target, camera and run, a strip of its frames
//! at the instants of Fig. 9 and the frame with the largest error, each with the segmented
//! centerline (green, bridged spans dashed in yellow) and the projected desired shape
//! (magenta) drawn over it, reduced to [`TILE_WIDTH_PX`] wide ([`write_strips`]).

use std::path::Path;

use super::MeasuredRun;
use super::output::file_stem;
use super::plot_data::{FrameSample, RunSeries, TargetData};
use super::plots::{frames_at, shape_instants};
use crate::error::{AnalyzeError, Result};
use crate::image_io::RgbImage;
use crate::segment::draw_centerline;

/// Width of a frame in a strip (px); frames are reduced by a whole factor to at most this.
pub const TILE_WIDTH_PX: u32 = 320;
/// White space between the frames of a strip (px).
const GAP_PX: u32 = 4;
/// The segmented centerline's colour.
const CENTERLINE: [u8; 3] = [40, 255, 60];
/// The projected desired shape's colour.
const DESIRED: [u8; 3] = [255, 40, 220];

/// One strip written.
#[derive(Clone, Debug, PartialEq)]
pub struct Strip {
    /// File stem (`frames_<target>_<camera>_<controller>`; `.png` in the report folder).
    pub stem: String,
    /// What it shows, for a caption.
    pub caption: String,
}

/// The frames a strip shows for `run`: those of the Fig. 9 `instants`, then the frame with the
/// largest error if it is not one of them; each with its label.
pub fn strip_frames<'a>(run: &'a RunSeries, instants: &[f64]) -> Vec<(&'a FrameSample, String)> {
    let mut out: Vec<(&FrameSample, String)> = frames_at(run, instants)
        .into_iter()
        .map(|(_, f)| (f, format!("t = {:.1} s", f.time_s)))
        .collect();
    let worst = run
        .frames
        .iter()
        .filter(|f| f.error_px.is_some())
        .max_by(|a, b| {
            a.error_px
                .unwrap_or(0.0)
                .total_cmp(&b.error_px.unwrap_or(0.0))
        });
    if let Some(w) = worst {
        let label = format!(
            "largest error {:.1} px at t = {:.1} s",
            w.error_px.unwrap_or(0.0),
            w.time_s
        );
        match out.iter_mut().find(|(f, _)| f.index == w.index) {
            Some(entry) => entry.1 = format!("{} ({label})", entry.1),
            None => out.push((w, label)),
        }
    }
    out
}

/// Writes a strip per target, camera and run into `dir`; the frames are decoded again from
/// each run's session.
///
/// # Errors
///
/// [`AnalyzeError::Output`] naming a strip that cannot be written; a session's read error.
/// A frame that does not decode is drawn grey, not an error (it was counted when measured).
pub fn write_strips(
    dir: &Path,
    runs: &[MeasuredRun],
    targets: &[TargetData],
) -> Result<Vec<Strip>> {
    let mut strips = Vec::new();
    for t in targets {
        let instants = shape_instants(t);
        for cam in &t.cameras {
            for series in &cam.runs {
                let Some(run) = runs.iter().find(|r| r.run.name == series.run) else {
                    continue;
                };
                let chosen = strip_frames(series, &instants);
                if chosen.is_empty() {
                    continue;
                }
                let messages = run.run.session.frames(&cam.camera)?;
                let tiles: Vec<RgbImage> = chosen
                    .iter()
                    .map(|(f, _)| {
                        let img = messages
                            .get(f.index)
                            .and_then(|m| RgbImage::decode("frame", &m.msg.data).ok())
                            .unwrap_or_else(|| grey(cam.width, cam.height));
                        // Reduced first, the curves drawn after, so that they stay crisp.
                        let factor = reduction_factor(img.width, TILE_WIDTH_PX);
                        let mut tile = reduce(&img, TILE_WIDTH_PX);
                        let scaled = |line: &[[f64; 2]]| -> Vec<[f64; 2]> {
                            line.iter().map(|p| reduced_point(*p, factor)).collect()
                        };
                        draw_centerline(&mut tile, &scaled(&f.desired_px), &[], DESIRED);
                        draw_centerline(
                            &mut tile,
                            &scaled(&f.centerline_px),
                            &f.bridged,
                            CENTERLINE,
                        );
                        tile
                    })
                    .collect();
                let stem = format!(
                    "frames_{}_{}_{}",
                    file_stem(&t.target),
                    file_stem(&cam.camera),
                    file_stem(&series.controller)
                );
                let path = dir.join(format!("{stem}.png"));
                tile(&tiles)
                    .save_png(&path)
                    .map_err(|e| AnalyzeError::Output {
                        path: path.clone(),
                        reason: e.to_string(),
                    })?;
                let labels: Vec<&str> = chosen.iter().map(|(_, l)| l.as_str()).collect();
                strips.push(Strip {
                    stem,
                    caption: format!(
                        "{}, {}{}, {} ({}): {}; green the segmented centerline (yellow dashes \
                         bridged), magenta the projected desired shape",
                        t.target,
                        cam.camera,
                        if cam.chosen { " (chosen)" } else { "" },
                        series.controller,
                        series.run,
                        labels.join(" · ")
                    ),
                });
            }
        }
    }
    Ok(strips)
}

/// A mid-grey image (a frame that did not decode).
fn grey(width: u32, height: u32) -> RgbImage {
    RgbImage {
        width,
        height,
        data: vec![128; width as usize * height as usize * 3],
    }
}

/// The smallest whole factor that makes an image `image_width` px wide at most `width` wide.
pub fn reduction_factor(image_width: u32, width: u32) -> usize {
    image_width.div_ceil(width.max(1)).max(1) as usize
}

/// Where pixel coordinates `p` of the full image fall in the image reduced by `factor` (a
/// reduced pixel's centre is the centre of its block).
pub fn reduced_point(p: [f64; 2], factor: usize) -> [f64; 2] {
    let f = factor as f64;
    p.map(|v| (v - 0.5 * (f - 1.0)) / f)
}

/// `img` reduced by [`reduction_factor`] to at most `width` wide (box filter: each output
/// pixel the mean of its block).
pub fn reduce(img: &RgbImage, width: u32) -> RgbImage {
    let f = reduction_factor(img.width, width);
    let (w, h) = (img.width as usize / f, img.height as usize / f);
    let mut data = vec![0u8; w * h * 3];
    let iw = img.width as usize;
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..f {
                    for dx in 0..f {
                        sum += u32::from(img.data[((y * f + dy) * iw + x * f + dx) * 3 + c]);
                    }
                }
                data[(y * w + x) * 3 + c] = (sum / (f * f) as u32) as u8;
            }
        }
    }
    RgbImage {
        width: w as u32,
        height: h as u32,
        data,
    }
}

/// `tiles` side by side, top-aligned, [`GAP_PX`] of white between them.
fn tile(tiles: &[RgbImage]) -> RgbImage {
    let width: u32 =
        tiles.iter().map(|t| t.width).sum::<u32>() + GAP_PX * tiles.len().saturating_sub(1) as u32;
    let height = tiles.iter().map(|t| t.height).max().unwrap_or(0);
    let (w, h) = (width as usize, height as usize);
    let mut data = vec![255u8; w * h * 3];
    let mut x0 = 0usize;
    for t in tiles {
        let tw = t.width as usize;
        for y in 0..t.height as usize {
            let src = &t.data[y * tw * 3..(y + 1) * tw * 3];
            data[(y * w + x0) * 3..(y * w + x0 + tw) * 3].copy_from_slice(src);
        }
        x0 += tw + GAP_PX as usize;
    }
    RgbImage {
        width,
        height,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ctr_formats::events::Phase;

    fn sample(index: usize, time_s: f64, error: Option<f64>) -> FrameSample {
        FrameSample {
            index,
            time_s,
            phase: Phase::Navigation,
            error_px: error,
            centerline_px: vec![[0.0, 0.0], [10.0, 0.0]],
            bridged: Vec::new(),
            desired_px: vec![[0.0, 1.0], [10.0, 1.0]],
        }
    }

    #[test]
    fn a_strip_has_the_instants_and_the_worst_frame_once() {
        let run = RunSeries {
            controller: "dls".into(),
            run: "r.mcap".into(),
            frames: (0..20)
                .map(|k| {
                    sample(
                        k,
                        f64::from(k as u32) * 0.5,
                        Some(if k == 7 { 9.0 } else { 1.0 }),
                    )
                })
                .collect(),
        };
        let chosen = strip_frames(&run, &[0.0, 5.0, 9.5]);
        let indices: Vec<usize> = chosen.iter().map(|(f, _)| f.index).collect();
        assert_eq!(indices, vec![0, 10, 19, 7]);
        assert!(chosen[3].1.contains("largest error 9.0 px"));
        // The worst frame at an instant is labelled there, not repeated.
        let chosen = strip_frames(&run, &[3.5]);
        assert_eq!(chosen.len(), 1);
        assert!(chosen[0].1.starts_with("t = 3.5 s (largest error"));
    }

    #[test]
    fn reduce_and_tile_keep_the_blocks_means_and_the_gaps() {
        let img = RgbImage {
            width: 4,
            height: 2,
            data: [[0u8, 0, 0], [100, 100, 100], [200, 200, 200], [50, 50, 50]]
                .iter()
                .cycle()
                .take(8)
                .flatten()
                .copied()
                .collect(),
        };
        let r = reduce(&img, 2);
        assert_eq!((r.width, r.height), (2, 1));
        assert_eq!(&r.data[..3], &[50, 50, 50]);
        assert_eq!(&r.data[3..], &[125, 125, 125]);
        let t = tile(&[r.clone(), r]);
        assert_eq!((t.width, t.height), (2 + GAP_PX + 2, 1));
        assert_eq!(&t.data[6..9], &[255, 255, 255]);
        // The centre of the block of pixels 2 and 3 is the reduced pixel 1.
        assert_eq!(reduced_point([2.5, 0.5], 2), [1.0, 0.0]);
        assert_eq!(reduction_factor(640, 320), 2);
        assert_eq!(reduction_factor(641, 320), 3);
    }
}
