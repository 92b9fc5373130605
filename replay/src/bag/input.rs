//! Reading the session to replay ([`Session::load`]): its metadata (tube set, controller
//! settings, scenario, stylus scales), the phases from its events, the tip commands of the
//! replayed phases (from the tip-command topic or the stylus, [`super::commands`]), the joint
//! values to start from, and what every replay carries over ([`super::recorded`]: cameras,
//! events, `/tf_static`, camera info and calibration). A truncated file is read as far as it
//! goes, with a warning.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ctr_formats::events::Phase;
use ctr_formats::msgs::SessionEvent;
use ctr_formats::scenario::DEFAULT_CONTROLLER_RATE_HZ;
use ctr_formats::{
    DamagedChunk, RawMessage, ReadOptions, RecordedScenario, SessionMetadata, SessionReader,
    StylusMapping, Truncation, Warnings, topics,
};
use ctr_robot::{ControllerSettings, JointLimits, KinematicsSettings, Model, TubeSet};
use nalgebra::Vector3;

use super::commands::{
    bad, bad_unless, decoded_if_present, initial_joints, stylus_samples, tip_commands,
};
use super::phases::{PhaseTimeline, TimedPoint};
use super::recorded::copies_and_cameras;
pub use super::recorded::{FrameTime, RecordedCamera};
use crate::error::{Remedy, ReplayError, Result};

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
    /// whole, as [`Phase::Session`]).
    pub phases: Vec<Phase>,
    /// The tube set, overriding the session's.
    pub tube_set: Option<TubeSet>,
    /// Controller settings, overriding the session's.
    pub settings: Option<ControllerSettings>,
    /// Initial joint values (mm, rad), overriding the session's.
    pub q_init: Option<Vec<f64>>,
    /// Refuse a file with a damaged chunk instead of replaying around it (`--strict`).
    pub strict: bool,
}

impl Default for InputOptions {
    fn default() -> Self {
        Self {
            tip_topic: topics::TIP_COMMAND.into(),
            stylus: None,
            joint_topic: topics::JOINT_COMMAND.into(),
            event_topic: topics::SESSION_EVENT.into(),
            phases: Phase::MEASURED.to_vec(),
            tube_set: None,
            settings: None,
            q_init: None,
            strict: false,
        }
    }
}

/// A value and where it came from (`session`, `paper`, or `--tube-set` / `--settings` /
/// `--q-init` for one given in the options: the label the outputs' metadata has always
/// carried).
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
    /// The tube set, and where it came from (`session`, or `--tube-set` when given).
    pub tube_set: WithSource<TubeSet>,
    /// The controller settings, and where they came from (`--settings` when given, `session`
    /// or `paper`).
    pub settings: WithSource<ControllerSettings>,
    /// The simulated scenario the session's metadata records (the values a replay needs), if
    /// it has one.
    pub scenario: Option<RecordedScenario>,
    /// The phases.
    pub phases: PhaseTimeline,
    /// The tip commands of the replayed phases (mm), in time order.
    pub commands: Vec<TimedPoint>,
    /// What the commands were read from.
    pub command_source: String,
    /// Readable commands per phase, replayed or not.
    pub commands_by_phase: BTreeMap<Phase, usize>,
    /// The initial joint values (mm, rad), and where they came from.
    pub q_init: (Vec<f64>, String),
    /// Messages copied into the replays: events, `/tf_static`, camera info and calibration.
    pub copies: Vec<RawMessage>,
    /// The cameras.
    pub cameras: Vec<RecordedCamera>,
    /// The session's start (ns): the metadata's, else the file's first message.
    pub start_time_nanos: u64,
    /// The chunks skipped as damaged, with what they held.
    pub damaged_chunks: Vec<DamagedChunk>,
    /// Things the user should know (truncation, damaged chunks, dropped commands, ...).
    pub warnings: Warnings,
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
    /// A file that is not MCAP; [`ReplayError::NoTubeSet`]; [`ReplayError::BadSetting`] for
    /// initial joint values given outside the joint limits; [`ReplayError::BadSession`] for no
    /// usable tip commands in the replayed phases, a metadata entry or topic that does not
    /// parse, initial joint values of the session outside the joint limits.
    pub fn load(file: &Path, options: &InputOptions) -> Result<Self> {
        let read = ReadOptions {
            strict: options.strict,
            ..ReadOptions::default()
        };
        let reader = SessionReader::open_with(file, read)?;
        Self::from_reader(&reader, file, options)
    }

    /// [`Session::load`] from an opened reader; `file` names it. The steps: the metadata and
    /// its scenario, the tube set and settings, the phases, the tip commands of the replayed
    /// phases, the initial joint values, the stylus mapping (for commands made from the
    /// stylus), what every replay copies, and a warning for a truncated file and for each
    /// damaged chunk skipped (all of which a strict reader refuses instead).
    ///
    /// # Errors
    ///
    /// As [`Session::load`].
    pub fn from_reader(
        reader: &SessionReader,
        file: &Path,
        options: &InputOptions,
    ) -> Result<Self> {
        let mut warnings = Warnings::new();
        let damaged_chunks = reader.damaged_chunks().to_vec();
        for d in &damaged_chunks {
            warnings.push(
                file.display().to_string(),
                d.skipped_warning(reader.info().start_time_nanos),
            );
        }
        let metadata = usable_metadata(reader, &mut warnings);
        let scenario = metadata_scenario(metadata.as_ref(), &mut warnings);
        let (tube_set, settings) = tube_set_and_settings(file, options, metadata.as_ref())?;
        let phases = read_phases(reader, file, options, &mut warnings)?;
        let (all, command_source) = read_commands(
            reader,
            file,
            options,
            &phases,
            scenario.as_ref(),
            &mut warnings,
        )?;
        let (mut commands, commands_by_phase) = replayed_commands(all, &phases, options);
        let Some(first_nanos) = commands.first().map(|c| c.log_time_nanos) else {
            return Err(no_commands_error(
                reader,
                file,
                options,
                &command_source,
                &commands_by_phase,
            ));
        };
        let q_init = start_joints(
            reader,
            file,
            options,
            &tube_set.0,
            scenario.as_ref(),
            first_nanos,
            &mut warnings,
        )?;
        if let Some(s) = &options.stylus {
            let (mapping, home_mm) = stylus_mapping(
                s,
                &tube_set.0,
                &q_init.0,
                metadata.as_ref(),
                scenario.as_ref(),
            )?;
            for c in &mut commands {
                c.point_mm = Vector3::from(mapping.tip_mm(home_mm, c.point_mm.into()));
            }
        }
        let (copies, cameras) =
            copies_and_cameras(reader, file, &options.event_topic, &mut warnings)?;
        if let Some(t) = reader.truncation() {
            warnings.note(truncation_warning(file, t, &commands, first_nanos));
        }
        let start_time_nanos = metadata
            .as_ref()
            .map(|m| m.start_time_nanos)
            .filter(|&t| t > 0)
            .or(reader.info().start_time_nanos)
            .unwrap_or(first_nanos);
        Ok(Self {
            file: file.to_path_buf(),
            extra_metadata: extra_metadata(reader),
            metadata,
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
            damaged_chunks,
            warnings,
        })
    }

    /// The readable commands per phase name, in name order (as `summary.json` lists them).
    pub fn commands_by_phase_name(&self) -> BTreeMap<&'static str, usize> {
        by_phase_name(&self.commands_by_phase)
    }
}

/// Counts per phase keyed by the phase's name, in name order.
fn by_phase_name(counts: &BTreeMap<Phase, usize>) -> BTreeMap<&'static str, usize> {
    counts.iter().map(|(p, c)| (p.name(), *c)).collect()
}

/// Step 1: the session's `session` metadata, if it has a usable one (an unusable one is
/// ignored with a warning).
fn usable_metadata(reader: &SessionReader, warnings: &mut Warnings) -> Option<SessionMetadata> {
    match reader.session_metadata() {
        Some(Ok(m)) => Some(m),
        Some(Err(e)) => {
            warnings.note(format!(
                "the `session` metadata is unusable ({e}); ignoring it"
            ));
            None
        }
        None => None,
    }
}

/// Step 2: the simulated scenario the metadata carries, if any (one that does not parse is
/// ignored with a warning).
fn metadata_scenario(
    metadata: Option<&SessionMetadata>,
    warnings: &mut Warnings,
) -> Option<RecordedScenario> {
    let text = &metadata.filter(|m| !m.scenario.trim().is_empty())?.scenario;
    match RecordedScenario::from_toml_str(text, "session metadata") {
        Ok(s) => Some(s),
        Err(e) => {
            warnings.note(format!("ignoring the session's scenario: {e}"));
            None
        }
    }
}

/// Step 4: the phases from the session events (none, with a warning: the whole session is one
/// phase).
fn read_phases(
    reader: &SessionReader,
    file: &Path,
    options: &InputOptions,
    warnings: &mut Warnings,
) -> Result<PhaseTimeline> {
    let events =
        decoded_if_present::<SessionEvent>(reader, file, &options.event_topic)?.unwrap_or_default();
    let phases = PhaseTimeline::from_events(
        events
            .iter()
            .map(|e| (e.log_time_nanos, e.msg.event.as_str())),
    );
    if phases.is_empty() {
        warnings.note(format!(
            "no phase events on {}: replaying every command as one phase `{}`",
            options.event_topic,
            Phase::Session.name()
        ));
    }
    Ok(phases)
}

/// Whether the commands of `phase` are replayed: a chosen phase, or any when the session has
/// no phase events.
fn is_replayed(phases: &PhaseTimeline, options: &InputOptions, phase: Phase) -> bool {
    phases.is_empty() || options.phases.contains(&phase)
}

/// Step 5: every readable tip command (from the tip-command topic, or sampled from the stylus
/// in the replayed phases at the controller rate), phases not yet set; with what they were read
/// from.
fn read_commands(
    reader: &SessionReader,
    file: &Path,
    options: &InputOptions,
    phases: &PhaseTimeline,
    scenario: Option<&RecordedScenario>,
    warnings: &mut Warnings,
) -> Result<(Vec<TimedPoint>, String)> {
    match &options.stylus {
        None => {
            let (points, dropped) = tip_commands(reader, file, &options.tip_topic)?;
            if dropped > 0 {
                warnings.note(format!(
                    "{dropped} tip commands on {} are not finite; left out",
                    options.tip_topic
                ));
            }
            Ok((points, options.tip_topic.clone()))
        }
        Some(s) => {
            let rate_hz = s
                .rate_hz
                .or(scenario.map(|sc| sc.controller_rate_hz))
                .unwrap_or(DEFAULT_CONTROLLER_RATE_HZ);
            let period_nanos = (1e9 / rate_hz).round() as u64;
            let keep = |t: u64| is_replayed(phases, options, phases.phase_at(t));
            let samples = stylus_samples(reader, file, &s.topic, period_nanos, &keep)?;
            Ok((samples, format!("{} through the stylus mapping", s.topic)))
        }
    }
}

/// Step 6: the commands of the replayed phases, each with its phase set, and the readable
/// commands per phase (replayed or not).
fn replayed_commands(
    mut all: Vec<TimedPoint>,
    phases: &PhaseTimeline,
    options: &InputOptions,
) -> (Vec<TimedPoint>, BTreeMap<Phase, usize>) {
    let mut by_phase = BTreeMap::new();
    for p in &mut all {
        p.phase = phases.phase_at(p.log_time_nanos);
        *by_phase.entry(p.phase).or_insert(0) += 1;
    }
    let replayed = all
        .into_iter()
        .filter(|p| is_replayed(phases, options, p.phase))
        .collect();
    (replayed, by_phase)
}

/// The error for no tip commands in the replayed phases: which phases have how many.
fn no_commands_error(
    reader: &SessionReader,
    file: &Path,
    options: &InputOptions,
    command_source: &str,
    commands_by_phase: &BTreeMap<Phase, usize>,
) -> ReplayError {
    let truncated_note = reader.truncation().map_or(String::new(), |t| {
        format!(" (the file is truncated: {})", t.reason)
    });
    let found: Vec<String> = by_phase_name(commands_by_phase)
        .iter()
        .map(|(p, c)| format!("{p} {c}"))
        .collect();
    let chosen: Vec<&str> = options.phases.iter().map(|p| p.name()).collect();
    bad_unless(
        file,
        format!(
            "no tip commands in the phases {} on {command_source} (found: {}){truncated_note}",
            chosen.join(", "),
            if found.is_empty() {
                "none".into()
            } else {
                found.join(", ")
            },
        ),
        Remedy::Phases,
    )
}

/// Step 7: the initial joint values (given, else the session's, see [`initial_joints`]) and
/// where they came from.
fn start_joints(
    reader: &SessionReader,
    file: &Path,
    options: &InputOptions,
    tube_set: &TubeSet,
    scenario: Option<&RecordedScenario>,
    first_nanos: u64,
    warnings: &mut Warnings,
) -> Result<(Vec<f64>, String)> {
    let limits = JointLimits::new(tube_set);
    match &options.q_init {
        Some(q) => {
            limits
                .check(q)
                .map_err(|e| ReplayError::bad_setting("q_init", e.to_string()))?;
            Ok((q.clone(), "--q-init".to_owned()))
        }
        None => initial_joints(
            reader,
            file,
            &options.joint_topic,
            &limits,
            scenario,
            first_nanos,
            warnings,
        ),
    }
}

/// The warning for a truncated file: how much of it is readable and what is replayed.
fn truncation_warning(
    file: &Path,
    t: &Truncation,
    commands: &[TimedPoint],
    first_nanos: u64,
) -> String {
    let last_s = commands.last().map_or(0.0, |c| {
        c.log_time_nanos.saturating_sub(first_nanos) as f64 * 1e-9
    });
    format!(
        "{} is truncated ({}; complete records up to byte {} of {}); replaying the {} tip \
         commands of the replayed phases that are readable ({last_s:.2} s from the first)",
        file.display(),
        t.reason,
        t.bytes_readable,
        t.bytes_total,
        commands.len()
    )
}

/// The session's metadata records other than `session` and `recording_stats`.
fn extra_metadata(reader: &SessionReader) -> Vec<(String, BTreeMap<String, String>)> {
    reader
        .info()
        .metadata
        .iter()
        .filter(|(name, _)| {
            name != ctr_formats::SESSION_METADATA && name != ctr_formats::RECORDING_STATS
        })
        .cloned()
        .collect()
}

/// Step 3: the tube set (given, else the session's) and the controller settings (given, else
/// the session's, else the paper's for the tube set), each with where it came from.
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

/// Step 8 (commands made from the stylus): the stylus mapping and the tip at the stylus
/// origin, each part as given, else from the session's metadata or scenario, else the bench's
/// defaults (unit scales, origin 0, home at the tip at `q_init`).
fn stylus_mapping(
    s: &StylusOptions,
    tube_set: &TubeSet,
    q_init: &[f64],
    metadata: Option<&SessionMetadata>,
    scenario: Option<&RecordedScenario>,
) -> Result<(StylusMapping, [f64; 3])> {
    let scale = |given: Option<f64>, meta: Option<f64>| given.or(meta).unwrap_or(1.0);
    let home_mm = match s.home_mm {
        Some(h) => h,
        None => {
            let model = Model::new(tube_set.clone(), KinematicsSettings::default())?;
            model.shape(q_init, None, &[])?.tip_mm.into()
        }
    };
    let mapping = StylusMapping {
        origin_mm: s
            .origin_mm
            .or(scenario.map(|sc| sc.stylus.origin_mm))
            .unwrap_or_default(),
        scale_xy: scale(s.scale_xy, metadata.map(|m| m.stylus_scale_xy)),
        scale_z: scale(s.scale_z, metadata.map(|m| m.stylus_scale_z)),
    };
    Ok((mapping, home_mm))
}
