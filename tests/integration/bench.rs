//! `wetcell bench`: the JSON export has its fields, the workers report
//! stage times, and the peers agree with the native engine on the bed
//! (parity) where they are installed. Speed itself is never asserted.

use std::path::{Path, PathBuf};
use std::process::Command;
use wetcell::bench::{self, Work};
use wetcell::codes::CodeName;

/// A small bed case: the bench bed's laws, 200 spheres in an 8.8 mm box.
fn small_bed_case(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(crate::root().join("harness/profiles/bench-bed.toml"))
        .unwrap()
        .replace("lx = 0.0484", "lx = 0.0088")
        .replace("ly = 0.0484", "ly = 0.0088")
        .replace("count = 10000", "count = 200")
        .replace("name = \"bench-bed\"", "name = \"bench-bed-small\"");
    let p = dir.join("small-bed.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The settled small bed (its state file).
fn small_bed(dir: &Path) -> PathBuf {
    let case = small_bed_case(dir);
    let state = dir.join("small-bed.csv");
    bench::settled_bed(case.to_str().unwrap(), 2, false, Some(&state)).unwrap();
    state
}

#[test]
fn bench_json_is_hyperfine_style_with_stages_and_memory() {
    let dir = tempfile::tempdir().unwrap();
    let case = small_bed_case(dir.path());
    let bed = dir.path().join("bed.csv");
    let json = dir.path().join("bench.json");
    let out = Command::new(env!("CARGO_BIN_EXE_wetcell"))
        .args([
            "bench", "--work", "bed", "--codes", "native", "--widths", "1,2",
        ])
        .args([
            "--steps",
            "300",
            "--runs",
            "2",
            "--warmup-steps",
            "50",
            "--parity-steps",
            "0",
        ])
        .arg("--case")
        .arg(&case)
        .arg("--bed")
        .arg(&bed)
        .arg("--dir")
        .arg(dir.path().join("runs"))
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("particle-steps/s"), "{stdout}");
    assert!(stdout.contains("native 2 threads / 1 thread"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    for r in results {
        for key in [
            "command", "mean", "stddev", "median", "user", "system", "min", "max",
        ] {
            assert!(!r[key].is_null(), "{key} missing in {r}");
        }
        assert_eq!(r["times"].as_array().unwrap().len(), 2);
        let mem = r["memory_usage_byte"].as_array().unwrap();
        assert!(mem.iter().all(|m| m.as_u64().unwrap() > 1 << 20), "{r}");
        let w = &r["wetcell"];
        assert_eq!(w["particles"], 200);
        assert_eq!(w["steps"], 300);
        assert!(w["particle_steps_per_s"]["median"].as_f64().unwrap() > 0.0);
        let stages = w["stages_s"].as_object().unwrap();
        for s in [
            "integrate_first",
            "neighbours",
            "pair_forces",
            "wall_forces",
            "integrate_second",
            "output",
        ] {
            assert!(stages[s].as_f64().unwrap() >= 0.0, "{s}");
        }
        // The stages account for the loop time (within the timer overhead).
        let sum: f64 = stages.values().map(|x| x.as_f64().unwrap()).sum();
        let loop_s = w["loop_s"]["median"].as_f64().unwrap();
        assert!(
            sum <= 1.05 * loop_s + 1e-3 && sum >= 0.5 * loop_s,
            "{sum} vs {loop_s}"
        );
    }
    assert!(v["provenance"]["cpu"].is_string());
    assert!(v["provenance"]["cores"].as_u64().unwrap() >= 1);
    // The measured clock, and the cycles per particle-step it gives: a
    // processor of 0.3 to 10 GHz, and as many cycles as the clock over the
    // per-core rate (the table rounds to whole cycles).
    if cfg!(target_arch = "x86_64") {
        let ghz = v["provenance"]["clock_ghz"].as_f64().unwrap();
        assert!((0.3..10.0).contains(&ghz), "clock {ghz} GHz");
        assert!(stdout.contains("core clock"), "{stdout}");
        let row = stdout
            .lines()
            .find(|l| l.contains("| native 1 thread |"))
            .unwrap();
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let per_core: f64 = cells[9].parse().unwrap();
        let cycles: f64 = cells[10].parse().unwrap();
        assert!(
            (cycles - ghz * 1e9 / per_core).abs() <= 0.5 + 1e-3 * cycles,
            "{row}"
        );
    }
    assert_eq!(v["speedup_2_over_1"].as_array().unwrap().len(), 1);
}

#[test]
fn tiled_bed_is_the_same_bed_repeated() {
    let dir = tempfile::tempdir().unwrap();
    let state = small_bed(dir.path());
    let spec = |tile| bench::RunSpec {
        work: Work::Bed,
        code: CodeName::Native,
        width: 1,
        state: state.clone(),
        steps: 10,
        tile,
        laws: wetcell::codes::Laws::Profile,
        dir: dir.path().join("r"),
    };
    let one = bench::bench_job(&spec(1)).unwrap();
    let four = bench::bench_job(&spec(2)).unwrap();
    assert_eq!(four.particles.len(), 4 * one.particles.len());
    let (
        wetcell_engine::Boundary::PeriodicXY { lx, .. },
        wetcell_engine::Boundary::PeriodicXY { lx: l4, .. },
    ) = (one.config.boundary, four.config.boundary)
    else {
        panic!("not periodic");
    };
    assert_eq!(l4, 2.0 * lx);
    // Every particle lies in the doubled domain; copy 3 is copy 0 shifted by (lx, ly).
    let n = one.particles.len();
    for k in 0..n {
        let a = four.particles[k].position;
        let d = four.particles[3 * n + k].position - a;
        assert!((d.x - lx).abs() < 1e-15 && (d.y - lx).abs() < 1e-15 && d.z == 0.0);
        assert!(a.x >= 0.0 && a.x < lx && a.y >= 0.0 && a.y < lx);
    }
}

#[test]
#[ignore = "needs LIGGGHTS, YADE, LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn peers_agree_with_native_on_the_first_steps_of_the_bed() {
    let dir = tempfile::tempdir().unwrap();
    let state = small_bed(dir.path());
    for code in [CodeName::Liggghts, CodeName::Yade, CodeName::Lammps] {
        if let Err(e) = code.open(1).version() {
            panic!("{code} is not installed ({e}): scripts/test.sh installs it");
        }
        let p = bench::parity(
            Work::Bed,
            &state,
            code,
            100,
            &dir.path().join(code.as_str()),
        )
        .unwrap();
        assert!(
            p.pass,
            "{code}: dx/d {:.2e} (tol {:.0e}), kinetic {:.2e} (tol {:.0e})",
            p.max_dx_over_d, p.tol_dx, p.kinetic_rel, p.tol_kinetic
        );
    }
}

/// LAMMPS has no bridge law: it joins the shear bench (b) at 0 nl
/// (`--work shear-dry`), where its first steps agree with native's on the
/// same job, and the wet work is refused with the reason.
#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs it and runs these (cargo test -- --include-ignored)"]
fn lammps_joins_the_dry_shear_bench_and_agrees_with_native_on_its_first_steps() {
    let dir = tempfile::tempdir().unwrap();
    let (_, st) = crate::crosscode::tiny360_easo();
    let state = dir.path().join("state.csv");
    wetcell::files::state::write(&state, st).unwrap();
    if let Err(e) = CodeName::Lammps.open(1).version() {
        panic!("lammps is not installed ({e}): scripts/test.sh installs it");
    }
    let p = bench::parity(
        Work::ShearDry,
        &state,
        CodeName::Lammps,
        100,
        &dir.path().join("dry"),
    )
    .unwrap();
    assert!(
        p.pass,
        "dx/d {:.2e} (tol {:.0e}), kinetic {:.2e} (tol {:.0e})",
        p.max_dx_over_d, p.tol_dx, p.kinetic_rel, p.tol_kinetic
    );
    let e = bench::parity(
        Work::Shear,
        &state,
        CodeName::Lammps,
        100,
        &dir.path().join("wet"),
    )
    .expect_err("LAMMPS ran the wet shear bench");
    assert!(format!("{e:#}").to_lowercase().contains("bridge"), "{e:#}");
}

/// Regression: YADE's parity failed on the crosscode cell (2.8e-4 diameters
/// after 200 steps, tolerance 1e-4) because YADE's leapfrog reads a state's
/// velocities as those half a step before, the native engine as those at
/// t = 0; particles that accelerate part by `a dt t / 2`. The small bed,
/// lifted 0.5 mm off its floor so that it falls for the whole check
/// (a = g for every particle), shows it: unaligned, the readings part by
/// `g dt t / 2` (1.5e-4 d after 400 steps); aligned (`bench::parity`), the
/// difference must stay below a tenth of that.
#[test]
#[ignore = "needs YADE: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn yade_parity_holds_on_a_falling_bed_whose_velocities_yade_reads_half_a_step_behind() {
    if let Err(e) = CodeName::Yade.open(1).version() {
        panic!("YADE is not installed ({e}): scripts/test.sh installs it");
    }
    let dir = tempfile::tempdir().unwrap();
    let state = small_bed(dir.path());
    let mut st = wetcell::files::state::read(&state).unwrap();
    for p in &mut st.particles {
        p.position.z += 0.5e-3;
    }
    let lifted = dir.path().join("lifted.csv");
    wetcell::files::state::write(&lifted, &st).unwrap();
    let steps = 400;
    let p = bench::parity(
        Work::Bed,
        &lifted,
        CodeName::Yade,
        steps,
        &dir.path().join("yade"),
    )
    .unwrap();
    let (dt, d) = (1.3e-5, 2.2e-3);
    let t = steps as f64 * dt;
    let unaligned = 9.81 * dt * t / 2.0 / d;
    eprintln!(
        "falling bed: dx/d {:.2e}, unaligned readings would part by {unaligned:.2e}",
        p.max_dx_over_d
    );
    assert!(
        p.pass,
        "dx/d {:.2e}, kinetic {:.2e}",
        p.max_dx_over_d, p.kinetic_rel
    );
    assert!(
        p.max_dx_over_d < 0.1 * unaligned,
        "dx/d {:.2e}",
        p.max_dx_over_d
    );
}

#[test]
fn liggghts_loop_time_is_read_from_the_last_run() {
    let log = "Loop time of 0.01 on 1 procs for 0 steps with 5 atoms\n\nLoop time of 12.5 on 2 procs for 2000 steps with 12600 atoms\n";
    assert_eq!(
        wetcell_adapters::liggghts::loop_time(log),
        Some((12.5, 2000))
    );
    assert_eq!(wetcell_adapters::liggghts::loop_time("no run"), None);
}
