//! The `wetcell` binary: exit codes and messages a user sees.

use std::process::Command;

fn wetcell(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_wetcell"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn case_show_prints_a_case_that_checks_again() {
    let out = wetcell(&["case", "show", "paper"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("stiffness = 120.0  # N/m, k"), "{text}");
    assert!(text.contains("V_b = 14.0 nl"), "{text}");
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("paper.toml");
    std::fs::write(&f, &text).unwrap();
    let check = wetcell(&["case", "check", f.to_str().unwrap()]);
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
}

#[test]
fn case_check_reports_file_line_and_field_and_exits_1() {
    let f = crate::root().join("tests/cases/bad/negative-stiffness.toml");
    let out = wetcell(&["case", "check", f.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("negative-stiffness.toml:18:13: field `contact.normal.stiffness`: normal stiffness must be a positive number, got -120.0"), "{err}");
}

#[test]
fn unknown_profile_lists_the_profiles() {
    let out = wetcell(&["case", "show", "nosuchprofile"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("paper") && err.contains("bench-bed"), "{err}");
}

#[test]
fn micro_subset_writes_table_csv_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = wetcell(&[
        "micro",
        "--case",
        "impact-equal",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("4 passed, 0 failed"), "{text}");
    assert!(dir.path().join("micro.csv").exists() && dir.path().join("micro.json").exists());
}
