//! The slope b from paired differences: each wet branch against the dry
//! continuation of its own packing over the same times (issue 16, item 4).
//!
//! A branch starts from the pre-shear's end, so for seconds afterwards its
//! torque follows the same slow rearrangements of the packing as the dry
//! continuation from that point: in the base campaign (seed 1) the wet and
//! the dry torque over the same window correlate by 0.3 to 0.7, and the dry
//! torque over a branch's window differs from the dry run's long mean by up
//! to 0.015 N m (0.113 over 10.6-13 s against 0.128 over 9-27 s). The
//! difference d(t) = T_wet(t) - T_dry(t) at the same time stamps cancels
//! that shared part (common random numbers: the variance of a difference
//! is Var_w + Var_d - 2 Cov), so its mean, with its own SE (the largest of
//! the block-averaging SE, [`super::steady::block_average`] by the Lee 2011
//! rule, s sqrt(tau_int / n) and the spread of window means: a run's own
//! rule, [`super::plateau::mean_se`]; the blocks alone until session 23),
//! measures the
//! torque increase of that volume with about half the SE of the two means
//! apart.
//!
//! The differences of one packing share its dry series, so they are
//! correlated: their covariances are estimated from the blocked means over
//! the overlap of their windows (block length the larger of the two chosen
//! ones; with fewer than four blocks from the raw correlation over the
//! overlap), `Cov(D_i, D_j) = n_O Gamma_ij / (n_i n_j)` with the long-run
//! cross-covariance `Gamma_ij = B cov(block means)` (for i = j this is the
//! blocking SE squared). b is the line through the origin, D = b V_b^(1/3),
//! weighted by 1/Var D_i alone, `b = sum w x D / sum w x^2`, with the
//! variance from the full covariance matrix, `Var b = sum_ij w_i w_j x_i
//! x_j C_ij / (sum w x^2)^2` (working independence with the sandwich
//! variance: K.-Y. Liang and S. L. Zeger, Biometrika 73, 13-22 (1986)).
//! Generalised least squares with the estimated C was tried first: on seed
//! 1 it put the line above four of the five differences (48.1 N against
//! 42.9 N here), the known behaviour of GLS with strongly correlated,
//! estimated covariances (Peelle's pertinent puzzle), so C sets the
//! error, not the weights. The SE is scaled by sqrt(chi^2 / (k - 1)),
//! chi^2 = r' C^-1 r of the residuals, where that exceeds 1 (Birge). A
//! covariance matrix that is not positive definite has its off-diagonal
//! part halved until it is.

//!
//! The band cohesion is paired the same way ([`Pairing::snapshots`]): its
//! series is the band fit of each snapshot alone at the window's band
//! nodes, one a second, where the torque's correlation time is about
//! 0.2 s, so the SE of a mean difference is s / sqrt(n) (the lag-1
//! autocorrelation of seed 4's dry series is -0.08 over 15 snapshots).
//! The field names are unit-free; the unit is the series' (N m for the
//! torque, Pa for the cohesion).

use super::steady::{block_average, PlateauRule};
use crate::stats::mean;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// V_b^(1/3), m, of a bridge volume in nl: the abscissa of b and a.
pub fn cube_root_m(volume_nl: f64) -> f64 {
    (volume_nl * 1e-12).cbrt()
}

/// How a series' differences are turned into a mean and its SE.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pairing {
    /// Fewest paired time stamps a branch needs.
    pub min_pairs: usize,
    /// The SE of a mean difference: block averaging (Lee 2011 rule) for a
    /// correlated series, or s / sqrt(n) for independent samples.
    pub blocked: bool,
}

impl Pairing {
    /// The torque series (rows every 0.01 s, correlated over about 0.2 s):
    /// at least 32 stamps, block averaging.
    pub fn torque() -> Self {
        Self {
            min_pairs: 32,
            blocked: true,
        }
    }

    /// Snapshot series (one a second, nearly independent): at least 4
    /// stamps, s / sqrt(n).
    pub fn snapshots() -> Self {
        Self {
            min_pairs: 4,
            blocked: false,
        }
    }
}

/// One wet branch as [`paired_slope`] takes it.
#[derive(Clone, Copy, Debug)]
pub struct Branch<'a> {
    /// Its store key.
    pub key: &'a str,
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Its steady window, s.
    pub window_s: [f64; 2],
    /// Time stamps, s.
    pub t: &'a [f64],
    /// The series (torque, N m; cohesion, Pa).
    pub x: &'a [f64],
}

/// One wet branch minus the dry continuation over the same times.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PairedDiff {
    /// The branch's store key.
    pub key: String,
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// The window paired, s: the first and the last time stamp of the
    /// branch's steady window that the dry continuation has too.
    pub window_s: [f64; 2],
    /// The branch's steady window, s (records before session 19: the
    /// paired window, which was at least 90 % of it).
    #[serde(default = "no_window")]
    pub branch_window_s: [f64; 2],
    /// Time stamps paired.
    pub n: usize,
    /// The branch's steady time stamps (`n` of them paired; 0 in records
    /// before session 19).
    #[serde(default)]
    pub of: usize,
    /// Mean wet value over them.
    #[serde(alias = "wet_nm")]
    pub wet: f64,
    /// Mean dry value over the same times.
    #[serde(alias = "dry_nm")]
    pub dry: f64,
    /// Mean difference.
    #[serde(alias = "diff_nm")]
    pub diff: f64,
    /// Its SE ([`Pairing`]).
    #[serde(alias = "se_nm")]
    pub se: f64,
    /// Effective independent samples of the difference.
    pub n_eff: f64,
    /// Correlation of the wet and the dry series over the window.
    pub correlation: f64,
    /// The slope of this volume alone, D / V_b^(1/3) (b, N; a, Pa/m).
    #[serde(alias = "b_n")]
    pub slope: f64,
}

/// The paired slope of one packing.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PairedSlope {
    /// The campaign (replica).
    pub replica: String,
    /// The packing (its pre-shear key).
    pub packing: String,
    /// The differences.
    pub diffs: Vec<PairedDiff>,
    /// Their covariance matrix (the series' unit squared).
    pub cov: Vec<Vec<f64>>,
    /// How many times the off-diagonal part was halved to make it positive
    /// definite.
    pub shrunk: usize,
    /// The slope (b, N; a, Pa/m).
    #[serde(alias = "b")]
    pub slope: f64,
    /// Its SE (scaled when `scaled`).
    #[serde(alias = "se_b")]
    pub se_slope: f64,
    /// Degrees of freedom: k - 1 where scaled, else the smallest n_eff - 1.
    pub dof: f64,
    /// chi^2 / (k - 1) of the line through the origin (NaN for k = 1).
    pub chi2_per_dof: f64,
    /// Whether the SE was scaled by sqrt(chi2_per_dof).
    pub scaled: bool,
    /// Branches that could not be paired, with the reason.
    pub unpaired: Vec<String>,
}

fn no_window() -> [f64; 2] {
    [f64::NAN, f64::NAN]
}

fn stamp(t: f64) -> i64 {
    (t * 1e6).round() as i64
}

/// Sample covariance (n - 1).
fn cov(a: &[f64], b: &[f64]) -> f64 {
    use statrs::statistics::Statistics;
    a.iter().covariance(b.iter())
}

fn block_means(x: &[f64], b: usize) -> Vec<f64> {
    x.chunks_exact(b.max(1)).map(mean).collect()
}

/// Lower Cholesky factor of `a`, or None when it is not positive definite.
fn cholesky(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let k = a.len();
    let mut l = vec![vec![0.0; k]; k];
    for i in 0..k {
        for j in 0..=i {
            let s: f64 = (0..j).map(|m| l[i][m] * l[j][m]).sum();
            if i == j {
                let d = a[i][i] - s;
                if d <= 0.0 || !d.is_finite() {
                    return None;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (a[i][j] - s) / l[j][j];
            }
        }
    }
    Some(l)
}

/// Solve L L' y = v.
fn solve(l: &[Vec<f64>], v: &[f64]) -> Vec<f64> {
    let k = l.len();
    let mut z = vec![0.0; k];
    for i in 0..k {
        z[i] = (v[i] - (0..i).map(|m| l[i][m] * z[m]).sum::<f64>()) / l[i][i];
    }
    let mut y = vec![0.0; k];
    for i in (0..k).rev() {
        y[i] = (z[i] - (i + 1..k).map(|m| l[m][i] * y[m]).sum::<f64>()) / l[i][i];
    }
    y
}

struct Series {
    stamps: Vec<i64>,
    d: Vec<f64>,
    block: usize,
}

/// The paired slope of one packing: its dry trajectory (`dry_t`, `dry_x`:
/// the pre-shear and its 0 nl continuation) and its wet branches. None when
/// no branch could be paired (the reasons in the error).
pub fn paired_slope(
    replica: &str,
    packing: &str,
    dry_t: &[f64],
    dry_x: &[f64],
    branches: &[Branch<'_>],
    rule: Pairing,
) -> Result<PairedSlope, String> {
    let dry: HashMap<i64, f64> = dry_t
        .iter()
        .zip(dry_x)
        .map(|(t, x)| (stamp(*t), *x))
        .collect();
    let mut diffs = Vec::new();
    let mut series = Vec::new();
    let mut unpaired = Vec::new();
    for b in branches {
        let inside: Vec<(f64, f64)> =
            b.t.iter()
                .zip(b.x)
                .filter(|(t, _)| **t >= b.window_s[0] && **t <= b.window_s[1])
                .map(|(t, x)| (*t, *x))
                .collect();
        // Paired over the times both have: a branch that ran on past the
        // dry continuation's end (or started before its steady part) keeps
        // its pairing over the common times; its later part enters the
        // unpaired fits only. (Until session 19 a branch needed 90 % of its
        // window covered, so seed 6's 200 nl branch, run on to 27 s past a
        // dry continuation that had met its precision at 20 s, fell back
        // from 47.1 +- 4.4 N paired over 11.4-20 s to 43.3 +- 8.2 N
        // unpaired.)
        let pairs: Vec<(i64, f64, f64, f64)> = inside
            .iter()
            .filter_map(|(t, x)| dry.get(&stamp(*t)).map(|d| (stamp(*t), *t, *x, *d)))
            .collect();
        if pairs.len() < rule.min_pairs {
            unpaired.push(format!(
                "{} nl [{}]: {} of its {} steady time stamps have a dry value, at least {} are needed (the dry continuation must overlap the branch's steady window)",
                b.volume_nl,
                b.key,
                pairs.len(),
                inside.len(),
                rule.min_pairs
            ));
            continue;
        }
        let wet: Vec<f64> = pairs.iter().map(|p| p.2).collect();
        let dr: Vec<f64> = pairs.iter().map(|p| p.3).collect();
        let d: Vec<f64> = pairs.iter().map(|p| p.2 - p.3).collect();
        let n = d.len();
        let (se, n_eff, block) = if rule.blocked {
            // The block SE and, as a run's own check takes it, s
            // sqrt(tau_int / n) and the spread of window means, the largest
            // (plateau::mean_se), and at least s / sqrt(n) (a tau_int
            // estimated below 1 does not make positively correlated torques
            // better than independent): over a short window the blocks
            // alone can put the SE far below s / sqrt(n).
            let ba = block_average(&d, PlateauRule::Lee2011)?;
            let sd = ba.naive_se * (n as f64).sqrt();
            let se = super::plateau::mean_se(&d, ba.se, sd)?.se.max(ba.naive_se);
            (se, (sd / se).powi(2), ba.block_size)
        } else {
            ((cov(&d, &d) / n as f64).sqrt(), n as f64, 1)
        };
        let x = cube_root_m(b.volume_nl);
        let diff = mean(&d);
        diffs.push(PairedDiff {
            key: b.key.to_string(),
            volume_nl: b.volume_nl,
            window_s: [pairs[0].1, pairs[n - 1].1],
            branch_window_s: b.window_s,
            n,
            of: inside.len(),
            wet: mean(&wet),
            dry: mean(&dr),
            diff,
            se,
            n_eff,
            correlation: cov(&wet, &dr) / (cov(&wet, &wet) * cov(&dr, &dr)).sqrt(),
            slope: diff / x,
        });
        series.push(Series {
            stamps: pairs.iter().map(|p| p.0).collect(),
            d,
            block,
        });
    }
    if diffs.is_empty() {
        return Err(format!(
            "{replica}: no wet branch could be paired with the dry continuation: {}",
            unpaired.join("; ")
        ));
    }
    let k = diffs.len();
    let mut c = vec![vec![0.0; k]; k];
    for i in 0..k {
        c[i][i] = diffs[i].se.powi(2);
        for j in 0..i {
            let at: HashMap<i64, f64> = series[j]
                .stamps
                .iter()
                .zip(&series[j].d)
                .map(|(s, d)| (*s, *d))
                .collect();
            let (a, bb): (Vec<f64>, Vec<f64>) = series[i]
                .stamps
                .iter()
                .zip(&series[i].d)
                .filter_map(|(s, d)| at.get(s).map(|e| (*d, *e)))
                .unzip();
            let n_o = a.len();
            let v = if n_o < 2 {
                0.0
            } else {
                let bl = series[i].block.max(series[j].block);
                let gamma = if n_o / bl >= 4 {
                    bl as f64 * cov(&block_means(&a, bl), &block_means(&bb, bl))
                } else {
                    let rho = cov(&a, &bb) / (cov(&a, &a) * cov(&bb, &bb)).sqrt();
                    let gi = diffs[i].n as f64 * c[i][i];
                    let gj = diffs[j].n as f64 * diffs[j].se.powi(2);
                    if rho.is_finite() {
                        rho * (gi * gj).sqrt()
                    } else {
                        0.0
                    }
                };
                n_o as f64 * gamma / (diffs[i].n as f64 * diffs[j].n as f64)
            };
            c[i][j] = v;
            c[j][i] = v;
        }
    }
    let mut shrunk = 0;
    let l = loop {
        if let Some(l) = cholesky(&c) {
            break l;
        }
        shrunk += 1;
        for (i, row) in c.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                if i != j {
                    *v *= if shrunk > 20 { 0.0 } else { 0.5 };
                }
            }
        }
        if shrunk > 21 {
            return Err(format!(
                "{replica}: the differences' variances are not positive"
            ));
        }
    };
    let x: Vec<f64> = diffs.iter().map(|d| cube_root_m(d.volume_nl)).collect();
    let dv: Vec<f64> = diffs.iter().map(|d| d.diff).collect();
    // Weights 1/Var D_i (working independence), the variance from the full
    // covariance matrix (the sandwich).
    let w: Vec<f64> = (0..k).map(|i| c[i][i].recip()).collect();
    let swxx: f64 = (0..k).map(|i| w[i] * x[i] * x[i]).sum();
    let b = (0..k).map(|i| w[i] * x[i] * dv[i]).sum::<f64>() / swxx;
    let var_b: f64 = (0..k)
        .flat_map(|i| (0..k).map(move |j| (i, j)))
        .map(|(i, j)| w[i] * w[j] * x[i] * x[j] * c[i][j])
        .sum::<f64>()
        / (swxx * swxx);
    let r: Vec<f64> = dv.iter().zip(&x).map(|(d, x)| d - b * x).collect();
    let cr = solve(&l, &r);
    let chi2: f64 = r.iter().zip(&cr).map(|(a, b)| a * b).sum();
    let chi2_per_dof = if k > 1 {
        chi2 / (k - 1) as f64
    } else {
        f64::NAN
    };
    let scaled = k > 1 && chi2_per_dof > 1.0;
    let se_b = (var_b * if scaled { chi2_per_dof } else { 1.0 }).sqrt();
    let dof = if scaled {
        (k - 1) as f64
    } else {
        diffs
            .iter()
            .map(|d| (d.n_eff - 1.0).max(1.0))
            .fold(f64::INFINITY, f64::min)
    };
    Ok(PairedSlope {
        replica: replica.to_string(),
        packing: packing.to_string(),
        diffs,
        cov: c,
        shrunk,
        slope: b,
        se_slope: se_b,
        dof,
        chi2_per_dof,
        scaled,
        unpaired,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An AR(1) series with correlation `phi` per step, unit innovations
    /// scaled by `s`, from a fixed linear congruential generator (Box-Muller).
    fn ar1(n: usize, phi: f64, s: f64, seed: u64) -> Vec<f64> {
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut u = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let mut x = 0.0;
        (0..n)
            .map(|_| {
                let g = (-2.0 * u().ln()).sqrt() * (2.0 * std::f64::consts::PI * u()).cos();
                x = phi * x + s * g;
                x
            })
            .collect()
    }

    #[test]
    fn a_shared_slow_mode_cancels_in_the_difference_and_b_is_recovered() {
        // Dry: 0.12 + slow AR(1) (phi 0.99, sd about 0.007) + fast noise;
        // wet branches of 14, 75 and 200 nl: the same slow part + 30 N x
        // V^(1/3) + their own fast noise. The paired SE must be well below
        // the two means' SEs apart (the slow part is most of the variance),
        // b within 3 SE of 30 N, chi^2/dof sane.
        let n = 4000;
        let t: Vec<f64> = (0..n).map(|i| 9.0 + 0.01 * i as f64).collect();
        let slow = ar1(n, 0.99, 0.001, 1);
        let dry: Vec<f64> = slow
            .iter()
            .zip(ar1(n, 0.5, 0.004, 2))
            .map(|(s, f)| 0.12 + s + f)
            .collect();
        let wets: Vec<(f64, Vec<f64>)> = [14.0, 75.0, 200.0]
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let x = (v * 1e-12f64).cbrt();
                let w = slow
                    .iter()
                    .zip(ar1(n, 0.5, 0.004, 10 + k as u64))
                    .map(|(s, f)| 0.12 + 30.0 * x + s + f)
                    .collect();
                (v, w)
            })
            .collect();
        let keys = ["a", "b", "c"];
        let branches: Vec<Branch> = wets
            .iter()
            .zip(keys)
            .map(|((v, w), key)| Branch {
                key,
                volume_nl: *v,
                window_s: [9.5, 48.0],
                t: &t,
                x: w,
            })
            .collect();
        let p = paired_slope("r", "p", &t, &dry, &branches, Pairing::torque()).unwrap();
        assert_eq!(p.diffs.len(), 3);
        assert!(p.unpaired.is_empty());
        assert!(
            (p.slope - 30.0).abs() < 3.0 * p.se_slope,
            "b {} +- {}",
            p.slope,
            p.se_slope
        );
        let d = &p.diffs[2];
        let apart = {
            let w: Vec<f64> = t
                .iter()
                .zip(&wets[2].1)
                .filter(|(t, _)| **t >= 9.5)
                .map(|x| *x.1)
                .collect();
            let dr: Vec<f64> = t
                .iter()
                .zip(&dry)
                .filter(|(t, _)| **t >= 9.5)
                .map(|x| *x.1)
                .collect();
            let a = block_average(&w, PlateauRule::Lee2011).unwrap().se;
            let b = block_average(&dr, PlateauRule::Lee2011).unwrap().se;
            a.hypot(b)
        };
        assert!(
            d.se < 0.6 * apart,
            "paired {} against apart {}",
            d.se,
            apart
        );
        assert!(d.correlation > 0.3, "{}", d.correlation);
        // The differences share the dry series' fast noise: positive covariances.
        assert!(p.cov[1][0] > 0.0 && p.cov[2][1] > 0.0, "{:?}", p.cov);
        assert_eq!(p.shrunk, 0);
    }

    /// Seed 10 (session 23): over the 94 stamps of its first paired second
    /// the block SE of the difference was 2.0e-4 N m, a ninth of s /
    /// sqrt(n), and the pair rule read 7257 effective samples from 94.
    /// Over short windows of positively correlated differences (AR(1),
    /// phi = 0.6, tau_int 4 stamps) the SE now never falls below s /
    /// sqrt(n) (so n_eff <= n), and its 90 % intervals cover the true mean
    /// (0) in at least 85 % of 400 windows: the binomial SE of a 90 %
    /// coverage over 400 is 1.5 %, so 85 % is 3.3 of them below, while
    /// the blocks alone cover less. Measured: 88.2 %, the blocks alone
    /// 77.2 % (47 of the 400 block SEs below s / sqrt(n)).
    #[test]
    fn a_short_paired_window_gets_no_se_below_its_naive_one() {
        let n = 94;
        let t: Vec<f64> = (0..n).map(|i| 6.06 + 0.01 * i as f64).collect();
        let (mut covered, mut covered_blocks, mut below) = (0, 0, 0);
        let windows = 400;
        for seed in 0..windows {
            let dry = ar1(n, 0.6, 0.01, 2 * seed + 100);
            let wet = ar1(n, 0.6, 0.01, 2 * seed + 101);
            let branches = [Branch {
                key: "w",
                volume_nl: 200.0,
                window_s: [t[0], t[n - 1]],
                t: &t,
                x: &wet,
            }];
            let p = paired_slope("r", "p", &t, &dry, &branches, Pairing::torque()).unwrap();
            let d = &p.diffs[0];
            let diff: Vec<f64> = wet.iter().zip(&dry).map(|(w, x)| w - x).collect();
            let m = mean(&diff);
            let naive = (cov(&diff, &diff) / n as f64).sqrt();
            assert!(
                d.se >= naive * (1.0 - 1e-12),
                "seed {seed}: {} < {naive}",
                d.se
            );
            assert!(
                d.n_eff <= n as f64 * (1.0 + 1e-9),
                "seed {seed}: {}",
                d.n_eff
            );
            covered += usize::from(m.abs() <= 1.645 * d.se);
            let blocks = block_average(&diff, PlateauRule::Lee2011).unwrap().se;
            covered_blocks += usize::from(m.abs() <= 1.645 * blocks);
            below += usize::from(blocks < naive);
        }
        let f = covered as f64 / windows as f64;
        let fb = covered_blocks as f64 / windows as f64;
        eprintln!("90 % intervals covering: {f:.3} (blocks alone {fb:.3}, below s/sqrt(n) in {below} of {windows})");
        assert!(f >= 0.85, "coverage {f}");
        assert!(fb < f, "the blocks alone covered {fb}, the SE used {f}");
    }

    #[test]
    fn exact_differences_give_the_slope_and_a_branch_beyond_the_dry_run_is_not_paired() {
        // wet = dry + 30 x exactly, plus a tiny independent ripple so that
        // the SEs are not zero: b = 30 N to 1e-6; a branch whose window lies
        // past the dry run's end is listed as unpaired with the reason.
        let n = 1000;
        let t: Vec<f64> = (0..n).map(|i| 9.0 + 0.01 * i as f64).collect();
        let dry = ar1(n, 0.9, 0.003, 5)
            .iter()
            .map(|v| 0.12 + v)
            .collect::<Vec<_>>();
        let x = (200e-12f64).cbrt();
        let ripple = ar1(n, 0.0, 1e-9, 6);
        let wet: Vec<f64> = dry
            .iter()
            .zip(&ripple)
            .map(|(d, r)| d + 30.0 * x + r)
            .collect();
        let late_t: Vec<f64> = t.iter().map(|t| t + 20.0).collect();
        let branches = [
            Branch {
                key: "w",
                volume_nl: 200.0,
                window_s: [9.0, 19.0],
                t: &t,
                x: &wet,
            },
            Branch {
                key: "late",
                volume_nl: 75.0,
                window_s: [29.0, 39.0],
                t: &late_t,
                x: &wet,
            },
        ];
        let p = paired_slope("r", "p", &t, &dry, &branches, Pairing::torque()).unwrap();
        assert!((p.slope - 30.0).abs() < 1e-6 * 30.0, "{}", p.slope);
        assert_eq!(p.unpaired.len(), 1);
        assert!(
            p.unpaired[0].contains("75 nl [late]: 0 of its"),
            "{:?}",
            p.unpaired
        );
        assert!((p.diffs[0].correlation - 1.0).abs() < 1e-6);
        let none = paired_slope("r", "p", &t, &dry, &branches[1..], Pairing::torque()).unwrap_err();
        assert!(none.contains("no wet branch could be paired"), "{none}");
    }

    /// Seed 6 (session 19): its 200 nl branch ran on to 27 s, past the
    /// dry continuation's end at 20 s, and lost its pairing (90 % of the
    /// window had to be covered). Over the common times the exact
    /// differences give b = 30 N to 1e-6 although the branch's later part
    /// is far off (it is left out, not averaged in); an overlap of fewer
    /// than 32 stamps is still refused.
    #[test]
    fn a_wet_branch_longer_than_its_dry_continuation_stays_paired() {
        let n = 1000;
        let t: Vec<f64> = (0..n).map(|i| 9.0 + 0.01 * i as f64).collect();
        let dry: Vec<f64> = ar1(n, 0.9, 0.003, 5).iter().map(|v| 0.12 + v).collect();
        let x = (200e-12f64).cbrt();
        let ripple = ar1(2 * n, 0.0, 1e-9, 6);
        let long_t: Vec<f64> = (0..2 * n).map(|i| 9.0 + 0.01 * i as f64).collect();
        let wet: Vec<f64> = (0..2 * n)
            .map(|i| if i < n { dry[i] + 30.0 * x } else { 1.0 } + ripple[i])
            .collect();
        let branches = [
            Branch {
                key: "long",
                volume_nl: 200.0,
                window_s: [8.995, 28.995],
                t: &long_t,
                x: &wet,
            },
            Branch {
                key: "late",
                volume_nl: 75.0,
                window_s: [18.795, 28.995],
                t: &long_t,
                x: &wet,
            },
        ];
        let p = paired_slope("r", "p", &t, &dry, &branches, Pairing::torque()).unwrap();
        let d = &p.diffs[0];
        assert!((p.slope - 30.0).abs() < 1e-6 * 30.0, "{}", p.slope);
        assert_eq!((d.n, d.of), (n, 2 * n));
        assert!((d.window_s[0] - 9.0).abs() < 1e-9 && (d.window_s[1] - 18.99).abs() < 1e-9);
        assert_eq!(d.branch_window_s, [8.995, 28.995]);
        assert_eq!(p.unpaired.len(), 1);
        assert!(
            p.unpaired[0].contains("75 nl [late]: 20 of its 1020")
                && p.unpaired[0].contains("at least 32"),
            "{:?}",
            p.unpaired
        );
    }

    #[test]
    fn snapshot_series_pair_with_the_plain_standard_error_and_need_four_stamps() {
        // Cohesion-like series, one value a second: a shared part of s.d.
        // 5 Pa and own noise of 1 Pa; wet = dry + 2e4 Pa/m x V^(1/3) + own
        // noise. The SE of the mean difference is s / sqrt(n) of the
        // differences exactly, far below the two means' apart, and the
        // slope comes back within 3 SE; a branch with 3 stamps is refused
        // naming the 4 it needs.
        let n = 12;
        let t: Vec<f64> = (0..n).map(|i| 10.0 + i as f64).collect();
        let shared = ar1(n, 0.0, 5.0, 21);
        let dry: Vec<f64> = shared
            .iter()
            .zip(ar1(n, 0.0, 1.0, 22))
            .map(|(s, e)| 1.0 + s + e)
            .collect();
        let x = (200e-12f64).cbrt();
        let wet: Vec<f64> = shared
            .iter()
            .zip(ar1(n, 0.0, 1.0, 23))
            .map(|(s, e)| 1.0 + 2e4 * x + s + e)
            .collect();
        let branches = [
            Branch {
                key: "w",
                volume_nl: 200.0,
                window_s: [10.0, 21.0],
                t: &t,
                x: &wet,
            },
            Branch {
                key: "short",
                volume_nl: 75.0,
                window_s: [19.0, 21.0],
                t: &t,
                x: &wet,
            },
        ];
        let p = paired_slope("r", "p", &t, &dry, &branches, Pairing::snapshots()).unwrap();
        let d: Vec<f64> = wet.iter().zip(&dry).map(|(w, d)| w - d).collect();
        let se = (cov(&d, &d) / n as f64).sqrt();
        assert!((p.diffs[0].se - se).abs() < 1e-12 * se);
        assert_eq!(p.diffs[0].n_eff, n as f64);
        let apart = ((cov(&wet, &wet) + cov(&dry, &dry)) / n as f64).sqrt();
        assert!(se < 0.5 * apart, "paired {se} against apart {apart}");
        assert!(
            (p.slope - 2e4).abs() < 3.0 * p.se_slope,
            "{} +- {}",
            p.slope,
            p.se_slope
        );
        assert!(
            p.unpaired.len() == 1 && p.unpaired[0].contains("at least 4"),
            "{:?}",
            p.unpaired
        );
    }
}
