//! Changes of single case fields given on the command line
//! (`wetcell campaign --set KEY=VALUE`, `--branch-set KEY=VALUE`): the
//! open settings of the paper (PARAMETERS.md) tried without writing a case
//! file for each.
//!
//! A setting names a field by its dotted path in the case file
//! (`contact.normal.damping`, `contact.bridge.radius`) and gives a TOML
//! value (`2e-3`, `100`, `"reduced"`; a bare word that is not TOML is taken
//! as a string, so `contact.bridge.radius=reduced` works unquoted). The
//! changed case is validated as a whole, with every problem named by the
//! flag and the setting it came from.

use super::{parse, Case, CaseError, Diagnostic};
use std::fmt;

/// One `KEY=VALUE` change of a case.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// Dotted path of the field, e.g. `contact.normal.damping`.
    pub key: String,
    /// The value as given.
    pub value: String,
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.key, self.value)
    }
}

impl Setting {
    /// Parse `KEY=VALUE`; `flag` names the option in the error.
    pub fn parse(arg: &str, flag: &str) -> Result<Setting, String> {
        let Some((k, v)) = arg.split_once('=') else {
            return Err(format!(
                "{flag} {arg}: expected KEY=VALUE, e.g. contact.normal.damping=2e-3"
            ));
        };
        let (k, v) = (k.trim(), v.trim());
        let ok = !k.is_empty()
            && k.split('.').all(|s| {
                !s.is_empty()
                    && s.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            });
        if !ok {
            return Err(format!(
                "{flag} {arg}: `{k}` is not a dotted field path (e.g. contact.normal.damping)"
            ));
        }
        if v.is_empty() {
            return Err(format!("{flag} {arg}: no value after `=`"));
        }
        Ok(Setting {
            key: k.to_string(),
            value: v.to_string(),
        })
    }

    /// Parse each of `args`.
    pub fn parse_all(args: &[String], flag: &str) -> Result<Vec<Setting>, String> {
        args.iter().map(|a| Setting::parse(a, flag)).collect()
    }

    /// The value as TOML: the text itself where it is a TOML value, else a
    /// string.
    fn toml_value(&self) -> toml_edit::Value {
        self.value
            .parse::<toml_edit::Value>()
            .unwrap_or_else(|_| toml_edit::Value::from(self.value.as_str()))
    }

    /// Whether this setting only changes the liquid bridges (no effect on a
    /// dry run).
    pub fn wet_only(&self) -> bool {
        self.key.starts_with("contact.bridge.") && self.key != "contact.bridge.law"
    }
}

/// The settings as one line, `KEY=VALUE, KEY=VALUE`.
pub fn describe(settings: &[Setting]) -> String {
    settings
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// What happens to a time step written as a rule ("0.02 t_c").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// The rule is resolved again with the changed laws (a case of its own:
    /// `--set`, as its own case file would be).
    Rule,
    /// The time step stays the one the case resolved to (a run that
    /// continues another's state: `--branch-set`, as the authors' driver
    /// keeps its step when it switches the damping after filling).
    Kept,
}

/// `case` with `settings` applied (validated again as a whole); `flag`
/// names the option in errors. Without settings the case comes back as it
/// is. The description records the change, so the changed case (and every
/// state and run made from it) says what it is.
pub fn apply(case: &Case, settings: &[Setting], flag: &str, step: Step) -> Result<Case, CaseError> {
    if settings.is_empty() {
        return Ok(case.clone());
    }
    let named = |s: &Setting, message: String| Diagnostic {
        file: format!("{flag} {s}"),
        line: 0,
        column: 0,
        field: s.key.clone(),
        message,
    };
    let mut doc: toml_edit::DocumentMut = case
        .to_toml()
        .parse()
        .expect("a resolved case is valid TOML");
    let mut errs = Vec::new();
    for s in settings {
        let parts: Vec<&str> = s.key.split('.').collect();
        let (last, tables) = parts.split_last().expect("a key has a part");
        let mut missing = None;
        {
            let mut item = doc.as_item();
            for (i, t) in tables.iter().enumerate() {
                match item.get(t) {
                    Some(next) if next.is_table_like() => item = next,
                    _ => {
                        missing = Some(tables[..=i].join("."));
                        break;
                    }
                }
            }
        }
        if let Some(m) = missing {
            errs.push(named(
                s,
                format!(
                    "the case has no table [{m}]; a setting changes a field of an existing table"
                ),
            ));
            continue;
        }
        let mut item = doc.as_item_mut();
        for t in tables {
            item = item.get_mut(t).expect("checked above");
        }
        let table = item.as_table_like_mut().expect("checked table-like");
        if table.get(last).is_some_and(|i| i.is_table_like()) {
            errs.push(named(s, format!("`{}` is a table, not a field", s.key)));
            continue;
        }
        table.insert(last, toml_edit::Item::Value(s.toml_value()));
    }
    if !errs.is_empty() {
        return Err(CaseError::Invalid(errs));
    }
    // The resolved text holds the time step in seconds; a step written as
    // a rule ("0.02 t_c") is kept as that rule, so that it follows a changed
    // stiffness or density as the case file's own step would.
    if step == Step::Rule && !settings.iter().any(|s| s.key == "time.step") {
        doc["time"]["step"] = toml_edit::value(case.spec.time.step.clone());
    }
    let note = format!("changed by {flag}: {}", describe(settings));
    let desc = match doc.get("description").and_then(|d| d.as_str()) {
        Some(d) if !d.is_empty() => format!("{d} ({note})"),
        _ => note.clone(),
    };
    doc["description"] = toml_edit::value(desc);
    let origin = format!("{} with {flag} {}", case.origin, describe(settings));
    parse(&origin, &doc.to_string()).map_err(|e| match e {
        CaseError::Invalid(ds) => CaseError::Invalid(
            ds.into_iter()
                .map(|d| {
                    // Name the setting a problem comes from, not a line of
                    // the generated text.
                    match settings.iter().find(|s| {
                        d.field.starts_with(&s.key)
                            || s.key.starts_with(&d.field) && !d.field.is_empty()
                    }) {
                        Some(s) => named(s, d.message),
                        None => Diagnostic {
                            file: origin.clone(),
                            line: 0,
                            column: 0,
                            ..d
                        },
                    }
                })
                .collect(),
        ),
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Case {
        crate::case::profiles::profile("paper").unwrap().unwrap()
    }

    fn set(args: &[&str]) -> Vec<Setting> {
        args.iter()
            .map(|a| Setting::parse(a, "--set").unwrap())
            .collect()
    }

    #[test]
    fn a_setting_changes_only_its_field() {
        let base = paper();
        let v = apply(
            &base,
            &set(&["contact.normal.damping=2e-3"]),
            "--branch-set",
            Step::Kept,
        )
        .unwrap();
        assert_eq!(v.laws().normal.damping, 2e-3);
        let mut back = v.laws();
        back.normal.damping = base.laws().normal.damping;
        assert_eq!(back, base.laws());
        assert_eq!(v.dt, base.dt);
        assert!(v.spec.description.contains("contact.normal.damping=2e-3"));
    }

    #[test]
    fn a_bare_word_is_a_string_and_an_integer_is_a_number() {
        let base = paper();
        let v = apply(
            &base,
            &set(&[
                "contact.bridge.radius=reduced",
                "contact.normal.stiffness=100",
            ]),
            "--set",
            Step::Rule,
        )
        .unwrap();
        assert!(format!("{:?}", v.spec.contact.bridge).contains("Reduced"));
        assert_eq!(v.laws().normal.stiffness, 100.0);
        // k sets the time step (0.02 t_c): dt grows by sqrt(120/100), to
        // 1e-4 (t_c is the damped period: gamma_0^2 / (4 k m) ~ 1e-4).
        let ratio = v.dt / base.dt;
        assert!((ratio - (1.2f64).sqrt()).abs() < 1e-4, "{ratio}");
        let kept = apply(
            &base,
            &set(&["contact.normal.stiffness=100"]),
            "--branch-set",
            Step::Kept,
        )
        .unwrap();
        assert_eq!(kept.dt, base.dt);
    }

    #[test]
    fn bad_settings_name_the_flag_the_key_and_what_was_expected() {
        let base = paper();
        for (arg, want) in [
            ("contact.normal.damping=-1", "contact.normal.damping"),
            ("contact.bridge.radius=median", "contact.bridge.radius"),
            ("contact.normal.dampnig=1e-3", "dampnig"),
            ("contakt.normal.damping=1e-3", "no table [contakt]"),
            ("contact.normal=1", "is a table"),
        ] {
            let e = apply(&base, &set(&[arg]), "--branch-set", Step::Kept)
                .unwrap_err()
                .to_string();
            assert!(e.contains("--branch-set"), "{arg}: {e}");
            assert!(e.contains(want), "{arg}: {e}");
        }
        for bad in ["contact.normal.damping", "=3", "a..b=1", "k="] {
            assert!(Setting::parse(bad, "--set").is_err(), "{bad}");
        }
    }

    #[test]
    fn no_settings_keep_the_case_and_its_digest() {
        let base = paper();
        let v = apply(&base, &[], "--set", Step::Rule).unwrap();
        assert_eq!(v.to_toml(), base.to_toml());
    }
}
