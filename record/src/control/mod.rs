//! The controller in the loop of a live session (issue 16, being built): the parts without
//! I/O so far. [`teleop`] turns stylus positions into tip commands (rotation, scales, clutch,
//! a stalled stream held); [`safety`] checks each joint command against the tube set's limits
//! and per-joint speed limits before it may be sent; [`live`] is one step of the loop, the
//! controller between the two, giving the messages the bench writes; [`source`] runs it as a
//! recording source at its rate, sending each joint command through a `CommandSink`.

pub mod live;
pub mod safety;
pub mod source;
pub mod teleop;

pub use live::{LiveController, LiveSettings, LiveStep};
pub use source::{ControlSource, StylusTap};

pub use safety::{Checked, Safety};
pub use teleop::{Hold, Teleop, TeleopSettings, TipCommand};
