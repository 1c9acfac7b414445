//! The paired rule (`campaign --pair-precision`): a packing's wet branches
//! minus its dry continuation at common times, decided between turns; once
//! met, every branch stops where it stands.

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

impl PairState {
    /// Every wet volume's difference is precise and every run steady.
    pub fn met(&self) -> bool {
        self.reasons.is_empty()
    }

    /// Roughly how much longer (s of shear) the pair must run for the rule:
    /// the longest, over the wet volumes, of the growth of the paired
    /// window that brings the SE to the precision (SE ~ window^(-1/2)) and
    /// the effective samples to `min_n_eff` (as [`plateau::Check::shear_left`]
    /// does for one run), and of a run that is not steady yet for its own
    /// effective samples. NaN without a difference.
    pub fn shear_left(&self, precision: f64, min_n_eff: f64) -> f64 {
        self.diffs
            .iter()
            .map(|d| {
                let w = (d.window_s[1] - d.window_s[0]).max(0.0);
                let rel = d.se / d.diff.abs();
                let by_se = w * ((rel / precision).powi(2) - 1.0);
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
                    "{} nl {:.5} +- {:.5} N m ({:.1} %, n_eff {:.0}) over {:.2}-{:.2} s",
                    d.volume_nl,
                    d.diff,
                    d.se,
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

/// The paired rule (`--pair-precision`) on a packing's branches as they
/// stand in the store: each wet branch minus the dry continuation at the
/// same times ([`crate::analysis::paired`], the pool's pairing), over each
/// series up to its last time on the turn grid `grid` (steps,
/// [`shearcell::turn_grid`]: where a run pauses and the rule is checked, so
/// that a campaign killed and started again decides on the same data as
/// one that ran through). Met when every run is steady by its own
/// goal and every wet volume's mean difference has at least `min_n_eff`
/// effective samples and SE / |difference| at most `precision`. Errs while
/// a branch has no time series or there is no dry continuation.
pub fn pair_state(
    store: &Store,
    case: &Case,
    specs: &[RunSpec],
    grid: u64,
    precision: f64,
    min_n_eff: f64,
) -> std::result::Result<PairState, String> {
    use crate::analysis::paired::{paired_slope, Branch, Pairing};
    let grid = grid.max(1) as f64 * case.dt;
    let name = |s: &RunSpec| format!("{} nl [{}]", s.volume_nl, s.key());
    let mut series = Vec::new();
    for s in specs {
        let ts = shearcell::read_timeseries(&store.run_dir(s).join("timeseries.csv"))
            .map_err(|e| format!("{}: no time series yet ({e:#})", name(s)))?;
        let (first, last) = match (ts.t.first(), ts.t.last()) {
            (Some(a), Some(b)) => (*a, *b),
            _ => return Err(format!("{}: no time series yet", name(s))),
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
        series.push((ts.t[..n].to_vec(), ts.torque_full[..n].to_vec(), end));
    }
    let mut reasons = Vec::new();
    let mut windows = Vec::new();
    let mut steady_left: f64 = 0.0;
    for (s, (t, x, _)) in specs.iter().zip(&series) {
        let goal = s.until_steady.unwrap_or_default();
        match plateau::check(t, x, &goal) {
            Ok(c) => {
                if !c.steady {
                    reasons.push(format!(
                        "{} is not steady yet ({})",
                        name(s),
                        c.reasons.first().map_or("", String::as_str)
                    ));
                    let any_precision = plateau::Criteria {
                        precision: 0.999,
                        at_least: 0.0,
                        ..goal
                    };
                    steady_left = steady_left.max(c.shear_left(&any_precision));
                }
                windows.push([c.window_start, c.window_end]);
            }
            Err(e) => {
                reasons.push(format!("{}: {e}", name(s)));
                windows.push([f64::NAN, f64::NAN]);
            }
        }
    }
    let dry = specs
        .iter()
        .position(|s| s.volume_nl == 0.0)
        .ok_or("no dry continuation (0 nl) to pair with")?;
    let keys: Vec<String> = specs.iter().map(RunSpec::key).collect();
    let branches: Vec<Branch> = (0..specs.len())
        .filter(|&i| specs[i].volume_nl > 0.0)
        .map(|i| Branch {
            key: &keys[i],
            volume_nl: specs[i].volume_nl,
            window_s: windows[i],
            t: &series[i].0,
            x: &series[i].1,
        })
        .collect();
    if branches.is_empty() {
        return Err("no wet branch to pair".into());
    }
    let diffs = match paired_slope(
        "pair rule",
        "",
        &series[dry].0,
        &series[dry].1,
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
                let rel = d.se / d.diff.abs();
                if rel.is_nan() || rel > precision {
                    reasons.push(format!(
                        "{} nl: SE {:.1} % of the difference, {} % asked",
                        d.volume_nl,
                        100.0 * rel,
                        crate::units::percent(precision)
                    ));
                }
            }
        }
    }
    Ok(PairState {
        diffs,
        ends: series.iter().map(|s| s.2).collect(),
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
    match pair_state(store, case, specs, grid, rule.precision, goal.min_n_eff) {
        Ok(st) if st.met() => {
            for (s, end) in specs.iter_mut().zip(&st.ends) {
                if let Some(p) = s.until_steady.as_mut().and_then(|c| c.paired.as_mut()) {
                    p.stop_at = Some(*end);
                }
            }
            log(format!(
                "paired rule met ({} % asked): {}; every branch stops where it stands",
                crate::units::percent(rule.precision),
                st.line()
            ));
            true
        }
        _ if quiet => false,
        Ok(st) => {
            let left = st.shear_left(rule.precision, goal.min_n_eff);
            log(format!(
                "paired rule ({} % asked): {}; not yet: {}{}",
                crate::units::percent(rule.precision),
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

/// Give the branches' goals the paired rule at `precision` (a goal that
/// has it at that precision keeps its stop time).
pub(super) fn ask_pair(specs: &mut [RunSpec], precision: f64) {
    for s in specs {
        if let Some(c) = s.until_steady.as_mut() {
            if c.paired.is_none_or(|p| p.precision != precision) {
                c.paired = Some(plateau::Paired {
                    precision,
                    stop_at: None,
                });
            }
        }
    }
}

/// Where the paired rule `opts` ask for stands on the plan's branches, in
/// one line (None: they ask for none, or the branches wait).
pub fn pair_status(store: &Store, plan: &Plan, opts: &CampaignOptions) -> Option<String> {
    let precision = opts.pair_precision?;
    if plan.branches_wait {
        return None;
    }
    let mut specs: Vec<RunSpec> = plan.branches.iter().map(|(_, s)| s.clone()).collect();
    ask_pair(&mut specs, precision);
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
