//! `ctr-record probe`: what a user runs before a session. It lists the serial ports, then talks
//! to each configured device once and gives a verdict: an NDI tracker is started (firmware,
//! port handles with their tools, one frame) and stopped again; a ROS 2 domain is joined and
//! watched for a moment (the topics and types its publishers offer, and whether the configured
//! ones are among them). The session may start when every verdict is an answer.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::lab::{LabConfig, NdiSourceConfig};
use crate::lab_session::ros2_domains;
use crate::ndi::{HandleState, ReplyMode, SerialPort, Tracker, TrackerSettings, Transport};
use crate::ros2::dds::DiscoveryRange;
use crate::ros2::types::{ros_topic_name, ros_type_name};
use crate::ros2::{Bus, DdsBus, Ros2Topic};

/// A serial port found on the machine.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SerialPortEntry {
    /// Its path (`/dev/serial/by-id/...` where the kernel gave it one).
    pub path: PathBuf,
    /// The device it points to (`/dev/ttyUSB0`), for a by-id link.
    pub device: Option<PathBuf>,
}

/// The serial ports a tracker may be on: `/dev/serial/by-id/*` (stable across replugs), then
/// the USB serial devices (`/dev/ttyUSB*`, `/dev/ttyACM*`) that no by-id link names.
pub fn serial_ports() -> Vec<SerialPortEntry> {
    serial_ports_under(Path::new("/dev"))
}

fn serial_ports_under(dev: &Path) -> Vec<SerialPortEntry> {
    let mut out: Vec<SerialPortEntry> = Vec::new();
    if let Ok(dir) = std::fs::read_dir(dev.join("serial/by-id")) {
        let mut links: Vec<PathBuf> = dir.flatten().map(|e| e.path()).collect();
        links.sort();
        for path in links {
            let device = std::fs::canonicalize(&path).ok();
            out.push(SerialPortEntry { path, device });
        }
    }
    if let Ok(dir) = std::fs::read_dir(dev) {
        let mut ttys: Vec<PathBuf> = dir
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("ttyUSB") || n.starts_with("ttyACM"))
            })
            .collect();
        ttys.sort();
        for path in ttys {
            if !out
                .iter()
                .any(|e| e.device.as_deref() == Some(path.as_path()))
            {
                out.push(SerialPortEntry { path, device: None });
            }
        }
    }
    out
}

/// What one configured source said.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Verdict {
    /// Which source (`source[1] ndi aurora (/dev/ttyUSB0)`).
    pub source: String,
    /// Whether it answered as configured (a session would start with it).
    pub ok: bool,
    /// What it said, one line each.
    pub lines: Vec<String>,
}

/// Everything `probe` found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProbeReport {
    /// The serial ports on the machine.
    pub serial_ports: Vec<SerialPortEntry>,
    /// One verdict per NDI source and per ROS 2 domain.
    pub verdicts: Vec<Verdict>,
}

impl ProbeReport {
    /// Whether every configured source answered.
    pub fn all_ok(&self) -> bool {
        self.verdicts.iter().all(|v| v.ok)
    }
}

/// Probes every source of `config` (ROS 2 domains watched for up to `wait`); without a config,
/// lists the serial ports and the ROS 2 topics on the default domain.
pub fn probe(config: Option<&LabConfig>, wait: Duration) -> ProbeReport {
    let mut verdicts = Vec::new();
    let range = DiscoveryRange::from_env();
    match config {
        Some(config) => {
            for (i, s) in config.sources.iter().enumerate() {
                let mut v = match s {
                    crate::lab::SourceConfig::Ndi(n) => probe_ndi(n),
                    crate::lab::SourceConfig::Camera(c) => match &c.input {
                        crate::lab::CameraInput::Http { url } => probe_camera(&c.name, url, wait),
                        crate::lab::CameraInput::V4l2 { device, request } => {
                            probe_v4l2(&c.name, device, request, wait)
                        }
                    },
                    crate::lab::SourceConfig::Igtl(g) => {
                        let c = crate::igtl::IgtlConfig::new(&g.name, &g.host, g.port);
                        let (ok, line) = match crate::igtl::IgtlSource::connect(c) {
                            Ok(_) => (
                                true,
                                "connected (messages are not read by the probe)".into(),
                            ),
                            Err(e) => (false, e.to_string()),
                        };
                        Verdict {
                            source: format!("igtl {} ({}:{})", g.name, g.host, g.port),
                            ok,
                            lines: vec![line],
                        }
                    }
                    crate::lab::SourceConfig::Ros2(_) => continue,
                };
                v.source = format!("source[{}] {}", i + 1, v.source);
                verdicts.push(v);
            }
            match ros2_domains(config) {
                Ok(domains) => {
                    for (domain, (first, topics)) in domains {
                        let label = format!("source[{}] ros2 domain {domain}", first + 1);
                        verdicts.push(probe_domain(&label, domain, range, &topics, wait));
                    }
                }
                Err(e) => verdicts.push(Verdict {
                    source: "ros2".into(),
                    ok: false,
                    lines: vec![e.to_string()],
                }),
            }
        }
        None => {
            if let Ok(domain) = crate::ros2::dds::domain_from_env() {
                let label = format!("ros2 domain {domain}");
                verdicts.push(probe_domain(&label, domain, range, &[], wait));
            }
        }
    }
    ProbeReport {
        serial_ports: serial_ports(),
        verdicts,
    }
}

/// Opens the V4L2 camera `device`, negotiates `request` and waits up to `wait` (at least 2 s)
/// for one complete JPEG frame; the format the driver chose.
pub fn probe_v4l2(
    name: &str,
    device: &Path,
    request: &crate::camera::v4l2::FormatRequest,
    wait: Duration,
) -> Verdict {
    use crate::camera::v4l2::CaptureDevice;
    let source = format!("camera {name} ({})", device.display());
    let fail = |why: String| Verdict {
        source: source.clone(),
        ok: false,
        lines: vec![why],
    };
    let mut dev = match crate::camera::v4l2::open_device(device) {
        Ok(d) => d,
        Err(e) => return fail(e.to_string()),
    };
    let format = match dev.negotiate(request) {
        Ok(f) => f,
        Err(e) => return fail(format!("format negotiation failed: {e}")),
    };
    if !format.fourcc.is_jpeg() {
        return fail(format!("gives {format} when asked for MJPEG"));
    }
    if let Err(e) = dev.start(crate::camera::v4l2::DEFAULT_BUFFERS) {
        return fail(format!("cannot stream: {e}"));
    }
    let start = Instant::now();
    while start.elapsed() < wait.max(Duration::from_secs(2)) {
        match dev.next_frame(Duration::from_millis(200)) {
            Err(e) => return fail(format!("capture failed: {e}")),
            Ok(Some(f)) if crate::camera::multipart::is_complete_jpeg(&f.data) => {
                return Verdict {
                    source,
                    ok: true,
                    lines: vec![format!(
                        "{}: {format}; a frame of {} kB (sequence {}) after {:.2} s",
                        dev.describe(),
                        f.data.len() / 1000,
                        f.meta.sequence,
                        start.elapsed().as_secs_f64()
                    )],
                };
            }
            Ok(_) => {}
        }
    }
    fail(format!("{format}, but no complete frame came"))
}

/// Connects to an MJPEG camera and waits up to `wait` (at least 2 s) for a complete frame.
pub fn probe_camera(name: &str, url: &str, wait: Duration) -> Verdict {
    let source = format!("camera {name} ({url})");
    let fail = |why: String| Verdict {
        source: source.clone(),
        ok: false,
        lines: vec![why],
    };
    let url = match crate::camera::HttpUrl::parse(url) {
        Ok(u) => u,
        Err(e) => return fail(e),
    };
    let mut stream =
        match crate::camera::MjpegStream::connect(&url, Duration::from_millis(500), 32 << 20) {
            Ok(s) => s,
            Err(e) => return fail(format!("cannot open the stream: {e}")),
        };
    let start = Instant::now();
    let mut bad = 0;
    while start.elapsed() < wait.max(Duration::from_secs(2)) {
        match stream.next_part() {
            Err(e) => return fail(format!("the stream broke: {e}")),
            Ok(Some(Ok(part))) if part.is_complete_jpeg() => {
                let size = crate::camera::multipart::jpeg_size(&part.body)
                    .map_or("size unknown".to_owned(), |(w, h)| format!("{w}x{h}"));
                return Verdict {
                    source,
                    ok: true,
                    lines: vec![format!(
                        "streaming MJPEG: a {size} frame of {} kB after {:.2} s ({bad} bad \
                         part(s) before it)",
                        part.body.len() / 1000,
                        start.elapsed().as_secs_f64()
                    )],
                };
            }
            Ok(Some(_)) => bad += 1,
            Ok(None) => {}
        }
    }
    fail(format!(
        "no complete frame within {:.1} s ({bad} bad part(s))",
        start.elapsed().as_secs_f64()
    ))
}

/// Opens the tracker's serial port and probes it.
pub fn probe_ndi(n: &NdiSourceConfig) -> Verdict {
    let source = format!("ndi {} ({})", n.name, n.port.display());
    match SerialPort::open(&n.port) {
        Ok(port) => probe_tracker(&source, port, n),
        Err(e) => Verdict {
            source,
            ok: false,
            lines: vec![format!("cannot open the port: {e}")],
        },
    }
}

fn state_text(state: &HandleState) -> String {
    match state {
        HandleState::Valid {
            position_mm,
            rms_mm,
            ..
        } => format!(
            "seen at ({:.1}, {:.1}, {:.1}) mm, RMS {rms_mm:.2} mm",
            position_mm[0], position_mm[1], position_mm[2]
        ),
        HandleState::Missing => "missing (out of the volume or disturbed)".into(),
        HandleState::Disabled => "disabled".into(),
    }
}

fn status_text(status: u8) -> String {
    let mut parts = Vec::new();
    for (bit, name) in [(0x01, "occupied"), (0x10, "initialized"), (0x20, "enabled")] {
        if status & bit != 0 {
            parts.push(name);
        }
    }
    if parts.is_empty() {
        "not occupied".into()
    } else {
        parts.join(", ")
    }
}

/// Starts the tracker on `transport` (with its tools' information), reads one frame, stops it.
pub fn probe_tracker<T: Transport>(source: &str, transport: T, n: &NdiSourceConfig) -> Verdict {
    let settings = TrackerSettings {
        baud: n.baud,
        reply: n.reply,
        tool_info: true,
        ..TrackerSettings::default()
    };
    let mut tracker = match Tracker::start(transport, settings) {
        Ok(t) => t,
        Err(e) => {
            return Verdict {
                source: source.to_owned(),
                ok: false,
                lines: vec![format!("the tracker did not start: {e}")],
            };
        }
    };
    let mut lines = Vec::new();
    let firmware = tracker.firmware();
    let tag = crate::ndi::reply::freeze_tag(firmware).unwrap_or("no freeze tag");
    let first = firmware.lines().next().unwrap_or("").trim();
    lines.push(format!("firmware: {tag} ({first})"));
    let mode = match tracker.mode() {
        ReplyMode::Binary => "BX (binary)",
        ReplyMode::Text => "TX (text)",
    };
    lines.push(format!(
        "replies: {mode} at {} bit/s",
        n.baud.bits_per_second()
    ));
    let frame = tracker.poll();
    let handles = tracker.handles().to_vec();
    for (k, h) in handles.iter().enumerate() {
        let name = n
            .tools
            .get(k)
            .map_or("no tool name in the config".to_owned(), |t| {
                format!("tool {t:?}")
            });
        let tool = match tracker.tools().get(k) {
            Some(Some(t)) => format!(
                "type {}, {} rev {}, serial {}, {}",
                t.tool_type,
                t.manufacturer,
                t.revision,
                t.serial,
                status_text(t.port_status)
            ),
            Some(None) => "unoccupied".into(),
            None => "no tool information".into(),
        };
        let now = match &frame {
            Ok(f) => f
                .handles
                .iter()
                .find(|r| r.handle == *h)
                .map_or("not in the frame".into(), |r| state_text(&r.state)),
            Err(e) => format!("no frame: {e}"),
        };
        lines.push(format!("port handle {h:02X} ({name}): {tool}; {now}"));
    }
    let mut ok = true;
    if handles.len() != n.tools.len() {
        ok = false;
        lines.push(format!(
            "tools = {:?} names {} tool(s) but {} port handle(s) are enabled: a session would \
             not start",
            n.tools,
            n.tools.len(),
            handles.len()
        ));
    }
    let (_, stopped) = tracker.stop();
    if let Err(e) = stopped {
        lines.push(format!("TSTOP: {e}"));
    }
    Verdict {
        source: source.to_owned(),
        ok,
        lines,
    }
}

fn probe_domain(
    label: &str,
    domain: u16,
    range: DiscoveryRange,
    topics: &[Ros2Topic],
    wait: Duration,
) -> Verdict {
    match DdsBus::join(domain, range) {
        Ok(mut bus) => probe_topics(label, &mut bus, topics, wait),
        Err(e) => Verdict {
            source: label.to_owned(),
            ok: false,
            lines: vec![e.to_string()],
        },
    }
}

/// Watches `bus` for up to `wait` (less once every topic of `topics` is seen): the ROS 2
/// topics offered, with their types and publishers, and whether each configured one is there
/// with its type.
pub fn probe_topics<B: Bus>(
    label: &str,
    bus: &mut B,
    topics: &[Ros2Topic],
    wait: Duration,
) -> Verdict {
    let start = Instant::now();
    let found = |offers: &[crate::ros2::Offer], t: &Ros2Topic| {
        offers.iter().any(|o| {
            ros_topic_name(&o.topic) == Some(t.topic.as_str()) && o.type_name == t.ty.dds_name()
        })
    };
    let mut offers = bus.offers();
    while start.elapsed() < wait {
        if !topics.is_empty() && topics.iter().all(|t| found(&offers, t)) {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
        offers = bus.offers();
    }
    // ROS 2 topics with their types and publisher counts.
    let mut seen: std::collections::BTreeMap<(String, String), (usize, usize)> =
        std::collections::BTreeMap::new();
    for o in &offers {
        let Some(topic) = ros_topic_name(&o.topic) else {
            continue;
        };
        let ty = ros_type_name(&o.type_name).unwrap_or_else(|| o.type_name.clone());
        let e = seen.entry((topic.to_owned(), ty)).or_default();
        e.0 += 1;
        if o.offered.reliable {
            e.1 += 1;
        }
    }
    let mut lines = vec![format!(
        "{} ROS 2 topic(s) seen within {:.1} s",
        seen.len(),
        start.elapsed().as_secs_f64()
    )];
    for ((topic, ty), (n, reliable)) in &seen {
        lines.push(format!(
            "  {topic}  {ty}  {n} publisher(s), {reliable} reliable"
        ));
    }
    let mut ok = true;
    for t in topics {
        let on_topic: Vec<&(String, String)> =
            seen.keys().filter(|(topic, _)| *topic == t.topic).collect();
        if found(&offers, t) {
            lines.push(format!("{} ({}): published", t.topic, t.ty.name()));
        } else if let Some((_, ty)) = on_topic.first() {
            ok = false;
            lines.push(format!(
                "{}: published as {ty}, not {} as configured",
                t.topic,
                t.ty.name()
            ));
        } else {
            ok = false;
            lines.push(format!("{} ({}): not seen", t.topic, t.ty.name()));
        }
    }
    Verdict {
        source: label.to_owned(),
        ok,
        lines,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serial_ports_prefer_by_id_links() {
        let dev = tempfile::tempdir().unwrap();
        let d = dev.path();
        std::fs::create_dir_all(d.join("serial/by-id")).unwrap();
        std::fs::write(d.join("ttyUSB0"), "").unwrap();
        std::fs::write(d.join("ttyUSB1"), "").unwrap();
        std::fs::write(d.join("ttyS0"), "").unwrap();
        std::os::unix::fs::symlink(d.join("ttyUSB1"), d.join("serial/by-id/usb-NDI-if00")).unwrap();
        let ports = serial_ports_under(d);
        let paths: Vec<String> = ports
            .iter()
            .map(|p| p.path.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(paths, ["usb-NDI-if00", "ttyUSB0"]);
        assert_eq!(
            ports[0].device.as_deref(),
            Some(d.join("ttyUSB1").canonicalize().unwrap().as_path())
        );
    }
}
