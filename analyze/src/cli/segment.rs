//! `ctr-analyze segment`: one image (or one session frame) to its centerline, as text or
//! JSON, with an optional overlay PNG.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::Args;
use ctr_analyze::{
    Background, BaseHint, BaseSource, RgbImage, SegmentSettings, Segmenter, Session, Threshold,
    segment::overlay,
};
use ctr_cli_support::outln;

#[derive(Debug, Args)]
pub struct SegmentArgs {
    /// The image (JPEG or PNG). Not with --session.
    pub(super) image: Option<PathBuf>,
    /// The background: an image of the same scene without the robot. Without it (an IMAGE
    /// alone) the robot is traced in the image itself, from --base along --direction, or
    /// without them from where it enters at an image border (the widest thin structure
    /// crossing lines along the borders, traced inward; base_choice widest_entry), and the
    /// result is low_confidence.
    #[arg(long, value_name = "IMAGE")]
    pub(super) background: Option<PathBuf>,
    /// The base (insertion point) pixel, `X,Y`. Without it the robot is taken to enter from
    /// an image border: the thinnest large foreground shape, based at its wider end (or the
    /// end nearer a border); the JSON's base_choice and base_border say which. For a session
    /// frame the recorded calibration gives the base.
    #[arg(long, value_name = "X,Y", value_parser = parse_point)]
    pub(super) base: Option<[f64; 2]>,
    /// The image direction the robot leaves the base in, `DX,DY` (need not be unit; e.g.
    /// `1,0` for a robot entering from the left). Needed with --base and without
    /// --background.
    #[arg(long, value_name = "DX,DY", value_parser = parse_point, requires = "base")]
    pub(super) direction: Option<[f64; 2]>,
    /// Take the image from this session file instead (with --camera and --frame).
    #[arg(
        long,
        value_name = "SESSION.mcap",
        requires = "camera",
        conflicts_with = "image"
    )]
    pub(super) session: Option<PathBuf>,
    /// The session camera, e.g. `cam_yz`.
    // `requires` alone lets `IMAGE --camera C` through (clap does not enforce a requirement
    // that conflicts with an argument given), hence the conflict with the image as well.
    #[arg(long, requires = "session", conflicts_with = "image")]
    pub(super) camera: Option<String>,
    /// The frame index on the camera's topic (0 is the first).
    #[arg(
        long,
        default_value_t = 0,
        requires = "session",
        conflicts_with = "image"
    )]
    pub(super) frame: usize,
    /// A fixed threshold on the difference (0-255) instead of Otsu's.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..))]
    pub(super) threshold: Option<u8>,
    /// Spacing of the centerline points (px).
    #[arg(long, default_value_t = 2.0)]
    pub(super) spacing: f64,
    /// Print JSON: {"status", "centerline": [[x, y], ...], "length_px", ...}.
    #[arg(long)]
    pub(super) json: bool,
    /// Write the image with the centerline drawn on it (PNG).
    #[arg(long, value_name = "OUT.png")]
    pub(super) overlay: Option<PathBuf>,
}

fn parse_point(s: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [x, y] => {
            let x: f64 = x.parse().map_err(|_| format!("`{x}` is not a number"))?;
            let y: f64 = y.parse().map_err(|_| format!("`{y}` is not a number"))?;
            if x.is_finite() && y.is_finite() {
                Ok([x, y])
            } else {
                Err("the coordinates must be finite".into())
            }
        }
        _ => Err(format!("expected X,Y, got `{s}`")),
    }
}

impl SegmentArgs {
    fn settings(&self) -> anyhow::Result<SegmentSettings> {
        let settings = SegmentSettings {
            threshold: self.threshold.map_or(Threshold::Otsu, Threshold::Fixed),
            spacing_px: self.spacing,
            ..SegmentSettings::default()
        };
        settings.validate().context("--spacing")?;
        Ok(settings)
    }
}

pub fn run(args: &SegmentArgs) -> anyhow::Result<ExitCode> {
    let settings = args.settings()?;
    let base_arg = args.base.map(|[x, y]| BaseHint::Pixel {
        x,
        y,
        direction: args.direction,
    });
    let (image, background, base, source) = if let Some(path) = &args.session {
        let camera = args.camera.as_deref().unwrap_or_default();
        let session = Session::open(path)
            .with_context(|| format!("cannot read session {}", path.display()))?;
        let frames = session.frames(camera)?;
        let Some(frame) = frames.get(args.frame) else {
            bail!(
                "{}: {camera} has {} frames, no frame {}",
                path.display(),
                frames.len(),
                args.frame
            );
        };
        let image = RgbImage::decode(&format!("{} frame {}", camera, args.frame), &frame.msg.data)?;
        let background = Some(match &args.background {
            Some(p) => Background::from_image(RgbImage::load(p)?),
            None => session.background(camera, &frames)?,
        });
        let base = match base_arg {
            Some(b) => b,
            None => session.base_hint(camera, &BaseSource::Recorded)?,
        };
        (
            image,
            background,
            base,
            format!("{} {camera} frame {}", path.display(), args.frame),
        )
    } else {
        let Some(path) = &args.image else {
            bail!("give an IMAGE (with --background) or --session, --camera and --frame");
        };
        let image = RgbImage::load(path)?;
        let background = match &args.background {
            Some(bg) => Some(Background::from_image(RgbImage::load(bg)?)),
            None if args.base.is_some() && args.direction.is_none() => bail!(
                "{}: without --background the image is traced alone, from --base along \
                 --direction DX,DY (give both, or neither to find where the robot enters at \
                 a border), or take the frame from a session with --session",
                path.display()
            ),
            None => None,
        };
        (
            image,
            background,
            base_arg.unwrap_or(BaseHint::Border),
            path.display().to_string(),
        )
    };
    if let Some(bg) = &background {
        bg.check_size(&image.view())?;
    }
    let segmenter = match background {
        Some(bg) => Segmenter::new(bg, settings)?,
        None => Segmenter::without_background(settings)?,
    };
    let seg = segmenter.segment(image.view(), &base);
    if let Some(out) = &args.overlay {
        overlay(image.view(), &seg)
            .save_png(out)
            .with_context(|| format!("cannot write the overlay {}", out.display()))?;
    }
    let mut out = String::new();
    if args.json {
        outln!(out, "{}", serde_json::to_string(&seg)?);
    } else {
        outln!(
            out,
            "{source}: {} ({} points, {:.1} px long, threshold {}, {:.2} ms)",
            seg.status.key(),
            seg.centerline.len(),
            seg.length_px,
            seg.threshold,
            seg.elapsed_ms
        );
        if let Some(detail) = &seg.detail {
            outln!(out, "  {detail}");
        }
        if seg.has_centerline() {
            let spans: Vec<String> = seg
                .bridged
                .iter()
                .map(|b| format!("{}-{}", b[0], b[1]))
                .collect();
            outln!(
                out,
                "  confidence {:.2}; bridged points: {}",
                seg.confidence,
                if spans.is_empty() {
                    "none".to_owned()
                } else {
                    spans.join(", ")
                }
            );
        }
        if let (Some(b), Some(t)) = (seg.base, seg.tip) {
            outln!(
                out,
                "  base ({:.2}, {:.2}) px, tip ({:.2}, {:.2}) px, mean width {:.1} px",
                b[0],
                b[1],
                t[0],
                t[1],
                seg.mean_width_px.unwrap_or(0.0)
            );
        }
        for p in &seg.centerline {
            outln!(out, "  {:.3} {:.3}", p[0], p[1]);
        }
    }
    ctr_cli_support::emit(&out)?;
    Ok(if seg.is_ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
