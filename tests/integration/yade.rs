//! The YADE adapter against the real program (installed by the test command;
//! when it is missing these tests print why and pass, except in CI).

use wetcell::micro;
use wetcell_adapters::yade::Yade;
use wetcell_adapters::{run_job, Code};

fn yade() -> Yade {
    crate::crosscode::installed(Yade::default())
}

#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn yade_impacts_match_the_clipped_analytic_values() {
    let y = yade();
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
        ..Default::default()
    };
    let e = y.version().unwrap_err().to_string();
    assert!(
        e.contains("apt-get install -y yade") && e.contains("WETCELL_YADE"),
        "{e}"
    );
}

#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn python_exception_in_the_script_is_exit_1_with_its_traceback() {
    let b = crate::crosscode::run_broken(
        &yade(),
        "wetcell_job.py",
        "O.dt = ",
        "undefined_name_in_script()",
    );
    assert!(b.status.contains("exit 1"), "{}", b.status);
    assert!(b.tail.contains("undefined_name_in_script"), "{}", b.tail);
    assert_eq!(b.dir, b.run.path());
}

#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn truncated_yade_output_is_an_error_naming_the_file() {
    let y = yade();
    let job = crate::crosscode::micro_job("impact-equal-coarse");
    let dir = tempfile::tempdir().unwrap();
    run_job(&y, &job, Some(dir.path())).unwrap();
    let f = dir.path().join("trajectory.txt");
    let text = std::fs::read_to_string(&f).unwrap();
    std::fs::write(&f, &text[..text.len() / 2]).unwrap();
    let e = y.parse(&job, dir.path()).unwrap_err().to_string();
    assert!(e.contains("trajectory.txt"), "{e}");
}

#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn native_and_yade_shear_the_same_dry_cell_to_the_same_torque() {
    // The tiny cell as a full 360 degree cell, prepared natively, dry, 0.2 s
    // in both codes from the same job, with YADE's laws in both: the normal
    // force clipped at zero and the Coulomb limit on the spring only. Mean
    // full-cell torques within 3 combined standard errors.
    let y = yade();
    let (c, st) = crate::crosscode::tiny360_easo();
    let mut job = wetcell::cell::shearcell::crosscode_job(c, st, 0.0, 0.2).unwrap();
    job.config.laws.normal.clip_at_zero = true;
    let a = run_job(&wetcell::codes::native::Native { threads: 2 }, &job, None).unwrap();
    let b = run_job(&y, &job, None).unwrap();
    let (ta, tb) = (a.outputs.torques.unwrap(), b.outputs.torques.unwrap());
    crate::crosscode::assert_torques_agree("dry", ("native", "yade"), &ta, &tb, 3.0);
}

#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn yade_torque_balances_the_angular_momentum_of_the_material() {
    // YADE's leapfrog with the PyRunner before the integrator: the recorded
    // L(n) uses the positions of step n and the velocities half a step
    // behind, so L(n+1) - L(n) = dt T(n) exactly, T the torque of the walls
    // on the material (minus the torque on the wall groups). Rounding only:
    // 1e-9 of the largest impulse per step.
    let y = yade();
    let (c, st) = crate::crosscode::tiny360_easo();
    let mut job = wetcell::cell::shearcell::crosscode_job(c, st, 0.0, 60.0 * c.dt).unwrap();
    job.config.laws.normal.clip_at_zero = true;
    job.every = 1;
    job.snapshot_every = 30;
    let b = run_job(&y, &job, None).unwrap();
    let t = b.outputs.torques.unwrap();
    assert_eq!(t.t.len(), 59);
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for k in 0..t.t.len() - 1 {
        let rhs = c.dt * crate::crosscode::torque_on_mobile(&t, k);
        let lhs = t.angular_momentum[k + 1] - t.angular_momentum[k];
        worst = worst.max((lhs - rhs).abs());
        scale = scale.max(rhs.abs());
    }
    eprintln!(
        "yade: largest relative violation of the torque balance {:e}",
        worst / scale
    );
    assert!(worst < 1e-9 * scale, "{:e}", worst / scale);
    // One snapshot at iteration 30 with every particle and some contacts.
    assert_eq!(b.outputs.snapshots.len(), 1);
    let s = &b.outputs.snapshots[0];
    assert_eq!(s.particles.len(), job.particles.len());
    assert!(
        s.contacts.len() > job.particles.len(),
        "{}",
        s.contacts.len()
    );
    assert!((s.t - 30.0 * c.dt).abs() < 1e-15);
}

#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn native_yade_compatible_bridge_and_yade_give_the_same_force_curve() {
    // The pull-off with `law = "willett_yade"` (no force in contact, eq. 2
    // with the harmonic radius when separated, rupture at Willett's eq. 15),
    // both codes with the normal force clipped: each is measured against the
    // law written out in micro.rs to 1e-9, so the two curves agree to 2e-9;
    // both rupture at the same step.
    let y = yade();
    let (rows, skipped) = micro::run_all_external(&y, Some("pulloff-yade")).unwrap();
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!(rows.len(), 10);
    let native = micro::run_all_native(Some("pulloff-yade")).unwrap();
    for r in &rows {
        assert!(r.pass, "{}", micro::format_table(&rows));
        let n = native
            .iter()
            .find(|x| x.case == r.case && x.quantity == r.quantity)
            .unwrap();
        if r.quantity == "rupture gap" || r.quantity == "bridge force in contact" {
            assert!(
                (r.measured - n.measured).abs() < 1e-11,
                "{}: yade {} native {}",
                r.quantity,
                r.measured,
                n.measured
            );
        }
    }
}

/// The `crosscode-smoke` profile with 20 nl bridges under YADE's laws
/// (normal force clipped, YADE's Willett_analytic), native and YADE from
/// the same state file: mean full-cell torques over the second half agree
/// within 3 combined standard errors.
#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn crosscode_smoke_native_and_yade_agree_on_the_wet_torque_with_yade_laws() {
    let y = yade();
    let (c, st) = crate::crosscode::crosscode_smoke();
    let base =
        wetcell::cell::shearcell::crosscode_job(c, st, 20e-12, c.spec.time.duration).unwrap();
    let job = wetcell::codes::yade_parity(&base);
    assert!(matches!(
        job.config.laws.bridge,
        wetcell_engine::BridgeLaw::WillettYade(_)
    ));
    let a = run_job(&wetcell::codes::native::Native { threads: 2 }, &job, None).unwrap();
    let b = run_job(&y, &job, None).unwrap();
    let (ta, tb) = (a.outputs.torques.unwrap(), b.outputs.torques.unwrap());
    crate::crosscode::assert_torques_agree(
        "crosscode-smoke 20 nl, YADE laws",
        ("native", "yade"),
        &ta,
        &tb,
        3.0,
    );
}

#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn native_with_the_normal_force_clipped_and_yade_give_the_same_impacts() {
    // The impacts with YADE's normal law in both codes (the native case with
    // clip_at_zero = true): contact time and restitution agree to 1e-6.
    let y = yade();
    let (rows, _) = micro::run_all_external(&y, Some("impact")).unwrap();
    let mut worst = 0.0f64;
    for mut mc in micro::cases()
        .into_iter()
        .filter(|c| c.name().contains("impact"))
    {
        mc.case.spec.contact.normal.clip_at_zero = true;
        let traj = micro::run_native(&mc).unwrap();
        for n in micro::measure_with(&mc, &traj, true) {
            let r = rows
                .iter()
                .find(|r| r.case == n.case && r.quantity == n.quantity)
                .unwrap();
            let d = ((r.measured - n.measured) / n.measured).abs();
            worst = worst.max(d);
            assert!(
                d < 1e-6,
                "{}: yade {} native {}",
                n.quantity,
                r.measured,
                n.measured
            );
        }
    }
    eprintln!("largest relative difference native-clipped vs YADE: {worst:e}");
}

#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn yade_oblique_impacts_on_a_plane_match_the_analytic_values_and_native() {
    // Chung and Ooi tests 4 to 6 with the plane as a facet of the spheres'
    // own ViscElMat (twice the pair values in series with twice the pair
    // values: the pair values) and Ig2_Facet_Sphere_ScGeom (contact point
    // halfway through the overlap, as native). The normal law is elastic, so
    // YADE's clipping never acts, and leapfrog gives the same positions as
    // velocity Verlet; the rows are read after the contact, where the
    // half-step lag of YADE's velocities does not matter. Measured: 1.5e-14
    // at most (RESEARCH.md, case 4); 1e-12 leaves room for rounding and is
    // far below what another contact geometry gives (Ig2_Wall_Sphere_ScGeom's
    // lever arm r - delta moves the spin by ~1e-4).
    let y = yade();
    crate::crosscode::assert_micro_matches_native(&y, "oblique", 24, 1e-12);
}

#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn yade_tilted_plane_matches_native_and_cylinders_are_refused() {
    use wetcell_engine::{DVec3, Wall};
    // The sticking spin case turned so that the plane's normal is (0.6, 0,
    // 0.8), through (1, 2, 3) mm. Positions are compared at every step,
    // velocities and spins after the contact (YADE's lag half a step
    // behind). Measured: positions 1.2e-15 of r, velocity 1.4e-12, spin
    // 6e-16. The facet's corners lie ~0.02 m from the contact and are
    // rounded there, which puts the plane ~1e-18 m off: 1e-12 of the 6e-7 m
    // overlap, hence 1e-10 for velocities and spins.
    let y = yade();
    let tilted = |v: DVec3| DVec3::new(v.x * 0.8 + v.z * 0.6, v.y, -v.x * 0.6 + v.z * 0.8);
    let mc = crate::liggghts::turned_oblique_case(
        "oblique-t6-spin8-stick",
        &tilted,
        DVec3::new(1e-3, 2e-3, 3e-3),
    );
    let job = micro::job(&mc);
    let a = micro::run_native(&mc).unwrap();
    let b = run_job(&y, &job, None).unwrap().outputs.trajectory.unwrap();
    let (dx, _, _) = crate::liggghts::trajectory_difference(&a, &b, 1.1e-3);
    let k = a.t.len() - 1;
    let dv = (a.vel[k][0] - b.vel[k][0]).length() / a.vel[0][0].length();
    let dw = (a.spin[k][0] - b.spin[k][0]).length() / a.spin[0][0].length();
    eprintln!("tilted plane: native vs YADE position {dx:.1e}, velocity {dv:.1e}, spin {dw:.1e}");
    assert!(
        dx < 1e-12 && dv < 1e-10 && dw < 1e-10,
        "{dx:e} {dv:e} {dw:e}"
    );
    // The contact did happen: the spin changed sign.
    assert!(a.spin[k][0].dot(a.spin[0][0]) < 0.0);
    let mut job = job;
    job.config.walls = vec![Wall::Cylinder {
        radius: 0.01,
        inside: true,
    }];
    let e = wetcell_adapters::yade::check(&job).unwrap_err().to_string();
    assert!(e.contains("cylinder"), "{e}");
}
