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
//! The preparation is in `prepare.rs`, the job for the other
//! codes and their outputs in `crosscode.rs`; both are
//! re-exported here.

use crate::analysis::plateau::{self, Check, Criteria};
use crate::case::{Case, Geometry, ShearCell, SizeDistribution};
use crate::cell::setup::{self, draw_diameter};
use crate::files::checkpoint;
use crate::files::output;
use crate::files::snapshot;
use crate::files::state::{self, Group, State};
use crate::files::timeseries;
use crate::stats;
use anyhow::{bail, Context, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use std::path::{Path, PathBuf};
use std::time::Instant;
use wetcell_engine::{
    BridgeLaw, Config, ContactLaws, DVec3, Motion, ParticleInit, Particles, Simulation, Wall,
};

mod crosscode;
mod prepare;

pub use crosscode::*;
pub use prepare::*;

/// Kinetic energy below this fraction of the elastic energy counts as settled.
pub const SETTLE_FRACTION: f64 = 1e-3;
/// Preparation damps with this multiple of the case's normal damping.
pub const SETTLE_DAMPING_FACTOR: f64 = 10.0;

/// Shear-cell geometry in SI.
#[derive(Clone, Debug)]
pub struct Cell {
    /// The case's fields.
    pub spec: ShearCell,
    /// Sector angle, rad.
    pub sector: f64,
    /// Number of sectors in the full cell.
    pub n: u32,
    /// Angular velocity of the outer part, rad/s.
    pub omega: f64,
}

impl Cell {
    /// The shear cell of a case.
    pub fn of(case: &Case) -> Result<Cell> {
        let Geometry::ShearCell(c) = &case.spec.geometry else {
            bail!(
                "case `{}` is not a shear cell (geometry.kind = \"shear_cell\")",
                case.spec.name
            );
        };
        let n = (360.0 / c.sector_angle_deg).round() as u32;
        Ok(Cell {
            spec: c.clone(),
            sector: 2.0 * std::f64::consts::PI / f64::from(n),
            n,
            omega: 2.0 * std::f64::consts::PI * c.rotation_frequency,
        })
    }

    /// Area of the sector's annulus R_i < r < R_o, m^2.
    pub fn area(&self) -> f64 {
        0.5 * self.sector * (self.spec.outer_radius.powi(2) - self.spec.inner_radius.powi(2))
    }

    /// Geometric walls behind the particle walls.
    pub fn backing_walls(&self) -> Vec<Wall> {
        let t = self.spec.wall_thickness;
        vec![
            Wall::plane(DVec3::new(0.0, 0.0, -t), DVec3::Z),
            Wall::Cylinder {
                radius: self.spec.inner_radius - t,
                inside: false,
            },
            Wall::Cylinder {
                radius: self.spec.outer_radius + t,
                inside: true,
            },
        ]
    }

    /// Group of a wall particle at `x` (None: not in a wall layer).
    pub fn wall_group(&self, x: DVec3) -> Option<Group> {
        let c = &self.spec;
        let rho = (x.x * x.x + x.y * x.y).sqrt();
        if rho < c.inner_radius {
            Some(Group::Inner)
        } else if rho > c.outer_radius {
            Some(Group::Outer)
        } else if x.z < 0.0 {
            Some(if rho >= c.split_radius {
                Group::Outer
            } else {
                Group::Inner
            })
        } else {
            None
        }
    }
}

/// Mean particle volume of a size distribution, m^3.
pub fn mean_volume(dist: &SizeDistribution) -> f64 {
    let k = std::f64::consts::PI / 6.0;
    match dist {
        SizeDistribution::Uniform { d_min, d_max } => {
            if d_max > d_min {
                k * (d_max.powi(4) - d_min.powi(4)) / (4.0 * (d_max - d_min))
            } else {
                k * d_min.powi(3)
            }
        }
        SizeDistribution::Bins {
            diameters,
            fractions,
        } => {
            let tot: f64 = fractions.iter().sum();
            diameters
                .iter()
                .zip(fractions)
                .map(|(d, f)| k * d.powi(3) * f / tot)
                .sum()
        }
        SizeDistribution::Explicit => f64::NAN,
    }
}

/// Lattice sites in the sector annulus `r_lo..r_hi`, from `z_lo` upwards, with
/// spacing `a`, until `count` sites are found (jittered by the generator).
fn annulus_sites(
    r_lo: f64,
    r_hi: f64,
    z_lo: f64,
    a: f64,
    sector: f64,
    count: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(count);
    let mut k = 0;
    while out.len() < count {
        let z = z_lo + 0.5 * a + k as f64 * a;
        let mut rho = r_lo + 0.5 * a;
        while rho <= r_hi - 0.5 * a && out.len() < count {
            let m = ((sector * rho / a).floor() as usize).max(1);
            let off = if k % 2 == 0 { 0.25 } else { 0.75 };
            for q in 0..m {
                if out.len() == count {
                    break;
                }
                let psi = sector * (q as f64 + off) / m as f64;
                let j = 0.02 * a;
                out.push(DVec3::new(
                    rho * psi.cos() + rng.gen_range(-j..j),
                    rho * psi.sin() + rng.gen_range(-j..j),
                    z,
                ));
            }
            rho += a;
        }
        k += 1;
        if k > 100_000 {
            break;
        }
    }
    out
}

/// The engine configuration of a shear cell during preparation or shear.
pub fn cell_config(case: &Case, cell: &Cell, laws: ContactLaws, threads: usize) -> Config {
    let mut cfg = setup::engine_config(case, threads);
    cfg.laws = laws;
    cfg.walls = cell.backing_walls();
    cfg
}

/// The engine configuration of a shear run, the same whichever code or
/// command runs it: a sector (n > 1) keeps the backing walls behind its
/// particle walls; the full 360 degree cell, which the external codes run
/// too, has none (they have none: the particle walls hold the material)
/// and the box of every code, the cell with a margin of 10 largest
/// diameters, where a particle that slips through the wall layer and
/// leaves it is lost.
pub fn shear_config(case: &Case, cell: &Cell, laws: ContactLaws, threads: usize) -> Config {
    let mut cfg = cell_config(case, cell, laws, threads);
    if cell.n == 1 {
        cfg.walls.clear();
        let margin = 10.0 * case.d_max;
        let r = cell.spec.outer_radius + cell.spec.wall_thickness + margin;
        cfg.bounds = Some((
            DVec3::new(-r, -r, -cell.spec.wall_thickness - margin),
            DVec3::new(r, r, cell.spec.fill_height + margin + 2.0 * case.d_max),
        ));
    }
    cfg
}

/// Torques about z exerted on the material by the outer (rotating) and inner
/// (static) wall particles, N m: for each group, `-sum_j (x_j x F_j + T_j)_z`
/// over its particles j, which equals the sum over their contacts of
/// (contact point x force on the mobile particle)_z, the paper's eq. 8.
pub fn wall_torques(sim: &Simulation, groups: &[Group]) -> (f64, f64) {
    let p = &sim.particles;
    let (mut to, mut ti) = (0.0, 0.0);
    for (i, g) in groups.iter().enumerate().take(p.len()) {
        let t = -(p.pos[i].cross(p.force[i]).z + p.torque[i].z);
        match g {
            Group::Outer => to += t,
            Group::Inner => ti += t,
            _ => {}
        }
    }
    (to, ti)
}

/// Angular momentum about z of the mobile particles, kg m^2/s.
pub fn mobile_angular_momentum(sim: &Simulation, groups: &[Group]) -> f64 {
    let p = &sim.particles;
    let mut l = 0.0;
    for (i, g) in groups.iter().enumerate().take(p.len()) {
        if *g == Group::Mobile {
            let inertia = 0.4 * p.mass[i] * p.radius[i] * p.radius[i];
            l += p.mass[i] * p.pos[i].cross(p.vel[i]).z + inertia * p.spin[i].z;
        }
    }
    l
}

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

fn native_name() -> String {
    "native".into()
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

/// A shear run writing into a run directory; continues from the directory's
/// checkpoint when there is one.
pub struct ShearRun {
    /// The case (from the state file).
    pub case: Case,
    /// The state's groups.
    pub groups: Vec<Group>,
    /// Options.
    pub opts: ShearOptions,
    /// Run directory.
    pub dir: PathBuf,
    /// The simulation.
    pub sim: Simulation,
    /// The run's identity ([`run_identity`]).
    pub run_id: String,
    /// The time series so far (`timeseries.csv` is rewritten from it, under
    /// a temporary name and renamed, at every checkpoint).
    ts_text: String,
}

/// What `run.json` holds: the options and the run's identity.
#[derive(Serialize, serde::Deserialize)]
struct RunFile {
    #[serde(flatten)]
    opts: ShearOptions,
    #[serde(default)]
    run_id: String,
    /// SHA-256 of the case embedded in its `state.csv` (the run identity
    /// holds the rows' hash, this the case and so the laws; absent in runs
    /// of before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    case_sha256: Option<String>,
}

/// Whether a run of `variant` may start from a state or checkpoint of
/// `base`: the same geometry, particles, time step, output intervals and
/// run settings; only the contact laws (and the description) may differ.
pub fn check_branchable(base: &Case, variant: &Case) -> Result<()> {
    let (b, v) = (&base.spec, &variant.spec);
    let mut diff = Vec::new();
    if b.geometry != v.geometry {
        diff.push("the geometry".to_string());
    }
    if b.particles != v.particles {
        diff.push("the particles".to_string());
    }
    if base.dt != variant.dt {
        diff.push(format!(
            "the time step ({:.6e} s to {:.6e} s; it follows the normal stiffness)",
            base.dt, variant.dt
        ));
    }
    if b.output != v.output {
        diff.push("the output intervals".to_string());
    }
    // The skin as resolved (a written case names it, a profile may not).
    if b.run.seed != v.run.seed || b.run.gravity != v.run.gravity || base.skin != variant.skin {
        diff.push("the run settings (seed, gravity, skin)".to_string());
    }
    if diff.is_empty() {
        return Ok(());
    }
    bail!(
        "the changed case changes {}: a run started from a state or checkpoint of another case may change its contact laws only (a change of these needs its own preparation: a case file, or `campaign --set`)",
        diff.join(", ")
    )
}

/// The case a state file embeds, checked against its particles.
pub fn read_case(st: &State, path: &Path) -> Result<Case> {
    let case = crate::case::parse(
        &format!("{} (embedded case)", path.display()),
        &st.case_toml,
    )
    .with_context(|| format!("{}: the embedded case is invalid", path.display()))?;
    check_state(st, &case, path)?;
    Ok(case)
}

/// Largest overlap of two particles in a state, as a fraction of the
/// smaller radius (the prepared paper state: 11 %, between a mobile and a
/// wall particle; two particles at one position: 200 %).
pub const MAX_STATE_OVERLAP: f64 = 0.5;

/// A state's particles against its case's cell: every group the torque
/// needs present, radii inside the case's size distribution, positions
/// inside the cell (within one diameter of its wall layers) and no two
/// particles overlapping by more than [`MAX_STATE_OVERLAP`] of the smaller
/// radius. Errors name the file, the particle's id and its data row.
pub fn check_state(st: &State, case: &Case, path: &Path) -> Result<()> {
    let cell = Cell::of(case)?;
    let c = &cell.spec;
    for (g, what) in [
        (Group::Mobile, "mobile"),
        (Group::Inner, "inner (fixed wall)"),
        (Group::Outer, "outer (rotating wall)"),
    ] {
        if !st.groups.contains(&g) {
            bail!(
                "{}: no {what} particle: a shear cell's state needs mobile, inner and outer particles (the torque is that of the wall groups on the mobile ones)",
                path.display()
            );
        }
    }
    let (r_lo, r_hi) = (0.5 * case.d_min, 0.5 * case.d_max);
    let t = c.wall_thickness;
    let (rho_lo, rho_hi) = (
        c.inner_radius - t - case.d_max,
        c.outer_radius + t + case.d_max,
    );
    let (z_lo, z_hi) = (-t - case.d_max, 2.0 * c.fill_height + 2.0 * case.d_max);
    for (k, p) in st.particles.iter().enumerate() {
        let at = || {
            format!(
                "{}: particle id {} (data row {})",
                path.display(),
                p.id,
                k + 1
            )
        };
        if p.radius < r_lo * (1.0 - 1e-9) || p.radius > r_hi * (1.0 + 1e-9) {
            bail!(
                "{}: radius_m {} lies outside the case's size distribution [{}, {}] m",
                at(),
                crate::units::fmt_num(p.radius),
                crate::units::fmt_num(r_lo),
                crate::units::fmt_num(r_hi)
            );
        }
        let x = p.position;
        let rho = x.x.hypot(x.y);
        if !(rho_lo..=rho_hi).contains(&rho) || !(z_lo..=z_hi).contains(&x.z) {
            bail!(
                "{}: position [{}, {}, {}] m (r = {} m) lies outside the cell: expected {} <= r <= {} m and {} <= z <= {} m",
                at(),
                crate::units::fmt_num(x.x),
                crate::units::fmt_num(x.y),
                crate::units::fmt_num(x.z),
                crate::units::fmt_num(rho),
                crate::units::fmt_num(rho_lo),
                crate::units::fmt_num(rho_hi),
                crate::units::fmt_num(z_lo),
                crate::units::fmt_num(z_hi)
            );
        }
    }
    // Overlaps: a grid of cells one largest diameter wide.
    let h = case.d_max;
    let cell_of = |x: DVec3| {
        (
            (x.x / h).floor() as i64,
            (x.y / h).floor() as i64,
            (x.z / h).floor() as i64,
        )
    };
    let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    for (k, p) in st.particles.iter().enumerate() {
        grid.entry(cell_of(p.position)).or_default().push(k);
    }
    for (i, p) in st.particles.iter().enumerate() {
        let (a, b, cc) = cell_of(p.position);
        for da in -1..=1 {
            for db in -1..=1 {
                for dc in -1..=1 {
                    let Some(v) = grid.get(&(a + da, b + db, cc + dc)) else {
                        continue;
                    };
                    for &j in v.iter().filter(|&&j| j > i) {
                        let q = &st.particles[j];
                        let d = (p.position - q.position).length();
                        let overlap = (p.radius + q.radius - d) / p.radius.min(q.radius);
                        if overlap > MAX_STATE_OVERLAP {
                            bail!(
                                "{}: particles id {} (data row {}) and id {} (data row {}) overlap by {:.3} of the smaller radius (centres {} m apart): expected at most {MAX_STATE_OVERLAP}",
                                path.display(),
                                p.id,
                                i + 1,
                                q.id,
                                j + 1,
                                overlap,
                                crate::units::fmt_num(d)
                            );
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

fn sha256_hex(text: &str) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Refuse a run directory that holds another run (or any files): a new run
/// never overwrites one.
fn fresh_dir(dir: &Path) -> Result<()> {
    if dir.join("checkpoint.bin").exists() {
        bail!(
            "{} already holds a run (checkpoint.bin): continue it with --resume {}",
            dir.display(),
            dir.display()
        );
    }
    if dir.exists() {
        let mut it =
            std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))?;
        if let Some(e) = it.next() {
            bail!(
                "{} is not empty (it holds {}): a new run needs a new or empty directory; continue a run with --resume",
                dir.display(),
                e?.file_name().to_string_lossy()
            );
        }
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))
}

impl ShearRun {
    fn fresh(
        case: Case,
        groups: Vec<Group>,
        opts: ShearOptions,
        dir: &Path,
        sim: Simulation,
        run_id: String,
    ) -> ShearRun {
        ShearRun {
            case,
            groups,
            opts,
            dir: dir.to_path_buf(),
            sim,
            run_id,
            ts_text: format!("{TIMESERIES_HEADER}\n"),
        }
    }

    /// Start a new run in `dir` (created; a directory that holds anything is
    /// refused: use [`ShearRun::resume`] to continue a run).
    pub fn start(state_path: &Path, opts: ShearOptions, dir: &Path) -> Result<ShearRun> {
        opts.validate()?;
        let st = state::read(state_path)?;
        let case = read_case(&st, state_path)?;
        opts.check_with(&case)?;
        laws_with_volume(&case, opts.volume_m3)?;
        fresh_dir(dir)?;
        let run_id = run_identity(&st.hash(), opts.volume_m3, None);
        let mut opts = opts;
        opts.start_step = 0;
        opts.parent = None;
        state::write(&dir.join("state.csv"), &st)?;
        write_run_file(dir, &opts, &run_id, &st)?;
        let sim = shear_simulation(&case, &st, opts.volume_m3, opts.threads)?;
        let mut run = ShearRun::fresh(case, st.groups, opts, dir, sim, run_id);
        run.append_row()?;
        run.write_timeseries()?;
        Ok(run)
    }

    /// Branch a new run in `dir` from a checkpoint of the run in `parent`:
    /// its final checkpoint, or with `at` (s) the kept checkpoint of that
    /// time (`checkpoints/`, written by runs with `keep_checkpoints`). The
    /// bridges are switched on as the paper does: with a volume other than
    /// the parent's every bridge flag is cleared, so the pairs in contact
    /// get a bridge at the first force evaluation and the others on their
    /// next contact; with the parent's own volume nothing changes and the
    /// branch continues the parent bit for bit. The time axis continues the
    /// parent's; `opts.duration_s` is the simulated time this run adds.
    pub fn branch(
        parent: &Path,
        at: Option<f64>,
        opts: ShearOptions,
        dir: &Path,
    ) -> Result<ShearRun> {
        let at = at.map_or(BranchPoint::End, BranchPoint::Time);
        Self::branch_with(parent, at, None, opts, dir)
    }

    /// [`ShearRun::branch`], the branch running `laws_of` (the parent's case
    /// with other contact laws, [`check_branchable`]) instead of the
    /// parent's case: a setting switched on at the branch point, as the
    /// authors' driver switches the normal damping after filling.
    pub fn branch_with(
        parent: &Path,
        at: BranchPoint,
        laws_of: Option<&Case>,
        opts: ShearOptions,
        dir: &Path,
    ) -> Result<ShearRun> {
        opts.validate()?;
        let pstate = parent.join("state.csv");
        let mut st = state::read(&pstate)?;
        let mut case = read_case(&st, &pstate)?;
        if let Some(v) = laws_of {
            check_branchable(&case, v)
                .with_context(|| format!("branching from {}", parent.display()))?;
            case = v.clone();
            st.case_toml = v.to_toml();
        }
        opts.check_with(&case)?;
        laws_with_volume(&case, opts.volume_m3)?;
        let pfile = read_run_file(parent)?;
        let prun_id = if pfile.run_id.is_empty() {
            run_identity(&st.hash(), pfile.opts.volume_m3, pfile.opts.parent.as_ref())
        } else {
            pfile.run_id.clone()
        };
        let step = match at {
            BranchPoint::End => None,
            BranchPoint::Step(s) => Some(s),
            BranchPoint::Time(t) => {
                if !t.is_finite() || t < 0.0 {
                    bail!("--at {t}: expected a time in s at or after 0");
                }
                Some((t / case.dt).round() as u64)
            }
        };
        let cp_path =
            match step {
                None => parent.join("checkpoint.bin"),
                Some(step) => {
                    let t = step as f64 * case.dt;
                    let kept = parent.join("checkpoints").join(checkpoint_name(step));
                    if kept.exists() {
                        kept
                    } else {
                        let last = checkpoint::read(&parent.join("checkpoint.bin"))
                            .ok()
                            .map(|c| c.step);
                        if last == Some(step) {
                            parent.join("checkpoint.bin")
                        } else {
                            let avail = kept_checkpoint_times(parent, case.dt);
                            let what = match at {
                                BranchPoint::Time(t) => format!("--at {t}"),
                                _ => format!("the branch point {t} s"),
                            };
                            bail!(
                                "{what}: {} has no checkpoint at {:.6} s (step {step}); it has: {}",
                                parent.display(),
                                step as f64 * case.dt,
                                if avail.is_empty() && last.is_none() {
                                    "none".to_string()
                                } else {
                                    avail
                                        .iter()
                                        .map(|t| format!("{t} s"))
                                        .chain(last.map(|s| {
                                            format!("{} s (the last)", s as f64 * case.dt)
                                        }))
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                }
                            )
                        }
                    }
                }
            };
        let (mut cp, owner) = checkpoint::read_owned(&cp_path)?;
        if let Some(o) = owner.filter(|o| o.run_id != prun_id) {
            bail!(
                "{}: a checkpoint of run {}, but {} is run {prun_id}: not its checkpoint",
                cp_path.display(),
                o.run_id,
                parent.display()
            );
        }
        if cp.particles.len() != st.particles.len() {
            bail!(
                "{}: a checkpoint of {} particles, but the run's state has {}",
                cp_path.display(),
                cp.particles.len(),
                st.particles.len()
            );
        }
        if opts.volume_m3 != pfile.opts.volume_m3 {
            switch_on_bridges(&mut cp);
        }
        fresh_dir(dir)?;
        let parent_ref = Parent {
            dir: parent.display().to_string(),
            run_id: prun_id,
            volume_nl: pfile.opts.volume_m3 * 1e12,
            time_s: cp.step as f64 * case.dt,
            step: cp.step,
            case_sha256: laws_of.map(|_| {
                use sha2::{Digest, Sha256};
                format!("{:x}", Sha256::digest(st.case_toml.as_bytes()))
            }),
        };
        let run_id = run_identity(&st.hash(), opts.volume_m3, Some(&parent_ref));
        let mut opts = opts;
        opts.start_step = cp.step;
        opts.parent = Some(parent_ref);
        state::write(&dir.join("state.csv"), &st)?;
        write_run_file(dir, &opts, &run_id, &st)?;
        let cfg = run_config(&case, &opts)?;
        let first = cp.clone();
        let sim = Simulation::restore(cfg, cp)?;
        let mut run = ShearRun::fresh(case, st.groups, opts, dir, sim, run_id);
        // Rows lie on the output grid of the whole time axis: the branch
        // point gets one only when it lies on that grid.
        let every = ((run.case.spec.output.interval / run.case.dt).round() as u64).max(1);
        if run.opts.start_step.is_multiple_of(every) {
            run.append_row()?;
        }
        run.write_timeseries()?;
        // The branch point is the new run's first checkpoint: a kill before
        // its next one resumes from here.
        checkpoint::write(&dir.join("checkpoint.bin"), &first, &run.owner())?;
        Ok(run)
    }

    /// Continue the run in `dir` from its checkpoint (the time series is cut
    /// back to the checkpoint's time). `threads` overrides the recorded count
    /// (the results do not depend on it); `duration` replaces the run's
    /// simulated time (counted from its start).
    pub fn resume(dir: &Path, threads: Option<usize>, duration: Option<f64>) -> Result<ShearRun> {
        Self::resume_with(dir, threads, duration, None)
    }

    /// [`ShearRun::resume`], optionally switching the run to stop when
    /// steady by `until` (its duration is then the longest it may run).
    pub fn resume_with(
        dir: &Path,
        threads: Option<usize>,
        duration: Option<f64>,
        until: Option<Criteria>,
    ) -> Result<ShearRun> {
        let st = state::read(&dir.join("state.csv"))?;
        let case = read_case(&st, &dir.join("state.csv"))?;
        let rf = read_run_file(dir)?;
        let mut opts = rf.opts;
        if let Some(t) = threads {
            opts.threads = t;
        }
        if let Some(d) = duration {
            opts.duration_s = d;
        }
        if until.is_some() {
            opts.until_steady = until;
        }
        opts.check_with(&case)
            .with_context(|| format!("{}", dir.join("run.json").display()))?;
        let own_id = run_identity(&st.hash(), opts.volume_m3, opts.parent.as_ref());
        let run_id = if rf.run_id.is_empty() {
            own_id
        } else if rf.run_id != own_id {
            bail!(
                "{}: its state (with the embedded case and laws), volume and parent give the run identity {own_id}, but {} records {}: not this run's state",
                dir.join("state.csv").display(),
                dir.join("run.json").display(),
                rf.run_id
            );
        } else {
            rf.run_id
        };
        if let Some(want) = rf
            .case_sha256
            .as_ref()
            .filter(|w| **w != sha256_hex(&st.case_toml))
        {
            bail!(
                "{}: its embedded case (SHA-256 {}) is not the one {} records ({want}): not this run's state",
                dir.join("state.csv").display(),
                sha256_hex(&st.case_toml),
                dir.join("run.json").display()
            );
        }
        let (cp, owner) = checkpoint::read_owned(&dir.join("checkpoint.bin"))?;
        if let Some(o) = &owner {
            if o.run_id != run_id {
                bail!(
                    "{}: a checkpoint of run {}, but {} is run {run_id}: not this run's checkpoint",
                    dir.join("checkpoint.bin").display(),
                    o.run_id,
                    dir.display()
                );
            }
        }
        if cp.particles.len() != st.particles.len() {
            bail!(
                "{}: a checkpoint of {} particles, but {} holds {}: not this run's checkpoint",
                dir.join("checkpoint.bin").display(),
                cp.particles.len(),
                dir.join("state.csv").display(),
                st.particles.len()
            );
        }
        if cp.step < opts.start_step {
            bail!(
                "{}: checkpoint at step {} is before the run's start (step {}): not this run's checkpoint",
                dir.join("checkpoint.bin").display(),
                cp.step,
                opts.start_step
            );
        }
        let cfg = run_config(&case, &opts)?;
        let sim = Simulation::restore(cfg, cp)?;
        // Cut the time series back to the checkpoint.
        let ts = dir.join("timeseries.csv");
        let text = std::fs::read_to_string(&ts)
            .with_context(|| format!("cannot read {}", ts.display()))?;
        let t_cp = sim.time();
        let mut kept = String::new();
        let columns = TIMESERIES_HEADER.split(',').count();
        for (k, line) in text.lines().enumerate() {
            if k == 0 {
                if line != TIMESERIES_HEADER {
                    bail!(
                        "{}:1: expected the header `{TIMESERIES_HEADER}`",
                        ts.display()
                    );
                }
                kept.push_str(line);
                kept.push('\n');
                continue;
            }
            if line.split(',').count() != columns {
                // A row cut short by a crash (older runs appended rows).
                break;
            }
            let t: f64 = line
                .split(',')
                .next()
                .and_then(|s| s.parse().ok())
                .with_context(|| {
                    format!("{}:{}: no time in the first column", ts.display(), k + 1)
                })?;
            if t <= t_cp * (1.0 + 1e-12) {
                kept.push_str(line);
                kept.push('\n');
            }
        }
        if let Some(o) = &owner {
            if sha256_hex(&kept) != o.series_sha256 {
                bail!(
                    "{}: its rows up to t = {} s are not those the run had written when {} was taken: not this run's time series",
                    ts.display(),
                    t_cp,
                    dir.join("checkpoint.bin").display()
                );
            }
        }
        output::write_atomic(&ts, kept.as_bytes())?;
        write_run_file(dir, &opts, &run_id, &st)?;
        Ok(ShearRun {
            case,
            groups: st.groups,
            opts,
            dir: dir.to_path_buf(),
            sim,
            run_id,
            ts_text: kept,
        })
    }

    /// The owner recorded in this run's checkpoints: its identity and the
    /// hash of its time series so far (rows are written before a checkpoint
    /// is taken, so these are the rows a resume keeps).
    fn owner(&self) -> checkpoint::Owner {
        checkpoint::Owner {
            run_id: self.run_id.clone(),
            series_sha256: sha256_hex(&self.ts_text),
        }
    }

    /// Rewrite `timeseries.csv` from the rows so far (temporary name, rename).
    fn write_timeseries(&self) -> Result<()> {
        output::write_atomic(&self.dir.join("timeseries.csv"), self.ts_text.as_bytes())
    }

    fn append_row(&mut self) -> Result<()> {
        let (to, ti) = wall_torques(&self.sim, &self.groups);
        let cell = Cell::of(&self.case)?;
        let full = (2.0 * std::f64::consts::PI / cell.sector) * (to - ti);
        let (contacts, bridges) = self.sim.contact_counts();
        let ke = self.sim.particles.kinetic_energy();
        let l = mobile_angular_momentum(&self.sim, &self.groups);
        timeseries::push_row(
            &mut self.ts_text,
            &timeseries::Row {
                t: self.sim.time(),
                torque_outer: to,
                torque_inner: ti,
                torque_full: full,
                counts: Some((contacts, bridges)),
                kinetic: Some(ke),
                angular_momentum: l,
            },
        );
        Ok(())
    }

    fn snapshot(&self, k: u64) -> Result<()> {
        let d = self.dir.join("snapshots");
        std::fs::create_dir_all(&d)?;
        let (pr, cr) = snapshot::rows_of_sim(&self.sim, &self.groups);
        snapshot::write(&self.dir, k, &pr, &cr)?;
        output::particles_vtu(
            &d.join(format!("particles_{k:05}.vtu")),
            &self.sim,
            &self.groups,
        )
    }

    /// The last step of the run: its start plus its duration.
    pub fn total_steps(&self) -> u64 {
        self.opts.start_step + (self.opts.duration_s / self.case.dt).round() as u64
    }

    /// The run's own torque series (from its start) and the plateau check
    /// on it.
    fn check(&self, c: &Criteria) -> Option<Check> {
        let (t, x) = self.own_torque().ok()?;
        plateau::check(&t, &x, c).ok()
    }

    fn own_torque(&self) -> Result<(Vec<f64>, Vec<f64>)> {
        let ts = read_timeseries(&self.dir.join("timeseries.csv"))?;
        Ok((ts.t, ts.torque_full))
    }

    /// Run to the end (or until `stop_at_step`, or, with `until_steady`,
    /// until the torque is steady and precise), writing the time series at
    /// the case's output interval, snapshots at the snapshot interval, a
    /// checkpoint at every snapshot interval, every `checkpoint_wall_s` of
    /// wall time and at the end. `progress(done, total)` is called at each
    /// output with the steps of this run (from its start).
    pub fn run(
        &mut self,
        stop_at_step: Option<u64>,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<ShearSummary> {
        Ok(self.run_turn(stop_at_step, None, progress)?.ended())
    }

    /// [`ShearRun::run`] for one turn of about `turn_s` seconds of shear
    /// when given: the run pauses at the next step of the turn grid
    /// ([`turn_grid`], [`turn_end`]) after where it stands, with its time series and
    /// checkpoint written and its steady-state check done there as on
    /// every interval, and no summary (it has not ended). Resumed, it goes
    /// on bit for bit: the grid step is one where an uninterrupted run
    /// checkpoints and checks too, so turns change no result.
    pub fn run_turn(
        &mut self,
        stop_at_step: Option<u64>,
        turn_s: Option<f64>,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<Turn> {
        let start = Instant::now();
        let cpu0 = self.sim.cpu_seconds();
        let step0 = self.sim.step_count();
        let timings0 = self.sim.timings();
        let dt = self.case.dt;
        let every = ((self.case.spec.output.interval / dt).round() as u64).max(1);
        let snap_every = snapshot_steps(&self.case);
        let total = self.total_steps();
        let first = self.opts.start_step;
        let end = stop_at_step.map(|s| s.min(total)).unwrap_or(total);
        // The turn's last step: the next on the turn grid, whatever step
        // the run resumed from.
        let pause = turn_s.map(|t| turn_end(self.sim.step_count(), turn_grid(&self.case, Some(t))));
        let turn_stop = pause.map_or(end, |p| p.min(end));
        let cp_wall = std::time::Duration::from_secs_f64(self.opts.checkpoint_wall_s);
        let mut last_cp = Instant::now();
        let mut output_s = 0.0;
        let mut stopped = "duration reached".to_string();
        // Its goal is met: precise, or at the stop time of its paired rule.
        let mut done = false;
        let mut last_check: Option<Check> = None;
        // A resumed run may be steady already: checked where it stands only
        // on the snapshot grid, where the run uninterrupted checks too (a
        // checkpoint between two intervals is where a kill left it, and
        // stopping there would make the result depend on when that was).
        if let Some(c) = self
            .opts
            .until_steady
            .filter(|_| self.sim.step_count().is_multiple_of(snap_every))
        {
            if let Some(k) = self.check(&c) {
                if k.done {
                    done = true;
                    stopped = stop_reason(&k);
                    last_check = Some(k);
                }
            }
        }
        while !done && self.sim.step_count() < turn_stop {
            let s = self.sim.step_count();
            let next_out = ((s / every) + 1) * every;
            // Snapshot steps need not lie on the output grid.
            let next_snap = ((s / snap_every) + 1) * snap_every;
            let next = next_out.min(next_snap).min(turn_stop);
            let is_snap = self.opts.snapshots && next.is_multiple_of(snap_every);
            if is_snap {
                self.sim.run(next - s - 1)?;
                self.sim.set_recording(true);
                self.sim.step()?;
            } else {
                self.sim.run(next - s)?;
            }
            let t_out = Instant::now();
            if next.is_multiple_of(every) {
                self.append_row()?;
            }
            if is_snap {
                self.snapshot(next / snap_every)?;
                self.sim.set_recording(false);
            }
            let on_grid = next.is_multiple_of(snap_every);
            if on_grid || next == end || last_cp.elapsed() >= cp_wall {
                // The time series first: a checkpoint never runs ahead of it.
                self.write_timeseries()?;
                let cp = self.sim.checkpoint();
                let owner = self.owner();
                checkpoint::write(&self.dir.join("checkpoint.bin"), &cp, &owner)?;
                if on_grid && self.opts.keep_checkpoints {
                    let d = self.dir.join("checkpoints");
                    std::fs::create_dir_all(&d)
                        .with_context(|| format!("cannot create {}", d.display()))?;
                    checkpoint::write(&d.join(checkpoint_name(next)), &cp, &owner)?;
                }
                last_cp = Instant::now();
            }
            if on_grid || next == end {
                let c = self.opts.until_steady.unwrap_or_default();
                if let Some(k) = self.check(&c) {
                    let sim_s = (self.sim.step_count() - step0) as f64 * dt;
                    let rec = SteadyRecord {
                        start_s: first as f64 * dt,
                        simulated_s: self.sim.time(),
                        wall_per_sim_s: start.elapsed().as_secs_f64() / sim_s.max(1e-12),
                        cpu_per_sim_s: cpu0
                            .zip(self.sim.cpu_seconds())
                            .map(|(a, b)| (b - a) / sim_s.max(1e-12)),
                        threads: self.opts.threads,
                        check: k.clone(),
                    };
                    output::write_atomic(
                        &self.dir.join(STEADY_FILE),
                        serde_json::to_string_pretty(&rec)?.as_bytes(),
                    )?;
                    if self.opts.until_steady.is_some() && k.done {
                        done = true;
                        stopped = stop_reason(&k);
                        if next != end {
                            // Make sure the final state is the checkpoint.
                            self.write_timeseries()?;
                            checkpoint::write(
                                &self.dir.join("checkpoint.bin"),
                                &self.sim.checkpoint(),
                                &self.owner(),
                            )?;
                        }
                    }
                    last_check = Some(k);
                }
            }
            output_s += t_out.elapsed().as_secs_f64();
            progress(self.sim.step_count() - first, total - first);
        }
        if !done && self.sim.step_count() < end {
            // The turn is over (its last step is on the grid: the time
            // series and the checkpoint are written).
            return Ok(Turn::Paused {
                at_s: self.sim.time(),
            });
        }
        if self.opts.until_steady.is_some() && !done {
            stopped = match &last_check {
                Some(k) if k.steady => {
                    format!("steady, not precise: {}", k.reasons.join("; "))
                }
                Some(k) => format!("not steady: {}", k.reasons.join("; ")),
                None => "not steady: too few samples for a check".into(),
            };
        }
        let wall = start.elapsed().as_secs_f64();
        let mut summary = self.summary(wall, self.sim.step_count() - step0, timings0)?;
        summary.stages_s = self
            .sim
            .timings()
            .seconds_since(&timings0)
            .into_iter()
            .chain([("output".to_string(), output_s)])
            .collect();
        summary.stopped = stopped;
        if last_check.is_some() {
            summary.steady = last_check;
        }
        output::write_atomic(
            &self.dir.join("summary.json"),
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        Ok(Turn::Ended(Box::new(summary)))
    }

    fn summary(
        &self,
        wall: f64,
        steps: u64,
        t0: wetcell_engine::StageTimings,
    ) -> Result<ShearSummary> {
        let ts = read_timeseries(&self.dir.join("timeseries.csv"))?;
        let crit = self.opts.until_steady.unwrap_or_default();
        let check = plateau::check(&ts.t, &ts.torque_full, &crit).ok();
        let est = TorqueEstimate::from_check(check.as_ref(), &ts.t, &ts.torque_full);
        let idx: Vec<usize> = (0..ts.t.len())
            .filter(|&k| ts.t[k] >= est.window.0 - 1e-12)
            .collect();
        let stages = self.sim.timings().shares_since(&t0, None);
        let count = |g: Group| self.groups.iter().filter(|&&x| x == g).count();
        Ok(ShearSummary {
            code: native_name(),
            code_version: native_version(),
            laws: Some(crate::codes::Laws::Profile.as_str().to_string()),
            case: self.case.spec.name.clone(),
            volume_nl: self.opts.volume_m3 * 1e12,
            rupture_distance_m: laws_with_volume(&self.case, self.opts.volume_m3)?
                .bridge
                .rupture_distance(),
            simulated_s: self.sim.time(),
            steps: self.sim.step_count(),
            wall_s: wall,
            steps_per_s: steps as f64 / wall.max(1e-12),
            particles: [
                count(Group::Mobile),
                count(Group::Inner),
                count(Group::Outer),
            ],
            torque_mean_nm: est.mean,
            torque_se_nm: est.se,
            samples: est.samples,
            contacts_mean: if idx.is_empty() {
                f64::NAN
            } else {
                idx.iter().map(|&k| ts.contacts[k]).sum::<f64>() / idx.len() as f64
            },
            bridges_mean: if idx.is_empty() {
                f64::NAN
            } else {
                idx.iter().map(|&k| ts.bridges[k]).sum::<f64>() / idx.len() as f64
            },
            stages,
            stages_s: Default::default(),
            cell: Some(CellInfo::of(&self.case)?),
            run_id: self.run_id.clone(),
            parent: self.opts.parent.clone(),
            window_s: Some(est.window).filter(|w| w.0.is_finite() && w.1.is_finite()),
            steady: check,
            stopped: String::new(),
        })
    }
}

/// The torque mean of a run and its error, the same way everywhere (the
/// run's summary, the store, the report): the steady window by MSER-5 and
/// the larger of the block and autocorrelation standard errors
/// ([`plateau::check`]). A series too short for MSER (fewer than 20 rows)
/// falls back to its second half with the block SE.
#[derive(Clone, Copy, Debug)]
pub struct TorqueEstimate {
    /// Mean, N m.
    pub mean: f64,
    /// Standard error, N m.
    pub se: f64,
    /// Samples in the window.
    pub samples: usize,
    /// Window start and end, s.
    pub window: (f64, f64),
}

impl TorqueEstimate {
    /// The estimate for a series `x(t)`.
    pub fn of(t: &[f64], x: &[f64]) -> TorqueEstimate {
        Self::from_check(
            plateau::check(t, x, &Criteria::default()).ok().as_ref(),
            t,
            x,
        )
    }

    /// The estimate from a plateau check of `x(t)` already made (its mean,
    /// SE and window do not depend on the thresholds), or, without one, the
    /// second-half fallback.
    pub fn from_check(check: Option<&Check>, t: &[f64], x: &[f64]) -> TorqueEstimate {
        if let Some(c) = check {
            return TorqueEstimate {
                mean: c.mean,
                se: c.se,
                samples: c.n_samples,
                window: (c.window_start, c.window_end),
            };
        }
        let half = t.last().copied().unwrap_or(0.0) * 0.5;
        let w: Vec<(f64, f64)> = t
            .iter()
            .zip(x)
            .filter(|(ti, _)| **ti > half)
            .map(|(a, b)| (*a, *b))
            .collect();
        let xs: Vec<f64> = w.iter().map(|p| p.1).collect();
        TorqueEstimate {
            mean: if xs.is_empty() {
                f64::NAN
            } else {
                stats::mean(&xs)
            },
            se: stats::block_standard_error(&xs),
            samples: xs.len(),
            window: (
                w.first().map(|p| p.0).unwrap_or(f64::NAN),
                w.last().map(|p| p.0).unwrap_or(f64::NAN),
            ),
        }
    }
}

/// Why a run whose check is done ([`Check::done`]) stopped.
fn stop_reason(k: &Check) -> String {
    if k.precise {
        "steady and precise".into()
    } else {
        "steady, its paired differences precise".into()
    }
}

/// File name of the kept checkpoint of `step`.
pub fn checkpoint_name(step: u64) -> String {
    format!("step-{step:012}.bin")
}

/// Times (s) of the checkpoints kept in `dir/checkpoints/`.
pub fn kept_checkpoint_times(dir: &Path, dt: f64) -> Vec<f64> {
    let mut v: Vec<f64> = std::fs::read_dir(dir.join("checkpoints"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.strip_prefix("step-")?
                .strip_suffix(".bin")?
                .parse::<u64>()
                .ok()
        })
        .map(|s| s as f64 * dt)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// Clear every bridge flag of a checkpoint (pairs and walls): the pairs in
/// contact get a bridge at the next force evaluation, the others only on
/// their next contact. Springs, positions and velocities are untouched.
pub fn switch_on_bridges(cp: &mut wetcell_engine::Checkpoint) {
    let b = wetcell_engine::neighbour::BRIDGE;
    for f in cp.list.flags.iter_mut() {
        *f &= !b;
    }
    for f in cp.wall_flags.iter_mut() {
        *f &= !b;
    }
}

/// The engine configuration of a run: the case's cell with the run's volume
/// and threads.
fn run_config(case: &Case, opts: &ShearOptions) -> Result<Config> {
    let cell = Cell::of(case)?;
    Ok(shear_config(
        case,
        &cell,
        laws_with_volume(case, opts.volume_m3)?,
        opts.threads,
    ))
}

fn write_run_file(dir: &Path, opts: &ShearOptions, run_id: &str, st: &State) -> Result<()> {
    let rf = RunFile {
        opts: opts.clone(),
        run_id: run_id.to_string(),
        case_sha256: Some(sha256_hex(&st.case_toml)),
    };
    output::write_atomic(
        &dir.join("run.json"),
        serde_json::to_string_pretty(&rf)?.as_bytes(),
    )
}

/// How a run's turn ended ([`ShearRun::run_turn`]).
#[derive(Debug)]
pub enum Turn {
    /// The run ended (its goal, its duration or its stop step): its summary.
    Ended(Box<ShearSummary>),
    /// The turn is over before the run: it waits at its checkpoint, at
    /// `at_s` seconds of simulated time.
    Paused {
        /// Simulated time of the checkpoint, s.
        at_s: f64,
    },
}

impl Turn {
    /// The summary of a run given no turn, which runs to its end.
    pub fn ended(self) -> ShearSummary {
        match self {
            Turn::Ended(s) => *s,
            Turn::Paused { .. } => unreachable!("a run without a turn runs to its end"),
        }
    }
}

/// Where [`ShearRun::branch_with`] starts in its parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BranchPoint {
    /// The parent's final checkpoint.
    End,
    /// The kept checkpoint of this time, s (`shear --branch --at`).
    Time(f64),
    /// The kept (or final) checkpoint of this step (a store's branch spec).
    Step(u64),
}

/// The step a run in `dir` branched from its parent at (its `run.json`);
/// `None` for a run that did not branch.
pub fn branch_step(dir: &Path) -> Result<Option<u64>> {
    Ok(read_run_file(dir)?.opts.parent.map(|p| p.step))
}

/// Steps per snapshot interval (at least 1): the grid on which runs
/// check, checkpoint and write snapshots.
pub fn snapshot_steps(case: &Case) -> u64 {
    ((case.spec.output.snapshot_interval / case.dt).round() as u64).max(1)
}

/// The turn grid, in steps: `turn_s` seconds of shear rounded up to a
/// whole number of snapshot intervals (one interval without a turn). Runs
/// given turns pause on its multiples, counted from step 0, so that where
/// a run pauses is a function of the step alone: a run resumed from a
/// wall-time checkpoint in the middle of a turn pauses where the run that
/// was not interrupted did (it used to pause a whole turn after where it
/// resumed, and a campaign killed and started again then checked its
/// paired rule at other times).
pub fn turn_grid(case: &Case, turn_s: Option<f64>) -> u64 {
    let interval = case.spec.output.snapshot_interval;
    let snap = snapshot_steps(case);
    // Whole intervals counted on the times, so that a turn of three
    // intervals is three whatever the rounding of each to steps.
    let n = turn_s.map_or(1.0, |t| (t / interval - 1e-9).ceil().max(1.0));
    n as u64 * snap
}

/// The turn's last step for a run standing at `step`: the next multiple of
/// the turn grid `grid` ([`turn_grid`]) after it.
pub fn turn_end(step: u64, grid: u64) -> u64 {
    (step / grid + 1) * grid
}

/// The step of the last checkpoint of the run in `dir` (its end, once it
/// is done).
pub fn last_step(dir: &Path) -> Result<u64> {
    Ok(checkpoint::read(&dir.join("checkpoint.bin"))?.step)
}

fn read_run_file(dir: &Path) -> Result<RunFile> {
    let p = dir.join("run.json");
    let text =
        std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
    crate::json::from_str(&text).with_context(|| format!("{}: not a run description", p.display()))
}

/// A run's time series ([`timeseries::read`]).
pub use crate::files::timeseries::{read as read_timeseries, TimeSeries};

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
