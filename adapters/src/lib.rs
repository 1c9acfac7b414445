//! Adapters that run external DEM codes on wetcell jobs.
//!
//! One trait, [`Code`], with the three steps every external code goes
//! through: write the input for a [`Job`] into a run directory, run the
//! program there, parse what it wrote into the common tables
//! ([`Trajectory`]). A job is the engine-level description of a run (the
//! native engine's [`Config`] and particles), so every code gets the very
//! same particles, packing and laws; a code that cannot express part of a
//! job refuses it with [`AdapterError::Unsupported`], naming what and why.
//!
//! Implemented: LIGGGHTS 3.8.0 ([`liggghts`]) and YADE 2023.02a ([`yade`])
//! for jobs of free, fixed, moving and rotating particles with the linear
//! laws, planes normal to an axis (LIGGGHTS) or of any normal (YADE), and
//! each code's own liquid bridge (easo; Willett_analytic); the micro cases
//! and shear cells with particle walls, with torques, angular momentum and
//! snapshots. Research notes and tested decks and scripts:
//! `adapters/liggghts/RESEARCH.md`, `adapters/yade/RESEARCH.md`.
#![warn(missing_docs)]

pub mod dump;
pub mod family;
pub mod lammps;
pub mod liggghts;
pub mod quote;
pub mod yade;

use std::path::{Path, PathBuf};
use wetcell_engine::{Config, DVec3, ParticleInit};

/// What a code is asked to run.
#[derive(Clone, Debug)]
pub struct Job {
    /// Job name (the micro case or run name).
    pub name: String,
    /// Laws, time step, boundaries, walls: the native engine's configuration.
    pub config: Config,
    /// The particles, with their motion.
    pub particles: Vec<ParticleInit>,
    /// Steps to run.
    pub steps: u64,
    /// Output every this many steps.
    pub every: u64,
    /// Write the particle trajectory (positions, velocities, spins, forces)
    /// at every output.
    pub trajectory: bool,
    /// Groups whose torque about z is written at every output: name and
    /// particle indices.
    pub torque_groups: Vec<(String, Vec<usize>)>,
    /// Particles whose total angular momentum about z is written with the
    /// torques at every output (empty: none), for the torque balance.
    pub momentum_group: Vec<usize>,
    /// Particle and contact snapshots every this many steps (0: none).
    pub snapshot_every: u64,
}

/// Torques about z on groups of particles at each output: for each group
/// the sum over its particles of `(x cross F + T)_z` (N m), the torque that
/// the rest of the system exerts on the group.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TorqueTable {
    /// Times, s.
    pub t: Vec<f64>,
    /// Group names.
    pub groups: Vec<String>,
    /// `values[k][g]`: torque on group g at output k, N m.
    pub values: Vec<Vec<f64>>,
    /// Angular momentum about z of the job's `momentum_group` at each
    /// output, kg m^2/s (empty when the job names no such group): the sum of
    /// `m (x v_y - y v_x) + I omega_z` with `I = 2/5 m r^2`.
    pub angular_momentum: Vec<f64>,
}

/// One particle of a snapshot.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapParticle {
    /// Index in the job's particle list.
    pub index: usize,
    /// Radius, m.
    pub radius: f64,
    /// Position, m.
    pub pos: DVec3,
    /// Velocity, m/s.
    pub vel: DVec3,
    /// Spin, rad/s.
    pub spin: DVec3,
}

/// One interaction of a snapshot (particle pairs only).
#[derive(Clone, Debug, PartialEq)]
pub struct SnapContact {
    /// First particle (index in the job's particle list).
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Branch vector from the centre of i to the centre of j, m.
    pub branch: DVec3,
    /// Total force on i from j, N.
    pub force: DVec3,
    /// Overlap `r_i + r_j - |branch|`, m (negative: the gap of a stretched
    /// liquid bridge).
    pub overlap: f64,
}

/// The particles and interactions at one time: the common table from which
/// the analysis coarse-grains fields (every code's snapshots are parsed into
/// it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Snapshot {
    /// Time, s.
    pub t: f64,
    /// Every particle.
    pub particles: Vec<SnapParticle>,
    /// Every interaction between particles.
    pub contacts: Vec<SnapContact>,
}

/// What a run produced, in the common tables.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Particle trajectory (when the job asked for it).
    pub trajectory: Option<Trajectory>,
    /// Group torques (when the job named groups).
    pub torques: Option<TorqueTable>,
    /// Snapshots (when the job asked for them), in time order.
    pub snapshots: Vec<Snapshot>,
}

/// Per-output state of every particle (in the job's particle order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Times, s (index 0 is the initial state).
    pub t: Vec<f64>,
    /// Positions per output and particle, m.
    pub pos: Vec<Vec<DVec3>>,
    /// Velocities, m/s.
    pub vel: Vec<Vec<DVec3>>,
    /// Spins, rad/s.
    pub spin: Vec<Vec<DVec3>>,
    /// Contact forces, N.
    pub force: Vec<Vec<DVec3>>,
}

/// What went wrong with an external code.
#[derive(Debug, thiserror::Error)]
pub enum AdapterError {
    /// The program is not installed.
    #[error("{code} not found: {hint}")]
    NotFound {
        /// Code name.
        code: String,
        /// How to get it.
        hint: String,
    },
    /// The job asks for something the code cannot express.
    #[error("{code} cannot run job `{job}`: {what}")]
    Unsupported {
        /// Code name.
        code: String,
        /// Job name.
        job: String,
        /// What is missing.
        what: String,
    },
    /// The program failed.
    #[error("{code} failed ({status}) in {dir}; last lines of its output:\n{tail}")]
    Failed {
        /// Code name.
        code: String,
        /// Exit status.
        status: String,
        /// Run directory (kept).
        dir: PathBuf,
        /// The last lines of its screen output (lossy UTF-8).
        tail: String,
    },
    /// An output file is truncated or garbled.
    #[error("{file}:{line}: {message}")]
    Parse {
        /// File.
        file: PathBuf,
        /// Line, 1-based.
        line: usize,
        /// What was expected.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// Path.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
}

impl AdapterError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> AdapterError {
        AdapterError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// `code` (its short name, `lammps`) cannot run `job`: `what`, the
    /// reason with the setting to change where there is one.
    pub fn unsupported(code: &str, job: &Job, what: impl Into<String>) -> AdapterError {
        AdapterError::Unsupported {
            code: code.into(),
            job: job.name.clone(),
            what: what.into(),
        }
    }
}

/// Why `code` (as a message names it: `LAMMPS`) cannot run `job` on its
/// boundary, if it cannot: none of the external codes has an angular
/// periodic boundary, so only open space, the full circle (one sector) and
/// a box periodic in x and y are translated. Checked first, since a sector
/// is why a shear cell cannot run there at all (its backing walls would be
/// refused too).
pub(crate) fn boundary_mismatch(job: &Job, code: &str) -> Option<String> {
    use wetcell_engine::Boundary;
    (!matches!(
        job.config.boundary,
        Boundary::Open | Boundary::Sector { n: 1 } | Boundary::PeriodicXY { .. }
    ))
    .then(|| {
        format!(
            "periodic boundaries: {code} has no angular periodic boundary, so a sector cell cannot run there; use a full 360 degree profile (`--profile crosscode-smoke` or `--profile crosscode`)"
        )
    })
}

/// An external DEM code.
pub trait Code {
    /// Short name (`liggghts`, `yade`).
    fn name(&self) -> &'static str;
    /// The program's version line (fails with [`AdapterError::NotFound`]).
    fn version(&self) -> Result<String, AdapterError>;
    /// Whether the code can express `job` exactly (an
    /// [`AdapterError::Unsupported`] naming what and why if not), without
    /// running anything.
    fn check(&self, _job: &Job) -> Result<(), AdapterError> {
        Ok(())
    }
    /// Write the input for `job` into `dir`.
    fn write_input(&self, job: &Job, dir: &Path) -> Result<(), AdapterError>;
    /// Run the program in `dir` (on the input written for `job`).
    fn run(&self, job: &Job, dir: &Path) -> Result<(), AdapterError>;
    /// Parse the program's outputs in `dir` into the common tables.
    fn parse(&self, job: &Job, dir: &Path) -> Result<Outputs, AdapterError>;
    /// Whether this code always clips the normal force at zero (YADE).
    fn clips_normal_force(&self) -> bool {
        false
    }
    /// A file the program writes in its run folder as it runs, whose last
    /// complete row that is not a `#` comment starts with the step count
    /// (read by [`steps_in`] for progress lines while it runs).
    fn progress_file(&self) -> Option<&'static str> {
        None
    }
}

/// The steps a running program has done, from its progress file
/// ([`Code::progress_file`]): the first number of the last complete row of
/// `path` that is not a `#` comment. None while there is none (or no file).
pub fn steps_in(path: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    // A row still being written has no newline yet.
    let complete = &text[..text.rfind('\n')? + 1];
    complete
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Why a code that bounds only the tangential spring by the Coulomb limit
/// (LIGGGHTS' `tangential history`, YADE's `ViscElPhys`; the dashpot is
/// added unbounded while sticking) cannot run `job` exactly, if it cannot:
/// the job bounds spring plus dashpot and has a dashpot.
pub(crate) fn spring_limit_mismatch(job: &Job, code: &str) -> Option<String> {
    let t = &job.config.laws.tangential;
    (t.limit == wetcell_engine::CoulombLimit::Total && t.damping > 0.0 && t.friction.is_finite())
        .then(|| {
            format!(
                "{code} bounds only the tangential spring by the Coulomb limit and adds the dashpot unbounded while sticking; with gamma_t > 0 that differs from `coulomb_limit = \"total\"`: set `coulomb_limit = \"spring\"` in [contact.tangential] for parity"
            )
        })
}

/// The program named by the environment variable `var`, else `name` on PATH.
pub(crate) fn program(var: &str, name: &str) -> PathBuf {
    std::env::var_os(var)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(name))
}

/// Run `cmd` in `dir` with stdout and stderr into `dir/screen`; the exit
/// status, and the last `n` lines of the screen output (lossy UTF-8).
pub(crate) fn run_logged(
    mut cmd: std::process::Command,
    program: &Path,
    dir: &Path,
    screen: &str,
    n: usize,
) -> Result<(std::process::ExitStatus, String), AdapterError> {
    let path = dir.join(screen);
    let f = std::fs::File::create(&path).map_err(|e| AdapterError::io(&path, e))?;
    let f2 = f.try_clone().map_err(|e| AdapterError::io(&path, e))?;
    let status = cmd
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .stdout(f)
        .stderr(f2)
        .status()
        .map_err(|e| AdapterError::io(program, e))?;
    let tail = match std::fs::read(&path) {
        Ok(b) => {
            let s = String::from_utf8_lossy(&b);
            let lines: Vec<&str> = s.lines().collect();
            lines[lines.len().saturating_sub(n)..].join("\n")
        }
        Err(e) => format!("(no output: {e})"),
    };
    Ok((status, tail))
}

/// Parse a torque file: its title line `title` (the one wetcell's deck or
/// script writes, so that a file of another job or program is refused),
/// `#` comment lines, then `step T0 T1 ...` rows (one torque per group of
/// the job), at least `expected` of them. Errors name the file and line.
pub(crate) fn parse_torque_table(
    job: &Job,
    path: &Path,
    title: &str,
    expected: usize,
) -> Result<TorqueTable, AdapterError> {
    let bytes = std::fs::read(path).map_err(|e| AdapterError::io(path, e))?;
    let err = |line: usize, message: String| AdapterError::Parse {
        file: path.to_path_buf(),
        line,
        message,
    };
    let text = std::str::from_utf8(&bytes).map_err(|_| err(0, "not UTF-8".into()))?;
    if !text.is_empty() && !text.ends_with('\n') {
        return Err(err(
            text.lines().count(),
            "the file ends in the middle of a line (truncated)".into(),
        ));
    }
    if let Some(first) = text.lines().next() {
        if first.trim_end() != title {
            return Err(err(
                1,
                format!("expected the title `{title}` (what wetcell's job writes first), found `{first}`"),
            ));
        }
    }
    let ng = job.torque_groups.len();
    let nl = usize::from(!job.momentum_group.is_empty());
    let mut t = TorqueTable {
        groups: job.torque_groups.iter().map(|g| g.0.clone()).collect(),
        ..Default::default()
    };
    let mut last_step: Option<u64> = None;
    for (k, line) in text.lines().enumerate() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| err(k + 1, format!("`{line}` is not a row of numbers")))?;
        let step_text = line.split_whitespace().next().unwrap_or("");
        let Ok(step) = step_text.parse::<u64>() else {
            return Err(err(
                k + 1,
                format!("step `{step_text}` is not a non-negative integer"),
            ));
        };
        if let Some(prev) = last_step.replace(step) {
            if step <= prev {
                return Err(err(
                    k + 1,
                    format!("step {step} after step {prev}: steps must increase (a repeated or reordered row)"),
                ));
            }
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(err(
                k + 1,
                format!("value `{x}` is not finite (the run blew up?)"),
            ));
        }
        if v.len() != ng + nl + 1 {
            let what = if nl == 1 {
                format!("the step, {ng} torques and the angular momentum")
            } else {
                format!("the step and {ng} torques")
            };
            return Err(err(k + 1, format!("{} values, expected {what}", v.len())));
        }
        t.t.push(v[0] * job.config.dt);
        t.values.push(v[1..=ng].to_vec());
        if nl == 1 {
            t.angular_momentum.push(v[ng + 1]);
        }
    }
    if t.t.len() < expected {
        return Err(err(
            0,
            format!(
                "{} torque rows, expected at least {expected} (run cut short?)",
                t.t.len()
            ),
        ));
    }
    Ok(t)
}

/// The outcome of [`run_job`].
#[derive(Debug)]
pub struct Outcome {
    /// The parsed outputs.
    pub outputs: Outputs,
    /// The program's version line.
    pub version: String,
    /// Wall time of the run step, s.
    pub wall_s: f64,
}

/// Write, run and parse `job` with `code`, in `dir` or in a temporary
/// directory that is removed on success and kept (and named in the error) on
/// failure.
pub fn run_job(code: &dyn Code, job: &Job, dir: Option<&Path>) -> Result<Outcome, AdapterError> {
    let version = code.version()?;
    let (tmp, path) = match dir {
        Some(d) => {
            std::fs::create_dir_all(d).map_err(|e| AdapterError::io(d, e))?;
            (None, d.to_path_buf())
        }
        None => {
            let t = tempfile::Builder::new()
                .prefix(&format!("wetcell-{}-", code.name()))
                .tempdir()
                .map_err(|e| AdapterError::io(Path::new("temporary directory"), e))?;
            let p = t.path().to_path_buf();
            (Some(t), p)
        }
    };
    let result = (|| {
        code.write_input(job, &path)?;
        let t0 = std::time::Instant::now();
        code.run(job, &path)?;
        let wall_s = t0.elapsed().as_secs_f64();
        let outputs = code.parse(job, &path)?;
        Ok(Outcome {
            outputs,
            version: version.clone(),
            wall_s,
        })
    })();
    if result.is_err() {
        if let Some(t) = tmp {
            // Keep the directory for inspection.
            let _ = t.keep();
        }
    }
    result
}

#[cfg(test)]
mod progress_tests {
    use super::steps_in;

    /// The step count of a running program's progress file: the last
    /// complete non-comment row; a row still being written (no newline) and
    /// the title are not counted; no file, no count.
    #[test]
    fn steps_in_reads_the_last_complete_row_only() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("torque.txt");
        assert_eq!(steps_in(&p), None);
        std::fs::write(&p, "# step outer inner L_z\n").unwrap();
        assert_eq!(steps_in(&p), None);
        std::fs::write(&p, "# step outer inner\n100 1e-3 -2e-3\n200 1e-3 -2e-3\n30").unwrap();
        assert_eq!(steps_in(&p), Some(200));
        std::fs::write(&p, "1200\n").unwrap();
        assert_eq!(steps_in(&p), Some(1200));
        std::fs::write(&p, "# step\nnot-a-number 1\n").unwrap();
        assert_eq!(steps_in(&p), None);
    }
}
