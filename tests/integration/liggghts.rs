//! The LIGGGHTS adapter against the real program (installed by the test
//! command; when it is missing these tests print why and pass, and the
//! command-line test `liggghts_is_installed_for_ci` fails in CI).

use wetcell::micro;
use wetcell_adapters::liggghts::Liggghts;
use wetcell_adapters::{run_job, AdapterError, Code};

fn liggghts() -> Option<Liggghts> {
    let l = Liggghts::default();
    match l.version() {
        Ok(_) => Some(l),
        Err(e) => {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI installs LIGGGHTS (scripts/test.sh): {e}"
            );
            eprintln!("skipped: {e}");
            None
        }
    }
}

#[test]
fn liggghts_is_installed_for_ci() {
    if std::env::var_os("CI").is_some() {
        let v = Liggghts::default()
            .version()
            .expect("CI installs LIGGGHTS (scripts/test.sh)");
        assert!(v.contains("3.8.0"), "{v}");
    }
}

#[test]
fn liggghts_impacts_match_the_analytic_values_as_tightly_as_native() {
    let Some(l) = liggghts() else { return };
    let (rows, skipped) = micro::run_all_external(&l, Some("impact")).unwrap();
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!(rows.len(), 12);
    let native = micro::run_all_native(Some("impact")).unwrap();
    for r in &rows {
        assert!(r.pass, "{}", micro::format_table(&rows));
        // Same scheme (velocity Verlet, half-step velocities in the damping):
        // the two codes agree far below the tolerance.
        let n = native
            .iter()
            .find(|x| x.case == r.case && x.quantity == r.quantity)
            .unwrap();
        assert!(
            ((r.measured - n.measured) / n.measured).abs() < 1e-9,
            "{r:?} vs {n:?}"
        );
    }
}

#[test]
fn liggghts_conserves_energy_of_an_elastic_impact() {
    let Some(l) = liggghts() else { return };
    let (rows, _) = micro::run_all_external(&l, Some("energy")).unwrap();
    assert_eq!(rows.len(), 1);
    assert!(rows[0].pass, "{rows:?}");
}

#[test]
fn cases_liggghts_cannot_express_are_skipped_with_the_reason() {
    let Some(l) = liggghts() else { return };
    let (_, skipped) = micro::run_all_external(&l, Some("oblique-t4-70")).unwrap();
    assert_eq!(skipped.len(), 1);
    assert!(skipped[0].reason.contains("walls"), "{skipped:?}");
    let (_, skipped) = micro::run_all_external(&l, Some("seam")).unwrap();
    assert!(
        skipped.iter().all(|s| s.reason.contains("periodic")),
        "{skipped:?}"
    );
}

#[test]
fn missing_liggghts_says_how_to_install_it() {
    let l = Liggghts {
        program: "/nonexistent/liggghts".into(),
    };
    let e = l.version().unwrap_err().to_string();
    assert!(
        e.contains("apt-get install -y liggghts") && e.contains("WETCELL_LIGGGHTS"),
        "{e}"
    );
}

#[test]
fn liggghts_crash_reports_exit_code_and_log_tail_and_keeps_the_directory() {
    let Some(l) = liggghts() else { return };
    let mc = micro::cases()
        .into_iter()
        .find(|c| c.name() == "impact-equal-coarse")
        .unwrap();
    let job = micro::job(&mc);
    let dir = tempfile::tempdir().unwrap();
    l.write_input(&job, dir.path()).unwrap();
    // Break the deck: an unknown command.
    let deck = dir.path().join("in.wetcell");
    let text = std::fs::read_to_string(&deck)
        .unwrap()
        .replace("run ", "frobnicate 1\nrun ");
    std::fs::write(&deck, text).unwrap();
    match l.run(&job, dir.path()) {
        Err(AdapterError::Failed {
            status,
            tail,
            dir: d,
            ..
        }) => {
            assert!(status.contains('1'), "{status}");
            assert!(
                tail.contains("frobnicate") || tail.contains("ERROR"),
                "{tail}"
            );
            assert_eq!(d, dir.path());
        }
        other => panic!("expected a failure, got {other:?}"),
    }
}

#[test]
fn truncated_liggghts_output_is_an_error_naming_the_file() {
    let Some(l) = liggghts() else { return };
    let mc = micro::cases()
        .into_iter()
        .find(|c| c.name() == "impact-equal-coarse")
        .unwrap();
    let job = micro::job(&mc);
    let dir = tempfile::tempdir().unwrap();
    let out = run_job(&l, &job, Some(dir.path())).unwrap();
    assert_eq!(
        out.outputs.trajectory.unwrap().t.len() as u64,
        job.steps + 1
    );
    let dump = dir.path().join("dump.wetcell");
    let text = std::fs::read_to_string(&dump).unwrap();
    // Cut the file after half of its frames, at a frame boundary.
    let cut = text.match_indices("ITEM: TIMESTEP").nth(20).unwrap().0;
    std::fs::write(&dump, &text[..cut]).unwrap();
    let e = l.parse(&job, dir.path()).unwrap_err().to_string();
    assert!(e.contains("dump.wetcell") && e.contains("frames"), "{e}");
    // Cut inside a frame.
    std::fs::write(&dump, &text[..cut + 40]).unwrap();
    let e = l.parse(&job, dir.path()).unwrap_err().to_string();
    assert!(e.contains("dump.wetcell") && e.contains("truncated"), "{e}");
}

/// The tiny cell as a full 360 degree cell (`edit` changes its case text),
/// prepared once natively; both codes run the identical job (same particles,
/// walls, laws) for 0.2 s with bridges of `volume` (m^3). Test: the mean
/// full-cell torques over the second half differ by less than 3 combined
/// standard errors, sqrt(se_native^2 + se_liggghts^2) with each se from block
/// averaging, plus 10 % of their mean for the known differences of the laws
/// (LIGGGHTS limits friction by |F_n|, the native engine by max(F_n, 0);
/// torque lever r against r - delta/2).
fn compare_shear(l: &Liggghts, label: &str, edit: impl Fn(String) -> String, volume: f64) {
    let text = std::fs::read_to_string(crate::root().join("tests/data/tiny-cell.toml"))
        .unwrap()
        .replace("sector_angle_deg = 90.0", "sector_angle_deg = 360.0");
    let c = wetcell::case::parse(label, &edit(text)).unwrap();
    let (st, _) = wetcell::shearcell::prepare(&c, 2, &mut |_, _, _| {}).unwrap();
    let job = wetcell::shearcell::crosscode_job(&c, &st, volume, 0.2).unwrap();
    let a = run_job(&wetcell::native::Native { threads: 2 }, &job, None).unwrap();
    let b = run_job(l, &job, None).unwrap();
    let sector = 2.0 * std::f64::consts::PI;
    let (ma, sa, _) =
        wetcell::shearcell::full_torque_stats(a.outputs.torques.as_ref().unwrap(), sector);
    let (mb, sb, _) =
        wetcell::shearcell::full_torque_stats(b.outputs.torques.as_ref().unwrap(), sector);
    let allowed = 3.0 * (sa * sa + sb * sb).sqrt() + 0.1 * 0.5 * (ma + mb);
    eprintln!("{label}: native {ma:e} +- {sa:e} N m, liggghts {mb:e} +- {sb:e} N m, allowed difference {allowed:e}");
    assert!(ma > 0.0 && mb > 0.0);
    assert!(
        (ma - mb).abs() < allowed,
        "{label}: native {ma:e} +- {sa:e}, liggghts {mb:e} +- {sb:e}"
    );
    assert_eq!(b.outputs.torques.unwrap().groups, ["outer", "inner"]);
}

#[test]
fn native_and_liggghts_shear_the_same_cell_to_the_same_torque() {
    let Some(l) = liggghts() else { return };
    compare_shear(&l, "dry", |t| t, 0.0);
}

#[test]
fn native_and_liggghts_shear_a_wet_easo_cell_to_the_same_torque() {
    // Equal spheres and 20 nl easo bridges: the crosscode profile's choices.
    let Some(l) = liggghts() else { return };
    compare_shear(
        &l,
        "wet easo",
        |t| {
            t.replace("d_min = 1.5556349186104046e-3", "d_min = 2.2e-3")
                .replace("d_max = 3.111269837220809e-3", "d_max = 2.2e-3")
                .replace("law = \"willett\"", "law = \"easo\"")
                .replace("radius = \"harmonic\"", "")
        },
        20e-12,
    );
}

#[test]
fn native_easo_and_liggghts_easo_give_the_same_force_curve() {
    // Both codes are measured against the same easo formula (written out in
    // micro.rs); each within 1e-6 means the two curves agree to 2e-6, and in
    // practice LIGGGHTS is at 2e-10 and native at 5e-16.
    let Some(l) = liggghts() else { return };
    let (rows, skipped) = micro::run_all_external(&l, Some("pulloff-easo")).unwrap();
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!(rows.len(), 4);
    let native = micro::run_all_native(Some("pulloff-easo")).unwrap();
    for r in &rows {
        assert!(r.pass, "{}", micro::format_table(&rows));
        if r.quantity == "rupture gap" {
            let n = native
                .iter()
                .find(|x| x.case == r.case && x.quantity == r.quantity)
                .unwrap();
            // The same step: the gaps differ only by the rounding of the
            // prescribed positions (5e-8 m per step).
            assert!(
                (r.measured - n.measured).abs() < 1e-11,
                "both rupture at the same step: {} {}",
                r.measured,
                n.measured
            );
        }
    }
}
