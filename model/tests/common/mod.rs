//! Helpers shared by the integration tests: workspace poses for proptest, finite differences,
//! and the effect tests' set-ups ([`effects`]).
#![allow(dead_code)]

pub mod effects;

use proptest::prelude::*;
use stewart_model::{check_stroke, inverse_kinematics, Geometry, Params};

/// Poses around home (±40 mm in x, y; z from 0.21 to 0.30 m; ±0.15 rad), not yet filtered by
/// the stroke.
pub fn pose_strategy() -> impl Strategy<Value = [f64; 6]> {
    (
        -0.04..0.04f64,
        -0.04..0.04f64,
        0.21..0.30f64,
        -0.15..0.15f64,
        -0.15..0.15f64,
        -0.15..0.15f64,
    )
        .prop_map(|(x, y, z, roll, pitch, yaw)| [x, y, z, roll, pitch, yaw])
}

/// Pose rates: ±0.5 m/s, ±2 rad/s.
pub fn rate_strategy() -> impl Strategy<Value = [f64; 6]> {
    (
        -0.5..0.5f64,
        -0.5..0.5f64,
        -0.5..0.5f64,
        -2.0..2.0f64,
        -2.0..2.0f64,
        -2.0..2.0f64,
    )
        .prop_map(|(a, b, c, d, e, f)| [a, b, c, d, e, f])
}

/// Whether every leg is within its stroke at `pose`.
pub fn reachable(params: &Params, pose: &[f64; 6]) -> bool {
    let legs = inverse_kinematics(&Geometry::from_params(params), pose);
    check_stroke(params, &legs.length_m).is_ok()
}

/// `x + s·d`.
pub fn offset(x: &[f64; 6], d: &[f64; 6], s: f64) -> [f64; 6] {
    let mut out = *x;
    for i in 0..6 {
        out[i] += s * d[i];
    }
    out
}

/// Unit vector along coordinate k.
pub fn unit(k: usize) -> [f64; 6] {
    let mut e = [0.0; 6];
    e[k] = 1.0;
    e
}

/// Largest absolute entry of a difference, relative to the largest absolute entry of `reference`
/// (absolute when the reference is all zeros).
pub fn max_rel_diff(value: &[f64], reference: &[f64]) -> f64 {
    let scale = reference.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diff = value
        .iter()
        .zip(reference)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    if scale > 0.0 {
        diff / scale
    } else {
        diff
    }
}

pub fn flatten(m: &[[f64; 6]; 6]) -> Vec<f64> {
    m.iter().flat_map(|r| r.iter().copied()).collect()
}

/// Deterministic uniform numbers (SplitMix64).
pub struct Random(pub u64);

impl Random {
    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        low + (high - low) * (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Six numbers, each uniform within `centre ± half_widths`.
    pub fn six(&mut self, half_widths: [f64; 6], centre: [f64; 6]) -> [f64; 6] {
        std::array::from_fn(|i| centre[i] + self.uniform(-half_widths[i], half_widths[i]))
    }
}
