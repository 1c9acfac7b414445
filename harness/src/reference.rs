//! The paper's published values and the agreement margins of the equivalence
//! verdicts, read from `reference/paper.toml`.
//!
//! The file is embedded in the binary ([`paper`]); [`load`] reads another copy
//! from disk. Errors name the file, the line and the field.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{anyhow, Context, Result};
use serde::Deserialize;

/// Name under which the embedded file appears in error messages.
pub const EMBEDDED_NAME: &str = "reference/paper.toml (embedded)";

/// Text of `reference/paper.toml`, as embedded at build time.
pub const EMBEDDED: &str = include_str!("../../reference/paper.toml");

/// One published value.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Published {
    /// The value, in `unit`.
    pub value: f64,
    /// Unit: SI, "1" for dimensionless; "nl" and "deg" where the paper uses them.
    pub unit: String,
    /// Where the paper gives it: equation, figure or "text, section N".
    pub source: String,
    /// Remarks; always present where the paper says "about".
    #[serde(default)]
    pub note: Option<String>,
}

/// Relative agreement margin for one coefficient.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Margin {
    /// Accepted `|x - x_paper| / |x_paper|`.
    pub relative: f64,
    /// Why this margin (an engineering choice; the paper gives no uncertainties).
    pub reason: String,
}

impl Margin {
    /// Whether `measured` agrees with `published` within this margin.
    pub fn accepts(&self, measured: f64, published: f64) -> bool {
        (measured - published).abs() <= self.relative * published.abs()
    }
}

/// Citation of the paper.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Citation {
    /// Title of the paper.
    pub title: String,
    /// Path of its text, relative to the shared folder's parent.
    pub text: String,
}

/// Everything `reference/paper.toml` holds.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperReference {
    /// Which paper.
    pub paper: Citation,
    /// Fitted results of section 4 (c0, a, a_prime, T0, b, b_prime, mu,
    /// c_prime, M, P_avg).
    pub coefficients: BTreeMap<String, Published>,
    /// Simulated bridge volumes, in nl (eq. 1).
    pub volumes_nl: Vec<f64>,
    /// Where the volume list comes from.
    pub volumes_source: String,
    /// Remarks on the volume list.
    pub volumes_note: Option<String>,
    /// Liquid bridge parameters (surface_tension, contact_angle).
    pub liquid: BTreeMap<String, Published>,
    /// Geometry entering M (R_i, R_o, R_s, H).
    pub geometry: BTreeMap<String, Published>,
    /// Agreement margins, by coefficient name.
    pub margins: BTreeMap<String, Margin>,
}

impl PaperReference {
    /// A published coefficient by name; the error lists the known names.
    pub fn coefficient(&self, name: &str) -> Result<&Published> {
        lookup(&self.coefficients, "coefficient", name)
    }

    /// A liquid bridge parameter by name; the error lists the known names.
    pub fn liquid(&self, name: &str) -> Result<&Published> {
        lookup(&self.liquid, "liquid parameter", name)
    }

    /// A geometry value by name; the error lists the known names.
    pub fn geometry(&self, name: &str) -> Result<&Published> {
        lookup(&self.geometry, "geometry value", name)
    }

    /// The agreement margin of a coefficient; the error lists the known names.
    pub fn margin(&self, name: &str) -> Result<&Margin> {
        lookup(&self.margins, "margin", name)
    }
}

fn lookup<'a, T>(map: &'a BTreeMap<String, T>, what: &str, name: &str) -> Result<&'a T> {
    map.get(name).ok_or_else(|| {
        let known: Vec<&str> = map.keys().map(String::as_str).collect();
        anyhow!(
            "no published {what} named `{name}`; known: {}",
            known.join(", ")
        )
    })
}

/// The embedded `reference/paper.toml`.
pub fn paper() -> Result<PaperReference> {
    parse(EMBEDDED_NAME, EMBEDDED)
}

/// A reference file on disk, in the format of `reference/paper.toml`.
pub fn load(path: impl AsRef<Path>) -> Result<PaperReference> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read reference file {}", path.display()))?;
    parse(&path.display().to_string(), &text)
}

/// Parse reference text; `file` names it in error messages.
pub fn parse(file: &str, text: &str) -> Result<PaperReference> {
    let raw: RawFile =
        serde_path_to_error::deserialize(toml::Deserializer::new(text)).map_err(|e| {
            let field = e.path().to_string();
            let inner = e.into_inner();
            let line = inner.span().map(|s| line_of(text, s.start));
            let field = if field == "." { String::new() } else { field };
            located(file, line, &field, inner.message().trim())
        })?;
    validate(file, text, raw)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    paper: Citation,
    coefficients: BTreeMap<String, Published>,
    bridge_volumes: RawVolumes,
    liquid: BTreeMap<String, Published>,
    geometry: BTreeMap<String, Published>,
    margins: BTreeMap<String, Margin>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVolumes {
    values: Vec<f64>,
    unit: String,
    source: String,
    #[serde(default)]
    note: Option<String>,
}

fn validate(file: &str, text: &str, raw: RawFile) -> Result<PaperReference> {
    let doc = toml_edit::ImDocument::parse(text).ok();
    let fail = |path: &[&str], msg: String| -> anyhow::Error {
        let line = doc
            .as_ref()
            .and_then(|d| span_of(d.as_item(), path))
            .map(|s| line_of(text, s.start));
        located(file, line, &path.join("."), &msg)
    };
    for (group, map) in [
        ("coefficients", &raw.coefficients),
        ("liquid", &raw.liquid),
        ("geometry", &raw.geometry),
    ] {
        for (name, p) in map {
            if !p.value.is_finite() {
                return Err(fail(&[group, name, "value"], "value must be finite".into()));
            }
            if p.unit.trim().is_empty() {
                return Err(fail(
                    &[group, name, "unit"],
                    "unit must not be empty".into(),
                ));
            }
            if p.source.trim().is_empty() {
                return Err(fail(
                    &[group, name, "source"],
                    "source must not be empty".into(),
                ));
            }
        }
    }
    let v = &raw.bridge_volumes;
    if v.unit != "nl" {
        return Err(fail(
            &["bridge_volumes", "unit"],
            format!("bridge volumes must be in \"nl\", found {:?}", v.unit),
        ));
    }
    if v.values.is_empty() {
        return Err(fail(
            &["bridge_volumes", "values"],
            "no volumes listed".into(),
        ));
    }
    for (i, x) in v.values.iter().enumerate() {
        if !x.is_finite() || *x < 0.0 {
            return Err(fail(
                &["bridge_volumes", "values"],
                format!("volume #{i} = {x} must be finite and >= 0"),
            ));
        }
    }
    if v.values.windows(2).any(|w| w[1] <= w[0]) {
        return Err(fail(
            &["bridge_volumes", "values"],
            "volumes must be strictly increasing".into(),
        ));
    }
    for (name, m) in &raw.margins {
        if !raw.coefficients.contains_key(name) {
            let known: Vec<&str> = raw.coefficients.keys().map(String::as_str).collect();
            return Err(fail(
                &["margins", name],
                format!(
                    "margin for unknown coefficient `{name}`; known: {}",
                    known.join(", ")
                ),
            ));
        }
        if !(m.relative.is_finite() && m.relative > 0.0) {
            return Err(fail(
                &["margins", name, "relative"],
                format!(
                    "relative margin must be finite and > 0, found {}",
                    m.relative
                ),
            ));
        }
        if m.reason.trim().is_empty() {
            return Err(fail(
                &["margins", name, "reason"],
                "reason must not be empty".into(),
            ));
        }
    }
    Ok(PaperReference {
        paper: raw.paper,
        coefficients: raw.coefficients,
        volumes_nl: raw.bridge_volumes.values,
        volumes_source: raw.bridge_volumes.source,
        volumes_note: raw.bridge_volumes.note,
        liquid: raw.liquid,
        geometry: raw.geometry,
        margins: raw.margins,
    })
}

/// `file:line: field `x`: message`, leaving out what is unknown.
fn located(file: &str, line: Option<usize>, field: &str, message: &str) -> anyhow::Error {
    let mut s = file.to_string();
    if let Some(line) = line {
        s.push_str(&format!(":{line}"));
    }
    if !field.is_empty() {
        s.push_str(&format!(": field `{field}`"));
    }
    let message = message.replace('\n', " ");
    anyhow!("{s}: {message}")
}

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    let offset = offset.min(text.len());
    text.as_bytes()[..offset]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Span of the deepest item found along `path` (value, else key).
fn span_of(item: &toml_edit::Item, path: &[&str]) -> Option<std::ops::Range<usize>> {
    let mut item = item;
    let mut best = None;
    for key in path {
        let Some((k, next)) = item.as_table_like().and_then(|t| t.get_key_value(key)) else {
            return best;
        };
        best = k.span().or(best);
        item = next;
    }
    item.span().filter(|_| item.is_value()).or(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The coefficients compared by the equivalence verdicts.
    const VERDICT_COEFFICIENTS: [&str; 8] =
        ["c0", "a", "a_prime", "T0", "b", "b_prime", "mu", "c_prime"];

    #[test]
    fn embedded_file_parses() {
        let r = paper().unwrap();
        assert_eq!(r.coefficient("c0").unwrap().value, 1.045);
        assert_eq!(r.coefficient("a").unwrap().value, 1.179e4);
        assert_eq!(r.coefficient("a_prime").unwrap().value, 1.004e4);
        assert_eq!(r.coefficient("T0").unwrap().value, 0.1248);
        assert_eq!(r.coefficient("b").unwrap().value, 33.46);
        assert_eq!(r.coefficient("b_prime").unwrap().value, 28.49);
        assert_eq!(r.coefficient("T0").unwrap().unit, "N m");
        assert_eq!(
            r.volumes_nl,
            vec![0.0, 1.0, 2.0, 4.2, 8.0, 14.0, 20.0, 75.0, 140.0, 200.0]
        );
        assert_eq!(r.liquid("surface_tension").unwrap().value, 0.020);
        assert_eq!(r.liquid("contact_angle").unwrap().unit, "deg");
        for g in ["R_i", "R_o", "R_s", "H"] {
            assert_eq!(r.geometry(g).unwrap().unit, "m");
        }
    }

    #[test]
    fn approximate_values_carry_a_note() {
        let r = paper().unwrap();
        for name in ["mu", "c_prime", "M", "P_avg"] {
            let note = r.coefficient(name).unwrap().note.as_deref().unwrap_or("");
            assert!(note.starts_with("about"), "{name}: {note}");
        }
    }

    #[test]
    fn every_margin_names_a_coefficient() {
        let r = paper().unwrap();
        for name in r.margins.keys() {
            assert!(r.coefficient(name).is_ok(), "margin {name}");
        }
        for name in VERDICT_COEFFICIENTS {
            let m = r.margin(name).unwrap();
            assert!(m.relative > 0.0 && !m.reason.is_empty(), "{name}");
        }
    }

    #[test]
    fn primed_slopes_follow_rupture_factor() {
        // S_c = (1 + theta/2) V_b^(1/3), theta in radians (eq. 4), so
        // a/a' = b/b' = 1 + theta/2 = 1.174533 for 20 degrees. The published
        // values have 4 significant digits; their rounding alone moves a/a'
        // by up to 9.2e-4 and b/b' by up to 3.2e-4 (relative). Tolerance 1e-3.
        let r = paper().unwrap();
        let theta = r.liquid("contact_angle").unwrap().value.to_radians();
        let factor = 1.0 + theta / 2.0;
        assert!((factor - 1.1745).abs() < 1e-4);
        let v = |n: &str| r.coefficient(n).unwrap().value;
        for (num, den) in [("a", "a_prime"), ("b", "b_prime")] {
            let ratio = v(num) / v(den);
            assert!(
                (ratio / factor - 1.0).abs() < 1e-3,
                "{num}/{den} = {ratio}, expected {factor}"
            );
        }
    }

    #[test]
    fn geometry_gives_published_m() {
        let r = paper().unwrap();
        let g = |n: &str| r.geometry(n).unwrap().value;
        let (ri, ro, rs, h) = (g("R_i"), g("R_o"), g("R_s"), g("H"));
        let pi = std::f64::consts::PI;
        let m = 2.0 * pi * h * (ro * ro - ri * ri)
            + 2.0 / 3.0 * pi * (ro.powi(3) + ri.powi(3) - 2.0 * rs.powi(3));
        // Published to 2 digits: 0.0031 means [0.00305, 0.00315).
        assert!(
            (m - r.coefficient("M").unwrap().value).abs() < 0.5e-4,
            "M = {m}"
        );
    }

    #[test]
    fn unknown_name_lists_known() {
        let r = paper().unwrap();
        let e = r.coefficient("c1").unwrap_err().to_string();
        assert!(
            e.contains("c1") && e.contains("a_prime") && e.contains("T0"),
            "{e}"
        );
    }

    #[test]
    fn broken_file_names_line_and_field() {
        // A string where a number goes.
        let bad = EMBEDDED.replacen("value = 0.1248", "value = \"0.1248\"", 1);
        let line = bad.lines().position(|l| l.contains("\"0.1248\"")).unwrap() + 1;
        let e = parse("bad.toml", &bad).unwrap_err().to_string();
        assert!(e.starts_with(&format!("bad.toml:{line}:")), "{e}");
        assert!(e.contains("coefficients.T0.value"), "{e}");

        // A syntax error.
        let bad = "[paper]\ntitle = \"x\"\ntext = \n";
        let e = parse("syntax.toml", bad).unwrap_err().to_string();
        assert!(e.starts_with("syntax.toml:3"), "{e}");

        // A missing field.
        let bad = EMBEDDED.replacen("unit = \"N/m\"\n", "", 1);
        let e = parse("missing.toml", &bad).unwrap_err().to_string();
        assert!(
            e.contains("liquid.surface_tension") && e.contains("unit"),
            "{e}"
        );
        assert!(e.starts_with("missing.toml:"), "{e}");

        // A margin for a coefficient that does not exist (validation).
        let bad = EMBEDDED.replacen("[margins.c0]", "[margins.c9]", 1);
        let line = bad.lines().position(|l| l == "[margins.c9]").unwrap() + 1;
        let e = parse("margin.toml", &bad).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("margin.toml:{line}: field `margins.c9`")),
            "{e}"
        );
    }

    #[test]
    fn load_reads_disk_and_names_missing_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("paper.toml");
        std::fs::write(&p, EMBEDDED).unwrap();
        assert_eq!(load(&p).unwrap(), paper().unwrap());
        let e = format!("{:#}", load(dir.path().join("nope.toml")).unwrap_err());
        assert!(e.contains("nope.toml"), "{e}");
    }

    #[test]
    fn margin_accepts() {
        let m = Margin {
            relative: 0.25,
            reason: String::new(),
        };
        assert!(m.accepts(1.2, 1.0) && m.accepts(0.75, 1.0) && !m.accepts(1.3, 1.0));
    }
}
