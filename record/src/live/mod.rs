//! The live view (`ctr-record session --live`): the session served while it records over the
//! Foxglove WebSocket protocol v1, with the file's channels, schemas and CDR bytes, so that
//! Foxglove shows the cameras, the shapes in 3D and the errors over time as they happen.
//!
//! The protocol pieces are sans I/O and tested byte for byte ([`handshake`], [`frame`],
//! [`protocol`]); [`server`] is the thin socket layer around them.

pub mod frame;
pub mod handshake;
pub mod protocol;
pub mod server;

pub use server::{DEFAULT_ADDR, LiveBinding, LiveChannel, LiveServer, LiveSettings, parse_addr};
