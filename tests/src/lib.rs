//! Helpers for the end-to-end tests: locating the workspace's binaries.
