//! The drift gate: a report's numbers against golden values and verdicts.
//!
//! Checks, each a JUnit test case:
//! - every golden value of `reference/golden/<profile>.json` (a torque of a
//!   code, laws and bridge volume, or a fitted coefficient): passes when
//!   `|value - golden| <= tolerance`; the tolerance of each value is stored
//!   with it, with its reason (see [`Golden`]);
//! - every verdict against the paper (paper profile): fails on `Differs`;
//! - every comparison of two codes on the same job: fails on `Differs`.
//!
//! Exit codes of `wetcell gate`: 0 all pass, 1 drift (a check failed),
//! 2 errors (unreadable report or golden file).

use crate::report::junit::TestCase;
use crate::report::Report;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One golden value.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GoldenValue {
    /// Key: `<code>/<laws>/<V_b>nl/torque_nm` or `<code>/<laws>/<coef>`.
    pub key: String,
    /// Value (SI, unit in `unit`).
    pub value: f64,
    /// Allowed absolute deviation.
    pub tolerance: f64,
    /// Unit.
    pub unit: String,
    /// Standard deviation of the value over the replicas it was measured
    /// on (absent when the golden value comes from one run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replica_sd: Option<f64>,
    /// Number of those replicas.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replicas: Option<usize>,
}

/// A golden file: the numbers of a trusted run of a profile.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Golden {
    /// Profile (case) name.
    pub profile: String,
    /// Where the numbers come from (command, commit, date).
    pub source: String,
    /// How the tolerances were set.
    pub tolerance_rule: String,
    /// The values.
    pub values: Vec<GoldenValue>,
}

/// The golden key of a run's mean torque: `<code>/<laws>/<V_b>nl/torque_nm`.
pub fn torque_key(code: &str, laws: &str, volume_nl: f64) -> String {
    format!("{code}/{laws}/{volume_nl}nl/torque_nm")
}

/// The values a report provides under golden keys: (key, value, standard
/// error, unit).
pub fn report_values(report: &Report) -> Vec<(String, f64, f64, String)> {
    let mut out = Vec::new();
    for r in &report.runs {
        out.push((
            torque_key(&r.code, &r.laws, r.volume_nl),
            r.torque.mean_nm,
            r.torque.se_nm,
            "N m".into(),
        ));
    }
    for l in &report.laws {
        let base = format!("{}/{}", l.code, l.laws);
        for (fit, i, s, iu, su) in [
            (&l.t_vs_vb, "T0", "b", "N m", "N"),
            (&l.c_vs_vb, "c0", "a", "Pa", "Pa/m"),
        ] {
            if let Some(f) = fit {
                out.push((
                    format!("{base}/{i}"),
                    f.intercept,
                    f.se_intercept,
                    iu.into(),
                ));
                out.push((format!("{base}/{s}"), f.slope, f.se_slope, su.into()));
            }
        }
    }
    out
}

/// The profile (case) of a report: that of its first run.
pub fn profile_of(report: &Report) -> String {
    report
        .runs
        .first()
        .map(|r| r.case.clone())
        .unwrap_or_else(|| "unknown".into())
}

/// A golden file from a report: every value with the tolerance `k` times
/// its standard error (at least `floor` relative).
pub fn golden_from(report: &Report, profile: &str, k: f64, source: &str) -> Golden {
    Golden {
        profile: profile.into(),
        source: source.into(),
        tolerance_rule: format!(
            "{k} standard errors of the golden run (block-averaged for torques, from the fit for coefficients): \
             a deterministic engine repeats bit for bit on the same machine and thread count, so the spread that \
             matters is that of an equivalent run (another summation order, compiler or code), which is \
             statistical; replicas with other seeds were not measured"
        ),
        values: report_values(report)
            .into_iter()
            .filter(|v| v.1.is_finite() && v.2.is_finite())
            .map(|(key, value, se, unit)| GoldenValue {
                key,
                value,
                tolerance: k * se,
                unit,
                replica_sd: None,
                replicas: None,
            })
            .collect(),
    }
}

/// A golden file from the reports of replicas of the same runs (other
/// seeds): each value is the replicas' mean, its tolerance `k` times the
/// larger of the replicas' standard deviation (n - 1 in the denominator)
/// and the median of their own standard errors, so that it covers the
/// measured run-to-run spread and never falls below the statistical error
/// of one run. Keys missing from any replica are left out.
pub fn golden_from_replicas(reports: &[Report], profile: &str, k: f64, source: &str) -> Golden {
    let all: Vec<Vec<(String, f64, f64, String)>> = reports.iter().map(report_values).collect();
    let mut values = Vec::new();
    if let Some(first) = all.first() {
        for (key, _, _, unit) in first {
            let per: Vec<(f64, f64)> = all
                .iter()
                .filter_map(|r| r.iter().find(|v| &v.0 == key).map(|v| (v.1, v.2)))
                .filter(|v| v.0.is_finite() && v.1.is_finite())
                .collect();
            if per.len() != all.len() || per.len() < 2 {
                continue;
            }
            let xs: Vec<f64> = per.iter().map(|v| v.0).collect();
            // statrs: the sample standard deviation (n - 1).
            let (m, sd) = {
                use statrs::statistics::Statistics;
                (xs.iter().mean(), xs.iter().std_dev())
            };
            let mut ses: Vec<f64> = per.iter().map(|v| v.1).collect();
            ses.sort_by(f64::total_cmp);
            let se = ses[ses.len() / 2];
            values.push(GoldenValue {
                key: key.clone(),
                value: m,
                tolerance: k * sd.max(se),
                unit: unit.clone(),
                replica_sd: Some(sd),
                replicas: Some(xs.len()),
            });
        }
    }
    Golden {
        profile: profile.into(),
        source: source.into(),
        tolerance_rule: format!(
            "{k} x max(standard deviation over {} replicas with perturbed initial velocities, median standard error of one replica); value = mean of the replicas",
            reports.len()
        ),
        values,
    }
}

/// The golden files built into the binary (`reference/golden/<profile>.json`
/// at build time), so that an installed binary gates as the repository's
/// does: (profile, text).
pub const BUILT_IN: &[(&str, &str)] = &[
    (
        "smoke",
        include_str!("../../../reference/golden/smoke.json"),
    ),
    (
        "paper",
        include_str!("../../../reference/golden/paper.json"),
    ),
];

/// The built-in golden file of a profile, if there is one (errors name it).
pub fn built_in(profile: &str) -> Result<Option<Golden>> {
    let Some((_, text)) = BUILT_IN.iter().find(|g| g.0 == profile) else {
        return Ok(None);
    };
    parse_golden(&format!("reference/golden/{profile}.json (built in)"), text).map(Some)
}

/// A golden file's text, parsed and validated (errors start with `name`).
fn parse_golden(name: &str, text: &str) -> Result<Golden> {
    let g: Golden =
        serde_json::from_str(text).with_context(|| format!("{name}: not a golden file"))?;
    g.validate().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    Ok(g)
}

/// Read a golden file (errors name it).
pub fn read_golden(path: &Path) -> Result<Golden> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read golden file {}", path.display()))?;
    parse_golden(&path.display().to_string(), &text)
}

impl Golden {
    /// A golden file that can fail: at least one value, every value and
    /// tolerance finite, every tolerance positive, no key twice.
    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.values.is_empty() {
            return Err(
                "field `values`: no values, so the gate could never fail; expected at least one {key, value, tolerance, unit}"
                    .into(),
            );
        }
        let mut seen = std::collections::BTreeSet::new();
        for (i, v) in self.values.iter().enumerate() {
            if !v.value.is_finite() {
                return Err(format!(
                    "values[{i}] (`{}`): field `value` is {}, expected a finite number",
                    v.key, v.value
                ));
            }
            if !(v.tolerance.is_finite() && v.tolerance > 0.0) {
                return Err(format!(
                    "values[{i}] (`{}`): field `tolerance` is {}, expected a positive finite number",
                    v.key, v.tolerance
                ));
            }
            if !seen.insert(v.key.as_str()) {
                return Err(format!("values[{i}]: key `{}` appears twice", v.key));
            }
        }
        Ok(())
    }
}

/// Whether a golden file applies to a report of `profile`: the same
/// profile, and at least one of its keys among the report's values (a
/// golden file that matches nothing could never fail).
pub fn applies(report: &Report, g: &Golden, profile: &str) -> std::result::Result<(), String> {
    if g.profile != profile {
        return Err(format!(
            "field `profile` is `{}`, but the report is of profile `{profile}`: give the golden file of that profile with --golden",
            g.profile
        ));
    }
    let have = report_values(report);
    if !g.values.iter().any(|v| have.iter().any(|h| h.0 == v.key)) {
        return Err(format!(
            "none of its {} keys (for example `{}`) is a value of the report (which has, for example, `{}`)",
            g.values.len(),
            g.values[0].key,
            have.first().map(|h| h.0.as_str()).unwrap_or("nothing")
        ));
    }
    Ok(())
}

/// Run every check of the gate.
pub fn checks(report: &Report, golden: Option<&Golden>) -> Vec<TestCase> {
    let mut out = Vec::new();
    let have = report_values(report);
    if let Some(g) = golden {
        for gv in &g.values {
            let mut tc = TestCase {
                name: gv.key.clone(),
                classname: format!("golden.{}", g.profile),
                time_s: 0.0,
                failure: None,
                error: None,
                system_out: None,
            };
            match have.iter().find(|h| h.0 == gv.key) {
                Some((_, v, se, unit)) => {
                    let d = (v - gv.value).abs();
                    let msg = format!(
                        "{}: {v:e} {unit} (s.e. {se:e}), golden {:e} {unit}, difference {d:e}, tolerance {:e}",
                        gv.key, gv.value, gv.tolerance
                    );
                    if d.is_nan() || d > gv.tolerance {
                        tc.failure = Some(format!("drift: {msg}"));
                    } else {
                        tc.system_out = Some(msg);
                    }
                }
                None => {
                    tc.failure = Some(format!(
                        "{}: the report has no such value (golden {:e} {})",
                        gv.key, gv.value, gv.unit
                    ))
                }
            }
            out.push(tc);
        }
    }
    for (rows, class) in [
        (&report.paper_comparisons, "paper"),
        (&report.code_comparisons, "codes"),
    ] {
        for v in rows {
            let msg = format!(
                "{}: {}, ratio {:.4} with 90 % CI [{:.4}, {:.4}], margin {}",
                v.what, v.verdict, v.ratio, v.ci90[0], v.ci90[1], v.margin
            );
            out.push(TestCase {
                name: v.what.clone(),
                classname: format!("verdict.{class}"),
                time_s: 0.0,
                failure: (v.verdict == "Differs").then(|| format!("differs: {msg}")),
                error: None,
                system_out: Some(msg),
            });
        }
    }
    out
}

/// Read a report's `summary.json` (errors name the file and the field).
pub fn read_report(dir: &Path) -> Result<Report> {
    let p = if dir.is_dir() {
        dir.join("summary.json")
    } else {
        dir.to_path_buf()
    };
    let text = std::fs::read_to_string(&p)
        .with_context(|| format!("cannot read report {}", p.display()))?;
    crate::json::from_str(&text).with_context(|| {
        format!(
            "{}: not the summary.json of a report of this wetcell ({})",
            p.display(),
            env!("CARGO_PKG_VERSION")
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report() -> Report {
        use crate::report::testing::{report_of, run_at, verdict};
        let mut r = report_of(vec![run_at(20.0, 1.0e-3, false)]);
        r.runs[0].torque.se_nm = 1.0e-5;
        r.paper_comparisons = vec![verdict("T0 vs paper", "Agrees", 1.0, [0.95, 1.05])];
        r.code_comparisons = vec![verdict(
            "T(20 nl): liggghts vs native",
            "Differs",
            0.3,
            [0.25, 0.35],
        )];
        r
    }

    #[test]
    fn golden_from_its_own_report_passes_and_a_perturbed_one_fails() {
        let r = report();
        let g = golden_from(&r, "smoke", 3.0, "test");
        assert_eq!(g.values.len(), 1);
        assert!((g.values[0].tolerance - 3e-5).abs() < 1e-18);
        let c = checks(&r, Some(&g));
        assert!(c[0].failure.is_none(), "{:?}", c[0]);
        let mut bad = g.clone();
        bad.values[0].value *= 1.1;
        let c = checks(&r, Some(&bad));
        let f = c[0].failure.as_deref().unwrap();
        assert!(
            f.contains("native/profile/20nl/torque_nm") && f.contains("tolerance"),
            "{f}"
        );
    }

    #[test]
    fn differing_codes_fail_agreeing_paper_verdicts_pass() {
        let c = checks(&report(), None);
        assert_eq!(c.len(), 2);
        assert!(c[0].failure.is_none());
        assert!(c[1].failure.as_deref().unwrap().contains("differs"));
    }

    #[test]
    fn a_missing_value_fails_naming_it() {
        let mut g = golden_from(&report(), "smoke", 3.0, "test");
        g.values[0].key = "yade/yade/20nl/torque_nm".into();
        let c = checks(&report(), Some(&g));
        assert!(c[0].failure.as_deref().unwrap().contains("no such value"));
    }
}

#[cfg(test)]
mod replica_tests {
    use super::*;

    fn report(t: f64, se: f64) -> Report {
        use crate::report::testing::{report_of, run_at};
        let mut r = report_of(vec![run_at(20.0, t, false)]);
        r.runs[0].torque.se_nm = se;
        r
    }

    #[test]
    fn replica_golden_takes_the_mean_and_the_larger_of_spread_and_error() {
        // Spread 1, 2, 3 (s.d. 1) beats a standard error of 0.1.
        let g = golden_from_replicas(
            &[report(1.0, 0.1), report(2.0, 0.1), report(3.0, 0.1)],
            "p",
            3.0,
            "test",
        );
        assert_eq!(g.values.len(), 1);
        let v = &g.values[0];
        assert_eq!(v.key, "native/profile/20nl/torque_nm");
        assert!((v.value - 2.0).abs() < 1e-12);
        assert!((v.tolerance - 3.0).abs() < 1e-12);
        assert_eq!(v.replicas, Some(3));
        // Identical replicas: the standard error sets the tolerance.
        let g = golden_from_replicas(&[report(1.0, 0.2), report(1.0, 0.2)], "p", 3.0, "t");
        assert!((g.values[0].tolerance - 0.6).abs() < 1e-12);
    }
}

#[cfg(test)]
mod golden_checks {
    use super::*;

    fn golden(values: Vec<GoldenValue>) -> Golden {
        Golden {
            profile: "smoke".into(),
            source: "test".into(),
            tolerance_rule: "test".into(),
            values,
        }
    }

    fn value(key: &str, v: f64, tol: f64) -> GoldenValue {
        GoldenValue {
            key: key.into(),
            value: v,
            tolerance: tol,
            unit: "N m".into(),
            replica_sd: None,
            replicas: None,
        }
    }

    #[test]
    fn a_golden_file_that_cannot_fail_is_refused() {
        let k = "native/profile/20nl/torque_nm";
        assert!(golden(vec![]).validate().unwrap_err().contains("`values`"));
        for tol in [-1e-3, 0.0, f64::NAN, f64::INFINITY] {
            let e = golden(vec![value(k, 1.0, tol)]).validate().unwrap_err();
            assert!(e.contains("`tolerance`"), "{tol}: {e}");
        }
        let e = golden(vec![value(k, f64::NAN, 1.0)])
            .validate()
            .unwrap_err();
        assert!(e.contains("`value`"), "{e}");
        let e = golden(vec![value(k, 1.0, 1.0), value(k, 1.0, 1.0)])
            .validate()
            .unwrap_err();
        assert!(e.contains("twice"), "{e}");
        assert!(golden(vec![value(k, 1.0, 1.0)]).validate().is_ok());
        // A golden file of another profile, or whose keys match nothing.
        let mut report = crate::report::testing::report_of(vec![crate::report::testing::run_at(
            20.0, 1.0, false,
        )]);
        report.runs[0].case = "smoke".into();
        let g = golden(vec![value(k, 1.0, 1.0)]);
        assert!(applies(&report, &g, "paper")
            .unwrap_err()
            .contains("`profile`"));
        let other = golden(vec![value("native/profile/99nl/torque_nm", 1.0, 1.0)]);
        assert!(applies(&report, &other, "smoke")
            .unwrap_err()
            .contains("none of its"));
    }

    /// The golden files built into the binary parse, validate and name
    /// their own profile (an installed binary gates with them).
    #[test]
    fn built_in_golden_files_are_valid() {
        for (name, _) in BUILT_IN {
            let g = built_in(name).unwrap().unwrap();
            assert_eq!(&g.profile, name);
        }
        assert!(built_in("no-such-profile").unwrap().is_none());
    }
}
