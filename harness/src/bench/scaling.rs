//! The native engine's cost over bed sizes (the scaling series) and the
//! projection of a paper-profile run's hours from timed steps.

use super::{measure, state_case, stats, Measurement, RunSpec, Work};
use crate::cell::shearcell;
use crate::codes::{CodeName, Laws};
use crate::files::state;
use anyhow::Result;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// One bed size of the scaling series.
#[derive(Clone, Debug, Serialize)]
pub struct ScalePoint {
    /// Particles.
    pub particles: usize,
    /// Steps timed.
    pub steps: u64,
    /// The measurement.
    pub measurement: Measurement,
    /// Median cost per particle-step, s.
    pub s_per_particle_step: f64,
    /// Peak resident set per particle, bytes.
    pub rss_per_particle: f64,
}

/// The scaling series: native cost per particle-step over bed sizes.
#[derive(Clone, Debug, Serialize)]
pub struct Scaling {
    /// Threads.
    pub threads: usize,
    /// The sizes.
    pub points: Vec<ScalePoint>,
    /// Log-log slope of the loop time per step against the particle count
    /// (1: linear cost).
    pub slope: f64,
    /// Marginal memory per particle between the smallest and the largest
    /// bed (peak RSS difference over the particle difference), bytes.
    pub marginal_rss_per_particle: f64,
}

/// Time the native engine on the seed bed tiled `tiles` times in x and y
/// (`t^2` copies), `budget` particle-steps per size (at least 200 steps).
pub fn scaling(
    seed: &Path,
    tiles: &[usize],
    threads: usize,
    budget: f64,
    runs: usize,
    dir: &Path,
) -> Result<Scaling> {
    let n0 = state::read(seed)?.particles.len();
    let mut points = Vec::new();
    for &t in tiles {
        let n = n0 * t * t;
        let steps = ((budget / n as f64).round() as u64).max(200);
        let spec = RunSpec {
            work: Work::Bed,
            code: CodeName::Native,
            width: threads,
            state: seed.to_path_buf(),
            steps,
            tile: t,
            laws: Laws::Profile,
            dir: dir.join(format!("scale-{n}")),
        };
        let m = measure(&spec, runs, 0)?;
        points.push(ScalePoint {
            particles: n,
            steps,
            s_per_particle_step: 1.0 / m.rate.median,
            rss_per_particle: m.max_rss_bytes as f64 / n as f64,
            measurement: m,
        });
    }
    let x: Vec<f64> = points.iter().map(|p| p.particles as f64).collect();
    let y: Vec<f64> = points
        .iter()
        .map(|p| p.s_per_particle_step * p.particles as f64)
        .collect();
    let (a, b) = (points.first(), points.last());
    let marginal = match (a, b) {
        (Some(a), Some(b)) if b.particles > a.particles => {
            (b.measurement.max_rss_bytes as f64 - a.measurement.max_rss_bytes as f64)
                / (b.particles - a.particles) as f64
        }
        _ => f64::NAN,
    };
    Ok(Scaling {
        threads,
        slope: stats::log_log_slope(&x, &y),
        marginal_rss_per_particle: marginal,
        points,
    })
}

/// Measured cost of one bridge volume of the paper profile.
#[derive(Clone, Debug, Serialize)]
pub struct PaperPoint {
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Seconds per step at 1 thread.
    pub s_per_step_1: f64,
    /// Seconds per step at 2 threads.
    pub s_per_step_2: f64,
}

/// Projection of the paper sweep's wall time from measured throughput.
#[derive(Clone, Debug, Serialize)]
pub struct PaperProjection {
    /// Particles of the paper state.
    pub particles: usize,
    /// Time step, s.
    pub dt: f64,
    /// Simulated seconds per volume.
    pub duration_s: f64,
    /// Steps timed per volume and thread count.
    pub steps_timed: u64,
    /// Per volume.
    pub points: Vec<PaperPoint>,
    /// Sweep wall time running the volumes one after another on 2 threads, h.
    pub hours_serial_2_threads: f64,
    /// Sweep wall time running two volumes at once on 1 thread each, h
    /// (the 1-thread cost halved; assumes no interference between the two).
    pub hours_two_at_once: f64,
    /// The smaller of the two, h.
    pub hours: f64,
}

/// Time `steps` steps (after 100 of warm-up) of the paper state sheared at
/// each volume, at 1 and 2 threads, and project the sweep.
pub fn paper_projection(
    state_path: &Path,
    volumes_nl: &[f64],
    duration_s: f64,
    steps: u64,
) -> Result<PaperProjection> {
    let st = state::read(state_path)?;
    let case = state_case(state_path, &st)?;
    let mut points = Vec::new();
    for &v in volumes_nl {
        let mut cost = [0.0; 2];
        for (k, threads) in [1usize, 2].into_iter().enumerate() {
            let mut sim = shearcell::shear_simulation(&case, &st, v * 1e-12, threads)?;
            sim.run(100)?;
            let t0 = Instant::now();
            sim.run(steps)?;
            cost[k] = t0.elapsed().as_secs_f64() / steps as f64;
        }
        points.push(PaperPoint {
            volume_nl: v,
            s_per_step_1: cost[0],
            s_per_step_2: cost[1],
        });
    }
    let n_steps = (duration_s / case.dt).round();
    let serial: f64 = points.iter().map(|p| p.s_per_step_2 * n_steps).sum::<f64>() / 3600.0;
    let pair: f64 = points.iter().map(|p| p.s_per_step_1 * n_steps).sum::<f64>() / 2.0 / 3600.0;
    Ok(PaperProjection {
        particles: st.particles.len(),
        dt: case.dt,
        duration_s,
        steps_timed: steps,
        points,
        hours_serial_2_threads: serial,
        hours_two_at_once: pair,
        hours: serial.min(pair),
    })
}
