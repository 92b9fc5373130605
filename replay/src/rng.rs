//! The seeded generator of the simulation study and the replays: the bench's xoshiro256++ with
//! independent streams (`ctr_bench::rng`), re-exported so that path k depends only on (seed, k)
//! as before.
//!
//! ```
//! use ctr_replay::rng::Rng;
//! let mut a = Rng::new(7, 3);
//! let mut b = Rng::new(7, 3);
//! assert_eq!(a.next_u64(), b.next_u64());
//! ```

pub use ctr_bench::rng::Rng;
