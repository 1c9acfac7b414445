//! The `wetcell` command: a thin layer over the `wetcell` library.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use wetcell::{bench, micro, profiles};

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
        /// Code to run (only `native` so far).
        #[arg(long, default_value = "native")]
        code: String,
    },
    /// Engine throughput on the settled bed of 10,000 spheres.
    Bench {
        /// Thread counts to time, comma separated.
        #[arg(long, default_value = "1,2", value_delimiter = ',')]
        threads: Vec<usize>,
        /// Timed steps per thread count.
        #[arg(long, default_value_t = 20000)]
        steps: u64,
        /// Write the results as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// The bed: a profile or case file with a periodic-box geometry.
        #[arg(long, default_value = "bench-bed")]
        case: String,
        /// State file of the settled bed: read if it exists, else written after settling.
        #[arg(long)]
        bed: Option<PathBuf>,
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

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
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
            if code != "native" {
                anyhow::bail!("--code {code}: only `native` is available so far (LIGGGHTS and YADE adapters are not built yet)");
            }
            let rows = micro::run_all_native(case.as_deref())?;
            print!("{}", micro::format_table(&rows));
            std::fs::create_dir_all(&out)
                .with_context(|| format!("cannot create {}", out.display()))?;
            micro::write_csv(&rows, &out.join("micro.csv"))?;
            micro::write_json(&rows, &out.join("micro.json"))?;
            println!(
                "wrote {} and {}",
                out.join("micro.csv").display(),
                out.join("micro.json").display()
            );
            Ok(if rows.iter().all(|r| r.pass) {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        Command::Bench {
            threads,
            steps,
            json,
            bed,
            case,
        } => {
            eprintln!("settling the bench bed (10,000 spheres of 2.2 mm) ...");
            let settled =
                bench::settled_bed(&case, *threads.iter().max().unwrap_or(&1), true, bed.as_deref())?;
            let mut results = Vec::new();
            for &t in &threads {
                let r = bench::time_run(&settled, t, steps)?;
                println!(
                    "threads {:>2}: {} particles x {} steps in {:.2} s = {:.3e} particle-steps/s ({:.3e} per thread), {} rebuilds, {:.2} pairs and {:.2} contacts per particle",
                    r.threads, r.particles, r.steps, r.wall_s, r.particle_steps_per_s, r.per_thread, r.rebuilds,
                    r.pairs_per_particle, r.contacts_per_particle
                );
                for (name, share) in &r.stages {
                    println!("    {name:<18} {:>5.1} %", 100.0 * share);
                }
                results.push(r);
            }
            if let Some(path) = json {
                let text = serde_json::to_string_pretty(&serde_json::json!({
                    "benchmark": case,
                    "wetcell_version": env!("CARGO_PKG_VERSION"),
                    "results": results,
                }))?;
                std::fs::write(&path, text)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
