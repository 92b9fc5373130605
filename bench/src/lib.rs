//! `ctr-bench`: Simulated phantom bench: operator, EM tracker, cameras and robot renderer. Filled by later issues.
