//! Backlash in each leg's screw–nut contact: a dead band of width `b` between the motor side
//! (rotor, gear and screw, reflected onto the leg as the mass `M_a/K_a`, eq. 12) and the leg
//! side (the nut, the upper leg and the platform).
//!
//! Two-mass model per leg: the motor side moves at its own rate `u` (the motor turns at
//! `θ̇_m = (2πn/p)·u`, which the back-EMF of eq. 10 and the encoder see), the leg side at
//! `L̇ = JẊ`. The gap `d = L − s` (`s` the nut position the screw sets) stays in `[−b/2, b/2]`.
//! Inside the band no force passes and each side moves on its own; at an end the contact is
//! rigid and inelastic: it passes whatever force `λ` keeps the gap at that end, as long as `λ`
//! pushes (`λ ≥ 0`, extending the leg, at `d = −b/2`; `λ ≤ 0` at `d = +b/2`). A side that
//! closes the gap meets the other in a perfectly inelastic impact, which loses
//! `½·m_eff·(L̇ − u)²` (Carnot), `m_eff = 1/(1/(M_a/K_a) + J_i A⁻¹ J_iᵀ)` with `A` the platform's
//! mass matrix with the other engaged legs' motors (see [`crate::Plant`]).

/// Backlash of each leg (index 0..6). All zero (the default) is a rigid screw–nut contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Backlash {
    /// Width `b` of the dead band along the leg, m; 0 is none.
    pub width_m: [f64; 6],
    /// Which side of the dead band the leg-length sensor measures.
    pub sensor: BacklashSensor,
}

/// Where the leg-length sensor sits relative to the [`Backlash`] dead band.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BacklashSensor {
    /// An encoder on the motor (the default, the paper's): it reads the nut position the screw
    /// sets, `s = L − d − b/2` (zeroed at the start, where `d = −b/2`); the loop is closed on
    /// the motor side of the dead band.
    #[default]
    Motor,
    /// A linear scale on the leg: it reads the leg length `L` itself (the platform side), with
    /// the encoder's resolution; the loop is closed across the dead band.
    Leg,
}

/// A [`Backlash`] value is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("backlash of leg {}: `width_m` must be finite and ≥ 0, got {value}", .leg + 1)]
pub struct BacklashError {
    /// Leg index.
    pub leg: usize,
    /// The value given.
    pub value: f64,
}

impl Backlash {
    /// Whether any leg has backlash.
    pub fn is_on(&self) -> bool {
        self.width_m.iter().any(|&b| b > 0.0)
    }

    /// Checks every width: finite and ≥ 0.
    pub fn validate(&self) -> Result<(), BacklashError> {
        for (leg, &value) in self.width_m.iter().enumerate() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(BacklashError { leg, value });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_leg() {
        let mut b = Backlash::default();
        assert!(b.validate().is_ok() && !b.is_on());
        b.width_m[3] = -1e-4;
        let e = b.validate().unwrap_err();
        assert_eq!(e.leg, 3);
        assert!(e.to_string().contains("leg 4"));
        b.width_m[3] = 1e-4;
        assert!(b.validate().is_ok() && b.is_on());
    }
}
