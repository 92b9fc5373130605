//! The per-source message queue: bounded by bytes, between a source's thread and the writer.
//!
//! A full queue either blocks the source (simulated devices, which can wait) or drops the new
//! message and counts it (real devices, which cannot). Nothing is dropped silently: every drop
//! is counted per channel and ends up in the file's `recording_stats` metadata.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Duration;

/// One encoded message waiting to be written.
#[derive(Debug, Clone)]
pub struct Encoded {
    /// Global channel index (position in the recorder's channel list).
    pub channel: usize,
    /// When the device produced it (ns since the epoch).
    pub publish_time_nanos: u64,
    /// When the recorder received it (ns since the epoch).
    pub log_time_nanos: u64,
    /// CDR bytes with the encapsulation header.
    pub data: Vec<u8>,
}

/// What a full queue does with a new message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overflow {
    /// Wait until the writer has made room.
    Block,
    /// Drop the new message and count it.
    DropNewest,
}

/// Per-channel counters, shared by the sources, the writer and the status display.
#[derive(Debug, Default)]
pub struct ChannelCounters {
    /// Messages accepted into a queue.
    pub queued: AtomicU64,
    /// Messages written to the file.
    pub written: AtomicU64,
    /// Bytes written (message payloads).
    pub bytes: AtomicU64,
    /// Messages dropped because the queue was full.
    pub dropped: AtomicU64,
}

#[derive(Debug, Default)]
struct State {
    items: VecDeque<Encoded>,
    bytes: usize,
    closed: bool,
}

/// Wakes the writer when any queue has data.
#[derive(Debug, Default)]
pub struct Doorbell {
    rung: Mutex<bool>,
    cond: Condvar,
}

impl Doorbell {
    /// Note that data is available.
    pub fn ring(&self) {
        let mut rung = lock(&self.rung);
        *rung = true;
        self.cond.notify_one();
    }

    /// Wait until rung or `timeout` passes; clears the bell.
    pub fn wait(&self, timeout: Duration) {
        let mut rung = lock(&self.rung);
        if !*rung {
            rung = match self.cond.wait_timeout(rung, timeout) {
                Ok((g, _)) => g,
                Err(poisoned) => poisoned.into_inner().0,
            };
        }
        *rung = false;
    }
}

/// A bounded queue owned by one source.
#[derive(Debug)]
pub struct Queue {
    state: Mutex<State>,
    room: Condvar,
    capacity_bytes: usize,
    overflow: Overflow,
    doorbell: Arc<Doorbell>,
}

/// Lock a mutex, taking the data even if a panicking thread poisoned it (the queue's state
/// stays consistent: every update is a single push or pop).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Queue {
    /// A queue holding at most `capacity_bytes` of payload (at least one message always fits).
    pub fn new(capacity_bytes: usize, overflow: Overflow, doorbell: Arc<Doorbell>) -> Self {
        Self {
            state: Mutex::new(State::default()),
            room: Condvar::new(),
            capacity_bytes,
            overflow,
            doorbell,
        }
    }

    /// Enqueue `msg`; returns false if it was dropped (the caller counts it).
    pub fn push(&self, msg: Encoded) -> bool {
        let len = msg.data.len();
        let mut st = lock(&self.state);
        loop {
            let fits = st.items.is_empty() || st.bytes + len <= self.capacity_bytes;
            if fits || st.closed {
                break;
            }
            match self.overflow {
                Overflow::DropNewest => return false,
                Overflow::Block => {
                    st = match self.room.wait_timeout(st, Duration::from_millis(50)) {
                        Ok((g, _)) => g,
                        Err(p) => p.into_inner().0,
                    };
                }
            }
        }
        st.bytes += len;
        st.items.push_back(msg);
        drop(st);
        self.doorbell.ring();
        true
    }

    /// Take everything queued so far (in order) into `out`.
    pub fn drain_into(&self, out: &mut Vec<Encoded>) {
        let mut st = lock(&self.state);
        if st.items.is_empty() {
            return;
        }
        out.extend(st.items.drain(..));
        st.bytes = 0;
        drop(st);
        self.room.notify_all();
    }

    /// Mark the source finished: no more pushes will block.
    pub fn close(&self) {
        lock(&self.state).closed = true;
        self.room.notify_all();
        self.doorbell.ring();
    }

    /// Whether the source finished and everything it queued was taken.
    pub fn is_done(&self) -> bool {
        let st = lock(&self.state);
        st.closed && st.items.is_empty()
    }

    /// Bytes waiting.
    pub fn queued_bytes(&self) -> usize {
        lock(&self.state).bytes
    }
}

/// Add one to a counter.
pub(crate) fn bump(c: &AtomicU64, by: u64) {
    c.fetch_add(by, Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(n: usize) -> Encoded {
        Encoded {
            channel: 0,
            publish_time_nanos: 0,
            log_time_nanos: 0,
            data: vec![0; n],
        }
    }

    #[test]
    fn drop_newest_refuses_past_capacity_and_keeps_order() {
        let q = Queue::new(100, Overflow::DropNewest, Arc::default());
        assert!(q.push(msg(60)));
        assert!(!q.push(msg(60)));
        assert!(q.push(msg(40)));
        let mut out = Vec::new();
        q.drain_into(&mut out);
        assert_eq!(
            out.iter().map(|m| m.data.len()).collect::<Vec<_>>(),
            vec![60, 40]
        );
        assert!(q.push(msg(60)));
    }

    #[test]
    fn an_oversized_message_fits_an_empty_queue() {
        let q = Queue::new(10, Overflow::DropNewest, Arc::default());
        assert!(q.push(msg(1000)));
        assert!(!q.push(msg(1)));
    }

    #[test]
    fn block_waits_for_the_writer() {
        let q = Arc::new(Queue::new(100, Overflow::Block, Arc::default()));
        assert!(q.push(msg(80)));
        let q2 = Arc::clone(&q);
        let t = std::thread::spawn(move || q2.push(msg(80)));
        std::thread::sleep(Duration::from_millis(20));
        let mut out = Vec::new();
        q.drain_into(&mut out);
        assert!(t.join().unwrap());
        q.drain_into(&mut out);
        assert_eq!(out.len(), 2);
    }
}
