//! Steady-state detection and the error of the mean of a time series (the
//! torque T^z(t) of eq. 8, or any other quantity sampled at equal intervals).
//!
//! * Truncation of the initial transient ([`Truncation`]):
//!   - MSER-m: the Marginal Standard Error Rule of K. P. White, "An effective
//!     truncation heuristic for bias reduction in simulation output",
//!     Simulation 69(6), 323 (1997), applied to batch means of m samples
//!     (m = 5 is the MSER-5 of K. P. White, M. J. Cobb, S. C. Spratt, "A
//!     comparison of five steady-state truncation heuristics for simulation",
//!     Proc. Winter Simulation Conf. 2000, 755). With the k batch means
//!     Y_1..Y_k (the last n mod m samples are left out of the batching), the
//!     truncation d* (in batches) minimises
//!     MSER(d) = sum_{j>d} (Y_j - Ybar_d)^2 / (k - d)^2 over 0 <= d <= k/2,
//!     Ybar_d the mean of Y_{d+1..k}; ties go to the smaller d. The window
//!     starts at raw sample m d* and runs to the last sample (the tail samples
//!     left out of the batching are kept in the window). A minimum at the
//!     limit d* = floor(k/2) is flagged (`at_limit`): the series then most
//!     likely has not reached a steady state.
//!   - a fixed fraction: discard the first ceil(f n) samples.
//! * Standard error of the window mean by block averaging (H. Flyvbjerg and
//!   H. G. Petersen, "Error estimates on averages of correlated data",
//!   J. Chem. Phys. 91, 461 (1989)): at level l the series is halved l times
//!   by averaging neighbouring pairs (an odd last value is dropped), giving
//!   n_l blocks of B = 2^l samples; SE_l^2 = sum (y - ybar)^2 / (n_l (n_l - 1)),
//!   with its own uncertainty SE_l / sqrt(2 (n_l - 1)) (FP eq. 28). SE_l grows
//!   with l until the blocks are longer than the correlation time and then
//!   stays on a plateau. The plateau rule ([`PlateauRule`]):
//!   - `Lee2011` (default): the first level whose block size satisfies
//!     B^3 > 2 n (SE_l / SE_0)^4 (R. M. Lee, G. J. Conduit, N. Nemec,
//!     P. Lopez Rios, N. D. Drummond, Phys. Rev. E 83, 066706 (2011); the rule
//!     of the `pyblock` package). If no level with at least 2 blocks
//!     satisfies it, `plateau_reached` is false and the largest SE over the
//!     levels with at least 8 blocks (or all levels, if none has 8) is given.
//!   - `MaxOverLevels { min_blocks }`: the largest SE over the levels with at
//!     least `min_blocks` blocks (the rule of the harness's `stats.rs`,
//!     conservative); `plateau_reached` is true when that maximum is not at
//!     the coarsest admissible level.
//! * The effective number of independent samples n_eff = n SE_0^2 / SE^2
//!   = s^2 / SE^2 (s^2 the sample variance), n for uncorrelated data.

use serde::{Deserialize, Serialize};

/// How the start of the steady window is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Truncation {
    /// MSER on batch means of the given size (5: MSER-5).
    Mser {
        /// Batch size m (samples per batch).
        batch: usize,
    },
    /// Discard the first fraction f in [0, 1) of the samples.
    FixedFraction(f64),
}

impl Default for Truncation {
    /// MSER-5.
    fn default() -> Self {
        Truncation::Mser { batch: 5 }
    }
}

/// Which block level gives the standard error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum PlateauRule {
    /// First level with B^3 > 2 n (SE_B/SE_0)^4 (Lee et al. 2011).
    #[default]
    Lee2011,
    /// Largest SE over the levels with at least `min_blocks` blocks.
    MaxOverLevels {
        /// Minimum number of blocks of an admissible level.
        min_blocks: usize,
    },
}

/// One level of the Flyvbjerg-Petersen blocking.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlockLevel {
    /// Level l (0: the raw series).
    pub level: usize,
    /// Samples per block, 2^l.
    pub block_size: usize,
    /// Number of blocks n_l.
    pub n_blocks: usize,
    /// SE of the mean estimated at this level (units of x).
    pub se: f64,
    /// Uncertainty of that SE, se / sqrt(2 (n_l - 1)).
    pub se_error: f64,
}

/// Result of the block analysis of one series.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlockAverage {
    /// The chosen standard error of the mean (units of x).
    pub se: f64,
    /// Its uncertainty (FP eq. 28 at the chosen level).
    pub se_error: f64,
    /// The chosen level.
    pub level: usize,
    /// Samples per block at the chosen level.
    pub block_size: usize,
    /// Whether the plateau rule was satisfied (see the module doc).
    pub plateau_reached: bool,
    /// The naive SE, s / sqrt(n) (level 0).
    pub naive_se: f64,
    /// All levels with at least 2 blocks.
    pub levels: Vec<BlockLevel>,
}

fn naive_se(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let ss: f64 = x.iter().map(|v| (v - m).powi(2)).sum();
    (ss / (n * (n - 1.0))).sqrt()
}

/// The Flyvbjerg-Petersen blocking levels of `x` (all levels with at least 2
/// blocks). Needs at least 2 values.
pub fn block_levels(x: &[f64]) -> Result<Vec<BlockLevel>, String> {
    if x.len() < 2 {
        return Err(format!(
            "block averaging needs at least 2 values, got {}",
            x.len()
        ));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(format!("value {i} of the series ({}) is not finite", x[i]));
    }
    let mut v = x.to_vec();
    let mut out = Vec::new();
    let mut level = 0;
    while v.len() >= 2 {
        let se = naive_se(&v);
        out.push(BlockLevel {
            level,
            block_size: 1 << level,
            n_blocks: v.len(),
            se,
            se_error: se / (2.0 * (v.len() as f64 - 1.0)).sqrt(),
        });
        v = v.chunks_exact(2).map(|c| 0.5 * (c[0] + c[1])).collect();
        level += 1;
    }
    Ok(out)
}

/// Standard error of the mean of a correlated series by block averaging with
/// the given plateau rule (see the module doc).
pub fn block_average(x: &[f64], rule: PlateauRule) -> Result<BlockAverage, String> {
    let levels = block_levels(x)?;
    let n = x.len() as f64;
    let se0 = levels[0].se;
    let max_over = |min_blocks: usize| -> (usize, bool) {
        let adm: Vec<&BlockLevel> = levels.iter().filter(|l| l.n_blocks >= min_blocks).collect();
        let adm = if adm.is_empty() {
            levels.iter().collect()
        } else {
            adm
        };
        let best = adm
            .iter()
            .copied()
            .fold(adm[0], |b, l| if l.se > b.se { l } else { b });
        let last = adm[adm.len() - 1].level;
        (best.level, best.level < last)
    };
    let (level, plateau_reached) = if se0 == 0.0 {
        (0, true)
    } else {
        match rule {
            PlateauRule::Lee2011 => {
                let hit = levels.iter().find(|l| {
                    let b = l.block_size as f64;
                    b.powi(3) > 2.0 * n * (l.se / se0).powi(4)
                });
                match hit {
                    Some(l) => (l.level, true),
                    None => (max_over(8).0, false),
                }
            }
            PlateauRule::MaxOverLevels { min_blocks } => {
                if min_blocks < 2 {
                    return Err(format!("min_blocks = {min_blocks} must be at least 2"));
                }
                max_over(min_blocks)
            }
        }
    };
    let l = levels[level];
    Ok(BlockAverage {
        se: l.se,
        se_error: l.se_error,
        level,
        block_size: l.block_size,
        plateau_reached,
        naive_se: se0,
        levels,
    })
}

/// Result of MSER truncation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mser {
    /// Batch size m.
    pub batch: usize,
    /// Number of batch means k = floor(n / m).
    pub n_batches: usize,
    /// Truncation d* in batches.
    pub d_batches: usize,
    /// Truncation in raw samples, m d*.
    pub truncation: usize,
    /// MSER(d*) (units of x squared).
    pub statistic: f64,
    /// d* is at the search limit floor(k/2): likely no steady state.
    pub at_limit: bool,
}

/// MSER truncation point of `x` with batch means of `batch` samples (see the
/// module doc). Needs at least 4 batches.
pub fn mser(x: &[f64], batch: usize) -> Result<Mser, String> {
    if batch == 0 {
        return Err("MSER batch size must be at least 1".into());
    }
    let k = x.len() / batch;
    if k < 4 {
        return Err(format!(
            "MSER-{batch} needs at least {} samples (4 batches), got {}",
            4 * batch,
            x.len()
        ));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(format!("value {i} of the series ({}) is not finite", x[i]));
    }
    let y: Vec<f64> = x[..k * batch]
        .chunks_exact(batch)
        .map(|c| c.iter().sum::<f64>() / batch as f64)
        .collect();
    let dmax = k / 2;
    // Suffix statistics by Welford's update, from the end.
    let (mut mean, mut m2) = (0.0, 0.0);
    let mut best = (f64::INFINITY, 0usize);
    for j in (0..k).rev() {
        let cnt = (k - j) as f64;
        let delta = y[j] - mean;
        mean += delta / cnt;
        m2 += delta * (y[j] - mean);
        if j <= dmax {
            let stat = m2 / (cnt * cnt);
            if stat <= best.0 {
                best = (stat, j);
            }
        }
    }
    Ok(Mser {
        batch,
        n_batches: k,
        d_batches: best.1,
        truncation: best.1 * batch,
        statistic: best.0,
        at_limit: best.1 == dmax,
    })
}

/// The steady window of a series and the statistics of its mean.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SteadyState {
    /// The truncation rule used.
    pub truncation: Truncation,
    /// The MSER details when MSER was used.
    pub mser: Option<Mser>,
    /// Index of the first sample of the window.
    pub start_index: usize,
    /// Time of the first sample of the window (units of t, s).
    pub start_time: f64,
    /// Time of the last sample.
    pub end_time: f64,
    /// Number of samples in the window.
    pub n_samples: usize,
    /// Mean over the window (units of x).
    pub mean: f64,
    /// Sample standard deviation over the window.
    pub std_dev: f64,
    /// Block-averaged SE of the mean.
    pub se: f64,
    /// Effective number of independent samples, s^2 / SE^2.
    pub n_eff: f64,
    /// The block analysis.
    pub block: BlockAverage,
    /// Warning flag: MSER's minimum at its search limit, or no block plateau.
    pub warning: Option<String>,
}

/// Relative tolerance on the sample spacing: sample intervals may differ from
/// their mean by at most this fraction.
pub const SPACING_TOLERANCE: f64 = 1e-3;

/// Detect the steady window of the series `x` sampled at times `t` (s,
/// strictly increasing, equally spaced within [`SPACING_TOLERANCE`]) and
/// return its mean with the block-averaged SE (see the module doc).
pub fn steady_state(
    t: &[f64],
    x: &[f64],
    truncation: Truncation,
    rule: PlateauRule,
) -> Result<SteadyState, String> {
    if t.len() != x.len() {
        return Err(format!("{} times but {} values", t.len(), x.len()));
    }
    if x.len() < 8 {
        return Err(format!(
            "a steady-state analysis needs at least 8 samples, got {}",
            x.len()
        ));
    }
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Err(format!("time {i} ({}) is not finite", t[i]));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        return Err("times must be strictly increasing".into());
    }
    for i in 1..t.len() {
        let d = t[i] - t[i - 1];
        if d.is_nan() || d <= 0.0 || (d - dt).abs() > SPACING_TOLERANCE * dt {
            return Err(format!(
                "samples must be equally spaced: interval {i} is {d} s against a mean of {dt} s"
            ));
        }
    }
    let (start, m) = match truncation {
        Truncation::Mser { batch } => {
            let m = mser(x, batch)?;
            (m.truncation, Some(m))
        }
        Truncation::FixedFraction(f) => {
            if !(0.0..1.0).contains(&f) {
                return Err(format!("fixed fraction {f} must be in [0, 1)"));
            }
            ((f * x.len() as f64).ceil() as usize, None)
        }
    };
    let w = &x[start..];
    if w.len() < 2 {
        return Err(format!(
            "the window after truncation has {} samples",
            w.len()
        ));
    }
    let block = block_average(w, rule)?;
    let n = w.len();
    let mean = w.iter().sum::<f64>() / n as f64;
    let std_dev = (w.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
    let n_eff = if block.se > 0.0 {
        n as f64 * (block.naive_se / block.se).powi(2)
    } else {
        n as f64
    };
    let mut warn = Vec::new();
    if m.is_some_and(|m| m.at_limit) {
        warn.push("MSER minimum at its search limit (half the series): likely no steady state");
    }
    if !block.plateau_reached {
        warn.push("no block-averaging plateau: the SE may be underestimated; use a longer window");
    }
    Ok(SteadyState {
        truncation,
        mser: m,
        start_index: start,
        start_time: t[start],
        end_time: t[t.len() - 1],
        n_samples: n,
        mean,
        std_dev,
        se: block.se,
        n_eff,
        block,
        warning: if warn.is_empty() {
            None
        } else {
            Some(warn.join("; "))
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::analysis::testing::Rng;

    fn times(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|i| i as f64 * dt).collect()
    }

    fn ar1(n: usize, phi: f64, seed: u64) -> Vec<f64> {
        crate::analysis::testing::ar1(n, phi, 0.0, seed)
    }

    /// Exact SE of the mean of n samples of a stationary AR(1) with unit
    /// innovations: var = s2/n [1 + 2 sum_{k<n} (1 - k/n) phi^k],
    /// s2 = 1/(1 - phi^2).
    fn ar1_se(n: usize, phi: f64) -> f64 {
        let s2 = 1.0 / (1.0 - phi * phi);
        let nf = n as f64;
        let mut sum = 0.0;
        let mut p = 1.0;
        for k in 1..n {
            p *= phi;
            if p < 1e-300 {
                break;
            }
            sum += (1.0 - k as f64 / nf) * p;
        }
        (s2 / nf * (1.0 + 2.0 * sum)).sqrt()
    }

    #[test]
    fn mser_hand_example() {
        // x = (10, 0, 1, 0, 1, 0, 1, 0), batch 1, d <= 4:
        // MSER(0) = 81.875/64, MSER(1) = (12/7)/49, MSER(2) = 1.5/36,
        // MSER(3) = 1.2/25, MSER(4) = 1/16 -> d* = 1, statistic 12/343.
        let x = [10.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0];
        let m = mser(&x, 1).unwrap();
        assert_eq!(m.d_batches, 1);
        assert!((m.statistic - 12.0 / 343.0).abs() < 1e-15);
        assert!(!m.at_limit);
    }

    #[test]
    fn mser5_cuts_exponential_transient() {
        // x_i = 10 exp(-i/100) + N(0,1), 5000 samples. The transient falls
        // below 0.5 sigma after 100 ln 20 = 300 samples and below 0.1 sigma
        // after 460. MSER-5 should cut somewhere in [150, 1000]: later than
        // where the bias is still several sigma, not later than where it is
        // far below the noise. The mean of the window must be within 4 SE of 0
        // (the SE is of the noise only, so 4 SE allows the residual bias).
        let n = 5000;
        let mut r = Rng(12345);
        let x: Vec<f64> = (0..n)
            .map(|i| 10.0 * (-(i as f64) / 100.0).exp() + r.normal())
            .collect();
        let s = steady_state(
            &times(n, 0.01),
            &x,
            Truncation::default(),
            PlateauRule::default(),
        )
        .unwrap();
        eprintln!(
            "MSER-5 cut at {} (mean {} +- {})",
            s.start_index, s.mean, s.se
        );
        assert!((150..=1000).contains(&s.start_index), "{}", s.start_index);
        assert!(s.mean.abs() < 4.0 * s.se, "{} +- {}", s.mean, s.se);
        assert!(s.warning.is_none(), "{:?}", s.warning);
        assert!((s.start_time - s.start_index as f64 * 0.01).abs() < 1e-12);
        // Without truncation the mean is biased by sum 10 e^{-i/100}/n = 0.2.
        let all = steady_state(
            &times(n, 0.01),
            &x,
            Truncation::FixedFraction(0.0),
            PlateauRule::default(),
        )
        .unwrap();
        assert!(all.mean > 0.15);
    }

    #[test]
    fn ramp_is_flagged_not_steady() {
        let n = 1000;
        let x: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let s = steady_state(
            &times(n, 1.0),
            &x,
            Truncation::default(),
            PlateauRule::default(),
        )
        .unwrap();
        assert!(s.mser.unwrap().at_limit);
        assert!(s.warning.unwrap().contains("search limit"));
    }

    #[test]
    fn ar1_block_se_matches_analytic() {
        // AR(1), phi = 0.9 (integrated autocorrelation factor
        // (1+phi)/(1-phi) = 19), n = 2^18. The Lee criterion picks a level
        // with B^3 > 2 n 19^2, i.e. B = 1024 (256 blocks). The block SE has a
        // relative statistical error 1/sqrt(2 (n_b - 1)) = 4.4 % and a bias of
        // about -phi/((1-phi)^2 g B) = -4.7/B = -0.5 %; tolerance 3 sigma + bias
        // = 14 %.
        let n = 1 << 18;
        let phi = 0.9;
        let exact = ar1_se(n, phi);
        let x = ar1(n, phi, 2024);
        let b = block_average(&x, PlateauRule::Lee2011).unwrap();
        assert!(b.plateau_reached);
        let nb = (n / b.block_size) as f64;
        let tol = 3.0 / (2.0 * (nb - 1.0)).sqrt() + 5.0 / b.block_size as f64;
        let r = b.se / exact - 1.0;
        eprintln!(
            "AR(1) 0.9: B = {}, se/exact - 1 = {r:e}, tol {tol:e}",
            b.block_size
        );
        assert!(
            r.abs() < tol,
            "se {} exact {} (B = {}, tol {tol})",
            b.se,
            exact,
            b.block_size
        );
        // The naive SE underestimates by sqrt(19) = 4.36.
        assert!(b.se / b.naive_se > 3.5);
        // n_eff ~ n/19.
        let s = steady_state(
            &times(n, 1e-3),
            &x,
            Truncation::FixedFraction(0.0),
            PlateauRule::Lee2011,
        )
        .unwrap();
        assert!(
            (s.n_eff / (n as f64 / 19.0) - 1.0).abs() < 2.0 * tol,
            "{}",
            s.n_eff
        );
    }

    #[test]
    fn ar1_block_se_unbiased_over_seeds() {
        // Mean of se/exact over 16 seeds (n = 2^16, phi = 0.5, g = 3, B chosen
        // ~ 128 with 512 blocks -> 3.1 % each): error of the mean 0.8 %;
        // tolerance 4 % (3 sigma + 1.5 % bias allowance).
        let n = 1 << 16;
        let phi = 0.5;
        let exact = ar1_se(n, phi);
        let mut sum = 0.0;
        for seed in 0..16 {
            let x = ar1(n, phi, 77 + seed);
            sum += block_average(&x, PlateauRule::Lee2011).unwrap().se / exact;
        }
        let mean = sum / 16.0;
        eprintln!("AR(1) 0.5: mean se/exact over 16 seeds = {mean}");
        assert!((mean - 1.0).abs() < 0.04, "{mean}");
    }

    #[test]
    fn white_noise_and_max_rule() {
        // White noise: SE = 1/sqrt(n) within 3 x the level-0 error
        // (1/sqrt(2 (n-1)) = 1.1 % for n = 4096 -> but the chosen level may be
        // coarser: use its own error bar).
        let n = 4096;
        let mut r = Rng(7);
        let x: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let b = block_average(&x, PlateauRule::Lee2011).unwrap();
        let want = 1.0 / (n as f64).sqrt();
        assert!(
            (b.se - want).abs() < 3.0 * b.se_error + 0.03 * want,
            "{} vs {want}",
            b.se
        );
        let m = block_average(&x, PlateauRule::MaxOverLevels { min_blocks: 8 }).unwrap();
        assert!(m.se >= b.se);
        assert!(m
            .levels
            .iter()
            .filter(|l| l.n_blocks >= 8)
            .all(|l| l.se <= m.se));
    }

    #[test]
    fn fixed_fraction_and_errors() {
        let n = 100;
        let x: Vec<f64> = (0..n).map(|i| (i % 7) as f64).collect();
        let s = steady_state(
            &times(n, 0.5),
            &x,
            Truncation::FixedFraction(0.25),
            PlateauRule::Lee2011,
        )
        .unwrap();
        assert_eq!(s.start_index, 25);
        assert_eq!(s.n_samples, 75);
        assert!((s.start_time - 12.5).abs() < 1e-12);
        let mut t = times(n, 0.5);
        t[50] += 0.1;
        assert!(
            steady_state(&t, &x, Truncation::default(), PlateauRule::Lee2011)
                .unwrap_err()
                .contains("equally spaced")
        );
        assert!(steady_state(
            &times(n, 0.5),
            &x[..50],
            Truncation::default(),
            PlateauRule::Lee2011
        )
        .unwrap_err()
        .contains("100 times but 50"));
        assert!(steady_state(
            &times(n, 0.5),
            &x,
            Truncation::FixedFraction(1.0),
            PlateauRule::Lee2011
        )
        .unwrap_err()
        .contains("[0, 1)"));
        assert!(mser(&x[..10], 5).unwrap_err().contains("at least 20"));
        // A constant series: SE 0, n_eff = n.
        let c = vec![2.0; 64];
        let s = steady_state(
            &times(64, 1.0),
            &c,
            Truncation::FixedFraction(0.0),
            PlateauRule::Lee2011,
        )
        .unwrap();
        assert_eq!(s.se, 0.0);
        assert_eq!(s.n_eff, 64.0);
    }
}
