//! The served bench's world: the scenario's operator and timeline, the robot where the joint
//! commands put it, and what each device sees of it (the stylus and its buttons, the EM tip,
//! the cameras' scene).
//!
//! The scenario's clock starts `lead` after the first joint command, so that a recorder
//! started after `serve` records the whole scenario: before that the operator rests, the robot
//! is out of view and the stylus buttons are up. The robot follows the commands at once (an
//! ideal motor node); the scenario's own controller never runs: the one in the loop is the
//! recorder's.

use std::path::Path;
use std::sync::{Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

use ctr_bench::em::EmTracker;
use ctr_bench::scene::BACKBONE_SPACING_MM;
use ctr_bench::{Backbone, Bench, Scenario, Scene, SimCamera, Timeline};
use ctr_formats::msgs::OmniState;
use ctr_robot::{ControllerKind, ControllerSettings, JointLimits, Model};

/// How long the white button is held for a phase mark (ms).
const MARK_PRESS_MS: u64 = 100;

/// A tip pose as the tracker reports it: quaternion (w, x, y, z), position (mm), fit error (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipPose {
    /// Orientation, w first.
    pub q_wxyz: [f64; 4],
    /// Position in the robot frame (mm); the bench's tracker is registered (identity).
    pub position_mm: [f64; 3],
    /// The fit error the tracker reports (mm).
    pub rms_mm: f64,
}

/// The world every served device looks at.
pub struct World {
    bench: Bench,
    model: &'static Model,
    limits: JointLimits,
    lead: Duration,
    state: Mutex<State>,
    em: Mutex<EmTracker>,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("scenario", &self.bench.scenario().name)
            .finish_non_exhaustive()
    }
}

struct State {
    /// The robot's joints (mm, rad): `q_init` until the first command.
    q_mm_rad: Vec<f64>,
    /// When the first joint command arrived.
    first_command: Option<Instant>,
    commands: u64,
    refused: u64,
    /// The backbone at `q_mm_rad`, when computed, and its torsion for the next solve.
    backbone: Option<Backbone>,
    torsion_guess: Option<Vec<f64>>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Why a joint command was not applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refused {
    /// Not six finite values.
    #[error("expected 6 finite joint values, got {0:?}")]
    Malformed(Vec<f64>),
    /// Outside the tube set's joint limits (the recorder checks them before it sends).
    #[error("joints {0:?} are outside the tube set's limits")]
    OutOfLimits(Vec<f64>),
}

impl World {
    /// The world of the scenario file `path`; the scenario's clock starts `lead` after the
    /// first joint command.
    ///
    /// # Errors
    ///
    /// The scenario or its tube set does not load (the error names the field), or the robot
    /// model cannot be built.
    pub fn load(path: &Path, lead: Duration) -> anyhow::Result<Self> {
        let scenario = Scenario::load(path)?;
        let origin = path.display().to_string();
        let tube_set = scenario.load_tube_set(&origin)?;
        let settings = ControllerSettings::paper(&scenario.tube_set, tube_set.len());
        let bench = Bench::new(&scenario, &tube_set, ControllerKind::QpShape, settings)?;
        let model = ctr_bench::bench::shared_model(&tube_set)?;
        let em = EmTracker::new(&scenario.em, scenario.seed ^ 0x5E4E);
        Ok(Self {
            limits: JointLimits::new(&tube_set),
            state: Mutex::new(State {
                q_mm_rad: scenario.q_init.to_vec(),
                first_command: None,
                commands: 0,
                refused: 0,
                backbone: None,
                torsion_guess: None,
            }),
            em: Mutex::new(em),
            bench,
            model,
            lead,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        self.bench.scenario()
    }

    /// The scenario's timeline.
    pub fn timeline(&self) -> &Timeline {
        self.bench.timeline()
    }

    /// The cameras, in the scenario's order.
    pub fn cameras(&self) -> &[SimCamera] {
        self.bench.cameras()
    }

    /// Milliseconds of scenario time now (0 until it starts).
    pub fn t_ms(&self) -> u64 {
        let first = lock(&self.state).first_command;
        first.map_or(0, |t| {
            let since = t.elapsed().saturating_sub(self.lead);
            u64::try_from(since.as_millis()).unwrap_or(u64::MAX)
        })
    }

    /// Whether the scenario's clock runs (the first command came and the lead is over).
    pub fn started(&self) -> bool {
        lock(&self.state)
            .first_command
            .is_some_and(|t| t.elapsed() >= self.lead)
    }

    /// Whether the scenario has ended (its clock is past the session's end).
    pub fn ended(&self) -> bool {
        self.started() && self.t_ms() >= self.timeline().end_ms
    }

    /// Applies a joint command (mm, rad).
    ///
    /// # Errors
    ///
    /// Not six finite values, or outside the joint limits: the robot stays where it is.
    pub fn command(&self, q_mm_rad: &[f64]) -> Result<(), Refused> {
        let mut s = lock(&self.state);
        let refuse = |s: &mut State, why| {
            s.refused += 1;
            Err(why)
        };
        if q_mm_rad.len() != 6 || q_mm_rad.iter().any(|v| !v.is_finite()) {
            return refuse(&mut s, Refused::Malformed(q_mm_rad.to_vec()));
        }
        if self.limits.check(q_mm_rad).is_err() {
            return refuse(&mut s, Refused::OutOfLimits(q_mm_rad.to_vec()));
        }
        s.first_command.get_or_insert_with(Instant::now);
        s.commands += 1;
        if s.q_mm_rad != q_mm_rad {
            s.q_mm_rad = q_mm_rad.to_vec();
            s.backbone = None;
        }
        Ok(())
    }

    /// The robot's joints now (mm, rad): what a motor node measures.
    pub fn q_mm_rad(&self) -> Vec<f64> {
        lock(&self.state).q_mm_rad.clone()
    }

    /// Commands applied and refused so far.
    pub fn command_counts(&self) -> (u64, u64) {
        let s = lock(&self.state);
        (s.commands, s.refused)
    }

    /// The stylus now, stamped `stamp_nanos`.
    pub fn stylus(&self, stamp_nanos: u64) -> OmniState {
        self.bench.operator().omni_state(self.t_ms(), stamp_nanos)
    }

    /// The stylus buttons now: grey (the clutch, held from insertion on) and white (pressed
    /// briefly at each phase the operator marks: the background's start, insertion,
    /// calibration start and end, navigation start, manipulation start, session end).
    pub fn buttons(&self) -> (bool, bool) {
        if !self.started() {
            return (false, false);
        }
        let t = self.t_ms();
        let grey = self.bench.operator().grey_button(t);
        let white = self
            .mark_times_ms()
            .iter()
            .any(|&m| t >= m && t < m + MARK_PRESS_MS);
        (grey, white)
    }

    /// The scenario times of the operator's phase marks (ms), in order.
    pub fn mark_times_ms(&self) -> [u64; 7] {
        let tl = self.timeline();
        [
            0,
            tl.insertion_ms,
            tl.calibration_start_ms,
            tl.calibration_end_ms,
            tl.navigation_start_ms,
            tl.manipulation_start_ms,
            tl.end_ms,
        ]
    }

    /// The backbone at the joints now (computed once per new command).
    fn backbone(&self) -> anyhow::Result<Backbone> {
        let mut s = lock(&self.state);
        if let Some(b) = &s.backbone {
            return Ok(b.clone());
        }
        let (backbone, shape) = Backbone::from_model(
            self.model,
            &s.q_mm_rad,
            s.torsion_guess.as_deref(),
            BACKBONE_SPACING_MM,
        )?;
        s.torsion_guess = Some(shape.torsion.torsion_base_rad_per_mm);
        s.backbone = Some(backbone.clone());
        Ok(backbone)
    }

    /// Whether the robot is in view (inserted) now.
    pub fn inserted(&self) -> bool {
        self.started() && self.timeline().inserted(self.t_ms())
    }

    /// What the cameras see now.
    ///
    /// # Errors
    ///
    /// The backbone cannot be evaluated at the commanded joints.
    pub fn scene(&self) -> anyhow::Result<Scene> {
        if !self.inserted() {
            return Ok(Scene::NotInserted);
        }
        Ok(Scene::Robot(self.backbone()?))
    }

    /// The EM sensor at the tip now, with the scenario's noise; `None` while the robot is
    /// out of view (the sensor is out of the field), or when the backbone cannot be evaluated.
    pub fn em_tip(&self) -> Option<TipPose> {
        if !self.inserted() {
            return None;
        }
        let b = self.backbone().ok()?;
        let (tip, rotation) = (b.points_mm.last()?, b.rotations.last()?);
        let (pose, sample) = lock(&self.em).sample(tip, rotation, 0);
        let p = pose.pose;
        Some(TipPose {
            q_wxyz: [
                p.orientation.w,
                p.orientation.x,
                p.orientation.y,
                p.orientation.z,
            ],
            position_mm: [p.position.x * 1e3, p.position.y * 1e3, p.position.z * 1e3],
            rms_mm: sample.rms_error * 1e3,
        })
    }
}
