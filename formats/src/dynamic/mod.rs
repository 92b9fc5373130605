//! The dynamic decoder: message definitions parsed from `.msg` text (the concatenated
//! `ros2msg` form MCAP files carry) drive a CDR decoder that yields a [`Value`] tree, so any
//! channel with a `ros2msg` schema can be inspected without a Rust struct for its type.

mod decode;
pub mod parse;
mod value;

pub use decode::{DecodeError, MsgSchema};
pub use parse::{ArrayKind, BaseType, Field, MessageDefinition};
pub use value::Value;
