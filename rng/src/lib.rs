//! `ctr-rng`: what makes the toolchain's random and hashed numbers reproducible, in one place:
//! [`Rng`], a seeded xoshiro256++ with independent streams (path k of a study depends only on
//! the seed and k, a camera's noise only on its seed), and [`fnv1a64`] / [`Fnv1a`], the
//! FNV-1a hash that turns names and file contents into seeds and cache keys that stay the same
//! across Rust versions (unlike `DefaultHasher`).
//!
//! The simulation study (`ctr-replay paths`), the simulated bench and the tests use it; it has
//! no dependencies.

mod hash;
pub mod rng;

pub use hash::{Fnv1a, fnv1a64};
pub use rng::Rng;
