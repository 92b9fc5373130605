//! A real session from its `LAB.toml` ([`LabRequest`] → [`LabSession`] → the file): the config,
//! tube set and output are checked and every device is started before the file is created
//! (an unreachable device or a wrong field fails with no file left), then the session
//! metadata, `/tf_static` (the EM tracker's registration) and the devices run through the
//! recording pipeline until `--duration` or SIGINT. The recorder owns `/session/event`, where
//! devices report dropping out and returning.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use ctr_formats::calibration_file::parse_calibration;
use ctr_formats::msgs::{Header, Quaternion, TfMessage, Transform, TransformStamped, Vector3};
use ctr_formats::{SessionMetadata, WriteSettings, topics};
use ctr_robot::TubeSet;

use crate::camera::intrinsics::parse_camera_info;
use crate::camera::v4l2::{self, Format, FormatRequest, V4l2Config, V4l2Source};
use crate::camera::{CameraConfig, CameraSource, HttpUrl, MjpegStream};
use crate::clock::{Clock, system_now_nanos};
use crate::error::{RecordError, Result};
use crate::igtl::{IgtlConfig, IgtlSource};
use crate::lab::{CameraInput, CameraSourceConfig, LabConfig, SourceConfig};
use crate::live::{LiveBinding, LiveSettings};
use crate::marks::{ButtonMarks, KeyboardMarks, MarkLog};
use crate::ndi::{NdiConfig, NdiSource, SerialPort};
use crate::pipeline::{PipelineSettings, Recorder, RecordingReport, Snapshot};
use crate::ros2::dds::{DiscoveryRange, domain_from_env};
use crate::ros2::{DdsBus, Ros2Config, Ros2Source, Ros2Topic, Ros2Type};
use crate::session::{check_output, duration_nanos, read_text};
use crate::source::{ChannelSpec, Publisher, Source, StopSignal};

/// How long a camera may take to connect and between reads before a read returns.
const CAMERA_TIMEOUT: Duration = Duration::from_millis(500);

/// The largest camera frame accepted (a 4K JPEG at high quality is a few MB).
const MAX_FRAME_BYTES: usize = 32 << 20;

/// What a real session is asked to do (the options of `ctr-record session`).
#[derive(Debug, Clone, Default)]
pub struct LabRequest {
    /// The lab's `LAB.toml`.
    pub config: PathBuf,
    /// Output MCAP file.
    pub out: PathBuf,
    /// Stop after this many seconds (else at SIGINT).
    pub duration_s: Option<f64>,
    /// MCAP writing.
    pub write: WriteSettings,
    /// Replace an existing output file.
    pub force: bool,
    /// Take phase marks from the terminal's keys (standard input), as `[marks] keys` says.
    pub keyboard: bool,
    /// Serve the session live to Foxglove ([`crate::live`]).
    pub live: Option<LiveSettings>,
}

/// A checked session with its devices started, ready to record.
pub struct LabSession {
    request: LabRequest,
    config: LabConfig,
    config_text: String,
    tube_set: TubeSet,
    duration: Option<Duration>,
    sources: Vec<Box<dyn Source>>,
    marks: MarkLog,
    /// What negotiated devices set up, by source name.
    devices: BTreeMap<String, String>,
    /// The live view's listener, bound before any device starts.
    live: Option<LiveBinding>,
}

impl std::fmt::Debug for LabSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LabSession")
            .field("config", &self.config.path)
            .finish_non_exhaustive()
    }
}

/// `file` as given, or relative to the config file's folder.
fn relative_to(config: &Path, file: &Path) -> PathBuf {
    if file.is_absolute() {
        file.to_owned()
    } else {
        config.parent().unwrap_or(Path::new("")).join(file)
    }
}

/// `spec` (a built-in tube set, or a path relative to the config file's folder).
fn tube_set(spec: &str, config: &Path) -> Result<TubeSet> {
    let resolved = if matches!(spec, "1" | "2") || Path::new(spec).is_absolute() {
        spec.to_owned()
    } else {
        let dir = config.parent().unwrap_or(Path::new(""));
        dir.join(spec).display().to_string()
    };
    TubeSet::load(&resolved).map_err(|e| RecordError::BadConfig {
        file: config.to_owned(),
        field: "session.tube_set".into(),
        reason: e.to_string(),
    })
}

impl LabSession {
    /// Loads and checks everything and starts every device; no file is written yet.
    ///
    /// # Errors
    ///
    /// A config that does not parse or check ([`RecordError::BadConfig`], naming the field),
    /// a device that cannot be reached or started or a DDS domain that cannot be joined
    /// (`BadConfig` naming its `source[N]`), a bad `duration_s`, an existing `out` without
    /// `force`.
    pub fn new(request: LabRequest) -> Result<Self> {
        let config_text = read_text(&request.config)?;
        let config = LabConfig::parse(&config_text, &request.config)?;
        let tube_set = tube_set(&config.session.tube_set, &config.path)?;
        let duration = duration_nanos(request.duration_s)?.map(Duration::from_nanos);
        check_output(&request.out, request.force)?;
        request.write.validate()?;
        let live =
            match &request.live {
                Some(settings) => Some(LiveBinding::bind(settings.clone()).map_err(|source| {
                    RecordError::Live {
                        addr: settings.addr,
                        source,
                    }
                })?),
                None => None,
            };
        let mut sources: Vec<Box<dyn Source>> = Vec::new();
        for (i, s) in config.sources.iter().enumerate() {
            let SourceConfig::Ndi(n) = s else {
                continue;
            };
            let mut c = NdiConfig::new(&n.name, n.tools.clone());
            c.tracker.baud = n.baud;
            c.tracker.reply = n.reply;
            c.frame_hz = n.frame_hz;
            c.registration = config.registration;
            let port = n.port.clone();
            let source = NdiSource::connect(c, move || SerialPort::open(&port)).map_err(|e| {
                let why = format!("{} ({}): {}", n.name, n.port.display(), reason_of(e));
                bad_source(&config, i, "", why)
            })?;
            sources.push(Box::new(source));
        }
        let mut devices = BTreeMap::new();
        for (i, s) in config.sources.iter().enumerate() {
            let SourceConfig::Camera(c) = s else {
                continue;
            };
            let camera = camera_config(&config, i, c)?;
            let failed = |e: RecordError| {
                let why = format!("{} ({}): {}", c.name, c.input.address(), reason_of(e));
                bad_source(&config, i, "", why)
            };
            match &c.input {
                CameraInput::Http { url } => {
                    let url = HttpUrl::parse(url).map_err(|e| bad_source(&config, i, ".url", e))?;
                    let source = CameraSource::connect(camera, move || {
                        MjpegStream::connect(&url, CAMERA_TIMEOUT, MAX_FRAME_BYTES)
                    })
                    .map_err(failed)?;
                    sources.push(Box::new(source));
                }
                CameraInput::V4l2 { device, request } => {
                    let v4l2 = V4l2Config {
                        camera,
                        request: *request,
                        buffers: v4l2::DEFAULT_BUFFERS,
                    };
                    let path = device.clone();
                    let source = V4l2Source::connect(v4l2, move || v4l2::open_device(&path))
                        .map_err(failed)?;
                    if let (Some(name), Some(format)) = (source.describe(), source.format()) {
                        devices
                            .insert(c.name.clone(), describe_negotiated(&name, &format, request));
                    }
                    sources.push(Box::new(source));
                }
            }
        }
        for (i, s) in config.sources.iter().enumerate() {
            let SourceConfig::Igtl(g) = s else {
                continue;
            };
            let mut c = IgtlConfig::new(&g.name, &g.host, g.port);
            c.transforms = g.transforms.clone();
            c.images = g.images.clone();
            let source = IgtlSource::connect(c)
                .map_err(|e| bad_source(&config, i, "", format!("{}: {}", g.name, reason_of(e))))?;
            sources.push(Box::new(source));
        }
        let marks = MarkLog::default();
        let (control, taps) = match &config.control {
            Some(c) => {
                let (source, taps) = crate::lab_control::start_control(
                    &config.path,
                    &config.session.tube_set,
                    c,
                    &tube_set,
                )?;
                (Some(source), taps)
            }
            None => (None, Vec::new()),
        };
        for source in ros2_sources(&config, &marks, &taps)? {
            sources.push(source);
        }
        // After the ROS 2 sources, so that the stylus is subscribed to before the loop runs.
        sources.extend(control);
        if request.keyboard {
            sources.push(Box::new(KeyboardMarks::new(
                config.marks.keys.clone(),
                marks.clone(),
            )));
        }
        Ok(Self {
            request,
            config,
            config_text,
            tube_set,
            duration,
            sources,
            marks,
            devices,
            live,
        })
    }

    /// Where the live view listens, when it was asked for.
    pub fn live_addr(&self) -> Option<std::net::SocketAddr> {
        self.live.as_ref().map(LiveBinding::addr)
    }

    /// The live view's count of connected viewers, when it was asked for.
    pub fn live_viewers(&self) -> Option<std::sync::Arc<std::sync::atomic::AtomicUsize>> {
        self.live.as_ref().map(LiveBinding::connected)
    }

    /// What each device that negotiates its format set up (`cam_yz` → `/dev/video0 (HD USB
    /// Camera): MJPG 1920x1080 at 30.000 fps`), to show before recording; also in the file's
    /// `devices` metadata record.
    pub fn device_notes(&self) -> &BTreeMap<String, String> {
        &self.devices
    }

    /// The keys and what they mark, for the status line (`None` without keyboard marks).
    pub fn keys_legend(&self) -> Option<String> {
        self.request
            .keyboard
            .then(|| crate::marks::legend(&self.config.marks.keys))
    }

    /// The marks made so far (keys and stylus button), for the status line.
    pub fn mark_log(&self) -> MarkLog {
        self.marks.clone()
    }

    fn metadata(&self, start_nanos: u64) -> SessionMetadata {
        let s = &self.config.session;
        SessionMetadata {
            session_id: format!("{}-{}", s.target, start_nanos / 1_000_000),
            operator: s.operator.clone(),
            phantom: s.phantom.clone(),
            target: s.target.clone(),
            controller: self
                .config
                .control
                .as_ref()
                .map_or("none", |c| c.controller.key())
                .into(),
            controller_settings: self
                .config
                .control
                .as_ref()
                .and_then(|_| {
                    let n = self.tube_set.tubes.len();
                    let paper =
                        ctr_robot::ControllerSettings::paper(&self.config.session.tube_set, n);
                    toml::to_string(&paper).ok()
                })
                .unwrap_or_default(),
            tube_set: self.tube_set.to_toml(),
            software_version: format!("ctr-record {}", env!("CARGO_PKG_VERSION")),
            start_time_nanos: start_nanos,
            scenario: String::new(),
            stylus_scale_xy: self
                .config
                .control
                .as_ref()
                .map_or(s.stylus_scale_xy, |c| c.scale_xy),
            stylus_scale_z: self
                .config
                .control
                .as_ref()
                .map_or(s.stylus_scale_z, |c| c.scale_z),
            ..SessionMetadata::default()
        }
    }

    /// Records into `out` of the request until the duration is up or `stop` is raised;
    /// `progress` gets the pipeline's counters and the seconds recorded about twice a second.
    pub fn run(
        self,
        stop: &StopSignal,
        mut progress: impl FnMut(&Snapshot, f64),
    ) -> Result<RecordingReport> {
        let clock = Clock::wall();
        let settings = PipelineSettings {
            write: self.request.write.clone(),
            ..PipelineSettings::default()
        };
        let mut recorder = Recorder::create(&self.request.out, settings, clock)?;
        let start_nanos = system_now_nanos();
        recorder.write_metadata(
            ctr_formats::SESSION_METADATA,
            &self.metadata(start_nanos).to_entries(),
        )?;
        if !self.devices.is_empty() {
            recorder.write_metadata("devices", &self.devices)?;
        }
        recorder.attach(
            "LAB.toml",
            "application/toml",
            start_nanos,
            self.config_text.as_bytes(),
        )?;
        recorder.add_session_events()?;
        let frames: Vec<String> = self
            .config
            .sources
            .iter()
            .filter_map(|s| match s {
                SourceConfig::Ndi(n) => Some(n.name.clone()),
                SourceConfig::Ros2(_) | SourceConfig::Camera(_) | SourceConfig::Igtl(_) => None,
            })
            .collect();
        if !frames.is_empty() {
            recorder.add_source(Box::new(StaticTf {
                frames,
                registration: self.config.registration,
                stamp_nanos: start_nanos,
            }))?;
        }
        for s in self.sources {
            recorder.add_source(s)?;
        }
        if let Some(live) = self.live {
            recorder.serve_live(live);
        }
        if let Some(d) = self.duration {
            let s = stop.clone();
            std::thread::spawn(move || {
                let end = std::time::Instant::now() + d;
                while !s.is_stopped() && std::time::Instant::now() < end {
                    std::thread::sleep(Duration::from_millis(20));
                }
                s.stop();
            });
        }
        let started = std::time::Instant::now();
        recorder.run(stop, |snap| progress(snap, started.elapsed().as_secs_f64()))
    }
}

/// The `ros2` sources of `config` by DDS domain (`domain_id`, else `ROS_DOMAIN_ID`, else 0):
/// each domain's topics and the index of its first source (for errors).
///
/// # Errors
///
/// A bad `domain_id` or `ROS_DOMAIN_ID`, a type that is not known (`BadConfig`, naming the
/// source).
pub(crate) fn ros2_domains(config: &LabConfig) -> Result<BTreeMap<u16, (usize, Vec<Ros2Topic>)>> {
    let mut domains: BTreeMap<u16, (usize, Vec<Ros2Topic>)> = BTreeMap::new();
    for (i, s) in config.sources.iter().enumerate() {
        let SourceConfig::Ros2(r) = s else {
            continue;
        };
        let domain = match r.domain_id {
            Some(d) => {
                u16::try_from(d).map_err(|_| bad_source(config, i, ".domain_id", format!("{d}")))?
            }
            None => domain_from_env().map_err(|e| bad_source(config, i, ".domain_id", e))?,
        };
        let ty = Ros2Type::from_name(&r.type_name).ok_or_else(|| {
            bad_source(
                config,
                i,
                ".type",
                format!("{:?} is not known", r.type_name),
            )
        })?;
        domains
            .entry(domain)
            .or_insert((i, Vec::new()))
            .1
            .push(Ros2Topic {
                topic: r.topic.clone(),
                ty,
            });
    }
    Ok(domains)
}

/// An error about `source[i + 1]` (and `field` in it) of `config`.
/// Why a device did not start, without the source's name (the config error names it).
fn reason_of(e: RecordError) -> String {
    match e {
        RecordError::Source { reason, .. } => reason,
        other => other.to_string(),
    }
}

fn bad_source(config: &LabConfig, i: usize, field: &str, reason: String) -> RecordError {
    RecordError::BadConfig {
        file: config.path.clone(),
        field: format!("source[{}]{field}", i + 1),
        reason,
    }
}

/// One source per DDS domain for the `ros2` sources of `config`, each joined to its domain;
/// the one with the marking button notes its marks in `marks`.
fn ros2_sources(
    config: &LabConfig,
    marks: &MarkLog,
    taps: &[(String, crate::ros2::source::Tap)],
) -> Result<Vec<Box<dyn Source>>> {
    let domains = ros2_domains(config)?;
    let range = DiscoveryRange::from_env();
    let several = domains.len() > 1;
    let mut out: Vec<Box<dyn Source>> = Vec::new();
    for (domain, (first, topics)) in domains {
        let name = if several {
            format!("ros2-domain{domain}")
        } else {
            "ros2".to_owned()
        };
        let bus = DdsBus::join(domain, range)
            .map_err(|e| bad_source(config, first, "", format!("ros2 (domain {domain}): {e}")))?;
        let mut ros2 = Ros2Config::new(&name, topics);
        if let Some((topic, button, sequence)) = &config.marks.button {
            if ros2.topics.iter().any(|t| t.topic == *topic) {
                ros2.button_marks = Some(ButtonMarks {
                    topic: topic.clone(),
                    button: *button,
                    sequence: sequence.clone(),
                    log: marks.clone(),
                });
            }
        }
        ros2.taps = taps
            .iter()
            .filter(|(topic, _)| ros2.topics.iter().any(|t| t.topic == *topic))
            .cloned()
            .collect();
        let source =
            Ros2Source::new(ros2, bus).map_err(|e| bad_source(config, first, "", e.to_string()))?;
        out.push(Box::new(source));
    }
    Ok(out)
}

/// `/tf_static` once: robot → each tracker's frame, from the registration.
struct StaticTf {
    frames: Vec<String>,
    registration: crate::ndi::Registration,
    stamp_nanos: u64,
}

impl Source for StaticTf {
    fn name(&self) -> &str {
        "tf_static"
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        vec![ChannelSpec::of::<TfMessage>(topics::TF_STATIC)]
    }

    fn run(&mut self, out: &mut Publisher, _stop: &StopSignal) -> Result<()> {
        let [tx, ty, tz] = self.registration.translation_m;
        let [qx, qy, qz, qw] = self.registration.rotation_xyzw;
        let transforms = self
            .frames
            .iter()
            .map(|child| TransformStamped {
                header: Header::new(self.stamp_nanos, "robot"),
                child_frame_id: child.clone(),
                transform: Transform {
                    translation: Vector3 {
                        x: tx,
                        y: ty,
                        z: tz,
                    },
                    rotation: Quaternion {
                        x: qx,
                        y: qy,
                        z: qz,
                        w: qw,
                    },
                },
            })
            .collect();
        out.publish(0, self.stamp_nanos, &TfMessage { transforms })?;
        Ok(())
    }
}

/// A camera source's common settings from its config: the intrinsics and calibration files
/// read and checked (errors name the key and the file).
fn camera_config(config: &LabConfig, i: usize, c: &CameraSourceConfig) -> Result<CameraConfig> {
    let mut camera = CameraConfig::new(&c.name);
    let read = |key: &str, file: &Path| {
        let path = relative_to(&config.path, file);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| bad_source(config, i, key, format!("{}: {e}", path.display())))?;
        Ok::<_, RecordError>((path, text))
    };
    if let Some(file) = &c.intrinsics {
        let (path, text) = read(".intrinsics", file)?;
        let info = parse_camera_info(&text).map_err(|e| {
            bad_source(config, i, ".intrinsics", format!("{}: {e}", path.display()))
        })?;
        camera.camera_info = Some(info);
    }
    if let Some(file) = &c.calibration {
        let (path, text) = read(".calibration", file)?;
        let calibration = parse_calibration(&text, &c.name).map_err(|e| {
            bad_source(
                config,
                i,
                ".calibration",
                format!("{}: {e}", path.display()),
            )
        })?;
        if let Some(info) = &camera.camera_info
            && (info.width, info.height) != (calibration.width, calibration.height)
        {
            return Err(bad_source(
                config,
                i,
                ".calibration",
                format!(
                    "{}: for {}x{} images, the intrinsics for {}x{}",
                    path.display(),
                    calibration.width,
                    calibration.height,
                    info.width,
                    info.height
                ),
            ));
        }
        camera.calibration = Some(calibration);
    }
    Ok(camera)
}

/// `name: MJPG 1280x720 at 30.000 fps`, and what was asked for where the driver chose otherwise.
fn describe_negotiated(name: &str, format: &Format, request: &FormatRequest) -> String {
    let mut asked = Vec::new();
    if let Some((w, h)) = request.size
        && (w, h) != (format.width, format.height)
    {
        asked.push(format!("{w}x{h}"));
    }
    if let Some(fps) = request.fps
        && format
            .fps()
            .is_none_or(|f| (f - f64::from(fps)).abs() > 0.01)
    {
        asked.push(format!("{fps} fps"));
    }
    if asked.is_empty() {
        format!("{name}: {format}")
    } else {
        format!(
            "{name}: {format} (asked for {}; the camera chose)",
            asked.join(" at ")
        )
    }
}
