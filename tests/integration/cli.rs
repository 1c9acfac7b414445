//! The `wetcell` binary: exit codes and messages a user sees.

use std::process::Command;
use wetcell::report::gate::Golden;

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
    let golden: Golden = crate::read_typed(&crate::root().join("reference/golden/smoke.json"));
    let mut bad = golden.clone();
    let v = &mut bad.values[1];
    v.value += 10.0 * v.tolerance;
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
    let key = golden.values[1].key.as_str();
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

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn shear_refuses_bad_flags_and_never_overwrites_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let prep = dir.path().join("prep");
    let case = crate::root().join("tests/data/tiny-cell.toml");
    let o = wetcell(&[
        "prepare",
        "--profile",
        case.to_str().unwrap(),
        "--out",
        prep.to_str().unwrap(),
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let state = prep.join("state.csv");
    let st = state.to_str().unwrap();
    let run = dir.path().join("run");
    let r = run.to_str().unwrap();
    // A CLI value goes through the checks of the case field it stands for.
    for (flags, want) in [
        (vec!["--vb=-3nl"], "--vb"),
        (vec!["--vb", "0nl", "--duration", "nan"], "--duration"),
        (vec!["--vb", "0nl", "--duration=-1"], "--duration"),
        (vec!["--vb", "0nl", "--threads", "0"], "--threads"),
    ] {
        let mut args = vec!["shear", "--state", st, "--out", r];
        args.extend(flags.iter().copied());
        let o = wetcell(&args);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {}", text(&o));
        assert!(text(&o).contains(want), "{flags:?}: {}", text(&o));
        assert!(!run.join("run.json").exists(), "{flags:?} started a run");
    }
    let o = wetcell(&[
        "shear",
        "--state",
        st,
        "--vb",
        "14nl",
        "--out",
        r,
        "--duration",
        "0.01",
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let before: Vec<(String, Vec<u8>)> = ["timeseries.csv", "summary.json", "checkpoint.bin"]
        .iter()
        .map(|f| (f.to_string(), std::fs::read(run.join(f)).unwrap()))
        .collect();
    // A second start into the same directory is refused; nothing changes.
    let o = wetcell(&[
        "shear",
        "--state",
        st,
        "--vb",
        "0nl",
        "--out",
        r,
        "--duration",
        "0.002",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--resume"), "{}", text(&o));
    // A resume of the finished run says so and changes nothing.
    let o = wetcell(&["shear", "--resume", r]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("nothing to do"), "{}", text(&o));
    for (f, b) in &before {
        assert!(&std::fs::read(run.join(f)).unwrap() == b, "{f} changed");
    }
    // A branch of it: the time axis goes on, the parent is named.
    let child = dir.path().join("child");
    let o = wetcell(&[
        "shear",
        "--from",
        r,
        "--vb",
        "200nl",
        "--out",
        child.to_str().unwrap(),
        "--duration",
        "0.005",
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("branched from"), "{}", text(&o));
    let s: wetcell::cell::shearcell::ShearSummary = crate::read_typed(&child.join("summary.json"));
    assert!(s.parent.as_ref().unwrap().time_s > 0.009, "{s:?}");
    assert!(s.simulated_s > 0.014, "{s:?}");
}

#[test]
fn store_keys_that_are_not_keys_are_refused_before_they_become_paths() {
    let dir = tempfile::tempdir().unwrap();
    let store = dir.path().join("store");
    for key in ["../../x", "0123456789abcdeg", "0123", "/etc/passwd"] {
        let o = wetcell(&[
            "store",
            "exec",
            "--store",
            store.to_str().unwrap(),
            "--key",
            key,
        ]);
        assert_eq!(o.status.code(), Some(2), "{key}: {}", text(&o));
        assert!(
            text(&o).contains("16 lowercase hexadecimal"),
            "{key}: {}",
            text(&o)
        );
    }
    assert!(!dir.path().join("x").exists());
}

#[test]
fn report_out_never_writes_into_a_run_directory_or_over_other_files() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(run.join("run.json"), "{}").unwrap();
    std::fs::write(run.join("timeseries.csv"), "keep").unwrap();
    for out in [run.clone(), run.join("report")] {
        let o = wetcell(&[
            "report",
            run.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(err.contains("never written into a run directory"), "{err}");
    }
    assert_eq!(
        std::fs::read_to_string(run.join("timeseries.csv")).unwrap(),
        "keep"
    );
    assert!(!run.join("report").exists());
    let other = dir.path().join("notes");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("thesis.tex"), "keep").unwrap();
    let o = wetcell(&[
        "report",
        run.to_str().unwrap(),
        "--out",
        other.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("`thesis.tex`"));
    assert_eq!(
        std::fs::read_to_string(other.join("thesis.tex")).unwrap(),
        "keep"
    );
}

#[test]
fn run_and_campaign_flags_go_through_the_case_checks_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let store = dir.path().join("store");
    for (args, field) in [
        (
            vec!["run", "--profile", "smoke", "--duration", "nan"],
            "time.duration",
        ),
        (
            vec!["run", "--profile", "smoke", "--duration", "1e300"],
            "time.duration",
        ),
        (
            vec!["run", "--profile", "smoke", "--vb=-3nl"],
            "contact.bridge.volume",
        ),
        (
            vec!["run", "--profile", "smoke", "--vb", "14ml"],
            "contact.bridge.volume",
        ),
    ] {
        let mut a = args.clone();
        a.extend(["--out", out.to_str().unwrap()]);
        let o = wetcell(&a);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&format!("field `{field}`")), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}: work started");
    }
    // A campaign's flags, each with the message it is refused with
    // (compared in lower case: NaN prints so).
    let pair_vb = "--vb needs 0 nl and a wet volume";
    for (flags, expected) in [
        (
            &["--max-duration=1e300"][..],
            "steps: expected at most 1e10",
        ),
        (&["--turn=-1"], "--turn -1: expected seconds of shear"),
        (&["--turn=nan"], "--turn nan: expected seconds of shear"),
        (&["--turn=inf"], "--turn inf: expected seconds of shear"),
        (
            &["--pair-precision=1.5"],
            "--pair-precision 1.5: expected a fraction in (0, 1)",
        ),
        (
            &["--pair-precision=0"],
            "--pair-precision 0: expected a fraction in (0, 1)",
        ),
        (
            &["--pair-precision=nan"],
            "--pair-precision nan: expected a fraction in (0, 1)",
        ),
        (&["--pair-precision=0.2", "--vb=200nl"], pair_vb),
        (&["--pair-precision=0.2", "--vb=0nl"], pair_vb),
        (
            &["--pair-precision=0.2", "--turn=0"],
            "--pair-precision 0.2 with --turn 0",
        ),
        (
            &["--pair-precision=0.2", "--pair-yardstick=-3N"],
            "--pair-yardstick -3n: expected `paper`, `own` or a positive slope in newtons",
        ),
        (
            &["--pair-precision=0.2", "--pair-yardstick=40"],
            "--pair-yardstick 40: expected `paper`, `own` or a positive slope in newtons",
        ),
        (
            &["--pair-precision=0.2", "--pair-yardstick=papr"],
            "--pair-yardstick papr: expected `paper`, `own` or a positive slope in newtons",
        ),
        (
            &["--pair-precision=0.2", "--pair-yardstick=nanN"],
            "--pair-yardstick nann: expected `paper`, `own` or a positive slope in newtons",
        ),
        (
            &["--pair-yardstick=paper"],
            "--pair-yardstick paper: measures --pair-precision, which is not given",
        ),
    ] {
        let mut a = vec!["campaign", "--profile", "smoke", "--store"];
        a.push(store.to_str().unwrap());
        a.extend(flags);
        let o = wetcell(&a);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.to_lowercase().contains(expected), "{flags:?}: {err}");
    }
    // Nothing prepared.
    let states = store.join("states");
    assert!(
        !states.exists() || std::fs::read_dir(&states).unwrap().next().is_none(),
        "a state was prepared"
    );
}

#[test]
fn effects_names_the_flag_of_a_bad_pair_and_the_file_it_cannot_read() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eff");
    let o = out.to_str().unwrap();
    let r = wetcell(&[
        "effects",
        "--base",
        "paper",
        "--variant",
        "a=b.json",
        "--out",
        o,
    ]);
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("--base paper: expected NAME=PATH"), "{err}");
    let missing = dir.path().join("none.json");
    let m = format!("paper={}", missing.display());
    let r = wetcell(&["effects", "--base", &m, "--variant", &m, "--out", o]);
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("cannot read") && err.contains("none.json"),
        "{err}"
    );
    // A file that is not a campaign.json is named as such.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"runs\": 3}").unwrap();
    let b = format!("contact.bridge.radius=reduced={}", bad.display());
    let r = wetcell(&["effects", "--base", &b, "--variant", &b, "--out", o]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("not a campaign.json"), "{err}");
    assert!(!out.join("effects.md").exists());
}

/// Regression: `wetcell micro --case pair.toml` printed an empty table,
/// "0 passed, 0 failed" and exited 0.
#[test]
fn micro_case_that_selects_nothing_is_an_error_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let r = wetcell(&[
        "micro",
        "--case",
        "pair.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("--case pair.toml: selects none of the") && err.contains("impact"),
        "{err}"
    );
    assert!(!out.exists(), "wrote an empty table");
}

/// `reference/golden/paper.json` is what `wetcell golden` makes of the
/// committed paper campaign (`reports/paper-settings/base`) with the
/// command in its `source`: same keys, values and tolerances.
#[test]
fn golden_paper_json_is_regenerated_from_the_committed_campaign() {
    let root = crate::root();
    let committed: Golden = crate::read_typed(&root.join("reference/golden/paper.json"));
    let source = committed.source.as_str();
    let window = source
        .split("--window-s ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .expect("the source names --window-s");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper.json");
    let run = wetcell(&[
        "golden",
        "--campaign",
        root.join("reports/paper-settings/base/campaign.json")
            .to_str()
            .unwrap(),
        "--window-s",
        window,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let made: Golden = crate::read_typed(&out);
    assert_eq!(made.values, committed.values);
    assert_eq!(made.tolerance_rule, committed.tolerance_rule);
    let text = String::from_utf8(run.stdout).unwrap();
    assert!(
        text.contains("spread of a") && text.contains("degrees of freedom"),
        "{text}"
    );
}

/// An installed binary (copied away from the source tree, run elsewhere)
/// gates with its built-in golden file: the committed paper report passes,
/// and the same report with its dry torque moved far off fails (exit 1),
/// naming the golden file it used. A report with a renamed field is an
/// error naming the field (exit 2), not a NaN that passes or fails.
#[test]
fn installed_binary_finds_its_golden_file() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("wetcell");
    std::fs::copy(env!("CARGO_BIN_EXE_wetcell"), &bin).unwrap();
    let committed = crate::root().join("reports/paper-settings/base/report/summary.json");
    let text = std::fs::read_to_string(&committed).unwrap();
    let gate = |json: &str| {
        let report = dir.path().join("summary.json");
        std::fs::write(&report, json).unwrap();
        let out = Command::new(&bin)
            .current_dir(dir.path())
            .args(["gate", report.to_str().unwrap()])
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).to_string()
                + &String::from_utf8_lossy(&out.stderr),
        )
    };
    let (code, out) = gate(&text);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("reference/golden/paper.json, built in"),
        "{out}"
    );
    let mut moved: wetcell::report::Report = wetcell::json::from_str(&text).unwrap();
    let dry = moved.runs.iter_mut().find(|r| r.volume_nl == 0.0).unwrap();
    dry.torque.mean_nm = 1.0;
    let (code, out) = gate(&serde_json::to_string(&moved).unwrap());
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("FAIL golden.paper") && out.contains("0nl/torque_nm"),
        "{out}"
    );
    let renamed = text.replacen("\"mean_nm\"", "\"mean\"", 1);
    let (code, out) = gate(&renamed);
    assert_eq!(code, Some(2), "{out}");
    assert!(out.contains("missing field `mean_nm`"), "{out}");
}

/// Columns of a CSV text by header name: `(header, rows)`.
fn csv_columns(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// A user's own two-particle case (`wetcell micro --file`, issue 17): the
/// example pair meets head-on, bounces and stretches its bridge. Each
/// stretched-bridge row of pairs.csv carries eq. 2 of the paper at its gap
/// (written out here, relative 1e-12: the same formula in floating point),
/// the last bridge lies within S_c = (1 + theta/2) V^(1/3) (eq. 4) and
/// nothing pulls after it; the two equal beads' total forces are equal and
/// opposite at every step (Newton's third law, 1e-12 of the largest force)
/// and their momentum stays zero.
#[test]
fn micro_file_runs_a_users_pair_and_writes_force_against_gap() {
    let dir = tempfile::tempdir().unwrap();
    let case = crate::root().join("harness/profiles/examples/pair-bridge.toml");
    let r = wetcell(&[
        "micro",
        "--file",
        case.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (h, pairs) = csv_columns(&std::fs::read_to_string(dir.path().join("pairs.csv")).unwrap());
    let col = |n: &str| {
        h.iter()
            .position(|c| c == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (gap, fn_, fb, fnet, bridge) = (
        col("gap_m"),
        col("fn_N"),
        col("fb_N"),
        col("fnet_N"),
        col("bridge"),
    );
    let (gamma, theta, rr, v): (f64, f64, f64, f64) = (0.020, 20f64.to_radians(), 1.1e-3, 14e-12);
    let sc = (1.0 + theta / 2.0) * v.cbrt();
    let mut stretched = 0;
    let mut touched = 0;
    for row in &pairs {
        assert!((row[fnet] - (row[fn_] - row[fb])).abs() <= 1e-18);
        if row[gap] < 0.0 {
            touched += 1;
            continue;
        }
        if row[bridge] == 1.0 {
            stretched += 1;
            assert!(row[gap] <= sc * (1.0 + 1e-12), "bridge beyond S_c: {row:?}");
            let s = row[gap] * (rr / v).sqrt();
            let eq2 = 2.0 * std::f64::consts::PI * gamma * rr * theta.cos()
                / (1.0 + 1.05 * s + 2.5 * s * s);
            assert!(
                ((row[fb] - eq2) / eq2).abs() <= 1e-12,
                "gap {}: {} against eq. 2 {eq2}",
                row[gap],
                row[fb]
            );
        } else {
            assert_eq!(row[fb], 0.0, "a broken bridge pulls: {row:?}");
        }
    }
    assert!(
        touched > 10 && stretched > 10,
        "{touched} in contact, {stretched} stretched"
    );
    let (h, traj) =
        csv_columns(&std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap());
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (fx, vx) = (col("fx_N"), col("vx_m_s"));
    let fmax = traj.iter().map(|r| r[fx].abs()).fold(0.0, f64::max);
    assert!(fmax > 1e-4, "{fmax}");
    for two in traj.chunks(2) {
        assert!((two[0][fx] + two[1][fx]).abs() <= 1e-12 * fmax, "{two:?}");
        assert!((two[0][vx] + two[1][vx]).abs() <= 1e-15, "{two:?}");
    }
}

/// A shear-cell profile given to `micro --file` is refused naming the field
/// and what it needs (exit 2), and `--file` with `--case` is a usage error.
#[test]
fn micro_file_refuses_a_case_without_explicit_particles() {
    let dir = tempfile::tempdir().unwrap();
    let case = crate::root().join("harness/profiles/smoke.toml");
    let r = wetcell(&[
        "micro",
        "--file",
        case.to_str().unwrap(),
        "--out",
        dir.path().join("m").to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("smoke.toml")
            && err.contains("particles.size.kind")
            && err.contains("explicit"),
        "{err}"
    );
    assert!(!dir.path().join("m").exists());
    let r = wetcell(&[
        "micro",
        "--file",
        case.to_str().unwrap(),
        "--case",
        "impact",
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("cannot be used with"));
}
