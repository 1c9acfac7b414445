//! The paper's golden values (`reference/golden/paper.json`) from a
//! campaign, with tolerances from the measured spread of its windows.

use super::*;

/// One run of a campaign with its torque time series, for
/// [`golden_from_campaign`].
pub struct CampaignSeries<'a> {
    /// The run as `campaign.json` has it (role, volume, plateau check).
    pub run: &'a RunResult,
    /// Its times, s.
    pub t: Vec<f64>,
    /// Its full-cell torque, N m.
    pub torque: Vec<f64>,
}

/// The measured spread of the mean torque of a short run, from the long
/// runs of a campaign: each run's steady window (its plateau check) cut
/// into disjoint windows of `window_s`, each window's mean relative to the
/// mean of its run's windows; the pooled standard deviation of those
/// ratios (each run with `n` windows adds `n - 1` degrees of freedom).
/// Over a stationary series with a correlation time much shorter than
/// `window_s`, disjoint windows are replicas of a run of that length.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowSpread {
    /// Pooled relative standard deviation of a window's mean.
    pub rel_sd: f64,
    /// Windows in all.
    pub windows: usize,
    /// Degrees of freedom (windows minus runs that contributed).
    pub dof: usize,
    /// Runs that contributed (at least two windows each).
    pub runs: usize,
}

/// See [`WindowSpread`]; `None` without a degree of freedom.
pub fn window_spread(series: &[CampaignSeries], window_s: f64) -> Option<WindowSpread> {
    use statrs::statistics::Statistics;
    let (mut ss, mut windows, mut dof, mut runs) = (0.0, 0, 0, 0);
    for s in series {
        let Some(c) = s.run.check.as_ref() else {
            continue;
        };
        let n = ((c.window_end - c.window_start) / window_s).floor() as usize;
        if n < 2 {
            continue;
        }
        let means: Vec<f64> = (0..n)
            .filter_map(|k| {
                let (a, b) = (
                    c.window_start + k as f64 * window_s,
                    c.window_start + (k + 1) as f64 * window_s,
                );
                let w: Vec<f64> =
                    s.t.iter()
                        .zip(&s.torque)
                        .filter(|(t, _)| **t >= a && **t < b)
                        .map(|(_, x)| *x)
                        .collect();
                (!w.is_empty()).then(|| w.mean())
            })
            .collect();
        if means.len() < 2 {
            continue;
        }
        let m = means.iter().mean();
        ss += means.iter().map(|x| (x / m - 1.0).powi(2)).sum::<f64>();
        windows += means.len();
        dof += means.len() - 1;
        runs += 1;
    }
    (dof > 0).then(|| WindowSpread {
        rel_sd: (ss / dof as f64).sqrt(),
        windows,
        dof,
        runs,
    })
}

/// A golden file for short runs from the prepared state (the nightly
/// check: `wetcell nightly --duration D`) from a campaign's long runs.
///
/// - The values are those of the campaign's runs with the same protocol,
///   the runs that start from the prepared state at rest: the pre-shear
///   (0 nl) and the direct runs, each over its steady window.
/// - Each tolerance is `k` times the combined error of a short run against
///   that value, sqrt((rel_sd x value)^2 + SE^2), with `rel_sd` the
///   measured spread of a mean over `window_s` ([`window_spread`], over
///   every run of the campaign) and SE that of the long run.
/// - Torques only: a short run's two-point b (from 0 and 200 nl) has a
///   tolerance many times its value (about 12 times for the paper cell at
///   2.5 s), a check that could not fail, and its T0 is the 0 nl torque.
pub fn golden_from_campaign(
    summary: &Summary,
    series: &[CampaignSeries],
    window_s: f64,
    k: f64,
    source: &str,
) -> Result<(crate::report::gate::Golden, WindowSpread)> {
    anyhow::ensure!(
        window_s.is_finite() && window_s > 0.0,
        "--window-s {window_s}: expected a positive time in s"
    );
    let spread = window_spread(series, window_s).with_context(|| {
        format!(
            "no run of the campaign has two steady windows of {window_s} s: give a shorter --window-s"
        )
    })?;
    let mut values = Vec::new();
    let mut matched: Vec<&RunResult> = summary
        .runs
        .iter()
        .filter(|r| r.settings.is_empty())
        .filter(|r| r.role == "direct" || (r.role == "pre-shear" && r.volume_nl == 0.0))
        .collect();
    matched.sort_by(|a, b| a.volume_nl.total_cmp(&b.volume_nl));
    for r in matched {
        let Some(c) = r.check.as_ref() else { continue };
        let sigma = (spread.rel_sd * c.mean).hypot(c.se);
        values.push(crate::report::gate::GoldenValue {
            key: crate::report::gate::torque_key("native", "profile", r.volume_nl),
            value: c.mean,
            tolerance: k * sigma,
            unit: "N m".into(),
            replica_sd: Some(spread.rel_sd * c.mean),
            replicas: Some(spread.windows),
        });
    }
    anyhow::ensure!(
        !values.is_empty(),
        "the campaign has no run from the prepared state (a pre-shear at 0 nl or a --direct run) with a plateau check"
    );
    let g = crate::report::gate::Golden {
        profile: summary.case.clone(),
        source: source.into(),
        tolerance_rule: format!(
            "for runs from the prepared state whose steady window is about {window_s} s: {k} x sqrt((r x value)^2 + SE^2), \
             r = {:.4} the pooled relative s.d. of the torque mean over {window_s} s windows ({} disjoint windows of the \
             steady parts of {} runs of the campaign, {} degrees of freedom), SE that of the campaign run; value = the \
             campaign run from the prepared state (pre-shear at 0 nl, direct runs)",
            spread.rel_sd, spread.windows, spread.runs, spread.dof
        ),
        values,
    };
    g.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok((g, spread))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn campaign_run(
        role: &str,
        v: f64,
        mean: f64,
        se: f64,
        settings: &[&str],
    ) -> serde_json::Value {
        serde_json::json!({
            "key": format!("{role}{v}"), "role": role, "volume_nl": v, "state": "done",
            "simulated_s": 4.0, "start_s": 0.0, "wall_per_sim_s": 1.0,
            "settings": settings,
            "check": {"steady": true, "precise": true, "reasons": [], "n_samples": 400,
                      "tau_converged": true, "mser_at_limit": false, "block_plateau": true,
                      "window_start": 0.0, "window_end": 4.0, "mean": mean, "se": se}
        })
    }

    /// Window means 1.1, 0.9, 1.1, 0.9 (relative deviations +-0.1, 3
    /// degrees of freedom) pooled with a constant run (0, 3 more): r =
    /// sqrt(4 x 0.01 / 6); values only from the pre-shear at 0 nl and the
    /// direct run without settings; tolerance 3 sqrt((r T)^2 + SE^2).
    #[test]
    fn golden_from_campaign_pools_window_spreads_and_keeps_runs_from_rest() {
        let summary: Summary = serde_json::from_value(serde_json::json!({
            "case": "paper", "store": "S",
            "criteria": {"precision": 0.05, "min_n_eff": 30.0, "trend_z": 2.0},
            "runs": [
                campaign_run("pre-shear", 0.0, 1.0, 0.01, &[]),
                campaign_run("branch", 0.0, 2.0, 0.02, &[]),
                campaign_run("direct", 200.0, 3.0, 0.04, &[]),
                campaign_run("branch", 200.0, 5.0, 0.04, &["contact.bridge.radius=reduced"]),
            ],
            "shortcut": [], "cost": [], "cost_basis": ""
        }))
        .unwrap();
        let t: Vec<f64> = (0..400).map(|k| 0.005 + 0.01 * k as f64).collect();
        let alternating: Vec<f64> = t
            .iter()
            .map(|t| {
                if (*t as usize).is_multiple_of(2) {
                    1.1
                } else {
                    0.9
                }
            })
            .collect();
        let series = vec![
            CampaignSeries {
                run: &summary.runs[0],
                t: t.clone(),
                torque: alternating,
            },
            CampaignSeries {
                run: &summary.runs[1],
                t: t.clone(),
                torque: vec![2.0; 400],
            },
            // A series with one window of 3 s adds nothing.
            CampaignSeries {
                run: &summary.runs[2],
                t: t.clone(),
                torque: vec![3.0; 400],
            },
        ];
        let spread = window_spread(&series[..2], 1.0).unwrap();
        let r = (0.04f64 / 6.0).sqrt();
        assert!((spread.rel_sd - r).abs() < 1e-12, "{spread:?}");
        assert_eq!((spread.windows, spread.dof, spread.runs), (8, 6, 2));
        assert!(window_spread(&series[2..], 3.0).is_none());
        let (g, _) = golden_from_campaign(&summary, &series, 1.0, 3.0, "test").unwrap();
        let keys: Vec<&str> = g.values.iter().map(|v| v.key.as_str()).collect();
        assert_eq!(
            keys,
            [
                "native/profile/0nl/torque_nm",
                "native/profile/200nl/torque_nm"
            ]
        );
        // The direct run's series is constant: with 1 s windows it adds 3
        // degrees of freedom of zero spread.
        let r3 = (0.04f64 / 9.0).sqrt();
        assert!((g.values[0].value - 1.0).abs() < 1e-15);
        assert!((g.values[0].tolerance - 3.0 * (r3 * 1.0f64).hypot(0.01)).abs() < 1e-12);
        assert!((g.values[1].tolerance - 3.0 * (r3 * 3.0f64).hypot(0.04)).abs() < 1e-12);
        assert!(golden_from_campaign(&summary, &series, 5.0, 3.0, "t")
            .unwrap_err()
            .to_string()
            .contains("shorter --window-s"));
    }
}
