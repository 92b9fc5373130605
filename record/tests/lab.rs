//! `LAB.toml`: the example parses to what it says, and each kind of mistake is an error that
//! names the file and the field.

use std::path::{Path, PathBuf};

use ctr_formats::events::EventKind;
use ctr_record::camera::v4l2::FormatRequest;
use ctr_record::lab::{CameraInput, LabConfig, SourceConfig};
use ctr_record::marks::Button;
use ctr_record::ndi::{Baud, ReplyChoice};

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/LAB.toml")
}

#[test]
fn the_example_parses_to_what_it_says() {
    let c = LabConfig::load(&example()).unwrap();
    assert_eq!(c.session.operator, "A. Surgeon");
    assert_eq!(c.session.tube_set, "1");
    assert_eq!(c.sources.len(), 6);
    let SourceConfig::Igtl(g) = &c.sources[5] else {
        panic!("{:?}", c.sources[5])
    };
    assert_eq!((g.name.as_str(), g.port), ("plus", 18944));
    assert_eq!(g.transforms["StylusToTracker"], "/plus/stylus/pose");
    assert_eq!(g.images["Image_Reference"], "cam_us");
    let SourceConfig::Camera(cam) = &c.sources[4] else {
        panic!("{:?}", c.sources[4])
    };
    assert_eq!(
        (
            cam.name.as_str(),
            cam.input.address().as_str(),
            cam.intrinsics.as_deref()
        ),
        ("cam_yz", "http://127.0.0.1:8080/?action=stream", None)
    );
    let SourceConfig::Ndi(n) = &c.sources[0] else {
        panic!("{:?}", c.sources[0])
    };
    assert_eq!(n.name, "aurora");
    assert_eq!(n.port, Path::new("/dev/ttyUSB0"));
    assert_eq!(n.baud, Baud::B115200);
    assert_eq!(n.tools, ["tip"]);
    assert_eq!(n.reply, ReplyChoice::Auto);
    assert_eq!(n.frame_hz, 40.0);
    let SourceConfig::Ros2(r) = &c.sources[1] else {
        panic!("{:?}", c.sources[1])
    };
    assert_eq!(
        (r.topic.as_str(), r.type_name.as_str(), r.domain_id),
        ("/phantom/state", "omni_msgs/msg/OmniState", None)
    );
    assert_eq!(c.registration.rotation_xyzw, [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(
        (c.session.stylus_scale_xy, c.session.stylus_scale_z),
        (0.2, 1.0)
    );
    assert_eq!(c.marks.keys.len(), 5);
    assert!(c.marks.keys.contains(&('n', EventKind::NavigationStart)));
    let (topic, button, sequence) = c.marks.button.clone().unwrap();
    assert_eq!((topic.as_str(), button), ("/phantom/button", Button::White));
    assert_eq!(sequence[2], EventKind::NavigationStart);
}

#[test]
fn marks_default_to_one_key_per_phase_and_are_checked() {
    let c = LabConfig::parse(BASE, Path::new("LAB.toml")).unwrap();
    assert_eq!(c.marks.keys, ctr_record::marks::DEFAULT_KEYS.to_vec());
    assert_eq!(c.marks.button, None);
    assert_eq!(c.session.stylus_scale_xy, 1.0);
    let with = |marks: &str| format!("{BASE}\n[marks]\n{marks}\n");
    let e = error(&with("keys = { n = \"navigation\" }"));
    assert!(
        e.contains("marks.keys.n") && e.contains("navigation_start"),
        "{e}"
    );
    let e = error(&with("keys = { nn = \"navigation_start\" }"));
    assert!(e.contains("marks.keys.nn"), "{e}");
    let e = error(&with("keys = { n = \"device_lost\" }"));
    assert!(e.contains("not a session event"), "{e}");
    // The button's topic must be an OmniButtonEvent source of the file.
    let e = error(&with("button_topic = \"/phantom/state\""));
    assert!(
        e.contains("marks.button_topic") && e.contains("OmniButtonEvent"),
        "{e}"
    );
    let e = error(&with("button = \"grey\""));
    assert!(e.contains("marks.button_topic: is missing"), "{e}");
    let e = error(&with("sequence = [\"navigation_start\", 3]"));
    assert!(e.contains("marks.sequence[2]"), "{e}");
    let e = error(&BASE.replace("target = \"T\"", "target = \"T\"\nstylus_scale_xy = 0"));
    assert!(e.contains("session.stylus_scale_xy"), "{e}");
}

const BASE: &str = r#"
[session]
operator = "A"
phantom = "P"
target = "T"

[[source]]
kind = "ndi"
name = "aurora"
port = "/dev/ttyUSB0"
tools = ["tip", "base"]

[[source]]
kind = "ros2"
topic = "/phantom/state"
type = "omni_msgs/msg/OmniState"
"#;

fn error(text: &str) -> String {
    LabConfig::parse(text, Path::new("lab/LAB.toml"))
        .unwrap_err()
        .to_string()
}

#[test]
fn each_mistake_names_the_file_and_the_field() {
    assert!(LabConfig::parse(BASE, Path::new("LAB.toml")).is_ok());
    let cases: [(&str, &str, &str); 14] = [
        (
            "port = \"/dev/ttyUSB0\"\n",
            "",
            "source[1].port: is missing",
        ),
        (
            "kind = \"ndi\"",
            "kind = \"ndj\"",
            "source[1].kind: \"ndj\" is not known; known: ndi, ros2",
        ),
        (
            "tools = [\"tip\", \"base\"]",
            "tools = []",
            "source[1].tools: must be a non-empty",
        ),
        (
            "tools = [\"tip\", \"base\"]",
            "tools = [\"tip\", \"tip\"]",
            "source[1].tools: names a tool twice",
        ),
        (
            "tools = [\"tip\", \"base\"]",
            "tools = [\"tip\", \"ba se\"]",
            "source[1].tools: must be names",
        ),
        (
            "port = \"/dev/ttyUSB0\"",
            "port = \"/dev/ttyUSB0\"\nbaud = 4800",
            "source[1].baud: 4800: the tracker's rates are",
        ),
        (
            "port = \"/dev/ttyUSB0\"",
            "port = \"/dev/ttyUSB0\"\nreply = \"binary\"",
            "source[1].reply: \"binary\": one of bx, tx, auto",
        ),
        (
            "port = \"/dev/ttyUSB0\"",
            "port = \"/dev/ttyUSB0\"\nprot = 3",
            "source[1].prot: unknown key",
        ),
        (
            "type = \"omni_msgs/msg/OmniState\"",
            "type = \"std_msgs/msg/String\"",
            "source[2].type: \"std_msgs/msg/String\" is not known; known: omni_msgs/msg/OmniState",
        ),
        (
            "topic = \"/phantom/state\"",
            "topic = \"phantom/state\"",
            "source[2].topic: \"phantom/state\": must start with /",
        ),
        (
            "type = \"omni_msgs/msg/OmniState\"",
            "type = \"omni_msgs/msg/OmniState\"\ndomain_id = 300",
            "source[2].domain_id: 300: must be 0 to 232",
        ),
        ("operator = \"A\"\n", "", "session.operator: is missing"),
        (
            "operator = \"A\"",
            "operator = 7",
            "session.operator: must be a string, not integer",
        ),
        ("[session]", "[sesion]", "session: is missing"),
    ];
    for (from, to, want) in cases {
        assert!(BASE.contains(from), "{from}");
        let e = error(&BASE.replacen(from, to, 1));
        assert!(e.starts_with("lab/LAB.toml: "), "{e}");
        assert!(e.contains(want), "{want:?} not in {e:?}");
    }
    // Registration: a quaternion that is not a unit one, a translation of the wrong length.
    let reg = |body: &str| error(&format!("{BASE}\n[registration]\n{body}\n"));
    assert!(
        reg("rotation_xyzw = [0, 0, 0, 2]")
            .contains("registration.rotation_xyzw: is not a unit quaternion")
    );
    assert!(
        reg("translation_m = [0, 0]")
            .contains("registration.translation_m: must be an array of 3 numbers")
    );
    // Two sources on the same topic; a file that is no TOML at all, by line.
    let twice = format!(
        "{BASE}\n[[source]]\nkind = \"ros2\"\ntopic = \"/phantom/state\"\ntype = \"omni_msgs/msg/OmniState\"\n"
    );
    assert!(error(&twice).contains("source[3].topic: topic /phantom/state is configured twice"));
    assert!(
        error("[session\noperator = 1").contains("lab/LAB.toml: line 1:"),
        "{}",
        error("[session\n")
    );
    // No sources at all.
    let e = error("[session]\noperator = \"A\"\nphantom = \"P\"\ntarget = \"T\"\n");
    assert!(e.contains("source: is missing"), "{e}");
}

#[test]
fn camera_mistakes_are_named() {
    let cam = |extra: &str| {
        format!("{BASE}\n[[source]]\nkind = \"camera\"\nname = \"cam_yz\"\n{extra}\n")
    };
    let e = error(&cam("url = \"rtsp://cam/stream\""));
    assert!(
        e.contains("source[3].url") && e.contains("only http://"),
        "{e}"
    );
    // V4L2: the format request is checked here; the device only when the session starts.
    let c = LabConfig::parse(
        &cam("device = \"/dev/video2\"\nwidth = 1920\nheight = 1080\nfps = 30"),
        Path::new("LAB.toml"),
    )
    .unwrap();
    let SourceConfig::Camera(v) = &c.sources[2] else {
        panic!("{:?}", c.sources[2])
    };
    assert_eq!(
        v.input,
        CameraInput::V4l2 {
            device: "/dev/video2".into(),
            request: FormatRequest {
                size: Some((1920, 1080)),
                fps: Some(30)
            }
        }
    );
    for (extra, want) in [
        (
            "device = \"/dev/video0\"\nurl = \"http://127.0.0.1/\"",
            "source[3].device: give url or device, not both",
        ),
        (
            "device = \"/dev/video0\"\nwidth = 640",
            "source[3].width: give width and height together",
        ),
        (
            "device = \"/dev/video0\"\nfps = 29.97",
            "source[3].fps: 29.97: must be a whole",
        ),
        (
            "url = \"http://127.0.0.1/\"\nfps = 30",
            "source[3].fps: is a V4L2 format request",
        ),
        (
            "url = \"http://127.0.0.1/\"\ncalibration = 3",
            "source[3].calibration: must be a string",
        ),
    ] {
        let e = error(&cam(extra));
        assert!(e.contains(want), "{extra}: {e}");
    }
    let e = error(&cam(""));
    assert!(e.contains("source[3].url: is missing"), "{e}");
    let e = error(&format!(
        "{}\nurl = \"http://127.0.0.1:1/\"\n[[source]]\nkind = \"camera\"\nname = \"cam_yz\"\n\
         url = \"http://127.0.0.1:2/\"\n",
        cam("")
    ));
    assert!(
        e.contains("source[4].name") && e.contains("camera cam_yz"),
        "{e}"
    );
}

#[test]
fn igtl_mistakes_are_named() {
    let igtl = |extra: &str| {
        format!(
            "{BASE}\n[[source]]\nkind = \"igtl\"\nname = \"plus\"\nhost = \"127.0.0.1\"\n{extra}\n"
        )
    };
    let e = error(&igtl(""));
    assert!(
        e.contains("source[3].transforms: no transforms or images"),
        "{e}"
    );
    let e = error(&igtl("transforms = { \"Stylus\" = \"stylus\" }"));
    assert!(e.contains("source[3].transforms.Stylus"), "{e}");
    let e = error(&igtl("port = 70000\nimages = { \"I\" = \"cam\" }"));
    assert!(e.contains("source[3].port"), "{e}");
}

#[test]
fn a_missing_file_is_named() {
    let e = LabConfig::load(Path::new("/nonexistent/LAB.toml")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/LAB.toml"), "{e}");
}

#[test]
fn control_is_checked_key_by_key() {
    let control = "\n[[source]]\nkind = \"ros2\"\ntopic = \"/phantom/button\"\ntype = \
                   \"omni_msgs/msg/OmniButtonEvent\"\n\n[control]\ncontroller = \"qp-shape\"\n\
                   stylus_topic = \"/phantom/state\"\nrate_hz = 100\nq_init = [45.0, 35.0, \
                   25.0, 0.0, 0.0, 0.0]\nstylus_to_robot_xyzw = [0.0, 0.0, 0.7071067811865476, \
                   0.7071067811865476]\nscale_xy = 0.2\nscale_z = 1.0\nclutch_button = \
                   \"grey\"\n";
    let text = format!("{BASE}{control}");
    let c = LabConfig::parse(&text, Path::new("LAB.toml")).unwrap();
    let k = c.control.unwrap();
    assert_eq!(k.controller, ctr_robot::ControllerKind::QpShape);
    assert_eq!(k.joint_command_topic, "/ctr/joint_command");
    assert_eq!(k.q_init, [45.0, 35.0, 25.0, 0.0, 0.0, 0.0]);
    assert_eq!(k.clutch, Some(("/phantom/button".into(), Button::Grey)));
    assert_eq!((k.rate_hz, k.stall_ms, k.max_speed), (100.0, 50.0, None));
    for (from, to, want) in [
        ("rate_hz = 100", "rate = 100", "control.rate: unknown key"),
        (
            "rate_hz = 100",
            "rate_hz = 5000",
            "control.rate_hz: 5000: must be 1 to 1000",
        ),
        (
            "\"qp-shape\"",
            "\"pid\"",
            "control.controller: \"pid\": qp-shape, qp-tip or dls",
        ),
        (
            "stylus_topic = \"/phantom/state\"",
            "stylus_topic = \"/phantom/button\"",
            "control.stylus_topic",
        ),
        (
            "0.7071067811865476]",
            "0.7]",
            "control.stylus_to_robot_xyzw: not a unit quaternion",
        ),
        (
            "q_init = [45.0, 35.0, 25.0, 0.0, 0.0, 0.0]\n",
            "",
            "control.q_init: is missing",
        ),
        (
            "scale_z = 1.0",
            "scale_z = -1.0",
            "control.scale_z: -1: must be positive",
        ),
        (
            "clutch_button = \"grey\"",
            "clutch_button = \"red\"",
            "control.clutch_button",
        ),
        (
            "scale_xy = 0.2",
            "scale_xy = 0.2\njoint_command_topic = \"/phantom/state\"",
            "is also recorded as a source",
        ),
        (
            "scale_xy = 0.2",
            "scale_xy = 0.2\nmax_speed = [10, 10, 10, 1, 0, 1]",
            "control.max_speed: every speed must be positive",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let e = error(&text.replacen(from, to, 1));
        assert!(e.contains(want), "{to}: {e}");
    }
    // A clutch needs its button's source.
    let e = error(&format!(
        "{BASE}{}",
        control
            .replace(
                "omni_msgs/msg/OmniButtonEvent",
                "sensor_msgs/msg/JointState"
            )
            .replace("/phantom/button", "/ctr/joint_state")
    ));
    assert!(
        e.contains("control.clutch_button: needs a ros2 source"),
        "{e}"
    );
}
