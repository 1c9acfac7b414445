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
/// NaN for fewer than 2 values or a non-finite one.
pub fn block_standard_error(x: &[f64]) -> f64 {
    // The one blocking implementation: crate::analysis::steady::block_levels.
    match crate::analysis::steady::block_levels(x) {
        Ok(levels) => levels
            .iter()
            .filter(|l| l.level == 0 || l.n_blocks >= 8)
            .map(|l| l.se)
            .fold(f64::NAN, f64::max),
        Err(_) => f64::NAN,
    }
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
        let naive = crate::analysis::steady::block_levels(&x).unwrap()[0].se;
        assert!(se > 4.0 * naive, "{se} vs {naive}");
    }
}
