//! Summary statistics of repeated timings, as benchmark tools report them.
//!
//! - median: the middle order statistic, the mean of the two middle ones for
//!   an even count (Hyndman and Fan 1996, "Sample quantiles in statistical
//!   packages", The American Statistician 50(4), definition 2 at p = 0.5);
//! - standard deviation: the sample standard deviation (divisor n - 1), as
//!   hyperfine exports it (`stddev`, null for a single run);
//! - MAD: the median absolute deviation from the median, unscaled
//!   (Hampel 1974, JASA 69(346)); robust spread of a few runs;
//! - min and max: the full range of the runs.

use serde::Serialize;

/// Summary of a sample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n - 1); `None` for fewer than 2 values.
    pub stddev: Option<f64>,
    /// Median.
    pub median: f64,
    /// Median absolute deviation from the median (unscaled).
    pub mad: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// Median of `x` (NaN when empty; the mean of the middle two for an even
/// count); NaNs are not allowed.
pub fn median(x: &[f64]) -> f64 {
    use statrs::statistics::{Data, Median};
    if x.is_empty() {
        return f64::NAN;
    }
    Data::new(x.to_vec()).median()
}

/// Summary of `x` (all fields NaN, stddev `None`, when empty): mean,
/// sample standard deviation (n - 1), min and max from statrs.
pub fn summary(x: &[f64]) -> Summary {
    use statrs::statistics::Statistics;
    let n = x.len();
    let med = median(x);
    let dev: Vec<f64> = x.iter().map(|v| (v - med).abs()).collect();
    Summary {
        n,
        mean: x.iter().mean(),
        stddev: (n >= 2).then(|| x.iter().std_dev()),
        median: med,
        mad: median(&dev),
        min: Statistics::min(x.iter()),
        max: Statistics::max(x.iter()),
    }
}

/// Least-squares slope of `ln y` against `ln x` (the exponent of a power
/// law `y ~ x^s`); NaN for fewer than two points.
pub fn log_log_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    if n < 2 {
        return f64::NAN;
    }
    let lx: Vec<f64> = x[..n].iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y[..n].iter().map(|v| v.ln()).collect();
    let mx = lx.iter().sum::<f64>() / n as f64;
    let my = ly.iter().sum::<f64>() / n as f64;
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_samples() {
        let s = summary(&[3.0, 1.0, 2.0, 10.0]);
        assert_eq!(s.n, 4);
        assert_eq!(s.median, 2.5);
        assert_eq!(s.mean, 4.0);
        // deviations from 2.5: 0.5, 1.5, 0.5, 7.5 -> median 1.0
        assert_eq!(s.mad, 1.0);
        assert_eq!((s.min, s.max), (1.0, 10.0));
        // sum of squares about 4: 1 + 9 + 4 + 36 = 50; / 3
        assert!((s.stddev.unwrap() - (50.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let one = summary(&[7.0]);
        assert_eq!((one.median, one.mad, one.stddev), (7.0, 0.0, None));
        assert_eq!(median(&[5.0, 1.0, 3.0]), 3.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn slope_of_a_power_law() {
        let x = [2500.0, 10000.0, 40000.0, 160000.0];
        let y: Vec<f64> = x.iter().map(|v: &f64| 3.0 * v.powf(1.1)).collect();
        assert!((log_log_slope(&x, &y) - 1.1).abs() < 1e-12);
        assert!(log_log_slope(&[1.0], &[1.0]).is_nan());
    }
}
