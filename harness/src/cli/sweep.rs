//! `wetcell sweep` and `wetcell nightly`: every run of a profile in a run store, with the report, the gate and the history.

use super::*;
use wetcell::orchestrate::sweep;

pub(super) fn sweep_cmd(a: &SweepArgs, nightly: Option<sweep::Nightly>) -> Result<ExitCode> {
    use wetcell::orchestrate::store::Store;
    let store = Store::open(&a.store)?;
    let lock = store.lock(&format!("wetcell sweep --profile {}", a.profile))?;
    if let Some(m) = &lock.replaced_stale {
        println!("{m}");
    }
    let case = profiles::load(&a.profile)?;
    let volumes_m3 = sweep_volumes(&case, &a.vb)?;
    check_runs(&case, &volumes_m3, a.duration)?;
    let opts = sweep::SweepOptions {
        profile: a.profile.clone(),
        codes: a.codes.clone(),
        volumes_m3,
        replicas: a.replicas,
        duration_s: a.duration,
        snapshots: !a.no_snapshots,
        cores: threads(a.cores),
        threads_per_run: a.threads,
    };
    let how = sweep::Execution {
        executor: a.executor,
        dry_run: a.dry_run,
        progress_every: std::time::Duration::from_secs_f64(a.progress_every.max(0.1)),
        nightly,
    };
    let say = |s: String| {
        use std::io::Write;
        println!("{s}");
        std::io::stdout().flush().ok();
    };
    let ran = match sweep::execute(&store, &opts, &how, &say)? {
        sweep::Outcome::DryRun => return Ok(ExitCode::SUCCESS),
        sweep::Outcome::Ran(r) => r,
    };
    print!("{}", store.table_of(Some(&ran.keys))?);
    let mut code = ExitCode::SUCCESS;
    if let Some(why) = &ran.no_report {
        say(format!("no report: {why}"));
    }
    if let Some((rdir, history_checks)) = ran.report {
        if let Some(n) = &how.nightly {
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
    if !ran.failures.is_empty() {
        for f in &ran.failures {
            say(format!("failed: {} [{}]: {}", f.run, f.key, f.reason));
        }
        say(format!(
            "{} of {} runs failed; every finished run is kept: start the same sweep again to retry only the failed ones",
            ran.failures.len(),
            ran.keys.len()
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
            sweep_cmd(&sweep, Some(sweep::Nightly { history, night }))
        }
        _ => unreachable!("cli::sweep called with another command"),
    }
}
