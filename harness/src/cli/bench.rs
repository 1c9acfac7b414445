//! `wetcell bench` and the hidden `wetcell bench-run` child.

use super::*;
use wetcell::bench;

/// Run the `bench`, `benchrun` command.
pub(super) fn run(command: Command) -> Result<ExitCode> {
    match command {
        Command::Bench {
            opts,
            json,
            markdown,
        } => {
            let report = bench::run(&opts, &mut |m| eprintln!("{m}"))?;
            let md = bench::markdown::render(&report);
            println!("{md}");
            if let Some(path) = markdown {
                std::fs::write(&path, &md)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            if let Some(path) = json {
                let text = serde_json::to_string_pretty(&bench::json::export(&report))?;
                std::fs::write(&path, text)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::BenchRun { spec } => {
            let spec: bench::RunSpec =
                serde_json::from_str(&spec).context("bench-run: bad spec")?;
            let r = bench::run_worker(&spec)?;
            println!("{}", serde_json::to_string(&r)?);
            Ok(ExitCode::SUCCESS)
        }
        _ => unreachable!("cli::bench called with another command"),
    }
}
