//! The controllers of Sections III-IV: the DLS tip controller (eq. 18), the QP shape and tip
//! controllers (eq. 3-16, Clarabel), and Algorithm 1 with its DLS fallback.
//!
//! The QP terms (`f_deploy`, the gap constraints) are written for n tubes; with three tubes
//! they are exactly the paper's.

pub mod algorithm;
pub mod desired;
pub mod dls;
pub mod qp;
pub mod shape_points;

pub use algorithm::{
    AlgorithmSettings, ControllerKind, ControllerSettings, ShapeControl, StepReport,
};
pub use desired::DesiredShape;
pub use dls::{DlsOutcome, DlsSettings, dls_to_target};
pub use qp::{QpController, QpProblem, QpSettings, QpStatus, QpStep};
pub use shape_points::ShapePoints;
