//! From run directories to results: every run (any code) is read from the
//! common tables it left (`summary.json`, `timeseries.csv`,
//! `snapshots/particles_K.csv` and `contacts_K.csv`), analysed the same way
//! (steady window and block-averaged torque, coarse-grained fields over the
//! snapshots of the window, the shear band and its `tau = mu P + c` fit),
//! then the runs of one code and case are fitted to the paper's laws
//! (eqs. 6, 7, 9, 10) and compared with the paper and with each other.
//! [`write()`] turns that into `summary.json`, `report.md`, `index.html` and
//! SVG figures.
//!
//! The run's tables are read through `files::timeseries` (polars) and
//! `files::snapshot` (serde rows).
//!
//! One stage per file:
//!
//! | file | what it does |
//! |---|---|
//! | `options.rs` | the analysis options, and the sensitivity table's variants |
//! | `run.rs` | one run directory analysed: torque window, fields, band fit |
//! | `laws.rs` | the paper's laws fitted per code and case; the verdicts |
//! | `plots.rs` | the report's and the pool's figures (drawn with `figures.rs`) |
//! | `markdown.rs`, `html.rs` | one exporter per format: `report.md`, `index.html` |
//! | `fields.rs` | each run's coarse-grained fields as CSV |
//! | `write.rs` | where a report may go, and writing all of it |
//! | `gate.rs`, `junit.rs` | the golden checks and their JUnit file |

pub mod fields;
pub mod figures;
pub mod gate;
mod html;
pub mod junit;
mod laws;
mod markdown;
mod options;
mod plots;
mod run;
mod write;

pub use laws::{compare_codes, compare_paper, fit_laws, LawFit, Line, VerdictRow};
pub use markdown::markdown;
pub use options::{sensitivity, variants, Options, SensitivityRow, WallContacts};
pub use plots::{law_figures, maps, pool_fig5, pool_figures, Eq12Run};
pub use run::{
    analyse_run, find_runs, grid, is_paper_cell, mu_over_runs, read_snapshot, read_torque,
    Analysed, BandResult, RunResult, SnapshotFit, TorqueResult,
};
pub use write::{check_out_dir, refuse_run_dir, write, write_with};

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Everything the report shows.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Report {
    /// wetcell version.
    pub wetcell_version: String,
    /// Git commit of the working tree, if known.
    pub commit: Option<String>,
    /// Machine (hostname, cores).
    pub machine: String,
    /// Options.
    pub options: Options,
    /// Runs.
    pub runs: Vec<RunResult>,
    /// Law fits.
    pub laws: Vec<LawFit>,
    /// Verdicts: each code against each other on the same case and volume.
    pub code_comparisons: Vec<VerdictRow>,
    /// Verdicts against the paper (the paper profile only).
    pub paper_comparisons: Vec<VerdictRow>,
    /// Notes (what was skipped and why).
    pub notes: Vec<String>,
    /// The law coefficients under other analysis choices (`wetcell report
    /// --sensitivity`; empty otherwise).
    pub sensitivity: Vec<SensitivityRow>,
}

/// Analyse every run under `roots` and fit and compare them.
pub fn build(roots: &[PathBuf], opts: &Options) -> Result<(Report, Vec<Analysed>)> {
    let dirs = find_runs(roots)?;
    let mut analysed = Vec::new();
    let mut notes = Vec::new();
    for d in &dirs {
        eprintln!("analysing {} ...", d.display());
        // A run that cannot be analysed is left out with the reason (the
        // gate then misses its values and says so), not the whole report.
        let a = match analyse_run(d, opts) {
            Ok(a) => a,
            Err(e) => {
                eprintln!("not analysed: {e:#}");
                notes.push(format!("{}: not analysed: {e:#}", d.display()));
                continue;
            }
        };
        if let Some(e) = &a.result.band_error {
            notes.push(format!("{}: no band fit: {e}", d.display()));
        }
        analysed.push(a);
    }
    if analysed.is_empty() {
        bail!("no run could be analysed: {}", notes.join("; "));
    }
    analysed.sort_by(|a, b| {
        (&a.result.case, &a.result.code, &a.result.laws)
            .cmp(&(&b.result.case, &b.result.code, &b.result.laws))
            .then(a.result.volume_nl.total_cmp(&b.result.volume_nl))
    });
    let runs: Vec<RunResult> = analysed.iter().map(|a| a.result.clone()).collect();
    let laws = fit_laws(&runs);
    let paper = crate::reference::paper()?;
    let margin = paper.margins.get("T0").map(|m| m.relative).unwrap_or(0.15);
    let report = Report {
        wetcell_version: env!("CARGO_PKG_VERSION").into(),
        commit: git_commit(),
        machine: machine(),
        options: opts.clone(),
        code_comparisons: compare_codes(&runs, margin),
        paper_comparisons: compare_paper(&laws, &paper),
        laws,
        runs,
        notes,
        sensitivity: Vec::new(),
    };
    Ok((report, analysed))
}

/// The commit the binary was built from (recorded by `build.rs`).
fn git_commit() -> Option<String> {
    Some(crate::COMMIT.to_string()).filter(|c| c != "unknown")
}

/// Host name, cores and architecture of this machine.
pub fn machine() -> String {
    let host = crate::host::hostname();
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    format!("{host}, {cores} cores, {}", std::env::consts::ARCH)
}

/// Reports built in code, for the unit tests of the modules that read them.
#[cfg(test)]
pub(crate) mod testing {
    use super::*;

    /// A native run of the `paper` case with the given torque (SE 1 %).
    pub fn run_at(volume_nl: f64, torque: f64, paper_cell: bool) -> RunResult {
        RunResult {
            dir: PathBuf::from("r"),
            code: "native".into(),
            code_version: "v".into(),
            laws: "profile".into(),
            case: "paper".into(),
            volume_nl,
            rupture_distance_m: 1.17 * (volume_nl * 1e-12).cbrt(),
            contact_angle_deg: 20.0,
            lever_m3: 1e-5,
            simulated_s: 1.0,
            wall_s: 1.0,
            torque: TorqueResult {
                mean_nm: torque,
                se_nm: 0.01 * torque,
                window_start_s: 0.0,
                window_end_s: 1.0,
                samples: 100,
                n_eff: 50.0,
                warning: None,
            },
            band: None,
            band_error: None,
            paper_cell,
        }
    }

    /// A report of these runs with nothing else.
    pub fn report_of(runs: Vec<RunResult>) -> Report {
        Report {
            wetcell_version: "0".into(),
            commit: None,
            machine: "m".into(),
            options: Options::default(),
            runs,
            laws: Vec::new(),
            code_comparisons: Vec::new(),
            paper_comparisons: Vec::new(),
            notes: Vec::new(),
            sensitivity: Vec::new(),
        }
    }

    /// A verdict row.
    pub fn verdict(what: &str, verdict: &str, ratio: f64, ci90: [f64; 2]) -> VerdictRow {
        VerdictRow {
            what: what.into(),
            estimate: ratio,
            reference: 1.0,
            ratio,
            ci90,
            margin: 0.15,
            verdict: verdict.into(),
            grow_factor: None,
        }
    }
}
