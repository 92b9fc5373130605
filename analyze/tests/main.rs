//! Integration tests of the `ctr-analyze` library, in one test binary: segmentation of frames
//! rendered by the simulated bench (`segment`; the frames, backgrounds and true centerlines are
//! made in `common`), the hard frames that reproduce real photographs' failures (`common/hard.rs`,
//! checked in `hard_cases`), a recorded session segmented and its cameras calibrated
//! (`session`), and the report on the bundled runs (`report`). The tests that run the `ctr-analyze` binary are
//! in the workspace's `tests/` crate (`analyze_cli`, `report`); this test target is also what
//! makes `cargo test --workspace` build that binary.
#![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

mod common;
#[path = "common/hard.rs"]
mod hard;

mod hard_cases;
mod report;
mod segment;
mod session;
