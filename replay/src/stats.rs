//! The summary statistics the study's Table II and the bag replay's `summary.json` report, as
//! the records written to JSON: [`MeanStd`], [`MeanStdSem`], [`Mean`], [`MeanMedian`] and
//! [`MaxMean`], each computed with `ctr_tables::stats` (NaN, `null` in JSON, for no values).

use serde::{Deserialize, Serialize};

/// Mean and standard deviation (population).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

impl MeanStd {
    /// The mean and population standard deviation of `values`.
    pub fn of(values: &[f64]) -> Self {
        let (mean, std) = ctr_tables::stats::mean_std(values);
        Self { mean, std }
    }
}

/// Mean, standard deviation (population) and standard error of the mean (sample standard
/// deviation over `√n`; NaN, `null` in JSON, for fewer than two values).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanStdSem {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
    /// Standard error of the mean.
    pub sem: f64,
}

impl MeanStdSem {
    /// The mean, population standard deviation and standard error of `values`.
    pub fn of(values: &[f64]) -> Self {
        let (mean, std) = ctr_tables::stats::mean_std(values);
        Self {
            mean,
            std,
            sem: ctr_tables::stats::standard_error(values),
        }
    }
}

/// A mean alone.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mean {
    /// Mean (null in JSON when there is nothing to average).
    pub mean: Option<f64>,
}

impl Mean {
    /// The mean of `values`, `None` for no values.
    pub fn of(values: &[f64]) -> Self {
        Self {
            mean: (!values.is_empty()).then(|| ctr_tables::stats::mean(values)),
        }
    }
}

/// Mean and median.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanMedian {
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
}

impl MeanMedian {
    /// The mean and median of `values`.
    pub fn of(values: &[f64]) -> Self {
        Self {
            mean: ctr_tables::stats::mean(values),
            median: ctr_tables::stats::median(values),
        }
    }
}

/// Maximum and mean.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MaxMean {
    /// Maximum (NaN, `null` in JSON, when there is nothing).
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

impl MaxMean {
    /// The maximum and mean of the finite ones among `values`.
    pub fn of_finite(values: impl IntoIterator<Item = f64>) -> Self {
        let finite: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        Self {
            max: finite.iter().copied().fold(f64::NAN, f64::max),
            mean: ctr_tables::stats::mean(&finite),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_values_and_of_nothing() {
        assert_eq!(
            MeanStd::of(&[1.0, 3.0]),
            MeanStd {
                mean: 2.0,
                std: 1.0
            }
        );
        let m = MeanStdSem::of(&[1.0, 3.0]);
        assert_eq!((m.mean, m.std), (2.0, 1.0));
        assert!((m.sem - 1.0).abs() < 1e-15);
        assert!(MeanStdSem::of(&[2.0]).sem.is_nan());
        assert_eq!(Mean::of(&[1.0, 2.0]).mean, Some(1.5));
        assert_eq!(Mean::of(&[]).mean, None);
        let m = MeanMedian::of(&[4.0, 1.0, 2.0]);
        assert_eq!((m.mean, m.median), (7.0 / 3.0, 2.0));
        let mm = MaxMean::of_finite([1.0, f64::NAN, 3.0]);
        assert_eq!((mm.max, mm.mean), (3.0, 2.0));
        let none = MaxMean::of_finite([f64::NAN]);
        assert!(none.max.is_nan() && none.mean.is_nan());
    }
}
