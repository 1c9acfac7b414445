//! Equivalence verdicts by two one-sided tests (TOST; D. J. Schuirmann, "A
//! comparison of the two one-sided tests procedure and the power approach for
//! assessing the equivalence of average bioavailability", J. Pharmacokinet.
//! Biopharm. 15, 657 (1987)).
//!
//! TOST at level alpha = 0.05 with equivalence margin m is the same as asking
//! whether the two-sided 90 % confidence interval of the quantity lies inside
//! [-m, +m] (here on the relative scale). The verdicts:
//!
//! * [`Verdict::Agrees`]: the 90 % CI lies inside the margin (both one-sided
//!   tests reject "differs by more than m").
//! * [`Verdict::Differs`]: the 90 % CI lies entirely outside the margin (all
//!   of it above +m or all of it below -m).
//! * [`Verdict::Inconclusive`]: otherwise. Then `grow_factor` says by which
//!   factor the sample (window length, or number of replicas) must grow for
//!   the CI to decide, assuming the SE falls as 1/sqrt(sample) and the point
//!   estimate and the t quantile stay (so it is slightly conservative for small
//!   dof): with h the CI half width and e = |offset|,
//!   (h / (m - e))^2 when e < m (to show agreement), (h / (e - m))^2 when
//!   e > m (to show difference), `None` when e = m to rounding (no growth
//!   decides).

use super::fit::student_t_quantile;
use serde::{Deserialize, Serialize};

/// Outcome of an equivalence test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verdict {
    /// The 90 % CI lies inside the margin.
    Agrees,
    /// The 90 % CI lies entirely outside the margin.
    Differs,
    /// The 90 % CI overlaps a margin bound.
    Inconclusive,
}

/// The decision on a relative offset (ratio - 1 or relative difference) with
/// 90 % CI half width `half` and margin `m`. Returns the verdict and, when
/// inconclusive, the sample growth factor (see the module doc).
fn decide(offset: f64, half: f64, m: f64) -> (Verdict, Option<f64>) {
    let v = verdict_of_interval(offset - half, offset + half, m);
    if v != Verdict::Inconclusive {
        return (v, None);
    }
    let e = offset.abs();
    let gap = (m - e).abs();
    // A point estimate on the margin (to rounding) cannot be decided by any
    // growth of the sample.
    let grow = if gap > 1e-12 * m {
        Some((half / gap).powi(2))
    } else {
        None
    };
    (Verdict::Inconclusive, grow)
}

/// The verdict on a 90 % interval `[lo, hi]` of a relative offset (ratio -
/// 1 or relative difference) at the margin `m`: "agrees" inside
/// `[-m, m]`, "differs" entirely outside, else "inconclusive".
pub fn verdict_of_interval(lo: f64, hi: f64, m: f64) -> Verdict {
    if lo >= -m && hi <= m {
        Verdict::Agrees
    } else if lo > m || hi < -m {
        Verdict::Differs
    } else {
        Verdict::Inconclusive
    }
}

fn check_common(se: f64, dof: f64, margin: f64) -> Result<(), String> {
    if !(se.is_finite() && se >= 0.0) {
        return Err(format!("standard error {se} must be finite and >= 0"));
    }
    if dof.is_nan() || dof <= 0.0 {
        return Err(format!("degrees of freedom {dof} must be positive"));
    }
    if !(margin.is_finite() && margin > 0.0) {
        return Err(format!(
            "relative margin {margin} must be finite and positive"
        ));
    }
    Ok(())
}

/// An estimate compared with a published value that has no stated error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PublishedComparison {
    /// The estimate (units of the quantity).
    pub estimate: f64,
    /// Its standard error.
    pub se: f64,
    /// Degrees of freedom of the SE.
    pub dof: f64,
    /// The published value.
    pub published: f64,
    /// Relative margin m (0.1 means +-10 %).
    pub margin: f64,
    /// t_{0.95, dof}.
    pub t90: f64,
    /// estimate / published.
    pub ratio: f64,
    /// SE of the ratio, se / |published|.
    pub se_ratio: f64,
    /// Lower end of the 90 % CI of the ratio.
    pub ci90_low: f64,
    /// Upper end of the 90 % CI of the ratio.
    pub ci90_high: f64,
    /// Half width of the CI, t90 se_ratio.
    pub half_width: f64,
    /// The verdict against [1 - m, 1 + m].
    pub verdict: Verdict,
    /// For `Inconclusive`: factor by which the sample must grow to decide.
    pub grow_factor: Option<f64>,
}

/// Compare `estimate` +- `se` (with `dof` degrees of freedom) with a
/// published value without error: ratio = estimate/published, 90 % CI
/// ratio +- t_{0.95,dof} se/|published|, verdict against [1 - m, 1 + m].
pub fn compare_to_published(
    estimate: f64,
    se: f64,
    dof: f64,
    published: f64,
    margin: f64,
) -> Result<PublishedComparison, String> {
    check_common(se, dof, margin)?;
    if !estimate.is_finite() {
        return Err(format!("estimate {estimate} is not finite"));
    }
    if !(published.is_finite() && published != 0.0) {
        return Err(format!(
            "published value {published} must be finite and non-zero for a ratio"
        ));
    }
    let t = student_t_quantile(0.95, dof)?;
    let ratio = estimate / published;
    let se_ratio = se / published.abs();
    let half = t * se_ratio;
    let (verdict, grow_factor) = decide(ratio - 1.0, half, margin);
    Ok(PublishedComparison {
        estimate,
        se,
        dof,
        published,
        margin,
        t90: t,
        ratio,
        se_ratio,
        ci90_low: ratio - half,
        ci90_high: ratio + half,
        half_width: half,
        verdict,
        grow_factor,
    })
}

/// Two estimates of the same quantity (two codes, one case).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwoEstimateComparison {
    /// First estimate.
    pub estimate1: f64,
    /// Its SE.
    pub se1: f64,
    /// Its degrees of freedom.
    pub dof1: f64,
    /// Second estimate.
    pub estimate2: f64,
    /// Its SE.
    pub se2: f64,
    /// Its degrees of freedom.
    pub dof2: f64,
    /// Relative margin m.
    pub margin: f64,
    /// Mean of the two estimates, (e1 + e2)/2.
    pub mean: f64,
    /// Relative difference (e1 - e2)/mean.
    pub rel_diff: f64,
    /// Combined SE of the difference, sqrt(se1^2 + se2^2) (units of the quantity).
    pub se_diff: f64,
    /// SE of the relative difference, se_diff/|mean| (the mean taken as exact).
    pub se_rel: f64,
    /// Welch-Satterthwaite degrees of freedom,
    /// (se1^2 + se2^2)^2 / (se1^4/dof1 + se2^4/dof2) (infinite when both SEs are 0).
    pub dof: f64,
    /// t_{0.95, dof}.
    pub t90: f64,
    /// Lower end of the 90 % CI of the relative difference.
    pub ci90_low: f64,
    /// Upper end of the 90 % CI of the relative difference.
    pub ci90_high: f64,
    /// Half width, t90 se_rel.
    pub half_width: f64,
    /// Verdict against [-m, m].
    pub verdict: Verdict,
    /// For `Inconclusive`: factor by which both samples must grow to decide.
    pub grow_factor: Option<f64>,
}

/// Welch-Satterthwaite effective degrees of freedom of se1^2 + se2^2
/// (B. L. Welch, Biometrika 34, 28 (1947); F. E. Satterthwaite, Biometrics
/// Bull. 2, 110 (1946)): nu = (se1^2 + se2^2)^2 / (se1^4/nu1 + se2^4/nu2).
/// Infinite when both SEs are zero.
pub fn welch_satterthwaite(se1: f64, dof1: f64, se2: f64, dof2: f64) -> f64 {
    let (v1, v2) = (se1 * se1, se2 * se2);
    let den = v1 * v1 / dof1 + v2 * v2 / dof2;
    if den > 0.0 {
        (v1 + v2).powi(2) / den
    } else {
        f64::INFINITY
    }
}

/// Compare two estimates: relative difference (e1 - e2)/((e1 + e2)/2) with SE
/// sqrt(se1^2 + se2^2)/|mean| and Welch-Satterthwaite dof; verdict of its
/// 90 % CI against [-m, m].
pub fn compare_two(
    estimate1: f64,
    se1: f64,
    dof1: f64,
    estimate2: f64,
    se2: f64,
    dof2: f64,
    margin: f64,
) -> Result<TwoEstimateComparison, String> {
    check_common(se1, dof1, margin).map_err(|e| format!("first estimate: {e}"))?;
    check_common(se2, dof2, margin).map_err(|e| format!("second estimate: {e}"))?;
    if !(estimate1.is_finite() && estimate2.is_finite()) {
        return Err("estimates must be finite".into());
    }
    let mean = 0.5 * (estimate1 + estimate2);
    if mean == 0.0 {
        return Err("the mean of the two estimates is zero: no relative difference".into());
    }
    let se_diff = (se1 * se1 + se2 * se2).sqrt();
    let se_rel = se_diff / mean.abs();
    let dof = welch_satterthwaite(se1, dof1, se2, dof2);
    let t = student_t_quantile(0.95, dof)?;
    let rel_diff = (estimate1 - estimate2) / mean;
    let half = t * se_rel;
    let (verdict, grow_factor) = decide(rel_diff, half, margin);
    Ok(TwoEstimateComparison {
        estimate1,
        se1,
        dof1,
        estimate2,
        se2,
        dof2,
        margin,
        mean,
        rel_diff,
        se_diff,
        se_rel,
        dof,
        t90: t,
        ci90_low: rel_diff - half,
        ci90_high: rel_diff + half,
        half_width: half,
        verdict,
        grow_factor,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    // dof = 3 throughout the published cases: t_{0.95,3} = 2.353363.
    const T3: f64 = 2.353363;

    #[test]
    fn agrees_when_ci_inside_margin() {
        // ratio 1.02, half width 2.353363 * 0.01 = 0.0235 -> CI [0.996, 1.044]
        // inside [0.9, 1.1].
        let c = compare_to_published(1.02, 0.01, 3.0, 1.0, 0.1).unwrap();
        assert_eq!(c.verdict, Verdict::Agrees);
        assert!(c.grow_factor.is_none());
        assert!((c.half_width - T3 * 0.01).abs() < 1e-8);
    }

    #[test]
    fn differs_when_ci_outside_margin() {
        // ratio 1.3, CI [1.276, 1.324] above 1.1; and a low one below 0.9.
        let c = compare_to_published(13.0, 0.1, 3.0, 10.0, 0.1).unwrap();
        assert_eq!(c.verdict, Verdict::Differs);
        let d = compare_to_published(0.7, 0.01, 3.0, 1.0, 0.1).unwrap();
        assert_eq!(d.verdict, Verdict::Differs);
    }

    #[test]
    fn inconclusive_inside_gives_agreement_factor() {
        // ratio 1.05, se 0.05 -> half 0.11767; gap to the margin 0.05;
        // factor (0.11767/0.05)^2 = 5.5383. Check to 1e-5 relative (t to 7 digits).
        let c = compare_to_published(1.05, 0.05, 3.0, 1.0, 0.1).unwrap();
        assert_eq!(c.verdict, Verdict::Inconclusive);
        let f = c.grow_factor.unwrap();
        let want = (T3 * 0.05 / 0.05f64).powi(2);
        assert!((f / want - 1.0).abs() < 1e-5, "{f} vs {want}");
        // Shrinking the SE by sqrt(f) (a bit more) decides Agrees.
        let se = 0.05 / (f * 1.0001).sqrt();
        let d = compare_to_published(1.05, se, 3.0, 1.0, 0.1).unwrap();
        assert_eq!(d.verdict, Verdict::Agrees);
    }

    #[test]
    fn inconclusive_outside_gives_difference_factor() {
        // ratio 1.15, se 0.05 -> half 0.11767, distance beyond the margin 0.05.
        let c = compare_to_published(1.15, 0.05, 3.0, 1.0, 0.1).unwrap();
        assert_eq!(c.verdict, Verdict::Inconclusive);
        let f = c.grow_factor.unwrap();
        assert!((f / (T3 * 0.05 / 0.05f64).powi(2) - 1.0).abs() < 1e-5);
        let se = 0.05 / (f * 1.0001).sqrt();
        let d = compare_to_published(1.15, se, 3.0, 1.0, 0.1).unwrap();
        assert_eq!(d.verdict, Verdict::Differs);
    }

    #[test]
    fn on_the_margin_no_factor() {
        let c = compare_to_published(1.1, 0.05, 3.0, 1.0, 0.1).unwrap();
        assert_eq!(c.verdict, Verdict::Inconclusive);
        assert!(c.grow_factor.is_none());
    }

    #[test]
    fn two_codes_all_branches_and_welch_dof() {
        // Equal SEs and dofs: Welch dof = 2 nu exactly.
        assert!((welch_satterthwaite(1.0, 5.0, 1.0, 5.0) - 10.0).abs() < 1e-12);
        // Textbook check: se1^2 = 4/10, se2^2 = 9/20, nu = 9, 19
        // -> nu = 0.85^2/(0.16/9 + 0.2025/19) = 25.45.
        let nu = welch_satterthwaite(0.4f64.sqrt(), 9.0, 0.45f64.sqrt(), 19.0);
        assert!((nu - 0.7225 / (0.16 / 9.0 + 0.2025 / 19.0)).abs() < 1e-12);
        let a = compare_two(1.00, 0.005, 10.0, 1.01, 0.005, 10.0, 0.05).unwrap();
        assert_eq!(a.verdict, Verdict::Agrees);
        assert!((a.dof - 20.0).abs() < 1e-12);
        let d = compare_two(1.5, 0.005, 10.0, 1.0, 0.005, 10.0, 0.05).unwrap();
        assert_eq!(d.verdict, Verdict::Differs);
        let i = compare_two(1.03, 0.03, 10.0, 1.0, 0.03, 10.0, 0.05).unwrap();
        assert_eq!(i.verdict, Verdict::Inconclusive);
        let g = i.grow_factor.unwrap();
        let want = (i.half_width / (0.05 - i.rel_diff.abs())).powi(2);
        assert!((g - want).abs() < 1e-12 * want);
    }

    #[test]
    fn results_serialize_with_every_number() {
        let c = compare_to_published(1.05, 0.05, 3.0, 1.0, 0.1).unwrap();
        let s = serde_json::to_string(&c).unwrap();
        for key in [
            "ratio",
            "ci90_low",
            "ci90_high",
            "t90",
            "grow_factor",
            "Inconclusive",
        ] {
            assert!(s.contains(key), "{s}");
        }
        let back: PublishedComparison = serde_json::from_str(&s).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn bad_inputs() {
        assert!(compare_to_published(1.0, 0.1, 3.0, 0.0, 0.1)
            .unwrap_err()
            .contains("published"));
        assert!(compare_to_published(1.0, -0.1, 3.0, 1.0, 0.1)
            .unwrap_err()
            .contains("standard error"));
        assert!(compare_to_published(1.0, 0.1, 0.0, 1.0, 0.1)
            .unwrap_err()
            .contains("degrees"));
        assert!(compare_to_published(1.0, 0.1, 3.0, 1.0, 0.0)
            .unwrap_err()
            .contains("margin"));
        assert!(compare_two(1.0, 0.1, 3.0, -1.0, 0.1, 3.0, 0.1)
            .unwrap_err()
            .contains("zero"));
    }
}
