//! Statistics of time series.

/// Mean of a series.
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Standard error of the mean of a correlated series by block averaging
/// (H. Flyvbjerg and H. G. Petersen, "Error estimates on averages of
/// correlated data", J. Chem. Phys. 91, 461 (1989)): the series is halved by
/// averaging neighbouring pairs again and again; the naive standard error
/// grows with the block length until blocks are longer than the correlation
/// time. The largest estimate over the levels that still have at least 8
/// blocks is returned (conservative where no plateau is reached). Returns
/// NaN for fewer than 2 values.
pub fn block_standard_error(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    let mut best = naive_se(&v);
    while v.len() >= 16 {
        v = v.chunks_exact(2).map(|c| 0.5 * (c[0] + c[1])).collect();
        best = best.max(naive_se(&v));
    }
    best
}

fn naive_se(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = mean(x);
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (var / n).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_noise_error_is_sigma_over_sqrt_n() {
        // A deterministic +-1 alternation has no correlation at long lags:
        // its block error must not exceed the naive one by much.
        let x: Vec<f64> = (0..1024)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let se = block_standard_error(&x);
        assert!(se <= 1.0 / (1024f64).sqrt() * 1.01, "{se}");
    }

    #[test]
    fn correlated_series_error_grows() {
        // Runs of 32 equal values: 32 independent values of +-1.
        let x: Vec<f64> = (0..1024)
            .map(|i| if (i / 32) % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let se = block_standard_error(&x);
        let naive = naive_se(&x);
        assert!(se > 4.0 * naive, "{se} vs {naive}");
    }
}
