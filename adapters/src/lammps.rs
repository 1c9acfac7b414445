//! LAMMPS (Debian's `lammps`, 29 Sep 2021, GRANULAR package; command `lmp`).
//!
//! The linear laws of the native engine are `pair_style granular` with
//! `hooke k_n eta_n tangential linear_history k_t x_gamma_t mu damping
//! velocity` (`linear_nohistory x_gamma_t mu` when k_t = 0): a spring and an
//! absolute dashpot (kg/s) in the normal direction, the tangential dashpot
//! as the fraction `x_gamma_t = gamma_t / gamma_n` of the normal one, and a
//! Coulomb limit on spring plus dashpot, `mu |F_n|` with the total normal
//! force (native: `coulomb_limit = "total"`, `normal_in_limit =
//! "magnitude"`); `limit_damping` clips the normal force at zero (native
//! `clip_at_zero`). Plane walls on a coordinate axis are `fix wall/gran
//! granular` with the same coefficients. Particles come from the data file
//! shared with LIGGGHTS ([`crate::family`]). Research notes and checks:
//! `adapters/lammps/RESEARCH.md`.
//!
//! Refused with the reason: liquid bridges (LAMMPS has no capillary law),
//! a Coulomb limit on the spring alone or from the repulsive normal force
//! only when the difference can matter, a tangential dashpot without a
//! normal one, angular periodic boundaries, tilted planes and cylinders.

use crate::family::{self, g, group};
use crate::{AdapterError, Code, Job, Outputs, SnapContact, Snapshot, TorqueTable};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use wetcell_engine::{CoulombLimit, NormalInLimit};

/// The LAMMPS adapter.
#[derive(Clone, Debug)]
pub struct Lammps {
    /// The program (from `WETCELL_LAMMPS`, else `lmp` on PATH).
    pub program: PathBuf,
    /// MPI ranks: 1 runs the program directly, more under `mpirun -np N`
    /// (from `WETCELL_MPIRUN`, else `mpirun` on PATH).
    pub ranks: usize,
}

impl Default for Lammps {
    fn default() -> Self {
        Lammps {
            program: crate::program("WETCELL_LAMMPS", "lmp"),
            ranks: 1,
        }
    }
}

/// The log file a run writes in its directory.
pub const LOG: &str = "log.lammps";

use family::files::*;

fn unsupported(job: &Job, what: impl Into<String>) -> AdapterError {
    AdapterError::unsupported("lammps", job, what)
}

/// Check that LAMMPS can express the job exactly.
pub fn check(job: &Job) -> Result<(), AdapterError> {
    if let Some(what) = crate::boundary_mismatch(job, "LAMMPS") {
        return Err(unsupported(job, what));
    }
    let l = &job.config.laws;
    planes(job)?;
    if l.bridge.wet() {
        return Err(unsupported(
            job,
            "LAMMPS has no liquid bridge law (pair granular's cohesion is JKR or DMT adhesion, not a capillary bridge): only dry jobs (0 nl)",
        ));
    }
    if let Some(what) = family::periodic_box_mismatch(job) {
        return Err(unsupported(job, what));
    }
    let t = &l.tangential;
    if t.damping > 0.0 && l.normal.damping <= 0.0 {
        return Err(unsupported(
            job,
            "pair granular's tangential damping is a fraction x_gamma_t of the normal damping: gamma_t > 0 needs gamma_0 > 0",
        ));
    }
    let friction_matters = t.friction > 0.0 && t.friction.is_finite() && t.active();
    if friction_matters && t.limit == CoulombLimit::Spring && t.damping > 0.0 {
        return Err(unsupported(
            job,
            "LAMMPS bounds spring plus dashpot by the Coulomb limit; with gamma_t > 0 that differs from `coulomb_limit = \"spring\"`: run the LAMMPS laws (`coulomb_limit = \"total\"`, `normal_in_limit = \"magnitude\"`; the native engine runs them beside the profile's)",
        ));
    }
    let pull_possible = l.normal.damping > 0.0 && !l.normal.clip_at_zero;
    if friction_matters && pull_possible && t.normal_in_limit == NormalInLimit::Repulsive {
        return Err(unsupported(
            job,
            "LAMMPS takes the Coulomb limit from |F_n|, the magnitude of the total normal force, so a contact pulled by its dashpot keeps friction; the job takes it from max(F_n, 0): set `normal_in_limit = \"magnitude\"` in [contact.tangential] for parity",
        ));
    }
    family::check_motions(job, &|w| unsupported(job, w))?;
    Ok(())
}

/// The job's walls as `fix wall/gran` planes ([`crate::family::planes`]).
pub fn planes(job: &Job) -> Result<Vec<family::PrimitivePlane>, AdapterError> {
    family::planes(job, "LAMMPS", &|w| unsupported(job, w))
}

/// The coefficients of the linear laws as `pair_coeff` and `fix wall/gran
/// granular` take them: `hooke k_n eta_n tangential ... damping velocity
/// [limit_damping]`.
pub fn law_words(job: &Job) -> String {
    let l = &job.config.laws;
    let (n, t) = (&l.normal, &l.tangential);
    let x = if t.damping > 0.0 {
        t.damping / n.damping
    } else {
        0.0
    };
    // The Coulomb limit mu: an unbounded one as a large number (LAMMPS takes
    // no infinity); mu = 0 with a dashpot still bounds the force to zero.
    let mu = if t.friction.is_finite() {
        t.friction
    } else {
        1e300
    };
    let tangential = if t.stiffness > 0.0 {
        format!("linear_history {} {} {}", g(t.stiffness), g(x), g(mu))
    } else {
        format!("linear_nohistory {} {}", g(x), g(mu))
    };
    format!(
        "hooke {} {} tangential {tangential} damping velocity{}",
        g(n.stiffness),
        g(n.damping),
        if n.clip_at_zero { " limit_damping" } else { "" }
    )
}

/// The input deck and data file of a job.
pub fn deck(job: &Job) -> Result<(String, String), AdapterError> {
    check(job)?;
    let c = &job.config;
    let walls = planes(job)?;
    let (data, periodic) = family::data_file(job, &walls);
    let free = family::ids(job, &|m| m.is_free());
    let mut d = String::new();
    let _ = writeln!(
        d,
        "# wetcell job `{}`: generated deck (atom k+1 is particle k of the job)",
        crate::quote::comment(&job.name)
    );
    for line in [
        "units         si",
        "atom_style    sphere",
        "atom_modify   map array",
        if periodic {
            "boundary      p p f"
        } else {
            "boundary      f f f"
        },
        "newton        off",
        "comm_modify   vel yes",
    ] {
        let _ = writeln!(d, "{line}");
    }
    let _ = writeln!(d, "read_data     {DATA}");
    let _ = writeln!(d, "neighbor      {} bin", g(c.skin.max(1e-9)));
    let _ = writeln!(d, "neigh_modify  delay 0");
    let laws = law_words(job);
    let _ = writeln!(d, "pair_style    granular");
    let _ = writeln!(d, "pair_coeff    * * {laws}");
    let _ = writeln!(d, "timestep      {}", g(c.dt));
    if !free.is_empty() {
        group(&mut d, "mobile", &free);
        let _ = writeln!(d, "fix integr mobile nve/sphere");
        // Plane walls act on free particles only, with the pair laws.
        for (k, w) in walls.iter().enumerate() {
            let (lo, hi) = if w.positive {
                (g(w.position), "NULL".to_string())
            } else {
                ("NULL".to_string(), g(w.position))
            };
            let _ = writeln!(
                d,
                "fix wall{k} mobile wall/gran granular {laws} {} {lo} {hi}",
                w.style()
            );
        }
    }
    family::motions(&mut d, job);
    family::gravity(&mut d, job);
    let _ = writeln!(d, "thermo {}", job.steps.max(1));
    let _ = writeln!(d, "thermo_modify norm no lost ignore");
    family::trajectory_dump(&mut d, job, DUMP, "format line");
    family::torque_print(&mut d, job, TORQUE);
    if job.snapshot_every > 0 {
        // Particles, and every interaction within the sum of the radii: the
        // ids (property/local), the normal force on i (pair/local fx fy fz,
        // along x_i - x_j) and the tangential force on i (pair granular's
        // single(): p1 p2 p3), the centre distance. Both locals walk the
        // same neighbour list with the same cutoff, so their rows are the
        // same pairs in the same order (checked by the parser: the distance
        // of each row against the particle dump).
        let se = job.snapshot_every;
        family::particle_dump(&mut d, job, SNAP_PARTICLES, "format line");
        let _ = writeln!(
            d,
            "compute pid all property/local patom1 patom2 cutoff radius"
        );
        let _ = writeln!(
            d,
            "compute pfr all pair/local dist fx fy fz p1 p2 p3 cutoff radius"
        );
        let _ = writeln!(
            d,
            "dump snc all local {se} {SNAP_CONTACTS} c_pid[1] c_pid[2] c_pfr[1] c_pfr[2] c_pfr[3] c_pfr[4] c_pfr[5] c_pfr[6] c_pfr[7]"
        );
        let _ = writeln!(
            d,
            "dump_modify snc format line \"%.0f %.0f{}\"",
            " %.17g".repeat(7)
        );
    }
    let _ = writeln!(d, "run {}", job.steps);
    Ok((d, data))
}

impl Code for Lammps {
    fn progress_file(&self) -> Option<&'static str> {
        // Written as the run goes (`fix print` flushes each row).
        Some(TORQUE)
    }
    fn name(&self) -> &'static str {
        "lammps"
    }

    fn version(&self) -> Result<String, AdapterError> {
        let not_found = |why: String| AdapterError::NotFound {
            code: "lammps".into(),
            hint: why,
        };
        let out = Command::new(&self.program)
            .args(["-log", "none", "-h"])
            .stdin(Stdio::null())
            .output()
            .map_err(|_| {
                not_found(format!(
                    "`{}` cannot be started; install it with `apt-get install -y lammps` (as root) or set WETCELL_LAMMPS to the program",
                    self.program.display()
                ))
            })?;
        let text = String::from_utf8_lossy(&out.stdout);
        let version = text
            .lines()
            .find(|l| l.contains("Large-scale Atomic/Molecular Massively Parallel Simulator"))
            .map(|l| l.trim().to_string())
            .ok_or_else(|| {
                not_found(format!(
                    "`{} -h` printed no LAMMPS version line",
                    self.program.display()
                ))
            })?;
        if !text.contains("granular") {
            return Err(not_found(format!(
                "`{}` was built without the GRANULAR package (`-h` lists no pair style granular); Debian's `lammps` has it",
                self.program.display()
            )));
        }
        Ok(version)
    }

    fn check(&self, job: &Job) -> Result<(), AdapterError> {
        check(job)
    }

    fn write_input(&self, job: &Job, dir: &Path) -> Result<(), AdapterError> {
        let (d, data) = deck(job)?;
        family::write_deck(dir, d, data)
    }

    fn run(&self, _job: &Job, dir: &Path) -> Result<(), AdapterError> {
        let mut cmd = if self.ranks > 1 {
            let mut c = Command::new(crate::program("WETCELL_MPIRUN", "mpirun"));
            c.args(["-np", &self.ranks.to_string(), "--bind-to", "none"]);
            c.arg(&self.program);
            c
        } else {
            Command::new(&self.program)
        };
        cmd.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
            .env("OMP_NUM_THREADS", "1");
        cmd.args(["-echo", "none", "-nocite", "-log", LOG, "-in", DECK]);
        let (status, tail) = crate::run_logged(cmd, &self.program, dir, SCREEN, 15)?;
        // LAMMPS exits 1 after an ERROR line; some MPI aborts exit 0 with
        // the error on the screen.
        let screen = dir.join(SCREEN);
        let error_line = std::fs::read(&screen)
            .map(|b| screen_error(&screen, &b).is_err())
            .unwrap_or(false);
        if !status.success() || error_line {
            return Err(AdapterError::Failed {
                code: "lammps".into(),
                status: status.to_string(),
                dir: dir.to_path_buf(),
                tail,
            });
        }
        Ok(())
    }

    fn parse(&self, job: &Job, dir: &Path) -> Result<Outputs, AdapterError> {
        family::parse_outputs(job, dir, torques, snapshots)
    }
}

/// The screen output of a run checked for LAMMPS' error lines (`ERROR:`
/// or `ERROR on proc N:`): the first one as a parse error naming the file
/// and line; the count of lines when there is none.
pub fn screen_error(file: &Path, bytes: &[u8]) -> Result<usize, AdapterError> {
    let text = String::from_utf8_lossy(bytes);
    for (k, line) in text.lines().enumerate() {
        let l = line.trim_start();
        if l.starts_with("ERROR:") || l.starts_with("ERROR on proc") {
            return Err(AdapterError::Parse {
                file: file.to_path_buf(),
                line: k + 1,
                message: format!("LAMMPS stopped: {}", l.trim_end()),
            });
        }
    }
    Ok(text.lines().count())
}

/// The loop time and step count of a log (the `Loop time of ...` line of
/// its last run), or an error naming the file: a log without one is of a
/// run that never finished.
pub fn log_loop_time(file: &Path, bytes: &[u8]) -> Result<(f64, u64), AdapterError> {
    let text = String::from_utf8_lossy(bytes);
    loop_time(&text).ok_or_else(|| AdapterError::Parse {
        file: file.to_path_buf(),
        line: 0,
        message:
            "no `Loop time of ...` line: the run did not finish (killed, or stopped by an ERROR)"
                .into(),
    })
}

/// Parse the `fix print` torque file (as LIGGGHTS'). LAMMPS' `fix print`
/// also prints at the set-up of the run (step 0), where the other codes
/// start at the first output interval: that row is left out.
pub fn torques(job: &Job, path: &Path) -> Result<TorqueTable, AdapterError> {
    let mut t = crate::parse_torque_table(
        job,
        path,
        &crate::family::torque_title(job),
        (job.steps / job.every.max(1)) as usize + 1,
    )?;
    if t.t.first() == Some(&0.0) {
        t.t.remove(0);
        t.values.remove(0);
        if !t.angular_momentum.is_empty() {
            t.angular_momentum.remove(0);
        }
    }
    Ok(t)
}

/// Parse the snapshot dumps: particles (as LIGGGHTS') and interactions
/// (`id_i id_j dist fx fy fz ft_x ft_y ft_z`, the normal force on i along
/// `x_i - x_j` and the tangential force on i); the snapshots of steps `k *
/// snapshot_every`, k >= 1. A row whose distance is not that of its two
/// atoms in the particle dump (to 1e-9 relative) is an error: the two
/// computes did not list the same pairs.
pub fn snapshots(
    job: &Job,
    particles: &Path,
    contacts: &Path,
) -> Result<Vec<Snapshot>, AdapterError> {
    let (pf, cf) = family::snapshot_frames(job, particles, contacts)?;
    let n = job.particles.len();
    let bad = |message: String| AdapterError::Parse {
        file: contacts.to_path_buf(),
        line: 0,
        message,
    };
    let mut out = Vec::with_capacity(pf.len());
    for (fp, fc) in pf.iter().zip(&cf).skip(1) {
        let parts = family::snapshot_particles(job, particles, fp)?;
        let mut pos = vec![None; n];
        for p in &parts {
            pos[p.index] = Some((p.pos, p.radius));
        }
        let mut snap = Snapshot {
            t: fp.step as f64 * job.config.dt,
            particles: parts,
            ..Default::default()
        };
        for r in &fc.rows {
            if r.len() != 9 {
                return Err(bad(format!(
                    "frame of step {} has {} columns, expected 9 (ids, dist, normal and tangential force)",
                    fc.step,
                    r.len()
                )));
            }
            let i = family::atom_index(contacts, fc.step, r[0], n)?;
            let j = family::atom_index(contacts, fc.step, r[1], n)?;
            let (Some((xi, ri)), Some((xj, rj))) = (pos[i], pos[j]) else {
                return Err(bad(format!(
                    "frame of step {}: pair {} {} names an atom missing from the particle dump",
                    fc.step,
                    i + 1,
                    j + 1
                )));
            };
            let branch = xj - xi;
            let dist = r[2];
            if (branch.length() - dist).abs() > 1e-9 * dist.max(1e-300) {
                return Err(bad(format!(
                    "frame of step {}: pair {} {} at distance {dist:e} where the particle dump has {:e} (the pair and property computes listed different pairs)",
                    fc.step,
                    i + 1,
                    j + 1,
                    branch.length()
                )));
            }
            let normal = wetcell_engine::DVec3::new(r[3], r[4], r[5]);
            let tangential = wetcell_engine::DVec3::new(r[6], r[7], r[8]);
            snap.contacts.push(SnapContact {
                i,
                j,
                branch,
                force: normal + tangential,
                overlap: ri + rj - dist,
            });
        }
        out.push(snap);
    }
    Ok(out)
}

/// The loop time of a LAMMPS log (as LIGGGHTS').
pub use crate::family::loop_time;
