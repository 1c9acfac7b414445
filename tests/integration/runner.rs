//! The one runner (`wetcell::run`): every command runs a (code, laws,
//! volume) through it, so the native engine's numbers of a cell are the
//! same whichever command ran it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn wetcell(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wetcell"))
        .args(args)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The one run directory under a store's `runs/`.
fn store_runs(store: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(store.join("runs")).unwrap() {
        for d in std::fs::read_dir(e.unwrap().path()).unwrap() {
            let d = d.unwrap().path();
            if d.join("summary.json").exists() {
                out.push(d);
            }
        }
    }
    out
}

/// Regression: in a sweep (and `store exec`) the native engine ran a 360
/// degree cell with geometric backing walls behind the particle walls,
/// while `wetcell run --code` ran it, like LIGGGHTS, YADE and LAMMPS,
/// without them: the same comparison gave two native torques (4.946e-4
/// against 4.907e-4 N m at t = 0.005 s in crosscode-smoke at 20 nl). Now
/// `run`, `sweep` and the native adapter's job run the same configuration:
/// the time series of `run` and `sweep` are the same bytes, and the job's
/// torques are the run's, bit for bit.
#[test]
fn native_runs_the_same_360_cell_in_run_and_in_sweep() {
    let d = tempfile::tempdir().unwrap();
    let case = d.path().join("tiny360.toml");
    std::fs::write(&case, crate::crosscode::tiny360_text("easo")).unwrap();
    let case = case.display().to_string();
    let out = d.path().join("run");
    let o = wetcell(&[
        "run",
        "--profile",
        &case,
        "--vb",
        "0nl",
        "--duration",
        "0.02",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let store = d.path().join("store");
    let o = wetcell(&[
        "sweep",
        "--profile",
        &case,
        "--codes",
        "native",
        "--vb",
        "0nl",
        "--duration",
        "0.02",
        "--store",
        store.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let runs = store_runs(&store);
    assert_eq!(runs.len(), 1, "{runs:?}");
    let a = std::fs::read(out.join("vb-0nl/timeseries.csv")).unwrap();
    let b = std::fs::read(runs[0].join("timeseries.csv")).unwrap();
    assert!(a.len() > 200, "a time series with rows");
    assert!(a == b, "run and sweep wrote different time series");
    // The native adapter on the common job from the same state.
    let sp = out.join("prepare/state.csv");
    let st = wetcell::files::state::read(&sp).unwrap();
    let c = wetcell::cell::shearcell::read_case(&st, &sp).unwrap();
    let job = wetcell::run::job(&c, &st, wetcell::codes::Laws::Profile, 0.0, 0.02).unwrap();
    let o = wetcell_adapters::run_job(&wetcell::codes::native::Native { threads: 2 }, &job, None)
        .unwrap();
    let tab = o.outputs.torques.unwrap();
    let ts = wetcell::cell::shearcell::read_timeseries(&out.join("vb-0nl/timeseries.csv")).unwrap();
    // The run's series has its t = 0 row too.
    assert_eq!(ts.t.len(), tab.t.len() + 1);
    let scale = ts.torque_full.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(scale > 0.0);
    let mut worst = 0.0f64;
    for (k, row) in tab.values.iter().enumerate() {
        assert_eq!(ts.t[k + 1], tab.t[k]);
        worst = worst.max((ts.torque_full[k + 1] - (-row[0] + row[1])).abs() / scale);
    }
    eprintln!(
        "native job against the run: largest torque difference {worst:e} of the largest torque"
    );
    // Same configuration, same state, same sums: the same bits (measured:
    // 0 difference on the tiny 360 degree cell).
    assert_eq!(worst, 0.0, "{worst:e}");
}

/// `wetcell run --profile crosscode-smoke --code native,liggghts,yade,lammps`
/// from a prepared state: every code and native's twins of YADE's and
/// LAMMPS' laws run through the one runner into the common tables, each
/// summary names its code and laws, the externals keep their own files in
/// `work/`, and the table lists all six.
#[test]
#[ignore = "needs LIGGGHTS, YADE and LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn run_with_every_code_writes_each_run_through_the_common_tables() {
    crate::crosscode::installed(wetcell_adapters::liggghts::Liggghts::default());
    crate::crosscode::installed(wetcell_adapters::yade::Yade::default());
    crate::crosscode::installed(wetcell_adapters::lammps::Lammps::default());
    let (_, st) = crate::crosscode::crosscode_smoke();
    let d = tempfile::tempdir().unwrap();
    let sp = d.path().join("state.csv");
    wetcell::files::state::write(&sp, st).unwrap();
    let out = d.path().join("out");
    let o = wetcell(&[
        "run",
        "--profile",
        "crosscode-smoke",
        "--code",
        "native,liggghts,yade,lammps",
        "--vb",
        "0nl",
        "--duration",
        "0.105",
        "--state",
        sp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    for (dir, code, laws) in [
        ("native-vb-0nl", "native", "profile"),
        ("native-yadelaws-vb-0nl", "native", "yade"),
        ("native-lammpslaws-vb-0nl", "native", "lammps"),
        ("liggghts-vb-0nl", "liggghts", "profile"),
        ("yade-vb-0nl", "yade", "yade"),
        ("lammps-vb-0nl", "lammps", "lammps"),
    ] {
        let p = out.join(dir);
        let s =
            wetcell::orchestrate::store::read_summary(&p).unwrap_or_else(|e| panic!("{e:#}\n{t}"));
        assert_eq!(
            (s.code.as_str(), s.laws.as_deref()),
            (code, Some(laws)),
            "{dir}"
        );
        assert!(
            s.torque_mean_nm.is_finite() && s.torque_mean_nm > 0.0,
            "{dir}: {s:?}"
        );
        // 0.105 s (21 torque rows: the report's MSER-5 window needs 20):
        // the last row is the last whole output interval (369 steps of
        // dt = 1.35e-5 s) before the end.
        assert!(
            (0.1..=0.105 + 1.4e-5).contains(&s.simulated_s),
            "{dir}: {s:?}"
        );
        if code == "native" {
            // One version line for the native engine, run or job.
            let v = format!("(physics {})", wetcell::PHYSICS_VERSION);
            assert!(s.code_version.contains(&v), "{dir}: {s:?}");
        }
        assert!(s.samples >= 3, "{dir}: {s:?}");
        assert!(p.join("timeseries.csv").exists(), "{dir}");
        assert_eq!(
            p.join("work").exists(),
            code != "native" || laws != "profile",
            "{dir}"
        );
        let row = t
            .lines()
            .filter(|l| {
                let w: Vec<&str> = l.split_whitespace().collect();
                w.len() == 8 && w[0] == "0" && w[1] == code && w[2] == laws
            })
            .count();
        assert_eq!(row, 1, "{dir}: one table row\n{t}");
    }
    // The report reads the six runs (not the codes' work folders) with the
    // laws from their summaries, and compares each peer with its twin.
    let rep = d.path().join("report");
    let o = wetcell(&[
        "report",
        out.to_str().unwrap(),
        "--out",
        rep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let r: wetcell::report::Report =
        wetcell::json::from_str(&std::fs::read_to_string(rep.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        r.runs.len(),
        6,
        "{:?}",
        r.runs.iter().map(|x| &x.dir).collect::<Vec<_>>()
    );
    assert_eq!(r.code_comparisons.len(), 3, "{:?}", r.code_comparisons);
}

/// Codes are an enum on the command line: an unknown name is refused before
/// anything runs, naming the flag and the known codes (exit 2), in every
/// command that takes codes.
#[test]
fn an_unknown_code_is_refused_naming_the_flag_and_the_known_codes() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    for (cmd, flag) in [
        ("run", "--code"),
        ("reproduce", "--code"),
        ("sweep", "--codes"),
    ] {
        let mut args = vec![cmd, "--profile", "smoke", flag, "native,ligghts"];
        let o_dir = out.to_str().unwrap();
        if cmd == "sweep" {
            args.extend(["--store", o_dir]);
        } else {
            args.extend(["--out", o_dir]);
        }
        let o = wetcell(&args);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {t}");
        assert!(t.contains(flag) && t.contains("ligghts"), "{cmd}: {t}");
        assert!(t.contains("native, liggghts, yade, lammps"), "{cmd}: {t}");
        assert!(!out.exists(), "{cmd}: nothing written");
    }
    // The bench and micro take codes the same way (micro also `all`), and
    // the sweep's executor is one of two.
    for (args, known) in [
        (
            vec!["bench", "--codes", "native,ligghts", "--dir"],
            "native, liggghts, yade, lammps",
        ),
        (
            vec!["micro", "--code", "ligghts", "--out"],
            "native, liggghts, yade, lammps, all",
        ),
        (
            vec![
                "sweep",
                "--profile",
                "smoke",
                "--executor",
                "slrum",
                "--store",
            ],
            "local, slurm",
        ),
    ] {
        let mut args = args;
        args.push(out.to_str().unwrap());
        let o = wetcell(&args);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {t}");
        assert!(t.contains(known), "{args:?}: {t}");
        assert!(!out.exists(), "{args:?}: nothing written");
    }
}
