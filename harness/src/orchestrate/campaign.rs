//! `wetcell campaign`: the paper's protocol as one resumable job in the run
//! store.
//!
//! 1. the prepared state (shared with sweeps: `STORE/states/`);
//! 2. a dry pre-shear from it, run until the full-cell torque is steady and
//!    precise ([`crate::analysis::plateau`]), keeping a checkpoint at every
//!    check;
//! 3. every bridge volume branched from the pre-shear's final (steady)
//!    checkpoint, as the paper switches the bridges on: pairs in contact at
//!    that moment get a bridge, the others on their next contact; each until
//!    steady and precise. The pre-shear only has to be steady (at a looser
//!    precision, `--pre-precision`); the 0 nl branch continues it bit for
//!    bit until precise;
//! 4. optionally, runs of some volumes started directly from the settled
//!    packing (`--direct`), to check that the branch shortcut reaches the
//!    same plateau;
//! 5. the report of the pre-shear and the branched runs, gated, and
//!    `campaign.json` / `campaign.md`: each run's plateau check, the
//!    shortcut comparison, and the measured and projected cost per precision.
//!
//! Every run is a store entry (key from its spec, [`crate::orchestrate::store::RunSpec`]);
//! a killed campaign started again continues each run from its last
//! checkpoint (written at every check and every `--checkpoint-every` seconds
//! of wall time), so it loses at most that much work. Native keys hold the
//! engine's physics version ([`crate::PHYSICS_VERSION`]) instead of
//! wetcell's commit, so commits that change no result continue a campaign.

use crate::analysis::plateau::{self, Criteria};
use crate::case::profiles;
use crate::case::settings::{self, Setting};
use crate::case::Case;
use crate::cell::shearcell;
use crate::files::state;
use crate::orchestrate::store::{self, RunSpec, RunState, Store};
use crate::orchestrate::sweep::{self, Failure};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Default precision: SE / mean of the torque, 2 %.
pub const DEFAULT_PRECISION: f64 = 0.02;
/// Default precision of the pre-shear (steady, 5 %).
pub const DEFAULT_PRE_PRECISION: f64 = 0.05;

/// What the campaign does.
#[derive(Clone, Debug)]
pub struct CampaignOptions {
    /// Profile name or case file.
    pub profile: String,
    /// Volumes of the sweep, m^3 (0: the pre-shear itself).
    pub volumes_m3: Vec<f64>,
    /// Volumes also run directly from the settled packing, m^3.
    pub direct_m3: Vec<f64>,
    /// The plateau rule's thresholds of the branched and direct runs.
    pub criteria: Criteria,
    /// The pre-shear's precision: it only has to reach a steady state to
    /// branch from (its precise continuation is the 0 nl branch).
    pub pre_precision: f64,
    /// Longest simulated time of any run, s.
    pub max_duration_s: f64,
    /// Cores the workers share.
    pub cores: usize,
    /// Threads of each run.
    pub threads: usize,
    /// Write snapshots.
    pub snapshots: bool,
    /// Wall-time checkpoint interval, s.
    pub checkpoint_wall_s: f64,
    /// Seconds of shear a run gets at a time while others wait for a core
    /// ([`sweep::Order::turn_s`]); None: each runs to its end.
    pub turn_s: Option<f64>,
    /// Case changes of every run (`--set`): the changed case gets its own
    /// preparation and pre-shear.
    pub set: Vec<Setting>,
    /// Contact-law changes switched on where the branches (and direct runs)
    /// start (`--branch-set`): they share the pre-shear of the case without
    /// them, as the authors' driver switches its normal damping on after
    /// filling. Dry branches of bridge-only changes are the unchanged
    /// case's own runs.
    pub branch_set: Vec<Setting>,
    /// The paired rule (`--pair-precision`): a paired campaign's dry
    /// continuation and wet branches stop together once every wet volume's
    /// mean paired difference has SE / |difference| at most this
    /// ([`pair_state`]), whatever each run's own precision. None: each
    /// run stops at its own precision.
    pub pair_precision: Option<f64>,
}

/// The campaign's runs in the store.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The case.
    pub case: Case,
    /// The prepared state.
    pub state: PathBuf,
    /// The dry pre-shear.
    pub pre: (String, RunSpec),
    /// The volumes branched from it. While the pre-shear is not done they
    /// wait ([`Plan::branches_wait`]): their branch point, and with it
    /// their key, is its end.
    pub branches: Vec<(String, RunSpec)>,
    /// The branches are not in the store yet: planned again once the
    /// pre-shear is done.
    pub branches_wait: bool,
    /// The runs started directly from the settled packing.
    pub direct: Vec<(String, RunSpec)>,
    /// The turn grid, steps ([`shearcell::turn_grid`]): the runs pause,
    /// and the paired rule decides, on its multiples.
    pub turn_grid: u64,
}

impl Plan {
    /// Every run, pre-shear first.
    pub fn all(&self) -> Vec<(String, RunSpec)> {
        let mut v = vec![self.pre.clone()];
        v.extend(self.direct.iter().cloned());
        v.extend(self.branches.iter().cloned());
        v
    }
}

fn spec_of(
    opts: &CampaignOptions,
    case: &Case,
    state_sha: &str,
    volume: f64,
    parent: Option<&str>,
    role: &str,
) -> RunSpec {
    // A branch-only change of the bridges leaves a dry run as it is.
    let settings = if role == "pre-shear"
        || (volume == 0.0 && opts.branch_set.iter().all(Setting::wet_only))
    {
        Vec::new()
    } else {
        opts.branch_set.iter().map(|s| s.to_string()).collect()
    };
    RunSpec {
        profile: opts.profile.clone(),
        case: case.spec.name.clone(),
        case_sha256: store::case_sha256(case),
        state_sha256: state_sha.to_string(),
        code: "native".into(),
        laws: "profile".into(),
        volume_nl: volume * 1e12,
        replica: 0,
        seed: 0,
        duration_s: opts.max_duration_s,
        snapshots: opts.snapshots,
        wetcell: store::physics_id(),
        code_version: shearcell::native_version(),
        parent: parent.map(str::to_string),
        parent_step: None,
        until_steady: Some(if role == "pre-shear" {
            Criteria {
                precision: opts.pre_precision.max(opts.criteria.precision),
                ..opts.criteria
            }
        } else {
            opts.criteria
        }),
        keep_checkpoints: role == "pre-shear",
        role: Some(role.to_string()),
        settings,
    }
}

/// The plan's branches that are not done (after a plan that reopened
/// some: [`plan`] binds the dry continuation and the wet branches to each
/// other's ends).
pub fn pending_branches<'a>(store: &Store, plan: &'a Plan) -> Vec<&'a (String, RunSpec)> {
    plan.branches
        .iter()
        .filter(|(k, _)| !matches!(store.status(k).map(|s| s.state), Ok(RunState::Done)))
        .collect()
}

/// The last time stamp (s) of a finished run's torque series: None while
/// it is not done or has no series.
fn finished_end(store: &Store, spec: &RunSpec) -> Option<f64> {
    let st = store.status(&spec.key()).ok()?;
    if st.state != RunState::Done {
        return None;
    }
    let ts = shearcell::read_timeseries(&store.run_dir(spec).join("timeseries.csv")).ok()?;
    ts.t.last().copied()
}

/// Add a run to the store (`write`), or, only looking, take its stored
/// spec (with the goal it was last given) where the store has it.
fn enter(store: &Store, spec: RunSpec, write: bool) -> Result<(String, RunSpec)> {
    if write {
        let key = store.add(&spec)?;
        // Not the pre-shear: the branches start from its end.
        if spec.role.as_deref() != Some("pre-shear") {
            reopen_if_not_precise(store, &key, &spec)?;
        }
        return Ok((key, spec));
    }
    let key = spec.key();
    match store.spec(&key) {
        Ok(s) => Ok((key, s)),
        Err(_) => Ok((key, spec)),
    }
}

/// A finished run whose time series, checked again with today's plateau
/// rule and its goal, is not precise (the rule got stricter since it
/// stopped: session 9 added the window-means SE) goes on from its last
/// checkpoint, up to its longest duration. Returns whether it was reopened.
pub fn reopen_if_not_precise(store: &Store, key: &str, spec: &RunSpec) -> Result<bool> {
    let Some(goal) = spec.until_steady else {
        return Ok(false);
    };
    let mut st = store.status(key)?;
    if st.state != RunState::Done {
        return Ok(false);
    }
    let dir = store.run_dir(spec);
    let Ok(ts) = shearcell::read_timeseries(&dir.join("timeseries.csv")) else {
        return Ok(false);
    };
    let Ok(c) = plateau::check(&ts.t, &ts.torque_full, &goal) else {
        return Ok(false);
    };
    let simulated = ts.t.last().copied().unwrap_or(0.0) - ts.t.first().copied().unwrap_or(0.0);
    if c.done || simulated >= spec.duration_s - 1e-9 {
        return Ok(false);
    }
    st.state = RunState::Pending;
    store.set_status(key, &st)?;
    Ok(true)
}

/// Plan the campaign in `store` (preparing the state when missing). With
/// `write`, its runs are added and given this goal (a finished run whose
/// goal changed goes on, [`Store::add`]); without, the store's runs are
/// only looked at (`--status`). Holding the store's lock with `write`,
/// runs of a session-6 store are moved to their keys of today first
/// ([`Store::rekey_goals`]).
pub fn plan(
    store: &Store,
    opts: &CampaignOptions,
    write: bool,
    log: &mut dyn FnMut(String),
) -> Result<Plan> {
    opts.criteria
        .validate()
        .map_err(|e| anyhow::anyhow!("--precision / plateau rule: {e}"))?;
    if !(opts.max_duration_s.is_finite() && opts.max_duration_s > 0.0) {
        anyhow::bail!(
            "--max-duration {}: expected a positive number of seconds",
            opts.max_duration_s
        );
    }
    let case = settings::apply(
        &profiles::load(&opts.profile)?,
        &opts.set,
        "--set",
        settings::Step::Rule,
    )?;
    // The branches' laws, checked before anything runs.
    let variant = settings::apply(
        &case,
        &opts.branch_set,
        "--branch-set",
        settings::Step::Kept,
    )?;
    shearcell::check_branchable(&case, &variant).context("--branch-set")?;
    let state_path = sweep::prepared_state(store, &case, opts.cores, log)?;
    let st = state::read(&state_path)?;
    let sha = st.hash();
    if write {
        for (old, new) in store.rekey_goals()? {
            log(format!(
                "run {old} moved to {new} (keys no longer hold a run's goal)"
            ));
        }
        for (old, new) in store.rekey_branch_points()? {
            log(format!(
                "run {old} moved to {new} (a branch's key holds its branch point)"
            ));
        }
    }
    let pre = spec_of(opts, &case, &sha, 0.0, None, "pre-shear");
    // The branches start from the pre-shear's end: once it is done, its
    // goal stays the one it was run to.
    let mut pre = pre;
    if let (Ok(old), Ok(st)) = (store.spec(&pre.key()), store.status(&pre.key())) {
        if st.state == RunState::Done && old.until_steady != pre.until_steady {
            let p = old.until_steady.unwrap_or_default();
            log(format!(
                "the pre-shear {} is done at {} % (n_eff >= {}): kept as it is, since the branches start from its end (another --pre-precision needs another --store)",
                pre.key(),
                crate::units::percent(p.precision),
                p.min_n_eff
            ));
            pre = old;
        }
    }
    let (pre_key, pre) = enter(store, pre, write)?;
    // The branch point: the pre-shear's end once it is done.
    let pre_end = match store.status(&pre_key) {
        Ok(s) if s.state == RunState::Done => Some(shearcell::last_step(&store.run_dir(&pre))?),
        _ => None,
    };
    let mut branches = Vec::new();
    // The dry point and the largest volume first (they fix T0 and b and the
    // shortcut check), then the rest from small to large.
    let mut vols = opts.volumes_m3.clone();
    vols.sort_by(f64::total_cmp);
    vols.dedup();
    if vols.len() > 2 {
        let last = vols.pop().expect("len > 2");
        vols.insert(usize::from(vols[0] == 0.0), last);
    }
    let mut specs = Vec::new();
    for &v in &vols {
        shearcell::laws_with_volume(&case, v)?;
        let mut s = spec_of(opts, &case, &sha, v, Some(&pre_key), "branch");
        s.parent_step = pre_end;
        specs.push(s);
    }
    // The dry continuation runs at least to the end of every finished wet
    // branch, so that their paired differences cover the wet windows
    // (seed 6's 200 nl branch ran on to 27 s, the dry stopped at 20 s);
    // and the wet branches run at least to the end of the finished dry
    // continuation, so that the dry shear it took for its own precision
    // pairs too (seed 8's 200 nl branch was precise at 10 s, its noisier
    // dry continuation needed some 30 s more). Both stop on the same
    // snapshot grid (one branch point), so the ends meet.
    let end_of = |wet: bool| {
        specs
            .iter()
            .filter(|s| (s.volume_nl > 0.0) == wet)
            .filter_map(|s| finished_end(store, s))
            .fold(0.0, f64::max)
    };
    let (wet_end, dry_end) = (end_of(true), end_of(false));
    let paired = specs.iter().any(|s| s.volume_nl == 0.0);
    let pair_rule = opts.pair_precision.filter(|_| paired);
    let turn_grid = shearcell::turn_grid(&case, opts.turn_s);
    if let Some(p) = pair_rule {
        // The paired rule: the runs grow together in turns and stop
        // together, so neither follows the other's end.
        ask_pair(&mut specs, p);
        if pre_end.is_some() {
            stop_if_paired_precise(store, &case, turn_grid, &mut specs, log, true);
        }
    }
    for mut s in specs {
        let follow = if pair_rule.is_some() {
            0.0
        } else if s.volume_nl == 0.0 {
            wet_end
        } else if paired {
            dry_end
        } else {
            0.0
        };
        if follow > 0.0 {
            if let Some(c) = s.until_steady.as_mut() {
                c.at_least = follow;
            }
        }
        branches.push(enter(store, s, write && pre_end.is_some())?);
    }
    let mut direct = Vec::new();
    for &v in &opts.direct_m3 {
        if v == 0.0 {
            // The pre-shear is the direct dry run.
            continue;
        }
        let s = spec_of(opts, &case, &sha, v, None, "direct");
        direct.push(enter(store, s, write)?);
    }
    Ok(Plan {
        case,
        state: state_path,
        pre: (pre_key, pre),
        branches,
        branches_wait: pre_end.is_none(),
        direct,
        turn_grid,
    })
}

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
fn stop_if_paired_precise(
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
fn ask_pair(specs: &mut [RunSpec], precision: f64) {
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
fn pair_line(store: &Store, plan: &Plan, specs: &mut [RunSpec]) -> Option<String> {
    let mut line = None;
    let grid = plan.turn_grid;
    stop_if_paired_precise(store, &plan.case, grid, specs, &mut |s| line = Some(s), false);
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

/// The latest plateau check a run wrote (`steady.json` in its directory).
pub fn latest_check(dir: &Path) -> Option<shearcell::SteadyRecord> {
    let text = std::fs::read_to_string(dir.join(shearcell::STEADY_FILE)).ok()?;
    crate::json::from_str(&text).ok()
}

/// Rough defaults for a run that has no check yet: the dry paper cell's
/// measured torque fluctuation (s.d. / mean 0.31), correlation time (0.27
/// s) and transient (2 s), from the runs in the campaign issue.
const DEFAULT_CV: f64 = 0.31;
const DEFAULT_TAU_S: f64 = 0.27;
const DEFAULT_TRANSIENT_S: f64 = 2.0;

/// Simulated time (s) a run still needs, from its latest check or the
/// defaults, and the wall seconds per simulated second it measured (if it
/// ran).
fn remaining(store: &Store, key: &str, spec: &RunSpec, fallback: (f64, f64)) -> (f64, Option<f64>) {
    let c = &spec.until_steady.unwrap_or_default();
    let dir = store.run_dir(spec);
    if matches!(store.status(key).map(|s| s.state), Ok(RunState::Done)) {
        return (0.0, None);
    }
    match latest_check(&dir) {
        Some(r) => {
            let left = r.check.shear_left(c).min(spec.duration_s - r.simulated_s);
            (left.max(0.0), Some(r.wall_per_sim_s))
        }
        None => {
            let (cv, tau) = fallback;
            let need = c.min_n_eff.max((cv / c.precision).powi(2)) * tau + DEFAULT_TRANSIENT_S;
            (need.min(spec.duration_s), None)
        }
    }
}

/// One progress line: runs done, the remaining simulated time, and the
/// campaign's remaining wall time on `cores` (pre-shear first, then the
/// branches shared out over the cores).
pub fn progress_line(store: &Store, plan: &Plan, cores: usize) -> String {
    let pre_dir = store.run_dir(&plan.pre.1);
    let fallback = latest_check(&pre_dir)
        .map(|r| (r.check.std_dev / r.check.mean.abs(), r.check.tau_int))
        .filter(|(cv, t)| cv.is_finite() && t.is_finite() && *t > 0.0)
        .unwrap_or((DEFAULT_CV, DEFAULT_TAU_S));
    let all = plan.all();
    // Under the paired rule a branch runs until the pair is precise: to
    // the common end plus the shear that takes (PairState::shear_left).
    let pair_left: Option<Vec<f64>> = plan
        .branches
        .iter()
        .find_map(|(_, s)| s.until_steady)
        .and_then(|c| c.paired.map(|p| (p.precision, c.min_n_eff)))
        .filter(|_| !plan.branches_wait)
        .and_then(|(p, m)| {
            let specs: Vec<RunSpec> = plan.branches.iter().map(|(_, s)| s.clone()).collect();
            let st = pair_state(store, &plan.case, &specs, plan.turn_grid, p, m).ok()?;
            // The pairs grow with the common end: each branch goes on to
            // that end plus what the differences need.
            let target =
                st.shear_left(p, m) + st.ends.iter().copied().fold(f64::INFINITY, f64::min);
            target
                .is_finite()
                .then(|| st.ends.iter().map(|e| (target - e).max(0.0)).collect())
        });
    let first_branch = 1 + plan.direct.len();
    let mut rates = Vec::new();
    let mut left = Vec::new();
    let mut done = 0;
    for (i, (k, s)) in all.iter().enumerate() {
        let (mut l, r) = remaining(store, k, s, fallback);
        let finished = matches!(store.status(k).map(|s| s.state), Ok(RunState::Done));
        if let Some(p) = pair_left
            .as_ref()
            .filter(|_| !finished && i >= first_branch)
        {
            l = p[i - first_branch].min(s.duration_s);
        }
        if l == 0.0 {
            done += 1;
        }
        if let Some(r) = r {
            rates.push(r);
        }
        left.push(l);
    }
    // Wall seconds per simulated second: the runs' own, else the median.
    let med = if rates.is_empty() {
        None
    } else {
        rates.sort_by(f64::total_cmp);
        Some(rates[rates.len() / 2])
    };
    let eta = med.map(|w| {
        let pre = left[0] * w;
        let rest: f64 = left[1..].iter().sum::<f64>() * w / cores.max(1) as f64;
        pre + rest
    });
    format!(
        "campaign `{}`: {done}/{} runs done or at their precision, {:.1} s of shear left (estimated from each run's measured correlation time, fluctuation and standard error{}), ETA {}",
        plan.case.spec.name,
        all.len(),
        left.iter().sum::<f64>(),
        if pair_left.is_some() {
            ", the branches' from their paired differences"
        } else {
            ""
        },
        match eta {
            Some(s) => format!("{:.1} h", s / 3600.0),
            None => "unknown until a run has measured its speed".into(),
        }
    )
}

/// Run what is left of the campaign with local workers: the pre-shear and
/// the direct runs first, each branch once the pre-shear is done.
pub fn run_local(
    store: &Store,
    plan: &Plan,
    opts: &CampaignOptions,
    every: Duration,
    log: &(dyn Fn(String) + Sync),
) -> Result<Vec<Failure>> {
    let mut all = plan.all();
    if plan.branches_wait {
        all.retain(|(_, s)| s.parent.is_none());
    }
    let todo = sweep::todo_of(store, &all, &mut |s| log(s))?;
    let pre_idx = todo.iter().position(|(k, _)| k == &plan.pre.0);
    let after: Vec<Option<usize>> = todo
        .iter()
        .map(|(_, s)| if s.parent.is_some() { pre_idx } else { None })
        .collect();
    let line = || progress_line(store, plan, opts.cores);
    let pair_rule = || {
        if let Err(e) = apply_pair_rule(store, plan, &mut |s| log(s)) {
            log(format!("paired rule: {e:#}"));
        }
    };
    // The branches under the paired rule (not the pre-shear before them,
    // which runs to its end).
    let paired = !plan.branches_wait
        && plan
            .branches
            .iter()
            .any(|(_, s)| s.until_steady.is_some_and(|c| c.paired.is_some()));
    let order = sweep::Order {
        after: &after,
        line: Some(&line),
        turn_s: opts.turn_s,
        on_pause: paired.then_some(&pair_rule as &dyn Fn()),
        behind_first: paired,
    };
    sweep::run_local_with(
        store,
        &todo,
        &plan.case,
        opts.cores,
        opts.threads,
        every,
        log,
        order,
    )
}

/// One run's result in `campaign.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunResult {
    /// Store key.
    pub key: String,
    /// `pre-shear`, `branch` or `direct`.
    pub role: String,
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Store state (`done`, `running`, ...).
    pub state: String,
    /// Simulated time at its end (or so far), s.
    pub simulated_s: f64,
    /// Its start (the branch time for a branch), s.
    pub start_s: f64,
    /// Wall seconds per simulated second (1 thread).
    pub wall_per_sim_s: f64,
    /// CPU seconds of its threads per simulated second (its cost in core
    /// seconds, not inflated by other work on the cores); absent for runs
    /// recorded before it was measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_per_sim_s: Option<f64>,
    /// The latest plateau check.
    pub check: Option<plateau::Check>,
    /// Contact-law settings switched on at its start (`--branch-set`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub settings: Vec<String>,
}

impl RunResult {
    /// Core seconds per simulated second: the CPU time of its threads
    /// where measured, else (runs of before) the wall time, which counts
    /// the waits for a core shared with other work too.
    pub fn core_per_sim_s(&self) -> f64 {
        self.cpu_per_sim_s.unwrap_or(self.wall_per_sim_s)
    }
}

/// The branch shortcut against a direct run of the same volume.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Shortcut {
    /// Volume, nl.
    pub volume_nl: f64,
    /// Branched run: mean, SE (N m), transient length (s after its start).
    pub branched: Option<(f64, f64, f64)>,
    /// Direct run from the settled packing: mean, SE, transient (s).
    pub direct: Option<(f64, f64, f64)>,
    /// |difference| / combined SE.
    pub z: Option<f64>,
    /// Agree within two combined standard errors.
    pub agree: Option<bool>,
    /// |difference| / combined SE with each run's SE the larger of its
    /// reported SE and the SE from the spread of its independent window
    /// means (correlations longer than the estimators see show here).
    #[serde(default)]
    pub z_windows: Option<f64>,
}

/// Cost of the campaign at one precision.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Cost {
    /// SE / mean asked.
    pub precision: f64,
    /// Simulated seconds of the whole campaign.
    pub simulated_s: f64,
    /// Hours on this machine's cores (pre-shear, then the branches shared
    /// out over the cores).
    pub hours_here: f64,
    /// Hours on a Slurm cluster with a core per run (pre-shear, then all
    /// branches at once).
    pub hours_slurm: f64,
}

/// `campaign.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// Case.
    pub case: String,
    /// The store.
    pub store: String,
    /// The plateau rule's thresholds.
    pub criteria: Criteria,
    /// Each run.
    pub runs: Vec<RunResult>,
    /// The shortcut check per direct volume.
    pub shortcut: Vec<Shortcut>,
    /// Measured (so far) and projected cost per precision.
    pub cost: Vec<Cost>,
    /// How the cost was projected.
    pub cost_basis: String,
    /// The case's cell is the paper's ([`crate::report::is_paper_cell`]);
    /// absent in campaign.json files of before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paper_cell: Option<bool>,
    /// Where the branches' paired rule (`--pair-precision`) stands, in one
    /// line; absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paired_rule: Option<String>,
}

fn result_of(store: &Store, key: &str, spec: &RunSpec) -> RunResult {
    let dir = store.run_dir(spec);
    let rec = latest_check(&dir);
    let state = store
        .status(key)
        .map(|s| match s.state {
            RunState::Done => "done".to_string(),
            RunState::Pending => "pending".into(),
            RunState::Running { .. } => "running".into(),
            RunState::Failed { reason } => format!("failed: {reason}"),
            RunState::Paused { at_s } => format!("paused at {at_s:.3} s"),
        })
        .unwrap_or_else(|e| format!("unreadable: {e:#}"));
    RunResult {
        key: key.to_string(),
        role: spec.role.clone().unwrap_or_default(),
        volume_nl: spec.volume_nl,
        state,
        simulated_s: rec.as_ref().map(|r| r.simulated_s).unwrap_or(0.0),
        start_s: rec.as_ref().map(|r| r.start_s).unwrap_or(0.0),
        wall_per_sim_s: rec.as_ref().map(|r| r.wall_per_sim_s).unwrap_or(f64::NAN),
        cpu_per_sim_s: rec.as_ref().and_then(|r| r.cpu_per_sim_s),
        // The check redone on the time series as it stands now (the run's
        // own `steady.json` is as of its last snapshot interval).
        check: shearcell::read_timeseries(&dir.join("timeseries.csv"))
            .ok()
            .and_then(|ts| {
                plateau::check(
                    &ts.t,
                    &ts.torque_full,
                    &spec.until_steady.unwrap_or_default(),
                )
                .ok()
            })
            .or(rec.map(|r| r.check)),
        settings: spec.settings.clone(),
    }
}

/// Summarise the campaign as it stands (also while it runs).
pub fn summary(store: &Store, plan: &Plan, cores: usize) -> Summary {
    let c = plan
        .branches
        .first()
        .and_then(|b| b.1.until_steady)
        .or(plan.pre.1.until_steady)
        .unwrap_or_default();
    let runs: Vec<RunResult> = plan
        .all()
        .iter()
        .map(|(k, s)| result_of(store, k, s))
        .collect();
    let stat = |r: &RunResult| {
        r.check
            .as_ref()
            .map(|c| (c.mean, c.se, c.window_start - r.start_s))
    };
    let se_max = |r: &RunResult| {
        r.check.as_ref().map(|c| {
            if c.se_windows.is_finite() {
                c.se.max(c.se_windows)
            } else {
                c.se
            }
        })
    };
    let mut shortcut = Vec::new();
    let mut direct_vols: Vec<f64> = vec![0.0];
    direct_vols.extend(plan.direct.iter().map(|d| d.1.volume_nl));
    for v in direct_vols {
        // Dry: the pre-shear is the direct run, and the 0 nl branch its
        // continuation (the same trajectory): their plateaus are compared
        // all the same, the pre-shear's at its looser precision.
        let b = runs.iter().find(|r| r.role == "branch" && r.volume_nl == v);
        let d = if v == 0.0 {
            runs.iter().find(|r| r.role == "pre-shear")
        } else {
            runs.iter().find(|r| r.role == "direct" && r.volume_nl == v)
        };
        let (bw, dw) = (b.and_then(se_max), d.and_then(se_max));
        let (b, d) = (b.and_then(stat), d.and_then(stat));
        let z = match (b, d) {
            (Some(b), Some(d)) => Some((b.0 - d.0).abs() / (b.1 * b.1 + d.1 * d.1).sqrt()),
            _ => None,
        };
        let z_windows = match (b, d, bw, dw) {
            (Some(b), Some(d), Some(eb), Some(ed)) => {
                Some((b.0 - d.0).abs() / (eb * eb + ed * ed).sqrt())
            }
            _ => None,
        };
        shortcut.push(Shortcut {
            volume_nl: v,
            branched: b,
            direct: d,
            z,
            agree: z.map(|z| z <= 2.0),
            z_windows,
        });
    }
    // Cost: each run's needed window at precision P from its measured
    // fluctuation and correlation time (the pre-shear's for runs without a
    // check), plus its measured transient, times the measured wall per
    // simulated second.
    let pre = &runs[0];
    let (cv0, tau0, tr0) = pre
        .check
        .as_ref()
        .map(|c| {
            (
                c.std_dev / c.mean.abs(),
                c.tau_int,
                c.window_start - pre.start_s,
            )
        })
        .unwrap_or((DEFAULT_CV, DEFAULT_TAU_S, DEFAULT_TRANSIENT_S));
    // Core seconds per simulated second: the CPU time where the runs
    // measured it (the cost on cores of their own), else the wall time.
    let cpu_known = runs.iter().any(|r| r.cpu_per_sim_s.is_some());
    let mut w: Vec<f64> = runs
        .iter()
        .map(|r| {
            if cpu_known {
                r.cpu_per_sim_s.unwrap_or(f64::NAN)
            } else {
                r.wall_per_sim_s
            }
        })
        .filter(|w| w.is_finite())
        .collect();
    w.sort_by(f64::total_cmp);
    let wps = w.get(w.len() / 2).copied().unwrap_or(f64::NAN);
    let per = if cpu_known {
        "CPU s per simulated s (median of the runs that measured it, 1 thread each: hours on cores of their own)"
    } else {
        "wall s per simulated s (median of the runs, 1 thread each, with whatever else ran on the cores)"
    };
    let mut cost = Vec::new();
    for p in [0.01, 0.02, 0.03] {
        let need = |r: &RunResult| -> f64 {
            let (cv, tau, tr) = r
                .check
                .as_ref()
                .map(|c| {
                    (
                        c.std_dev / c.mean.abs(),
                        c.tau_int,
                        c.window_start - r.start_s,
                    )
                })
                .unwrap_or((cv0, tau0, tr0));
            c.min_n_eff.max((cv / p).powi(2)) * tau + tr.max(0.0)
        };
        let pre_t = need(pre);
        let rest: Vec<f64> = runs
            .iter()
            .filter(|r| r.role == "branch")
            .map(need)
            .collect();
        let total = pre_t + rest.iter().sum::<f64>();
        let longest = rest.iter().copied().fold(0.0, f64::max);
        cost.push(Cost {
            precision: p,
            simulated_s: total,
            hours_here: (pre_t + rest.iter().sum::<f64>() / cores.max(1) as f64) * wps / 3600.0,
            hours_slurm: (pre_t + longest) * wps / 3600.0,
        });
    }
    Summary {
        case: plan.case.spec.name.clone(),
        store: store.root.display().to_string(),
        criteria: c,
        runs,
        shortcut,
        cost,
        cost_basis: format!(
            "needed window max(min_n_eff, (s/(P mean))^2) tau_int plus the measured transient, per run from its own latest check (runs without one: the pre-shear's, else s/mean {DEFAULT_CV}, tau {DEFAULT_TAU_S} s, transient {DEFAULT_TRANSIENT_S} s); {wps:.0} {per}, {cores} runs at once here; Slurm: one core per run, all branches at once after the pre-shear"
        ),
        paper_cell: shearcell::CellInfo::of(&plan.case)
            .ok()
            .map(|c| crate::report::is_paper_cell(&c, true)),
        paired_rule: if plan.branches_wait {
            None
        } else {
            let mut specs: Vec<RunSpec> = plan.branches.iter().map(|(_, s)| s.clone()).collect();
            pair_line(store, plan, &mut specs)
        },
    }
}

fn settings_note(s: &[String]) -> String {
    if s.is_empty() {
        String::new()
    } else {
        format!(" with {}", s.join(", "))
    }
}

/// `campaign.md`: the runs, the shortcut and the cost.
pub fn markdown(s: &Summary, command: &str) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(o, "# Campaign `{}`\n", s.case);
    let _ = writeln!(o, "Made by `{command}` (store `{}`).\n", s.store);
    let _ = writeln!(
        o,
        "Plateau rule (`harness/src/analysis/plateau.rs`): MSER-5 start, SE = max(block SE, s sqrt(tau_int/n), SE of the means of 3 to 8 windows of at least 5 tau_int), n_eff >= {}, |trend| < {} SE, SE/mean <= {} %.\n",
        s.criteria.min_n_eff,
        s.criteria.trend_z,
        crate::units::percent(s.criteria.precision)
    );
    let _ = writeln!(o, "| run | V_b [nl] | state | start [s] | simulated [s] | window [s] | torque [N m] | SE [N m] | SE/mean | SE from k window means (k) | n_eff | tau_int [s] | s.d./mean | trend z | steady | precise | wall s per simulated s | CPU s per simulated s |");
    let _ = writeln!(
        o,
        "|---|---:|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---:|---:|"
    );
    for r in &s.runs {
        match &r.check {
            Some(c) => {
                let _ = writeln!(
                    o,
                    "| {} `{}`{} | {} | {} | {:.2} | {:.2} | {:.2}-{:.2} | {:.5} | {:.5} | {:.2} % | {} | {:.1} | {:.3} | {:.2} | {:.2} | {} | {} | {:.0} | {} |",
                    r.role,
                    &r.key[..8.min(r.key.len())],
                    settings_note(&r.settings),
                    r.volume_nl,
                    r.state,
                    r.start_s,
                    r.simulated_s,
                    c.window_start,
                    c.window_end,
                    c.mean,
                    c.se,
                    100.0 * c.rel_se,
                    if c.n_windows > 0 {
                        format!("{:.5} ({})", c.se_windows, c.n_windows)
                    } else {
                        "-".into()
                    },
                    c.n_eff,
                    c.tau_int,
                    c.std_dev / c.mean.abs(),
                    c.trend_z,
                    if c.steady { "yes" } else { "no" },
                    if c.precise { "yes" } else { "no" },
                    r.wall_per_sim_s,
                    r.cpu_per_sim_s.map_or("-".into(), |x| format!("{x:.0}"))
                );
            }
            None => {
                let _ = writeln!(
                    o,
                    "| {} `{}`{} | {} | {} | | | | | | | | | | | | | | | |",
                    r.role,
                    &r.key[..8.min(r.key.len())],
                    settings_note(&r.settings),
                    r.volume_nl,
                    r.state
                );
            }
        }
    }
    if let Some(l) = &s.paired_rule {
        let _ = writeln!(
            o,
            "\nThe branches stop on their paired differences, not on their own precision (`--pair-precision`): {l}."
        );
    }
    let _ = writeln!(o, "\nWhy not yet precise (latest check):\n");
    for r in &s.runs {
        if let Some(c) = &r.check {
            if !c.precise {
                let _ = writeln!(
                    o,
                    "- {} {} nl: {}",
                    r.role,
                    r.volume_nl,
                    c.reasons.join("; ")
                );
            }
        }
    }
    let _ = writeln!(o, "\n## Branched against direct\n");
    let _ = writeln!(o, "| V_b [nl] | branched: torque +- SE [N m], transient [s] | direct: torque +- SE, transient | z | within 2 SE | z, each SE at least that of its window means |");
    let _ = writeln!(o, "|---:|---|---|---:|---|---:|");
    let f = |x: &Option<(f64, f64, f64)>| match x {
        Some((m, e, t)) => format!("{m:.5} +- {e:.5}, {t:.2}"),
        None => "-".into(),
    };
    for c in &s.shortcut {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {} |",
            c.volume_nl,
            f(&c.branched),
            f(&c.direct),
            c.z.map(|z| format!("{z:.2}")).unwrap_or("-".into()),
            c.agree
                .map(|a| if a { "yes" } else { "no" }.to_string())
                .unwrap_or("-".into()),
            c.z_windows.map(|z| format!("{z:.2}")).unwrap_or("-".into())
        );
    }
    let _ = writeln!(o, "\n## Cost per precision\n");
    let _ = writeln!(
        o,
        "| precision | simulated [s] | hours here | hours on Slurm (a core per run) |"
    );
    let _ = writeln!(o, "|---:|---:|---:|---:|");
    for c in &s.cost {
        let _ = writeln!(
            o,
            "| {:.0} % | {:.0} | {:.1} | {:.1} |",
            100.0 * c.precision,
            c.simulated_s,
            c.hours_here,
            c.hours_slurm
        );
    }
    let _ = writeln!(o, "\n{}", s.cost_basis);
    o
}

/// The file name of a run's time series in a campaign's `timeseries/`.
pub fn timeseries_name(role: &str, volume_nl: f64) -> String {
    format!("{role}-{volume_nl}nl.csv")
}

/// A campaign's runs with their time series as [`write()`] left them
/// (`campaign.json` beside `timeseries/`); runs without a series are left
/// out.
pub fn read_with_series(path: &Path) -> Result<(Summary, Vec<(usize, shearcell::TimeSeries)>)> {
    let s = read_summary(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut v = Vec::new();
    for (k, r) in s.runs.iter().enumerate() {
        let p = dir
            .join("timeseries")
            .join(timeseries_name(&r.role, r.volume_nl));
        if p.exists() {
            v.push((k, shearcell::read_timeseries(&p)?));
        }
    }
    Ok((s, v))
}

/// Write `campaign.json` and `campaign.md` into `out`, and each run's torque
/// time series (`timeseries/<role>-<V>nl.csv`, the run's own rows).
pub fn write(out: &Path, store: &Store, plan: &Plan, s: &Summary, command: &str) -> Result<()> {
    std::fs::create_dir_all(out.join("timeseries"))
        .with_context(|| format!("cannot create {}", out.display()))?;
    crate::files::output::write_atomic(
        &out.join("campaign.json"),
        serde_json::to_string_pretty(s)?.as_bytes(),
    )?;
    crate::files::output::write_atomic(&out.join("campaign.md"), markdown(s, command).as_bytes())?;
    for (_, spec) in plan.all() {
        let src = store.run_dir(&spec).join("timeseries.csv");
        if src.exists() {
            let name = timeseries_name(spec.role.as_deref().unwrap_or_default(), spec.volume_nl);
            let text =
                std::fs::read(&src).with_context(|| format!("cannot read {}", src.display()))?;
            crate::files::output::write_atomic(&out.join("timeseries").join(name), &text)?;
        }
    }
    Ok(())
}

/// The run directories of the report: the branches (0 nl: the dry point),
/// those that are done.
pub fn report_dirs(store: &Store, plan: &Plan) -> Result<Vec<PathBuf>> {
    let mut v = Vec::new();
    for (k, s) in &plan.branches {
        // A branch not yet in the store (its pre-shear still running) is
        // not done; `campaign --status` reads such a store.
        if matches!(store.status(k).map(|s| s.state), Ok(RunState::Done)) {
            v.push(store.run_dir(s));
        }
    }
    Ok(v)
}

/// A `campaign.json` written by [`write()`].
pub fn read_summary(path: &Path) -> Result<Summary> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    crate::json::from_str(&text)
        .with_context(|| format!("{}: not a campaign.json of this wetcell", path.display()))
}

/// A campaign's branched runs with a plateau check, as one arm of a
/// screening table ([`crate::analysis::effects`]).
pub fn arm(name: &str, s: &Summary) -> crate::analysis::effects::Arm {
    use crate::analysis::effects::{Arm, Point};
    Arm {
        name: name.to_string(),
        points: s
            .runs
            .iter()
            .filter(|r| r.role == "branch")
            .filter_map(|r| {
                let c = r.check.as_ref()?;
                Some(Point {
                    key: r.key.clone(),
                    volume_nl: r.volume_nl,
                    torque_nm: c.mean,
                    se_nm: c.se,
                    rel_sd: c.std_dev / c.mean.abs(),
                    tau_int_s: c.tau_int,
                    window_s: c.window_end - c.window_start,
                    precise: c.precise,
                })
            })
            .collect(),
    }
}

/// `wetcell effects`: the screening table of `variants` (name, the path
/// of its `campaign.json`) against `base`, written as `effects.md` and
/// `effects.json` into `out`; returns the Markdown.
pub fn write_effects(
    base: (&str, &Path),
    variants: &[(String, PathBuf)],
    out: &Path,
    command: &str,
) -> Result<String> {
    use crate::analysis::effects;
    let b = arm(base.0, &read_summary(base.1)?);
    let mut vs = Vec::new();
    for (n, p) in variants {
        vs.push(arm(n, &read_summary(p)?));
    }
    let e = effects::effects(&b, &vs);
    let md = format!(
        "# Effects of the settings\n\nMade by `{command}`.\n\n{}",
        effects::markdown(&e)
    );
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    crate::files::output::write_atomic(&out.join("effects.md"), md.as_bytes())?;
    crate::files::output::write_atomic(
        &out.join("effects.json"),
        serde_json::to_string_pretty(&e)?.as_bytes(),
    )?;
    Ok(md)
}

/// A campaign's dry trajectory: the pre-shear and its 0 nl continuation
/// joined (the branch continues it bit for bit from its end), or one of
/// them alone.
enum Dry {
    Joined {
        t: Vec<f64>,
        x: Vec<f64>,
        pre: usize,
        branch: usize,
    },
    One {
        run: usize,
        t: Vec<f64>,
        x: Vec<f64>,
    },
}

fn dry_trajectory(s: &Summary, series: &[(usize, shearcell::TimeSeries)]) -> Option<Dry> {
    let of = |role: &str| {
        s.runs
            .iter()
            .position(|r| r.role == role && r.volume_nl == 0.0)
            .and_then(|k| series.iter().find(|(i, _)| *i == k).map(|(_, t)| (k, t)))
    };
    match (of("pre-shear"), of("branch")) {
        (Some((kp, tp)), Some((kb, tb)))
            if (s.runs[kb].start_s - s.runs[kp].simulated_s).abs() < 1e-6 =>
        {
            let end = tp.t.last().copied().unwrap_or(f64::NEG_INFINITY);
            let (mut t, mut x) = (tp.t.clone(), tp.torque_full.clone());
            for (ti, xi) in tb.t.iter().zip(&tb.torque_full) {
                if *ti > end {
                    t.push(*ti);
                    x.push(*xi);
                }
            }
            Some(Dry::Joined {
                t,
                x,
                pre: kp,
                branch: kb,
            })
        }
        (_, Some((kb, tb))) => Some(Dry::One {
            run: kb,
            t: tb.t.clone(),
            x: tb.torque_full.clone(),
        }),
        (Some((kp, tp)), None) => Some(Dry::One {
            run: kp,
            t: tp.t.clone(),
            x: tp.torque_full.clone(),
        }),
        (None, None) => None,
    }
}

/// The paired slope of a campaign's packing ([`crate::analysis::paired`]):
/// its steady wet branches (from `samples`, this campaign's) against its
/// dry trajectory at the same times; why it has none otherwise.
fn paired_slope_of(
    name: &str,
    s: &Summary,
    series: &[(usize, shearcell::TimeSeries)],
    dry: Option<&Dry>,
    samples: &[crate::analysis::pool::Sample],
) -> std::result::Result<crate::analysis::paired::PairedSlope, String> {
    use crate::analysis::paired::{paired_slope, Branch, Pairing};
    let (t, x) = match dry {
        Some(Dry::Joined { t, x, .. }) | Some(Dry::One { t, x, .. }) => (t, x),
        None => return Err(format!("{name}: no dry trajectory")),
    };
    let mut branches = Vec::new();
    for smp in samples
        .iter()
        .filter(|m| m.steady && m.volume_nl > 0.0 && m.runs == "branch")
    {
        let Some(k) = s.runs.iter().position(|r| smp.keys.contains(&r.key)) else {
            continue;
        };
        let Some((_, ts)) = series.iter().find(|(i, _)| *i == k) else {
            continue;
        };
        branches.push((smp, ts));
    }
    if branches.is_empty() {
        return Err(format!("{name}: no steady wet branch"));
    }
    let packing = samples
        .first()
        .map(|m| m.packing.clone())
        .unwrap_or_default();
    let bs: Vec<Branch> = branches
        .iter()
        .map(|(m, ts)| Branch {
            key: &m.keys[0],
            volume_nl: m.volume_nl,
            window_s: m.window_s,
            t: &ts.t,
            x: &ts.torque_full,
        })
        .collect();
    paired_slope(name, &packing, t, x, &bs, Pairing::torque())
}

/// A campaign read for the pool ([`pool_campaign`]).
pub struct PoolCampaign {
    /// Its steady torques as samples.
    pub samples: Vec<crate::analysis::pool::Sample>,
    /// Its packing's paired slope, or why it has none.
    pub paired: std::result::Result<crate::analysis::paired::PairedSlope, String>,
    /// Whether its cell is the paper's (None: recorded before that field).
    pub paper_cell: Option<bool>,
    /// Its band cohesions, from the report beside its `campaign.json`, or
    /// why it has none.
    pub cohesion: std::result::Result<Cohesion, String>,
}

/// A campaign's band fits as samples of the cohesion pool
/// ([`crate::analysis::pool::Quantity::cohesion`]), from its report
/// (`report/summary.json` beside `campaign.json`, which `campaign` writes
/// once two branches are done).
pub struct Cohesion {
    /// One sample per run of the report that is a run of a torque sample:
    /// c and its SE from the band fit over the run's own steady window, the
    /// time blocks as n_eff, the torque sample's packing, steadiness and
    /// core time. The dry one is the 0 nl branch (the pre-shear is not in
    /// the report).
    pub samples: Vec<crate::analysis::pool::Sample>,
    /// The same runs' band fits, for mu.
    pub bands: Vec<crate::report::BandResult>,
    /// The packing's paired slope a: each wet run's snapshot fits minus
    /// the dry run's at the same snapshot times
    /// ([`crate::analysis::paired::Pairing::snapshots`]), or why none.
    pub paired: std::result::Result<crate::analysis::paired::PairedSlope, String>,
}

/// See [`Cohesion`]; `torque` are the campaign's torque samples.
fn cohesion_of(
    name: &str,
    path: &Path,
    torque: &[crate::analysis::pool::Sample],
) -> std::result::Result<Cohesion, String> {
    let rp = path
        .parent()
        .unwrap_or(Path::new("."))
        .join("report")
        .join("summary.json");
    let text = std::fs::read_to_string(&rp)
        .map_err(|e| format!("{name}: no report ({}: {e})", rp.display()))?;
    let r: crate::report::Report = crate::json::from_str(&text).map_err(|e| {
        format!(
            "{name}: {}: not a report summary of this wetcell: {e}",
            rp.display()
        )
    })?;
    let (mut samples, mut bands, mut without) = (Vec::new(), Vec::new(), Vec::new());
    for run in &r.runs {
        // A store's run directory is runs/<key>/<name>.
        let key = run
            .dir
            .parent()
            .and_then(|p| p.file_name())
            .map(|k| k.to_string_lossy().to_string())
            .unwrap_or_default();
        let Some(t) = torque.iter().find(|t| t.keys.contains(&key)) else {
            continue;
        };
        let Some(b) = &run.band else {
            without.push(format!(
                "{} nl: {}",
                run.volume_nl,
                run.band_error.as_deref().unwrap_or("no band fit")
            ));
            continue;
        };
        samples.push(crate::analysis::pool::Sample {
            replica: name.to_string(),
            // The dry torque sample joins the pre-shear and its 0 nl
            // continuation (keys in that order); a band fit is one run's.
            runs: match t.keys.iter().position(|k| *k == key) {
                Some(0) if t.keys.len() > 1 => "pre-shear".into(),
                Some(_) if t.keys.len() > 1 => "branch 0 nl".into(),
                _ => t.runs.clone(),
            },
            keys: vec![key],
            packing: t.packing.clone(),
            volume_nl: run.volume_nl,
            value: b.c_pa,
            se: b.se_c_pa,
            n_eff: b.time_blocks.max(2) as f64,
            window_s: [run.torque.window_start_s, run.torque.window_end_s],
            steady: t.steady && b.se_c_pa > 0.0,
            core_s: t.core_s,
        });
        bands.push(b.clone());
    }
    let paired = cohesion_pairs(name, &samples, &bands);
    if samples.is_empty() {
        return Err(format!(
            "{name}: its report ({}) has no band fit of its runs{}",
            rp.display(),
            if without.is_empty() {
                String::new()
            } else {
                format!(" ({})", without.join("; "))
            }
        ));
    }
    Ok(Cohesion {
        samples,
        bands,
        paired,
    })
}

/// The paired cohesion slope of a campaign's packing from its runs' snapshot
/// fits: the dry run (0 nl) against each steady wet run at the same times.
fn cohesion_pairs(
    name: &str,
    samples: &[crate::analysis::pool::Sample],
    bands: &[crate::report::BandResult],
) -> std::result::Result<crate::analysis::paired::PairedSlope, String> {
    use crate::analysis::paired::{paired_slope, Branch, Pairing};
    let series = |b: &crate::report::BandResult| -> (Vec<f64>, Vec<f64>) {
        b.snapshot_fits.iter().map(|f| (f.t_s, f.c_pa)).unzip()
    };
    let Some(k) = samples.iter().position(|s| s.volume_nl == 0.0) else {
        return Err(format!("{name}: no dry run in its report"));
    };
    let (dt, dx) = series(&bands[k]);
    if dt.is_empty() {
        return Err(format!(
            "{name}: its report has no snapshot fits (a report of before they were written)"
        ));
    }
    // (sample index, its snapshot times, its c).
    type Wet = (usize, Vec<f64>, Vec<f64>);
    let wet: Vec<Wet> = samples
        .iter()
        .enumerate()
        .filter(|(_, s)| s.volume_nl > 0.0 && s.steady)
        .map(|(i, _)| {
            let (t, x) = series(&bands[i]);
            (i, t, x)
        })
        .collect();
    let bs: Vec<Branch> = wet
        .iter()
        .map(|(i, t, x)| Branch {
            key: &samples[*i].keys[0],
            volume_nl: samples[*i].volume_nl,
            window_s: samples[*i].window_s,
            t,
            x,
        })
        .collect();
    if bs.is_empty() {
        return Err(format!("{name}: no steady wet run in its report"));
    }
    paired_slope(
        name,
        &samples[k].packing,
        &dt,
        &dx,
        &bs,
        Pairing::snapshots(),
    )
}

/// A campaign's steady torques as samples of a pool
/// ([`crate::analysis::pool`]), from its `campaign.json` and time series
/// (today's plateau rule, the campaign's thresholds). The dry sample is
/// the pre-shear and its continuation, the 0 nl branch, as one trajectory
/// (the branch continues it bit for bit from its end); each wet branch is
/// a sample of its own. Direct runs (from rest, another protocol) are left
/// out. With them, the packing's paired slope and whether the cell is the
/// paper's; the campaign is read once.
pub fn pool_campaign(name: &str, path: &Path) -> Result<PoolCampaign> {
    use crate::analysis::pool::Sample;
    let (s, series) = read_with_series(path)?;
    let cost = |r: &RunResult| (r.simulated_s - r.start_s).max(0.0) * r.core_per_sim_s();
    // The packing: the pre-shear every branch of the campaign starts from.
    let packing = s
        .runs
        .iter()
        .find(|r| r.role == "pre-shear")
        .map(|r| r.key.clone())
        .unwrap_or_default();
    let mut out = Vec::new();
    let mut push = |runs: String,
                    keys: Vec<String>,
                    r: &RunResult,
                    t: &[f64],
                    x: &[f64],
                    core_s: f64|
     -> Result<()> {
        let core_s = if core_s.is_finite() { core_s } else { 0.0 };
        // A run with too few samples for the plateau rule (a branch that has
        // only begun) is listed as not steady, with the reason, and left out
        // of the fit; it does not stop the pool.
        let (runs, torque_nm, se_nm, n_eff, window_s, steady) =
            match plateau::check(t, x, &s.criteria) {
                Ok(c) => (
                    runs,
                    c.mean,
                    c.se,
                    c.n_eff,
                    [c.window_start, c.window_end],
                    c.steady,
                ),
                Err(e) => (
                    format!("{runs} (no check: {e})"),
                    f64::NAN,
                    f64::NAN,
                    0.0,
                    [f64::NAN, f64::NAN],
                    false,
                ),
            };
        out.push(Sample {
            replica: name.to_string(),
            runs,
            keys,
            packing: packing.clone(),
            volume_nl: r.volume_nl,
            value: torque_nm,
            se: se_nm,
            n_eff,
            window_s,
            steady,
            core_s,
        });
        Ok(())
    };
    let dry = dry_trajectory(&s, &series);
    match &dry {
        Some(Dry::Joined { t, x, pre, branch }) => {
            let core = cost(&s.runs[*pre]) + cost(&s.runs[*branch]);
            let keys = vec![s.runs[*pre].key.clone(), s.runs[*branch].key.clone()];
            push(
                "pre-shear + branch 0 nl".into(),
                keys,
                &s.runs[*branch],
                t,
                x,
                core,
            )?;
        }
        Some(Dry::One { run, t, x }) => push(
            if s.runs[*run].role == "pre-shear" {
                "pre-shear"
            } else {
                "branch"
            }
            .into(),
            vec![s.runs[*run].key.clone()],
            &s.runs[*run],
            t,
            x,
            cost(&s.runs[*run]),
        )?,
        None => {}
    }
    for (k, t) in &series {
        let r = &s.runs[*k];
        if r.role == "branch" && r.volume_nl != 0.0 {
            push(
                "branch".into(),
                vec![r.key.clone()],
                r,
                &t.t,
                &t.torque_full,
                cost(r),
            )?;
        }
    }
    let paired = paired_slope_of(name, &s, &series, dry.as_ref(), &out);
    let cohesion = cohesion_of(name, path, &out);
    Ok(PoolCampaign {
        samples: out,
        paired,
        paper_cell: s.paper_cell,
        cohesion,
    })
}

/// Pool campaigns of one setting (`NAME`, path of each `campaign.json`) and
/// compare T0, b and b' with the paper: `pool.md` and `pool.json` in
/// `out`. Returns the Markdown.
pub fn write_pool(campaigns: &[(String, PathBuf)], out: &Path, command: &str) -> Result<String> {
    use crate::analysis::pool::{self, Target};
    let mut samples = Vec::new();
    let mut unrecorded = Vec::new();
    let mut shared = Vec::new();
    let mut paired = Vec::new();
    let mut no_pairs = Vec::new();
    let (mut c_samples, mut bands, mut no_cohesion) = (Vec::new(), Vec::new(), Vec::new());
    let (mut c_paired, mut c_no_pairs) = (Vec::new(), Vec::new());
    for (n, p) in campaigns {
        let c = pool_campaign(n, p)?;
        match c.cohesion {
            Ok(co) => {
                let packing = co
                    .samples
                    .first()
                    .map(|m| m.packing.clone())
                    .unwrap_or_default();
                match co.paired {
                    Ok(q)
                        if !c_paired
                            .iter()
                            .any(|p: &crate::analysis::paired::PairedSlope| {
                                p.packing == packing
                            }) =>
                    {
                        c_paired.push(q)
                    }
                    Ok(_) => c_no_pairs.push(format!("{n}: its packing's pairs entered already")),
                    Err(why) => c_no_pairs.push(why),
                }
                for (x, b) in co.samples.into_iter().zip(co.bands) {
                    // A run an earlier campaign brought enters once.
                    if !c_samples
                        .iter()
                        .any(|s: &pool::Sample| s.keys.iter().any(|k| x.keys.contains(k)))
                    {
                        bands.push(b);
                        c_samples.push(x);
                    }
                }
            }
            Err(why) => no_cohesion.push(why),
        }
        match c.paper_cell {
            Some(false) => anyhow::bail!(
                "--campaign {n}={}: its cell is not the paper's (R_i, R_o, R_s or the contact angle differ from reference/paper.toml); nothing to compare with the paper",
                p.display()
            ),
            Some(true) => {}
            None => unrecorded.push(n.clone()),
        }
        let mine = c.samples;
        let packing = mine.first().map(|m| m.packing.clone()).unwrap_or_default();
        if paired
            .iter()
            .any(|q: &crate::analysis::paired::PairedSlope| q.packing == packing)
        {
            no_pairs.push(format!("{n}: its packing's pairs entered already"));
        } else {
            match c.paired {
                Ok(q) => paired.push(q),
                Err(why) => no_pairs.push(why),
            }
        }
        for x in mine {
            // A run an earlier campaign brought already (one pre-shear in
            // two campaigns of a store) enters once.
            match samples.iter().find(|s: &&crate::analysis::pool::Sample| {
                s.keys.iter().any(|k| x.keys.contains(k))
            }) {
                Some(s) => shared.push(format!(
                    "{} {} ({} nl, {}) is also in {}",
                    x.replica,
                    x.runs,
                    x.volume_nl,
                    x.keys.join("+"),
                    s.replica
                )),
                None => samples.push(x),
            }
        }
    }
    let paper = crate::reference::paper()?;
    let target = |name: &str| -> Result<Target> {
        Ok(Target {
            value: paper.coefficient(name)?.value,
            margin: paper.margin(name)?.relative,
        })
    };
    let theta = paper.liquid("contact_angle")?;
    anyhow::ensure!(
        theta.unit == "deg",
        "reference/paper.toml: liquid.contact_angle in {}, expected deg",
        theta.unit
    );
    let p = pool::pool(
        &pool::Quantity::torque(),
        &samples,
        &paired,
        [target("T0")?, target("b")?, target("b_prime")?],
        crate::analysis::fit::rupture_factor(theta.value.to_radians()),
    )
    .map_err(|e| anyhow::anyhow!("pooling {} campaign(s): {e}", campaigns.len()))?;
    let md = format!(
        "# The campaigns pooled against the paper\n\nMade by `{command}`.\n\nCampaigns: {}.{}\n\n{}",
        campaigns
            .iter()
            .map(|(n, p)| format!("{n} (`{}`)", p.display()))
            .collect::<Vec<_>>()
            .join(", "),
        [
            (
                &unrecorded,
                ", ",
                " The campaign.json of {} is older than the record of its cell: taken as the paper's.",
            ),
            (&shared, "; ", " Left out, their runs entered already: {}."),
            (
                &no_pairs,
                "; ",
                " No paired differences (b from their own means instead): {}.",
            ),
        ]
        .iter()
        .filter(|(list, _, _)| !list.is_empty())
        .map(|(list, sep, text)| text.replace("{}", &list.join(sep)))
        .collect::<String>(),
        pool::markdown(&p)
    );
    let mut figs = crate::report::pool_figures(&p, target("T0")?.value, target("b")?.value)?;
    // The cohesion: the same model over the campaigns' band fits.
    let rf = p.rupture_factor;
    let pc = pool::pool(
        &pool::Quantity::cohesion(),
        &c_samples,
        &c_paired,
        [target("c0")?, target("a")?, target("a_prime")?],
        rf,
    );
    let steady_bands: Vec<&crate::report::BandResult> = bands
        .iter()
        .zip(&c_samples)
        .filter(|(_, s)| s.steady)
        .map(|(b, _)| b)
        .collect();
    let mu = crate::report::mu_over_runs(&steady_bands)
        .map(|(m, se, dof)| -> Result<_> {
            let t = target("mu")?;
            Ok((
                m,
                se,
                dof,
                crate::analysis::verdict::compare_to_published(
                    m, se, dof as f64, t.value, t.margin,
                )
                .map_err(|e| anyhow::anyhow!("mu: {e}"))?,
            ))
        })
        .transpose()?;
    let mut md = md;
    md.push_str(&format!(
        "\n# The cohesion: c = c0 + a V_b^(1/3) (eq. 6)\n\nThe same model over the band fits of the campaigns' reports (each campaign's `report/summary.json`); a packing's paired differences are its wet runs' snapshot fits (each snapshot's band fit at the run's band nodes) minus its dry run's at the same snapshot times, their SE s / sqrt(n) (snapshots 1 s apart are nearly independent).{}{}\n\n",
        if no_cohesion.is_empty() {
            String::new()
        } else {
            format!(" No band fits from: {}.", no_cohesion.join("; "))
        },
        if c_no_pairs.is_empty() {
            String::new()
        } else {
            format!(" No paired differences (a from their own means instead): {}.", c_no_pairs.join("; "))
        }
    ));
    match &pc {
        Ok(pc) => {
            md.push_str(&pool::markdown(pc));
            figs.extend(crate::report::pool_figures(
                pc,
                target("c0")?.value,
                target("a")?.value,
            )?);
        }
        Err(e) => md.push_str(&format!("No cohesion pool: {e}.\n")),
    }
    // The cohesion with one mu for every run (the paper: mu "approximately
    // equal to 0.15", and "an offset is observed" as the volume grows): each
    // run's line through its band's mean point, shifted to the common mu.
    let pcs = mu.as_ref().map(|(m, se_mu, dof, _)| {
        let steady: Vec<(&pool::Sample, &crate::report::BandResult)> = c_samples
            .iter()
            .zip(&bands)
            .filter(|(s, _)| s.steady)
            .collect();
        let p_avg = steady.iter().map(|(_, b)| b.p_avg_pa).sum::<f64>() / steady.len() as f64;
        let samples: Vec<pool::Sample> = steady
            .iter()
            .map(|(s, b)| pool::Sample {
                value: b.c_pa + (b.mu - m) * b.p_avg_pa,
                se: 1.0,
                ..(*s).clone()
            })
            .collect();
        pool::pool(
            &pool::Quantity::cohesion_common_mu(
                *m,
                ((p_avg * se_mu).powi(2), (*dof).max(1) as f64),
            ),
            &samples,
            &[],
            [target("c0")?, target("a")?, target("a_prime")?],
            rf,
        )
        .map_err(|e| anyhow::anyhow!(e))
    });
    md.push_str("\n# The cohesion with one mu for every run: c* = c0 + a V_b^(1/3)\n\n");
    let pcs = match pcs {
        Some(Ok(q)) => {
            md.push_str(&pool::markdown(&q));
            figs.extend(crate::report::pool_figures(
                &q,
                target("c0")?.value,
                target("a")?.value,
            )?);
            Some(q)
        }
        Some(Err(e)) => {
            md.push_str(&format!("No pool of c*: {e}.\n"));
            None
        }
        None => {
            md.push_str("No pool of c*: no steady band fit for mu.\n");
            None
        }
    };
    if let Some((m, se, dof, v)) = &mu {
        md.push_str(&format!(
            "\nmu over the {} steady runs' band fits (the paper's one value for every volume; SE the s.d. of the runs' mu over sqrt(n)): {m:.4} +- {se:.4} on {dof} dof against the paper's {} (ratio {:.3}, 90 % CI [{:.3}, {:.3}], margin {}): {:?}.\n",
            steady_bands.len(),
            v.published,
            v.ratio,
            v.ci90_low,
            v.ci90_high,
            v.margin,
            v.verdict
        ));
    }
    // Every coefficient in one table.
    md.push_str("\n# Every coefficient against the paper\n\n| coefficient | estimate | SE | dof | paper | ratio | 90 % CI | margin | verdict |\n|---|---:|---:|---:|---:|---:|---|---:|---|\n");
    let rows = p
        .coefficients
        .iter()
        .chain(&p.slope_inverse_variance)
        .chain(
            pc.iter()
                .flat_map(|pc| pc.coefficients.iter().chain(&pc.slope_inverse_variance)),
        )
        .map(|c| (format!("{} [{}]", c.name, c.unit), &c.comparison))
        .chain(pcs.iter().flat_map(|q| {
            q.coefficients
                .iter()
                .map(|c| (format!("{} [{}], common mu", c.name, c.unit), &c.comparison))
        }))
        .chain(mu.iter().map(|(_, _, _, v)| ("mu [1]".to_string(), v)));
    for (name, v) in rows {
        md.push_str(&format!("| {name} | {} |\n", pool::comparison_cells(v)));
    }
    let md = format!(
        "{md}\n## Figures\n\n{}",
        figs.iter()
            .map(|(f, _)| format!("- [{f}]({f})\n"))
            .collect::<String>()
    );
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    // A pool that has no cohesion leaves no earlier pool's file to be read
    // as this one's.
    write_or_remove(&out.join("pool_cohesion.json"), pc.as_ref().ok())?;
    write_or_remove(&out.join("pool_cohesion_common_mu.json"), pcs.as_ref())?;
    for (f, svg) in &figs {
        crate::files::output::write_atomic(&out.join(f), svg.as_bytes())?;
    }
    crate::files::output::write_atomic(&out.join("pool.md"), md.as_bytes())?;
    crate::files::output::write_atomic(
        &out.join("pool.json"),
        serde_json::to_string_pretty(&p)?.as_bytes(),
    )?;
    Ok(md)
}

/// `value` as JSON at `path`, or, without one, no file there.
fn write_or_remove(path: &Path, value: Option<&crate::analysis::pool::Pool>) -> Result<()> {
    match value {
        Some(v) => {
            crate::files::output::write_atomic(path, serde_json::to_string_pretty(v)?.as_bytes())
        }
        None if path.exists() => std::fs::remove_file(path)
            .with_context(|| format!("cannot remove the earlier {}", path.display())),
        None => Ok(()),
    }
}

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
