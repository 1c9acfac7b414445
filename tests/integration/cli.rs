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

/// `wetcell reproduce --profile smoke` (the README's main command): prepare,
/// three bridge volumes, report and gate against reference/golden/smoke.json,
/// exit 0; the same report against a golden file with one torque moved by
/// 10 tolerances fails with exit 1, naming the value, both numbers and the
/// tolerance, also in the JUnit file; a missing report is an error (exit 2).
#[test]
fn reproduce_smoke_passes_its_gate_and_a_perturbed_golden_fails() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("smoke");
    let o = wetcell(&[
        "reproduce",
        "--profile",
        "smoke",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(text.contains("gate: 7 checks, 0 failed"), "{text}");
    for f in [
        "report/index.html",
        "report/report.md",
        "report/summary.json",
        "report/figures/fig1_bridge_force.svg",
        "report/figures/fig2a_c_vs_vb.svg",
        "report/figures/fig4b_t_vs_sc.svg",
        "report/figures/fig5_t_and_tmacro.svg",
        "gate.xml",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let html = std::fs::read_to_string(out.join("report/index.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("T = T0 + b V_b^(1/3)"));
    // Perturb one golden torque.
    let golden: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(crate::root().join("reference/golden/smoke.json")).unwrap(),
    )
    .unwrap();
    let mut bad = golden.clone();
    let v = &mut bad["values"][1];
    let moved = v["value"].as_f64().unwrap() + 10.0 * v["tolerance"].as_f64().unwrap();
    v["value"] = serde_json::json!(moved);
    let gp = dir.path().join("bad.json");
    std::fs::write(&gp, serde_json::to_string(&bad).unwrap()).unwrap();
    let junit = dir.path().join("gate.xml");
    let report = out.join("report");
    let o = wetcell(&[
        "gate",
        report.to_str().unwrap(),
        "--golden",
        gp.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let key = golden["values"][1]["key"].as_str().unwrap();
    let line = text.lines().find(|l| l.starts_with("FAIL")).unwrap();
    assert!(
        line.contains(key) && line.contains("golden") && line.contains("tolerance"),
        "{line}"
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("failures=\"1\"") && xml.contains(key), "{xml}");
    let o = wetcell(&["gate", dir.path().join("nothing").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}
