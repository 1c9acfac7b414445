//! The split-bottom shear cell on the native engine: particle walls,
//! preparation of the settled packing, shear runs with the wall torque of the
//! paper's eq. 8.
//!
//! Geometry (paper, section 2): particles fill the annulus R_i < r < R_o of a
//! sector of angle `2 pi / n` above z = 0. Walls are particles:
//! one layer of thickness t (`wall_thickness`) at r < R_i (inner cylinder),
//! r > R_o (outer cylinder) and z < 0 (bottom). Wall particles with
//! r >= R_s (outer cylinder, outer bottom ring) form the `outer` group and
//! rotate at Omega = 2 pi f_rot about z during shear; the others (`inner`)
//! stay at rest. Wall particles never interact with each other.
//!
//! Behind the wall layers, geometric walls (a floor at z = -t, cylinders at
//! R_i - t and R_o + t) stop any mobile particle that slips through a gap of
//! the layer; they act on mobile particles only and are reported.
//!
//! One file per part, each re-exported here: the geometry and the engine's
//! configuration of it in `geometry.rs`, the preparation of the packing in
//! `prepare.rs`, a shear run in its directory in `run.rs`, what a run
//! writes about itself in `summary.rs`, the torques of eq. 8 and a run's
//! torque estimate in `torque.rs`, the job for the other codes and their
//! outputs in `crosscode.rs`; the options of a run and the simulation built
//! from a state stay here.

use crate::analysis::plateau::Criteria;
use crate::case::Case;
use crate::cell::setup::draw_diameter;
use crate::files::output;
use crate::files::snapshot;
use crate::files::state::{Group, State};
use crate::files::timeseries;
use anyhow::{bail, Context, Result};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use std::path::Path;
use std::time::Instant;
use wetcell_engine::{BridgeLaw, ContactLaws, DVec3, Motion, ParticleInit, Particles, Simulation};

mod crosscode;
mod geometry;
mod prepare;
mod run;
mod summary;
mod torque;

pub use crosscode::*;
pub use geometry::*;
pub use prepare::*;
pub use run::*;
pub use summary::*;
pub use torque::*;

/// Kinetic energy below this fraction of the elastic energy counts as settled.
pub const SETTLE_FRACTION: f64 = 1e-3;
/// Preparation damps with this multiple of the case's normal damping.
pub const SETTLE_DAMPING_FACTOR: f64 = 10.0;

/// Options of a shear run.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct ShearOptions {
    /// Bridge volume, m^3 (0 dry).
    pub volume_m3: f64,
    /// Simulated shear time of this run, s (with `until_steady`: the
    /// longest it may run).
    pub duration_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// Write snapshots (particles, contacts, VTU) at the case's interval.
    pub snapshots: bool,
    /// Step the run starts at: 0 from a prepared state, the parent's step
    /// for a branch (the time axis continues the parent's).
    #[serde(default)]
    pub start_step: u64,
    /// The run this one branched from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<Parent>,
    /// Stop as soon as the full-cell torque is steady and precise by this
    /// rule (checked at every snapshot interval).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until_steady: Option<Criteria>,
    /// Keep the checkpoint of every snapshot interval in `checkpoints/`
    /// (branch points for `wetcell shear --from RUN --at TIME`).
    #[serde(default)]
    pub keep_checkpoints: bool,
    /// Wall seconds between checkpoints besides those at every snapshot
    /// interval, so that a kill loses at most this much work.
    #[serde(default = "default_checkpoint_wall_s")]
    pub checkpoint_wall_s: f64,
}

fn default_checkpoint_wall_s() -> f64 {
    DEFAULT_CHECKPOINT_WALL_S
}

/// Default wall-time checkpoint interval, s (10 minutes).
pub const DEFAULT_CHECKPOINT_WALL_S: f64 = 600.0;

impl Default for ShearOptions {
    /// Dry, no time, one thread, snapshots, from a prepared state.
    fn default() -> Self {
        ShearOptions {
            volume_m3: 0.0,
            duration_s: 0.0,
            threads: 1,
            snapshots: true,
            start_step: 0,
            parent: None,
            until_steady: None,
            keep_checkpoints: false,
            checkpoint_wall_s: DEFAULT_CHECKPOINT_WALL_S,
        }
    }
}

impl ShearOptions {
    /// Check the values (a CLI flag goes through the same checks as the
    /// case field it stands for).
    pub fn validate(&self) -> Result<()> {
        if !(self.volume_m3.is_finite() && self.volume_m3 >= 0.0) {
            bail!(
                "--vb: bridge volume {} m^3 must be finite and not negative",
                self.volume_m3
            );
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            bail!(
                "--duration / --max-duration: {} s must be a positive number of seconds",
                self.duration_s
            );
        }
        if self.threads == 0 {
            bail!("--threads: at least 1");
        }
        if !(self.checkpoint_wall_s.is_finite() && self.checkpoint_wall_s > 0.0) {
            bail!(
                "--checkpoint-every: {} s must be a positive number of seconds",
                self.checkpoint_wall_s
            );
        }
        if let Some(c) = &self.until_steady {
            c.validate()
                .map_err(|e| anyhow::anyhow!("--precision: {e}"))?;
        }
        Ok(())
    }

    /// [`ShearOptions::validate`], and the volume and duration through the
    /// checks of the case fields they override (`contact.bridge.volume`,
    /// `time.duration`): a volume the case file could not hold is refused
    /// from the flag as well.
    pub fn check_with(&self, case: &Case) -> Result<()> {
        self.validate()?;
        let flags = format!(
            "--vb {} / --duration {} s",
            crate::units::format_volume_nl(self.volume_m3),
            crate::units::fmt_num(self.duration_s)
        );
        case.with_run(self.volume_m3, self.duration_s, &flags)?;
        Ok(())
    }
}

/// The header of `timeseries.csv` ([`timeseries::HEADER`]).
pub use crate::files::timeseries::HEADER as TIMESERIES_HEADER;

/// The case's laws with the bridge volume `v` (m^3); a dry case only takes 0.
pub fn laws_with_volume(case: &Case, v: f64) -> Result<ContactLaws> {
    let mut laws = case.laws();
    match &mut laws.bridge {
        BridgeLaw::Willett(w) => w.volume = v,
        BridgeLaw::Easo(e) => e.volume = v,
        BridgeLaw::WillettYade(y) => y.volume = v,
        BridgeLaw::None if v > 0.0 => bail!(
            "case `{}` has contact.bridge.law = \"none\": a bridge volume needs law = \"willett\"",
            case.spec.name
        ),
        BridgeLaw::None => {}
    }
    Ok(laws)
}

/// Build the shear simulation from a state: bridges on, outer wall rotating.
pub fn shear_simulation(
    case: &Case,
    st: &State,
    volume: f64,
    threads: usize,
) -> Result<Simulation> {
    let cell = Cell::of(case)?;
    let mut inits = st.particles.clone();
    for (p, g) in inits.iter_mut().zip(&st.groups) {
        p.motion = match g {
            Group::Mobile | Group::Other => p.motion,
            Group::Inner => Motion::Fixed,
            Group::Outer => Motion::Prescribed {
                velocity: DVec3::ZERO,
                omega_z: cell.omega,
            },
        };
    }
    let cfg = shear_config(case, &cell, laws_with_volume(case, volume)?, threads);
    Ok(Simulation::new(cfg, Particles::from_inits(&inits))?)
}

#[cfg(test)]
mod tests {
    use super::{turn_end, turn_grid};

    /// The turn grid is the turn rounded up to whole snapshot intervals,
    /// and a run pauses at its next multiple wherever inside a turn it
    /// stands: a run resumed from a wall-time checkpoint in the middle of
    /// a turn pauses where the uninterrupted run did (session 22's CI
    /// failure paused it a whole turn later).
    #[test]
    fn turns_end_on_a_grid_whatever_step_a_run_resumed_from() {
        let case = crate::case::profiles::profile("paper").unwrap().unwrap();
        let snap = super::snapshot_steps(&case);
        let interval = case.spec.output.snapshot_interval;
        // (turn, the grid in snapshot intervals)
        for (turn, intervals) in [
            (None, 1),
            (Some(interval), 1),
            (Some(interval * 0.01), 1),
            (Some(interval * 1.5), 2),
            (Some(interval * 3.0), 3),
            (Some(interval * 7.0), 7),
            (Some(interval * 7.000001), 8),
        ] {
            let grid = turn_grid(&case, turn);
            assert_eq!(grid, intervals * snap, "turn {turn:?}");
            for k in [0u64, 1, 7] {
                // From the grid step itself and from anywhere inside the turn.
                for into in [0, 1, grid / 2, grid - 1] {
                    assert_eq!(
                        turn_end(k * grid + into, grid),
                        (k + 1) * grid,
                        "turn {turn:?}, {into} steps into turn {k}"
                    );
                }
            }
        }
    }
}
