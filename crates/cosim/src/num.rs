//! Numbers in messages: short, whatever their size.

/// `v` as a short text for a message: plain (`0.1`, `1500`) between 1e-4 and 1e15, else in
/// exponent form (`1e300`, `2.5e-7`), so a huge or tiny value never prints as hundreds of
/// digits.
pub fn short(v: f64) -> String {
    let size = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&size) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn huge_and_tiny_values_are_short() {
        assert_eq!(short(1e300), "1e300");
        assert_eq!(short(-2.5e-7), "-2.5e-7");
        assert_eq!(short(0.1), "0.1");
        assert_eq!(short(1500.0), "1500");
        assert_eq!(short(0.0), "0");
        assert_eq!(short(f64::INFINITY), "inf");
        assert_eq!(short(1e15), "1e15");
        assert_eq!(short(999_999_999_999_999.0), "999999999999999");
    }
}
