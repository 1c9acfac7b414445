//! YADE 2023.02a (Debian's `yade`).
//!
//! Facts used (each checked in runs, see `adapters/yade/RESEARCH.md`): run
//! headless with `yade -n -x -j1 script.py`; `O.run(N, True)` or `O.step()`
//! blocks; exit codes 0 success, 1 Python exception, `sys.exit(n)`, 134 on a
//! C++ abort; `ViscElMat` combines two materials in series, so per-material
//! kn, cn, ks, cs are twice the pair values, and all four must be set;
//! `NewtonIntegrator` damps by 0.2 unless `damping=0`; the normal force is
//! clipped at zero; after `O.step()` positions are at the step and velocities
//! half a step behind (leapfrog); use `O.iter * dt` for the time.
//!
//! The script writes its results to a temporary name and renames it, so a
//! crash never leaves a file that looks whole.
//!
//! Supported jobs so far: free, fixed and rotating spheres in free space or
//! against plane walls of any normal (a facet of the spheres' own ViscElMat
//! with `Ig2_Facet_Sphere_ScGeom`, the native plane's contact geometry, see
//! [`wall_facets`]) with the linear laws (its normal force is always clipped
//! at zero), and YADE's Willett_analytic bridges between spheres. Refused
//! with the reason: cylinder walls, bridges to walls, angular periodic
//! boundaries (a box periodic in x and y with floor planes is translated:
//! [`periodic_floors`]),
//! the paper's Willett and the easo bridges, motions that translate and
//! rotate at once, several densities.

use crate::{
    AdapterError, Code, Job, Outputs, SnapContact, SnapParticle, Snapshot, TorqueTable, Trajectory,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use wetcell_engine::{Boundary, BridgeLaw, DVec3, Motion, Wall};

/// The YADE adapter.
#[derive(Clone, Debug)]
pub struct Yade {
    /// The program (from `WETCELL_YADE`, else `yade` on PATH).
    pub program: PathBuf,
    /// OpenMP threads (`yade -jN`).
    pub threads: usize,
}

impl Default for Yade {
    fn default() -> Self {
        Yade {
            program: crate::program("WETCELL_YADE", "yade"),
            threads: 1,
        }
    }
}

/// The file in which the script writes the wall time of `O.run` (s): the
/// time stepping took, without start-up and input.
pub const LOOP_TIME: &str = "loop_time.txt";

/// The floor planes of a periodic box as YADE walls: the z of each plane
/// (normal +z). YADE's periodic collider refuses bodies larger than half the
/// cell unless `allowBiggerThanPeriod=True`, which the script sets; a tiled
/// floor of facets would be seamed (a sphere near a seam touches two facets:
/// tried, the bed then moved 1e-2 diameters in 100 steps). The wall's
/// contact point is on the plane (`Ig2_Wall_Sphere_ScGeom`), the native one
/// halfway through the overlap: the lever arm of the wall's tangential force
/// differs by delta/2.
pub fn periodic_floors(job: &Job) -> Vec<f64> {
    if !matches!(job.config.boundary, Boundary::PeriodicXY { .. }) {
        return vec![];
    }
    job.config
        .walls
        .iter()
        .filter_map(|w| match *w {
            Wall::Plane { point, .. } => Some(point.z),
            _ => None,
        })
        .collect()
}

const SCRIPT: &str = "wetcell_job.py";
const TRAJ: &str = "trajectory.txt";
const SCREEN: &str = "screen.txt";
const PARTICLES: &str = "particles.txt";
const TORQUE: &str = "torque.txt";
/// The iteration reached, rewritten as the script runs (progress lines).
const PROGRESS: &str = "progress.txt";
const SNAP: &str = "snap";

fn unsupported(job: &Job, what: impl Into<String>) -> AdapterError {
    AdapterError::unsupported("yade", job, what)
}

/// Check that the job can be written for YADE.
pub fn check(job: &Job) -> Result<(), AdapterError> {
    let c = &job.config;
    if let Some(what) = crate::boundary_mismatch(job, "YADE") {
        return Err(unsupported(job, what));
    }
    wall_facets(job)?;
    if !c.walls.is_empty() && c.laws.bridge.wet() {
        return Err(unsupported(
            job,
            "liquid bridges to geometric walls are not translated (ViscElCapMat against a facet is untested)",
        ));
    }
    if let Boundary::PeriodicXY { .. } = c.boundary {
        let floor_only = c
            .walls
            .iter()
            .all(|w| matches!(w, Wall::Plane { normal, .. } if normal.normalize() == DVec3::Z));
        if !floor_only || !job.torque_groups.is_empty() || job.snapshot_every > 0 {
            return Err(unsupported(
                job,
                "a periodic x-y box is translated with floor planes (normal +z) only and without torque groups or snapshots",
            ));
        }
    }
    match c.laws.bridge {
        BridgeLaw::Willett(w) if w.wet() => {
            return Err(unsupported(
                job,
                "YADE's Willett_analytic differs from the paper's law (no force in contact, later rupture): use law = \"willett_yade\" for parity",
            ))
        }
        BridgeLaw::Easo(e) if e.volume > 0.0 => {
            return Err(unsupported(
                job,
                "YADE has no easo capillary law (use law = \"willett_yade\")",
            ))
        }
        _ => {}
    }
    let mut omega: Option<f64> = None;
    for p in &job.particles {
        if let Motion::Prescribed { velocity, omega_z } = p.motion {
            if velocity != DVec3::ZERO && omega_z != 0.0 {
                return Err(unsupported(
                    job,
                    "a prescribed motion that both translates and rotates is not translated",
                ));
            }
            if omega_z == 0.0 {
                // A fixed body with a velocity: NewtonIntegrator moves it by
                // v dt and keeps v (RESEARCH.md, case 3).
                continue;
            }
            if omega.is_some_and(|w| w != omega_z) {
                return Err(unsupported(job, "prescribed rotations must share one rate"));
            }
            omega = Some(omega_z);
        }
    }
    if let Some(what) = crate::spring_limit_mismatch(job, "YADE") {
        return Err(unsupported(job, what));
    }
    if job.particles.is_empty() {
        return Err(unsupported(job, "no particles"));
    }
    if job
        .particles
        .iter()
        .any(|p| p.density != job.particles[0].density)
    {
        return Err(unsupported(
            job,
            "particles of several densities are not translated yet",
        ));
    }
    Ok(())
}

fn v3(v: DVec3) -> String {
    format!("({:e}, {:e}, {:e})", v.x, v.y, v.z)
}

/// The facet that stands for a plane wall: an equilateral triangle in the
/// plane, centred on the projection of the free particles' mean position,
/// large enough that every contact stays on its face (RESEARCH.md, case 4).
/// `Ig2_Facet_Sphere_ScGeom` puts the contact point halfway through the
/// overlap, as the native plane does (`Ig2_Wall_Sphere_ScGeom` puts it on
/// the wall, a lever arm of r - delta instead of r - delta/2).
///
/// Planes of any normal; the facet acts on both of its sides, so every free
/// particle must start with its centre on the plane's inside. Cylinders are
/// refused.
pub fn wall_facets(job: &Job) -> Result<Vec<[DVec3; 3]>, AdapterError> {
    if let Boundary::PeriodicXY { .. } = job.config.boundary {
        // The floors are walls there (see periodic_floors).
        return Ok(vec![]);
    }
    let free: Vec<&wetcell_engine::ParticleInit> = job
        .particles
        .iter()
        .filter(|p| p.motion.is_free())
        .collect();
    let mut out = Vec::new();
    for (w, wall) in job.config.walls.iter().enumerate() {
        let (point, normal) = match *wall {
            Wall::Plane { point, normal } => (point, normal.normalize()),
            Wall::Cylinder { .. } => {
                return Err(unsupported(
                    job,
                    format!("wall {w}: cylinder walls are not translated yet (YADE would need a facet cylinder, which is not exact)"),
                ))
            }
        };
        if !normal.is_finite() {
            return Err(unsupported(
                job,
                format!("wall {w}: the plane has no normal"),
            ));
        }
        for (k, p) in job.particles.iter().enumerate() {
            if p.motion.is_free() && (p.position - point).dot(normal) <= 0.0 {
                return Err(unsupported(
                    job,
                    format!("wall {w}: particle {k} starts with its centre behind the plane; a YADE facet acts on both sides, the native plane on its inside only"),
                ));
            }
        }
        if free.is_empty() {
            continue;
        }
        let mean = free.iter().map(|p| p.position).sum::<DVec3>() / free.len() as f64;
        let centre = mean - (mean - point).dot(normal) * normal;
        let onto = |x: DVec3| {
            let q = x - centre;
            (q - q.dot(normal) * normal).length()
        };
        let spread = free.iter().map(|p| onto(p.position)).fold(0.0, f64::max);
        let rmax = free.iter().map(|p| p.radius).fold(0.0, f64::max);
        let vmax = free
            .iter()
            .map(|p| p.velocity.length() + p.radius * p.spin.length())
            .fold(0.0, f64::max);
        let duration = job.steps as f64 * job.config.dt;
        // Inscribed radius: the spread, ten times the free flight at the
        // largest initial speed, and ten radii.
        let r_in = spread + 10.0 * vmax * duration + 10.0 * rmax;
        let t1 = normal.any_orthonormal_vector();
        let t2 = normal.cross(t1);
        let corner = |deg: f64| {
            let a = deg.to_radians();
            centre + 2.0 * r_in * (a.cos() * t1 + a.sin() * t2)
        };
        out.push([corner(90.0), corner(210.0), corner(330.0)]);
    }
    Ok(out)
}

/// The particle file of a job: `radius x y z vx vy vz wx wy wz kind` per
/// line, kind 0 free, 1 fixed (moving at its velocity, if any), 2 rotating.
pub fn particle_file(job: &Job) -> String {
    let mut s = String::new();
    for p in &job.particles {
        let (v, w, kind) = match p.motion {
            Motion::Free => (p.velocity, p.spin, 0),
            Motion::Fixed => (DVec3::ZERO, DVec3::ZERO, 1),
            Motion::Prescribed {
                velocity,
                omega_z: 0.0,
            } => (velocity, DVec3::ZERO, 1),
            Motion::Prescribed { omega_z, .. } => (
                omega_z * DVec3::Z.cross(p.position),
                DVec3::new(0.0, 0.0, omega_z),
                2,
            ),
        };
        let x = p.position;
        let _ = writeln!(
            s,
            "{:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {kind}",
            p.radius, x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z
        );
    }
    s
}

/// The Python script of a job.
pub fn script(job: &Job) -> Result<String, AdapterError> {
    check(job)?;
    let c = &job.config;
    let l = &c.laws;
    let every = job.every.max(1);
    let omega = job
        .particles
        .iter()
        .find_map(|p| match p.motion {
            Motion::Prescribed { omega_z, .. } => Some(omega_z),
            _ => None,
        })
        .unwrap_or(0.0);
    // Masks (RESEARCH.md, case 2): mobile 3, walls 6, and
    // avoidSelfInteractionMask 4 keeps walls from touching walls.
    let (mut mm, mw, mut avoid) = if c.exclude_non_free_pairs {
        (3, 6, 4)
    } else {
        (1, 1, 0)
    };
    // Wall facets (RESEARCH.md, case 4): mask 48 meets the free spheres'
    // bit 16 only (the native walls act on free particles only), and bit 32
    // in avoidSelfInteractionMask keeps facets from pairing with facets.
    let facets = wall_facets(job)?;
    let floors = periodic_floors(job);
    if !facets.is_empty() || !floors.is_empty() {
        mm |= 16;
        avoid |= 32;
    }
    let groups: Vec<String> = job
        .torque_groups
        .iter()
        .map(|(_, m)| {
            format!(
                "[{}]",
                m.iter()
                    .map(|i| i.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            )
        })
        .collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# wetcell job `{}`: generated YADE script. Exit 0 on success.",
        crate::quote::comment(&job.name)
    );
    let _ = writeln!(s, "import math, os, sys, time");
    if let Boundary::PeriodicXY { lx, ly } = c.boundary {
        // The cell is periodic in z too: make it twice the highest particle
        // plus 20 radii, so nothing meets the floor's image.
        let top = job
            .particles
            .iter()
            .map(|p| p.position.z + p.radius)
            .fold(0.0, f64::max);
        let rmax = job.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        let lz = 2.0 * top + 20.0 * rmax;
        let _ = writeln!(
            s,
            "O.periodic = True\nO.cell.hSize = Matrix3({lx:e}, 0, 0, 0, {ly:e}, 0, 0, 0, {lz:e})"
        );
    }
    // Series combination of two equal materials: per-material = 2 x pair.
    // Bridges (RESEARCH.md, case 3): ViscElCapMat, Willett_analytic, theta in
    // degrees, dcap 0 (no viscous part), equal on both materials.
    let (material, ip2, law2) = match l.bridge {
        BridgeLaw::WillettYade(y) if y.volume > 0.0 => (
            format!(
                "ViscElCapMat(Capillar=True, CapillarType='Willett_analytic', Vb={:e}, gamma={:e}, theta={:?}, dcap=0.0, ",
                y.volume,
                y.surface_tension,
                y.contact_angle.to_degrees()
            ),
            "Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys",
            "Law2_ScGeom_ViscElCapPhys_Basic",
        ),
        _ => (
            "ViscElMat(".to_string(),
            "Ip2_ViscElMat_ViscElMat_ViscElPhys",
            "Law2_ScGeom_ViscElPhys_Basic",
        ),
    };
    let _ = writeln!(
        s,
        "mat = O.materials.append({material}kn={:e}, cn={:e}, ks={:e}, cs={:e}, frictionAngle={:e}, density={:e}))",
        2.0 * l.normal.stiffness,
        2.0 * l.normal.damping,
        2.0 * l.tangential.stiffness,
        2.0 * l.tangential.damping,
        l.tangential.friction.atan(),
        job.particles[0].density
    );
    let body = format!(
        r#"ids = []; rot = []
for line in open('{PARTICLES}'):
    v = line.split()
    r, x, y, z, vx, vy, vz, wx, wy, wz = [float(a) for a in v[:10]]; kind = int(v[10])
    b = O.bodies.append(sphere((x, y, z), r, material=mat, fixed=(kind != 0), mask=({mm} if kind == 0 else {mw})))
    O.bodies[b].state.vel = Vector3(vx, vy, vz); O.bodies[b].state.angVel = Vector3(wx, wy, wz)
    ids.append(b)
    if kind == 2: rot.append(b)
groups = [{groups}]
lgroup = [{lgroup}]
trows = []
def torques():
    if O.iter == 0: return
    vals = ['%.17g' % sumTorques([ids[i] for i in g], (0, 0, 1), (0, 0, 0)) for g in groups]
    if lgroup:
        # L_z = m (x v_y - y v_x) + I omega_z, velocities half a step behind.
        L = 0.0
        for i in lgroup:
            st = O.bodies[ids[i]].state
            L += st.mass * (st.pos[0] * st.vel[1] - st.pos[1] * st.vel[0]) + st.inertia[2] * st.angVel[2]
        vals.append('%.17g' % L)
    trows.append(' '.join([str(O.iter)] + vals))
    if len(trows) % 10 == 0: put('{PROGRESS}', '%d\n' % O.iter)
index = dict((b, k) for k, b in enumerate(ids))
def put(name, text):
    tmp = name + '.tmp'
    with open(tmp, 'w') as f:
        f.write(text)
    os.rename(tmp, name)
def snap():
    if O.iter == 0: return
    k = O.iter // {snap_every}
    rows = ['%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g' % ((k2, O.bodies[b].shape.radius) + tuple(O.bodies[b].state.pos) + tuple(O.bodies[b].state.vel) + tuple(O.bodies[b].state.angVel)) for k2, b in enumerate(ids)]
    put('{SNAP}_particles_%05d.txt' % k, '# iter %d: index radius x y z vx vy vz wx wy wz\n' % O.iter + '\n'.join(rows) + '\n')
    rows = []
    for I in O.interactions:
        if not I.isReal or I.id1 not in index or I.id2 not in index: continue
        f = -(I.phys.normalForce + I.phys.shearForce)
        b = O.bodies[I.id2].state.pos - O.bodies[I.id1].state.pos
        rows.append('%d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g' % (index[I.id1], index[I.id2], f[0], f[1], f[2], b[0], b[1], b[2], I.geom.penetrationDepth))
    put('{SNAP}_contacts_%05d.txt' % k, '# iter %d: i j fx fy fz bx by bz overlap (force on i)\n' % O.iter + ''.join(r + '\n' for r in rows))
{facet_lines}engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(){bo1_facet}], avoidSelfInteractionMask={avoid}{bigger}),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(){ig2_facet}], [{ip2}()], [{law2}()])]
if groups: engines.append(PyRunner(command='torques()', iterPeriod={every}))
if {snap_every} > 0: engines.append(PyRunner(command='snap()', iterPeriod=max({snap_every}, 1)))
if rot: engines.append(RotationEngine(ids=rot, rotationAxis=(0, 0, 1), angularVelocity={omega:e}, rotateAroundZero=True, zeroPoint=(0, 0, 0)))
engines.append(NewtonIntegrator(damping=0.0, gravity={gravity}))
O.engines = engines
O.dt = {dt:e}
rows = []
def rec():
    vals = [str(O.iter)]
    for i in ids:
        st = O.bodies[i].state; f = O.forces.f(i)
        vals += ['%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g' % (st.pos[0], st.pos[1], st.pos[2], st.vel[0], st.vel[1], st.vel[2], st.angVel[0], st.angVel[1], st.angVel[2], f[0], f[1], f[2])]
    rows.append(' '.join(vals))
"#,
        groups = groups.join(", "),
        lgroup = job
            .momentum_group
            .iter()
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(","),
        snap_every = job.snapshot_every,
        facet_lines = facets
            .iter()
            .map(|f| format!(
                "O.bodies.append(facet([{}, {}, {}], material=mat, fixed=True, mask=48))\n",
                v3(f[0]),
                v3(f[1]),
                v3(f[2])
            ))
            .chain(floors.iter().map(|z| format!(
                "O.bodies.append(wall({z:e}, axis=2, sense=1, material=mat, mask=48))\n"
            )))
            .collect::<String>(),
        bo1_facet = if !floors.is_empty() {
            ", Bo1_Wall_Aabb()"
        } else if facets.is_empty() {
            ""
        } else {
            ", Bo1_Facet_Aabb()"
        },
        ig2_facet = if !floors.is_empty() {
            ", Ig2_Wall_Sphere_ScGeom()"
        } else if facets.is_empty() {
            ""
        } else {
            ", Ig2_Facet_Sphere_ScGeom()"
        },
        bigger = if floors.is_empty() {
            ""
        } else {
            ", allowBiggerThanPeriod=True"
        },
        gravity = v3(c.gravity),
        ip2 = ip2,
        law2 = law2,
        dt = c.dt,
    );
    s.push_str(&body);
    if job.trajectory {
        let _ = writeln!(s, "rec()\nfor n in range({}):\n    O.step()\n    if O.iter % {every} == 0:\n        rec()", job.steps);
        let _ = writeln!(
            s,
            "tmp = '{TRAJ}.tmp'\nwith open(tmp, 'w') as f:\n    f.write('{TRAJ_TITLE}\\n')\n    f.write('\\n'.join(rows) + '\\n')\nos.rename(tmp, '{TRAJ}')"
        );
    } else {
        let _ = writeln!(
            s,
            "t0 = time.time()\nO.run({}, True)\nput('{LOOP_TIME}', '%.9g\\n' % (time.time() - t0))",
            job.steps
        );
    }
    if !job.torque_groups.is_empty() {
        let _ = writeln!(
            s,
            "tmp = '{TORQUE}.tmp'\nwith open(tmp, 'w') as f:\n    f.write('{TORQUE_TITLE}\\n')\n    f.write(''.join(r + '\\n' for r in trows))\nos.rename(tmp, '{TORQUE}')"
        );
    }
    let _ = writeln!(s, "sys.exit(0)");
    Ok(s)
}

impl Code for Yade {
    fn progress_file(&self) -> Option<&'static str> {
        // Rewritten every tenth torque row by the script.
        Some(PROGRESS)
    }
    fn name(&self) -> &'static str {
        "yade"
    }

    fn version(&self) -> Result<String, AdapterError> {
        let out = Command::new(&self.program)
            .arg("--version")
            .stdin(Stdio::null())
            .output()
            .map_err(|_| AdapterError::NotFound {
                code: "yade".into(),
                hint: format!(
                    "`{}` cannot be started; install it with `apt-get install -y yade` (as root) or set WETCELL_YADE to the program",
                    self.program.display()
                ),
            })?;
        let text = String::from_utf8_lossy(&out.stdout);
        text.lines()
            .find(|l| l.contains("Yade version"))
            .map(|l| l.trim().to_string())
            .ok_or_else(|| AdapterError::NotFound {
                code: "yade".into(),
                hint: format!(
                    "`{} --version` printed no Yade version line",
                    self.program.display()
                ),
            })
    }

    fn check(&self, job: &Job) -> Result<(), AdapterError> {
        check(job)
    }

    fn write_input(&self, job: &Job, dir: &Path) -> Result<(), AdapterError> {
        for (name, text) in [(SCRIPT, script(job)?), (PARTICLES, particle_file(job))] {
            let p = dir.join(name);
            std::fs::write(&p, text).map_err(|e| AdapterError::io(&p, e))?;
        }
        Ok(())
    }

    fn run(&self, job: &Job, dir: &Path) -> Result<(), AdapterError> {
        let mut cmd = Command::new(&self.program);
        cmd.args(["-n", "-x", &format!("-j{}", self.threads.max(1)), SCRIPT]);
        let (status, tail) = crate::run_logged(cmd, &self.program, dir, SCREEN, 15)?;
        if !status.success() {
            let what = match status.code() {
                Some(1) => "exit 1: a Python exception".to_string(),
                Some(134) => "exit 134: the engine aborted".to_string(),
                Some(c) => format!("exit {c}"),
                None => status.to_string(),
            };
            return Err(AdapterError::Failed {
                code: "yade".into(),
                status: what,
                dir: dir.to_path_buf(),
                tail,
            });
        }
        let expected = if job.trajectory { TRAJ } else { TORQUE };
        if (job.trajectory || !job.torque_groups.is_empty()) && !dir.join(expected).exists() {
            return Err(AdapterError::Failed {
                code: "yade".into(),
                status: "exit 0 without results".into(),
                dir: dir.to_path_buf(),
                tail: format!("{expected} was not written"),
            });
        }
        Ok(())
    }

    fn clips_normal_force(&self) -> bool {
        true
    }

    fn parse(&self, job: &Job, dir: &Path) -> Result<Outputs, AdapterError> {
        let mut out = Outputs::default();
        if job.trajectory {
            let p = dir.join(TRAJ);
            let bytes = std::fs::read(&p).map_err(|e| AdapterError::io(&p, e))?;
            out.trajectory = Some(parse_trajectory(job, &p, &bytes)?);
        }
        if !job.torque_groups.is_empty() {
            out.torques = Some(parse_torques(job, &dir.join(TORQUE))?);
        }
        // PyRunner runs at iterations snapshot_every, 2 snapshot_every, ...
        // below the last.
        if let Some(n) = job.steps.saturating_sub(1).checked_div(job.snapshot_every) {
            for k in 1..=n {
                out.snapshots.push(parse_snapshot(job, dir, k)?);
            }
        }
        Ok(out)
    }
}

/// The first line of the trajectory file the YADE script writes.
pub const TRAJ_TITLE: &str = "# iter, then per body: x y z vx vy vz wx wy wz fx fy fz";
/// The first line of its torque file.
pub const TORQUE_TITLE: &str = "# iter, then the torque about z on each group (sumTorques)";

/// Parse the script's trajectory file (its first line must be
/// [`TRAJ_TITLE`]).
pub fn parse_trajectory(job: &Job, file: &Path, bytes: &[u8]) -> Result<Trajectory, AdapterError> {
    let err = |line: usize, message: String| AdapterError::Parse {
        file: file.to_path_buf(),
        line,
        message,
    };
    let text = std::str::from_utf8(bytes).map_err(|_| err(0, "not UTF-8".into()))?;
    if !text.ends_with('\n') {
        return Err(err(
            text.lines().count(),
            "the file ends in the middle of a line (truncated)".into(),
        ));
    }
    if let Some(first) = text.lines().next() {
        if first.trim_end() != TRAJ_TITLE {
            return Err(err(
                1,
                format!("expected the title `{TRAJ_TITLE}` (what wetcell's script writes first), found `{first}`"),
            ));
        }
    }
    let n = job.particles.len();
    let mut t = Trajectory::default();
    for (k, line) in text.lines().enumerate() {
        if line.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| err(k + 1, "not a row of numbers".into()))?;
        // Rows are written at iterations 0, every, 2 every, ...
        let want = t.t.len() as u64 * job.every.max(1);
        let iter = line.split_whitespace().next().unwrap_or("");
        if iter.parse::<u64>() != Ok(want) {
            return Err(err(
                k + 1,
                format!("iteration `{iter}`, expected {want} (rows at 0, every, 2 every, ...)"),
            ));
        }
        if v.len() != 1 + 12 * n {
            return Err(err(
                k + 1,
                format!(
                    "{} values, expected {} (the step and 12 per body)",
                    v.len(),
                    1 + 12 * n
                ),
            ));
        }
        let b = |i: usize, o: usize| {
            DVec3::new(v[1 + 12 * i + o], v[2 + 12 * i + o], v[3 + 12 * i + o])
        };
        t.t.push(v[0] * job.config.dt);
        t.pos.push((0..n).map(|i| b(i, 0)).collect());
        t.vel.push((0..n).map(|i| b(i, 3)).collect());
        t.spin.push((0..n).map(|i| b(i, 6)).collect());
        t.force.push((0..n).map(|i| b(i, 9)).collect());
    }
    let expected = (job.steps / job.every.max(1) + 1) as usize;
    if t.t.len() != expected {
        return Err(err(0, format!("{} rows, expected {expected}", t.t.len())));
    }
    // The forces of a row written after `O.step()` were computed from the
    // positions of the step before. With a row at every step they are moved
    // back one row, so that each row's positions and forces belong together
    // (as in the velocity Verlet codes); the last row then has none (NaN).
    // With rows further apart they lag by one step.
    if job.every <= 1 && !t.force.is_empty() {
        t.force.remove(0);
        t.force.push(vec![DVec3::splat(f64::NAN); n]);
    }
    Ok(t)
}

/// Parse the script's torque file: `iter T0 T1 ...` per output (sumTorques).
/// The PyRunner runs in iterations every, 2 every, ... below the last.
pub fn parse_torques(job: &Job, file: &Path) -> Result<TorqueTable, AdapterError> {
    crate::parse_torque_table(
        job,
        file,
        TORQUE_TITLE,
        (job.steps.saturating_sub(1) / job.every.max(1)) as usize,
    )
}

/// Parse snapshot `k` (`snap_particles_KKKKK.txt`, `snap_contacts_KKKKK.txt`):
/// a `# iter N: ...` line, then one row per body (`index radius x y z vx vy
/// vz wx wy wz`, velocities half a step behind) or per real interaction
/// (`i j fx fy fz bx by bz overlap`, the force on i is `-(normalForce +
/// shearForce)`, which leaves out the viscous shear part when cs > 0).
pub fn parse_snapshot(job: &Job, dir: &Path, k: u64) -> Result<Snapshot, AdapterError> {
    let read = |name: String, width: usize| -> Result<(u64, Vec<Vec<f64>>), AdapterError> {
        let file = dir.join(name);
        let bytes = std::fs::read(&file).map_err(|e| AdapterError::io(&file, e))?;
        let err = |line: usize, message: String| AdapterError::Parse {
            file: file.clone(),
            line,
            message,
        };
        let text = std::str::from_utf8(&bytes).map_err(|_| err(0, "not UTF-8".into()))?;
        if !text.ends_with('\n') {
            return Err(err(
                text.lines().count(),
                "the file ends in the middle of a line (truncated)".into(),
            ));
        }
        let mut lines = text.lines();
        let head = lines.next().unwrap_or("");
        let iter: u64 = head
            .strip_prefix("# iter ")
            .and_then(|r| r.split(':').next())
            .and_then(|r| r.parse().ok())
            .ok_or_else(|| err(1, format!("expected `# iter N: ...`, found `{head}`")))?;
        let mut rows = Vec::new();
        for (n, line) in lines.enumerate() {
            let v: Vec<f64> = line
                .split_whitespace()
                .map(|x| x.parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| err(n + 2, format!("`{line}` is not a row of numbers")))?;
            if v.len() != width {
                return Err(err(n + 2, format!("{} values, expected {width}", v.len())));
            }
            rows.push(v);
        }
        Ok((iter, rows))
    };
    let n = job.particles.len();
    let pname = format!("{SNAP}_particles_{k:05}.txt");
    let cname = format!("{SNAP}_contacts_{k:05}.txt");
    let (iter, pr) = read(pname.clone(), 11)?;
    let (_, cr) = read(cname.clone(), 9)?;
    // Row r of a file is line r + 2 (after the `# iter` line).
    let index = |name: &str, row: usize, v: f64| -> Result<usize, AdapterError> {
        if v < 0.0 || v.fract() != 0.0 || v as usize >= n {
            return Err(AdapterError::Parse {
                file: dir.join(name),
                line: row + 2,
                message: format!("body index {v} outside 0..{n}"),
            });
        }
        Ok(v as usize)
    };
    if pr.len() != n {
        return Err(AdapterError::Parse {
            file: dir.join(&pname),
            line: 0,
            message: format!("{} bodies, the job has {n}", pr.len()),
        });
    }
    let mut s = Snapshot {
        t: iter as f64 * job.config.dt,
        ..Default::default()
    };
    for (row, r) in pr.iter().enumerate() {
        s.particles.push(SnapParticle {
            index: index(&pname, row, r[0])?,
            radius: r[1],
            pos: DVec3::new(r[2], r[3], r[4]),
            vel: DVec3::new(r[5], r[6], r[7]),
            spin: DVec3::new(r[8], r[9], r[10]),
        });
    }
    for (row, r) in cr.iter().enumerate() {
        s.contacts.push(SnapContact {
            i: index(&cname, row, r[0])?,
            j: index(&cname, row, r[1])?,
            force: DVec3::new(r[2], r[3], r[4]),
            branch: DVec3::new(r[5], r[6], r[7]),
            overlap: r[8],
        });
    }
    Ok(s)
}
