//! The bench loop: the robot model in the loop with a controller tracking the operator's
//! stylus commands, the EM tracker and the cameras, advanced one 1 ms tick at a time. Each
//! tick returns the messages due then ([`Output`]); camera frames are returned as
//! [`FrameRequest`]s, to be rendered elsewhere (camera worker threads) through
//! [`Bench::cameras`].
//!
//! Time: [`Tick::time_nanos`] and [`FrameRequest::time_nanos`] count from the session start;
//! message header stamps are `epoch + time`, with the epoch set by [`Bench::set_epoch_nanos`]
//! (default 0, so stamps are then times since the session start).

use std::sync::{Mutex, OnceLock};

use ctr_formats::msgs::{
    Header, JointState, OmniButtonEvent, PointStamped, SessionEvent, TfMessage, TransformStamped,
};
use ctr_robot::{ControllerKind, ControllerSettings, JointLimits, Model, ShapeControl, TubeSet};
use nalgebra::Vector3;

use crate::calibration::calibration_points;
use crate::em::EmTracker;
use crate::error::Result;
use crate::events::{ScheduledEvent, schedule};
use crate::motion::{JointMotion, Smoother};
use crate::operator::{Operator, STYLUS_FRAME};
use crate::outputs::backbone_path;
pub use crate::outputs::{FrameRequest, Output, Tick};
use crate::render::{RenderSettings, SimCamera};
use crate::scenario::{Scenario, bad};
use crate::scene::{BACKBONE_SPACING_MM, Backbone, Scene};
use crate::timeline::{Timeline, ms};
use ctr_rng::Rng;
use ctr_robot::msgs::{
    M_PER_MM, desired_path, failed_step_message, joint_state, point_m, quaternion, step_message,
    transform_m,
};

/// Nanoseconds per millisecond (one tick).
const NANOS_PER_MS: u64 = 1_000_000;

/// The simulated phantom bench: the scenario, the robot under its controller, the operator and
/// sensors it simulates, and the 1 ms schedule that says what is due when.
pub struct Bench {
    scenario: Scenario,
    robot: RobotLoop,
    schedule: Schedule,
    operator: Operator,
    em: EmTracker,
    cameras: Vec<SimCamera>,
    /// The last published state of the grey button (`None` before the first tick).
    button: Option<bool>,
}

/// The robot in the loop: its model and limits, the controller and its settings, and the
/// joint motion the joint commands follow.
struct RobotLoop {
    model: &'static Model,
    limits: JointLimits,
    kind: ControllerKind,
    settings: ControllerSettings,
    /// Algorithm 1 (or DLS) since the start of the current controller run.
    shape_control: ShapeControl<'static>,
    /// When the current controller run started (ms).
    control_run_ms: u64,
    q_init: Vec<f64>,
    /// The commanded joint trajectory (linear per controller period, minimum jerk homing).
    motion: JointMotion,
    /// The last joint command (for its velocity).
    last_command: Option<Vec<f64>>,
    /// The desired shape's smoothing of the tip commands.
    smoother: Smoother,
    /// The next controller step's index.
    waypoint: u32,
    /// The last backbone's base torsion, the next solve's initial guess.
    torsion_guess: Option<Vec<f64>>,
}

/// The 1 ms schedule: the clock, the periods of the periodic outputs, the events and the next
/// frame of each camera.
struct Schedule {
    /// Header stamps are `epoch_nanos` + time since the session start.
    epoch_nanos: u64,
    next_ms: u64,
    finished: bool,
    /// The controller period (ms).
    period_ms: u64,
    /// The desired shape's publishing period (ms).
    desired_period_ms: u64,
    /// The EM tracker's period (ms).
    em_period_ms: u64,
    /// The stylus's period (ms).
    stylus_period_ms: u64,
    /// The recorded joint commands' period (ms).
    command_period_ms: u64,
    /// Per camera, the index of its next frame.
    next_frame: Vec<u64>,
    events: Vec<ScheduledEvent>,
}

impl std::fmt::Debug for Bench {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bench")
            .field("scenario", &self.scenario.name)
            .field("controller", &self.robot.kind)
            .field("next_ms", &self.schedule.next_ms)
            .finish_non_exhaustive()
    }
}

/// A model of `tube_set` that lives for the rest of the process, shared by every bench of that
/// tube set. (`ShapeControl` borrows its model; one small model per distinct tube set is kept.)
///
/// # Errors
///
/// The tube set's model cannot be built.
pub fn shared_model(tube_set: &TubeSet) -> Result<&'static Model> {
    static MODELS: OnceLock<Mutex<Vec<&'static Model>>> = OnceLock::new();
    let mut models = MODELS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(model) = models.iter().find(|m| m.tube_set() == tube_set) {
        return Ok(model);
    }
    let model: &'static Model =
        Box::leak(Box::new(Model::new(tube_set.clone(), Default::default())?));
    models.push(model);
    Ok(model)
}

impl Bench {
    /// A bench for `scenario` (validated again here) with `tube_set` (normally
    /// `scenario.load_tube_set(..)`), driving `controller` with `settings`. Chooses the
    /// calibration points and builds the cameras (their backgrounds: tens of ms each at
    /// 1920x1080).
    ///
    /// # Errors
    ///
    /// [`crate::BenchError::BadScenario`] for an invalid scenario (e.g. `q_init` outside the
    /// joint limits, field `q_init`), a robot error for invalid controller settings.
    pub fn new(
        scenario: &Scenario,
        tube_set: &TubeSet,
        controller: ControllerKind,
        settings: ControllerSettings,
    ) -> Result<Self> {
        let origin = scenario.name.as_str();
        scenario.validate(origin)?;
        let model = shared_model(tube_set)?;
        let limits = JointLimits::new(tube_set);
        limits.check(&scenario.q_init).map_err(|e| {
            bad(
                origin,
                "q_init",
                format!("{e} (tube set {})", tube_set.name),
            )
        })?;
        let q_init = scenario.q_init.clone();
        let control =
            ShapeControl::new(model, limits.clone(), controller, settings.clone(), &q_init)?;
        let home = model.shape(&q_init, None, &[])?;
        let points = calibration_points(
            model,
            &limits,
            &q_init,
            &scenario.calibration,
            scenario.seed,
            origin,
        )?;
        let timeline = Timeline::new(scenario, points.len());
        let events = schedule(scenario, &timeline, &points, &q_init);
        let operator = Operator::new(scenario, timeline, home.tip_mm, points);
        let cameras = scenario
            .cameras
            .iter()
            .enumerate()
            .map(|(i, config)| {
                let seed = Rng::new(scenario.seed, 0xCA3E_0000 + i as u64).next_u64();
                SimCamera::new(
                    crate::camera::CameraGeometry::from_config(config),
                    RenderSettings {
                        obstacles: scenario.obstacles.clone(),
                        ..RenderSettings::from_config(config, seed)
                    },
                )
            })
            .collect::<Vec<_>>();
        let period_ms = ms(1.0 / scenario.controller.rate_hz).max(1);
        let em_period_ms = ms(1.0 / scenario.em.rate_hz).max(1);
        let control_run_ms = operator.timeline().insertion_ms;
        Ok(Self {
            scenario: scenario.clone(),
            robot: RobotLoop {
                model,
                limits,
                kind: controller,
                settings,
                shape_control: control,
                control_run_ms,
                motion: JointMotion::hold(&q_init),
                q_init,
                last_command: None,
                smoother: Smoother::new(
                    home.tip_mm,
                    scenario.controller.desired_smoothing_s,
                    period_ms,
                ),
                waypoint: 0,
                torsion_guess: Some(home.torsion.torsion_base_rad_per_mm),
            },
            schedule: Schedule {
                epoch_nanos: 0,
                next_ms: 0,
                finished: false,
                period_ms,
                desired_period_ms: ms(1.0 / scenario.controller.desired_rate_hz).max(1),
                em_period_ms,
                stylus_period_ms: ms(1.0 / scenario.operator.stylus_rate_hz).max(1),
                command_period_ms: ms(1.0 / scenario.controller.command_rate_hz).max(1),
                next_frame: vec![0; cameras.len()],
                events,
            },
            em: EmTracker::new(&scenario.em, scenario.seed),
            cameras,
            button: None,
            operator,
        })
    }

    /// Header stamps become `epoch_nanos + time since the session start`.
    pub fn set_epoch_nanos(&mut self, epoch_nanos: u64) {
        self.schedule.epoch_nanos = epoch_nanos;
    }

    /// The whole session's length (ns): the last tick is at this time.
    pub fn duration_nanos(&self) -> u64 {
        self.operator.timeline().end_ms * NANOS_PER_MS
    }

    /// The cameras (render frame requests through these).
    pub fn cameras(&self) -> &[SimCamera] {
        &self.cameras
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The phase schedule.
    pub fn timeline(&self) -> &Timeline {
        self.operator.timeline()
    }

    /// The operator model.
    pub fn operator(&self) -> &Operator {
        &self.operator
    }

    /// The robot model.
    pub fn model(&self) -> &Model {
        self.robot.model
    }

    /// The controller being run.
    pub fn controller(&self) -> ControllerKind {
        self.robot.kind
    }

    /// The messages published once, stamped `stamp_nanos` (absolute): per camera its
    /// `CameraInfo` and true `CameraCalibration`, then one `/tf_static` message with robot →
    /// `<camera>_optical`, robot → `stylus` (the stylus frame's origin placed at the tip at
    /// `q_init`, axes parallel; the mapping scales about it) and robot → `em` (identity: the
    /// tracker is registered).
    pub fn static_outputs(&self, stamp_nanos: u64) -> Vec<Output> {
        let mut out = Vec::new();
        let mut transforms: Vec<TransformStamped> = Vec::new();
        for (i, camera) in self.cameras.iter().enumerate() {
            out.push(Output::CameraInfo(i, camera.model.camera_info(stamp_nanos)));
            out.push(Output::Calibration(
                i,
                camera.model.calibration(stamp_nanos),
            ));
            transforms.push(camera.model.transform(stamp_nanos));
        }
        let origin_m =
            (self.operator.home_mm() - Vector3::from(self.scenario.stylus.origin_mm)) * M_PER_MM;
        let identity = nalgebra::Matrix3::identity();
        for (child, t) in [(STYLUS_FRAME, origin_m), ("em", Vector3::zeros())] {
            transforms.push(TransformStamped {
                header: Header::new(stamp_nanos, "robot"),
                child_frame_id: child.into(),
                transform: transform_m(&t, quaternion(&identity)),
            });
        }
        out.push(Output::Tf(TfMessage { transforms }));
        out
    }

    /// Advances one 1 ms tick and returns what is due then; `None` once the session has ended
    /// (after the tick at [`Bench::duration_nanos`]).
    ///
    /// # Errors
    ///
    /// A robot-model error when the backbone cannot be evaluated at the commanded joints (not
    /// expected: commands stay inside the joint limits). Controller failures are reported as
    /// `ControllerStep` statuses, not errors.
    pub fn tick(&mut self) -> Result<Option<Tick>> {
        if self.schedule.finished {
            return Ok(None);
        }
        let t_ms = self.schedule.next_ms;
        let tl = self.operator.timeline().clone();
        let stamp = self.schedule.epoch_nanos + t_ms * NANOS_PER_MS;
        let t_s = t_ms as f64 / 1000.0;
        let mut outputs = Vec::new();

        for event in self.schedule.events.iter().filter(|e| e.t_ms == t_ms) {
            outputs.push(Output::Event(SessionEvent {
                header: Header::new(stamp, "robot"),
                event: event.kind.name().into(),
                detail: event.detail.clone(),
            }));
        }
        if t_ms % self.schedule.stylus_period_ms == 0 {
            outputs.push(Output::Stylus(self.operator.omni_state(t_ms, stamp)));
        }
        let grey = self.operator.grey_button(t_ms);
        if self.button != Some(grey) {
            self.button = Some(grey);
            outputs.push(Output::Button(OmniButtonEvent {
                grey_button: i32::from(grey),
                white_button: 0,
            }));
        }

        if t_ms == tl.calibration_end_ms {
            let from = self.robot.motion.at(t_ms);
            self.robot.motion = JointMotion::minimum_jerk(
                from,
                self.robot.q_init.clone(),
                t_ms,
                ms(self.scenario.homing_s),
            );
        }
        if let Some(run) = tl.controller_run_start(t_ms) {
            if (t_ms - run) % self.schedule.period_ms == 0 {
                if run != self.robot.control_run_ms {
                    self.restart_controller(run)?;
                }
                self.controller_step(t_ms, t_s, stamp, &mut outputs);
            }
            if (t_ms - run) % self.schedule.desired_period_ms == 0 {
                outputs.push(Output::DesiredShape(desired_path(
                    self.robot.shape_control.desired(),
                    stamp,
                )));
            }
        }

        if tl.inserted(t_ms) && t_ms % self.schedule.command_period_ms == 0 {
            outputs.push(Output::JointCommand(self.joint_command(t_ms, stamp)));
        }
        let em_due = tl.inserted(t_ms) && t_ms % self.schedule.em_period_ms == 0;
        let frames_due: Vec<usize> = (0..self.cameras.len())
            .filter(|&i| self.frame_due(i, t_ms))
            .collect();
        let backbone = if tl.inserted(t_ms) && (em_due || !frames_due.is_empty()) {
            let q = self.robot.motion.at(t_ms);
            let (backbone, shape) = Backbone::from_model(
                self.robot.model,
                &q,
                self.robot.torsion_guess.as_deref(),
                BACKBONE_SPACING_MM,
            )?;
            self.robot.torsion_guess = Some(shape.torsion.torsion_base_rad_per_mm);
            Some(backbone)
        } else {
            None
        };
        if em_due {
            if let Some(b) = &backbone {
                if let (Some(tip), Some(rotation)) = (b.points_mm.last(), b.rotations.last()) {
                    let (pose, sample) = self.em.sample(tip, rotation, stamp);
                    outputs.push(Output::EmPose(pose));
                    outputs.push(Output::EmSample(sample));
                }
            }
        }
        if !frames_due.is_empty() {
            if let Some(b) = &backbone {
                outputs.push(Output::Backbone(backbone_path(b, stamp)));
            }
            let scene = backbone.map_or(Scene::NotInserted, Scene::Robot);
            for i in frames_due {
                outputs.push(Output::Frame(FrameRequest {
                    camera: i,
                    time_nanos: t_ms * NANOS_PER_MS,
                    stamp_nanos: stamp,
                    frame_index: self.schedule.next_frame[i],
                    scene: scene.clone(),
                }));
                self.schedule.next_frame[i] += 1;
            }
        }

        if t_ms >= tl.end_ms {
            self.schedule.finished = true;
        }
        self.schedule.next_ms += 1;
        Ok(Some(Tick {
            time_nanos: t_ms * NANOS_PER_MS,
            outputs,
        }))
    }

    /// Whether camera `i`'s next frame is due at `t_ms` (frame k at `k / fps`, on the first
    /// tick at or after it).
    fn frame_due(&self, i: usize, t_ms: u64) -> bool {
        let fps = self.scenario.cameras[i].fps;
        let due_ms = (self.schedule.next_frame[i] as f64 * 1000.0 / fps - 1e-6).ceil();
        t_ms <= self.operator.timeline().end_ms && t_ms as f64 >= due_ms
    }

    /// A fresh controller at `q_init` (navigation starts from the paper's initial joints).
    fn restart_controller(&mut self, run_ms: u64) -> Result<()> {
        self.robot.shape_control = ShapeControl::new(
            self.robot.model,
            self.robot.limits.clone(),
            self.robot.kind,
            self.robot.settings.clone(),
            &self.robot.q_init,
        )?;
        self.robot.control_run_ms = run_ms;
        self.robot.motion = JointMotion::hold(&self.robot.q_init);
        self.robot.smoother.reset(self.operator.home_mm());
        Ok(())
    }

    /// One controller step to the current tip command; the joint command then moves linearly
    /// to the result over one controller period.
    fn controller_step(&mut self, t_ms: u64, t_s: f64, stamp: u64, outputs: &mut Vec<Output>) {
        let waypoint = self.operator.tip_command_mm(t_s);
        let desired = self.robot.smoother.push(waypoint);
        outputs.push(Output::TipCommand(PointStamped {
            header: Header::new(stamp, "robot"),
            point: point_m(&waypoint),
        }));
        let header = Header::new(stamp, "robot");
        let step = match self
            .robot
            .shape_control
            .step_with_desired(waypoint, desired)
        {
            Ok(report) => {
                let from = self.robot.motion.at(t_ms);
                self.robot.motion =
                    JointMotion::linear(from, report.q.clone(), t_ms, self.schedule.period_ms);
                step_message(&report, header, self.robot.waypoint)
            }
            Err(err) => {
                let tip_error = self
                    .robot
                    .model
                    .shape(self.robot.shape_control.q(), None, &[])
                    .map_or(f64::NAN, |s| (s.tip_mm - waypoint).norm() * M_PER_MM);
                failed_step_message(
                    self.robot.kind,
                    &err.to_string(),
                    tip_error,
                    header,
                    self.robot.waypoint,
                )
            }
        };
        self.robot.waypoint += 1;
        outputs.push(Output::ControllerStep(step));
    }

    fn joint_command(&mut self, t_ms: u64, stamp: u64) -> JointState {
        let q = self.robot.motion.at(t_ms);
        let mut message = joint_state(&q, self.robot.last_command.as_deref(), stamp);
        // `joint_state` takes the previous command as 1 ms old.
        let period = self.schedule.command_period_ms;
        if period > 1 {
            for v in &mut message.velocity {
                *v /= period as f64;
            }
        }
        self.robot.last_command = Some(q);
        message
    }
}
