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

use crate::case::{Case, Geometry, ShearCell, SizeDistribution};
use crate::checkpoint;
use crate::output;
use crate::setup::{self, draw_diameter};
use crate::state::{self, Group, State};
use crate::stats;
use anyhow::{bail, Context, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;
use wetcell_engine::{
    BridgeLaw, Config, ContactLaws, DVec3, Motion, ParticleInit, Particles, Simulation, Wall,
};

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

fn dry(laws: ContactLaws) -> ContactLaws {
    ContactLaws {
        bridge: BridgeLaw::None,
        ..laws
    }
}

/// What preparation did.
#[derive(Clone, Debug, Serialize)]
pub struct PrepReport {
    /// Particles in the relaxed mould.
    pub mould_particles: usize,
    /// Wall particles at rest.
    pub inner_wall: usize,
    /// Rotating wall particles.
    pub outer_wall: usize,
    /// Mobile particles.
    pub mobile: usize,
    /// Simulated time of the two relaxations, s.
    pub simulated_s: f64,
    /// Steps of both relaxations.
    pub steps: u64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Particle-steps per second of the relaxations.
    pub particle_steps_per_s: f64,
    /// Kinetic / elastic energy at the end.
    pub kinetic_over_elastic: f64,
    /// Height of the free surface (99th percentile of z + r of the mobile
    /// particles), m.
    pub surface_height_m: f64,
}

/// Settle until kinetic < `SETTLE_FRACTION` x elastic energy (after at least
/// `min_time`), at most `max_time`; returns the final ratio.
fn settle(
    sim: &mut Simulation,
    min_time: f64,
    max_time: f64,
    label: &str,
    progress: &mut dyn FnMut(&str, f64, f64),
) -> Result<f64> {
    let t0 = sim.time();
    let chunk = ((0.01 / sim.config().dt).round() as u64).max(1);
    loop {
        sim.run(chunk)?;
        let ke = sim.particles.kinetic_energy();
        let ee = sim.elastic_energy().max(1e-300);
        let ratio = ke / ee;
        progress(label, sim.time() - t0, ratio);
        let t = sim.time() - t0;
        if (t >= min_time && ratio < SETTLE_FRACTION) || t >= max_time {
            return Ok(ratio);
        }
    }
}

/// Prepare a settled packing: relax a mould, cut the wall layers, insert the
/// mobile particles and let them settle. `progress(stage, simulated time,
/// kinetic/elastic)` is called every 0.01 s of simulated time.
pub fn prepare(
    case: &Case,
    threads: usize,
    progress: &mut dyn FnMut(&str, f64, f64),
) -> Result<(State, PrepReport)> {
    let cell = Cell::of(case)?;
    let c = &cell.spec;
    let start = Instant::now();
    let mut steps = 0u64;
    let mut particle_steps = 0.0f64;
    let dist = &case.spec.particles.size;
    let density = case.spec.particles.density;
    let vbar = mean_volume(dist);
    let t = c.wall_thickness;
    let mut rng = ChaCha8Rng::seed_from_u64(case.spec.run.seed);
    let laws = case.laws();
    let mut settle_laws = dry(laws);
    settle_laws.normal.damping *= SETTLE_DAMPING_FACTOR;

    // 1. The mould: R_i - t .. R_o + t, from z = -t up to the wall top.
    let wall_top = c.fill_height + 2.0 * case.d_max;
    let mould_volume = 0.5
        * cell.sector
        * ((c.outer_radius + t).powi(2) - (c.inner_radius - t).powi(2))
        * (wall_top + t);
    let n_mould = (0.6 * mould_volume / vbar).ceil() as usize;
    let a = 1.05 * case.d_max;
    let sites = annulus_sites(
        c.inner_radius - t,
        c.outer_radius + t,
        -t,
        a,
        cell.sector,
        n_mould,
        &mut rng,
    );
    let at_rest = |id: u64, x: DVec3, rng: &mut ChaCha8Rng| ParticleInit {
        id,
        radius: 0.5 * draw_diameter(dist, rng),
        density,
        position: x,
        velocity: DVec3::ZERO,
        spin: DVec3::ZERO,
        motion: Motion::Free,
    };
    let mut inits: Vec<ParticleInit> = sites
        .iter()
        .enumerate()
        .map(|(k, &x)| at_rest(k as u64, x, &mut rng))
        .collect();
    let mut cfg = cell_config(case, &cell, settle_laws, threads);
    cfg.exclude_non_free_pairs = true;
    let mut sim = Simulation::new(cfg, Particles::from_inits(&inits))?;
    settle(&mut sim, 0.1, 3.0, "relaxing the wall mould", progress)?;
    steps += sim.step_count();
    particle_steps += sim.step_count() as f64 * sim.particles.len() as f64;

    // 2. Cut the wall layers.
    let mut walls: Vec<(ParticleInit, Group)> = Vec::new();
    for i in 0..sim.particles.len() {
        let x = sim.particles.pos[i];
        if x.z > wall_top {
            continue;
        }
        if let Some(g) = cell.wall_group(x) {
            let mut p = sim.particles.init(i);
            p.motion = Motion::Fixed;
            p.velocity = DVec3::ZERO;
            p.spin = DVec3::ZERO;
            walls.push((p, g));
        }
    }
    let n_inner = walls.iter().filter(|w| w.1 == Group::Inner).count();
    let n_outer = walls.len() - n_inner;

    // 3. Mobile particles: the solid volume of the insertion layer.
    let n_mobile =
        (c.insert_packing_fraction * cell.area() * c.insert_layer_height / vbar).round() as usize;
    let wall_r: f64 = walls.iter().map(|w| w.0.radius).fold(0.0, f64::max);
    // Candidate sites clear of the wall particles.
    let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    let h = 2.0 * wall_r.max(0.5 * case.d_max);
    let key = |x: DVec3| {
        (
            (x.x / h).floor() as i64,
            (x.y / h).floor() as i64,
            (x.z / h).floor() as i64,
        )
    };
    for (k, w) in walls.iter().enumerate() {
        grid.entry(key(w.0.position)).or_default().push(k);
    }
    let mut candidates = annulus_sites(
        c.inner_radius,
        c.outer_radius,
        0.0,
        a,
        cell.sector,
        4 * n_mobile + 1000,
        &mut rng,
    );
    candidates.retain(|&x| {
        let (i, j, k) = key(x);
        for di in -1..=1 {
            for dj in -1..=1 {
                for dk in -1..=1 {
                    if let Some(v) = grid.get(&(i + di, j + dj, k + dk)) {
                        for &q in v {
                            let w = &walls[q].0;
                            if (w.position - x).length() < w.radius + 0.5 * case.d_max * 1.02 {
                                return false;
                            }
                        }
                    }
                }
            }
        }
        true
    });
    if candidates.len() < n_mobile {
        bail!(
            "case {}: only {} insertion sites for {n_mobile} mobile particles",
            case.spec.name,
            candidates.len()
        );
    }
    candidates.truncate(n_mobile);
    let mut groups = Vec::new();
    inits.clear();
    let mut next_id = 0u64;
    for (p, g) in &walls {
        let mut p = p.clone();
        p.id = next_id;
        next_id += 1;
        inits.push(p);
        groups.push(*g);
    }
    for x in candidates {
        inits.push(at_rest(next_id, x, &mut rng));
        groups.push(Group::Mobile);
        next_id += 1;
    }
    let cfg = cell_config(case, &cell, settle_laws, threads);
    let mut sim = Simulation::new(cfg, Particles::from_inits(&inits))?;
    settle(
        &mut sim,
        0.1,
        3.0,
        "settling the mobile particles",
        progress,
    )?;
    sim.set_laws(dry(laws));
    let ratio = settle(
        &mut sim,
        0.02,
        1.0,
        "settling with the case's damping",
        progress,
    )?;
    steps += sim.step_count();
    particle_steps += sim.step_count() as f64 * sim.particles.len() as f64;

    let mut tops: Vec<f64> = (0..sim.particles.len())
        .filter(|&i| groups[i] == Group::Mobile)
        .map(|i| sim.particles.pos[i].z + sim.particles.radius[i])
        .collect();
    tops.sort_by(f64::total_cmp);
    let surface = tops
        .get((0.99 * tops.len() as f64) as usize)
        .copied()
        .unwrap_or(0.0);
    // The state: velocities of the settled packing are kept as they are.
    let st = State::from_particles(
        &case.spec.name,
        &case.to_toml(),
        0.0,
        &sim.particles,
        &groups,
    );
    let wall = start.elapsed().as_secs_f64();
    Ok((
        st,
        PrepReport {
            mould_particles: n_mould,
            inner_wall: n_inner,
            outer_wall: n_outer,
            mobile: n_mobile,
            simulated_s: steps as f64 * case.dt,
            steps,
            wall_s: wall,
            particle_steps_per_s: particle_steps / wall,
            kinetic_over_elastic: ratio,
            surface_height_m: surface,
        },
    ))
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
    /// Simulated shear time, s.
    pub duration_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// Write snapshots (particles, contacts, VTU) at the case's interval.
    pub snapshots: bool,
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
    #[serde(deserialize_with = "nan_if_null")]
    pub contacts_mean: f64,
    /// Mean number of formed bridges over the second half (null: not known).
    #[serde(deserialize_with = "nan_if_null")]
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

/// JSON has no NaN: serde_json writes it as null; read null back as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(<Option<f64> as serde::Deserialize>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn native_name() -> String {
    "native".into()
}

/// The time-series header of cross-code runs: the native header's torque
/// and angular momentum columns (the same names).
pub const CROSSCODE_TIMESERIES_HEADER: &str =
    "t_s,torque_outer_Nm,torque_inner_Nm,torque_diff_Nm,torque_full_Nm,angular_momentum_kg_m2_s";

/// Write what a cross-code run produced into its directory in the common
/// tables: `timeseries.csv` (torques of the wall groups on the material, the
/// full-cell torque of eq. 8, the mobile angular momentum), `snapshots/`
/// and `summary.json` (the native run's summary fields, with the code and
/// its version). Returns the summary.
pub fn write_crosscode_outputs(
    dir: &Path,
    case: &Case,
    st: &State,
    volume: f64,
    code: &str,
    outcome: &wetcell_adapters::Outcome,
) -> Result<ShearSummary> {
    let table = outcome
        .outputs
        .torques
        .as_ref()
        .context("the job named torque groups, the code returned none")?;
    let cell = Cell::of(case)?;
    let f = 2.0 * std::f64::consts::PI / cell.sector;
    let mut text = format!("{CROSSCODE_TIMESERIES_HEADER}\n");
    for (k, (t, row)) in table.t.iter().zip(&table.values).enumerate() {
        let (to, ti) = (-row[0], -row[1]);
        let l = table.angular_momentum.get(k).copied().unwrap_or(f64::NAN);
        text.push_str(&format!(
            "{t:?},{to:?},{ti:?},{:?},{:?},{l:?}\n",
            to - ti,
            f * (to - ti)
        ));
    }
    output::write_atomic(&dir.join("timeseries.csv"), text.as_bytes())?;
    for (k, s) in outcome.outputs.snapshots.iter().enumerate() {
        output::write_snapshot(dir, k as u64 + 1, s, Some(&st.groups))?;
    }
    let (mean, se, n) = full_torque_stats(table, cell.sector);
    let count = |g: Group| st.groups.iter().filter(|&&x| x == g).count();
    let steps = table
        .t
        .last()
        .map(|t| (t / case.dt).round() as u64)
        .unwrap_or(0);
    let summary = ShearSummary {
        code: code.to_string(),
        code_version: outcome.version.clone(),
        case: case.spec.name.clone(),
        volume_nl: volume * 1e12,
        rupture_distance_m: laws_with_volume(case, volume)?.bridge.rupture_distance(),
        simulated_s: table.t.last().copied().unwrap_or(0.0),
        steps,
        wall_s: outcome.wall_s,
        steps_per_s: steps as f64 / outcome.wall_s.max(1e-12),
        particles: [
            count(Group::Mobile),
            count(Group::Inner),
            count(Group::Outer),
        ],
        torque_mean_nm: mean,
        torque_se_nm: se,
        samples: n,
        contacts_mean: f64::NAN,
        bridges_mean: f64::NAN,
        stages: Vec::new(),
        stages_s: Default::default(),
        cell: Some(CellInfo::of(case)?),
    };
    output::write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    Ok(summary)
}

/// The time-series header (units in the names).
pub const TIMESERIES_HEADER: &str = "t_s,torque_outer_Nm,torque_inner_Nm,torque_diff_Nm,torque_full_Nm,contacts,bridges,kinetic_J,angular_momentum_kg_m2_s";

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
    let cfg = cell_config(case, &cell, laws_with_volume(case, volume)?, threads);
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
    /// The time series so far (`timeseries.csv` is rewritten from it, under
    /// a temporary name and renamed, at every checkpoint).
    ts_text: String,
}

impl ShearRun {
    /// Start a new run in `dir` (created; an existing checkpoint is an error:
    /// use [`ShearRun::resume`]).
    pub fn start(state_path: &Path, opts: ShearOptions, dir: &Path) -> Result<ShearRun> {
        let st = state::read(state_path)?;
        let case = crate::case::parse(
            &format!("{} (embedded case)", state_path.display()),
            &st.case_toml,
        )
        .with_context(|| format!("{}: the embedded case is invalid", state_path.display()))?;
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        if dir.join("checkpoint.bin").exists() {
            bail!(
                "{} already holds a run (checkpoint.bin): continue it with --resume {}",
                dir.display(),
                dir.display()
            );
        }
        state::write(&dir.join("state.csv"), &st)?;
        output::write_atomic(
            &dir.join("run.json"),
            serde_json::to_string_pretty(&opts)?.as_bytes(),
        )?;
        let sim = shear_simulation(&case, &st, opts.volume_m3, opts.threads)?;
        let mut run = ShearRun {
            case,
            groups: st.groups,
            opts,
            dir: dir.to_path_buf(),
            sim,
            ts_text: format!("{TIMESERIES_HEADER}\n"),
        };
        run.append_row()?;
        run.write_timeseries()?;
        Ok(run)
    }

    /// Continue the run in `dir` from its checkpoint (the time series is cut
    /// back to the checkpoint's time). `threads` overrides the recorded count
    /// (the results do not depend on it).
    pub fn resume(dir: &Path, threads: Option<usize>, duration: Option<f64>) -> Result<ShearRun> {
        let st = state::read(&dir.join("state.csv"))?;
        let case = crate::case::parse(
            &format!("{} (embedded case)", dir.join("state.csv").display()),
            &st.case_toml,
        )?;
        let run_json = dir.join("run.json");
        let mut opts: ShearOptions = serde_json::from_str(
            &std::fs::read_to_string(&run_json)
                .with_context(|| format!("cannot read {}", run_json.display()))?,
        )
        .with_context(|| format!("{}: not a run description", run_json.display()))?;
        if let Some(t) = threads {
            opts.threads = t;
        }
        if let Some(d) = duration {
            opts.duration_s = d;
        }
        let cp = checkpoint::read(&dir.join("checkpoint.bin"))?;
        let cell = Cell::of(&case)?;
        let cfg = cell_config(
            &case,
            &cell,
            laws_with_volume(&case, opts.volume_m3)?,
            opts.threads,
        );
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
        output::write_atomic(&ts, kept.as_bytes())?;
        output::write_atomic(&run_json, serde_json::to_string_pretty(&opts)?.as_bytes())?;
        Ok(ShearRun {
            case,
            groups: st.groups,
            opts,
            dir: dir.to_path_buf(),
            sim,
            ts_text: kept,
        })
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
        writeln!(
            self.ts_text,
            "{:?},{:?},{:?},{:?},{:?},{contacts},{bridges},{:?},{:?}",
            self.sim.time(),
            to,
            ti,
            to - ti,
            full,
            ke,
            l
        )
        .expect("writing to a String cannot fail");
        Ok(())
    }

    fn snapshot(&self, k: u64) -> Result<()> {
        let d = self.dir.join("snapshots");
        std::fs::create_dir_all(&d)?;
        output::particles_csv(
            &d.join(format!("particles_{k:05}.csv")),
            &self.sim,
            &self.groups,
        )?;
        output::contacts_csv(&d.join(format!("contacts_{k:05}.csv")), &self.sim)?;
        output::particles_vtu(
            &d.join(format!("particles_{k:05}.vtu")),
            &self.sim,
            &self.groups,
        )
    }

    /// Total steps of the run.
    pub fn total_steps(&self) -> u64 {
        (self.opts.duration_s / self.case.dt).round() as u64
    }

    /// Run to the end (or until `stop_at_step`), writing the time series at the
    /// case's output interval, snapshots at the snapshot interval and a
    /// checkpoint at every snapshot and at the end. `progress(step, total)`
    /// is called at each output.
    pub fn run(
        &mut self,
        stop_at_step: Option<u64>,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<ShearSummary> {
        let start = Instant::now();
        let step0 = self.sim.step_count();
        let timings0 = self.sim.timings();
        let dt = self.case.dt;
        let every = ((self.case.spec.output.interval / dt).round() as u64).max(1);
        let snap_every = ((self.case.spec.output.snapshot_interval / dt).round() as u64).max(1);
        let total = self.total_steps();
        let end = stop_at_step.map(|s| s.min(total)).unwrap_or(total);
        let mut output_s = 0.0;
        while self.sim.step_count() < end {
            let s = self.sim.step_count();
            let next_out = ((s / every) + 1) * every;
            // Snapshot steps need not lie on the output grid.
            let next_snap = ((s / snap_every) + 1) * snap_every;
            let next = next_out.min(next_snap).min(end);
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
            if next.is_multiple_of(snap_every) || next == end {
                // The time series first: a checkpoint never runs ahead of it.
                self.write_timeseries()?;
                checkpoint::write(&self.dir.join("checkpoint.bin"), &self.sim.checkpoint())?;
            }
            output_s += t_out.elapsed().as_secs_f64();
            progress(self.sim.step_count(), total);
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
        output::write_atomic(
            &self.dir.join("summary.json"),
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        Ok(summary)
    }

    fn summary(
        &self,
        wall: f64,
        steps: u64,
        t0: wetcell_engine::StageTimings,
    ) -> Result<ShearSummary> {
        let ts = read_timeseries(&self.dir.join("timeseries.csv"))?;
        let half = ts.t.last().copied().unwrap_or(0.0) * 0.5;
        let idx: Vec<usize> = (0..ts.t.len()).filter(|&k| ts.t[k] > half).collect();
        let torque: Vec<f64> = idx.iter().map(|&k| ts.torque_full[k]).collect();
        let stages = self.sim.timings().shares_since(&t0, None);
        let count = |g: Group| self.groups.iter().filter(|&&x| x == g).count();
        Ok(ShearSummary {
            code: native_name(),
            code_version: format!("wetcell native engine {}", env!("CARGO_PKG_VERSION")),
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
            torque_mean_nm: if torque.is_empty() {
                f64::NAN
            } else {
                stats::mean(&torque)
            },
            torque_se_nm: stats::block_standard_error(&torque),
            samples: torque.len(),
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
        })
    }
}

/// A torque time series as read back from `timeseries.csv`.
#[derive(Clone, Debug, Default)]
pub struct TimeSeries {
    /// Times, s.
    pub t: Vec<f64>,
    /// Torque of the outer group on the material, N m.
    pub torque_outer: Vec<f64>,
    /// Torque of the inner group on the material, N m.
    pub torque_inner: Vec<f64>,
    /// Full-cell torque (eq. 8), N m.
    pub torque_full: Vec<f64>,
    /// Contacts.
    pub contacts: Vec<f64>,
    /// Formed bridges.
    pub bridges: Vec<f64>,
    /// Angular momentum of the mobile particles, kg m^2/s.
    pub angular_momentum: Vec<f64>,
}

/// Read a time series; errors name the file and line.
pub fn read_timeseries(path: &Path) -> Result<TimeSeries> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut ts = TimeSeries::default();
    for (k, line) in text.lines().enumerate() {
        if k == 0 {
            if line != TIMESERIES_HEADER {
                bail!(
                    "{}:1: expected the header `{TIMESERIES_HEADER}`",
                    path.display()
                );
            }
            continue;
        }
        let v: Vec<f64> = line
            .split(',')
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{}:{}: not a row of numbers", path.display(), k + 1))?;
        if v.len() != 9 {
            bail!(
                "{}:{}: expected 9 columns, found {}",
                path.display(),
                k + 1,
                v.len()
            );
        }
        ts.t.push(v[0]);
        ts.torque_outer.push(v[1]);
        ts.torque_inner.push(v[2]);
        ts.torque_full.push(v[4]);
        ts.contacts.push(v[5]);
        ts.bridges.push(v[6]);
        ts.angular_momentum.push(v[8]);
    }
    Ok(ts)
}

/// The engine-level job of a shear run for any code: the state's particles
/// (inner group fixed, outer group rotating), the case's laws with the
/// bridge volume, torque groups `outer` and `inner`, no backing walls (the
/// external codes have none; the particle walls hold the material).
pub fn crosscode_job(
    case: &Case,
    st: &State,
    volume: f64,
    duration: f64,
) -> Result<wetcell_adapters::Job> {
    let cell = Cell::of(case)?;
    let sim_particles: Vec<ParticleInit> = st
        .particles
        .iter()
        .zip(&st.groups)
        .map(|(p, g)| {
            let mut p = p.clone();
            p.motion = match g {
                Group::Inner => Motion::Fixed,
                Group::Outer => Motion::Prescribed {
                    velocity: DVec3::ZERO,
                    omega_z: cell.omega,
                },
                _ => p.motion,
            };
            p
        })
        .collect();
    let mut cfg = cell_config(case, &cell, laws_with_volume(case, volume)?, 1);
    cfg.walls.clear();
    // The box of every code: the cell with a margin of 10 largest diameters;
    // particles that slip through the wall layer and leave it are lost.
    let margin = 10.0 * case.d_max;
    let r = cell.spec.outer_radius + cell.spec.wall_thickness + margin;
    cfg.bounds = Some((
        DVec3::new(-r, -r, -cell.spec.wall_thickness - margin),
        DVec3::new(r, r, cell.spec.fill_height + margin + 2.0 * case.d_max),
    ));
    let members = |want: Group| -> Vec<usize> {
        (0..st.groups.len())
            .filter(|&i| st.groups[i] == want)
            .collect()
    };
    Ok(wetcell_adapters::Job {
        name: format!("{} {} nl", case.spec.name, volume * 1e12),
        config: cfg,
        particles: sim_particles,
        steps: (duration / case.dt).round() as u64,
        every: ((case.spec.output.interval / case.dt).round() as u64).max(1),
        trajectory: false,
        torque_groups: vec![
            ("outer".into(), members(Group::Outer)),
            ("inner".into(), members(Group::Inner)),
        ],
        momentum_group: members(Group::Mobile),
        snapshot_every: ((case.spec.output.snapshot_interval / case.dt).round() as u64).max(1),
    })
}

/// The job with YADE's laws, for a native/YADE comparison: YADE clips the
/// normal force at zero and has, of the liquid bridges, only its
/// Willett_analytic law (`law = "willett_yade"`), so the normal law is
/// clipped and an easo or Willett bridge becomes YADE's law with the same
/// surface tension, contact angle and volume. Everything else is unchanged.
pub fn yade_parity(job: &wetcell_adapters::Job) -> wetcell_adapters::Job {
    let mut j = job.clone();
    let laws = &mut j.config.laws;
    laws.normal.clip_at_zero = true;
    let min_radius = job
        .particles
        .iter()
        .map(|p| p.radius)
        .fold(f64::INFINITY, f64::min);
    let yade = |surface_tension, contact_angle, volume| {
        BridgeLaw::WillettYade(wetcell_engine::WillettYadeLaw {
            surface_tension,
            contact_angle,
            volume,
            min_radius,
        })
    };
    laws.bridge = match laws.bridge {
        BridgeLaw::Easo(e) => yade(e.surface_tension, e.contact_angle, e.volume),
        BridgeLaw::Willett(w) => yade(w.surface_tension, w.contact_angle, w.volume),
        b => b,
    };
    j.name = format!("{} (yade laws)", job.name);
    j
}

/// Mean full-cell torque (eq. 8, torque of the walls on the material) over
/// the second half of a torque table with groups `outer` and `inner`, and
/// its block-averaged standard error, N m.
pub fn full_torque_stats(table: &wetcell_adapters::TorqueTable, sector: f64) -> (f64, f64, usize) {
    let f = 2.0 * std::f64::consts::PI / sector;
    let half = table.t.last().copied().unwrap_or(0.0) * 0.5;
    let v: Vec<f64> = table
        .t
        .iter()
        .zip(&table.values)
        .filter(|(t, _)| **t > half)
        .map(|(_, row)| f * (-row[0] + row[1]))
        .collect();
    (stats::mean(&v), stats::block_standard_error(&v), v.len())
}
