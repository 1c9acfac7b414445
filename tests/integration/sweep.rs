//! The run store and `wetcell sweep`: killed and restarted, it finishes with
//! every finished run kept and nothing counted twice; failed runs (a full
//! disk, a failing external code, a cancelled Slurm task) are reported with
//! their reason and only they are retried; Slurm job arrays on the real
//! one-node cluster that the test command starts (`scripts/slurm.sh up`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use wetcell::cell::shearcell::ShearSummary;
use wetcell::orchestrate::campaign::Summary as CampaignSummary;
use wetcell::orchestrate::store::{RunSpec, Status};

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_wetcell")
}

fn tiny() -> String {
    crate::root()
        .join("tests/data/tiny-cell.toml")
        .display()
        .to_string()
}

fn sweep_args(store: &Path, vb: &str, duration: &str) -> Vec<String> {
    [
        "sweep",
        "--profile",
        &tiny(),
        "--vb",
        vb,
        "--duration",
        duration,
        "--store",
        &store.display().to_string(),
        "--progress-every",
        "1",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn run(args: &[String]) -> Output {
    Command::new(exe()).args(args).output().unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// (key, state column) of each row of `wetcell store ls`.
fn ls(store: &Path) -> Vec<(String, String)> {
    let o = run(&[
        "store".into(),
        "ls".into(),
        "--store".into(),
        store.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .skip(1)
        .map(|l| {
            let key = l.split_whitespace().next().unwrap().to_string();
            let state = l.split("  ").last().unwrap().trim().to_string();
            (key, state)
        })
        .collect()
}

/// Run folders of the store: key -> run directory.
fn run_dirs(store: &Path) -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(store.join("runs")).unwrap() {
        let e = e.unwrap();
        let key = e.file_name().to_string_lossy().to_string();
        let sub = std::fs::read_dir(e.path())
            .unwrap()
            .map(|x| x.unwrap().path())
            .find(|p| p.join("timeseries.csv").exists() || p.join("summary.json").exists());
        if let Some(d) = sub {
            out.push((key, d));
        }
    }
    out.sort();
    out
}

fn attempts(store: &Path, key: &str) -> u64 {
    let s: Status = crate::read_typed(&store.join("runs").join(key).join("status.json"));
    u64::from(s.attempts)
}

/// A pseudo-random number in [0, 1) from the clock, printed so that a
/// failure can be reproduced by hand.
fn clock_fraction(label: &str) -> f64 {
    let n = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos();
    let x = (n as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
    let f = x as f64 / (1u64 << 53) as f64;
    eprintln!("{label}: random fraction {f:.4}");
    f
}

#[test]
fn sweep_killed_twice_at_random_points_finishes_with_every_run_kept_and_nothing_counted_twice() {
    let base = tempfile::tempdir().unwrap();
    let (reference, killed) = (base.path().join("reference"), base.path().join("killed"));
    let vb = "0nl,20nl,200nl";
    // The uninterrupted sweep.
    let o = run(&sweep_args(&reference, vb, "1.0"));
    assert!(o.status.success(), "{}", text(&o));
    let t_full = {
        let t0 = Instant::now();
        // Its length sets the range of the kill times (prepare included).
        let o = run(&sweep_args(&killed.with_extension("timing"), vb, "1.0"));
        assert!(o.status.success(), "{}", text(&o));
        t0.elapsed().as_secs_f64()
    };
    // Killed twice (SIGKILL: no clean-up), at random points of the sweep.
    for k in 0..2 {
        let mut child = Command::new(exe())
            .args(sweep_args(&killed, vb, "1.0"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // The first start prepares the state and starts every run; the
        // second has less left to do.
        let span = if k == 0 { (0.1, 0.6) } else { (0.05, 0.3) };
        let at = (span.0 + span.1 * clock_fraction(&format!("kill {k}"))) * t_full;
        std::thread::sleep(Duration::from_secs_f64(at));
        let finished_already = child.try_wait().unwrap().is_some();
        child.kill().unwrap();
        child.wait().unwrap();
        eprintln!(
            "kill {k} at {at:.1} s of {t_full:.1} s{}",
            if finished_already {
                " (it had finished)"
            } else {
                ""
            }
        );
    }
    let o = run(&sweep_args(&killed, vb, "1.0"));
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let rows = ls(&killed);
    assert_eq!(rows.len(), 3, "{rows:?}");
    assert!(
        rows.iter()
            .all(|r| r.1 == "done" || r.1.starts_with("done ")),
        "{rows:?}"
    );
    // Every run equals the uninterrupted one: the same keys, the same time
    // series to the bit (no row twice, none missing), the same torque.
    let (a, b) = (run_dirs(&reference), run_dirs(&killed));
    assert_eq!(
        a.iter().map(|x| &x.0).collect::<Vec<_>>(),
        b.iter().map(|x| &x.0).collect::<Vec<_>>()
    );
    for ((key, da), (_, db)) in a.iter().zip(&b) {
        let ta = std::fs::read_to_string(da.join("timeseries.csv")).unwrap();
        let tb = std::fs::read_to_string(db.join("timeseries.csv")).unwrap();
        let times: Vec<f64> = tb
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        assert!(
            times.windows(2).all(|w| w[1] > w[0]),
            "{key}: time column not strictly increasing"
        );
        assert_eq!(
            times.len(),
            ta.lines().count() - 1,
            "{key}: rows of the uninterrupted run"
        );
        assert!(
            ta == tb,
            "{key}: time series differs from the uninterrupted run"
        );
        let sa: ShearSummary = crate::read_typed(&da.join("summary.json"));
        let sb: ShearSummary = crate::read_typed(&db.join("summary.json"));
        assert_eq!(
            sa.torque_mean_nm.to_bits(),
            sb.torque_mean_nm.to_bits(),
            "{key}"
        );
        assert_eq!(sa.steps, sb.steps, "{key}");
    }
    // A fourth start finds nothing to do.
    let o = run(&sweep_args(&killed, vb, "1.0"));
    assert!(text(&o).contains("3 done before, 0 to do"), "{}", text(&o));
}

#[test]
fn sweep_refuses_a_store_locked_by_a_live_process() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(d.path()).unwrap();
    // This test process is alive: its lock is not stale.
    std::fs::write(
        d.path().join("lock"),
        serde_json::to_string(&wetcell::orchestrate::store::LockInfo {
            pid: std::process::id(),
            host: wetcell::host::hostname(),
            since_utc: "2026-12-13T00:00:00Z".into(),
            command: "another sweep".into(),
        })
        .unwrap(),
    )
    .unwrap();
    let o = run(&sweep_args(d.path(), "0nl", "0.01"));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("is locked by pid") && t.contains("another sweep"),
        "{t}"
    );
}

/// Mount a tmpfs of `size` at `at` (root only); None where not allowed.
fn tmpfs(at: &Path, size: &str) -> Option<()> {
    std::fs::create_dir_all(at).unwrap();
    let o = Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
        .arg(at)
        .output()
        .ok()?;
    if !o.status.success() {
        eprintln!(
            "SKIPPED the full-disk test: cannot mount a tmpfs ({}); it needs root",
            String::from_utf8_lossy(&o.stderr).trim()
        );
        return None;
    }
    Some(())
}

struct Unmount(PathBuf);
impl Drop for Unmount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn sweep_on_a_full_disk_reports_the_failed_run_keeps_the_finished_one_and_retries_only_it() {
    let d = tempfile::tempdir().unwrap();
    let store = d.path().join("store");
    if tmpfs(&store, "6m").is_none() {
        return;
    }
    let _guard = Unmount(store.clone());
    // One worker: the first run fits, the second fills the disk.
    let mut args = sweep_args(&store, "0nl,200nl", "0.3");
    args.extend(["--cores".to_string(), "1".to_string()]);
    let o = run(&args);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("No space left on device"), "{t}");
    assert!(t.contains("1 of 2 runs failed"), "{t}");
    let rows = ls(&store);
    let done: Vec<_> = rows.iter().filter(|r| r.1 == "done").collect();
    // Failed, or (when even its status could not be written) interrupted.
    let failed: Vec<_> = rows
        .iter()
        .filter(|r| r.1.starts_with("failed") || r.1.starts_with("interrupted"))
        .collect();
    assert_eq!((done.len(), failed.len()), (1, 1), "{rows:?}");
    // More room, and the same sweep again: only the failed run runs.
    let o = Command::new("mount")
        .args(["-o", "remount,size=64m"])
        .arg(&store)
        .output()
        .unwrap();
    assert!(o.status.success());
    let o = run(&args);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("1 done before, 1 to do"), "{t}");
    assert_eq!(
        attempts(&store, &done[0].0),
        1,
        "the finished run was not redone"
    );
    assert_eq!(attempts(&store, &failed[0].0), 2);
    assert!(ls(&store).iter().all(|r| r.1.starts_with("done")));
}

#[test]
fn sweep_with_a_failing_external_code_reports_it_and_retries_only_that_run() {
    // The real LIGGGHTS behind a wrapper that fails its first run (a crash
    // of the external code in one run of the sweep).
    let d = tempfile::tempdir().unwrap();
    let wrapper = d.path().join("liggghts-flaky");
    let flag = d.path().join("failed-once");
    std::fs::write(
        &wrapper,
        format!(
            "#!/bin/sh\ncase \" $* \" in *\" -h \"*) exec liggghts \"$@\";; esac\nif [ ! -e '{flag}' ]; then touch '{flag}'; echo 'ERROR: simulated crash of LIGGGHTS' >&2; exit 1; fi\nexec liggghts \"$@\"\n",
            flag = flag.display()
        ),
    )
    .unwrap();
    std::process::Command::new("chmod")
        .args(["+x"])
        .arg(&wrapper)
        .status()
        .unwrap();
    let case = d.path().join("tiny360.toml");
    std::fs::write(&case, crate::crosscode::tiny360_text("easo")).unwrap();
    let store = d.path().join("store");
    let args: Vec<String> = [
        "sweep",
        "--profile",
        &case.display().to_string(),
        "--codes",
        "native,liggghts",
        "--vb",
        "20nl",
        "--duration",
        "0.05",
        "--store",
        &store.display().to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let flaky_sweep = || {
        Command::new(exe())
            .args(&args)
            .env("WETCELL_LIGGGHTS", &wrapper)
            .output()
            .unwrap()
    };
    let o = flaky_sweep();
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("1 of 2 runs failed"), "{t}");
    assert!(
        t.contains("simulated crash of LIGGGHTS"),
        "the reason names the code's error: {t}"
    );
    let rows = ls(&store);
    let native = rows
        .iter()
        .find(|r| r.1 == "done")
        .expect("native finished");
    let o = flaky_sweep();
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("1 done before, 1 to do"), "{t}");
    assert_eq!(attempts(&store, &native.0), 1);
    assert!(ls(&store).iter().all(|r| r.1.starts_with("done")));
}

/// LAMMPS in a sweep: at 0 nl it runs with its laws and native runs them
/// too; at 20 nl (no capillary law) both are left out with the reason, and
/// the rest of the sweep runs as before. The report compares native and
/// LAMMPS with the same laws.
#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn sweep_with_lammps_runs_it_dry_beside_its_native_twin_and_skips_wet_volumes() {
    crate::crosscode::installed(wetcell_adapters::lammps::Lammps::default());
    let d = tempfile::tempdir().unwrap();
    let case = d.path().join("tiny360.toml");
    std::fs::write(&case, crate::crosscode::tiny360_text("easo")).unwrap();
    let store = d.path().join("store");
    let args: Vec<String> = [
        "sweep",
        "--profile",
        &case.display().to_string(),
        "--codes",
        "native,lammps",
        "--vb",
        "0nl,20nl",
        "--duration",
        "0.05",
        "--store",
        &store.display().to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let o = run(&args);
    let t = text(&o);
    assert!(
        t.contains("lammps (lammps laws) at 20 nl") && t.contains("no liquid bridge law"),
        "{t}"
    );
    assert!(t.contains("native (lammps laws) at 20 nl"), "{t}");
    let rows = ls(&store);
    assert_eq!(
        rows.len(),
        4,
        "native 0 and 20 nl, native and LAMMPS with LAMMPS' laws at 0 nl: {rows:?}"
    );
    assert!(
        rows.iter().all(|r| r.1.starts_with("done")),
        "{rows:?}\n{t}"
    );
    let listing = String::from_utf8_lossy(
        &run(&[
            "store".into(),
            "ls".into(),
            "--store".into(),
            store.display().to_string(),
        ])
        .stdout,
    )
    .to_string();
    assert_eq!(listing.matches(" lammps ").count(), 3, "{listing}");
    assert!(
        t.contains("native vs lammps") || t.contains("lammps vs native"),
        "{t}"
    );
    // Each run's summary says its laws (the report no longer needs the
    // directory's name for them).
    let mut laws: Vec<String> = run_dirs(&store)
        .iter()
        .map(|(_, d)| {
            let v: ShearSummary = crate::read_typed(&d.join("summary.json"));
            format!("{} {}", v.code, v.laws.expect("the summary says its laws"))
        })
        .collect();
    laws.sort();
    assert_eq!(
        laws,
        [
            "lammps lammps",
            "native lammps",
            "native profile",
            "native profile"
        ]
    );
}

fn slurm_up() -> bool {
    let ok = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    if !ok {
        assert!(
            std::env::var("WETCELL_REQUIRE_SLURM").is_err(),
            "WETCELL_REQUIRE_SLURM is set but no Slurm controller answers (scripts/slurm.sh up)"
        );
        eprintln!("SKIPPED the Slurm test: no Slurm controller (scripts/slurm.sh up starts one; the test command does)");
    }
    ok
}

/// One Slurm test at a time: they share the one cluster's queue, and one
/// asserts on what is in it (regression: the LAMMPS Slurm test's
/// preparation job was in the queue when the cancel test checked that its
/// dry run had submitted nothing).
fn slurm_serial() -> std::sync::MutexGuard<'static, ()> {
    static L: std::sync::Mutex<()> = std::sync::Mutex::new(());
    L.lock().unwrap_or_else(|e| e.into_inner())
}

fn squeue_tasks(name: &str) -> Vec<(String, String)> {
    let o = Command::new("squeue")
        .args(["-h", "-r", "-o", "%i %T", "-n", name])
        .output()
        .unwrap();
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| {
            l.split_once(' ')
                .map(|(a, b)| (a.to_string(), b.to_string()))
        })
        .collect()
}

#[test]
fn slurm_sweep_with_one_task_cancelled_fails_it_and_a_resubmission_completes_the_store() {
    let _one = slurm_serial();
    if !slurm_up() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let store = d.path().join("store");
    let mut args = sweep_args(&store, "0nl,10nl,20nl,200nl", "1.0");
    args.extend(["--executor".to_string(), "slurm".to_string()]);
    // A dry run first: scripts written, nothing submitted (the state is not
    // there yet, so only the preparation script).
    let mut dry = args.clone();
    dry.push("--dry-run".into());
    let o = run(&dry);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("dry run"), "{}", text(&o));
    assert!(squeue_tasks("wetcell-prepare").is_empty());
    // The sweep, with one pending array task cancelled.
    let child = Command::new(exe())
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let name = "wetcell-tiny-cell-native";
    let t0 = Instant::now();
    let mut first_seen: Option<Instant> = None;
    let cancelled = loop {
        let tasks = squeue_tasks(name);
        // A pending task (on 2 cores two of the four wait); on a node with
        // cores enough for all four, a running one a second after they
        // appear.
        if !tasks.is_empty() && first_seen.is_none() {
            first_seen = Some(Instant::now());
        }
        let pick = tasks.iter().filter(|t| t.1 == "PENDING").max().or_else(|| {
            first_seen
                .is_some_and(|s| s.elapsed() > Duration::from_secs(1))
                .then(|| tasks.iter().filter(|t| t.1 == "RUNNING").max())
                .flatten()
        });
        if let Some(t) = pick {
            let st = Command::new("scancel").arg(&t.0).status().unwrap();
            assert!(st.success());
            break t.0.clone();
        }
        assert!(
            t0.elapsed() < Duration::from_secs(180),
            "no pending task of {name} appeared: {tasks:?}"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    let o = child.wait_with_output().unwrap();
    let t = text(&o);
    eprintln!("cancelled {cancelled}\n{t}");
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.contains("submitted 4 runs of native as Slurm job array"),
        "{t}"
    );
    assert!(
        t.contains(&format!("Slurm task {cancelled} ended without a result")),
        "{t}"
    );
    assert!(t.contains("1 of 4 runs failed"), "{t}");
    let rows = ls(&store);
    assert_eq!(rows.iter().filter(|r| r.1 == "done").count(), 3, "{rows:?}");
    // Resubmitted: one task, and the store ends complete.
    let o = run(&args);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("3 done before, 1 to do"), "{t}");
    assert!(
        t.contains("submitted 1 runs of native as Slurm job array"),
        "{t}"
    );
    let rows = ls(&store);
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| r.1.starts_with("done")), "{rows:?}");
    // The tasks really ran under Slurm: their status names the array task.
    for (key, _) in &rows {
        let s = std::fs::read_to_string(store.join("runs").join(key).join("status.json")).unwrap();
        assert!(s.contains("\"state\": \"done\""), "{s}");
    }
    let logs: Vec<_> = std::fs::read_dir(store.join("slurm"))
        .unwrap()
        .flat_map(|b| std::fs::read_dir(b.unwrap().path().join("logs")).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(logs.len() >= 5, "prepare + 3 + 1 task logs: {logs:?}");
}

/// LAMMPS under the Slurm executor: the dry run of a 360 degree cell and
/// native's twin with LAMMPS' laws are submitted as array tasks, run by
/// `store exec` on the node, and end done with their summaries.
#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn slurm_sweep_runs_lammps_beside_native() {
    crate::crosscode::installed(wetcell_adapters::lammps::Lammps::default());
    let _one = slurm_serial();
    if !slurm_up() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let case = d.path().join("tiny360.toml");
    std::fs::write(&case, crate::crosscode::tiny360_text("easo")).unwrap();
    let store = d.path().join("store");
    let args: Vec<String> = [
        "sweep",
        "--profile",
        &case.display().to_string(),
        "--codes",
        "native,lammps",
        "--vb",
        "0nl",
        "--duration",
        "0.05",
        "--store",
        &store.display().to_string(),
        "--executor",
        "slurm",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let o = run(&args);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("as Slurm job array"), "{t}");
    let rows = ls(&store);
    assert_eq!(
        rows.len(),
        3,
        "native profile, native and LAMMPS with LAMMPS' laws: {rows:?}"
    );
    assert!(
        rows.iter().all(|r| r.1.starts_with("done")),
        "{rows:?}\n{t}"
    );
    let codes: Vec<String> = run_dirs(&store)
        .iter()
        .map(|(_, d)| {
            let s = wetcell::orchestrate::store::read_summary(d).unwrap();
            assert!(s.torque_mean_nm.is_finite(), "{s:?}");
            format!("{} {}", s.code, s.laws.unwrap_or_default())
        })
        .collect();
    assert!(codes.contains(&"lammps lammps".to_string()), "{codes:?}");
    // The LAMMPS task ran under Slurm: its task log is there.
    let logs: Vec<_> = std::fs::read_dir(store.join("slurm"))
        .unwrap()
        .flat_map(|b| std::fs::read_dir(b.unwrap().path().join("logs")).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(logs.len() >= 3, "prepare and task logs: {logs:?}");
}

#[test]
fn nightly_records_each_night_once_and_fails_when_the_newest_night_leaves_its_band() {
    let d = tempfile::tempdir().unwrap();
    let (store, history) = (d.path().join("store"), d.path().join("history"));
    let night = |n: &str| {
        let mut a = sweep_args(&store, "0nl,20nl,200nl", "0.3");
        a[0] = "nightly".into();
        a.extend([
            "--history".to_string(),
            history.display().to_string(),
            "--night".to_string(),
            n.to_string(),
        ]);
        run(&a)
    };
    for n in ["n1", "n2", "n3", "n4"] {
        let o = night(n);
        assert!(o.status.success(), "{}", text(&o));
    }
    let path = history.join("history.csv");
    let rows = |p: &Path| wetcell::orchestrate::history::read(p).unwrap();
    let all = rows(&path);
    let per_night = all.iter().filter(|r| r.night == "n1").count();
    assert!(
        per_night >= 7,
        "torques at 3 volumes and 4 coefficients: {all:?}"
    );
    assert_eq!(all.len(), 4 * per_night);
    // The same night again replaces its rows.
    let o = night("n4");
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        rows(&path).len(),
        4 * per_night,
        "a night is never counted twice"
    );
    // The report has the trend figures, the history folder too.
    let md = std::fs::read_to_string(store.join("report/report.md")).unwrap();
    assert!(md.contains("figures/trend_native_profile_T0.svg"), "{md}");
    assert!(history.join("trend/trend_native_profile_T0.svg").exists());
    // Earlier nights with another T0 (and a spread): the newest night now
    // lies outside their band, and the gate says which coefficient drifted.
    let mut changed = rows(&path);
    for (k, r) in changed.iter_mut().enumerate() {
        if r.quantity == "native/profile/T0" {
            r.value = r.value * 3.0 + 1e-9 * k as f64;
        }
    }
    wetcell::orchestrate::history::write(&path, &changed).unwrap();
    let o = night("n5");
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(
        t.contains("FAIL history.tiny-cell: drift over nights: native/profile/T0 night n5"),
        "{t}"
    );
}

/// LAMMPS' dry runs join the nightly history: its torque with its laws,
/// native's twin, and the native/LAMMPS ratio, one row each per night.
#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn nightly_history_carries_lammps_dry_runs_and_the_native_lammps_ratio() {
    crate::crosscode::installed(wetcell_adapters::lammps::Lammps::default());
    let d = tempfile::tempdir().unwrap();
    let case = d.path().join("tiny360.toml");
    std::fs::write(&case, crate::crosscode::tiny360_text("easo")).unwrap();
    let (store, history) = (d.path().join("store"), d.path().join("history"));
    for n in ["n1", "n2"] {
        let args: Vec<String> = [
            "nightly",
            "--profile",
            &case.display().to_string(),
            "--codes",
            "native,lammps",
            "--vb",
            "0nl",
            "--duration",
            "0.05",
            "--store",
            &store.display().to_string(),
            "--history",
            &history.display().to_string(),
            "--night",
            n,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let o = run(&args);
        // Exit 0, or 1 when a verdict of these 0.05 s runs differs; never 2.
        assert_ne!(o.status.code(), Some(2), "{}", text(&o));
    }
    let rows = wetcell::orchestrate::history::read(&history.join("history.csv")).unwrap();
    for q in ["lammps/lammps/0nl/torque_nm", "native/lammps/0nl/torque_nm"] {
        assert_eq!(
            rows.iter().filter(|r| r.quantity == q).count(),
            2,
            "{q} once per night: {rows:?}"
        );
    }
    assert!(
        rows.iter()
            .any(|r| r.quantity.starts_with("codes/") && r.quantity.contains("lammps")),
        "{rows:?}"
    );
}

fn campaign_args(store: &Path) -> Vec<String> {
    campaign_args_at(store, "0.1", "0.05")
}

fn campaign_args_at(store: &Path, precision: &str, pre_precision: &str) -> Vec<String> {
    let mut a: Vec<String> = [
        "campaign",
        "--profile",
        &tiny(),
        "--store",
        &store.display().to_string(),
        "--vb",
        "0nl,14nl,200nl",
        "--direct",
        "200nl",
        "--precision",
        "0.1",
        "--min-n-eff",
        "5",
        "--max-duration",
        "0.3",
        "--checkpoint-every",
        "0.05",
        "--progress-every",
        "0.5",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let at = a.iter().position(|x| x == "--precision").unwrap();
    a[at + 1] = precision.to_string();
    a.extend(["--pre-precision".to_string(), pre_precision.to_string()]);
    a
}

/// Regression: `campaign --status` on a store whose branches are not added
/// yet (their pre-shear still running; here an empty store) wrote its
/// results, then failed reading the branches' status ("cannot read
/// .../status.json"). It lists them as not done and exits 0.
#[test]
fn campaign_status_before_its_branches_are_in_the_store_succeeds() {
    let d = tempfile::tempdir().unwrap();
    let store = d.path().join("store");
    let out = d.path().join("out");
    let mut a = campaign_args(&store);
    a.extend(["--status".into(), "--out".into(), out.display().to_string()]);
    let o = run(&a);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(!t.contains("status.json"), "{t}");
    assert!(t.contains("no report yet"), "{t}");
    assert!(out.join("campaign.json").exists() && out.join("campaign.md").exists());
}

#[test]
fn campaign_tightened_later_continues_its_runs_bit_for_bit() {
    let base = tempfile::tempdir().unwrap();
    let (direct, staged) = (base.path().join("direct"), base.path().join("staged"));
    // One campaign at 3 %; another first at 30 %, then asked for 3 %
    // (the pre-shear at 30 % in both).
    let o = run(&campaign_args_at(&direct, "0.03", "0.3"));
    assert!(o.status.success(), "{}", text(&o));
    let o = run(&campaign_args_at(&staged, "0.3", "0.3"));
    assert!(o.status.success(), "{}", text(&o));
    let loose: Vec<(String, f64)> = ls(&staged)
        .iter()
        .map(|(k, _)| {
            let c = spec_json(&staged, k);
            (k.clone(), c.until_steady.expect("a goal").precision)
        })
        .collect();
    let rows_of = |dirs: &[(String, PathBuf)]| -> Vec<usize> {
        dirs.iter()
            .map(|(_, d)| {
                std::fs::read_to_string(d.join("timeseries.csv"))
                    .unwrap()
                    .lines()
                    .count()
            })
            .collect()
    };
    let rows_loose = rows_of(&run_dirs(&staged));
    let o = run(&campaign_args_at(&staged, "0.03", "0.3"));
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    // The same keys: the goal is not part of them; every run's spec now
    // holds the new goal, the pre-shear's its own.
    assert_eq!(
        ls(&direct).iter().map(|x| &x.0).collect::<Vec<_>>(),
        ls(&staged).iter().map(|x| &x.0).collect::<Vec<_>>()
    );
    for (k, p) in &loose {
        assert!(*p == 0.3, "{k}: first stage asked {p}");
    }
    let (a, b) = (run_dirs(&direct), run_dirs(&staged));
    let rows_tight = rows_of(&b);
    assert!(
        rows_loose.iter().zip(&rows_tight).any(|(l, t)| t > l),
        "the second stage continued no run: {rows_loose:?} -> {rows_tight:?}"
    );
    for ((key, da), (_, db)) in a.iter().zip(&b) {
        for f in ["timeseries.csv", "checkpoint.bin"] {
            assert!(
                std::fs::read(da.join(f)).unwrap() == std::fs::read(db.join(f)).unwrap(),
                "{key}: {f} differs from the campaign asked for 3 % at once"
            );
        }
    }
}

#[test]
fn campaign_killed_and_started_again_ends_with_the_bits_of_an_uninterrupted_one() {
    let base = tempfile::tempdir().unwrap();
    let (reference, killed) = (base.path().join("reference"), base.path().join("killed"));
    let t0 = Instant::now();
    let o = run(&campaign_args(&reference));
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let t_full = t0.elapsed().as_secs_f64();
    // The plan: a pre-shear, three branches (0 nl continues the pre-shear),
    // a direct run; every key holds the physics version, not the commit.
    assert!(out.contains("pre-shear ["), "{out}");
    assert!(out.contains("3 branched volumes, 1 direct runs"), "{out}");
    assert!(out.contains("campaign `tiny-cell`: "), "{out}");
    let rows = ls(&reference);
    assert_eq!(rows.len(), 5, "{rows:?}");
    for (key, _) in &rows {
        assert_eq!(
            spec_json(&reference, key).wetcell,
            format!("physics {}", wetcell::PHYSICS_VERSION),
            "{key}"
        );
    }
    let summary: CampaignSummary = crate::read_typed(&reference.join("campaign/campaign.json"));
    let runs = &summary.runs;
    assert_eq!(runs.len(), 5);
    for r in runs {
        assert_eq!(r.state, "done", "{r:?}");
        assert!(r.check.as_ref().expect("a check").steady, "{r:?}");
    }
    // The branches start where the pre-shear ended.
    let pre_end = runs[0].simulated_s;
    for r in runs.iter().filter(|r| r.role == "branch") {
        assert!((r.start_s - pre_end).abs() < 1e-9, "{r:?}");
    }
    assert_eq!(summary.cost.len(), 3);
    assert!(reference.join("campaign/campaign.md").exists());
    assert!(reference
        .join("campaign/timeseries/branch-200nl.csv")
        .exists());
    // Killed (SIGKILL) twice at random points, then started again.
    killed_twice_then_run(
        &campaign_args(&killed),
        (0.15, 0.5),
        t_full,
        "campaign kill",
    );
    same_runs(&reference, &killed, &["timeseries.csv", "checkpoint.bin"]);
}

/// Start `wetcell args` twice and kill it (SIGKILL: no clean-up) at random
/// points, each at (from + span u) of `t_full` seconds, u uniform in [0,
/// 1); then run it to its end.
fn killed_twice_then_run(args: &[String], (from, span): (f64, f64), t_full: f64, label: &str) {
    for k in 0..2 {
        let mut child = Command::new(exe())
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let at = (from + span * clock_fraction(&format!("{label} {k}"))) * t_full;
        std::thread::sleep(Duration::from_secs_f64(at));
        child.kill().unwrap();
        child.wait().unwrap();
    }
    let o = run(args);
    assert!(o.status.success(), "{}", text(&o));
}

/// Two stores hold the same runs, whose `files` are the same bit for bit.
fn same_runs(reference: &Path, other: &Path, files: &[&str]) {
    let (a, b) = (run_dirs(reference), run_dirs(other));
    assert_eq!(
        a.iter().map(|x| &x.0).collect::<Vec<_>>(),
        b.iter().map(|x| &x.0).collect::<Vec<_>>()
    );
    for ((key, da), (_, db)) in a.iter().zip(&b) {
        for f in files {
            assert!(
                std::fs::read(da.join(f)).unwrap() == std::fs::read(db.join(f)).unwrap(),
                "{key}: {f} differs from the uninterrupted campaign"
            );
        }
    }
}

/// Two stores of one campaign whose pre-shears stop at different times
/// (another `--min-n-eff`): the pre-shears share their key (the goal is
/// not in it), and the branches used to as well, although they start from
/// different points (session 12's pre-shear ran to 10 s under session 11's
/// key, whose 200 nl branch had started at 9 s).
#[test]
fn branch_key_holds_its_branch_point() {
    let base = tempfile::tempdir().unwrap();
    let args = |store: &Path, n_eff: &str| {
        let mut a = branch_set_args(store, "0nl,200nl", &[]);
        let at = a.iter().position(|x| x == "--min-n-eff").unwrap();
        a[at + 1] = n_eff.to_string();
        a
    };
    let (sa, sb) = (base.path().join("a"), base.path().join("b"));
    for (s, n) in [(&sa, "5"), (&sb, "12")] {
        let o = run(&args(s, n));
        assert!(o.status.success(), "{}", text(&o));
    }
    let campaign =
        |s: &Path| -> CampaignSummary { crate::read_typed(&s.join("campaign/campaign.json")) };
    let (ca, cb) = (campaign(&sa), campaign(&sb));
    let role = |c: &CampaignSummary, r: &str, v: f64| {
        c.runs
            .iter()
            .find(|x| x.role == r && x.volume_nl == v)
            .unwrap()
            .clone()
    };
    let (pa, pb) = (role(&ca, "pre-shear", 0.0), role(&cb, "pre-shear", 0.0));
    assert_eq!(pa.key, pb.key);
    assert_ne!(pa.simulated_s, pb.simulated_s, "{pa:?} {pb:?}");
    let (ba, bb) = (role(&ca, "branch", 200.0), role(&cb, "branch", 200.0));
    assert_ne!(ba.key, bb.key, "two branch points, one key");
    // Each branch's spec holds the step it starts from: its parent's end.
    for (s, b, p) in [(&sa, &ba, &pa), (&sb, &bb, &pb)] {
        let spec = spec_json(s, &b.key);
        let dt = p.simulated_s / spec.parent_step.expect("a branch's parent step") as f64;
        assert!((b.start_s - p.simulated_s).abs() < 1e-12, "{b:?} {p:?}");
        assert!(dt > 0.0 && dt < 1e-3, "{spec:?}");
    }
}

/// A store written before branch keys held the branch point: the next
/// campaign moves its branches to their keys of today and runs nothing
/// again.
#[test]
fn store_of_branches_keyed_without_their_point_is_moved_to_todays_keys() {
    let base = tempfile::tempdir().unwrap();
    let store = base.path().join("s");
    let args = branch_set_args(&store, "0nl,200nl", &[]);
    let o = run(&args);
    assert!(o.status.success(), "{}", text(&o));
    let today: Vec<String> = ls(&store).into_iter().map(|x| x.0).collect();
    let dirs = run_dirs(&store);
    let series: Vec<Vec<u8>> = dirs
        .iter()
        .map(|(_, d)| std::fs::read(d.join("timeseries.csv")).unwrap())
        .collect();
    // Write the branches back as an older wetcell did.
    let mut old_keys = Vec::new();
    for k in &today {
        let path = store.join("runs").join(k).join("spec.json");
        let mut spec: wetcell::orchestrate::store::RunSpec =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        if spec.parent_step.take().is_none() {
            continue;
        }
        std::fs::write(&path, serde_json::to_string_pretty(&spec).unwrap()).unwrap();
        let old = spec.key();
        std::fs::rename(store.join("runs").join(k), store.join("runs").join(&old)).unwrap();
        old_keys.push(old);
    }
    assert_eq!(old_keys.len(), 2, "{today:?}");
    let o = run(&args);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    for k in &old_keys {
        assert!(
            out.contains(&format!("run {k} moved to ")),
            "{k} not moved: {out}"
        );
    }
    assert_eq!(
        ls(&store).into_iter().map(|x| x.0).collect::<Vec<_>>(),
        today
    );
    let again: Vec<Vec<u8>> = run_dirs(&store)
        .iter()
        .map(|(_, d)| std::fs::read(d.join("timeseries.csv")).unwrap())
        .collect();
    assert!(again == series, "a moved run was run again");
}

/// The committed base campaign pooled: the dry sample is the pre-shear and
/// its 0 nl continuation as one trajectory (its mean is that of both files'
/// rows over the window), b' is b / (1 + theta/2), and the verdicts carry
/// their cost.
#[test]
fn pool_of_a_campaign_joins_the_pre_shear_and_its_dry_continuation() {
    let out = tempfile::tempdir().unwrap();
    let base = crate::root().join("reports/paper-settings/base");
    // Given twice, the second copy's runs are the first's: they enter once.
    let o = run(&[
        "pool".into(),
        "--campaign".into(),
        format!("base={}", base.join("campaign.json").display()),
        "--campaign".into(),
        format!("again={}", base.join("campaign.json").display()),
        "--out".into(),
        out.path().display().to_string(),
    ]);
    let text_out = text(&o);
    assert!(o.status.success(), "{text_out}");
    let p: wetcell::analysis::pool::Pool =
        wetcell::json::from_str(&std::fs::read_to_string(out.path().join("pool.json")).unwrap())
            .unwrap();
    assert_eq!(p.samples.len(), 6, "{:?}", p.samples);
    let dry = p.samples.iter().find(|s| s.volume_nl == 0.0).unwrap();
    assert_eq!(dry.runs, "pre-shear + branch 0 nl");
    assert!(dry.window_s[0] < 9.0 && dry.window_s[1] > 26.0, "{dry:?}");
    // The mean over the window from the two files, read here by hand.
    let rows = |f: &str| -> Vec<(f64, f64)> {
        let ts =
            wetcell::cell::shearcell::read_timeseries(&base.join("timeseries").join(f)).unwrap();
        ts.t.into_iter().zip(ts.torque_full).collect()
    };
    let pre = rows("pre-shear-0nl.csv");
    let end = pre.last().unwrap().0;
    let all: Vec<(f64, f64)> = pre
        .into_iter()
        .chain(rows("branch-0nl.csv").into_iter().filter(|r| r.0 > end))
        .filter(|r| r.0 >= dry.window_s[0] && r.0 <= dry.window_s[1])
        .collect();
    let mean = all.iter().map(|r| r.1).sum::<f64>() / all.len() as f64;
    assert!(
        (mean - dry.value).abs() <= 1e-12 * mean,
        "{mean} against {}",
        dry.value
    );
    // Every sample is a branch of the one pre-shear: one packing, whose
    // intercept is T0 and whose slope is b.
    let pre_key = &dry.keys[0];
    assert!(
        p.samples.iter().all(|s| &s.packing == pre_key),
        "{:?}",
        p.samples
    );
    assert_eq!(
        (p.packings.intercepts.len(), p.packings.informing_b),
        (1, 1)
    );
    let (b, bp) = (&p.coefficients[1], &p.coefficients[2]);
    assert_eq!((b.name.as_str(), bp.name.as_str()), ("b", "b_prime"));
    // b is the packing's paired slope: its five wet branches, each against
    // the dry trajectory at the same time stamps (the dry mean over the
    // 200 nl branch's window redone here from the two files).
    assert_eq!(p.paired.len(), 1);
    let q = &p.paired[0];
    assert_eq!((q.diffs.len(), q.packing.as_str()), (5, pre_key.as_str()));
    assert_eq!(b.estimate, q.slope);
    assert_eq!(p.slope.packings[0].method, "paired");
    let d200 = q.diffs.iter().find(|d| d.volume_nl == 200.0).unwrap();
    let dry_rows: std::collections::HashMap<i64, f64> = {
        let pre = rows("pre-shear-0nl.csv");
        let end = pre.last().unwrap().0;
        pre.into_iter()
            .chain(rows("branch-0nl.csv").into_iter().filter(|r| r.0 > end))
            .map(|(t, x)| ((t * 1e6).round() as i64, x))
            .collect()
    };
    let same: Vec<(f64, f64)> = rows("branch-200nl.csv")
        .into_iter()
        .filter(|r| r.0 >= d200.window_s[0] && r.0 <= d200.window_s[1])
        .map(|(t, x)| (x, dry_rows[&((t * 1e6).round() as i64)]))
        .collect();
    assert_eq!(same.len(), d200.n);
    let dry_mean = same.iter().map(|r| r.1).sum::<f64>() / same.len() as f64;
    let diff_mean = same.iter().map(|r| r.0 - r.1).sum::<f64>() / same.len() as f64;
    assert!((dry_mean - d200.dry).abs() <= 1e-12 * dry_mean);
    assert!((diff_mean - d200.diff).abs() <= 1e-12 * dry_mean);
    assert!(d200.correlation > 0.3, "{d200:?}");
    // The two figures, linked from pool.md, with the paper's line in each.
    for (f, legend) in [
        ("fig4a_pool.svg", "paper: 0.1248 N m + 33.46 N"),
        ("fig4a_pool_paired.svg", "paper: b = 33.46 N"),
    ] {
        let svg = std::fs::read_to_string(out.path().join(f)).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains(legend), "{f}");
        assert!(text_out.contains(&format!("[{f}]({f})")), "{f} not linked");
    }
    assert_eq!(
        p.coefficients[0].estimate,
        p.packings.intercepts[0].intercept
    );
    assert!((bp.estimate * 1.174_532_925 - b.estimate).abs() < 1e-6 * b.estimate);
    assert!(text_out.contains("| T0 [N m] |"), "{text_out}");
    assert!(
        text_out.contains("Left out, their runs entered already: again pre-shear + branch 0 nl"),
        "{text_out}"
    );
    for c in &p.coefficients {
        if c.comparison.grow_factor.is_some() {
            assert!(c.decide_core_h.unwrap() > p.core_h, "{c:?}");
        }
    }
}

/// A copy of the campaign folder `dir` (its campaign.json and time series)
/// without its report.
fn campaign_without_report(dir: &std::path::Path) -> tempfile::TempDir {
    let copy = tempfile::tempdir().unwrap();
    std::fs::copy(dir.join("campaign.json"), copy.path().join("campaign.json")).unwrap();
    std::fs::create_dir(copy.path().join("timeseries")).unwrap();
    for e in std::fs::read_dir(dir.join("timeseries")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), copy.path().join("timeseries").join(e.file_name())).unwrap();
    }
    copy
}

/// The cohesion pooled from the campaigns' reports: with one packing (the
/// committed base campaign and its report) the model c = c0_i + a V_b^(1/3)
/// is the report's own eq. 6 fit (a weighted line through the same six
/// band fits, its SEs scaled by the same Birge ratio), so c0, a and a'
/// agree with the report's to round-off; mu is the report's mean over the
/// runs; pool.md has every coefficient in one table and links Fig. 2a. A
/// campaign without a report says so, and a pool without cohesion leaves
/// no earlier pool_cohesion.json behind.
#[test]
fn pool_of_two_packings_takes_the_random_effects_slopes_and_lists_the_inverse_variance_ones() {
    // Seeds 4 and 6 as committed: two packings, each with its paired slope
    // (b) and its report (a). The verdicts' b and a are the packings'
    // slopes combined by `random_effects`; the inverse-variance means stand
    // beside them in the table of every coefficient.
    let out = tempfile::tempdir().unwrap();
    let dir = crate::root().join("reports/paper-verdict");
    let mut a: Vec<String> = vec!["pool".into()];
    for s in ["seed4", "seed6"] {
        a.push("--campaign".into());
        a.push(format!(
            "{s}={}",
            dir.join(s).join("campaign.json").display()
        ));
    }
    a.extend(["--out".into(), out.path().display().to_string()]);
    let o = run(&a);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    let md = std::fs::read_to_string(out.path().join("pool.md")).unwrap();
    let every = &md[md
        .find("# Every coefficient")
        .expect("the table of every coefficient")..];
    for (file, row) in [("pool.json", "b"), ("pool_cohesion.json", "a")] {
        let p: wetcell::analysis::pool::Pool =
            wetcell::json::from_str(&std::fs::read_to_string(out.path().join(file)).unwrap())
                .unwrap();
        assert_eq!(p.slope.packings.len(), 2, "{file}");
        let want = wetcell::analysis::pool::random_effects(
            &p.slope
                .packings
                .iter()
                .map(|q| (q.slope, q.se))
                .collect::<Vec<_>>(),
        )
        .unwrap();
        // The verdicts' slope is the random-effects mean; the
        // inverse-variance one is listed beside it.
        let re = &p.coefficients[1];
        assert_eq!((re.estimate, re.se, re.dof), (want.slope, want.se, 1.0));
        let iv = p.slope_inverse_variance.as_ref().expect(file);
        assert_eq!((iv.estimate, iv.se), (p.slope.slope, p.slope.se));
        for (c, name) in [
            (re, row.to_string()),
            (iv, format!("{row}, inverse variance")),
        ] {
            let line = format!("| {name} [{}] | {:.5} |", c.unit, c.estimate);
            assert!(every.contains(&line), "{line} not in\n{every}");
        }
    }
}

#[test]
fn pool_fits_the_cohesion_of_the_campaigns_reports_as_their_own_fit_does() {
    let out = tempfile::tempdir().unwrap();
    let base = crate::root().join("reports/paper-settings/base");
    let seed2 = crate::root().join("reports/paper-verdict/seed2/campaign.json");
    let pool = |campaigns: &[String]| {
        let mut a: Vec<String> = vec!["pool".into()];
        for c in campaigns {
            a.push("--campaign".into());
            a.push(c.clone());
        }
        a.push("--out".into());
        a.push(out.path().display().to_string());
        run(&a)
    };
    let o = pool(&[
        format!("base={}", base.join("campaign.json").display()),
        format!("seed2={}", seed2.display()),
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    let pc: wetcell::analysis::pool::Pool = wetcell::json::from_str(
        &std::fs::read_to_string(out.path().join("pool_cohesion.json")).unwrap(),
    )
    .unwrap();
    let r: wetcell::report::Report = wetcell::json::from_str(
        &std::fs::read_to_string(base.join("report/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(pc.quantity.coefficients[1], "a");
    assert_eq!(pc.samples.len(), r.runs.len());
    let law = r.laws[0].c_vs_vb.as_ref().unwrap();
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs().max(1e-9);
    let (c0, a, ap) = (
        &pc.coefficients[0],
        &pc.coefficients[1],
        &pc.coefficients[2],
    );
    assert!(
        close(c0.estimate, law.intercept),
        "{} {}",
        c0.estimate,
        law.intercept
    );
    assert!(
        close(c0.se, law.se_intercept),
        "{} {}",
        c0.se,
        law.se_intercept
    );
    assert!(close(a.estimate, law.slope), "{} {}", a.estimate, law.slope);
    assert!(close(a.se, law.se_slope), "{} {}", a.se, law.se_slope);
    let law_p = r.laws[0].c_vs_sc.as_ref().unwrap();
    assert!(
        close(ap.estimate, law_p.slope),
        "{} {}",
        ap.estimate,
        law_p.slope
    );
    let (mu, se_mu, _) = r.laws[0].mu.unwrap();
    assert!(t.contains(&format!("{mu:.4} +- {se_mu:.4}")), "{t}");
    // c' of eq. 12 over the pooled runs is the report's own fit where the
    // pool holds one campaign's runs.
    let (cp, se_cp) = r.laws[0].c_prime.unwrap();
    assert!(
        t.contains(&format!(
            "{cp:.4} +- {se_cp:.4} on {} dof",
            r.runs.len() - 1
        )),
        "c' {cp} +- {se_cp} not in {t}"
    );
    assert!(t.contains("| c_prime [1] |"), "{t}");
    let fig5 = std::fs::read_to_string(out.path().join("fig5_pool.svg")).unwrap();
    assert!(
        fig5.contains(&format!("pooled c&apos; = {}", wetcell::units::sig4(cp))),
        "{fig5}"
    );
    assert!(t.contains("seed2: no report"), "{t}");
    assert!(t.contains("# Every coefficient against the paper"), "{t}");
    for row in [
        "| T0 [N m] |",
        "| b [N] |",
        "| c0 [Pa] |",
        "| a [Pa/m] |",
        "| a_prime [Pa/m] |",
        "| mu [1] |",
    ] {
        assert!(t.contains(row), "{row} missing: {t}");
    }
    // c* with one mu for every run: each run's c moved along its own line
    // to the mean mu (the report's), c + (mu - mu*) P_avg, redone here.
    let cs: wetcell::analysis::pool::Pool = wetcell::json::from_str(
        &std::fs::read_to_string(out.path().join("pool_cohesion_common_mu.json")).unwrap(),
    )
    .unwrap();
    for (smp, run) in cs.samples.iter().zip(&r.runs) {
        let b = run.band.as_ref().unwrap();
        let want = b.c_pa + (b.mu - mu) * b.p_avg_pa;
        assert!(close(smp.value, want), "{} {want}", smp.value);
    }
    assert!(t.contains("| a [Pa/m], common mu |"), "{t}");
    let svg = std::fs::read_to_string(out.path().join("fig2a_pool.svg")).unwrap();
    assert!(svg.contains("paper: 1.045 Pa + 11790 Pa/m"), "{svg}");
    assert!(t.contains("[fig2a_pool.svg](fig2a_pool.svg)"), "{t}");
    // The same campaign without its report: no cohesion pool, and the
    // earlier pool_cohesion.json is not left to be read as this one's.
    let bare = campaign_without_report(&base);
    let o = pool(&[format!(
        "bare={}",
        bare.path().join("campaign.json").display()
    )]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(
        t.contains("bare: no report") && t.contains("No cohesion pool"),
        "{t}"
    );
    assert!(!out.path().join("pool_cohesion.json").exists());
    assert!(!out.path().join("pool_cohesion_common_mu.json").exists());
}

/// Regression: a report that also holds the pre-shear (a user's
/// `wetcell report` over every run of a store) had its pre-shear's band fit
/// labelled "branch 0 nl", the label of the dry continuation, since the dry
/// torque sample joins both. Each cohesion sample is labelled by its own run.
#[test]
fn pool_labels_a_reports_pre_shear_band_fit_as_the_pre_shear() {
    let base = crate::root().join("reports/paper-settings/base");
    let copy = campaign_without_report(&base);
    // The report with its dry run given again as the pre-shear's (its
    // directory under the pre-shear's key).
    let c: CampaignSummary = crate::read_typed(&base.join("campaign.json"));
    let pre_key = c
        .runs
        .iter()
        .find(|r| r.role == "pre-shear")
        .unwrap()
        .key
        .clone();
    let mut r: wetcell::report::Report = crate::read_typed(&base.join("report/summary.json"));
    let mut pre = r.runs[0].clone();
    assert_eq!(pre.volume_nl, 0.0);
    pre.dir = format!("/store/runs/{pre_key}/pre-shear-native-vb-0nl-r0").into();
    r.runs.push(pre);
    std::fs::create_dir(copy.path().join("report")).unwrap();
    std::fs::write(
        copy.path().join("report/summary.json"),
        serde_json::to_string(&r).unwrap(),
    )
    .unwrap();
    let out = tempfile::tempdir().unwrap();
    let o = run(&[
        "pool".into(),
        "--campaign".into(),
        format!("base={}", copy.path().join("campaign.json").display()),
        "--out".into(),
        out.path().display().to_string(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let pc: wetcell::analysis::pool::Pool = wetcell::json::from_str(
        &std::fs::read_to_string(out.path().join("pool_cohesion.json")).unwrap(),
    )
    .unwrap();
    let dry: Vec<(&str, &str)> = pc
        .samples
        .iter()
        .filter(|s| s.volume_nl == 0.0)
        .map(|s| (s.runs.as_str(), s.keys[0].as_str()))
        .collect();
    assert_eq!(dry.len(), 2, "{dry:?}");
    assert!(dry.contains(&("pre-shear", pre_key.as_str())), "{dry:?}");
    assert!(dry.iter().any(|d| d.0 == "branch 0 nl"), "{dry:?}");
}

/// Regression: a branch that had written only its header when the campaign
/// was read (seed 2's 200 nl branch, committed so) made the whole pool fail
/// with the plateau rule's "too few samples". It is listed, not steady, with
/// the reason, and the fit goes on without it.
#[test]
fn pool_lists_a_branch_too_short_to_check_instead_of_failing() {
    let out = tempfile::tempdir().unwrap();
    let base = crate::root().join("reports/paper-settings/base/campaign.json");
    let seed2 = crate::root().join("reports/paper-verdict/seed2/campaign.json");
    let o = run(&[
        "pool".into(),
        "--campaign".into(),
        format!("base={}", base.display()),
        "--campaign".into(),
        format!("seed2={}", seed2.display()),
        "--out".into(),
        out.path().display().to_string(),
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    let p: wetcell::analysis::pool::Pool =
        wetcell::json::from_str(&std::fs::read_to_string(out.path().join("pool.json")).unwrap())
            .unwrap();
    let short = p
        .samples
        .iter()
        .find(|s| s.replica == "seed2" && s.volume_nl == 200.0)
        .expect("seed 2's 200 nl branch is listed");
    assert!(!short.steady, "{short:?}");
    assert!(short.runs.contains("no check"), "{short:?}");
    assert!(t.contains("no check"), "{t}");
    assert!(p
        .samples
        .iter()
        .any(|s| s.replica == "seed2" && s.volume_nl == 0.0));
    // Seed 2 is a packing of its own (its dry torque its own intercept),
    // and with no steady wet sample it does not inform b.
    assert_eq!(
        (p.packings.intercepts.len(), p.packings.informing_b),
        (2, 1)
    );
}

#[test]
fn pool_refuses_a_campaign_of_another_cell() {
    let base = tempfile::tempdir().unwrap();
    let store = base.path().join("s");
    let o = run(&branch_set_args(&store, "0nl,200nl", &[]));
    assert!(o.status.success(), "{}", text(&o));
    let o = run(&[
        "pool".into(),
        "--campaign".into(),
        format!("tiny={}", store.join("campaign/campaign.json").display()),
        "--out".into(),
        base.path().join("pool").display().to_string(),
    ]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("--campaign tiny=") && t.contains("not the paper's"),
        "{t}"
    );
    assert!(!base.path().join("pool/pool.md").exists());
}

fn spec_json(store: &Path, key: &str) -> RunSpec {
    crate::read_typed(&store.join("runs").join(key).join("spec.json"))
}

fn branch_set_args(store: &Path, vb: &str, extra: &[&str]) -> Vec<String> {
    let mut a = campaign_args_at(store, "0.3", "0.3");
    let at = a.iter().position(|x| x == "--vb").unwrap();
    a[at + 1] = vb.to_string();
    let at = a.iter().position(|x| x == "--direct").unwrap();
    a.drain(at..at + 2);
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

/// On fewer cores than branches, the campaign's branches take turns (the
/// dry continuation and the wet branch grow together; before, the first ran
/// to its end before the second started), and the turns change no bit of
/// any run. On as many cores as branches none pauses (regression: the first
/// of two branches on two cores paused, the second still in the queue).
#[test]
fn campaign_on_one_core_gives_its_branches_turns_and_the_bits_of_runs_at_once() {
    let base = tempfile::tempdir().unwrap();
    let args = |store: &Path, cores: &str| {
        let mut a = campaign_args_at(store, "0.05", "0.3");
        let at = a.iter().position(|x| x == "--vb").unwrap();
        a[at + 1] = "0nl,200nl".into();
        let at = a.iter().position(|x| x == "--direct").unwrap();
        a.drain(at..at + 2);
        a.extend(["--cores", cores].into_iter().map(String::from));
        a
    };
    let (at_once, in_turns) = (base.path().join("at-once"), base.path().join("turns"));
    let o = run(&args(&at_once, "2"));
    let at_once_log = text(&o);
    assert!(o.status.success(), "{at_once_log}");
    assert!(
        !at_once_log.contains("pause ") && !at_once_log.contains("a turn of"),
        "{at_once_log}"
    );
    let o = run(&args(&in_turns, "1"));
    let log = text(&o);
    assert!(o.status.success(), "{log}");
    let branches: Vec<String> = ls(&in_turns)
        .into_iter()
        .map(|x| x.0)
        .filter(|k| spec_json(&in_turns, k).role.as_deref() == Some("branch"))
        .collect();
    assert_eq!(branches.len(), 2, "{branches:?}");
    // Each branch pauses before the other's end.
    let line_of = |what: &str, key: &str| {
        log.lines()
            .position(|l| l.starts_with(what) && l.contains(&format!("[{key}]")))
    };
    for (k, other) in [(&branches[0], &branches[1]), (&branches[1], &branches[0])] {
        let paused = line_of("pause ", k).unwrap_or_else(|| panic!("{k} never paused:\n{log}"));
        let done = line_of("done ", other).unwrap_or_else(|| panic!("{other} never ended:\n{log}"));
        assert!(paused < done, "{k} paused only after {other} ended:\n{log}");
    }
    for r in ls(&in_turns) {
        assert!(r.1.contains("done"), "{r:?}");
    }
    // Each run's cost is the CPU time of its thread: positive, and at most
    // its wall time (one thread each).
    let c: CampaignSummary = crate::read_typed(&in_turns.join("campaign/campaign.json"));
    for r in &c.runs {
        let (cpu, wall) = (r.cpu_per_sim_s.unwrap_or(f64::NAN), r.wall_per_sim_s);
        assert!(cpu > 0.0 && cpu <= wall * (1.0 + 1e-9), "{r:?}");
    }
    assert!(
        c.cost_basis.contains("CPU s per simulated s"),
        "{}",
        c.cost_basis
    );
    let (a, b) = (run_dirs(&at_once), run_dirs(&in_turns));
    assert_eq!(
        a.iter().map(|x| &x.0).collect::<Vec<_>>(),
        b.iter().map(|x| &x.0).collect::<Vec<_>>()
    );
    for ((key, da), (_, db)) in a.iter().zip(&b) {
        for f in ["timeseries.csv", "checkpoint.bin", "summary.json"] {
            if f == "summary.json" {
                let t = |d: &Path| {
                    let s: ShearSummary = crate::read_typed(&d.join(f));
                    (s.steps, s.torque_mean_nm.to_bits(), s.stopped)
                };
                assert_eq!(t(da), t(db), "{key}");
                continue;
            }
            assert!(
                std::fs::read(da.join(f)).unwrap() == std::fs::read(db.join(f)).unwrap(),
                "{key}: {f} differs from the campaign that ran its branches at once"
            );
        }
    }
}

/// The arguments of a campaign of the tiny cell at `vb` without direct runs.
fn pair_args(store: &Path, vb: &str, precision: &str) -> Vec<String> {
    let mut a = campaign_args_at(store, precision, "0.3");
    let at = a.iter().position(|x| x == "--vb").unwrap();
    a[at + 1] = vb.to_string();
    let at = a.iter().position(|x| x == "--direct").unwrap();
    a.drain(at..at + 2);
    a
}

/// The branches' keys and last time stamps: ((dry key, dry end), (wet
/// key, wet end)), NaN for a branch not in the store.
fn branch_ends(store: &Path) -> ((String, f64), (String, f64)) {
    let (mut dry, mut wet) = ((String::new(), f64::NAN), (String::new(), f64::NAN));
    for (k, d) in run_dirs(store) {
        let spec = spec_json(store, &k);
        if spec.role.as_deref() != Some("branch") {
            continue;
        }
        let csv = std::fs::read_to_string(d.join("timeseries.csv")).unwrap();
        let last: f64 = csv
            .lines()
            .last()
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        if spec.volume_nl == 0.0 {
            dry = (k, last);
        } else {
            wet = (k, last);
        }
    }
    (dry, wet)
}

/// Seed 6 (session 19): its 200 nl branch ran on to 27 s while the dry
/// continuation had stopped at its precision at 20 s, so the paired
/// differences covered only part of the wet window. The dry continuation
/// now runs at least to the end of its finished wet branches: reopened by
/// the same command once a wet branch ends after it (the dry continuation
/// first alone, then the pair), and at once where the wet branch had
/// ended before the command (it was asked for more precision alone).
#[test]
fn campaign_runs_the_dry_continuation_to_the_end_of_its_wet_branches() {
    let base = tempfile::tempdir().unwrap();
    let store = base.path().join("store");
    let args = |vb: &str, precision: &str| pair_args(&store, vb, precision);
    // (dry key, dry end, wet end): the branches' last time stamps.
    let ends = || {
        let ((k, dry), (_, wet)) = branch_ends(&store);
        (k, dry, wet)
    };
    let follows = "the dry continuation goes on to the end of its wet branches";
    let o = run(&args("0nl", "0.3"));
    assert!(o.status.success(), "{}", text(&o));
    let (_, dry0, _) = ends();
    // The pair: the wet branch ends after the dry continuation, which the
    // same command then continues.
    let o = run(&args("0nl,200nl", "0.3"));
    let log = text(&o);
    assert!(o.status.success(), "{log}");
    let (dry_key, dry1, wet1) = ends();
    assert!(
        wet1 > dry0 + 0.01,
        "the case: the wet branch ends at {wet1} s, the dry continuation at {dry0} s"
    );
    assert!(log.contains(follows), "{log}");
    assert!(
        dry1 >= wet1 - 1e-9,
        "the dry continuation ends at {dry1} s, its wet branch at {wet1} s"
    );
    // The wet branch alone, more precise: it goes on past the dry.
    let o = run(&args("200nl", "0.02"));
    assert!(o.status.success(), "{}", text(&o));
    let (_, dry2, wet2) = ends();
    assert_eq!(dry2, dry1);
    assert!(
        wet2 > dry2 + 0.01,
        "the case: the wet branch ends at {wet2} s, the dry continuation at {dry2} s"
    );
    // The pair again: the dry continuation is reopened at once, bound to
    // the wet end.
    let o = run(&args("0nl,200nl", "0.3"));
    let log = text(&o);
    assert!(o.status.success(), "{log}");
    assert!(
        log.contains(&format!(
            "start branch native (profile laws) 0 nl r0 [{dry_key}]"
        )),
        "{log}"
    );
    let (_, dry3, wet3) = ends();
    assert_eq!(wet3, wet2);
    assert!(
        dry3 >= wet3 - 1e-9,
        "the dry continuation ends at {dry3} s, its wet branch at {wet3} s"
    );
    assert_eq!(
        spec_json(&store, &dry_key).until_steady.unwrap().at_least,
        wet3
    );
    for r in ls(&store) {
        assert!(r.1.contains("done"), "{r:?}");
    }
    // Once more: nothing left, nothing reopened.
    let o = run(&args("0nl,200nl", "0.3"));
    let log = text(&o);
    assert!(
        o.status.success() && !log.contains("start ") && !log.contains(follows),
        "{log}"
    );
    assert_eq!(ends().1, dry3);
}

/// Seed 8 (session 20): its 200 nl branch was precise at 10 s, its dry
/// continuation, noisier, needed some 30 s more for its own precision, and
/// the pairs covered only the wet window. The wet branches now run at
/// least to the end of their finished dry continuation too.
#[test]
fn campaign_runs_the_wet_branches_to_the_end_of_their_dry_continuation() {
    let base = tempfile::tempdir().unwrap();
    let store = base.path().join("store");
    let args = |vb: &str, precision: &str| pair_args(&store, vb, precision);
    // The branches' last time stamps: (wet key, dry end, wet end).
    let ends = || {
        let ((_, dry), (k, wet)) = branch_ends(&store);
        (k, dry, wet)
    };
    // The wet branch alone at a loose precision, the dry one alone at a
    // tight one: the dry continuation ends later.
    for (vb, p) in [("200nl", "0.3"), ("0nl", "0.02")] {
        let o = run(&args(vb, p));
        assert!(o.status.success(), "{}", text(&o));
    }
    let (wet_key, dry0, wet0) = ends();
    assert!(
        dry0 > wet0 + 0.01,
        "the case: the dry continuation ends at {dry0} s, the wet branch at {wet0} s"
    );
    // The pair: the wet branch is reopened at once and goes on to the dry
    // end; the dry one keeps its end.
    let o = run(&args("0nl,200nl", "0.3"));
    let log = text(&o);
    assert!(o.status.success(), "{log}");
    assert!(
        log.contains(&format!(
            "start branch native (profile laws) 200 nl r0 [{wet_key}]"
        )),
        "{log}"
    );
    let (_, dry1, wet1) = ends();
    assert_eq!(dry1, dry0);
    assert!(
        wet1 >= dry1 - 1e-9,
        "the wet branch ends at {wet1} s, its dry continuation at {dry1} s"
    );
    assert_eq!(
        spec_json(&store, &wet_key).until_steady.unwrap().at_least,
        dry1
    );
    // Once more: the ends meet, nothing reopened.
    let o = run(&args("0nl,200nl", "0.3"));
    let log = text(&o);
    assert!(o.status.success() && !log.contains("start "), "{log}");
    assert_eq!(ends().2, wet1);
}

/// [`pair_args`] at 0 and 200 nl under the paired rule `--pair-precision
/// precision --pair-yardstick yardstick`, the runs in turns on one core.
fn paired_args(store: &Path, precision: &str, yardstick: &str) -> Vec<String> {
    let mut a = pair_args(store, "0nl,200nl", "0.02");
    for x in [
        "--pair-precision",
        precision,
        "--pair-yardstick",
        yardstick,
        "--cores",
        "1",
    ] {
        a.push(x.to_string());
    }
    a
}

/// The mean difference and its SE (N m) where the paired rule was met,
/// from its log line "paired rule met (...): 200 nl D +- S N m (...".
fn met_diff(log: &str) -> (f64, f64) {
    let line = log
        .lines()
        .find_map(|l| l.split_once("paired rule met").map(|(_, r)| r))
        .unwrap_or_else(|| panic!("the rule was not met: {log}"));
    let rest = line.split("): 200 nl ").nth(1).unwrap();
    let mut w = rest.split_whitespace();
    let d: f64 = w.next().unwrap().parse().unwrap();
    assert_eq!(w.next(), Some("+-"), "{line}");
    (d, w.next().unwrap().parse().unwrap())
}

/// The paired rule's line in a store's campaign.md.
fn log_of_met(store: &Path) -> String {
    std::fs::read_to_string(store.join("campaign/campaign.md")).unwrap()
}

/// Seeds 8 and 9 (session 20): the 200 nl branch was precise at 10 s,
/// while the dry continuation went on alone towards its own 3 % for some
/// 30 s of shear that the paired differences, which use common times only,
/// could not use. With `--pair-precision` the two grow together in turns
/// and stop together, where they stand, once the paired difference is
/// precise, whatever each run's own precision; asked again, nothing runs;
/// a tighter rule reopens both, and they end together again, later.
#[test]
fn campaign_pair_precision_stops_the_dry_and_wet_branches_together() {
    let base = tempfile::tempdir().unwrap();
    let store = base.path().join("store");
    let args = |pair: &str| paired_args(&store, pair, "own");
    // The relative SE of the difference where the rule was met, from its
    // log line: "paired rule met (SE at most P % of the difference
    // itself): 200 nl D +- S N m (R %, ...".
    let met = |log: &str| -> f64 {
        let line = log
            .lines()
            .find(|l| l.starts_with("paired rule met"))
            .unwrap_or_else(|| panic!("the rule was not met: {log}"));
        let r = line.split(" N m (").nth(1).unwrap();
        r.split(" %").next().unwrap().parse().unwrap()
    };
    let o = run(&args("0.5"));
    let log = text(&o);
    assert!(o.status.success(), "{log}");
    let rel = met(&log);
    assert!(rel <= 50.0, "{log}");
    // The pre-shear, which the branches start from, runs to its end.
    assert!(
        log.lines()
            .filter(|l| l.starts_with("start pre-shear"))
            .all(|l| !l.contains("a turn")),
        "{log}"
    );
    let ((dry_key, dry), (wet_key, wet)) = branch_ends(&store);
    assert_eq!(dry, wet, "the pair stops together");
    assert!(
        dry < 0.3 - 0.01,
        "stopped at {dry} s, not at --max-duration"
    );
    let mut by_pair = 0;
    for k in [&dry_key, &wet_key] {
        assert_eq!(
            spec_json(&store, k)
                .until_steady
                .unwrap()
                .paired
                .unwrap()
                .stop_at,
            Some(dry)
        );
        let dir = run_dirs(&store)
            .into_iter()
            .find(|(x, _)| x == k)
            .unwrap()
            .1;
        let s: ShearSummary = crate::read_typed(&dir.join("summary.json"));
        let why = s.stopped;
        assert!(
            why == "steady and precise" || why == "steady, its paired differences precise",
            "{k}: {why}"
        );
        by_pair += usize::from(why.contains("paired"));
    }
    assert!(by_pair > 0, "neither run was short of its own 2 %: no test");
    // campaign.md says why the runs stopped.
    let md = std::fs::read_to_string(store.join("campaign/campaign.md")).unwrap();
    assert!(
        md.contains("The branches stop on their paired differences")
            && md.contains("paired rule met (SE at most 50 % of the difference itself): 200 nl"),
        "{md}"
    );
    // Repeatable: the same campaign in another store, bit for bit.
    let other = base.path().join("other");
    let mut a = args("0.5");
    let at = a.iter().position(|x| x == "--store").unwrap();
    a[at + 1] = other.display().to_string();
    assert!(run(&a).status.success());
    for (k, d) in run_dirs(&store) {
        let mine = std::fs::read(d.join("timeseries.csv")).unwrap();
        let (_, od) = run_dirs(&other).into_iter().find(|(x, _)| *x == k).unwrap();
        assert!(
            mine == std::fs::read(od.join("timeseries.csv")).unwrap(),
            "{k}"
        );
    }
    // Asked again: nothing runs.
    let o = run(&args("0.5"));
    let log = text(&o);
    assert!(o.status.success() && !log.contains("start "), "{log}");
    assert_eq!(branch_ends(&store).0 .1, dry);
    // The same precision against a fixed slope (`--pair-yardstick`): the SE
    // is compared with 50 % of b V_b^(1/3). A slope that allows a little
    // more than the SE where the pair stands is met there, and neither run
    // moves; one that allows 60 % of it reopens both, and where they stop
    // again the SE is within the bound.
    let (d, se) = met_diff(&log_of_met(&store));
    let x = (200e-12f64).cbrt();
    let slope = |allowed: f64| allowed / (0.5 * x);
    let with_slope = |b: f64| paired_args(&store, "0.5", &format!("{b}N"));
    let loose = slope(1.05 * se);
    let o = run(&with_slope(loose));
    let log = text(&o);
    assert!(o.status.success(), "{log}");
    assert!(
        log.contains(&format!(
            "paired rule met (SE at most 50 % of b V_b^(1/3) at b = {loose:?} N)"
        )),
        "{log}"
    );
    assert_eq!(branch_ends(&store).0 .1, dry);
    for k in [&dry_key, &wet_key] {
        let paired = spec_json(&store, k).until_steady.unwrap().paired.unwrap();
        assert_eq!(paired.yardstick_n, Some(loose), "{k}");
        assert_eq!(paired.stop_at, Some(dry), "{k}");
    }
    let tight = slope(0.6 * se);
    let o = run(&with_slope(tight));
    let log = text(&o);
    assert!(o.status.success(), "{log}");
    assert!(
        log.contains("at most") && log.contains(" N m asked (SE at most 50 % of b V_b^(1/3)"),
        "{log}"
    );
    let ((_, dry1), (_, wet1)) = branch_ends(&store);
    assert_eq!(dry1, wet1, "{log}");
    assert!(dry1 > dry, "{log}");
    if dry1 < 0.3 - 0.01 {
        let (d1, se1) = met_diff(&log);
        assert!(
            se1 <= 0.6 * se * (1.0 + 1e-3),
            "{d} +- {se}, then {d1} +- {se1}: {log}"
        );
    }
    // A rule tighter than where it was met: both go on, and end together.
    let tighter = rel / 200.0;
    let o = run(&args(&tighter.to_string()));
    let log = text(&o);
    assert!(o.status.success(), "{log}");
    let ((_, dry2), (_, wet2)) = branch_ends(&store);
    assert_eq!(dry2, wet2, "{log}");
    assert!(dry2 > dry, "{log}");
    if dry2 < 0.3 - 0.01 {
        assert!(met(&log) <= 100.0 * tighter, "{log}");
    }
}

/// The paired rule decides on each series up to its last snapshot-grid
/// time, where runs pause: a campaign killed (SIGKILL) at random points and
/// started again stops its pair where the uninterrupted one does, bit for
/// bit.
#[test]
fn campaign_pair_precision_killed_and_started_again_stops_where_an_uninterrupted_one_does() {
    let base = tempfile::tempdir().unwrap();
    let (reference, killed) = (base.path().join("reference"), base.path().join("killed"));
    let t0 = Instant::now();
    paired_campaign_met(&reference);
    let t_full = t0.elapsed().as_secs_f64();
    killed_twice_then_run(&pair_kill_args(&killed), (0.3, 0.6), t_full, "pair kill");
    same_pair(&reference, &killed);
}

/// The kill tests' paired campaign: 0 and 200 nl on one core, stopped on
/// `--pair-precision 0.5`.
fn pair_kill_args(store: &Path) -> Vec<String> {
    let mut a = paired_args(store, "0.5", "own");
    // A checkpoint at (nearly) every output row, so that one lies inside a
    // turn for most of its wall time whatever the machine's speed: with 50
    // ms, a turn of this cell that took less (an Intel Xeon of session 23)
    // wrote its checkpoints on the grid only, and the kill inside a turn
    // never came.
    let at = a.iter().position(|x| x == "--checkpoint-every").unwrap();
    a[at + 1] = "0.0005".into();
    a
}

/// Run [`pair_kill_args`] in `store` to its end: its paired rule met.
fn paired_campaign_met(store: &Path) {
    let o = run(&pair_kill_args(store));
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("paired rule met"), "{}", text(&o));
}

/// The two stores hold the same series and the same goals (stop times
/// included), bit for bit.
fn same_pair(reference: &Path, other: &Path) {
    same_runs(reference, other, &["timeseries.csv"]);
    for (key, _) in run_dirs(reference) {
        assert_eq!(spec_json(reference, &key), spec_json(other, &key), "{key}");
    }
}

/// CI (session 21's last commit): the random-kill test above found the
/// killed campaign's 200 nl series longer than the uninterrupted one's. A
/// run resumed from a wall-time checkpoint inside a turn paused a whole
/// turn after where it resumed, not where the uninterrupted run paused,
/// and the branch behind was chosen by the steps last reported by the
/// runs' progress; so the killed campaign checked its paired rule at
/// other times and met it elsewhere. Here each kill is made where that
/// happens: once a branch's checkpoint lies inside a turn (off the
/// snapshot grid), first early, then in the uninterrupted campaign's last
/// turn.
#[test]
fn campaign_killed_with_a_checkpoint_inside_a_turn_stops_its_pair_where_an_uninterrupted_one_does()
{
    let base = tempfile::tempdir().unwrap();
    let (reference, killed) = (base.path().join("reference"), base.path().join("killed"));
    paired_campaign_met(&reference);
    let ((_, stop), _) = branch_ends(&reference);
    let case = wetcell::case::load_file(Path::new(&tiny())).unwrap();
    let grid = (case.spec.output.snapshot_interval / case.dt).round() as u64;
    let stop_step = (stop / case.dt).round() as u64 / grid * grid;
    assert!(stop_step > 2 * grid, "the pair stops at {stop} s");
    // Early: in any branch's turn; late: in the last turn of the pair.
    for (label, from) in [("early", 0), ("late", stop_step - grid)] {
        let mut child = Command::new(exe())
            .args(pair_kill_args(&killed))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        let at = loop {
            if let Some(step) = branch_checkpoint_inside_a_turn(&killed, grid, from) {
                child.kill().unwrap();
                break step;
            }
            if child.try_wait().unwrap().is_some() || t0.elapsed() > Duration::from_secs(120) {
                panic!("{label}: no branch checkpoint inside a turn after step {from}");
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        child.wait().unwrap();
        eprintln!("{label} kill: a branch checkpoint at step {at} (grid {grid})");
    }
    let o = run(&pair_kill_args(&killed));
    assert!(o.status.success(), "{}", text(&o));
    same_pair(&reference, &killed);
}

/// The step of a branch's checkpoint in `store` that lies inside a turn
/// (off the grid of `grid` steps) after step `from`, if one does now.
fn branch_checkpoint_inside_a_turn(store: &Path, grid: u64, from: u64) -> Option<u64> {
    let runs = std::fs::read_dir(store.join("runs")).ok()?;
    for e in runs.flatten() {
        let text = std::fs::read_to_string(e.path().join("spec.json")).ok()?;
        let spec: RunSpec = wetcell::json::from_str(&text).ok()?;
        if spec.role.as_deref() != Some("branch") {
            continue;
        }
        for d in std::fs::read_dir(e.path()).ok()?.flatten() {
            if let Ok(step) = wetcell::cell::shearcell::last_step(&d.path()) {
                if step > from && step % grid != 0 {
                    return Some(step);
                }
            }
        }
    }
    None
}

/// Seeds 8 and 9 again: their wet branches had stopped at their own
/// precision some 6 s of shear behind the dry continuation. Under the
/// paired rule the branch behind takes the turns until it has caught up
/// (the pairs grow only with the common end), and the progress line counts
/// the shear left from the paired differences.
#[test]
fn campaign_pair_precision_lets_the_branch_behind_catch_up() {
    let base = tempfile::tempdir().unwrap();
    let store = base.path().join("store");
    for (vb, p) in [("200nl", "0.3"), ("0nl", "0.02")] {
        let o = run(&pair_args(&store, vb, p));
        assert!(o.status.success(), "{}", text(&o));
    }
    let ((_, dry0), (_, wet0)) = branch_ends(&store);
    assert!(dry0 > wet0 + 0.05, "the case: dry {dry0} s, wet {wet0} s");
    let args = |pair: &str, status: bool| {
        let mut a = paired_args(&store, pair, "own");
        if status {
            a.push("--status".into());
        }
        a
    };
    // Where the pair stands, from `--status`: a rule twice as tight.
    let o = run(&args("0.9", true));
    let log = text(&o);
    let line = log
        .lines()
        .find(|l| l.starts_with("paired rule"))
        .unwrap_or_else(|| panic!("{log}"));
    let rel: f64 = line
        .split(" N m (")
        .nth(1)
        .unwrap()
        .split(" %")
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let o = run(&args(&(rel / 200.0).to_string(), false));
    let log = text(&o);
    assert!(o.status.success(), "{log}");
    assert!(
        log.contains("the branches' from their paired differences"),
        "{log}"
    );
    // The wet branch's turns before the dry continuation's first.
    let first_dry = log
        .lines()
        .position(|l| {
            l.contains(" 0 nl r0 [") && (l.starts_with("start ") || l.starts_with("resume "))
        })
        .unwrap_or(usize::MAX);
    let caught_up = log
        .lines()
        .take(first_dry)
        .filter(|l| l.starts_with("pause ") && l.contains(" 200 nl r0 ["))
        .filter_map(|l| {
            l.split(" at ")
                .nth(1)?
                .split(" s:")
                .next()?
                .parse::<f64>()
                .ok()
        })
        .fold(wet0, f64::max);
    let (_, (_, wet1)) = branch_ends(&store);
    assert!(wet1 > wet0 + 0.05, "the wet branch did not go on: {log}");
    assert!(
        caught_up >= dry0.min(wet1) - 0.025,
        "the wet branch was at {caught_up} s when the dry one (at {dry0} s) went on: {log}"
    );
}

#[test]
fn campaign_branch_set_shares_the_pre_shear_and_switches_the_law_at_the_branch() {
    let base = tempfile::tempdir().unwrap();
    let store = base.path().join("store");
    let o = run(&branch_set_args(&store, "0nl,200nl", &[]));
    assert!(o.status.success(), "{}", text(&o));
    let before: Vec<String> = ls(&store).into_iter().map(|x| x.0).collect();
    assert_eq!(before.len(), 3, "{before:?}");
    // The bridge radius only changes wet runs: one new run, the 200 nl
    // branch; the pre-shear and the dry branch are the unchanged case's.
    let o = run(&branch_set_args(
        &store,
        "0nl,200nl",
        &["--branch-set", "contact.bridge.radius=reduced"],
    ));
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let after: Vec<String> = ls(&store).into_iter().map(|x| x.0).collect();
    let new: Vec<&String> = after.iter().filter(|k| !before.contains(k)).collect();
    assert_eq!(new.len(), 1, "{before:?} -> {after:?}");
    let spec = spec_json(&store, new[0]);
    assert_eq!(spec.volume_nl, 200.0);
    assert_eq!(spec.settings[0], "contact.bridge.radius=reduced");
    assert!(before.contains(spec.parent.as_ref().unwrap()));
    assert!(out.contains("with contact.bridge.radius=reduced"), "{out}");
    // Its state holds the changed law; its torques leave the unchanged
    // 200 nl branch's after the branch point (half the bridge force).
    let dirs = run_dirs(&store);
    let dir_of = |k: &str| dirs.iter().find(|d| d.0 == k).unwrap().1.clone();
    let reduced = dir_of(new[0]);
    let st = std::fs::read_to_string(reduced.join("state.csv")).unwrap();
    assert!(st.contains("radius = \"reduced\""));
    let harmonic_key = before
        .iter()
        .find(|k| spec_json(&store, k).volume_nl == 200.0)
        .unwrap();
    let series =
        |d: &Path| wetcell::cell::shearcell::read_timeseries(&d.join("timeseries.csv")).unwrap();
    let (a, b) = (series(&dir_of(harmonic_key)), series(&reduced));
    assert_eq!(a.t[0], b.t[0], "both start at the branch point");
    let n = a.t.len().min(b.t.len());
    assert!(n > 5);
    assert!(
        (1..n).any(|i| a.torque_full[i] != b.torque_full[i]),
        "the reduced radius changed no torque"
    );
    // A dry-law change makes a dry branch of its own, still from the same
    // pre-shear.
    let o = run(&branch_set_args(
        &store,
        "0nl",
        &["--branch-set", "contact.normal.damping=2e-3"],
    ));
    assert!(o.status.success(), "{}", text(&o));
    let third: Vec<String> = ls(&store).into_iter().map(|x| x.0).collect();
    assert_eq!(third.len(), 5, "{third:?}");
}

#[test]
fn campaign_branch_set_of_what_needs_its_own_preparation_is_refused_before_any_work() {
    let base = tempfile::tempdir().unwrap();
    let store = base.path().join("store");
    for (extra, want) in [
        (
            ["--branch-set", "particles.density=2500"],
            vec!["--branch-set", "the particles", "--set"],
        ),
        (
            ["--branch-set", "geometry.fill_height=0.05"],
            vec!["the geometry"],
        ),
        (
            ["--set", "contact.normal.dampnig=1e-3"],
            vec!["--set contact.normal.dampnig=1e-3", "dampnig"],
        ),
        (
            ["--branch-set", "contact.normal.damping"],
            vec!["KEY=VALUE"],
        ),
    ] {
        let o = run(&branch_set_args(&store, "0nl", &extra));
        let out = text(&o);
        assert!(!o.status.success(), "{extra:?}: {out}");
        for w in want {
            assert!(out.contains(w), "{extra:?}: wanted `{w}` in {out}");
        }
        assert!(
            !store.join("states").exists()
                || std::fs::read_dir(store.join("states")).unwrap().count() == 0,
            "{extra:?}: prepared before refusing"
        );
    }
}

/// Regression: a sweep's progress stood still while an external code ran
/// (its steps counted only at its start and end). A LAMMPS run executed
/// from the store now reports its steps from its torque file as it runs:
/// some calls fall strictly between the start and the end, in order.
#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn external_run_reports_its_steps_while_it_runs() {
    use wetcell::orchestrate::{store, sweep};
    crate::crosscode::installed(wetcell_adapters::lammps::Lammps::default());
    let d = tempfile::tempdir().unwrap();
    let case = d.path().join("tiny360.toml");
    std::fs::write(&case, crate::crosscode::tiny360_text("easo")).unwrap();
    let st = store::Store::open(&d.path().join("store")).unwrap();
    let opts = sweep::SweepOptions {
        profile: case.display().to_string(),
        codes: vec![wetcell::codes::CodeName::Lammps],
        volumes_m3: vec![0.0],
        replicas: 1,
        duration_s: Some(0.3),
        snapshots: false,
        cores: 1,
        threads_per_run: Some(1),
    };
    let plan = sweep::plan(&st, &opts, 1, &mut |_| {}).unwrap();
    let (key, _) = plan
        .runs
        .iter()
        .find(|(_, s)| s.code == "lammps")
        .expect("a LAMMPS run");
    let mut calls: Vec<(u64, u64)> = Vec::new();
    store::execute(&st, key, 1, "local", &mut |done, total| {
        calls.push((done, total))
    })
    .unwrap();
    let total = calls.last().unwrap().1;
    assert_eq!(calls.first(), Some(&(0, total)));
    assert_eq!(calls.last(), Some(&(total, total)));
    let inside = calls.iter().filter(|(d, _)| *d > 0 && *d < total).count();
    assert!(inside >= 1, "no step count while LAMMPS ran: {calls:?}");
    assert!(calls.windows(2).all(|w| w[0].0 <= w[1].0), "{calls:?}");
}
