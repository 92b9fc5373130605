//! The reader's QoS, chosen from what the topic's publishers offer, as `ros2 bag record` does:
//! reliable only if every publisher is reliable (a reliable reader does not match a
//! best-effort writer), transient-local only if every publisher keeps its history for late
//! joiners (then the recording gets what was published before it started).

/// What one publisher offers (the part of its QoS that decides matching).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Offered {
    /// `RELIABLE` (else `BEST_EFFORT`).
    pub reliable: bool,
    /// `TRANSIENT_LOCAL` or stronger (else `VOLATILE`).
    pub transient_local: bool,
}

/// The QoS a source's reader asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReaderQos {
    /// Ask for reliable delivery (every sample, resent when lost).
    pub reliable: bool,
    /// Ask for the history published before the reader joined.
    pub transient_local: bool,
    /// Samples kept per reader before the oldest unread one is replaced.
    pub depth: i32,
}

impl ReaderQos {
    /// Samples a reader keeps: 4 s of a 1 kHz stylus, so a stalled writer thread loses none.
    pub const DEPTH: i32 = 4096;

    /// The strongest QoS every publisher in `offers` matches; `None` when there is none.
    pub fn matching(offers: &[Offered]) -> Option<Self> {
        if offers.is_empty() {
            return None;
        }
        Some(Self {
            reliable: offers.iter().all(|o| o.reliable),
            transient_local: offers.iter().all(|o| o.transient_local),
            depth: Self::DEPTH,
        })
    }

    /// `reliable`/`best-effort` and `transient-local`/`volatile`, for messages.
    pub fn describe(&self) -> String {
        format!(
            "{}, {}",
            if self.reliable {
                "reliable"
            } else {
                "best-effort"
            },
            if self.transient_local {
                "transient-local"
            } else {
                "volatile"
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RELIABLE: Offered = Offered {
        reliable: true,
        transient_local: false,
    };
    const BEST_EFFORT: Offered = Offered {
        reliable: false,
        transient_local: false,
    };
    const LATCHED: Offered = Offered {
        reliable: true,
        transient_local: true,
    };

    #[test]
    fn the_reader_matches_every_publisher() {
        assert_eq!(ReaderQos::matching(&[]), None);
        let q = ReaderQos::matching(&[RELIABLE]).unwrap();
        assert!(q.reliable && !q.transient_local);
        // One best-effort publisher makes the reader best-effort, else it would not match.
        let q = ReaderQos::matching(&[RELIABLE, BEST_EFFORT]).unwrap();
        assert!(!q.reliable);
        let q = ReaderQos::matching(&[LATCHED]).unwrap();
        assert!(q.reliable && q.transient_local);
        assert_eq!(q.describe(), "reliable, transient-local");
        let q = ReaderQos::matching(&[LATCHED, RELIABLE]).unwrap();
        assert!(q.reliable && !q.transient_local);
        assert_eq!(q.describe(), "reliable, volatile");
    }
}
