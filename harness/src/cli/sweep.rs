//! `wetcell sweep` and `wetcell nightly`: every run of a profile in a run store, with the report, the gate and the history.

use super::*;
use wetcell::orchestrate::sweep;

pub(super) fn sweep_cmd(a: &SweepArgs, nightly: Option<&sweep::Nightly>) -> Result<ExitCode> {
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

/// Run the `sweep`, `nightly` command.
pub(super) fn run(command: Command) -> Result<ExitCode> {
    match command {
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
        _ => unreachable!("cli::sweep called with another command"),
    }
}
