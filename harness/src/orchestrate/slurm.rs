//! `wetcell sweep --executor slurm`: the runs still to do become the tasks
//! of Slurm job arrays (one array per number of cores), each task running
//! `wetcell store exec --store STORE --key KEY`; progress comes from
//! `squeue`, results from the store itself (each task writes its own run
//! folder and status), and the end state of a task that left no result from
//! `scontrol show job` (Slurm without a database has no `sacct`).
//!
//! Resources per task: cores from the run (native threads; 1 for LIGGGHTS
//! and YADE), memory from the particle count (a base plus a per-particle
//! amount per code, about twice what was measured here), and a time limit
//! of twice the estimated run time plus 5 minutes, the estimate from the
//! particle-steps per second of the store's finished runs of that code
//! (their median) or, without any, a conservative default.
//!
//! Files: `STORE/slurm/<batch>/` holds `array-<class>.sh`, `keys-<class>.txt`
//! (line k = the key of array task k), `jobs.json` (job ids and their keys)
//! and `logs/<job>_<task>.out`.

use crate::case::Case;
use crate::orchestrate::store::{self, RunSpec, RunState, Store};
use crate::orchestrate::sweep::{self, Failure};
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// One submitted job array, as `jobs.json` records it.
#[derive(Debug, serde::Serialize)]
struct SubmittedArray {
    /// Slurm's job id.
    job: String,
    /// The code its runs run (one array per code).
    class: String,
    /// The store key of each array task, task k at index k.
    keys: Vec<String>,
}

/// Check that a Slurm controller answers (`sinfo`).
pub fn check_available() -> Result<()> {
    let out = Command::new("sinfo")
        .args(["-h", "-o", "%n %T"])
        .output()
        .context("--executor slurm: cannot run `sinfo` (is Slurm installed? `scripts/slurm.sh up` starts a one-node cluster here)")?;
    if !out.status.success() {
        bail!(
            "--executor slurm: `sinfo` failed: {} (is slurmctld running? `scripts/slurm.sh up` starts a one-node cluster here)",
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    if String::from_utf8_lossy(&out.stdout).trim().is_empty() {
        bail!("--executor slurm: `sinfo` lists no nodes");
    }
    Ok(())
}

/// Resources of one array task.
#[derive(Clone, Debug, PartialEq)]
pub struct Resources {
    /// Cores (`--cpus-per-task`).
    pub cores: usize,
    /// Memory, MB (`--mem`).
    pub mem_mb: u64,
    /// Time limit, s (`--time`, rounded up to minutes).
    pub time_s: u64,
    /// Where the throughput came from.
    pub rate_source: String,
}

/// Default particle-steps per second per core when the store has no
/// finished run of a code (below what was measured here, so that the time
/// limit is not too short).
fn default_rate(code: &str) -> f64 {
    match code {
        "native" => 1.0e6,
        // LAMMPS measured here at 3.25e6 on the bench bed (issue 19): as
        // LIGGGHTS, well below that.
        "liggghts" | "lammps" => 0.6e6,
        _ => 0.2e6,
    }
}

/// Memory per task, MB: base plus per-particle bytes per code.
pub fn memory_mb(code: &str, particles: usize) -> u64 {
    let (base, per) = match code {
        "native" => (200.0, 4.0e3),
        "liggghts" | "lammps" => (300.0, 8.0e3),
        _ => (500.0, 16.0e3),
    };
    (base + per * particles as f64 / 1e6).ceil() as u64
}

/// Median particle-steps per second per core of the store's finished runs
/// of `code`, with how many runs it comes from.
pub fn measured_rate(store: &Store, code: &str) -> Option<(f64, usize)> {
    let mut rates = Vec::new();
    for e in store.list().ok()? {
        if e.spec.code != code || e.status.state != RunState::Done {
            continue;
        }
        if let Ok(s) = store::read_summary(&store.run_dir(&e.spec)) {
            let n: usize = s.particles.iter().sum();
            if s.steps_per_s.is_finite() && s.steps_per_s > 0.0 {
                rates.push(s.steps_per_s * n as f64);
            }
        }
    }
    if rates.is_empty() {
        return None;
    }
    rates.sort_by(f64::total_cmp);
    Some((rates[rates.len() / 2], rates.len()))
}

/// The resources of a task running `spec` on `cores` cores.
pub fn resources(
    store: &Store,
    spec: &RunSpec,
    case: &Case,
    particles: usize,
    cores: usize,
) -> Resources {
    let steps = sweep::run_steps(case, spec.duration_s);
    let (rate, source) = match measured_rate(store, &spec.code) {
        Some((r, n)) => (r, format!("median of {n} finished {} runs", spec.code)),
        None => (
            default_rate(&spec.code) * cores as f64,
            format!("default for {} (no finished run yet)", spec.code),
        ),
    };
    let est = particles as f64 * steps as f64 / rate;
    Resources {
        cores,
        mem_mb: memory_mb(&spec.code, particles),
        time_s: (2.0 * est + 300.0).ceil() as u64,
        rate_source: format!("{est:.0} s at {rate:.3e} particle-steps/s, {source}"),
    }
}

fn minutes(s: u64) -> u64 {
    s.div_ceil(60).max(1)
}

/// The batch script of an array over the keys in `keys_file`. Every path
/// goes through one quoting function: a shell word on the shell lines
/// (`wetcell_adapters::quote::shell`), a checked path on the `#SBATCH` lines
/// (`quote::slurm_path`); a path that neither can hold is refused.
pub fn array_script(
    name: &str,
    n: usize,
    res: &Resources,
    keys_file: &Path,
    logs: &Path,
    store: &Path,
    exe: &Path,
) -> Result<String> {
    use wetcell_adapters::quote;
    let word = |p: &Path, what: &str| -> Result<String> {
        let s = p
            .to_str()
            .with_context(|| format!("{what} {}: not UTF-8", p.display()))?;
        quote::shell(s).map_err(|e| anyhow::anyhow!("{what}: {e}"))
    };
    let logs = quote::slurm_path(logs).map_err(|e| anyhow::anyhow!("--store: {e}"))?;
    if !quote::is_safe_name(name) || name.contains(' ') {
        bail!("Slurm job name {name:?}: only letters, digits and `_ - . +`");
    }
    Ok(format!(
        "#!/bin/bash\n\
         #SBATCH --job-name={name}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task={c}\n\
         #SBATCH --mem={mem}M\n\
         #SBATCH --time={min}\n\
         #SBATCH --output={logs}/%A_%a.out\n\
         # Written by wetcell {ver}: array task k runs line k+1 of the keys file.\n\
         # Estimate per task: {src}; limit twice that plus 5 min.\n\
         set -eu\n\
         KEY=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" {keys})\n\
         exec {exe} store exec --store {store} --key \"$KEY\" --threads {c} --executor \"slurm ${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}\"\n",
        last = n.saturating_sub(1),
        c = res.cores,
        mem = res.mem_mb,
        min = minutes(res.time_s),
        ver = wetcell_adapters::quote::comment(&store::wetcell_id()),
        keys = word(keys_file, "the keys file")?,
        src = wetcell_adapters::quote::comment(&res.rate_source),
        store = word(store, "--store")?,
        exe = word(exe, "the wetcell binary")?,
    ))
}

fn sbatch(script: &Path) -> Result<String> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .arg(script)
        .output()
        .with_context(|| format!("cannot run sbatch {}", script.display()))?;
    if !out.status.success() {
        bail!(
            "sbatch {}: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let id = String::from_utf8_lossy(&out.stdout)
        .trim()
        .split(';')
        .next()
        .unwrap_or("")
        .to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        bail!(
            "sbatch {}: no job id in its answer {:?}",
            script.display(),
            String::from_utf8_lossy(&out.stdout)
        );
    }
    Ok(id)
}

/// Tasks of the given jobs still known to `squeue`: `job_task` to state.
pub fn squeue(jobs: &[String]) -> Result<BTreeMap<String, String>> {
    let mut out = BTreeMap::new();
    if jobs.is_empty() {
        return Ok(out);
    }
    let o = Command::new("squeue")
        .args(["-h", "-r", "-o", "%i|%T", "-j", &jobs.join(",")])
        .output()
        .context("cannot run squeue")?;
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        // squeue fails for job ids it no longer knows at all.
        if err.contains("Invalid job id") {
            return Ok(out);
        }
        bail!("squeue: {}", err.trim());
    }
    for line in String::from_utf8_lossy(&o.stdout).lines() {
        if let Some((id, st)) = line.trim().split_once('|') {
            out.insert(id.to_string(), st.to_string());
        }
    }
    Ok(out)
}

/// `JobState` and `Reason` of a job (or array task) from `scontrol show job`,
/// while Slurm still remembers it.
pub fn scontrol_state(id: &str) -> Option<(String, String)> {
    let o = Command::new("scontrol")
        .args(["show", "job", id])
        .output()
        .ok()?;
    if !o.status.success() {
        return None;
    }
    let text = String::from_utf8_lossy(&o.stdout);
    let field = |name: &str| {
        text.split_whitespace()
            .find_map(|w| w.strip_prefix(name))
            .map(|s| s.to_string())
    };
    Some((field("JobState=")?, field("Reason=").unwrap_or_default()))
}

fn batch_dir(store: &Store, what: &str) -> Result<PathBuf> {
    let stamp = store::utc_now().replace([':', '-'], "");
    let d = store
        .root
        .join("slurm")
        .join(format!("{stamp}-{what}-{}", std::process::id()));
    std::fs::create_dir_all(d.join("logs"))
        .with_context(|| format!("cannot create {}", d.join("logs").display()))?;
    Ok(d)
}

fn exe() -> Result<PathBuf> {
    std::env::current_exe().context("cannot find the wetcell executable for the batch scripts")
}

/// Prepare the profile's state as one Slurm job and wait for it.
pub fn prepare(
    store: &Store,
    profile: &str,
    cores: usize,
    dry_run: bool,
    say: &dyn Fn(String),
) -> Result<()> {
    let dir = batch_dir(store, "prepare")?;
    let script = dir.join("prepare.sh");
    use wetcell_adapters::quote;
    let q = |s: &str, what: &str| quote::shell(s).map_err(|e| anyhow::anyhow!("{what}: {e}"));
    let text = format!(
        "#!/bin/bash\n#SBATCH --job-name=wetcell-prepare\n#SBATCH --cpus-per-task={cores}\n#SBATCH --output={}/prepare_%j.out\nset -eu\nexec {} store prepare --store {} --profile {} --threads {cores}\n",
        quote::slurm_path(&dir.join("logs")).map_err(|e| anyhow::anyhow!("--store: {e}"))?,
        q(&exe()?.display().to_string(), "the wetcell binary")?,
        q(&store.root.display().to_string(), "--store")?,
        q(profile, "--profile")?
    );
    crate::files::output::write_atomic(&script, text.as_bytes())?;
    if dry_run {
        say(format!(
            "dry run: the state is not prepared yet; `sbatch {}` would prepare it, then the runs can be planned",
            script.display()
        ));
        return Ok(());
    }
    let id = sbatch(&script)?;
    say(format!("submitted the preparation as Slurm job {id}"));
    while !squeue(std::slice::from_ref(&id))?.is_empty() {
        std::thread::sleep(Duration::from_secs(2));
    }
    let case = crate::case::profiles::load(profile)?;
    if !store.state_dir(&case).join("state.csv").exists() {
        let why = scontrol_state(&id)
            .map(|(s, r)| format!("{s} ({r})"))
            .unwrap_or_else(|| "unknown end".into());
        bail!(
            "Slurm job {id} (preparation) ended {why} without a state; its log: {}",
            dir.join("logs").display()
        );
    }
    Ok(())
}

/// Submit the runs as job arrays and follow them to their end; returns the
/// runs that failed (the reason from the run's own status, or Slurm's end
/// state for a task that left no result). With `dry_run`, write the scripts
/// and say how to submit them.
pub fn run(
    store: &Store,
    runs: &[(String, RunSpec)],
    case: &Case,
    native_threads: usize,
    dry_run: bool,
    say: &dyn Fn(String),
) -> Result<Vec<Failure>> {
    if runs.is_empty() {
        return Ok(Vec::new());
    }
    let state_path = store.state_path_of(&runs[0].1)?;
    let particles = crate::files::state::read(&state_path)?.particles.len();
    let dir = batch_dir(store, "runs")?;
    let exe = exe()?;
    // One array per code (their cores and memory differ).
    let mut classes: BTreeMap<String, Vec<&(String, RunSpec)>> = BTreeMap::new();
    for r in runs {
        classes.entry(r.1.code.clone()).or_default().push(r);
    }
    let mut jobs: Vec<SubmittedArray> = Vec::new();
    for (class, members) in &classes {
        let cores = sweep::run_cores(&members[0].1, native_threads);
        // The longest run of the class sets the time limit.
        let res = members
            .iter()
            .map(|r| resources(store, &r.1, case, particles, cores))
            .max_by_key(|r| r.time_s)
            .expect("a class has members");
        let keys: Vec<String> = members.iter().map(|r| r.0.clone()).collect();
        let keys_file = dir.join(format!("keys-{class}.txt"));
        crate::files::output::write_atomic(
            &keys_file,
            format!("{}\n", keys.join("\n")).as_bytes(),
        )?;
        let script = dir.join(format!("array-{class}.sh"));
        let text = array_script(
            &format!("wetcell-{}-{class}", case.spec.name.replace(' ', "_")),
            keys.len(),
            &res,
            &keys_file,
            &dir.join("logs"),
            &store.root,
            &exe,
        )?;
        crate::files::output::write_atomic(&script, text.as_bytes())?;
        say(format!(
            "{}: {} tasks of {} cores, {} MB, {} min ({})",
            script.display(),
            keys.len(),
            res.cores,
            res.mem_mb,
            minutes(res.time_s),
            res.rate_source
        ));
        if dry_run {
            say(format!(
                "dry run: submit with `sbatch {}`",
                script.display()
            ));
            continue;
        }
        let id = sbatch(&script)?;
        say(format!(
            "submitted {} runs of {class} as Slurm job array {id}",
            keys.len()
        ));
        jobs.push(SubmittedArray {
            job: id,
            class: class.clone(),
            keys,
        });
    }
    if dry_run {
        return Ok(Vec::new());
    }
    crate::files::output::write_atomic(
        &dir.join("jobs.json"),
        serde_json::to_string_pretty(&jobs)?.as_bytes(),
    )?;
    let ids: Vec<String> = jobs.iter().map(|j| j.job.clone()).collect();
    let t0 = Instant::now();
    let mut last = Instant::now() - Duration::from_secs(60);
    let mut misses = 0;
    // The last state squeue showed for each task: a task cancelled while
    // pending leaves no record in `scontrol` either.
    let mut last_seen: BTreeMap<String, String> = BTreeMap::new();
    loop {
        let q = match squeue(&ids) {
            Ok(q) => {
                misses = 0;
                q
            }
            Err(e) if misses < 5 => {
                misses += 1;
                say(format!("squeue failed ({e:#}), trying again"));
                std::thread::sleep(Duration::from_secs(5));
                continue;
            }
            Err(e) => return Err(e.context("Slurm stopped answering; the store keeps every finished run: start the sweep again")),
        };
        for (task, state) in &q {
            last_seen.insert(task.clone(), state.clone());
        }
        if q.is_empty() {
            break;
        }
        if last.elapsed() >= Duration::from_secs(10) {
            last = Instant::now();
            let pending = q.values().filter(|s| s.as_str() == "PENDING").count();
            let running = q.values().filter(|s| s.as_str() == "RUNNING").count();
            let done = runs
                .iter()
                .filter(|r| store.status(&r.0).is_ok_and(|s| s.state == RunState::Done))
                .count();
            say(format!(
                "[{:.0} s] slurm: {done}/{} runs done, {running} running, {pending} pending",
                t0.elapsed().as_secs_f64(),
                runs.len()
            ));
        }
        std::thread::sleep(Duration::from_secs(2));
    }
    let mut failures = Vec::new();
    for SubmittedArray { job: id, keys, .. } in &jobs {
        for (k, key) in keys.iter().enumerate() {
            let task = format!("{id}_{k}");
            let spec = store.spec(key)?;
            let status = store.status(key)?;
            if status.state == RunState::Done {
                continue;
            }
            let seen = last_seen
                .get(&task)
                .map(|s| format!("last seen {s}"))
                .unwrap_or_else(|| "never seen in squeue".into());
            let slurm_end = scontrol_state(&task)
                .map(|(s, r)| format!("{s}, reason {r}"))
                .unwrap_or_else(|| {
                    format!("{seen}, then gone from the queue with no record in scontrol (cancelled while pending, or its node lost)")
                });
            let log = dir.join("logs").join(format!("{id}_{k}.out"));
            let reason = match &status.state {
                RunState::Failed { reason } => {
                    format!("{reason} (Slurm task {task}: {slurm_end})")
                }
                _ => format!(
                    "Slurm task {task} ended without a result: {slurm_end}; log {}",
                    log.display()
                ),
            };
            store.fail(key, &reason)?;
            failures.push(Failure {
                key: key.clone(),
                run: spec.describe(),
                reason,
            });
        }
    }
    Ok(failures)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_script_has_the_resources_and_maps_tasks_to_keys() {
        let r = Resources {
            cores: 2,
            mem_mb: 300,
            time_s: 61,
            rate_source: "test".into(),
        };
        let s = array_script(
            "wetcell-x-native",
            3,
            &r,
            Path::new("/s/keys.txt"),
            Path::new("/s/logs"),
            Path::new("/s"),
            Path::new("/bin/wetcell"),
        )
        .unwrap();
        for want in [
            "#SBATCH --array=0-2\n",
            "#SBATCH --cpus-per-task=2\n",
            "#SBATCH --mem=300M\n",
            "#SBATCH --time=2\n",
            "#SBATCH --output=/s/logs/%A_%a.out\n",
            "sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" '/s/keys.txt'",
            "store exec --store '/s' --key \"$KEY\" --threads 2",
        ] {
            assert!(s.contains(want), "missing {want:?} in\n{s}");
        }
    }

    #[test]
    fn hostile_store_paths_stay_one_shell_word_or_are_refused() {
        let r = Resources {
            cores: 1,
            mem_mb: 200,
            time_s: 60,
            rate_source: "test".into(),
        };
        let store = "/tmp/it's $(touch /tmp/pwned) `id`; x";
        let s = array_script(
            "wetcell-x-native",
            1,
            &r,
            &Path::new(store).join("keys.txt"),
            &Path::new(store).join("logs"),
            Path::new(store),
            Path::new("/bin/wetcell"),
        )
        .unwrap();
        // Run the exec line's words through a real shell with `exec`
        // replaced by printf: the store comes back as one word, unexpanded.
        let line = s.lines().find(|l| l.starts_with("exec ")).unwrap();
        let probe = line.replacen("exec ", "printf '%s\\n' ", 1);
        let out = std::process::Command::new("bash")
            .arg("-c")
            .arg(format!(
                "KEY=k SLURM_ARRAY_JOB_ID=1 SLURM_ARRAY_TASK_ID=0; {probe}"
            ))
            .output()
            .unwrap();
        let words: Vec<String> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(str::to_string)
            .collect();
        assert!(words.contains(&store.to_string()), "{words:?}");
        assert!(!Path::new("/tmp/pwned").exists());
        // A newline would start a #SBATCH directive of its own: refused.
        let bad = Path::new("/tmp/a\n#SBATCH --uid=0");
        let err = array_script(
            "w",
            1,
            &r,
            &bad.join("k"),
            &bad.join("logs"),
            bad,
            Path::new("/x"),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("--store"), "{err}");
    }

    #[test]
    fn memory_grows_with_particles() {
        assert_eq!(memory_mb("native", 0), 200);
        assert_eq!(memory_mb("native", 10_000), 240);
        assert!(memory_mb("yade", 13_000) > memory_mb("liggghts", 13_000));
    }
}
