//! Quantisation between SI values and wire units, deterministic and documented (PROTOCOL.md §4).
//!
//! Every SI → wire conversion is: multiply by the unit scale in `f64` (one IEEE rounding; the
//! product of an `f32` and a scale ≤ 10⁶ is exact), then round half away from zero, then saturate
//! to the field's range; NaN maps to 0. Every wire → SI conversion is one correctly rounded IEEE
//! division of the integer (exact in the target type) by the scale. The runner's `sim` target and
//! the firmware therefore see bit-identical controller inputs for the same frames.

/// Leg lengths and positions: micrometres per metre (1 µm resolution).
pub const MICROMETRES_PER_METRE: f64 = 1.0e6;
/// Angles: microradians per radian.
pub const MICRORADIANS_PER_RADIAN: f64 = 1.0e6;
/// Voltages: millivolts per volt.
pub const MILLIVOLTS_PER_VOLT: f64 = 1.0e3;
/// Time: microseconds per second.
pub const MICROSECONDS_PER_SECOND: f64 = 1.0e6;

/// Smallest value of a signed 24-bit field (−8.388608 m as µm).
pub const I24_MIN: i32 = -(1 << 23);
/// Largest value of a signed 24-bit field (8.388607 m as µm).
pub const I24_MAX: i32 = (1 << 23) - 1;
/// Largest voltage magnitude, mV (the i16 field is symmetric: −32767..=32767).
pub const VOLTAGE_MV_MAX: i16 = i16::MAX;

/// Rounds half away from zero and saturates to `[min, max]`; NaN → 0.
pub fn round_saturating(value: f64, min: i64, max: i64) -> i64 {
    if value.is_nan() {
        return 0;
    }
    if value >= max as f64 {
        return max;
    }
    if value <= min as f64 {
        return min;
    }
    // |value| < 2^53 here, so truncation and the fraction are exact. The rounding is added as
    // 0 or ±1 rather than branched on: which way a measured length rounds is a coin toss, and
    // the mispredicted branches were most of what quantising a sample cost.
    let truncated = value as i64;
    let fraction = value - truncated as f64;
    let rounded = truncated + i64::from(fraction >= 0.5) - i64::from(fraction <= -0.5);
    rounded.clamp(min, max)
}

/// Metres (f64, the model's unit) → µm in the 24-bit range.
pub fn um_from_m(length_m: f64) -> i32 {
    round_saturating(
        length_m * MICROMETRES_PER_METRE,
        I24_MIN.into(),
        I24_MAX.into(),
    ) as i32
}

/// Metres (f32) → µm in the 24-bit range (exact widening to f64 first).
pub fn um_from_m_f32(length_m: f32) -> i32 {
    um_from_m(f64::from(length_m))
}

/// µm → metres as f32 (`um as f32 / 1e6`, one correctly rounded division; what controllers see).
pub fn m_f32_from_um(length_um: i32) -> f32 {
    length_um as f32 / 1.0e6_f32
}

/// µm → metres as f64 (`um as f64 / 1e6`).
pub fn m_from_um(length_um: i32) -> f64 {
    f64::from(length_um) / MICROMETRES_PER_METRE
}

/// Radians → µrad in the 24-bit range (±8.39 rad).
pub fn urad_from_rad(angle_rad: f64) -> i32 {
    round_saturating(
        angle_rad * MICRORADIANS_PER_RADIAN,
        I24_MIN.into(),
        I24_MAX.into(),
    ) as i32
}

/// µrad → radians as f32.
pub fn rad_f32_from_urad(angle_urad: i32) -> f32 {
    angle_urad as f32 / 1.0e6_f32
}

/// µrad → radians as f64.
pub fn rad_from_urad(angle_urad: i32) -> f64 {
    f64::from(angle_urad) / MICRORADIANS_PER_RADIAN
}

/// Seconds → µs (u32, saturating; wraps the protocol after 4294.97 s — see PROTOCOL.md).
pub fn us_from_s(time_s: f64) -> u32 {
    round_saturating(time_s * MICROSECONDS_PER_SECOND, 0, u32::MAX.into()) as u32
}

/// µs → seconds as f32 (`(us as f64 / 1e6) as f32`: exact quotient rounding, then to f32).
pub fn s_f32_from_us(time_us: u32) -> f32 {
    (f64::from(time_us) / MICROSECONDS_PER_SECOND) as f32
}

/// µs → seconds as f64.
pub fn s_from_us(time_us: u32) -> f64 {
    f64::from(time_us) / MICROSECONDS_PER_SECOND
}

/// Volts (f32, what controllers output) → mV in −32767..=32767.
pub fn mv_from_v_f32(voltage_v: f32) -> i16 {
    mv_from_v(f64::from(voltage_v))
}

/// Volts (f64) → mV in −32767..=32767.
pub fn mv_from_v(voltage_v: f64) -> i16 {
    let max = i64::from(VOLTAGE_MV_MAX);
    round_saturating(voltage_v * MILLIVOLTS_PER_VOLT, -max, max) as i16
}

/// mV → volts as f64 (what the plant applies).
pub fn v_from_mv(voltage_mv: i16) -> f64 {
    f64::from(voltage_mv) / MILLIVOLTS_PER_VOLT
}

/// mV → volts as f32.
pub fn v_f32_from_mv(voltage_mv: i16) -> f32 {
    f32::from(voltage_mv) / 1.0e3_f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_is_half_away_from_zero_and_saturates() {
        assert_eq!(round_saturating(2.5, -10, 10), 3);
        assert_eq!(round_saturating(-2.5, -10, 10), -3);
        assert_eq!(round_saturating(2.4999, -10, 10), 2);
        assert_eq!(round_saturating(-2.4999, -10, 10), -2);
        assert_eq!(round_saturating(1e30, -10, 10), 10);
        assert_eq!(round_saturating(-1e30, -10, 10), -10);
        assert_eq!(round_saturating(f64::NAN, -10, 10), 0);
        assert_eq!(round_saturating(f64::INFINITY, -10, 10), 10);
    }

    #[test]
    fn lengths_voltages_and_times_use_their_units() {
        assert_eq!(um_from_m(0.25), 250_000);
        assert_eq!(um_from_m(0.2500004), 250_000);
        assert_eq!(um_from_m(0.2500006), 250_001);
        assert_eq!(um_from_m(-0.000_001), -1);
        assert_eq!(um_from_m(9.0), I24_MAX);
        assert_eq!(um_from_m(-9.0), I24_MIN);
        assert_eq!(mv_from_v_f32(1.0), 1000);
        assert_eq!(mv_from_v_f32(-11.9996), -12000);
        assert_eq!(mv_from_v_f32(40.0), 32767);
        assert_eq!(mv_from_v_f32(-40.0), -32767);
        assert_eq!(mv_from_v_f32(f32::NAN), 0);
        assert_eq!(us_from_s(0.0066666), 6667);
        assert_eq!(us_from_s(-1.0), 0);
    }

    /// Wire → SI → wire is the identity over the whole 24-bit range (sampled densely).
    #[test]
    fn length_round_trip_is_identity() {
        for um in (I24_MIN..=I24_MAX)
            .step_by(997)
            .chain([I24_MIN, I24_MAX, 0, 1, -1])
        {
            assert_eq!(um_from_m(m_from_um(um)), um);
            assert_eq!(um_from_m_f32(m_f32_from_um(um)), um, "{um}");
        }
        for mv in i16::MIN + 1..=i16::MAX {
            assert_eq!(mv_from_v(v_from_mv(mv)), mv);
            assert_eq!(mv_from_v_f32(v_f32_from_mv(mv)), mv);
        }
    }
}
