//! A fixed, hand-written PRNG so that the same `seed:` gives the same bytes on every machine
//! and every build: SplitMix64 expands the seed, xoshiro256** draws the numbers
//! (Blackman & Vigna, public-domain reference algorithms, written here from their definition).

/// One SplitMix64 step: advances `state` and returns the next output.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Independent streams of one seed (so adding a fault does not change another's numbers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    SensorNoise = 1,
    Link = 2,
    SweepDraws = 3,
    VariantSeed = 4,
}

/// xoshiro256**: 256 bits of state, period 2²⁵⁶ − 1.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// The generator for `stream` of `seed`.
    pub fn new(seed: u64, stream: Stream) -> Rng {
        let mut state = seed ^ (stream as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93);
        Rng {
            s: std::array::from_fn(|_| splitmix64(&mut state)),
        }
    }

    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in `0..n` (n > 0), by rejection (no modulo bias).
    pub fn below(&mut self, n: u64) -> u64 {
        let zone = u64::MAX - (u64::MAX % n);
        loop {
            let x = self.next_u64();
            if x < zone {
                return x % n;
            }
        }
    }

    /// Standard normal N(0, 1) by the Box–Muller transform.
    pub fn standard_normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]: ln is finite
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// A seed derived from `seed` for item `index` (the fault seed of random sweep variant `index`).
pub fn derived_seed(seed: u64, index: u64) -> u64 {
    let mut state = seed ^ index.wrapping_mul(0xA076_1D64_78BD_642F);
    splitmix64(&mut state) ^ Rng::new(seed, Stream::VariantSeed).next_u64()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // First outputs of the reference splitmix64.c for seed 0 (widely published).
        let mut state = 0u64;
        assert_eq!(splitmix64(&mut state), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(&mut state), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn uniform_and_normal_have_the_right_moments() {
        let mut rng = Rng::new(7, Stream::SensorNoise);
        let n = 200_000;
        let (mut sum_u, mut sum_z, mut sum_z2) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let u = rng.uniform();
            assert!((0.0..1.0).contains(&u));
            sum_u += u;
            let z = rng.standard_normal();
            sum_z += z;
            sum_z2 += z * z;
        }
        let n = n as f64;
        // Standard errors: 0.29/√n for the uniform mean, 1/√n and √2/√n for the normal.
        assert!((sum_u / n - 0.5).abs() < 5.0 * 0.29 / n.sqrt());
        assert!((sum_z / n).abs() < 5.0 / n.sqrt());
        assert!((sum_z2 / n - 1.0).abs() < 5.0 * 2f64.sqrt() / n.sqrt());
    }

    #[test]
    fn streams_and_seeds_are_independent_and_repeatable() {
        let draw = |seed, stream| {
            let mut r = Rng::new(seed, stream);
            [r.next_u64(), r.next_u64()]
        };
        assert_eq!(draw(1, Stream::Link), draw(1, Stream::Link));
        assert_ne!(draw(1, Stream::Link), draw(2, Stream::Link));
        assert_ne!(draw(1, Stream::Link), draw(1, Stream::SensorNoise));
        let mut r = Rng::new(3, Stream::Link);
        let mut seen = [0u32; 6];
        for _ in 0..6000 {
            seen[r.below(6) as usize] += 1;
        }
        assert!(seen.iter().all(|&c| (800..1200).contains(&c)), "{seen:?}");
        assert_ne!(derived_seed(5, 0), derived_seed(5, 1));
    }
}
