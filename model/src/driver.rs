//! The motor driver between the commanded voltages and the motor terminals: an H-bridge with
//! a PWM duty of finite resolution and a current limit enforced as a current controller would.
//!
//! PWM: the bridge applies `V = sign(V_cmd)·(n/2^N)·V_supply` with `n = round(|V_cmd|/V_supply·2^N)`
//! (a timer's compare count of an `N`-bit period, rounded to the nearest count, ties away from
//! zero), once per controller period.
//!
//! Dead time: each switching edge of the bridge's two half-bridges waits `t_d` with both
//! switches open, while the current freewheels through the diodes that oppose it, so per PWM
//! period `T = 1/f_pwm` the bridge loses `2·t_d` of drive against the current: the applied
//! voltage is `V − sign(I)·2·t_d·f_pwm·V_supply` (clipped to ±supply), with `I` the current at
//! the start of the controller period (no change at `I = 0`). A command within the loss,
//! `|V| ≤ 2·t_d·f_pwm·V_supply`, applies 0 V: the bridge's dead zone, where the current only
//! decays (the sign rule alone would flip the voltage every period).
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
    /// Dead time `t_d` per switching edge, s; 0 is none.
    pub dead_time_s: [f64; 6],
    /// PWM frequency `f_pwm`, Hz (needed with a dead time).
    pub pwm_frequency_hz: [f64; 6],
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

    /// Whether any leg has a dead time.
    pub fn has_dead_time(&self) -> bool {
        self.dead_time_s.iter().any(|&t| t > 0.0)
    }

    /// The voltage leg `leg` loses to the dead time, `2·t_d·f_pwm·V_supply`, V.
    pub fn dead_time_loss_v(&self, leg: usize, supply_v: f64) -> f64 {
        2.0 * self.dead_time_s[leg] * self.pwm_frequency_hz[leg] * supply_v
    }

    /// Checks every leg: `I_max` finite and ≥ 0, `N ≤ 16`, `t_d` finite and ≥ 0 with a
    /// positive `f_pwm` and `2·t_d·f_pwm < 1`.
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
            let (t, f) = (self.dead_time_s[leg], self.pwm_frequency_hz[leg]);
            if !(t.is_finite() && t >= 0.0) {
                return Err(DriverError {
                    leg,
                    field: "dead_time_s",
                    requirement: "finite and ≥ 0",
                    value: t,
                });
            }
            if t > 0.0 && !(f.is_finite() && f > 0.0 && 2.0 * t * f < 1.0) {
                return Err(DriverError {
                    leg,
                    field: "pwm_frequency_hz",
                    requirement: "finite, > 0 and below 1/(2·dead_time_s) with a dead time",
                    value: f,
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

    /// The six bridges at the supply voltage `supply_v`, with what their voltages need computed
    /// once ([`Bridges::voltages_v`]).
    pub(crate) fn bridges(&self, supply_v: f64) -> Bridges {
        let counts = self.pwm_bits.map(|bits| match bits {
            0 => 0.0,
            bits => f64::from(1u32 << bits),
        });
        Bridges {
            supply_v,
            counts,
            // Exact: each count is a power of two.
            inverse_counts: counts.map(|c| if c > 0.0 { 1.0 / c } else { 0.0 }),
            counts_per_volt: counts.map(|c| c / supply_v),
            dead_time_loss_v: self
                .has_dead_time()
                .then(|| std::array::from_fn(|leg| self.dead_time_loss_v(leg, supply_v))),
        }
    }

    /// The voltage leg `leg`'s bridge applies for `voltage_v` (already within ±`supply_v`):
    /// on the grid `supply_v·n/2^N` with the count rounded to nearest, or unchanged for `N = 0`.
    pub fn pwm_voltage_v(&self, leg: usize, voltage_v: f64, supply_v: f64) -> f64 {
        let bits = self.pwm_bits[leg];
        if bits == 0 {
            return voltage_v;
        }
        let counts = f64::from(1u32 << bits);
        count_voltage_v(
            duty_count(voltage_v, supply_v, counts),
            voltage_v,
            1.0 / counts,
            supply_v,
        )
    }
}

/// A [`Driver`]'s six bridges at one supply voltage ([`Driver::bridges`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bridges {
    supply_v: f64,
    /// `2^N` of each leg, 0 for a continuous duty.
    counts: [f64; 6],
    /// `2^−N` of each leg (0 for a continuous duty).
    inverse_counts: [f64; 6],
    /// `2^N/V_supply` of each leg, rounded: [`duty_count`] from a product instead of a
    /// quotient where that cannot change it.
    counts_per_volt: [f64; 6],
    /// [`Driver::dead_time_loss_v`] of each leg, with a dead time.
    dead_time_loss_v: Option<[f64; 6]>,
}

impl Bridges {
    /// The voltages the six bridges apply for the commanded `command_v` with the motor currents
    /// `current_a`, before any current limit: each command clamped to ±supply, put on the PWM
    /// grid ([`Driver::pwm_voltage_v`]), then reduced by the dead time's loss against the
    /// current's sign (0 V for a command within the loss).
    pub(crate) fn voltages_v(&self, command_v: &[f64; 6], current_a: &[f64; 6]) -> [f64; 6] {
        let supply_v = self.supply_v;
        let mut applied = command_v.map(|v| v.clamp(-supply_v, supply_v));
        for (leg, a) in applied.iter_mut().enumerate() {
            let counts = self.counts[leg];
            if counts > 0.0 {
                let count = pwm_count(*a, supply_v, counts, self.counts_per_volt[leg]);
                *a = count_voltage_v(count, *a, self.inverse_counts[leg], supply_v);
            }
        }
        if let Some(loss_v) = &self.dead_time_loss_v {
            for (leg, a) in applied.iter_mut().enumerate() {
                let loss = loss_v[leg];
                if a.abs() <= loss {
                    *a = 0.0;
                } else if current_a[leg] != 0.0 {
                    *a = (*a - loss.copysign(current_a[leg])).clamp(-supply_v, supply_v);
                }
            }
        }
        applied
    }
}

/// The duty's count of `voltage_v` (within ±`supply_v`) on a grid of `counts = 2^N` counts
/// over the supply: `n = round(|V|/V_supply·2^N)` (nearest, ties away from zero), at most `2^N`.
fn duty_count(voltage_v: f64, supply_v: f64, counts: f64) -> f64 {
    round_half_away(voltage_v.abs() / supply_v * counts).min(counts)
}

/// The voltage of count `n` on that grid (`inverse_counts = 2^−N`), with the sign of
/// `voltage_v`: `sign(V)·n·2^−N·V_supply` (multiplying by `2^−N` is dividing by `2^N`, exactly).
fn count_voltage_v(count: f64, voltage_v: f64, inverse_counts: f64, supply_v: f64) -> f64 {
    count.copysign(voltage_v) * inverse_counts * supply_v
}

/// How far from a tie `|V|·(2^N/V_supply)` must be for its nearest integer to be that of
/// `(|V|/V_supply)·2^N`: the two differ by at most 3 rounding errors of a value ≤ 2^16,
/// below 2.2e-11.
const PWM_TIE_MARGIN: f64 = 1e-6;

/// [`duty_count`], bit for bit, from the product `|V|·counts_per_volt` (a multiplication
/// instead of a division) when it is not within [`PWM_TIE_MARGIN`] of a tie.
fn pwm_count(voltage_v: f64, supply_v: f64, counts: f64, counts_per_volt: f64) -> f64 {
    let x = voltage_v.abs() * counts_per_volt;
    let nearest = round_half_even(x);
    if ((x - nearest).abs() - 0.5).abs() > PWM_TIE_MARGIN {
        nearest.min(counts)
    } else {
        duty_count(voltage_v, supply_v, counts)
    }
}

/// `2^52`: adding it to `0 ≤ x < 2^52` leaves no bit below the units, so the sum is `x` rounded
/// to the nearest integer, ties to even.
const TWO_POW_52: f64 = 4_503_599_627_370_496.0;

/// The nearest integer to `0 ≤ x < 2^52`, ties to even: `(x + 2^52) − 2^52`.
fn round_half_even(x: f64) -> f64 {
    (x + TWO_POW_52) - TWO_POW_52
}

/// `x.round()` for `0 ≤ x < 2^52` (nearest integer, ties away from zero), without the library
/// call `f64::round` compiles to on baseline x86-64: [`round_half_even`], with the one tie it
/// rounds down, `x − n = ½`, moved up (the difference is exact).
fn round_half_away(x: f64) -> f64 {
    let nearest = round_half_even(x);
    if x - nearest == 0.5 {
        nearest + 1.0
    } else {
        nearest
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
        d.current_limit_a[4] = 0.0;
        d.dead_time_s[0] = 1e-6;
        assert_eq!(d.validate().unwrap_err().field, "pwm_frequency_hz");
        d.pwm_frequency_hz[0] = 20e3;
        assert!(d.validate().is_ok() && d.has_dead_time());
        // 2 × 1 µs × 20 kHz × 24 V = 0.96 V.
        assert!((d.dead_time_loss_v(0, 24.0) - 0.96).abs() < 1e-12);
    }

    /// The PWM count rounds as `f64::round` does (nearest, ties away from zero): every count of
    /// the finest resolution, its quarters and ties, and their neighbours two ulps either side.
    #[test]
    fn the_count_is_rounded_as_f64_round() {
        for count in 0u32..=1 << MAX_PWM_BITS {
            for offset in [-0.5, -0.25, 0.0, 0.25, 0.5] {
                let x = f64::from(count) + offset;
                for ulps in -2i64..=2 {
                    let x = f64::from_bits((x.to_bits() as i64 + ulps).max(0) as u64);
                    assert_eq!(round_half_away(x).to_bits(), x.round().to_bits(), "{x:e}");
                }
            }
        }
    }

    /// The bridges' count from a product is the quotient's, bit for bit: at every tie of the
    /// finest resolution and its neighbours, and across the range for every resolution.
    #[test]
    fn the_bridges_count_as_the_duty_formula_does() {
        for supply_v in [24.0, 12.0, 13.8, 3.3] {
            let driver = Driver {
                pwm_bits: [16, 1, 5, 10, 12, 0],
                ..Driver::default()
            };
            let bridges = driver.bridges(supply_v);
            let mut voltages = Vec::new();
            for n in 0..=1u32 << MAX_PWM_BITS {
                let tie = (f64::from(n) + 0.5) / 65_536.0 * supply_v;
                for ulps in -3i64..=3 {
                    voltages.push(f64::from_bits((tie.to_bits() as i64 + ulps) as u64));
                }
            }
            for k in 0..=200_000 {
                voltages.push(supply_v * (f64::from(k) / 100_000.0 - 1.0));
            }
            for v in voltages.into_iter().filter(|v| v.abs() <= supply_v) {
                let applied = bridges.voltages_v(&[v; 6], &[0.0; 6]);
                for leg in 0..6 {
                    assert_eq!(
                        applied[leg].to_bits(),
                        driver.pwm_voltage_v(leg, v, supply_v).to_bits(),
                        "leg {leg}, {v:e} V of {supply_v} V"
                    );
                }
            }
        }
    }

    proptest::proptest! {
        /// The voltage is the one of the duty's formula with `f64::round`, bit for bit, for
        /// every resolution.
        #[test]
        fn the_voltage_is_the_duty_formulas(bits in 1u32..=16, v in -24.0f64..=24.0) {
            let mut d = Driver::default();
            d.pwm_bits[2] = bits;
            let counts = f64::from(1u32 << bits);
            let count = (v.abs() / 24.0 * counts).round().min(counts);
            let expected = v.signum() * count / counts * 24.0;
            proptest::prop_assert_eq!(d.pwm_voltage_v(2, v, 24.0).to_bits(), expected.to_bits());
        }
    }
}
