//! `builtin_interfaces/msg/Time` and `std_msgs/msg/Header`.

use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds since the epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds within the second, `0..1e9`.
    pub nanosec: u32,
}

impl Time {
    /// The time `nanos` nanoseconds after the epoch (saturating at `i32::MAX` seconds).
    pub fn from_nanos(nanos: u64) -> Self {
        let sec = (nanos / 1_000_000_000).min(i32::MAX as u64) as i32;
        Self {
            sec,
            nanosec: (nanos % 1_000_000_000) as u32,
        }
    }

    /// Nanoseconds since the epoch (0 for negative times).
    pub fn to_nanos(self) -> u64 {
        if self.sec < 0 {
            return 0;
        }
        self.sec as u64 * 1_000_000_000 + self.nanosec as u64
    }
}

/// `std_msgs/msg/Header`: stamp and coordinate frame.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Acquisition time.
    pub stamp: Time,
    /// Coordinate frame the data is expressed in.
    pub frame_id: String,
}

impl Header {
    /// A header stamped `nanos` after the epoch in `frame_id`.
    pub fn new(nanos: u64, frame_id: &str) -> Self {
        Self {
            stamp: Time::from_nanos(nanos),
            frame_id: frame_id.to_owned(),
        }
    }
}
