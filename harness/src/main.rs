//! The `wetcell` command: a thin layer over the `wetcell` library.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::process::ExitCode;
use wetcell::shearcell::{self, ShearOptions, ShearRun, ShearSummary};
use wetcell::{bench, micro, profiles, state, units};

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
        /// Codes to run: native, liggghts (comma separated), or all.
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
        /// State file written by `wetcell prepare`.
        #[arg(long, required_unless_present = "resume")]
        state: Option<PathBuf>,
        /// Bridge volume with its unit, e.g. 14nl or 0nl (dry).
        #[arg(long, required_unless_present = "resume")]
        vb: Option<String>,
        /// Run directory.
        #[arg(long, required_unless_present = "resume")]
        out: Option<PathBuf>,
        /// Continue the run in this directory from its last checkpoint.
        #[arg(long, conflicts_with_all = ["state", "vb", "out"])]
        resume: Option<PathBuf>,
        #[command(flatten)]
        args: ShearArgs,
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
        /// Tolerance of written golden values, in standard errors.
        #[arg(long, default_value_t = 3.0)]
        sigmas: f64,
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
        #[arg(long, default_value = "native,liggghts,yade", value_delimiter = ',')]
        code: Vec<String>,
        #[command(flatten)]
        args: ShearArgs,
    },
    /// The same work in native, LIGGGHTS and YADE, side by side: (a) the
    /// settled bed, (b) the crosscode shear cell; scaling and the paper-sweep
    /// projection on request.
    Bench {
        /// Works: bed (a), shear (b).
        #[arg(long, default_value = "bed,shear", value_delimiter = ',')]
        work: Vec<String>,
        /// Codes (missing ones are skipped with the reason).
        #[arg(long, default_value = "native,liggghts,yade", value_delimiter = ',')]
        codes: Vec<String>,
        /// Threads (native, YADE) and MPI ranks (LIGGGHTS) to time.
        #[arg(long, default_value = "1,2", value_delimiter = ',')]
        widths: Vec<usize>,
        /// Timed steps of the bed (a).
        #[arg(long, default_value_t = 20000)]
        steps: u64,
        /// Timed steps of the shear cell (b).
        #[arg(long, default_value_t = 2000)]
        shear_steps: u64,
        /// Timed runs per code and width, after one warm-up run.
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// Steps of the warm-up run (0: none).
        #[arg(long, default_value_t = 500)]
        warmup_steps: u64,
        /// Steps of the parity check of each peer against native (0: none).
        #[arg(long, default_value_t = 200)]
        parity_steps: u64,
        /// The bed: a profile or case file with a periodic-box geometry.
        #[arg(long, default_value = "bench-bed")]
        case: String,
        /// State file of the settled bed: read if it exists, else written after settling.
        #[arg(long)]
        bed: Option<PathBuf>,
        /// State of the crosscode cell for (b) (`wetcell prepare --profile crosscode --out DIR` writes DIR/state.csv).
        #[arg(long)]
        shear_state: Option<PathBuf>,
        /// Also time native beds of 2,500, 10,000, 40,000 and 160,000 particles
        /// (tiles of a settled 2,500 bed; this state file is read or written).
        #[arg(long)]
        scaling_bed: Option<PathBuf>,
        /// Particle-steps per size of the scaling series.
        #[arg(long, default_value_t = 4e7)]
        scaling_budget: f64,
        /// Also project the paper sweep from a prepared `paper` state (`wetcell prepare --profile paper`).
        #[arg(long)]
        paper_state: Option<PathBuf>,
        /// Steps timed per volume and thread count for the projection.
        #[arg(long, default_value_t = 1000)]
        paper_steps: u64,
        /// Directory of the runs' inputs and outputs (default: a temporary one).
        #[arg(long)]
        dir: Option<PathBuf>,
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
    /// Simulated shear time in s (default: the case's time.duration).
    #[arg(long)]
    duration: Option<f64>,
    /// Worker threads (default: all cores; results do not depend on it).
    #[arg(long)]
    threads: Option<usize>,
    /// Do not write particle and contact snapshots.
    #[arg(long)]
    no_snapshots: bool,
    /// `run` only: use this prepared state instead of preparing one.
    #[arg(long)]
    state: Option<PathBuf>,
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

/// An external code by name.
fn external(name: &str) -> Box<dyn wetcell_adapters::Code> {
    match name {
        "yade" => Box::new(wetcell_adapters::yade::Yade::default()),
        _ => Box::new(wetcell_adapters::liggghts::Liggghts::default()),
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
    units::parse_volume(text)
        .map_err(|e| anyhow::anyhow!("--vb {text}: {e} (for example --vb 14nl)"))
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

/// The golden file of a profile, if the repository has one.
fn golden_path(profile: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../reference/golden")
        .join(format!("{profile}.json"))
}

fn gate(
    report: &std::path::Path,
    golden: Option<PathBuf>,
    junit: Option<&std::path::Path>,
    write_golden: Option<&std::path::Path>,
    sigmas: f64,
) -> Result<ExitCode> {
    let r = wetcell::gate::read_report(report)?;
    let profile = r["runs"][0]["case"]
        .as_str()
        .unwrap_or("unknown")
        .to_string();
    if let Some(p) = write_golden {
        let g = wetcell::gate::golden_from(
            &r,
            &profile,
            sigmas,
            &format!(
                "wetcell {} report {} (commit {})",
                env!("CARGO_PKG_VERSION"),
                report.display(),
                r["commit"].as_str().unwrap_or("unknown")
            ),
        );
        wetcell::output::write_atomic(p, serde_json::to_string_pretty(&g)?.as_bytes())?;
        println!("wrote {} ({} values)", p.display(), g.values.len());
        return Ok(ExitCode::SUCCESS);
    }
    let gpath = golden.or_else(|| Some(golden_path(&profile)).filter(|p| p.exists()));
    let g = match &gpath {
        Some(p) => Some(wetcell::gate::read_golden(p)?),
        None => {
            println!("no golden file for profile `{profile}` (reference/golden/{profile}.json): only the verdicts are checked");
            None
        }
    };
    let checks = wetcell::gate::checks(&r, g.as_ref());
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
        wetcell::junit::write(j, "wetcell gate", &checks)?;
        println!("wrote {}", j.display());
    }
    println!(
        "gate: {} checks, {failed} failed{}",
        checks.len(),
        gpath
            .map(|p| format!(" (golden {})", p.display()))
            .unwrap_or_default()
    );
    Ok(if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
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
    let total = run.total_steps();
    let pb = bar(total, label);
    pb.set_position(run.sim.step_count());
    let dt = run.case.dt;
    let mut log = LogTicker::new();
    let start = std::time::Instant::now();
    let step0 = run.sim.step_count();
    let s = run.run(None, &mut |step, total| {
        pb.set_position(step);
        pb.set_message(format!("t = {:.3} s", step as f64 * dt));
        log.line(|| {
            let el = start.elapsed().as_secs_f64();
            let rate = (step - step0) as f64 / el.max(1e-9);
            format!(
                "[{el:.0} s] {label}: t = {:.3} s, step {step}/{total}, {rate:.0} steps/s, ETA {:.0} s",
                step as f64 * dt,
                (total - step) as f64 / rate.max(1e-9)
            )
        });
    })?;
    pb.finish_and_clear();
    println!(
        "{label}: V_b = {} nl, {:.3} s simulated ({} steps) in {:.1} s wall, {:.0} steps/s, particles {} mobile / {} inner / {} outer",
        s.volume_nl, s.simulated_s, s.steps, s.wall_s, s.steps_per_s, s.particles[0], s.particles[1], s.particles[2]
    );
    println!(
        "    full-cell torque (second half, {} samples): {:.5e} +- {:.1e} N m; contacts {:.0}, bridges {:.0}",
        s.samples, s.torque_mean_nm, s.torque_se_nm, s.contacts_mean, s.bridges_mean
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
            state,
            vb,
            out,
            resume,
            args,
        } => {
            let run = match resume {
                Some(dir) => ShearRun::resume(&dir, args.threads, args.duration)?,
                None => {
                    let state = state.expect("clap: required");
                    let st_case = state::read(&state)?;
                    let case = wetcell::case::parse("embedded case", &st_case.case_toml)?;
                    let opts = ShearOptions {
                        volume_m3: parse_vb(&vb.expect("clap: required"))?,
                        duration_s: args.duration.unwrap_or(case.spec.time.duration),
                        threads: threads(args.threads),
                        snapshots: !args.no_snapshots,
                    };
                    ShearRun::start(&state, opts, &out.expect("clap: required"))?
                }
            };
            shear_run(run, "shear")?;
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
                vb.iter().map(|v| parse_vb(v)).collect::<Result<_>>()?
            };
            let t = threads(args.threads);
            let duration = args.duration.unwrap_or(case.spec.time.duration);
            let cell = shearcell::Cell::of(&case)?;
            let mut codes: Vec<Box<dyn wetcell_adapters::Code>> = Vec::new();
            for c in &code {
                match c.as_str() {
                    "native" => codes.push(Box::new(wetcell::native::Native { threads: t })),
                    name @ ("liggghts" | "yade") => {
                        let c = external(name);
                        match c.version() {
                            Ok(v) => {
                                println!("{name}: {v}");
                                codes.push(c);
                            }
                            Err(e) => println!("skipped {name}: {e}"),
                        }
                    }
                    other => anyhow::bail!("--code {other}: expected native, liggghts or yade"),
                }
            }
            let state = match &args.state {
                Some(p) => p.clone(),
                None => prepare(&profile, &out.join("prepare"), t)?,
            };
            let st = state::read(&state)?;
            let mut table = Vec::new();
            let mut skipped = Vec::new();
            for v in vols {
                let base = shearcell::crosscode_job(&case, &st, v, duration)?;
                // YADE runs YADE's laws (clipped normal force, its Willett
                // law): the native engine runs them too, beside the profile's.
                let yade_job = shearcell::yade_parity(&base);
                let has_yade = codes.iter().any(|c| c.name() == "yade");
                let mut plan: Vec<(&dyn wetcell_adapters::Code, &wetcell_adapters::Job, &str)> =
                    Vec::new();
                for c in &codes {
                    if c.name() == "yade" {
                        plan.push((c.as_ref(), &yade_job, "yade"));
                    } else {
                        plan.push((c.as_ref(), &base, "profile"));
                        if c.name() == "native" && has_yade {
                            plan.push((c.as_ref(), &yade_job, "yade"));
                        }
                    }
                }
                for (c, job, laws) in plan {
                    let tag = if laws == "yade" && c.name() != "yade" {
                        "-yadelaws"
                    } else {
                        ""
                    };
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
                    let s = shearcell::write_crosscode_outputs(&dir, &case, &st, v, c.name(), &o)?;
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
            println!("(laws: `profile` = the case's laws, as LIGGGHTS runs them; `yade` = the normal force clipped at zero and YADE's Willett_analytic bridge, as YADE runs them)");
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
                vb.iter().map(|v| parse_vb(v)).collect::<Result<_>>()?
            };
            let t = threads(args.threads);
            println!("native engine only; LIGGGHTS and YADE: not asked (`--code native,liggghts,yade` runs them too, on full 360 degree profiles such as crosscode-smoke)");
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
        } => {
            let opts = wetcell::report::Options {
                cg_width_d: cg_width,
                band_fraction,
                ..Default::default()
            };
            let (rep, analysed) = wetcell::report::build(&runs, &opts)?;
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
        Command::Gate {
            report,
            golden,
            junit,
            write_golden,
            sigmas,
        } => gate(
            &report,
            golden,
            junit.as_deref(),
            write_golden.as_deref(),
            sigmas,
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
                    println!("LIGGGHTS and YADE: skipped, profile `{profile}` is a {} degree sector and they have no angular periodicity (crosscode-smoke and crosscode are 360 degree profiles)", 360 / cell.n);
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
            gate(&rdir, None, Some(&out.join("gate.xml")), None, 3.0)
        }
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
                        Ok(c) => println!(
                            "{f}: ok (case `{}`, dt = {:e} s, {} steps)",
                            c.spec.name,
                            c.dt,
                            c.steps()
                        ),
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
            let codes: Vec<&str> = match code.as_str() {
                "all" => vec!["native", "liggghts", "yade"],
                c => c.split(',').collect(),
            };
            let mut rows = Vec::new();
            let mut skipped = Vec::new();
            for c in &codes {
                match *c {
                    "native" => rows.extend(micro::run_all_native(case.as_deref())?),
                    name @ ("liggghts" | "yade") => {
                        let c = external(name);
                        match c.version() {
                            Ok(v) => {
                                eprintln!("{name}: {v}");
                                let (r, s) = micro::run_all_external(c.as_ref(), case.as_deref())?;
                                rows.extend(r);
                                skipped.extend(s);
                            }
                            Err(e) if code == "all" => eprintln!("skipped {name}: {e}"),
                            Err(e) => return Err(e.into()),
                        }
                    }
                    other => {
                        anyhow::bail!("--code {other}: expected native, liggghts, yade or all")
                    }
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
            work,
            codes,
            widths,
            steps,
            shear_steps,
            runs,
            warmup_steps,
            parity_steps,
            case,
            bed,
            shear_state,
            scaling_bed,
            scaling_budget,
            paper_state,
            paper_steps,
            dir,
            json,
            markdown,
        } => {
            let opts = bench::Options {
                work: work
                    .iter()
                    .map(|w| match w.as_str() {
                        "bed" => Ok(bench::Work::Bed),
                        "shear" => Ok(bench::Work::Shear),
                        o => anyhow::bail!("--work: unknown work `{o}` (bed, shear)"),
                    })
                    .collect::<Result<_>>()?,
                codes,
                widths,
                steps,
                shear_steps,
                runs,
                warmup_steps,
                parity_steps,
                case,
                bed,
                shear_state,
                scaling_bed,
                scaling_budget,
                paper_state,
                paper_steps,
                dir,
            };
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
