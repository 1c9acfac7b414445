//! Where a report may go, and writing it: `summary.json`, `report.md`,
//! `index.html`, `figures/*.svg` and `fields/*.csv`.

use super::run::Analysed;
use super::{fields, html, markdown, plots, Report};
use anyhow::{bail, Context, Result};
use std::path::Path;

/// Files a run directory holds (any of them marks one).
const RUN_FILES: [&str; 3] = ["run.json", "timeseries.csv", "checkpoint.bin"];

/// A report never goes into a run directory (or below one).
pub fn refuse_run_dir(out: &Path) -> Result<()> {
    let abs = std::path::absolute(out).unwrap_or_else(|_| out.to_path_buf());
    for d in abs.ancestors() {
        if let Some(f) = RUN_FILES.iter().find(|f| d.join(f).is_file()) {
            bail!(
                "report --out {}: {} holds a run ({f}); a report is never written into a run directory: choose another --out",
                out.display(),
                d.display()
            );
        }
    }
    Ok(())
}

/// What a report directory holds.
const REPORT_FILES: [&str; 4] = ["index.html", "report.md", "summary.json", "figures"];

/// `wetcell report --out`: a new or empty directory, or an earlier report
/// (which is replaced); a directory holding anything else is refused.
pub fn check_out_dir(out: &Path) -> Result<()> {
    refuse_run_dir(out)?;
    if let Ok(rd) = std::fs::read_dir(out) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if !REPORT_FILES.contains(&name.as_str()) {
                bail!(
                    "report --out {}: the directory holds `{name}`, which is not part of a report: choose a new directory (an earlier report there would be replaced, anything else is never overwritten)",
                    out.display()
                );
            }
        }
    }
    Ok(())
}

/// Write `summary.json`, `report.md`, `index.html` (self-contained: the
/// figures inline) and `figures/*.svg` into `out`.
pub fn write(out: &Path, report: &Report, analysed: &[Analysed]) -> Result<()> {
    write_with(out, report, analysed, &[])
}

/// [`write()`], with extra figures (name, SVG) after the report's own: the
/// nightly trend figures.
pub fn write_with(
    out: &Path,
    report: &Report,
    analysed: &[Analysed],
    extra: &[(String, String)],
) -> Result<()> {
    refuse_run_dir(out)?;
    let fd = out.join("figures");
    std::fs::create_dir_all(&fd).with_context(|| format!("cannot create {}", fd.display()))?;
    let mut figs = plots::law_figures(report)?;
    figs.extend_from_slice(extra);
    for (k, a) in analysed.iter().enumerate() {
        let name = format!(
            "{}-{}-{}nl-{k}",
            a.result.code, a.result.laws, a.result.volume_nl
        );
        figs.extend(plots::maps(a, &name)?);
    }
    // The coarse-grained fields of each run, for replotting.
    let cd = out.join("fields");
    for (k, a) in analysed.iter().enumerate() {
        if let Some(f) = &a.fields {
            std::fs::create_dir_all(&cd)
                .with_context(|| format!("cannot create {}", cd.display()))?;
            let name = format!(
                "{}-{}-{}nl-{k}.csv",
                a.result.code, a.result.laws, a.result.volume_nl
            );
            fields::write(&cd.join(name), f, &a.band_nodes)?;
        }
    }
    let mut names = Vec::new();
    for (name, svg) in &figs {
        crate::files::output::write_atomic(&fd.join(name), svg.as_bytes())?;
        names.push(name.clone());
    }
    let md = markdown::markdown(report, &names);
    crate::files::output::write_atomic(&out.join("report.md"), md.as_bytes())?;
    crate::files::output::write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(report)?.as_bytes(),
    )?;
    let html = html::page(&md, &figs);
    crate::files::output::write_atomic(&out.join("index.html"), html.as_bytes())
}
