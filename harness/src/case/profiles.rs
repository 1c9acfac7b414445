//! Built-in case profiles, selected by name.

use crate::case::{self, Case, CaseError};
use std::path::Path;

/// Name and TOML text of every built-in profile.
pub const PROFILES: &[(&str, &str)] = &[
    ("paper", include_str!("../../profiles/paper.toml")),
    ("smoke", include_str!("../../profiles/smoke.toml")),
    (
        "crosscode-smoke",
        include_str!("../../profiles/crosscode-smoke.toml"),
    ),
    ("crosscode", include_str!("../../profiles/crosscode.toml")),
    ("bench-bed", include_str!("../../profiles/bench-bed.toml")),
];

/// The names of the built-in profiles.
pub fn names() -> Vec<&'static str> {
    PROFILES.iter().map(|p| p.0).collect()
}

/// A built-in profile by name.
pub fn profile(name: &str) -> Option<Result<Case, CaseError>> {
    PROFILES
        .iter()
        .find(|p| p.0 == name)
        .map(|p| case::parse(&format!("profile {}", p.0), p.1))
}

/// A profile name or a case file path.
pub fn load(name_or_path: &str) -> Result<Case, CaseError> {
    if let Some(c) = profile(name_or_path) {
        return c;
    }
    let path = Path::new(name_or_path);
    if !path.exists() && !name_or_path.contains('/') && !name_or_path.ends_with(".toml") {
        return Err(CaseError::Invalid(vec![case::Diagnostic {
            file: name_or_path.to_string(),
            line: 0,
            column: 0,
            field: String::new(),
            message: format!(
                "no built-in profile and no file of this name; profiles: {}",
                names().join(", ")
            ),
        }]));
    }
    case::load_file(path)
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_profile_validates_and_round_trips() {
        for (name, _) in super::PROFILES {
            let c = super::profile(name).unwrap().unwrap();
            let text = c.to_toml();
            let back = crate::case::parse("shown", &text).unwrap();
            assert_eq!(back.dt, c.dt, "{name}");
            assert_eq!(back.laws(), c.laws(), "{name}");
            assert_eq!(
                back.to_toml().lines().skip(1).collect::<Vec<_>>(),
                text.lines().skip(1).collect::<Vec<_>>()
            );
        }
    }

    #[test]
    fn paper_profile_time_step_matches_parameters() {
        // PARAMETERS.md: about 1.35e-5 s for k = 120 N/m and a 2.2 mm particle.
        let c = super::profile("paper").unwrap().unwrap();
        assert!((c.dt - 1.354e-5).abs() < 0.005e-5, "{}", c.dt);
    }
}
