//! `ctr-analyze calibrate`: a session's cameras calibrated from its calibration phase, as
//! text or JSON; `--save DIR` writes each estimate as `<camera>.calibration.toml`, the file
//! `ctr-record session` takes as a camera's `calibration`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use ctr_analyze::Session;
use ctr_analyze::calibrate::session::{
    CameraCalibrationResult, SessionCalibrationSettings, calibrate_camera,
};
use ctr_cli_support::outln;
use serde_json::json;

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The session file (MCAP).
    pub(super) session: PathBuf,
    /// Only these cameras (default: every camera in the session).
    #[arg(long = "camera", value_name = "NAME")]
    pub(super) cameras: Vec<String>,
    /// Print JSON.
    #[arg(long)]
    pub(super) json: bool,
    /// Write each camera's estimate to DIR/<camera>.calibration.toml (for `calibration = ...`
    /// of a camera in ctr-record's LAB.toml).
    #[arg(long, value_name = "DIR")]
    pub(super) save: Option<PathBuf>,
}

pub fn run(args: &CalibrateArgs) -> anyhow::Result<ExitCode> {
    let session = Session::open(&args.session)
        .with_context(|| format!("cannot read session {}", args.session.display()))?;
    let cameras = if args.cameras.is_empty() {
        session.cameras()
    } else {
        args.cameras.clone()
    };
    if cameras.is_empty() {
        anyhow::bail!("{}: no camera image topics", args.session.display());
    }
    let settings = SessionCalibrationSettings::default();
    let results = cameras
        .iter()
        .map(|c| calibrate_camera(&session, c, &settings))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = String::new();
    if args.json {
        let cams: Vec<_> = results.iter().map(to_json).collect();
        outln!(
            out,
            "{}",
            serde_json::to_string_pretty(&json!({
                "session": args.session.display().to_string(),
                "cameras": cams,
            }))?
        );
    } else {
        for r in &results {
            print_text(&mut out, r);
        }
    }
    if let Some(dir) = &args.save {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        for r in &results {
            let Ok(e) = &r.estimate else { continue };
            let (width, height) = image_size(&session, r)?;
            let calibration = ctr_formats::msgs::CameraCalibration {
                header: ctr_formats::msgs::Header::new(0, "robot"),
                camera: r.camera.clone(),
                width,
                height,
                projection: e.projection.to_row_major(),
                source: "estimated".into(),
                reprojection_rms: e.rms_px,
            };
            let note = format!(
                "{}: estimated by ctr-analyze calibrate from {} ({} dwells, RMS {:.3} px)",
                r.camera,
                args.session.display(),
                r.points.len(),
                e.rms_px
            );
            let path = dir.join(format!("{}.calibration.toml", r.camera));
            let text = ctr_formats::calibration_file::calibration_file_text(&calibration, &note);
            std::fs::write(&path, text)
                .with_context(|| format!("cannot write {}", path.display()))?;
            outln!(out, "wrote {}", path.display());
        }
    }
    ctr_cli_support::emit(&out)?;
    Ok(if results.iter().all(|r| r.estimate.is_ok()) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The size of `r`'s images: the recorded calibration's, else the first frame's.
fn image_size(session: &Session, r: &CameraCalibrationResult) -> anyhow::Result<(u32, u32)> {
    if let Some(c) = &r.recorded {
        return Ok((c.width, c.height));
    }
    let frames = session.frames(&r.camera)?;
    let first = frames
        .first()
        .with_context(|| format!("{}: no frames to take the image size from", r.camera))?;
    let img = ctr_analyze::image_io::RgbImage::decode(&r.camera, &first.msg.data)?;
    Ok((img.width, img.height))
}

fn to_json(r: &CameraCalibrationResult) -> serde_json::Value {
    let estimate = match &r.estimate {
        Ok(e) => json!({
            "projection": e.projection.to_row_major(),
            "reprojection_rms_px": e.rms_px,
            "reprojection_max_px": e.max_px,
            "dlt_rms_px": e.dlt_rms_px,
            "iterations": e.iterations,
            "converged": e.converged,
        }),
        Err(e) => json!({ "error": e.to_string() }),
    };
    json!({
        "camera": r.camera,
        "points": r.points,
        "estimate": estimate,
        "recorded": r.recorded.as_ref().map(|c| json!({
            "projection": c.projection.to_row_major(),
            "source": c.source,
            "width": c.width,
            "height": c.height,
        })),
        "versus_recorded": r.versus_recorded,
    })
}

fn print_text(out: &mut String, r: &CameraCalibrationResult) {
    let used = r
        .points
        .iter()
        .filter(|p| p.em_m.is_some() && p.pixel.is_some())
        .count();
    outln!(
        out,
        "{}: {} calibration dwells, {used} with an EM position and a segmented tip",
        r.camera,
        r.points.len()
    );
    match &r.estimate {
        Ok(e) => {
            outln!(out, "  estimated P (robot frame m -> px), row-major:");
            let p = e.projection.to_row_major();
            for row in p.chunks(4) {
                outln!(
                    out,
                    "    [{:>14.6e} {:>14.6e} {:>14.6e} {:>14.6e}]",
                    row[0],
                    row[1],
                    row[2],
                    row[3]
                );
            }
            outln!(
                out,
                "  reprojection RMS {:.3} px, max {:.3} px (DLT alone {:.3} px; {} LM iterations{})",
                e.rms_px,
                e.max_px,
                e.dlt_rms_px,
                e.iterations,
                if e.converged { "" } else { ", not converged" }
            );
        }
        Err(e) => outln!(out, "  no estimate: {e}"),
    }
    match (&r.recorded, &r.versus_recorded) {
        (Some(rec), Some(v)) => {
            outln!(
                out,
                "  vs the recorded calibration (source {}): calibration points mean {:.3} px, \
                 max {:.3} px; workspace grid ({} points) mean {:.3} px, max {:.3} px",
                rec.source,
                v.calibration_points.mean_px,
                v.calibration_points.max_px,
                v.workspace_grid.points,
                v.workspace_grid.mean_px,
                v.workspace_grid.max_px
            );
        }
        (None, _) => outln!(out, "  the session recorded no calibration for this camera"),
        _ => {}
    }
}
