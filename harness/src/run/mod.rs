//! The one runner: a run spec (case and state, code, laws, volume, duration,
//! start point) becomes a run directory. `wetcell run`, `reproduce`,
//! `shear`, `sweep` and `store exec` all go through [`Runner`]; the bench
//! builds its jobs with [`job`] and times its own loop (it measures stages,
//! not results).
//!
//! Two ways to run, chosen here and nowhere else:
//!
//! - the native engine with the case's own laws runs a [`ShearRun`]: it
//!   checkpoints, resumes, branches and stops when steady;
//! - any other (code, laws) pair runs the common [`Job`] of the cell through
//!   the code's adapter ([`wetcell_adapters::run_job`]) in `dir/work`, from
//!   the first step, and its outputs go through the common tables
//!   ([`shearcell::write_crosscode_outputs`]).
//!
//! Both run the same engine configuration ([`shearcell::shear_config`]), so
//! the native engine's numbers of a 360 degree cell are the same whichever
//! command ran it.

use crate::case::Case;
use crate::cell::shearcell::{self, BranchPoint, ShearOptions, ShearRun, ShearSummary, Turn};
use crate::codes::{CodeName, Laws};
use crate::files::state::{self, State};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use wetcell_adapters::Job;

/// Where a run starts.
#[derive(Clone, Debug)]
pub enum Start {
    /// From a prepared state file (its embedded case is the run's case).
    State(PathBuf),
    /// A native run continued from the checkpoint in its directory, with a
    /// new duration or steady-state goal where given.
    Resume {
        /// The run's new duration, s (None: as recorded).
        duration_s: Option<f64>,
        /// Switch the run to stop when steady by these criteria.
        until_steady: Option<crate::analysis::plateau::Criteria>,
    },
    /// A native run branched from a checkpoint of the native run in
    /// `parent`, with the case `variant` (other laws) where given.
    Branch {
        /// The parent's run directory.
        parent: PathBuf,
        /// Which of its checkpoints.
        at: BranchPoint,
        /// The branch's case (None: the parent's).
        variant: Option<Box<Case>>,
    },
}

/// One run: what to run and how.
#[derive(Clone, Debug)]
pub struct Spec {
    /// The code.
    pub code: CodeName,
    /// The contact laws.
    pub laws: Laws,
    /// Where it starts.
    pub start: Start,
    /// Volume, duration, threads, snapshots, steady-state goal, checkpoints
    /// (the native run's options; a job run takes volume, duration and
    /// threads from them).
    pub opts: ShearOptions,
    /// Keep the external code's own files in `dir/work` after a job run
    /// (the run store removes them).
    pub keep_work: bool,
}

/// A run ready to go in its directory.
pub enum Runner {
    /// The native engine with the case's laws.
    Native(Box<ShearRun>),
    /// A (code, laws) job through the code's adapter.
    Job(Box<JobRun>),
}

/// A run through a code's adapter.
pub struct JobRun {
    /// The code.
    pub code: CodeName,
    /// Its adapter.
    pub adapter: Box<dyn wetcell_adapters::Code>,
    /// The laws.
    pub laws: Laws,
    /// The job (laws applied).
    pub job: Job,
    /// The run's case.
    pub case: Case,
    /// The state it starts from.
    pub state: State,
    /// Bridge volume, m^3.
    pub volume_m3: f64,
    /// The run directory.
    pub dir: PathBuf,
    /// Keep `dir/work`.
    pub keep_work: bool,
}

/// The common job of the shear cell of `case` from `st` with `laws` (every
/// code runs this one: [`shearcell::crosscode_job`] with the laws applied).
pub fn job(case: &Case, st: &State, laws: Laws, volume_m3: f64, duration_s: f64) -> Result<Job> {
    Ok(laws.apply(&shearcell::crosscode_job(case, st, volume_m3, duration_s)?))
}

/// Whether (code, laws) runs as a checkpointed native [`ShearRun`] (the
/// native engine with the case's own laws); every other run is a job.
pub fn is_native_run(code: CodeName, laws: Laws) -> bool {
    code == CodeName::Native && laws == Laws::Profile
}

impl Spec {
    /// [`is_native_run`] of this spec.
    pub fn is_native_run(&self) -> bool {
        is_native_run(self.code, self.laws)
    }
}

impl Runner {
    /// Set up `spec` in `dir`: a native run started, resumed or branched
    /// there, or a job built for its code (refused with the adapter's reason
    /// when the code cannot express it).
    pub fn open(spec: &Spec, dir: &Path) -> Result<Runner> {
        if spec.is_native_run() {
            let run = match &spec.start {
                Start::State(p) => ShearRun::start(p, spec.opts.clone(), dir)?,
                Start::Resume {
                    duration_s,
                    until_steady,
                } => {
                    let mut r = ShearRun::resume_with(
                        dir,
                        Some(spec.opts.threads),
                        *duration_s,
                        *until_steady,
                    )?;
                    r.opts.checkpoint_wall_s = spec.opts.checkpoint_wall_s;
                    r
                }
                Start::Branch {
                    parent,
                    at,
                    variant,
                } => {
                    ShearRun::branch_with(parent, *at, variant.as_deref(), spec.opts.clone(), dir)?
                }
            };
            return Ok(Runner::Native(Box::new(run)));
        }
        let Start::State(p) = &spec.start else {
            anyhow::bail!(
                "{} with {} laws runs from a prepared state only: it has no checkpoint to resume or branch from",
                spec.code,
                spec.laws
            );
        };
        let st = state::read(p)?;
        let case = shearcell::read_case(&st, p)?;
        shearcell::check_state(&st, &case, p)?;
        let job = job(
            &case,
            &st,
            spec.laws,
            spec.opts.volume_m3,
            spec.opts.duration_s,
        )?;
        let adapter = spec.code.open(spec.code.run_width(spec.opts.threads));
        adapter
            .check(&job)
            .with_context(|| format!("{} on `{}`", spec.code, job.name))?;
        Ok(Runner::Job(Box::new(JobRun {
            code: spec.code,
            adapter,
            laws: spec.laws,
            job,
            case,
            state: st,
            volume_m3: spec.opts.volume_m3,
            dir: dir.to_path_buf(),
            keep_work: spec.keep_work,
        })))
    }

    /// The run directory.
    pub fn dir(&self) -> &Path {
        match self {
            Runner::Native(r) => &r.dir,
            Runner::Job(j) => &j.dir,
        }
    }

    /// Run to the end, calling `progress(done, total)` with the steps of
    /// this run as they are done. Returns the run's summary (also in
    /// `dir/summary.json`).
    pub fn run(self, progress: &mut (dyn FnMut(u64, u64) + Send)) -> Result<ShearSummary> {
        Ok(self.run_turn(None, progress)?.ended())
    }

    /// Run one turn of about `turn_s` seconds of shear where given
    /// ([`ShearRun::run_turn`]: a native run pauses at its checkpoint); a
    /// job has no checkpoint and runs to its end.
    pub fn run_turn(
        self,
        turn_s: Option<f64>,
        progress: &mut (dyn FnMut(u64, u64) + Send),
    ) -> Result<Turn> {
        match self {
            Runner::Native(mut r) => r.run_turn(None, turn_s, progress),
            Runner::Job(j) => j.run(progress).map(|s| Turn::Ended(Box::new(s))),
        }
    }
}

impl JobRun {
    fn run(self, progress: &mut (dyn FnMut(u64, u64) + Send)) -> Result<ShearSummary> {
        let work = self.dir.join("work");
        if self.dir.exists() {
            // A job has no checkpoint: an earlier try starts again.
            std::fs::remove_dir_all(&self.dir)
                .with_context(|| format!("cannot remove {}", self.dir.display()))?;
        }
        std::fs::create_dir_all(&work)
            .with_context(|| format!("cannot create {}", work.display()))?;
        let steps = self.job.steps;
        progress(0, steps);
        // While the program runs, its progress file gives the steps done
        // (LIGGGHTS' and LAMMPS' torque rows, YADE's progress.txt).
        let code = self.adapter.as_ref();
        let stop = std::sync::atomic::AtomicBool::new(false);
        let o = std::thread::scope(|s| {
            if let Some(file) = code.progress_file().map(|f| work.join(f)) {
                let (stop, progress) = (&stop, &mut *progress);
                s.spawn(move || {
                    let mut last = 0;
                    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                        std::thread::sleep(std::time::Duration::from_millis(500));
                        match wetcell_adapters::steps_in(&file) {
                            Some(d) if d > last && d <= steps => {
                                last = d;
                                progress(d, steps);
                            }
                            _ => {}
                        }
                    }
                });
            }
            let o = wetcell_adapters::run_job(code, &self.job, Some(&work));
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
            o
        })?;
        let s = shearcell::write_crosscode_outputs(
            &self.dir,
            &self.case,
            &self.state,
            self.volume_m3,
            code.name(),
            self.laws,
            &o,
        )?;
        if !self.keep_work {
            std::fs::remove_dir_all(&work).ok();
        }
        progress(steps, steps);
        Ok(s)
    }
}

/// One planned run of a comparison: a code with its laws, or the reason it
/// is left out.
#[derive(Clone, Debug)]
pub struct Planned {
    /// The code.
    pub code: CodeName,
    /// Its laws.
    pub laws: Laws,
    /// Why it is left out (None: it runs).
    pub skipped: Option<String>,
}

/// The runs of a comparison of `codes` at one volume ([`crate::codes::plan`]:
/// every code its own laws, native also every peer's), each checked against
/// the code that owns its laws: a peer that cannot express the job (LAMMPS
/// and a bridge) is left out with the reason, and so is native's twin of it.
pub fn plan(
    case: &Case,
    st: &State,
    codes: &[CodeName],
    volume_m3: f64,
    duration_s: f64,
) -> Result<Vec<Planned>> {
    let mut out = Vec::new();
    for (code, laws) in crate::codes::plan(codes) {
        let owner = if code.is_external() {
            Some(code)
        } else if laws != Laws::Profile {
            codes
                .iter()
                .copied()
                .find(|c| c.is_external() && c.own_laws() == laws)
        } else {
            None
        };
        let skipped = match owner {
            Some(peer) => {
                let job = job(case, st, laws, volume_m3, duration_s)?;
                peer.open(1).check(&job).err().map(|e| e.to_string())
            }
            None => None,
        };
        out.push(Planned {
            code,
            laws,
            skipped,
        });
    }
    Ok(out)
}
