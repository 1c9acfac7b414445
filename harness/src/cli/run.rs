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
        } => {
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
            for &n in &code {
                if !names.contains(&n) {
                    names.push(n);
                }
            }
            if names.is_empty() {
                names.push(CodeName::Native);
            }
            // The native engine alone writes its runs as `vb-<V>nl`; a
            // comparison names each run by code and laws.
            let only_native = names == [CodeName::Native];
            if only_native {
                println!("native engine only; LIGGGHTS, YADE and LAMMPS: not asked (`--code native,liggghts,yade,lammps` runs them too, on full 360 degree profiles such as crosscode-smoke)");
            } else if cell.n != 1 {
                let asked: Vec<&str> = names.iter().map(|c| c.as_str()).collect();
                anyhow::bail!(
                    "--code {}: profile `{profile}` is a {} degree sector, and LIGGGHTS, YADE and LAMMPS have no angular periodicity: use a full 360 degree profile such as crosscode-smoke",
                    asked.join(","),
                    360 / cell.n
                );
            }
            let mut present = Vec::new();
            for name in names {
                if name.is_external() {
                    match name.open(1).version() {
                        Ok(v) => println!("{name}: {v}"),
                        Err(e) => {
                            println!("skipped {name}: {e}");
                            continue;
                        }
                    }
                }
                present.push(name);
            }
            let state = match &args.state {
                Some(p) => p.clone(),
                None => prepare(&profile, &out.join("prepare"), t)?,
            };
            let st = state::read(&state)?;
            shearcell::check_state(&st, &case, &state)?;
            let mut rows = Vec::new();
            let mut skipped = Vec::new();
            for v in vols {
                for p in wetcell::run::plan(&case, &st, &present, v, duration)? {
                    let what = format!("{} with {} laws at {} nl", p.code, p.laws, v * 1e12);
                    if let Some(e) = p.skipped {
                        println!("skipped {what}: {e}");
                        skipped.push(format!("{what}: {e}"));
                        continue;
                    }
                    let dir = if only_native {
                        out.join(format!("vb-{}nl", v * 1e12))
                    } else {
                        out.join(format!(
                            "{}{}-vb-{}nl",
                            p.code,
                            p.laws.dir_tag(p.code),
                            v * 1e12
                        ))
                    };
                    let spec = wetcell::run::Spec {
                        code: p.code,
                        laws: p.laws,
                        start: wetcell::run::Start::State(state.clone()),
                        opts: ShearOptions {
                            volume_m3: v,
                            duration_s: duration,
                            threads: t,
                            snapshots: !args.no_snapshots,
                            ..ShearOptions::default()
                        },
                        keep_work: true,
                    };
                    if let Some(s) = kept_run(&spec, &state, &dir, case.dt)? {
                        rows.push(s);
                        continue;
                    }
                    let runner = wetcell::run::Runner::open(&spec, &dir)?;
                    rows.push(run_with_progress(runner, &what)?);
                }
            }
            println!(
                "\n{:>10} {:>10} {:>8} {:>14} {:>12} {:>8} {:>10} {:>10}",
                "V_b [nl]",
                "code",
                "laws",
                "torque [N m]",
                "s.e. [N m]",
                "samples",
                "t [s]",
                "wall [s]"
            );
            for s in &rows {
                println!(
                    "{:>10} {:>10} {:>8} {:>14.5e} {:>12.2e} {:>8} {:>10.3} {:>10.1}",
                    s.volume_nl,
                    s.code,
                    s.laws.as_deref().unwrap_or("profile"),
                    s.torque_mean_nm,
                    s.torque_se_nm,
                    s.samples,
                    s.simulated_s,
                    s.wall_s
                );
            }
            println!("({})", wetcell::codes::Laws::legend());
            println!("(full-cell torque of the walls on the material, eq. 8: mean over the steady window by MSER-5, the larger of the block and autocorrelation standard errors)");
            for s in &skipped {
                println!("skipped: {s}");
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
                if code.iter().any(|c| *c != CodeName::Native) {
                    println!("LIGGGHTS, YADE and LAMMPS: skipped, profile `{profile}` is a {} degree sector and they have no angular periodicity (crosscode-smoke and crosscode are 360 degree profiles)", 360 / cell.n);
                }
                vec![CodeName::Native]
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

/// A finished native run of the same state and options in `dir`, kept
/// instead of redone (None: `dir` holds no checkpoint, or it is a job run,
/// which always runs again); a checkpoint of another or an unfinished run
/// is the user's to decide.
fn kept_run(
    spec: &wetcell::run::Spec,
    state: &std::path::Path,
    dir: &std::path::Path,
    dt: f64,
) -> Result<Option<ShearSummary>> {
    if !spec.is_native_run() || !dir.join("checkpoint.bin").exists() {
        return Ok(None);
    }
    let opts = &spec.opts;
    let same_state = std::fs::read(dir.join("state.csv")).ok() == std::fs::read(state).ok();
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
        .filter(|s| (s.simulated_s - opts.duration_s).abs() < dt);
    match finished {
        Some(s) if same_state && same_opts => {
            println!(
                "{}: finished run of the same state and options, kept",
                dir.display()
            );
            Ok(Some(s))
        }
        _ => anyhow::bail!("{} already holds another or an unfinished run: remove it, or continue it with `wetcell shear --resume {}`", dir.display(), dir.display()),
    }
}
