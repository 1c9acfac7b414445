//! A random-effects mean of independent estimates (the packings' slopes and
//! intercepts of [`super::pool`]), with what more packings would take to
//! decide against a published value and the chance that they do.

use super::fit;
use super::pool::Target;
use super::verdict;
use serde::{Deserialize, Serialize};

/// A random-effects mean of k independent estimates y_i +- s_i whose spread
/// exceeds their errors: each is the population's mean plus a packing's own
/// offset of variance tau^2 (R. DerSimonian and N. Laird, Controlled
/// Clinical Trials 7, 177-188 (1986): tau^2 = max(0, (Q - (k - 1)) /
/// (sum w - sum w^2 / sum w)), w_i = s_i^-2, Q = sum w_i (y_i - y_w)^2).
/// The mean weights by u_i = 1 / (s_i^2 + tau^2), so that with tau > 0 the
/// packings count more equally than by 1/s_i^2. Its SE is the larger of
/// the DerSimonian-Laird one, (sum u)^(-1/2), and the Hartung-Knapp one,
/// (sum u_i (y_i - y_u)^2 / ((k - 1) sum u))^(1/2), on k - 1 dof: the
/// modified Hartung-Knapp-Sidik-Jonkman rule recommended for few studies
/// (C. Roever, G. Knapp and T. Friede, BMC Medical Research Methodology
/// 15, 99 (2015)).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RandomEffects {
    /// Cochran's Q of the estimates about their inverse-variance mean
    /// (k - 1 dof).
    pub q: f64,
    /// The spread between packings beyond their errors, tau.
    pub tau: f64,
    /// The random-effects mean.
    pub slope: f64,
    /// Its SE.
    pub se: f64,
    /// Its degrees of freedom, k - 1.
    pub dof: f64,
    /// Which SE was the larger: `DerSimonian-Laird` or `Hartung-Knapp`.
    pub se_rule: String,
    /// A packing's variance about the population's mean, tau^2 included:
    /// k / sum u (the harmonic mean of s_i^2 + tau^2).
    pub variance_per_packing: f64,
}

impl RandomEffects {
    /// The packings it takes to decide against `target` if the estimate
    /// and a packing's variance stay: the smallest k' >= k whose SE,
    /// sqrt(variance_per_packing / k') on k' - 1 dof, gives "agrees" or
    /// "differs" ([`verdict::compare_to_published`]). `None`: not within
    /// 10000 packings (an estimate on the margin).
    pub fn packings_to_decide(&self, target: Target) -> Option<usize> {
        self.first_count(|se, dof| {
            verdict::compare_to_published(self.slope, se, dof, target.value, target.margin)
                .is_ok_and(|c| c.verdict != verdict::Verdict::Inconclusive)
        })
    }

    /// The packings it takes for a 90 % interval of +-10 % of `target`'s
    /// value, a packing's variance held: the smallest k' >= k with
    /// t90(k' - 1) sqrt(variance_per_packing / k') <= 0.1 |target|.
    pub fn packings_to_10_percent(&self, target: Target) -> Option<usize> {
        self.first_count(|se, dof| {
            fit::student_t_quantile(0.95, dof).is_ok_and(|t| t * se <= 0.1 * target.value.abs())
        })
    }

    /// The chance that `n` packings in all decide against `target`: the
    /// assurance of a planned sample (A. O'Hagan, J. W. Stevens and M. J.
    /// Campbell, Pharmaceutical Statistics 4, 187-201 (2005)), the
    /// probability of each verdict averaged over what is not known yet: the
    /// population's mean, drawn from N(estimate, SE^2), and the new
    /// packings, each drawn about it with a packing's variance held
    /// (`variance_per_packing`). The final estimate is then normal about
    /// today's with variance ((n - k) / n)^2 (SE^2 + v / (n - k)), and its
    /// interval t90(n - 1) sqrt(v / n) wide each side, as
    /// [`Self::packings_to_decide`] takes it. `None` for n <= k.
    pub fn decision_chance(&self, target: Target, n: usize) -> Option<DecisionChance> {
        let k = self.dof as usize + 1;
        if n <= k || target.value == 0.0 || target.margin.is_nan() || target.margin <= 0.0 {
            return None;
        }
        let (nf, new) = (n as f64, (n - k) as f64);
        let v = self.variance_per_packing;
        let p = target.value.abs();
        let spread = (new / nf) * (self.se * self.se + v / new).sqrt() / p;
        let half = fit::student_t_quantile(0.95, nf - 1.0).ok()? * (v / nf).sqrt() / p;
        let r = self.slope / target.value;
        let m = target.margin;
        use statrs::distribution::{ContinuousCDF, Normal};
        let final_ratio = Normal::new(r, spread).ok();
        let below = |x: f64| match &final_ratio {
            Some(d) if spread > 0.0 => d.cdf(x),
            _ => f64::from(u8::from(r <= x)),
        };
        let agrees = if half < m {
            below(1.0 + m - half) - below(1.0 - m + half)
        } else {
            0.0
        };
        let differs = (1.0 - below(1.0 + m + half)) + below(1.0 - m - half);
        Some(DecisionChance {
            packings: n,
            agrees,
            differs,
            core_h: f64::NAN,
        })
    }

    /// The same mean in units `factor` times larger (b' = b / (1 +
    /// theta/2) from b: `factor` 1 / (1 + theta/2)).
    pub fn scaled(&self, factor: f64) -> RandomEffects {
        RandomEffects {
            tau: self.tau * factor.abs(),
            slope: self.slope * factor,
            se: self.se * factor.abs(),
            variance_per_packing: self.variance_per_packing * factor * factor,
            se_rule: self.se_rule.clone(),
            ..*self
        }
    }

    /// The smallest count n from today's k to 10000 for which `enough(SE,
    /// dof)` holds, SE = sqrt(variance_per_packing / n) on n - 1 dof.
    fn first_count(&self, enough: impl Fn(f64, f64) -> bool) -> Option<usize> {
        let k = self.dof as usize + 1;
        (k..=10_000).find(|&n| {
            enough(
                (self.variance_per_packing / n as f64).sqrt(),
                (n - 1) as f64,
            )
        })
    }
}

/// The chance of each verdict with a number of packings in all
/// ([`RandomEffects::decision_chance`]).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DecisionChance {
    /// Packings in all.
    pub packings: usize,
    /// The chance that the verdict then reads "agrees".
    pub agrees: f64,
    /// The chance that it reads "differs".
    pub differs: f64,
    /// The core hours of the new packings at the mean of a packing here.
    pub core_h: f64,
}

/// [`RandomEffects`] of `(y_i, s_i)`; `None` for fewer than two.
pub fn random_effects(est: &[(f64, f64)]) -> Option<RandomEffects> {
    let k = est.len();
    if k < 2 {
        return None;
    }
    let w: Vec<f64> = est.iter().map(|e| e.1.powi(-2)).collect();
    let sw: f64 = w.iter().sum();
    let yw = est.iter().zip(&w).map(|(e, w)| w * e.0).sum::<f64>() / sw;
    let q: f64 = est
        .iter()
        .zip(&w)
        .map(|(e, w)| w * (e.0 - yw).powi(2))
        .sum();
    let c = sw - w.iter().map(|w| w * w).sum::<f64>() / sw;
    let tau2 = ((q - (k - 1) as f64) / c).max(0.0);
    let u: Vec<f64> = est.iter().map(|e| (e.1 * e.1 + tau2).recip()).collect();
    let su: f64 = u.iter().sum();
    let y = est.iter().zip(&u).map(|(e, u)| u * e.0).sum::<f64>() / su;
    let var_dl = su.recip();
    let var_hk = est
        .iter()
        .zip(&u)
        .map(|(e, u)| u * (e.0 - y).powi(2))
        .sum::<f64>()
        / ((k - 1) as f64 * su);
    Some(RandomEffects {
        q,
        tau: tau2.sqrt(),
        slope: y,
        se: var_dl.max(var_hk).sqrt(),
        dof: (k - 1) as f64,
        se_rule: if var_hk > var_dl {
            "Hartung-Knapp"
        } else {
            "DerSimonian-Laird"
        }
        .into(),
        variance_per_packing: k as f64 / su,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_effects_of_equal_errors_is_the_plain_mean_with_the_sample_se() {
        // Equal SEs s = 2: every weight is equal, so the mean is the plain
        // mean 39. Q = sum (y - 39)^2 / s^2 = 212 / 4 = 53, c = sum w -
        // sum w^2 / sum w = 0.75, tau^2 = (53 - 3) / 0.75 = 66.67, and s^2 +
        // tau^2 = 212 / 3: both SEs are the sample SE of the mean,
        // sqrt(212 / 3 / 4) = 4.203, on k - 1 = 3 dof. Exact up to rounding.
        let r = random_effects(&[(30.0, 2.0), (40.0, 2.0), (50.0, 2.0), (36.0, 2.0)]).unwrap();
        assert!((r.slope - 39.0).abs() < 1e-12, "{}", r.slope);
        assert!((r.se - (212.0f64 / 12.0).sqrt()).abs() < 1e-12, "{}", r.se);
        assert!((r.tau - (50.0f64 / 0.75).sqrt()).abs() < 1e-12, "{}", r.tau);
        assert_eq!(r.dof, 3.0);
        assert!(random_effects(&[(30.0, 2.0)]).is_none());
    }

    #[test]
    fn random_effects_without_excess_spread_is_the_inverse_variance_mean() {
        // 10 +- 1 and 11 +- 2: weights 1 and 0.25, mean 10.2, Q = 0.04 +
        // 0.16 = 0.2 < k - 1 = 1, so tau = 0 and the mean is the
        // inverse-variance one, SE (sum w)^(-1/2) = sqrt(0.8) (the
        // Hartung-Knapp one, sqrt(0.2 / 1.25) = 0.4, is smaller).
        let r = random_effects(&[(10.0, 1.0), (11.0, 2.0)]).unwrap();
        assert_eq!(r.tau, 0.0);
        assert!((r.slope - 10.2).abs() < 1e-12, "{}", r.slope);
        assert!((r.se - 0.8f64.sqrt()).abs() < 1e-12, "{}", r.se);
        assert_eq!(r.se_rule, "DerSimonian-Laird");
    }

    #[test]
    fn random_effects_weight_a_precise_outlier_less() {
        // One packing at 40 +- 1 against three at 18-22 +- 5: by 1/SE^2 the
        // precise one dominates (37.86); with tau^2 = 180 from their spread
        // (Q = 43.2 on 3 dof) the weights are near equal and the mean
        // (25.48) comes close to the plain mean 25. Its SE, the
        // DerSimonian-Laird sqrt(49.68) = 7.05, is wider than the
        // inverse-variance one (0.98) by the spread it now counts.
        let r = random_effects(&[(40.0, 1.0), (20.0, 5.0), (22.0, 5.0), (18.0, 5.0)]).unwrap();
        assert!((r.slope - 25.4806).abs() < 1e-3, "{}", r.slope);
        assert!((r.se - 49.6763f64.sqrt()).abs() < 1e-3, "{}", r.se);
        assert!((r.tau - 180.282f64.sqrt()).abs() < 1e-3, "{}", r.tau);
    }

    #[test]
    fn packings_to_decide_is_the_first_count_whose_interval_fits_the_margin() {
        // Estimate 1.1 x the paper's, a packing's variance 0.09 (SD 0.3),
        // margin 0.25: "agrees" needs 0.1 + t90(n - 1) 0.3 / sqrt(n) <= 0.25,
        // sqrt(n) / t90(n - 1) >= 2: n = 12 gives 3.464 / 1.796 = 1.93, n = 13
        // gives 3.606 / 1.782 = 2.02 (t quantiles from any table).
        let mut r = RandomEffects {
            q: 4.0,
            tau: 0.2,
            slope: 1.1,
            se: 0.15,
            dof: 3.0,
            se_rule: "DerSimonian-Laird".into(),
            variance_per_packing: 0.09,
        };
        let t = Target {
            value: 1.0,
            margin: 0.25,
        };
        assert_eq!(r.packings_to_decide(t), Some(13));
        // Already more packings than that: their own count.
        r.dof = 19.0;
        assert_eq!(r.packings_to_decide(t), Some(20));
        // "Differs" decides too: 1.6 x, 0.6 - t90 0.3 / sqrt(n) > 0.25 at
        // n = 4 (t90(3) = 2.353: 0.6 - 0.353 = 0.247, no), n = 5 (t90(4) =
        // 2.132: 0.6 - 0.286 = 0.314).
        r.dof = 1.0;
        r.slope = 1.6;
        assert_eq!(r.packings_to_decide(t), Some(5));
        // On the margin no count decides.
        r.slope = 1.25;
        assert_eq!(r.packings_to_decide(t), None);
        // +-10 %: t90(n - 1) 0.3 / sqrt(n) <= 0.1, sqrt(n) / t90(n - 1) >= 3:
        // n = 27 gives 5.196 / 1.706 = 3.046, n = 26 gives 5.099 / 1.708 =
        // 2.985, whatever the estimate.
        assert_eq!(r.packings_to_10_percent(t), Some(27));
        r.dof = 40.0;
        assert_eq!(r.packings_to_10_percent(t), Some(41));
    }

    fn pool_like_re() -> RandomEffects {
        // The paper pool after seed 15: 14 packings, b 39.44 +- 2.76 N, a
        // packing's scatter 10.04 N.
        RandomEffects {
            q: 26.5,
            tau: 7.03,
            slope: 39.44,
            se: 2.76,
            dof: 13.0,
            se_rule: "Hartung-Knapp".into(),
            variance_per_packing: 10.04 * 10.04,
        }
    }

    /// The chance of each verdict (assurance) checked two ways. Against a
    /// simulation of what it stands for, through the verdicts' own
    /// `compare_to_published`: draw the mean from N(39.44, 2.76^2), 50 new
    /// packings about it with a packing's variance, pool them with today's
    /// estimate (equal weights: one variance per packing), and take the
    /// verdict at SE sqrt(v / n) on n - 1 dof; over 40000 draws each
    /// fraction within 4 binomial SEs (at most 0.01) of the formula. And
    /// in the limit of many packings, where the interval shrinks to a
    /// point: P(agrees) = P(|ratio - 1| <= margin) under N(ratio, SE/b_paper).
    #[test]
    fn the_chance_of_a_decision_is_what_a_simulation_of_more_packings_gives() {
        let re = pool_like_re();
        let target = Target {
            value: 33.46,
            margin: 0.25,
        };
        let (k, n) = (14usize, 64usize);
        let c = re.decision_chance(target, n).unwrap();
        let mut rng = crate::analysis::testing::Rng(7);
        let draws = 40_000;
        let (mut agree, mut differ) = (0usize, 0usize);
        let v = re.variance_per_packing;
        for _ in 0..draws {
            let mu = re.slope + re.se * rng.normal();
            let new_mean = mu + (v / (n - k) as f64).sqrt() * rng.normal();
            let fin = (k as f64 * re.slope + (n - k) as f64 * new_mean) / n as f64;
            let v = verdict::compare_to_published(
                fin,
                (v / n as f64).sqrt(),
                (n - 1) as f64,
                target.value,
                target.margin,
            )
            .unwrap()
            .verdict;
            agree += usize::from(v == verdict::Verdict::Agrees);
            differ += usize::from(v == verdict::Verdict::Differs);
        }
        let (fa, fd) = (agree as f64 / draws as f64, differ as f64 / draws as f64);
        eprintln!(
            "50 more packings: P(agrees) {:.4} (simulated {fa:.4}), P(differs) {:.4} (simulated {fd:.4})",
            c.agrees, c.differs
        );
        assert!((c.agrees - fa).abs() < 0.01, "{c:?} against {fa}");
        assert!((c.differs - fd).abs() < 0.01, "{c:?} against {fd}");
        assert!(c.agrees > 0.0 && c.differs > 0.0);
        // Many packings: the interval is a point, the verdict the side of
        // the margin the mean falls on.
        let c = re.decision_chance(target, 10_000_000).unwrap();
        let s = re.se / target.value;
        let r = re.slope / target.value;
        let phi = |x: f64| statrs::function::erf::erfc(-x / std::f64::consts::SQRT_2) / 2.0;
        let want = phi((1.25 - r) / s) - phi((0.75 - r) / s);
        assert!(
            (c.agrees - want).abs() < 2e-3,
            "{} against {want}",
            c.agrees
        );
        assert!((c.agrees + c.differs - 1.0).abs() < 2e-3, "{c:?}");
        // No more packings than today's: no chance to give.
        assert!(re.decision_chance(target, k).is_none());
    }
}
