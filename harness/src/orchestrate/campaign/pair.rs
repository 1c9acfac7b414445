//! The paired rule (`campaign --pair-precision`): a packing's wet branches
//! minus its dry continuation at common times, decided between turns; once
//! met, every branch stops where it stands.
//!
//! The SE a difference must reach is measured against a yardstick fixed
//! before the runs (`--pair-yardstick`, [`plateau::Paired::yardstick_n`]):
//! for a paper campaign the paper's b times V_b^(1/3). Measured against the
//! difference itself (`own`, the rule before session 23), the rule is met
//! sooner where the running mean has fluctuated up, so the difference it
//! stops on is biased up: checked once a turn from the turn the pair first
//! has its effective samples, by 3.8 +- 0.3 % of the difference at 15 %
//! (the test `a_stop_on_the_own_difference_biases_it_up_and_one_on_a_fixed_yardstick_does_not`
//! below runs both rules on synthetic pairs of known difference). The
//! sample mean and the SE of a stationary series are nearly independent,
//! so a bound on the SE alone leaves the stopped mean unbiased: the
//! textbook remedy for a fixed-width sequential stop (A. Wald, Sequential
//! Analysis, Wiley 1947; for simulation output, e.g. A. M. Law and W. D.
//! Kelton, Simulation Modeling and Analysis, section 9.5, on the
//! relative-precision procedure's coverage).

use super::*;

/// Where a packing's paired rule stands ([`pair_state`]).
#[derive(Clone, Debug)]
pub struct PairState {
    /// Each wet volume's mean paired difference (N m), over the series up
    /// to their last times on the snapshot grid.
    pub diffs: Vec<crate::analysis::paired::PairedDiff>,
    /// Those times, s: one per branch given, in their order.
    pub ends: Vec<f64>,
    /// Why the rule is not met (empty: met).
    pub reasons: Vec<String>,
    /// The shear (s) the longest-short run needs for the effective samples
    /// of its own steadiness ([`plateau::Check::shear_left`] at no
    /// precision), 0 when every run is steady.
    pub steady_left: f64,
}

/// The SE a wet volume's mean difference `d` may have under `rule`, in the
/// difference's unit: `precision * yardstick * V_b^(1/3)`, or `precision *
/// |difference|` without a yardstick.
pub fn allowed_se(rule: &plateau::Paired, d: &crate::analysis::paired::PairedDiff) -> f64 {
    match rule.yardstick_n {
        Some(y) => rule.precision * y * crate::analysis::paired::cube_root_m(d.volume_nl),
        None => rule.precision * d.diff.abs(),
    }
}

/// The rule in words, e.g. "SE at most 15 % of b V_b^(1/3) at b = 33.46 N".
pub fn rule_words(rule: &plateau::Paired) -> String {
    let p = crate::units::percent(rule.precision);
    match rule.yardstick_n {
        Some(y) => format!(
            "SE at most {p} % of b V_b^(1/3) at b = {} N",
            crate::units::fmt_num(y)
        ),
        None => format!("SE at most {p} % of the difference itself"),
    }
}

impl PairState {
    /// Every wet volume's difference is precise and every run steady.
    pub fn met(&self) -> bool {
        self.reasons.is_empty()
    }

    /// Roughly how much longer (s of shear) the pair must run for the rule:
    /// the longest, over the wet volumes, of the growth of the paired
    /// window that brings the SE to [`allowed_se`] (SE ~ window^(-1/2)) and
    /// the effective samples to `min_n_eff` (as [`plateau::Check::shear_left`]
    /// does for one run), and of a run that is not steady yet for its own
    /// effective samples. NaN without a difference.
    pub fn shear_left(&self, rule: &plateau::Paired, min_n_eff: f64) -> f64 {
        self.diffs
            .iter()
            .map(|d| {
                let w = (d.window_s[1] - d.window_s[0]).max(0.0);
                let rel = d.se / allowed_se(rule, d);
                let by_se = w * (rel.powi(2) - 1.0);
                let by_n = w * (min_n_eff / d.n_eff - 1.0);
                by_se.max(by_n).max(self.steady_left).max(0.0)
            })
            .fold(f64::NAN, f64::max)
    }

    /// The differences in one line.
    pub fn line(&self) -> String {
        let d: Vec<String> = self
            .diffs
            .iter()
            .map(|d| {
                format!(
                    "{} nl {} +- {} N m ({:.1} %, n_eff {:.0}) over {:.2}-{:.2} s",
                    d.volume_nl,
                    crate::units::sig4(d.diff),
                    crate::units::sig4(d.se),
                    100.0 * d.se / d.diff.abs(),
                    d.n_eff,
                    d.window_s[0],
                    d.window_s[1]
                )
            })
            .collect();
        if d.is_empty() {
            "no paired difference yet".into()
        } else {
            d.join("; ")
        }
    }
}

/// One run's torque series as the paired rule takes it ([`judge`]).
#[derive(Clone, Debug)]
pub struct RuleSeries {
    /// How the reasons name it, e.g. `200 nl [key]`.
    pub name: String,
    /// Its store key.
    pub key: String,
    /// Bridge volume, nl (0: the dry continuation).
    pub volume_nl: f64,
    /// Its own goal (steadiness; its precision is not asked).
    pub goal: Criteria,
    /// Time stamps, s, up to the last one on the turn grid.
    pub t: Vec<f64>,
    /// Torque, N m, at those stamps.
    pub x: Vec<f64>,
    /// Its last time on the grid, s (where it stands for the rule).
    pub end: f64,
}

/// The paired rule (`--pair-precision`) on a packing's branches as they
/// stand in the store: each wet branch minus the dry continuation at the
/// same times ([`crate::analysis::paired`], the pool's pairing), over each
/// series up to its last time on the turn grid `grid` (steps,
/// [`shearcell::turn_grid`]: where a run pauses and the rule is checked, so
/// that a campaign killed and started again decides on the same data as
/// one that ran through), decided by [`judge`]. Errs while a branch has no
/// time series.
pub fn pair_state(
    store: &Store,
    case: &Case,
    specs: &[RunSpec],
    grid: u64,
    rule: &plateau::Paired,
    min_n_eff: f64,
) -> std::result::Result<PairState, String> {
    let grid = grid.max(1) as f64 * case.dt;
    let mut series = Vec::new();
    for s in specs {
        let name = format!("{} nl [{}]", s.volume_nl, s.key());
        let ts = shearcell::read_timeseries(&store.run_dir(s).join("timeseries.csv"))
            .map_err(|e| format!("{name}: no time series yet ({e:#})"))?;
        let (first, last) = match (ts.t.first(), ts.t.last()) {
            (Some(a), Some(b)) => (*a, *b),
            _ => return Err(format!("{name}: no time series yet")),
        };
        // A run paused (or ended) on the grid wrote its last row less than
        // one row before the grid time: rows up to that grid time count, a
        // wall-time checkpoint's rows after it do not.
        let row = (last - first) / (ts.t.len().max(2) - 1) as f64;
        let on_grid = ((last + 0.999 * row) / grid + 1e-9).floor() * grid;
        let n =
            ts.t.iter()
                .take_while(|&&t| t <= on_grid + 1e-9 * on_grid.max(1.0))
                .count();
        let end = if n > 0 { ts.t[n - 1] } else { first };
        series.push(RuleSeries {
            name,
            key: s.key(),
            volume_nl: s.volume_nl,
            goal: s.until_steady.unwrap_or_default(),
            t: ts.t[..n].to_vec(),
            x: ts.torque_full[..n].to_vec(),
            end,
        });
    }
    judge(&series, rule, min_n_eff)
}

/// The paired rule on these series: met when every run is steady by its
/// own goal and every wet volume's mean difference has at least
/// `min_n_eff` effective samples and an SE of at most [`allowed_se`]. Errs
/// without a dry continuation (0 nl) or a wet branch.
pub fn judge(
    series: &[RuleSeries],
    rule: &plateau::Paired,
    min_n_eff: f64,
) -> std::result::Result<PairState, String> {
    use crate::analysis::paired::{paired_slope, Branch, Pairing};
    let mut reasons = Vec::new();
    let mut windows = Vec::new();
    let mut steady_left: f64 = 0.0;
    for s in series {
        match plateau::check(&s.t, &s.x, &s.goal) {
            Ok(c) => {
                if !c.steady {
                    reasons.push(format!(
                        "{} is not steady yet ({})",
                        s.name,
                        c.reasons.first().map_or("", String::as_str)
                    ));
                    let any_precision = plateau::Criteria {
                        precision: 0.999,
                        at_least: 0.0,
                        ..s.goal
                    };
                    steady_left = steady_left.max(c.shear_left(&any_precision));
                }
                windows.push([c.window_start, c.window_end]);
            }
            Err(e) => {
                reasons.push(format!("{}: {e}", s.name));
                windows.push([f64::NAN, f64::NAN]);
            }
        }
    }
    let dry = series
        .iter()
        .position(|s| s.volume_nl == 0.0)
        .ok_or("no dry continuation (0 nl) to pair with")?;
    let branches: Vec<Branch> = series
        .iter()
        .zip(&windows)
        .filter(|(s, _)| s.volume_nl > 0.0)
        .map(|(s, w)| Branch {
            key: &s.key,
            volume_nl: s.volume_nl,
            window_s: *w,
            t: &s.t,
            x: &s.x,
        })
        .collect();
    if branches.is_empty() {
        return Err("no wet branch to pair".into());
    }
    let diffs = match paired_slope(
        "pair rule",
        "",
        &series[dry].t,
        &series[dry].x,
        &branches,
        Pairing::torque(),
    ) {
        Ok(p) => p.diffs,
        Err(e) => {
            reasons.push(e);
            Vec::new()
        }
    };
    for b in &branches {
        match diffs.iter().find(|d| d.key == b.key) {
            None => reasons.push(format!("{} nl is not paired yet", b.volume_nl)),
            Some(d) => {
                if d.n_eff < min_n_eff {
                    reasons.push(format!(
                        "{} nl: {:.1} effective samples of the difference, {min_n_eff:.0} needed",
                        d.volume_nl, d.n_eff
                    ));
                }
                let allowed = allowed_se(rule, d);
                if d.se.is_nan() || allowed.is_nan() || d.se > allowed {
                    reasons.push(format!(
                        "{} nl: SE {} N m, at most {} N m asked ({})",
                        d.volume_nl,
                        crate::units::sig4(d.se),
                        crate::units::sig4(allowed),
                        rule_words(rule)
                    ));
                }
            }
        }
    }
    Ok(PairState {
        diffs,
        ends: series.iter().map(|s| s.end).collect(),
        reasons,
        steady_left: if steady_left.is_finite() {
            steady_left
        } else {
            0.0
        },
    })
}

/// The paired rule of these branches (their goals' [`plateau::Paired`]),
/// when they have one and it is met: each branch's goal gets its stop time,
/// where it stands. Returns whether it did.
pub(super) fn stop_if_paired_precise(
    store: &Store,
    case: &Case,
    grid: u64,
    specs: &mut [RunSpec],
    log: &mut dyn FnMut(String),
    quiet: bool,
) -> bool {
    let Some(goal) = specs.iter().find_map(|s| s.until_steady) else {
        return false;
    };
    let Some(rule) = goal.paired else {
        return false;
    };
    match pair_state(store, case, specs, grid, &rule, goal.min_n_eff) {
        Ok(st) if st.met() => {
            for (s, end) in specs.iter_mut().zip(&st.ends) {
                if let Some(p) = s.until_steady.as_mut().and_then(|c| c.paired.as_mut()) {
                    p.stop_at = Some(*end);
                }
            }
            log(format!(
                "paired rule met ({}): {}; every branch stops where it stands",
                rule_words(&rule),
                st.line()
            ));
            true
        }
        _ if quiet => false,
        Ok(st) => {
            let left = st.shear_left(&rule, goal.min_n_eff);
            log(format!(
                "paired rule ({}): {}; not yet: {}{}",
                rule_words(&rule),
                st.line(),
                st.reasons.join("; "),
                if left.is_finite() {
                    format!("; about {left:.1} s more of shear each (SE ~ window^-1/2)")
                } else {
                    String::new()
                }
            ));
            false
        }
        Err(e) => {
            log(format!("paired rule: not yet: {e}"));
            false
        }
    }
}

/// Give the branches' goals the paired rule `rule` (a goal that has that
/// rule, its precision and its yardstick, keeps its stop time).
pub(super) fn ask_pair(specs: &mut [RunSpec], rule: plateau::Paired) {
    let asked = plateau::Paired {
        stop_at: None,
        ..rule
    };
    for s in specs {
        if let Some(c) = s.until_steady.as_mut() {
            if c.paired
                .is_none_or(|p| plateau::Paired { stop_at: None, ..p } != asked)
            {
                c.paired = Some(asked);
            }
        }
    }
}

/// Where the paired rule `opts` ask for stands on the plan's branches, in
/// one line (None: they ask for none, or the branches wait).
pub fn pair_status(store: &Store, plan: &Plan, opts: &CampaignOptions) -> Option<String> {
    let rule = opts.pair_rule?;
    if plan.branches_wait {
        return None;
    }
    let mut specs: Vec<RunSpec> = plan.branches.iter().map(|(_, s)| s.clone()).collect();
    ask_pair(&mut specs, rule);
    pair_line(store, plan, &mut specs)
}

/// The paired rule of these branches' goals in one line (None: they have
/// none).
pub(super) fn pair_line(store: &Store, plan: &Plan, specs: &mut [RunSpec]) -> Option<String> {
    let mut line = None;
    let grid = plan.turn_grid;
    stop_if_paired_precise(
        store,
        &plan.case,
        grid,
        specs,
        &mut |s| line = Some(s),
        false,
    );
    line
}

/// The paired rule between turns ([`sweep::Order::on_pause`]): the
/// branches' goals as the store has them; once the rule is met, each gets
/// its stop time in the store, so that a paused branch ends where it
/// stands when it resumes and a finished one is closed there.
pub fn apply_pair_rule(store: &Store, plan: &Plan, log: &mut dyn FnMut(String)) -> Result<()> {
    let mut specs: Vec<RunSpec> = plan
        .branches
        .iter()
        .map(|(k, s)| store.spec(k).unwrap_or_else(|_| s.clone()))
        .collect();
    let stopping = specs.iter().any(|s| {
        s.until_steady
            .and_then(|c| c.paired)
            .is_some_and(|p| p.stop_at.is_some())
    });
    if plan.branches_wait || stopping {
        return Ok(());
    }
    if stop_if_paired_precise(store, &plan.case, plan.turn_grid, &mut specs, log, false) {
        for s in &specs {
            store.add(s)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::testing::ar1;
    use rayon::prelude::*;

    /// One synthetic pair, checked once a turn until the rule is met: the
    /// mean difference it stopped on (N m) and the turns (s of pair) that
    /// took, or None if it never was.
    fn stopped_difference(rule: &plateau::Paired, seed: u64, truth: f64) -> Option<(f64, f64)> {
        // Rows every 0.01 s from the branch point at 4 s, turns of 1 s (the
        // paper profile's snapshot interval), to 30 s at most. AR(1) with
        // phi = 0.6 per row: tau_int = (1 + phi) / (1 - phi) = 4 rows,
        // 0.04 s, as seed 11's branches measured (0.042 and 0.036 s); s.d.
        // 0.024 N m each, which puts the difference's SE at 3 s of pair at
        // about 14 % of `truth` (seed 11: 13.7 % over 4.11-7 s).
        let rows = 2600;
        let t: Vec<f64> = (1..=rows).map(|k| 4.0 + 0.01 * k as f64).collect();
        let s = 0.024 * (1.0 - 0.36f64).sqrt();
        let noise = |seed: u64, mean: f64| -> Vec<f64> {
            ar1(rows, 0.6, 0.0, seed)
                .into_iter()
                .map(|v| mean + s * v)
                .collect()
        };
        let dry = noise(2 * seed + 1, 0.112);
        let wet = noise(2 * seed + 2, 0.112 + truth);
        let goal = Criteria {
            precision: 0.03,
            min_n_eff: 30.0,
            paired: Some(*rule),
            ..Criteria::default()
        };
        let run = |name: &str, v: f64, x: &[f64], n: usize| RuleSeries {
            name: name.into(),
            key: name.into(),
            volume_nl: v,
            goal,
            t: t[..n].to_vec(),
            x: x[..n].to_vec(),
            end: t[n - 1],
        };
        (1..=26).find_map(|turn| {
            let n = 100 * turn;
            let series = [run("dry", 0.0, &dry, n), run("wet", 200.0, &wet, n)];
            let st = judge(&series, rule, 30.0).ok()?;
            st.met().then(|| (st.diffs[0].diff, turn as f64))
        })
    }

    /// The mean over `replicas` pairs of the stopped difference's error
    /// relative to `truth`, its Monte Carlo SE, and the mean shear the
    /// pairs ran (s).
    fn relative_bias(rule: &plateau::Paired, replicas: u64, truth: f64) -> (f64, f64, f64) {
        let e: Vec<(f64, f64)> = (0..replicas)
            .into_par_iter()
            .map(|r| stopped_difference(rule, 1000 + r, truth).expect("every pair stops"))
            .collect();
        use statrs::statistics::Statistics;
        let n = e.len() as f64;
        let rel: Vec<f64> = e.iter().map(|(d, _)| d / truth - 1.0).collect();
        let shear = e.iter().map(|(_, s)| s).mean();
        (rel.iter().mean(), rel.iter().std_dev() / n.sqrt(), shear)
    }

    /// The stop on SE / |own difference| (`--pair-yardstick own`, the rule
    /// of seeds 8 to 11) is met sooner where the running mean has
    /// fluctuated up, so the difference it stops on is biased up; the stop
    /// on the SE against a yardstick fixed before the run (the paper's b)
    /// is not, since a stationary series' mean and its SE are nearly
    /// independent. 4000 synthetic pairs of true difference 0.0234 N m (b
    /// = 40 N at 200 nl), both rules at 15 %, the fixed yardstick the
    /// truth's own slope, so that both stop after about the same shear
    /// (3.7 and 3.8 s on average). The Monte Carlo SE of the mean relative
    /// error is 0.27 % (a stopped difference's own relative error, about
    /// 17 %, over sqrt(4000)): the fixed rule must lie within 3 of them of
    /// 0 and within 1 %, the own rule above +2 % and 3 of them. Measured:
    /// +0.1 % and +3.8 %.
    #[test]
    fn a_stop_on_the_own_difference_biases_it_up_and_one_on_a_fixed_yardstick_does_not() {
        let truth = 40.0 * (200e-12f64).cbrt();
        let own = plateau::Paired {
            precision: 0.15,
            yardstick_n: None,
            stop_at: None,
        };
        let fixed = plateau::Paired {
            yardstick_n: Some(40.0),
            ..own
        };
        let (b_fixed, se_fixed, s_fixed) = relative_bias(&fixed, 4000, truth);
        let (b_own, se_own, s_own) = relative_bias(&own, 4000, truth);
        eprintln!(
            "fixed yardstick: {b_fixed:+.4} +- {se_fixed:.4} ({s_fixed:.2} s); own: {b_own:+.4} +- {se_own:.4} ({s_own:.2} s)"
        );
        assert!(
            b_fixed.abs() < 3.0 * se_fixed && b_fixed.abs() < 0.01,
            "fixed yardstick: relative bias {b_fixed:+.4} +- {se_fixed:.4}"
        );
        assert!(
            b_own > 0.02 && b_own > 3.0 * se_own,
            "own difference: relative bias {b_own:+.4} +- {se_own:.4}"
        );
    }

    #[test]
    fn the_allowed_se_is_a_fraction_of_the_yardstick_or_of_the_difference() {
        let d = crate::analysis::paired::PairedDiff {
            key: "k".into(),
            volume_nl: 200.0,
            window_s: [4.0, 7.0],
            branch_window_s: [4.0, 7.0],
            n: 300,
            of: 300,
            wet: 0.139,
            dry: 0.112,
            diff: -0.027,
            se: 0.004,
            n_eff: 50.0,
            correlation: 0.3,
            slope: 0.0,
        };
        let own = plateau::Paired {
            precision: 0.2,
            yardstick_n: None,
            stop_at: None,
        };
        assert!((allowed_se(&own, &d) - 0.2 * 0.027).abs() < 1e-15);
        let paper = plateau::Paired {
            yardstick_n: Some(33.46),
            ..own
        };
        // 200 nl = 2e-10 m^3, its cube root 5.848e-4 m: 0.2 * 33.46 N * that.
        assert!(
            (allowed_se(&paper, &d) - 3.9135e-3).abs() < 1e-6,
            "{}",
            allowed_se(&paper, &d)
        );
        assert_eq!(
            rule_words(&paper),
            "SE at most 20 % of b V_b^(1/3) at b = 33.46 N"
        );
        assert_eq!(rule_words(&own), "SE at most 20 % of the difference itself");
    }
}
