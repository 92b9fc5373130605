//! A simulated session, from its request ([`SimRequest`]) to the finished file: the scenario, tube set and
//! controller settings are loaded and checked first, then the output file is created (so an
//! unwritable path fails before any device starts), the metadata is written, and the bench
//! runs through the recording pipeline.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::Ordering;

use ctr_bench::{Bench, Scenario};
use ctr_formats::{SessionMetadata, WriteSettings};
use ctr_robot::{ControllerKind, ControllerSettings, TubeSet};

use crate::clock::{Clock, system_now_nanos};
use crate::error::{RecordError, Result};
use crate::pipeline::{PipelineSettings, Recorder, RecordingReport, Snapshot};
use crate::sim::{SimProgress, bench_sources};
use crate::source::StopSignal;

/// What a simulated session is asked to do (the options of `ctr-record sim`), before any
/// checking.
#[derive(Debug, Clone)]
pub struct SimRequest {
    /// Scenario TOML file.
    pub scenario: PathBuf,
    /// Output MCAP file.
    pub out: PathBuf,
    /// The controller in the loop.
    pub controller: ControllerKind,
    /// Controller settings TOML (defaults: the paper's for the tube set).
    pub settings: Option<PathBuf>,
    /// Tube set name or file, overriding the scenario's.
    pub tube_set: Option<String>,
    /// Cut the session after this many seconds.
    pub duration_s: Option<f64>,
    /// Pace the bench to the wall clock.
    pub realtime: bool,
    /// The session's start (ns since the Unix epoch), which every stamp and log time counts
    /// from, so a scenario re-recorded with its file's start reproduces its messages (as
    /// `sample_logs/regenerate.sh` does). Default: now. Not with `realtime` (its log times are
    /// the wall clock's).
    pub start_nanos: Option<u64>,
    /// MCAP writing.
    pub write: WriteSettings,
    /// Replace an existing output file.
    pub force: bool,
}

impl Default for SimRequest {
    fn default() -> Self {
        Self {
            scenario: PathBuf::new(),
            out: PathBuf::new(),
            controller: ControllerKind::QpShape,
            settings: None,
            tube_set: None,
            duration_s: None,
            realtime: false,
            start_nanos: None,
            write: WriteSettings::default(),
            force: false,
        }
    }
}

/// A checked simulated session, ready to run.
#[derive(Debug)]
pub struct SimSession {
    request: SimRequest,
    scenario: Scenario,
    scenario_text: String,
    tube_set: TubeSet,
    settings: ControllerSettings,
    duration_nanos: Option<u64>,
    bench: Bench,
}

pub(crate) fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| RecordError::Io {
        path: path.to_owned(),
        source,
    })
}

/// The controller settings TOML file at `path`.
fn load_settings(path: &Path) -> Result<ControllerSettings> {
    let text = read_text(path)?;
    toml::from_str::<ControllerSettings>(&text).map_err(|e| RecordError::BadSetting {
        setting: "settings".into(),
        reason: format!("{}: {}", path.display(), e.to_string().trim_end()),
    })
}

/// The session cut (ns), if any: `duration_s` must be a positive number of seconds.
pub(crate) fn duration_nanos(duration_s: Option<f64>) -> Result<Option<u64>> {
    match duration_s {
        None => Ok(None),
        Some(s) if s.is_finite() && s > 0.0 => Ok(Some((s * 1e9) as u64)),
        Some(s) => Err(RecordError::BadSetting {
            setting: "duration_s".into(),
            reason: format!("{s} is not a positive number of seconds"),
        }),
    }
}

/// The output file must be named, and may exist only if it is to be replaced.
pub(crate) fn check_output(out: &Path, force: bool) -> Result<()> {
    if out.as_os_str().is_empty() {
        return Err(RecordError::BadSetting {
            setting: "out".into(),
            reason: "is empty".into(),
        });
    }
    if out.exists() && !force {
        return Err(RecordError::OutputExists {
            path: out.to_owned(),
        });
    }
    Ok(())
}

impl SimSession {
    /// Load and check everything the session needs; no file is written yet.
    ///
    /// # Errors
    ///
    /// An unreadable file ([`RecordError::Io`]), a bad scenario or tube set, controller
    /// settings that do not parse or validate ([`RecordError::BadSetting`] `settings`), a bad
    /// `duration_s` or an empty `out` ([`RecordError::BadSetting`]), an existing `out` without
    /// `force` ([`RecordError::OutputExists`]), bad write settings.
    pub fn new(request: SimRequest) -> Result<Self> {
        let scenario_text = read_text(&request.scenario)?;
        let origin = request.scenario.display().to_string();
        let scenario = Scenario::from_toml_str(&scenario_text, &origin)?;
        let tube_spec = request
            .tube_set
            .clone()
            .unwrap_or_else(|| scenario.tube_set.clone());
        let tube_set = TubeSet::load(&tube_spec)?;
        let settings = match &request.settings {
            Some(path) => load_settings(path)?,
            None => ControllerSettings::paper(&tube_set.name, tube_set.len()),
        };
        settings.validate(tube_set.len())?;
        let duration_nanos = duration_nanos(request.duration_s)?;
        if request.realtime && request.start_nanos.is_some() {
            return Err(RecordError::BadSetting {
                setting: "start_nanos".into(),
                reason: "a real-time session starts now (its log times are the wall clock's)"
                    .into(),
            });
        }
        check_output(&request.out, request.force)?;
        request.write.validate()?;
        // The bench is simulated hardware: building it checks the scenario against the robot
        // (q_init in the limits, cameras) but starts nothing.
        let bench = Bench::new(&scenario, &tube_set, request.controller, settings.clone())?;
        Ok(Self {
            request,
            scenario,
            scenario_text,
            tube_set,
            settings,
            duration_nanos,
            bench,
        })
    }

    /// The session's length in seconds (after any `--duration` cut).
    pub fn duration_s(&self) -> f64 {
        let full = self.bench.duration_nanos();
        self.duration_nanos.map_or(full, |d| full.min(d)) as f64 * 1e-9
    }

    fn metadata(&self, start_nanos: u64, clock: &Clock) -> Result<SessionMetadata> {
        let settings = toml::to_string(&self.settings).map_err(|e| RecordError::BadSetting {
            setting: "settings".into(),
            reason: format!("cannot be written as TOML: {e}"),
        })?;
        Ok(SessionMetadata {
            session_id: format!("{}-{}", self.scenario.name, start_nanos / 1_000_000),
            operator: "simulated operator (ctr-bench)".into(),
            phantom: "simulated phantom (ctr-bench)".into(),
            target: {
                let [x, y, z] = self.scenario.target_mm;
                format!("[{x}, {y}, {z}] mm (robot frame)")
            },
            controller: self.request.controller.key().into(),
            controller_settings: settings,
            tube_set: self.tube_set.to_toml(),
            software_version: format!("ctr-record {}", env!("CARGO_PKG_VERSION")),
            start_time_nanos: start_nanos,
            clock: clock.name().into(),
            scenario: self.scenario_text.clone(),
            stylus_scale_xy: self.scenario.stylus.scale_xy,
            stylus_scale_z: self.scenario.stylus.scale_z,
        })
    }

    /// Record the session into `out` of the request. `progress` gets the pipeline's counters and the
    /// session time reached (s) about twice a second.
    pub fn run(
        self,
        stop: &StopSignal,
        mut progress: impl FnMut(&Snapshot, f64),
    ) -> Result<RecordingReport> {
        let clock = if self.request.realtime {
            Clock::wall()
        } else {
            Clock::simulated()
        };
        let settings = PipelineSettings {
            write: self.request.write.clone(),
            ..PipelineSettings::default()
        };
        // The file first: an unwritable path fails before the bench starts.
        let mut recorder = Recorder::create(&self.request.out, settings, clock.clone())?;
        let start_nanos = self.request.start_nanos.unwrap_or_else(system_now_nanos);
        let metadata = self.metadata(start_nanos, &clock)?;
        recorder.write_metadata(ctr_formats::SESSION_METADATA, &metadata.to_entries())?;
        let mut calibration = BTreeMap::new();
        for cam in self.bench.cameras() {
            let c = cam.model.calibration(start_nanos);
            let p: Vec<String> = c.projection.iter().map(|v| format!("{v:.12e}")).collect();
            calibration.insert(format!("{}.projection", c.camera), p.join(","));
            calibration.insert(format!("{}.width", c.camera), c.width.to_string());
            calibration.insert(format!("{}.height", c.camera), c.height.to_string());
            calibration.insert(format!("{}.source", c.camera), c.source.clone());
        }
        recorder.write_metadata("calibration", &calibration)?;
        let sim_progress = Arc::new(SimProgress::default());
        let (bench_source, cameras) = bench_sources(
            self.bench,
            start_nanos,
            self.request.realtime,
            self.duration_nanos,
            Arc::clone(&sim_progress),
        );
        recorder.add_source(Box::new(bench_source))?;
        for cam in cameras {
            recorder.add_source(Box::new(cam))?;
        }
        recorder.run(stop, |snap| {
            let t = sim_progress.session_nanos.load(Ordering::Relaxed) as f64 * 1e-9;
            progress(snap, t)
        })
    }
}
