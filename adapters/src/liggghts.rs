//! LIGGGHTS 3.8.0 (Debian's `liggghts`).
//!
//! Facts used (each checked in runs, see `adapters/liggghts/RESEARCH.md`):
//! the exact linear spring-dashpot is `pair_style gran model hooke/stiffness
//! tangential history absolute_damping on` with `kn`, `kt`, `gamman_abs`
//! (kg/s), `gammat_abs`, `coefficientFriction` as `property/global
//! peratomtypepair`; particles come from a data file (`atom_style granular`:
//! `id type diameter density x y z`, plus a `Velocities` section); particles
//! without an integrator stay fixed and still get their forces computed;
//! `stdbuf -o0` keeps the error message when the screen goes to a file;
//! `dump custom` with `%.17g` gives round-trip doubles, frames at step 0 and
//! every N steps, positions and velocities at the end of the step.
//!
//! Supported jobs so far: free and fixed particles in free space or against
//! plane walls whose normal is a coordinate axis (`fix wall/gran model
//! hooke/stiffness tangential history primitive type 1 zplane <z>
//! absolute_damping on`, the laws and contact geometry of the native plane,
//! see [`planes`]), the linear normal and tangential laws, gravity, pairs of
//! fixed particles excluded; a box periodic in x and y (`boundary p p f`,
//! positions wrapped into it) for plain runs and trajectories; MPI ranks
//! through `mpirun -np N` ([`Liggghts::ranks`]). Refused with the reason:
//! tilted planes and cylinder walls, bridges to walls, angular periodic
//! boundaries, Willett bridges, a normal force clipped at zero, motions that
//! translate and rotate at once.

use crate::{AdapterError, Code, Job, Outputs, SnapContact, Snapshot, TorqueTable};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use wetcell_engine::{BridgeLaw, DVec3};

/// The LIGGGHTS adapter.
#[derive(Clone, Debug)]
pub struct Liggghts {
    /// The program (from `WETCELL_LIGGGHTS`, else `liggghts` on PATH).
    pub program: PathBuf,
    /// MPI ranks: 1 runs the program directly, more run it under `mpirun -np
    /// N` (from `WETCELL_MPIRUN`, else `mpirun` on PATH; Debian's liggghts is
    /// built with OpenMPI).
    pub ranks: usize,
}

impl Default for Liggghts {
    fn default() -> Self {
        Liggghts {
            program: crate::program("WETCELL_LIGGGHTS", "liggghts"),
            ranks: 1,
        }
    }
}

pub use crate::family::loop_time;

/// The log file a run writes in its directory.
pub const LOG: &str = "log.liggghts";

use crate::family::files::*;

fn unsupported(job: &Job, what: impl Into<String>) -> AdapterError {
    AdapterError::unsupported("liggghts", job, what)
}

/// Check that LIGGGHTS can express the job.
pub fn check(job: &Job) -> Result<(), AdapterError> {
    let c = &job.config;
    if let Some(what) = crate::boundary_mismatch(job, "LIGGGHTS") {
        return Err(unsupported(job, what));
    }
    planes(job)?;
    if !c.walls.is_empty() && c.laws.bridge.wet() {
        return Err(unsupported(
            job,
            "liquid bridges to geometric walls are not translated (easo against a primitive wall is untested)",
        ));
    }
    if let Some(what) = crate::family::periodic_box_mismatch(job) {
        return Err(unsupported(job, what));
    }
    match c.laws.bridge {
        BridgeLaw::Willett(w) if w.wet() => {
            return Err(unsupported(
                job,
                "LIGGGHTS has no Willett liquid bridge (its cohesion models are easo, washino, sjkr; use law = \"easo\")",
            ))
        }
        BridgeLaw::WillettYade(y) if y.volume > 0.0 => {
            return Err(unsupported(
                job,
                "LIGGGHTS has no Willett liquid bridge, YADE's variant neither (use law = \"easo\")",
            ))
        }
        BridgeLaw::Easo(e) if e.volume > 0.0 => {
            let r0 = job.particles.first().map(|p| p.radius).unwrap_or(0.0);
            if job.particles.iter().any(|p| p.radius != r0) {
                return Err(unsupported(
                    job,
                    "easo takes the bridge volume from per-particle liquid contents: only equal spheres get the same V_b in every pair",
                ));
            }
        }
        _ => {}
    }
    if c.laws.normal.clip_at_zero {
        return Err(unsupported(
            job,
            "hooke/stiffness does not clip the normal force at zero",
        ));
    }
    crate::family::check_motions(job, &|w| unsupported(job, w))?;
    if let Some(what) = crate::spring_limit_mismatch(job, "LIGGGHTS") {
        return Err(unsupported(job, what));
    }
    Ok(())
}

use crate::family::g;
pub use crate::family::PrimitivePlane;

/// The job's walls as LIGGGHTS primitive planes (RESEARCH.md, case 4; see
/// [`crate::family::planes`]).
pub fn planes(job: &Job) -> Result<Vec<PrimitivePlane>, AdapterError> {
    crate::family::planes(job, "LIGGGHTS", &|w| unsupported(job, w))
}

/// The deck and data file of a job.
pub fn deck(job: &Job) -> Result<(String, String), AdapterError> {
    check(job)?;
    let c = &job.config;
    let l = &c.laws;
    let walls = planes(job)?;
    let (data, periodic) = crate::family::data_file(job, &walls);
    let free = crate::family::ids(job, &|m| m.is_free());
    let mut d = String::new();
    let _ = writeln!(
        d,
        "# wetcell job `{}`: generated deck (atom k+1 is particle k of the job)",
        crate::quote::comment(&job.name)
    );
    for line in [
        "atom_style    granular",
        "atom_modify   map array",
        if periodic {
            "boundary      p p f"
        } else {
            "boundary      f f f"
        },
        "newton        off",
        "communicate   single vel yes",
        "units         si",
    ] {
        let _ = writeln!(d, "{line}");
    }
    let _ = writeln!(d, "read_data     {DATA}");
    let _ = writeln!(d, "neighbor      {} bin", g(c.skin.max(1e-9)));
    let _ = writeln!(d, "neigh_modify  delay 0");
    // The linear laws, one 1x1 peratomtypepair matrix each (absolute damping).
    for (k, (name, value)) in [
        ("kn", l.normal.stiffness),
        ("kt", l.tangential.stiffness),
        ("gamman_abs", l.normal.damping),
        ("gammat_abs", l.tangential.damping),
        ("coefficientFriction", l.tangential.friction),
    ]
    .into_iter()
    .enumerate()
    {
        let _ = writeln!(
            d,
            "fix m{} all property/global {name} peratomtypepair 1 {}",
            k + 1,
            g(value)
        );
    }
    let easo = match l.bridge {
        BridgeLaw::Easo(e) if e.volume > 0.0 => Some(e),
        _ => None,
    };
    if let Some(e) = easo {
        // RESEARCH.md, case 3: this build combines contact angles as
        // 0.5 theta_i theta_j (radians): enter sqrt(2 theta) to get theta.
        let theta_in = (2.0 * e.contact_angle).sqrt().to_degrees();
        let rmax = job.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        let max_ratio = 1.0 + 2.0 * (1.0 + 0.5 * e.contact_angle) * e.volume.cbrt() / (2.0 * rmax);
        for line in [
            "fix m6 all property/global surfaceLiquidContentInitial scalar 0.0".to_string(),
            format!(
                "fix m7 all property/global surfaceTension scalar {}",
                g(e.surface_tension)
            ),
            "fix m8 all property/global fluidViscosity scalar 0.0".to_string(),
            format!("fix m9 all property/global contactAngle peratomtype {theta_in:?}"),
            "fix m10 all property/global minSeparationDistanceRatio scalar 1.01".to_string(),
            format!(
                "fix m11 all property/global maxSeparationDistanceRatio scalar {}",
                g(max_ratio.max(1.5))
            ),
        ] {
            let _ = writeln!(d, "{line}");
        }
        let _ = writeln!(
            d,
            "pair_style gran model hooke/stiffness tangential history cohesion easo/capillary/viscous absolute_damping on"
        );
    } else {
        let _ = writeln!(
            d,
            "pair_style gran model hooke/stiffness tangential history absolute_damping on"
        );
    }
    let _ = writeln!(d, "pair_coeff * *");
    let _ = writeln!(d, "timestep {}", g(c.dt));
    use crate::family::group;
    if !free.is_empty() {
        group(&mut d, "mobile", &free);
        let _ = writeln!(d, "fix integr mobile nve/sphere");
        // Geometric walls act on free particles only, with the pair laws: the
        // wall is of atom type 1, the particles' material (RESEARCH.md, case 4).
        for (k, w) in walls.iter().enumerate() {
            let _ = writeln!(
                d,
                "fix wall{k} mobile wall/gran model hooke/stiffness tangential history primitive type 1 {} {} absolute_damping on",
                w.style(),
                g(w.position)
            );
        }
    }
    crate::family::motions(&mut d, job);
    if let Some(e) = easo {
        // Every pair of equal spheres gets V_b from a per-particle liquid
        // content c: V_b = c V_p (1 - sqrt(3)/2) (RESEARCH.md, case 3).
        let _ = writeln!(d, "run 0");
        let _ = writeln!(
            d,
            "variable slc atom {}/((mass/{})*(1.0-sqrt(3.0)/2.0))",
            g(e.volume),
            g(job.particles[0].density)
        );
        let _ = writeln!(d, "set group all property/atom surfaceLiquidContent v_slc");
        let _ = writeln!(d, "fix_modify liquidtransfer integrate stop");
    }
    crate::family::gravity(&mut d, job);
    let _ = writeln!(d, "thermo {}", job.steps.max(1));
    let _ = writeln!(d, "thermo_modify norm no lost ignore");
    crate::family::trajectory_dump(&mut d, job, DUMP, "format");
    // Torque about z on each group: sum of x fy - y fx + tqz (RESEARCH.md, case 2).
    crate::family::torque_print(&mut d, job, TORQUE);
    if job.snapshot_every > 0 {
        // Particles, and every interaction with the force on its first atom
        // (pair/gran/local re-evaluates the forces at output time with the
        // end-of-step velocities: RESEARCH.md, dump local pitfall).
        let se = job.snapshot_every;
        crate::family::particle_dump(&mut d, job, SNAP_PARTICLES, "format");
        let _ = writeln!(d, "compute pgl all pair/gran/local pos id force delta");
        let cols: Vec<String> = (1..=13).map(|k| format!("c_pgl[{k}]")).collect();
        let _ = writeln!(
            d,
            "dump snc all local {se} {SNAP_CONTACTS} {}",
            cols.join(" ")
        );
        let _ = writeln!(
            d,
            "dump_modify snc format \"{}\"",
            ["%.17g"; 6]
                .iter()
                .chain(["%.0f"; 3].iter())
                .chain(["%.17g"; 4].iter())
                .copied()
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    let _ = writeln!(d, "run {}", job.steps);
    Ok((d, data))
}

impl Code for Liggghts {
    fn progress_file(&self) -> Option<&'static str> {
        // Written as the run goes (`fix print` flushes each row).
        Some(TORQUE)
    }
    fn name(&self) -> &'static str {
        "liggghts"
    }

    fn version(&self) -> Result<String, AdapterError> {
        let out = Command::new(&self.program).args(["-log", "none", "-h"]).stdin(Stdio::null()).output().map_err(|_| AdapterError::NotFound {
            code: "liggghts".into(),
            hint: format!(
                "`{}` cannot be started; install it with `apt-get install -y liggghts` (as root) or set WETCELL_LIGGGHTS to the program",
                self.program.display()
            ),
        })?;
        let text = String::from_utf8_lossy(&out.stdout);
        text.lines()
            .find(|l| l.starts_with("LIGGGHTS"))
            .map(|l| l.trim().to_string())
            .ok_or_else(|| AdapterError::NotFound {
                code: "liggghts".into(),
                hint: format!(
                    "`{} -h` printed no LIGGGHTS version line",
                    self.program.display()
                ),
            })
    }

    fn check(&self, job: &Job) -> Result<(), AdapterError> {
        check(job)
    }

    fn write_input(&self, job: &Job, dir: &Path) -> Result<(), AdapterError> {
        let (d, data) = deck(job)?;
        crate::family::write_deck(dir, d, data)
    }

    fn run(&self, _job: &Job, dir: &Path) -> Result<(), AdapterError> {
        // stdbuf -o0 keeps the error message of an MPI abort (RESEARCH.md).
        let stdbuf = Path::new("/usr/bin/stdbuf");
        let mut argv: Vec<std::ffi::OsString> = Vec::new();
        if self.ranks > 1 {
            // OpenMPI refuses root without the two variables; no binding, as
            // for the native engine's threads.
            argv.push(crate::program("WETCELL_MPIRUN", "mpirun").into());
            argv.extend(["-np".into(), self.ranks.to_string().into()]);
            argv.extend(["--bind-to".into(), "none".into()]);
        }
        argv.push(self.program.clone().into());
        let mut cmd = if stdbuf.exists() {
            let mut c = Command::new(stdbuf);
            c.arg("-o0");
            c
        } else {
            Command::new(argv.remove(0))
        };
        cmd.args(&argv)
            .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
        cmd.args(["-echo", "none", "-log", LOG, "-in", DECK]);
        let (status, tail) = crate::run_logged(cmd, &self.program, dir, SCREEN, 15)?;
        if !status.success() {
            return Err(AdapterError::Failed {
                code: "liggghts".into(),
                status: status.to_string(),
                dir: dir.to_path_buf(),
                tail,
            });
        }
        Ok(())
    }

    fn parse(&self, job: &Job, dir: &Path) -> Result<Outputs, AdapterError> {
        crate::family::parse_outputs(job, dir, torques, snapshots)
    }
}

pub use crate::family::trajectory;

/// Parse the `fix print` torque file: a `#` title line, then `step T0 T1 ...`,
/// one row per output interval.
pub fn torques(job: &Job, path: &Path) -> Result<TorqueTable, AdapterError> {
    crate::parse_torque_table(
        job,
        path,
        &crate::family::torque_title(job),
        (job.steps / job.every.max(1)) as usize,
    )
}

/// Parse the snapshot dumps: particles (`dump custom id radius x y z vx vy
/// vz omegax omegay omegaz`) and interactions (`dump local` of
/// `pair/gran/local pos id force delta`: x_i, x_j, id_i, id_j, periodic,
/// force on i, delta), one frame each at step 0 and every
/// `snapshot_every` steps; the snapshots returned are those of steps
/// `k * snapshot_every`, k >= 1. Atoms lost from the box are missing.
pub fn snapshots(
    job: &Job,
    particles: &Path,
    contacts: &Path,
) -> Result<Vec<Snapshot>, AdapterError> {
    let (pf, cf) = crate::family::snapshot_frames(job, particles, contacts)?;
    let n = job.particles.len();
    let bad = |file: &Path, message: String| AdapterError::Parse {
        file: file.to_path_buf(),
        line: 0,
        message,
    };
    let mut out = Vec::with_capacity(pf.len());
    // Step 0 is left out: every code's snapshots are at k * snapshot_every,
    // k >= 1 (the native engine records interactions in a force stage).
    for (fp, fc) in pf.iter().zip(&cf).skip(1) {
        let index = |file: &Path, id: f64| crate::family::atom_index(file, fp.step, id, n);
        let mut snap = Snapshot {
            t: fp.step as f64 * job.config.dt,
            particles: crate::family::snapshot_particles(job, particles, fp)?,
            ..Default::default()
        };
        for r in &fc.rows {
            if r.len() != 13 {
                return Err(bad(
                    contacts,
                    format!(
                        "frame of step {} has {} columns, expected 13 (pos id force delta)",
                        fc.step,
                        r.len()
                    ),
                ));
            }
            let xi = DVec3::new(r[0], r[1], r[2]);
            let xj = DVec3::new(r[3], r[4], r[5]);
            snap.contacts.push(SnapContact {
                i: index(contacts, r[6])?,
                j: index(contacts, r[7])?,
                branch: xj - xi,
                force: DVec3::new(r[9], r[10], r[11]),
                overlap: r[12],
            });
        }
        out.push(snap);
    }
    Ok(out)
}
