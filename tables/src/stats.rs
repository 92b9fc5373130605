//! The summary statistics of the tables: arithmetic mean, population standard deviation, the
//! standard error of the mean and the median, each NaN for no values (a summary of nothing is not a number, and is written as
//! `null` in JSON and missing in tables).

/// Arithmetic mean; NaN for no values.
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        f64::NAN
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

/// Mean and population standard deviation `(mean, std)`; NaN for no values.
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    let m = mean(values);
    let variance = mean(&values.iter().map(|v| (v - m).powi(2)).collect::<Vec<_>>());
    (m, variance.sqrt())
}

/// The standard error of the mean, `s / √n` with `s` the sample standard deviation (divisor
/// `n − 1`); NaN for fewer than two values.
pub fn standard_error(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 2 {
        return f64::NAN;
    }
    let m = mean(values);
    let sum_sq: f64 = values.iter().map(|v| (v - m).powi(2)).sum();
    (sum_sq / (n - 1) as f64).sqrt() / (n as f64).sqrt()
}

/// Median (the mean of the middle two for an even count); NaN for no values.
pub fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => sorted[n / 2],
        _ => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_values() {
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
        assert_eq!(median(&[5.0, 1.0, 3.0]), 3.0);
        // 1, 2, 6: sample variance ((4 + 1 + 9) / 2) = 7, so s / sqrt(3) = sqrt(7 / 3).
        assert!((standard_error(&[1.0, 2.0, 6.0]) - (7.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!(standard_error(&[1.0]).is_nan() && standard_error(&[]).is_nan());
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        let (m, s) = mean_std(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!((m, s), (5.0, 2.0));
        assert!(mean(&[]).is_nan() && median(&[]).is_nan() && mean_std(&[]).1.is_nan());
    }
}
