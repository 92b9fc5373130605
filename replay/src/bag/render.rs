//! Camera frames and backbones of a replay. The frame times are the session's recorded ones
//! (`/<camera>/image/compressed`); at each, the replayed robot's backbone (joint values of the
//! last step at or before it) is published on `/ctr/backbone` and, with `--render`, drawn by a
//! camera built from the session's recorded calibration (`/<camera>/calibration`), with the
//! scenario camera's look (JPEG quality, noise, clutter) when the session has one. Frames of
//! the background phase (robot not inserted) are rendered without the robot; other frames
//! before the first waypoint, where the replayed robot has no state, are left out. A session
//! without camera frames gets a backbone every [`BACKBONE_EVERY_WAYPOINTS`] waypoints.
//!
//! The backbone and the frames are the simulated bench's (`ctr-bench`: its backbone sampling
//! and renderer), behind the default feature `render`. Built without it, the slots are planned
//! as always but publish nothing (no `/ctr/backbone`, no frames), and rendering is refused
//! ([`render_unavailable`]).

#[cfg(feature = "render")]
use ctr_bench::outputs::backbone_path;
#[cfg(feature = "render")]
use ctr_bench::scene::BACKBONE_SPACING_MM;
#[cfg(feature = "render")]
use ctr_bench::{Backbone, CameraGeometry, RenderSettings, Scene};
#[cfg(feature = "render")]
use ctr_formats::Warnings;
use ctr_formats::events::Phase;
use ctr_formats::msgs::{CompressedImage, Path as PathMsg};
use ctr_robot::Model;
#[cfg(feature = "render")]
use rayon::prelude::*;

use super::input::{FrameTime, Session};
use super::run::{ControllerRun, Waypoint};
use crate::error::{ReplayError, Result};
#[cfg(feature = "render")]
use ctr_rng::Rng;

/// A camera to render through: the simulated bench's.
#[cfg(feature = "render")]
pub use ctr_bench::SimCamera;

/// A camera to render through; built without the `render` feature there are none.
#[cfg(not(feature = "render"))]
#[derive(Clone, Debug)]
pub enum SimCamera {}

/// Without camera frames, a backbone is published every this many waypoints (and at the last).
pub const BACKBONE_EVERY_WAYPOINTS: usize = 10;

/// The random stream of the cameras' background and noise seeds (per camera index).
#[cfg(feature = "render")]
const LOOK_STREAM: u64 = 0x5EE_0000;

/// The phase whose frames show no robot.
const NOT_INSERTED_PHASE: Phase = Phase::Background;

/// The error for rendering in a build without the `render` feature.
pub fn render_unavailable() -> ReplayError {
    ReplayError::bad_setting("render", "built without the `render` feature")
}

/// The cameras to render through, one per recorded camera of `session` (same order). The
/// look of each comes from the camera of the same name in the session's scenario (read in
/// full, as the bench reads it; a scenario the bench does not accept is ignored, with a
/// warning in `warnings`).
///
/// # Errors
///
/// A recorded projection that is not a camera (names the camera).
#[cfg(feature = "render")]
pub fn build_cameras(session: &Session, warnings: &mut Warnings) -> Result<Vec<SimCamera>> {
    let scenario = session.scenario.as_ref().and_then(|_| {
        let text = &session.metadata.as_ref()?.scenario;
        match ctr_bench::Scenario::from_toml_str(text, "session metadata") {
            Ok(s) => Some(s),
            Err(e) => {
                warnings.note(format!(
                    "rendering without the session's scenario camera look: {e}"
                ));
                None
            }
        }
    });
    session
        .cameras
        .iter()
        .enumerate()
        .map(|(index, rec)| {
            let c = &rec.calibration;
            let look = scenario.as_ref().and_then(|s| {
                let cfg = s.cameras.iter().find(|cfg| cfg.name() == c.camera)?;
                let seed = Rng::new(s.seed, LOOK_STREAM + index as u64).next_u64();
                Some(RenderSettings {
                    obstacles: s.obstacles.clone(),
                    ..RenderSettings::from_config(cfg, seed)
                })
            });
            Ok(match look {
                Some(settings) => SimCamera::new(
                    CameraGeometry::from_projection(&c.camera, c.width, c.height, &c.projection)?,
                    settings,
                ),
                None => SimCamera::from_projection(&c.camera, c.width, c.height, &c.projection)?,
            })
        })
        .collect()
}

/// Built without the `render` feature: no cameras.
///
/// # Errors
///
/// Always: [`render_unavailable`].
#[cfg(not(feature = "render"))]
pub fn build_cameras(
    _session: &Session,
    _warnings: &mut ctr_formats::Warnings,
) -> Result<Vec<SimCamera>> {
    Err(render_unavailable())
}

/// One time at which frames are taken (or a backbone is published).
#[derive(Clone, Debug, PartialEq)]
pub struct Slot {
    /// Log time (ns).
    pub log_time_nanos: u64,
    /// Publish time (ns).
    pub publish_time_nanos: u64,
    /// Header stamp (ns).
    pub stamp_nanos: u64,
    /// Whether the robot is shown (else the background phase: nothing inserted).
    pub robot: bool,
    /// The frames taken: camera index and times (empty for a backbone-only slot).
    pub frames: Vec<(usize, FrameTime)>,
}

/// The slots of a replay: the recorded frame times from the first waypoint on (frames of
/// several cameras at one log time share a slot), plus, with `render`, the background phase's
/// frames; without any frames, every [`BACKBONE_EVERY_WAYPOINTS`]-th waypoint and the last.
pub fn plan_slots(session: &Session, waypoints: &[Waypoint], render: bool) -> Vec<Slot> {
    let Some(first) = waypoints.first().map(|w| w.command.log_time_nanos) else {
        return Vec::new();
    };
    let mut frames: Vec<(usize, FrameTime)> = session
        .cameras
        .iter()
        .enumerate()
        .flat_map(|(i, c)| c.frames.iter().map(move |f| (i, *f)))
        .collect();
    if frames.is_empty() {
        let last = waypoints.len() - 1;
        return waypoints
            .iter()
            .enumerate()
            .filter(|(k, _)| k % BACKBONE_EVERY_WAYPOINTS == 0 || *k == last)
            .map(|(_, w)| Slot {
                log_time_nanos: w.command.log_time_nanos,
                publish_time_nanos: w.command.publish_time_nanos,
                stamp_nanos: w.command.stamp_nanos,
                robot: true,
                frames: Vec::new(),
            })
            .collect();
    }
    frames.sort_by_key(|(i, f)| (f.log_time_nanos, *i));
    let mut slots: Vec<Slot> = Vec::new();
    for (i, f) in frames {
        let t = f.log_time_nanos;
        let robot = t >= first;
        let background = render && session.phases.phase_at(t) == NOT_INSERTED_PHASE;
        if !(robot || background) {
            continue;
        }
        match slots.last_mut() {
            Some(s) if s.log_time_nanos == t => s.frames.push((i, f)),
            _ => slots.push(Slot {
                log_time_nanos: t,
                publish_time_nanos: f.publish_time_nanos,
                stamp_nanos: f.stamp_nanos,
                robot,
                frames: vec![(i, f)],
            }),
        }
    }
    slots
}

/// What a slot publishes.
#[derive(Clone, Debug, PartialEq)]
pub struct SlotOutput {
    /// The backbone (`None` in the background phase, and built without the `render`
    /// feature).
    pub backbone: Option<PathMsg>,
    /// The rendered frames: camera index, times, image.
    pub images: Vec<(usize, FrameTime, CompressedImage)>,
}

/// The backbones and (with `cameras`) frames of `slots`, in parallel; `on_slot` is called
/// with the number of frames of each slot done.
///
/// # Errors
///
/// The model's error for joint values it cannot evaluate, a JPEG that does not encode.
#[cfg(feature = "render")]
pub fn render_slots(
    model: &Model,
    run: &ControllerRun,
    waypoints: &[Waypoint],
    slots: &[Slot],
    cameras: Option<&[SimCamera]>,
    on_slot: &(dyn Fn(usize) + Sync),
) -> Result<Vec<SlotOutput>> {
    slots
        .par_iter()
        .map(|slot| {
            let backbone = match run.q_at(waypoints, slot.log_time_nanos) {
                Some(q) if slot.robot => {
                    Some(Backbone::from_model(model, q, None, BACKBONE_SPACING_MM)?.0)
                }
                _ => None,
            };
            let path = backbone
                .as_ref()
                .map(|b| backbone_path(b, slot.stamp_nanos));
            let mut images = Vec::new();
            if let Some(cameras) = cameras {
                let scene = backbone.map_or(Scene::NotInserted, Scene::Robot);
                for &(i, f) in &slot.frames {
                    if let Some(camera) = cameras.get(i) {
                        let image =
                            camera.compressed_image(&scene, f.frame_index, f.stamp_nanos)?;
                        images.push((i, f, image));
                    }
                }
            }
            on_slot(images.len());
            Ok(SlotOutput {
                backbone: path,
                images,
            })
        })
        .collect()
}

/// Built without the `render` feature: nothing for every slot (no backbone, no frames).
///
/// # Errors
///
/// None; the signature is that of the build with the feature.
#[cfg(not(feature = "render"))]
pub fn render_slots(
    _model: &Model,
    _run: &ControllerRun,
    _waypoints: &[Waypoint],
    slots: &[Slot],
    _cameras: Option<&[SimCamera]>,
    on_slot: &(dyn Fn(usize) + Sync),
) -> Result<Vec<SlotOutput>> {
    Ok(slots
        .iter()
        .map(|_| {
            on_slot(0);
            SlotOutput {
                backbone: None,
                images: Vec::new(),
            }
        })
        .collect())
}
