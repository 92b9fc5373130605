//! `ctr-robot`: concentric tube robots — tube sets and their files, the torsionally compliant
//! kinematics (Xu et al., RA-L 2024, eq. 1-2, with `shared/reference/conventions.md`), tip and
//! backbone Jacobians, joint limits, the controllers (DLS, QP shape and tip, Algorithm 1) with
//! their keys, names and colours ([`ControllerKind`]), the shape error reduction ratio, and
//! the conversions of all these to session messages ([`msgs`]).
//!
//! ```
//! use ctr_robot::{JointLimits, Model, TubeSet};
//!
//! let tube_set = TubeSet::load("1")?;
//! let limits = JointLimits::new(&tube_set);
//! let model = Model::new(tube_set, Default::default())?;
//! let q = [45.0, 35.0, 25.0, 0.3, -0.2, 0.1];
//! limits.check(&q)?;
//! let (shape, jac) = model.shape_with_jacobians(&q, None, &[10.0, 20.0])?;
//! assert!(shape.converged());
//! println!("tip {:?} mm, d tip / d l1 = {:?}", shape.tip_mm, jac.tip.column(0));
//! # Ok::<(), ctr_robot::RobotError>(())
//! ```

pub mod control;
pub mod error;
pub mod kinematics;
pub mod lie;
pub mod limits;
pub mod msgs;
pub mod reduction;
pub mod scalar;
pub mod toml_errors;
pub mod tube_set;

pub use control::{ControllerKind, ControllerSettings, ShapeControl, StepReport};
pub use error::{Result, RobotError};
pub use kinematics::{
    BackbonePoint, JacobianMethod, KinematicsSettings, Model, Shape, ShapeJacobians, SolveStatus,
    Torsion,
};
pub use limits::JointLimits;
pub use reduction::reduction_pct;
pub use tube_set::{Tube, TubeSet};
