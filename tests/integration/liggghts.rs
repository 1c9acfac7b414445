//! The LIGGGHTS adapter against the real program (installed by the test
//! command; when it is missing these tests print why and pass, and the
//! command-line test `liggghts_is_installed_for_ci` fails in CI).

use wetcell::micro;
use wetcell_adapters::liggghts::Liggghts;
use wetcell_adapters::{run_job, Code};

fn liggghts() -> Liggghts {
    crate::crosscode::installed(Liggghts::default())
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn liggghts_is_installed_for_ci() {
    let v = Liggghts::default()
        .version()
        .expect("CI installs LIGGGHTS (scripts/test.sh)");
    assert!(v.contains("3.8.0"), "{v}");
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn liggghts_impacts_match_the_analytic_values_as_tightly_as_native() {
    // Same scheme (velocity Verlet, half-step velocities in the damping):
    // the two codes agree far below the tolerance.
    let l = liggghts();
    crate::crosscode::assert_micro_matches_native(&l, "impact", 12, 1e-9);
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn liggghts_conserves_energy_of_an_elastic_impact() {
    let l = liggghts();
    let (rows, _) = micro::run_all_external(&l, Some("energy")).unwrap();
    assert_eq!(rows.len(), 1);
    assert!(rows[0].pass, "{rows:?}");
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn cases_liggghts_cannot_express_are_skipped_with_the_reason() {
    let l = liggghts();
    let (_, skipped) = micro::run_all_external(&l, Some("pulloff-yade")).unwrap();
    assert_eq!(skipped.len(), 2);
    assert!(
        skipped.iter().all(|s| s.reason.contains("Willett")),
        "{skipped:?}"
    );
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
        ..Default::default()
    };
    let e = l.version().unwrap_err().to_string();
    assert!(
        e.contains("apt-get install -y liggghts") && e.contains("WETCELL_LIGGGHTS"),
        "{e}"
    );
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn liggghts_crash_reports_exit_code_and_log_tail_and_keeps_the_directory() {
    // An unknown command before `run`.
    let b = crate::crosscode::run_broken(&liggghts(), "in.wetcell", "run ", "frobnicate 1");
    assert!(b.status.contains('1'), "{}", b.status);
    assert!(
        b.tail.contains("frobnicate") || b.tail.contains("ERROR"),
        "{}",
        b.tail
    );
    assert_eq!(b.dir, b.run.path());
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn truncated_liggghts_output_is_an_error_naming_the_file() {
    let l = liggghts();
    let job = crate::crosscode::micro_job("impact-equal-coarse");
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

/// Native and LIGGGHTS on the tiny 360 degree cell, 0.2 s, from the same
/// job: the mean full-cell torques over the second half differ by less than
/// 3 combined standard errors. With the same laws (the Coulomb limit on the
/// spring, as LIGGGHTS does) nothing else is allowed for.
fn compare_shear(l: &Liggghts, label: &str, volume: f64) {
    let (c, st) = crate::crosscode::tiny360_easo();
    let job = wetcell::cell::shearcell::crosscode_job(c, st, volume, 0.2).unwrap();
    let a = run_job(&wetcell::codes::native::Native { threads: 2 }, &job, None).unwrap();
    let b = run_job(l, &job, None).unwrap();
    let (ta, tb) = (a.outputs.torques.unwrap(), b.outputs.torques.unwrap());
    assert_eq!(tb.groups, ["outer", "inner"]);
    crate::crosscode::assert_torques_agree(label, ("native", "liggghts"), &ta, &tb, 3.0);
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn native_and_liggghts_shear_the_same_cell_to_the_same_torque() {
    let l = liggghts();
    compare_shear(&l, "dry", 0.0);
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn native_and_liggghts_shear_a_wet_easo_cell_to_the_same_torque() {
    let l = liggghts();
    compare_shear(&l, "wet easo 20 nl", 20e-12);
}

/// The same wet job in both codes, 60 steps, torques and angular momentum
/// written at every step and a snapshot at the end: identical laws and the
/// same velocity Verlet scheme give the same numbers until chaos amplifies
/// the rounding differences, far later than 60 steps.
#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn native_and_liggghts_shear_a_wet_cell_step_by_step_and_balance_torque() {
    let l = liggghts();
    let (c, st) = crate::crosscode::tiny360_easo();
    let mut job = wetcell::cell::shearcell::crosscode_job(c, st, 20e-12, 60.0 * c.dt).unwrap();
    job.every = 1;
    job.snapshot_every = 60;
    let a = run_job(&wetcell::codes::native::Native { threads: 2 }, &job, None).unwrap();
    let b = run_job(&l, &job, None).unwrap();
    let (ta, tb) = (a.outputs.torques.unwrap(), b.outputs.torques.unwrap());
    assert_eq!(ta.t.len(), 60);
    assert_eq!(tb.t.len(), 60);
    // Torques: LIGGGHTS prints 15 significant digits; 1e-9 of the largest
    // torque leaves room for the different summation orders.
    let scale = ta
        .values
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..60 {
        assert_eq!(ta.t[k], tb.t[k]);
        for g in 0..2 {
            let d = (ta.values[k][g] - tb.values[k][g]).abs();
            assert!(d < 1e-9 * scale, "step {k} group {g}: {ta:?} {tb:?}");
        }
        let dl = (ta.angular_momentum[k] - tb.angular_momentum[k]).abs();
        assert!(dl < 1e-9 * ta.angular_momentum[k].abs(), "step {k}: L");
    }
    // The torque balance in each code: rounding only (1e-9 of the torque
    // impulse per step; %.15g output in LIGGGHTS).
    for (name, t) in [("native", &ta), ("liggghts", &tb)] {
        let e = crate::crosscode::verlet_balance_error(t, c.dt);
        eprintln!("{name}: largest relative violation of the torque balance {e:e}");
        assert!(e < 1e-9, "{name}: {e:e}");
    }
    // The snapshots: the same interactions, and the same forces except for
    // the dashpots (LIGGGHTS' pair/gran/local recomputes them with the
    // end-of-step velocities): within 1e-3 of the largest force.
    let (sa, sb) = (&a.outputs.snapshots, &b.outputs.snapshots);
    assert_eq!((sa.len(), sb.len()), (1, 1));
    let key = |x: &wetcell_adapters::SnapContact| (x.i.min(x.j), x.i.max(x.j));
    let mut ca: Vec<_> = sa[0].contacts.iter().map(|x| (key(x), x.clone())).collect();
    let mut cb: Vec<_> = sb[0].contacts.iter().map(|x| (key(x), x.clone())).collect();
    ca.sort_by_key(|x| x.0);
    cb.sort_by_key(|x| x.0);
    assert_eq!(
        ca.iter().map(|x| x.0).collect::<Vec<_>>(),
        cb.iter().map(|x| x.0).collect::<Vec<_>>()
    );
    let fmax = ca.iter().fold(0.0f64, |m, x| m.max(x.1.force.length()));
    for ((_, x), (_, y)) in ca.iter().zip(&cb) {
        let sign = if x.i == y.i { 1.0 } else { -1.0 };
        assert!(
            (x.force - sign * y.force).length() < 1e-3 * fmax,
            "{x:?} {y:?}"
        );
        assert!((x.overlap - y.overlap).abs() < 1e-12, "{x:?} {y:?}");
    }
    assert_eq!(sa[0].particles.len(), sb[0].particles.len());
}

/// The `crosscode-smoke` profile with easo bridges of 20 nl, native and
/// LIGGGHTS from the same state file: mean full-cell torques over the second
/// half agree within 3 combined standard errors.
#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn crosscode_smoke_native_and_liggghts_agree_on_the_wet_torque() {
    let l = liggghts();
    let (c, st) = crate::crosscode::crosscode_smoke();
    let job = wetcell::cell::shearcell::crosscode_job(c, st, 20e-12, c.spec.time.duration).unwrap();
    let a = run_job(&wetcell::codes::native::Native { threads: 2 }, &job, None).unwrap();
    let b = run_job(&l, &job, None).unwrap();
    let (ta, tb) = (a.outputs.torques.unwrap(), b.outputs.torques.unwrap());
    crate::crosscode::assert_torques_agree(
        "crosscode-smoke 20 nl easo",
        ("native", "liggghts"),
        &ta,
        &tb,
        3.0,
    );
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn sector_cells_are_refused_naming_the_360_degree_profiles() {
    let l = liggghts();
    let c = wetcell::case::load_file(&crate::root().join("tests/data/tiny-cell.toml")).unwrap();
    // The 90 degree case's configuration (a sector boundary) on any state.
    let (_, st) = crate::crosscode::tiny360_easo();
    let job = wetcell::cell::shearcell::crosscode_job(&c, st, 0.0, 10.0 * c.dt).unwrap();
    let e = run_job(&l, &job, None).unwrap_err().to_string();
    assert!(
        e.contains("angular periodic") && e.contains("crosscode-smoke"),
        "{e}"
    );
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn native_easo_and_liggghts_easo_give_the_same_force_curve() {
    // Both codes are measured against the same easo formula (written out in
    // micro.rs); each within 1e-6 means the two curves agree to 2e-6, and in
    // practice LIGGGHTS is at 2e-10 and native at 5e-16.
    let l = liggghts();
    let (rows, skipped) = micro::run_all_external(&l, Some("pulloff-easo")).unwrap();
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!(rows.len(), 10);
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

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn liggghts_oblique_impacts_on_a_plane_match_the_analytic_values_and_native() {
    // Chung and Ooi tests 4 to 6 against `fix wall/gran ... primitive type 1
    // zplane 0`: the same laws and contact geometry as the native plane
    // (lever arm r - delta/2, the particle's own mass) and the same velocity
    // Verlet scheme, so the two codes differ by rounding only. Measured: 7e-16
    // at most (RESEARCH.md, case 4); 1e-12 leaves room for another compiler
    // or libm and is still 1e8 below what a different contact geometry gives
    // (a lever arm of r instead of r - delta/2 moves the spin by ~1e-4).
    let l = liggghts();
    crate::crosscode::assert_micro_matches_native(&l, "oblique", 24, 1e-12);
}

/// An oblique micro case turned by the proper rotation `rot` and shifted by
/// `shift`: its particles (positions, velocities, spins) and its plane. The
/// particle then starts half a step of flight further from the plane: the
/// micro cases start exactly 400 steps of flight from contact, so whether
/// step 400 is a contact step is decided by rounding (-1.1e-17 m in the
/// z-plane frame, +1.5e-17 m when turned), and a flipped first step moves
/// the sticking results by up to 1e-6 (RESEARCH.md, case 4).
pub(crate) fn turned_oblique_case(
    name: &str,
    rot: &dyn Fn(wetcell_engine::DVec3) -> wetcell_engine::DVec3,
    shift: wetcell_engine::DVec3,
) -> micro::MicroCase {
    use wetcell_engine::DVec3;
    let mut mc = micro::cases()
        .into_iter()
        .find(|c| c.name() == name)
        .unwrap();
    let turn = |a: &mut [f64; 3], s: DVec3| *a = (rot(DVec3::from_array(*a)) + s).to_array();
    for p in &mut mc.case.spec.particles.list {
        turn(&mut p.position, shift);
        turn(&mut p.velocity, DVec3::ZERO);
        turn(&mut p.spin, DVec3::ZERO);
    }
    let n = match &mut mc.case.spec.geometry {
        wetcell::case::Geometry::Plane { point, normal } => {
            turn(point, shift);
            turn(normal, DVec3::ZERO);
            DVec3::from_array(*normal).normalize()
        }
        other => panic!("{name}: not a plane case: {other:?}"),
    };
    let half_step = 0.5 * mc.case.dt;
    for p in &mut mc.case.spec.particles.list {
        let v_n = DVec3::from_array(p.velocity).dot(n).abs();
        p.position = (DVec3::from_array(p.position) + v_n * half_step * n).to_array();
    }
    mc
}

/// Largest difference between two trajectories of the same job: positions
/// relative to `x_scale`, velocities and spins to their largest value in `a`.
pub(crate) fn trajectory_difference(
    a: &wetcell_adapters::Trajectory,
    b: &wetcell_adapters::Trajectory,
    x_scale: f64,
) -> (f64, f64, f64) {
    assert_eq!(a.t.len(), b.t.len());
    let big = |s: &Vec<Vec<wetcell_engine::DVec3>>| {
        s.iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.length()))
            .max(1e-300)
    };
    let (vs, ws) = (big(&a.vel), big(&a.spin));
    let mut d = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..a.t.len() {
        for i in 0..a.pos[k].len() {
            d.0 = d.0.max((a.pos[k][i] - b.pos[k][i]).length() / x_scale);
            d.1 = d.1.max((a.vel[k][i] - b.vel[k][i]).length() / vs);
            d.2 = d.2.max((a.spin[k][i] - b.spin[k][i]).length() / ws);
        }
    }
    d
}

#[test]
#[ignore = "needs LIGGGHTS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn liggghts_planes_facing_down_or_along_x_match_native_and_others_are_refused() {
    use wetcell_engine::{DVec3, Wall};
    let l = liggghts();
    // A plane z = 3 mm facing down (turned 180 degrees about x), and a plane
    // x = -2 mm facing +x (turned 90 degrees about y): xplane and zplane
    // primitives on either side, whole trajectories equal to rounding.
    let down = |v: DVec3| DVec3::new(v.x, -v.y, -v.z);
    let along_x = |v: DVec3| DVec3::new(v.z, v.y, -v.x);
    for (label, rot, shift) in [
        (
            "down",
            &down as &dyn Fn(DVec3) -> DVec3,
            DVec3::new(0.0, 0.0, 3e-3),
        ),
        ("along x", &along_x, DVec3::new(-2e-3, 0.0, 0.0)),
    ] {
        let mc = turned_oblique_case("oblique-t6-spin8-stick", rot, shift);
        let job = micro::job(&mc);
        let deck = wetcell_adapters::liggghts::deck(&job).unwrap().0;
        assert!(
            deck.contains("primitive type 1 zplane 3e-3")
                || deck.contains("primitive type 1 xplane -2e-3"),
            "{deck}"
        );
        let a = micro::run_native(&mc).unwrap();
        let b = run_job(&l, &job, None).unwrap().outputs.trajectory.unwrap();
        let d = trajectory_difference(&a, &b, 1.1e-3);
        eprintln!(
            "{label}: native vs LIGGGHTS position {:.1e}, velocity {:.1e}, spin {:.1e}",
            d.0, d.1, d.2
        );
        assert!(d.0 < 1e-12 && d.1 < 1e-12 && d.2 < 1e-12, "{label}: {d:?}");
    }
    // A tilted plane, a cylinder, and a particle behind the plane.
    let tilted = |v: DVec3| DVec3::new(v.x * 0.8 + v.z * 0.6, v.y, -v.x * 0.6 + v.z * 0.8);
    let job = micro::job(&turned_oblique_case(
        "oblique-t6-spin8-stick",
        &tilted,
        DVec3::ZERO,
    ));
    let e = wetcell_adapters::liggghts::check(&job)
        .unwrap_err()
        .to_string();
    assert!(e.contains("normal") && e.contains("mesh"), "{e}");
    let mut job = micro::job(&turned_oblique_case(
        "oblique-t6-spin8-stick",
        &|v| v,
        DVec3::ZERO,
    ));
    job.config.walls = vec![Wall::Cylinder {
        radius: 0.01,
        inside: true,
    }];
    let e = wetcell_adapters::liggghts::check(&job)
        .unwrap_err()
        .to_string();
    assert!(e.contains("cylinder"), "{e}");
    let mut job = micro::job(&turned_oblique_case(
        "oblique-t6-spin8-stick",
        &|v| v,
        DVec3::ZERO,
    ));
    job.particles[0].position.z = -job.particles[0].position.z;
    let e = wetcell_adapters::liggghts::check(&job)
        .unwrap_err()
        .to_string();
    assert!(e.contains("behind the plane"), "{e}");
}

#[test]
fn large_cells_stay_within_the_liggghts_group_limit() {
    // Regression: the `crosscode` profile (12,576 particles) stopped with
    // `ERROR: Too many groups`: every chunk of 500 ids was a group of its
    // own. LIGGGHTS allows 32 groups (`all` included).
    let (c, st) = crate::crosscode::tiny360_easo();
    let mut job = wetcell::cell::shearcell::crosscode_job(c, st, 20e-12, 10.0 * c.dt).unwrap();
    // Twenty copies of the packing side by side: far more than 500 ids per
    // group (the deck is only written, not run).
    let n = job.particles.len();
    let mut parts = Vec::new();
    for k in 0..20 {
        for p in &job.particles {
            let mut q = p.clone();
            q.position.x += k as f64 * 0.1;
            parts.push(q);
        }
    }
    job.particles = parts;
    for g in &mut job.torque_groups {
        g.1 = (0..20)
            .flat_map(|k| g.1.iter().map(move |i| i + k * n))
            .collect();
    }
    job.momentum_group = (0..20)
        .flat_map(|k| job.momentum_group.iter().map(move |i| i + k * n))
        .collect();
    job.config.bounds = None;
    let (deck, _) = wetcell_adapters::liggghts::deck(&job).unwrap();
    let mut names: Vec<&str> = deck
        .lines()
        .filter_map(|l| l.strip_prefix("group "))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    names.sort();
    names.dedup();
    assert!(job.particles.len() > 10_000);
    assert!(names.len() < 32, "{names:?}");
}
