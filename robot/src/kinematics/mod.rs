//! The torsionally compliant kinematics of an n-tube CTR (paper eq. 1-2 with the boundary
//! conditions of conventions.md): shooting on `psi'(0)` with Newton, the backbone, and
//! Jacobians of the tip and of backbone points with respect to `q = [l_1..l_n, a_1..a_n]`.
//!
//! ```
//! use ctr_robot::{Model, TubeSet};
//! let model = Model::new(TubeSet::builtin("1").unwrap(), Default::default()).unwrap();
//! let shape = model.shape(&[45.0, 35.0, 25.0, 0.0, 0.0, 0.0], None, &[]).unwrap();
//! assert!(shape.converged());
//! assert!((shape.tip_mm.y + 4.23679).abs() < 1e-5);
//! ```

mod jacobian;
mod newton;
mod pass;
mod settings;

pub use jacobian::ShapeJacobians;
pub use newton::{SolveStatus, Torsion};
pub use settings::{JacobianMethod, KinematicsSettings};

use nalgebra::{Matrix3, Vector3};

use crate::error::{Result, RobotError};
use crate::tube_set::{MAX_TUBES, TubeSet};
use jacobian::sensitivity_n;
use pass::{NodeT, PassInput, PassOutput, TubeConst, run_pass};

/// Call `$f::<N, 3N>(args)` for the runtime tube count `$n` (1..=6).
macro_rules! dispatch {
    ($n:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $n {
            1 => $f::<1, 3>($($arg),*),
            2 => $f::<2, 6>($($arg),*),
            3 => $f::<3, 9>($($arg),*),
            4 => $f::<4, 12>($($arg),*),
            5 => $f::<5, 15>($($arg),*),
            6 => $f::<6, 18>($($arg),*),
            n => Err(RobotError::BadRequest(format!(
                "the kinematics supports 1 to {MAX_TUBES} tubes, not {n}"
            ))),
        }
    };
}

/// The backbone's pose at one arclength.
#[derive(Clone, Debug, PartialEq)]
pub struct BackbonePoint {
    /// Arclength from the insertion point (mm).
    pub s_mm: f64,
    /// Position in the base frame (mm).
    pub position_mm: Vector3<f64>,
    /// Orientation of tube 1's material frame in the base frame; its third column is the
    /// backbone tangent.
    pub rotation: Matrix3<f64>,
}

/// The robot's shape at one joint configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// The joint values `[l_1..l_n, a_1..a_n]` (mm, rad).
    pub q: Vec<f64>,
    /// The shooting solution (status, iterations, residual, `psi_i'(0)`).
    pub torsion: Torsion,
    /// Tip position `xi(l_1)` (mm).
    pub tip_mm: Vector3<f64>,
    /// `xi(l_i)` for every tube, innermost first (mm); the first is the tip.
    pub tube_ends_mm: Vec<Vector3<f64>>,
    /// The backbone at every integration node, base first.
    pub nodes: Vec<BackbonePoint>,
    /// `psi_i` at every node, node-major (`n` values per node) (rad).
    pub node_psi_rad: Vec<f64>,
    /// `psi_i'` at every node, node-major (rad/mm).
    pub node_dpsi_rad_per_mm: Vec<f64>,
    /// The backbone at the requested arclengths, in request order.
    pub samples: Vec<BackbonePoint>,
    /// `psi_i` at every sample, sample-major (rad).
    pub sample_psi_rad: Vec<f64>,
    /// `psi_i'` at every sample, sample-major (rad/mm).
    pub sample_dpsi_rad_per_mm: Vec<f64>,
}

impl Shape {
    /// Did the shooting converge?
    pub fn converged(&self) -> bool {
        self.torsion.status == SolveStatus::Converged
    }

    /// Number of tubes.
    pub fn n_tubes(&self) -> usize {
        self.q.len() / 2
    }

    /// `psi_i` at node `k`.
    pub fn psi_at_node(&self, k: usize) -> &[f64] {
        let n = self.n_tubes();
        &self.node_psi_rad[k * n..(k + 1) * n]
    }

    /// `psi_i'` at node `k`.
    pub fn dpsi_at_node(&self, k: usize) -> &[f64] {
        let n = self.n_tubes();
        &self.node_dpsi_rad_per_mm[k * n..(k + 1) * n]
    }
}

/// A tube set with its kinematics settings: evaluates shapes and Jacobians.
#[derive(Clone, Debug)]
pub struct Model {
    tube_set: TubeSet,
    tubes: Vec<TubeConst>,
    settings: KinematicsSettings,
}

impl Model {
    /// A model of `tube_set` (validated) with `settings` (validated).
    pub fn new(tube_set: TubeSet, settings: KinematicsSettings) -> Result<Self> {
        tube_set.validate(&tube_set.name)?;
        settings.validate()?;
        let tubes = tube_set
            .tubes
            .iter()
            .map(|t| TubeConst {
                kb: t.bending_stiffness_n_mm2(),
                kt: t.torsional_stiffness_n_mm2(),
                kappa: t.kappa_per_mm,
                curved_mm: t.curved_length_mm,
                length_mm: t.length_mm(),
            })
            .collect();
        Ok(Self {
            tube_set,
            tubes,
            settings,
        })
    }

    /// The tube set.
    pub fn tube_set(&self) -> &TubeSet {
        &self.tube_set
    }

    /// The settings.
    pub fn settings(&self) -> &KinematicsSettings {
        &self.settings
    }

    /// Number of tubes `n` (q has `2n` entries).
    pub fn n_tubes(&self) -> usize {
        self.tubes.len()
    }

    /// Check that `q` is something the model can evaluate: `2n` finite values, `l_1 ≥ 0`.
    /// (Whether it is inside the robot's joint limits is [`crate::JointLimits`]' business.)
    fn check_q(&self, q: &[f64]) -> Result<()> {
        let n = self.n_tubes();
        let bad = |reason: String| {
            Err(RobotError::BadJoints {
                q: q.to_vec(),
                reason,
            })
        };
        if q.len() != 2 * n {
            return bad(format!(
                "expected {} values for {n} tubes, got {}",
                2 * n,
                q.len()
            ));
        }
        if let Some(i) = q.iter().position(|x| !x.is_finite()) {
            return bad(format!("value {} is not finite", i + 1));
        }
        if q[0] < 0.0 {
            return bad(format!("l1 = {} mm is negative", q[0]));
        }
        Ok(())
    }

    fn check_guess(&self, guess: Option<&[f64]>) -> Result<()> {
        match guess {
            Some(g) if g.len() != self.n_tubes() || g.iter().any(|x| !x.is_finite()) => {
                Err(RobotError::BadRequest(format!(
                    "torsion guess {g:?}: expected {} finite values of psi'(0)",
                    self.n_tubes()
                )))
            }
            _ => Ok(()),
        }
    }

    /// Solve the torsion boundary-value problem (the shooting) only. `guess` is `psi_i'(0)` from a
    /// nearby configuration (warm start); `None` starts from zero (cold start).
    pub fn solve_torsion(&self, q: &[f64], guess: Option<&[f64]>) -> Result<Torsion> {
        self.check_q(q)?;
        self.check_guess(guess)?;
        dispatch!(self.n_tubes(), solve_torsion_n(self, q, guess))
    }

    /// The shape at `q`: the shooting, then the backbone, with the backbone sampled at the
    /// arclengths `samples_mm` (each in `[0, l_1]`).
    pub fn shape(&self, q: &[f64], guess: Option<&[f64]>, samples_mm: &[f64]) -> Result<Shape> {
        self.check_q(q)?;
        self.check_guess(guess)?;
        self.check_samples(q, samples_mm)?;
        self.shape_unchecked(q, guess, samples_mm)
    }

    /// [`Model::shape`] without the range check on the samples: a sample past `l_1` continues
    /// the last segment's dynamics (used by finite differences that shorten `l_1`).
    fn shape_unchecked(
        &self,
        q: &[f64],
        guess: Option<&[f64]>,
        samples_mm: &[f64],
    ) -> Result<Shape> {
        dispatch!(self.n_tubes(), shape_n(self, q, guess, samples_mm))
    }

    /// The shape at `q` and the Jacobians of the tip, the tube ends and the samples with
    /// respect to `q`, by the method in the settings.
    pub fn shape_with_jacobians(
        &self,
        q: &[f64],
        guess: Option<&[f64]>,
        samples_mm: &[f64],
    ) -> Result<(Shape, ShapeJacobians)> {
        self.check_q(q)?;
        self.check_guess(guess)?;
        self.check_samples(q, samples_mm)?;
        match self.settings.jacobian {
            JacobianMethod::Sensitivity => {
                dispatch!(self.n_tubes(), sensitivity_n(self, q, guess, samples_mm))
            }
            JacobianMethod::CentralDifference {
                length_step_mm,
                angle_step_rad,
            } => {
                let steps = (length_step_mm, angle_step_rad);
                jacobian::finite_difference(self, q, guess, samples_mm, steps, true)
            }
            JacobianMethod::ForwardDifference {
                length_step_mm,
                angle_step_rad,
            } => {
                let steps = (length_step_mm, angle_step_rad);
                jacobian::finite_difference(self, q, guess, samples_mm, steps, false)
            }
        }
    }

    fn check_samples(&self, q: &[f64], samples_mm: &[f64]) -> Result<()> {
        let l1 = q[0];
        match samples_mm
            .iter()
            .find(|&&s| !(s.is_finite() && s >= 0.0 && s <= l1 + 1e-9))
        {
            Some(s) => Err(RobotError::BadRequest(format!(
                "backbone sample at s = {s} mm is outside [0, l1 = {l1}] mm"
            ))),
            None => Ok(()),
        }
    }

    fn consts<const N: usize>(&self) -> [TubeConst; N] {
        std::array::from_fn(|i| self.tubes[i])
    }
}

fn solve_torsion_n<const N: usize, const D3: usize>(
    model: &Model,
    q: &[f64],
    guess: Option<&[f64]>,
) -> Result<Torsion> {
    let tubes = model.consts::<N>();
    let (l, a) = split_q::<N>(q);
    let v0 = guess.map_or([0.0; N], |g| std::array::from_fn(|i| g[i]));
    Ok(newton::solve(&tubes, l, a, v0, &model.settings))
}

fn shape_n<const N: usize, const D3: usize>(
    model: &Model,
    q: &[f64],
    guess: Option<&[f64]>,
    samples_mm: &[f64],
) -> Result<Shape> {
    let torsion = solve_torsion_n::<N, D3>(model, q, guess)?;
    let tubes = model.consts::<N>();
    let (l, a) = split_q::<N>(q);
    let v = std::array::from_fn(|i| torsion.torsion_base_rad_per_mm[i]);
    let out = run_pass::<f64, N, true>(
        &tubes,
        &PassInput { l, a, v },
        model.settings.step_mm,
        &sorted_samples(samples_mm),
    );
    Ok(shape_from_pass(q, torsion, &out, |x| x))
}

/// `(l, a)` as arrays.
pub(crate) fn split_q<const N: usize>(q: &[f64]) -> ([f64; N], [f64; N]) {
    (
        std::array::from_fn(|i| q[i]),
        std::array::from_fn(|i| q[N + i]),
    )
}

/// The requested arclengths sorted ascending, each with its output slot.
pub(crate) fn sorted_samples(samples_mm: &[f64]) -> Vec<(f64, usize)> {
    let mut v: Vec<(f64, usize)> = samples_mm
        .iter()
        .enumerate()
        .map(|(k, &s)| (s.clamp(0.0, f64::MAX), k))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// Build the public shape from a pass, reading values through `re`.
pub(crate) fn shape_from_pass<T: Copy, const N: usize>(
    q: &[f64],
    torsion: Torsion,
    out: &PassOutput<T, N>,
    re: impl Fn(T) -> f64,
) -> Shape {
    let point = |n: &NodeT<T, N>| BackbonePoint {
        s_mm: re(n.s),
        position_mm: Vector3::new(re(n.p[0]), re(n.p[1]), re(n.p[2])),
        rotation: Matrix3::from_fn(|i, j| re(n.r[i][j])),
    };
    let nodes: Vec<BackbonePoint> = out.nodes.iter().map(point).collect();
    let tube_ends_mm = out
        .tube_end_node
        .iter()
        .map(|&k| nodes[k].position_mm)
        .collect();
    let tip_mm = nodes.last().map_or(Vector3::zeros(), |p| p.position_mm);
    Shape {
        q: q.to_vec(),
        torsion,
        tip_mm,
        tube_ends_mm,
        node_psi_rad: out.nodes.iter().flat_map(|n| n.psi.map(&re)).collect(),
        node_dpsi_rad_per_mm: out.nodes.iter().flat_map(|n| n.dpsi.map(&re)).collect(),
        samples: out.samples.iter().map(point).collect(),
        sample_psi_rad: out.samples.iter().flat_map(|n| n.psi.map(&re)).collect(),
        sample_dpsi_rad_per_mm: out.samples.iter().flat_map(|n| n.dpsi.map(&re)).collect(),
        nodes,
    }
}
