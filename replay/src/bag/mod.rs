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

use ctr_robot::{ControllerKind, JointLimits, KinematicsSettings, Model};
use rayon::prelude::*;

use crate::error::{ReplayError, Result};
pub use input::{InputOptions, Session, StylusOptions};
use output::{OutputContext, WriteReport, replay_metadata, write_replay};
pub use phases::Decimation;
use run::{ControllerRun, RunSetup, Waypoint, run_controller};
pub use smoothing::DesiredMode;
pub use summary::ControllerSummary;

/// The desired shape's publishing rate when the session's scenario does not give one (Hz).
pub const DEFAULT_DESIRED_RATE_HZ: f64 = 5.0;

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
    /// [`ReplayError::BadSetting`] naming the option.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(ReplayError::BadSetting(m));
        if self.controllers.is_empty() {
            return bad("--controllers: choose at least one of qp-shape, qp-tip, dls".into());
        }
        if let DesiredMode::Smoothed { bandwidth_mm } = self.desired {
            smoothing::KernelSmoother::new(bandwidth_mm)?;
        }
        if let Some(m) = self.decimation.as_ref().and_then(|d| {
            crate::paths::generate::spacing_range_error(d.spacing_min_mm, d.spacing_max_mm)
        }) {
            return bad(format!("decimation {m}"));
        }
        if self.input_options.phases.is_empty() {
            return bad("--phases: choose at least one phase".into());
        }
        if let Some(s) = &self.input_options.stylus {
            let positive = |v: Option<f64>| v.is_none_or(|x| x.is_finite() && x > 0.0);
            if !positive(s.rate_hz) {
                return bad("--rate-hz must be positive".into());
            }
            if [s.scale_xy, s.scale_z]
                .iter()
                .any(|v| v.is_some_and(|x| !x.is_finite()))
            {
                return bad("--scale-xy and --scale-z must be finite".into());
            }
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
        warnings: &'a [String],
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
    /// Wall time of the controller run.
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
///
/// # Errors
///
/// Bad settings, a session that cannot be replayed (see [`Session::load`]), `--render` without
/// recorded cameras, an output that cannot be written.
pub fn run_bag(
    config: &BagConfig,
    progress: &(dyn Fn(ProgressEvent<'_>) + Sync),
) -> Result<BagReport> {
    let started = Instant::now();
    config.validate()?;
    for &c in &config.controllers {
        if same_file(&config.output_path(c), &config.input) {
            return Err(ReplayError::BadSetting(format!(
                "--out {}: {} would overwrite the input",
                config.out_dir.display(),
                config.output_path(c).display()
            )));
        }
    }
    let session = Session::load(&config.input, &config.input_options)?;
    let waypoints = waypoints(&session, config.desired, config.decimation.as_ref())?;
    let (tube_set, _) = &session.tube_set;
    let model = Model::new(tube_set.clone(), KinematicsSettings::default())?;
    let limits = JointLimits::new(tube_set);
    let cameras = if config.render {
        if !session.cameras.iter().any(|c| !c.frames.is_empty()) {
            return Err(commands::bad(
                &config.input,
                "--render: the session has no camera with a calibration \
                 (/<camera>/calibration, ctr_msgs/msg/CameraCalibration) and recorded frames \
                 (/<camera>/image/compressed) to render through",
            ));
        }
        Some(render::build_cameras(&session)?)
    } else {
        None
    };
    let slots = render::plan_slots(&session, &waypoints, config.render);
    let frame_times: Vec<u64> = slots
        .iter()
        .filter(|s| !s.frames.is_empty())
        .map(|s| s.log_time_nanos)
        .collect();
    let frames_per_run: usize = if config.render {
        slots.iter().map(|s| s.frames.len()).sum()
    } else {
        0
    };
    std::fs::create_dir_all(&config.out_dir).map_err(|source| ReplayError::Io {
        what: format!("creating {}", config.out_dir.display()),
        source,
    })?;
    let settings = &session.settings.0;
    let settings_toml = toml::to_string(settings)
        .map_err(|e| ReplayError::BadSetting(format!("controller settings: {e}")))?;
    let replay_meta = replay_metadata(config, &session, waypoints.len(), &settings_toml);
    progress(ProgressEvent::Loaded {
        total: (config.controllers.len() * (waypoints.len() + frames_per_run)) as u64,
        warnings: &session.warnings,
    });

    let desired_rate_hz = session
        .scenario
        .as_ref()
        .map_or(DEFAULT_DESIRED_RATE_HZ, |s| s.controller.desired_rate_hz);
    let setup = RunSetup {
        model: &model,
        limits: &limits,
        settings,
        q_init: &session.q_init.0,
        desired_period_nanos: (1e9 / desired_rate_hz).round() as u64,
        desired_at_nanos: &frame_times,
    };
    let ctx = OutputContext {
        session: &session,
        waypoints: &waypoints,
        slots: &slots,
        cameras: cameras.as_deref(),
        model: &model,
        replay_metadata: &replay_meta,
    };
    let results: Vec<Result<(ControllerRun, ReplayOutput)>> = config
        .controllers
        .par_iter()
        .map(|&kind| {
            let run = run_controller(&setup, kind, &waypoints, &|| {
                progress(ProgressEvent::Advance(1))
            })?;
            let path = config.output_path(kind);
            let write = write_replay(&path, &ctx, &run, &settings_toml, &|n| {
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
        })
        .collect();
    let mut runs = Vec::new();
    let mut outputs = Vec::new();
    for r in results {
        let (run, out) = r?;
        runs.push(run);
        outputs.push(out);
    }
    let rendered = if config.render { &outputs[..] } else { &[] };
    let frames_per_s: BTreeMap<String, f64> = rendered
        .iter()
        .map(|o| {
            let fps = o.write.frames as f64 / o.write.render_wall.as_secs_f64().max(1e-9);
            (o.controller.key().to_owned(), fps)
        })
        .collect();
    let summaries = summary::summarize(&runs, &waypoints, &frames_per_s);
    let span_s = match (waypoints.first(), waypoints.last()) {
        (Some(a), Some(b)) => {
            b.command
                .log_time_nanos
                .saturating_sub(a.command.log_time_nanos) as f64
                * 1e-9
        }
        _ => 0.0,
    };
    let wall = started.elapsed();
    let meta = summary::summary_meta(
        config,
        &session,
        &outputs,
        waypoints.len(),
        frames_per_run,
        span_s,
        wall,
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
