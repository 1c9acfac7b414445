//! `wetcell sweep`: plan every run of a profile (codes x bridge volumes x
//! replicas) in a run store, share one prepared state among them, and run
//! what is not done yet with local workers (or hand it to Slurm, see
//! [`crate::orchestrate::slurm`]).
//!
//! Cores: a run takes as many cores as it has threads (the native engine) or
//! processes (LIGGGHTS runs one MPI rank here, YADE one thread); workers are
//! started while the running runs' cores stay within `--cores`.
//!
//! Resumption: the sweep holds the store's lock; a run found `running` with
//! its process gone was interrupted and is run again (a native run of the
//! case's laws from its checkpoint, bit for bit as if never stopped; the
//! others from their first step); `failed` runs are retried; `done` runs are
//! never redone.

use crate::case::profiles;
use crate::case::Case;
use crate::cell::shearcell;
use crate::cell::shearcell::Turn;
use crate::codes::CodeName;
use crate::files::state;
use crate::orchestrate::store::{self, RunSpec, RunState, Store};
use anyhow::{Context, Result};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Options of a sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Profile name or case file.
    pub profile: String,
    /// Codes asked for.
    pub codes: Vec<CodeName>,
    /// Bridge volumes, m^3.
    pub volumes_m3: Vec<f64>,
    /// Replicas per (code, volume); replica 0 starts from the prepared
    /// state, the others from a perturbed copy.
    pub replicas: u32,
    /// Simulated shear time, s (default: the case's).
    pub duration_s: Option<f64>,
    /// Write snapshots.
    pub snapshots: bool,
    /// Cores the workers may use together.
    pub cores: usize,
    /// Threads of each native run (default: 1 when there are at least as
    /// many runs to do as cores, else the cores shared out).
    pub threads_per_run: Option<usize>,
}

/// A planned sweep: its case, prepared state, and runs.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The case.
    pub case: Case,
    /// The prepared state file in the store.
    pub state: PathBuf,
    /// Keys and specs of every run of the sweep, in plan order.
    pub runs: Vec<(String, RunSpec)>,
    /// Codes or runs left out, with the reason.
    pub skipped: Vec<String>,
}

/// A run that failed, with the reason.
#[derive(Clone, Debug)]
pub struct Failure {
    /// Key.
    pub key: String,
    /// The run, described.
    pub run: String,
    /// Why.
    pub reason: String,
}

/// Steps of a run of `duration` s of `case`.
pub fn run_steps(case: &Case, duration: f64) -> u64 {
    (duration / case.dt).round() as u64
}

/// The store's prepared state of `case`, prepared (and written under a
/// temporary name, then renamed) when missing. `log` gets progress lines.
pub fn prepared_state(
    store: &Store,
    case: &Case,
    threads: usize,
    log: &mut dyn FnMut(String),
) -> Result<PathBuf> {
    let dir = store.state_dir(case);
    let path = dir.join("state.csv");
    if path.exists() {
        return Ok(path);
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    log(format!(
        "preparing `{}` into {} ...",
        case.spec.name,
        path.display()
    ));
    log(shearcell::Estimate::of_preparation(case)?.line(threads));
    let start = Instant::now();
    let mut last = Instant::now();
    let (st, rep) = shearcell::prepare(case, threads, &mut |stage, t, ratio| {
        if last.elapsed() > Duration::from_secs(10) {
            last = Instant::now();
            log(format!(
                "[{:.0} s] prepare {stage}: {t:.2} s simulated, kinetic/elastic = {ratio:.2e}",
                start.elapsed().as_secs_f64()
            ));
        }
    })?;
    crate::files::output::write_atomic(
        &dir.join("prepare.json"),
        serde_json::to_string_pretty(&rep)?.as_bytes(),
    )?;
    state::write(&path, &st)?;
    log(format!(
        "prepared `{}` in {:.1} s: {} mobile particles (state sha256 {})",
        case.spec.name,
        rep.wall_s,
        rep.mobile,
        st.hash()
    ));
    Ok(path)
}

/// Codes with their version lines, and the codes left out with the reason.
pub type Availability = (Vec<(String, String)>, Vec<String>);

/// The version line of each code asked for; codes that are missing or
/// cannot run the case are left out with the reason.
pub fn available_codes(case: &Case, codes: &[CodeName]) -> Result<Availability> {
    let cell = shearcell::Cell::of(case)?;
    let mut ok = Vec::new();
    let mut skipped = Vec::new();
    let mut seen = Vec::new();
    for &name in codes {
        if seen.contains(&name) {
            continue;
        }
        seen.push(name);
        if !name.is_external() {
            ok.push(("native".to_string(), crate::codes::native::version_line()));
            continue;
        }
        if cell.n != 1 && !name.has_angular_periodicity() {
            skipped.push(format!(
                "{name}: profile `{}` is a {} degree sector and {name} has no angular periodicity (use a 360 degree profile such as crosscode-smoke)",
                case.spec.name,
                360 / cell.n
            ));
            continue;
        }
        match name.open(1).version() {
            Ok(v) => ok.push((name.to_string(), v)),
            Err(e) => skipped.push(format!("{name}: {e}")),
        }
    }
    Ok((ok, skipped))
}

/// Plan the sweep in `store`: the prepared state (prepared when missing),
/// then one run per code, laws, volume and replica, added to the store.
/// YADE runs YADE's laws; when YADE is in the sweep the native engine runs
/// them as well, beside the case's.
pub fn plan(
    store: &Store,
    opts: &SweepOptions,
    threads: usize,
    log: &mut dyn FnMut(String),
) -> Result<Plan> {
    let case = profiles::load(&opts.profile)?;
    let (codes, mut skipped) = available_codes(&case, &opts.codes)?;
    let state_path = prepared_state(store, &case, threads, log)?;
    let st = state::read(&state_path)?;
    let state_sha = st.hash();
    let case_sha = store::case_sha256(&case);
    let duration = opts.duration_s.unwrap_or(case.spec.time.duration);
    let names: Vec<CodeName> = codes
        .iter()
        .map(|c| CodeName::parse(&c.0, "--codes"))
        .collect::<Result<_>>()?;
    let mut runs = Vec::new();
    for &v in &opts.volumes_m3 {
        let planned = crate::run::plan(&case, &st, &names, v, duration)?;
        for r in 0..opts.replicas.max(1) {
            // Every code its own laws, native also the others'; a code that
            // cannot express this volume's job is left out with the reason,
            // and so is native's twin of it (run::plan).
            for p in &planned {
                let (name, l) = (p.code, p.laws);
                let (code, version) =
                    &codes[names.iter().position(|n| *n == name).expect("planned")];
                if let Some(e) = &p.skipped {
                    if r == 0 {
                        skipped.push(format!("{name} ({l} laws) at {} nl: {e}", v * 1e12));
                    }
                    continue;
                }
                {
                    let spec = RunSpec {
                        profile: opts.profile.clone(),
                        case: case.spec.name.clone(),
                        case_sha256: case_sha.clone(),
                        state_sha256: state_sha.clone(),
                        code: code.clone(),
                        laws: l.to_string(),
                        volume_nl: v * 1e12,
                        replica: r,
                        seed: store::replica_seed(&case_sha, r),
                        duration_s: duration,
                        snapshots: opts.snapshots,
                        wetcell: store::wetcell_id_for(code),
                        code_version: version.clone(),
                        parent: None,
                        parent_step: None,
                        until_steady: None,
                        keep_checkpoints: false,
                        role: None,
                        settings: Vec::new(),
                    };
                    let key = store.add(&spec)?;
                    runs.push((key, spec));
                }
            }
        }
    }
    Ok(Plan {
        case,
        state: state_path,
        runs,
        skipped,
    })
}

/// Cores a run takes: its native threads, or 1 for LIGGGHTS (one MPI rank)
/// and YADE (`-j1`).
pub fn run_cores(spec: &RunSpec, native_threads: usize) -> usize {
    if spec.code == "native" {
        native_threads
    } else {
        1
    }
}

/// The runs of a plan still to do: not done, and not running in a live
/// process elsewhere. Interrupted runs (their process gone) are included.
pub fn todo(
    store: &Store,
    plan: &Plan,
    log: &mut dyn FnMut(String),
) -> Result<Vec<(String, RunSpec)>> {
    todo_of(store, &plan.runs, log)
}

/// [`todo()`] of any list of runs.
pub fn todo_of(
    store: &Store,
    runs: &[(String, RunSpec)],
    log: &mut dyn FnMut(String),
) -> Result<Vec<(String, RunSpec)>> {
    let mut out = Vec::new();
    for (key, spec) in runs {
        let s = store.status(key)?;
        match &s.state {
            RunState::Done => {}
            RunState::Running {
                pid,
                host,
                executor,
            } if (host != &crate::host::hostname() || crate::host::pid_alive(*pid))
                && *pid != std::process::id() =>
            {
                log(format!(
                    "{}: running in pid {pid} on {host} ({executor}), left to it",
                    spec.describe()
                ));
            }
            _ => out.push((key.clone(), spec.clone())),
        }
    }
    Ok(out)
}

enum Msg {
    Progress(usize, u64),
    Finished(usize, Result<f64, String>),
    Paused(usize, f64),
}

/// The order of [`run_local_with`]: what waits for what, the progress line,
/// and the turns.
#[derive(Clone, Copy)]
pub struct Order<'a> {
    /// Run `k` starts only after run `after[k]` (an index into the runs)
    /// has finished well, and fails at once when that one failed.
    pub after: &'a [Option<usize>],
    /// Makes the progress line, when given.
    pub line: Option<&'a dyn Fn() -> String>,
    /// Seconds of shear a native run gets at a time while other runs wait
    /// for a core: it then pauses at a checkpoint on its snapshot grid
    /// ([`store::execute_turn`]) and waits behind them, so that runs meant
    /// to be compared (a campaign's dry continuation and its wet branches)
    /// grow together on fewer cores than runs. None: each runs to its end.
    pub turn_s: Option<f64>,
    /// Called after a run pauses, before any run starts again (a
    /// campaign's paired rule, [`crate::orchestrate::campaign::apply_pair_rule`]).
    /// Given, every run gets turns, waiting runs or not, so that it is
    /// called at every turn's end.
    pub on_pause: Option<&'a dyn Fn()>,
    /// Of the runs that may start, the one that stands furthest behind
    /// on the turn grid goes first (`standing`; runs from one branch
    /// point, compared at common times: the one behind catches up). False:
    /// in their order.
    pub behind_first: bool,
}

/// Where a waiting run stands, for [`Order::behind_first`]: the step of its
/// checkpoint (where it resumes), else its branch point (else 0), rounded
/// down to the turn grid `grid` ([`shearcell::turn_grid`]). Ties go to the
/// run given first. So the order is a function of what the store holds,
/// and a campaign killed in a turn and started again takes its turns as
/// the one that ran through did (the order used to follow the steps last
/// reported by a run's progress, which lag its turns by wall time and
/// after a kill point into the middle of a turn).
fn standing(store: &Store, (_, spec): &(String, RunSpec), grid: u64) -> u64 {
    let step = shearcell::last_step(&store.run_dir(spec))
        .ok()
        .or(spec.parent_step)
        .unwrap_or(0);
    step / grid * grid
}

/// Run the given runs with local workers within `cores`; returns the
/// failures. `log` gets one line per start and end and a progress line at
/// most every `every` (the overall steps done, with an estimate of the time
/// left).
pub fn run_local(
    store: &Store,
    runs: &[(String, RunSpec)],
    case: &Case,
    cores: usize,
    native_threads: usize,
    every: Duration,
    log: &(dyn Fn(String) + Sync),
) -> Result<Vec<Failure>> {
    let after = vec![None; runs.len()];
    let order = Order {
        after: &after,
        line: None,
        turn_s: None,
        on_pause: None,
        behind_first: false,
    };
    run_local_with(store, runs, case, cores, native_threads, every, log, order)
}

/// [`run_local`] in an [`Order`]: dependencies, a progress line, turns.
#[allow(clippy::too_many_arguments)]
pub fn run_local_with(
    store: &Store,
    runs: &[(String, RunSpec)],
    case: &Case,
    cores: usize,
    native_threads: usize,
    every: Duration,
    log: &(dyn Fn(String) + Sync),
    order: Order,
) -> Result<Vec<Failure>> {
    let Order {
        after,
        line,
        turn_s,
        on_pause,
        behind_first,
    } = order;
    let grid = shearcell::turn_grid(case, turn_s);
    // 0 waiting or running, 1 done, 2 failed.
    let mut outcome = vec![0u8; runs.len()];
    let steps: Vec<u64> = runs
        .iter()
        .map(|(_, s)| run_steps(case, s.duration_s))
        .collect();
    let total: u64 = steps.iter().sum();
    let mut done_steps = vec![0u64; runs.len()];
    // Runs continued from a checkpoint start where they stopped.
    for (k, (key, _)) in runs.iter().enumerate() {
        if let Ok(s) = store.status(key) {
            if let Some((d, _)) = s.progress {
                done_steps[k] = d.min(steps[k]);
            }
        }
    }
    let start_steps: u64 = done_steps.iter().sum();
    let mut queue: VecDeque<usize> = (0..runs.len()).collect();
    // Turns each run has had (a paused run resumes).
    let mut turns = vec![0u32; runs.len()];
    let mut free = cores.max(1);
    let mut running = 0usize;
    let mut failures = Vec::new();
    let mut finished = 0usize;
    let t0 = Instant::now();
    let mut last_line = Instant::now();
    let (tx, rx) = mpsc::channel::<Msg>();
    std::thread::scope(|scope| -> Result<()> {
        loop {
            // Runs whose prerequisite failed fail too.
            while let Some(pos) = queue
                .iter()
                .position(|&k| after[k].is_some_and(|p| outcome[p] == 2))
            {
                let k = queue.remove(pos).expect("position is in the queue");
                outcome[k] = 2;
                finished += 1;
                let (key, spec) = &runs[k];
                let reason = format!(
                    "its prerequisite {} failed",
                    runs[after[k].expect("checked")].0
                );
                log(format!("FAILED {} [{key}]: {reason}", spec.describe()));
                failures.push(Failure {
                    key: key.clone(),
                    run: spec.describe(),
                    reason,
                });
            }
            while let Some(pos) = if behind_first {
                // The one with the least shear done: runs compared at
                // common times catch up with each other.
                queue
                    .iter()
                    .enumerate()
                    .filter(|(_, &k)| after[k].is_none_or(|p| outcome[p] == 1))
                    .min_by_key(|(_, &k)| (standing(store, &runs[k], grid), k))
                    .map(|(pos, _)| pos)
            } else {
                queue
                    .iter()
                    .position(|&k| after[k].is_none_or(|p| outcome[p] == 1))
            } {
                let k = queue[pos];
                let c = run_cores(&runs[k].1, native_threads).min(cores.max(1));
                if c > free && running > 0 {
                    break;
                }
                queue.remove(pos);
                free -= c.min(free);
                running += 1;
                let tx = tx.clone();
                let (key, spec) = (&runs[k].0, &runs[k].1);
                // A turn while others that could start find no free core.
                let waiting = queue
                    .iter()
                    .filter(|&&j| after[j].is_none_or(|p| outcome[p] == 1))
                    .count()
                    .saturating_sub(free);
                // A prerequisite runs to its end: those behind it wait for
                // all of it.
                let needed = after.contains(&Some(k));
                let turn = turn_s.filter(|_| (waiting > 0 || on_pause.is_some()) && !needed);
                log(format!(
                    "{} {} [{key}] ({c} cores{})",
                    if turns[k] > 0 { "resume" } else { "start" },
                    spec.describe(),
                    match turn {
                        Some(t) => format!(", a turn of {t} s of shear: {waiting} waiting"),
                        None => String::new(),
                    }
                ));
                let threads = if spec.code == "native" { c } else { 1 };
                scope.spawn(move || {
                    let mut last = Instant::now();
                    let mut last_status = Instant::now();
                    let r = store::execute_turn(store, key, threads, "local", turn, &mut |d, t| {
                        if last.elapsed() > Duration::from_millis(500) {
                            last = Instant::now();
                            let _ = tx.send(Msg::Progress(k, d));
                        }
                        if last_status.elapsed() > Duration::from_secs(5) {
                            last_status = Instant::now();
                            if let Ok(mut s) = store.status(key) {
                                s.progress = Some((d, t));
                                let _ = store.set_status(key, &s);
                            }
                        }
                    });
                    let _ = tx.send(match r {
                        Ok(Turn::Paused { at_s }) => Msg::Paused(k, at_s),
                        Ok(Turn::Ended(s)) => Msg::Finished(k, Ok(s.wall_s)),
                        Err(e) => Msg::Finished(k, Err(format!("{e:#}"))),
                    });
                });
            }
            if running == 0 && queue.is_empty() {
                return Ok(());
            }
            match rx.recv_timeout(Duration::from_millis(200)) {
                Ok(Msg::Progress(k, d)) => done_steps[k] = d.min(steps[k]),
                Ok(Msg::Paused(k, at_s)) => {
                    turns[k] += 1;
                    running -= 1;
                    free += run_cores(&runs[k].1, native_threads).min(cores.max(1));
                    queue.push_back(k);
                    log(format!(
                        "pause {} [{}] at {at_s:.3} s: its turn is over, it waits behind the others",
                        runs[k].1.describe(),
                        runs[k].0
                    ));
                    if let Some(f) = on_pause {
                        f();
                    }
                }
                Ok(Msg::Finished(k, r)) => {
                    running -= 1;
                    finished += 1;
                    free += run_cores(&runs[k].1, native_threads).min(cores.max(1));
                    done_steps[k] = steps[k];
                    outcome[k] = if r.is_ok() { 1 } else { 2 };
                    let (key, spec) = &runs[k];
                    match r {
                        Ok(wall) => log(format!(
                            "done  {} [{key}] in {wall:.1} s ({finished}/{} runs)",
                            spec.describe(),
                            runs.len()
                        )),
                        Err(reason) => {
                            log(format!("FAILED {} [{key}]: {reason}", spec.describe()));
                            failures.push(Failure {
                                key: key.clone(),
                                run: spec.describe(),
                                reason,
                            });
                        }
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {}
            }
            if let Some(line) = line.filter(|_| last_line.elapsed() >= every) {
                last_line = Instant::now();
                let el = t0.elapsed().as_secs_f64();
                log(format!(
                    "[{el:.0} s] {} ({running} running, {} failed)",
                    line(),
                    failures.len()
                ));
            }
            if last_line.elapsed() >= every {
                last_line = Instant::now();
                let d: u64 = done_steps.iter().sum();
                let el = t0.elapsed().as_secs_f64();
                let rate = (d - start_steps.min(d)) as f64 / el.max(1e-9);
                let eta = if rate > 0.0 {
                    format!("{:.0} s", (total - d) as f64 / rate)
                } else {
                    "unknown".into()
                };
                // LIGGGHTS, LAMMPS and YADE report their steps from their
                // progress files as they run (store::execute); native runs
                // of another code's laws (job-based) only at their end.
                let silent = runs
                    .iter()
                    .enumerate()
                    .filter(|(k, r)| {
                        done_steps[*k] < steps[*k]
                            && r.1.code == "native"
                            && r.1.laws != "profile"
                            && !queue.contains(k)
                    })
                    .count();
                log(format!(
                    "[{el:.0} s] sweep: {:.1} % of {total} run-steps, {finished}/{} runs ended, {running} running, {} failed, ETA {eta}{}",
                    100.0 * d as f64 / total.max(1) as f64,
                    runs.len(),
                    failures.len(),
                    if silent > 0 {
                        format!(" ({silent} running runs count their steps only at their end)")
                    } else {
                        String::new()
                    }
                ));
            }
        }
    })?;
    Ok(failures)
}

/// The run directories of the plan's finished runs.
pub fn done_dirs(store: &Store, plan: &Plan) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for (key, spec) in &plan.runs {
        if store.status(key)?.state == RunState::Done {
            out.push(store.run_dir(spec));
        }
    }
    Ok(out)
}

/// Native threads per run: `threads` when given, else 1 when there are at
/// least as many runs as cores, else the cores shared out.
pub fn native_threads(threads: Option<usize>, cores: usize, runs: usize) -> usize {
    threads
        .unwrap_or_else(|| {
            if runs >= cores || runs == 0 {
                1
            } else {
                cores / runs
            }
        })
        .clamp(1, cores.max(1))
}

/// Nightly additions to a sweep: the history directory and the night's id.
#[derive(Clone, Debug)]
pub struct Nightly {
    /// History directory (holds `history.csv` and `trend/`).
    pub history: PathBuf,
    /// The night's id.
    pub night: String,
}

/// Write the report of the finished runs into `out` (`index.html`,
/// `report.md`, `summary.json`); with `nightly`, first add the night to the
/// history and put the trend figures into the report (and into
/// `HISTORY/trend/`). Returns the history's gate checks (none without
/// `nightly`).
pub fn report(
    dirs: &[PathBuf],
    out: &Path,
    golden: Option<&crate::report::gate::Golden>,
    nightly: Option<&Nightly>,
) -> Result<Vec<crate::report::junit::TestCase>> {
    let (rep, analysed) = crate::report::build(dirs, &crate::report::Options::default())?;
    let mut figs = Vec::new();
    let mut checks = Vec::new();
    if let Some(n) = nightly {
        let profile = crate::report::gate::profile_of(&rep);
        let rows = crate::orchestrate::history::rows_of(&rep, &n.night, &profile);
        let all = crate::orchestrate::history::append(&n.history, &rows)?;
        figs = crate::orchestrate::history::trend_figures(&all, &profile, golden)?;
        let td = n.history.join("trend");
        std::fs::create_dir_all(&td).with_context(|| format!("cannot create {}", td.display()))?;
        for (name, svg) in &figs {
            crate::files::output::write_atomic(&td.join(name), svg.as_bytes())?;
        }
        checks = crate::orchestrate::history::checks(&all, &profile, golden);
    }
    crate::report::write_with(out, &rep, &analysed, &figs)?;
    Ok(checks)
}

/// Where a sweep's runs run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Executor {
    /// Local worker processes sharing `--cores`.
    Local,
    /// Slurm job arrays (`sbatch`), one task per run.
    Slurm,
}

impl std::fmt::Display for Executor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Executor::Local => "local",
            Executor::Slurm => "slurm",
        })
    }
}

/// How a sweep is run, beside what it runs ([`SweepOptions`]).
#[derive(Clone, Debug)]
pub struct Execution {
    /// Local workers or Slurm.
    pub executor: Executor,
    /// Slurm only: write the batch scripts, submit nothing.
    pub dry_run: bool,
    /// Seconds between the local workers' progress lines.
    pub progress_every: Duration,
    /// The nightly additions (history, trend figures and checks).
    pub nightly: Option<Nightly>,
}

/// What a sweep came to.
#[derive(Debug)]
pub enum Outcome {
    /// A Slurm dry run: its scripts are written, nothing was submitted.
    DryRun,
    /// The runs ran (or had run before).
    Ran(Ran),
}

/// A sweep whose runs ran.
#[derive(Debug)]
pub struct Ran {
    /// Keys of every run of the plan, in plan order.
    pub keys: Vec<String>,
    /// The report directory and the history's gate checks, when a report
    /// was written (at least one run finished).
    pub report: Option<(PathBuf, Vec<crate::report::junit::TestCase>)>,
    /// Why no report was written, when runs failed and none could be made.
    pub no_report: Option<String>,
    /// The runs that failed.
    pub failures: Vec<Failure>,
}

/// A whole sweep in `store`: prepare (a Slurm job of its own with
/// `--executor slurm`), plan, run what is not done, and report the finished
/// runs into `STORE/report` (with the history when nightly). The gate on
/// that report is the caller's: it reads the report directory.
pub fn execute(
    store: &Store,
    opts: &SweepOptions,
    how: &Execution,
    say: &(dyn Fn(String) + Sync),
) -> Result<Outcome> {
    let slurm = how.executor == Executor::Slurm;
    if slurm && !how.dry_run {
        crate::orchestrate::slurm::check_available()?;
    }
    let case = profiles::load(&opts.profile)?;
    if slurm && !store.state_dir(&case).join("state.csv").exists() {
        // The preparation as a Slurm job of its own (a dry run only writes
        // its script: the runs cannot be planned without the state).
        crate::orchestrate::slurm::prepare(store, &opts.profile, opts.cores, how.dry_run, say)?;
        if how.dry_run {
            return Ok(Outcome::DryRun);
        }
    }
    let plan = plan(store, opts, opts.cores, &mut |s| say(s))?;
    for s in &plan.skipped {
        say(format!("skipped {s}"));
    }
    let todo = todo(store, &plan, &mut |s| say(s))?;
    let nt = native_threads(opts.threads_per_run, opts.cores, todo.len());
    say(format!(
        "sweep `{}` in {}: {} runs planned, {} done before, {} to do; {} cores, {} threads per native run, executor {}",
        plan.case.spec.name,
        store.root.display(),
        plan.runs.len(),
        plan.runs.len() - todo.len(),
        todo.len(),
        opts.cores,
        nt,
        how.executor
    ));
    let failures = if slurm {
        let f = crate::orchestrate::slurm::run(store, &todo, &plan.case, nt, how.dry_run, say)?;
        if how.dry_run {
            return Ok(Outcome::DryRun);
        }
        f
    } else {
        run_local(
            store,
            &todo,
            &plan.case,
            opts.cores,
            nt,
            how.progress_every,
            say,
        )?
    };
    let keys: Vec<String> = plan.runs.iter().map(|r| r.0.clone()).collect();
    let dirs = done_dirs(store, &plan)?;
    let (mut rep, mut no_report) = (None, None);
    if dirs.is_empty() {
        no_report = Some("no finished runs".to_string());
    } else {
        let rdir = store.root.join("report");
        let golden = crate::report::gate::built_in(&plan.case.spec.name)?;
        match report(&dirs, &rdir, golden.as_ref(), how.nightly.as_ref()) {
            Ok(checks) => rep = Some((rdir, checks)),
            Err(e) if !failures.is_empty() => no_report = Some(format!("{e:#}")),
            Err(e) => return Err(e),
        }
    }
    Ok(Outcome::Ran(Ran {
        keys,
        report: rep,
        no_report,
        failures,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn native_threads_share_the_cores() {
        assert_eq!(native_threads(None, 2, 9), 1);
        assert_eq!(native_threads(None, 2, 1), 2);
        assert_eq!(native_threads(None, 16, 3), 5);
        assert_eq!(
            native_threads(Some(4), 2, 1),
            2,
            "never more than the cores"
        );
        assert_eq!(native_threads(None, 2, 0), 1);
    }
}
