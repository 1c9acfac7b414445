//! The `wetcell` command line: the arguments (clap), one file per subcommand
//! (or pair of related subcommands), and the dispatch.

mod bench;
mod campaign;
mod case;
mod gate;
mod micro;
mod progress;
mod report;
mod run;
mod shear;
mod store;
mod sweep;

use campaign::CampaignArgs;
use gate::gate;
use progress::*;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::process::ExitCode;
use wetcell::case::profiles;
use wetcell::cell::shearcell::{self, ShearOptions, ShearRun, ShearSummary};
use wetcell::codes::CodeName;
use wetcell::files::state;
use wetcell::units;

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
        #[arg(long, conflicts_with = "file")]
        case: Option<String>,
        /// Run your own case file instead (explicit particles in any
        /// geometry, native engine, for its time.duration): writes
        /// OUT/trajectory.csv and OUT/pairs.csv (the pair force against the
        /// gap and overlap).
        #[arg(long, value_name = "CASE.toml")]
        file: Option<PathBuf>,
        /// With --file: record every this many steps (and the last).
        #[arg(long, default_value_t = 1, requires = "file")]
        every: u64,
        /// Directory for micro.csv and micro.json (with --file: the CSV files).
        #[arg(long, default_value = "wetcell-out/micro")]
        out: PathBuf,
        /// Codes to run (comma separated), or all (the missing ones skipped).
        #[arg(long, default_value = "native", value_delimiter = ',')]
        code: Vec<wetcell::codes::CodeOrAll>,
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
    /// Campaigns of one setting pooled as replicas (each `campaign.json`,
    /// e.g. other `run.seed` preparations): per volume the steady torques
    /// pooled, T = T0 + b V_b^(1/3) fitted to all, and T0, b, b' compared
    /// with the paper, with the compute each verdict needs.
    Pool {
        /// A campaign, NAME=PATH of its campaign.json (repeatable).
        #[arg(long, value_name = "NAME=PATH", required = true)]
        campaign: Vec<String>,
        /// Where pool.md and pool.json go.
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
        /// Codes, comma separated: native (default), liggghts, yade, lammps. With more
        /// than native, every code runs the same job from the same state file
        /// (full 360 degree profiles only, e.g. crosscode-smoke).
        #[arg(long, default_value = "native", value_delimiter = ',')]
        code: Vec<CodeName>,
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
        /// fraction, p_min, window, bottom rows, shear-stress definition,
        /// kinetic part, contacts with wall particles) and tabulate their
        /// effect.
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
        code: Vec<CodeName>,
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
        opts: wetcell::bench::Options,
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
    codes: Vec<CodeName>,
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
    /// Where runs run: local workers, or Slurm job arrays (sbatch).
    #[arg(long, value_enum, default_value_t = wetcell::orchestrate::sweep::Executor::Local)]
    executor: wetcell::orchestrate::sweep::Executor,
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

pub fn main() -> ExitCode {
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

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        c @ (Command::Prepare { .. } | Command::Shear { .. }) => shear::run(c),
        c @ (Command::Campaign { .. } | Command::Effects { .. } | Command::Pool { .. }) => {
            campaign::run(c)
        }
        c @ (Command::Run { .. } | Command::Reproduce { .. }) => run::run(c),
        c @ Command::Report { .. } => report::run(c),
        c @ (Command::Golden { .. } | Command::Gate { .. }) => gate::run(c),
        c @ (Command::Sweep { .. } | Command::Nightly { .. }) => sweep::run(c),
        c @ Command::Store { .. } => store::run(c),
        c @ Command::Case { .. } => case::run(c),
        c @ Command::Micro { .. } => micro::run(c),
        c @ (Command::Bench { .. } | Command::BenchRun { .. }) => bench::run(c),
    }
}
