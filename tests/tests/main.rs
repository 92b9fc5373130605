//! End-to-end tests of the toolchain's binaries, in one test binary: every test that runs
//! `ctr-record`, `ctr-replay` or `ctr-analyze` lives here. `record` (a simulated session in the
//! reference readers, realtime recordings killed and interrupted), `record_cli` (subcommands,
//! bad inputs), `record_session` (a real session from `LAB.toml`, the NDI tracker a fake on a
//! pseudo-terminal, keys typed as marks), `record_camera` (an MJPEG camera), `record_igtl` (a pyigtl server), `record_ros2` (ROS 2 topics from a Cyclone DDS peer,
//! `probe`, `mark`), `live_view` (the Foxglove live view against a `websockets` viewer), `mutation` (a few hundred damaged copies of a session through the reader, `recover`, the replay and the report), `record_clutch` (the loop's clutch and joint limits between Cyclone DDS peers), `rehearsal` (`ctr-bench serve` recorded with `sample_logs/rehearsal/rehearsal.toml`, replayed and reported), `sample_logs` (each bundled run re-made from its scenario as `sample_logs/regenerate.sh` makes it), `record_lab_report` (a whole lab session over HTTP cameras, DDS and the
//! fake tracker from a bench session's data, replayed and measured), `ndi_client` (the fake NDI tracker against PlusToolkit's ndicapi) and
//! `igtl_peer` (the OpenIGTLink reader on pyigtl's messages);
//! `damaged` (a flipped byte in a bundled session through `info`, the replay, the report and `recover`); `fk`, `paths`, `bag` and `replay_cli` for `ctr-replay`; `analyze_cli` (`segment` and
//! `calibrate`) and `report` for `ctr-analyze`; `python_readers` checks the reference-reader
//! harness itself.
//!
//! The tests share this process and run concurrently: each holds a guard of
//! [`ctr_tests::shared_cpu`], or [`ctr_tests::exclusive_cpu`] when it is timing-sensitive.
//! Scratch directories (`ctr_tests::scratch_dir`) must have names unique across the modules.
#![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

mod analyze_cli;
// The fake NDI Aurora, shared with ctr-record's own tests.
mod bag;
mod damaged;
mod fk;
mod igtl_peer;
mod live_view;
mod mutation;
mod ndi_client;
#[path = "../../record/tests/ndi_fake.rs"]
#[allow(dead_code)]
mod ndi_fake;
mod paths;
mod python_readers;
mod record;
mod record_camera;
mod record_cli;
mod record_clutch;
mod record_control;
mod record_igtl;
mod record_lab_report;
mod record_ros2;
mod record_session;
mod rehearsal;
mod replay_cli;
mod report;
mod ros2_publish;
mod sample_logs;
