//! The motor driver between the commanded voltages and the motor terminals: an H-bridge with
//! a PWM duty of finite resolution and a current limit enforced as a current controller would.
//!
//! PWM: the bridge applies `V = sign(V_cmd)·(n/2^N)·V_supply` with `n = round(|V_cmd|/V_supply·2^N)`
//! (a timer's compare count of an `N`-bit period, rounded to the nearest count, ties away from
//! zero), once per controller period.
//!
//! Current limit: within each exponential plant step (eq. 8's closed form for a constant
//! back-EMF, `I(t) = I_ss + (I₀ − I_ss)·e^{−tR/L}`) the current moves monotonically from `I₀`
//! to `I⁺`, so `|I| ≤ I_max` over the whole step iff `|I₀| ≤ I_max` and `|I⁺| ≤ I_max`. A leg
//! whose end-of-step current would pass the limit gets instead the steady current
//! `I_ss = (±I_max − I₀·e^{−hR/L})/(1 − e^{−hR/L})`, i.e. `I⁺ = ±I_max` exactly, and the
//! voltage that produces it, `V = R·I_ss + K_b(2πn/p)·L̇⁺`. See [`crate::Plant`].

/// The driver of each leg (index 0..6). All zero (the default) is the ideal bridge: the
/// commanded voltage clipped to ±supply.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Driver {
    /// Current limit `I_max`, A; 0 is none.
    pub current_limit_a: [f64; 6],
    /// PWM resolution `N`, bits (1..=16); 0 is a continuous duty.
    pub pwm_bits: [u32; 6],
}

/// A [`Driver`] value is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("driver of leg {}: `{field}` must be {requirement}, got {value}", .leg + 1)]
pub struct DriverError {
    /// Leg index.
    pub leg: usize,
    /// The field (`current_limit_a`, `pwm_bits`).
    pub field: &'static str,
    /// What it must be.
    pub requirement: &'static str,
    /// The value given.
    pub value: f64,
}

/// The finest PWM resolution accepted, bits.
pub const MAX_PWM_BITS: u32 = 16;

impl Driver {
    /// Whether any leg has a current limit.
    pub fn limits_current(&self) -> bool {
        self.current_limit_a.iter().any(|&i| i > 0.0)
    }

    /// Whether any leg quantises its duty.
    pub fn quantises(&self) -> bool {
        self.pwm_bits.iter().any(|&b| b > 0)
    }

    /// Checks every leg: `I_max` finite and ≥ 0, `N ≤ 16`.
    pub fn validate(&self) -> Result<(), DriverError> {
        for leg in 0..6 {
            let i = self.current_limit_a[leg];
            if !(i.is_finite() && i >= 0.0) {
                return Err(DriverError {
                    leg,
                    field: "current_limit_a",
                    requirement: "finite and ≥ 0",
                    value: i,
                });
            }
            if self.pwm_bits[leg] > MAX_PWM_BITS {
                return Err(DriverError {
                    leg,
                    field: "pwm_bits",
                    requirement: "at most 16",
                    value: f64::from(self.pwm_bits[leg]),
                });
            }
        }
        Ok(())
    }

    /// The voltage leg `leg`'s bridge applies for `voltage_v` (already within ±`supply_v`):
    /// on the grid `supply_v·n/2^N` with the count rounded to nearest, or unchanged for `N = 0`.
    pub fn pwm_voltage_v(&self, leg: usize, voltage_v: f64, supply_v: f64) -> f64 {
        let bits = self.pwm_bits[leg];
        if bits == 0 {
            return voltage_v;
        }
        let counts = f64::from(1u32 << bits);
        let count = (voltage_v.abs() / supply_v * counts).round().min(counts);
        voltage_v.signum() * count / counts * supply_v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pwm_rounds_to_the_nearest_count() {
        let mut d = Driver::default();
        assert_eq!(d.pwm_voltage_v(0, 3.3, 24.0), 3.3);
        d.pwm_bits[0] = 3;
        // 24 V / 8 counts = 3 V a count.
        assert_eq!(d.pwm_voltage_v(0, 4.4, 24.0), 3.0);
        assert_eq!(d.pwm_voltage_v(0, 4.6, 24.0), 6.0);
        assert_eq!(d.pwm_voltage_v(0, 4.5, 24.0), 6.0);
        assert_eq!(d.pwm_voltage_v(0, -4.6, 24.0), -6.0);
        assert_eq!(d.pwm_voltage_v(0, 24.0, 24.0), 24.0);
        assert_eq!(d.pwm_voltage_v(0, 1.4, 24.0), 0.0);
        d.pwm_bits[1] = 17;
        let e = d.validate().unwrap_err();
        assert_eq!((e.leg, e.field), (1, "pwm_bits"));
        d.pwm_bits[1] = 0;
        d.current_limit_a[4] = -1.0;
        assert!(d.validate().unwrap_err().to_string().contains("leg 5"));
    }
}
