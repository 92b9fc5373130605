//! Axis ranges and tick labels.

/// `[lo, hi]` widened to a non-zero, finite width (`(0, 1)` for no or non-finite bounds).
pub fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() || hi < lo {
        (0.0, 1.0)
    } else if hi - lo < 1e-9 {
        let pad = (lo.abs() * 0.1).max(0.5);
        (lo - pad, hi + pad)
    } else {
        (lo, hi)
    }
}

/// The largest finite value, if any.
pub fn finite_max(values: impl Iterator<Item = f64>) -> Option<f64> {
    values.filter(|v| v.is_finite()).reduce(f64::max)
}

/// An error axis: from 0 to a little above `max` (and above `at_least`).
pub fn error_axis(max: Option<f64>, at_least: f64) -> (f64, f64) {
    let top = max.unwrap_or(0.0).max(at_least);
    widen(0.0_f64.min(top), top * 1.08)
}

/// Integer tick labels, nothing between integers.
pub fn integer_label(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-6 {
        format!("{:.0}", v)
    } else {
        String::new()
    }
}

/// Tick labels with at most two decimals, trailing zeros dropped (`2.50` → `2.5`).
pub fn decimal_label(v: &f64) -> String {
    let s = format!("{v:.2}");
    let trimmed = s.trim_end_matches('0').trim_end_matches('.');
    if trimmed == "-0" {
        "0".to_owned()
    } else {
        trimmed.to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_labels_are_sane() {
        assert_eq!(widen(2.0, 2.0), (1.5, 2.5));
        assert_eq!(widen(f64::NAN, 1.0), (0.0, 1.0));
        assert_eq!(widen(3.0, 1.0), (0.0, 1.0));
        assert_eq!(
            finite_max([1.0, f64::NAN, 3.0, f64::INFINITY].into_iter()),
            Some(3.0)
        );
        assert_eq!(finite_max(std::iter::empty()), None);
        assert_eq!(error_axis(None, 0.0), (-0.5, 0.5));
        assert_eq!(error_axis(Some(10.0), 1.0), (0.0, 10.8));
        assert_eq!(integer_label(&3.0), "3");
        assert_eq!(integer_label(&2.5), "");
        assert_eq!(decimal_label(&2.50), "2.5");
        assert_eq!(decimal_label(&-0.001), "0");
    }
}
