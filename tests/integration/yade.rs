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
