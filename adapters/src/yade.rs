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
//! Supported jobs so far: free and fixed spheres in free space with the
//! linear laws (its normal force is always clipped at zero). Refused with the
//! reason: walls, periodic boundaries, bridges, prescribed motions, torque
//! groups.

use crate::{AdapterError, Code, Job, Outputs, Trajectory};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use wetcell_engine::{Boundary, DVec3, Motion};

/// The YADE adapter.
#[derive(Clone, Debug)]
pub struct Yade {
    /// The program (from `WETCELL_YADE`, else `yade` on PATH).
    pub program: PathBuf,
}

impl Default for Yade {
    fn default() -> Self {
        Yade {
            program: crate::program("WETCELL_YADE", "yade"),
        }
    }
}

const SCRIPT: &str = "wetcell_job.py";
const TRAJ: &str = "trajectory.txt";
const SCREEN: &str = "screen.txt";

fn unsupported(job: &Job, what: &str) -> AdapterError {
    AdapterError::Unsupported {
        code: "yade".into(),
        job: job.name.clone(),
        what: what.into(),
    }
}

/// Check that the job can be written for YADE.
pub fn check(job: &Job) -> Result<(), AdapterError> {
    let c = &job.config;
    if !c.walls.is_empty() {
        return Err(unsupported(
            job,
            "geometric walls are not translated yet (YADE facets)",
        ));
    }
    if !matches!(c.boundary, Boundary::Open | Boundary::Sector { n: 1 }) {
        return Err(unsupported(
            job,
            "periodic boundaries: YADE has no angular periodicity (use a 360 degree profile)",
        ));
    }
    if c.laws.bridge.wet() {
        return Err(unsupported(
            job,
            "liquid bridges are not translated yet (ViscElCapMat)",
        ));
    }
    if job
        .particles
        .iter()
        .any(|p| matches!(p.motion, Motion::Prescribed { .. }))
    {
        return Err(unsupported(
            job,
            "prescribed motions are not translated yet (RotationEngine)",
        ));
    }
    if !job.torque_groups.is_empty() {
        return Err(unsupported(job, "torque groups are not translated yet"));
    }
    if job.particles.is_empty() {
        return Err(unsupported(job, "no particles"));
    }
    Ok(())
}

fn v3(v: DVec3) -> String {
    format!("({:e}, {:e}, {:e})", v.x, v.y, v.z)
}

/// The Python script of a job.
pub fn script(job: &Job) -> Result<String, AdapterError> {
    check(job)?;
    let c = &job.config;
    let l = &c.laws;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# wetcell job `{}`: generated YADE script. Exit 0 on success.",
        job.name
    );
    let _ = writeln!(s, "import math, os, sys");
    // Series combination of two equal materials: per-material = 2 x pair.
    let _ = writeln!(
        s,
        "mat = O.materials.append(ViscElMat(kn={:e}, cn={:e}, ks={:e}, cs={:e}, frictionAngle={:e}, density={:e}))",
        2.0 * l.normal.stiffness,
        2.0 * l.normal.damping,
        2.0 * l.tangential.stiffness,
        2.0 * l.tangential.damping,
        l.tangential.friction.atan(),
        job.particles[0].density
    );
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
    let _ = writeln!(s, "ids = []");
    for p in &job.particles {
        let fixed = !p.motion.is_free();
        let _ = writeln!(
            s,
            "b = sphere({}, {:e}, material=mat, fixed={})",
            v3(p.position),
            p.radius,
            if fixed { "True" } else { "False" }
        );
        let _ = writeln!(s, "bid = O.bodies.append(b); ids.append(bid)");
        if !fixed {
            let _ = writeln!(s, "O.bodies[bid].state.vel = Vector3{}", v3(p.velocity));
            let _ = writeln!(s, "O.bodies[bid].state.angVel = Vector3{}", v3(p.spin));
        }
    }
    let g = c.gravity;
    let _ = writeln!(
        s,
        "O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]), \
         InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_ViscElMat_ViscElMat_ViscElPhys()], [Law2_ScGeom_ViscElPhys_Basic()]), \
         NewtonIntegrator(damping=0.0, gravity={})]",
        v3(g)
    );
    let _ = writeln!(s, "O.dt = {:e}", c.dt);
    let _ = writeln!(s, "rows = []");
    let _ = writeln!(s, "def rec():");
    let _ = writeln!(s, "    vals = [str(O.iter)]");
    let _ = writeln!(s, "    for i in ids:");
    let _ = writeln!(s, "        st = O.bodies[i].state; f = O.forces.f(i)");
    let _ = writeln!(
        s,
        "        vals += ['%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g' % (st.pos[0], st.pos[1], st.pos[2], st.vel[0], st.vel[1], st.vel[2], st.angVel[0], st.angVel[1], st.angVel[2], f[0], f[1], f[2])]"
    );
    let _ = writeln!(s, "    rows.append(' '.join(vals))");
    let _ = writeln!(s, "rec()");
    let _ = writeln!(s, "for n in range({}):", job.steps);
    let _ = writeln!(s, "    O.step()");
    let _ = writeln!(s, "    if O.iter % {} == 0:", job.every.max(1));
    let _ = writeln!(s, "        rec()");
    let _ = writeln!(s, "tmp = '{TRAJ}.tmp'");
    let _ = writeln!(s, "with open(tmp, 'w') as f:");
    let _ = writeln!(
        s,
        "    f.write('# iter, then per body: x y z vx vy vz wx wy wz fx fy fz\\n')"
    );
    let _ = writeln!(s, "    f.write('\\n'.join(rows) + '\\n')");
    let _ = writeln!(s, "os.rename(tmp, '{TRAJ}')");
    let _ = writeln!(s, "sys.exit(0)");
    Ok(s)
}

impl Code for Yade {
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

    fn write_input(&self, job: &Job, dir: &Path) -> Result<(), AdapterError> {
        let p = dir.join(SCRIPT);
        std::fs::write(&p, script(job)?).map_err(|e| AdapterError::io(&p, e))
    }

    fn run(&self, _job: &Job, dir: &Path) -> Result<(), AdapterError> {
        let mut cmd = Command::new(&self.program);
        cmd.args(["-n", "-x", "-j1", SCRIPT]);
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
        if !dir.join(TRAJ).exists() {
            return Err(AdapterError::Failed {
                code: "yade".into(),
                status: "exit 0 without results".into(),
                dir: dir.to_path_buf(),
                tail: format!("{} was not written", TRAJ),
            });
        }
        Ok(())
    }

    fn clips_normal_force(&self) -> bool {
        true
    }

    fn parse(&self, job: &Job, dir: &Path) -> Result<Outputs, AdapterError> {
        let p = dir.join(TRAJ);
        let bytes = std::fs::read(&p).map_err(|e| AdapterError::io(&p, e))?;
        Ok(Outputs {
            trajectory: Some(parse_trajectory(job, &p, &bytes)?),
            torques: None,
        })
    }
}

/// Parse the script's trajectory file.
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
    Ok(t)
}
