//! `ctr-bench serve`: the simulated phantom bench behind the lab's real protocols, for a
//! rehearsal without hardware. The stylus is an `OmniState` publisher on DDS, the EM tracker an
//! NDI Aurora on a pseudo-terminal, the cameras MJPEG over HTTP, and the robot a motor node
//! that takes `/ctr/joint_command` over DDS and moves the simulated robot, which the cameras
//! and the tracker then see. `ctr-record session --config rehearsal.toml` records it (and runs
//! the controller in the loop) exactly as it records a lab.
//!
//! [`world`] is the shared state, [`dds`], [`tracker`] and [`cameras`] the devices, [`serve`]
//! runs them, [`rehearsal`] writes the recorder's config for them.

pub mod cameras;
pub mod dds;
pub mod rehearsal;
pub mod serve;
pub mod tracker;
pub mod world;

pub use serve::{Addresses, Progress, serve};
pub use world::World;
