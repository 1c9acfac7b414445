//! The run store: a directory holding every run of the sweeps, each under a
//! key made from the hash of its inputs, so that a finished run is never
//! done again and an interrupted one continues where it stopped.
//!
//! Layout (format 1; every file is written under a temporary name and
//! renamed):
//!
//! ```text
//! STORE/store.json                    {"format": "wetcell-store", "version": 1}
//! STORE/lock                          the sweep holding the store (pid, host, since)
//! STORE/states/<case>-<hash12>/       one prepared state per case: state.csv, prepare.json
//! STORE/runs/<key>/spec.json          the run's inputs (RunSpec); key = first 16 hex of their SHA-256
//! STORE/runs/<key>/status.json        pending | running | paused | done | failed, attempts, reasons
//! STORE/runs/<key>/<label>/           the run directory (timeseries.csv, summary.json, snapshots/, ...)
//! STORE/report/, STORE/gate.xml       the report and gate of the last sweep
//! STORE/slurm/<batch>/                batch scripts, key lists and logs of `--executor slurm`
//! ```
//!
//! A run's key covers the code and its version, the case (its resolved TOML),
//! the prepared state (its hash), the bridge volume, the replica and its
//! seed, the duration, the snapshot setting, and wetcell's version and commit.
//! Threads are not part of it: the native engine's results do not depend on
//! them (the determinism tests check this).

use crate::case::Case;
use crate::cell::shearcell::{self, BranchPoint, ShearOptions, ShearSummary, Turn};
use crate::files::state;
use crate::host::{hostname, pid_alive};
use crate::run;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Version of the store layout.
pub const FORMAT_VERSION: u32 = 1;

/// `STORE/store.json`: what the folder is, `{"format": "wetcell-store",
/// "version": 1}`.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct StoreDescription {
    /// Always `wetcell-store`.
    format: String,
    /// The layout's version ([`FORMAT_VERSION`]).
    version: u32,
}

impl StoreDescription {
    /// This build's layout.
    fn current() -> StoreDescription {
        StoreDescription {
            format: "wetcell-store".into(),
            version: FORMAT_VERSION,
        }
    }
}

/// Everything a run's result depends on; its hash is the run's key.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunSpec {
    /// Profile name or case file, as the sweep was given it.
    pub profile: String,
    /// Case name.
    pub case: String,
    /// SHA-256 of the resolved case TOML.
    pub case_sha256: String,
    /// Hash of the prepared state file the run starts from.
    pub state_sha256: String,
    /// Code: `native`, `liggghts` or `yade`.
    pub code: String,
    /// Contact laws: `profile` (the case's) or `yade` (the normal force
    /// clipped at zero and YADE's Willett_analytic bridge).
    pub laws: String,
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Replica number (0: the prepared state as it is).
    pub replica: u32,
    /// Seed of the replica's velocity perturbation (0 for replica 0).
    pub seed: u64,
    /// Simulated shear time, s.
    pub duration_s: f64,
    /// Particle and contact snapshots written.
    pub snapshots: bool,
    /// What the results of the run's code depend on in wetcell: for native
    /// runs the physics version ([`physics_id`]: commits that change no
    /// result keep the key), for the others wetcell's version and commit
    /// (their decks and scripts are written by wetcell).
    pub wetcell: String,
    /// The code's version line.
    pub code_version: String,
    /// The key of the run this one branches from (at that run's final
    /// checkpoint, once it is done).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<String>,
    /// The step of the parent's checkpoint the run starts from (the
    /// parent's end when the branch was planned). Part of the key: a parent
    /// run on later (a stricter rule) does not lend an old branch's key to
    /// a branch from another point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent_step: Option<u64>,
    /// Run until the torque is steady and precise by this rule
    /// (`duration_s` is then the longest it may run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until_steady: Option<crate::analysis::plateau::Criteria>,
    /// Keep a checkpoint at every snapshot interval (branch points).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub keep_checkpoints: bool,
    /// The run's role in a campaign (`pre-shear`, `branch`, `direct`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub role: Option<String>,
    /// Contact-law settings (`KEY=VALUE`, [`crate::case::settings`])
    /// switched on where the run starts, over the case it starts from (the
    /// parent's, or the prepared state's): `campaign --branch-set`.
    /// `case_sha256` stays the prepared state's case.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub settings: Vec<String>,
}

impl RunSpec {
    /// The run's key: the first 16 hex digits of the SHA-256 of the spec's
    /// JSON (fields in declaration order).
    ///
    /// A run that stops when steady ([`RunSpec::until_steady`]) is keyed
    /// without its goal: the precision, the plateau rule's thresholds and
    /// the longest duration only say when to stop, and a longer run is the
    /// same trajectory continued (bit for bit, by the resume tests). So a
    /// campaign asked for 2 % after it reached 4 % continues its runs
    /// ([`Store::add`] updates the goal).
    pub fn key(&self) -> String {
        let json = if self.until_steady.is_some() {
            serde_json::to_string(&self.identity()).expect("a spec serialises")
        } else {
            serde_json::to_string(self).expect("a spec serialises")
        };
        let h = Sha256::digest(json.as_bytes());
        h.iter().take(8).map(|b| format!("{b:02x}")).collect()
    }

    /// The spec without its stopping goal (the key's input for runs that
    /// stop when steady): `duration_s` and `until_steady` replaced by the
    /// marker `"until_steady": true`.
    fn identity(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).expect("a spec serialises");
        let m = v.as_object_mut().expect("a spec is an object");
        m.remove("duration_s");
        m.insert("until_steady".into(), serde_json::Value::Bool(true));
        v
    }

    /// The key it had before goals were left out of it (session-6 stores).
    fn legacy_key(&self) -> String {
        let json = serde_json::to_string(self).expect("a spec serialises");
        let h = Sha256::digest(json.as_bytes());
        h.iter().take(8).map(|b| format!("{b:02x}")).collect()
    }

    /// The same run, with another stopping goal.
    pub fn same_run(&self, other: &RunSpec) -> bool {
        self.until_steady.is_some() && other.until_steady.is_some() && self.key() == other.key()
    }

    /// The run directory's name: `<code>[-<laws>laws]-vb-<V>nl-r<k>`, the
    /// tag when a code runs another code's laws (the report reads the laws
    /// from it).
    pub fn label(&self) -> String {
        let tag = match (
            crate::codes::CodeName::parse(&self.code, "run spec code"),
            crate::codes::Laws::parse(&self.laws, "run spec laws"),
        ) {
            (Ok(c), Ok(l)) => l.dir_tag(c),
            _ => "",
        };
        let role = match &self.role {
            Some(r) => format!("{r}-"),
            None => String::new(),
        };
        format!(
            "{role}{}{tag}-vb-{}nl-r{}",
            self.code, self.volume_nl, self.replica
        )
    }

    /// A line for tables: code, laws, volume, replica.
    pub fn describe(&self) -> String {
        format!(
            "{}{} ({} laws) {} nl r{}{}",
            self.role
                .as_ref()
                .map(|r| format!("{r} "))
                .unwrap_or_default(),
            self.code,
            self.laws,
            self.volume_nl,
            self.replica,
            if self.settings.is_empty() {
                String::new()
            } else {
                format!(" with {}", self.settings.join(", "))
            }
        )
    }

    /// The case this run runs: `base` (the case its start point holds)
    /// with the spec's settings, checked to change contact laws only.
    pub fn case_over(&self, base: &crate::case::Case) -> Result<crate::case::Case> {
        use crate::case::settings::{self, Setting};
        let s = Setting::parse_all(&self.settings, "run spec settings")
            .map_err(|e| anyhow::anyhow!(e))?;
        let v = settings::apply(base, &s, "run spec settings", settings::Step::Kept)?;
        shearcell::check_branchable(base, &v)?;
        Ok(v)
    }
}

/// State of a run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "state", rename_all = "lowercase")]
pub enum RunState {
    /// Planned, not started (or given back to pending for a retry).
    Pending,
    /// Started by process `pid` on `host` (`executor`: `local` or
    /// `slurm <job id>`).
    Running {
        /// Process id.
        pid: u32,
        /// Host name.
        host: String,
        /// Who runs it.
        executor: String,
    },
    /// Finished; its run directory holds summary.json.
    Done,
    /// Failed, with the reason.
    Failed {
        /// What went wrong.
        reason: String,
    },
    /// Its turn is over ([`execute_turn`]): it waits at its checkpoint for
    /// a free core, at `at_s` seconds of simulated time.
    Paused {
        /// Simulated time of its checkpoint, s.
        at_s: f64,
    },
}

/// A run's status file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Status {
    /// Current state.
    #[serde(flatten)]
    pub state: RunState,
    /// Attempts started so far.
    pub attempts: u32,
    /// When the status was written (UTC, RFC 3339).
    pub updated_utc: String,
    /// Steps done and total, where known.
    #[serde(default)]
    pub progress: Option<(u64, u64)>,
    /// Reasons of earlier failed attempts, oldest first.
    #[serde(default)]
    pub past_failures: Vec<String>,
}

impl Status {
    fn pending() -> Status {
        Status {
            state: RunState::Pending,
            attempts: 0,
            updated_utc: utc_now(),
            progress: None,
            past_failures: Vec::new(),
        }
    }

    /// The state as shown by `wetcell store ls`: `running` with a process
    /// that is gone on this host reads `interrupted`.
    pub fn shown(&self) -> String {
        match &self.state {
            RunState::Pending => "pending".into(),
            RunState::Running { pid, host, .. } if host == &hostname() && !pid_alive(*pid) => {
                format!("interrupted (pid {pid} gone)")
            }
            RunState::Running { executor, .. } => format!("running ({executor})"),
            RunState::Done => "done".into(),
            RunState::Failed { reason } => format!("failed: {reason}"),
            RunState::Paused { at_s } => format!("paused at {at_s:.3} s"),
        }
    }
}

/// One run in the store.
#[derive(Clone, Debug)]
pub struct Entry {
    /// Key.
    pub key: String,
    /// Inputs.
    pub spec: RunSpec,
    /// Status.
    pub status: Status,
}

/// The store directory.
#[derive(Clone, Debug)]
pub struct Store {
    /// Its root.
    pub root: PathBuf,
    /// Wall seconds between checkpoints of the native runs it executes
    /// (no part of any key: it changes no result).
    pub checkpoint_wall_s: f64,
}

/// The store's lock, released (the lock file removed) when dropped.
#[derive(Debug)]
pub struct StoreLock {
    path: PathBuf,
    /// A stale lock found and replaced, described.
    pub replaced_stale: Option<String>,
}

impl Drop for StoreLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Contents of the lock file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LockInfo {
    /// Process id of the holder.
    pub pid: u32,
    /// Its host.
    pub host: String,
    /// Since when (UTC).
    pub since_utc: String,
    /// What it runs.
    pub command: String,
}

impl Store {
    /// Open (create if needed) the store at `root`.
    pub fn open(root: &Path) -> Result<Store> {
        std::fs::create_dir_all(root.join("runs"))
            .with_context(|| format!("cannot create the store {}", root.display()))?;
        std::fs::create_dir_all(root.join("states"))
            .with_context(|| format!("cannot create {}", root.join("states").display()))?;
        let meta = root.join("store.json");
        if meta.exists() {
            let text = std::fs::read_to_string(&meta)
                .with_context(|| format!("cannot read {}", meta.display()))?;
            let want = serde_json::to_string(&StoreDescription::current())
                .expect("a description serialises");
            let found: StoreDescription = crate::json::from_str(&text).with_context(|| {
                format!(
                    "{}: not a store description (expected {want})",
                    meta.display()
                )
            })?;
            if found != StoreDescription::current() {
                bail!(
                    "{}: expected {want}, found {}",
                    meta.display(),
                    serde_json::to_string(&found).expect("a description serialises")
                );
            }
        } else {
            crate::files::output::write_atomic(
                &meta,
                serde_json::to_string(&StoreDescription::current())
                    .expect("a description serialises")
                    .as_bytes(),
            )?;
        }
        Ok(Store {
            root: root.to_path_buf(),
            checkpoint_wall_s: crate::cell::shearcell::DEFAULT_CHECKPOINT_WALL_S,
        })
    }

    /// Take the store's lock for `command`. A lock of a process that is
    /// gone (same host, no such pid) is stale: it is replaced, and said so in
    /// [`StoreLock::replaced_stale`]. A live holder is an error naming it.
    pub fn lock(&self, command: &str) -> Result<StoreLock> {
        let path = self.root.join("lock");
        let me = LockInfo {
            pid: std::process::id(),
            host: hostname(),
            since_utc: utc_now(),
            command: command.into(),
        };
        let mut replaced = None;
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    use std::io::Write;
                    f.write_all(serde_json::to_string(&me)?.as_bytes())
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    return Ok(StoreLock {
                        path,
                        replaced_stale: replaced,
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    let holder: Option<LockInfo> = serde_json::from_str(&text).ok();
                    match holder {
                        Some(h) if h.host == me.host && !pid_alive(h.pid) => {
                            replaced = Some(format!(
                                "stale lock of pid {} on {} (`{}`, since {}): that process is gone, lock replaced",
                                h.pid, h.host, h.command, h.since_utc
                            ));
                            std::fs::remove_file(&path).with_context(|| {
                                format!("cannot remove the stale lock {}", path.display())
                            })?;
                        }
                        Some(h) => bail!(
                            "the store {} is locked by pid {} on {} (`{}`, since {}); if that process is gone, remove {}",
                            self.root.display(),
                            h.pid,
                            h.host,
                            h.command,
                            h.since_utc,
                            path.display()
                        ),
                        None if text.is_empty() => {
                            // A lock being written this instant, or left empty
                            // by a crash between create and write.
                            replaced = Some(format!("empty lock file {} replaced", path.display()));
                            std::fs::remove_file(&path).ok();
                        }
                        None => bail!(
                            "{}: not a lock file ({text:?}); remove it if no sweep is running",
                            path.display()
                        ),
                    }
                }
                Err(e) => {
                    return Err(e).with_context(|| format!("cannot create {}", path.display()))
                }
            }
        }
        bail!("cannot take the lock {}", path.display())
    }

    /// Folder of run `key`.
    pub fn run_root(&self, key: &str) -> PathBuf {
        self.root.join("runs").join(key)
    }

    /// The run directory of a spec (inside its run folder).
    pub fn run_dir(&self, spec: &RunSpec) -> PathBuf {
        self.run_root(&spec.key()).join(spec.label())
    }

    /// Folder of the prepared state of `case`.
    pub fn state_dir(&self, case: &Case) -> PathBuf {
        self.root.join("states").join(format!(
            "{}-{}",
            sanitize(&case.spec.name),
            &case_sha256(case)[..12]
        ))
    }

    /// Add a run (a no-op when its key is already there); returns the key.
    pub fn add(&self, spec: &RunSpec) -> Result<String> {
        let key = spec.key();
        let dir = self.run_root(&key);
        let spec_path = dir.join("spec.json");
        if spec_path.exists() {
            let old = self.spec(&key)?;
            if &old == spec {
                return Ok(key);
            }
            if !old.same_run(spec) {
                bail!(
                    "{}: holds another run under the same key (hash collision?)",
                    spec_path.display()
                );
            }
            // Another goal for the same run: record it, and let a finished
            // run go on from its checkpoint (it stops at once if the new
            // goal is met already).
            crate::files::output::write_atomic(
                &spec_path,
                serde_json::to_string_pretty(spec)?.as_bytes(),
            )?;
            let mut st = self.status(&key)?;
            if st.state == RunState::Done {
                st.state = RunState::Pending;
                self.set_status(&key, &st)?;
            }
            return Ok(key);
        }
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        crate::files::output::write_atomic(
            &dir.join("status.json"),
            serde_json::to_string_pretty(&Status::pending())?.as_bytes(),
        )?;
        crate::files::output::write_atomic(
            &spec_path,
            serde_json::to_string_pretty(spec)?.as_bytes(),
        )?;
        Ok(key)
    }

    /// The spec of run `key`.
    pub fn spec(&self, key: &str) -> Result<RunSpec> {
        check_key(key)?;
        let p = self.run_root(key).join("spec.json");
        let text =
            std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
        crate::json::from_str(&text).with_context(|| format!("{}: not a run spec", p.display()))
    }

    /// The status of run `key`.
    pub fn status(&self, key: &str) -> Result<Status> {
        check_key(key)?;
        let p = self.run_root(key).join("status.json");
        let text =
            std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
        crate::json::from_str(&text).with_context(|| format!("{}: not a run status", p.display()))
    }

    /// Write the status of run `key`.
    pub fn set_status(&self, key: &str, status: &Status) -> Result<()> {
        check_key(key)?;
        let mut s = status.clone();
        s.updated_utc = utc_now();
        crate::files::output::write_atomic(
            &self.run_root(key).join("status.json"),
            serde_json::to_string_pretty(&s)?.as_bytes(),
        )
    }

    /// Mark run `key` failed with `reason` (keeping its attempts).
    pub fn fail(&self, key: &str, reason: &str) -> Result<()> {
        let mut s = self.status(key)?;
        s.state = RunState::Failed {
            reason: reason.to_string(),
        };
        self.set_status(key, &s)
    }

    /// Move the runs of a store written before goals were left out of the
    /// keys ([`RunSpec::key`]) to their keys of today: parents first, each
    /// child's `parent` rewritten to its parent's new key. Returns the moves
    /// (old key, new key). A run whose new key is taken already is refused.
    /// Call it holding the store's lock.
    pub fn rekey_goals(&self) -> Result<Vec<(String, String)>> {
        let mut specs: Vec<(String, RunSpec)> = Vec::new();
        for e in self.list()? {
            if e.spec.until_steady.is_some() && e.spec.legacy_key() == e.key {
                specs.push((e.key, e.spec));
            }
        }
        specs.sort_by_key(|(_, s)| s.parent.is_some());
        let mut moves: Vec<(String, String)> = Vec::new();
        for (old, mut spec) in specs {
            if let Some(p) = &spec.parent {
                if let Some((_, new)) = moves.iter().find(|(o, _)| o == p) {
                    spec.parent = Some(new.clone());
                }
            }
            if let Some(new) = self.move_run(&old, &spec, "of an older store layout")? {
                moves.push((old, new));
            }
        }
        Ok(moves)
    }

    /// Give the branches of a store written before keys held the branch
    /// point ([`RunSpec::parent_step`]) their point and their key of today:
    /// the step its `run.json` records for a branch that has started, the
    /// parent's last checkpoint for one that has not (where the parent is
    /// done; others wait). Returns the moves (old key, new key). Call it
    /// holding the store's lock, after [`Store::rekey_goals`].
    pub fn rekey_branch_points(&self) -> Result<Vec<(String, String)>> {
        let mut moves = Vec::new();
        for e in self.list()? {
            let (Some(pk), None) = (&e.spec.parent, e.spec.parent_step) else {
                continue;
            };
            let dir = self.run_dir(&e.spec);
            let step = if dir.join("run.json").exists() {
                shearcell::branch_step(&dir)?
            } else if self.status(pk).is_ok_and(|s| s.state == RunState::Done) {
                Some(shearcell::last_step(&self.run_dir(&self.spec(pk)?))?)
            } else {
                None
            };
            let Some(step) = step else { continue };
            let mut spec = e.spec.clone();
            spec.parent_step = Some(step);
            if let Some(new) = self.move_run(&e.key, &spec, "keyed without its branch point")? {
                moves.push((e.key, new));
            }
        }
        Ok(moves)
    }

    /// Move run `old` to the key of `spec` (written as its spec); `None`
    /// when that is its key already. Refused when the new key is taken or
    /// the run is running.
    fn move_run(&self, old: &str, spec: &RunSpec, why: &str) -> Result<Option<String>> {
        let new = spec.key();
        if new == old {
            return Ok(None);
        }
        let (from, to) = (self.run_root(old), self.run_root(&new));
        if to.exists() {
            bail!(
                "{}: a run {why}, but its key of today {new} is taken; move one of them away",
                from.display()
            );
        }
        if let RunState::Running { pid, host, .. } = self.status(old)?.state {
            if host != hostname() || pid_alive(pid) {
                bail!(
                    "{}: a run {why}, running in pid {pid} on {host}; stop it before this store is used",
                    from.display()
                );
            }
        }
        std::fs::rename(&from, &to)
            .with_context(|| format!("cannot move {} to {}", from.display(), to.display()))?;
        crate::files::output::write_atomic(
            &to.join("spec.json"),
            serde_json::to_string_pretty(spec)?.as_bytes(),
        )?;
        Ok(Some(new))
    }

    /// Every run in the store, sorted by case, code, laws, volume, replica.
    /// A run folder without a readable spec is reported as an error.
    pub fn list(&self) -> Result<Vec<Entry>> {
        let dir = self.root.join("runs");
        let mut out = Vec::new();
        for e in
            std::fs::read_dir(&dir).with_context(|| format!("cannot list {}", dir.display()))?
        {
            let e = e.with_context(|| format!("cannot list {}", dir.display()))?;
            let key = e.file_name().to_string_lossy().to_string();
            if !e.path().join("spec.json").exists() {
                continue; // a run being added
            }
            out.push(Entry {
                spec: self.spec(&key)?,
                status: self.status(&key)?,
                key,
            });
        }
        out.sort_by(|a, b| {
            (&a.spec.case, &a.spec.code, &a.spec.laws)
                .cmp(&(&b.spec.case, &b.spec.code, &b.spec.laws))
                .then(a.spec.volume_nl.total_cmp(&b.spec.volume_nl))
                .then(a.spec.replica.cmp(&b.spec.replica))
        });
        Ok(out)
    }

    /// The `store ls` table.
    pub fn table(&self) -> Result<String> {
        self.table_of(None)
    }

    /// The table of the runs with the given keys (all runs for `None`).
    pub fn table_of(&self, keys: Option<&[String]>) -> Result<String> {
        let mut s = format!(
            "{:<16} {:<16} {:<9} {:<8} {:>9} {:>3} {:>8} {:>9}  state\n",
            "key", "case", "code", "laws", "V_b [nl]", "r", "t [s]", "progress"
        );
        for e in self.list()? {
            if keys.is_some_and(|k| !k.contains(&e.key)) {
                continue;
            }
            let progress = match (&e.status.state, e.status.progress) {
                (RunState::Done, _) => "100 %".to_string(),
                (_, Some((d, t))) if t > 0 => format!("{:.0} %", 100.0 * d as f64 / t as f64),
                _ => "-".into(),
            };
            s.push_str(&format!(
                "{:<16} {:<16} {:<9} {:<8} {:>9} {:>3} {:>8} {:>9}  {}{}\n",
                e.key,
                e.spec.case,
                e.spec.code,
                e.spec.laws,
                e.spec.volume_nl,
                e.spec.replica,
                e.spec.duration_s,
                progress,
                e.status.shown(),
                if e.status.attempts > 1 {
                    format!(" ({} attempts)", e.status.attempts)
                } else {
                    String::new()
                }
            ));
        }
        Ok(s)
    }
}

/// SHA-256 (hex) of a case's resolved TOML.
pub fn case_sha256(case: &Case) -> String {
    Sha256::digest(case.to_toml().as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Now, UTC, RFC 3339 to the second.
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    utc_of(secs)
}

/// Seconds since 1970 as UTC RFC 3339 (days to civil date after Howard
/// Hinnant, "chrono-Compatible Low-Level Date Algorithms").
pub fn utc_of(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem % 3600) / 60,
        rem % 60
    )
}

/// A run key is 16 lowercase hexadecimal digits ([`RunSpec::key`]); any
/// other text (say `../../x`) is refused before it becomes a path.
pub fn check_key(key: &str) -> Result<()> {
    if key.len() == 16
        && key
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    {
        Ok(())
    } else {
        bail!("run key {key:?}: expected 16 lowercase hexadecimal digits (see `wetcell store ls`)")
    }
}

/// The physics version, as native run specs record it: a commit that
/// changes no result keeps every native key.
pub fn physics_id() -> String {
    format!("physics {}", crate::PHYSICS_VERSION)
}

/// What a run spec of `code` records of wetcell: [`physics_id`] for the
/// native engine, [`wetcell_id`] for the codes whose input wetcell writes.
pub fn wetcell_id_for(code: &str) -> String {
    if code == "native" {
        physics_id()
    } else {
        wetcell_id()
    }
}

/// wetcell's version and commit, as run specs of external codes record them.
pub fn wetcell_id() -> String {
    format!("{} {}", env!("CARGO_PKG_VERSION"), crate::COMMIT)
}

/// The prepared state of a replica: replica 0 is the state itself; replica
/// `k > 0` adds to every free particle's velocity a perturbation of 1e-6 m/s
/// per component, uniform in [-1, 1] times that, drawn from ChaCha8 seeded
/// with `seed` (the sheared flow forgets it within a fraction of a second,
/// so replicas are independent samples of the same steady state).
pub fn replica_state(st: &state::State, seed: u64) -> state::State {
    use rand::{Rng, SeedableRng};
    let mut out = st.clone();
    if seed == 0 {
        return out;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for p in out.particles.iter_mut() {
        if matches!(p.motion, wetcell_engine::Motion::Free) {
            for c in 0..3 {
                p.velocity[c] += 1e-6 * rng.gen_range(-1.0..1.0);
            }
        }
    }
    out
}

/// The seed of replica `k` of a case (0 for `k == 0`).
pub fn replica_seed(case_sha: &str, k: u32) -> u64 {
    if k == 0 {
        return 0;
    }
    let h = Sha256::digest(format!("{case_sha} replica {k}").as_bytes());
    u64::from_le_bytes(h[..8].try_into().expect("8 bytes")) | 1
}

/// Run `key` to its end in this process with `threads` threads: a native
/// run of the case's laws continues from its checkpoint when it has one;
/// the other runs (LIGGGHTS, YADE, native with YADE's laws) have no
/// checkpoint and start again from their first step. The status moves to
/// running, then done or failed; `progress(done, total)` is called as steps
/// are done. Returns the summary.
pub fn execute(
    store: &Store,
    key: &str,
    threads: usize,
    executor: &str,
    progress: &mut (dyn FnMut(u64, u64) + Send),
) -> Result<ShearSummary> {
    Ok(execute_turn(store, key, threads, executor, None, progress)?.ended())
}

/// [`execute`] for one turn of about `turn_s` seconds of shear where given:
/// a native run then pauses at a checkpoint on its snapshot grid and reads
/// [`RunState::Paused`] until its next turn, which is not a new attempt.
pub fn execute_turn(
    store: &Store,
    key: &str,
    threads: usize,
    executor: &str,
    turn_s: Option<f64>,
    progress: &mut (dyn FnMut(u64, u64) + Send),
) -> Result<Turn> {
    let spec = store.spec(key)?;
    let mut status = store.status(key)?;
    if status.state == RunState::Done {
        let s = read_summary(&store.run_dir(&spec))?;
        return Ok(Turn::Ended(Box::new(s)));
    }
    if let RunState::Failed { reason } = &status.state {
        status.past_failures.push(reason.clone());
    }
    if !matches!(status.state, RunState::Paused { .. }) {
        status.attempts += 1;
    }
    status.state = RunState::Running {
        pid: std::process::id(),
        host: hostname(),
        executor: executor.into(),
    };
    store.set_status(key, &status)?;
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        execute_inner(store, &spec, threads, turn_s, progress)
    }))
    .unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "panic".into());
        Err(anyhow::anyhow!("panicked: {msg}"))
    });
    match result {
        Ok(Turn::Ended(s)) => {
            status.state = RunState::Done;
            status.progress = Some((s.steps, s.steps));
            store.set_status(key, &status)?;
            Ok(Turn::Ended(s))
        }
        Ok(Turn::Paused { at_s }) => {
            // The progress as the run last wrote it.
            status.progress = store.status(key).ok().and_then(|s| s.progress);
            status.state = RunState::Paused { at_s };
            store.set_status(key, &status)?;
            Ok(Turn::Paused { at_s })
        }
        Err(e) => {
            status.state = RunState::Failed {
                reason: format!("{e:#}"),
            };
            // On a full disk even this may fail: the run then reads as
            // interrupted and is retried all the same.
            if let Err(e2) = store.set_status(key, &status) {
                eprintln!("cannot record the failure of run {key}: {e2:#}");
            }
            Err(e)
        }
    }
}

/// A run directory's summary.
pub fn read_summary(dir: &Path) -> Result<ShearSummary> {
    let p = dir.join("summary.json");
    let text =
        std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
    crate::json::from_str(&text).with_context(|| format!("{}: not a run summary", p.display()))
}

fn execute_inner(
    store: &Store,
    spec: &RunSpec,
    threads: usize,
    turn_s: Option<f64>,
    progress: &mut (dyn FnMut(u64, u64) + Send),
) -> Result<Turn> {
    let dir = store.run_dir(spec);
    let code = crate::codes::CodeName::parse(&spec.code, "run spec code")?;
    let laws = crate::codes::Laws::parse(&spec.laws, "run spec laws")?;
    let native = run::is_native_run(code, laws);
    let opts = ShearOptions {
        volume_m3: spec.volume_nl * 1e-12,
        duration_s: spec.duration_s,
        threads,
        snapshots: spec.snapshots,
        until_steady: spec.until_steady,
        keep_checkpoints: spec.keep_checkpoints,
        checkpoint_wall_s: store.checkpoint_wall_s,
        ..ShearOptions::default()
    };
    let start = if native && dir.join("checkpoint.bin").exists() {
        run::Start::Resume {
            duration_s: spec.until_steady.map(|_| spec.duration_s),
            until_steady: spec.until_steady,
        }
    } else {
        if native && dir.exists() {
            // A start killed before its first checkpoint: begin again (a
            // job run starts again by itself).
            std::fs::remove_dir_all(&dir)
                .with_context(|| format!("cannot remove {}", dir.display()))?;
        }
        match &spec.parent {
            Some(pk) => {
                let pspec = store.spec(pk)?;
                if store.status(pk)?.state != RunState::Done {
                    bail!("its parent run {pk} ({}) is not done", pspec.describe());
                }
                let pdir = store.run_dir(&pspec);
                let variant = if spec.settings.is_empty() {
                    None
                } else {
                    let p = pdir.join("state.csv");
                    Some(Box::new(
                        spec.case_over(&shearcell::read_case(&state::read(&p)?, &p)?)?,
                    ))
                };
                run::Start::Branch {
                    parent: pdir,
                    at: spec.parent_step.map_or(BranchPoint::End, BranchPoint::Step),
                    variant,
                }
            }
            None => {
                // The replica's state with the spec's settings, as the run
                // starts from it.
                let st_path = store.state_path_of(spec)?;
                let start_state = store.run_root(&spec.key()).join("initial-state.csv");
                let st = state::read(&st_path)?;
                let mut st0 = replica_state(&st, spec.seed);
                if !spec.settings.is_empty() {
                    st0.case_toml = spec
                        .case_over(&shearcell::read_case(&st, &st_path)?)?
                        .to_toml();
                }
                state::write(&start_state, &st0)?;
                run::Start::State(start_state)
            }
        }
    };
    let spec = run::Spec {
        code,
        laws,
        start,
        opts,
        keep_work: false,
    };
    run::Runner::open(&spec, &dir)?.run_turn(turn_s, progress)
}

impl Store {
    /// The prepared state file a spec starts from (checked against its hash).
    pub fn state_path_of(&self, spec: &RunSpec) -> Result<PathBuf> {
        let dir = self.root.join("states");
        for e in
            std::fs::read_dir(&dir).with_context(|| format!("cannot list {}", dir.display()))?
        {
            let p = e?.path().join("state.csv");
            if p.exists()
                && p.parent()
                    .and_then(|d| d.file_name())
                    .is_some_and(|n| n.to_string_lossy().ends_with(&spec.case_sha256[..12]))
            {
                let st = state::read(&p)?;
                if st.hash() != spec.state_sha256 {
                    bail!(
                        "{}: state hash {} differs from the run's {} (the prepared state was replaced)",
                        p.display(),
                        st.hash(),
                        spec.state_sha256
                    );
                }
                return Ok(p);
            }
        }
        bail!(
            "no prepared state for case `{}` (hash {}) in {}",
            spec.case,
            &spec.case_sha256[..12],
            dir.display()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_paused_status_round_trips_and_shows_where_it_waits() {
        let mut st = Status::pending();
        st.state = RunState::Paused { at_s: 12.5 };
        let json = serde_json::to_string(&st).unwrap();
        assert!(json.contains(r#""state":"paused""#), "{json}");
        let back: Status = serde_json::from_str(&json).unwrap();
        assert_eq!(back.state, st.state);
        assert_eq!(back.shown(), "paused at 12.500 s");
    }

    /// `store.json` is written and read as a typed description: a new
    /// store writes the layout's, reopening it works, and another format,
    /// another version, a missing field or text that is not JSON are each
    /// refused with the file's name, what was expected and (where it is a
    /// description) what was found. Nothing in the store is touched.
    #[test]
    fn a_store_description_of_another_layout_is_refused_naming_the_file() {
        let d = tempfile::tempdir().unwrap();
        Store::open(d.path()).unwrap();
        let meta = d.path().join("store.json");
        let written = std::fs::read_to_string(&meta).unwrap();
        assert_eq!(written, r#"{"format":"wetcell-store","version":1}"#);
        Store::open(d.path()).unwrap();
        for (text, found) in [
            (
                r#"{"format":"other","version":1}"#,
                Some(r#""format":"other""#),
            ),
            (
                r#"{"format":"wetcell-store","version":2}"#,
                Some(r#""version":2"#),
            ),
            (r#"{"format":"wetcell-store"}"#, None),
            ("not json", None),
        ] {
            std::fs::write(&meta, text).unwrap();
            let Err(e) = Store::open(d.path()) else {
                panic!("{text}: opened");
            };
            let e = format!("{e:#}");
            assert!(e.contains(&meta.display().to_string()), "{e}");
            assert!(
                e.contains(r#"expected {"format":"wetcell-store","version":1}"#),
                "{e}"
            );
            if let Some(f) = found {
                assert!(e.contains(f), "{e}");
            }
            assert_eq!(std::fs::read_to_string(&meta).unwrap(), text);
        }
    }

    #[test]
    fn utc_of_known_dates() {
        assert_eq!(utc_of(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 12:34:56 UTC (a leap day).
        assert_eq!(utc_of(951_827_696), "2000-02-29T12:34:56Z");
        // `date -u -d @1797206400`: Mon Dec 14 00:00:00 UTC 2026.
        assert_eq!(utc_of(1_797_206_400), "2026-12-14T00:00:00Z");
    }

    fn spec() -> RunSpec {
        RunSpec {
            profile: "smoke".into(),
            case: "smoke".into(),
            case_sha256: "ab".repeat(32),
            state_sha256: "cd".repeat(32),
            code: "native".into(),
            laws: "profile".into(),
            volume_nl: 20.0,
            replica: 0,
            seed: 0,
            duration_s: 1.0,
            snapshots: true,
            wetcell: "0.1.0 abc".into(),
            code_version: "native".into(),
            parent: None,
            parent_step: None,
            until_steady: None,
            keep_checkpoints: false,
            role: None,
            settings: Vec::new(),
        }
    }

    fn steady_spec(precision: f64, max_s: f64) -> RunSpec {
        RunSpec {
            duration_s: max_s,
            until_steady: Some(crate::analysis::plateau::Criteria {
                precision,
                ..Default::default()
            }),
            role: Some("branch".into()),
            ..spec()
        }
    }

    #[test]
    fn key_of_a_run_until_steady_leaves_out_its_goal() {
        let a = steady_spec(0.04, 200.0);
        assert_eq!(a.key(), steady_spec(0.02, 300.0).key());
        assert!(a.same_run(&steady_spec(0.02, 300.0)));
        // Everything else still changes it, and a fixed-duration run is
        // another run.
        let mut b = steady_spec(0.04, 200.0);
        b.volume_nl = 21.0;
        assert_ne!(b.key(), a.key());
        let mut b = steady_spec(0.04, 200.0);
        b.parent = Some("0123456789abcdef".into());
        assert_ne!(b.key(), a.key());
        let mut c = b.clone();
        c.parent_step = Some(738_340);
        assert_ne!(c.key(), b.key());
        assert_ne!(spec().key(), a.key());
        assert!(!spec().same_run(&a));
    }

    #[test]
    fn a_new_goal_updates_the_spec_and_lets_a_finished_run_go_on() {
        let d = tempfile::tempdir().unwrap();
        let s = Store::open(d.path()).unwrap();
        let k = s.add(&steady_spec(0.04, 200.0)).unwrap();
        let mut st = s.status(&k).unwrap();
        st.state = RunState::Done;
        s.set_status(&k, &st).unwrap();
        // The same goal: nothing changes.
        assert_eq!(s.add(&steady_spec(0.04, 200.0)).unwrap(), k);
        assert_eq!(s.status(&k).unwrap().state, RunState::Done);
        // A tighter one: the same key, the new goal, pending again.
        assert_eq!(s.add(&steady_spec(0.02, 200.0)).unwrap(), k);
        assert_eq!(s.spec(&k).unwrap(), steady_spec(0.02, 200.0));
        assert_eq!(s.status(&k).unwrap().state, RunState::Pending);
    }

    #[test]
    fn rekey_goals_moves_a_session_6_store_with_its_parents() {
        let d = tempfile::tempdir().unwrap();
        let s = Store::open(d.path()).unwrap();
        // Write a parent and a child as session 6 did: keyed with the goal.
        let mut pre = steady_spec(0.05, 200.0);
        pre.role = Some("pre-shear".into());
        pre.volume_nl = 0.0;
        let old_pre = pre.legacy_key();
        let mut child = steady_spec(0.02, 200.0);
        child.parent = Some(old_pre.clone());
        let old_child = child.legacy_key();
        for (k, sp) in [(&old_pre, &pre), (&old_child, &child)] {
            let dir = s.run_root(k);
            std::fs::create_dir_all(dir.join("run")).unwrap();
            std::fs::write(dir.join("run/marker"), k.as_bytes()).unwrap();
            std::fs::write(dir.join("spec.json"), serde_json::to_string(sp).unwrap()).unwrap();
            std::fs::write(
                dir.join("status.json"),
                serde_json::to_string(&Status::pending()).unwrap(),
            )
            .unwrap();
        }
        let moves = s.rekey_goals().unwrap();
        assert_eq!(moves.len(), 2, "{moves:?}");
        let new_pre = pre.key();
        child.parent = Some(new_pre.clone());
        let new_child = child.key();
        assert_eq!(
            moves,
            vec![
                (old_pre.clone(), new_pre.clone()),
                (old_child.clone(), new_child.clone())
            ]
        );
        assert!(!s.run_root(&old_pre).exists());
        assert_eq!(
            s.spec(&new_child).unwrap().parent.as_deref(),
            Some(new_pre.as_str())
        );
        assert_eq!(
            std::fs::read_to_string(s.run_root(&new_child).join("run/marker")).unwrap(),
            old_child
        );
        // Once moved, adding the same specs finds them.
        assert_eq!(s.add(&pre).unwrap(), new_pre);
        assert_eq!(s.add(&child).unwrap(), new_child);
        assert!(s.rekey_goals().unwrap().is_empty());
    }

    #[test]
    fn key_changes_with_every_input() {
        let a = spec();
        let k = a.key();
        assert_eq!(k.len(), 16);
        assert_eq!(k, spec().key(), "the key is a function of the inputs");
        let mut b = spec();
        b.volume_nl = 20.000001;
        assert_ne!(b.key(), k);
        let mut b = spec();
        b.replica = 1;
        assert_ne!(b.key(), k);
        let mut b = spec();
        b.code_version = "native 2".into();
        assert_ne!(b.key(), k);
        let mut b = spec();
        b.wetcell = "0.1.0 def".into();
        assert_ne!(b.key(), k);
    }

    #[test]
    fn lock_refuses_a_live_holder_and_replaces_a_stale_one() {
        let d = tempfile::tempdir().unwrap();
        let s = Store::open(d.path()).unwrap();
        let l = s.lock("test").unwrap();
        assert!(l.replaced_stale.is_none());
        let e = s.lock("second").unwrap_err().to_string();
        assert!(e.contains("is locked by pid"), "{e}");
        assert!(e.contains(&std::process::id().to_string()), "{e}");
        drop(l);
        // A lock left by a process that is gone: pid beyond pid_max.
        let stale = LockInfo {
            pid: 4_194_399,
            host: hostname(),
            since_utc: "2026-01-01T00:00:00Z".into(),
            command: "sweep".into(),
        };
        std::fs::write(
            d.path().join("lock"),
            serde_json::to_string(&stale).unwrap(),
        )
        .unwrap();
        let l = s.lock("third").unwrap();
        let msg = l.replaced_stale.clone().unwrap();
        assert!(msg.contains("stale lock of pid 4194399"), "{msg}");
    }

    #[test]
    fn add_is_idempotent_and_list_shows_pending() {
        let d = tempfile::tempdir().unwrap();
        let s = Store::open(d.path()).unwrap();
        let k1 = s.add(&spec()).unwrap();
        let k2 = s.add(&spec()).unwrap();
        assert_eq!(k1, k2);
        let l = s.list().unwrap();
        assert_eq!(l.len(), 1);
        assert_eq!(l[0].status.state, RunState::Pending);
        assert!(s.table().unwrap().contains("pending"));
        s.fail(&k1, "disk full").unwrap();
        assert!(s.table().unwrap().contains("failed: disk full"));
    }

    #[test]
    fn replica_zero_is_the_state_and_others_differ_reproducibly() {
        let st = state::State {
            case_name: "x".into(),
            case_toml: String::new(),
            time: 0.0,
            particles: vec![wetcell_engine::ParticleInit {
                id: 1,
                radius: 1e-3,
                density: 2500.0,
                position: wetcell_engine::DVec3::ZERO,
                velocity: wetcell_engine::DVec3::ZERO,
                spin: wetcell_engine::DVec3::ZERO,
                motion: wetcell_engine::Motion::Free,
            }],
            groups: vec![state::Group::Mobile],
        };
        assert_eq!(
            replica_state(&st, 0).particles[0].velocity,
            st.particles[0].velocity
        );
        let seed = replica_seed("abc", 1);
        assert_ne!(seed, 0);
        let a = replica_state(&st, seed).particles[0].velocity;
        let b = replica_state(&st, seed).particles[0].velocity;
        assert_eq!(a, b);
        assert!(a.length() > 0.0 && a.abs().max_element() <= 1e-6);
        assert_ne!(replica_seed("abc", 2), seed);
    }
}
