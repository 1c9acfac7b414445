//! JUnit XML reports for CI systems (GitLab, Jenkins, GitHub test reporters).
//!
//! One `<testsuites>` element holding one `<testsuite>`. The output is
//! deterministic: no timestamps or host names, cases in the order given,
//! times with millisecond resolution.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};

/// One test case of the report.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TestCase {
    /// Name of the case.
    pub name: String,
    /// Group of the case (CI systems show it as the class).
    pub classname: String,
    /// Duration in seconds; negative or non-finite values are written as 0.
    pub time_s: f64,
    /// Failure text (an assertion that did not hold); its first line becomes
    /// the `message` attribute.
    pub failure: Option<String>,
    /// Error text (the case could not run); its first line becomes the
    /// `message` attribute.
    pub error: Option<String>,
    /// Captured output, written as `<system-out>`.
    pub system_out: Option<String>,
}

/// The report as XML text. A case with both a failure and an error counts
/// in both totals and carries both elements.
pub fn to_xml(suite_name: &str, cases: &[TestCase]) -> String {
    let failures = cases.iter().filter(|c| c.failure.is_some()).count();
    let errors = cases.iter().filter(|c| c.error.is_some()).count();
    // fold from +0.0: an empty f64 sum is -0.0, which would print "-0.000".
    let total = cases.iter().fold(0.0, |t, c| t + clean_time(c.time_s));
    let totals = format!(
        "name=\"{}\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{}\"",
        escape_attr(suite_name),
        cases.len(),
        fmt_time(total)
    );
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(s, "<testsuites {totals}>");
    let _ = writeln!(s, "  <testsuite {totals}>");
    for c in cases {
        let _ = write!(
            s,
            "    <testcase name=\"{}\" classname=\"{}\" time=\"{}\"",
            escape_attr(&c.name),
            escape_attr(&c.classname),
            fmt_time(clean_time(c.time_s))
        );
        if c.failure.is_none() && c.error.is_none() && c.system_out.is_none() {
            s.push_str("/>\n");
            continue;
        }
        s.push_str(">\n");
        for (tag, text) in [("failure", &c.failure), ("error", &c.error)] {
            if let Some(text) = text {
                let message = text.lines().next().unwrap_or("");
                let _ = writeln!(
                    s,
                    "      <{tag} message=\"{}\">{}</{tag}>",
                    escape_attr(message),
                    escape_text(text)
                );
            }
        }
        if let Some(out) = &c.system_out {
            let _ = writeln!(s, "      <system-out>{}</system-out>", escape_text(out));
        }
        s.push_str("    </testcase>\n");
    }
    s.push_str("  </testsuite>\n</testsuites>\n");
    s
}

/// Write the report to `path`: to a temporary name in the same folder first,
/// then renamed, so a reader never sees a half-written file. Creates the
/// folder if needed.
pub fn write(path: impl AsRef<Path>, suite_name: &str, cases: &[TestCase]) -> Result<()> {
    let path = path.as_ref();
    path.file_name()
        .with_context(|| format!("JUnit report path {} has no file name", path.display()))?;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir).with_context(|| {
            format!(
                "cannot create folder {} for JUnit report {}",
                dir.display(),
                path.display()
            )
        })?;
    }
    crate::files::output::write_atomic(path, to_xml(suite_name, cases).as_bytes())
        .with_context(|| format!("cannot write JUnit report {}", path.display()))
}

fn clean_time(t: f64) -> f64 {
    if t.is_finite() && t > 0.0 {
        t
    } else {
        0.0
    }
}

fn fmt_time(t: f64) -> String {
    format!("{t:.3}")
}

/// Characters XML 1.0 cannot carry, plus C0/C1 controls other than tab and
/// newline: replaced by U+FFFD.
fn replace_control(c: char) -> Option<char> {
    if (c.is_control() && c != '\t' && c != '\n') || c == '\u{FFFE}' || c == '\u{FFFF}' {
        Some('\u{FFFD}')
    } else {
        None
    }
}

/// Escape character data.
fn escape_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(replace_control(c).unwrap_or(c)),
        }
    }
    out
}

/// Escape an attribute value; tab and newline as character references so
/// attribute normalisation keeps them.
fn escape_attr(s: &str) -> String {
    escape_text(s).replace('\t', "&#9;").replace('\n', "&#10;")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(name: &str) -> TestCase {
        TestCase {
            name: name.into(),
            classname: "wetcell.verdicts".into(),
            time_s: 0.25,
            ..Default::default()
        }
    }

    fn sample() -> Vec<TestCase> {
        vec![
            case("c0"),
            TestCase {
                failure: Some("a = 9.1e3 outside 25 %\nof 1.179e4".into()),
                ..case("a <slope> & \"quoted\" 'single'")
            },
            TestCase {
                error: Some("run crashed\u{1}\u{7f}".into()),
                system_out: Some("log <b>\ttab\n".into()),
                time_s: f64::NAN,
                ..case("T0")
            },
            TestCase {
                failure: Some("both".into()),
                error: Some("both".into()),
                ..case("b")
            },
        ]
    }

    /// A tiny well-formedness check: balanced, properly nested tags, quoted
    /// attributes, no raw `<` or `&` outside tags and known references, no
    /// control characters other than tab and newline. Returns the element
    /// names in document order.
    fn check_well_formed(xml: &str) -> Vec<String> {
        let body = xml
            .strip_prefix("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n")
            .expect("XML declaration");
        let mut stack: Vec<String> = Vec::new();
        let mut seen = Vec::new();
        let mut rest = body;
        while !rest.is_empty() {
            let lt = rest.find('<').unwrap_or(rest.len());
            check_chars(&rest[..lt]);
            rest = &rest[lt..];
            if rest.is_empty() {
                break;
            }
            let gt = rest.find('>').expect("unterminated tag");
            let tag = &rest[1..gt];
            rest = &rest[gt + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(stack.pop().as_deref(), Some(name), "mismatched </{name}>");
                continue;
            }
            let self_closing = tag.ends_with('/');
            let tag = tag.trim_end_matches('/');
            let (name, mut attrs) = tag.split_once(' ').unwrap_or((tag, ""));
            assert!(
                !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-'),
                "bad name {name:?}"
            );
            while !attrs.trim().is_empty() {
                let a = attrs.trim_start();
                let eq = a.find("=\"").expect("attribute without =\"");
                let v = &a[eq + 2..];
                let end = v.find('"').expect("unterminated attribute");
                check_chars(&v[..end]);
                assert!(
                    !v[..end].contains(['\n', '\t']),
                    "raw whitespace in attribute"
                );
                attrs = &v[end + 1..];
            }
            seen.push(name.to_string());
            if !self_closing {
                stack.push(name.to_string());
            }
        }
        assert!(stack.is_empty(), "unclosed {stack:?}");
        seen
    }

    fn check_chars(s: &str) {
        assert!(!s.contains(['<', '>', '"', '\'']), "raw markup in {s:?}");
        for c in s.chars() {
            assert!(!c.is_control() || c == '\t' || c == '\n', "control {c:?}");
        }
        let mut parts = s.split('&');
        parts.next();
        for p in parts {
            let known = ["amp;", "lt;", "gt;", "quot;", "apos;", "#9;", "#10;"];
            assert!(known.iter().any(|k| p.starts_with(k)), "bad reference &{p}");
        }
    }

    #[test]
    fn escapes_text_and_attributes() {
        assert_eq!(
            escape_text("a&b<c>d\"e'f"),
            "a&amp;b&lt;c&gt;d&quot;e&apos;f"
        );
        assert_eq!(
            escape_text("x\u{0}y\u{1b}z\r\u{85}"),
            "x\u{FFFD}y\u{FFFD}z\u{FFFD}\u{FFFD}"
        );
        assert_eq!(escape_text("tab\tnl\n"), "tab\tnl\n");
        assert_eq!(escape_attr("l1\nl2\t<"), "l1&#10;l2&#9;&lt;");
        let xml = to_xml("s&s", &sample());
        assert!(
            xml.contains("name=\"a &lt;slope&gt; &amp; &quot;quoted&quot; &apos;single&apos;\"")
        );
        assert!(xml.contains("<error message=\"run crashed\u{FFFD}\u{FFFD}\">"));
        assert!(xml.contains("<system-out>log &lt;b&gt;\ttab\n</system-out>"));
        assert!(xml.contains("<failure message=\"a = 9.1e3 outside 25 %\">a = 9.1e3 outside 25 %\nof 1.179e4</failure>"));
        assert!(xml.contains("<testsuites name=\"s&amp;s\""));
    }

    #[test]
    fn counts_failures_errors_and_time() {
        let xml = to_xml("verdicts", &sample());
        let totals = "name=\"verdicts\" tests=\"4\" failures=\"2\" errors=\"2\" time=\"0.750\"";
        assert!(xml.contains(&format!("<testsuites {totals}>")), "{xml}");
        assert!(xml.contains(&format!("<testsuite {totals}>")), "{xml}");
        assert!(xml.contains("name=\"T0\" classname=\"wetcell.verdicts\" time=\"0.000\""));
        let empty = to_xml("none", &[]);
        assert!(empty.contains("tests=\"0\" failures=\"0\" errors=\"0\" time=\"0.000\""));
        check_well_formed(&empty);
    }

    #[test]
    fn output_is_well_formed() {
        let seen = check_well_formed(&to_xml("verdicts", &sample()));
        let count = |n: &str| seen.iter().filter(|s| *s == n).count();
        assert_eq!(seen[0], "testsuites");
        assert_eq!(seen[1], "testsuite");
        assert_eq!(count("testsuites"), 1);
        assert_eq!(count("testsuite"), 1);
        assert_eq!(count("testcase"), 4);
        assert_eq!(count("failure"), 2);
        assert_eq!(count("error"), 2);
        assert_eq!(count("system-out"), 1);
    }

    #[test]
    fn deterministic() {
        assert_eq!(to_xml("v", &sample()), to_xml("v", &sample()));
    }

    #[test]
    fn write_renames_into_place_and_names_file_on_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("reports").join("junit.xml");
        write(&p, "v", &sample()).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), to_xml("v", &sample()));
        let left: Vec<_> = std::fs::read_dir(p.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("junit.xml")]);

        // The target is a folder: the rename fails, the message names it.
        let target = dir.path().join("occupied");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("x"), "keep").unwrap();
        let e = format!("{:#}", write(&target, "v", &[]).unwrap_err());
        assert!(e.contains("occupied"), "{e}");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp"))
            .collect();
        assert!(left.is_empty(), "temporary left: {left:?}");
    }
}
