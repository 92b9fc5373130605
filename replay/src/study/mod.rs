//! The paper's simulation study (Section IV): every controller on the same random B-spline
//! tip paths, the metrics, Table II and Figures 4-6.

pub mod command;
pub mod output;
pub mod plots;
pub mod records;
pub mod run;
