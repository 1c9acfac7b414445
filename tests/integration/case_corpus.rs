//! Data-driven good and bad case files (tests/cases). Each bad file starts
//! with `# expect: TEXT` and `# line: N`: validation must fail with a
//! diagnostic that contains TEXT, names the file and points at line N.

use wetcell::case;

fn files(dir: &str) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(crate::root().join("tests/cases").join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn good_cases_validate_and_round_trip() {
    let good = files("good");
    assert!(good.len() >= 8);
    for path in good {
        let c = case::load_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let back = case::parse("shown", &c.to_toml())
            .unwrap_or_else(|e| panic!("{}: shown form: {e}", path.display()));
        assert_eq!(back.dt, c.dt, "{}", path.display());
        assert_eq!(back.laws(), c.laws(), "{}", path.display());
        assert_eq!(back.spec.particles, c.spec.particles, "{}", path.display());
    }
}

#[test]
fn bad_cases_fail_with_file_line_field_and_message() {
    let bad = files("bad");
    assert!(bad.len() >= 30);
    for path in bad {
        let text = std::fs::read_to_string(&path).unwrap();
        let expect = text
            .lines()
            .next()
            .unwrap()
            .strip_prefix("# expect: ")
            .expect("expect header");
        let line: usize = text
            .lines()
            .nth(1)
            .unwrap()
            .strip_prefix("# line: ")
            .expect("line header")
            .parse()
            .unwrap();
        let err = case::load_file(&path)
            .err()
            .unwrap_or_else(|| panic!("{} validated", path.display()));
        let diags = err.diagnostics();
        let hit = diags
            .iter()
            .find(|d| d.message.contains(expect))
            .unwrap_or_else(|| {
                panic!(
                    "{}: no diagnostic contains `{expect}`; got:\n{err}",
                    path.display()
                )
            });
        assert_eq!(hit.line, line, "{}: wrong line in `{hit}`", path.display());
        let shown = hit.to_string();
        assert!(shown.starts_with(&path.display().to_string()), "{shown}");
        assert!(hit.column > 0, "{shown}");
    }
}

#[test]
fn all_problems_of_a_file_are_reported_at_once() {
    let text = std::fs::read_to_string(crate::root().join("tests/cases/good/base.toml")).unwrap();
    let text = text
        .replace("density = 2000.0", "density = -1.0")
        .replace("contact_angle_deg = 20.0", "contact_angle_deg = 95.0")
        .replace("friction = 0.01", "friction = -1.0");
    let err = case::parse("multi.toml", &text).unwrap_err();
    let fields: Vec<&str> = err.diagnostics().iter().map(|d| d.field.as_str()).collect();
    assert_eq!(
        fields,
        [
            "particles.density",
            "contact.tangential.friction",
            "contact.bridge.contact_angle_deg"
        ]
    );
}

#[test]
fn missing_file_error_names_the_file() {
    let err = case::load_file(std::path::Path::new("/nonexistent/case.toml")).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/case.toml"), "{err}");
}
