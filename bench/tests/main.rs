//! Integration tests of `ctr-bench`, in one test binary: scenario files (`scenario`), the
//! operator model (`operator`), camera geometry (`camera`), rendered frames (`render`), and
//! whole bench runs: output rates, phases, tracking, calibration points (`bench_run`).
#![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

mod bench_run;
mod camera;
mod navigation;
mod operator;
mod render;
mod scenario;
