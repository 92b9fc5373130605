//! Clocks that stamp messages: the host's wall clock for real devices and `--realtime` runs,
//! or the simulation's own time when the bench runs as fast as it can.
//!
//! Device time becomes a message's `publish_time`; the clock gives its `log_time` (when the
//! recorder received it).

use std::time::{Instant, SystemTime, UNIX_EPOCH};

/// Nanoseconds since the Unix epoch now, from the system clock (0 if the clock is before 1970).
pub fn system_now_nanos() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// Maps a device's own clock onto the host's: the offset between the two is taken at the first
/// stamp and kept (once per connection), so the device's spacing of its stamps is preserved.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct DeviceOffset(Option<i128>);

impl DeviceOffset {
    /// `device_nanos` on the host clock, anchoring at `host_nanos` the first time.
    pub fn map(&mut self, device_nanos: u64, host_nanos: u64) -> u64 {
        let offset = *self
            .0
            .get_or_insert(i128::from(host_nanos) - i128::from(device_nanos));
        u64::try_from((i128::from(device_nanos) + offset).max(0)).unwrap_or(host_nanos)
    }
}

/// How log times are assigned.
#[derive(Clone, Debug)]
pub enum Clock {
    /// The host clock: wall time anchored once, advanced by a monotonic clock (so log times
    /// never run backwards even if the system clock is adjusted).
    Wall {
        /// Wall time at `anchor` (ns since the epoch).
        epoch_nanos: u64,
        /// The monotonic instant matching `epoch_nanos`.
        anchor: Instant,
    },
    /// Simulated time: the log time is the publish time plus a fixed transport latency.
    Simulated {
        /// Added to the publish time (ns).
        latency_nanos: u64,
    },
}

impl Clock {
    /// The host clock, anchored now.
    pub fn wall() -> Self {
        Self::Wall {
            epoch_nanos: system_now_nanos(),
            anchor: Instant::now(),
        }
    }

    /// Simulated time with a 0.2 ms transport latency.
    pub fn simulated() -> Self {
        Self::Simulated {
            latency_nanos: 200_000,
        }
    }

    /// The log time for a message published (device time) at `publish_time_nanos`.
    pub fn log_time(&self, publish_time_nanos: u64) -> u64 {
        match self {
            Self::Wall {
                epoch_nanos,
                anchor,
            } => epoch_nanos + anchor.elapsed().as_nanos() as u64,
            Self::Simulated { latency_nanos } => publish_time_nanos + latency_nanos,
        }
    }

    /// `"wall"` or `"simulated"`, as recorded in the session metadata.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Wall { .. } => "wall",
            Self::Simulated { .. } => "simulated",
        }
    }
}

#[cfg(test)]
mod device_offset_tests {
    use super::*;

    #[test]
    fn a_device_clock_is_anchored_once() {
        let mut map = DeviceOffset::default();
        assert_eq!(map.map(10, 1000), 1000);
        assert_eq!(map.map(15, 2000), 1005);
    }
}
