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

mod eta;
pub use eta::runs_at_once;
mod golden;
mod pair;
mod pool;
mod summary;

pub use golden::*;
pub use pair::*;
use pair::{ask_pair, pair_line, stop_if_paired_precise};
pub use pool::*;
pub use summary::*;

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
    /// The paired rule (`--pair-precision`, `--pair-yardstick`; its
    /// `stop_at` None): a paired campaign's dry continuation and wet
    /// branches stop together once every wet volume's mean paired
    /// difference has an SE of at most [`allowed_se`] ([`pair_state`]),
    /// whatever each run's own precision. None: each run stops at its own
    /// precision.
    pub pair_rule: Option<plateau::Paired>,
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
    let pair_rule = opts.pair_rule.filter(|_| paired);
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
/// defaults, and the speed it measured (if it ran).
fn remaining(
    store: &Store,
    key: &str,
    spec: &RunSpec,
    fallback: (f64, f64),
) -> (f64, Option<eta::Speed>) {
    let c = &spec.until_steady.unwrap_or_default();
    let dir = store.run_dir(spec);
    if matches!(store.status(key).map(|s| s.state), Ok(RunState::Done)) {
        return (0.0, None);
    }
    match latest_check(&dir) {
        Some(r) => {
            let left = r.check.shear_left(c).min(spec.duration_s - r.simulated_s);
            (left.max(0.0), Some(eta::Speed::of(&r)))
        }
        None => {
            let (cv, tau) = fallback;
            let need = c.min_n_eff.max((cv / c.precision).powi(2)) * tau + DEFAULT_TRANSIENT_S;
            (need.min(spec.duration_s), None)
        }
    }
}

/// One progress line: runs done, the remaining simulated time, and the
/// campaign's remaining wall time with `at_once` runs at a time
/// ([`runs_at_once`]; pre-shear first, then the branches shared out).
pub fn progress_line(store: &Store, plan: &Plan, at_once: usize) -> String {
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
        .and_then(|c| c.paired.map(|p| (p, c.min_n_eff)))
        .filter(|_| !plan.branches_wait)
        .and_then(|(p, m)| {
            let specs: Vec<RunSpec> = plan.branches.iter().map(|(_, s)| s.clone()).collect();
            let st = pair_state(store, &plan.case, &specs, plan.turn_grid, &p, m).ok()?;
            // The pairs grow with the common end: each branch goes on to
            // that end plus what the differences need.
            let target =
                st.shear_left(&p, m) + st.ends.iter().copied().fold(f64::INFINITY, f64::min);
            target
                .is_finite()
                .then(|| st.ends.iter().map(|e| (target - e).max(0.0)).collect())
        });
    let first_branch = 1 + plan.direct.len();
    let mut speeds = Vec::new();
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
        speeds.push(r);
        left.push(l);
    }
    let eta = eta::eta_s(&left, &speeds, at_once);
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
        eta::words(eta)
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
    let line = || progress_line(store, plan, runs_at_once(opts.cores, opts.threads));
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
