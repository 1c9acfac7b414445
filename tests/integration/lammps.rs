//! The LAMMPS adapter against the real program (Debian's `lammps`, installed
//! by the test command; when it is missing these tests print why and pass,
//! and `lammps_is_installed_for_ci` fails in CI).

use wetcell::codes::{lammps_parity, CodeName};
use wetcell::micro;
use wetcell_adapters::lammps::{self, Lammps};
use wetcell_adapters::{run_job, Code};

fn lammps() -> Lammps {
    crate::crosscode::installed(Lammps::default())
}

#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn lammps_is_installed_for_ci() {
    let v = Lammps::default()
        .version()
        .expect("CI installs LAMMPS (scripts/test.sh)");
    assert!(v.contains("2021"), "{v}");
}

#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn lammps_impacts_match_native_to_round_off() {
    // The same scheme (velocity Verlet; the dashpot sees the half-step
    // velocity) and the same normal law: the contact times and restitution
    // coefficients agree with native far below the analytic tolerance.
    let l = lammps();
    crate::crosscode::assert_micro_matches_native(&l, "impact", 12, 1e-9);
}

/// Chung and Ooi's oblique impacts on a plane and the elastic-energy case,
/// to the same tolerances as native (the rows' own, stated in micro.rs).
/// LAMMPS' wall takes the full radius as lever arm and for the contact-point
/// velocity (native: r - delta/2), which is the rigid-sphere theory of the
/// analytic values: its rows are closer to them than native's.
#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn lammps_oblique_impacts_and_the_elastic_case_pass_as_native_does() {
    let l = lammps();
    for (filter, n) in [("oblique", 24), ("energy", 1)] {
        let (rows, skipped) = micro::run_all_external(&l, Some(filter)).unwrap();
        assert!(skipped.is_empty(), "{skipped:?}");
        assert_eq!(rows.len(), n, "{filter}");
        for r in &rows {
            assert!(r.pass, "{r:?}");
            assert_eq!(r.code, "lammps");
        }
    }
}

/// LAMMPS' levers (issue 19, item 2): its relative tangential velocity
/// takes the full radii and its wall torque the full radius. Native with
/// the same levers (`velocity_lever = "radius"`, `wall_torque_lever =
/// "radius"`, part of `laws = lammps`) follows LAMMPS' trajectory on every
/// oblique impact to round-off; with native's own levers (the contact
/// point) the spins part by orders of magnitude more.
#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn native_with_lammps_levers_follows_lammps_on_the_oblique_impacts() {
    let l = lammps();
    use wetcell::case::{CoulombLimitSpec, LeverSpec, NormalInLimitSpec};
    let mut cases = 0;
    for mc in micro::cases()
        .iter()
        .filter(|m| m.name().starts_with("oblique"))
    {
        // The case with LAMMPS' laws, set in its case file's fields.
        let with = |lever: LeverSpec| {
            let mut m = mc.clone();
            let t = &mut m.case.spec.contact.tangential;
            t.coulomb_limit = CoulombLimitSpec::Total;
            t.normal_in_limit = NormalInLimitSpec::Magnitude;
            t.velocity_lever = lever;
            t.wall_torque_lever = lever;
            m
        };
        let (m, own) = (with(LeverSpec::Radius), with(LeverSpec::ContactPoint));
        let a = micro::run_native(&m).unwrap();
        let c = micro::run_native(&own).unwrap();
        let b = run_job(&l, &micro::job(&m), None)
            .unwrap()
            .outputs
            .trajectory
            .unwrap();
        assert_eq!(a.t.len(), b.t.len(), "{}", mc.name());
        // Largest spin and velocity differences over the run, relative to
        // the largest spin and speed.
        let diff = |x: &wetcell_adapters::Trajectory, y: &wetcell_adapters::Trajectory| {
            let (mut ds, mut dv, mut s, mut v) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
            for k in 0..x.t.len() {
                for p in 0..x.spin[k].len() {
                    ds = ds.max((x.spin[k][p] - y.spin[k][p]).length());
                    dv = dv.max((x.vel[k][p] - y.vel[k][p]).length());
                    s = s.max(y.spin[k][p].length());
                    v = v.max(y.vel[k][p].length());
                }
            }
            (ds / s.max(1e-300), dv / v)
        };
        let (ms, mv) = diff(&a, &b);
        let (os, _) = diff(&c, &b);
        eprintln!(
            "{}: LAMMPS' levers: spin {ms:.1e}, velocity {mv:.1e}; native's levers: spin {os:.1e}",
            mc.name()
        );
        assert!(ms < 1e-9 && mv < 1e-9, "{}: {ms:e} {mv:e}", mc.name());
        assert!(
            os > 100.0 * ms.max(1e-12),
            "{}: {os:e} against {ms:e}",
            mc.name()
        );
        cases += 1;
    }
    assert!(cases >= 8, "{cases} oblique cases");
}

#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn cases_lammps_cannot_express_are_skipped_with_the_reason() {
    let l = lammps();
    let (rows, skipped) = micro::run_all_external(&l, Some("pulloff-easo")).unwrap();
    assert!(rows.is_empty());
    assert_eq!(skipped.len(), 2);
    assert!(
        skipped
            .iter()
            .all(|s| s.reason.contains("no liquid bridge law") && s.reason.contains("dry")),
        "{skipped:?}"
    );
    let (_, skipped) = micro::run_all_external(&l, Some("seam")).unwrap();
    assert!(
        skipped.iter().all(|s| s.reason.contains("periodic")),
        "{skipped:?}"
    );
}

#[test]
fn missing_lammps_says_how_to_install_it() {
    let l = Lammps {
        program: "/nonexistent/lmp".into(),
        ..Default::default()
    };
    let e = l.version().unwrap_err().to_string();
    assert!(
        e.contains("apt-get install -y lammps") && e.contains("WETCELL_LAMMPS"),
        "{e}"
    );
    // Through the registry, the same.
    assert_eq!(
        CodeName::parse("lammps", "--code").unwrap().as_str(),
        "lammps"
    );
}

#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn lammps_crash_reports_exit_status_and_the_error_line_and_keeps_the_directory() {
    // An unknown command before `run`.
    let b = crate::crosscode::run_broken(&lammps(), "in.wetcell", "run ", "frobnicate 1");
    assert!(b.status.contains('1'), "{}", b.status);
    assert!(
        b.tail.contains("ERROR") && b.tail.contains("frobnicate"),
        "{}",
        b.tail
    );
    assert_eq!(b.dir, b.run.path());
}

#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn truncated_lammps_output_is_an_error_naming_the_file() {
    let l = lammps();
    let job = crate::crosscode::micro_job("impact-equal-coarse");
    let dir = tempfile::tempdir().unwrap();
    let out = run_job(&l, &job, Some(dir.path())).unwrap();
    assert_eq!(
        out.outputs.trajectory.unwrap().t.len() as u64,
        job.steps + 1
    );
    let dump = dir.path().join("dump.wetcell");
    let text = std::fs::read_to_string(&dump).unwrap();
    let cut = text.match_indices("ITEM: TIMESTEP").nth(20).unwrap().0;
    std::fs::write(&dump, &text[..cut]).unwrap();
    let e = l.parse(&job, dir.path()).unwrap_err().to_string();
    assert!(e.contains("dump.wetcell") && e.contains("frames"), "{e}");
    std::fs::write(&dump, &text[..cut + 40]).unwrap();
    let e = l.parse(&job, dir.path()).unwrap_err().to_string();
    assert!(e.contains("dump.wetcell") && e.contains("truncated"), "{e}");
    // The loop time of the log: this run's steps.
    let log = std::fs::read_to_string(dir.path().join(lammps::LOG)).unwrap();
    let (t, n) = lammps::loop_time(&log).expect("a Loop time line");
    assert!(t > 0.0);
    assert_eq!(n, job.steps);
}

/// What LAMMPS cannot express is refused before anything runs, naming the
/// difference and the native setting that removes it; its own laws pass.
#[test]
fn lammps_refuses_laws_it_does_not_have_naming_the_setting() {
    let (c, st) = crate::crosscode::tiny360_easo();
    // The profile: spring-only Coulomb limit, easo bridges.
    let wet = wetcell::cell::shearcell::crosscode_job(c, st, 20e-12, 10.0 * c.dt).unwrap();
    let e = lammps::check(&wet).unwrap_err().to_string();
    assert!(e.contains("no liquid bridge law"), "{e}");
    let dry = wetcell::cell::shearcell::crosscode_job(c, st, 0.0, 10.0 * c.dt).unwrap();
    let e = lammps::check(&dry).unwrap_err().to_string();
    assert!(e.contains("coulomb_limit = \"spring\""), "{e}");
    let mut j = dry.clone();
    j.config.laws.tangential.limit = wetcell_engine::CoulombLimit::Total;
    let e = lammps::check(&j).unwrap_err().to_string();
    assert!(e.contains("normal_in_limit = \"magnitude\""), "{e}");
    // With the normal force clipped, |f_n| = max(f_n, 0): nothing to refuse,
    // and the deck clips with `limit_damping`.
    j.config.laws.normal.clip_at_zero = true;
    lammps::check(&j).unwrap();
    assert!(lammps::deck(&j).unwrap().0.contains(" limit_damping"));
    let mut j = dry.clone();
    j.config.laws.normal.damping = 0.0;
    let e = lammps::check(&lammps_parity(&j)).unwrap_err().to_string();
    assert!(e.contains("x_gamma_t"), "{e}");
    // LAMMPS' laws: accepted; k_t = 0 is the history-free tangential model.
    let p = lammps_parity(&dry);
    lammps::check(&p).unwrap();
    let deck = lammps::deck(&p).unwrap().0;
    assert!(deck.contains("tangential linear_nohistory"), "{deck}");
    assert!(deck.contains("damping velocity"), "{deck}");
    assert!(
        deck.contains("neigh_modify exclude group walls walls"),
        "{deck}"
    );
}

/// Native with LAMMPS' laws and LAMMPS on the tiny 360 degree cell, dry,
/// 60 steps, torques and angular momentum at every step and a snapshot at
/// the end. The laws are the same, LAMMPS' levers included (its relative
/// tangential velocity takes the full radii: `velocity_lever = "radius"`),
/// except that LAMMPS rescales the projected tangential spring to its old
/// length, second order in the rotation per step
/// (adapters/lammps/RESEARCH.md). Over 60 steps the torques agree to 1e-9
/// of the largest (measured 5.7e-13; 2.4e-6 before native had the levers),
/// and the torque balance holds in each code to rounding.
#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn native_with_lammps_laws_and_lammps_shear_a_dry_cell_step_by_step() {
    let l = lammps();
    let (c, st) = crate::crosscode::tiny360_easo();
    let mut job =
        lammps_parity(&wetcell::cell::shearcell::crosscode_job(c, st, 0.0, 60.0 * c.dt).unwrap());
    job.every = 1;
    job.snapshot_every = 60;
    let a = run_job(&wetcell::codes::native::Native { threads: 2 }, &job, None).unwrap();
    let b = run_job(&l, &job, None).unwrap();
    let (ta, tb) = (a.outputs.torques.unwrap(), b.outputs.torques.unwrap());
    assert_eq!((ta.t.len(), tb.t.len()), (60, 60));
    let scale = ta
        .values
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for k in 0..60 {
        assert_eq!(ta.t[k], tb.t[k]);
        for g in 0..2 {
            worst = worst.max((ta.values[k][g] - tb.values[k][g]).abs() / scale);
        }
    }
    eprintln!("largest torque difference / largest torque over 60 steps: {worst:e}");
    // With LAMMPS' levers (part of its laws) the two follow each other to
    // round-off: measured 5.7e-13 (2.4e-6 before native had them).
    assert!(worst < 1e-9, "{worst:e}");
    for (name, t) in [("native", &ta), ("lammps", &tb)] {
        let e = crate::crosscode::verlet_balance_error(t, c.dt);
        eprintln!("{name}: largest relative violation of the torque balance {e:e}");
        assert!(e < 1e-8, "{name}: {e:e}");
    }
    // The snapshot: the same pairs, forces within 1e-3 of the largest (the
    // pair/local forces are recomputed with end-of-step velocities).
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
        // Positions differ by about 1e-11 m after 60 steps (the lever-arm
        // difference; LIGGGHTS, with native's, agrees to 1e-12).
        assert!((x.overlap - y.overlap).abs() < 1e-10, "{x:?} {y:?}");
    }
}

/// `crosscode-smoke` dry, native with LAMMPS' laws and LAMMPS from the same
/// state file, the profile's 0.4 s: the mean full-cell torques over the
/// second half agree within 3 combined standard errors (measured here:
/// 6.08811e-4 and 6.08807e-4 N m, s.e. 3.6e-5 and 1.9e-5).
#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn crosscode_smoke_native_and_lammps_agree_on_the_dry_torque() {
    let l = lammps();
    let (c, st) = crate::crosscode::crosscode_smoke();
    let job = lammps_parity(
        &wetcell::cell::shearcell::crosscode_job(c, st, 0.0, c.spec.time.duration).unwrap(),
    );
    let a = run_job(&wetcell::codes::native::Native { threads: 2 }, &job, None).unwrap();
    let b = run_job(&l, &job, None).unwrap();
    let (ta, tb) = (a.outputs.torques.unwrap(), b.outputs.torques.unwrap());
    crate::crosscode::assert_torques_agree(
        "crosscode-smoke 0 nl, LAMMPS laws",
        ("native", "lammps"),
        &ta,
        &tb,
        3.0,
    );
}

/// Found by the fuzz test: a torque file with a repeated row (LAMMPS'
/// step-0 row twice) was accepted. Steps must increase, in every code's
/// torque file.
#[test]
fn torque_rows_with_a_repeated_step_are_refused() {
    let job = crate::output_corpus::job("repeated-row", 20);
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [
        (
            "lammps",
            "# step rotor stator L_z\n0 0 0 0\n0 0 0 0\n10 0 0 0\n20 0 0 0\n",
        ),
        (
            "liggghts",
            "# step rotor stator L_z\n10 0 0 0\n20 0 0 0\n20 0 0 0\n",
        ),
        (
            "reordered",
            "# step rotor stator L_z\n10 0 0 0\n30 0 0 0\n20 0 0 0\n",
        ),
    ] {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        let e = if name == "lammps" {
            lammps::torques(&job, &p)
        } else {
            wetcell_adapters::liggghts::torques(&job, &p)
        }
        .unwrap_err()
        .to_string();
        assert!(e.contains("steps must increase"), "{name}: {e}");
    }
}

/// `wetcell micro --code all` (issue 19): the table has a LAMMPS column
/// beside native, LIGGGHTS and YADE, every LAMMPS row of the oblique
/// impacts passes to the native tolerances, and a capillary case is
/// skipped on LAMMPS with the reason.
#[test]
#[ignore = "needs LIGGGHTS, YADE and LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn micro_code_all_gives_lammps_a_column_and_skips_its_capillary_cases() {
    lammps();
    let exe = env!("CARGO_BIN_EXE_wetcell");
    let d = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(exe)
        .args(["micro", "--code", "all", "--case", "oblique-t4", "--out"])
        .arg(d.path())
        .output()
        .unwrap();
    let t = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{t}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let header = t.lines().find(|l| l.starts_with("case")).expect("a table");
    for c in ["native", "liggghts", "yade", "lammps"] {
        assert!(header.contains(c), "{header}");
    }
    assert!(t.contains(" 0 failed"), "{t}");
    let mut rd = csv::Reader::from_path(d.path().join("micro.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    let lammps_rows: Vec<_> = rows.iter().filter(|r| &r[1] == "lammps").collect();
    // Four oblique cases, each with its measured quantities.
    assert!(lammps_rows.len() >= 4, "{rows:?}");
    assert!(
        lammps_rows.iter().all(|r| &r[8] == "true"),
        "{lammps_rows:?}"
    );
    let o = std::process::Command::new(exe)
        .args([
            "micro",
            "--code",
            "all",
            "--case",
            "pulloff-easo-20nl",
            "--out",
        ])
        .arg(d.path())
        .output()
        .unwrap();
    let t = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{t}");
    assert!(
        t.contains("skipped pulloff-easo-20nl on lammps: LAMMPS has no liquid bridge law"),
        "{t}"
    );
}
