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

use crate::dump;
use crate::{
    AdapterError, Code, Job, Outputs, SnapContact, SnapParticle, Snapshot, TorqueTable, Trajectory,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use wetcell_engine::{Boundary, BridgeLaw, DVec3, Motion, Wall};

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

/// The loop time of the last `run` of a LIGGGHTS log (`Loop time of T on P
/// procs for N steps with M atoms`): T in s and N; `None` without such a line.
/// This is the time stepping took, without start-up and input.
pub fn loop_time(log: &str) -> Option<(f64, u64)> {
    log.lines().rev().find_map(|l| {
        let rest = l.trim().strip_prefix("Loop time of ")?;
        let mut w = rest.split_whitespace();
        let t: f64 = w.next()?.parse().ok()?;
        let steps = rest
            .split(" for ")
            .nth(1)?
            .split_whitespace()
            .next()?
            .parse()
            .ok()?;
        Some((t, steps))
    })
}

/// The log file a run writes in its directory.
pub const LOG: &str = "log.liggghts";

const DECK: &str = "in.wetcell";
const DATA: &str = "particles.data";
const DUMP: &str = "dump.wetcell";
const SCREEN: &str = "screen.txt";
const TORQUE: &str = "torque.txt";
const SNAP_PARTICLES: &str = "snap.particles";
const SNAP_CONTACTS: &str = "snap.contacts";

fn unsupported(job: &Job, what: impl Into<String>) -> AdapterError {
    AdapterError::Unsupported {
        code: "liggghts".into(),
        job: job.name.clone(),
        what: what.into(),
    }
}

/// Check that LIGGGHTS can express the job.
pub fn check(job: &Job) -> Result<(), AdapterError> {
    let c = &job.config;
    planes(job)?;
    if !c.walls.is_empty() && c.laws.bridge.wet() {
        return Err(unsupported(
            job,
            "liquid bridges to geometric walls are not translated (easo against a primitive wall is untested)",
        ));
    }
    if !matches!(
        c.boundary,
        Boundary::Open | Boundary::Sector { n: 1 } | Boundary::PeriodicXY { .. }
    ) {
        return Err(unsupported(
            job,
            "periodic boundaries: LIGGGHTS has no angular periodic boundary, so a sector cell cannot run there; use a full 360 degree profile (`--profile crosscode-smoke` or `--profile crosscode`)",
        ));
    }
    if let Boundary::PeriodicXY { .. } = c.boundary {
        if c.bounds.is_some() || !job.torque_groups.is_empty() || job.snapshot_every > 0 {
            return Err(unsupported(
                job,
                "a periodic x-y box is translated for plain runs only (no explicit bounds, torque groups or snapshots)",
            ));
        }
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
    let mut omegas = Vec::new();
    for p in &job.particles {
        if let Motion::Prescribed { velocity, omega_z } = p.motion {
            if velocity != DVec3::ZERO && omega_z != 0.0 {
                return Err(unsupported(
                    job,
                    "a prescribed motion that both translates and rotates is not translated",
                ));
            }
            if omega_z != 0.0 {
                omegas.push(omega_z);
            }
        }
    }
    if omegas.iter().any(|&w| w != omegas[0]) {
        return Err(unsupported(job, "prescribed rotations must share one rate"));
    }
    if let Some(what) = crate::spring_limit_mismatch(job, "LIGGGHTS") {
        return Err(unsupported(job, what));
    }
    if job.particles.is_empty() {
        return Err(unsupported(job, "no particles"));
    }
    Ok(())
}

fn g(x: f64) -> String {
    format!("{x:e}")
}

/// A plane wall as a LIGGGHTS primitive: the axis (0, 1, 2 for x, y, z) and
/// the position of the plane on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimitivePlane {
    /// Axis of the normal: 0 x, 1 y, 2 z.
    pub axis: usize,
    /// Position of the plane on that axis, m.
    pub position: f64,
}

impl PrimitivePlane {
    /// The wall style of `fix wall/gran ... primitive type 1 <style> <pos>`.
    pub fn style(&self) -> &'static str {
        ["xplane", "yplane", "zplane"][self.axis]
    }
}

/// The job's walls as primitive planes (RESEARCH.md, case 4): planes whose
/// normal is a coordinate axis, with every free particle's centre on the
/// inside. A primitive plane pushes particles away from both of its sides;
/// the native plane bounds a half space, so the two agree while centres stay
/// inside. Anything else is refused with the reason.
pub fn planes(job: &Job) -> Result<Vec<PrimitivePlane>, AdapterError> {
    let mut out = Vec::new();
    for (w, wall) in job.config.walls.iter().enumerate() {
        let (point, normal) = match *wall {
            Wall::Plane { point, normal } => (point, normal),
            Wall::Cylinder { .. } => {
                return Err(unsupported(
                    job,
                    format!("wall {w}: cylinder walls are not translated yet (LIGGGHTS' zcylinder primitive acts on both sides of the cylinder; untested)"),
                ))
            }
        };
        let n = normal.to_array();
        let Some(axis) =
            (0..3).find(|&k| n[k].abs() == 1.0 && (0..3).all(|j| j == k || n[j] == 0.0))
        else {
            return Err(unsupported(
                job,
                format!(
                    "wall {w}: a plane with normal ({}, {}, {}): LIGGGHTS' primitive planes (xplane, yplane, zplane) have a coordinate axis as normal; other planes need an STL mesh, which is not translated",
                    n[0], n[1], n[2]
                ),
            ));
        };
        for (k, p) in job.particles.iter().enumerate() {
            if p.motion.is_free() && (p.position - point).dot(normal) <= 0.0 {
                return Err(unsupported(
                    job,
                    format!("wall {w}: particle {k} starts with its centre behind the plane; LIGGGHTS' primitive plane acts on both sides, the native plane on its inside only"),
                ));
            }
        }
        out.push(PrimitivePlane {
            axis,
            position: point.to_array()[axis],
        });
    }
    Ok(out)
}

/// The deck and data file of a job.
pub fn deck(job: &Job) -> Result<(String, String), AdapterError> {
    check(job)?;
    let c = &job.config;
    let l = &c.laws;
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let mut rmax: f64 = 0.0;
    for p in &job.particles {
        lo = lo.min(p.position);
        hi = hi.max(p.position);
        rmax = rmax.max(p.radius);
    }
    let margin = 20.0 * rmax.max(1e-6);
    let walls = planes(job)?;
    for w in &walls {
        // Keep every plane inside the box.
        let mut a = lo.to_array();
        let mut b = hi.to_array();
        a[w.axis] = a[w.axis].min(w.position);
        b[w.axis] = b[w.axis].max(w.position);
        lo = DVec3::from_array(a);
        hi = DVec3::from_array(b);
    }
    let (mut lo, mut hi) = match c.bounds {
        Some(b) => b,
        None => (lo - DVec3::splat(margin), hi + DVec3::splat(margin)),
    };
    // A box periodic in x and y (`boundary p p f`): the native domain
    // [0, lx) x [0, ly), positions wrapped into it (the same particles: a
    // shift by a period).
    let periodic = match c.boundary {
        Boundary::PeriodicXY { lx, ly } => {
            (lo.x, hi.x, lo.y, hi.y) = (0.0, lx, 0.0, ly);
            Some((lx, ly))
        }
        _ => None,
    };
    let wrap = |x: DVec3| match periodic {
        Some((lx, ly)) => DVec3::new(x.x.rem_euclid(lx), x.y.rem_euclid(ly), x.z),
        None => x,
    };
    let mut data = String::new();
    let _ = writeln!(
        data,
        "wetcell job {} (generated)\n",
        crate::quote::comment(&job.name)
    );
    let _ = writeln!(data, "{} atoms\n1 atom types\n", job.particles.len());
    let _ = writeln!(
        data,
        "{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n",
        g(lo.x),
        g(hi.x),
        g(lo.y),
        g(hi.y),
        g(lo.z),
        g(hi.z)
    );
    let _ = writeln!(data, "Atoms\n");
    for (k, p) in job.particles.iter().enumerate() {
        let x = wrap(p.position);
        let _ = writeln!(
            data,
            "{} 1 {} {} {} {} {}",
            k + 1,
            g(2.0 * p.radius),
            g(p.density),
            g(x.x),
            g(x.y),
            g(x.z)
        );
    }
    let _ = writeln!(data, "\nVelocities\n");
    for (k, p) in job.particles.iter().enumerate() {
        // Moved atoms start with their prescribed velocity and spin (fix move
        // sets them from step 1 on; the step-0 forces need them too).
        let (v, w) = match p.motion {
            Motion::Free => (p.velocity, p.spin),
            Motion::Fixed => (DVec3::ZERO, DVec3::ZERO),
            Motion::Prescribed { velocity, omega_z } => (
                velocity + omega_z * DVec3::Z.cross(p.position),
                DVec3::new(0.0, 0.0, omega_z),
            ),
        };
        let _ = writeln!(
            data,
            "{} {} {} {} {} {} {}",
            k + 1,
            g(v.x),
            g(v.y),
            g(v.z),
            g(w.x),
            g(w.y),
            g(w.z)
        );
    }
    let free: Vec<String> = job
        .particles
        .iter()
        .enumerate()
        .filter(|(_, p)| p.motion.is_free())
        .map(|(k, _)| (k + 1).to_string())
        .collect();
    let ids = |f: &dyn Fn(&Motion) -> bool| -> Vec<String> {
        job.particles
            .iter()
            .enumerate()
            .filter(|(_, p)| f(&p.motion))
            .map(|(k, _)| (k + 1).to_string())
            .collect()
    };
    let fixed = ids(&|m| !m.is_free());
    let rotating = ids(&|m| matches!(m, Motion::Prescribed { omega_z, .. } if *omega_z != 0.0));
    let omega = job
        .particles
        .iter()
        .find_map(|p| match p.motion {
            Motion::Prescribed { omega_z, .. } => Some(omega_z),
            _ => None,
        })
        .unwrap_or(0.0);
    let mut d = String::new();
    let _ = writeln!(
        d,
        "# wetcell job `{}`: generated deck (atom k+1 is particle k of the job)",
        crate::quote::comment(&job.name)
    );
    for line in [
        "atom_style    granular",
        "atom_modify   map array",
        if periodic.is_some() {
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
    let group = |d: &mut String, name: &str, ids: &[String]| {
        // Long id lists in chunks (LIGGGHTS lines are limited in length).
        // Repeating `group NAME id ...` adds to the group: no helper groups,
        // which would run into LIGGGHTS' limit of 32 groups on large cells.
        for chunk in ids.chunks(500) {
            let _ = writeln!(d, "group {name} id {}", chunk.join(" "));
        }
    };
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
    if !fixed.is_empty() {
        group(&mut d, "walls", &fixed);
        if c.exclude_non_free_pairs {
            let _ = writeln!(d, "neigh_modify exclude group walls walls");
        }
    }
    if !rotating.is_empty() {
        group(&mut d, "rotating", &rotating);
        let _ = writeln!(
            d,
            "fix spin rotating move rotate 0.0 0.0 0.0 0.0 0.0 1.0 {}",
            g(2.0 * std::f64::consts::PI / omega)
        );
    }
    for (k, p) in job.particles.iter().enumerate() {
        if let Motion::Prescribed { velocity, omega_z } = p.motion {
            if omega_z == 0.0 {
                let _ = writeln!(d, "group pm{} id {}", k + 1, k + 1);
                let _ = writeln!(
                    d,
                    "fix mv{} pm{} move linear {} {} {}",
                    k + 1,
                    k + 1,
                    g(velocity.x),
                    g(velocity.y),
                    g(velocity.z)
                );
            }
        }
    }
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
    let gv = c.gravity;
    if gv.length() > 0.0 {
        let u = gv.normalize();
        let _ = writeln!(
            d,
            "fix grav all gravity {} vector {} {} {}",
            g(gv.length()),
            g(u.x),
            g(u.y),
            g(u.z)
        );
    }
    let _ = writeln!(d, "thermo {}", job.steps.max(1));
    let _ = writeln!(d, "thermo_modify norm no lost ignore");
    let every = job.every.max(1);
    if job.trajectory {
        let cols = "id x y z vx vy vz omegax omegay omegaz fx fy fz";
        let _ = writeln!(d, "dump d1 all custom {every} {DUMP} {cols}");
        let _ = writeln!(
            d,
            "dump_modify d1 sort id format \"%d{}\"",
            " %.17g".repeat(12)
        );
    }
    if !job.torque_groups.is_empty() {
        // Torque about z on each group: sum of x fy - y fx + tqz (RESEARCH.md, case 2).
        let _ = writeln!(d, "compute tq all property/atom tqx tqy tqz");
        let _ = writeln!(d, "variable tz atom x*fy-y*fx+c_tq[3]");
        let mut fields = vec!["$(step)".to_string()];
        for (k, (_, members)) in job.torque_groups.iter().enumerate() {
            let ids: Vec<String> = members.iter().map(|i| (i + 1).to_string()).collect();
            group(&mut d, &format!("tg{k}"), &ids);
            let _ = writeln!(d, "compute T{k} tg{k} reduce sum v_tz");
            let _ = writeln!(d, "variable T{k} equal c_T{k}");
            fields.push(format!("${{T{k}}}"));
        }
        let mut names: Vec<&str> = job.torque_groups.iter().map(|g| g.0.as_str()).collect();
        if !job.momentum_group.is_empty() {
            // L_z = m (x v_y - y v_x) + (2/5) m r^2 omega_z (RESEARCH.md, case 2).
            let ids: Vec<String> = job
                .momentum_group
                .iter()
                .map(|i| (i + 1).to_string())
                .collect();
            group(&mut d, "lgroup", &ids);
            let _ = writeln!(d, "compute sp all property/atom radius omegaz");
            let _ = writeln!(
                d,
                "variable lz atom mass*(x*vy-y*vx)+0.4*mass*c_sp[1]*c_sp[1]*c_sp[2]"
            );
            let _ = writeln!(d, "compute Lz lgroup reduce sum v_lz");
            let _ = writeln!(d, "variable Lz equal c_Lz");
            fields.push("${Lz}".into());
            names.push("L_z");
        }
        let _ = writeln!(
            d,
            "fix tprint all print {every} \"{}\" file {TORQUE} screen no title \"# step {}\"",
            fields.join(" "),
            names.join(" ")
        );
    }
    if job.snapshot_every > 0 {
        // Particles, and every interaction with the force on its first atom
        // (pair/gran/local re-evaluates the forces at output time with the
        // end-of-step velocities: RESEARCH.md, dump local pitfall).
        let se = job.snapshot_every;
        let cols = "id radius x y z vx vy vz omegax omegay omegaz";
        let _ = writeln!(d, "dump snp all custom {se} {SNAP_PARTICLES} {cols}");
        let _ = writeln!(
            d,
            "dump_modify snp sort id format \"%d{}\"",
            " %.17g".repeat(10)
        );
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

    fn write_input(&self, job: &Job, dir: &Path) -> Result<(), AdapterError> {
        let (d, data) = deck(job)?;
        for (name, text) in [(DECK, d), (DATA, data)] {
            let p = dir.join(name);
            std::fs::write(&p, text).map_err(|e| AdapterError::io(&p, e))?;
        }
        Ok(())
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
        let mut out = Outputs::default();
        if job.trajectory {
            let p = dir.join(DUMP);
            let bytes = std::fs::read(&p).map_err(|e| AdapterError::io(&p, e))?;
            let frames = dump::parse(&p, &bytes)?;
            out.trajectory = Some(trajectory(job, &p, &frames)?);
        }
        if !job.torque_groups.is_empty() {
            out.torques = Some(torques(job, &dir.join(TORQUE))?);
        }
        if job.snapshot_every > 0 {
            out.snapshots = snapshots(job, &dir.join(SNAP_PARTICLES), &dir.join(SNAP_CONTACTS))?;
        }
        Ok(out)
    }
}

/// The trajectory of a job from its dump frames (atom k+1 = particle k).
pub fn trajectory(
    job: &Job,
    file: &Path,
    frames: &[dump::Frame],
) -> Result<Trajectory, AdapterError> {
    let n = job.particles.len();
    let expected = job.steps / job.every.max(1) + 1;
    if frames.len() as u64 != expected {
        return Err(AdapterError::Parse {
            file: file.to_path_buf(),
            line: 0,
            message: format!(
                "{} frames, expected {expected} (run cut short?)",
                frames.len()
            ),
        });
    }
    let mut t = Trajectory::default();
    for f in frames {
        let col = |name: &str| {
            f.col(name).ok_or_else(|| AdapterError::Parse {
                file: file.to_path_buf(),
                line: 0,
                message: format!("frame of step {} has no column `{name}`", f.step),
            })
        };
        let c: Vec<usize> = [
            "id", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz", "fx", "fy", "fz",
        ]
        .iter()
        .map(|s| col(s))
        .collect::<Result<_, _>>()?;
        if f.rows.len() != n {
            return Err(AdapterError::Parse {
                file: file.to_path_buf(),
                line: 0,
                message: format!(
                    "frame of step {} has {} atoms, the job {n}",
                    f.step,
                    f.rows.len()
                ),
            });
        }
        let v3 = |r: &Vec<f64>, k: usize| DVec3::new(r[c[k]], r[c[k + 1]], r[c[k + 2]]);
        let mut pos = vec![DVec3::ZERO; n];
        let mut vel = vec![DVec3::ZERO; n];
        let mut spin = vec![DVec3::ZERO; n];
        let mut force = vec![DVec3::ZERO; n];
        let mut seen = vec![false; n];
        for r in &f.rows {
            let idf = r[c[0]];
            let id = idf as usize;
            if idf.fract() != 0.0 || id == 0 || id > n || seen[id - 1] {
                return Err(AdapterError::Parse {
                    file: file.to_path_buf(),
                    line: 0,
                    message: format!(
                        "frame of step {} has atom id {idf} outside 1..={n} or twice",
                        f.step
                    ),
                });
            }
            seen[id - 1] = true;
            pos[id - 1] = v3(r, 1);
            vel[id - 1] = v3(r, 4);
            spin[id - 1] = v3(r, 7);
            force[id - 1] = v3(r, 10);
        }
        t.t.push(f.step as f64 * job.config.dt);
        t.pos.push(pos);
        t.vel.push(vel);
        t.spin.push(spin);
        t.force.push(force);
    }
    Ok(t)
}

/// Parse the `fix print` torque file: a `#` title line, then `step T0 T1 ...`,
/// one row per output interval.
pub fn torques(job: &Job, path: &Path) -> Result<TorqueTable, AdapterError> {
    crate::parse_torque_table(job, path, (job.steps / job.every.max(1)) as usize)
}

fn read_dump(path: &Path) -> Result<Vec<dump::Frame>, AdapterError> {
    let bytes = std::fs::read(path).map_err(|e| AdapterError::io(path, e))?;
    dump::parse(path, &bytes)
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
    let pf = read_dump(particles)?;
    let cf = read_dump(contacts)?;
    let expected = job.steps / job.snapshot_every.max(1) + 1;
    for (file, frames) in [(particles, &pf), (contacts, &cf)] {
        if frames.len() as u64 != expected {
            return Err(AdapterError::Parse {
                file: file.to_path_buf(),
                line: 0,
                message: format!(
                    "{} frames, expected {expected} (run cut short?)",
                    frames.len()
                ),
            });
        }
    }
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
        if fp.step != fc.step {
            return Err(bad(
                contacts,
                format!(
                    "frame of step {} where {} has step {}",
                    fc.step,
                    particles.display(),
                    fp.step
                ),
            ));
        }
        let names = [
            "id", "radius", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz",
        ];
        let c: Vec<usize> = names
            .iter()
            .map(|s| {
                fp.col(s).ok_or_else(|| {
                    bad(
                        particles,
                        format!("frame of step {} has no column `{s}`", fp.step),
                    )
                })
            })
            .collect::<Result<_, _>>()?;
        let index = |file: &Path, id: f64| -> Result<usize, AdapterError> {
            let k = id as usize;
            if id.fract() != 0.0 || k == 0 || k > n {
                return Err(bad(
                    file,
                    format!("frame of step {}: atom id {id} outside 1..={n}", fp.step),
                ));
            }
            Ok(k - 1)
        };
        let mut snap = Snapshot {
            t: fp.step as f64 * job.config.dt,
            ..Default::default()
        };
        let mut seen = vec![false; n];
        for r in &fp.rows {
            let v3 = |k: usize| DVec3::new(r[c[k]], r[c[k + 1]], r[c[k + 2]]);
            let i = index(particles, r[c[0]])?;
            if std::mem::replace(&mut seen[i], true) {
                return Err(bad(
                    particles,
                    format!("frame of step {}: atom id {} twice", fp.step, i + 1),
                ));
            }
            snap.particles.push(SnapParticle {
                index: i,
                radius: r[c[1]],
                pos: v3(2),
                vel: v3(5),
                spin: v3(8),
            });
        }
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
