//! Reading the session to replay ([`Session::load`]): its metadata (tube set, controller
//! settings, scenario, stylus scales), the phases from its events, the tip commands of the
//! replayed phases (from the tip-command topic or the stylus, [`super::commands`]), the joint
//! values to start from, and what every replay carries over ([`super::recorded`]: cameras,
//! events, `/tf_static`, camera info and calibration). A truncated file is read as far as it
//! goes, with a warning.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ctr_bench::Scenario;
use ctr_formats::msgs::SessionEvent;
use ctr_formats::{RawMessage, SessionMetadata, SessionReader, Truncation, topics};
use ctr_robot::{ControllerSettings, JointLimits, KinematicsSettings, Model, TubeSet};
use nalgebra::Vector3;

use super::commands::{
    StylusMapping, bad, decoded_if_present, initial_joints, stylus_samples, tip_commands,
};
use super::phases::{DEFAULT_PHASES, PhaseTimeline, SESSION_PHASE, TimedPoint};
use super::recorded::copies_and_cameras;
pub use super::recorded::{FrameTime, RecordedCamera};
use crate::error::{ReplayError, Result};

/// Where the tip commands come from when they are made from the stylus.
#[derive(Clone, Debug, PartialEq)]
pub struct StylusOptions {
    /// The `omni_msgs/msg/OmniState` topic.
    pub topic: String,
    /// x-y scale; default the session's `stylus_scale_xy` (else 1).
    pub scale_xy: Option<f64>,
    /// z scale; default the session's `stylus_scale_z` (else 1).
    pub scale_z: Option<f64>,
    /// Stylus origin (mm); default the scenario's `[stylus] origin_mm` (else 0).
    pub origin_mm: Option<[f64; 3]>,
    /// Tip at the stylus origin (mm); default the tip at `q_init`.
    pub home_mm: Option<[f64; 3]>,
    /// Controller rate (Hz); default the scenario's `[controller] rate_hz` (else 100).
    pub rate_hz: Option<f64>,
}

/// How to read a session.
#[derive(Clone, Debug, PartialEq)]
pub struct InputOptions {
    /// The `PointStamped` tip-command topic (used unless `stylus` is set).
    pub tip_topic: String,
    /// Make the commands from the stylus instead.
    pub stylus: Option<StylusOptions>,
    /// The `JointState` topic the initial joint values come from.
    pub joint_topic: String,
    /// The `SessionEvent` topic the phases come from.
    pub event_topic: String,
    /// The phases whose commands are replayed (a session without phase events is replayed
    /// whole, as phase `session`).
    pub phases: Vec<&'static str>,
    /// The tube set, overriding the session's.
    pub tube_set: Option<TubeSet>,
    /// Controller settings, overriding the session's.
    pub settings: Option<ControllerSettings>,
    /// Initial joint values (mm, rad), overriding the session's.
    pub q_init: Option<Vec<f64>>,
}

impl Default for InputOptions {
    fn default() -> Self {
        Self {
            tip_topic: topics::TIP_COMMAND.into(),
            stylus: None,
            joint_topic: topics::JOINT_COMMAND.into(),
            event_topic: topics::SESSION_EVENT.into(),
            phases: DEFAULT_PHASES.to_vec(),
            tube_set: None,
            settings: None,
            q_init: None,
        }
    }
}

/// A value and where it came from (`session`, `paper`, or the flag that gave it).
pub type WithSource<T> = (T, &'static str);

/// A session read for replay.
#[derive(Clone, Debug)]
pub struct Session {
    /// The file.
    pub file: PathBuf,
    /// Its `session` metadata, if it has a usable one.
    pub metadata: Option<SessionMetadata>,
    /// Its other metadata records except `recording_stats` (e.g. `calibration`).
    pub extra_metadata: Vec<(String, BTreeMap<String, String>)>,
    /// How the file ends early, if it does.
    pub truncation: Option<Truncation>,
    /// The tube set, and where it came from (`session` or `--tube-set`).
    pub tube_set: WithSource<TubeSet>,
    /// The controller settings, and where they came from (`--settings`, `session` or
    /// `paper`).
    pub settings: WithSource<ControllerSettings>,
    /// The simulated scenario, if the session has one.
    pub scenario: Option<Scenario>,
    /// The phases.
    pub phases: PhaseTimeline,
    /// The tip commands of the replayed phases (mm), in time order.
    pub commands: Vec<TimedPoint>,
    /// What the commands were read from.
    pub command_source: String,
    /// Readable commands per phase, replayed or not.
    pub commands_by_phase: BTreeMap<&'static str, usize>,
    /// The initial joint values (mm, rad), and where they came from.
    pub q_init: (Vec<f64>, String),
    /// Messages copied into the replays: events, `/tf_static`, camera info and calibration.
    pub copies: Vec<RawMessage>,
    /// The cameras.
    pub cameras: Vec<RecordedCamera>,
    /// The session's start (ns): the metadata's, else the file's first message.
    pub start_time_nanos: u64,
    /// Things the user should know (truncation, dropped commands, ...).
    pub warnings: Vec<String>,
}

/// The built-in name of a tube set equal to `tube_set` (`1`, `2`), else its own name; the
/// paper's DLS weights are chosen by it.
pub fn tube_set_label(tube_set: &TubeSet) -> String {
    ctr_robot::tube_set::BUILTIN_TUBE_SETS
        .iter()
        .find(|name| TubeSet::builtin(name).as_ref() == Some(tube_set))
        .map_or_else(|| tube_set.name.clone(), |name| (*name).to_owned())
}

impl Session {
    /// Reads `file` (never written to) with `options`.
    ///
    /// # Errors
    ///
    /// A file that is not MCAP; [`ReplayError::NoTubeSet`]; [`ReplayError::BadSession`] for no
    /// usable tip commands in the replayed phases, a metadata entry or topic that does not
    /// parse, initial joint values outside the joint limits.
    pub fn load(file: &Path, options: &InputOptions) -> Result<Self> {
        let reader = SessionReader::open(file)?;
        Self::from_reader(&reader, file, options)
    }

    /// [`Session::load`] from an opened reader; `file` names it.
    ///
    /// # Errors
    ///
    /// As [`Session::load`].
    pub fn from_reader(
        reader: &SessionReader,
        file: &Path,
        options: &InputOptions,
    ) -> Result<Self> {
        let mut warnings = Vec::new();
        let metadata = match reader.session_metadata() {
            Some(Ok(m)) => Some(m),
            Some(Err(e)) => {
                warnings.push(format!(
                    "the `session` metadata is unusable ({e}); ignoring it"
                ));
                None
            }
            None => None,
        };
        let scenario = metadata
            .as_ref()
            .filter(|m| !m.scenario.trim().is_empty())
            .and_then(
                |m| match Scenario::from_toml_str(&m.scenario, "session metadata") {
                    Ok(s) => Some(s),
                    Err(e) => {
                        warnings.push(format!("ignoring the session's scenario: {e}"));
                        None
                    }
                },
            );
        let (tube_set, settings) = tube_set_and_settings(file, options, metadata.as_ref())?;

        let events = decoded_if_present::<SessionEvent>(reader, file, &options.event_topic)?
            .unwrap_or_default();
        let phases = PhaseTimeline::from_events(
            events
                .iter()
                .map(|e| (e.log_time_nanos, e.msg.event.as_str())),
        );
        let replayed = |phase: &str| phases.is_empty() || options.phases.contains(&phase);
        if phases.is_empty() {
            warnings.push(format!(
                "no phase events on {}: replaying every command as one phase `{SESSION_PHASE}`",
                options.event_topic
            ));
        }

        let limits = JointLimits::new(&tube_set.0);
        let (mut all, command_source) = match &options.stylus {
            None => {
                let (points, dropped) = tip_commands(reader, file, &options.tip_topic)?;
                if dropped > 0 {
                    warnings.push(format!(
                        "{dropped} tip commands on {} are not finite; left out",
                        options.tip_topic
                    ));
                }
                (points, options.tip_topic.clone())
            }
            Some(s) => {
                let rate_hz = s
                    .rate_hz
                    .or(scenario.as_ref().map(|sc| sc.controller.rate_hz))
                    .unwrap_or(100.0);
                let period_nanos = (1e9 / rate_hz).round() as u64;
                let keep = |t: u64| replayed(phases.phase_at(t));
                let samples = stylus_samples(reader, file, &s.topic, period_nanos, &keep)?;
                (samples, format!("{} through the stylus mapping", s.topic))
            }
        };
        let mut commands_by_phase = BTreeMap::new();
        for p in &mut all {
            p.phase = phases.phase_at(p.log_time_nanos);
            *commands_by_phase.entry(p.phase).or_insert(0) += 1;
        }
        let mut commands: Vec<TimedPoint> = all.into_iter().filter(|p| replayed(p.phase)).collect();
        let Some(first_nanos) = commands.first().map(|c| c.log_time_nanos) else {
            let truncated_note = reader.truncation().map_or(String::new(), |t| {
                format!(" (the file is truncated: {})", t.reason)
            });
            let found: Vec<String> = commands_by_phase
                .iter()
                .map(|(p, c)| format!("{p} {c}"))
                .collect();
            return Err(bad(
                file,
                format!(
                    "no tip commands in the phases {} on {command_source} (found: {}){truncated_note}; \
                     choose the phases with --phases",
                    options.phases.join(", "),
                    if found.is_empty() {
                        "none".into()
                    } else {
                        found.join(", ")
                    },
                ),
            ));
        };

        let q_init = match &options.q_init {
            Some(q) => {
                limits
                    .check(q)
                    .map_err(|e| bad(file, format!("--q-init: {e}")))?;
                (q.clone(), "--q-init".to_owned())
            }
            None => initial_joints(
                reader,
                file,
                &options.joint_topic,
                &limits,
                scenario.as_ref(),
                first_nanos,
                &mut warnings,
            )?,
        };

        if let Some(s) = &options.stylus {
            let mapping = stylus_mapping(
                s,
                &tube_set.0,
                &q_init.0,
                metadata.as_ref(),
                scenario.as_ref(),
            )?;
            for c in &mut commands {
                c.point_mm = mapping.tip_mm(&c.point_mm);
            }
        }

        let (copies, cameras) =
            copies_and_cameras(reader, file, &options.event_topic, &mut warnings)?;
        if let Some(t) = reader.truncation() {
            let last_s = commands.last().map_or(0.0, |c| {
                c.log_time_nanos.saturating_sub(first_nanos) as f64 * 1e-9
            });
            warnings.push(format!(
                "{} is truncated ({}; complete records up to byte {} of {}); replaying the {} tip \
                 commands of the replayed phases that are readable ({last_s:.2} s from the first)",
                file.display(),
                t.reason,
                t.bytes_readable,
                t.bytes_total,
                commands.len()
            ));
        }
        let start_time_nanos = metadata
            .as_ref()
            .map(|m| m.start_time_nanos)
            .filter(|&t| t > 0)
            .or(reader.info().start_time_nanos)
            .unwrap_or(first_nanos);
        let extra_metadata = reader
            .info()
            .metadata
            .iter()
            .filter(|(name, _)| {
                name != ctr_formats::SESSION_METADATA && name != ctr_formats::RECORDING_STATS
            })
            .cloned()
            .collect();
        Ok(Self {
            file: file.to_path_buf(),
            metadata,
            extra_metadata,
            truncation: reader.truncation().cloned(),
            tube_set,
            settings,
            scenario,
            phases,
            commands,
            command_source,
            commands_by_phase,
            q_init,
            copies,
            cameras,
            start_time_nanos,
            warnings,
        })
    }
}

/// The tube set (`--tube-set`, else the session's) and the controller settings (`--settings`,
/// else the session's, else the paper's for the tube set), each with where it came from.
fn tube_set_and_settings(
    file: &Path,
    options: &InputOptions,
    metadata: Option<&SessionMetadata>,
) -> Result<(WithSource<TubeSet>, WithSource<ControllerSettings>)> {
    let tube_set = match (&options.tube_set, metadata) {
        (Some(t), _) => (t.clone(), "--tube-set"),
        (None, Some(m)) if !m.tube_set.trim().is_empty() => {
            let origin = format!("{}: session metadata `tube_set`", file.display());
            (TubeSet::from_toml_str(&m.tube_set, &origin)?, "session")
        }
        _ => {
            return Err(ReplayError::NoTubeSet {
                file: file.to_path_buf(),
            });
        }
    };
    let n = tube_set.0.len();
    let settings = match (&options.settings, metadata) {
        (Some(s), _) => (s.clone(), "--settings"),
        (None, Some(m)) if !m.controller_settings.trim().is_empty() => {
            let s = toml::from_str::<ControllerSettings>(&m.controller_settings)
                .map_err(|e| bad(file, format!("session metadata `controller_settings`: {e}")))?;
            (s, "session")
        }
        _ => (
            ControllerSettings::paper(&tube_set_label(&tube_set.0), n),
            "paper",
        ),
    };
    settings
        .0
        .validate(n)
        .map_err(|e| bad(file, format!("controller settings ({}): {e}", settings.1)))?;

    Ok((tube_set, settings))
}

/// The stylus mapping: each part from its flag, else the session's metadata or scenario,
/// else the bench's defaults (unit scales, origin 0, home at the tip at `q_init`).
fn stylus_mapping(
    s: &StylusOptions,
    tube_set: &TubeSet,
    q_init: &[f64],
    metadata: Option<&SessionMetadata>,
    scenario: Option<&Scenario>,
) -> Result<StylusMapping> {
    let scale = |flag: Option<f64>, meta: Option<f64>| flag.or(meta).unwrap_or(1.0);
    let home_mm = match s.home_mm {
        Some(h) => Vector3::from(h),
        None => {
            let model = Model::new(tube_set.clone(), KinematicsSettings::default())?;
            model.shape(q_init, None, &[])?.tip_mm
        }
    };
    Ok(StylusMapping {
        home_mm,
        origin_mm: Vector3::from(
            s.origin_mm
                .or(scenario.map(|sc| sc.stylus.origin_mm))
                .unwrap_or_default(),
        ),
        scale_xy: scale(s.scale_xy, metadata.map(|m| m.stylus_scale_xy)),
        scale_z: scale(s.scale_z, metadata.map(|m| m.stylus_scale_z)),
    })
}
