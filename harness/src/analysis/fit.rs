//! Straight-line least-squares fits and the macroscopic torque relation of
//! the paper (eqs. 6, 7, 9, 10 and 12).
//!
//! * [`wls_line`]: weighted least squares y = A + B x with per-point standard
//!   errors sigma_i (weights w_i = 1 / sigma_i^2), formulas of Bevington &
//!   Robinson, "Data Reduction and Error Analysis for the Physical Sciences",
//!   3rd ed. (2003), eqs. 6.12 and 6.21, evaluated about the weighted mean of x
//!   for numerical stability.
//! * [`ols_line`]: unweighted fit (all sigma equal and unknown), standard
//!   errors from the residuals, s^2 = RSS / (n - 2).
//! * [`fit_through_origin`] and [`fit_c_prime`]: y = c' x, used for eq. 12,
//!   T = c' M (mu P_avg + c).
//! * [`rupture_ratio_check`]: a / a' = b / b' = 1 + theta / 2 (eq. 4 used in
//!   eqs. 6 vs 7 and 9 vs 10).
//!
//! Confidence intervals are two-sided 90 % intervals, estimate +- t_{0.95, dof}
//! SE, with the Student t quantile of `statrs`.
//!
//! Standard-error scaling ([`SeScaling`]): with known sigma_i the covariance
//! of the parameters is the inverse of the weighted normal matrix (unscaled).
//! When the scatter is larger than the stated errors (chi^2/dof > 1) those
//! SEs are too small; multiplying them by the Birge ratio sqrt(chi^2/dof)
//! (R. T. Birge, Phys. Rev. 40, 207 (1932)) gives SEs consistent with the
//! scatter. The default, [`SeScaling::Auto`], scales only when chi^2/dof > 1
//! (never shrinks the stated errors); `Always` scales in every case (what
//! `numpy.polyfit(cov=True)` and an OLS fit do), `Never` keeps the stated
//! errors. Every result says whether it was scaled.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// When to multiply the standard errors of a weighted fit by the Birge ratio
/// sqrt(chi^2 / dof).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum SeScaling {
    /// Scale only when chi^2/dof > 1 (default).
    #[default]
    Auto,
    /// Always scale (SEs from the scatter of the residuals).
    Always,
    /// Never scale (SEs from the stated sigma_i only).
    Never,
}

impl SeScaling {
    fn applies(self, chi2_per_dof: f64) -> bool {
        match self {
            SeScaling::Auto => chi2_per_dof > 1.0,
            SeScaling::Always => true,
            SeScaling::Never => false,
        }
    }
}

/// Result of a straight-line fit y = A + B x.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LineFit {
    /// Number of points.
    pub n: usize,
    /// Degrees of freedom, n - 2.
    pub dof: usize,
    /// Intercept A (units of y).
    pub a: f64,
    /// Slope B (units of y per unit of x).
    pub b: f64,
    /// Standard error of A (scaled when `scaled`).
    pub se_a: f64,
    /// Standard error of B (scaled when `scaled`).
    pub se_b: f64,
    /// Covariance of A and B (scaled when `scaled`).
    pub cov_ab: f64,
    /// chi^2 = sum w_i (y_i - A - B x_i)^2 (w_i = 1 for an unweighted fit,
    /// where it is the residual sum of squares).
    pub chi2: f64,
    /// chi^2 / dof (for an unweighted fit: the residual variance s^2).
    pub chi2_per_dof: f64,
    /// Whether the SEs were multiplied by sqrt(chi^2/dof).
    pub scaled: bool,
    /// Whether the fit was weighted by 1/sigma_i^2.
    pub weighted: bool,
    /// Student t quantile t_{0.95, dof} used for the 90 % intervals.
    pub t90: f64,
    /// 90 % confidence interval of A, [A - t90 se_a, A + t90 se_a].
    pub ci90_a: [f64; 2],
    /// 90 % confidence interval of B, [B - t90 se_b, B + t90 se_b].
    pub ci90_b: [f64; 2],
}

impl LineFit {
    /// Value of the fitted line at x: A + B x.
    pub fn eval(&self, x: f64) -> f64 {
        self.a + self.b * x
    }
}

/// Quantile (inverse CDF) of Student's t distribution with `dof` degrees of
/// freedom at probability `p` in (0, 1). Non-integer dof (Welch-Satterthwaite)
/// are allowed; dof = infinity gives the standard normal quantile.
pub fn student_t_quantile(p: f64, dof: f64) -> Result<f64, String> {
    if !(p > 0.0 && p < 1.0) {
        return Err(format!("probability {p} is not inside (0, 1)"));
    }
    if dof.is_nan() || dof <= 0.0 {
        return Err(format!("degrees of freedom {dof} must be positive"));
    }
    if dof.is_infinite() || dof > 1e8 {
        let n = Normal::new(0.0, 1.0).map_err(|e| e.to_string())?;
        return Ok(n.inverse_cdf(p));
    }
    let t = StudentsT::new(0.0, 1.0, dof).map_err(|e| format!("Student t({dof}): {e}"))?;
    Ok(t.inverse_cdf(p))
}

/// t_{0.95, dof}: the factor of the SE giving a two-sided 90 % interval.
pub fn t90(dof: f64) -> Result<f64, String> {
    student_t_quantile(0.95, dof)
}

fn check_xy(x: &[f64], y: &[f64], min_n: usize) -> Result<(), String> {
    if x.len() != y.len() {
        return Err(format!("x has {} values but y has {}", x.len(), y.len()));
    }
    if x.len() < min_n {
        return Err(format!(
            "a fit needs at least {min_n} points, got {}",
            x.len()
        ));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(format!("x[{i}] = {} is not finite", x[i]));
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(format!("y[{i}] = {} is not finite", y[i]));
    }
    Ok(())
}

fn check_sigma(sigma: &[f64], n: usize) -> Result<(), String> {
    if sigma.len() != n {
        return Err(format!(
            "sigma has {} values but there are {n} points",
            sigma.len()
        ));
    }
    if let Some(i) = sigma.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(format!(
            "sigma[{i}] = {} must be finite and positive",
            sigma[i]
        ));
    }
    Ok(())
}

/// Core of both line fits: weights w_i, returns the fit with unscaled
/// covariance multiplied by `scale2` when `scaled`.
fn line_core(
    x: &[f64],
    y: &[f64],
    w: &[f64],
    weighted: bool,
    scaling: SeScaling,
) -> Result<LineFit, String> {
    let n = x.len();
    let sw: f64 = w.iter().sum();
    let xm = x.iter().zip(w).map(|(x, w)| w * x).sum::<f64>() / sw;
    let ym = y.iter().zip(w).map(|(y, w)| w * y).sum::<f64>() / sw;
    let mut sxx = 0.0;
    let mut sxy = 0.0;
    for i in 0..n {
        let dx = x[i] - xm;
        sxx += w[i] * dx * dx;
        sxy += w[i] * dx * (y[i] - ym);
    }
    if sxx.is_nan() || sxx <= 0.0 {
        return Err("all x values are equal: the slope is undefined".into());
    }
    let b = sxy / sxx;
    let a = ym - b * xm;
    let chi2: f64 = (0..n).map(|i| w[i] * (y[i] - a - b * x[i]).powi(2)).sum();
    let dof = n - 2;
    let chi2_per_dof = chi2 / dof as f64;
    // Unscaled covariance about the origin (Bevington eq. 6.21 rewritten
    // about the weighted mean): var B = 1/Sxx, var A = 1/Sw + xm^2/Sxx,
    // cov = -xm/Sxx.
    let mut var_b = 1.0 / sxx;
    let mut var_a = 1.0 / sw + xm * xm / sxx;
    let mut cov = -xm / sxx;
    let scaled = scaling.applies(chi2_per_dof);
    if scaled {
        var_a *= chi2_per_dof;
        var_b *= chi2_per_dof;
        cov *= chi2_per_dof;
    }
    let t = t90(dof as f64)?;
    let (se_a, se_b) = (var_a.sqrt(), var_b.sqrt());
    Ok(LineFit {
        n,
        dof,
        a,
        b,
        se_a,
        se_b,
        cov_ab: cov,
        chi2,
        chi2_per_dof,
        scaled,
        weighted,
        t90: t,
        ci90_a: [a - t * se_a, a + t * se_a],
        ci90_b: [b - t * se_b, b + t * se_b],
    })
}

/// Weighted least-squares straight line y = A + B x with per-point standard
/// errors `sigma` (weights 1/sigma_i^2).
///
/// A = ybar - B xbar, B = Sxy / Sxx with xbar = sum w x / sum w,
/// Sxx = sum w (x - xbar)^2, Sxy = sum w (x - xbar)(y - ybar); unscaled
/// var B = 1/Sxx, var A = 1/sum w + xbar^2/Sxx, cov(A, B) = -xbar/Sxx
/// (Bevington & Robinson eqs. 6.12, 6.21). `scaling` decides whether these are
/// multiplied by chi^2/dof (see the module doc; default `Auto`: when
/// chi^2/dof > 1). Needs n >= 3 (dof >= 1 for the t interval).
pub fn wls_line(
    x: &[f64],
    y: &[f64],
    sigma: &[f64],
    scaling: SeScaling,
) -> Result<LineFit, String> {
    check_xy(x, y, 3)?;
    check_sigma(sigma, x.len())?;
    let w: Vec<f64> = sigma.iter().map(|s| 1.0 / (s * s)).collect();
    line_core(x, y, &w, true, scaling)
}

/// Unweighted (ordinary) least-squares straight line y = A + B x, for points
/// whose errors are equal and unknown: the SEs come from the residuals,
/// s^2 = RSS/(n - 2), var B = s^2/Sxx, var A = s^2 (1/n + xbar^2/Sxx).
/// `chi2` in the result is the RSS and `chi2_per_dof` is s^2. Needs n >= 3.
pub fn ols_line(x: &[f64], y: &[f64]) -> Result<LineFit, String> {
    check_xy(x, y, 3)?;
    let w = vec![1.0; x.len()];
    line_core(x, y, &w, false, SeScaling::Always)
}

/// Result of a one-parameter fit through the origin, y = k x.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OriginFit {
    /// Number of points.
    pub n: usize,
    /// Degrees of freedom, n - 1.
    pub dof: usize,
    /// Slope k.
    pub k: f64,
    /// Standard error of k (scaled when `scaled`).
    pub se: f64,
    /// chi^2 = sum w (y - k x)^2 (w = 1 unweighted: the RSS).
    pub chi2: f64,
    /// chi^2 / dof.
    pub chi2_per_dof: f64,
    /// Whether the SE was multiplied by sqrt(chi^2/dof).
    pub scaled: bool,
    /// Whether the fit was weighted by 1/sigma^2.
    pub weighted: bool,
    /// t_{0.95, dof}.
    pub t90: f64,
    /// 90 % confidence interval of k.
    pub ci90: [f64; 2],
}

/// Least-squares fit of y = k x through the origin: k = sum w x y / sum w x^2,
/// unscaled var k = 1 / sum w x^2. With `sigma = None` the fit is unweighted
/// and the SE comes from the residuals (s^2 = RSS/(n-1), var k = s^2/sum x^2);
/// with `sigma = Some(..)` the weights are 1/sigma^2 and `scaling` applies.
/// Needs n >= 2.
pub fn fit_through_origin(
    x: &[f64],
    y: &[f64],
    sigma: Option<&[f64]>,
    scaling: SeScaling,
) -> Result<OriginFit, String> {
    check_xy(x, y, 2)?;
    let n = x.len();
    let (w, weighted, scaling) = match sigma {
        Some(s) => {
            check_sigma(s, n)?;
            (
                s.iter().map(|s| 1.0 / (s * s)).collect::<Vec<_>>(),
                true,
                scaling,
            )
        }
        None => (vec![1.0; n], false, SeScaling::Always),
    };
    let sxx: f64 = (0..n).map(|i| w[i] * x[i] * x[i]).sum();
    if sxx.is_nan() || sxx <= 0.0 {
        return Err("all x values are zero: the slope through the origin is undefined".into());
    }
    let sxy: f64 = (0..n).map(|i| w[i] * x[i] * y[i]).sum();
    let k = sxy / sxx;
    let chi2: f64 = (0..n).map(|i| w[i] * (y[i] - k * x[i]).powi(2)).sum();
    let dof = n - 1;
    let chi2_per_dof = chi2 / dof as f64;
    let scaled = scaling.applies(chi2_per_dof);
    let mut var = 1.0 / sxx;
    if scaled {
        var *= chi2_per_dof;
    }
    let se = var.sqrt();
    let t = t90(dof as f64)?;
    Ok(OriginFit {
        n,
        dof,
        k,
        se,
        chi2,
        chi2_per_dof,
        scaled,
        weighted,
        t90: t,
        ci90: [k - t * se, k + t * se],
    })
}

/// The geometric lever M of eq. 12 (m^3), the formula under eq. 12 of the
/// paper: M = 2 pi H (Ro^2 - Ri^2) + (2/3) pi (Ro^3 + Ri^3 - 2 Rs^3), with the
/// filling height `h` = H, outer radius `r_o`, inner radius `r_i` and split
/// radius `r_s`, all in m. The paper quotes M ~ 0.0031 m^3 for H = 0.039 m,
/// Ro = 0.110 m, Ri = 0.0147 m, Rs = 0.085 m (this gives 0.003134 m^3).
pub fn macro_lever_m(h: f64, r_o: f64, r_i: f64, r_s: f64) -> f64 {
    use std::f64::consts::PI;
    2.0 * PI * h * (r_o * r_o - r_i * r_i)
        + 2.0 / 3.0 * PI * (r_o.powi(3) + r_i.powi(3) - 2.0 * r_s.powi(3))
}

/// One run (one bridge volume) entering the eq. 12 fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TorqueRun {
    /// Measured torque T^z of eq. 8, N m.
    pub torque: f64,
    /// Its standard error, N m (`None`: unknown; then all runs must be `None`).
    pub torque_se: Option<f64>,
    /// Macroscopic friction mu of the run's tau = mu P + c fit.
    pub mu: f64,
    /// Mean pressure in the shear band P_avg, Pa.
    pub p_avg: f64,
    /// Bulk cohesion c of the run, Pa.
    pub c: f64,
    /// The lever M of eq. 12 for the run's cell, m^3 ([`macro_lever_m`]).
    pub lever_m3: f64,
}

/// Result of the eq. 12 fit of c'.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CPrimeFit {
    /// Regressors x_k = M (mu_k P_avg,k + c_k), N m.
    pub x: Vec<f64>,
    /// Predicted torques c' x_k, N m.
    pub predicted: Vec<f64>,
    /// The fit T = c' x (slope k = c').
    pub fit: OriginFit,
}

/// Fit c' of eq. 12, T_k = c' M (mu_k P_avg,k + c_k), by least squares through
/// the origin over the runs, each with its own cell's M. The regressors are treated as exact (the SEs of
/// mu, c and P_avg are not propagated). Weighted by 1/se_T^2 when every run has
/// `torque_se`, unweighted (SE from the residuals) when none has; `scaling`
/// applies to the weighted case. The paper reports c' ~ 1.03.
pub fn fit_c_prime(runs: &[TorqueRun], scaling: SeScaling) -> Result<CPrimeFit, String> {
    if let Some(m) = runs
        .iter()
        .map(|r| r.lever_m3)
        .find(|m| !(m.is_finite() && *m > 0.0))
    {
        return Err(format!("the lever M = {m} m^3 must be finite and positive"));
    }
    let with = runs.iter().filter(|r| r.torque_se.is_some()).count();
    if with != 0 && with != runs.len() {
        return Err(format!(
            "{with} of {} runs have a torque SE: give all or none",
            runs.len()
        ));
    }
    let x: Vec<f64> = runs
        .iter()
        .map(|r| r.lever_m3 * (r.mu * r.p_avg + r.c))
        .collect();
    let y: Vec<f64> = runs.iter().map(|r| r.torque).collect();
    let sig: Option<Vec<f64>> = if with > 0 {
        Some(
            runs.iter()
                .map(|r| r.torque_se.unwrap_or(f64::NAN))
                .collect(),
        )
    } else {
        None
    };
    let fit = fit_through_origin(&x, &y, sig.as_deref(), scaling)?;
    let predicted = x.iter().map(|x| fit.k * x).collect();
    Ok(CPrimeFit { x, predicted, fit })
}

/// The factor S_c / V_b^(1/3) = 1 + theta/2 of eq. 4 (theta in radians).
pub fn rupture_factor(contact_angle_rad: f64) -> f64 {
    1.0 + 0.5 * contact_angle_rad
}

/// Consistency of a slope against V_b^(1/3) with the slope against S_c.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RuptureRatioCheck {
    /// Slope against V_b^(1/3) (a of eq. 6 or b of eq. 9).
    pub slope_vb: f64,
    /// Slope against S_c (a' of eq. 7 or b' of eq. 10).
    pub slope_sc: f64,
    /// slope_vb / slope_sc.
    pub ratio: f64,
    /// 1 + theta/2.
    pub expected: f64,
    /// ratio / expected - 1.
    pub deviation: f64,
}

/// Check a/a' (or b/b') against 1 + theta/2: since S_c = (1 + theta/2)
/// V_b^(1/3) (eq. 4), a fit of c (or T) against S_c must have the slope of the
/// fit against V_b^(1/3) divided by 1 + theta/2 (eqs. 6 vs 7, 9 vs 10). For the
/// published values (theta = 20 deg) a/a' = 1.1743, b/b' = 1.1744 against
/// 1.1745.
pub fn rupture_ratio_check(
    slope_vb: f64,
    slope_sc: f64,
    contact_angle_rad: f64,
) -> Result<RuptureRatioCheck, String> {
    if !(slope_sc.is_finite() && slope_sc != 0.0) {
        return Err(format!(
            "the slope against S_c ({slope_sc}) must be finite and non-zero"
        ));
    }
    if !slope_vb.is_finite() || !contact_angle_rad.is_finite() {
        return Err("slope and contact angle must be finite".into());
    }
    let ratio = slope_vb / slope_sc;
    let expected = rupture_factor(contact_angle_rad);
    Ok(RuptureRatioCheck {
        slope_vb,
        slope_sc,
        ratio,
        expected,
        deviation: ratio / expected - 1.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    // NIST StRD "Norris" (certified values to 15 digits).
    const NORRIS_X: [f64; 36] = [
        0.2, 337.4, 118.2, 884.6, 10.1, 226.5, 666.3, 996.3, 448.6, 777.0, 558.2, 0.4, 0.6, 775.5,
        666.9, 338.0, 447.5, 11.6, 556.0, 228.1, 995.8, 887.6, 120.2, 0.3, 0.3, 556.8, 339.1,
        887.2, 999.0, 779.0, 11.1, 118.3, 229.2, 669.1, 448.9, 0.5,
    ];
    const NORRIS_Y: [f64; 36] = [
        0.1, 338.8, 118.1, 888.0, 9.2, 228.1, 668.5, 998.5, 449.1, 778.9, 559.2, 0.3, 0.1, 778.1,
        668.8, 339.3, 448.9, 10.8, 557.7, 228.3, 998.0, 888.8, 119.6, 0.3, 0.6, 557.6, 339.3,
        888.0, 998.5, 778.9, 10.2, 117.6, 228.9, 668.4, 449.2, 0.2,
    ];

    #[test]
    fn exact_line_recovers_coefficients() {
        // y = 3 - 2x exactly: coefficients to rounding (1e-12 relative), zero
        // residuals, both with and without weights.
        let x = [0.0, 1.0, 2.5, 4.0, 7.0];
        let y: Vec<f64> = x.iter().map(|x| 3.0 - 2.0 * x).collect();
        let f = ols_line(&x, &y).unwrap();
        assert!(rel(f.a, 3.0) < 1e-12 && rel(f.b, -2.0) < 1e-12, "{f:?}");
        assert!(f.chi2 < 1e-20);
        let s = [0.1, 0.2, 0.3, 0.4, 0.5];
        let g = wls_line(&x, &y, &s, SeScaling::Auto).unwrap();
        assert!(rel(g.a, 3.0) < 1e-12 && rel(g.b, -2.0) < 1e-12, "{g:?}");
        // chi2/dof = 0 < 1: Auto keeps the stated errors.
        assert!(!g.scaled);
    }

    #[test]
    fn nist_norris_ols() {
        // Certified: B0 = -0.262323073774029 (SE 0.232818234301152),
        // B1 = 1.00211681802045 (SE 0.429796848199937e-3), residual SD
        // 0.884796396144373. NIST asks for agreement to the digits a double
        // carries for this easy set; 1e-10 relative is what GSL's test uses.
        let f = ols_line(&NORRIS_X, &NORRIS_Y).unwrap();
        assert!(rel(f.a, -0.262323073774029) < 1e-10, "{}", f.a);
        assert!(rel(f.b, 1.00211681802045) < 1e-10, "{}", f.b);
        assert!(rel(f.se_a, 0.232818234301152) < 1e-10);
        assert!(rel(f.se_b, 0.429796848199937e-3) < 1e-10);
        assert!(rel(f.chi2_per_dof.sqrt(), 0.884796396144373) < 1e-10);
        assert!(rel(f.chi2, 26.6173985294224) < 1e-10);
        assert!(rel(f.cov_ab, -7.74327536339570e-05) < 1e-9);
    }

    #[test]
    fn wls_unit_weights_norris_scaling_variants() {
        // With sigma = 1 and no scaling the covariance is (X^T X)^-1; GSL's
        // gsl_fit_wlinear test quotes cov00 = 6.92384428759429e-2,
        // cov01 = -9.89095016390515e-5, cov11 = 2.35960747164148e-7. With
        // scaling it must equal the OLS result. Tolerance 1e-10 as above.
        let s = [1.0; 36];
        let never = wls_line(&NORRIS_X, &NORRIS_Y, &s, SeScaling::Never).unwrap();
        assert!(!never.scaled);
        assert!(rel(never.se_a.powi(2), 6.92384428759429e-02) < 1e-10);
        assert!(rel(never.cov_ab, -9.89095016390515e-05) < 1e-10);
        assert!(rel(never.se_b.powi(2), 2.35960747164148e-07) < 1e-10);
        // chi2/dof = 0.78 < 1: Auto does not scale.
        let auto = wls_line(&NORRIS_X, &NORRIS_Y, &s, SeScaling::Auto).unwrap();
        assert!(!auto.scaled && auto.se_a == never.se_a);
        let always = wls_line(&NORRIS_X, &NORRIS_Y, &s, SeScaling::Always).unwrap();
        assert!(always.scaled);
        assert!(rel(always.se_a, 0.232818234301152) < 1e-10);
        assert!(rel(always.se_b, 0.429796848199937e-3) < 1e-10);
    }

    #[test]
    fn textbook_wls_example() {
        // Hand-computed with Bevington & Robinson eqs. 6.12 and 6.21:
        // x = 1..4, y = (2, 3, 5, 5), sigma = (1, 1, 2, 2) -> w = (1, 1, 1/4, 1/4):
        // S = 2.5, Sx = 4.75, Sy = 7.5, Sxx = 11.25, Sxy = 16.75,
        // Delta = S Sxx - Sx^2 = 5.5625,
        // A = (Sxx Sy - Sx Sxy)/Delta = 4.8125/5.5625,
        // B = (S Sxy - Sx Sy)/Delta = 6.25/5.5625,
        // var A = Sxx/Delta, var B = S/Delta, cov = -Sx/Delta.
        // chi2 = sum w (y - A - Bx)^2; all in exact arithmetic, so 1e-12.
        let x = [1.0, 2.0, 3.0, 4.0];
        let y = [2.0, 3.0, 5.0, 5.0];
        let s = [1.0, 1.0, 2.0, 2.0];
        let f = wls_line(&x, &y, &s, SeScaling::Never).unwrap();
        let d = 5.5625;
        assert!(rel(f.a, 4.8125 / d) < 1e-12);
        assert!(rel(f.b, 6.25 / d) < 1e-12);
        assert!(rel(f.se_a, (11.25f64 / d).sqrt()) < 1e-12);
        assert!(rel(f.se_b, (2.5f64 / d).sqrt()) < 1e-12);
        assert!(rel(f.cov_ab, -4.75 / d) < 1e-12);
        let (a, b) = (4.8125 / d, 6.25 / d);
        let chi2: f64 = (0..4)
            .map(|i| (y[i] - a - b * x[i]).powi(2) / (s[i] * s[i]))
            .sum();
        assert!(rel(f.chi2, chi2) < 1e-12);
        assert_eq!(f.dof, 2);
    }

    #[test]
    fn ci_width_is_t_quantile_times_se() {
        // Five points -> dof 3; t_{0.95,3} = 2.353363 (tables give 6 digits:
        // tolerance 1e-6 absolute).
        let t = t90(3.0).unwrap();
        assert!((t - 2.353363).abs() < 1e-6, "{t}");
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [0.1, 0.9, 2.2, 2.8, 4.1];
        let f = ols_line(&x, &y).unwrap();
        assert_eq!(f.dof, 3);
        let half = 0.5 * (f.ci90_b[1] - f.ci90_b[0]);
        assert!((half / f.se_b - 2.353363).abs() < 1e-6);
        // Other table values: t_{0.95,1} = 6.313752, t_{0.95,10} = 1.812461,
        // normal limit 1.644854.
        assert!((t90(1.0).unwrap() - 6.313752).abs() < 1e-6);
        assert!((t90(10.0).unwrap() - 1.812461).abs() < 1e-6);
        assert!((t90(f64::INFINITY).unwrap() - 1.644854).abs() < 1e-6);
    }

    #[test]
    fn auto_scaling_when_scatter_exceeds_errors() {
        // sigma = 0.01 on data scattered by ~0.1: chi2/dof >> 1, Auto scales and
        // then equals the OLS SEs (equal weights), to rounding.
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [0.1, 0.9, 2.2, 2.8, 4.1];
        let s = [0.01; 5];
        let f = wls_line(&x, &y, &s, SeScaling::Auto).unwrap();
        assert!(f.scaled && f.chi2_per_dof > 1.0);
        let o = ols_line(&x, &y).unwrap();
        assert!(rel(f.se_b, o.se_b) < 1e-12 && rel(f.se_a, o.se_a) < 1e-12);
    }

    #[test]
    fn nist_noint1_through_origin() {
        // NIST StRD NoInt1: x = 60..70, y = 130..140, y = B1 x:
        // B1 = 2.07438016528926, SE 0.165289256198347e-1, RSS 127.272727272727.
        let x: Vec<f64> = (60..=70).map(|v| v as f64).collect();
        let y: Vec<f64> = (130..=140).map(|v| v as f64).collect();
        let f = fit_through_origin(&x, &y, None, SeScaling::Auto).unwrap();
        assert!(rel(f.k, 2.07438016528926) < 1e-10);
        assert!(rel(f.se, 0.165289256198347e-1) < 1e-10);
        assert!(rel(f.chi2, 127.272727272727) < 1e-10);
    }

    #[test]
    fn c_prime_fit_recovers_constructed_value() {
        // Torques built exactly from T = 1.03 M (mu P + c): c' = 1.03 to
        // rounding (1e-12), zero residuals.
        let m = macro_lever_m(0.039, 0.110, 0.0147, 0.085);
        let runs: Vec<TorqueRun> = [1.0, 300.0, 500.0, 700.0, 1200.0]
            .iter()
            .map(|&c| TorqueRun {
                torque: 1.03 * m * (0.15 * 250.0 + c),
                torque_se: None,
                mu: 0.15,
                p_avg: 250.0,
                c,
                lever_m3: m,
            })
            .collect();
        let f = fit_c_prime(&runs, SeScaling::Auto).unwrap();
        assert!(rel(f.fit.k, 1.03) < 1e-12, "{}", f.fit.k);
        assert!(f.fit.se < 1e-12);
        let mut mixed = runs.clone();
        mixed[0].torque_se = Some(0.01);
        assert!(fit_c_prime(&mixed, SeScaling::Auto).is_err());
    }

    #[test]
    fn published_lines_give_published_c_prime() {
        // Runs built from the published fits, T = T0 + b V^(1/3) (eq. 9) and
        // c = c0 + a V^(1/3) (eq. 6), mu = 0.15, P_avg = 250 Pa, for the ten
        // bridge volumes of eq. 1: the eq. 12 fit gives c' = 1.023 with the
        // computed M = 0.003134 m^3 (1.034 with the rounded 0.0031). The paper
        // says c' ~ 1.03 and gives M to 2 digits (1 %): tolerance 0.015.
        let m = macro_lever_m(0.039, 0.110, 0.0147, 0.085);
        let runs: Vec<TorqueRun> = [0.0, 1.0, 2.0, 4.2, 8.0, 14.0, 20.0, 75.0, 140.0, 200.0]
            .iter()
            .map(|&v: &f64| {
                let s = (v * 1e-12).cbrt();
                TorqueRun {
                    torque: 0.1248 + 33.46 * s,
                    torque_se: None,
                    mu: 0.15,
                    p_avg: 250.0,
                    c: 1.045 + 1.179e4 * s,
                    lever_m3: m,
                }
            })
            .collect();
        let f = fit_c_prime(&runs, SeScaling::Auto).unwrap();
        assert!((f.fit.k - 1.03).abs() < 0.015, "{}", f.fit.k);
    }

    #[test]
    fn lever_m_matches_paper() {
        // Paper: M ~ 0.0031 m^3 (two digits) for the study geometry.
        let m = macro_lever_m(0.039, 0.110, 0.0147, 0.085);
        assert!((m - 0.0031).abs() < 0.00005, "{m}");
        assert!((m - 0.0031343).abs() < 1e-6, "{m}");
    }

    #[test]
    fn published_rupture_ratios() {
        // a = 1.179e4, a' = 1.004e4; b = 33.46, b' = 28.49; theta = 20 deg.
        // The published values carry 4 digits: deviation within 5e-4.
        let th = 20f64.to_radians();
        let a = rupture_ratio_check(1.179e4, 1.004e4, th).unwrap();
        let b = rupture_ratio_check(33.46, 28.49, th).unwrap();
        assert!((a.expected - 1.174533).abs() < 1e-6);
        assert!(
            a.deviation.abs() < 5e-4 && b.deviation.abs() < 5e-4,
            "{a:?} {b:?}"
        );
        assert!(rupture_ratio_check(1.0, 0.0, th).is_err());
    }

    #[test]
    fn bad_inputs_are_reported() {
        assert!(ols_line(&[1.0, 2.0], &[1.0, 2.0])
            .unwrap_err()
            .contains("at least 3"));
        assert!(ols_line(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0])
            .unwrap_err()
            .contains("equal"));
        assert!(wls_line(
            &[1.0, 2.0, 3.0],
            &[1.0, 2.0, 3.0],
            &[1.0, 0.0, 1.0],
            SeScaling::Auto
        )
        .unwrap_err()
        .contains("sigma[1]"));
        assert!(ols_line(&[1.0, 2.0, 3.0], &[1.0, f64::NAN, 3.0])
            .unwrap_err()
            .contains("y[1]"));
    }
}
