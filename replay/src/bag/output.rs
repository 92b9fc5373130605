//! One controller's replay as a session file, `DIR/<input stem>.<controller>.mcap` (profile
//! ros2, the formats crate's types), in log-time order: the copied messages (events,
//! `/tf_static`, camera info and calibration), per waypoint the tip command, the joint command
//! and the controller step (at the command's log and publish times), the desired shape at its
//! rate, the backbone and (with `--render`) the camera frames at the recorded frame times.
//! Metadata: `replay` (what was replayed, from which file, with which settings), the input's
//! `session` record with the replayed controller, and the input's other records
//! (`calibration`).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use ctr_formats::msgs::{
    CompressedImage, ControllerStep, Header, JointState, Path as PathMsg, Point, PointStamped,
};
use ctr_formats::{ChannelId, SessionWriter, WriteSettings, topics};
use ctr_robot::Model;

use super::BagConfig;
use super::commands::MM_PER_M;
use super::input::Session;
use super::render::{SimCamera, Slot, SlotOutput, render_slots};
use super::run::{ControllerRun, Waypoint};
use crate::error::Result;

/// Slots rendered together (in parallel) before they are written.
const RENDER_BATCH: usize = 32;

/// What is written besides the run.
#[derive(Clone, Copy, Debug)]
pub struct OutputContext<'a> {
    /// The session replayed.
    pub session: &'a Session,
    /// The waypoints.
    pub waypoints: &'a [Waypoint],
    /// The frame and backbone times.
    pub slots: &'a [Slot],
    /// The cameras to render through (`None`: no frames).
    pub cameras: Option<&'a [SimCamera]>,
    /// The robot model.
    pub model: &'a Model,
    /// The `replay` metadata record, without the controller's entries.
    pub replay_metadata: &'a BTreeMap<String, String>,
}

/// What writing one replay did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WriteReport {
    /// Messages written.
    pub messages: u64,
    /// Camera frames rendered.
    pub frames: u64,
    /// Wall time of the backbones and frames (rendered in parallel batches).
    pub render_wall: Duration,
}

/// An item of the merged output, in log-time order; ties keep this order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Item {
    Copy(usize),
    Waypoint(usize),
    Slot(usize),
}

/// `sensor_msgs/JointState` of `q` (`l` in m, `a` in rad) with the velocity from the previous
/// command `dt_s` earlier (zero without one). ([`ctr_robot::msgs::joint_state`] assumes
/// commands 1 ms apart, as on the bench; a replay's are a waypoint apart.)
fn joint_state(q: &[f64], previous: Option<(&[f64], f64)>, stamp_nanos: u64) -> JointState {
    let n = q.len() / 2;
    let si = |k: usize, v: f64| if k < n { v / MM_PER_M } else { v };
    let velocity = match previous {
        Some((prev, dt_s)) if dt_s > 0.0 => q
            .iter()
            .zip(prev)
            .enumerate()
            .map(|(k, (a, b))| si(k, a - b) / dt_s)
            .collect(),
        _ => vec![0.0; q.len()],
    };
    JointState {
        header: Header::new(stamp_nanos, ""),
        name: (0..q.len())
            .map(|k| ctr_robot::limits::joint_name(k, n))
            .collect(),
        position: q.iter().enumerate().map(|(k, &v)| si(k, v)).collect(),
        velocity,
        effort: Vec::new(),
    }
}

struct Channels {
    tip: ChannelId,
    joints: ChannelId,
    step: ChannelId,
    desired: ChannelId,
    backbone: ChannelId,
    /// The channel of each copied message (same order as the copies).
    copies: Vec<ChannelId>,
    /// The image channel of each camera (same order as the cameras; empty without frames).
    images: Vec<ChannelId>,
}

/// The `session` record of a replay: the input's with the replayed controller and settings,
/// or a minimal one when the input has none.
fn session_record(
    ctx: &OutputContext<'_>,
    run: &ControllerRun,
    settings_toml: &str,
) -> BTreeMap<String, String> {
    let s = ctx.session;
    let mut m = s
        .metadata
        .clone()
        .unwrap_or_else(|| ctr_formats::SessionMetadata {
            session_id: s
                .file
                .file_stem()
                .map_or_else(|| "replay".into(), |x| x.to_string_lossy().into_owned()),
            tube_set: s.tube_set.0.to_toml(),
            start_time_nanos: s.start_time_nanos,
            ..Default::default()
        });
    m.controller = run.kind.key().into();
    m.controller_settings = settings_toml.into();
    m.to_entries()
}

/// Writes `run` as `path`.
///
/// # Errors
///
/// The file cannot be written; a frame cannot be rendered.
pub fn write_replay(
    path: &Path,
    ctx: &OutputContext<'_>,
    run: &ControllerRun,
    settings_toml: &str,
    on_frames: &(dyn Fn(usize) + Sync),
) -> Result<WriteReport> {
    let mut w = SessionWriter::create(path, &WriteSettings::default())?;
    let mut replay = ctx.replay_metadata.clone();
    replay.insert("controller".into(), run.kind.key().into());
    w.write_metadata("replay", &replay)?;
    w.write_metadata(
        ctr_formats::SESSION_METADATA,
        &session_record(ctx, run, settings_toml),
    )?;
    for (name, entries) in &ctx.session.extra_metadata {
        w.write_metadata(name, entries)?;
    }
    let mut ch = Channels {
        tip: w.add_channel::<PointStamped>(topics::TIP_COMMAND)?,
        joints: w.add_channel::<JointState>(topics::JOINT_COMMAND)?,
        step: w.add_channel::<ControllerStep>(topics::CONTROLLER_STEP)?,
        desired: w.add_channel::<PathMsg>(topics::DESIRED_SHAPE)?,
        backbone: w.add_channel::<PathMsg>(topics::BACKBONE)?,
        copies: Vec::with_capacity(ctx.session.copies.len()),
        images: Vec::new(),
    };
    for m in &ctx.session.copies {
        // Adding a topic again returns its channel.
        ch.copies
            .push(w.add_channel_for_type(&m.topic, &m.type_name)?);
    }
    if ctx.cameras.is_some() {
        for cam in &ctx.session.cameras {
            ch.images
                .push(w.add_channel::<CompressedImage>(&cam.image_topic)?);
        }
    }

    let mut items: Vec<(u64, Item)> = Vec::new();
    items.extend(
        ctx.session
            .copies
            .iter()
            .enumerate()
            .map(|(k, m)| (m.log_time_nanos, Item::Copy(k))),
    );
    items.extend(
        ctx.waypoints
            .iter()
            .enumerate()
            .map(|(k, wp)| (wp.command.log_time_nanos, Item::Waypoint(k))),
    );
    items.extend(
        ctx.slots
            .iter()
            .enumerate()
            .map(|(k, s)| (s.log_time_nanos, Item::Slot(k))),
    );
    items.sort();

    let mut report = WriteReport::default();
    let mut desired = run.desired.iter().peekable();
    let mut batch: Vec<SlotOutput> = Vec::new();
    let mut batch_start = 0;
    for (_, item) in items {
        match item {
            Item::Copy(k) => {
                let m = &ctx.session.copies[k];
                w.write_encoded(
                    ch.copies[k],
                    m.log_time_nanos,
                    m.publish_time_nanos,
                    &m.data,
                )?;
            }
            Item::Waypoint(k) => {
                let wp = &ctx.waypoints[k];
                let (log, publish) = (wp.command.log_time_nanos, wp.command.publish_time_nanos);
                let p = wp.command.point_mm / MM_PER_M;
                let tip = PointStamped {
                    header: Header::new(wp.command.stamp_nanos, topics::FRAME_ROBOT),
                    point: Point {
                        x: p.x,
                        y: p.y,
                        z: p.z,
                    },
                };
                w.write(ch.tip, log, publish, &tip)?;
                let previous = k.checked_sub(1).map(|j| {
                    let dt = log.saturating_sub(ctx.waypoints[j].command.log_time_nanos);
                    (run.steps[j].q.as_slice(), dt as f64 * 1e-9)
                });
                let js = joint_state(&run.steps[k].q, previous, wp.command.stamp_nanos);
                w.write(ch.joints, log, publish, &js)?;
                w.write(ch.step, log, publish, &run.messages[k])?;
                while let Some((_, path)) = desired.next_if(|(j, _)| *j == k) {
                    w.write(ch.desired, log, publish, path)?;
                }
            }
            Item::Slot(k) => {
                if k >= batch_start + batch.len() {
                    let started = Instant::now();
                    let end = (k + RENDER_BATCH).min(ctx.slots.len());
                    batch = render_slots(
                        ctx.model,
                        run,
                        ctx.waypoints,
                        &ctx.slots[k..end],
                        ctx.cameras,
                        on_frames,
                    )?;
                    batch_start = k;
                    report.render_wall += started.elapsed();
                }
                let slot = &ctx.slots[k];
                let out = &batch[k - batch_start];
                if let Some(b) = &out.backbone {
                    w.write(ch.backbone, slot.log_time_nanos, slot.publish_time_nanos, b)?;
                }
                for (i, f, image) in &out.images {
                    if let Some(&id) = ch.images.get(*i) {
                        w.write(id, f.log_time_nanos, f.publish_time_nanos, image)?;
                        report.frames += 1;
                    }
                }
            }
        }
    }
    report.messages = w.finish()?.messages;
    Ok(report)
}

/// The `replay` metadata record of `config` replaying `session`, without the controller
/// (which [`write_replay`] adds).
pub fn replay_metadata(
    config: &BagConfig,
    session: &Session,
    waypoints: usize,
    settings_toml: &str,
) -> BTreeMap<String, String> {
    let (tube_set, tube_set_source) = &session.tube_set;
    let entries = [
        ("input_file", config.input.display().to_string()),
        (
            "input_session_id",
            session
                .metadata
                .as_ref()
                .map_or_else(String::new, |m| m.session_id.clone()),
        ),
        (
            "input_controller",
            session
                .metadata
                .as_ref()
                .map_or_else(String::new, |m| m.controller.clone()),
        ),
        ("controller_settings", settings_toml.to_owned()),
        ("controller_settings_source", session.settings.1.to_owned()),
        ("desired", config.desired.key().to_owned()),
        (
            "bandwidth_mm",
            config
                .desired
                .bandwidth_mm()
                .map_or_else(String::new, |b| b.to_string()),
        ),
        (
            "decimation",
            config.decimation.as_ref().map_or_else(
                || "none".to_owned(),
                |d| {
                    format!(
                        "[{}, {}] mm, seed {}",
                        d.spacing_min_mm, d.spacing_max_mm, d.seed
                    )
                },
            ),
        ),
        (
            "phases",
            config
                .input_options
                .phases
                .iter()
                .map(|p| p.name())
                .collect::<Vec<_>>()
                .join(","),
        ),
        ("tip_commands", session.command_source.clone()),
        ("waypoints", waypoints.to_string()),
        ("tube_set", tube_set.to_toml()),
        ("tube_set_name", tube_set.name.clone()),
        ("tube_set_source", (*tube_set_source).to_owned()),
        ("q_init", format!("{:?}", session.q_init.0)),
        ("q_init_source", session.q_init.1.clone()),
        ("render", config.render.to_string()),
        (
            "truncated",
            session.truncation.as_ref().map_or_else(
                || "no".to_owned(),
                |t| {
                    format!(
                        "{} of {} bytes readable: {}",
                        t.bytes_readable, t.bytes_total, t.reason
                    )
                },
            ),
        ),
        (
            "damaged_chunks",
            if session.damaged_chunks.is_empty() {
                "none".to_owned()
            } else {
                session
                    .damaged_chunks
                    .iter()
                    .map(|d| d.describe(Some(session.start_time_nanos)))
                    .collect::<Vec<_>>()
                    .join("; ")
            },
        ),
        (
            "software_version",
            concat!("ctr-replay ", env!("CARGO_PKG_VERSION")).to_owned(),
        ),
        ("command", config.command_line.clone()),
    ];
    entries
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .collect()
}
