//! Integration tests of the `ctr-replay` library, in one test binary: `bag` (the kernel
//! estimator, phases, errors, and a replay of a simulated bench session) and `scenarios` (the
//! bundled scenarios in the tube sets' workspaces, their approaches and obstacles). The tests that run
//! the `ctr-replay` binary are in the workspace's `tests/` crate (`bag`, `fk`, `paths`,
//! `replay_cli`); this test target is also what makes `cargo test --workspace` build that
//! binary.
#![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

mod bag;
mod scenarios;
