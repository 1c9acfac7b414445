//! `wetcell store`: list the runs of a store, run one, prepare its state.

use super::*;
use wetcell::orchestrate::sweep;

/// Run the `store` command.
pub(super) fn run(command: Command) -> Result<ExitCode> {
    match command {
        Command::Store { action } => match action {
            StoreAction::Ls { store } => {
                let st = wetcell::orchestrate::store::Store::open(&store)?;
                print!("{}", st.table()?);
                Ok(ExitCode::SUCCESS)
            }
            StoreAction::Exec {
                store,
                key,
                threads,
                executor,
            } => {
                let st = wetcell::orchestrate::store::Store::open(&store)?;
                let spec = st.spec(&key)?;
                println!(
                    "running {} [{key}] with {threads} threads ({executor})",
                    spec.describe()
                );
                let mut log = LogTicker::new();
                let s = wetcell::orchestrate::store::execute(
                    &st,
                    &key,
                    threads,
                    &executor,
                    &mut |d, t| {
                        log.line(|| format!("{key}: step {d}/{t}"));
                    },
                )?;
                println!(
                    "done {} [{key}]: torque {:.5e} +- {:.1e} N m, {:.1} s wall",
                    spec.describe(),
                    s.torque_mean_nm,
                    s.torque_se_nm,
                    s.wall_s
                );
                Ok(ExitCode::SUCCESS)
            }
            StoreAction::Prepare {
                store,
                profile,
                threads: t,
            } => {
                let st = wetcell::orchestrate::store::Store::open(&store)?;
                let case = profiles::load(&profile)?;
                let p = sweep::prepared_state(&st, &case, threads(t), &mut |l| println!("{l}"))?;
                println!("state: {}", p.display());
                Ok(ExitCode::SUCCESS)
            }
        },
        _ => unreachable!("cli::store called with another command"),
    }
}
