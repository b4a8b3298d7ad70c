//! Helpers shared by the host tests: a small deterministic random source and reachable poses.
#![allow(dead_code)]

/// xorshift64*: deterministic, good enough to spread test poses.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// Uniform in [−1, 1).
    pub fn signed_unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        bits as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// A pose within the default platform's workspace: ±30 mm in x, y, 0.22–0.30 m in z, ±0.15 rad.
pub fn random_pose(rng: &mut Rng) -> [f64; 6] {
    [
        0.03 * rng.signed_unit(),
        0.03 * rng.signed_unit(),
        0.26 + 0.04 * rng.signed_unit(),
        0.15 * rng.signed_unit(),
        0.15 * rng.signed_unit(),
        0.15 * rng.signed_unit(),
    ]
}
