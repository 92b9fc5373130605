//! `ctr-bench`: a simulated phantom bench that stands in for the hardware of the paper's
//! Section V. The robot model runs in the loop with a controller (Algorithm 1 or DLS)
//! tracking stylus commands from an operator model; an EM tracker reports the tip; two cameras
//! render the robot over a textured phantom. `ctr-record sim` drives it tick by tick;
//! `ctr-replay bag --render` renders frames through its cameras.
//!
//! ```no_run
//! use ctr_bench::{Bench, Output, Scenario};
//! use ctr_robot::{ControllerKind, ControllerSettings};
//!
//! let scenario = Scenario::load("sample_logs/scenarios/target1.toml")?;
//! let tube_set = scenario.load_tube_set("target1.toml")?;
//! let settings = ControllerSettings::paper(&scenario.tube_set, tube_set.len());
//! let mut bench = Bench::new(&scenario, &tube_set, ControllerKind::QpShape, settings)?;
//! bench.set_epoch_nanos(1_700_000_000_000_000_000);
//! let _once = bench.static_outputs(1_700_000_000_000_000_000);
//! while let Some(tick) = bench.tick()? {
//!     for output in tick.outputs {
//!         if let Output::Frame(request) = output {
//!             let camera = &bench.cameras()[request.camera];
//!             let jpeg = camera.render_jpeg(&request.scene, request.frame_index)?;
//!             assert!(!jpeg.is_empty());
//!         }
//!     }
//! }
//! # Ok::<(), ctr_bench::BenchError>(())
//! ```
//!
//! Rendering on its own:
//!
//! ```
//! use ctr_bench::{Backbone, SimCamera, CameraConfig, Scene};
//! use nalgebra::Vector3;
//!
//! let config = CameraConfig { width: 320, height: 180, ..Default::default() };
//! let camera = SimCamera::from_config(&config, 7);
//! let points: Vec<Vector3<f64>> = (0..=40).map(|k| Vector3::new(0.0, 0.0, k as f64)).collect();
//! let scene = Scene::Robot(Backbone::from_points(&points, &[1.0; 41]));
//! let frame = camera.render_rgb(&scene);
//! let (x, y) = camera.model.project_mm(&Vector3::new(0.0, 0.0, 20.0)).unwrap();
//! let [r, g, b] = frame.pixel(x.round() as u32, y.round() as u32);
//! assert!(r.abs_diff(b) < 30, "grey metal, not pink phantom: {r} {g} {b}");
//! ```

mod background;
pub mod bench;
pub mod calibration;
pub mod camera;
pub mod em;
pub mod error;
pub mod events;
pub mod motion;
pub mod obstacle;
pub mod operator;
pub mod outputs;
mod raster;
pub mod render;
pub mod scenario;
pub mod scene;
pub mod timeline;

pub use bench::{Bench, FrameRequest, Output, Tick};
pub use camera::{CameraGeometry, CameraPose, Intrinsics};
pub use error::{BenchError, Result};
pub use obstacle::Obstacle;
pub use operator::Operator;
pub use render::{RenderSettings, RgbFrame, SimCamera};
pub use scenario::{CameraConfig, CameraView, Scenario};
pub use scene::{Backbone, Scene};
pub use timeline::Timeline;
