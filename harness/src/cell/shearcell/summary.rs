//! What a shear run writes about itself: `summary.json` (`ShearSummary`,
//! with its cell in `CellInfo` and its parent), `steady.json`, and the
//! run's identity.

use crate::analysis::plateau::Check;
use crate::case::Case;
use anyhow::Result;
use serde::Serialize;

use super::*;

/// Where a branched run comes from.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct Parent {
    /// The parent's run directory, as given.
    pub dir: String,
    /// The parent's run identity ([`ShearSummary::run_id`]).
    pub run_id: String,
    /// The parent's bridge volume, nl.
    pub volume_nl: f64,
    /// Time of the branch point, s.
    pub time_s: f64,
    /// Step of the branch point.
    pub step: u64,
    /// SHA-256 of the branch's own embedded case where it runs other laws
    /// than the parent ([`ShearRun::branch_with`]); part of its identity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub case_sha256: Option<String>,
}

/// The file a run writes its latest plateau check into.
pub const STEADY_FILE: &str = "steady.json";

/// A run's latest plateau check, as `steady.json` holds it.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct SteadyRecord {
    /// The run's start (the branch time for a branch), s.
    pub start_s: f64,
    /// Simulated time at the check, s.
    pub simulated_s: f64,
    /// Wall seconds per simulated second so far in this invocation.
    pub wall_per_sim_s: f64,
    /// CPU seconds of the run's threads per simulated second so far in
    /// this invocation ([`wetcell_engine::Simulation::cpu_seconds`]): its
    /// cost in core seconds, which other work on the cores does not
    /// inflate as it does the wall time. Absent in records of before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_per_sim_s: Option<f64>,
    /// Threads of this invocation.
    pub threads: usize,
    /// The check.
    pub check: Check,
}

/// The identity of a run: the first 16 hex digits of the SHA-256 of its
/// starting state's hash, its bridge volume's bits, and for a branch the
/// parent's identity and step. A checkpoint, time series or state of another
/// run cannot be mistaken for this one's.
pub fn run_identity(state_hash: &str, volume_m3: f64, parent: Option<&Parent>) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(state_hash.as_bytes());
    h.update(volume_m3.to_bits().to_le_bytes());
    if let Some(p) = parent {
        h.update(p.run_id.as_bytes());
        h.update(p.step.to_le_bytes());
        if let Some(c) = &p.case_sha256 {
            h.update(c.as_bytes());
        }
    }
    h.finalize()
        .iter()
        .take(8)
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The native engine's version line.
pub fn native_version() -> String {
    crate::codes::native::version_line()
}

/// Summary of a shear run.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct ShearSummary {
    /// The code that ran it (`native`, `liggghts`, `yade`).
    #[serde(default = "native_name")]
    pub code: String,
    /// That code's version line.
    #[serde(default)]
    pub code_version: String,
    /// The contact laws the run used (`profile`, `yade`, `lammps`:
    /// [`crate::codes::Laws`]); absent in runs written before session 9,
    /// whose laws the report reads from the run directory's name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub laws: Option<String>,
    /// Case name.
    pub case: String,
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Rupture distance S_c, m.
    pub rupture_distance_m: f64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Steps.
    pub steps: u64,
    /// Wall time of this invocation, s.
    pub wall_s: f64,
    /// Steps per second of this invocation.
    pub steps_per_s: f64,
    /// Particles (mobile, inner, outer).
    pub particles: [usize; 3],
    /// Mean full-cell torque over the second half, N m.
    pub torque_mean_nm: f64,
    /// Its standard error (block averaging), N m.
    pub torque_se_nm: f64,
    /// Samples in the second half.
    pub samples: usize,
    /// Mean number of contacts over the second half (null: not known for
    /// that code).
    pub contacts_mean: f64,
    /// Mean number of formed bridges over the second half (null: not known).
    pub bridges_mean: f64,
    /// Share of wall time per engine stage.
    pub stages: Vec<(String, f64)>,
    /// Seconds per stage of this invocation: the engine's five
    /// (integrate_first, neighbours, pair_forces, wall_forces,
    /// integrate_second) and `output` (time series rows, snapshots and
    /// checkpoints, measured in the harness). Empty for external codes and
    /// old summaries.
    #[serde(default)]
    pub stages_s: std::collections::BTreeMap<String, f64>,
    /// The cell and material, for the analysis (absent in old summaries).
    #[serde(default)]
    pub cell: Option<CellInfo>,
    /// The run's identity ([`run_identity`]; empty for external codes and
    /// old summaries).
    #[serde(default)]
    pub run_id: String,
    /// The run it branched from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<Parent>,
    /// The steady window of the torque mean: start and end, s (MSER-5).
    #[serde(default)]
    pub window_s: Option<(f64, f64)>,
    /// The plateau check at the end (runs until steady; also the others).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady: Option<Check>,
    /// Why the run stopped: `duration reached`, `steady and precise`,
    /// `steady, its paired differences precise` (a campaign's paired rule,
    /// [`crate::analysis::plateau::Paired`]), or, when an until-steady run
    /// ran out of time, `not steady: ...` or `steady, not precise: ...`
    /// with the reasons.
    #[serde(default)]
    pub stopped: String,
}

/// What the analysis needs to know of a run's cell and material.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct CellInfo {
    /// R_i, m.
    pub inner_radius_m: f64,
    /// R_o, m.
    pub outer_radius_m: f64,
    /// R_s, m.
    pub split_radius_m: f64,
    /// Fill height H, m.
    pub fill_height_m: f64,
    /// Sector angle, degrees (360: the full cell).
    pub sector_deg: f64,
    /// Particle density, kg/m^3.
    pub density_kg_m3: f64,
    /// Mean particle diameter (by number), m.
    pub d_mean_m: f64,
    /// Contact angle of the bridge law, degrees (0 when dry).
    pub contact_angle_deg: f64,
    /// Seconds between snapshots.
    pub snapshot_interval_s: f64,
}

impl CellInfo {
    /// The cell of a case.
    pub fn of(case: &Case) -> Result<CellInfo> {
        let cell = Cell::of(case)?;
        Ok(CellInfo {
            inner_radius_m: cell.spec.inner_radius,
            outer_radius_m: cell.spec.outer_radius,
            split_radius_m: cell.spec.split_radius,
            fill_height_m: cell.spec.fill_height,
            sector_deg: cell.sector.to_degrees(),
            density_kg_m3: case.spec.particles.density,
            d_mean_m: case.d_mean,
            contact_angle_deg: case
                .spec
                .contact
                .bridge
                .liquid()
                .map(|l| l.1)
                .unwrap_or(0.0),
            snapshot_interval_s: case.spec.output.snapshot_interval,
        })
    }
}

pub(super) fn native_name() -> String {
    "native".into()
}
