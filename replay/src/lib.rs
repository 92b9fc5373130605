//! `ctr-replay`: replays logged CTR sessions through the controllers and runs the simulation
//! study. Its parts: [`fk`], the forward kinematics of joint values read as CSV; [`paths`] and
//! [`study`], the simulation study of Section IV; [`bag`], the replay of a logged session's
//! tip commands through each controller (Section V-B), with the desired shape smoothed by a
//! Gaussian kernel estimator, one replay MCAP per controller and a per-phase summary. Both the
//! study and the bag replay record each controller step as a [`steps::StepRecord`], summarise
//! with [`stats`] and write their files through [`files`].
//!
//! A *run* is one controller's pass over a sequence of waypoints (the bag's
//! [`bag::run::ControllerRun`], the study's run of a variant over one tip path); [`bag::run_bag`]
//! and [`study::run::run_study`] are the entry points that make them.
//!
//! Feature `render` (default): rendering camera frames and publishing backbones in the bag
//! replay, through the simulated bench (`ctr-bench`); without it the crate does not link the
//! bench.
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
pub mod files;
pub mod fk;
pub mod joints_csv;
pub mod paths;
pub mod stats;
pub mod steps;
pub mod study;

pub use error::{ReplayError, Result};
