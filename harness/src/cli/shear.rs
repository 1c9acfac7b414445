//! `wetcell prepare` and `wetcell shear`: one prepared state, one shear run.

use super::*;

/// Run the `prepare`, `shear` command.
pub(super) fn run(command: Command) -> Result<ExitCode> {
    match command {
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
        _ => unreachable!("cli::shear called with another command"),
    }
}
