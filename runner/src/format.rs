//! Number formatting for messages: about four significant digits, no locale, no wall clock.

/// Formats `value` with four significant digits (scientific outside 1e-3..1e5).
pub fn sig4(value: f64) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    if value == 0.0 {
        return "0".to_string();
    }
    let magnitude = value.abs().log10().floor() as i32;
    if (-3..5).contains(&magnitude) {
        let decimals = (3 - magnitude).max(0) as usize;
        format!("{value:.decimals$}")
    } else {
        format!("{value:.3e}")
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
    }
}
