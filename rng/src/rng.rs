//! A small seeded pseudo-random generator, xoshiro256++ (Blackman & Vigna) seeded through
//! splitmix64, with independent streams so that parallel work (one stream per path, per
//! workspace chunk, per camera frame) is reproducible whatever the thread count. No external
//! crate.
//!
//! ```
//! use ctr_rng::Rng;
//! let mut a = Rng::new(42, 7);
//! let mut b = Rng::new(42, 7);
//! assert_eq!(a.next_u64(), b.next_u64());
//! let x = a.range(-1.0, 1.0);
//! assert!((-1.0..1.0).contains(&x));
//! ```

/// `2^64 / phi`, the splitmix64 increment.
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;
/// A key that separates the stream number from the seed before mixing.
const STREAM_KEY: u64 = 0xD1B5_4A32_D192_ED03;

/// The splitmix64 finaliser (a bijection on `u64`).
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One splitmix64 step: advances `state` and returns the next output.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(GOLDEN_GAMMA);
    mix64(*state)
}

/// A xoshiro256++ generator. Not cryptographic; for reproducible simulation only.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// The generator for stream `stream` of seed `seed`. Different `(seed, stream)` pairs give
    /// unrelated sequences (the pair is hashed through splitmix64 into the 256-bit state).
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut sm = mix64(seed) ^ mix64(stream ^ STREAM_KEY).rotate_left(29);
        let mut s = [0u64; 4];
        for x in &mut s {
            *x = splitmix64(&mut sm);
        }
        if s == [0; 4] {
            // The all-zero state is a fixed point of xoshiro; splitmix64 practically never
            // produces it, but never let it through.
            s[0] = GOLDEN_GAMMA;
        }
        Self { s }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform value in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform value in `[lo, hi)` (`lo` itself when `lo == hi`).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A standard normal value (mean 0, variance 1), by the Box-Muller transform (one uniform
    /// pair per value; the second value of the pair is not cached, so the stream stays simple).
    pub fn normal(&mut self) -> f64 {
        // 1 - uniform() is in (0, 1], so the logarithm is finite.
        let r = (-2.0 * (1.0 - self.uniform()).ln()).sqrt();
        r * (std::f64::consts::TAU * self.uniform()).cos()
    }

    /// A normal value with mean `mean` and standard deviation `sigma`.
    pub fn gaussian(&mut self, mean: f64, sigma: f64) -> f64 {
        mean + sigma * self.normal()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_and_stream_repeat() {
        let mut a = Rng::new(1, 2);
        let mut b = Rng::new(1, 2);
        for _ in 0..1000 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn different_streams_and_seeds_differ() {
        let first = |seed, stream| {
            let mut r = Rng::new(seed, stream);
            [r.next_u64(), r.next_u64(), r.next_u64()]
        };
        let base = first(5, 0);
        assert_ne!(base, first(5, 1));
        assert_ne!(base, first(6, 0));
        assert_ne!(first(0, 1), first(1, 0));
        // Many streams of one seed: no repeated first output.
        let mut seen: Vec<u64> = (0..1000).map(|k| first(9, k)[0]).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 1000);
    }

    #[test]
    fn reference_output_of_xoshiro256pp() {
        // xoshiro256++ from the state s = [1, 2, 3, 4]: the reference implementation's first
        // outputs.
        let mut r = Rng { s: [1, 2, 3, 4] };
        assert_eq!(r.next_u64(), 41_943_041);
        assert_eq!(r.next_u64(), 58_720_359);
        assert_eq!(r.next_u64(), 3_588_806_011_781_223);
    }

    #[test]
    fn uniform_is_in_range_with_mean_and_variance_of_u01() {
        let mut r = Rng::new(123, 0);
        let n = 200_000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let x = r.uniform();
            assert!((0.0..1.0).contains(&x));
            sum += x;
            sum2 += x * x;
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "variance {var}");
    }

    #[test]
    fn range_maps_onto_the_interval() {
        let mut r = Rng::new(8, 3);
        for _ in 0..10_000 {
            let x = r.range(0.8, 1.0);
            assert!((0.8..1.0).contains(&x));
        }
        assert_eq!(r.range(2.5, 2.5), 2.5);
    }

    #[test]
    fn normal_has_zero_mean_and_unit_variance() {
        let mut r = Rng::new(77, 1);
        let n = 200_000;
        let (mut sum, mut sum2, mut beyond3) = (0.0, 0.0, 0);
        for _ in 0..n {
            let x = r.normal();
            assert!(x.is_finite());
            sum += x;
            sum2 += x * x;
            if x.abs() > 3.0 {
                beyond3 += 1;
            }
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "variance {var}");
        // P(|x| > 3) = 0.27 %.
        assert!((300..800).contains(&beyond3), "{beyond3} beyond 3 sigma");
        assert!((r.gaussian(5.0, 0.0) - 5.0).abs() < 1e-12);
    }
}
