//! `ctr-analyze`: Segments camera images and computes pixel shape errors for CTR sessions.
//!
//! Nothing is built here yet: the subcommands arrive with later issues, and the binary lists
//! none until then.
