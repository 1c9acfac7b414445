//! Whether the packings' slopes follow a property of the packing: a
//! random-effects meta-regression of each packing's b (or a) on one
//! covariate at a time (issue 16: where a verdict is held by the spread
//! between packings, the report says whether anything measured explains
//! that spread).
//!
//! The model is y_i = beta_0 + beta_1 x_i + u_i + e_i, with e_i the
//! packing's own error (variance s_i^2) and u_i its offset (variance
//! tau^2 left after the covariate). tau^2 is the method-of-moments
//! estimate from the residual Q of the fit weighted by 1/s_i^2 (the
//! DerSimonian-Laird estimator extended to a regression: S. G. Thompson
//! and S. J. Sharp, Statistics in Medicine 18, 2693-2708 (1999)); the
//! slope is then weighted by 1/(s_i^2 + tau^2), and its SE is the
//! Knapp-Hartung one on k - 2 dof (G. Knapp and J. Hartung, Statistics in
//! Medicine 22, 2693-2710 (2003)), never below the model's own (the same
//! modified rule as [`super::pool::random_effects`]). With few packings,
//! S. G. Thompson and J. P. T. Higgins (Statistics in Medicine 21,
//! 1559-1573 (2002)) warn that several covariates tried on the same
//! packings find one "significant" by chance: the report says how many
//! were tried and gives the Bonferroni level beside each p.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// One packing in a [`Moderator`]'s fit.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ModeratorPoint {
    /// The packing.
    pub packing: String,
    /// Its covariate.
    pub x: f64,
    /// Its slope (b, N; a, Pa/m).
    pub y: f64,
    /// The slope's SE.
    pub se: f64,
}

/// The packings' slopes regressed on one covariate.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Moderator {
    /// A short name for files (`length`).
    pub key: String,
    /// What the covariate is, in words.
    pub covariate: String,
    /// Its unit.
    pub unit: String,
    /// beta_0: the fitted slope at a covariate of 0.
    pub intercept: f64,
    /// beta_1: the slope's change per unit of the covariate.
    pub slope: f64,
    /// Its SE (Knapp-Hartung).
    pub se: f64,
    /// Degrees of freedom, k - 2.
    pub dof: f64,
    /// Two-sided p of beta_1 = 0 (Student t on `dof`).
    pub p: f64,
    /// The spread between packings left with the covariate, tau.
    pub tau: f64,
    /// The packings fitted, for replotting.
    pub points: Vec<ModeratorPoint>,
}

impl Moderator {
    /// Packings in the fit.
    pub fn packings(&self) -> usize {
        self.points.len()
    }

    /// The covariate's range over them: (smallest, largest).
    pub fn range(&self) -> (f64, f64) {
        self.points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                (lo.min(q.x), hi.max(q.x))
            })
    }

    /// The change of the fitted slope across the covariate's range.
    pub fn change_over_range(&self) -> f64 {
        let (lo, hi) = self.range();
        self.slope * (hi - lo)
    }
}

/// What a covariate is: a short key for files, the words, the unit.
#[derive(Clone, Copy, Debug)]
pub struct Covariate<'a> {
    /// A short name for files (`length`).
    pub key: &'a str,
    /// In words.
    pub name: &'a str,
    /// Its unit.
    pub unit: &'a str,
}

/// The fit of `y` (each of the `packings`' value and SE) on `x`, or why
/// there is none: at least three packings with finite values and positive
/// SEs, and a covariate that varies.
pub fn regress(
    cov: Covariate,
    packings: &[String],
    y: &[(f64, f64)],
    x: &[f64],
) -> Result<Moderator, String> {
    let (covariate, unit) = (cov.name, cov.unit);
    if y.len() != x.len() || packings.len() != y.len() {
        return Err(format!(
            "{covariate}: {} values against {} packings ({} named)",
            x.len(),
            y.len(),
            packings.len()
        ));
    }
    let k = y.len();
    if k < 3 {
        return Err(format!(
            "{covariate}: {k} packings, a slope on a covariate needs 3"
        ));
    }
    if y.iter()
        .zip(x)
        .any(|(&(v, s), &x)| !(v.is_finite() && s.is_finite() && s > 0.0 && x.is_finite()))
    {
        return Err(format!(
            "{covariate}: a packing without a finite value, a positive SE or a covariate"
        ));
    }
    let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if hi <= lo {
        return Err(format!(
            "{covariate}: the same {lo} {unit} for every packing"
        ));
    }
    // The fit weighted by 1/s_i^2 alone gives the residual Q; the one
    // weighted by 1/(s_i^2 + tau^2) the slope, its Birge-scaled SE being the
    // Knapp-Hartung one never below the model's (`SeScaling::Auto`).
    let vals: Vec<f64> = y.iter().map(|y| y.0).collect();
    let ses: Vec<f64> = y.iter().map(|y| y.1).collect();
    let fixed = super::fit::wls_line(x, &vals, &ses, super::fit::SeScaling::Never)
        .map_err(|e| format!("{covariate}: {e}"))?;
    // tr(W) - tr((X'WX)^-1 X'W^2 X) for X = (1, x - xm), where X'WX is
    // diagonal: sum w - sum w^2 / sum w - sum w^2 (x - xm)^2 / Sxx, with
    // Sxx = 1 / var(b) of the unscaled fit.
    let w: Vec<f64> = ses.iter().map(|s| s.powi(-2)).collect();
    let sw: f64 = w.iter().sum();
    let xm = w.iter().zip(x).map(|(w, x)| w * x).sum::<f64>() / sw;
    let c = sw
        - w.iter().map(|w| w * w).sum::<f64>() / sw
        - w.iter()
            .zip(x)
            .map(|(w, x)| w * w * (x - xm).powi(2))
            .sum::<f64>()
            * fixed.se_b.powi(2);
    let tau2 = if c > 0.0 {
        ((fixed.chi2 - (k - 2) as f64) / c).max(0.0)
    } else {
        0.0
    };
    let total: Vec<f64> = ses.iter().map(|s| (s * s + tau2).sqrt()).collect();
    let f = super::fit::wls_line(x, &vals, &total, super::fit::SeScaling::Auto)
        .map_err(|e| format!("{covariate}: {e}"))?;
    let (b1, se, dof) = (f.b, f.se_b, f.dof as f64);
    let t = StudentsT::new(0.0, 1.0, dof).map_err(|e| format!("Student t({dof}): {e}"))?;
    Ok(Moderator {
        key: cov.key.into(),
        covariate: covariate.into(),
        unit: unit.into(),
        intercept: f.a,
        slope: b1,
        se,
        dof,
        p: 2.0 * t.sf((b1 / se).abs()),
        tau: tau2.sqrt(),
        points: packings
            .iter()
            .zip(x)
            .zip(y)
            .map(|((p, &x), &(v, s))| ModeratorPoint {
                packing: p.clone(),
                x,
                y: v,
                se: s,
            })
            .collect(),
    })
}

/// The moderators as a markdown table with a line on how to read it;
/// `of` names the slope (`b`), `su` its unit. Without rows, only why
/// (`left_out`), or nothing.
pub fn markdown(rows: &[Moderator], of: &str, su: &str, left_out: &[String]) -> String {
    if rows.is_empty() {
        return if left_out.is_empty() {
            String::new()
        } else {
            format!(
                "No meta-regression of the packings' {of}: {}.\n",
                left_out.join("; ")
            )
        };
    }
    let level = 0.10 / rows.len() as f64;
    let mut s = format!(
        "Does a packing's {of} follow a property of the packing? A random-effects meta-regression of the packings' {of} on one covariate at a time (`analysis/moderators.rs`: tau^2 by moments, the Knapp-Hartung SE on k - 2 dof). With {} covariates tried on the same packings, a p below {} (0.10 / {}, Bonferroni) is what would say that one explains part of the spread.\n\n",
        rows.len(),
        crate::units::fmt_num(level),
        rows.len()
    );
    s.push_str(&format!(
        "| covariate | range | packings | {of} per unit of it [{su} per its unit] | SE | change over the range [{su}] | p | tau left [{su}] | reading |\n|---|---|---:|---:|---:|---:|---:|---:|---|\n"
    ));
    for m in rows {
        let reading = if m.p < level {
            format!(
                "{of} {} with it",
                if m.slope > 0.0 { "rises" } else { "falls" }
            )
        } else {
            "no trend that the packings resolve".into()
        };
        let f = crate::units::sig4;
        s.push_str(&format!(
            "| {} [{}] | {}..{} | {} | {} | {} | {} | {:.3} | {} | {reading} |\n",
            m.covariate,
            m.unit,
            f(m.range().0),
            f(m.range().1),
            m.packings(),
            f(m.slope),
            f(m.se),
            f(m.change_over_range()),
            m.p,
            f(m.tau),
        ));
    }
    for l in left_out {
        s.push_str(&format!("\nLeft out: {l}."));
    }
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::testing::Rng;

    fn fit(name: &str, unit: &str, y: &[(f64, f64)], x: &[f64]) -> Result<Moderator, String> {
        let names: Vec<String> = (0..y.len()).map(|k| format!("P{k}")).collect();
        let cov = Covariate {
            key: "k",
            name,
            unit,
        };
        regress(cov, &names, y, x)
    }

    /// Equal SEs and a spread beyond them: the weights are equal whatever
    /// tau is, so the slope is the ordinary least-squares one and the SE
    /// the OLS one, s_res / sqrt(Sxx) with s_res^2 = RSS / (k - 2), both
    /// computed here by hand to 1e-12.
    #[test]
    fn equal_errors_give_the_ordinary_least_squares_slope_and_se() {
        let x = [1.0, 2.0, 4.0, 5.0, 7.0, 8.0];
        let yv = [10.0, 13.0, 15.0, 21.0, 20.0, 27.0];
        let y: Vec<(f64, f64)> = yv.iter().map(|&v| (v, 0.5)).collect();
        let m = fit("x", "1", &y, &x).unwrap();
        let n = x.len() as f64;
        let (xm, ym) = (x.iter().sum::<f64>() / n, yv.iter().sum::<f64>() / n);
        let sxx: f64 = x.iter().map(|x| (x - xm).powi(2)).sum();
        let sxy: f64 = x.iter().zip(&yv).map(|(x, y)| (x - xm) * (y - ym)).sum();
        let b = sxy / sxx;
        let rss: f64 = x
            .iter()
            .zip(&yv)
            .map(|(x, y)| (y - ym - b * (x - xm)).powi(2))
            .sum();
        let se = (rss / (n - 2.0) / sxx).sqrt();
        assert!((m.slope - b).abs() < 1e-12 * b.abs(), "{} {b}", m.slope);
        assert!((m.se - se).abs() < 1e-12 * se, "{} {se}", m.se);
        assert!(m.tau > 0.5, "the points scatter far beyond 0.5: {}", m.tau);
        assert_eq!(m.dof, 4.0);
        assert_eq!(m.range(), (1.0, 8.0));
    }

    /// Points exactly on a line, with errors: the slope to round-off, no
    /// spread left (tau = 0), and the model SE (the residuals are zero, so
    /// Knapp-Hartung's factor is below 1 and the model's SE stands):
    /// (sum w (x - xw)^2)^(-1/2).
    #[test]
    fn points_on_a_line_give_its_slope_and_the_model_se() {
        let x = [0.10, 0.11, 0.12, 0.13, 0.14];
        let s = [5.0, 6.0, 7.0, 5.5, 8.0];
        let y: Vec<(f64, f64)> = x
            .iter()
            .zip(&s)
            .map(|(&x, &s)| (40.0 - 300.0 * (x - 0.12), s))
            .collect();
        let m = fit("dry torque", "N m", &y, &x).unwrap();
        assert!((m.slope + 300.0).abs() < 1e-9, "{}", m.slope);
        assert!((m.intercept - 76.0).abs() < 1e-9, "{}", m.intercept);
        assert_eq!(m.points.len(), 5);
        assert_eq!((m.points[4].packing.as_str(), m.points[4].se), ("P4", 8.0));
        assert_eq!(m.tau, 0.0);
        let w: Vec<f64> = s.iter().map(|s: &f64| s.powi(-2)).collect();
        let sw: f64 = w.iter().sum();
        let xw = w.iter().zip(&x).map(|(w, x)| w * x).sum::<f64>() / sw;
        let sxx: f64 = w.iter().zip(&x).map(|(w, x)| w * (x - xw).powi(2)).sum();
        assert!((m.se - sxx.powf(-0.5)).abs() < 1e-9 * m.se, "{}", m.se);
        assert!((m.change_over_range() + 12.0).abs() < 1e-9);
    }

    /// The test's calibration where it matters here: 14 packings shaped
    /// like the paper pool's (SEs 5 to 13 N, tau 7 N, covariates spread
    /// as the pair windows' starts), no dependence on the covariate. Over
    /// 4000 sets, p < 0.10 must come out in 10 % of them; the binomial SE
    /// of that fraction is 0.5 %, so the test asks for 8 % to 12 % (4 SE).
    /// Measured (--nocapture): 10.3 %. A slope of 3 N per s over the same
    /// covariates must be found more often than not (its SE here is about
    /// 1 N per s): measured 91 % of the sets.
    #[test]
    fn with_no_dependence_p_below_a_tenth_comes_out_a_tenth_of_the_time() {
        let mut r = Rng(20_261_221);
        let x: Vec<f64> = (0..14).map(|i| 3.0 + 0.75 * i as f64).collect();
        let s: Vec<f64> = (0..14).map(|i| 5.0 + (i * 7 % 9) as f64).collect();
        let (sets, mut null_hits, mut found) = (4000, 0, 0);
        for _ in 0..sets {
            for (beta, hits) in [(0.0, &mut null_hits), (3.0, &mut found)] {
                let y: Vec<(f64, f64)> = x
                    .iter()
                    .zip(&s)
                    .map(|(x, s)| {
                        (
                            40.0 + beta * (x - 8.0) + 7.0 * r.normal() + s * r.normal(),
                            *s,
                        )
                    })
                    .collect();
                let m = fit("start", "s", &y, &x).unwrap();
                *hits += usize::from(m.p < 0.10);
            }
        }
        let f = null_hits as f64 / sets as f64;
        let power = found as f64 / sets as f64;
        eprintln!("p < 0.10 without dependence: {f:.4}; with 3 N per s: {power:.3}");
        assert!((0.08..=0.12).contains(&f), "false positives {f}");
        assert!(power > 0.5, "power {power}");
    }

    #[test]
    fn too_few_packings_or_a_constant_covariate_are_refused_with_the_reason() {
        let y = [(1.0, 1.0), (2.0, 1.0), (3.0, 1.0)];
        let e = fit("start", "s", &y[..2], &[1.0, 2.0]).unwrap_err();
        assert!(e.contains("2 packings") && e.contains("needs 3"), "{e}");
        let e = fit("start", "s", &y, &[4.0, 4.0, 4.0]).unwrap_err();
        assert!(e.contains("the same 4 s"), "{e}");
        let e = fit(
            "start",
            "s",
            &[(1.0, 0.0), (2.0, 1.0), (3.0, 1.0)],
            &[1.0, 2.0, 3.0],
        )
        .unwrap_err();
        assert!(e.contains("positive SE"), "{e}");
    }
}
