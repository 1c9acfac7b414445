//! Preparation: the wall mould, the mobile particles inserted and settled
//! under gravity into the packing every shear run starts from, with the
//! estimate of its memory and wall time.

use super::*;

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

/// Memory of the engine per particle, bytes: 1.8 KiB measured (smoke
/// preparation, peak resident size against the mould's particle count:
/// 13.9 MB at 1,234 and 20.0 MB at 4,616 particles), doubled for the
/// neighbour lists of denser packings.
pub const BYTES_PER_PARTICLE: f64 = 4096.0;
/// Memory of the program without particles, bytes (12 MB measured).
pub const BASE_BYTES: f64 = 16.0 * 1024.0 * 1024.0;
/// Particle-steps per second and thread assumed by the time estimate
/// (measured on the smoke and paper cells: 4e6 to 7e6).
pub const PARTICLE_STEPS_PER_S: f64 = 5e6;

/// What a preparation will need, estimated before it starts.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// Particles of the wall mould.
    pub mould: usize,
    /// Mobile particles.
    pub mobile: usize,
    /// Peak memory, bytes.
    pub memory_bytes: f64,
    /// Particle-steps of the relaxations (1 s of the mould, 1.5 s of the
    /// bed: typical lengths; each stops when settled).
    pub particle_steps: f64,
}

impl Estimate {
    /// The particle counts `prepare` will use, and what they cost.
    pub fn of_preparation(case: &Case) -> Result<Estimate> {
        let cell = Cell::of(case)?;
        let c = &cell.spec;
        let vbar = mean_volume(&case.spec.particles.size);
        let t = c.wall_thickness;
        let wall_top = c.fill_height + 2.0 * case.d_max;
        let mould_volume = 0.5
            * cell.sector
            * ((c.outer_radius + t).powi(2) - (c.inner_radius - t).powi(2))
            * (wall_top + t);
        let mould = 0.6 * mould_volume / vbar;
        let mobile = c.insert_packing_fraction * cell.area() * c.insert_layer_height / vbar;
        let steps = |s: f64| s / case.dt;
        Ok(Estimate {
            mould: mould.ceil().min(usize::MAX as f64) as usize,
            mobile: mobile.round().min(usize::MAX as f64) as usize,
            memory_bytes: BASE_BYTES + BYTES_PER_PARTICLE * mould.max(2.0 * mobile),
            particle_steps: mould * steps(1.0) + 2.0 * mobile * steps(1.5),
        })
    }

    /// One line for the user: counts, memory, time.
    pub fn line(&self, threads: usize) -> String {
        format!(
            "estimate: {} particles in the wall mould, {} mobile; about {:.0} MiB of memory; about {:.0} s of wall time on {threads} thread(s) (at {:.0e} particle-steps/s per thread)",
            self.mould,
            self.mobile,
            self.memory_bytes / 1048576.0,
            self.particle_steps / (PARTICLE_STEPS_PER_S * threads.max(1) as f64),
            PARTICLE_STEPS_PER_S
        )
    }

    /// Refuse, with the estimate, when the memory exceeds what the machine
    /// has available (`MemAvailable` of /proc/meminfo; no check where it
    /// cannot be read).
    pub fn check_memory(&self) -> Result<()> {
        if let Some(avail) = available_memory() {
            if self.memory_bytes > avail {
                bail!(
                    "this preparation needs about {:.1} GiB ({} mould and {} mobile particles at {} bytes each), but the machine has {:.1} GiB available: use a smaller cell (geometry.outer_radius, fill_height, sector_angle_deg) or larger particles",
                    self.memory_bytes / 1073741824.0,
                    self.mould,
                    self.mobile,
                    BYTES_PER_PARTICLE,
                    avail / 1073741824.0
                );
            }
        }
        Ok(())
    }
}

/// Available memory, bytes (Linux: `MemAvailable` of /proc/meminfo).
pub fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Prepare a settled packing: relax a mould, cut the wall layers, insert the
/// mobile particles and let them settle. `progress(stage, simulated time,
/// kinetic/elastic)` is called every 0.01 s of simulated time.
/// Refused up front, with the estimate, when it needs more memory than the
/// machine has.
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
    let t = c.wall_thickness;
    let mut rng = ChaCha8Rng::seed_from_u64(case.spec.run.seed);
    let laws = case.laws();
    let mut settle_laws = dry(laws);
    settle_laws.normal.damping *= SETTLE_DAMPING_FACTOR;

    let estimate = Estimate::of_preparation(case)?;
    estimate.check_memory()?;
    // 1. The mould: R_i - t .. R_o + t, from z = -t up to the wall top.
    let wall_top = c.fill_height + 2.0 * case.d_max;
    let n_mould = estimate.mould;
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
    let n_mobile = estimate.mobile;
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
