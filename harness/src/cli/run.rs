//! `wetcell run` and `wetcell reproduce`: prepare once, shear each volume in each code, report and gate.

use super::*;

/// Run the `run`, `reproduce` command.
pub(super) fn run(command: Command) -> Result<ExitCode> {
    match command {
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
                        .and_then(|t| wetcell::json::from_str::<ShearOptions>(&t).ok())
                        .is_some_and(|o| {
                            o.volume_m3 == opts.volume_m3
                                && o.duration_s == opts.duration_s
                                && o.snapshots == opts.snapshots
                        });
                    let finished = std::fs::read_to_string(dir.join("summary.json"))
                        .ok()
                        .and_then(|t| wetcell::json::from_str::<ShearSummary>(&t).ok())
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
            run(Command::Run {
                profile: profile.clone(),
                vb,
                out: runs.clone(),
                code,
                args,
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
        _ => unreachable!("cli::run called with another command"),
    }
}
