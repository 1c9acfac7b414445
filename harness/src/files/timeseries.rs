//! A run's time series, `RUN/timeseries.csv`: one header for every code,
//! one row writer and one reader.
//!
//! `t_s,torque_outer_Nm,torque_inner_Nm,torque_diff_Nm,torque_full_Nm,contacts,bridges,kinetic_J,angular_momentum_kg_m2_s`
//!
//! The torques are those of the wall groups on the material (N m), their
//! difference and the full-cell torque of eq. 8 (`torque_full`); then the
//! number of contacts and of formed bridges, the kinetic energy of all
//! particles (J) and the angular momentum of the mobile particles about the
//! axis (kg m^2/s). An external code that does not report the counts or the
//! energy leaves those cells empty (read back as NaN). Floats are written in
//! the shortest form that reads back to the same number.
//!
//! The reader goes by column names and also takes the six-column header
//! that cross-code runs wrote before session 12 (no counts, no energy).

use anyhow::{bail, Context, Result};
use polars::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// The header of `timeseries.csv`.
pub const HEADER: &str = "t_s,torque_outer_Nm,torque_inner_Nm,torque_diff_Nm,torque_full_Nm,contacts,bridges,kinetic_J,angular_momentum_kg_m2_s";

/// One row of the time series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Time, s.
    pub t: f64,
    /// Torque of the outer group on the material, N m.
    pub torque_outer: f64,
    /// Torque of the inner group on the material, N m.
    pub torque_inner: f64,
    /// Full-cell torque (eq. 8), N m.
    pub torque_full: f64,
    /// Contacts and formed bridges (None: the code does not report them).
    pub counts: Option<(usize, usize)>,
    /// Kinetic energy, J (None: not reported).
    pub kinetic: Option<f64>,
    /// Angular momentum of the mobile particles, kg m^2/s.
    pub angular_momentum: f64,
}

/// Append `row` as one line to `text`.
pub fn push_row(text: &mut String, row: &Row) {
    let (c, b) = match row.counts {
        Some((c, b)) => (c.to_string(), b.to_string()),
        None => (String::new(), String::new()),
    };
    let ke = row.kinetic.map(|k| format!("{k:?}")).unwrap_or_default();
    writeln!(
        text,
        "{:?},{:?},{:?},{:?},{:?},{c},{b},{ke},{:?}",
        row.t,
        row.torque_outer,
        row.torque_inner,
        row.torque_outer - row.torque_inner,
        row.torque_full,
        row.angular_momentum
    )
    .expect("writing to a String cannot fail");
}

/// A time series as read back.
#[derive(Clone, Debug, Default)]
pub struct TimeSeries {
    /// Times, s.
    pub t: Vec<f64>,
    /// Torque of the outer group on the material, N m.
    pub torque_outer: Vec<f64>,
    /// Torque of the inner group on the material, N m.
    pub torque_inner: Vec<f64>,
    /// Full-cell torque (eq. 8), N m.
    pub torque_full: Vec<f64>,
    /// Contacts (NaN where not reported).
    pub contacts: Vec<f64>,
    /// Formed bridges (NaN where not reported).
    pub bridges: Vec<f64>,
    /// Angular momentum of the mobile particles, kg m^2/s.
    pub angular_momentum: Vec<f64>,
}

/// One column of the series as numbers, by polars from the CSV read as
/// text: an empty cell is NaN where `empty_ok`, any other cell that is not
/// a number is an error naming the file, the line and the column.
fn column(df: &DataFrame, name: &str, empty_ok: bool, path: &Path) -> Result<Vec<f64>> {
    let text = df
        .column(name)
        .with_context(|| format!("{}: no column `{name}`", path.display()))?
        .cast(&DataType::String)
        .with_context(|| format!("{}: column `{name}`", path.display()))?;
    let nums = text
        .cast(&DataType::Float64)
        .with_context(|| format!("{}: column `{name}`", path.display()))?;
    let (text, nums) = (
        text.str().expect("cast to text"),
        nums.f64().expect("cast to f64"),
    );
    text.into_iter()
        .zip(nums)
        .enumerate()
        .map(|(k, (s, v))| match (s, v) {
            (_, Some(v)) => Ok(v),
            (None | Some(""), None) if empty_ok => Ok(f64::NAN),
            (s, None) => bail!(
                "{}:{}: column `{name}`: `{}` is not a number",
                path.display(),
                k + 2,
                s.unwrap_or("")
            ),
        })
        .collect()
}

/// Read a time series (polars, every column as text first, then checked as
/// numbers); errors name the file, the line and the column.
pub fn read(path: &Path) -> Result<TimeSeries> {
    use std::io::BufRead;
    let f = std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut first = String::new();
    std::io::BufReader::new(f)
        .read_line(&mut first)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let header = first.trim_end();
    let legacy = "t_s,torque_outer_Nm,torque_inner_Nm,torque_diff_Nm,torque_full_Nm,angular_momentum_kg_m2_s";
    if header != HEADER && header != legacy {
        bail!("{}:1: expected the header `{HEADER}`", path.display());
    }
    let df = LazyCsvReader::new(path)
        .with_has_header(true)
        .with_infer_schema_length(Some(0))
        .finish()
        .and_then(|lf| lf.collect())
        .with_context(|| format!("cannot read {}", path.display()))?;
    let has = |n: &str| header.split(',').any(|h| h == n);
    let opt = |n: &str| -> Result<Vec<f64>> {
        if has(n) {
            column(&df, n, true, path)
        } else {
            Ok(vec![f64::NAN; df.height()])
        }
    };
    Ok(TimeSeries {
        t: column(&df, "t_s", false, path)?,
        torque_outer: column(&df, "torque_outer_Nm", false, path)?,
        torque_inner: column(&df, "torque_inner_Nm", false, path)?,
        torque_full: column(&df, "torque_full_Nm", false, path)?,
        contacts: opt("contacts")?,
        bridges: opt("bridges")?,
        angular_momentum: column(&df, "angular_momentum_kg_m2_s", true, path)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A native row (counts, energy) and an external code's (none) read back
    /// exactly through the one header; a legacy six-column file still
    /// reads; a bad cell is named by file, line and column.
    #[test]
    fn timeseries_rows_of_every_code_round_trip_through_one_header() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("timeseries.csv");
        let mut text = format!("{HEADER}\n");
        let native = Row {
            t: 0.1 + 0.2,
            torque_outer: -1.0 / 3.0,
            torque_inner: 2e-300,
            torque_full: 0.1284,
            counts: Some((12, 3)),
            kinetic: Some(1.5e-7),
            angular_momentum: -0.0,
        };
        let external = Row {
            counts: None,
            kinetic: None,
            angular_momentum: f64::NAN,
            ..native
        };
        push_row(&mut text, &native);
        push_row(&mut text, &external);
        std::fs::write(&p, &text).unwrap();
        let ts = read(&p).unwrap();
        assert_eq!(ts.t, vec![0.1 + 0.2; 2]);
        assert_eq!(ts.torque_outer[1].to_bits(), (-1.0f64 / 3.0).to_bits());
        assert_eq!(ts.torque_inner[0], 2e-300);
        assert_eq!((ts.contacts[0], ts.bridges[0]), (12.0, 3.0));
        assert!(ts.contacts[1].is_nan() && ts.bridges[1].is_nan());
        assert!(ts.angular_momentum[0] == 0.0 && ts.angular_momentum[1].is_nan());
        std::fs::write(
            &p,
            "t_s,torque_outer_Nm,torque_inner_Nm,torque_diff_Nm,torque_full_Nm,angular_momentum_kg_m2_s\n0.01,1,0.5,0.5,6,0.1\n",
        )
        .unwrap();
        let ts = read(&p).unwrap();
        assert_eq!((ts.torque_full[0], ts.angular_momentum[0]), (6.0, 0.1));
        assert!(ts.contacts[0].is_nan());
        std::fs::write(&p, format!("{HEADER}\n0.01,1,0.5,0.5,x,1,0,0,0\n")).unwrap();
        let e = format!("{:#}", read(&p).unwrap_err());
        assert!(
            e.contains("timeseries.csv:2: column `torque_full_Nm`"),
            "{e}"
        );
        std::fs::write(&p, "t,torque\n").unwrap();
        assert!(format!("{:#}", read(&p).unwrap_err()).contains(":1: expected the header"));
    }
}
