//! The nightly history: every night's coefficients, torques and cross-code
//! differences, one CSV row each, so that drift over nights shows and fails
//! the gate.
//!
//! Format (version 1, stable: columns are only ever added at the end, and
//! the version line changes when they are):
//!
//! ```text
//! # wetcell-history 1
//! night,recorded_utc,wetcell,profile,quantity,unit,value,se
//! 2026-12-13,2026-12-13T23:59:01Z,0.1.0 1a2b3c4d5e6f,crosscode,native/profile/20nl/torque_nm,N m,8.97e-4,2.0e-5
//! ```
//!
//! - `night`: the night's id (`--night`, default the UTC date); a night run
//!   again replaces its own rows, so a night is never counted twice;
//! - `wetcell`: version and commit of the binary that ran it;
//! - `quantity`: the gate's keys (`code/laws/<V>nl/torque_nm`,
//!   `code/laws/T0|b|c0|a`) and `codes/<comparison>/ratio` for each pair of
//!   codes on the same volume (the relative difference of their torques);
//! - `value`, `se`: SI values in `unit`, with their standard error (for the
//!   ratios, the 90 % confidence half-width divided by 1.645).
//!
//! The tolerance band of a quantity is the golden value plus or minus its
//! golden tolerance when the profile has a golden file with that key;
//! otherwise, once three earlier nights exist, their mean plus or minus
//! three times the larger of their standard deviation and the newest
//! night's standard error. The gate fails when the newest night lies
//! outside its band.

use crate::report::figures::{self, Series, XyFigure};
use crate::report::gate::Golden;
use crate::report::junit::TestCase;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// First line of the history file.
pub const VERSION_LINE: &str = "# wetcell-history 1";
/// Column line of the history file.
pub const HEADER: &str = "night,recorded_utc,wetcell,profile,quantity,unit,value,se";
/// The history file's name in the history directory.
pub const FILE: &str = "history.csv";

/// One row of the history.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The night's id.
    pub night: String,
    /// When it was recorded (UTC).
    pub recorded_utc: String,
    /// wetcell version and commit.
    pub wetcell: String,
    /// Profile.
    pub profile: String,
    /// Quantity key.
    pub quantity: String,
    /// Unit.
    pub unit: String,
    /// Value.
    pub value: f64,
    /// Standard error.
    pub se: f64,
}

fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The rows of one night from a report.
pub fn rows_of(report: &crate::report::Report, night: &str, profile: &str) -> Vec<Row> {
    let now = crate::orchestrate::store::utc_now();
    let wetcell = format!(
        "{} {}",
        report.wetcell_version,
        report.commit.as_deref().unwrap_or("unknown")
    );
    let row = |quantity: String, unit: String, value: f64, se: f64| Row {
        night: night.into(),
        recorded_utc: now.clone(),
        wetcell: wetcell.clone(),
        profile: profile.into(),
        quantity,
        unit,
        value,
        se,
    };
    let mut rows: Vec<Row> = crate::report::gate::report_values(report)
        .into_iter()
        .map(|(quantity, value, se, unit)| row(quantity, unit, value, se))
        .collect();
    for v in &report.code_comparisons {
        rows.push(row(
            format!("codes/{}/ratio", v.what.replace(' ', "_")),
            "1".into(),
            v.ratio,
            (v.ci90[1] - v.ci90[0]) / 2.0 / 1.645,
        ));
    }
    rows
}

/// Read a history file; errors name the file and line.
pub fn read(path: &Path) -> Result<Vec<Row>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, l)) if l == VERSION_LINE => {}
        other => bail!(
            "{}:1: expected `{VERSION_LINE}`, found {:?}",
            path.display(),
            other.map(|o| o.1).unwrap_or("")
        ),
    }
    match lines.next() {
        Some((_, l)) if l == HEADER => {}
        other => bail!(
            "{}:2: expected the columns `{HEADER}`, found {:?}",
            path.display(),
            other.map(|o| o.1).unwrap_or("")
        ),
    }
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut rows = Vec::new();
    for (k, rec) in rdr.records().enumerate() {
        let line = k + 1; // the version line is a comment, skipped by csv
        let rec = rec.with_context(|| format!("{}:{}: not CSV", path.display(), line + 1))?;
        if line == 1 {
            continue; // the column line
        }
        let at = || format!("{}:{}", path.display(), line + 1);
        if rec.len() != 8 {
            bail!(
                "{}: expected 8 fields ({HEADER}), found {}",
                at(),
                rec.len()
            );
        }
        let num = |i: usize, name: &str| -> Result<f64> {
            let s = &rec[i];
            if s.is_empty() {
                return Ok(f64::NAN);
            }
            s.parse().with_context(|| {
                format!("{}: field `{name}`: expected a number, found {s:?}", at())
            })
        };
        rows.push(Row {
            night: rec[0].to_string(),
            recorded_utc: rec[1].to_string(),
            wetcell: rec[2].to_string(),
            profile: rec[3].to_string(),
            quantity: rec[4].to_string(),
            unit: rec[5].to_string(),
            value: num(6, "value")?,
            se: num(7, "se")?,
        });
    }
    Ok(rows)
}

fn num_text(x: f64) -> String {
    if x.is_finite() {
        format!("{x:e}")
    } else {
        String::new()
    }
}

/// Write the history (temporary name, then renamed).
pub fn write(path: &Path, rows: &[Row]) -> Result<()> {
    let mut s = format!("{VERSION_LINE}\n{HEADER}\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            field(&r.night),
            field(&r.recorded_utc),
            field(&r.wetcell),
            field(&r.profile),
            field(&r.quantity),
            field(&r.unit),
            num_text(r.value),
            num_text(r.se)
        ));
    }
    crate::files::output::write_atomic(path, s.as_bytes())
}

/// Add a night to the history in `dir`: its earlier rows of the same night
/// and profile are replaced. Returns the whole history.
pub fn append(dir: &Path, night_rows: &[Row]) -> Result<Vec<Row>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join(FILE);
    let mut rows = read(&path)?;
    if let Some(first) = night_rows.first() {
        rows.retain(|r| !(r.night == first.night && r.profile == first.profile));
    }
    rows.extend_from_slice(night_rows);
    write(&path, &rows)?;
    Ok(rows)
}

/// A tolerance band.
#[derive(Clone, Debug, PartialEq)]
pub struct Band {
    /// Lower edge.
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Where it comes from.
    pub source: String,
}

/// The nights of a profile, in the order they were first recorded.
pub fn nights(rows: &[Row], profile: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in rows.iter().filter(|r| r.profile == profile) {
        if !out.contains(&r.night) {
            out.push(r.night.clone());
        }
    }
    out
}

/// The band of `quantity` for `newest` (see the module text).
pub fn band(
    rows: &[Row],
    profile: &str,
    quantity: &str,
    newest: &Row,
    golden: Option<&Golden>,
) -> Option<Band> {
    if let Some(g) = golden.and_then(|g| g.values.iter().find(|v| v.key == quantity)) {
        return Some(Band {
            lo: g.value - g.tolerance,
            hi: g.value + g.tolerance,
            source: "golden value and tolerance".into(),
        });
    }
    let earlier: Vec<f64> = rows
        .iter()
        .filter(|r| {
            r.profile == profile
                && r.quantity == quantity
                && r.night != newest.night
                && r.value.is_finite()
        })
        .map(|r| r.value)
        .collect();
    if earlier.len() < 3 {
        return None;
    }
    let m = crate::stats::mean(&earlier);
    let sd =
        (earlier.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (earlier.len() - 1) as f64).sqrt();
    let half = 3.0
        * sd.max(if newest.se.is_finite() {
            newest.se
        } else {
            0.0
        });
    Some(Band {
        lo: m - half,
        hi: m + half,
        source: format!(
            "mean of {} earlier nights +- 3 x max(their s.d., this night's s.e.)",
            earlier.len()
        ),
    })
}

/// Gate checks of the newest night against its bands.
pub fn checks(rows: &[Row], profile: &str, golden: Option<&Golden>) -> Vec<TestCase> {
    let Some(newest) = nights(rows, profile).last().cloned() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for r in rows
        .iter()
        .filter(|r| r.profile == profile && r.night == newest)
    {
        let mut tc = TestCase {
            name: r.quantity.clone(),
            classname: format!("history.{profile}"),
            time_s: 0.0,
            failure: None,
            error: None,
            system_out: None,
        };
        match band(rows, profile, &r.quantity, r, golden) {
            Some(b) => {
                let msg = format!(
                    "{} night {}: {:e} {} outside [{:e}, {:e}] ({})",
                    r.quantity, r.night, r.value, r.unit, b.lo, b.hi, b.source
                );
                if !(r.value >= b.lo && r.value <= b.hi) {
                    tc.failure = Some(format!("drift over nights: {msg}"));
                } else {
                    tc.system_out = Some(msg.replace("outside", "inside"));
                }
            }
            None => {
                tc.system_out = Some(format!(
                "{} night {}: {:e} {}; no band yet (no golden value, fewer than 3 earlier nights)",
                r.quantity, r.night, r.value, r.unit
            ))
            }
        }
        out.push(tc);
    }
    out
}

fn safe(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// Trend figures: for each quantity of the profile that is not a per-volume
/// torque (the law coefficients and cross-code ratios), its value with
/// error bars over the nights, and the band of the newest night. Returns
/// (file name, SVG).
pub fn trend_figures(
    rows: &[Row],
    profile: &str,
    golden: Option<&Golden>,
) -> Result<Vec<(String, String)>> {
    let ns = nights(rows, profile);
    let mut quantities: Vec<&str> = Vec::new();
    for r in rows.iter().filter(|r| r.profile == profile) {
        if !r.quantity.ends_with("torque_nm") && !quantities.contains(&r.quantity.as_str()) {
            quantities.push(&r.quantity);
        }
    }
    let mut out = Vec::new();
    for q in quantities {
        let pts: Vec<(f64, f64, Option<f64>)> = rows
            .iter()
            .filter(|r| r.profile == profile && r.quantity == q && r.value.is_finite())
            .map(|r| {
                let k = ns.iter().position(|n| n == &r.night).unwrap_or(0) + 1;
                (k as f64, r.value, r.se.is_finite().then_some(r.se))
            })
            .collect();
        if pts.is_empty() {
            continue;
        }
        let unit = rows
            .iter()
            .find(|r| r.quantity == q)
            .map(|r| r.unit.clone())
            .unwrap_or_default();
        let mut series = Vec::new();
        let newest = rows
            .iter()
            .rev()
            .find(|r| r.profile == profile && r.quantity == q);
        if let Some(b) = newest.and_then(|n| band(rows, profile, q, n, golden)) {
            series.push(Series::band(
                format!("band ({})", b.source),
                3,
                b.lo,
                b.hi,
                None,
            ));
        }
        series.push(Series::points(q, 1, pts));
        let fig = XyFigure {
            title: format!("{q} over nights ({profile})"),
            x_label: format!("night (1 = {}, see history.csv)", ns[0]),
            y_label: format!("{q} ({unit})"),
            x_range: Some((0.5, ns.len() as f64 + 0.5)),
            series,
            ..Default::default()
        };
        let svg = figures::xy_figure(&fig).map_err(|e| anyhow::anyhow!("trend figure {q}: {e}"))?;
        out.push((format!("trend_{}.svg", safe(q)), svg));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(night: &str, q: &str, v: f64, se: f64) -> Row {
        Row {
            night: night.into(),
            recorded_utc: "2026-12-13T00:00:00Z".into(),
            wetcell: "0.1.0 abc".into(),
            profile: "p".into(),
            quantity: q.into(),
            unit: "N m".into(),
            value: v,
            se,
        }
    }

    #[test]
    fn history_round_trips_and_a_night_run_twice_replaces_its_rows() {
        let d = tempfile::tempdir().unwrap();
        append(d.path(), &[row("n1", "native/profile/T0", 1.0, 0.1)]).unwrap();
        append(d.path(), &[row("n2", "native/profile/T0", 1.1, 0.1)]).unwrap();
        let all = append(d.path(), &[row("n2", "native/profile/T0", 1.2, 0.1)]).unwrap();
        assert_eq!(all.len(), 2);
        assert_eq!(read(&d.path().join(FILE)).unwrap(), all);
        assert_eq!(all[1].value, 1.2);
        let text = std::fs::read_to_string(d.path().join(FILE)).unwrap();
        assert!(text.starts_with("# wetcell-history 1\nnight,recorded_utc,"));
    }

    #[test]
    fn bad_history_lines_are_named() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join(FILE);
        std::fs::write(
            &p,
            format!("{VERSION_LINE}\n{HEADER}\nn1,t,w,p,q,N,abc,1\n"),
        )
        .unwrap();
        let e = format!("{:#}", read(&p).unwrap_err());
        assert!(
            e.contains(":3:") && e.contains("`value`") && e.contains("abc"),
            "{e}"
        );
        std::fs::write(&p, "night,x\n").unwrap();
        let e = format!("{:#}", read(&p).unwrap_err());
        assert!(e.contains(":1:") && e.contains(VERSION_LINE), "{e}");
    }

    #[test]
    fn the_gate_fails_when_the_newest_night_leaves_the_band() {
        let q = "native/profile/T0";
        let mut rows: Vec<Row> = (0..4)
            .map(|k| row(&format!("n{k}"), q, 1.0 + 0.01 * k as f64, 0.005))
            .collect();
        // Earlier nights 1.00, 1.01, 1.02 (s.d. 0.01): band 1.01 +- 0.03.
        let ok = checks(&rows, "p", None);
        assert_eq!(ok.len(), 1);
        assert!(ok[0].failure.is_none(), "{:?}", ok[0]);
        rows[3].value = 1.05;
        let bad = checks(&rows, "p", None);
        assert!(bad[0]
            .failure
            .as_deref()
            .unwrap()
            .contains("drift over nights"));
        // With a golden value, its tolerance is the band.
        let g = Golden {
            profile: "p".into(),
            source: String::new(),
            tolerance_rule: String::new(),
            values: vec![crate::report::gate::GoldenValue {
                key: q.into(),
                value: 1.0,
                tolerance: 0.1,
                unit: "N m".into(),
                replica_sd: None,
                replicas: None,
            }],
        };
        assert!(checks(&rows, "p", Some(&g))[0].failure.is_none());
        // Fewer than 3 earlier nights and no golden: no band, no failure.
        assert!(checks(&rows[..2], "p", None)[0].failure.is_none());
    }

    #[test]
    fn trend_figures_draw_the_coefficients() {
        let rows: Vec<Row> = (0..4)
            .flat_map(|k| {
                [
                    row(&format!("n{k}"), "native/profile/T0", 1.0, 0.01),
                    row(&format!("n{k}"), "native/profile/20nl/torque_nm", 1.0, 0.01),
                ]
            })
            .collect();
        let f = trend_figures(&rows, "p", None).unwrap();
        assert_eq!(f.len(), 1, "torques per volume are not drawn");
        assert_eq!(f[0].0, "trend_native_profile_T0.svg");
        assert!(f[0].1.contains("<svg"));
    }
}
