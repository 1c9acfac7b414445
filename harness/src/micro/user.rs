//! A user's own small case (`wetcell micro --file pair.toml`): a case file
//! with explicit particles in any geometry, run on the native engine for its
//! `time.duration`, written as two CSV files.
//!
//! `trajectory.csv`, one row per particle per recorded step:
//! `step,t_s,id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,fx_N,fy_N,fz_N`
//! (`f` the total contact force on the particle; gravity is not in it).
//!
//! `pairs.csv`, one row per interaction of the recorded step's force
//! evaluation (a particle pair in contact or joined by a liquid bridge, or a
//! particle on a geometric wall, `id_j = -1`), in the frame of the first
//! particle:
//! `step,t_s,id_i,id_j,distance_m,gap_m,overlap_m,fn_N,fb_N,ft_N,fnet_N,bridge,sliding`
//! where `distance` is the centre distance (the branch vector's length; for
//! a wall, the centre to the wall's surface, radius - overlap), `gap` the surface gap (negative
//! in contact), `overlap` its negative, `fn` the normal spring-dashpot force
//! (repulsive positive), `fb` the bridge force (attractive positive), `ft`
//! the magnitude of the tangential force and `fnet = fn - fb` the net normal
//! force (repulsive positive). A pair apart without a bridge has no row: its
//! force is zero. Floats are written in the shortest form that reads back
//! to the same number.

use crate::case::{Case, SizeDistribution};
use crate::cell::setup;
use crate::files::output::AtomicFile;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use wetcell_engine::{Partner, Simulation};

/// Header of `trajectory.csv`.
pub const TRAJECTORY_HEADER: &str =
    "step,t_s,id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,fx_N,fy_N,fz_N";
/// Header of `pairs.csv`.
pub const PAIRS_HEADER: &str =
    "step,t_s,id_i,id_j,distance_m,gap_m,overlap_m,fn_N,fb_N,ft_N,fnet_N,bridge,sliding";

/// What a user case run wrote.
#[derive(Debug)]
pub struct UserRun {
    /// Steps run.
    pub steps: u64,
    /// Recorded steps (including step 0).
    pub recorded: u64,
    /// Interaction rows in `pairs.csv`.
    pub pair_rows: u64,
    /// The largest overlap seen, m (0 when nothing touched).
    pub max_overlap_m: f64,
    /// `trajectory.csv`.
    pub trajectory: PathBuf,
    /// `pairs.csv`.
    pub pairs: PathBuf,
}

/// Refuse a case that is not a user micro case: it needs explicit
/// particles (`particles.size.kind = "explicit"` and `[[particles.list]]`).
pub fn check(case: &Case) -> Result<()> {
    if !matches!(case.spec.particles.size, SizeDistribution::Explicit) {
        anyhow::bail!(
            "{}: field particles.size.kind: expected \"explicit\" with [[particles.list]] entries for `wetcell micro --file` (a shear-cell profile runs with `wetcell run --profile`)",
            case.origin
        );
    }
    Ok(())
}

/// Steps of the run: `time.duration / dt`, rounded.
pub fn steps_of(case: &Case) -> u64 {
    (case.spec.time.duration / case.dt).round().max(0.0) as u64
}

/// Run `case` for its duration on the native engine, recording every
/// `every` steps (and the last), and write `trajectory.csv` and
/// `pairs.csv` into `out`. `progress` is called with (step, steps).
pub fn run(
    case: &Case,
    out: &Path,
    every: u64,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<UserRun> {
    check(case)?;
    if every == 0 {
        anyhow::bail!("--every 0: expected a number of steps of at least 1");
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut sim = setup::simulation(case, 1)
        .with_context(|| format!("{}: cannot set up the case", case.origin))?;
    sim.set_recording(true);
    let steps = steps_of(case);
    let trajectory = out.join("trajectory.csv");
    let pairs = out.join("pairs.csv");
    let mut tw = AtomicFile::create(&trajectory)?;
    let mut pw = AtomicFile::create(&pairs)?;
    writeln!(tw, "{TRAJECTORY_HEADER}")?;
    writeln!(pw, "{PAIRS_HEADER}")?;
    let mut run = UserRun {
        steps,
        recorded: 0,
        pair_rows: 0,
        max_overlap_m: 0.0,
        trajectory: trajectory.clone(),
        pairs: pairs.clone(),
    };
    write_particles(&mut tw, &sim, 0)?;
    run.recorded += 1;
    for step in 1..=steps {
        sim.step()
            .with_context(|| format!("{}: step {step} of {steps}", case.origin))?;
        for r in sim.contact_records() {
            run.max_overlap_m = run.max_overlap_m.max(r.overlap);
        }
        if step % every == 0 || step == steps {
            write_particles(&mut tw, &sim, step)?;
            run.pair_rows += write_pairs(&mut pw, &sim, step)?;
            run.recorded += 1;
            progress(step, steps);
        }
    }
    tw.commit()?;
    pw.commit()?;
    Ok(run)
}

fn write_particles(w: &mut AtomicFile, sim: &Simulation, step: u64) -> Result<()> {
    let p = &sim.particles;
    let t = sim.time();
    for i in 0..p.len() {
        let (x, v, s, f) = (p.pos[i], p.vel[i], p.spin[i], p.force[i]);
        writeln!(
            w,
            "{step},{t:?},{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
            p.id[i], x.x, x.y, x.z, v.x, v.y, v.z, s.x, s.y, s.z, f.x, f.y, f.z
        )?;
    }
    Ok(())
}

fn write_pairs(w: &mut AtomicFile, sim: &Simulation, step: u64) -> Result<u64> {
    let p = &sim.particles;
    let t = sim.time();
    let mut n = 0;
    for r in sim.contact_records() {
        let i = r.i as usize;
        let (j, distance) = match r.partner {
            Partner::Particle { j, .. } => (p.id[j as usize] as i64, r.branch.length()),
            Partner::Wall(_) => (-1, p.radius[i] - r.overlap),
        };
        let gap = -r.overlap;
        writeln!(
            w,
            "{step},{t:?},{},{j},{distance:?},{gap:?},{:?},{:?},{:?},{:?},{:?},{},{}",
            p.id[i],
            r.overlap,
            r.normal_force,
            r.bridge_force,
            r.tangential_force.length(),
            r.normal_force - r.bridge_force,
            u8::from(r.bridge),
            u8::from(r.sliding)
        )?;
        n += 1;
    }
    Ok(n)
}
