//! `ctr-record`: Records teleoperated CTR sessions into MCAP.
//!
//! Nothing is built here yet: the subcommands arrive with later issues, and the binary lists
//! none until then.
