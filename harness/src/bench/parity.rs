//! Parity: a peer code and the native engine on the first steps of the
//! same work, their final states compared within each code's tolerances.

use super::{bench_job, native_sim, RunSpec, Work};
use crate::codes::CodeName;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::Path;
use wetcell_adapters::Job;
use wetcell_engine::{Boundary, Simulation};

/// Parity of a peer with the native engine on the first steps of a work.
#[derive(Clone, Debug, Serialize)]
pub struct Parity {
    /// The work.
    pub work: Work,
    /// The peer.
    pub code: CodeName,
    /// Steps compared.
    pub steps: u64,
    /// Largest position difference over the particles, in diameters.
    pub max_dx_over_d: f64,
    /// Largest velocity difference over the largest native speed.
    pub max_dv_over_vmax: f64,
    /// Relative difference of the total kinetic energy.
    pub kinetic_rel: f64,
    /// Tolerance on `max_dx_over_d`.
    pub tol_dx: f64,
    /// Tolerance on `kinetic_rel`.
    pub tol_kinetic: f64,
    /// Both within tolerance.
    pub pass: bool,
}

/// Tolerances of the parity check (dx/d, relative kinetic energy) per code:
/// LIGGGHTS runs the same laws and the same floor, so its states agree to
/// round-off growth; YADE clips the normal force, puts the floor contact point
/// on the plane ([`wetcell_adapters::yade::periodic_floors`])
/// and integrates a leapfrog in another order, so it gets wider bounds.
pub fn parity_tolerances(code: CodeName) -> (f64, f64) {
    match code {
        // LAMMPS runs the same laws, its levers included (the full radii:
        // `laws = lammps` sets them natively).
        CodeName::Liggghts | CodeName::Lammps => (1e-6, 1e-3),
        CodeName::Yade | CodeName::Native => (1e-4, 5e-2),
    }
}

/// Run `steps` steps of the work natively and in `code` and compare the
/// final positions, velocities and the kinetic energy (the YADE job for
/// YADE, run natively too).
pub fn parity(work: Work, state: &Path, code: CodeName, steps: u64, dir: &Path) -> Result<Parity> {
    let spec = RunSpec {
        work,
        code,
        width: 1,
        state: state.to_path_buf(),
        steps,
        tile: 1,
        laws: code.own_laws(),
        dir: dir.to_path_buf(),
    };
    let mut job = bench_job(&spec)?;
    job.trajectory = true;
    job.every = steps;
    job.torque_groups.clear();
    job.momentum_group.clear();
    let mut sim = native_sim(&job, 1)?;
    if code == CodeName::Yade {
        sim = native_sim(&leapfrog_start(&job, &sim), 1)?;
    }
    sim.run(steps)?;
    let peer = code.open(1);
    let out = wetcell_adapters::run_job(peer.as_ref(), &job, Some(dir))?;
    let traj = out
        .outputs
        .trajectory
        .context("the peer wrote no trajectory")?;
    let (pos, vel) = (
        traj.pos.last().context("empty trajectory")?,
        traj.vel.last().context("empty trajectory")?,
    );
    let period = match job.config.boundary {
        Boundary::PeriodicXY { lx, ly } => Some((lx, ly)),
        _ => None,
    };
    let p = &sim.particles;
    let (mut dx, mut dv, mut vmax, mut ke_n, mut ke_p) = (0.0f64, 0.0f64, 0.0f64, 0.0, 0.0);
    for i in 0..p.len() {
        if !p.motion[i].is_free() {
            continue;
        }
        let mut d = pos[i] - p.pos[i];
        if let Some((lx, ly)) = period {
            d.x -= lx * (d.x / lx).round();
            d.y -= ly * (d.y / ly).round();
        }
        dx = dx.max(d.length() / (2.0 * p.radius[i]));
        dv = dv.max((vel[i] - p.vel[i]).length());
        vmax = vmax.max(p.vel[i].length());
        let m = 1.0 / p.inv_mass[i];
        ke_n += 0.5 * m * p.vel[i].length_squared();
        ke_p += 0.5 * m * vel[i].length_squared();
    }
    let kinetic_rel = (ke_p - ke_n).abs() / ke_n.max(1e-300);
    let (tol_dx, tol_kinetic) = parity_tolerances(code);
    Ok(Parity {
        work,
        code,
        steps,
        max_dx_over_d: dx,
        max_dv_over_vmax: dv / vmax.max(1e-300),
        kinetic_rel,
        tol_dx,
        tol_kinetic,
        pass: dx <= tol_dx && kinetic_rel <= tol_kinetic,
    })
}

/// The job whose native run follows YADE's reading of `job`'s state.
/// YADE's leapfrog takes a state's velocities as those half a step before
/// (`v(-dt/2)`: its first step adds the whole `a(0) dt`), the native velocity
/// Verlet as those at `t = 0` (its first half kick adds `a(0) dt/2`). Started
/// from `v(0) + a(0) dt/2` (`a(0)` from `sim`'s initial forces and gravity),
/// the native run has YADE's first half-step velocities, so that the parity
/// compares the laws and not the two readings of the same file: in a cell
/// with falling or accelerating particles the readings alone part by
/// `a dt t / 2` (2.8e-4 diameters after 200 steps of the crosscode cell,
/// 5.5e-5 once aligned; the settled bed is at rest and barely changes).
fn leapfrog_start(job: &Job, sim: &Simulation) -> Job {
    let mut out = job.clone();
    let (g, h) = (job.config.gravity, 0.5 * job.config.dt);
    let p = &sim.particles;
    for (k, q) in out.particles.iter_mut().enumerate() {
        if q.motion.is_free() {
            q.velocity += h * (p.force[k] * p.inv_mass[k] + g);
        }
    }
    out
}
