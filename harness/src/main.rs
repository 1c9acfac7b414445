//! The `wetcell` command: a thin layer over the `wetcell` library.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::process::ExitCode;
use wetcell::case::profiles;
use wetcell::cell::shearcell::{self, ShearOptions, ShearRun, ShearSummary};
use wetcell::codes::CodeName;
use wetcell::files::state;
use wetcell::orchestrate::sweep;
use wetcell::{bench, micro, units};

#[derive(Parser)]
#[command(
    name = "wetcell",
    version,
    about = "Validation and benchmark harness for DEM codes: wet split-bottom shear cell"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Case files: show, check, list the built-in profiles.
    Case {
        #[command(subcommand)]
        action: CaseAction,
    },
    /// Run the two-particle validation cases and print the comparison table.
    Micro {
        /// Only cases whose name contains this text.
        #[arg(long)]
        case: Option<String>,
        /// Directory for micro.csv and micro.json.
        #[arg(long, default_value = "wetcell-out/micro")]
        out: PathBuf,
        /// Codes to run: native, liggghts, yade, lammps (comma separated), or all.
        #[arg(long, default_value = "native")]
        code: String,
    },
    /// Prepare a shear cell: particle walls, insertion, settling; writes DIR/state.csv.
    Prepare {
        /// Profile name or case file (a shear_cell geometry).
        #[arg(long)]
        profile: String,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Shear a prepared state with liquid bridges of one volume.
    Shear {
        /// Bridge volume with its unit, e.g. 14nl or 0nl (dry).
        #[arg(long, required_unless_present = "resume")]
        vb: Option<String>,
        /// Run directory (new or empty: an existing run is never overwritten).
        #[arg(long, required_unless_present = "resume")]
        out: Option<PathBuf>,
        /// Continue the run in this directory from its last checkpoint.
        #[arg(long, conflicts_with_all = ["vb", "out", "from", "state"])]
        resume: Option<PathBuf>,
        /// Branch from the run in this directory: its last checkpoint (or the
        /// kept one of --at), with bridges of --vb switched on as the paper
        /// does (pairs in contact get a bridge, the rest on their next
        /// contact); the time axis continues the parent's.
        #[arg(long, conflicts_with = "state")]
        from: Option<PathBuf>,
        /// With --from: the time in s of the parent's kept checkpoint
        /// (runs with --keep-checkpoints keep one per snapshot interval).
        #[arg(long, requires = "from")]
        at: Option<f64>,
        #[command(flatten)]
        steady: SteadyArgs,
        #[command(flatten)]
        args: ShearArgs,
    },
    /// The paper's protocol as one resumable campaign in a run store:
    /// prepare, a dry pre-shear until steady, every volume branched from it
    /// until steady and precise, then the report and gate. Killed and
    /// started again, it continues each run from its last checkpoint.
    Campaign {
        #[command(flatten)]
        args: CampaignArgs,
    },
    /// The effect of changed settings on the steady torque and the slope b:
    /// campaigns (each `campaign.json`) against a base campaign.
    Effects {
        /// The base campaign, NAME=PATH of its campaign.json.
        #[arg(long, value_name = "NAME=PATH")]
        base: String,
        /// A campaign with one setting changed, NAME=PATH (repeatable).
        #[arg(long, value_name = "NAME=PATH", required = true)]
        variant: Vec<String>,
        /// Where effects.md and effects.json go.
        #[arg(long)]
        out: PathBuf,
    },
    /// Prepare and shear for each bridge volume (the prepared state is shared).
    Run {
        /// Profile name or case file.
        #[arg(long)]
        profile: String,
        /// Bridge volumes with units, comma separated (default: the case's).
        #[arg(long, value_delimiter = ',')]
        vb: Vec<String>,
        /// Output directory: DIR/prepare and DIR/vb-<V>nl (DIR/<code>-vb-<V>nl with --code).
        #[arg(long, default_value = "wetcell-out/run")]
        out: PathBuf,
        /// Codes, comma separated: native (default) and liggghts. With more
        /// than native, every code runs the same job from the same state file
        /// (full 360 degree profiles only, e.g. crosscode-smoke).
        #[arg(long, default_value = "native", value_delimiter = ',')]
        code: Vec<String>,
        #[command(flatten)]
        args: ShearArgs,
    },
    /// Analyse run directories (any code) and write the report: index.html,
    /// report.md, summary.json and figures/ in --out.
    Report {
        /// Run directories, or folders holding run directories.
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "wetcell-out/report")]
        out: PathBuf,
        /// Coarse-graining width in particle diameters.
        #[arg(long, default_value_t = 0.5)]
        cg_width: f64,
        /// Shear band: fraction of the row maximum of the strain rate.
        #[arg(long, default_value_t = 0.8)]
        band_fraction: f64,
        /// Also fit the laws under other analysis choices (CG width, band
        /// fraction, p_min, window) and tabulate their effect.
        #[arg(long)]
        sensitivity: bool,
    },
    /// Check a report against golden values and verdicts; exit 0 pass, 1 drift, 2 error.
    Gate {
        /// Report directory (holding summary.json) or the summary file.
        report: PathBuf,
        /// Golden file (default: reference/golden/<profile>.json when it exists).
        #[arg(long)]
        golden: Option<PathBuf>,
        /// Write a JUnit XML file for CI systems.
        #[arg(long)]
        junit: Option<PathBuf>,
        /// Instead of checking, write a golden file from this report.
        #[arg(long)]
        write_golden: Option<PathBuf>,
        /// Tolerance of written golden values, in standard errors (or in
        /// replica standard deviations with --replica-reports).
        #[arg(long, default_value_t = 3.0)]
        sigmas: f64,
        /// With --write-golden: more reports of replicas of the same runs
        /// (other seeds); the golden values are then the replicas' means and
        /// the tolerances come from their spread.
        #[arg(long, value_delimiter = ',', requires = "write_golden")]
        replica_reports: Vec<PathBuf>,
    },
    /// Write a golden file for short runs from the prepared state (the
    /// nightly check) from a campaign's long runs: each value from the
    /// campaign's run of the same protocol (pre-shear at 0 nl, direct runs),
    /// each tolerance from the measured spread of a mean over --window-s.
    Golden {
        /// The campaign's `campaign.json` (with its `timeseries/` beside it).
        #[arg(long)]
        campaign: PathBuf,
        /// Length of the short runs' steady window, s (their simulated time
        /// less the transient before their MSER-5 start).
        #[arg(long)]
        window_s: f64,
        /// Tolerance in combined standard deviations.
        #[arg(long, default_value_t = 3.0)]
        sigmas: f64,
        /// The golden file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Prepare, shear every bridge volume (every available code on 360 degree
    /// profiles), report and gate, in one go.
    Reproduce {
        /// Profile name or case file.
        #[arg(long)]
        profile: String,
        /// Output directory: DIR/runs, DIR/report, DIR/gate.xml.
        #[arg(long, default_value = "wetcell-out/reproduce")]
        out: PathBuf,
        /// Bridge volumes (default: the profile's sweep).
        #[arg(long, value_delimiter = ',')]
        vb: Vec<String>,
        /// Codes (360 degree profiles only; missing ones are skipped).
        #[arg(
            long,
            default_value = "native,liggghts,yade,lammps",
            value_delimiter = ','
        )]
        code: Vec<String>,
        #[command(flatten)]
        args: ShearArgs,
    },
    /// Plan and run every run of a profile (codes x volumes x replicas) in a
    /// run store; finished runs are kept, interrupted ones continued, failed
    /// ones retried; ends with the report and gate of the store's results.
    Sweep {
        #[command(flatten)]
        sweep: SweepArgs,
    },
    /// The nightly job: a sweep (default: every code on the crosscode
    /// profile), its report and gate, and the night's coefficients and
    /// cross-code differences appended to a history, with trend figures; the
    /// gate also fails when the newest night leaves its tolerance band.
    Nightly {
        #[command(flatten)]
        sweep: SweepArgs,
        /// History directory (history.csv, trend/).
        #[arg(long)]
        history: PathBuf,
        /// The night's id (default: today's UTC date); a night run again
        /// replaces its own rows.
        #[arg(long)]
        night: Option<String>,
    },
    /// The run store: list runs, run one (what Slurm array tasks call).
    Store {
        #[command(subcommand)]
        action: StoreAction,
    },
    /// The same work in native, LIGGGHTS and YADE, side by side: (a) the
    /// settled bed, (b) the crosscode shear cell; scaling and the paper-sweep
    /// projection on request.
    Bench {
        /// What to time and how.
        #[command(flatten)]
        opts: bench::Options,
        /// Write the results as JSON (hyperfine-style) to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write the tables as Markdown to this file.
        #[arg(long)]
        markdown: Option<PathBuf>,
    },
    /// One timed run of `wetcell bench` (internal: the argument is its spec as JSON).
    #[command(hide = true)]
    BenchRun {
        /// The run's spec.
        spec: String,
    },
}

#[derive(clap::Args, Clone)]
struct ShearArgs {
    /// Simulated shear time in s (default: the case's time.duration; with
    /// --from, the time added to the parent's).
    #[arg(long)]
    duration: Option<f64>,
    /// Worker threads (default: all cores; results do not depend on it).
    #[arg(long)]
    threads: Option<usize>,
    /// Do not write particle and contact snapshots.
    #[arg(long)]
    no_snapshots: bool,
    /// The prepared state file (`shear`: the state to shear, needed unless
    /// --resume or --from; `run`, `reproduce`: use it instead of preparing
    /// one).
    #[arg(long)]
    state: Option<PathBuf>,
}

/// Runs that stop when steady.
#[derive(clap::Args, Clone)]
struct SteadyArgs {
    /// Run until the full-cell torque is steady (MSER-5 start, no trend,
    /// enough effective samples) and its standard error is below
    /// --precision times its mean, checked at every snapshot interval; at
    /// most --max-duration (then the summary says "not steady" and why).
    #[arg(long)]
    until_steady: bool,
    /// With --until-steady: standard error / mean to reach (default 0.02).
    #[arg(long, requires = "until_steady")]
    precision: Option<f64>,
    /// With --until-steady: minimum effective samples (default 30).
    #[arg(long, requires = "until_steady")]
    min_n_eff: Option<f64>,
    /// With --until-steady: longest simulated time, s (default the case's
    /// time.duration).
    #[arg(long, requires = "until_steady")]
    max_duration: Option<f64>,
    /// Keep a checkpoint at every snapshot interval (branch points).
    #[arg(long)]
    keep_checkpoints: bool,
    /// Wall seconds between checkpoints besides those at every snapshot
    /// interval (default 600: a kill loses at most 10 minutes).
    #[arg(long)]
    checkpoint_every: Option<f64>,
}

impl SteadyArgs {
    fn criteria(&self) -> Option<wetcell::analysis::plateau::Criteria> {
        self.until_steady
            .then(|| wetcell::analysis::plateau::Criteria {
                precision: self
                    .precision
                    .unwrap_or(wetcell::orchestrate::campaign::DEFAULT_PRECISION),
                min_n_eff: self.min_n_eff.unwrap_or(30.0),
                ..Default::default()
            })
    }
}

#[derive(clap::Args, Clone)]
struct SweepArgs {
    /// Profile name or case file.
    #[arg(long)]
    profile: String,
    /// Codes, comma separated (missing ones are skipped, and said so).
    #[arg(long, default_value = "native", value_delimiter = ',')]
    codes: Vec<String>,
    /// Bridge volumes with units, comma separated (default: the profile's sweep).
    #[arg(long, value_delimiter = ',')]
    vb: Vec<String>,
    /// Replicas per code and volume (replica k > 0 starts from the prepared
    /// state with velocities perturbed by 1e-6 m/s, seeded by k).
    #[arg(long, default_value_t = 1)]
    replicas: u32,
    /// The run store directory.
    #[arg(long)]
    store: PathBuf,
    /// Cores the workers share (default: all of this machine's); with
    /// --executor slurm, the cores of each native array task.
    #[arg(long)]
    cores: Option<usize>,
    /// Threads of each native run (default: cores shared out among the runs).
    #[arg(long)]
    threads: Option<usize>,
    /// Simulated shear time in s (default: the case's time.duration).
    #[arg(long)]
    duration: Option<f64>,
    /// Do not write particle and contact snapshots.
    #[arg(long)]
    no_snapshots: bool,
    /// Where runs run: `local` workers, or `slurm` job arrays (sbatch).
    #[arg(long, default_value = "local")]
    executor: String,
    /// With --executor slurm: write the batch scripts, submit nothing.
    #[arg(long)]
    dry_run: bool,
    /// Seconds between progress lines.
    #[arg(long, default_value_t = 10.0)]
    progress_every: f64,
}

#[derive(Subcommand)]
enum StoreAction {
    /// List the runs with their state (pending, running, done, failed with the reason).
    Ls {
        /// The run store directory.
        #[arg(long)]
        store: PathBuf,
    },
    /// Run one run of the store to its end (Slurm array tasks call this).
    Exec {
        /// The run store directory.
        #[arg(long)]
        store: PathBuf,
        /// The run's key (see `wetcell store ls`).
        #[arg(long)]
        key: String,
        /// Worker threads of a native run.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Who runs it, recorded in the run's status.
        #[arg(long, default_value = "local")]
        executor: String,
    },
    /// Prepare a profile's state in the store (a Slurm job calls this).
    Prepare {
        /// The run store directory.
        #[arg(long)]
        store: PathBuf,
        /// Profile name or case file.
        #[arg(long)]
        profile: String,
        /// Worker threads.
        #[arg(long)]
        threads: Option<usize>,
    },
}

#[derive(Subcommand)]
enum CaseAction {
    /// Print the fully resolved case (profile name or file) as TOML with units.
    Show {
        /// Profile name or case file.
        case: String,
    },
    /// Validate case files; every problem is reported with file, line and field.
    Check {
        /// Case files (or profile names).
        files: Vec<String>,
    },
    /// List the built-in profiles.
    List,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn threads(t: Option<usize>) -> usize {
    t.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    })
}

fn parse_vb(text: &str) -> Result<f64> {
    parse_volume_flag(text, "--vb")
}

/// A volume flag's value with its unit, m^3 (checked against the case by
/// [`check_runs`]).
fn parse_volume_flag(text: &str, flag: &str) -> Result<f64> {
    units::parse_volume(text)
        .map_err(|e| anyhow::anyhow!("{flag} {text}: {e} (for example {flag} 14nl)"))
}

/// The values of a volume flag, m^3.
fn parse_volumes(vb: &[String], flag: &str) -> Result<Vec<f64>> {
    vb.iter().map(|t| parse_volume_flag(t, flag)).collect()
}

/// Each volume with the run's duration through the checks of the case
/// fields they override (`contact.bridge.volume`, `time.duration`), before
/// any work starts.
fn check_runs(
    case: &wetcell::case::Case,
    volumes_m3: &[f64],
    duration_s: Option<f64>,
) -> Result<()> {
    let d = duration_s.unwrap_or(case.spec.time.duration);
    for &v in volumes_m3 {
        case.with_run(
            v,
            d,
            &format!(
                "--vb {} / --duration {} s",
                units::format_volume_nl(v),
                units::fmt_num(d)
            ),
        )?;
    }
    Ok(())
}

/// The volumes of a sweep or campaign, m^3: `--vb`, else the profile's
/// default sweep, else the case's own volume.
fn sweep_volumes(case: &wetcell::case::Case, vb: &[String]) -> Result<Vec<f64>> {
    let vb = if vb.is_empty() {
        default_volumes(&case.spec.name)
    } else {
        vb.to_vec()
    };
    if vb.is_empty() {
        Ok(vec![case.bridge_volume])
    } else {
        parse_volumes(&vb, "--vb")
    }
}

/// The bridge volumes a profile's sweep runs by default: the paper's ten
/// for `paper`, three for the smoke profiles (enough for a line with one
/// degree of freedom), the case's own otherwise.
fn default_volumes(name: &str) -> Vec<String> {
    let v: &[&str] = match name {
        "paper" => &[
            "0nl", "1nl", "2nl", "4.2nl", "8nl", "14nl", "20nl", "75nl", "140nl", "200nl",
        ],
        "smoke" | "crosscode-smoke" | "crosscode" => &["0nl", "20nl", "200nl"],
        _ => &[],
    };
    v.iter().map(|s| s.to_string()).collect()
}

fn gate(
    report: &std::path::Path,
    golden: Option<PathBuf>,
    junit: Option<&std::path::Path>,
    write_golden: Option<&std::path::Path>,
    sigmas: f64,
    extra: Vec<wetcell::report::junit::TestCase>,
) -> Result<ExitCode> {
    let r = wetcell::report::gate::read_report(report)?;
    let profile = wetcell::report::gate::profile_of(&r);
    if let Some(p) = write_golden {
        let g = wetcell::report::gate::golden_from(
            &r,
            &profile,
            sigmas,
            &format!(
                "wetcell {} report {} (commit {})",
                env!("CARGO_PKG_VERSION"),
                report.display(),
                r.commit.as_deref().unwrap_or("unknown")
            ),
        );
        wetcell::files::output::write_atomic(p, serde_json::to_string_pretty(&g)?.as_bytes())?;
        println!("wrote {} ({} values)", p.display(), g.values.len());
        return Ok(ExitCode::SUCCESS);
    }
    let (g, gname) = match &golden {
        Some(p) => (
            Some(wetcell::report::gate::read_golden(p)?),
            p.display().to_string(),
        ),
        None => (
            wetcell::report::gate::built_in(&profile)?,
            format!("reference/golden/{profile}.json, built in"),
        ),
    };
    match &g {
        Some(g) => wetcell::report::gate::applies(&r, g, &profile)
            .map_err(|e| anyhow::anyhow!("{gname}: {e}"))?,
        None => println!(
            "no golden file for profile `{profile}` (none built in, no --golden): only the verdicts are checked"
        ),
    }
    let mut checks = wetcell::report::gate::checks(&r, g.as_ref());
    checks.extend(extra);
    let failed = checks.iter().filter(|c| c.failure.is_some()).count();
    for c in &checks {
        match &c.failure {
            Some(f) => println!("FAIL {}: {f}", c.classname),
            None => println!(
                "ok   {}: {}",
                c.classname,
                c.system_out.as_deref().unwrap_or(&c.name)
            ),
        }
    }
    if let Some(j) = junit {
        wetcell::report::junit::write(j, "wetcell gate", &checks)?;
        println!("wrote {}", j.display());
    }
    println!(
        "gate: {} checks, {failed} failed{}",
        checks.len(),
        g.map(|_| format!(" (golden {gname})")).unwrap_or_default()
    );
    Ok(if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn sweep_cmd(a: &SweepArgs, nightly: Option<&sweep::Nightly>) -> Result<ExitCode> {
    use wetcell::orchestrate::store::Store;
    let store = Store::open(&a.store)?;
    let lock = store.lock(&format!("wetcell sweep --profile {}", a.profile))?;
    if let Some(m) = &lock.replaced_stale {
        println!("{m}");
    }
    let case = profiles::load(&a.profile)?;
    let volumes_m3 = sweep_volumes(&case, &a.vb)?;
    check_runs(&case, &volumes_m3, a.duration)?;
    let cores = threads(a.cores);
    let opts = sweep::SweepOptions {
        profile: a.profile.clone(),
        codes: a.codes.clone(),
        volumes_m3,
        replicas: a.replicas,
        duration_s: a.duration,
        snapshots: !a.no_snapshots,
        cores,
        threads_per_run: a.threads,
    };
    let say = |s: String| {
        use std::io::Write;
        println!("{s}");
        std::io::stdout().flush().ok();
    };
    let slurm = match a.executor.as_str() {
        "local" => false,
        "slurm" => true,
        other => anyhow::bail!("--executor {other}: expected local or slurm"),
    };
    if slurm && !a.dry_run {
        wetcell::orchestrate::slurm::check_available()?;
    }
    if slurm && !store.state_dir(&case).join("state.csv").exists() {
        // The preparation as a Slurm job of its own (a dry run only writes
        // its script: the runs cannot be planned without the state).
        wetcell::orchestrate::slurm::prepare(&store, &a.profile, cores, a.dry_run, &say)?;
        if a.dry_run {
            return Ok(ExitCode::SUCCESS);
        }
    }
    let plan = sweep::plan(&store, &opts, cores, &mut |s| say(s))?;
    for s in &plan.skipped {
        say(format!("skipped {s}"));
    }
    let todo = sweep::todo(&store, &plan, &mut |s| say(s))?;
    let nt = sweep::native_threads(a.threads, cores, todo.len());
    say(format!(
        "sweep `{}` in {}: {} runs planned, {} done before, {} to do; {} cores, {} threads per native run, executor {}",
        plan.case.spec.name,
        store.root.display(),
        plan.runs.len(),
        plan.runs.len() - todo.len(),
        todo.len(),
        cores,
        nt,
        a.executor
    ));
    let failures = if slurm {
        let f = wetcell::orchestrate::slurm::run(&store, &todo, &plan.case, nt, a.dry_run, &say)?;
        if a.dry_run {
            return Ok(ExitCode::SUCCESS);
        }
        f
    } else {
        sweep::run_local(
            &store,
            &todo,
            &plan.case,
            cores,
            nt,
            std::time::Duration::from_secs_f64(a.progress_every.max(0.1)),
            &say,
        )?
    };
    let keys: Vec<String> = plan.runs.iter().map(|r| r.0.clone()).collect();
    print!("{}", store.table_of(Some(&keys))?);
    let dirs = sweep::done_dirs(&store, &plan)?;
    let mut code = ExitCode::SUCCESS;
    if dirs.is_empty() {
        say("no finished runs: no report".into());
    } else {
        let rdir = store.root.join("report");
        let golden = wetcell::report::gate::built_in(&plan.case.spec.name)?;
        match sweep::report(&dirs, &rdir, golden.as_ref(), nightly) {
            Ok(history_checks) => {
                if let Some(n) = nightly {
                    say(format!(
                        "history: {} ({} checks of the newest night), trend figures in {}",
                        n.history
                            .join(wetcell::orchestrate::history::FILE)
                            .display(),
                        history_checks.len(),
                        n.history.join("trend").display()
                    ));
                }
                say(format!("report: {}", rdir.join("index.html").display()));
                code = gate(
                    &rdir,
                    None,
                    Some(&store.root.join("gate.xml")),
                    None,
                    3.0,
                    history_checks,
                )?;
            }
            Err(e) if !failures.is_empty() => say(format!("no report: {e:#}")),
            Err(e) => return Err(e),
        }
    }
    if !failures.is_empty() {
        for f in &failures {
            say(format!("failed: {} [{}]: {}", f.run, f.key, f.reason));
        }
        say(format!(
            "{} of {} runs failed; every finished run is kept: start the same sweep again to retry only the failed ones",
            failures.len(),
            plan.runs.len()
        ));
        return Ok(ExitCode::from(2));
    }
    drop(lock);
    Ok(code)
}

/// The options of `wetcell campaign`.
#[derive(clap::Args, Clone)]
struct CampaignArgs {
    /// Profile name or case file.
    #[arg(long, default_value = "paper")]
    profile: String,
    /// The run store (keep it outside the working tree).
    #[arg(long)]
    store: PathBuf,
    /// Bridge volumes with units (default: the profile's sweep); 0 nl is
    /// the pre-shear's continuation.
    #[arg(long, value_delimiter = ',')]
    vb: Vec<String>,
    /// Volumes also run directly from the settled packing, to check the
    /// branch shortcut (0 nl: the pre-shear is that run).
    #[arg(long, value_delimiter = ',')]
    direct: Vec<String>,
    /// Required standard error / mean of each run's torque (0.02: 2 %).
    #[arg(long, default_value_t = wetcell::orchestrate::campaign::DEFAULT_PRECISION)]
    precision: f64,
    /// The pre-shear's precision: it only needs a steady state to branch
    /// from (the 0 nl branch continues it until --precision).
    #[arg(long, default_value_t = wetcell::orchestrate::campaign::DEFAULT_PRE_PRECISION)]
    pre_precision: f64,
    /// Minimum effective number of independent torque samples.
    #[arg(long, default_value_t = 30.0)]
    min_n_eff: f64,
    /// Longest simulated time of any run, s.
    #[arg(long, default_value_t = 200.0)]
    max_duration: f64,
    /// Cores the runs share (default: all).
    #[arg(long)]
    cores: Option<usize>,
    /// Threads of each run.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Wall seconds between checkpoints (a kill loses at most this).
    #[arg(long, default_value_t = 600.0)]
    checkpoint_every: f64,
    /// Seconds between progress lines.
    #[arg(long, default_value_t = 60.0)]
    progress_every: f64,
    /// Do not write particle and contact snapshots.
    #[arg(long)]
    no_snapshots: bool,
    /// Where campaign.json, campaign.md, the time series and the report
    /// go (default: STORE/campaign).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run nothing: write the campaign's results as they stand.
    #[arg(long)]
    status: bool,
    /// Change a case field for every run, KEY=VALUE (repeatable), e.g.
    /// contact.normal.stiffness=100: the changed case gets its own
    /// preparation and pre-shear.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Change a contact law where the branches and direct runs start,
    /// KEY=VALUE (repeatable), e.g. contact.normal.damping=2e-3 or
    /// contact.bridge.radius=reduced: they share the pre-shear of the case
    /// without it.
    #[arg(long = "branch-set", value_name = "KEY=VALUE")]
    branch_set: Vec<String>,
}

fn campaign_cmd(a: CampaignArgs) -> Result<ExitCode> {
    use wetcell::orchestrate::campaign;
    let mut store = wetcell::orchestrate::store::Store::open(&a.store)?;
    if !(a.checkpoint_every.is_finite() && a.checkpoint_every > 0.0) {
        anyhow::bail!(
            "--checkpoint-every {}: expected a positive number of seconds",
            a.checkpoint_every
        );
    }
    store.checkpoint_wall_s = a.checkpoint_every;
    use wetcell::case::settings::{self, Setting};
    let set = Setting::parse_all(&a.set, "--set").map_err(anyhow::Error::msg)?;
    let branch_set =
        Setting::parse_all(&a.branch_set, "--branch-set").map_err(anyhow::Error::msg)?;
    let case = settings::apply(
        &profiles::load(&a.profile)?,
        &set,
        "--set",
        settings::Step::Rule,
    )?;
    let volumes_m3 = sweep_volumes(&case, &a.vb)?;
    let direct_m3 = parse_volumes(&a.direct, "--direct")?;
    check_runs(&case, &volumes_m3, Some(a.max_duration))?;
    check_runs(&case, &direct_m3, Some(a.max_duration))?;
    let cores = threads(a.cores);
    let opts = campaign::CampaignOptions {
        profile: a.profile.clone(),
        volumes_m3,
        direct_m3,
        criteria: wetcell::analysis::plateau::Criteria {
            precision: a.precision,
            min_n_eff: a.min_n_eff,
            ..Default::default()
        },
        pre_precision: a.pre_precision,
        max_duration_s: a.max_duration,
        cores,
        threads: a.threads.clamp(1, cores.max(1)),
        snapshots: !a.no_snapshots,
        checkpoint_wall_s: a.checkpoint_every,
        set,
        branch_set,
    };
    let say = |s: String| {
        use std::io::Write;
        println!("{s}");
        std::io::stdout().flush().ok();
    };
    let command: String = std::env::args().collect::<Vec<_>>().join(" ");
    let out = a.out.clone().unwrap_or_else(|| store.root.join("campaign"));
    let lock = if a.status {
        None
    } else {
        let l = store.lock(&format!("wetcell campaign --profile {}", a.profile))?;
        if let Some(m) = &l.replaced_stale {
            say(m.clone());
        }
        Some(l)
    };
    let plan = campaign::plan(&store, &opts, !a.status, &mut |s| say(s))?;
    say(format!(
        "campaign `{}` in {}: pre-shear [{}], {} branched volumes, {} direct runs; precision {} %, at most {} s each; {} cores, {} thread(s) per run; keys hold `{}` (commits that change no result keep them)",
        plan.case.spec.name,
        store.root.display(),
        plan.pre.0,
        plan.branches.len(),
        plan.direct.len(),
        wetcell::units::percent(opts.criteria.precision),
        opts.max_duration_s,
        cores,
        opts.threads,
        wetcell::orchestrate::store::physics_id()
    ));
    say(campaign::progress_line(&store, &plan, cores));
    let mut failures = Vec::new();
    if !a.status {
        failures = campaign::run_local(
            &store,
            &plan,
            &opts,
            std::time::Duration::from_secs_f64(a.progress_every.max(0.1)),
            &say,
        )?;
    }
    let summary = campaign::summary(&store, &plan, cores);
    campaign::write(&out, &store, &plan, &summary, &command)?;
    say(format!(
        "campaign results: {}",
        out.join("campaign.md").display()
    ));
    let keys: Vec<String> = plan.all().iter().map(|r| r.0.clone()).collect();
    print!("{}", store.table_of(Some(&keys))?);
    let dirs = campaign::report_dirs(&store, &plan)?;
    if dirs.len() >= 2 {
        let rdir = out.join("report");
        // No golden gate here: the golden files hold runs from the prepared
        // state (sweeps, reproduce, the nightly check), while a campaign's
        // branches start from the end of its pre-shear.
        sweep::report(&dirs, &rdir, None, None)?;
        say(format!("report: {}", rdir.join("index.html").display()));
    } else {
        say(format!(
            "{} finished run(s) of the pre-shear and branches: no report yet",
            dirs.len()
        ));
    }
    if !failures.is_empty() {
        for f in &failures {
            say(format!("failed: {} [{}]: {}", f.run, f.key, f.reason));
        }
        return Ok(ExitCode::from(2));
    }
    drop(lock);
    Ok(ExitCode::SUCCESS)
}

fn bar(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} steps, {per_sec}, ETA {eta} {msg}",
        )
        .unwrap()
        .progress_chars("=> "),
    );
    pb.set_prefix(what.to_string());
    pb
}

/// Progress lines for logs: when stderr is not a terminal (no progress bar
/// is drawn), a line at most every 10 s.
struct LogTicker {
    tty: bool,
    last: std::time::Instant,
}

impl LogTicker {
    fn new() -> LogTicker {
        use std::io::IsTerminal;
        LogTicker {
            tty: std::io::stderr().is_terminal(),
            last: std::time::Instant::now(),
        }
    }

    fn line(&mut self, msg: impl FnOnce() -> String) {
        if !self.tty && self.last.elapsed().as_secs_f64() >= 10.0 {
            eprintln!("{}", msg());
            self.last = std::time::Instant::now();
        }
    }
}

fn prepare(profile: &str, out: &std::path::Path, threads: usize) -> Result<PathBuf> {
    let case = profiles::load(profile)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let spinner = ProgressBar::new_spinner();
    let mut log = LogTicker::new();
    let start = std::time::Instant::now();
    println!(
        "{}",
        shearcell::Estimate::of_preparation(&case)?.line(threads)
    );
    let (st, rep) = shearcell::prepare(&case, threads, &mut |stage, t, ratio| {
        let msg = format!("{stage}: {t:.2} s simulated, kinetic/elastic = {ratio:.2e}");
        log.line(|| format!("[{:.0} s] {msg}", start.elapsed().as_secs_f64()));
        spinner.set_message(msg);
        spinner.tick();
    })?;
    spinner.finish_and_clear();
    let path = out.join("state.csv");
    state::write(&path, &st)?;
    std::fs::write(
        out.join("prepare.json"),
        serde_json::to_string_pretty(&rep)?,
    )?;
    println!(
        "prepared `{}`: {} mobile, {} inner and {} outer wall particles (mould of {}); surface at {:.4} m; \
         {:.3} s simulated in {:.1} s wall ({:.3e} particle-steps/s); kinetic/elastic = {:.1e}",
        case.spec.name,
        rep.mobile,
        rep.inner_wall,
        rep.outer_wall,
        rep.mould_particles,
        rep.surface_height_m,
        rep.simulated_s,
        rep.wall_s,
        rep.particle_steps_per_s,
        rep.kinetic_over_elastic
    );
    println!("wrote {} (sha256 {})", path.display(), st.hash());
    Ok(path)
}

fn shear_run(mut run: ShearRun, label: &str) -> Result<ShearSummary> {
    let first = run.opts.start_step;
    let total = run.total_steps() - first;
    let pb = bar(total, label);
    let done0 = run.sim.step_count() - first;
    pb.set_position(done0);
    let dt = run.case.dt;
    let mut log = LogTicker::new();
    let start = std::time::Instant::now();
    let until = run.opts.until_steady.is_some();
    if let Some(p) = &run.opts.parent {
        println!(
            "{label}: branched from {} at t = {:.3} s (step {}, {} nl) with V_b = {} nl",
            p.dir,
            p.time_s,
            p.step,
            p.volume_nl,
            run.opts.volume_m3 * 1e12
        );
    }
    let dir = run.dir.clone();
    let s = run.run(None, &mut |done, total| {
        pb.set_position(done);
        pb.set_message(format!("t = {:.3} s", (first + done) as f64 * dt));
        log.line(|| {
            let el = start.elapsed().as_secs_f64();
            let rate = (done - done0) as f64 / el.max(1e-9);
            let steady = if until {
                wetcell::orchestrate::campaign::latest_check(&dir)
                    .map(|r| {
                        format!(
                            ", torque {:.4e} +- {:.1} % (needs about {:.1} s of window, has {:.1} s){}",
                            r.check.mean,
                            100.0 * r.check.rel_se,
                            r.check.needed_window,
                            r.check.window_end - r.check.window_start,
                            if r.check.steady { ", steady" } else { ", not steady yet" }
                        )
                    })
                    .unwrap_or_default()
            } else {
                String::new()
            };
            format!(
                "[{el:.0} s] {label}: t = {:.3} s, step {done}/{total} of this run, {rate:.0} steps/s, at most {:.0} s left{steady}",
                (first + done) as f64 * dt,
                (total - done) as f64 / rate.max(1e-9)
            )
        });
    })?;
    pb.finish_and_clear();
    println!(
        "{label}: V_b = {} nl, t = {:.3} s ({} steps) after {:.1} s wall, {:.0} steps/s, particles {} mobile / {} inner / {} outer; stopped: {}",
        s.volume_nl, s.simulated_s, s.steps, s.wall_s, s.steps_per_s, s.particles[0], s.particles[1], s.particles[2], s.stopped
    );
    let w = s.window_s.unwrap_or((f64::NAN, f64::NAN));
    println!(
        "    full-cell torque over the steady window {:.3} to {:.3} s ({} samples): {:.5e} +- {:.1e} N m; contacts {:.0}, bridges {:.0}",
        w.0, w.1, s.samples, s.torque_mean_nm, s.torque_se_nm, s.contacts_mean, s.bridges_mean
    );
    println!("    wrote {}", run.dir.display());
    Ok(s)
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Prepare {
            profile,
            out,
            threads: t,
        } => {
            prepare(&profile, &out, threads(t))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Shear {
            vb,
            out,
            resume,
            from,
            at,
            steady,
            args,
        } => {
            let crit = steady.criteria();
            let run = match resume {
                Some(dir) => {
                    let d = if crit.is_some() {
                        steady.max_duration.or(args.duration)
                    } else {
                        args.duration
                    };
                    let mut r = ShearRun::resume_with(&dir, args.threads, d, crit)?;
                    if let Some(c) = steady.checkpoint_every {
                        r.opts.checkpoint_wall_s = c;
                    }
                    r.opts.keep_checkpoints |= steady.keep_checkpoints;
                    r.opts.check_with(&r.case)?;
                    if r.sim.step_count() >= r.total_steps() {
                        println!(
                            "{}: finished at t = {:.3} s (step {}); nothing to do (give a longer --duration to extend it)",
                            dir.display(),
                            r.sim.time(),
                            r.sim.step_count()
                        );
                        return Ok(ExitCode::SUCCESS);
                    }
                    r
                }
                None => {
                    let out = out.expect("clap: required");
                    let case = match (&from, &args.state) {
                        (Some(p), _) => {
                            let st = state::read(&p.join("state.csv"))?;
                            wetcell::case::parse("embedded case", &st.case_toml)?
                        }
                        (None, Some(s)) => {
                            let st = state::read(s)?;
                            wetcell::case::parse("embedded case", &st.case_toml)?
                        }
                        (None, None) => anyhow::bail!(
                            "wetcell shear: give --state FILE (a prepared state), --from RUN (branch) or --resume RUN"
                        ),
                    };
                    let duration = if crit.is_some() {
                        steady.max_duration.or(args.duration)
                    } else {
                        args.duration
                    }
                    .unwrap_or(case.spec.time.duration);
                    let opts = ShearOptions {
                        volume_m3: parse_vb(&vb.expect("clap: required"))?,
                        duration_s: duration,
                        threads: threads(args.threads),
                        snapshots: !args.no_snapshots,
                        until_steady: crit,
                        keep_checkpoints: steady.keep_checkpoints,
                        checkpoint_wall_s: steady
                            .checkpoint_every
                            .unwrap_or(shearcell::DEFAULT_CHECKPOINT_WALL_S),
                        ..ShearOptions::default()
                    };
                    match from {
                        Some(p) => ShearRun::branch(&p, at, opts, &out)?,
                        None => ShearRun::start(
                            args.state.as_ref().expect("checked above"),
                            opts,
                            &out,
                        )?,
                    }
                }
            };
            shear_run(run, "shear")?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Campaign { args } => campaign_cmd(args),
        Command::Effects { base, variant, out } => {
            let pair = |a: &str, flag: &str| -> Result<(String, PathBuf)> {
                // The name may hold `=` (a setting), a path rarely does.
                match a.rsplit_once('=') {
                    Some((n, p)) if !n.trim().is_empty() && !p.trim().is_empty() => {
                        Ok((n.trim().to_string(), PathBuf::from(p.trim())))
                    }
                    _ => anyhow::bail!(
                        "{flag} {a}: expected NAME=PATH (a name for the table, the campaign.json)"
                    ),
                }
            };
            let (bn, bp) = pair(&base, "--base")?;
            let vs = variant
                .iter()
                .map(|v| pair(v, "--variant"))
                .collect::<Result<Vec<_>>>()?;
            let cmd = std::env::args().collect::<Vec<_>>().join(" ");
            let md = wetcell::orchestrate::campaign::write_effects((&bn, &bp), &vs, &out, &cmd)?;
            println!("{md}");
            Ok(ExitCode::SUCCESS)
        }
        Command::Run {
            profile,
            vb,
            out,
            code,
            args,
        } if code.iter().any(|c| c != "native") => {
            let case = profiles::load(&profile)?;
            let vols: Vec<f64> = if vb.is_empty() {
                vec![case.bridge_volume]
            } else {
                parse_volumes(&vb, "--vb")?
            };
            check_runs(&case, &vols, args.duration)?;
            let t = threads(args.threads);
            let duration = args.duration.unwrap_or(case.spec.time.duration);
            let cell = shearcell::Cell::of(&case)?;
            let mut names = Vec::new();
            for c in &code {
                for n in CodeName::parse_list(c, "--code")? {
                    if !names.contains(&n) {
                        names.push(n);
                    }
                }
            }
            let mut codes: Vec<(CodeName, Box<dyn wetcell_adapters::Code>)> = Vec::new();
            for name in names {
                let c = name.open(name.run_width(t));
                if name.is_external() {
                    match c.version() {
                        Ok(v) => println!("{name}: {v}"),
                        Err(e) => {
                            println!("skipped {name}: {e}");
                            continue;
                        }
                    }
                }
                codes.push((name, c));
            }
            let state = match &args.state {
                Some(p) => p.clone(),
                None => prepare(&profile, &out.join("prepare"), t)?,
            };
            let st = state::read(&state)?;
            shearcell::check_state(&st, &case, &state)?;
            let mut table = Vec::new();
            let mut skipped = Vec::new();
            for v in vols {
                let base = shearcell::crosscode_job(&case, &st, v, duration)?;
                // Every code runs its own laws; native also runs every
                // other code's laws (codes::plan).
                let present: Vec<CodeName> = codes.iter().map(|c| c.0).collect();
                for (name, laws) in wetcell::codes::plan(&present) {
                    let c = codes
                        .iter()
                        .find(|c| c.0 == name)
                        .expect("planned")
                        .1
                        .as_ref();
                    let job = laws.apply(&base);
                    let job = &job;
                    // Native's twin of a peer's laws only where the peer can
                    // run the job (LAMMPS: dry only).
                    if let Some(peer) = present.iter().find(|p| {
                        !name.is_external()
                            && p.is_external()
                            && p.own_laws() == laws
                            && laws != wetcell::codes::Laws::Profile
                    }) {
                        if let Err(e) = peer.open(1).check(job) {
                            println!("skipped {name} with {laws} laws on `{}`: {e}", job.name);
                            continue;
                        }
                    }
                    let tag = laws.dir_tag(name);
                    let dir = out.join(format!("{}{tag}-vb-{}nl", c.name(), v * 1e12));
                    println!(
                        "running {} on `{}` ({} particles, {} steps) in {} ...",
                        c.name(),
                        job.name,
                        job.particles.len(),
                        job.steps,
                        dir.display()
                    );
                    let o = match wetcell_adapters::run_job(c, job, Some(&dir)) {
                        Ok(o) => o,
                        Err(e @ wetcell_adapters::AdapterError::Unsupported { .. }) if cell.n != 1 => anyhow::bail!(
                            "{e}; profile `{profile}` is a {} degree sector: use a full 360 degree profile such as crosscode-smoke",
                            360 / cell.n
                        ),
                        Err(e @ wetcell_adapters::AdapterError::Unsupported { .. }) => {
                            println!("skipped {} on `{}`: {e}", c.name(), job.name);
                            skipped.push(format!("{} {} nl: {e}", c.name(), v * 1e12));
                            continue;
                        }
                        Err(e) => return Err(e.into()),
                    };
                    let s = shearcell::write_crosscode_outputs(
                        &dir,
                        &case,
                        &st,
                        v,
                        c.name(),
                        laws,
                        &o,
                    )?;
                    table.push((
                        v * 1e12,
                        c.name(),
                        laws,
                        s.torque_mean_nm,
                        s.torque_se_nm,
                        s.samples,
                        o.wall_s,
                    ));
                }
            }
            println!(
                "\n{:>10} {:>10} {:>8} {:>14} {:>12} {:>8} {:>10}",
                "V_b [nl]", "code", "laws", "torque [N m]", "s.e. [N m]", "samples", "wall [s]"
            );
            for (v, c, laws, m, se, n, w) in &table {
                println!("{v:>10} {c:>10} {laws:>8} {m:>14.5e} {se:>12.2e} {n:>8} {w:>10.1}");
            }
            println!("({})", wetcell::codes::Laws::legend());
            println!("(full-cell torque of the walls on the material, eq. 8, mean over the second half; block-averaged standard error)");
            for s in &skipped {
                println!("skipped: {s}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Run {
            profile,
            vb,
            out,
            args,
            ..
        } => {
            let case = profiles::load(&profile)?;
            let vols: Vec<f64> = if vb.is_empty() {
                vec![case.bridge_volume]
            } else {
                parse_volumes(&vb, "--vb")?
            };
            check_runs(&case, &vols, args.duration)?;
            let t = threads(args.threads);
            println!("native engine only; LIGGGHTS, YADE and LAMMPS: not asked (`--code native,liggghts,yade,lammps` runs them too, on full 360 degree profiles such as crosscode-smoke)");
            let state = match &args.state {
                Some(p) => p.clone(),
                None => prepare(&profile, &out.join("prepare"), t)?,
            };
            let mut rows = Vec::new();
            for v in vols {
                let opts = ShearOptions {
                    volume_m3: v,
                    duration_s: args.duration.unwrap_or(case.spec.time.duration),
                    threads: t,
                    snapshots: !args.no_snapshots,
                    ..ShearOptions::default()
                };
                let dir = out.join(format!("vb-{}nl", v * 1e12));
                if dir.join("checkpoint.bin").exists() {
                    // A finished run of the same state and options is kept,
                    // not redone; anything else is the user's to decide.
                    let same_state =
                        std::fs::read(dir.join("state.csv")).ok() == std::fs::read(&state).ok();
                    let same_opts = std::fs::read_to_string(dir.join("run.json"))
                        .ok()
                        .and_then(|t| serde_json::from_str::<ShearOptions>(&t).ok())
                        .is_some_and(|o| {
                            o.volume_m3 == opts.volume_m3
                                && o.duration_s == opts.duration_s
                                && o.snapshots == opts.snapshots
                        });
                    let finished = std::fs::read_to_string(dir.join("summary.json"))
                        .ok()
                        .and_then(|t| serde_json::from_str::<ShearSummary>(&t).ok())
                        .filter(|s| (s.simulated_s - opts.duration_s).abs() < case.dt);
                    match finished {
                        Some(s) if same_state && same_opts => {
                            println!(
                                "{}: finished run of the same state and options, kept",
                                dir.display()
                            );
                            rows.push(s);
                            continue;
                        }
                        _ => anyhow::bail!("{} already holds another or an unfinished run: remove it, or continue it with `wetcell shear --resume {}`", dir.display(), dir.display()),
                    }
                }
                let run = ShearRun::start(&state, opts, &dir)?;
                rows.push(shear_run(run, &format!("shear {} nl", v * 1e12))?);
            }
            println!(
                "\n{:>10} {:>14} {:>12} {:>10} {:>10} {:>10}",
                "V_b [nl]", "torque [N m]", "s.e. [N m]", "t [s]", "wall [s]", "steps/s"
            );
            for s in &rows {
                println!(
                    "{:>10} {:>14.5e} {:>12.2e} {:>10.3} {:>10.1} {:>10.0}",
                    s.volume_nl,
                    s.torque_mean_nm,
                    s.torque_se_nm,
                    s.simulated_s,
                    s.wall_s,
                    s.steps_per_s
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Report {
            runs,
            out,
            cg_width,
            band_fraction,
            sensitivity,
        } => {
            let opts = wetcell::report::Options {
                cg_width_d: cg_width,
                band_fraction,
                ..Default::default()
            };
            wetcell::report::check_out_dir(&out)?;
            let (mut rep, analysed) = wetcell::report::build(&runs, &opts)?;
            if sensitivity {
                let dirs = wetcell::report::find_runs(&runs)?;
                rep.sensitivity = wetcell::report::sensitivity(&dirs, &opts)?;
            }
            wetcell::report::write(&out, &rep, &analysed)?;
            println!(
                "report of {} runs: {}, {}, {}",
                rep.runs.len(),
                out.join("index.html").display(),
                out.join("report.md").display(),
                out.join("summary.json").display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Golden {
            campaign,
            window_s,
            sigmas,
            out,
        } => {
            let (summary, series) = wetcell::orchestrate::campaign::read_with_series(&campaign)?;
            let series: Vec<wetcell::orchestrate::campaign::CampaignSeries> = series
                .into_iter()
                .map(|(k, ts)| wetcell::orchestrate::campaign::CampaignSeries {
                    run: &summary.runs[k],
                    t: ts.t,
                    torque: ts.torque_full,
                })
                .collect();
            let (g, spread) = wetcell::orchestrate::campaign::golden_from_campaign(
                &summary,
                &series,
                window_s,
                sigmas,
                &format!(
                    "wetcell {} (commit {}): wetcell golden --campaign {} --window-s {window_s} --sigmas {sigmas}",
                    env!("CARGO_PKG_VERSION"),
                    wetcell::COMMIT,
                    campaign.display()
                ),
            )
            .map_err(|e| anyhow::anyhow!("{}: {e:#}", campaign.display()))?;
            wetcell::files::output::write_atomic(
                &out,
                serde_json::to_string_pretty(&g)?.as_bytes(),
            )?;
            println!(
                "spread of a {window_s} s mean: {:.2} % of the value ({} windows of {} runs, {} degrees of freedom)",
                100.0 * spread.rel_sd,
                spread.windows,
                spread.runs,
                spread.dof
            );
            for v in &g.values {
                println!(
                    "  {:<28} {:>13.5e} {:<4} tolerance {:>10.3e} ({:.1} %)",
                    v.key,
                    v.value,
                    v.unit,
                    v.tolerance,
                    100.0 * v.tolerance / v.value.abs()
                );
            }
            println!("wrote {} ({} values)", out.display(), g.values.len());
            Ok(ExitCode::SUCCESS)
        }
        Command::Gate {
            report,
            write_golden,
            sigmas,
            replica_reports,
            ..
        } if !replica_reports.is_empty() => {
            let mut reps = vec![wetcell::report::gate::read_report(&report)?];
            for r in &replica_reports {
                reps.push(wetcell::report::gate::read_report(r)?);
            }
            let profile = wetcell::report::gate::profile_of(&reps[0]);
            let mut dirs = vec![report.display().to_string()];
            dirs.extend(replica_reports.iter().map(|r| r.display().to_string()));
            let g = wetcell::report::gate::golden_from_replicas(
                &reps,
                &profile,
                sigmas,
                &format!(
                    "wetcell {} (commit {}), reports {}",
                    env!("CARGO_PKG_VERSION"),
                    wetcell::COMMIT,
                    dirs.join(", ")
                ),
            );
            let p = write_golden.expect("clap: requires");
            wetcell::files::output::write_atomic(&p, serde_json::to_string_pretty(&g)?.as_bytes())?;
            println!(
                "wrote {} ({} values from {} replicas)",
                p.display(),
                g.values.len(),
                reps.len()
            );
            for v in &g.values {
                println!(
                    "  {:<36} {:>13.5e} {:<5} sd {:>10.3e} tolerance {:>10.3e}",
                    v.key,
                    v.value,
                    v.unit,
                    v.replica_sd.unwrap_or(f64::NAN),
                    v.tolerance
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Gate {
            report,
            golden,
            junit,
            write_golden,
            sigmas,
            ..
        } => gate(
            &report,
            golden,
            junit.as_deref(),
            write_golden.as_deref(),
            sigmas,
            Vec::new(),
        ),
        Command::Reproduce {
            profile,
            out,
            vb,
            code,
            args,
        } => {
            let case = profiles::load(&profile)?;
            let cell = shearcell::Cell::of(&case)?;
            let vb = if vb.is_empty() {
                default_volumes(&case.spec.name)
            } else {
                vb
            };
            let runs = out.join("runs");
            let code = if cell.n == 1 {
                code
            } else {
                if code.iter().any(|c| c != "native") {
                    println!("LIGGGHTS, YADE and LAMMPS: skipped, profile `{profile}` is a {} degree sector and they have no angular periodicity (crosscode-smoke and crosscode are 360 degree profiles)", 360 / cell.n);
                }
                vec!["native".to_string()]
            };
            run(Cli {
                command: Command::Run {
                    profile: profile.clone(),
                    vb,
                    out: runs.clone(),
                    code,
                    args,
                },
            })?;
            let (rep, analysed) =
                wetcell::report::build(&[runs], &wetcell::report::Options::default())?;
            let rdir = out.join("report");
            wetcell::report::write(&rdir, &rep, &analysed)?;
            println!("report: {}", rdir.join("index.html").display());
            gate(
                &rdir,
                None,
                Some(&out.join("gate.xml")),
                None,
                3.0,
                Vec::new(),
            )
        }
        Command::Sweep { sweep } => sweep_cmd(&sweep, None),
        Command::Nightly {
            sweep,
            history,
            night,
        } => {
            let night =
                night.unwrap_or_else(|| wetcell::orchestrate::store::utc_now()[..10].to_string());
            println!("night {night}: history in {}", history.display());
            sweep_cmd(&sweep, Some(&sweep::Nightly { history, night }))
        }
        Command::Store { action } => match action {
            StoreAction::Ls { store } => {
                let st = wetcell::orchestrate::store::Store::open(&store)?;
                print!("{}", st.table()?);
                Ok(ExitCode::SUCCESS)
            }
            StoreAction::Exec {
                store,
                key,
                threads,
                executor,
            } => {
                let st = wetcell::orchestrate::store::Store::open(&store)?;
                let spec = st.spec(&key)?;
                println!(
                    "running {} [{key}] with {threads} threads ({executor})",
                    spec.describe()
                );
                let mut log = LogTicker::new();
                let s = wetcell::orchestrate::store::execute(
                    &st,
                    &key,
                    threads,
                    &executor,
                    &mut |d, t| {
                        log.line(|| format!("{key}: step {d}/{t}"));
                    },
                )?;
                println!(
                    "done {} [{key}]: torque {:.5e} +- {:.1e} N m, {:.1} s wall",
                    spec.describe(),
                    s.torque_mean_nm,
                    s.torque_se_nm,
                    s.wall_s
                );
                Ok(ExitCode::SUCCESS)
            }
            StoreAction::Prepare {
                store,
                profile,
                threads: t,
            } => {
                let st = wetcell::orchestrate::store::Store::open(&store)?;
                let case = profiles::load(&profile)?;
                let p = sweep::prepared_state(&st, &case, threads(t), &mut |l| println!("{l}"))?;
                println!("state: {}", p.display());
                Ok(ExitCode::SUCCESS)
            }
        },
        Command::Case { action } => match action {
            CaseAction::Show { case } => {
                let c = profiles::load(&case)?;
                print!("{}", c.to_toml());
                Ok(ExitCode::SUCCESS)
            }
            CaseAction::Check { files } => {
                let mut bad = 0;
                for f in &files {
                    match profiles::load(f) {
                        Ok(c) => {
                            println!(
                                "{f}: ok (case `{}`, dt = {:e} s, {} steps)",
                                c.spec.name,
                                c.dt,
                                c.steps()
                            );
                            // A shear cell: what its preparation will need.
                            if let Ok(est) = shearcell::Estimate::of_preparation(&c) {
                                println!("  preparation {}", est.line(1));
                                if let Err(e) = est.check_memory() {
                                    bad += 1;
                                    eprintln!("{f}: {e}");
                                }
                            }
                        }
                        Err(e) => {
                            bad += 1;
                            eprintln!("{e}");
                        }
                    }
                }
                Ok(if bad == 0 {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::from(1)
                })
            }
            CaseAction::List => {
                for (name, _) in profiles::PROFILES {
                    let c = profiles::profile(name).expect("listed")?;
                    println!("{name:<12} {}", c.spec.description);
                }
                Ok(ExitCode::SUCCESS)
            }
        },
        Command::Micro { case, out, code } => {
            if let Some(f) = &case {
                let names: Vec<String> = micro::cases()
                    .iter()
                    .map(|c| c.name().to_string())
                    .collect();
                if !names.iter().any(|n| n.contains(f.as_str())) {
                    let mut kinds: Vec<&str> = names
                        .iter()
                        .map(|n| n.split('-').next().unwrap_or(n))
                        .collect();
                    kinds.dedup();
                    anyhow::bail!(
                        "--case {f}: selects none of the {} micro cases (a text their names contain, e.g. {}; `wetcell micro --case impact`); --case is not a case file",
                        names.len(),
                        kinds.join(", ")
                    );
                }
            }
            let all = code.trim() == "all";
            let names = CodeName::parse_list(&code, "--code")?;
            let codes: Vec<&str> = names.iter().map(|c| c.as_str()).collect();
            let mut rows = Vec::new();
            let mut skipped = Vec::new();
            for &name in &names {
                if name == CodeName::Native {
                    rows.extend(micro::run_all_native(case.as_deref())?);
                    continue;
                }
                let c = name.open(1);
                match c.version() {
                    Ok(v) => {
                        eprintln!("{name}: {v}");
                        let (r, s) = micro::run_all_external(c.as_ref(), case.as_deref())?;
                        rows.extend(r);
                        skipped.extend(s);
                    }
                    Err(e) if all => eprintln!("skipped {name}: {e}"),
                    Err(e) => return Err(e.into()),
                }
            }
            if codes.len() > 1 {
                print!("{}", micro::format_by_code(&rows, &codes));
            } else {
                print!("{}", micro::format_table(&rows));
            }
            for s in &skipped {
                println!("skipped {} on {}: {}", s.case, s.code, s.reason);
            }
            let failed = rows.iter().filter(|r| !r.pass).count();
            if codes.len() > 1 {
                println!("{} passed, {} failed", rows.len() - failed, failed);
            }
            std::fs::create_dir_all(&out)
                .with_context(|| format!("cannot create {}", out.display()))?;
            micro::write_csv(&rows, &out.join("micro.csv"))?;
            micro::write_json(&rows, &out.join("micro.json"))?;
            println!(
                "wrote {} and {}",
                out.join("micro.csv").display(),
                out.join("micro.json").display()
            );
            Ok(if failed == 0 {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        Command::Bench {
            opts,
            json,
            markdown,
        } => {
            let report = bench::run(&opts, &mut |m| eprintln!("{m}"))?;
            let md = bench::markdown::render(&report);
            println!("{md}");
            if let Some(path) = markdown {
                std::fs::write(&path, &md)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            if let Some(path) = json {
                let text = serde_json::to_string_pretty(&bench::json::export(&report))?;
                std::fs::write(&path, text)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::BenchRun { spec } => {
            let spec: bench::RunSpec =
                serde_json::from_str(&spec).context("bench-run: bad spec")?;
            let r = bench::run_worker(&spec)?;
            println!("{}", serde_json::to_string(&r)?);
            Ok(ExitCode::SUCCESS)
        }
    }
}
