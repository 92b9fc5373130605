//! `LAB.toml`: a lab's session config, kept in version control next to its data. It names the
//! session (`[session]`), the devices (`[[source]]`, by `kind`) and the EM tracker's
//! registration into the robot frame (`[registration]`). Every error names the file and the
//! field (`source[2].port`, 1-based as in scenarios and tube sets); a key that is not known is
//! an error too, so a typo does not pass silently. `record/examples/LAB.toml` is the commented
//! example.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use toml::{Table, Value};

use ctr_formats::events::EventKind;

use crate::error::{RecordError, Result};
use crate::marks::{Button, DEFAULT_KEYS, DEFAULT_SEQUENCE};
use crate::ndi::source::Registration;
use crate::ndi::{Baud, ReplyChoice};

/// The message types a `ros2` source may record.
pub const ROS2_TYPES: [&str; 5] = [
    "omni_msgs/msg/OmniState",
    "omni_msgs/msg/OmniButtonEvent",
    "sensor_msgs/msg/JointState",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PointStamped",
];

/// `[session]`: who, on what, towards which target, with which tubes.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionInfo {
    /// The operator.
    pub operator: String,
    /// The phantom.
    pub phantom: String,
    /// The target's name.
    pub target: String,
    /// `1`, `2` or a tube-set TOML path (relative to the config file).
    pub tube_set: String,
    /// Stylus-to-tip scale in x-y the teleoperation used (the replayer's default).
    pub stylus_scale_xy: f64,
    /// The same in z.
    pub stylus_scale_z: f64,
}

/// `[marks]`: how the operator marks the phases while recording.
#[derive(Debug, Clone, PartialEq)]
pub struct MarksConfig {
    /// Keys of the recording terminal and the events they write (default
    /// [`crate::marks::DEFAULT_KEYS`]).
    pub keys: Vec<(char, EventKind)>,
    /// A stylus button: its `OmniButtonEvent` topic, which button, and the events its presses
    /// write in turn.
    pub button: Option<(String, Button, Vec<EventKind>)>,
}

impl Default for MarksConfig {
    fn default() -> Self {
        Self {
            keys: DEFAULT_KEYS.to_vec(),
            button: None,
        }
    }
}

/// An NDI tracker (`kind = "ndi"`).
#[derive(Debug, Clone, PartialEq)]
pub struct NdiSourceConfig {
    /// The source's name: topics `/<name>/<tool>/...`.
    pub name: String,
    /// The serial port (prefer `/dev/serial/by-id/...`: it survives a replug).
    pub port: PathBuf,
    /// The rate switched to after `INIT`.
    pub baud: Baud,
    /// Names of the enabled port handles, in ascending handle order.
    pub tools: Vec<String>,
    /// `BX`, `TX` or from `VER`.
    pub reply: ReplyChoice,
    /// The tracker's frame rate (Hz).
    pub frame_hz: f64,
}

/// A ROS 2 topic (`kind = "ros2"`).
#[derive(Debug, Clone, PartialEq)]
pub struct Ros2SourceConfig {
    /// The topic, recorded under the same name.
    pub topic: String,
    /// Its full type name, one of [`ROS2_TYPES`].
    pub type_name: String,
    /// The DDS domain (`None`: `ROS_DOMAIN_ID`, else 0).
    pub domain_id: Option<u32>,
}

/// Where a camera's frames come from.
#[derive(Debug, Clone, PartialEq)]
pub enum CameraInput {
    /// MJPEG over HTTP (`url = "http://..."`).
    Http {
        /// The stream's URL.
        url: String,
    },
    /// A V4L2 device (`device = "/dev/video0"`, feature `v4l2`), with the format asked for
    /// (`width`, `height`, `fps`; the camera's current ones where absent).
    V4l2 {
        /// The device file.
        device: PathBuf,
        /// The request.
        request: crate::camera::v4l2::FormatRequest,
    },
}

impl CameraInput {
    /// The URL or the device file, for messages.
    pub fn address(&self) -> String {
        match self {
            Self::Http { url } => url.clone(),
            Self::V4l2 { device, .. } => device.display().to_string(),
        }
    }
}

/// A camera (`kind = "camera"`): MJPEG over HTTP or from a V4L2 device.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraSourceConfig {
    /// The camera's name: topics `/<name>/image/compressed`.
    pub name: String,
    /// Its stream.
    pub input: CameraInput,
    /// A ROS camera_info YAML file (relative to the config's folder), written to
    /// `/<name>/camera_info`.
    pub intrinsics: Option<PathBuf>,
    /// A calibration file (`ctr-analyze calibrate --save`; relative to the config's folder),
    /// written to `/<name>/calibration`.
    pub calibration: Option<PathBuf>,
}

/// An OpenIGTLink server (`kind = "igtl"`): PLUS Server, 3D Slicer.
#[derive(Debug, Clone, PartialEq)]
pub struct IgtlSourceConfig {
    /// The source's name (the poses' frame).
    pub name: String,
    /// The server's host.
    pub host: String,
    /// Its port (default 18944).
    pub port: u16,
    /// Device name → topic, for TRANSFORM and POSITION.
    pub transforms: std::collections::BTreeMap<String, String>,
    /// Device name → camera name, for IMAGE.
    pub images: std::collections::BTreeMap<String, String>,
}

/// One `[[source]]`.
#[derive(Debug, Clone, PartialEq)]
pub enum SourceConfig {
    /// An OpenIGTLink server.
    Igtl(IgtlSourceConfig),
    /// A camera streaming MJPEG over HTTP.
    Camera(CameraSourceConfig),
    /// An NDI tracker over its serial port.
    Ndi(NdiSourceConfig),
    /// A ROS 2 topic over DDS.
    Ros2(Ros2SourceConfig),
}

/// A parsed and checked `LAB.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct LabConfig {
    /// The file it came from.
    pub path: PathBuf,
    /// `[session]`.
    pub session: SessionInfo,
    /// `[[source]]`, in file order.
    pub sources: Vec<SourceConfig>,
    /// `[registration]`: `robot_from_em` (identity if absent).
    pub registration: Registration,
    /// `[marks]`: phase marks from keys and a stylus button.
    pub marks: MarksConfig,
    /// `[control]`: the controller in the loop, if the session runs one.
    pub control: Option<crate::lab_control::ControlConfig>,
}

/// Reads one table's fields, naming each by its path; unknown keys are errors.
pub(crate) struct Fields<'a> {
    file: &'a Path,
    prefix: String,
    table: &'a Table,
    known: BTreeSet<&'static str>,
}

impl<'a> Fields<'a> {
    pub(crate) fn new(file: &'a Path, prefix: impl Into<String>, table: &'a Table) -> Self {
        Self {
            file,
            prefix: prefix.into(),
            table,
            known: BTreeSet::new(),
        }
    }

    pub(crate) fn path(&self, key: &str) -> String {
        if self.prefix.is_empty() {
            key.to_owned()
        } else {
            format!("{}.{key}", self.prefix)
        }
    }

    pub(crate) fn bad(&self, key: &str, reason: impl Into<String>) -> RecordError {
        bad(self.file, &self.path(key), reason)
    }

    pub(crate) fn get(&mut self, key: &'static str) -> Option<&'a Value> {
        self.known.insert(key);
        self.table.get(key)
    }

    pub(crate) fn string(&mut self, key: &'static str) -> Result<Option<String>> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::String(s)) if !s.trim().is_empty() => Ok(Some(s.clone())),
            Some(Value::String(_)) => Err(self.bad(key, "is empty")),
            Some(v) => Err(self.bad(key, format!("must be a string, not {}", v.type_str()))),
        }
    }

    pub(crate) fn required(&mut self, key: &'static str) -> Result<String> {
        self.string(key)?.ok_or_else(|| self.bad(key, "is missing"))
    }

    pub(crate) fn number(&mut self, key: &'static str) -> Result<Option<f64>> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::Float(f)) => Ok(Some(*f)),
            Some(Value::Integer(i)) => Ok(Some(*i as f64)),
            Some(v) => Err(self.bad(key, format!("must be a number, not {}", v.type_str()))),
        }
    }

    pub(crate) fn numbers<const N: usize>(
        &mut self,
        key: &'static str,
    ) -> Result<Option<[f64; N]>> {
        let Some(v) = self.get(key) else {
            return Ok(None);
        };
        let wrong = || self.bad(key, format!("must be an array of {N} numbers"));
        let Value::Array(a) = v else {
            return Err(wrong());
        };
        if a.len() != N {
            return Err(wrong());
        }
        let mut out = [0.0; N];
        for (o, v) in out.iter_mut().zip(a) {
            *o = match v {
                Value::Float(f) if f.is_finite() => *f,
                Value::Integer(i) => *i as f64,
                _ => return Err(wrong()),
            };
        }
        Ok(Some(out))
    }

    /// Every key of the table must have been asked for.
    pub(crate) fn finish(self) -> Result<()> {
        match self.table.keys().find(|k| !self.known.contains(k.as_str())) {
            None => Ok(()),
            Some(k) => {
                let known: Vec<&str> = self.known.iter().copied().collect();
                Err(self.bad(k, format!("unknown key (known: {})", known.join(", "))))
            }
        }
    }
}

fn bad(file: &Path, field: &str, reason: impl Into<String>) -> RecordError {
    RecordError::BadConfig {
        file: file.to_owned(),
        field: field.to_owned(),
        reason: reason.into(),
    }
}

/// A name usable in a topic: letters, digits, `_`, not starting with a digit.
fn topic_name(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with(|c: char| c.is_ascii_digit())
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl LabConfig {
    /// Reads and checks `path`.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| RecordError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks `text` (from `path`, for errors and relative paths).
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let root: Table = toml::from_str(text).map_err(|e| {
            let reason = e.message().to_owned();
            let at = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            bad(
                path,
                &at.map_or("file".into(), |l| format!("line {l}")),
                reason,
            )
        })?;
        let mut top = Fields::new(path, "", &root);
        let session = match top.get("session") {
            Some(Value::Table(t)) => session_info(path, t)?,
            Some(_) => return Err(top.bad("session", "must be a table")),
            None => return Err(top.bad("session", "is missing")),
        };
        let sources = match top.get("source") {
            Some(Value::Array(a)) => a
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::Table(t) => source(path, i + 1, t),
                    _ => Err(bad(path, &format!("source[{}]", i + 1), "must be a table")),
                })
                .collect::<Result<Vec<_>>>()?,
            Some(_) => return Err(top.bad("source", "must be [[source]] tables")),
            None => return Err(top.bad("source", "is missing: no device to record")),
        };
        let registration = match top.get("registration") {
            Some(Value::Table(t)) => registration(path, t)?,
            Some(_) => return Err(top.bad("registration", "must be a table")),
            None => Registration::default(),
        };
        let marks = match top.get("marks") {
            Some(Value::Table(t)) => marks(path, t, &sources)?,
            Some(_) => return Err(top.bad("marks", "must be a table")),
            None => MarksConfig::default(),
        };
        let control = match top.get("control") {
            Some(Value::Table(t)) => Some(crate::lab_control::control(path, t, &sources)?),
            Some(_) => return Err(top.bad("control", "must be a table")),
            None => None,
        };
        top.finish()?;
        check_unique(path, &sources)?;
        Ok(Self {
            path: path.to_owned(),
            session,
            sources,
            registration,
            marks,
            control,
        })
    }
}

fn session_info(path: &Path, t: &Table) -> Result<SessionInfo> {
    let mut f = Fields::new(path, "session", t);
    let info = SessionInfo {
        operator: f.required("operator")?,
        phantom: f.required("phantom")?,
        target: f.required("target")?,
        tube_set: f.string("tube_set")?.unwrap_or_else(|| "1".into()),
        stylus_scale_xy: scale(&mut f, "stylus_scale_xy")?,
        stylus_scale_z: scale(&mut f, "stylus_scale_z")?,
    };
    f.finish()?;
    Ok(info)
}

fn scale(f: &mut Fields<'_>, key: &'static str) -> Result<f64> {
    match f.number(key)? {
        None => Ok(1.0),
        Some(v) if v.is_finite() && v > 0.0 => Ok(v),
        Some(v) => Err(f.bad(key, format!("{v}: must be positive"))),
    }
}

/// A session event a mark may write (not the devices' own).
fn mark_event(f: &Fields<'_>, key: &str, name: &str) -> Result<EventKind> {
    EventKind::from_name(name)
        .filter(|k| !matches!(k, EventKind::DeviceLost | EventKind::DeviceBack))
        .ok_or_else(|| {
            let known: Vec<&str> = EventKind::ALL
                .iter()
                .filter(|k| !matches!(k, EventKind::DeviceLost | EventKind::DeviceBack))
                .map(|k| k.name())
                .collect();
            f.bad(
                key,
                format!(
                    "{name:?} is not a session event; known: {}",
                    known.join(", ")
                ),
            )
        })
}

fn marks(path: &Path, t: &Table, sources: &[SourceConfig]) -> Result<MarksConfig> {
    let mut f = Fields::new(path, "marks", t);
    let mut out = MarksConfig::default();
    match f.get("keys") {
        None => {}
        Some(Value::Table(keys)) => {
            out.keys.clear();
            for (k, v) in keys {
                let field = format!("keys.{k}");
                let mut chars = k.chars();
                let c = match (chars.next(), chars.next()) {
                    (Some(c), None) if c.is_ascii_lowercase() || c.is_ascii_digit() => c,
                    _ => return Err(f.bad(&field, "a key is one lowercase letter or digit")),
                };
                let Value::String(name) = v else {
                    return Err(f.bad(&field, "must be an event name"));
                };
                out.keys.push((c, mark_event(&f, &field, name)?));
            }
        }
        Some(_) => return Err(f.bad("keys", "must be a table of key = \"event\"")),
    }
    let topic = f.string("button_topic")?;
    let button = match f.string("button")?.as_deref() {
        None | Some("grey") => Button::Grey,
        Some("white") => Button::White,
        Some(other) => return Err(f.bad("button", format!("{other:?}: grey or white"))),
    };
    let sequence = match f.get("sequence") {
        None => DEFAULT_SEQUENCE.to_vec(),
        Some(Value::Array(a)) if !a.is_empty() => a
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let field = format!("sequence[{}]", i + 1);
                match v {
                    Value::String(name) => mark_event(&f, &field, name),
                    _ => Err(f.bad(&field, "must be an event name")),
                }
            })
            .collect::<Result<Vec<_>>>()?,
        Some(_) => return Err(f.bad("sequence", "must be a non-empty array of event names")),
    };
    match topic {
        Some(topic) => {
            let listed = sources.iter().any(|s| {
                matches!(s, SourceConfig::Ros2(r) if r.topic == topic
                    && r.type_name == "omni_msgs/msg/OmniButtonEvent")
            });
            if !listed {
                return Err(f.bad(
                    "button_topic",
                    format!(
                        "{topic}: not a ros2 source of type omni_msgs/msg/OmniButtonEvent in \
                         this file"
                    ),
                ));
            }
            out.button = Some((topic, button, sequence));
        }
        None if t.contains_key("button") || t.contains_key("sequence") => {
            return Err(f.bad("button_topic", "is missing: which topic has the button"));
        }
        None => {}
    }
    f.finish()?;
    Ok(out)
}

fn source(path: &Path, index: usize, t: &Table) -> Result<SourceConfig> {
    let mut f = Fields::new(path, format!("source[{index}]"), t);
    let kind = f.required("kind")?;
    let out = match kind.as_str() {
        "ndi" => {
            let name = f.required("name")?;
            if !topic_name(&name) {
                return Err(f.bad("name", format!("{name:?}: letters, digits and _ only")));
            }
            let port = PathBuf::from(f.required("port")?);
            let baud = match f.number("baud")? {
                None => Baud::B115200,
                Some(b) => Baud::from_bits_per_second(b as u32)
                    .filter(|_| b.fract() == 0.0 && b > 0.0)
                    .ok_or_else(|| {
                        f.bad(
                            "baud",
                            format!("{b}: the tracker's rates are {:?}", Baud::known()),
                        )
                    })?,
            };
            let tools = match f.get("tools") {
                Some(Value::Array(a)) if !a.is_empty() => a
                    .iter()
                    .map(|v| match v.as_str() {
                        Some(s) if topic_name(s) => Ok(s.to_owned()),
                        _ => Err(f.bad("tools", "must be names: letters, digits and _ only")),
                    })
                    .collect::<Result<Vec<_>>>()?,
                Some(_) => return Err(f.bad("tools", "must be a non-empty array of names")),
                None => return Err(f.bad("tools", "is missing")),
            };
            if tools.iter().collect::<BTreeSet<_>>().len() != tools.len() {
                return Err(f.bad("tools", "names a tool twice"));
            }
            let reply = match f.string("reply")?.as_deref() {
                None | Some("auto") => ReplyChoice::Auto,
                Some("bx") => ReplyChoice::Binary,
                Some("tx") => ReplyChoice::Text,
                Some(other) => {
                    return Err(f.bad("reply", format!("{other:?}: one of bx, tx, auto")));
                }
            };
            let frame_hz = f.number("frame_hz")?.unwrap_or(40.0);
            if !(frame_hz.is_finite() && frame_hz > 0.0 && frame_hz <= 1000.0) {
                return Err(f.bad("frame_hz", format!("{frame_hz}: must be in (0, 1000]")));
            }
            SourceConfig::Ndi(NdiSourceConfig {
                name,
                port,
                baud,
                tools,
                reply,
                frame_hz,
            })
        }
        "ros2" => {
            let topic = f.required("topic")?;
            if !topic.starts_with('/') || topic.len() < 2 {
                return Err(f.bad("topic", format!("{topic:?}: must start with /")));
            }
            let type_name = f.required("type")?;
            if !ROS2_TYPES.contains(&type_name.as_str()) {
                return Err(f.bad(
                    "type",
                    format!(
                        "{type_name:?} is not known; known: {}",
                        ROS2_TYPES.join(", ")
                    ),
                ));
            }
            let domain_id = match f.number("domain_id")? {
                None => None,
                Some(d) if d.fract() == 0.0 && (0.0..=232.0).contains(&d) => Some(d as u32),
                Some(d) => return Err(f.bad("domain_id", format!("{d}: must be 0 to 232"))),
            };
            SourceConfig::Ros2(Ros2SourceConfig {
                topic,
                type_name,
                domain_id,
            })
        }
        "camera" => {
            let name = f.required("name")?;
            if !topic_name(&name) {
                return Err(f.bad("name", format!("{name:?}: letters, digits and _ only")));
            }
            let url = f.string("url")?;
            let device = f.string("device")?;
            let mut size = [None; 2];
            for (k, key) in ["width", "height"].into_iter().enumerate() {
                size[k] = match f.number(key)? {
                    None => None,
                    Some(v) if v.fract() == 0.0 && (1.0..=16384.0).contains(&v) => Some(v as u32),
                    Some(v) => return Err(f.bad(key, format!("{v}: must be 1 to 16384 px"))),
                };
            }
            let fps = match f.number("fps")? {
                None => None,
                Some(v) if v.fract() == 0.0 && (1.0..=1000.0).contains(&v) => Some(v as u32),
                Some(v) => return Err(f.bad("fps", format!("{v}: must be a whole 1 to 1000"))),
            };
            let input = match (url, device) {
                (Some(_), Some(_)) => {
                    return Err(f.bad("device", "give url or device, not both"));
                }
                (None, None) => {
                    return Err(f.bad(
                        "url",
                        "is missing (url = \"http://...\" for MJPEG over HTTP, or device = \
                         \"/dev/videoN\" for V4L2)",
                    ));
                }
                (Some(url), None) => {
                    for key in ["width", "height", "fps"] {
                        if f.table.contains_key(key) {
                            return Err(f.bad(
                                key,
                                "is a V4L2 format request (device = ...); an HTTP stream \
                                 is set up in its server",
                            ));
                        }
                    }
                    crate::camera::HttpUrl::parse(&url).map_err(|e| f.bad("url", e))?;
                    CameraInput::Http { url }
                }
                (None, Some(device)) => {
                    let size = match size {
                        [Some(w), Some(h)] => Some((w, h)),
                        [None, None] => None,
                        _ => return Err(f.bad("width", "give width and height together")),
                    };
                    CameraInput::V4l2 {
                        device: PathBuf::from(device),
                        request: crate::camera::v4l2::FormatRequest { size, fps },
                    }
                }
            };
            let intrinsics = f.string("intrinsics")?.map(PathBuf::from);
            let calibration = f.string("calibration")?.map(PathBuf::from);
            SourceConfig::Camera(CameraSourceConfig {
                name,
                input,
                intrinsics,
                calibration,
            })
        }
        "igtl" => {
            let name = f.required("name")?;
            if !topic_name(&name) {
                return Err(f.bad("name", format!("{name:?}: letters, digits and _ only")));
            }
            let host = f.required("host")?;
            let port = match f.number("port")? {
                None => 18944,
                Some(p) if p.fract() == 0.0 && (1.0..=65535.0).contains(&p) => p as u16,
                Some(p) => return Err(f.bad("port", format!("{p}: must be 1 to 65535"))),
            };
            let map = |f: &mut Fields<'_>, key: &'static str, topic: bool| {
                let mut out = std::collections::BTreeMap::new();
                match f.get(key) {
                    None => {}
                    Some(Value::Table(t)) => {
                        for (device, v) in t {
                            let field = format!("{key}.{device}");
                            let Value::String(to) = v else {
                                return Err(f.bad(&field, "must be a string"));
                            };
                            let ok = if topic {
                                to.starts_with('/') && to.len() > 1
                            } else {
                                topic_name(to)
                            };
                            if !ok {
                                let what = if topic {
                                    "a topic (/...)"
                                } else {
                                    "a camera name"
                                };
                                return Err(f.bad(&field, format!("{to:?} is not {what}")));
                            }
                            out.insert(device.clone(), to.clone());
                        }
                    }
                    Some(_) => return Err(f.bad(key, "must be a table of device = name")),
                }
                Ok(out)
            };
            let transforms = map(&mut f, "transforms", true)?;
            let images = map(&mut f, "images", false)?;
            if transforms.is_empty() && images.is_empty() {
                return Err(f.bad("transforms", "no transforms or images to record"));
            }
            SourceConfig::Igtl(IgtlSourceConfig {
                name,
                host,
                port,
                transforms,
                images,
            })
        }
        other => {
            return Err(f.bad(
                "kind",
                format!("{other:?} is not known; known: ndi, ros2, camera, igtl"),
            ));
        }
    };
    f.finish()?;
    Ok(out)
}

fn registration(path: &Path, t: &Table) -> Result<Registration> {
    let mut f = Fields::new(path, "registration", t);
    let translation_m = f.numbers::<3>("translation_m")?.unwrap_or([0.0; 3]);
    let rotation_xyzw = f
        .numbers::<4>("rotation_xyzw")?
        .unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let n = rotation_xyzw.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (n - 1.0).abs() > 1e-3 {
        return Err(f.bad(
            "rotation_xyzw",
            format!("is not a unit quaternion (norm {n:.6})"),
        ));
    }
    f.finish()?;
    Ok(Registration {
        translation_m,
        rotation_xyzw: rotation_xyzw.map(|v| v / n),
    })
}

/// No two sources may publish the same topics.
fn check_unique(path: &Path, sources: &[SourceConfig]) -> Result<()> {
    let mut seen = BTreeSet::new();
    for (i, s) in sources.iter().enumerate() {
        let (key, field) = match s {
            SourceConfig::Ndi(n) => (format!("ndi {}", n.name), "name"),
            SourceConfig::Ros2(r) => (format!("topic {}", r.topic), "topic"),
            SourceConfig::Camera(c) => (format!("camera {}", c.name), "name"),
            SourceConfig::Igtl(g) => (format!("igtl {}", g.name), "name"),
        };
        if !seen.insert(key.clone()) {
            return Err(bad(
                path,
                &format!("source[{}].{field}", i + 1),
                format!("{key} is configured twice"),
            ));
        }
    }
    Ok(())
}
