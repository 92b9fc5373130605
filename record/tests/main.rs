//! Integration tests of the `ctr-record` library, in one test binary: the recording pipeline
//! with synthetic sources (`pipeline`), `LAB.toml` (`lab`), the NDI tracker against a fake Aurora (`ndi`,
//! `ndi_fake`), also behind a pseudo-terminal (`ndi_pty`) and as a
//! recording source (`ndi_source`); the ROS 2 source over a scripted bus (`ros2_source`); the MJPEG camera source against an
//! HTTP server of ours (`camera`). The tests that run the `ctr-record` binary are in the
//! workspace's `tests/` crate (`record`, `record_cli`); this test target is also what makes
//! `cargo test --workspace` build that binary.
#![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

mod camera;
mod lab;
mod live_control;
mod ndi;
#[allow(dead_code)] // ctr-bench serve uses more of the fake than these tests.
mod ndi_fake;
mod ndi_pty;
mod ndi_source;
mod pipeline;
mod ros2_source;
mod v4l2_source;
