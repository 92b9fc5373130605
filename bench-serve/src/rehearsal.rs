//! The recorder's side of a rehearsal: a `LAB.toml` (`rehearsal.toml`) that records the
//! served bench exactly as a lab's config records its devices, and the cameras' intrinsics (ROS
//! `camera_calibration` YAML) and calibrations (`ctr_formats::calibration_file`) it names, all
//! from the scenario. `sample_logs/rehearsal/` is this for `sample_logs/scenarios/target1.toml`
//! with the default addresses.

use std::fmt::Write as _;
use std::path::Path;

use ctr_formats::calibration_file::calibration_file_text;
use ctr_formats::msgs::CameraInfo;

use crate::serve::Addresses;
use crate::world::World;

/// One file of the rehearsal: its name and text.
pub type File = (String, String);

fn list(values: &[f64]) -> String {
    let v: Vec<String> = values.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", v.join(", "))
}

/// ROS `camera_calibration` YAML of `info` (what `ctr-record` reads as `intrinsics`).
fn intrinsics_yaml(camera: &str, info: &CameraInfo) -> String {
    let matrix = |name: &str, rows: usize, cols: usize, data: &[f64]| {
        format!(
            "{name}:\n  rows: {rows}\n  cols: {cols}\n  data: {}\n",
            list(data)
        )
    };
    format!(
        "# The simulated camera {camera}'s pinhole intrinsics (ctr-bench rehearsal-files).\n\
         image_width: {}\nimage_height: {}\ncamera_name: {camera}\n{}distortion_model: {}\n{}{}{}",
        info.width,
        info.height,
        matrix("camera_matrix", 3, 3, &info.k),
        if info.distortion_model.is_empty() {
            "plumb_bob"
        } else {
            &info.distortion_model
        },
        matrix("distortion_coefficients", 1, info.d.len().max(5), &{
            let mut d = info.d.clone();
            d.resize(d.len().max(5), 0.0);
            d
        }),
        matrix("rectification_matrix", 3, 3, &info.r),
        matrix("projection_matrix", 3, 4, &info.p),
    )
}

/// The rehearsal's files for `world`'s scenario (`scenario_file` as the user named it, for the
/// comments) with the bench at `addr`.
pub fn files(world: &World, scenario_file: &Path, addr: &Addresses) -> Vec<File> {
    let scenario = world.scenario();
    let mut out = Vec::new();
    let mut toml = format!(
        "# A rehearsal on the simulated phantom bench, recorded as a lab session is: run\n\
         #   ctr-bench serve --scenario {scenario}\n\
         # then, in another terminal,\n\
         #   ctr-record session --config <this file> --out rehearsal.mcap --live\n\
         # The bench plays the stylus (DDS), the EM tracker (NDI on a pseudo-terminal), the two\n\
         # cameras (MJPEG over HTTP) and the motor node (DDS); the recorder runs the controller\n\
         # in the loop on them. The operator's white-button presses mark the phases. Written by\n\
         #   ctr-bench rehearsal-files --scenario {scenario} --out <this folder>\n\n\
         [session]\noperator = \"rehearsal\"\nphantom = \"ctr-bench (simulated)\"\n\
         target = {name:?}\ntube_set = {tube_set:?}\nstylus_scale_xy = {sxy:?}\n\
         stylus_scale_z = {sz:?}\n\n\
         [[source]]\nkind = \"ndi\"\nname = \"aurora\"\nport = {port:?}\ntools = [\"tip\"]\n",
        scenario = scenario_file.display(),
        name = scenario.name,
        tube_set = scenario.tube_set,
        sxy = scenario.stylus.scale_xy,
        sz = scenario.stylus.scale_z,
        port = addr.ndi_link.display().to_string(),
    );
    for (topic, type_name) in [
        ("/phantom/state", "omni_msgs/msg/OmniState"),
        ("/phantom/button", "omni_msgs/msg/OmniButtonEvent"),
        ("/ctr/joint_state", "sensor_msgs/msg/JointState"),
    ] {
        let _ = write!(
            toml,
            "\n[[source]]\nkind = \"ros2\"\ntopic = {topic:?}\ntype = {type_name:?}\n\
             domain_id = {}\n",
            addr.domain
        );
    }
    for (i, (camera, sim)) in scenario.cameras.iter().zip(world.cameras()).enumerate() {
        let name = &camera.name();
        let _ = write!(
            toml,
            "\n[[source]]\nkind = \"camera\"\nname = {name:?}\n\
             url = \"http://{}/?action=stream\"\nintrinsics = \"{name}.yaml\"\n\
             calibration = \"{name}.calibration.toml\"\n",
            addr.camera(i)
        );
        out.push((
            format!("{name}.yaml"),
            intrinsics_yaml(name, &sim.model.camera_info(0)),
        ));
        out.push((
            format!("{name}.calibration.toml"),
            calibration_file_text(
                &sim.model.calibration(0),
                &format!(
                    "The simulated camera {name}'s true projection (ctr-bench rehearsal-files)."
                ),
            ),
        ));
    }
    let _ = write!(
        toml,
        "\n[control]\ncontroller = \"qp-shape\"\nstylus_topic = \"/phantom/state\"\n\
         joint_command_topic = \"/ctr/joint_command\"\nrate_hz = {rate:?}\nq_init = {q}\n\
         scale_xy = {sxy:?}\nscale_z = {sz:?}\nclutch_button = \"grey\"\n\
         clutch_topic = \"/phantom/button\"\njoint_state_topic = \"/ctr/joint_state\"\n\
         # The simulated motors are ideal; what the controller asks is let through (it turns a\n\
         # tube by up to 0.8 rad in one step). On a robot, leave the safe defaults.\n\
         max_speed = [200, 200, 200, 100, 100, 100]\n\n\
         [marks]\nbutton_topic = \"/phantom/button\"\nbutton = \"white\"\n\
         sequence = [\"background_start\", \"insertion\", \"calibration_start\", \"calibration_end\", \
         \"navigation_start\", \"manipulation_start\", \"session_end\"]\n",
        rate = scenario.controller.rate_hz,
        q = list(&scenario.q_init),
        sxy = scenario.stylus.scale_xy,
        sz = scenario.stylus.scale_z,
    );
    out.insert(0, ("rehearsal.toml".into(), toml));
    out
}
