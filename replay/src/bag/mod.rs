//! `ctr-replay bag`: a logged session's tip commands sent one by one to each chosen controller
//! (Section V-B: the commands recorded under the QP shape controller replayed through the DLS
//! controller, so both see the same input).
//!
//! [`run_bag`] reads the session ([`input`]), takes the tip commands of the replayed phases as
//! waypoints ([`phases`], optionally decimated to the study's 0.9 ± 0.1 mm), builds the desired
//! shape ([`smoothing`]: the Gaussian kernel estimator with λ = 5 mm, or the raw commands),
//! runs Algorithm 1 for every controller in parallel from the session's initial joint values
//! ([`run`]), and writes per controller `DIR/<stem>.<controller>.mcap` ([`output`], with
//! [`render`]ed camera frames on request), then `steps.parquet`, `steps.csv` and
//! `summary.json` ([`summary`]).
//!
//! Rendering (`--render`) and the published backbones use the simulated bench's renderer, the
//! crate's default feature `render`; a build without it replays and summarises as always but
//! writes no backbones or frames and refuses `render` ([`render::render_unavailable`]).

pub mod commands;
pub mod input;
pub mod output;
pub mod phases;
pub mod recorded;
pub mod render;
pub mod run;
pub mod smoothing;
pub mod summary;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use ctr_formats::Warnings;
use ctr_robot::{ControllerKind, JointLimits, KinematicsSettings, Model};
use rayon::prelude::*;

use crate::error::{ReplayError, Result};
pub use input::{InputOptions, Session, StylusOptions};
use output::{OutputContext, WriteReport, replay_metadata, write_replay};
pub use phases::Decimation;
use render::Slot;
use run::{ControllerRun, RunSetup, Waypoint, run_controller};
pub use smoothing::DesiredMode;
pub use summary::ControllerSummary;

/// The desired shape's publishing rate when the session's scenario does not give one (Hz).
pub use ctr_formats::scenario::DEFAULT_DESIRED_RATE_HZ;

/// A checked `ctr-replay bag` configuration.
#[derive(Clone, Debug)]
pub struct BagConfig {
    /// The session file (never written to).
    pub input: PathBuf,
    /// The output folder (created if missing).
    pub out_dir: PathBuf,
    /// The controllers, each replayed into its own file.
    pub controllers: Vec<ControllerKind>,
    /// Render camera frames.
    pub render: bool,
    /// How the desired shape is built.
    pub desired: DesiredMode,
    /// Decimate the commands to the study's spacing.
    pub decimation: Option<Decimation>,
    /// How the session is read.
    pub input_options: InputOptions,
    /// The command line, for the metadata.
    pub command_line: String,
}

impl BagConfig {
    /// Checks the settings that do not need the session.
    ///
    /// # Errors
    ///
    /// [`ReplayError::BadSetting`] naming the setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |setting: &str, reason: &str| Err(ReplayError::bad_setting(setting, reason));
        if self.controllers.is_empty() {
            return bad(
                "controllers",
                "choose at least one of qp-shape, qp-tip, dls",
            );
        }
        if let DesiredMode::Smoothed { bandwidth_mm } = self.desired {
            smoothing::KernelSmoother::new(bandwidth_mm)?;
        }
        if let Some(m) = self.decimation.as_ref().and_then(|d| {
            crate::paths::generate::spacing_range_error(d.spacing_min_mm, d.spacing_max_mm)
        }) {
            return bad("decimation", &m);
        }
        if self.input_options.phases.is_empty() {
            return bad("phases", "choose at least one phase");
        }
        if let Some(s) = &self.input_options.stylus {
            if !s.rate_hz.is_none_or(|x| x.is_finite() && x > 0.0) {
                return bad("stylus.rate_hz", "must be positive");
            }
            if s.scale_xy.is_some_and(|x| !x.is_finite()) {
                return bad("stylus.scale_xy", "must be finite");
            }
            if s.scale_z.is_some_and(|x| !x.is_finite()) {
                return bad("stylus.scale_z", "must be finite");
            }
        }
        if self.render && !cfg!(feature = "render") {
            return Err(render::render_unavailable());
        }
        Ok(())
    }

    /// The output file of `controller`: `DIR/<input stem>.<controller>.mcap`.
    pub fn output_path(&self, controller: ControllerKind) -> PathBuf {
        let stem = self
            .input
            .file_stem()
            .map_or_else(|| "session".into(), |s| s.to_string_lossy().into_owned());
        self.out_dir
            .join(format!("{stem}.{}.mcap", controller.key()))
    }
}

/// Progress of [`run_bag`].
#[derive(Clone, Copy, Debug)]
pub enum ProgressEvent<'a> {
    /// The session is read: `total` units of work follow (a unit is a controller step or a
    /// rendered frame); the warnings so far.
    Loaded {
        /// Units of work.
        total: u64,
        /// Warnings about the session (truncation, ...).
        warnings: &'a Warnings,
    },
    /// `n` more units are done.
    Advance(u64),
}

/// One controller's replay file.
#[derive(Clone, Debug)]
pub struct ReplayOutput {
    /// The controller.
    pub controller: ControllerKind,
    /// The MCAP written.
    pub path: PathBuf,
    /// Its messages and frames.
    pub write: WriteReport,
    /// Wall time of the controller's run over the waypoints.
    pub run_wall: Duration,
}

/// What [`run_bag`] did.
#[derive(Clone, Debug)]
pub struct BagReport {
    /// The session as read.
    pub session: Session,
    /// The waypoints replayed.
    pub waypoints: Vec<Waypoint>,
    /// The replay files.
    pub outputs: Vec<ReplayOutput>,
    /// The summaries by controller key.
    pub summaries: BTreeMap<String, ControllerSummary>,
    /// Session time spanned by the waypoints (s).
    pub span_s: f64,
    /// Wall time of everything.
    pub wall: Duration,
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The waypoints of `session`: its commands (decimated if asked) with their desired points.
///
/// # Errors
///
/// A bandwidth that is not positive.
pub fn waypoints(
    session: &Session,
    desired: DesiredMode,
    decimation: Option<&Decimation>,
) -> Result<Vec<Waypoint>> {
    let commands = match decimation {
        Some(d) => phases::decimate(&session.commands, d),
        None => session.commands.clone(),
    };
    let points: Vec<_> = commands.iter().map(|c| c.point_mm).collect();
    let desired = desired.desired_points(&points)?;
    Ok(commands
        .into_iter()
        .zip(desired)
        .map(|(command, desired_mm)| Waypoint {
            command,
            desired_mm,
        })
        .collect())
}

/// Replays the session of `config` through every chosen controller and writes the outputs.
/// The steps: check the settings and outputs, read the session and its waypoints, plan the
/// frames (and build the cameras for `--render`), replay every controller in parallel into its
/// MCAP, then summarise and write the tables and `summary.json`.
///
/// # Errors
///
/// Bad settings (an output that would overwrite the input, rendering in a build without the
/// `render` feature), a session that cannot be replayed (see [`Session::load`]), rendering
/// without recorded cameras ([`ReplayError::NothingToRender`]), an output that cannot be
/// written.
pub fn run_bag(
    config: &BagConfig,
    progress: &(dyn Fn(ProgressEvent<'_>) + Sync),
) -> Result<BagReport> {
    let started = Instant::now();
    check_config(config)?;
    let mut session = Session::load(&config.input, &config.input_options)?;
    let waypoints = waypoints(&session, config.desired, config.decimation.as_ref())?;
    let (tube_set, _) = &session.tube_set;
    let model = Model::new(tube_set.clone(), KinematicsSettings::default())?;
    let limits = JointLimits::new(tube_set);
    let frames = plan_frames(config, &mut session, &waypoints)?;
    std::fs::create_dir_all(&config.out_dir).map_err(|source| ReplayError::Io {
        what: format!("creating {}", config.out_dir.display()),
        source,
    })?;
    let settings_toml = toml::to_string(&session.settings.0)
        .map_err(|e| ReplayError::bad_setting("controller_settings", e.to_string()))?;
    let replay_meta = replay_metadata(config, &session, waypoints.len(), &settings_toml);
    progress(ProgressEvent::Loaded {
        total: (config.controllers.len() * (waypoints.len() + frames.per_run)) as u64,
        warnings: &session.warnings,
    });
    let replay = Replay {
        config,
        session: &session,
        waypoints: &waypoints,
        model: &model,
        limits: &limits,
        frames: &frames,
        settings_toml: &settings_toml,
        replay_metadata: &replay_meta,
    };
    let (runs, outputs) = replay.every_controller(progress)?;
    let summaries = summarize_runs(config, &runs, &outputs, &waypoints);
    let span_s = span_s(&waypoints);
    let meta = summary::summary_meta(
        config,
        &session,
        &outputs,
        waypoints.len(),
        frames.per_run,
        span_s,
        started.elapsed(),
    );
    summary::write_tables_and_summary(
        &config.out_dir,
        &runs,
        &waypoints,
        session.start_time_nanos,
        &summaries,
        &meta,
    )?;
    Ok(BagReport {
        session,
        waypoints,
        outputs,
        summaries,
        span_s,
        wall: started.elapsed(),
    })
}

/// Step 1 of [`run_bag`]: the settings are valid and no output would overwrite the input.
fn check_config(config: &BagConfig) -> Result<()> {
    config.validate()?;
    for &c in &config.controllers {
        let output = config.output_path(c);
        if same_file(&output, &config.input) {
            return Err(ReplayError::bad_setting(
                "out_dir",
                format!("{} would overwrite the input", output.display()),
            ));
        }
    }
    Ok(())
}

/// The frames and backbones of a replay, the same for every controller.
struct FramePlan {
    /// The cameras to render through (with `--render`).
    cameras: Option<Vec<render::SimCamera>>,
    /// When frames are taken or backbones published.
    slots: Vec<Slot>,
    /// The log times of the slots with frames: the desired shape is current at each.
    frame_times: Vec<u64>,
    /// Frames rendered per controller (0 without `--render`).
    per_run: usize,
}

/// Step 2 of [`run_bag`]: the slots of the frames and backbones, and with `--render` the
/// cameras (a scenario the renderer ignores adds a warning to `session`).
fn plan_frames(
    config: &BagConfig,
    session: &mut Session,
    waypoints: &[Waypoint],
) -> Result<FramePlan> {
    let cameras = if config.render {
        if !session.cameras.iter().any(|c| !c.frames.is_empty()) {
            return Err(ReplayError::NothingToRender {
                file: config.input.clone(),
            });
        }
        let mut warnings = Warnings::new();
        let cameras = render::build_cameras(session, &mut warnings)?;
        session.warnings.extend(warnings);
        Some(cameras)
    } else {
        None
    };
    let slots = render::plan_slots(session, waypoints, config.render);
    let frame_times = slots
        .iter()
        .filter(|s| !s.frames.is_empty())
        .map(|s| s.log_time_nanos)
        .collect();
    let per_run = if config.render {
        slots.iter().map(|s| s.frames.len()).sum()
    } else {
        0
    };
    Ok(FramePlan {
        cameras,
        slots,
        frame_times,
        per_run,
    })
}

/// Everything the controllers' runs share.
struct Replay<'a> {
    config: &'a BagConfig,
    session: &'a Session,
    waypoints: &'a [Waypoint],
    model: &'a Model,
    limits: &'a JointLimits,
    frames: &'a FramePlan,
    settings_toml: &'a str,
    replay_metadata: &'a BTreeMap<String, String>,
}

impl Replay<'_> {
    /// Step 3 of [`run_bag`]: every controller's run and replay file, in parallel, in the
    /// order of the controllers.
    fn every_controller(
        &self,
        progress: &(dyn Fn(ProgressEvent<'_>) + Sync),
    ) -> Result<(Vec<ControllerRun>, Vec<ReplayOutput>)> {
        let results: Vec<Result<(ControllerRun, ReplayOutput)>> = self
            .config
            .controllers
            .par_iter()
            .map(|&kind| self.one_controller(kind, progress))
            .collect();
        let mut runs = Vec::new();
        let mut outputs = Vec::new();
        for r in results {
            let (run, out) = r?;
            runs.push(run);
            outputs.push(out);
        }
        Ok((runs, outputs))
    }

    /// One controller's run over the waypoints, written as its replay file.
    fn one_controller(
        &self,
        kind: ControllerKind,
        progress: &(dyn Fn(ProgressEvent<'_>) + Sync),
    ) -> Result<(ControllerRun, ReplayOutput)> {
        let desired_rate_hz = self
            .session
            .scenario
            .as_ref()
            .map_or(DEFAULT_DESIRED_RATE_HZ, |s| s.desired_rate_hz);
        let setup = RunSetup {
            model: self.model,
            limits: self.limits,
            settings: &self.session.settings.0,
            q_init: &self.session.q_init.0,
            desired_period_nanos: (1e9 / desired_rate_hz).round() as u64,
            desired_at_nanos: &self.frames.frame_times,
        };
        let run = run_controller(&setup, kind, self.waypoints, &|| {
            progress(ProgressEvent::Advance(1));
        })?;
        let ctx = OutputContext {
            session: self.session,
            waypoints: self.waypoints,
            slots: &self.frames.slots,
            cameras: self.frames.cameras.as_deref(),
            model: self.model,
            replay_metadata: self.replay_metadata,
        };
        let path = self.config.output_path(kind);
        let write = write_replay(&path, &ctx, &run, self.settings_toml, &|n| {
            progress(ProgressEvent::Advance(n as u64));
        })?;
        let run_wall = run.wall;
        Ok((
            run,
            ReplayOutput {
                controller: kind,
                path,
                write,
                run_wall,
            },
        ))
    }
}

/// Step 4 of [`run_bag`]: the summaries by controller key, with the frames rendered per
/// second when rendered.
fn summarize_runs(
    config: &BagConfig,
    runs: &[ControllerRun],
    outputs: &[ReplayOutput],
    waypoints: &[Waypoint],
) -> BTreeMap<String, ControllerSummary> {
    let rendered = if config.render { outputs } else { &[] };
    let frames_per_s: BTreeMap<String, f64> = rendered
        .iter()
        .map(|o| {
            let fps = o.write.frames as f64 / o.write.render_wall.as_secs_f64().max(1e-9);
            (o.controller.key().to_owned(), fps)
        })
        .collect();
    summary::summarize(runs, waypoints, &frames_per_s)
}

/// Session time spanned by the waypoints (s).
fn span_s(waypoints: &[Waypoint]) -> f64 {
    match (waypoints.first(), waypoints.last()) {
        (Some(a), Some(b)) => {
            b.command
                .log_time_nanos
                .saturating_sub(a.command.log_time_nanos) as f64
                * 1e-9
        }
        _ => 0.0,
    }
}
