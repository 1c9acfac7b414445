//! The micro table's exporters: the text tables (one column per code) and
//! `micro.csv`, `micro.json`.

use super::*;

/// One table with a column of measured values (and pass marks) per code.
pub fn format_by_code(rows: &[Row], codes: &[&str]) -> String {
    let mut keys: Vec<(String, String, String, f64)> = Vec::new();
    for r in rows {
        let k = (
            r.case.clone(),
            r.quantity.clone(),
            r.unit.clone(),
            r.analytic,
        );
        if !keys.iter().any(|x| x.0 == k.0 && x.1 == k.1) {
            keys.push(k);
        }
    }
    let mut s = format!("{:<30} {:<34} {:>14}", "case", "quantity", "analytic");
    for c in codes {
        s.push_str(&format!(" {:>24}", c));
    }
    s.push('\n');
    for (case, q, unit, analytic) in keys {
        s.push_str(&format!(
            "{:<30} {:<34} {:>14.7e}",
            case,
            format!("{q} [{unit}]"),
            analytic
        ));
        for c in codes {
            match rows
                .iter()
                .find(|r| r.case == case && r.quantity == q && r.code == *c)
            {
                Some(r) => s.push_str(&format!(
                    " {:>14.7e} {:>4} {:>4}",
                    r.measured,
                    format!("{:.0e}", r.rel_error).replace("e-0", "e-"),
                    verdict(r, "ok")
                )),
                None => s.push_str(&format!(" {:>24}", "-")),
            }
        }
        s.push('\n');
    }
    s
}

/// `info` for a measured difference without a criterion (infinite
/// tolerance), else `ok_word` or `FAIL`.
fn verdict(r: &Row, ok_word: &'static str) -> &'static str {
    if r.tolerance.is_infinite() {
        "info"
    } else if r.pass {
        ok_word
    } else {
        "FAIL"
    }
}

/// The table as aligned text.
pub fn format_table(rows: &[Row]) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "{:<34} {:<7} {:<42} {:>14} {:>14} {:>10} {:>8} {}\n",
        "case", "code", "quantity", "analytic", "measured", "rel.error", "tol", "pass"
    ));
    for r in rows {
        s.push_str(&format!(
            "{:<34} {:<7} {:<42} {:>14.7e} {:>14.7e} {:>10.2e} {:>8.0e} {}\n",
            r.case,
            r.code,
            format!("{} [{}]", r.quantity, r.unit),
            r.analytic,
            r.measured,
            r.rel_error,
            r.tolerance,
            verdict(r, "pass")
        ));
    }
    let failed = rows.iter().filter(|r| !r.pass).count();
    s.push_str(&format!(
        "{} passed, {} failed\n",
        rows.len() - failed,
        failed
    ));
    s
}

/// Write the rows as CSV.
pub fn write_csv(rows: &[Row], path: &std::path::Path) -> anyhow::Result<()> {
    use anyhow::Context;
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    for r in rows {
        w.serialize(r)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Write the rows as JSON.
pub fn write_json(rows: &[Row], path: &std::path::Path) -> anyhow::Result<()> {
    use anyhow::Context;
    let text = serde_json::to_string_pretty(&serde_json::json!({
        "units": "SI; each row names its unit",
        "rows": rows,
    }))?;
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}
