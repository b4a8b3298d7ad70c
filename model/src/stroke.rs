//! The stroke check: every leg length within `[stroke_min_m, stroke_max_m]` of a parameter set.

use crate::params::Params;

/// A leg length outside the stroke.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
/// Messages number legs 1..6, as everywhere users see them; `leg` is the index 0..6.
#[error("leg {} length {length_m:.6} m is outside the stroke [{min_m}, {max_m}] m", .leg + 1)]
pub struct StrokeViolation {
    /// Leg index 0..6.
    pub leg: usize,
    /// Its length, m.
    pub length_m: f64,
    /// Stroke minimum, m.
    pub min_m: f64,
    /// Stroke maximum, m.
    pub max_m: f64,
}

/// Check every leg length against the stroke `[stroke_min_m, stroke_max_m]`.
pub fn check_stroke(params: &Params, lengths_m: &[f64; 6]) -> Result<(), StrokeViolation> {
    let (min_m, max_m) = (params.leg.stroke_min_m, params.leg.stroke_max_m);
    for (leg, &length_m) in lengths_m.iter().enumerate() {
        if !(length_m >= min_m && length_m <= max_m) {
            return Err(StrokeViolation {
                leg,
                length_m,
                min_m,
                max_m,
            });
        }
    }
    Ok(())
}
