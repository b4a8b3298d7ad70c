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

/// A simulation time in seconds for messages: to the microsecond, trailing zeros dropped down
/// to milliseconds (`1.271`, not `1.2710000000000001`, the sum of 1271 periods of 1 ms).
pub fn seconds(t_s: f64) -> String {
    if !t_s.is_finite() {
        return format!("{t_s}");
    }
    let text = format!("{t_s:.6}");
    let dot = text.find('.').expect("a fixed-point number has a dot");
    let mut end = text.len();
    while end > dot + 4 && text.as_bytes()[end - 1] == b'0' {
        end -= 1;
    }
    let text = &text[..end];
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0.000".to_string()
    } else {
        text.to_string()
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

    #[test]
    fn seconds_to_the_microsecond_without_float_noise() {
        let t: f64 = (0..1271).map(|_| 0.001).sum();
        assert_ne!(t.to_string(), "1.271");
        assert_eq!(seconds(t), "1.271");
        assert_eq!(seconds(0.1), "0.100");
        assert_eq!(seconds(2.0), "2.000");
        assert_eq!(seconds(1.2345678), "1.234568");
        assert_eq!(seconds(0.00012), "0.00012");
        assert_eq!(seconds(-1e-9), "0.000");
        assert_eq!(seconds(0.0), "0.000");
    }
}
