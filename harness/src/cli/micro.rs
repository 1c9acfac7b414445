//! `wetcell micro`: the two-particle validation table.

use super::*;
use wetcell::micro;

/// Run the `micro` command.
pub(super) fn run(command: Command) -> Result<ExitCode> {
    match command {
        Command::Micro {
            file: Some(file),
            out,
            every,
            code,
            ..
        } => user_case(&file, &out, every, &code),
        Command::Micro {
            case, out, code, ..
        } => {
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
                        "--case {f}: selects none of the {} micro cases (a text their names contain, e.g. {}; `wetcell micro --case impact`); --case is not a case file: `wetcell micro --file CASE.toml` runs your own",
                        names.len(),
                        kinds.join(", ")
                    );
                }
            }
            let (names, all) = wetcell::codes::CodeOrAll::expand(&code);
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
        _ => unreachable!("cli::micro called with another command"),
    }
}

/// `wetcell micro --file CASE.toml`: a user's own case on the native engine.
fn user_case(
    file: &std::path::Path,
    out: &std::path::Path,
    every: u64,
    code: &[wetcell::codes::CodeOrAll],
) -> Result<ExitCode> {
    let (names, _) = wetcell::codes::CodeOrAll::expand(code);
    if names != [CodeName::Native] {
        let names: Vec<&str> = names.iter().map(|c| c.as_str()).collect();
        anyhow::bail!(
            "--code {} with --file: a user's case runs on the native engine only (leave --code out)",
            names.join(",")
        );
    }
    let case = wetcell::case::load_file(file)?;
    micro::user::check(&case)?;
    let steps = micro::user::steps_of(&case);
    eprintln!(
        "{}: {} particles, {} steps of {:.4e} s ({} s), recording every {} step(s)",
        file.display(),
        case.spec.particles.list.len(),
        steps,
        case.dt,
        case.spec.time.duration,
        every
    );
    let bar = progress::bar(steps, "micro");
    let run = micro::user::run(&case, out, every, &mut |s, _| bar.set_position(s))?;
    bar.finish_and_clear();
    println!(
        "{} steps, {} recorded, {} interaction rows, largest overlap {:.4e} m",
        run.steps, run.recorded, run.pair_rows, run.max_overlap_m
    );
    println!(
        "wrote {} and {}",
        run.trajectory.display(),
        run.pairs.display()
    );
    Ok(ExitCode::SUCCESS)
}
