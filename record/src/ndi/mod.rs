//! The NDI Combined API (Aurora, Polaris) over a serial line, as NDI's API guide gives it and
//! the open-source clients speak it (PlusToolkit's ndicapi, scikit-surgerynditracker).
//!
//! Without I/O: the CRC ([`crc`]), commands as bytes ([`command`]), replies from bytes
//! ([`reply`]; the tracking data in [`tracking`]). Over a [`Transport`]: the tracker's
//! start-up, polling and shutdown ([`tracker`]). The transport of a session is a serial port
//! ([`serial`]), and the recording source wraps it all ([`source`]).

pub mod command;
pub mod crc;
pub mod reply;
pub mod serial;
pub mod source;
pub mod tracker;
pub mod tracking;

pub use command::{Baud, Command};
pub use reply::ToolInfo;
pub use serial::SerialPort;
pub use source::{NdiConfig, NdiSource, Registration};
pub use tracker::{Faults, NdiError, ReplyChoice, ReplyMode, Tracker, TrackerSettings, Transport};
pub use tracking::{HandleReading, HandleState, TrackingFrame};
