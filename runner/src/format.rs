//! Number formatting for messages: about four significant digits, no locale, no wall clock.

/// Formats `value` with four significant digits (scientific outside 1e-3..1e5).
pub fn sig4(value: f64) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    if value == 0.0 {
        return "0".to_string();
    }
    // The exponent after rounding to four significant digits (0.99999 → 1.000e0).
    let scientific = format!("{value:.3e}");
    let magnitude: i32 = scientific
        .rsplit('e')
        .next()
        .and_then(|e| e.parse().ok())
        .unwrap_or(0);
    if (-3..5).contains(&magnitude) {
        let decimals = (3 - magnitude).max(0) as usize;
        format!("{value:.decimals$}")
    } else {
        scientific
    }
}

/// `value unit`, with a space unless the unit is empty.
pub fn with_unit(value: f64, unit: &str) -> String {
    if unit.is_empty() {
        sig4(value)
    } else {
        format!("{} {unit}", sig4(value))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits() {
        assert_eq!(sig4(0.25134), "0.2513");
        assert_eq!(sig4(12.0), "12.00");
        assert_eq!(sig4(-0.001234), "-0.001234");
        assert_eq!(sig4(1.5e-6), "1.500e-6");
        assert_eq!(sig4(0.0), "0");
        assert_eq!(sig4(0.999999), "1.000");
        assert_eq!(sig4(99999.9), "1.000e5");
    }
}
