//! `wetcell case`: show, check and list case files and profiles.

use super::*;

/// Run the `case` command.
pub(super) fn run(command: Command) -> Result<ExitCode> {
    match command {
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
                        Ok(c) => {
                            println!(
                                "{f}: ok (case `{}`, dt = {:e} s, {} steps)",
                                c.spec.name,
                                c.dt,
                                c.steps()
                            );
                            // A shear cell: what its preparation will need.
                            if let Ok(est) = shearcell::Estimate::of_preparation(&c) {
                                println!("  preparation {}", est.line(1));
                                if let Err(e) = est.check_memory() {
                                    bad += 1;
                                    eprintln!("{f}: {e}");
                                }
                            }
                        }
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
        _ => unreachable!("cli::case called with another command"),
    }
}
