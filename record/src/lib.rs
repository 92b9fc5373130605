//! `ctr-record`: records teleoperated CTR sessions into MCAP files that ROS 2 tools and
//! Foxglove open as they are.
//!
//! Devices implement [`Source`]; the [`Recorder`] runs each on its own thread with a bounded
//! queue, stamps log times with a [`Clock`], writes on the calling thread, closes a chunk at
//! least every second and finishes the file cleanly on SIGINT/SIGTERM. [`SimSession`] drives
//! the simulated phantom bench (`ctr_bench`) through the same pipeline.
//!
//! ```no_run
//! use ctr_record::{SimSession, SimRequest, StopSignal};
//! let session = SimSession::new(SimRequest {
//!     scenario: "sample_logs/scenarios/target1.toml".into(),
//!     out: "/tmp/target1.mcap".into(),
//!     ..SimRequest::default()
//! })?;
//! let report = session.run(&StopSignal::new(), |_snapshot, _session_s| {})?;
//! println!("{} messages", report.snapshot.channels.iter().map(|c| c.written).sum::<u64>());
//! # Ok::<(), ctr_record::RecordError>(())
//! ```

pub mod camera;
pub mod clock;
pub mod control;
pub mod error;
pub mod igtl;
pub mod lab;
pub mod lab_control;
pub mod lab_session;
pub mod live;
pub mod marks;
pub mod ndi;
mod net;
pub mod pipeline;
pub mod probe;
pub mod queue;
pub mod ros2;
pub mod session;
pub mod signals;
pub mod sim;
pub mod source;
pub mod status;
pub mod synthetic;

pub use clock::Clock;
pub use error::{RecordError, Result};
pub use lab_session::{LabRequest, LabSession};
pub use pipeline::{PipelineSettings, Recorder, RecordingReport, Snapshot};
pub use queue::Overflow;
pub use session::{SimRequest, SimSession};
pub use source::{ChannelSpec, FaultCounts, Publisher, Source, StopSignal};
