//! Integration tests of `ctr-robot`, in one test binary: the kinematics against closed forms,
//! an independent brute-force model and finite differences (`kinematics`; the reference models
//! are in `common`), and the controllers: DLS, the QP steps, Algorithm 1's fallback and the QP
//! shape controller on a curved path (`control`).
#![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

mod common;

mod control;
mod kinematics;
