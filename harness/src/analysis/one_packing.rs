//! The paper's coefficients as one packing's (issue 16, item 4: verdicts
//! that decide).
//!
//! The authors' driver fills and settles one dry packing and starts every
//! volume's run from it (`../shared/reference/PARAMETERS.md`, "Protocol":
//! "start from the settled dry packing, switch on the bridges, shear for
//! 50 s"). The paper's T0 and b are therefore one packing's: one draw of its
//! preparation protocol, as each of our packings is one draw of ours, and
//! our packings scatter by more than their errors ([`super::pool`]: tau).
//! The verdicts of the pool compare our mean over packings with the paper's
//! number taken as exact. Here the paper's number is taken as one draw:
//!
//! - **where one packing of ours falls,** 90 %: the predictive
//!   distribution of a new packing's value, `N(mu(tau^2), tau^2 +
//!   SE(tau^2)^2)` averaged over tau^2's confidence distribution (the
//!   Q-profile below at the chi^2(k - 1) quantiles (j + 1/2) / 200), as in
//!   K. Nagashima, H. Noma and T. A. Furukawa, Statistical Methods in
//!   Medical Research 28, 1689-1702 (2019). The plug-in interval `mu +-
//!   t_0.95(k - 2) sqrt(tau^2 + SE^2)` (J. P. T. Higgins, S. G. Thompson
//!   and D. J. Spiegelhalter, J. R. Statist. Soc. A 172, 137-159 (2009))
//!   takes tau as known and covered a new packing 82 % of the time in sets
//!   shaped like the paper pool (14 packings, SEs 5 to 13 N, tau 7 N);
//!   this one 87 % (the tests: still short of 90 %, so its intervals are
//!   a little narrow, and a "differs" from them a little eager). The
//!   two-sided p of the paper's value as such a draw comes from the same
//!   distribution;
//! - **the two protocols' means compared:** the paper's packing scatters
//!   about its protocol's mean as ours do about ours, so our mean minus
//!   the paper's value errs by our mean's error plus one packing's offset,
//!   whose distribution is the predictive one's about our mean: the ratio
//!   of the means has the 90 % interval `[low, high] / paper` of the
//!   prediction interval, judged at the margins of `reference/paper.toml`
//!   ([`verdict::verdict_of_interval`]);
//! - **with as many packings of ours as one likes:** our mean is then
//!   known and tau with it, so the interval tends to `ratio +- z_0.95 tau
//!   / |paper|`; "agrees" is within reach only where `tau < (margin -
//!   |ratio - 1|) |paper| / z_0.95` at our mean. That verdict is also
//!   taken at the two ends of tau's interval, since tau is known only to
//!   it;
//! - **tau's own 90 % interval,** by the Q-profile (W. Viechtbauer,
//!   Statistics in Medicine 26, 37-52 (2007)): the tau^2 at which the
//!   generalised Q, `sum (y_i - mu(tau^2))^2 / (s_i^2 + tau^2)`, equals the
//!   chi^2(k - 1) quantiles 0.95 and 0.05.
//!
//! The paper's own averaging error (its runs of 50 s) is not published and
//! is left out. It would widen every interval here: an "agrees" out of reach
//! stays out of reach, and a "differs" here is one that the paper's own
//! error could still undo.

use super::fit;
use super::pool::Target;
use super::verdict::{self, PublishedComparison, Verdict};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF, Normal};

/// One coefficient of ours over packings against the paper's value taken as
/// one packing's.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct OnePacking {
    /// `T0`, `b`, `b_prime`, ...
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// Our packings, k.
    pub packings: usize,
    /// Our mean over packings (the verdicts' estimate).
    pub mean: f64,
    /// Its SE.
    pub se: f64,
    /// The spread between our packings beyond their errors.
    pub tau: f64,
    /// tau's 90 % interval (Q-profile).
    pub tau_ci90: (f64, f64),
    /// Where one packing of ours falls, 90 % (the predictive
    /// distribution's 5 % and 95 % points).
    pub prediction90: (f64, f64),
    /// The paper's value.
    pub published: f64,
    /// The two-sided p of the paper's value as one packing of ours.
    pub p_value: f64,
    /// Our mean against the paper's protocol's mean (the paper's packing
    /// with our spread about it): the interval is `prediction90 / paper`,
    /// `se` the nominal sqrt(SE^2 + tau^2) on k - 2 dof and `t90` the
    /// interval's half-width in those SEs. No `grow_factor`: more packings
    /// of ours cannot take the interval below +- z_0.95 tau.
    pub comparison: PublishedComparison,
    /// With as many packings of ours as one likes, our mean held: the
    /// half-width of the ratio's 90 % interval, z_0.95 tau / |paper|.
    pub limit_half_width: f64,
    /// The verdict then.
    pub limit_verdict: Verdict,
    /// The same verdict at the two ends of tau's 90 % interval: what the
    /// limit says whatever tau turns out to be within it.
    pub limit_verdicts_over_tau_ci90: (Verdict, Verdict),
    /// The tau below which "agrees" would be within reach at our mean;
    /// `None` where our mean is outside the margin.
    pub agrees_needs_tau_below: Option<f64>,
}

/// The generalised Q of `(y_i, s_i)` at `tau2`: sum u_i (y_i - mu)^2 with
/// u_i = 1 / (s_i^2 + tau2) and mu their weighted mean.
fn generalised_q(est: &[(f64, f64)], tau2: f64) -> f64 {
    let u: Vec<f64> = est.iter().map(|e| (e.1 * e.1 + tau2).recip()).collect();
    let su: f64 = u.iter().sum();
    let mu = est.iter().zip(&u).map(|(e, u)| u * e.0).sum::<f64>() / su;
    est.iter()
        .zip(&u)
        .map(|(e, u)| u * (e.0 - mu).powi(2))
        .sum()
}

/// The tau^2 >= 0 at which the generalised Q falls to `q` (0 where it is
/// below `q` already at 0). Q decreases in tau^2, so bisection brackets it.
fn tau2_where_q_is(est: &[(f64, f64)], q: f64) -> f64 {
    if generalised_q(est, 0.0) <= q {
        return 0.0;
    }
    let n = est.len() as f64;
    let mean = est.iter().map(|e| e.0).sum::<f64>() / n;
    let spread = est.iter().map(|e| (e.0 - mean).powi(2)).sum::<f64>() / n;
    let (mut lo, mut hi) = (0.0, spread.max(f64::MIN_POSITIVE));
    while generalised_q(est, hi) > q {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if generalised_q(est, mid) > q {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-14 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// tau's 90 % interval for the estimates `(y_i, s_i)` by the Q-profile;
/// `None` for fewer than two.
pub fn tau_ci90(est: &[(f64, f64)]) -> Option<(f64, f64)> {
    let k = est.len();
    if k < 2 || est.iter().any(|e| !(e.1 > 0.0 && e.0.is_finite())) {
        return None;
    }
    let chi = ChiSquared::new((k - 1) as f64).ok()?;
    let low = tau2_where_q_is(est, chi.inverse_cdf(0.95));
    let high = tau2_where_q_is(est, chi.inverse_cdf(0.05));
    Some((low.sqrt(), high.sqrt()))
}

/// The points of tau^2's confidence distribution: the Q-profile at the
/// chi^2(k - 1) quantiles (j + 1/2) / n, j = 0 .. n - 1.
const CD_POINTS: usize = 200;

/// The predictive distribution of a new packing's value as `(mean, sd)` of
/// its equally weighted normal parts, one per point of tau^2's confidence
/// distribution.
fn predictive(est: &[(f64, f64)]) -> Option<Vec<(f64, f64)>> {
    let chi = ChiSquared::new((est.len() - 1) as f64).ok()?;
    Some(
        (0..CD_POINTS)
            .map(|j| {
                let t2 = tau2_where_q_is(est, chi.inverse_cdf((j as f64 + 0.5) / CD_POINTS as f64));
                let u: Vec<f64> = est.iter().map(|e| (e.1 * e.1 + t2).recip()).collect();
                let su: f64 = u.iter().sum();
                let mu = est.iter().zip(&u).map(|(e, u)| u * e.0).sum::<f64>() / su;
                (mu, (t2 + su.recip()).sqrt())
            })
            .collect(),
    )
}

/// The cdf of a mixture of normals at `x`.
fn mixture_cdf(parts: &[(f64, f64)], x: f64) -> f64 {
    let n = Normal::new(0.0, 1.0).expect("the standard normal");
    parts.iter().map(|(m, s)| n.cdf((x - m) / s)).sum::<f64>() / parts.len() as f64
}

/// The point where the mixture's cdf is `p`, by bisection.
fn mixture_quantile(parts: &[(f64, f64)], p: f64) -> f64 {
    let lo0 = parts
        .iter()
        .map(|(m, s)| m - 10.0 * s)
        .fold(f64::INFINITY, f64::min);
    let hi0 = parts
        .iter()
        .map(|(m, s)| m + 10.0 * s)
        .fold(f64::NEG_INFINITY, f64::max);
    let (mut lo, mut hi) = (lo0, hi0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mixture_cdf(parts, mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * (hi0 - lo0) {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Our mean over the packings `est` (`(y_i, s_i)`), `mean +- se` with the
/// spread `tau` (the pool's random-effects estimates), against `target`'s
/// value as one packing's. `None` for fewer than three packings.
pub fn one_packing(
    name: &str,
    unit: &str,
    est: &[(f64, f64)],
    (mean, se, tau): (f64, f64, f64),
    target: Target,
) -> Result<Option<OnePacking>, String> {
    let k = est.len();
    if k < 3 {
        return Ok(None);
    }
    let bad = || format!("{name}: a packing's estimate is not finite or its SE is not positive");
    let tau_ci90 = tau_ci90(est).ok_or_else(bad)?;
    let parts = predictive(est).ok_or_else(bad)?;
    let prediction90 = (
        mixture_quantile(&parts, 0.05),
        mixture_quantile(&parts, 0.95),
    );
    let below = mixture_cdf(&parts, target.value);
    let p_value = (2.0 * below.min(1.0 - below)).min(1.0);
    let p = target.value;
    if !(p.is_finite() && p != 0.0 && target.margin > 0.0) {
        return Err(format!(
            "{name}: the paper's value {p} or margin {} cannot make a ratio",
            target.margin
        ));
    }
    let (lo, hi) = if p > 0.0 {
        (prediction90.0 / p, prediction90.1 / p)
    } else {
        (prediction90.1 / p, prediction90.0 / p)
    };
    let s = (se * se + tau * tau).sqrt();
    let half = 0.5 * (hi - lo);
    let ratio = mean / p;
    let comparison = PublishedComparison {
        estimate: mean,
        se: s,
        dof: (k - 2) as f64,
        published: p,
        margin: target.margin,
        t90: if s > 0.0 {
            half * p.abs() / s
        } else {
            f64::NAN
        },
        ratio,
        se_ratio: s / p.abs(),
        ci90_low: lo,
        ci90_high: hi,
        half_width: half,
        verdict: verdict::verdict_of_interval(lo - 1.0, hi - 1.0, target.margin),
        grow_factor: None,
    };
    let z = fit::student_t_quantile(0.95, f64::INFINITY)?;
    let limit_half_width = z * tau / p.abs();
    let limit = |tau: f64| {
        let h = z * tau / p.abs();
        verdict::verdict_of_interval(ratio - 1.0 - h, ratio - 1.0 + h, target.margin)
    };
    let off = (ratio - 1.0).abs();
    Ok(Some(OnePacking {
        name: name.to_string(),
        unit: unit.to_string(),
        packings: k,
        mean,
        se,
        tau,
        tau_ci90,
        prediction90,
        published: p,
        p_value,
        comparison,
        limit_half_width,
        limit_verdict: limit(tau),
        limit_verdicts_over_tau_ci90: (limit(tau_ci90.0), limit(tau_ci90.1)),
        agrees_needs_tau_below: (off < target.margin).then(|| (target.margin - off) * p.abs() / z),
    }))
}

/// The section of the pool's Markdown: one row per coefficient.
pub fn markdown(rows: &[OnePacking]) -> String {
    use crate::units::sig4;
    use std::fmt::Write;
    if rows.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "### The paper as one packing\n\n\
         The authors' driver starts every volume from one settled packing, so the paper's numbers are one packing's, and ours scatter by tau (`analysis/one_packing.rs`). \
         Here the paper's value is taken as one draw: where one packing of ours falls (90 %, the predictive distribution over tau's confidence distribution, Nagashima, Noma and Furukawa 2019) and the p of the paper's value in it; \
         our mean against the paper's protocol's mean, with the paper's packing scattering about it as ours do (the ratio's 90 % interval is the prediction interval over the paper's value, at the margins of `reference/paper.toml`); \
         the same with as many packings of ours as one likes (the half-width then z_0.95 tau / |paper|, our mean held; its verdict also at the two ends of tau's interval), and the tau below which \"agrees\" would be within reach; tau's 90 % interval by the Q-profile (Viechtbauer 2007). \
         The paper's own averaging error is not published and is left out: it would widen every interval here.\n\n\
         | coefficient | packings | tau, 90 % interval | one packing of ours, 90 % | paper | p | ratio, 90 % CI | verdict | with endless packings: 90 % CI | verdict then (at tau's bounds) | agrees needs tau below |\n\
         |---|---:|---|---|---:|---:|---|---|---|---|---:|\n",
    );
    for r in rows {
        let c = &r.comparison;
        let _ = writeln!(
            s,
            "| {} [{}] | {} | {} [{}, {}] | [{}, {}] | {} | {:.2} | {:.3} [{:.3}, {:.3}] | {:?} | [{:.3}, {:.3}] | {:?} ({:?}, {:?}) | {} |",
            r.name,
            r.unit,
            r.packings,
            sig4(r.tau),
            sig4(r.tau_ci90.0),
            sig4(r.tau_ci90.1),
            sig4(r.prediction90.0),
            sig4(r.prediction90.1),
            r.published,
            r.p_value,
            c.ratio,
            c.ci90_low,
            c.ci90_high,
            c.verdict,
            c.ratio - r.limit_half_width,
            c.ratio + r.limit_half_width,
            r.limit_verdict,
            r.limit_verdicts_over_tau_ci90.0,
            r.limit_verdicts_over_tau_ci90.1,
            r.agrees_needs_tau_below
                .map_or("- (our mean is outside the margin)".to_string(), sig4),
        );
    }
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::pool::random_effects;
    use crate::analysis::testing::Rng;

    fn target(value: f64, margin: f64) -> Target {
        Target { value, margin }
    }

    /// 14 packings shaped like the paper pool: SEs uniform in 5 to 13 N,
    /// each about 40 N with the spread `tau` between packings.
    fn pool_like(r: &mut Rng, tau: f64) -> Vec<(f64, f64)> {
        (0..14)
            .map(|_| {
                let s = r.range(5.0, 13.0);
                (40.0 + (tau * tau + s * s).sqrt() * r.normal(), s)
            })
            .collect()
    }

    #[test]
    fn the_limit_and_the_spread_that_would_agree_are_the_formulas_by_hand() {
        let est = [
            (30.0, 5.0),
            (35.0, 5.0),
            (40.0, 5.0),
            (45.0, 5.0),
            (50.0, 5.0),
        ];
        let o = one_packing("b", "N", &est, (40.0, 3.0, 7.0), target(33.46, 0.25))
            .unwrap()
            .unwrap();
        let z = 1.644_853_626_951_472_2;
        // With endless packings: 1.644854 x 7 / 33.46 = 0.34411, wider than
        // the margin, so "agrees" is out of reach and the limit inconclusive.
        assert!((o.limit_half_width - z * 7.0 / 33.46).abs() < 1e-9);
        assert_eq!(o.limit_verdict, Verdict::Inconclusive);
        // At tau's bounds the limit is the same formula with them.
        let at = |t: f64| {
            let h = z * t / 33.46;
            verdict::verdict_of_interval(40.0 / 33.46 - 1.0 - h, 40.0 / 33.46 - 1.0 + h, 0.25)
        };
        assert_eq!(
            o.limit_verdicts_over_tau_ci90,
            (at(o.tau_ci90.0), at(o.tau_ci90.1))
        );
        // (0.25 - 6.54 / 33.46) x 33.46 / 1.644854 = 1.1095 N.
        let below = o.agrees_needs_tau_below.unwrap();
        assert!((below - (0.25 * 33.46 - 6.54) / z).abs() < 1e-9);
        // The comparison's interval is the prediction interval over the
        // paper's value, its nominal SE sqrt(SE^2 + tau^2) on k - 2 dof.
        let c = &o.comparison;
        assert!((c.ci90_low - o.prediction90.0 / 33.46).abs() < 1e-12);
        assert!((c.ci90_high - o.prediction90.1 / 33.46).abs() < 1e-12);
        assert!((c.se - 58f64.sqrt()).abs() < 1e-12);
        assert_eq!((c.dof, c.grow_factor), (3.0, None));
        assert_eq!(c.verdict, Verdict::Inconclusive);
        // The p of the paper's value comes from the same distribution: the
        // 5 % and 95 % points have p = 0.10.
        let parts = predictive(&est).unwrap();
        for x in [o.prediction90.0, o.prediction90.1] {
            let f = mixture_cdf(&parts, x);
            assert!((2.0 * f.min(1.0 - f) - 0.10).abs() < 1e-9);
        }
    }

    #[test]
    fn with_many_packings_the_prediction_interval_is_the_normal_one_of_tau_and_se() {
        // 400 packings, SE 5, spread sqrt(49 + 25) about 40 at the normal's
        // quantiles: tau^2 is known to +-sqrt(2 / 399) x 74 = 5.2, so the
        // interval is 40 +- 1.645 sqrt(tau^2 + SE^2) with tau^2 its
        // Q-profile median; the rest of the confidence distribution widens
        // it at second order in that spread, (5.2 / 49)^2 = 1.1 % times a
        // factor below 1 (measured: 2.1e-3 wider); the test allows 5e-3.
        let n = Normal::new(0.0, 1.0).unwrap();
        let k = 400;
        let est: Vec<(f64, f64)> = (0..k)
            .map(|i| {
                (
                    40.0 + 74f64.sqrt() * n.inverse_cdf((i as f64 + 0.5) / k as f64),
                    5.0,
                )
            })
            .collect();
        let chi = ChiSquared::new((k - 1) as f64).unwrap();
        let t2 = tau2_where_q_is(&est, chi.inverse_cdf(0.5));
        let half = 1.644_853_626_951_472_2 * (t2 + (t2 + 25.0) / k as f64).sqrt();
        let o = one_packing(
            "b",
            "N",
            &est,
            (40.0, (74.0 / k as f64).sqrt(), t2.sqrt()),
            target(40.0, 0.25),
        )
        .unwrap()
        .unwrap();
        let got = 0.5 * (o.prediction90.1 - o.prediction90.0);
        assert!(
            (got / half - 1.0).abs() < 5e-3,
            "half-width {got}, {half} by hand"
        );
        assert!((0.5 * (o.prediction90.0 + o.prediction90.1) - 40.0).abs() < 1e-6);
    }

    #[test]
    fn a_small_spread_lets_endless_packings_decide_and_a_far_mean_differs() {
        let est = [(33.0, 1.0), (34.0, 1.0), (33.5, 1.0), (32.5, 1.0)];
        let near = one_packing("b", "N", &est, (33.25, 0.4, 0.5), target(33.46, 0.25))
            .unwrap()
            .unwrap();
        assert_eq!(near.limit_verdict, Verdict::Agrees);
        assert!(near.agrees_needs_tau_below.unwrap() > 0.5);
        let far_est: Vec<(f64, f64)> = est.iter().map(|e| (e.0 + 27.0, e.1)).collect();
        let far = one_packing("b", "N", &far_est, (60.25, 0.4, 0.5), target(33.46, 0.25))
            .unwrap()
            .unwrap();
        assert_eq!(far.comparison.verdict, Verdict::Differs);
        assert_eq!(far.limit_verdict, Verdict::Differs);
        assert_eq!(far.agrees_needs_tau_below, None);
        assert!(far.p_value < 1e-3, "p {}", far.p_value);
        // Two packings leave no dof for the prediction interval.
        assert_eq!(
            one_packing("b", "N", &est[..2], (33.3, 0.4, 0.5), target(33.46, 0.25)).unwrap(),
            None
        );
    }

    #[test]
    fn the_q_profile_interval_covers_the_true_spread_nine_times_in_ten() {
        // Q(tau^2_true) is chi^2(k - 1) exactly for normal packings with
        // known errors, so the interval's coverage is 90 % by construction:
        // 4000 sets of 14 packings shaped like the paper pool (SEs 5 to 13,
        // tau 7) must cover tau 90 +- 1.9 % of the time (4 binomial SEs,
        // sqrt(0.09 / 4000) = 0.47 %).
        let mut r = Rng(20_261_222);
        let (n, tau) = (4000, 7.0);
        let mut covered = 0;
        for _ in 0..n {
            let est = pool_like(&mut r, tau);
            let (lo, hi) = tau_ci90(&est).unwrap();
            if lo <= tau && tau <= hi {
                covered += 1;
            }
        }
        let c = covered as f64 / n as f64;
        eprintln!("Q-profile coverage of tau {c}");
        assert!((c - 0.90).abs() < 0.019, "coverage {c}");
    }

    #[test]
    fn one_more_packing_falls_in_the_prediction_interval_more_often_than_in_the_plug_in_one() {
        // 2000 sets of 14 packings shaped like the paper pool (SEs 5 to 13,
        // tau 7), and a new packing's true value. Measured: inside 87.2 %
        // of the time, the plug-in interval of Higgins et al. (t on k - 2
        // dof, tau taken as known) 82.0 %. The confidence-distribution
        // interval is approximate for so few packings (tau^2's points at
        // 0 make some parts too narrow); the test asks for 87.2 +- 2.7 %
        // (4 binomial SEs, sqrt(0.09 / 2000) = 0.67 %) and at least 2.5
        // points more than the plug-in one.
        let mut r = Rng(7);
        let (n, tau) = (2000, 7.0);
        let (mut inside, mut plug_in) = (0, 0);
        for _ in 0..n {
            let est = pool_like(&mut r, tau);
            let re = random_effects(&est).unwrap();
            let o = one_packing(
                "b",
                "N",
                &est,
                (re.slope, re.se, re.tau),
                target(33.46, 0.25),
            )
            .unwrap()
            .unwrap();
            let new = 40.0 + tau * r.normal();
            if o.prediction90.0 <= new && new <= o.prediction90.1 {
                inside += 1;
            }
            let h = fit::student_t_quantile(0.95, 12.0).unwrap()
                * (re.tau.powi(2) + re.se.powi(2)).sqrt();
            if (re.slope - new).abs() <= h {
                plug_in += 1;
            }
        }
        let (c, c_plug) = (inside as f64 / n as f64, plug_in as f64 / n as f64);
        eprintln!("prediction interval coverage {c}, plug-in {c_plug}");
        assert!((c - 0.872).abs() < 0.027, "coverage {c}");
        assert!(c - c_plug > 0.025, "coverage {c}, plug-in {c_plug}");
    }

    #[test]
    fn no_spread_beyond_the_errors_gives_a_zero_lower_bound() {
        // Q(0) = 2.1875 on 3 dof, between the chi^2(3) quantiles 0.352 and
        // 7.815: the lower bound is 0, the upper one where Q is 0.352.
        let est = [(40.0, 1.0), (41.0, 1.0), (39.0, 1.0), (40.5, 1.0)];
        assert!((generalised_q(&est, 0.0) - 2.1875).abs() < 1e-12);
        let (lo, hi) = tau_ci90(&est).unwrap();
        assert_eq!(lo, 0.0);
        let q = generalised_q(&est, hi * hi);
        let c = ChiSquared::new(3.0).unwrap().inverse_cdf(0.05);
        assert!(
            (q - c).abs() < 1e-9 * c,
            "Q {q} at the upper bound, {c} asked"
        );
        // Spread below even the 5 % quantile: both bounds 0.
        let tight = [(40.0, 5.0), (40.1, 5.0), (39.9, 5.0), (40.0, 5.0)];
        assert_eq!(tau_ci90(&tight).unwrap(), (0.0, 0.0));
        assert_eq!(tau_ci90(&[(1.0, 0.0), (2.0, 1.0)]), None);
    }
}
