//! `wetcell bench`: engine throughput on the settled bed of the engine issue.

use crate::profiles;
use crate::setup;
use crate::state;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use wetcell_engine::{Particles, Simulation, StageTimings};

/// Result of one timed run.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Worker threads.
    pub threads: usize,
    /// Particles.
    pub particles: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall time of the timed steps, s.
    pub wall_s: f64,
    /// Particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Particle-steps per second per thread.
    pub per_thread: f64,
    /// Listed pairs per particle at the end.
    pub pairs_per_particle: f64,
    /// Contacts per particle at the end.
    pub contacts_per_particle: f64,
    /// Neighbour list builds during the timed steps.
    pub rebuilds: u64,
    /// Share of wall time per stage.
    pub stages: Vec<(String, f64)>,
}

/// Settle a bed (the `bench-bed` profile or another periodic-box case): drop the particles and damp them (with 20 times the
/// normal damping of the case, to settle quickly) until the kinetic energy is
/// below 1e-4 of the elastic energy, then restore the case's damping.
///
/// With `cache`, a state file of a previous settling is read if it exists,
/// and written after settling otherwise.
pub fn settled_bed(
    case: &str,
    threads: usize,
    progress: bool,
    cache: Option<&Path>,
) -> Result<Simulation> {
    let case = profiles::load(case)?;
    if let Some(path) = cache.filter(|p| p.exists()) {
        let st = state::read(path)?;
        if st.case_name != case.spec.name {
            anyhow::bail!(
                "{}: state of case `{}`, expected `{}`",
                path.display(),
                st.case_name,
                case.spec.name
            );
        }
        let inits = st.particles;
        if progress {
            eprintln!("read the settled bed from {}", path.display());
        }
        return Ok(Simulation::new(
            setup::engine_config(&case, threads),
            Particles::from_inits(&inits),
        )?);
    }
    let mut sim = setup::simulation(&case, threads)?;
    let laws = case.laws();
    let mut settle = laws;
    settle.normal.damping *= 20.0;
    sim.set_laws(settle);
    let t0 = Instant::now();
    let mut rounds = 0;
    loop {
        sim.run(2000)?;
        rounds += 1;
        let ke = sim.particles.kinetic_energy();
        let ee = sim.elastic_energy();
        if progress {
            eprintln!(
                "settling: t = {:.3} s, kinetic {:.3e} J, elastic {:.3e} J ({:.0} s wall)",
                sim.time(),
                ke,
                ee,
                t0.elapsed().as_secs_f64()
            );
        }
        if (sim.time() > 0.2 && ke < 1e-4 * ee) || rounds >= 100 {
            break;
        }
    }
    sim.set_laws(laws);
    if let Some(path) = cache {
        let groups = vec![state::Group::Mobile; sim.particles.len()];
        let st = state::State::from_particles(
            &case.spec.name,
            &case.to_toml(),
            sim.time(),
            &sim.particles,
            &groups,
        );
        state::write(path, &st)?;
    }
    Ok(sim)
}

/// Time `steps` steps from the settled state with `threads` threads.
pub fn time_run(settled: &Simulation, threads: usize, steps: u64) -> Result<BenchResult> {
    let mut cfg = settled.config().clone();
    cfg.threads = threads;
    let particles: Particles = settled.particles.clone();
    let mut sim = Simulation::new(cfg, particles).context("bench set-up")?;
    sim.run(200)?; // warm-up
    let before: StageTimings = sim.timings();
    let t0 = Instant::now();
    sim.run(steps)?;
    let wall = t0.elapsed().as_secs_f64();
    let after = sim.timings();
    let n = sim.particles.len();
    let stages = after.shares_since(&before, Some(wall));
    let rate = n as f64 * steps as f64 / wall;
    let (contacts, _) = sim.contact_counts();
    Ok(BenchResult {
        threads,
        particles: n,
        steps,
        wall_s: wall,
        particle_steps_per_s: rate,
        per_thread: rate / threads as f64,
        pairs_per_particle: sim.neighbour_list().len() as f64 / n as f64,
        contacts_per_particle: contacts as f64 / n as f64,
        rebuilds: after.rebuilds - before.rebuilds,
        stages,
    })
}
