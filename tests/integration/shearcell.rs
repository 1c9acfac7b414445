//! The native shear cell: preparation, wall motion, torque balance, state
//! files, checkpoints, sector against full cell.

use std::path::PathBuf;
use std::sync::OnceLock;
use wetcell::case::{self, Case};
use wetcell::cell::shearcell::{self, Cell, ShearOptions, ShearRun};
use wetcell::files::state::{self, Group, State};
use wetcell_engine::{DVec3, Partner, Transform};

fn tiny() -> Case {
    case::load_file(&crate::root().join("tests/data/tiny-cell.toml")).unwrap()
}

/// One prepared tiny cell shared by the tests: (dir holding state.csv, state).
fn prepared() -> &'static (tempfile::TempDir, PathBuf, State) {
    static P: OnceLock<(tempfile::TempDir, PathBuf, State)> = OnceLock::new();
    P.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let (st, rep) = shearcell::prepare(&tiny(), 2, &mut |_, _, _| {}).unwrap();
        assert!(
            rep.mobile > 100 && rep.inner_wall > 10 && rep.outer_wall > 50,
            "{rep:?}"
        );
        assert!(
            rep.kinetic_over_elastic < shearcell::SETTLE_FRACTION,
            "{rep:?}"
        );
        let path = dir.path().join("state.csv");
        state::write(&path, &st).unwrap();
        (dir, path, st)
    })
}

#[test]
fn prepared_packing_fills_the_cell_to_about_its_height() {
    let (_, _, st) = prepared();
    let c = tiny();
    let cell = Cell::of(&c).unwrap();
    let h = cell.spec.fill_height;
    for (p, g) in st.particles.iter().zip(&st.groups) {
        let rho = (p.position.x.powi(2) + p.position.y.powi(2)).sqrt();
        match g {
            Group::Mobile => {
                assert!(
                    rho > cell.spec.inner_radius - 0.5 * c.d_max
                        && rho < cell.spec.outer_radius + 0.5 * c.d_max
                );
                assert!(
                    p.position.z > -0.5 * c.d_max && p.position.z < 2.0 * h,
                    "{:?}",
                    p.position
                );
            }
            Group::Inner | Group::Outer => assert_eq!(cell.wall_group(p.position), Some(*g)),
            Group::Other => panic!("no other group in a shear cell"),
        }
    }
}

#[test]
fn state_file_round_trips_exactly_and_detects_damage() {
    let (dir, path, st) = prepared();
    let back = state::read(path).unwrap();
    assert_eq!(&back, st);
    // Change one digit of one row: the hash check fails and names the file.
    let text = std::fs::read_to_string(path).unwrap();
    let last = text.lines().last().unwrap().to_string();
    let changed = last.replacen(",mobile,", ",inner,", 1);
    let damaged = dir.path().join("damaged.csv");
    std::fs::write(&damaged, text.replace(&last, &changed)).unwrap();
    let err = state::read(&damaged).unwrap_err().to_string();
    assert!(err.contains("damaged.csv") && err.contains("hash"), "{err}");
    // A truncated file is refused.
    let cut = dir.path().join("cut.csv");
    let n = text.len() * 3 / 4;
    std::fs::write(&cut, &text[..text[..n].rfind('\n').unwrap() + 1]).unwrap();
    let err = state::read(&cut).unwrap_err().to_string();
    assert!(err.contains("truncated"), "{err}");
}

#[test]
fn wall_particles_move_only_by_their_prescribed_rotation() {
    let (_, _, st) = prepared();
    let c = tiny();
    let cell = Cell::of(&c).unwrap();
    let mut sim = shearcell::shear_simulation(&c, st, 14e-12, 2).unwrap();
    let steps = 1500;
    sim.run(steps).unwrap();
    let angle = cell.omega * steps as f64 * c.dt;
    for (i, (p0, g)) in st.particles.iter().zip(&st.groups).enumerate() {
        let x = sim.particles.pos[i];
        match g {
            Group::Inner => assert_eq!(x, p0.position),
            Group::Outer => {
                let expect = Transform::rotation(angle).rotate(p0.position);
                let off = (-1..=1)
                    .map(|m| {
                        (Transform::rotation(m as f64 * cell.sector).rotate(x) - expect).length()
                    })
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    off < 1e-12,
                    "wall particle {} is {off} m off its path",
                    p0.id
                );
            }
            _ => {}
        }
    }
}

#[test]
fn wall_torque_balances_angular_momentum_of_the_mobile_particles() {
    // dL/dt of the mobile particles = torque of the wall particles (eq. 8
    // groups) + torque of the geometric backing walls; velocity Verlet makes
    // L(n+1) - L(n) = dt/2 (T(n) + T(n+1)) exactly, so only rounding is left.
    let (_, _, st) = prepared();
    let c = tiny();
    let mut sim = shearcell::shear_simulation(&c, st, 200e-12, 1).unwrap();
    sim.set_recording(true);
    let groups = &st.groups;
    let backing = |sim: &wetcell_engine::Simulation| -> f64 {
        sim.contact_records()
            .iter()
            .filter(|r| matches!(r.partner, Partner::Wall(_)))
            .map(|r| r.point.cross(r.force).z)
            .sum()
    };
    let torque = |sim: &wetcell_engine::Simulation| {
        let (to, ti) = shearcell::wall_torques(sim, groups);
        (to + ti + backing(sim), to)
    };
    let l0 = shearcell::mobile_angular_momentum(&sim, groups);
    let (mut t_prev, _) = torque(&sim);
    let mut integral = 0.0;
    let mut scale = 0.0;
    let dt = c.dt;
    for _ in 0..2000 {
        sim.step().unwrap();
        let (t, to) = torque(&sim);
        integral += 0.5 * dt * (t_prev + t);
        scale += dt * to.abs();
        t_prev = t;
    }
    let dl = shearcell::mobile_angular_momentum(&sim, groups) - l0;
    assert!(scale > 0.0);
    let rel = (dl - integral).abs() / scale;
    eprintln!("angular momentum balance: dL = {dl:e}, integral = {integral:e}, rel = {rel:e}");
    assert!(
        rel < 1e-6,
        "dL = {dl:e}, integral = {integral:e}, rel = {rel:e}"
    );
}

#[test]
fn checkpoint_continuation_is_bit_identical() {
    let (_, path, _) = prepared();
    let opts = ShearOptions {
        volume_m3: 14e-12,
        duration_s: 0.02,
        threads: 2,
        snapshots: true,
        ..ShearOptions::default()
    };
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let mut whole = ShearRun::start(path, opts.clone(), a.path()).unwrap();
    let total = whole.total_steps();
    whole.run(None, &mut |_, _| {}).unwrap();
    let mut first = ShearRun::start(path, opts, b.path()).unwrap();
    first.run(Some(total / 2 + 7), &mut |_, _| {}).unwrap();
    drop(first);
    // Continue with another thread count: the results do not depend on it.
    let mut rest = ShearRun::resume(b.path(), Some(1), None).unwrap();
    rest.run(None, &mut |_, _| {}).unwrap();
    let ca = std::fs::read(a.path().join("checkpoint.bin")).unwrap();
    let cb = std::fs::read(b.path().join("checkpoint.bin")).unwrap();
    assert!(ca == cb, "final checkpoints differ");
    let ta = std::fs::read_to_string(a.path().join("timeseries.csv")).unwrap();
    let tb = std::fs::read_to_string(b.path().join("timeseries.csv")).unwrap();
    assert_eq!(ta, tb);
    assert!(a.path().join("snapshots/particles_00001.vtu").exists());
    assert!(a.path().join("snapshots/contacts_00001.csv").exists());
    // Starting over an existing run is refused with the flag to use.
    let err = ShearRun::start(path, whole.opts.clone(), a.path())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("--resume"), "{err}");
}

#[test]
fn branching_one_state_into_several_volumes_reuses_the_packing() {
    let (_, path, st) = prepared();
    let mut torques = Vec::new();
    for v in [0.0, 200e-12] {
        let dir = tempfile::tempdir().unwrap();
        let opts = ShearOptions {
            volume_m3: v,
            duration_s: 0.01,
            threads: 2,
            snapshots: false,
            ..ShearOptions::default()
        };
        let mut run = ShearRun::start(path, opts, dir.path()).unwrap();
        let s = run.run(None, &mut |_, _| {}).unwrap();
        let copied = state::read(&dir.path().join("state.csv")).unwrap();
        assert_eq!(&copied, st);
        torques.push((s.bridges_mean, s.torque_mean_nm));
    }
    assert_eq!(torques[0].0, 0.0, "a dry run has no bridges");
    assert!(torques[1].0 > 0.0, "a wet run has bridges");
}

#[test]
fn sector_and_full_cell_give_the_same_torque_and_velocity_profile() {
    // The same tiny cell as one 360 degree cell and as a 90 degree periodic
    // sector (times 4), each from its own packing, dry, sheared 0.3 s,
    // sampled every 100 steps over the second half. Test: the mean full-cell
    // torques differ by less than 3 combined standard errors (block
    // averaging) plus 15 % of their mean, and the mean angular velocity of
    // the mobile particles in three radial bins differs by less than 3
    // combined standard errors plus 10 % of the wall's Omega; the allowances
    // cover the packing-to-packing spread of two single runs.
    let base = std::fs::read_to_string(crate::root().join("tests/data/tiny-cell.toml")).unwrap();
    let mut res = Vec::new();
    for angle in ["90.0", "360.0"] {
        let text = base.replace(
            "sector_angle_deg = 90.0",
            &format!("sector_angle_deg = {angle}"),
        );
        let c = case::parse("tiny", &text).unwrap();
        let cell = Cell::of(&c).unwrap();
        let (st, _) = shearcell::prepare(&c, 2, &mut |_, _, _| {}).unwrap();
        let mut sim = shearcell::shear_simulation(&c, &st, 0.0, 2).unwrap();
        let steps = (0.3 / c.dt).round() as u64;
        let (r_i, r_o) = (cell.spec.inner_radius, cell.spec.outer_radius);
        let mut torque = Vec::new();
        let mut bins: Vec<Vec<f64>> = vec![Vec::new(); 3];
        let mut done = 0;
        while done < steps {
            sim.run(100).unwrap();
            done += 100;
            if done < steps / 2 {
                continue;
            }
            let (to, ti) = shearcell::wall_torques(&sim, &st.groups);
            torque.push((2.0 * std::f64::consts::PI / cell.sector) * (to - ti));
            let mut sum = [0.0; 3];
            let mut n = [0usize; 3];
            for (i, g) in st.groups.iter().enumerate() {
                if *g != Group::Mobile {
                    continue;
                }
                let (x, v) = (sim.particles.pos[i], sim.particles.vel[i]);
                let rho2 = x.x * x.x + x.y * x.y;
                let b = (((rho2.sqrt() - r_i) / (r_o - r_i)) * 3.0)
                    .floor()
                    .clamp(0.0, 2.0) as usize;
                sum[b] += (x.x * v.y - x.y * v.x) / rho2;
                n[b] += 1;
            }
            for b in 0..3 {
                bins[b].push(sum[b] / n[b].max(1) as f64);
            }
        }
        let ms = |x: &[f64]| {
            (
                wetcell::stats::mean(x),
                wetcell::stats::block_standard_error(x),
            )
        };
        res.push((
            ms(&torque),
            bins.iter().map(|b| ms(b)).collect::<Vec<_>>(),
            cell.omega,
        ));
    }
    let ((a, sa), (b, sb)) = (res[0].0, res[1].0);
    let allowed = 3.0 * (sa * sa + sb * sb).sqrt() + 0.15 * 0.5 * (a + b);
    eprintln!("torque: sector x4 {a:e} +- {sa:e} N m, full cell {b:e} +- {sb:e} N m, allowed difference {allowed:e}");
    assert!(a > 0.0 && b > 0.0);
    assert!(
        (a - b).abs() < allowed,
        "torque: sector {a:e} +- {sa:e}, full {b:e} +- {sb:e}, allowed {allowed:e}"
    );
    let omega = res[0].2;
    for k in 0..3 {
        let ((wa, ea), (wb, eb)) = (res[0].1[k], res[1].1[k]);
        let allowed = 3.0 * (ea * ea + eb * eb).sqrt() + 0.1 * omega;
        eprintln!("angular velocity, radial bin {k}: sector {wa:.4} +- {ea:.4}, full {wb:.4} +- {eb:.4} rad/s, allowed {allowed:.4}");
        assert!(
            (wa - wb).abs() < allowed,
            "bin {k}: sector {wa} +- {ea}, full {wb} +- {eb}"
        );
    }
}

#[test]
fn shear_of_a_dry_case_with_a_volume_is_refused() {
    let text = std::fs::read_to_string(crate::root().join("tests/data/tiny-cell.toml")).unwrap();
    let text = text.replace(
        "law = \"willett\"                # paper eqs. 2-4\nsurface_tension = 0.020        # N/m (paper)\ncontact_angle_deg = 20.0       # deg (paper)\nvolume = \"14 nl\"               # V_b; the paper's sweep: 0, 1, 2, 4.2, 8, 14, 20, 75, 140, 200 nl\nradius = \"harmonic\"            # OPEN: paper eq. 3 (harmonic); MercuryDPM's 2015 kernel used \"reduced\"",
        "law = \"none\"",
    );
    let c = case::parse("dry", &text).unwrap();
    let err = shearcell::laws_with_volume(&c, 1e-12)
        .unwrap_err()
        .to_string();
    assert!(err.contains("willett"), "{err}");
    let _ = DVec3::ZERO;
}

#[test]
fn snapshots_are_written_at_every_snapshot_interval_even_off_the_output_grid() {
    // Regression: with a snapshot interval that is not a whole number of
    // output intervals (in steps), only the snapshot at the end was written.
    let (_, _, st) = prepared();
    let text = std::fs::read_to_string(crate::root().join("tests/data/tiny-cell.toml"))
        .unwrap()
        .replace("snapshot_interval = 0.02 ", "snapshot_interval = 0.0071 ")
        .replace("interval = 0.001 ", "interval = 0.0013 ");
    let c = case::parse("tiny off-grid", &text).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut st2 = st.clone();
    st2.case_toml = c.to_toml();
    let path = dir.path().join("state.csv");
    state::write(&path, &st2).unwrap();
    let opts = ShearOptions {
        volume_m3: 0.0,
        duration_s: 0.0215,
        threads: 1,
        snapshots: true,
        ..ShearOptions::default()
    };
    let run_dir = dir.path().join("run");
    let mut run = ShearRun::start(&path, opts, &run_dir).unwrap();
    run.run(None, &mut |_, _| {}).unwrap();
    for k in 1..=3 {
        for f in ["particles", "contacts"] {
            let p = run_dir.join(format!("snapshots/{f}_{k:05}.csv"));
            assert!(p.exists(), "{} missing", p.display());
        }
    }
    // The time series stays on its own grid.
    let ts = shearcell::read_timeseries(&run_dir.join("timeseries.csv")).unwrap();
    let every = (0.0013 / c.dt).round();
    for t in &ts.t {
        let k = t / c.dt / every;
        assert!((k - k.round()).abs() < 1e-6, "row at t = {t}");
    }
}

/// A parent run with a kept checkpoint at every snapshot interval (0.02 s).
fn parent_run(volume: f64, duration: f64) -> (tempfile::TempDir, PathBuf) {
    let (_, path, _) = prepared();
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("parent");
    let opts = ShearOptions {
        volume_m3: volume,
        duration_s: duration,
        threads: 2,
        snapshots: false,
        keep_checkpoints: true,
        ..ShearOptions::default()
    };
    let mut run = ShearRun::start(path, opts, &run_dir).unwrap();
    run.run(None, &mut |_, _| {}).unwrap();
    (dir, run_dir)
}

#[test]
fn branch_with_the_parent_volume_continues_the_parent_bit_for_bit() {
    let (tmp, parent) = parent_run(14e-12, 0.06);
    let c = tiny();
    let pcp = wetcell::files::checkpoint::read(&parent.join("checkpoint.bin")).unwrap();
    let times = shearcell::kept_checkpoint_times(&parent, c.dt);
    assert!(times.len() >= 2, "{times:?}");
    let at = times[0];
    let step = (at / c.dt).round() as u64;
    let child = tmp.path().join("child");
    let opts = ShearOptions {
        volume_m3: 14e-12,
        duration_s: (pcp.step - step) as f64 * c.dt,
        threads: 1,
        snapshots: false,
        ..ShearOptions::default()
    };
    let mut run = ShearRun::branch(&parent, Some(at), opts, &child).unwrap();
    assert_eq!(run.sim.step_count(), step);
    assert_eq!(run.total_steps(), pcp.step);
    let s = run.run(None, &mut |_, _| {}).unwrap();
    // The engine states (the files differ in their owners: two runs).
    let state_of = |d: &std::path::Path| checkpoint_state(&d.join("checkpoint.bin"));
    assert!(
        state_of(&parent) == state_of(&child),
        "the branch's final checkpoint differs from the parent's"
    );
    // The time axis continues the parent's: the child's rows are the
    // parent's rows from the branch point on, to the last bit.
    let rows = |p: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(p.join("timeseries.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(str::to_string)
            .collect()
    };
    let (pr, cr) = (rows(&parent), rows(&child));
    let t0: f64 = cr[0].split(',').next().unwrap().parse().unwrap();
    assert!(t0 >= at - 1e-12 && t0 < at + c.spec.output.interval, "{t0}");
    let tail: Vec<String> = pr
        .into_iter()
        .filter(|r| r.split(',').next().unwrap().parse::<f64>().unwrap() >= t0)
        .collect();
    assert_eq!(cr, tail);
    // The summary names the parent and the branch point.
    let p = s.parent.expect("a branch records its parent");
    assert_eq!(p.step, step);
    assert!((p.time_s - at).abs() < 1e-12);
    assert!(!p.run_id.is_empty() && p.run_id != s.run_id);
    // The project's reader (a NaN mean is written as null).
    let stored: shearcell::ShearSummary =
        wetcell::json::from_str(&std::fs::read_to_string(child.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(stored.parent.unwrap().step, step);
}

#[test]
fn branch_with_another_volume_starts_from_the_same_positions_velocities_and_springs() {
    let (tmp, parent) = parent_run(0.0, 0.04);
    let c = tiny();
    let times = shearcell::kept_checkpoint_times(&parent, c.dt);
    let at = times[0];
    let kept = wetcell::files::checkpoint::read(
        &parent
            .join("checkpoints")
            .join(shearcell::checkpoint_name((at / c.dt).round() as u64)),
    )
    .unwrap();
    let child = tmp.path().join("wet");
    let opts = ShearOptions {
        volume_m3: 200e-12,
        duration_s: 0.01,
        threads: 1,
        snapshots: false,
        ..ShearOptions::default()
    };
    let mut run = ShearRun::branch(&parent, Some(at), opts, &child).unwrap();
    let cp = run.sim.checkpoint();
    assert_eq!(cp.step, kept.step);
    for i in 0..kept.particles.len() {
        assert_eq!(cp.particles.pos[i], kept.particles.pos[i], "position {i}");
        assert_eq!(cp.particles.vel[i], kept.particles.vel[i], "velocity {i}");
        assert_eq!(cp.particles.spin[i], kept.particles.spin[i], "spin {i}");
    }
    // The list is rebuilt for the longer bridge range; every pair of the
    // parent's list keeps its spring.
    let find = |l: &wetcell_engine::neighbour::NeighbourList, i: usize, j: u32, img: u8| {
        (l.offsets[i] as usize..l.offsets[i + 1] as usize)
            .find(|&k| l.j[k] == j && l.image[k] == img)
    };
    let mut springs = 0;
    run.sim.step().unwrap();
    let after = run.sim.checkpoint();
    for i in 0..kept.particles.len() {
        for k in kept.list.offsets[i] as usize..kept.list.offsets[i + 1] as usize {
            if kept.list.spring[k] != DVec3::ZERO {
                springs += 1;
                assert!(
                    find(&after.list, i, kept.list.j[k], kept.list.image[k]).is_some(),
                    "pair {i}-{} lost its history",
                    kept.list.j[k]
                );
            }
        }
    }
    assert!(springs > 0, "the parent has tangential springs");
    // The pairs in contact got a bridge at the first evaluation, none other.
    let (contacts, bridges) = run.sim.contact_counts();
    assert!(contacts > 0);
    assert!(
        bridges >= contacts,
        "{bridges} bridges, {contacts} contacts"
    );
    // A time without a kept checkpoint is refused with the times there are.
    let err = ShearRun::branch(
        &parent,
        Some(at * 0.5),
        ShearOptions {
            volume_m3: 200e-12,
            duration_s: 0.01,
            ..ShearOptions::default()
        },
        &tmp.path().join("nowhere"),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        err.contains("has no checkpoint") && err.contains(" s"),
        "{err}"
    );
    // A branch into an existing run directory is refused: nothing is lost.
    let err = ShearRun::branch(
        &parent,
        None,
        ShearOptions {
            volume_m3: 200e-12,
            duration_s: 0.01,
            ..ShearOptions::default()
        },
        &child,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(err.contains("--resume"), "{err}");
}

#[test]
fn until_steady_stops_when_precise_and_says_why_not_otherwise() {
    let (_, path, _) = prepared();
    let c = tiny();
    let loose = ShearOptions {
        volume_m3: 0.0,
        duration_s: 0.5,
        threads: 2,
        snapshots: false,
        until_steady: Some(wetcell::analysis::plateau::Criteria {
            precision: 0.5,
            min_n_eff: 5.0,
            trend_z: 100.0,
            ..Default::default()
        }),
        ..ShearOptions::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let mut run = ShearRun::start(path, loose.clone(), dir.path()).unwrap();
    let s = run.run(None, &mut |_, _| {}).unwrap();
    assert_eq!(s.stopped, "steady and precise");
    assert!(s.simulated_s < 0.5 - 1e-9, "stopped at {} s", s.simulated_s);
    let k = s.steady.unwrap();
    assert!(k.precise && k.rel_se <= 0.5);
    // It stopped at a check (a snapshot interval) and its final state is
    // the checkpoint.
    let every = (c.spec.output.snapshot_interval / c.dt).round() as u64;
    assert_eq!(s.steps % every, 0);
    let cp = wetcell::files::checkpoint::read(&dir.path().join("checkpoint.bin")).unwrap();
    assert_eq!(cp.step, s.steps);
    // Resumed, it is already steady and does nothing more.
    let mut again = ShearRun::resume(dir.path(), None, None).unwrap();
    let s2 = again.run(None, &mut |_, _| {}).unwrap();
    assert_eq!(s2.steps, s.steps);
    // An unreachable precision runs to the longest duration and says why.
    let strict = ShearOptions {
        duration_s: 0.06,
        until_steady: Some(wetcell::analysis::plateau::Criteria {
            precision: 1e-6,
            ..Default::default()
        }),
        ..loose
    };
    let dir = tempfile::tempdir().unwrap();
    let mut run = ShearRun::start(path, strict, dir.path()).unwrap();
    let s = run.run(None, &mut |_, _| {}).unwrap();
    assert_eq!(s.steps, run.total_steps());
    assert!(s.stopped.starts_with("not steady") || s.stopped.starts_with("steady, not precise"));
    assert!(s.stopped.contains("standard error"), "{}", s.stopped);
}

/// A run in turns (`campaign --turn`: paused at its snapshot grid, resumed
/// later, as a campaign with fewer cores than runs does) ends with the bits
/// of the run done at once, at the same check or at its duration off the
/// grid, and has no summary while it waits.
#[test]
fn a_run_in_turns_ends_with_the_bits_of_the_run_done_at_once() {
    use shearcell::Turn;
    let (_, path, _) = prepared();
    let c = tiny();
    let interval = c.spec.output.snapshot_interval;
    let every = (interval / c.dt).round() as u64;
    let goal = |precision: f64, duration_s: f64| ShearOptions {
        volume_m3: 14e-12,
        duration_s,
        threads: 1,
        snapshots: true,
        until_steady: Some(wetcell::analysis::plateau::Criteria {
            precision,
            min_n_eff: 5.0,
            trend_z: 100.0,
            ..Default::default()
        }),
        ..ShearOptions::default()
    };
    // Stopped by its goal at a check; stopped by its duration (3.5
    // intervals, off the grid).
    for (opts, stops) in [
        (goal(0.05, 0.5), "steady and precise"),
        (goal(1e-6, 3.5 * interval), "not precise"),
    ] {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let whole = ShearRun::start(path, opts.clone(), a.path())
            .unwrap()
            .run(None, &mut |_, _| {})
            .unwrap();
        assert!(whole.stopped.contains(stops), "{}", whole.stopped);
        // Turns shorter than the snapshot interval end on its grid.
        let mut run = ShearRun::start(path, opts, b.path()).unwrap();
        let mut pauses = Vec::new();
        let ended = loop {
            match run
                .run_turn(None, Some(0.3 * interval), &mut |_, _| {})
                .unwrap()
            {
                Turn::Ended(s) => break s,
                Turn::Paused { at_s } => {
                    assert!(
                        !b.path().join("summary.json").exists(),
                        "a paused run has a summary at {at_s} s"
                    );
                    let cp =
                        wetcell::files::checkpoint::read(&b.path().join("checkpoint.bin")).unwrap();
                    assert_eq!(cp.step % every, 0, "paused off the grid at {at_s} s");
                    assert!((cp.step as f64 * c.dt - at_s).abs() < 1e-12);
                    assert!(pauses.last().is_none_or(|&p| at_s > p), "{pauses:?} {at_s}");
                    pauses.push(at_s);
                    drop(run);
                    run = ShearRun::resume(b.path(), None, None).unwrap();
                }
            }
        };
        // A pause at every grid step before its end.
        assert_eq!(
            pauses.len() as u64,
            (whole.steps - 1) / every,
            "{pauses:?} in {} s",
            whole.simulated_s
        );
        assert_eq!(ended.steps, whole.steps);
        assert_eq!(ended.stopped, whole.stopped);
        assert_eq!(
            ended.torque_mean_nm.to_bits(),
            whole.torque_mean_nm.to_bits()
        );
        for f in [
            "checkpoint.bin",
            "timeseries.csv",
            "snapshots/contacts_00002.csv",
        ] {
            assert!(
                std::fs::read(a.path().join(f)).unwrap()
                    == std::fs::read(b.path().join(f)).unwrap(),
                "{}: {f} differs",
                whole.stopped
            );
        }
    }
}

/// Regression: a run resumed from a checkpoint between two snapshot
/// intervals (a wall-time checkpoint, where a kill left it) checked its
/// goal there and stopped, where the run uninterrupted goes on to the next
/// interval's check (seed 5's 200 nl branch, resumed from its checkpoint at
/// 11.87 s, stopped at once: 2.3 % against 3 % asked).
#[test]
fn a_run_resumed_between_checks_stops_where_the_uninterrupted_run_does() {
    let (_, path, _) = prepared();
    let c = tiny();
    let every = (c.spec.output.snapshot_interval / c.dt).round() as u64;
    let crit = wetcell::analysis::plateau::Criteria {
        precision: 0.05,
        min_n_eff: 5.0,
        trend_z: 100.0,
        ..Default::default()
    };
    let opts = ShearOptions {
        volume_m3: 14e-12,
        duration_s: 0.5,
        threads: 1,
        snapshots: false,
        until_steady: Some(crit),
        ..ShearOptions::default()
    };
    let a = tempfile::tempdir().unwrap();
    let whole = ShearRun::start(path, opts.clone(), a.path())
        .unwrap()
        .run(None, &mut |_, _| {})
        .unwrap();
    assert_eq!(whole.stopped, "steady and precise");
    // An output step off the grid, before the stop, where the goal is met.
    let ts = shearcell::read_timeseries(&a.path().join("timeseries.csv")).unwrap();
    let step = (0..ts.t.len())
        .map(|i| (i, (ts.t[i] / c.dt).round() as u64))
        .filter(|&(_, s)| s % every != 0 && s < whole.steps)
        .find(|&(i, _)| {
            wetcell::analysis::plateau::check(&ts.t[..=i], &ts.torque_full[..=i], &crit)
                .is_ok_and(|k| k.precise)
        })
        .map(|(_, s)| s)
        .expect("a step between checks where the goal is met (else this test shows nothing)");
    let b = tempfile::tempdir().unwrap();
    ShearRun::start(path, opts, b.path())
        .unwrap()
        .run(Some(step), &mut |_, _| {})
        .unwrap();
    let resumed = ShearRun::resume(b.path(), None, None)
        .unwrap()
        .run(None, &mut |_, _| {})
        .unwrap();
    assert_eq!(
        resumed.steps, whole.steps,
        "resumed at step {step}, stopped at {} (uninterrupted: {})",
        resumed.steps, whole.steps
    );
    assert_eq!(
        std::fs::read_to_string(a.path().join("timeseries.csv")).unwrap(),
        std::fs::read_to_string(b.path().join("timeseries.csv")).unwrap()
    );
}

#[test]
fn wall_time_checkpoints_are_written_between_snapshot_intervals() {
    // Snapshot interval (0.02 s) longer than the part of the run watched:
    // with the default 10 minute wall interval no checkpoint exists before
    // the first snapshot step; with a tiny one, one exists after the first
    // output and always holds a step on the output grid.
    let (_, path, _) = prepared();
    let c = tiny();
    for (wall, expect) in [(shearcell::DEFAULT_CHECKPOINT_WALL_S, false), (1e-9, true)] {
        let dir = tempfile::tempdir().unwrap();
        let opts = ShearOptions {
            volume_m3: 14e-12,
            duration_s: 0.01,
            threads: 1,
            snapshots: false,
            checkpoint_wall_s: wall,
            ..ShearOptions::default()
        };
        let mut run = ShearRun::start(path, opts, dir.path()).unwrap();
        let cpf = dir.path().join("checkpoint.bin");
        let mut seen = Vec::new();
        run.run(None, &mut |done, total| {
            if done < total {
                seen.push(cpf.exists());
            }
        })
        .unwrap();
        assert!(!seen.is_empty());
        assert!(seen.iter().all(|&s| s == expect), "wall {wall}: {seen:?}");
        let _ = c.dt;
    }
    // Killed after a wall-time checkpoint, the resumed run ends with the
    // bits of the uninterrupted one.
    let whole = tempfile::tempdir().unwrap();
    let cut = tempfile::tempdir().unwrap();
    let opts = ShearOptions {
        volume_m3: 14e-12,
        duration_s: 0.015,
        threads: 1,
        snapshots: false,
        checkpoint_wall_s: 1e-9,
        ..ShearOptions::default()
    };
    ShearRun::start(path, opts.clone(), whole.path())
        .unwrap()
        .run(None, &mut |_, _| {})
        .unwrap();
    let mut first = ShearRun::start(path, opts, cut.path()).unwrap();
    let total = first.total_steps();
    let every = (c.spec.output.interval / c.dt).round() as u64;
    first
        .run(Some((total / 2 / every) * every + 3), &mut |_, _| {})
        .unwrap();
    drop(first);
    ShearRun::resume(cut.path(), None, None)
        .unwrap()
        .run(None, &mut |_, _| {})
        .unwrap();
    assert!(
        std::fs::read(whole.path().join("checkpoint.bin")).unwrap()
            == std::fs::read(cut.path().join("checkpoint.bin")).unwrap()
    );
}

/// The digest of a reference run: the tiny cell prepared, then sheared wet
/// (14 nl) for 0.02 s. When this test fails, a change altered results:
/// bump `wetcell::PHYSICS_VERSION` (so that the run store's native keys
/// change with the results) and put the new digest here.
const PHYSICS_DIGEST: (&str, &str) = (
    "2",
    "a1eb4283d8e3bd4a7839f494b07876a684d736d7a067b1ed4fd6957e1aaf376c",
);

/// A checkpoint file's engine state in the version-1 layout (the digest
/// below was taken over that layout; the owner is no physics).
fn checkpoint_state(path: &std::path::Path) -> Vec<u8> {
    wetcell::files::checkpoint::encode_state(&wetcell::files::checkpoint::read(path).unwrap())
}

#[test]
fn physics_version_pins_the_bits() {
    use sha2::{Digest, Sha256};
    let (_, path, st) = prepared();
    let dir = tempfile::tempdir().unwrap();
    let opts = ShearOptions {
        volume_m3: 14e-12,
        duration_s: 0.02,
        threads: 2,
        snapshots: false,
        ..ShearOptions::default()
    };
    let mut run = ShearRun::start(path, opts, dir.path()).unwrap();
    run.run(None, &mut |_, _| {}).unwrap();
    let mut h = Sha256::new();
    h.update(st.hash().as_bytes());
    h.update(checkpoint_state(&dir.path().join("checkpoint.bin")));
    h.update(std::fs::read(dir.path().join("timeseries.csv")).unwrap());
    let digest: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(
        (wetcell::PHYSICS_VERSION, digest.as_str()),
        PHYSICS_DIGEST,
        "the results changed: bump wetcell::PHYSICS_VERSION and set PHYSICS_DIGEST to ({:?}, {digest:?})",
        wetcell::PHYSICS_VERSION
    );
}

#[test]
fn state_rows_are_checked_when_read_and_a_missing_hash_is_refused() {
    let (_, path, _) = prepared();
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let first_row = lines
        .iter()
        .position(|l| *l == wetcell::files::state::HEADER)
        .unwrap()
        + 1;
    let dir = tempfile::tempdir().unwrap();
    let with_row = |edit: &dyn Fn(&mut Vec<String>)| -> String {
        let mut cols: Vec<String> = lines[first_row].split(',').map(str::to_string).collect();
        edit(&mut cols);
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        l[first_row] = cols.join(",");
        l.join("\n") + "\n"
    };
    let second_id = lines[first_row + 1].split(',').next().unwrap().to_string();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "nan-position",
            with_row(&|c| c[6] = "NaN".into()),
            "`x_m` is NaN",
        ),
        (
            "inf-velocity",
            with_row(&|c| c[9] = "inf".into()),
            "`vx_m_s` is inf",
        ),
        (
            "zero-radius",
            with_row(&|c| c[4] = "0".into()),
            "`radius_m` is 0",
        ),
        (
            "negative-radius",
            with_row(&|c| c[4] = "-1e-3".into()),
            "`radius_m` is -0.001",
        ),
        (
            "duplicate-id",
            with_row(&|c| c[0] = second_id.clone()),
            "is used twice",
        ),
        (
            "no-hash",
            lines
                .iter()
                .filter(|l| !l.starts_with("# sha256 = "))
                .map(|l| format!("{l}\n"))
                .collect(),
            "no `# sha256 = ` line",
        ),
    ];
    for (name, body, want) in cases {
        let p = dir.path().join(format!("{name}.csv"));
        std::fs::write(&p, body).unwrap();
        let err = format!("{:#}", state::read(&p).unwrap_err());
        assert!(err.contains(want), "{name}: {err}");
        assert!(err.contains(&format!("{name}.csv")), "{name}: {err}");
    }
}

#[test]
fn implausible_states_are_refused_with_the_particle_and_its_row() {
    // Rows that parse (and carry a right hash) but describe no cell: each
    // refused by `shear` before any work, naming the file and the particle.
    let (_, _, st) = prepared();
    let dir = tempfile::tempdir().unwrap();
    let mobile: Vec<usize> = (0..st.groups.len())
        .filter(|&i| st.groups[i] == Group::Mobile)
        .collect();
    let (a, b) = (mobile[0], mobile[1]);
    let edit = |f: &dyn Fn(&mut State)| {
        let mut s = st.clone();
        f(&mut s);
        s
    };
    let without = |g: Group| {
        edit(&|s: &mut State| {
            let keep: Vec<bool> = s.groups.iter().map(|x| *x != g).collect();
            let mut k = keep.iter();
            s.particles.retain(|_| *k.next().unwrap());
            s.groups.retain(|x| *x != g);
        })
    };
    let cases: Vec<(&str, State, String)> = vec![
        (
            "same-position",
            edit(&|s: &mut State| s.particles[b].position = s.particles[a].position),
            format!("id {} (data row {})", st.particles[a].id, a + 1),
        ),
        (
            "outside-the-cell",
            edit(&|s: &mut State| s.particles[a].position.x += 1.0),
            "lies outside the cell".into(),
        ),
        (
            "below-the-floor",
            edit(&|s: &mut State| s.particles[a].position.z = -0.5),
            "lies outside the cell".into(),
        ),
        (
            "radius-of-another-case",
            edit(&|s: &mut State| s.particles[a].radius = 0.5),
            "outside the case's size distribution".into(),
        ),
        (
            "no-rotating-wall",
            without(Group::Outer),
            "no outer (rotating wall) particle".into(),
        ),
        (
            "no-mobile",
            without(Group::Mobile),
            "no mobile particle".into(),
        ),
    ];
    for (name, s, want) in cases {
        let p = dir.path().join(format!("{name}.csv"));
        state::write(&p, &s).unwrap();
        let out = dir.path().join(format!("run-{name}"));
        let opts = ShearOptions {
            volume_m3: 14e-12,
            duration_s: 0.01,
            ..ShearOptions::default()
        };
        let err = format!("{:#}", ShearRun::start(&p, opts, &out).err().unwrap());
        assert!(err.contains(&want), "{name}: {err}");
        assert!(err.contains(&format!("{name}.csv")), "{name}: {err}");
        assert!(!out.exists(), "{name}: a run directory was made");
    }
}

#[test]
fn resume_refuses_the_checkpoint_series_or_state_of_another_run() {
    let (_, path, st) = prepared();
    let dir = tempfile::tempdir().unwrap();
    let start = |name: &str, v: f64| {
        let d = dir.path().join(name);
        let opts = ShearOptions {
            volume_m3: v,
            duration_s: 0.01,
            snapshots: false,
            ..ShearOptions::default()
        };
        let mut run = ShearRun::start(path, opts, &d).unwrap();
        run.run(None, &mut |_, _| {}).unwrap();
        d
    };
    let a = start("a", 14e-12);
    let b = start("b", 0.0);
    let resume_err = |d: &std::path::Path, what: &str| {
        format!(
            "{:#}",
            ShearRun::resume(d, None, Some(0.02))
                .err()
                .unwrap_or_else(|| panic!("resumed with {what}"))
        )
    };
    let swap = |f: &str, from: &std::path::Path, to: &std::path::Path| {
        let keep = std::fs::read(to.join(f)).unwrap();
        std::fs::copy(from.join(f), to.join(f)).unwrap();
        keep
    };
    // Another run's checkpoint.
    let keep = swap("checkpoint.bin", &b, &a);
    let e = resume_err(&a, "another run's checkpoint");
    assert!(e.contains("not this run's checkpoint"), "{e}");
    std::fs::write(a.join("checkpoint.bin"), keep).unwrap();
    // Another run's time series (same times, other torques).
    let keep = swap("timeseries.csv", &b, &a);
    let e = resume_err(&a, "another run's time series");
    assert!(e.contains("not this run's time series"), "{e}");
    std::fs::write(a.join("timeseries.csv"), keep).unwrap();
    // Another state (one position moved by 0.1 um, its hash right).
    let mut other = st.clone();
    let m = other
        .groups
        .iter()
        .position(|g| *g == Group::Mobile)
        .unwrap();
    other.particles[m].position.x += 1e-7;
    let keep = std::fs::read(a.join("state.csv")).unwrap();
    state::write(&a.join("state.csv"), &other).unwrap();
    let e = resume_err(&a, "another state");
    assert!(e.contains("not this run's state"), "{e}");
    // The same rows with another embedded case (another stiffness).
    let mut other = st.clone();
    assert!(other.case_toml.contains("stiffness = 120.0"));
    other.case_toml = other
        .case_toml
        .replacen("stiffness = 120.0", "stiffness = 121.0", 1);
    state::write(&a.join("state.csv"), &other).unwrap();
    let e = resume_err(&a, "another embedded case");
    assert!(
        e.contains("its embedded case") && e.contains("not this run's state"),
        "{e}"
    );
    std::fs::write(a.join("state.csv"), keep).unwrap();
    // Its own files: it goes on.
    let mut r = ShearRun::resume(&a, None, Some(0.02)).unwrap();
    r.run(None, &mut |_, _| {}).unwrap();
}
