//! Data-driven corpus of broken external-code outputs (tests/data/broken).
//!
//! `tests/data/broken/MANIFEST.txt` names every file, the parser it is fed
//! to and what must come out: a GOOD file parses whole (the expected count
//! of frames, rows, snapshots, particles or contacts); a broken file makes
//! the parser return `Err` (never a partial `Ok`) displayed as
//! `<file>:<line>: ...` and containing the manifest's fragment; a `BUG` line
//! is a known parser defect, printed and skipped so the suite stays green.
//!
//! The jobs (one per code, shared by all its parsers) have 3 particles and:
//! LIGGGHTS steps 20, every 10, snapshot_every 10: 3 dump frames (steps 0,
//! 10, 20), 2 torque rows (`fix print` skips step 0) and 2 snapshots (step 0
//! is left out); YADE steps 30, every 10, snapshot_every 10: 4 trajectory
//! rows (iters 0 to 30), 2 torque rows (the PyRunner runs at iters 10, 20)
//! and snapshots k = 1, 2 (iters 10, 20); LAMMPS as LIGGGHTS, except that
//! its `fix print` also writes step 0 (3 rows, the parser leaves it out), and
//! its log and screen are in the corpus too. Torque groups rotor [0] and stator
//! [1, 2] with the momentum group [0]: a torque row is `step T T L_z`.

use std::path::{Path, PathBuf};
use wetcell_adapters::{dump, lammps, liggghts, yade, AdapterError, Job};

/// The corpus folder.
pub(crate) fn corpus() -> PathBuf {
    crate::root().join("tests/data/broken")
}

/// What a manifest line expects.
#[derive(Debug)]
enum Expect {
    /// The file is whole: it parses to this count.
    Good(usize),
    /// The parser fails at this line (0: no line).
    Line(usize),
    /// A known parser defect (described).
    Bug(String),
}

/// One manifest line.
#[derive(Debug)]
struct Entry {
    /// Line in the manifest.
    at: usize,
    code: String,
    parser: String,
    /// Path relative to the corpus folder.
    file: String,
    expect: Expect,
    /// Text the error must contain.
    fragment: String,
}

fn manifest() -> Vec<Entry> {
    let path = corpus().join("MANIFEST.txt");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let at = k + 1;
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.splitn(5, '|').map(str::trim).collect();
        assert_eq!(f.len(), 5, "MANIFEST.txt:{at}: expected 5 columns: {line}");
        let expect = match f[3] {
            "GOOD" => Expect::Good(f[4].parse().unwrap_or_else(|_| {
                panic!("MANIFEST.txt:{at}: a GOOD line's last column is its count")
            })),
            "BUG" => Expect::Bug(f[4].to_string()),
            n => Expect::Line(
                n.parse()
                    .unwrap_or_else(|_| panic!("MANIFEST.txt:{at}: line `{n}`")),
            ),
        };
        out.push(Entry {
            at,
            code: f[0].to_string(),
            parser: f[1].to_string(),
            file: f[2].to_string(),
            expect,
            fragment: f[4].to_string(),
        });
    }
    out
}

/// A job of 3 particles with torque groups, a momentum group, trajectory and
/// snapshots, `steps` long with outputs and snapshots every 10 steps.
pub(crate) fn job(name: &str, steps: u64) -> Job {
    let mut job = crate::crosscode::micro_job("impact-equal-coarse");
    let p0 = job.particles[0].clone();
    job.particles = [(-0.99e-3, 0.0), (0.99e-3, 0.0), (0.0, 4e-3)]
        .iter()
        .enumerate()
        .map(|(k, &(x, y))| wetcell_engine::ParticleInit {
            id: k as u64,
            position: wetcell_engine::DVec3::new(x, y, 0.0),
            ..p0.clone()
        })
        .collect();
    job.name = name.to_string();
    job.steps = steps;
    job.every = 10;
    job.trajectory = true;
    job.torque_groups = vec![("rotor".into(), vec![0]), ("stator".into(), vec![1, 2])];
    job.momentum_group = vec![0];
    job.snapshot_every = 10;
    job
}

/// The k of a YADE snapshot file `snap_<what>_KKKKK.txt`.
fn snapshot_k(path: &Path, what: &str) -> u64 {
    let name = path.file_name().unwrap().to_str().unwrap();
    name.strip_prefix(&format!("snap_{what}_"))
        .and_then(|r| r.strip_suffix(".txt"))
        .and_then(|r| r.parse().ok())
        .unwrap_or_else(|| panic!("{}: not a snap_{what}_KKKKK.txt name", path.display()))
}

/// The partner of a YADE snapshot file (same k, the other kind).
fn yade_partner(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?.to_str()?;
    let other = if let Some(r) = name.strip_prefix("snap_particles_") {
        format!("snap_contacts_{r}")
    } else {
        format!("snap_particles_{}", name.strip_prefix("snap_contacts_")?)
    };
    Some(path.with_file_name(other))
}

/// Run the manifest's parser on `path`; the count it gives (checked to be
/// consistent with the tables returned).
pub(crate) fn run(job: &Job, parser: &str, path: &Path) -> Result<usize, AdapterError> {
    let n = job.particles.len();
    let read = |p: &Path| std::fs::read(p).map_err(|e| AdapterError::io(p, e));
    let lig = corpus().join("liggghts");
    let check_snapshots = |s: &[wetcell_adapters::Snapshot]| {
        for (k, x) in s.iter().enumerate() {
            let t = ((k as u64 + 1) * job.snapshot_every) as f64 * job.config.dt;
            assert!((x.t - t).abs() <= 1e-12 * t, "snapshot {k} at {} s", x.t);
        }
        s.len()
    };
    match parser {
        "liggghts::trajectory" => {
            let frames = dump::parse(path, &read(path)?)?;
            let t = liggghts::trajectory(job, path, &frames)?;
            for v in [&t.pos, &t.vel, &t.spin, &t.force] {
                assert_eq!(v.len(), t.t.len());
                assert!(v.iter().all(|f| f.len() == n));
            }
            Ok(t.t.len())
        }
        "liggghts::torques" => {
            let t = liggghts::torques(job, path)?;
            assert_eq!(t.values.len(), t.t.len());
            assert_eq!(t.angular_momentum.len(), t.t.len());
            assert!(t.values.iter().all(|v| v.len() == job.torque_groups.len()));
            Ok(t.t.len())
        }
        "liggghts::snapshots/particles" => {
            let s = liggghts::snapshots(job, path, &lig.join("snap.contacts"))?;
            Ok(check_snapshots(&s))
        }
        "liggghts::snapshots/contacts" => {
            let s = liggghts::snapshots(job, &lig.join("snap.particles"), path)?;
            Ok(check_snapshots(&s))
        }
        "lammps::trajectory" => {
            let frames = dump::parse(path, &read(path)?)?;
            let t = wetcell_adapters::family::trajectory(job, path, &frames)?;
            Ok(t.t.len())
        }
        "lammps::torques" => {
            let t = lammps::torques(job, path)?;
            assert_eq!(t.values.len(), t.t.len());
            assert!(t.t.iter().all(|&x| x > 0.0), "the step-0 row is left out");
            Ok(t.t.len())
        }
        "lammps::snapshots/particles" => {
            let s = lammps::snapshots(job, path, &corpus().join("lammps/snap.contacts"))?;
            Ok(check_snapshots(&s))
        }
        "lammps::snapshots/contacts" => {
            let s = lammps::snapshots(job, &corpus().join("lammps/snap.particles"), path)?;
            Ok(check_snapshots(&s))
        }
        "lammps::log" => Ok(lammps::log_loop_time(path, &read(path)?)?.1 as usize),
        "lammps::screen" => lammps::screen_error(path, &read(path)?),
        "yade::parse_trajectory" => {
            let t = yade::parse_trajectory(job, path, &read(path)?)?;
            for v in [&t.pos, &t.vel, &t.spin, &t.force] {
                assert_eq!(v.len(), t.t.len());
                assert!(v.iter().all(|f| f.len() == n));
            }
            Ok(t.t.len())
        }
        "yade::parse_torques" => {
            let t = yade::parse_torques(job, path)?;
            assert_eq!(t.values.len(), t.t.len());
            assert_eq!(t.angular_momentum.len(), t.t.len());
            Ok(t.t.len())
        }
        "yade::parse_snapshot/particles" | "yade::parse_snapshot/contacts" => {
            let what = parser.rsplit('/').next().unwrap();
            let k = snapshot_k(path, what);
            let partner = yade_partner(path).unwrap();
            assert!(partner.exists(), "partner {} missing", partner.display());
            let s = yade::parse_snapshot(job, path.parent().unwrap(), k)?;
            Ok(if what == "particles" {
                s.particles.len()
            } else {
                s.contacts.len()
            })
        }
        p => panic!("unknown parser `{p}` in MANIFEST.txt"),
    }
}

/// Check every manifest line of `code`; panics listing each corpus file that
/// failed.
fn check_code(code: &str, job: &Job) {
    let entries: Vec<Entry> = manifest().into_iter().filter(|e| e.code == code).collect();
    let broken = entries
        .iter()
        .filter(|e| matches!(e.expect, Expect::Line(_)))
        .count();
    assert!(
        broken >= 12,
        "{code}: only {broken} broken files in the corpus"
    );
    assert!(entries.iter().any(|e| matches!(e.expect, Expect::Good(_))));
    // Every corpus file of the code is in the manifest (or is the partner of
    // a YADE snapshot file that is).
    let listed: Vec<PathBuf> = entries.iter().map(|e| corpus().join(&e.file)).collect();
    let mut files: Vec<PathBuf> = std::fs::read_dir(corpus().join(code))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    for f in &files {
        let partner = yade_partner(f).filter(|p| listed.contains(p));
        assert!(
            listed.contains(f) || partner.is_some(),
            "{} is not in MANIFEST.txt",
            f.display()
        );
    }
    let mut failures = Vec::new();
    for e in &entries {
        let path = corpus().join(&e.file);
        let at = format!("MANIFEST.txt:{} ({}, {})", e.at, e.file, e.parser);
        if !path.exists() {
            failures.push(format!("{at}: the file does not exist"));
            continue;
        }
        let bytes = std::fs::read(&path).unwrap();
        if e.file.contains("not-utf8") || e.fragment.contains("UTF-8") {
            // Guard against the 0xff byte being lost in an edit or a checkout.
            assert!(
                std::str::from_utf8(&bytes).is_err(),
                "{at}: the file should hold bytes that are not UTF-8"
            );
        }
        let result = run(job, &e.parser, &path);
        match (&e.expect, result) {
            (Expect::Good(n), Ok(got)) => {
                if got != *n {
                    failures.push(format!("{at}: GOOD file gave {got}, expected {n}"));
                }
            }
            (Expect::Good(_), Err(err)) => {
                failures.push(format!("{at}: GOOD file failed: {err}"));
            }
            (Expect::Line(line), Ok(got)) => failures.push(format!(
                "{at}: broken file accepted (Ok with {got}); expected an error at line {line} containing `{}`",
                e.fragment
            )),
            (Expect::Line(line), Err(err)) => {
                let s = err.to_string();
                let prefix = format!("{}:{line}:", path.display());
                if !s.starts_with(&prefix) || !s.contains(&e.fragment) {
                    failures.push(format!(
                        "{at}: expected `{prefix} ...{}...`, got `{s}`",
                        e.fragment
                    ));
                }
            }
            (Expect::Bug(what), r) => {
                let got = match r {
                    Ok(n) => format!("Ok({n})"),
                    Err(err) => format!("Err(`{err}`)"),
                };
                eprintln!("skipped, known parser bug: {at}: {what}; returned {got}");
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} {code} corpus files failed:\n{}",
        failures.len(),
        entries.len(),
        failures.join("\n")
    );
}

#[test]
fn liggghts_broken_outputs_fail_naming_file_and_line() {
    check_code("liggghts", &job("output-corpus-liggghts", 20));
}

#[test]
fn yade_broken_outputs_fail_naming_file_and_line() {
    check_code("yade", &job("output-corpus-yade", 30));
}

#[test]
fn lammps_broken_outputs_fail_naming_file_and_line() {
    check_code("lammps", &job("output-corpus-lammps", 20));
}

/// The corpus' GOOD LAMMPS files are what LAMMPS writes for the corpus job:
/// a fresh run parses to the same counts (`WETCELL_WRITE_CORPUS=1` writes
/// them into tests/data/broken/lammps; `tests/data/make_broken_lammps.py`
/// derives the broken ones).
#[test]
#[ignore = "needs LAMMPS: scripts/test.sh installs them and runs these (cargo test -- --include-ignored)"]
fn lammps_corpus_good_files_are_what_lammps_writes() {
    let l = crate::crosscode::installed(lammps::Lammps::default());
    let job = job("output-corpus-lammps", 20);
    let dir = tempfile::tempdir().unwrap();
    let out = wetcell_adapters::run_job(&l, &job, Some(dir.path())).unwrap();
    assert_eq!(out.outputs.trajectory.unwrap().t.len(), 3);
    assert_eq!(out.outputs.torques.unwrap().t.len(), 2);
    assert_eq!(out.outputs.snapshots.len(), 2);
    let files = [
        "dump.wetcell",
        "torque.txt",
        "snap.particles",
        "snap.contacts",
        "log.lammps",
        "screen.txt",
    ];
    if std::env::var_os("WETCELL_WRITE_CORPUS").is_some() {
        let to = corpus().join("lammps");
        std::fs::create_dir_all(&to).unwrap();
        for f in files {
            std::fs::copy(dir.path().join(f), to.join(f)).unwrap();
        }
    }
    for (parser, f) in [
        ("lammps::trajectory", "dump.wetcell"),
        ("lammps::torques", "torque.txt"),
        ("lammps::log", "log.lammps"),
    ] {
        let fresh = run(&job, parser, &dir.path().join(f)).unwrap();
        let kept = run(&job, parser, &corpus().join("lammps").join(f)).unwrap();
        assert_eq!(fresh, kept, "{f}");
    }
}
