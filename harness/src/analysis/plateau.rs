//! When is a run steady and its mean precise enough to stop? The rule that
//! `wetcell shear --until-steady` and the paper campaign apply to the
//! full-cell torque at every checkpoint.
//!
//! The torque of the split-bottom cell fluctuates by about 30 % of its mean
//! with correlations of about a quarter of a second, so the rule has four
//! parts, all of which must hold ([`check`]):
//!
//! 1. **Transient cut off.** MSER-5 (see [`super::steady`]) truncates the
//!    start; a minimum at its search limit (half the series) means that the
//!    series has not settled yet (a ramp, or a step in its second half).
//!    A step change in the first half moves the truncation behind it: the
//!    window restarts after the step.
//! 2. **An honest error.** The standard error of the window mean is the
//!    larger of the Flyvbjerg-Petersen block estimate (Lee et al. 2011
//!    plateau rule, [`super::steady::block_average`]) and the estimate from
//!    the integrated autocorrelation time, SE = s sqrt(tau_int / n)
//!    ([`autocorrelation_time`]: A. D. Sokal, "Monte Carlo methods in
//!    statistical mechanics: foundations and new algorithms", Cargese
//!    lectures 1996, section 3, with his automatic window M >= c tau_int,
//!    c = 5). Block averaging alone understates the error when the blocks it
//!    can still form (at least a few dozen) are not much longer than the
//!    slowest correlations; the autocorrelation estimate sees correlations up
//!    to its window. Where the window holds at least three parts of 5
//!    tau_int or more (up to 8), the SE from the spread of the parts' means
//!    is the third candidate: Sokal's tau_int of a short window is biased
//!    low, and in the first long paper runs (session 8) this spread was up to
//!    1.6 times the other two. The block plateau must be reached.
//! 3. **Enough independent samples**: n_eff = s^2 / SE^2 >= `min_n_eff`
//!    (default 30), so that the error itself is known to about 1/sqrt(2
//!    n_eff) = 13 %.
//! 4. **No trend in the window.** The least-squares slope of x(t) over the
//!    window, with its standard error inflated by the correlation factor
//!    n / n_eff, is within `trend_z` (default 2) standard errors of zero. A
//!    ramp of any slope fails this once the window is long enough (the
//!    slope's error falls as n^(-3/2)). The limit of any such test: the
//!    drift across the window, slope x length, is known to about
//!    sqrt(12) SE, so a drift below about sqrt(12) z SE = 7 SE (14 % of the
//!    mean at 2 % precision, at the shortest window that reaches it) cannot
//!    be told from noise and passes; larger drifts never do.
//!
//! The run is *precise* when SE / |mean| <= `precision` as well.

use super::steady::{self, PlateauRule, Truncation};
use serde::{Deserialize, Serialize};

/// Sokal's window constant c: the window M is the smallest with
/// M >= c tau_int(M).
pub const SOKAL_C: f64 = 5.0;

/// The integrated autocorrelation time of a series.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AutocorrelationTime {
    /// tau_int = 1 + 2 sum_{k=1}^{M} rho(k), in samples (the factor by which
    /// correlations inflate the variance of the mean: SE^2 = s^2 tau_int / n).
    pub tau_samples: f64,
    /// The window M, samples.
    pub window: usize,
    /// Whether the window closed (M >= c tau_int) before a quarter of the
    /// series; otherwise tau_int is a lower bound.
    pub converged: bool,
}

/// The integrated autocorrelation time of `x` with Sokal's automatic window
/// (see the module doc). Needs at least 8 finite values.
pub fn autocorrelation_time(x: &[f64]) -> Result<AutocorrelationTime, String> {
    let n = x.len();
    if n < 8 {
        return Err(format!(
            "an autocorrelation time needs at least 8 values, got {n}"
        ));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(format!("value {i} of the series ({}) is not finite", x[i]));
    }
    let m = x.iter().sum::<f64>() / n as f64;
    let d: Vec<f64> = x.iter().map(|v| v - m).collect();
    let c0 = d.iter().map(|v| v * v).sum::<f64>() / n as f64;
    if c0 == 0.0 {
        return Ok(AutocorrelationTime {
            tau_samples: 1.0,
            window: 0,
            converged: true,
        });
    }
    let limit = n / 4;
    let mut tau = 1.0;
    for k in 1..=limit {
        let ck = d[..n - k]
            .iter()
            .zip(&d[k..])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / n as f64;
        tau += 2.0 * ck / c0;
        if k as f64 >= SOKAL_C * tau {
            return Ok(AutocorrelationTime {
                tau_samples: tau.max(1e-12),
                window: k,
                converged: true,
            });
        }
    }
    Ok(AutocorrelationTime {
        tau_samples: tau.max(1.0),
        window: limit,
        converged: false,
    })
}

/// The thresholds of the rule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Criteria {
    /// Required SE / |mean| (0.02: 2 %).
    pub precision: f64,
    /// Minimum effective number of independent samples in the window.
    pub min_n_eff: f64,
    /// Largest admissible |slope| / SE(slope) over the window.
    pub trend_z: f64,
    /// The time (units of t, s of the run's clock) the series must reach
    /// before it counts as precise: a campaign's dry continuation runs at
    /// least to the end of its wet branches, so that the paired
    /// differences cover their windows (0: no such bound; not written
    /// then, so that older goals read and compare the same).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub at_least: f64,
    /// A campaign's paired rule (`wetcell campaign --pair-precision`): the
    /// run goes on, precise or not, until the campaign finds every paired
    /// difference of its packing precise and writes where the run stands as
    /// its stop time. None (not written then): the run stops at its own
    /// precision.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paired: Option<Paired>,
}

/// The paired rule of a campaign's branches ([`Criteria::paired`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Paired {
    /// Required SE of every wet volume's mean paired difference (wet minus
    /// dry torque at the same times), as a fraction of the yardstick.
    pub precision: f64,
    /// The slope the SE is measured against, N (`--pair-yardstick`; the
    /// paper's b for a paper campaign): each wet volume's SE at most
    /// `precision * yardstick_n * V_b^(1/3)`, a bound fixed before the
    /// runs. None (goals before session 23, `--pair-yardstick own`): at
    /// most `precision * |difference|`, the run's own mean, which is met
    /// sooner where the mean has fluctuated up and so biases the stopped
    /// difference up (3 to 4 % at 15 %, `orchestrate/campaign/pair.rs`'s
    /// test of the rule on synthetic pairs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yardstick_n: Option<f64>,
    /// The time (s of the run's clock) the run stops at, steady: where it
    /// stood when the paired differences were found precise (None: not yet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_at: Option<f64>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Default for Criteria {
    fn default() -> Self {
        Criteria {
            precision: 0.02,
            min_n_eff: 30.0,
            trend_z: 2.0,
            at_least: 0.0,
            paired: None,
        }
    }
}

impl Criteria {
    /// Check the thresholds themselves.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.precision.is_finite() && self.precision > 0.0 && self.precision < 1.0) {
            return Err(format!(
                "precision {} must be a fraction in (0, 1), e.g. 0.02 for 2 %",
                self.precision
            ));
        }
        if !(self.min_n_eff.is_finite() && self.min_n_eff >= 2.0) {
            return Err(format!("min_n_eff {} must be at least 2", self.min_n_eff));
        }
        if !(self.trend_z.is_finite() && self.trend_z > 0.0) {
            return Err(format!("trend_z {} must be positive", self.trend_z));
        }
        if !(self.at_least.is_finite() && self.at_least >= 0.0) {
            return Err(format!(
                "at_least {} must be a time of at least 0 s",
                self.at_least
            ));
        }
        if let Some(p) = &self.paired {
            if !(p.precision.is_finite() && p.precision > 0.0 && p.precision < 1.0) {
                return Err(format!(
                    "pair precision {} must be a fraction in (0, 1), e.g. 0.15 for 15 %",
                    p.precision
                ));
            }
            if p.yardstick_n.is_some_and(|y| !(y.is_finite() && y > 0.0)) {
                return Err(format!(
                    "pair yardstick {:?} N must be a positive slope",
                    p.yardstick_n
                ));
            }
            if p.stop_at.is_some_and(|s| !(s.is_finite() && s >= 0.0)) {
                return Err(format!(
                    "stop_at {:?} must be a time of at least 0 s",
                    p.stop_at
                ));
            }
        }
        Ok(())
    }
}

/// The outcome of the rule on one series.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// Parts 1 to 4 of the rule hold.
    pub steady: bool,
    /// Steady, and SE / |mean| <= precision.
    pub precise: bool,
    /// Why not, one entry per failed part (empty when precise).
    pub reasons: Vec<String>,
    /// The run may stop: precise, or, under a paired goal
    /// ([`Criteria::paired`]), steady at its stop time whatever its own
    /// precision (false in records before session 21).
    #[serde(default)]
    pub done: bool,
    /// Start of the window (units of t, s).
    #[serde(default = "nan")]
    pub window_start: f64,
    /// End of the window.
    #[serde(default = "nan")]
    pub window_end: f64,
    /// Samples in the window.
    pub n_samples: usize,
    /// Window mean (units of x).
    #[serde(default = "nan")]
    pub mean: f64,
    /// Sample standard deviation in the window.
    #[serde(default = "nan")]
    pub std_dev: f64,
    /// The SE used: max(block SE, s sqrt(tau_int / n), the SE from the
    /// window means where there are at least three windows).
    #[serde(default = "nan")]
    pub se: f64,
    /// The block (Flyvbjerg-Petersen, Lee 2011) SE.
    #[serde(default = "nan")]
    pub se_block: f64,
    /// The autocorrelation SE, s sqrt(tau_int / n).
    #[serde(default = "nan")]
    pub se_tau: f64,
    /// SE / |mean|.
    #[serde(default = "nan")]
    pub rel_se: f64,
    /// s^2 / SE^2.
    #[serde(default = "nan")]
    pub n_eff: f64,
    /// Integrated autocorrelation time (units of t, s).
    #[serde(default = "nan")]
    pub tau_int: f64,
    /// Whether Sokal's window closed.
    pub tau_converged: bool,
    /// Least-squares slope over the window (units of x per unit of t).
    #[serde(default = "nan")]
    pub trend_slope: f64,
    /// |slope| / SE(slope), the SE inflated by n / n_eff.
    #[serde(default = "nan")]
    pub trend_z: f64,
    /// MSER's minimum lies at its search limit.
    pub mser_at_limit: bool,
    /// The block-averaging plateau was reached.
    pub block_plateau: bool,
    /// Window length (units of t) this run needs for the precision at the
    /// current estimates: max(min_n_eff, (s / (P |mean|))^2) tau_int.
    #[serde(default = "nan")]
    pub needed_window: f64,
    /// The SE from the spread of independent windows (part of the SE used): the
    /// window cut into k equal parts, each at least 5 tau_int long (k at
    /// most 8, at least 3, else 0), SE = s.d.(part means) / sqrt(k). Its
    /// own relative uncertainty is 1/sqrt(2 (k - 1)) (27 % at k = 8).
    #[serde(default = "nan")]
    pub se_windows: f64,
    /// That k (0: the window is too short for three parts).
    #[serde(default)]
    pub n_windows: usize,
}

fn nan() -> f64 {
    f64::NAN
}

impl Check {
    /// The window length this check has (units of t).
    pub fn window(&self) -> f64 {
        (self.window_end - self.window_start).max(0.0)
    }

    /// Roughly how much longer (units of t) the run must go on to meet `c`
    /// (the run's criteria now, which may be stricter than those the check
    /// was made with): the longest of
    /// - the window the correlation time and the fluctuation call for,
    ///   max(min_n_eff, (s / (P |mean|))^2) tau_int, less the window there
    ///   is;
    /// - the growth that brings the SE used to the precision, window
    ///   ((SE / (P |mean|))^2 - 1), with SE ~ window^(-1/2);
    /// - the growth that brings the effective samples (from the SE used) to
    ///   min_n_eff, window (min_n_eff / n_eff - 1);
    /// - the time to `at_least`.
    ///
    /// The first alone says 0 while the largest of the SEs is still above
    /// the precision, and a campaign then showed "0.0 s of shear left" for
    /// a run that went on for minutes. 0 only where the precision, the
    /// effective samples and the time are met (a trend can still keep the
    /// run going);
    /// NaN fields (older records) leave their part out.
    pub fn shear_left(&self, c: &Criteria) -> f64 {
        let have = self.window();
        let cv = self.std_dev / self.mean.abs();
        let by_tau = c.min_n_eff.max((cv / c.precision).powi(2)) * self.tau_int - have;
        let by_se = if self.rel_se > c.precision {
            have * ((self.rel_se / c.precision).powi(2) - 1.0)
        } else {
            0.0
        };
        let by_n_eff = if self.n_eff < c.min_n_eff {
            have * (c.min_n_eff / self.n_eff - 1.0)
        } else {
            0.0
        };
        let by_time = c.at_least - self.window_end;
        // f64::max leaves a NaN operand out.
        let left = by_tau.max(by_se).max(by_n_eff).max(by_time).max(0.0);
        if left.is_finite() {
            left
        } else {
            f64::INFINITY
        }
    }
}

/// The SE of the mean of `w` from the spread of `k` equal parts' means.
pub fn window_spread_se(w: &[f64], k: usize) -> f64 {
    if k < 2 || w.len() < k {
        return f64::NAN;
    }
    let len = w.len() / k;
    let means: Vec<f64> = (0..k)
        .map(|i| w[i * len..(i + 1) * len].iter().sum::<f64>() / len as f64)
        .collect();
    let m = means.iter().sum::<f64>() / k as f64;
    let var = means.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (k as f64 - 1.0);
    (var / k as f64).sqrt()
}

/// The least-squares slope of `x` against `t` and its naive standard error.
fn slope(t: &[f64], x: &[f64]) -> (f64, f64) {
    let n = t.len() as f64;
    let mt = t.iter().sum::<f64>() / n;
    let mx = x.iter().sum::<f64>() / n;
    let sxx: f64 = t.iter().map(|v| (v - mt).powi(2)).sum();
    let sxy: f64 = t.iter().zip(x).map(|(a, b)| (a - mt) * (b - mx)).sum();
    let b = sxy / sxx;
    let a = mx - b * mt;
    let rss: f64 = t
        .iter()
        .zip(x)
        .map(|(a0, b0)| (b0 - a - b * a0).powi(2))
        .sum();
    (b, (rss / (n - 2.0).max(1.0) / sxx).sqrt())
}

/// The SE of the mean of a steady window ([`mean_se`]) and its parts.
#[derive(Clone, Copy, Debug)]
pub struct MeanSe {
    /// The SE used: the largest of the block SE, `se_tau` and `se_windows`.
    pub se: f64,
    /// The window's integrated autocorrelation time (infinite below 8
    /// samples).
    pub tau: AutocorrelationTime,
    /// s sqrt(tau_int / n).
    pub se_tau: f64,
    /// The spread of `n_windows` windows' means (NaN without 3 of at least
    /// 5 tau_int).
    pub se_windows: f64,
    /// Those windows (0: none).
    pub n_windows: usize,
}

/// The SE of the mean of the steady window `w` (standard deviation
/// `std_dev`) given its block-averaging SE `block_se`: the largest of that,
/// s sqrt(tau_int / n) and the spread of 3 to 8 independent windows' means
/// (each at least 5 tau_int), since the blocks of a short window can see
/// too few blocks (seed 10's paired difference over 94 stamps: a block SE
/// of 2.0e-4 N m, the naive s / sqrt(n) 1.8e-3) and the tau_int of a short
/// window is biased low. Used by [`check`] for a run and by
/// [`super::paired`] for a mean paired difference.
pub fn mean_se(w: &[f64], block_se: f64, std_dev: f64) -> Result<MeanSe, String> {
    let n = w.len();
    let tau = if n >= 8 {
        autocorrelation_time(w)?
    } else {
        AutocorrelationTime {
            tau_samples: f64::INFINITY,
            window: 0,
            converged: false,
        }
    };
    let se_tau = std_dev * (tau.tau_samples / n as f64).sqrt();
    // The spread of independent windows' means (each at least 5 tau_int):
    // it sees fluctuations slower than the blocks and than the tau_int of a
    // short window (which is biased low), so the SE used is the largest of
    // the three (the first long paper runs: window-means SEs up to 1.6 times
    // the block SE, session-8 campaign).
    let n_windows = if tau.tau_samples.is_finite() {
        ((n as f64 / (5.0 * tau.tau_samples)).floor() as usize).min(8)
    } else {
        0
    };
    let n_windows = if n_windows >= 3 { n_windows } else { 0 };
    let se_windows = if n_windows > 0 {
        window_spread_se(w, n_windows)
    } else {
        f64::NAN
    };
    let se = if se_windows.is_finite() {
        block_se.max(se_tau).max(se_windows)
    } else {
        block_se.max(se_tau)
    };
    Ok(MeanSe {
        se,
        tau,
        se_tau,
        se_windows,
        n_windows,
    })
}

/// Apply the rule (module doc) to `x` sampled at the equally spaced times
/// `t`. Errors for series too short to analyse (fewer than 20 samples) or
/// unequal spacing.
pub fn check(t: &[f64], x: &[f64], c: &Criteria) -> Result<Check, String> {
    c.validate()?;
    let s = steady::steady_state(t, x, Truncation::default(), PlateauRule::Lee2011)?;
    let w = &x[s.start_index..];
    let tw = &t[s.start_index..];
    let dt = if t.len() > 1 {
        (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64
    } else {
        0.0
    };
    let n = w.len();
    let MeanSe {
        se,
        tau,
        se_tau,
        se_windows,
        n_windows,
    } = mean_se(w, s.se, s.std_dev)?;
    let n_eff = if se > 0.0 {
        (s.std_dev / se).powi(2)
    } else {
        n as f64
    };
    let (b, se_b) = if n >= 3 {
        slope(tw, w)
    } else {
        (f64::NAN, f64::NAN)
    };
    let inflate = (n as f64 / n_eff.max(1e-300)).max(1.0).sqrt();
    let z = if se_b > 0.0 {
        (b / (se_b * inflate)).abs()
    } else if b == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    let mean = s.mean;
    let rel_se = if mean != 0.0 {
        se / mean.abs()
    } else {
        f64::INFINITY
    };
    let mser_at_limit = s.mser.is_some_and(|m| m.at_limit);
    let mut reasons = Vec::new();
    if mser_at_limit {
        reasons.push(
            "transient not over: MSER-5's minimum is at its limit (half the series)".to_string(),
        );
    }
    if !s.block.plateau_reached {
        reasons.push("no block-averaging plateau yet (window too short)".to_string());
    }
    if n_eff < c.min_n_eff {
        reasons.push(format!(
            "{n_eff:.1} effective samples, {:.0} needed",
            c.min_n_eff
        ));
    }
    if z.is_nan() || z >= c.trend_z {
        reasons.push(format!(
            "trend in the window: slope {b:.3e} per unit time is {z:.2} standard errors from 0 (limit {})",
            c.trend_z
        ));
    }
    let steady = reasons.is_empty();
    if rel_se > c.precision {
        reasons.push(format!(
            "standard error {:.2} % of the mean, {:.2} % asked",
            100.0 * rel_se,
            100.0 * c.precision
        ));
    }
    let end = t.last().copied().unwrap_or(f64::NEG_INFINITY);
    // A float's rounding of the same step's time does not keep a run going.
    let reached = end >= c.at_least - 1e-9 * c.at_least.max(1.0);
    if !reached {
        reasons.push(format!(
            "runs at least to t = {:.3} (the end of the runs it pairs with), at {end:.3}",
            c.at_least
        ));
    }
    let tau_t = tau.tau_samples * dt;
    let cv = if mean != 0.0 {
        s.std_dev / mean.abs()
    } else {
        f64::INFINITY
    };
    // From tau_int, not from the largest SE: a maximum of noisy estimates
    // is biased high, and a run that falls short of the precision at this
    // window is simply continued (the campaign checks again).
    let needed_window = (c.min_n_eff.max((cv / c.precision).powi(2))) * tau_t;
    let precise = steady && rel_se <= c.precision && reached;
    let done = match c.paired {
        None => precise,
        Some(p) => steady && p.stop_at.is_some_and(|s| end >= s - 1e-9 * s.max(1.0)),
    };
    Ok(Check {
        steady,
        precise,
        reasons,
        done,
        window_start: s.start_time,
        window_end: s.end_time,
        n_samples: n,
        mean,
        std_dev: s.std_dev,
        se,
        se_block: s.se,
        se_tau,
        rel_se,
        n_eff,
        tau_int: tau_t,
        tau_converged: tau.converged,
        trend_slope: b,
        trend_z: z,
        mser_at_limit,
        block_plateau: s.block.plateau_reached,
        needed_window,
        se_windows,
        n_windows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::testing::{ar1, Rng};

    fn times(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|i| i as f64 * dt).collect()
    }

    #[test]
    fn autocorrelation_time_of_ar1_matches_analytic() {
        // AR(1): tau_int = (1 + phi) / (1 - phi) = 19 for phi = 0.9. With
        // n = 2^17 the estimate's relative error is about
        // sqrt(2 (2M + 1) / n) = 0.06 (Sokal eq. 3.19, M ~ 5 tau = 95); the
        // window cuts the tail sum phi^k beyond M ~ 95 (phi^95 = 5e-5,
        // negligible). Tolerance 3 sigma = 18 %.
        let x = ar1(1 << 17, 0.9, 0.0, 99);
        let a = autocorrelation_time(&x).unwrap();
        assert!(a.converged);
        assert!((a.tau_samples / 19.0 - 1.0).abs() < 0.18, "{a:?}");
        // White noise: tau_int = 1 within 3 sigma of sqrt(2 (2M+1)/n) with
        // M ~ 5.
        let mut r = Rng(3);
        let w: Vec<f64> = (0..1 << 14).map(|_| r.normal()).collect();
        let a = autocorrelation_time(&w).unwrap();
        assert!((a.tau_samples - 1.0).abs() < 0.1, "{a:?}");
        // Constant: tau 1 by convention; too short: refused.
        assert_eq!(autocorrelation_time(&[1.0; 16]).unwrap().tau_samples, 1.0);
        assert!(autocorrelation_time(&[1.0; 4]).is_err());
    }

    #[test]
    fn slow_ramp_never_passes() {
        // A ramp of 20 % of the mean per 1,000 samples (per 110 correlation
        // times) under noise of 30 % of the mean (the torque's level), with
        // the default 2 % precision, checked every 2,500 samples as a run
        // grows. The SE first falls below 2 % near 1,000 samples, where the
        // drift over the window is about 10 SE (trend z about 3 > 2); later
        // the drift only grows against the error. At no length may the rule
        // stop the run.
        // (The test's limit: a drift below about sqrt(12) z = 7 SE over the
        // window cannot be told from noise; see the module doc.)
        let phi = 0.8; // tau_int = 9 samples
        let full = ar1(100_000, phi, 0.0, 5);
        let mut passes = 0;
        for n in (500..=100_000).step_by(2_500) {
            let x: Vec<f64> = full[..n]
                .iter()
                .enumerate()
                .map(|(i, e)| 1.0 + 0.3 * e * (1.0 - phi * phi).sqrt() + 0.2 * i as f64 / 1000.0)
                .collect();
            let c = check(&times(n, 0.01), &x, &Criteria::default()).unwrap();
            if c.precise {
                passes += 1;
                eprintln!("ramp passed at n = {n}: {c:?}");
            }
        }
        assert_eq!(passes, 0);
    }

    #[test]
    fn stationary_ar1_passes_once_it_has_the_samples_its_correlation_time_needs() {
        // AR(1) phi = 0.95 (tau_int = 39 samples), s = 3.2, mean 100:
        // cv = 0.032; at P = 0.2 % the window needs (cv/P)^2 tau = 256 x 39
        // = 10,000 samples (and 30 x 39 = 1,170 for n_eff). At a third of
        // that the SE is sqrt(3) times too large: never precise. At three
        // times it, the SE is 0.58 P on average and its estimate scatters by
        // about 10 %: precise unless the trend test (5 % false alarms at
        // z = 2) or an MSER cut disagrees; at least 8 of 10 seeds pass.
        let phi = 0.95;
        let crit = Criteria {
            precision: 0.002,
            ..Criteria::default()
        };
        let need = 10_000usize;
        let mut passed = 0;
        for seed in 0..10 {
            let x = ar1(3 * need, phi, 100.0, 1000 + seed);
            let short = check(&times(need / 3, 0.01), &x[..need / 3], &crit).unwrap();
            assert!(!short.precise, "seed {seed}: {short:?}");
            let long = check(&times(3 * need, 0.01), &x, &crit).unwrap();
            // The needed window is estimated within a factor 1.5.
            let want = need as f64 * 0.01;
            assert!(
                (long.needed_window / want).ln().abs() < 1.5f64.ln(),
                "seed {seed}: needed {} s, want {want} s",
                long.needed_window
            );
            assert!(
                (long.tau_int / 0.39 - 1.0).abs() < 0.3,
                "seed {seed}: tau {}",
                long.tau_int
            );
            if long.precise {
                passed += 1;
            } else {
                eprintln!("seed {seed} not precise: {:?}", long.reasons);
            }
        }
        assert!(passed >= 8, "{passed} of 10 passed");
    }

    #[test]
    fn step_change_restarts_the_window() {
        // Noise of s.d. 1 around 10, then a step to 15 at sample 3,000.
        let mut r = Rng(11);
        let make = |n: usize, r: &mut Rng| -> Vec<f64> {
            (0..n)
                .map(|i| if i < 3_000 { 10.0 } else { 15.0 } + r.normal())
                .collect()
        };
        // The step in the series' second half: not steady (MSER cannot cut
        // past the middle).
        let x = make(5_000, &mut r);
        let c = check(&times(5_000, 0.01), &x, &Criteria::default()).unwrap();
        assert!(!c.steady, "{c:?}");
        // With enough data after it, the window starts at the step and the
        // mean is the new level.
        let x = make(12_000, &mut r);
        let c = check(&times(12_000, 0.01), &x, &Criteria::default()).unwrap();
        assert!(c.steady, "{c:?}");
        assert!(
            (29.9..=30.5).contains(&c.window_start),
            "window starts at {} s",
            c.window_start
        );
        assert!((c.mean - 15.0).abs() < 4.0 * c.se, "{c:?}");
    }

    #[test]
    fn window_spread_agrees_with_the_reported_error_on_ar1() {
        // Mean over 40 seeds of se_windows / se (AR(1), phi = 0.95, 40,000
        // samples: 8 windows of 5,000 = 128 tau each). Each ratio scatters
        // by 1/sqrt(14) = 27 %; their mean by 4 %; tolerance 15 % (3 sigma
        // plus the small-sample bias of a standard deviation from 8 values,
        // c4(8) = 0.965).
        let mut sum = 0.0;
        for seed in 0..40 {
            let x = ar1(40_000, 0.95, 100.0, 500 + seed);
            let c = check(&times(40_000, 0.01), &x, &Criteria::default()).unwrap();
            assert_eq!(c.n_windows, 8);
            // Against the other two estimates (the SE used includes it).
            sum += c.se_windows / c.se_block.max(c.se_tau);
            assert!(c.se >= c.se_windows && c.se >= c.se_block.max(c.se_tau));
        }
        let r = sum / 40.0;
        assert!((r - 1.0).abs() < 0.15, "mean se_windows / se = {r}");
        assert!(window_spread_se(&[1.0, 2.0], 3).is_nan());
    }

    #[test]
    fn a_check_with_nan_fields_reads_back_from_json() {
        // Regression: se_windows is NaN when the window is too short for
        // three parts; serde_json writes NaN as null and reading it back
        // failed, so run summaries with a check could not be read.
        let x = ar1(30, 0.9, 1.0, 1);
        let c = check(&times(30, 0.01), &x, &Criteria::default()).unwrap();
        assert!(c.se_windows.is_nan() && c.n_windows == 0);
        let json = serde_json::to_string(&c).unwrap();
        assert!(json.contains("\"se_windows\":null"), "{json}");
        let back: Check = crate::json::from_str(&json).unwrap();
        assert!(back.se_windows.is_nan());
        assert_eq!(back.mean, c.mean);
    }

    #[test]
    fn criteria_are_checked() {
        let t = times(100, 0.01);
        let x = vec![1.0; 100];
        for bad in [0.0, -0.01, 1.5, f64::NAN] {
            let c = Criteria {
                precision: bad,
                ..Criteria::default()
            };
            assert!(check(&t, &x, &c).unwrap_err().contains("precision"));
        }
        let c = Criteria {
            min_n_eff: 1.0,
            ..Criteria::default()
        };
        assert!(check(&t, &x, &c).unwrap_err().contains("min_n_eff"));
    }

    /// Seed 6's 200 nl branch (session 19): its window (11.6 s) was longer
    /// than the one its correlation time called for (9.8 s), but the SE
    /// used (the window means', 3.17 %) was above the 3 % asked, so the run
    /// went on while the campaign said "0.0 s of shear left".
    #[test]
    fn a_run_short_of_its_precision_is_not_reported_at_its_window() {
        let k: Check = serde_json::from_str(
            r#"{"steady": true, "precise": false, "reasons": [],
                "window_start": 11.404726385687935, "window_end": 22.999364954836057,
                "n_samples": 1161, "mean": 0.1420005518156533, "std_dev": 0.03221546454479,
                "se": 0.004504167253781587, "se_block": 0.004148729771942516,
                "se_tau": 0.00392220134194048, "rel_se": 0.03171936444042096,
                "n_eff": 51.15637693864307, "tau_int": 0.1720134542761295,
                "tau_converged": true, "trend_slope": 0.0000151947, "trend_z": 0.0113,
                "mser_at_limit": false, "block_plateau": true,
                "needed_window": 9.837135195052111,
                "se_windows": 0.004504167253781587, "n_windows": 8}"#,
        )
        .unwrap();
        let c = Criteria {
            precision: 0.03,
            ..Criteria::default()
        };
        assert!(k.needed_window < k.window(), "the case: {k:?}");
        // SE ~ window^(-1/2): window ((rel_se / P)^2 - 1), to rounding.
        let want = k.window() * ((k.rel_se / 0.03).powi(2) - 1.0);
        let left = k.shear_left(&c);
        assert!(left > 1.0, "{left}");
        assert!((left / want - 1.0).abs() < 1e-12, "{left} against {want}");
        // A stricter precision than the check's asks for more.
        let c2 = Criteria {
            precision: 0.02,
            ..c
        };
        assert!(k.shear_left(&c2) > 10.0 * left, "{}", k.shear_left(&c2));
        // Met: nothing left. A record without the SE fields: the
        // correlation-time part alone.
        let c4 = Criteria {
            precision: 0.04,
            ..c
        };
        assert_eq!(k.shear_left(&c4), 0.0);
        let old = Check {
            rel_se: f64::NAN,
            n_eff: f64::NAN,
            ..k.clone()
        };
        let by_tau = (k.std_dev / k.mean / 0.02).powi(2).max(30.0) * k.tau_int - k.window();
        assert!((old.shear_left(&c2) / by_tau - 1.0).abs() < 1e-12);
        assert_eq!(old.shear_left(&c), 0.0);
    }

    /// On AR(1) series whose needed length is known (10,000 samples at
    /// phi = 0.95 and P = 0.2 %, the test above), a third of it falls short
    /// and its estimate of what is left brings it to the needed length
    /// within a factor 2 (the SE of a short series scatters by about 25 %,
    /// squared in the estimate); a series three times as long has little
    /// or nothing left.
    #[test]
    fn shear_left_on_ar1_points_at_the_needed_length() {
        let crit = Criteria {
            precision: 0.002,
            ..Criteria::default()
        };
        let need = 10_000usize;
        for seed in 0..10 {
            let x = ar1(3 * need, 0.95, 100.0, 1000 + seed);
            let short = check(&times(need / 3, 0.01), &x[..need / 3], &crit).unwrap();
            let total = short.window() + short.shear_left(&crit);
            let want = need as f64 * 0.01;
            assert!(
                (total / want).ln().abs() < 2f64.ln(),
                "seed {seed}: {total} s against {want} s"
            );
            let long = check(&times(3 * need, 0.01), &x, &crit).unwrap();
            assert!(
                long.shear_left(&crit) < 0.5 * long.window(),
                "seed {seed}: {}",
                long.shear_left(&crit)
            );
        }
    }

    /// A series bound to a time (the dry continuation to its wet
    /// branches' end) is not precise before it, whatever its SE, says why
    /// and counts the time in what is left; reached (to rounding), the
    /// check is the one without the bound. The bound is not written when
    /// 0, so older goals read and compare the same.
    #[test]
    fn a_series_bound_to_a_time_is_not_precise_before_it() {
        let (t, x) = (times(3000, 0.01), ar1(3000, 0.5, 100.0, 7));
        let c = Criteria {
            precision: 0.01,
            min_n_eff: 5.0,
            ..Criteria::default()
        };
        let free = check(&t, &x, &c).unwrap();
        assert!(free.precise, "{free:?}");
        let bound = check(
            &t,
            &x,
            &Criteria {
                at_least: 40.0,
                ..c
            },
        )
        .unwrap();
        assert!(bound.steady && !bound.precise, "{bound:?}");
        assert!(
            bound
                .reasons
                .iter()
                .any(|r| r.contains("at least to t = 40.000")),
            "{:?}",
            bound.reasons
        );
        let left = bound.shear_left(&Criteria {
            at_least: 40.0,
            ..c
        });
        assert!((left - (40.0 - t[2999])).abs() < 1e-9, "{left}");
        // The bound at the series' last time, as another run's series
        // writes it (the same steps): met.
        let end: f64 = format!("{}", t[2999]).parse().unwrap();
        let at_end = check(&t, &x, &Criteria { at_least: end, ..c }).unwrap();
        assert_eq!(at_end, free);
        let json = serde_json::to_string(&c).unwrap();
        assert!(!json.contains("at_least"), "{json}");
        let old: Criteria =
            serde_json::from_str(r#"{"precision": 0.02, "min_n_eff": 30.0, "trend_z": 2.0}"#)
                .unwrap();
        assert_eq!(old, Criteria::default());
        assert!(Criteria {
            at_least: -1.0,
            ..c
        }
        .validate()
        .unwrap_err()
        .contains("at_least"));
    }

    /// A paired goal (`campaign --pair-precision`) is done only at its stop
    /// time, steady, precise or not: not before the campaign sets it (a
    /// precise series goes on, the pair decides), not before the series
    /// reaches it, and then whatever the series' own SE. Without a paired
    /// goal, done is precise; the goal is not written when absent.
    #[test]
    fn a_paired_goal_is_done_at_its_stop_time_whatever_its_own_precision() {
        let (t, x) = (times(3000, 0.01), ar1(3000, 0.5, 100.0, 7));
        let loose = Criteria {
            precision: 0.01,
            min_n_eff: 5.0,
            ..Criteria::default()
        };
        let tight = Criteria {
            precision: 1e-6,
            ..loose
        };
        let end: f64 = format!("{}", t[2999]).parse().unwrap();
        let paired = |c: Criteria, stop_at: Option<f64>| Criteria {
            paired: Some(Paired {
                precision: 0.15,
                yardstick_n: None,
                stop_at,
            }),
            ..c
        };
        let free = check(&t, &x, &loose).unwrap();
        assert!(free.precise && free.done, "{free:?}");
        assert!(!check(&t, &x, &tight).unwrap().done);
        for (c, done) in [
            (paired(loose, None), false),
            (paired(loose, Some(end + 0.5)), false),
            (paired(tight, Some(end + 0.5)), false),
            (paired(tight, Some(end)), true),
            (paired(tight, Some(0.5 * end)), true),
            (paired(loose, Some(end)), true),
        ] {
            let k = check(&t, &x, &c).unwrap();
            assert_eq!(k.done, done, "{c:?}: {k:?}");
            assert!(k.steady, "{k:?}");
            // The paired goal leaves the rest of the check as it was.
            assert_eq!(
                k.precise,
                check(&t, &x, &Criteria { paired: None, ..c })
                    .unwrap()
                    .precise
            );
        }
        // Not steady (a ramp): not done at the stop time either.
        let ramp: Vec<f64> = x.iter().zip(&t).map(|(v, ti)| v + 20.0 * ti).collect();
        let k = check(&t, &ramp, &paired(loose, Some(end))).unwrap();
        assert!(!k.steady && !k.done, "{k:?}");
        assert!(!serde_json::to_string(&loose).unwrap().contains("paired"));
        for bad in [f64::NAN, 0.0, 1.0] {
            let c = Criteria {
                paired: Some(Paired {
                    precision: bad,
                    yardstick_n: None,
                    stop_at: None,
                }),
                ..loose
            };
            assert!(
                c.validate().unwrap_err().contains("pair precision"),
                "{bad}"
            );
        }
        assert!(paired(loose, Some(-1.0))
            .validate()
            .unwrap_err()
            .contains("stop_at"));
        for bad in [f64::NAN, 0.0, -33.46, f64::INFINITY] {
            let c = Criteria {
                paired: Some(Paired {
                    precision: 0.15,
                    yardstick_n: Some(bad),
                    stop_at: None,
                }),
                ..loose
            };
            assert!(c.validate().unwrap_err().contains("yardstick"), "{bad}");
        }
    }

    /// A run stopped at its own precision (SE / |mean| at most P, the
    /// rule of every dry run and of seeds 1 to 7's branches) is stopped
    /// sooner where its running mean has fluctuated up, since the bound
    /// grows with |mean|: the same kind of bias as the paired rule on its
    /// own difference (`pair.rs`), but of the order of P squared instead
    /// of the difference's relative error. 4000 synthetic dry runs shaped
    /// like the paper runs (AR(1) rows every 0.01 s, tau_int 0.04 s, mean
    /// 0.112 N m, s.d. 0.024 N m), checked once a 1 s turn at P = 3 %
    /// (`--precision 0.03`): the mean they stop on must be within 0.5 %
    /// of the truth, a quarter of T0's 2.1 % relative SE in the pool, and
    /// the Monte Carlo SE (a stopped mean's 3 % over sqrt(4000), 0.05 %)
    /// lets it be read to a tenth of that. Measured: printed with
    /// `--nocapture`.
    #[test]
    fn a_stop_on_the_runs_own_precision_leaves_its_mean_within_half_a_percent() {
        use rayon::prelude::*;
        let (mean, sd, phi, rows) = (0.112, 0.024, 0.6f64, 3000);
        let t = times(rows, 0.01);
        let crit = Criteria {
            precision: 0.03,
            min_n_eff: 30.0,
            ..Criteria::default()
        };
        let stopped: Vec<(f64, f64)> = (0..4000u64)
            .into_par_iter()
            .map(|seed| {
                let x: Vec<f64> = ar1(rows, phi, 0.0, 7000 + seed)
                    .into_iter()
                    .map(|v| mean + sd * (1.0 - phi * phi).sqrt() * v)
                    .collect();
                (1..=rows / 100)
                    .find_map(|turn| {
                        let n = 100 * turn;
                        let c = check(&t[..n], &x[..n], &crit).ok()?;
                        c.precise.then_some((c.mean, turn as f64))
                    })
                    .expect("every run reaches 3 % within 30 s")
            })
            .collect();
        use statrs::statistics::Statistics;
        let n = stopped.len() as f64;
        let rel: Vec<f64> = stopped.iter().map(|(m, _)| m / mean - 1.0).collect();
        let bias = rel.iter().mean();
        let se = rel.iter().std_dev() / n.sqrt();
        let shear = stopped.iter().map(|(_, s)| s).mean();
        eprintln!(
            "own precision 3 %: relative bias of the stopped mean {bias:+.5} +- {se:.5}, stopped after {shear:.2} s on average"
        );
        assert!(bias.abs() < 0.005, "relative bias {bias:+.5} +- {se:.5}");
        assert!(se < 0.001, "Monte Carlo SE {se:.5}");
    }
}
