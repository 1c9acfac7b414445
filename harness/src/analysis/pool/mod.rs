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
//! - T0 comes from T = T0_i + b V_b^(1/3) (eq. 9) with one intercept per
//!   packing (a packing: one prepared and pre-sheared state; its branches
//!   share it) and one slope ([`PackingFit`]), so that a packing with only
//!   a dry sample gives its own intercept and nothing to b. The slope is
//!   the "within" estimator of panel data (each packing centred on its own
//!   weighted means; J. M. Wooldridge, Econometric Analysis of Cross
//!   Section and Panel Data, 2nd ed. 2010, section 10.5), its SE scaled by
//!   the Birge ratio of the within residuals (n - k - 1 degrees of freedom,
//!   k packings) where that exceeds 1. T0 is the random-effects mean of the
//!   packings' intercepts (R. DerSimonian and N. Laird, Controlled Clinical
//!   Trials 7, 177-188 (1986): the spread between packings tau^2 from
//!   Cochran's Q), its SE with tau^2 in it: the paper's T0 is compared with
//!   the mean over packings, not with one packing's.
//! - b comes from each packing's own slope ([`Slopes`]): the paired one
//!   where the packing has a dry continuation over its wet branches'
//!   windows ([`super::paired`]: the wet minus the dry torque at the same
//!   times, which cancels the packing's slow rearrangements that both
//!   follow from the branch point), else the line through its own dry and
//!   wet means. The packings' slopes are independent. The verdicts' b is
//!   their random-effects mean ([`RandomEffects`]), with the packings it
//!   would take to decide; their inverse-variance mean with its
//!   Birge-scaled SE ([`Slopes`]) is compared with the paper beside it
//!   (`b, inverse variance`), and is the verdicts' b where there is one
//!   packing. Why the random-effects mean (decided in session 21, while
//!   both said "inconclusive", so not by its verdict): the packings are
//!   draws of one preparation protocol (`run.seed`), and the paper's b is
//!   one number for that protocol, so the quantity compared is the mean
//!   over packings, not the common value of the packings at hand; a
//!   packing's b differs from that mean by its own physical scatter (seeds
//!   1 to 7: tau = 4.1 N, Q = 7.3 on 5 dof), which is additive, not a
//!   factor on the packings' SEs as the Birge scaling assumes, and the
//!   inverse-variance weights then favour the packings that happened to be
//!   measured longest. T0 is the random-effects mean of the intercepts for
//!   the same reason. With no spread beyond the errors (tau = 0) the two
//!   means are one, and the SE (the larger of the DerSimonian-Laird and the
//!   Hartung-Knapp one, on k - 1 dof) is the Birge-scaled one. The
//!   paper's number itself is one packing's (the authors' driver starts
//!   every volume from one settled packing): [`super::one_packing`]
//!   compares it as such, beside these verdicts.
//! - The line with one intercept for every sample ([`fit::wls_line`],
//!   `Auto`) is kept beside them as a cross-check (the pool's `fit`).
//!   b' = b / (1 + theta/2) (eq. 4: S_c = (1 + theta/2) V_b^(1/3)).
//! - Degrees of freedom of the verdicts: the residuals' where the SEs were
//!   scaled; otherwise the SEs are the samples' own, each with `n_eff - 1`
//!   degrees of freedom, and a coefficient `sum c_i T_i` with variance
//!   `sum c_i^2 SE_i^2` gets the Welch-Satterthwaite degrees of freedom
//!   (Satterthwaite 1946, Biometrics Bulletin 2(6) 110-114:
//!   `nu = (sum v_i)^2 / sum v_i^2 / nu_i`, `v_i = c_i^2 SE_i^2`); T0's
//!   between-packing part `tau^2 sum u_i^2` enters that sum with k - 1.
//! - T0, b and b' are compared with the paper by
//!   [`verdict::compare_to_published`] at the margins of
//!   `reference/paper.toml`. An inconclusive verdict gives the factor by
//!   which the sample must grow; the compute to decide is that factor times
//!   the core time the samples took (more of the same runs, all volumes
//!   alike), and so is the compute for b to 10 % (a 90 % interval of +-10 %
//!   of the paper's b).

mod markdown;
pub use markdown::{comparison_cells, markdown};

use super::fit::{self, SeScaling};
pub use super::random_effects::{random_effects, DecisionChance, RandomEffects};
use super::verdict::{self, PublishedComparison};
use serde::{Deserialize, Serialize};

/// What a pool pools: the steady torque (eq. 9, T = T0 + b V_b^(1/3))
/// or the band's cohesion (eq. 6, c = c0 + a V_b^(1/3)). The samples'
/// values and SEs, the intercepts and the slopes are in its units.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Quantity {
    /// Its symbol (`T`, `c`).
    pub symbol: String,
    /// Its unit (`N m`, `Pa`).
    pub unit: String,
    /// The intercept's, the slope's and the S_c slope's names, as in
    /// `reference/paper.toml` (`T0`, `b`, `b_prime`).
    pub coefficients: [String; 3],
    /// The slope's unit (`N`, `Pa/m`).
    pub slope_unit: String,
    /// How a sample's mean and SE were taken.
    pub estimator: String,
    /// The samples carry no SE of their own (equal weights): the fit's SEs
    /// come from its residuals (ordinary least squares) and the slope from
    /// the within fit of every packing at once.
    #[serde(default)]
    pub se_from_residuals: bool,
    /// A variance every sample shares (variance, its dof), added to the
    /// intercept's: for c*, (P_avg SE(mu*))^2, since an error of mu* shifts
    /// every c* by -P_avg of it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shared_variance: Option<(f64, f64)>,
}

impl Quantity {
    /// The full-cell torque by the plateau rule.
    pub fn torque() -> Self {
        Self {
            symbol: "T".into(),
            unit: "N m".into(),
            coefficients: ["T0".into(), "b".into(), "b_prime".into()],
            slope_unit: "N".into(),
            estimator: "the full-cell torque over the steady window, +- SE by the plateau rule"
                .into(),
            se_from_residuals: false,
            shared_variance: None,
        }
    }

    /// The band fit's cohesion of each run's report.
    pub fn cohesion() -> Self {
        Self {
            symbol: "c".into(),
            unit: "Pa".into(),
            coefficients: ["c0".into(), "a".into(), "a_prime".into()],
            slope_unit: "Pa/m".into(),
            estimator: "the intercept of tau = mu P + c over the shear band of the fields averaged over the steady window's snapshots (`wetcell report`), +- the larger of the fit residuals' SE and the spread of the fit over time blocks; n_eff: the time blocks".into(),
            se_from_residuals: false,
            shared_variance: None,
        }
    }

    /// The band cohesion with one mu for every run: c* = tau_avg - mu* P_avg
    /// over each run's band nodes, mu* the mean of the steady runs' mu.
    /// `shared` = ((P_avg SE(mu*))^2, its dof).
    pub fn cohesion_common_mu(mu: f64, shared: (f64, f64)) -> Self {
        Self {
            symbol: "c*".into(),
            unit: "Pa".into(),
            coefficients: ["c0".into(), "a".into(), "a_prime".into()],
            slope_unit: "Pa/m".into(),
            estimator: format!("c* = c + (mu - mu*) P_avg = tau_avg - mu* P_avg over the run's band nodes (the run's own line through its band's mean point, shifted to the common mu* = {mu:.4}); equal weights, the SEs from the residuals about the line (ordinary least squares)"),
            se_from_residuals: true,
            shared_variance: Some(shared),
        }
    }
}

/// One steady value (torque or cohesion, [`Quantity`]) of one campaign at
/// one volume.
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
    /// The packing: the key of the pre-shear its runs start from (branches
    /// of one pre-shear share it; two campaigns of one store too). Empty:
    /// the replica's own.
    #[serde(default)]
    pub packing: String,
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Its mean over the steady window ([`Quantity::unit`]).
    #[serde(alias = "torque_nm")]
    pub value: f64,
    /// Its standard error.
    #[serde(alias = "se_nm")]
    pub se: f64,
    /// Effective number of independent samples.
    pub n_eff: f64,
    /// Start and end of the steady window, s.
    pub window_s: [f64; 2],
    /// Whether the plateau rule calls it steady.
    pub steady: bool,
    /// Core seconds the runs took (CPU s of their threads where measured,
    /// else wall s of one thread each).
    pub core_s: f64,
}

impl Sample {
    /// The packing it belongs to: [`Sample::packing`], or the replica's
    /// name where that is empty.
    pub fn packing_key(&self) -> &str {
        if self.packing.is_empty() {
            &self.replica
        } else {
            &self.packing
        }
    }
}

/// The packings of `samples`, in order of first appearance.
fn packing_names(samples: &[&Sample]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for s in samples {
        if !names.iter().any(|n| n == s.packing_key()) {
            names.push(s.packing_key().to_string());
        }
    }
    names
}

/// Welch-Satterthwaite degrees of freedom of a sum of variance parts
/// `(v_i, nu_i)`: `(sum v_i)^2 / sum v_i^2 / nu_i` (Satterthwaite 1946);
/// infinite when every part is zero.
fn satterthwaite(parts: &[(f64, f64)]) -> f64 {
    let num = parts.iter().map(|p| p.0).sum::<f64>().powi(2);
    let den: f64 = parts.iter().map(|(v, n)| v * v / n).sum();
    if den > 0.0 {
        num / den
    } else {
        f64::INFINITY
    }
}

/// The samples of one volume pooled.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Pooled {
    /// Volume, nl.
    pub volume_nl: f64,
    /// Inverse-variance weighted mean torque, N m.
    pub value: f64,
    /// Its SE, N m.
    pub se: f64,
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
    /// For a random-effects slope: the packings it takes to decide if the
    /// estimate stays ([`RandomEffects::packings_to_decide`]); then
    /// `decide_core_h` is the new packings' cost at the mean core hours
    /// of a packing here.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub packings_to_decide: Option<usize>,
}

/// The pooled campaigns.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Pool {
    /// What is pooled.
    pub quantity: Quantity,
    /// Every sample.
    pub samples: Vec<Sample>,
    /// Per volume.
    pub pooled: Vec<Pooled>,
    /// T against V_b^(1/3) over every steady sample, one intercept for all
    /// (a cross-check: the verdicts come from `packings`).
    pub fit: fit::LineFit,
    /// One intercept per packing and one slope: T0's model (its slope a
    /// cross-check of `slope`).
    pub packings: PackingFit,
    /// Each packing's paired differences (wet branch minus dry continuation
    /// over the same times), where it has them.
    #[serde(default)]
    pub paired: Vec<super::paired::PairedSlope>,
    /// b per packing and combined: the verdicts' b.
    pub slope: Slopes,
    /// How the degrees of freedom were taken.
    pub dof_rule: String,
    /// T0, b, b'.
    pub coefficients: Vec<Coefficient>,
    /// Where the verdicts' b is the packings' random-effects mean
    /// (`coefficients[1]`, two packings or more): their inverse-variance
    /// mean with its Birge-scaled SE ([`Slopes`]) compared with the paper
    /// too, as a cross-check of how much the verdict depends on the
    /// packings' weights (the verdicts' b until session 21).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slope_inverse_variance: Option<Coefficient>,
    /// Core hours of the steady samples.
    pub core_h: f64,
    /// Core hours for the inverse-variance slope to +-10 % (90 % interval)
    /// of the paper's, with more of the same runs.
    pub slope_to_10_percent_core_h: f64,
    /// The same for the random-effects slope in packings: (packings in
    /// all, core hours of the new ones at the mean of a packing here);
    /// the verdicts' b's where it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slope_random_effects_to_10_percent: Option<(usize, f64)>,
    /// The packings' paired slopes regressed on properties of each packing
    /// (`covariates`), one at a time: whether any explains their spread.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub moderators: Vec<super::moderators::Moderator>,
    /// Why packings or covariates were left out of `moderators`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub moderators_left_out: Vec<String>,
    /// For the verdicts' random-effects slope: the chance of each verdict
    /// with 5, 10, 20, 50, 100 and 200 more packings.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub slope_decision_chances: Vec<DecisionChance>,
    /// T0, b and b' against the paper's values taken as one packing's
    /// ([`super::one_packing`]); none for equal-weight pools or fewer than
    /// three packings.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub one_packing: Vec<super::one_packing::OnePacking>,
    /// (1 + theta/2), S_c / V_b^(1/3).
    pub rupture_factor: f64,
}

/// One packing's intercept in [`PackingFit`].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Intercept {
    /// The packing (a pre-shear key, or the replica's name).
    pub packing: String,
    /// The replicas (campaigns) whose samples it has.
    pub replicas: Vec<String>,
    /// Its steady samples.
    pub samples: usize,
    /// Its volumes, nl.
    pub volumes_nl: Vec<f64>,
    /// T0_i = mean T - b mean x (weighted by 1/SE^2), N m.
    pub intercept: f64,
    /// Its SE (within: its samples' and the slope's), N m.
    pub se: f64,
}

/// T = T0_i + b V_b^(1/3): one intercept per packing, one slope.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PackingFit {
    /// Samples.
    pub n: usize,
    /// The packings' intercepts.
    pub intercepts: Vec<Intercept>,
    /// Packings with two or more volumes (the ones that inform b).
    pub informing_b: usize,
    /// The slope (b, N; a, Pa/m).
    pub slope: f64,
    /// Its SE (scaled when `scaled`).
    pub se_slope: f64,
    /// Its degrees of freedom.
    pub dof_slope: f64,
    /// Residual degrees of freedom, n - k - 1.
    pub dof: usize,
    /// chi^2 of the within residuals over `dof` (NaN when dof = 0).
    pub chi2_per_dof: f64,
    /// Whether the SEs were scaled by sqrt(chi2_per_dof).
    pub scaled: bool,
    /// Spread of the packings' intercepts beyond their errors (the
    /// DerSimonian-Laird tau), N m; 0 with one packing.
    pub tau: f64,
    /// Cochran's Q of the intercepts (k - 1 degrees of freedom).
    pub q: f64,
    /// T0: the packings' random-effects mean, N m.
    pub intercept: f64,
    /// Its SE (tau^2 included), N m.
    pub se_intercept: f64,
    /// Its degrees of freedom.
    pub dof_intercept: f64,
}

/// Fit [`PackingFit`] to the samples: `(x_j, T_j, SE_j, nu_j, packing)`.
fn packing_fit(
    steady: &[&Sample],
    se_from_residuals: bool,
    shared_variance: Option<(f64, f64)>,
) -> Result<PackingFit, String> {
    let names = packing_names(steady);
    let x: Vec<f64> = steady
        .iter()
        .map(|s| (s.volume_nl * 1e-12).cbrt())
        .collect();
    let w: Vec<f64> = steady.iter().map(|s| s.se.powi(-2)).collect();
    let nu: Vec<f64> = steady.iter().map(|s| (s.n_eff - 1.0).max(1.0)).collect();
    let group: Vec<usize> = steady
        .iter()
        .map(|s| names.iter().position(|n| n == s.packing_key()).unwrap())
        .collect();
    let k = names.len();
    let (mut sw, mut sx, mut sy) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
    for j in 0..steady.len() {
        let g = group[j];
        sw[g] += w[j];
        sx[g] += w[j] * x[j];
        sy[g] += w[j] * steady[j].value;
    }
    let xm: Vec<f64> = (0..k).map(|g| sx[g] / sw[g]).collect();
    let ym: Vec<f64> = (0..k).map(|g| sy[g] / sw[g]).collect();
    let dx: Vec<f64> = (0..steady.len()).map(|j| x[j] - xm[group[j]]).collect();
    let sxx: f64 = (0..steady.len()).map(|j| w[j] * dx[j] * dx[j]).sum();
    if sxx <= 0.0 {
        return Err(format!(
            "{} packing(s), none with steady samples at two volumes: the slope needs a dry and a wet run of one packing",
            k
        ));
    }
    let b = (0..steady.len())
        .map(|j| w[j] * dx[j] * (steady[j].value - ym[group[j]]))
        .sum::<f64>()
        / sxx;
    let chi2: f64 = (0..steady.len())
        .map(|j| w[j] * (steady[j].value - ym[group[j]] - b * dx[j]).powi(2))
        .sum();
    let dof = steady.len().saturating_sub(k + 1);
    let chi2_per_dof = if dof > 0 { chi2 / dof as f64 } else { f64::NAN };
    let scaled = dof > 0 && (chi2_per_dof > 1.0 || se_from_residuals);
    let s2 = if scaled { chi2_per_dof } else { 1.0 };
    let var_b = s2 / sxx;
    // Satterthwaite over sums c_j T_j with the samples' own dof; where the
    // SEs were scaled, the within part is one variance estimate (the
    // residuals') with n - k - 1 dof.
    let within_dof = |c: &[f64]| -> Vec<(f64, f64)> {
        let v = (0..steady.len()).map(|j| ((c[j] * steady[j].se).powi(2) * s2, nu[j]));
        if scaled {
            vec![(v.map(|p| p.0).sum(), dof as f64)]
        } else {
            v.collect()
        }
    };
    let c_b: Vec<f64> = (0..steady.len()).map(|j| w[j] * dx[j] / sxx).collect();
    let dof_b = satterthwaite(&within_dof(&c_b));
    // The intercepts and their variances (cov(mean T_i, b) = 0: the
    // weighted deviations of a packing sum to zero).
    let t0i: Vec<f64> = (0..k).map(|g| ym[g] - b * xm[g]).collect();
    let vi: Vec<f64> = (0..k).map(|g| s2 / sw[g] + xm[g] * xm[g] * var_b).collect();
    // DerSimonian-Laird: Cochran's Q of the intercepts and their spread
    // tau^2 ([`random_effects`]); none with one packing.
    let (cochran, tau2) =
        random_effects(&(0..k).map(|g| (t0i[g], vi[g].sqrt())).collect::<Vec<_>>())
            .map_or((0.0, 0.0), |r| (r.q, r.tau * r.tau));
    let u: Vec<f64> = vi.iter().map(|v| (v + tau2).recip()).collect();
    let su: f64 = u.iter().sum();
    let un: Vec<f64> = u.iter().map(|u| u / su).collect();
    let t0 = (0..k).map(|g| un[g] * t0i[g]).sum::<f64>();
    // T0 = sum_i u_i mean T_i - b X, X = sum_i u_i mean x_i: coefficients
    // c_j = u_g w_j / W_g - X c_b,j on the samples, plus tau^2 sum u_i^2.
    let xx: f64 = (0..k).map(|g| un[g] * xm[g]).sum();
    let c_t0: Vec<f64> = (0..steady.len())
        .map(|j| un[group[j]] * w[j] / sw[group[j]] - xx * c_b[j])
        .collect();
    let mut parts = within_dof(&c_t0);
    let between = tau2 * un.iter().map(|u| u * u).sum::<f64>();
    if between > 0.0 {
        parts.push((between, (k - 1) as f64));
    }
    if let Some(v) = shared_variance.filter(|v| v.0 > 0.0) {
        parts.push(v);
    }
    let var_t0: f64 = parts.iter().map(|p| p.0).sum();
    let intercepts = (0..k)
        .map(|g| {
            let at: Vec<&&Sample> = (0..steady.len())
                .filter(|&j| group[j] == g)
                .map(|j| &steady[j])
                .collect();
            let mut replicas: Vec<String> = at.iter().map(|s| s.replica.clone()).collect();
            replicas.dedup();
            let mut volumes_nl: Vec<f64> = at.iter().map(|s| s.volume_nl).collect();
            volumes_nl.sort_by(f64::total_cmp);
            volumes_nl.dedup();
            Intercept {
                packing: names[g].clone(),
                replicas,
                samples: at.len(),
                volumes_nl,
                intercept: t0i[g],
                se: vi[g].sqrt(),
            }
        })
        .collect::<Vec<_>>();
    Ok(PackingFit {
        n: steady.len(),
        informing_b: intercepts.iter().filter(|i| i.volumes_nl.len() > 1).count(),
        intercepts,
        slope: b,
        se_slope: var_b.sqrt(),
        dof_slope: dof_b,
        dof,
        chi2_per_dof,
        scaled,
        tau: tau2.sqrt(),
        q: cochran,
        intercept: t0,
        se_intercept: var_t0.sqrt(),
        dof_intercept: satterthwaite(&parts),
    })
}

/// One packing's slope in [`Slopes`].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PackingSlope {
    /// The packing.
    pub packing: String,
    /// Its replicas.
    pub replicas: Vec<String>,
    /// `paired` (its wet branches against its dry continuation over the
    /// same times, [`super::paired`]) or `unpaired` (its own dry and wet
    /// means, each over its own window).
    pub method: String,
    /// Its slope (b, N; a, Pa/m).
    pub slope: f64,
    /// Its SE.
    pub se: f64,
    /// Its degrees of freedom.
    pub dof: f64,
}

/// b from the packings' own slopes, combined by inverse-variance weights
/// (the packings are independent), the SE scaled by the Birge ratio of
/// their spread where it exceeds 1 (k - 1 dof), else Welch-Satterthwaite
/// over the packings' dof.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Slopes {
    /// Per packing with two volumes.
    pub packings: Vec<PackingSlope>,
    /// The combined slope.
    pub slope: f64,
    /// Its SE.
    pub se: f64,
    /// Its degrees of freedom.
    pub dof: f64,
    /// chi^2 / (k - 1) of the packings' slopes about it (NaN for one).
    pub chi2_per_dof: f64,
    /// Whether the SE was scaled.
    pub scaled: bool,
    /// The packings' random-effects mean, with two or more packings: the
    /// verdicts' sensitivity to how the packings are weighted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random: Option<RandomEffects>,
}

/// The packings' slopes: the paired one where a packing has it, else its
/// unpaired within slope; combined.
fn slopes(steady: &[&Sample], paired: &[super::paired::PairedSlope]) -> Result<Slopes, String> {
    let mut names = packing_names(steady);
    for p in paired {
        if !names.contains(&p.packing) {
            names.push(p.packing.clone());
        }
    }
    let mut out = Vec::new();
    for name in &names {
        let at: Vec<&Sample> = steady
            .iter()
            .copied()
            .filter(|s| s.packing_key() == name)
            .collect();
        let mut replicas: Vec<String> = at.iter().map(|s| s.replica.clone()).collect();
        replicas.dedup();
        let (method, b, se, dof) = match paired.iter().find(|p| p.packing == *name) {
            Some(p) => {
                if replicas.is_empty() {
                    replicas.push(p.replica.clone());
                }
                ("paired", p.slope, p.se_slope, p.dof)
            }
            // The packing's own line: the within fit of one packing.
            None => match packing_fit(&at, false, None) {
                Ok(f) => ("unpaired", f.slope, f.se_slope, f.dof_slope),
                Err(_) => continue,
            },
        };
        out.push(PackingSlope {
            packing: name.clone(),
            replicas,
            method: method.into(),
            slope: b,
            se,
            dof,
        });
    }
    if out.is_empty() {
        return Err(
            "no packing has steady samples at two volumes or paired differences: the slope needs a dry and a wet run of one packing".into(),
        );
    }
    let w: Vec<f64> = out.iter().map(|p| p.se.powi(-2)).collect();
    let sw: f64 = w.iter().sum();
    let b = out.iter().zip(&w).map(|(p, w)| w * p.slope).sum::<f64>() / sw;
    let k = out.len();
    let chi2: f64 = out
        .iter()
        .zip(&w)
        .map(|(p, w)| w * (p.slope - b).powi(2))
        .sum();
    let chi2_per_dof = if k > 1 {
        chi2 / (k - 1) as f64
    } else {
        f64::NAN
    };
    let scaled = k > 1 && chi2_per_dof > 1.0;
    let se = (sw.recip() * if scaled { chi2_per_dof } else { 1.0 }).sqrt();
    let dof = if scaled {
        (k - 1) as f64
    } else {
        // v_g = (w_g / sum w)^2 se_g^2 = w_g / (sum w)^2.
        let parts: Vec<(f64, f64)> = w
            .iter()
            .zip(&out)
            .map(|(w, p)| (w / (sw * sw), p.dof))
            .collect();
        satterthwaite(&parts)
    };
    let random = random_effects(&out.iter().map(|p| (p.slope, p.se)).collect::<Vec<_>>());
    Ok(Slopes {
        packings: out,
        slope: b,
        se,
        dof,
        chi2_per_dof,
        scaled,
        random,
    })
}

/// The packings' paired slopes against properties of each packing: the
/// dry value over its pair window, that window's start and length (of the
/// packing's largest volume, which weighs most on its slope) and its
/// intercept T0_i ([`PackingFit`]), each by
/// [`super::moderators::regress`]; with what was left out and why.
/// Unpaired packings are left out: their dry and wet means come from
/// windows of their own, which have no one start or length.
fn covariates(
    quantity: &Quantity,
    pf: &PackingFit,
    sl: &Slopes,
    paired: &[super::paired::PairedSlope],
) -> (Vec<super::moderators::Moderator>, Vec<String>) {
    let mut left_out = Vec::new();
    let mut y = Vec::new();
    let mut names = Vec::new();
    let mut x: [Vec<f64>; 4] = Default::default();
    for ps in &sl.packings {
        let largest = paired
            .iter()
            .find(|p| p.packing == ps.packing && ps.method == "paired")
            .and_then(|p| {
                p.diffs
                    .iter()
                    .max_by(|a, b| a.volume_nl.total_cmp(&b.volume_nl))
            });
        let intercept = pf.intercepts.iter().find(|i| i.packing == ps.packing);
        match (largest, intercept) {
            (Some(d), Some(i)) => {
                names.push(ps.packing.clone());
                y.push((ps.slope, ps.se));
                x[0].push(d.dry);
                x[1].push(d.window_s[0]);
                x[2].push(d.window_s[1] - d.window_s[0]);
                x[3].push(i.intercept);
            }
            _ => left_out.push(format!(
                "packing {} ({}): {}",
                ps.packing,
                ps.replicas.join(", "),
                if ps.method == "paired" {
                    "no paired differences listed"
                } else {
                    "an unpaired slope (its dry and wet means over windows of their own)"
                }
            )),
        }
    }
    let (sym, u, t0) = (&quantity.symbol, &quantity.unit, &quantity.coefficients[0]);
    let words = [
        ("dry", format!("dry {sym} over the pair window"), u.as_str()),
        ("start", "start of the pair window".to_string(), "s"),
        ("length", "length of the pair window".to_string(), "s"),
        (
            "intercept",
            format!("{t0}_i, the packing's intercept"),
            u.as_str(),
        ),
    ];
    let mut out = Vec::new();
    if y.len() < 3 {
        if sl.packings.len() > 1 {
            left_out.push(format!(
                "the meta-regression: {} packing(s) with paired differences, it needs 3",
                y.len()
            ));
        }
        return (out, left_out);
    }
    for ((key, name, unit), x) in words.iter().zip(&x) {
        let cov = super::moderators::Covariate { key, name, unit };
        match super::moderators::regress(cov, &names, &y, x) {
            Ok(m) => out.push(m),
            Err(e) => left_out.push(e),
        }
    }
    (out, left_out)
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
    quantity: &Quantity,
    samples: &[Sample],
    paired: &[super::paired::PairedSlope],
    targets: [Target; 3],
    rupture_factor: f64,
) -> Result<Pool, String> {
    let [t0, b, b_prime] = targets;
    let [n0, n1, n2] = quantity.coefficients.clone();
    let (u, su) = (quantity.unit.as_str(), quantity.slope_unit.as_str());
    let steady: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.steady && s.se > 0.0 && s.value.is_finite())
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
            let w: f64 = at.iter().map(|s| s.se.powi(-2)).sum();
            Pooled {
                volume_nl: v,
                value: at.iter().map(|s| s.value * s.se.powi(-2)).sum::<f64>() / w,
                se: w.sqrt().recip(),
                samples: at.len(),
                window_s: at.iter().map(|s| s.window_s[1] - s.window_s[0]).sum(),
            }
        })
        .collect();
    let x: Vec<f64> = steady
        .iter()
        .map(|s| (s.volume_nl * 1e-12).cbrt())
        .collect();
    let y: Vec<f64> = steady.iter().map(|s| s.value).collect();
    let sig: Vec<f64> = steady.iter().map(|s| s.se).collect();
    let f = fit::wls_line(&x, &y, &sig, SeScaling::Auto)?;
    let pf = packing_fit(
        &steady,
        quantity.se_from_residuals,
        quantity.shared_variance,
    )?;
    if quantity.se_from_residuals && pf.dof == 0 {
        return Err(format!(
            "{} samples of {} packing(s): no residual degree of freedom for the SEs",
            pf.n,
            pf.intercepts.len()
        ));
    }
    // Without SEs of their own the packings' slopes have none either: the
    // slope is the within fit's.
    let sl = if quantity.se_from_residuals {
        Slopes {
            packings: Vec::new(),
            slope: pf.slope,
            se: pf.se_slope,
            dof: pf.dof as f64,
            chi2_per_dof: pf.chi2_per_dof,
            scaled: true,
            random: None,
        }
    } else {
        slopes(&steady, paired)?
    };
    let dof_rule = if quantity.se_from_residuals {
        format!(
            "{n1} and {n0}: ordinary least squares with one intercept per packing, the SEs from the residuals (s = {:.4} {u}) on n - k - 1 = {} dof{}",
            pf.chi2_per_dof.sqrt(),
            pf.dof,
            match quantity.shared_variance {
                Some((v, d)) => format!(
                    "; {n0} also carries the shared {:.4} {u} of the common mu's error on {d} dof",
                    v.sqrt()
                ),
                None => String::new(),
            }
        )
    } else {
        format!(
        "{n1}: {} packing slope(s) ({} paired), {}; {n0} (intercepts with the within slope: {}) {}",
        sl.packings.len(),
        sl.packings.iter().filter(|p| p.method == "paired").count(),
        if sl.scaled {
            format!(
                "their spread scaled the SE by sqrt(chi^2/dof) = {:.3} on k - 1 = {} dof",
                sl.chi2_per_dof.sqrt(),
                sl.packings.len() - 1
            )
        } else {
            "Welch-Satterthwaite over the packings' dof".to_string()
        },
        if pf.scaled {
            format!(
                "n - k - 1 = {}, the SEs scaled by the Birge ratio of the within residuals sqrt(chi^2/dof) = {:.3}",
                pf.dof,
                pf.chi2_per_dof.sqrt()
            )
        } else {
            format!(
                "the samples' own SEs, within chi^2/dof = {:.3}",
                pf.chi2_per_dof
            )
        },
        if pf.tau > 0.0 {
            format!(
                "with the spread between packings (tau = {:.5} {u}, Q = {:.2} on {} dof) counted on k - 1 = {}",
                pf.tau,
                pf.q,
                pf.intercepts.len() - 1,
                pf.intercepts.len() - 1
            )
        } else {
            format!(
                "with no spread between packings beyond their errors (tau = 0, Q = {:.2} over {} packing(s))",
                pf.q,
                pf.intercepts.len()
            )
        }
    )
    };
    let core_s: f64 = steady.iter().map(|s| s.core_s).sum();
    let core_h = core_s / 3600.0;
    // The core hours of a packing that informs the slope, on average.
    let per_packing_h = steady
        .iter()
        .filter(|s| sl.packings.iter().any(|p| p.packing == s.packing_key()))
        .map(|s| s.core_s)
        .sum::<f64>()
        / 3600.0
        / sl.packings.len().max(1) as f64;
    let k = sl.packings.len();
    let row = |name: &str, unit: &str, est: f64, se: f64, dof: f64, target: Target| {
        let c = verdict::compare_to_published(est, se, dof, target.value, target.margin)?;
        Ok::<_, String>(Coefficient {
            name: name.to_string(),
            unit: unit.to_string(),
            estimate: est,
            se,
            dof,
            decide_core_h: c.grow_factor.map(|g| g * core_h),
            comparison: c,
            packings_to_decide: None,
        })
    };
    // A random-effects row: its cost to decide in new packings.
    let re_row = |name: &str, r: &RandomEffects, target: Target| {
        let mut c = row(name, su, r.slope, r.se, r.dof, target)?;
        let more = c
            .comparison
            .grow_factor
            .and_then(|_| r.packings_to_decide(target))
            .map(|n| n.max(k + 1));
        c.decide_core_h = more.map(|n| (n - k) as f64 * per_packing_h);
        c.packings_to_decide = more;
        Ok::<_, String>(c)
    };
    let mut coefficients = vec![row(
        &n0,
        u,
        pf.intercept,
        pf.se_intercept,
        pf.dof_intercept,
        t0,
    )?];
    let slope_inverse_variance = match &sl.random {
        // The verdicts' b is the random-effects mean (module doc).
        Some(r) => {
            coefficients.push(re_row(&n1, r, b)?);
            coefficients.push(re_row(&n2, &r.scaled(1.0 / rupture_factor), b_prime)?);
            Some(row(
                &format!("{n1}, inverse variance"),
                su,
                sl.slope,
                sl.se,
                sl.dof,
                b,
            )?)
        }
        None => {
            coefficients.push(row(&n1, su, sl.slope, sl.se, sl.dof, b)?);
            coefficients.push(row(
                &n2,
                su,
                sl.slope / rupture_factor,
                sl.se / rupture_factor,
                sl.dof,
                b_prime,
            )?);
            None
        }
    };
    let hb = slope_inverse_variance
        .as_ref()
        .unwrap_or(&coefficients[1])
        .comparison
        .half_width;
    let slope_random_effects_to_10_percent = sl.random.as_ref().and_then(|r| {
        r.packings_to_10_percent(b)
            .map(|n| (n, n.saturating_sub(k) as f64 * per_packing_h))
    });
    let (moderators, moderators_left_out) = covariates(quantity, &pf, &sl, paired);
    let slope_decision_chances = sl
        .random
        .as_ref()
        .map(|r| {
            [5, 10, 20, 50, 100, 200]
                .iter()
                .filter_map(|more| {
                    r.decision_chance(b, k + more).map(|c| DecisionChance {
                        core_h: *more as f64 * per_packing_h,
                        ..c
                    })
                })
                .collect()
        })
        .unwrap_or_default();
    // The paper's numbers as one packing's: the intercepts' spread for T0,
    // the slopes' for b and b'.
    let mut one_packing = Vec::new();
    if !quantity.se_from_residuals {
        use super::one_packing::one_packing as one;
        let ints: Vec<(f64, f64)> = pf.intercepts.iter().map(|i| (i.intercept, i.se)).collect();
        one_packing.extend(one(
            &n0,
            u,
            &ints,
            (pf.intercept, pf.se_intercept, pf.tau),
            t0,
        )?);
        if let Some(r) = &sl.random {
            let f = 1.0 / rupture_factor;
            let est = |f: f64| -> Vec<(f64, f64)> {
                sl.packings
                    .iter()
                    .map(|p| (p.slope * f, p.se * f))
                    .collect()
            };
            for (name, scale, target) in [(&n1, 1.0, b), (&n2, f, b_prime)] {
                let rs = r.scaled(scale);
                one_packing.extend(one(
                    name,
                    su,
                    &est(scale),
                    (rs.slope, rs.se, rs.tau),
                    target,
                )?);
            }
        }
    }
    Ok(Pool {
        one_packing,
        slope_decision_chances,
        moderators,
        moderators_left_out,
        slope_inverse_variance,
        quantity: quantity.clone(),
        samples: samples.to_vec(),
        pooled,
        fit: f,
        packings: pf,
        paired: paired.to_vec(),
        slope: sl,
        dof_rule,
        coefficients,
        core_h,
        slope_to_10_percent_core_h: (hb / 0.10).powi(2) * core_h,
        slope_random_effects_to_10_percent,
        rupture_factor,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(v: f64, t: f64, se: f64, n_eff: f64) -> Sample {
        Sample {
            replica: "r".into(),
            runs: "branch".into(),
            keys: Vec::new(),
            packing: String::new(),
            volume_nl: v,
            value: t,
            se,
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
        let p = pool(
            &Quantity::torque(),
            &s,
            &[],
            [target(0.12), target(30.0), target(30.0 / 1.2)],
            1.2,
        )
        .unwrap();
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
        let p = pool(
            &Quantity::torque(),
            &s,
            &[],
            [target(1.0), target(1.0), target(1.0)],
            1.2,
        )
        .unwrap();
        // (1 x 1 + 4 x 1/4) / (1 + 1/4) = 1.6; SE = (1.25)^-1/2.
        assert!((p.pooled[0].value - 1.6).abs() < 1e-12);
        assert!((p.pooled[0].se - 1.25f64.powf(-0.5)).abs() < 1e-12);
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
        let p = pool(
            &Quantity::torque(),
            &s,
            &[],
            [target(0.12), target(33.0), target(28.0)],
            1.17453,
        )
        .unwrap();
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
    fn each_packing_gets_its_own_intercept_and_only_packings_with_two_volumes_give_b() {
        // Packing A: T = 0.12 + 30 x at 0 and 200 nl; packing B dry only at
        // 0.14 N m (its own T0). SEs 1e-5 N m. The slope is A's alone: 30 N
        // (relative 1e-9); one intercept for all would pull it to about
        // (0.12 + 30 x2 - 0.13) / x2 = 30 - 0.01/x2 = 12.9 N. The intercepts
        // 0.12 and 0.14 differ by 2000 SEs: tau^2 = (Q - 1) / (sum q -
        // sum q^2 / sum q) with nearly equal q gives tau = 0.01/sqrt(2) x 2
        // = 0.01414 N m (relative 1e-3), T0 their mean 0.13 (1e-3), its
        // dof k - 1 = 1 (the between part dominates).
        let x2 = (200e-12f64).cbrt();
        let mut s = vec![
            sample(0.0, 0.12, 1e-5, 51.0),
            sample(200.0, 0.12 + 30.0 * x2, 1e-5, 51.0),
            sample(0.0, 0.14, 1e-5, 51.0),
        ];
        s[0].packing = "A".into();
        s[1].packing = "A".into();
        s[2].packing = "B".into();
        let p = pool(
            &Quantity::torque(),
            &s,
            &[],
            [target(0.13), target(30.0), target(25.0)],
            1.2,
        )
        .unwrap();
        let pf = &p.packings;
        assert_eq!((pf.intercepts.len(), pf.informing_b), (2, 1));
        assert!((pf.slope - 30.0).abs() < 1e-9 * 30.0, "{}", pf.slope);
        assert!((p.fit.b - 30.0).abs() > 10.0, "common line {}", p.fit.b);
        assert!(
            (pf.tau - 0.02 / 2f64.sqrt()).abs() < 1e-3 * 0.01414,
            "{}",
            pf.tau
        );
        assert!(
            (pf.intercept - 0.13).abs() < 1e-3 * 0.13,
            "{}",
            pf.intercept
        );
        assert!(
            (pf.dof_intercept - 1.0).abs() < 1e-3,
            "{}",
            pf.dof_intercept
        );
        assert_eq!(p.coefficients[1].estimate, p.slope.slope);
        assert!((p.slope.slope - pf.slope).abs() < 1e-9 * 30.0);
        assert_eq!(p.slope.packings[0].method, "unpaired");
        // Without a packing with two volumes there is no b.
        let dry_and_wet_apart = vec![s[0].clone(), s[2].clone(), {
            let mut w = s[1].clone();
            w.packing = "C".into();
            w
        }];
        let e = pool(
            &Quantity::torque(),
            &dry_and_wet_apart,
            &[],
            [target(0.13), target(30.0), target(25.0)],
            1.2,
        )
        .unwrap_err();
        assert!(e.contains("none with steady samples at two volumes"), "{e}");
    }

    #[test]
    fn a_packings_paired_slope_replaces_its_unpaired_one_and_packings_combine_by_inverse_variance()
    {
        // Packing A: dry 0.12 and 200 nl on T = 0.12 + 30 x (unpaired: 30 N)
        // with a paired slope 25 +- 1 N (20 dof): A's slope is the paired
        // one. Packing B: 0 and 200 nl on 0.13 + 35 x, SEs 1e-3 N m, so its
        // unpaired slope is 35 N with SE sqrt(2) 1e-3 / x2 = 2.42 N. The
        // combined b = (25/1 + 35/2.42^2) / (1 + 1/2.42^2) = 26.46 N; the
        // two slopes differ by 3.8 SE, so chi^2/dof > 1 scales the SE.
        let x2 = (200e-12f64).cbrt();
        let mut s = vec![
            sample(0.0, 0.12, 1e-3, 51.0),
            sample(200.0, 0.12 + 30.0 * x2, 1e-3, 51.0),
            sample(0.0, 0.13, 1e-3, 51.0),
            sample(200.0, 0.13 + 35.0 * x2, 1e-3, 51.0),
        ];
        for (k, p) in ["A", "A", "B", "B"].iter().enumerate() {
            s[k].packing = p.to_string();
        }
        let paired = paired_slope("r", "A", vec![], 25.0, 1.0, 20.0);
        let p = pool(
            &Quantity::torque(),
            &s,
            &[paired],
            [target(0.125), target(30.0), target(25.0)],
            1.2,
        )
        .unwrap();
        // Too few paired packings for the meta-regression: said, not fitted.
        assert!(p.moderators.is_empty());
        assert!(pool_markdown_has(
            &p,
            "No meta-regression of the packings' b: "
        ));
        assert!(
            p.moderators_left_out
                .iter()
                .any(|l| l.contains("0 packing(s) with paired differences, it needs 3")),
            "{:?}",
            p.moderators_left_out
        );
        let sl = &p.slope;
        assert_eq!(sl.packings.len(), 2);
        assert_eq!(
            (sl.packings[0].method.as_str(), sl.packings[0].slope),
            ("paired", 25.0)
        );
        assert_eq!(sl.packings[1].method, "unpaired");
        let se_b = 2f64.sqrt() * 1e-3 / x2;
        assert!((sl.packings[1].slope - 35.0).abs() < 1e-9 * 35.0);
        assert!((sl.packings[1].se - se_b).abs() < 1e-9 * se_b);
        let wb = se_b.powi(-2);
        let want = (25.0 + 35.0 * wb) / (1.0 + wb);
        assert!(
            (sl.slope - want).abs() < 1e-9 * want,
            "{} against {want}",
            sl.slope
        );
        let chi2 = (25.0 - want).powi(2) + wb * (35.0 - want).powi(2);
        assert!(sl.scaled && (sl.chi2_per_dof - chi2).abs() < 1e-9 * chi2);
        assert!((sl.se - (chi2 / (1.0 + wb)).sqrt()).abs() < 1e-9);
        assert_eq!(sl.dof, 1.0);
        // The verdicts' b: the same two slopes, weighted by 1/(SE^2 +
        // tau^2), compared with the paper's b on k - 1 = 1 dof; b' the
        // same over 1 + theta/2; the inverse-variance mean beside them.
        let re = random_effects(&[(25.0, 1.0), (35.0, se_b)]).unwrap();
        let (b, bp) = (&p.coefficients[1], &p.coefficients[2]);
        assert_eq!((b.name.as_str(), b.dof), ("b", 1.0));
        assert!((b.estimate - re.slope).abs() < 1e-9 * re.slope);
        assert!((b.se - re.se).abs() < 1e-9 * re.se);
        assert!((bp.estimate - re.slope / 1.2).abs() < 1e-9 * re.slope);
        assert!((bp.se - re.se / 1.2).abs() < 1e-9 * re.se);
        // The paper's b' here is its b / 1.2: the same ratio.
        assert!((bp.comparison.ratio - b.comparison.ratio).abs() < 1e-12);
        assert!(re.tau > 0.0 && re.slope > want, "{re:?}");
        let iv = p.slope_inverse_variance.as_ref().unwrap();
        assert_eq!(
            (iv.name.as_str(), iv.estimate, iv.se),
            ("b, inverse variance", sl.slope, sl.se)
        );
        assert!(pool_markdown_has(&p, "| b, inverse variance [N] |"));
        assert!(pool_markdown_has(
            &p,
            "| A | r | paired | 25.00 | 1.00 | 20.0 |"
        ));
    }

    /// Five packings whose paired b is 30 N plus 2 N per second of their
    /// pair window, exactly, with SEs of 1 N: the meta-regression on the
    /// window's length gives 2 N per s to round-off with no spread left,
    /// says b rises with it, and the window's start (the same for all but
    /// one packing, uncorrelated with b) finds no trend.
    #[test]
    fn a_packings_b_that_follows_its_window_length_is_found_by_the_moderators() {
        let x2 = (200e-12f64).cbrt();
        let lengths = [3.0, 5.0, 8.0, 12.0, 20.0];
        let starts = [4.0, 4.0, 7.0, 4.0, 4.0];
        let mut s = Vec::new();
        let mut paired = Vec::new();
        for (k, (len, start)) in lengths.iter().zip(&starts).enumerate() {
            let name = format!("P{k}");
            let b = 30.0 + 2.0 * len;
            for (v, t) in [(0.0, 0.12), (200.0, 0.12 + b * x2)] {
                let mut x = sample(v, t, 1e-3, 51.0);
                x.packing = name.clone();
                s.push(x);
            }
            let diff = super::super::paired::PairedDiff {
                key: "w".into(),
                volume_nl: 200.0,
                window_s: [*start, start + len],
                branch_window_s: [*start, start + len],
                n: 100,
                of: 100,
                wet: 0.12 + b * x2,
                dry: 0.12,
                diff: b * x2,
                se: x2,
                n_eff: 50.0,
                correlation: 0.5,
                slope: b,
            };
            let mut q = paired_slope(&format!("seed {k}"), &name, vec![diff], b, 1.0, 49.0);
            q.cov = vec![vec![x2 * x2]];
            paired.push(q);
        }
        let p = pool(
            &Quantity::torque(),
            &s,
            &paired,
            [target(0.125), target(30.0), target(25.0)],
            1.2,
        )
        .unwrap();
        let by = |c: &str| {
            p.moderators
                .iter()
                .find(|m| m.covariate.starts_with(c))
                .unwrap_or_else(|| panic!("no {c} in {:?}", p.moderators))
        };
        let len = by("length");
        assert!((len.slope - 2.0).abs() < 1e-9, "{len:?}");
        assert_eq!(
            (len.tau, len.packings(), len.range()),
            (0.0, 5, (3.0, 20.0))
        );
        assert!(len.p < 1e-3, "{len:?}");
        assert!(by("start").p > 0.1, "{:?}", by("start"));
        // The dry torque is 0.12 N m for all: a covariate that does not vary.
        assert!(
            p.moderators_left_out
                .iter()
                .any(|l| l.starts_with("dry T") && l.contains("the same")),
            "{:?}",
            p.moderators_left_out
        );
        assert!(pool_markdown_has(
            &p,
            "| length of the pair window [s] | 3.000..20.00 | 5 | 2.000 |"
        ));
        assert!(pool_markdown_has(&p, "| b rises with it |"));
        // The chance of a decision with 5 to 200 more packings, in the table.
        let more: Vec<usize> = p
            .slope_decision_chances
            .iter()
            .map(|c| c.packings - 5)
            .collect();
        assert_eq!(more, [5, 10, 20, 50, 100, 200]);
        assert!(pool_markdown_has(
            &p,
            "| packings in all | more | core h of the new ones |"
        ));
        // The paper's values as one packing's: T0 from the intercepts, b
        // and b' from the slopes, b' the same ratio as b.
        let names: Vec<&str> = p.one_packing.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["T0", "b", "b_prime"]);
        let (ob, obp) = (&p.one_packing[1], &p.one_packing[2]);
        assert_eq!(ob.tau, p.slope.random.as_ref().unwrap().tau);
        assert!((ob.comparison.ci90_low - ob.prediction90.0 / 30.0).abs() < 1e-12);
        assert!((ob.comparison.ratio - obp.comparison.ratio).abs() < 1e-12);
        assert!((ob.comparison.ci90_high - obp.comparison.ci90_high).abs() < 1e-9);
        assert!(pool_markdown_has(&p, "### The paper as one packing"));
        // One figure per covariate fitted, with the fitted line in it.
        let figs = crate::report::pool_figures(&p, 0.125, 30.0).unwrap();
        let (_, svg) = figs
            .iter()
            .find(|(name, _)| name == "fig4a_pool_b_vs_length.svg")
            .unwrap_or_else(|| panic!("{:?}", figs.iter().map(|f| &f.0).collect::<Vec<_>>()));
        assert!(svg.contains("meta-regression: 2.000 +- "), "{svg}");
        assert!(!figs.iter().any(|(name, _)| name.ends_with("_vs_dry.svg")));
        let (_, svg) = figs
            .iter()
            .find(|(name, _)| name == "fig4a_pool_b_one_packing.svg")
            .unwrap();
        assert!(svg.contains("one packing of ours, 90 %"), "{svg}");
    }

    /// A packing's paired slope, unscaled, with the given differences.
    fn paired_slope(
        replica: &str,
        packing: &str,
        diffs: Vec<super::super::paired::PairedDiff>,
        slope: f64,
        se: f64,
        dof: f64,
    ) -> super::super::paired::PairedSlope {
        super::super::paired::PairedSlope {
            replica: replica.into(),
            packing: packing.into(),
            diffs,
            cov: vec![],
            shrunk: 0,
            slope,
            se_slope: se,
            dof,
            chi2_per_dof: f64::NAN,
            scaled: false,
            unpaired: vec![],
        }
    }

    fn pool_markdown_has(p: &Pool, row: &str) -> bool {
        let m = markdown(p);
        m.contains(row) || panic!("{row} not in\n{m}")
    }

    #[test]
    fn scaled_errors_take_the_residual_dof_once() {
        // One packing, four volumes off a line: chi^2/dof > 1, so b's SE is
        // scaled and its dof is n - k - 1 = 2 exactly (not a Satterthwaite
        // sum of parts that share that one estimate).
        let x = |v: f64| (v * 1e-12f64).cbrt();
        let s: Vec<Sample> = [(0.0, 0.0), (14.0, 0.01), (75.0, -0.01), (200.0, 0.01)]
            .iter()
            .map(|&(v, e)| sample(v, 0.12 + 30.0 * x(v) + e, 1e-3, 21.0))
            .collect();
        let p = pool(
            &Quantity::torque(),
            &s,
            &[],
            [target(0.12), target(30.0), target(25.0)],
            1.2,
        )
        .unwrap();
        assert!(p.packings.scaled);
        assert_eq!(p.packings.dof, 2);
        assert_eq!(p.coefficients[1].dof, 2.0);
        assert_eq!(p.coefficients[0].dof, 2.0);
    }

    #[test]
    fn unsteady_samples_are_left_out_and_one_volume_is_refused() {
        let mut s = vec![
            sample(0.0, 0.12, 0.004, 21.0),
            sample(200.0, 0.15, 0.004, 21.0),
        ];
        s[1].steady = false;
        let e = pool(
            &Quantity::torque(),
            &s,
            &[],
            [target(0.12), target(33.0), target(28.0)],
            1.17,
        )
        .unwrap_err();
        assert!(e.contains("two volumes"), "{e}");
    }

    #[test]
    fn a_wide_interval_is_inconclusive_with_its_cost_to_decide() {
        let s = vec![
            sample(0.0, 0.12, 0.01, 21.0),
            sample(0.0, 0.12, 0.01, 21.0),
            sample(200.0, 0.14, 0.01, 21.0),
        ];
        let p = pool(
            &Quantity::torque(),
            &s,
            &[],
            [target(0.12), target(33.0), target(28.0)],
            1.17453,
        )
        .unwrap();
        let b = &p.coefficients[1];
        assert_eq!(format!("{:?}", b.comparison.verdict), "Inconclusive");
        // Three samples of one core hour each.
        let g = b.comparison.grow_factor.unwrap();
        assert!((b.decide_core_h.unwrap() - g * 3.0).abs() < 1e-9);
        let hb = b.comparison.half_width;
        assert!((p.slope_to_10_percent_core_h - (hb / 0.1).powi(2) * 3.0).abs() < 1e-9);
    }

    #[test]
    fn common_mu_cohesion_is_ordinary_least_squares_with_the_shared_mu_error_on_c0() {
        // One packing, four volumes, c* = 2 + 1.3e4 x + e with known
        // residuals and no SEs of their own: a and its SE are the textbook
        // OLS slope and s / sqrt(Sxx) (s^2 = RSS / (n - 2)), c0's variance is
        // s^2 (1/n + xbar^2 / Sxx) plus the shared (P_avg SE(mu*))^2 = 4 Pa^2;
        // with no residual dof the pool refuses.
        let vols = [0.0, 14.0, 75.0, 200.0];
        let e = [0.5, -1.0, 0.8, -0.3];
        let x: Vec<f64> = vols.iter().map(|v: &f64| (v * 1e-12).cbrt()).collect();
        let s: Vec<Sample> = vols
            .iter()
            .zip(&x)
            .zip(e)
            .map(|((&v, &x), e)| sample(v, 2.0 + 1.3e4 * x + e, 1.0, 8.0))
            .collect();
        let q = Quantity::cohesion_common_mu(0.124, (4.0, 5.0));
        let p = pool(&q, &s, &[], [target(1.0), target(1.2e4), target(1e4)], 1.2).unwrap();
        let n = x.len() as f64;
        let xm = x.iter().sum::<f64>() / n;
        let ys: Vec<f64> = s.iter().map(|s| s.value).collect();
        let ym = ys.iter().sum::<f64>() / n;
        let sxx: f64 = x.iter().map(|x| (x - xm).powi(2)).sum();
        let b = x
            .iter()
            .zip(&ys)
            .map(|(x, y)| (x - xm) * (y - ym))
            .sum::<f64>()
            / sxx;
        let a = ym - b * xm;
        let rss: f64 = x
            .iter()
            .zip(&ys)
            .map(|(x, y)| (y - a - b * x).powi(2))
            .sum();
        let s2 = rss / (n - 2.0);
        let (c0, sl) = (&p.coefficients[0], &p.coefficients[1]);
        assert!((sl.estimate - b).abs() < 1e-9 * b, "{} {b}", sl.estimate);
        assert!((sl.se - (s2 / sxx).sqrt()).abs() < 1e-9 * sl.se);
        assert!((c0.estimate - a).abs() < 1e-9 * a.abs());
        let want = (s2 * (1.0 / n + xm * xm / sxx) + 4.0).sqrt();
        assert!((c0.se - want).abs() < 1e-9 * want, "{} {want}", c0.se);
        assert!(
            markdown(&p).contains("| - |"),
            "samples print no SE of their own"
        );
        // Three samples of two packings: n - k - 1 = 0.
        let mut two = s[..3].to_vec();
        two[2].packing = "B".into();
        let e = pool(
            &q,
            &two,
            &[],
            [target(1.0), target(1.2e4), target(1e4)],
            1.2,
        );
        let e = e.unwrap_err();
        assert!(e.contains("no residual degree of freedom"), "{e}");
    }
}
