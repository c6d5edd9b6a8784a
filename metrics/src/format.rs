//! Numbers for people: the one place that turns an `f64` into text for a report, a terminal
//! table, a `check` row or a message. Machine-readable output (scores.json, trace.csv) does not
//! come through here: it keeps the shortest round-trip form.
//!
//! Every function prints `0` for a negative zero (and for a negative value that rounds to zero),
//! switches to scientific notation where fixed notation would take more than a dozen characters,
//! and spells a non-finite value `NaN`, `inf` or `-inf` rather than panicking.

/// At most `max_decimals` decimals with trailing zeros dropped: `0.5`, `2`, `1.234568`.
/// Magnitudes of 10⁶ and more are written `1.2346e6`.
pub fn decimals(v: f64, max_decimals: usize) -> String {
    if !v.is_finite() {
        return non_finite(v);
    }
    if v.abs() >= 1e6 {
        return scientific(v, 5);
    }
    let s = format!("{v:.max_decimals$}");
    let t = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { s.as_str() };
    unsign_zero(t)
}

/// Exactly `places` decimals, for columns that must line up: `12.30`, `0.00` (never `-0.00`).
pub fn fixed(v: f64, places: usize) -> String {
    if !v.is_finite() {
        return non_finite(v);
    }
    if v.abs() >= 1e15 {
        return scientific(v, 4);
    }
    unsign_zero(&format!("{v:.places$}"))
}

/// `digits` significant digits (at least 1), trailing zeros dropped: `126.4`, `0.0001235`;
/// magnitudes below 10⁻⁴ or of 10¹⁰ and more in scientific notation.
pub fn significant(v: f64, digits: usize) -> String {
    let digits = digits.clamp(1, 17);
    if v == 0.0 {
        return "0".to_owned();
    }
    if !v.is_finite() {
        return non_finite(v);
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-4..=9).contains(&mag) {
        return scientific(v, digits);
    }
    let decimals = (i32::try_from(digits).unwrap_or(17) - 1 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    let t = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { s.as_str() };
    unsign_zero(t)
}

/// Scientific notation with `digits` significant digits: `1.2346e6`, `-1.700e308`.
pub fn scientific(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return non_finite(v);
    }
    let places = digits.max(1) - 1;
    format!("{v:.places$e}")
}

/// A number that may be absent: `none` (e.g. `—` or `null`) when it is.
pub fn or(v: Option<f64>, none: &str, f: impl Fn(f64) -> String) -> String {
    v.map_or_else(|| none.to_owned(), f)
}

fn non_finite(v: f64) -> String {
    if v.is_nan() {
        "NaN".to_owned()
    } else if v > 0.0 {
        "inf".to_owned()
    } else {
        "-inf".to_owned()
    }
}

/// `-0`, `-0.00` → `0`, `0.00`.
fn unsign_zero(s: &str) -> String {
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_owned(),
        _ => s.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_trim_and_never_print_a_negative_zero() {
        assert_eq!(decimals(0.5, 6), "0.5");
        assert_eq!(decimals(2.0, 6), "2");
        assert_eq!(decimals(-0.0, 6), "0");
        assert_eq!(decimals(-0.001, 2), "0");
        assert_eq!(decimals(1.234_567_89, 6), "1.234568");
        assert_eq!(decimals(-2.5, 2), "-2.5");
        assert_eq!(decimals(1.7e308, 2), "1.7000e308");
        assert_eq!(decimals(f64::NAN, 2), "NaN");
    }

    #[test]
    fn fixed_keeps_its_places_and_drops_the_sign_of_zero() {
        assert_eq!(fixed(12.3, 2), "12.30");
        assert_eq!(fixed(-0.004, 2), "0.00");
        assert_eq!(fixed(-0.006, 2), "-0.01");
        assert_eq!(fixed(f64::NEG_INFINITY, 2), "-inf");
        assert_eq!(fixed(-1.7e308, 2), "-1.700e308");
        // Seconds since 1970 stay readable: a window of a recording on the Unix clock.
        assert_eq!(fixed(1_767_880_020.04, 1), "1767880020.0");
    }

    #[test]
    fn significant_digits() {
        assert_eq!(significant(126.4137, 4), "126.4");
        assert_eq!(significant(0.98765, 4), "0.9877");
        assert_eq!(significant(7.9, 4), "7.9");
        assert_eq!(significant(-2.0, 4), "-2");
        assert_eq!(significant(0.000_123_46, 4), "0.0001235");
        assert_eq!(significant(12_345.6, 4), "12346");
        assert_eq!(significant(0.0, 4), "0");
        assert_eq!(significant(1.7e308, 4), "1.700e308");
    }
}
