//! `wetcell gate` and `wetcell golden`: a report against golden values and verdicts, and golden files made from reports or a campaign.

use super::*;

pub(super) fn gate(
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

/// Run the `golden`, `gate` command.
pub(super) fn run(command: Command) -> Result<ExitCode> {
    match command {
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
        _ => unreachable!("cli::gate called with another command"),
    }
}
