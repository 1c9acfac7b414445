//! The YADE adapter against the real program (installed by the test command;
//! when it is missing these tests print why and pass, except in CI).

use wetcell::micro;
use wetcell_adapters::yade::Yade;
use wetcell_adapters::{run_job, AdapterError, Code};

fn yade() -> Option<Yade> {
    let y = Yade::default();
    match y.version() {
        Ok(_) => Some(y),
        Err(e) => {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI installs YADE (scripts/test.sh): {e}"
            );
            eprintln!("skipped: {e}");
            None
        }
    }
}

#[test]
fn yade_impacts_match_the_clipped_analytic_values() {
    let Some(y) = yade() else { return };
    let (rows, skipped) = micro::run_all_external(&y, Some("impact")).unwrap();
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!(rows.len(), 12);
    for r in &rows {
        assert!(r.quantity.contains("clipped"), "{r:?}");
        assert!(r.pass, "{}", micro::format_table(&rows));
    }
}

#[test]
fn missing_yade_says_how_to_install_it() {
    let y = Yade {
        program: "/nonexistent/yade".into(),
    };
    let e = y.version().unwrap_err().to_string();
    assert!(
        e.contains("apt-get install -y yade") && e.contains("WETCELL_YADE"),
        "{e}"
    );
}

#[test]
fn python_exception_in_the_script_is_exit_1_with_its_traceback() {
    let Some(y) = yade() else { return };
    let mc = micro::cases()
        .into_iter()
        .find(|c| c.name() == "impact-equal-coarse")
        .unwrap();
    let job = micro::job(&mc);
    let dir = tempfile::tempdir().unwrap();
    y.write_input(&job, dir.path()).unwrap();
    let p = dir.path().join("wetcell_job.py");
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("O.dt = ", "undefined_name_in_script()\nO.dt = ");
    std::fs::write(&p, text).unwrap();
    match y.run(&job, dir.path()) {
        Err(AdapterError::Failed { status, tail, .. }) => {
            assert!(status.contains("exit 1"), "{status}");
            assert!(tail.contains("undefined_name_in_script"), "{tail}");
        }
        other => panic!("expected a failure, got {other:?}"),
    }
}

#[test]
fn truncated_yade_output_is_an_error_naming_the_file() {
    let Some(y) = yade() else { return };
    let mc = micro::cases()
        .into_iter()
        .find(|c| c.name() == "impact-equal-coarse")
        .unwrap();
    let job = micro::job(&mc);
    let dir = tempfile::tempdir().unwrap();
    run_job(&y, &job, Some(dir.path())).unwrap();
    let f = dir.path().join("trajectory.txt");
    let text = std::fs::read_to_string(&f).unwrap();
    std::fs::write(&f, &text[..text.len() / 2]).unwrap();
    let e = y.parse(&job, dir.path()).unwrap_err().to_string();
    assert!(e.contains("trajectory.txt"), "{e}");
}

#[test]
fn native_and_yade_shear_the_same_dry_cell_to_the_same_torque() {
    // The tiny cell as a full 360 degree cell, prepared natively, dry, 0.1 s
    // in both codes from the same job. YADE clips the normal force at zero;
    // criterion as for LIGGGHTS: less than 3 combined block-averaged standard
    // errors plus 10 % of the mean.
    let Some(y) = yade() else { return };
    let text = std::fs::read_to_string(crate::root().join("tests/data/tiny-cell.toml"))
        .unwrap()
        .replace("sector_angle_deg = 90.0", "sector_angle_deg = 360.0");
    let c = wetcell::case::parse("tiny360", &text).unwrap();
    let (st, _) = wetcell::shearcell::prepare(&c, 2, &mut |_, _, _| {}).unwrap();
    let mut job = wetcell::shearcell::crosscode_job(&c, &st, 0.0, 0.1).unwrap();
    // YADE's normal force is clipped at zero: the native engine does the same.
    job.config.laws.normal.clip_at_zero = true;
    let a = run_job(&wetcell::native::Native { threads: 2 }, &job, None).unwrap();
    let b = run_job(&y, &job, None).unwrap();
    let sector = 2.0 * std::f64::consts::PI;
    let (ma, sa, _) =
        wetcell::shearcell::full_torque_stats(a.outputs.torques.as_ref().unwrap(), sector);
    let (mb, sb, _) =
        wetcell::shearcell::full_torque_stats(b.outputs.torques.as_ref().unwrap(), sector);
    let allowed = 3.0 * (sa * sa + sb * sb).sqrt() + 0.1 * 0.5 * (ma + mb);
    eprintln!("dry: native {ma:e} +- {sa:e} N m, yade {mb:e} +- {sb:e} N m, allowed difference {allowed:e}");
    assert!(ma > 0.0 && mb > 0.0);
    assert!(
        (ma - mb).abs() < allowed,
        "native {ma:e} +- {sa:e}, yade {mb:e} +- {sb:e}"
    );
}
