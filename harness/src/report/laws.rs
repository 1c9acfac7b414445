//! The paper's laws (eqs. 6, 7, 9, 10 and 12) fitted to the runs of each
//! code, case and law set, and the verdicts: code against code, and each
//! coefficient against the paper.

use super::run::{mu_over_runs, BandResult, RunResult};
use crate::analysis::{fit, verdict};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A fitted straight line with its 90 % confidence intervals.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Line {
    /// Intercept.
    pub intercept: f64,
    /// Its standard error.
    pub se_intercept: f64,
    /// Slope.
    pub slope: f64,
    /// Its standard error.
    pub se_slope: f64,
    /// 90 % CI of the intercept.
    pub ci90_intercept: [f64; 2],
    /// 90 % CI of the slope.
    pub ci90_slope: [f64; 2],
    /// chi^2 per degree of freedom.
    pub chi2_per_dof: f64,
    /// Degrees of freedom.
    pub dof: usize,
}

impl Line {
    fn of(f: &fit::LineFit) -> Line {
        Line {
            intercept: f.a,
            se_intercept: f.se_a,
            slope: f.b,
            se_slope: f.se_b,
            ci90_intercept: f.ci90_a,
            ci90_slope: f.ci90_b,
            chi2_per_dof: f.chi2_per_dof,
            dof: f.dof,
        }
    }
}

/// The paper's laws fitted to the runs of one code, case and law set.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LawFit {
    /// Code.
    pub code: String,
    /// Laws.
    pub laws: String,
    /// Case.
    pub case: String,
    /// Volumes, nl.
    pub volumes_nl: Vec<f64>,
    /// c = c0 + a V_b^(1/3) (eq. 6), Pa and Pa/m.
    pub c_vs_vb: Option<Line>,
    /// c = c0 + a' S_c (eq. 7).
    pub c_vs_sc: Option<Line>,
    /// T = T0 + b V_b^(1/3) (eq. 9), N m and N.
    pub t_vs_vb: Option<Line>,
    /// T = T0 + b' S_c (eq. 10).
    pub t_vs_sc: Option<Line>,
    /// b / b' against 1 + theta/2 (eq. 4): (ratio, expected); equal by
    /// construction when S_c = (1 + theta/2) V_b^(1/3) for every run.
    pub b_ratio: Option<(f64, f64)>,
    /// a / a' against 1 + theta/2: (ratio, expected).
    pub a_ratio: Option<(f64, f64)>,
    /// Eq. 12: c' fitted through the origin of T against M (mu P_avg + c),
    /// with its standard error; M in m^3.
    pub c_prime: Option<(f64, f64)>,
    /// mu over the runs with a band fit (the paper: "approximately equal to
    /// 0.15", one value for every volume): (mean, SE, dof) with SE the s.d.
    /// of the runs' mu over sqrt(n) (the spread between volumes, larger
    /// than each fit's SE), or the one run's SE.
    pub mu: Option<(f64, f64, usize)>,
    /// M of eq. 12, m^3.
    pub lever_m3: f64,
    /// T_macro = c' M (mu P_avg + c) per volume (nl, N m), for fig. 5.
    pub t_macro: Vec<(f64, f64)>,
    /// Why a fit is missing.
    pub notes: Vec<String>,
    /// Every run of the group is in the paper's cell
    /// ([`RunResult::paper_cell`]): the fit is compared with the paper.
    pub paper_cell: bool,
}

/// A verdict row.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VerdictRow {
    /// What is compared (`liggghts T(20 nl) vs native`, `T0 vs paper`).
    pub what: String,
    /// Estimate (or relative difference for two codes).
    pub estimate: f64,
    /// Reference.
    pub reference: f64,
    /// Ratio or relative difference.
    pub ratio: f64,
    /// 90 % CI of the ratio or difference.
    pub ci90: [f64; 2],
    /// Margin used.
    pub margin: f64,
    /// Verdict.
    pub verdict: String,
    /// Sample growth needed to decide (inconclusive only).
    pub grow_factor: Option<f64>,
}

fn line_fit(x: &[f64], y: &[f64], se: &[f64]) -> Result<Line, String> {
    let sigma: Vec<f64> = se.iter().map(|s| s.max(1e-300)).collect();
    fit::wls_line(x, y, &sigma, fit::SeScaling::Auto).map(|f| Line::of(&f))
}

/// Fit the paper's laws to the runs of each (code, laws, case).
pub fn fit_laws(runs: &[RunResult]) -> Vec<LawFit> {
    let mut groups: BTreeMap<(String, String, String), Vec<&RunResult>> = BTreeMap::new();
    for r in runs {
        groups
            .entry((r.code.clone(), r.laws.clone(), r.case.clone()))
            .or_default()
            .push(r);
    }
    let mut out = Vec::new();
    for ((code, laws, case), mut rs) in groups {
        rs.sort_by(|a, b| a.volume_nl.total_cmp(&b.volume_nl));
        let mut lf = LawFit {
            code,
            laws,
            case,
            volumes_nl: rs.iter().map(|r| r.volume_nl).collect(),
            c_vs_vb: None,
            c_vs_sc: None,
            t_vs_vb: None,
            t_vs_sc: None,
            b_ratio: None,
            a_ratio: None,
            c_prime: None,
            mu: None,
            lever_m3: rs.first().map(|r| r.lever_m3).unwrap_or(f64::NAN),
            t_macro: Vec::new(),
            notes: Vec::new(),
            paper_cell: rs.iter().all(|r| r.paper_cell),
        };
        let expected = fit::rupture_factor(
            rs.first()
                .map(|r| r.contact_angle_deg)
                .unwrap_or(0.0)
                .to_radians(),
        );
        let vb: Vec<f64> = rs.iter().map(|r| (r.volume_nl * 1e-12).cbrt()).collect();
        let sc: Vec<f64> = rs.iter().map(|r| r.rupture_distance_m).collect();
        let t: Vec<f64> = rs.iter().map(|r| r.torque.mean_nm).collect();
        let ts: Vec<f64> = rs.iter().map(|r| r.torque.se_nm).collect();
        match (line_fit(&vb, &t, &ts), line_fit(&sc, &t, &ts)) {
            (Ok(a), Ok(b)) => {
                lf.b_ratio = Some((a.slope / b.slope, expected));
                lf.t_vs_vb = Some(a);
                lf.t_vs_sc = Some(b);
            }
            (Err(e), _) | (_, Err(e)) => lf.notes.push(format!("torque laws: {e}")),
        }
        let with_band: Vec<&&RunResult> = rs.iter().filter(|r| r.band.is_some()).collect();
        let bx: Vec<f64> = with_band
            .iter()
            .map(|r| (r.volume_nl * 1e-12).cbrt())
            .collect();
        let bs: Vec<f64> = with_band.iter().map(|r| r.rupture_distance_m).collect();
        let c: Vec<f64> = with_band
            .iter()
            .map(|r| r.band.as_ref().unwrap().c_pa)
            .collect();
        let cs: Vec<f64> = with_band
            .iter()
            .map(|r| r.band.as_ref().unwrap().se_c_pa)
            .collect();
        match (line_fit(&bx, &c, &cs), line_fit(&bs, &c, &cs)) {
            (Ok(a), Ok(b)) => {
                lf.a_ratio = Some((a.slope / b.slope, expected));
                lf.c_vs_vb = Some(a);
                lf.c_vs_sc = Some(b);
            }
            (Err(e), _) | (_, Err(e)) => lf.notes.push(format!(
                "cohesion laws ({} runs with a band fit): {e}",
                with_band.len()
            )),
        }
        let bands: Vec<&BandResult> = with_band.iter().filter_map(|r| r.band.as_ref()).collect();
        lf.mu = mu_over_runs(&bands);
        // Eq. 12 over the runs with a band fit.
        let tr: Vec<fit::TorqueRun> = with_band
            .iter()
            .map(|r| {
                let b = r.band.as_ref().unwrap();
                fit::TorqueRun {
                    torque: r.torque.mean_nm,
                    torque_se: Some(r.torque.se_nm.max(1e-300)),
                    mu: b.mu,
                    p_avg: b.p_avg_pa,
                    c: b.c_pa,
                    lever_m3: lf.lever_m3,
                }
            })
            .collect();
        match fit::fit_c_prime(&tr, fit::SeScaling::Auto) {
            Ok(f) => {
                lf.c_prime = Some((f.fit.k, f.fit.se));
                lf.t_macro = with_band
                    .iter()
                    .zip(&f.predicted)
                    .map(|(r, p)| (r.volume_nl, *p))
                    .collect();
            }
            Err(e) => lf.notes.push(format!("eq. 12 (c'): {e}")),
        }
        out.push(lf);
    }
    out
}

/// Compare the torques of every pair of codes on the same case, volume and
/// laws (TOST on the relative difference, margin `margin`).
pub fn compare_codes(runs: &[RunResult], margin: f64) -> Vec<VerdictRow> {
    let mut out = Vec::new();
    for (k, a) in runs.iter().enumerate() {
        for b in &runs[k + 1..] {
            if a.case != b.case
                || a.volume_nl != b.volume_nl
                || a.laws != b.laws
                || a.code == b.code
            {
                continue;
            }
            let dof = |r: &RunResult| (r.torque.n_eff - 1.0).max(1.0);
            if let Ok(v) = verdict::compare_two(
                b.torque.mean_nm,
                b.torque.se_nm,
                dof(b),
                a.torque.mean_nm,
                a.torque.se_nm,
                dof(a),
                margin,
            ) {
                out.push(VerdictRow {
                    what: format!(
                        "T({} nl, {} laws): {} vs {}",
                        a.volume_nl, a.laws, b.code, a.code
                    ),
                    estimate: b.torque.mean_nm,
                    reference: a.torque.mean_nm,
                    ratio: v.rel_diff,
                    ci90: [v.ci90_low, v.ci90_high],
                    margin,
                    verdict: format!("{:?}", v.verdict),
                    grow_factor: v.grow_factor,
                });
            }
        }
    }
    out
}

/// Compare each fitted coefficient of the paper profile's runs with the
/// published value (TOST with the margins of `reference/paper.toml`).
pub fn compare_paper(laws: &[LawFit], paper: &crate::reference::PaperReference) -> Vec<VerdictRow> {
    let mut out = Vec::new();
    // By what the cell is, not by the case's name: a renamed copy of the
    // paper case is compared, another cell named `paper` is not.
    for lf in laws.iter().filter(|l| l.paper_cell) {
        type Estimate = Option<(f64, f64, usize)>;
        let n_band = lf.t_macro.len();
        let intercept = |l: &Option<Line>| l.as_ref().map(|l| (l.intercept, l.se_intercept, l.dof));
        let slope = |l: &Option<Line>| l.as_ref().map(|l| (l.slope, l.se_slope, l.dof));
        let items: [(&str, Estimate); 8] = [
            ("mu", lf.mu),
            (
                "c_prime",
                lf.c_prime
                    .map(|(k, se)| (k, se, n_band.saturating_sub(1).max(1))),
            ),
            ("c0", intercept(&lf.c_vs_vb)),
            ("a", slope(&lf.c_vs_vb)),
            ("a_prime", slope(&lf.c_vs_sc)),
            ("T0", intercept(&lf.t_vs_vb)),
            ("b", slope(&lf.t_vs_vb)),
            ("b_prime", slope(&lf.t_vs_sc)),
        ];
        for (name, est) in items {
            let (Some((e, se, dof)), Ok(p)) = (est, paper.coefficient(name)) else {
                continue;
            };
            let m = paper.margins.get(name).map(|m| m.relative).unwrap_or(0.25);
            if let Ok(v) = verdict::compare_to_published(e, se, dof as f64, p.value, m) {
                out.push(VerdictRow {
                    what: format!("{name} ({} {} laws) vs paper", lf.code, lf.laws),
                    estimate: e,
                    reference: p.value,
                    ratio: v.ratio,
                    ci90: [v.ci90_low, v.ci90_high],
                    margin: m,
                    verdict: format!("{:?}", v.verdict),
                    grow_factor: v.grow_factor,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::run::is_paper_cell;
    #[test]
    fn the_paper_comparison_follows_the_cell_not_the_case_name() {
        use crate::cell::shearcell::CellInfo;
        let paper = crate::case::profiles::profile("paper").unwrap().unwrap();
        let mut renamed = paper.clone();
        renamed.spec.name = "my-copy".into();
        assert!(is_paper_cell(&CellInfo::of(&paper).unwrap(), true));
        assert!(is_paper_cell(&CellInfo::of(&renamed).unwrap(), true));
        let mut smoke = crate::case::profiles::profile("smoke").unwrap().unwrap();
        smoke.spec.name = "paper".into();
        assert!(!is_paper_cell(&CellInfo::of(&smoke).unwrap(), true));
        // Another contact angle is another law: compared only when dry.
        let mut cell = CellInfo::of(&paper).unwrap();
        cell.contact_angle_deg = 30.0;
        assert!(!is_paper_cell(&cell, true) && is_paper_cell(&cell, false));
    }
}
