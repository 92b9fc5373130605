//! `ctr-replay`: replays logged CTR sessions through the controllers and runs the simulation
//! study. Built: [`fk`], the forward kinematics of joint values read as CSV; [`paths`] and
//! [`study`], the simulation study of Section IV; [`bag`], the replay of a logged session's
//! tip commands through each controller (Section V-B), with the desired shape smoothed by a
//! Gaussian kernel estimator, one replay MCAP per controller and a per-phase summary.
//!
//! ```
//! use ctr_replay::fk::{FkConfig, run_fk};
//! use ctr_robot::TubeSet;
//!
//! let config = FkConfig { tube_set: TubeSet::load("1")?, samples: 3, min_gap_mm: 1.0 };
//! let csv = "l1,l2,l3,a1,a2,a3\n45,35,25,0,0,0\n";
//! let mut out = Vec::new();
//! let summary = run_fk(&config, csv.as_bytes(), "<doc>", &mut out)?;
//! assert_eq!(summary.succeeded, 1);
//! assert!(String::from_utf8(out).unwrap().contains("\"converged\":true"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bag;
pub mod error;
pub mod fk;
pub mod joints_csv;
pub mod paths;
pub mod study;

pub use error::{ReplayError, Result};
