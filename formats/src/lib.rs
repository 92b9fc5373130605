//! `ctr-formats`: MCAP message types and I/O for CTR shape-control sessions. Filled by later issues.
