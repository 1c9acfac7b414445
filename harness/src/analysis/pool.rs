//! Campaigns of one setting pooled as replicas, and the paper's torque law
//! fitted to all of them (issue 16, item 4: verdicts that decide).
//!
//! Each sample is one steady torque of one campaign at one volume: its mean
//! and standard error by the plateau rule ([`super::plateau`]), its
//! effective number of independent samples `n_eff`, and the core seconds it
//! cost. Campaigns from other preparations (`run.seed`) are independent
//! replicas; branches of one pre-shear at other branch points share its
//! packing and are listed as what they are.
//!
//! - Per volume the samples are pooled by inverse-variance weights:
//!   `T = sum w_i T_i / sum w_i`, `SE = (sum w_i)^(-1/2)`, `w_i = SE_i^-2`.
//! - T = T0 + b V_b^(1/3) (eq. 9) is fitted to every sample by weighted
//!   least squares ([`fit::wls_line`], `Auto`: the SEs are multiplied by the
//!   Birge ratio sqrt(chi^2/dof) where it exceeds 1). b' is the same fit
//!   against S_c = (1 + theta/2) V_b^(1/3) (eq. 4): b' = b / (1 + theta/2).
//! - Degrees of freedom of the verdicts: n - 2 where the SEs were scaled
//!   (they then come from the residuals); otherwise the SEs are the
//!   samples' own, each with `n_eff - 1` degrees of freedom, and a
//!   coefficient `sum c_i T_i` with variance `sum c_i^2 SE_i^2` gets the
//!   Welch-Satterthwaite degrees of freedom (Satterthwaite 1946, Biometrics
//!   Bulletin 2(6) 110-114: `nu = (sum v_i)^2 / sum v_i^2 / nu_i`,
//!   `v_i = c_i^2 SE_i^2`).
//! - T0, b and b' are compared with the paper by
//!   [`verdict::compare_to_published`] at the margins of
//!   `reference/paper.toml`. An inconclusive verdict gives the factor by
//!   which the sample must grow; the compute to decide is that factor times
//!   the core time the samples took (more of the same runs, all volumes
//!   alike), and so is the compute for b to 10 % (a 90 % interval of +-10 %
//!   of the paper's b).

use super::fit::{self, SeScaling};
use super::verdict::{self, PublishedComparison};
use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// One steady torque of one campaign at one volume.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Sample {
    /// The campaign (replica) it belongs to.
    pub replica: String,
    /// Which runs it is (`pre-shear + branch 0 nl`, `branch`).
    pub runs: String,
    /// Their store keys: a run two campaigns share (one pre-shear) enters
    /// once.
    #[serde(default)]
    pub keys: Vec<String>,
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Mean torque over the steady window, N m.
    pub torque_nm: f64,
    /// Its standard error, N m.
    pub se_nm: f64,
    /// Effective number of independent samples.
    pub n_eff: f64,
    /// Start and end of the steady window, s.
    pub window_s: [f64; 2],
    /// Whether the plateau rule calls it steady.
    pub steady: bool,
    /// Core seconds the runs took (wall s of one thread each).
    pub core_s: f64,
}

/// The samples of one volume pooled.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Pooled {
    /// Volume, nl.
    pub volume_nl: f64,
    /// Inverse-variance weighted mean torque, N m.
    pub torque_nm: f64,
    /// Its SE, N m.
    pub se_nm: f64,
    /// Samples pooled.
    pub samples: usize,
    /// Total steady window, s.
    pub window_s: f64,
}

/// A fitted coefficient compared with the paper.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Coefficient {
    /// `T0`, `b` or `b_prime`.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Estimate.
    pub estimate: f64,
    /// Its SE.
    pub se: f64,
    /// Degrees of freedom of the SE.
    pub dof: f64,
    /// The comparison with the paper.
    pub comparison: PublishedComparison,
    /// Core hours to decide it (inconclusive), at today's cost.
    pub decide_core_h: Option<f64>,
}

/// The pooled campaigns.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Pool {
    /// Every sample.
    pub samples: Vec<Sample>,
    /// Per volume.
    pub pooled: Vec<Pooled>,
    /// T against V_b^(1/3) over every steady sample.
    pub fit: fit::LineFit,
    /// How the degrees of freedom were taken.
    pub dof_rule: String,
    /// T0, b, b'.
    pub coefficients: Vec<Coefficient>,
    /// Core hours of the steady samples.
    pub core_h: f64,
    /// Core hours for b to +-10 % (90 % interval) of the paper's b.
    pub b_to_10_percent_core_h: f64,
    /// (1 + theta/2), S_c / V_b^(1/3).
    pub rupture_factor: f64,
}

/// A published value and its margin, for [`pool`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// The paper's value.
    pub value: f64,
    /// Relative margin.
    pub margin: f64,
}

/// Pool the samples (only the steady ones enter) and compare T0, b, b' with
/// the paper's (`t0`, `b`, `b_prime`); `rupture_factor` = 1 + theta/2.
pub fn pool(
    samples: &[Sample],
    t0: Target,
    b: Target,
    b_prime: Target,
    rupture_factor: f64,
) -> Result<Pool, String> {
    let steady: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.steady && s.se_nm > 0.0 && s.torque_nm.is_finite())
        .collect();
    let mut vols: Vec<f64> = steady.iter().map(|s| s.volume_nl).collect();
    vols.sort_by(f64::total_cmp);
    vols.dedup();
    if vols.len() < 2 {
        return Err(format!(
            "{} steady samples at {} volume(s): a line needs two volumes",
            steady.len(),
            vols.len()
        ));
    }
    let pooled = vols
        .iter()
        .map(|&v| {
            let at: Vec<&&Sample> = steady.iter().filter(|s| s.volume_nl == v).collect();
            let w: f64 = at.iter().map(|s| s.se_nm.powi(-2)).sum();
            Pooled {
                volume_nl: v,
                torque_nm: at
                    .iter()
                    .map(|s| s.torque_nm * s.se_nm.powi(-2))
                    .sum::<f64>()
                    / w,
                se_nm: w.sqrt().recip(),
                samples: at.len(),
                window_s: at.iter().map(|s| s.window_s[1] - s.window_s[0]).sum(),
            }
        })
        .collect();
    let x: Vec<f64> = steady
        .iter()
        .map(|s| (s.volume_nl * 1e-12).cbrt())
        .collect();
    let y: Vec<f64> = steady.iter().map(|s| s.torque_nm).collect();
    let sig: Vec<f64> = steady.iter().map(|s| s.se_nm).collect();
    let f = fit::wls_line(&x, &y, &sig, SeScaling::Auto)?;
    // The coefficients as sums c_i T_i of the samples (weighted least
    // squares, w_i = 1/SE_i^2), for the Satterthwaite degrees of freedom.
    let w: Vec<f64> = sig.iter().map(|s| s.powi(-2)).collect();
    let sw: f64 = w.iter().sum();
    let xm = w.iter().zip(&x).map(|(w, x)| w * x).sum::<f64>() / sw;
    let sxx: f64 = w.iter().zip(&x).map(|(w, x)| w * (x - xm).powi(2)).sum();
    let c_b: Vec<f64> = w.iter().zip(&x).map(|(w, x)| w * (x - xm) / sxx).collect();
    let c_a: Vec<f64> = w.iter().zip(&c_b).map(|(w, cb)| w / sw - xm * cb).collect();
    let satterthwaite = |c: &[f64]| -> f64 {
        let v: Vec<f64> = c.iter().zip(&sig).map(|(c, s)| (c * s).powi(2)).collect();
        let num = v.iter().sum::<f64>().powi(2);
        let den: f64 = v
            .iter()
            .zip(&steady)
            .map(|(v, s)| v * v / (s.n_eff - 1.0).max(1.0))
            .sum();
        num / den
    };
    let (dof_a, dof_b, dof_rule) = if f.scaled {
        (
            f.dof as f64,
            f.dof as f64,
            format!(
                "n - 2 = {}: the SEs were scaled by the Birge ratio sqrt(chi^2/dof) = {:.3}",
                f.dof,
                f.chi2_per_dof.sqrt()
            ),
        )
    } else {
        (
            satterthwaite(&c_a),
            satterthwaite(&c_b),
            format!(
                "Welch-Satterthwaite over the samples' n_eff - 1 (chi^2/dof = {:.3} <= 1: the SEs are the samples' own)",
                f.chi2_per_dof
            ),
        )
    };
    let core_s: f64 = steady.iter().map(|s| s.core_s).sum();
    let core_h = core_s / 3600.0;
    let mut coefficients = Vec::new();
    for (name, unit, est, se, dof, target) in [
        ("T0", "N m", f.a, f.se_a, dof_a, t0),
        ("b", "N", f.b, f.se_b, dof_b, b),
        (
            "b_prime",
            "N",
            f.b / rupture_factor,
            f.se_b / rupture_factor,
            dof_b,
            b_prime,
        ),
    ] {
        let c = verdict::compare_to_published(est, se, dof, target.value, target.margin)?;
        coefficients.push(Coefficient {
            name: name.to_string(),
            unit: unit.to_string(),
            estimate: est,
            se,
            dof,
            decide_core_h: c.grow_factor.map(|g| g * core_h),
            comparison: c,
        });
    }
    let hb = coefficients[1].comparison.half_width;
    Ok(Pool {
        samples: samples.to_vec(),
        pooled,
        fit: f,
        dof_rule,
        coefficients,
        core_h,
        b_to_10_percent_core_h: (hb / 0.10).powi(2) * core_h,
        rupture_factor,
    })
}

/// The pool as Markdown.
pub fn markdown(p: &Pool) -> String {
    let mut s = String::new();
    s.push_str("## Samples (T in N m, +- SE by the plateau rule)\n\n");
    s.push_str("| replica | runs | V_b [nl] | window [s] | T | SE | n_eff | steady | core h |\n|---|---|---:|---|---:|---:|---:|---|---:|\n");
    for x in &p.samples {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2}-{:.2} | {:.5} | {:.5} | {:.1} | {} | {:.2} |",
            x.replica,
            x.runs,
            x.volume_nl,
            x.window_s[0],
            x.window_s[1],
            x.torque_nm,
            x.se_nm,
            x.n_eff,
            if x.steady { "yes" } else { "no (left out)" },
            x.core_s / 3600.0
        );
    }
    s.push_str("\n## Pooled per volume (inverse-variance weights)\n\n| V_b [nl] | samples | window [s] | T [N m] | SE [N m] |\n|---:|---:|---:|---:|---:|\n");
    for x in &p.pooled {
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {:.5} | {:.5} |",
            x.volume_nl, x.samples, x.window_s, x.torque_nm, x.se_nm
        );
    }
    let f = &p.fit;
    let _ = write!(
        s,
        "\n## T = T0 + b V_b^(1/3) over every steady sample\n\n\
         {} samples, chi^2/dof = {:.3}, SEs {}; degrees of freedom: {}. \
         b' = b / (1 + theta/2) = b / {:.5}.\n\n",
        f.n,
        f.chi2_per_dof,
        if f.scaled {
            "scaled by the Birge ratio"
        } else {
            "as stated"
        },
        p.dof_rule,
        p.rupture_factor
    );
    s.push_str("| coefficient | estimate | SE | dof | paper | ratio | 90 % CI | margin | verdict | grow by | core h to decide |\n|---|---:|---:|---:|---:|---:|---|---:|---|---:|---:|\n");
    for c in &p.coefficients {
        let v = &c.comparison;
        let _ = writeln!(
            s,
            "| {} [{}] | {:.5} | {:.5} | {:.1} | {} | {:.3} | [{:.3}, {:.3}] | {} | {:?} | {} | {} |",
            c.name,
            c.unit,
            c.estimate,
            c.se,
            c.dof,
            v.published,
            v.ratio,
            v.ci90_low,
            v.ci90_high,
            v.margin,
            v.verdict,
            v.grow_factor.map_or("-".into(), |g| format!("{g:.2}")),
            c.decide_core_h.map_or("-".into(), |h| format!("{h:.0}")),
        );
    }
    let _ = write!(
        s,
        "\nThe steady samples took {:.1} core hours (one thread per run). \
         b to +-10 % (a 90 % interval of +-10 % of the paper's b) would take \
         about {:.0} core hours of the same runs in all.\n",
        p.core_h, p.b_to_10_percent_core_h
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(v: f64, t: f64, se: f64, n_eff: f64) -> Sample {
        Sample {
            replica: "r".into(),
            runs: "branch".into(),
            keys: Vec::new(),
            volume_nl: v,
            torque_nm: t,
            se_nm: se,
            n_eff,
            window_s: [0.0, 10.0],
            steady: true,
            core_s: 3600.0,
        }
    }

    fn target(v: f64) -> Target {
        Target {
            value: v,
            margin: 0.25,
        }
    }

    #[test]
    fn exact_points_give_the_line_and_agree() {
        // T = 0.12 + 30 x on four volumes, tiny errors: the fit returns the
        // line (relative 1e-9) and every verdict agrees.
        let s: Vec<Sample> = [0.0, 14.0, 75.0, 200.0]
            .iter()
            .map(|&v| sample(v, 0.12 + 30.0 * (v * 1e-12f64).cbrt(), 1e-7, 50.0))
            .collect();
        let p = pool(&s, target(0.12), target(30.0), target(30.0 / 1.2), 1.2).unwrap();
        assert!((p.fit.a - 0.12).abs() < 1e-9 * 0.12);
        assert!((p.fit.b - 30.0).abs() < 1e-6 * 30.0);
        assert!((p.coefficients[2].estimate - 25.0).abs() < 1e-6 * 25.0);
        for c in &p.coefficients {
            assert_eq!(format!("{:?}", c.comparison.verdict), "Agrees", "{c:?}");
        }
    }

    #[test]
    fn replicas_pool_by_inverse_variance() {
        let s = vec![
            sample(0.0, 1.0, 1.0, 31.0),
            sample(0.0, 4.0, 2.0, 31.0),
            sample(200.0, 2.0, 1.0, 31.0),
        ];
        let p = pool(&s, target(1.0), target(1.0), target(1.0), 1.2).unwrap();
        // (1 x 1 + 4 x 1/4) / (1 + 1/4) = 1.6; SE = (1.25)^-1/2.
        assert!((p.pooled[0].torque_nm - 1.6).abs() < 1e-12);
        assert!((p.pooled[0].se_nm - 1.25f64.powf(-0.5)).abs() < 1e-12);
        assert_eq!(p.pooled[0].samples, 2);
    }

    #[test]
    fn stated_errors_get_the_satterthwaite_dof() {
        // Two dry replicas and one wet sample on a line (chi^2 = 0: the SEs
        // as stated). b = sum c_i T_i with c = (-1/2, -1/2, 1)/x2, so
        // v = (1/4, 1/4, 1) s^2/x2^2 and with n_eff - 1 = 20 each
        // nu = (3/2)^2 / ((1/16 + 1/16 + 1)/20) = 40; SE_b = sqrt(3/2) s/x2.
        let s = vec![
            sample(0.0, 0.12, 0.004, 21.0),
            sample(0.0, 0.12, 0.004, 21.0),
            sample(200.0, 0.15, 0.004, 21.0),
        ];
        let p = pool(&s, target(0.12), target(33.0), target(28.0), 1.17453).unwrap();
        assert!(!p.fit.scaled);
        assert!(
            (p.coefficients[1].dof - 40.0).abs() < 1e-9,
            "{}",
            p.coefficients[1].dof
        );
        let x = (200e-12f64).cbrt();
        assert!((p.coefficients[1].se - 0.004 * 1.5f64.sqrt() / x).abs() < 1e-9);
    }

    #[test]
    fn unsteady_samples_are_left_out_and_one_volume_is_refused() {
        let mut s = vec![
            sample(0.0, 0.12, 0.004, 21.0),
            sample(200.0, 0.15, 0.004, 21.0),
        ];
        s[1].steady = false;
        let e = pool(&s, target(0.12), target(33.0), target(28.0), 1.17).unwrap_err();
        assert!(e.contains("two volumes"), "{e}");
    }

    #[test]
    fn a_wide_interval_is_inconclusive_with_its_cost_to_decide() {
        let s = vec![
            sample(0.0, 0.12, 0.01, 21.0),
            sample(0.0, 0.12, 0.01, 21.0),
            sample(200.0, 0.14, 0.01, 21.0),
        ];
        let p = pool(&s, target(0.12), target(33.0), target(28.0), 1.17453).unwrap();
        let b = &p.coefficients[1];
        assert_eq!(format!("{:?}", b.comparison.verdict), "Inconclusive");
        // Three samples of one core hour each.
        let g = b.comparison.grow_factor.unwrap();
        assert!((b.decide_core_h.unwrap() - g * 3.0).abs() < 1e-9);
        let hb = b.comparison.half_width;
        assert!((p.b_to_10_percent_core_h - (hb / 0.1).powi(2) * 3.0).abs() < 1e-9);
    }
}
