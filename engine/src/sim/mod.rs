//! The simulation: persistent state, scratch buffers, and one time step as a
//! sequence of named stages.
//!
//! A step (velocity Verlet, as LIGGGHTS' `fix nve/sphere`):
//! 1. `integrate_first` (`integrate.rs`): `v += dt/2 a`, `w += dt/2 alpha`, `x += dt v` for
//!    free particles; prescribed particles move exactly; displacement since
//!    the last neighbour search is tracked.
//! 2. `neighbours` (`neighbours.rs`): when a particle moved more than half the skin, particles
//!    that left the periodic domain are wrapped (with their contact history)
//!    and the neighbour list is rebuilt.
//! 3. `pair_forces` (`pair_forces.rs`): every listed pair, in parallel over chunks of rows; each
//!    pair writes its force into a per-pair buffer, then every particle
//!    gathers its own row and the pairs it is second in, in a fixed order, so
//!    the result does not depend on the thread count (bit for bit).
//! 4. `wall_forces` (`wall_forces.rs`): contacts of free particles with geometric walls (planes,
//!    cylinders), in parallel over particles; between list builds only the
//!    particles that can reach a wall (see `wall_near`).
//! 5. `integrate_second` (`integrate.rs`): `v += dt/2 a`, `w += dt/2 alpha`; a non-finite or
//!    exploding state stops the run.
//!
//! Forces use the half-step velocities, as in LIGGGHTS. `Particles::force`
//! holds contact forces only; gravity enters as an acceleration of the free
//! particles.
//!
//! This file holds the persistent state (`Simulation`, `Config`,
//! `Checkpoint`) and the step; each stage is in its own file, the walls in
//! `walls.rs` and the stage timings in `timings.rs`.

use crate::domain::{Boundary, Transform};
use crate::laws::{ContactLaws, EasoCoefficients, PreparedBridge, TangentialTrial};
use crate::neighbour::{CellGrid, NeighbourList, SearchError, SearchInput, BRIDGE};
use crate::particles::{Motion, Particles};
use glam::DVec3;
use rayon::prelude::*;
use std::time::Instant;

mod integrate;
mod neighbours;
mod pair_forces;
mod timings;
mod wall_forces;
mod walls;

use pair_forces::PairScratch;
pub use timings::{Kernel, StageTimings};
pub use walls::Wall;

/// Particles per block of the parallel per-particle stages.
const BLOCK: usize = 512;

/// Everything the engine needs besides the particles.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Contact laws.
    pub laws: ContactLaws,
    /// Gravitational acceleration, m/s^2.
    pub gravity: DVec3,
    /// Time step, s.
    pub dt: f64,
    /// Periodicity.
    pub boundary: Boundary,
    /// Geometric walls (planes, cylinders about z); they act on free particles.
    pub walls: Vec<Wall>,
    /// Verlet skin, m.
    pub skin: f64,
    /// Skip pairs of two non-free (fixed or prescribed) particles.
    pub exclude_non_free_pairs: bool,
    /// Worker threads for the force and integration stages (>= 1).
    pub threads: usize,
    /// A free particle faster than this stops the run as exploding, m/s.
    pub max_speed: f64,
    /// The simulation box (lower and upper corner), m: a free particle found
    /// outside it at a neighbour list build is lost: it is fixed where it is
    /// and counted (as LIGGGHTS deletes atoms that leave its box).
    pub bounds: Option<(DVec3, DVec3)>,
}

/// The second body of a contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Partner {
    /// A particle (index), through an image transform.
    Particle {
        /// Particle index.
        j: u32,
        /// Image transform index.
        image: u8,
    },
    /// A geometric wall (index into `Config::walls`).
    Wall(u16),
}

/// One interaction as evaluated in a force stage, in the frame of particle `i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactRecord {
    /// First particle index.
    pub i: u32,
    /// Second body.
    pub partner: Partner,
    /// Unit normal from the first to the second body.
    pub normal: DVec3,
    /// Overlap, m (negative: the surface gap of a liquid bridge).
    pub overlap: f64,
    /// Contact point, m.
    pub point: DVec3,
    /// Branch vector from the first centre to the second (image) centre, m.
    pub branch: DVec3,
    /// Normal spring-dashpot force, N (repulsive positive).
    pub normal_force: f64,
    /// Liquid bridge force, N (attractive positive).
    pub bridge_force: f64,
    /// Tangential force on the first body, N.
    pub tangential_force: DVec3,
    /// Total force on the first body, N.
    pub force: DVec3,
    /// A liquid bridge is formed.
    pub bridge: bool,
    /// The tangential force is at the Coulomb limit.
    pub sliding: bool,
}

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// Non-finite or exploding state.
    #[error("unstable state at step {step} (t = {time:.6e} s): {reason}; particle ids {ids:?}")]
    Unstable {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// What was seen.
        reason: String,
        /// Ids of the offending particles (at most 16).
        ids: Vec<u64>,
    },
    /// Neighbour search failure.
    #[error(transparent)]
    Search(#[from] SearchError),
    /// Bad configuration.
    #[error("invalid engine configuration: {0}")]
    Config(String),
}

/// The complete state of a run at a step boundary (see
/// [`Simulation::checkpoint`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// Steps done.
    pub step: u64,
    /// Particles, with the forces of the last evaluation.
    pub particles: Particles,
    /// Neighbour list with the pair history.
    pub list: NeighbourList,
    /// Positions at the last list build, m.
    pub pos_at_build: Vec<DVec3>,
    /// Tangential springs of wall contacts, m.
    pub wall_spring: Vec<DVec3>,
    /// State bits of wall contacts.
    pub wall_flags: Vec<u8>,
    /// A list rebuild is due before the next force evaluation.
    pub rebuild_due: bool,
    /// Range beyond contact that the list was built with, m.
    pub list_extra: f64,
}

/// A DEM simulation.
pub struct Simulation {
    cfg: Config,
    images: Vec<Transform>,
    /// The particles.
    pub particles: Particles,
    list: NeighbourList,
    spare: NeighbourList,
    grid: CellGrid,
    pos_at_build: Vec<DVec3>,
    wrap: Vec<u8>,
    wall_spring: Vec<DVec3>,
    wall_flags: Vec<u8>,
    /// Particles that can reach a wall before the next list build, ascending.
    ///
    /// A particle whose distance `h` from every wall at the last list build
    /// was at least `r + range + skin` (`range`: the bridge's rupture
    /// distance) is still farther than `r + range` from it: it moves less
    /// than half the skin before the next build, and `h` changes by at most
    /// the displacement (planes and cylinders). For such a particle the wall
    /// stage only zeroes a spring and a bridge flag; once that has been done
    /// after a build, leaving the particle out changes nothing. So the stage
    /// visits every particle on the step after a build (`wall_visit_all`)
    /// and only these until the next.
    wall_near: Vec<u32>,
    /// Whether the next wall stage visits every particle.
    wall_visit_all: bool,
    row_splits: Vec<usize>,
    scratch: PairScratch,
    pool: std::sync::Arc<rayon::ThreadPool>,
    record: bool,
    records: Vec<ContactRecord>,
    step: u64,
    time: f64,
    timings: StageTimings,
    rebuild_due: bool,
    list_extra: f64,
    lost: usize,
    /// The bridge law with its constants evaluated (from `cfg.laws`).
    bridge: PreparedBridge,
    /// Easo coefficients of each particle's radius (empty for other laws).
    easo: Vec<EasoCoefficients>,
}

impl Simulation {
    /// Set up a simulation and evaluate the initial forces (without advancing
    /// any contact history).
    pub fn new(cfg: Config, particles: Particles) -> Result<Simulation, EngineError> {
        if cfg.dt <= 0.0 || !cfg.dt.is_finite() {
            return Err(EngineError::Config(format!(
                "time step must be positive, got {}",
                cfg.dt
            )));
        }
        if cfg.threads == 0 {
            return Err(EngineError::Config("threads must be at least 1".into()));
        }
        if cfg.walls.len() > u16::MAX as usize {
            return Err(EngineError::Config("too many walls".into()));
        }
        for w in &cfg.walls {
            if let Wall::Plane { normal, .. } = w {
                if (normal.length() - 1.0).abs() > 1e-9 {
                    return Err(EngineError::Config(format!(
                        "plane normal {normal} is not a unit vector"
                    )));
                }
            }
        }
        let pool = std::sync::Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(cfg.threads)
                .build()
                .map_err(|e| EngineError::Config(format!("thread pool: {e}")))?,
        );
        let n = particles.len();
        let np = cfg.walls.len();
        let images = cfg.boundary.images();
        let mut sim = Simulation {
            images,
            pos_at_build: particles.pos.clone(),
            wrap: vec![0; n],
            wall_spring: vec![DVec3::ZERO; n * np],
            wall_flags: vec![0; n * np],
            wall_near: Vec::new(),
            wall_visit_all: true,
            particles,
            list: NeighbourList::default(),
            spare: NeighbourList::default(),
            grid: CellGrid::default(),
            row_splits: vec![0, n],
            scratch: PairScratch::default(),
            pool,
            record: false,
            records: Vec::new(),
            step: 0,
            time: 0.0,
            timings: StageTimings::default(),
            rebuild_due: true,
            list_extra: 0.0,
            lost: 0,
            bridge: PreparedBridge::new(cfg.laws.bridge),
            easo: Vec::new(),
            cfg,
        };
        sim.prepare_laws();
        sim.pool_install(|s| {
            s.neighbours()?;
            s.forces(0.0);
            Ok::<(), EngineError>(())
        })?;
        Ok(sim)
    }

    fn pool_install<R: Send>(&mut self, f: impl FnOnce(&mut Simulation) -> R + Send) -> R {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| f(self))
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// Replace the contact laws (for example to switch liquid bridges on
    /// after a dry preparation). A larger interaction range takes effect at
    /// once: the neighbour list is rebuilt before the next force evaluation.
    pub fn set_laws(&mut self, laws: ContactLaws) {
        if laws.bridge.rupture_distance() + self.cfg.skin > self.list_extra {
            self.rebuild_due = true;
        }
        self.cfg.laws = laws;
        self.prepare_laws();
        self.find_wall_near();
    }

    /// Evaluate the constants of the bridge law (and easo's coefficients for
    /// each particle's radius; radii do not change during a run).
    fn prepare_laws(&mut self) {
        self.bridge = PreparedBridge::new(self.cfg.laws.bridge);
        self.easo.clear();
        if let crate::laws::BridgeLaw::Easo(e) = self.cfg.laws.bridge {
            self.easo
                .extend(self.particles.radius.iter().map(|&r| e.coefficients(r)));
        }
    }

    /// Current step number.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Accumulated stage timings.
    pub fn timings(&self) -> StageTimings {
        self.timings
    }

    /// CPU time used so far by the simulation's worker threads, s: the sum
    /// of each pool thread's `CLOCK_THREAD_CPUTIME_ID`. The steps run on
    /// these threads, so this is the run's cost in core seconds whatever
    /// else shares the cores (wall time is not: a run beside others at a
    /// lower priority waits). None where a thread's clock cannot be read.
    pub fn cpu_seconds(&self) -> Option<f64> {
        self.pool
            .broadcast(|_| thread_cpu_seconds())
            .into_iter()
            .sum()
    }

    /// The current neighbour list (with contact history).
    pub fn neighbour_list(&self) -> &NeighbourList {
        &self.list
    }

    /// The image transforms of the boundary.
    pub fn images(&self) -> &[Transform] {
        &self.images
    }

    /// Record every interaction in the force stages from now on (until
    /// switched off); read them with [`Simulation::contact_records`].
    pub fn set_recording(&mut self, on: bool) {
        self.record = on;
        if !on {
            self.records.clear();
        }
    }

    /// The interactions of the last force evaluation, if recording: pairs in
    /// row order, then wall contacts by particle.
    pub fn contact_records(&self) -> &[ContactRecord] {
        &self.records
    }

    /// Advance `n` steps.
    pub fn run(&mut self, n: u64) -> Result<(), EngineError> {
        self.pool_install(|s| {
            for _ in 0..n {
                s.step_inner()?;
            }
            Ok(())
        })
    }

    /// Run one stage of a step on its own, in the thread pool: for
    /// benchmarks and profiles (`engine/benches/kernels.rs`). Each does what
    /// its stage of [`Simulation::step`] does (`Neighbours` rebuilds the list
    /// whether due or not; `Forces` evaluates pair and wall forces and
    /// advances the contact history by one step); the step counter is not
    /// advanced.
    pub fn kernel(&mut self, k: Kernel) -> Result<(), EngineError> {
        self.pool_install(|s| match k {
            Kernel::IntegrateFirst => {
                s.integrate_first();
                Ok(())
            }
            Kernel::Neighbours => s.neighbours(),
            Kernel::Forces => {
                s.forces(s.cfg.dt);
                Ok(())
            }
            Kernel::IntegrateSecond => s.integrate_second(),
        })
    }

    /// Advance one step.
    pub fn step(&mut self) -> Result<(), EngineError> {
        self.run(1)
    }

    fn step_inner(&mut self) -> Result<(), EngineError> {
        let t0 = Instant::now();
        self.integrate_first();
        let t1 = Instant::now();
        self.timings.integrate_first += t1 - t0;
        if self.rebuild_due {
            self.neighbours()?;
        }
        let t2 = Instant::now();
        self.timings.neighbours += t2 - t1;
        self.forces(self.cfg.dt);
        let t3 = Instant::now();
        self.step += 1;
        self.time = self.step as f64 * self.cfg.dt;
        let r = self.integrate_second();
        self.timings.integrate_second += t3.elapsed();
        r
    }

    /// Everything needed to continue this run bit for bit.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            step: self.step,
            particles: self.particles.clone(),
            list: self.list.clone(),
            pos_at_build: self.pos_at_build.clone(),
            wall_spring: self.wall_spring.clone(),
            wall_flags: self.wall_flags.clone(),
            rebuild_due: self.rebuild_due,
            list_extra: self.list_extra,
        }
    }

    /// Continue from a checkpoint. With the configuration of the run that
    /// wrote it, the continued run is bit-identical to the uninterrupted one;
    /// with other laws (say another bridge volume) it branches from it.
    pub fn restore(cfg: Config, cp: Checkpoint) -> Result<Simulation, EngineError> {
        let n = cp.particles.len();
        let nw = cfg.walls.len();
        if cp.pos_at_build.len() != n
            || cp.wall_spring.len() != n * nw
            || cp.wall_flags.len() != n * nw
        {
            return Err(EngineError::Config(format!(
                "checkpoint of {n} particles does not fit a configuration with {nw} walls"
            )));
        }
        if cp.list.offsets.len() != n + 1 {
            return Err(EngineError::Config(
                "checkpoint neighbour list does not fit its particles".into(),
            ));
        }
        let pool = std::sync::Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(cfg.threads.max(1))
                .build()
                .map_err(|e| EngineError::Config(format!("thread pool: {e}")))?,
        );
        // A wider interaction range than the list was built for needs a rebuild.
        let rebuild_due =
            cp.rebuild_due || cfg.laws.bridge.rupture_distance() + cfg.skin > cp.list_extra;
        let mut sim = Simulation {
            images: cfg.boundary.images(),
            particles: cp.particles,
            list: cp.list,
            spare: NeighbourList::default(),
            grid: CellGrid::default(),
            pos_at_build: cp.pos_at_build,
            wrap: vec![0; n],
            wall_spring: cp.wall_spring,
            wall_flags: cp.wall_flags,
            wall_near: Vec::new(),
            wall_visit_all: true,
            row_splits: Vec::new(),
            scratch: PairScratch::default(),
            pool,
            record: false,
            records: Vec::new(),
            step: cp.step,
            time: cp.step as f64 * cfg.dt,
            timings: StageTimings::default(),
            rebuild_due,
            list_extra: cp.list_extra,
            lost: 0,
            bridge: PreparedBridge::new(cfg.laws.bridge),
            easo: Vec::new(),
            cfg,
        };
        sim.prepare_laws();
        sim.balance_chunks();
        sim.find_wall_near();
        Ok(sim)
    }

    /// Change how particle `i` moves (for example to set wall particles
    /// rotating); velocity and spin follow a prescribed or fixed motion at once.
    pub fn set_motion(&mut self, i: usize, motion: Motion) {
        self.particles.set_motion(i, motion);
    }

    /// Number of free particles lost through the box (see [`Config::bounds`]).
    pub fn lost(&self) -> usize {
        self.lost
    }

    /// Number of listed pairs in contact (overlap > 0) and of formed liquid
    /// bridges (in contact or stretched), including wall contacts.
    pub fn contact_counts(&self) -> (usize, usize) {
        let p = &self.particles;
        let mut contacts = 0;
        let mut bridges = 0;
        for i in 0..p.len() {
            for k in self.list.row(i) {
                let j = self.list.j[k] as usize;
                let xj = self.images[self.list.image[k] as usize].apply(p.pos[j]);
                let rs = p.radius[i] + p.radius[j];
                if (xj - p.pos[i]).length_squared() < rs * rs {
                    contacts += 1;
                }
                if self.list.flags[k] & BRIDGE != 0 {
                    bridges += 1;
                }
            }
            for (w, wall) in self.cfg.walls.iter().enumerate() {
                if p.motion[i].is_free() && wall.distance(p.pos[i]).0 < p.radius[i] {
                    contacts += 1;
                }
                if self.wall_flags[i * self.cfg.walls.len() + w] & BRIDGE != 0 {
                    bridges += 1;
                }
            }
        }
        (contacts, bridges)
    }

    /// Elastic energy stored in the normal and tangential springs of the
    /// current contacts, J (from the last force evaluation's geometry).
    pub fn elastic_energy(&self) -> f64 {
        let p = &self.particles;
        let laws = &self.cfg.laws;
        let mut e = 0.0;
        for i in 0..p.len() {
            for k in self.list.row(i) {
                let j = self.list.j[k] as usize;
                let xj = self.images[self.list.image[k] as usize].apply(p.pos[j]);
                let delta = p.radius[i] + p.radius[j] - (xj - p.pos[i]).length();
                e += laws.normal.energy(delta) + laws.tangential.energy(self.list.spring[k]);
            }
            for (w, wall) in self.cfg.walls.iter().enumerate() {
                if !p.motion[i].is_free() {
                    continue;
                }
                let delta = p.radius[i] - wall.distance(p.pos[i]).0;
                e += laws.normal.energy(delta)
                    + laws
                        .tangential
                        .energy(self.wall_spring[i * self.cfg.walls.len() + w]);
            }
        }
        e
    }
}

/// The calling thread's CPU time, s (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`).
fn thread_cpu_seconds() -> Option<f64> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec for the call.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then_some(ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::{
        BridgeLaw, BridgeRadius, CoulombLimit, NormalLaw, TangentialLaw, WillettLaw,
    };
    use crate::particles::ParticleInit;

    /// Wet spheres in a cylinder on a floor, thrown up and down so that some
    /// leave the walls' reach, come back, form and rupture wall bridges.
    fn wet_cup() -> Simulation {
        let mut inits = Vec::new();
        let mut h: u64 = 99;
        let mut rnd = || {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            (h >> 11) as f64 / (1u64 << 53) as f64
        };
        for k in 0..4 {
            for j in 0..9 {
                for i in 0..9 {
                    let (x, y) = (-0.0096 + 0.0024 * i as f64, -0.0096 + 0.0024 * j as f64);
                    if x * x + y * y > 0.0105f64.powi(2) {
                        continue;
                    }
                    inits.push(ParticleInit {
                        id: inits.len() as u64,
                        radius: 1.0e-3,
                        density: 2000.0,
                        position: DVec3::new(x, y, 1.05e-3 + 0.0024 * k as f64),
                        velocity: DVec3::new(rnd() - 0.5, rnd() - 0.5, 2.0 * rnd() - 1.0) * 0.08,
                        spin: DVec3::ZERO,
                        motion: Motion::Free,
                    });
                }
            }
        }
        let cfg = Config {
            laws: ContactLaws {
                normal: NormalLaw {
                    stiffness: 120.0,
                    damping: 0.5e-3,
                    clip_at_zero: false,
                },
                tangential: TangentialLaw {
                    stiffness: 34.29,
                    damping: 0.5e-3,
                    friction: 0.3,
                    limit: CoulombLimit::Total,
                    normal_in_limit: Default::default(),
                    velocity_lever: Default::default(),
                    wall_torque_lever: Default::default(),
                },
                bridge: BridgeLaw::Willett(WillettLaw {
                    surface_tension: 0.02,
                    contact_angle: 20f64.to_radians(),
                    volume: 14e-12,
                    radius: BridgeRadius::Harmonic,
                }),
            },
            gravity: DVec3::new(0.0, 0.0, -9.81),
            dt: 1.35e-5,
            boundary: Boundary::Open,
            walls: vec![
                Wall::plane(DVec3::ZERO, DVec3::Z),
                Wall::Cylinder {
                    radius: 0.0125,
                    inside: true,
                },
            ],
            skin: 1.5e-4,
            exclude_non_free_pairs: false,
            threads: 1,
            max_speed: 20.0,
            bounds: None,
        };
        Simulation::new(cfg, Particles::from_inits(&inits)).unwrap()
    }

    /// The workers' CPU time counts the steps (it grows) and nothing more
    /// than one busy thread can use (at most the wall time of the steps,
    /// plus a clock tick).
    #[test]
    fn cpu_seconds_count_the_work_of_the_pool_threads() {
        let mut sim = wet_cup();
        let c0 = sim.cpu_seconds().expect("a thread clock on Linux");
        let t0 = std::time::Instant::now();
        for _ in 0..400 {
            sim.step().unwrap();
        }
        let wall = t0.elapsed().as_secs_f64();
        let c1 = sim.cpu_seconds().unwrap();
        assert!(c1 > c0, "{c0} -> {c1}");
        assert!(c1 - c0 <= wall + 0.01, "{} s of CPU in {wall} s", c1 - c0);
    }

    fn bits(sim: &Simulation) -> Vec<u64> {
        let p = &sim.particles;
        let mut v = Vec::new();
        for i in 0..p.len() {
            for x in [p.pos[i], p.vel[i], p.spin[i], p.force[i], p.torque[i]] {
                v.extend(x.to_array().iter().map(|f| f.to_bits()));
            }
        }
        for s in &sim.wall_spring {
            v.extend(s.to_array().iter().map(|f| f.to_bits()));
        }
        v.extend(sim.wall_flags.iter().map(|&f| f as u64));
        v
    }

    /// The wall stage visiting only the particles near a wall between list
    /// builds gives the bits of visiting every particle on every step.
    #[test]
    fn wall_stage_on_near_particles_gives_the_bits_of_all() {
        let mut all = wet_cup();
        let mut near = wet_cup();
        let n = near.particles.len();
        let (mut visited_fewer, mut wall_bridges, mut ruptures) = (false, 0usize, 0usize);
        for _ in 0..4000 {
            all.wall_visit_all = true;
            all.step().unwrap();
            near.step().unwrap();
            visited_fewer |= !near.wall_visit_all && near.wall_near.len() < n;
            let bridged = near.wall_flags.iter().filter(|&&f| f & BRIDGE != 0).count();
            ruptures += wall_bridges.saturating_sub(bridged);
            wall_bridges = bridged;
        }
        assert!(
            visited_fewer,
            "some particles must be out of the walls' reach"
        );
        assert!(near.timings().rebuilds > 3, "several list builds");
        assert!(
            wall_bridges > 0 && ruptures > 0,
            "wall bridges formed ({wall_bridges}) and ruptured ({ruptures})"
        );
        assert_eq!(bits(&all), bits(&near));
    }
}
