//! Random B-spline tip paths (Section IV-A of the paper, with conventions.md "Random B-spline
//! paths"): the robot's tip workspace ([`workspace`], its bounds pushed out by [`refine`]) and
//! how its estimate settles with the sample count ([`convergence`], drawn by [`plot`]), the smoothing cubic spline of eq. (17)
//! ([`spline`]), and the drawing and discretisation of the paths ([`generate`]).
//!
//! ```
//! use ctr_replay::paths::{PathSettings, Workspace, WorkspaceSettings, generate_paths};
//! use ctr_robot::{JointLimits, KinematicsSettings, Model, TubeSet};
//!
//! let tube_set = TubeSet::load("1")?;
//! let limits = JointLimits::new(&tube_set);
//! let ws_settings = WorkspaceSettings { samples: 50_000, refine_steps: 60, ..Default::default() };
//! let workspace = Workspace::compute(&tube_set, &limits, &ws_settings)?;
//! let model = Model::new(tube_set, KinematicsSettings::default())?;
//! let paths = generate_paths(&model, &workspace, &PathSettings::default(), 42, 2)?;
//! assert_eq!(paths.len(), 2);
//! assert!(paths[0].waypoints_mm.iter().all(|&w| workspace.contains(w)));
//! # Ok::<(), ctr_replay::ReplayError>(())
//! ```

pub mod convergence;
pub mod generate;
pub mod plot;
pub mod refine;
pub mod spline;
pub mod workspace;

pub use generate::{PathSettings, TipPath, generate_path, generate_paths, start_tip_mm};
pub use spline::SmoothingSpline;
pub use workspace::{SPARSE_BIN_TIPS, Workspace, WorkspaceSettings, default_cache_dir};
