//! Numbers as a message shows them: short, never 309 digits.

/// `v` short enough for a message: at most 6 significant digits, in exponent form when
/// very large or small (never 309 digits of 1e308).
pub fn short(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:.5e}")
    } else {
        format!("{}", (v * 1e6).round() / 1e6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_keeps_six_digits_and_turns_to_exponents_far_from_one() {
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(0.0), "0");
        assert_eq!(short(1.0 / 3.0), "0.333333");
        assert_eq!(short(1e308), "1.00000e308");
        assert_eq!(short(-2e-7), "-2.00000e-7");
        assert_eq!(short(999_999.0), "999999");
    }
}
