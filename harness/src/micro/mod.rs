//! Two-particle validation cases (`wetcell micro`): each case is an ordinary
//! [`Case`] with explicit particles, run to a [`Trajectory`]; measurements on
//! the trajectory are compared with analytic results.
//!
//! The measurements only read positions, velocities, spins and forces of the
//! trajectory, never engine internals, so that other codes' trajectories can
//! be measured the same way.
//!
//! The cases are defined in `cases.rs`, measured in `measure.rs` and
//! written out in `output.rs`; running them (natively, or through an
//! adapter) is here, a user's own case file in `user.rs`.

use crate::case::{
    BridgeSpec, Case, CaseFile, ContactSpec, ExplicitParticle, Geometry, MotionSpec, NormalSpec,
    OutputSpec, ParticleSpec, RadiusConvention, RunSpec, SizeDistribution, TangentialSpec,
    TimeSpec,
};
use crate::cell::setup;
use serde::Serialize;
use std::f64::consts::PI;
use wetcell_engine::{DVec3, Motion, Simulation, Transform};

mod cases;
mod measure;
mod output;
pub mod user;

pub use cases::*;
pub use measure::*;
pub use output::*;

/// Diameter of the paper's mean particle, m.
const D: f64 = 2.2e-3;
/// Density, kg/m^3.
const RHO: f64 = 2000.0;
/// Normal stiffness of the paper, N/m.
const K: f64 = 120.0;
/// Normal damping of the paper, kg/s.
const GAMMA: f64 = 0.5e-3;

/// One compared quantity.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Row {
    /// Micro case name.
    pub case: String,
    /// Code that produced the measurement.
    pub code: String,
    /// Quantity name.
    pub quantity: String,
    /// Unit of `analytic` and `measured`.
    pub unit: String,
    /// Analytic value.
    pub analytic: f64,
    /// Measured value.
    pub measured: f64,
    /// Relative error (see `note` for its definition where it is not
    /// |measured - analytic| / |analytic|).
    pub rel_error: f64,
    /// Tolerance on `rel_error`.
    pub tolerance: f64,
    /// `rel_error <= tolerance`.
    pub pass: bool,
    /// How the analytic value is obtained, or what the error means.
    pub note: String,
}

fn row(
    case: &str,
    quantity: &str,
    unit: &str,
    analytic: f64,
    measured: f64,
    tol: f64,
    note: &str,
) -> Row {
    let rel = if analytic != 0.0 {
        ((measured - analytic) / analytic).abs()
    } else {
        measured.abs()
    };
    Row {
        case: case.into(),
        code: "native".into(),
        quantity: quantity.into(),
        unit: unit.into(),
        analytic,
        measured,
        rel_error: rel,
        tolerance: tol,
        pass: rel <= tol,
        note: note.into(),
    }
}

#[allow(clippy::too_many_arguments)]
fn row_err(
    case: &str,
    quantity: &str,
    unit: &str,
    analytic: f64,
    measured: f64,
    rel: f64,
    tol: f64,
    note: &str,
) -> Row {
    Row {
        rel_error: rel,
        pass: rel <= tol,
        ..row(case, quantity, unit, analytic, measured, tol, note)
    }
}

pub use wetcell_adapters::Trajectory;

fn push(traj: &mut Trajectory, sim: &Simulation) {
    let p = &sim.particles;
    traj.t.push(sim.time());
    traj.pos.push(p.pos.clone());
    traj.vel.push(p.vel.clone());
    traj.spin.push(p.spin.clone());
    traj.force.push(p.force.clone());
}

fn mass(d: f64) -> f64 {
    RHO * PI / 6.0 * d.powi(3)
}

/// Unclipped contact time and restitution for effective mass `m`.
fn linear_tc_e(k: f64, gamma: f64, m: f64) -> (f64, f64) {
    let w = (k / m - (gamma / (2.0 * m)).powi(2)).sqrt();
    let tc = PI / w;
    (tc, (-gamma * tc / (2.0 * m)).exp())
}

/// Run a case on the native engine, recording every step.
pub fn run_native(mc: &MicroCase) -> Result<Trajectory, setup::SetupError> {
    let mut sim = setup::simulation(&mc.case, 1)?;
    let mut traj = Trajectory::default();
    push(&mut traj, &sim);
    for _ in 0..mc.steps {
        sim.step()?;
        push(&mut traj, &sim);
    }
    Ok(traj)
}

/// Run the pull-off protocol on the native engine (its motion changes by
/// phase, so it is not a fixed step count).
pub fn run_pulloff_native(mc: &MicroCase) -> Result<Trajectory, setup::SetupError> {
    let Measure::PullOff { speed, overlap } = mc.measure else {
        panic!("not a pull-off case")
    };
    let mut sim = setup::simulation(&mc.case, 1)?;
    let sc = mc.case.laws().bridge.rupture_distance();
    let r = 0.5 * D;
    let gap = |sim: &Simulation| (sim.particles.pos[1] - sim.particles.pos[0]).length() - 2.0 * r;
    let set = |sim: &mut Simulation, u: f64| {
        for (k, sign) in [(0usize, 1.0), (1, -1.0)] {
            let v = DVec3::new(sign * 0.5 * u, 0.0, 0.0);
            sim.particles.motion[k] = Motion::Prescribed {
                velocity: v,
                omega_z: 0.0,
            };
            sim.particles.vel[k] = v;
        }
    };
    let mut traj = Trajectory::default();
    push(&mut traj, &sim);
    // Approach to the target overlap.
    while gap(&sim) > -overlap {
        sim.step()?;
        push(&mut traj, &sim);
    }
    // Pull apart past 1.5 S_c.
    set(&mut sim, -speed);
    while gap(&sim) < 1.5 * sc {
        sim.step()?;
        push(&mut traj, &sim);
    }
    // Approach again into contact.
    set(&mut sim, speed);
    while gap(&sim) > -overlap {
        sim.step()?;
        push(&mut traj, &sim);
    }
    Ok(traj)
}

/// Run every case on the native engine and measure it.
pub fn run_all_native(filter: Option<&str>) -> Result<Vec<Row>, setup::SetupError> {
    let all = cases();
    let mut rows = Vec::new();
    let mut seam: Vec<(MicroCase, Trajectory)> = Vec::new();
    for mc in all {
        if let Some(f) = filter {
            if !mc.name().contains(f) {
                continue;
            }
        }
        match mc.measure {
            Measure::PullOff { .. } => {
                let t = run_pulloff_native(&mc)?;
                rows.extend(measure(&mc, &t));
            }
            Measure::Seam { .. } => {
                let t = run_native(&mc)?;
                seam.push((mc, t));
            }
            _ => {
                let t = run_native(&mc)?;
                rows.extend(measure(&mc, &t));
            }
        }
    }
    if seam.len() == 2 {
        rows.extend(seam_rows(
            (&seam[0].0, &seam[0].1),
            (&seam[1].0, &seam[1].1),
        ));
    }
    Ok(rows)
}

/// The engine-level job of a micro case, for an external code.
pub fn job(mc: &MicroCase) -> wetcell_adapters::Job {
    wetcell_adapters::Job {
        name: mc.name().to_string(),
        config: setup::engine_config(&mc.case, 1),
        particles: setup::explicit_particles(&mc.case),
        steps: mc.steps,
        every: 1,
        trajectory: true,
        torque_groups: Vec::new(),
        momentum_group: Vec::new(),
        snapshot_every: 0,
    }
}

/// A case an external code could not run, and why.
#[derive(Clone, Debug, Serialize)]
pub struct Skipped {
    /// Case.
    pub case: String,
    /// Code.
    pub code: String,
    /// Why.
    pub reason: String,
}

/// Run every case that `code` can express and measure it the same way as
/// the native runs; the cases it cannot express are returned as skipped.
pub fn run_all_external(
    code: &dyn wetcell_adapters::Code,
    filter: Option<&str>,
) -> Result<(Vec<Row>, Vec<Skipped>), wetcell_adapters::AdapterError> {
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for mc in cases() {
        if filter.is_some_and(|f| !mc.name().contains(f)) {
            continue;
        }
        let skip = |reason: String| Skipped {
            case: mc.name().to_string(),
            code: code.name().to_string(),
            reason,
        };
        if matches!(mc.measure, Measure::PullOff { .. } | Measure::Seam { .. }) {
            skipped.push(skip(match mc.measure {
                Measure::PullOff { .. } => {
                    "the paper's Willett law is not in this code (LIGGGHTS runs pulloff-easo, YADE pulloff-yade: the parity laws)".into()
                }
                _ => "no angular periodic boundary in this code".into(),
            }));
            continue;
        }
        match wetcell_adapters::run_job(code, &job(&mc), None) {
            Ok(out) => rows.extend(
                measure_with(
                    &mc,
                    out.outputs.trajectory.as_ref().expect("asked for"),
                    code.clips_normal_force(),
                )
                .into_iter()
                .map(|mut r| {
                    r.code = code.name().to_string();
                    r
                }),
            ),
            Err(wetcell_adapters::AdapterError::Unsupported { what, .. }) => {
                skipped.push(skip(what))
            }
            Err(e) => return Err(e),
        }
    }
    Ok((rows, skipped))
}
