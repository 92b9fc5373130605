//! Integration tests of `ctr-formats`, in one test binary: CDR round trips of every message
//! struct and the dynamic decoder (`cdr`), the `.msg` parser on hand-written schemas
//! (`dynamic`), writer-to-reader round trips in memory and on disk (`roundtrip`), and truncated
//! and corrupted files: no panics, what was lost reported, `recover` keeping a per-channel
//! prefix (`truncation`, `corruption`); session events added to a copy (`mark`). `common` holds the sample of every message struct and
//! the session files the file tests cut and corrupt.
#![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

mod common;

mod cdr;
mod corruption;
mod dynamic;
mod mark;
mod roundtrip;
mod truncation;
