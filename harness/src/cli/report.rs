//! `wetcell report`: analyse run directories into a report.

use super::*;

/// Run the `report` command.
pub(super) fn run(command: Command) -> Result<ExitCode> {
    match command {
        Command::Report {
            runs,
            out,
            cg_width,
            band_fraction,
            sensitivity,
        } => {
            let opts = wetcell::report::Options {
                cg_width_d: cg_width,
                band_fraction,
                ..Default::default()
            };
            wetcell::report::check_out_dir(&out)?;
            let (mut rep, analysed) = wetcell::report::build(&runs, &opts)?;
            if sensitivity {
                let dirs = wetcell::report::find_runs(&runs)?;
                rep.sensitivity = wetcell::report::sensitivity(&dirs, &opts)?;
            }
            wetcell::report::write(&out, &rep, &analysed)?;
            println!(
                "report of {} runs: {}, {}, {}",
                rep.runs.len(),
                out.join("index.html").display(),
                out.join("report.md").display(),
                out.join("summary.json").display()
            );
            Ok(ExitCode::SUCCESS)
        }
        _ => unreachable!("cli::report called with another command"),
    }
}
