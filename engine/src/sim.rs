//! The simulation: persistent state, scratch buffers, and one time step as a
//! sequence of named stages.
//!
//! A step (velocity Verlet, as LIGGGHTS' `fix nve/sphere`):
//! 1. `integrate_first`: `v += dt/2 a`, `w += dt/2 alpha`, `x += dt v` for
//!    free particles; prescribed particles move exactly; displacement since
//!    the last neighbour search is tracked.
//! 2. `neighbours`: when a particle moved more than half the skin, particles
//!    that left the periodic domain are wrapped (with their contact history)
//!    and the neighbour list is rebuilt.
//! 3. `pair_forces`: every listed pair, in parallel over chunks of rows; each
//!    pair writes its force into a per-pair buffer, then every particle
//!    gathers its own row and the pairs it is second in, in a fixed order, so
//!    the result does not depend on the thread count (bit for bit).
//! 4. `wall_forces`: contacts of free particles with geometric walls (planes,
//!    cylinders), in parallel over particles; between list builds only the
//!    particles that can reach a wall (see `wall_near`).
//! 5. `integrate_second`: `v += dt/2 a`, `w += dt/2 alpha`; a non-finite or
//!    exploding state stops the run.
//!
//! Forces use the half-step velocities, as in LIGGGHTS. `Particles::force`
//! holds contact forces only; gravity enters as an acceleration of the free
//! particles.

use crate::domain::{Boundary, Transform};
use crate::laws::{ContactLaws, EasoCoefficients, PreparedBridge, TangentialTrial};
use crate::neighbour::{CellGrid, NeighbourList, SearchError, SearchInput, BRIDGE};
use crate::particles::{Motion, Particles};
use glam::DVec3;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Particles per block of the parallel per-particle stages.
const BLOCK: usize = 512;

/// A rigid geometric wall. Walls act on free particles only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Wall {
    /// A flat wall: the half space `(x - point) . normal >= 0` is the inside.
    Plane {
        /// A point on the plane, m.
        point: DVec3,
        /// Unit normal pointing into the domain.
        normal: DVec3,
    },
    /// A cylinder of radius `radius` (m) about the z axis; the domain is inside
    /// it (`inside = true`, distance `radius - rho`) or outside it.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Whether the domain is inside the cylinder.
        inside: bool,
    },
}

impl Wall {
    /// A flat wall through `point` with unit `normal` into the domain.
    pub fn plane(point: DVec3, normal: DVec3) -> Wall {
        Wall::Plane { point, normal }
    }

    /// Distance (m) of a point from the wall (positive inside the domain) and
    /// the unit normal into the domain there.
    #[inline(always)]
    pub fn distance(&self, x: DVec3) -> (f64, DVec3) {
        match *self {
            Wall::Plane { point, normal } => ((x - point).dot(normal), normal),
            Wall::Cylinder { radius, inside } => {
                let rho = (x.x * x.x + x.y * x.y).sqrt();
                let radial = if rho > 0.0 {
                    DVec3::new(x.x / rho, x.y / rho, 0.0)
                } else {
                    DVec3::X
                };
                if inside {
                    (radius - rho, -radial)
                } else {
                    (rho - radius, radial)
                }
            }
        }
    }
}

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

/// Wall-clock time spent in each stage, accumulated over steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimings {
    /// First half kick and drift.
    pub integrate_first: Duration,
    /// Wrapping and neighbour list rebuilds.
    pub neighbours: Duration,
    /// Pair forces.
    pub pair_forces: Duration,
    /// Plane wall forces.
    pub wall_forces: Duration,
    /// Second half kick and stability check.
    pub integrate_second: Duration,
    /// Number of neighbour list builds.
    pub rebuilds: u64,
}

impl StageTimings {
    /// Stage names and durations, in step order.
    pub fn stages(&self) -> [(&'static str, Duration); 5] {
        [
            ("integrate_first", self.integrate_first),
            ("neighbours", self.neighbours),
            ("pair_forces", self.pair_forces),
            ("wall_forces", self.wall_forces),
            ("integrate_second", self.integrate_second),
        ]
    }

    /// Sum of all stages.
    pub fn total(&self) -> Duration {
        self.stages().iter().map(|s| s.1).sum()
    }

    /// Seconds spent in each stage since `before`, in step order.
    pub fn seconds_since(&self, before: &StageTimings) -> Vec<(String, f64)> {
        before
            .stages()
            .iter()
            .zip(self.stages().iter())
            .map(|(b, a)| (a.0.to_string(), (a.1 - b.1).as_secs_f64()))
            .collect()
    }

    /// Share of each stage in the time spent since `before`, divided by
    /// `wall` seconds (the stages' own total when `wall` is `None`).
    pub fn shares_since(&self, before: &StageTimings, wall: Option<f64>) -> Vec<(String, f64)> {
        let span = wall
            .unwrap_or_else(|| (self.total() - before.total()).as_secs_f64())
            .max(1e-12);
        before
            .stages()
            .iter()
            .zip(self.stages().iter())
            .map(|(b, a)| (a.0.to_string(), (a.1 - b.1).as_secs_f64() / span))
            .collect()
    }
}

/// A stage of the step, for [`Simulation::kernel`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// First half kick and drift.
    IntegrateFirst,
    /// Wrapping and a neighbour-list rebuild (history merged).
    Neighbours,
    /// Pair and wall forces.
    Forces,
    /// Second half kick and stability check.
    IntegrateSecond,
}

/// Scratch buffers of the pair stage, rebuilt every step.
#[derive(Default)]
struct PairScratch {
    /// Force on the first particle of each pair, N.
    pf: Vec<DVec3>,
    /// Torque on the second particle of each pair (first particle's frame), N m.
    ptj: Vec<DVec3>,
    /// Sum of the own row's pair forces per particle, N.
    row_f: Vec<DVec3>,
    /// Sum of the own row's pair torques per particle, N m.
    row_t: Vec<DVec3>,
    /// Records per chunk of rows.
    records: Vec<Vec<ContactRecord>>,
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

/// Geometry of one interaction, ready for the laws.
struct Geometry {
    n: DVec3,
    delta: f64,
    vrel: DVec3,
    /// Radius of the particle, m (the wall counts as flat).
    ri: f64,
}

struct Outcome {
    force: DVec3,
    ft: DVec3,
    f_n: f64,
    f_b: f64,
    sliding: bool,
}

/// The laws applied to one interaction (shared by pairs and walls).
#[inline(always)]
fn interact(
    laws: &ContactLaws,
    bridge: Option<&PreparedBridge>,
    k: &EasoCoefficients,
    g: &Geometry,
    spring: &mut DVec3,
    flags: &mut u8,
    dt_hist: f64,
) -> Outcome {
    if g.delta > 0.0 {
        let vn = g.vrel.dot(g.n);
        let f_n = laws.normal.force(g.delta, -vn);
        let (ft, sliding) = if laws.tangential.active() {
            let vt = g.vrel - vn * g.n;
            laws.tangential.force(spring, g.n, vt, f_n, dt_hist)
        } else {
            (DVec3::ZERO, false)
        };
        let f_b = match bridge {
            Some(b) => {
                *flags |= BRIDGE;
                b.force(g.ri, f64::INFINITY, 0.0, k, k)
            }
            None => 0.0,
        };
        Outcome {
            force: (f_b - f_n) * g.n + ft,
            ft,
            f_n,
            f_b,
            sliding,
        }
    } else {
        *spring = DVec3::ZERO;
        let f_b = match bridge {
            Some(b) if *flags & BRIDGE != 0 => {
                if -g.delta > b.rupture_gap(g.ri, f64::INFINITY) {
                    *flags &= !BRIDGE;
                    0.0
                } else {
                    b.force(g.ri, f64::INFINITY, -g.delta, k, k)
                }
            }
            _ => 0.0,
        };
        Outcome {
            force: f_b * g.n,
            ft: DVec3::ZERO,
            f_n: 0.0,
            f_b,
            sliding: false,
        }
    }
}

struct PairCtx<'a> {
    pos: &'a [DVec3],
    vel: &'a [DVec3],
    spin: &'a [DVec3],
    radius: &'a [f64],
    images: &'a [Transform],
    laws: &'a ContactLaws,
    bridge: Option<&'a PreparedBridge>,
    /// Easo coefficients per particle (empty for the other laws).
    easo: &'a [EasoCoefficients],
    dt_hist: f64,
}

/// Pair forces of rows `rows`. `spring`, `flags`, `pf` and `ptj` are the
/// slices of those rows' pairs (`first` is the index of their first pair).
/// Each pair writes the force on its first particle `pf` and the torque on its
/// second particle `ptj` (both in the first particle's frame); the sums over a
/// row go to `row_f`/`row_t` (slices of those rows). Nothing is scattered, so
/// chunks of rows can run on any thread without changing a bit.
#[allow(clippy::too_many_arguments)]
fn pair_rows(
    ctx: &PairCtx,
    list_offsets: &[u32],
    list_j: &[u32],
    list_image: &[u8],
    rows: std::ops::Range<usize>,
    spring: &mut [DVec3],
    flags: &mut [u8],
    pf: &mut [DVec3],
    ptj: &mut [DVec3],
    first: usize,
    row_f: &mut [DVec3],
    row_t: &mut [DVec3],
    records: Option<&mut Vec<ContactRecord>>,
) {
    let mut records = records;
    let row0 = rows.start;
    row_f.iter_mut().for_each(|f| *f = DVec3::ZERO);
    row_t.iter_mut().for_each(|t| *t = DVec3::ZERO);
    // Pairs in range are gathered into lanes and processed in short passes
    // over the lanes (independent iterations the processor can overlap);
    // the results are accumulated in pair order, so the sums do not depend
    // on the batching.
    let mut lanes = Lanes::new();
    for i in rows {
        let xi = ctx.pos[i];
        let ri = ctx.radius[i];
        for k in list_offsets[i] as usize..list_offsets[i + 1] as usize {
            let j = list_j[k] as usize;
            let img = list_image[k];
            let kk = k - first;
            let bridged = flags[kk] & BRIDGE != 0;
            let rj = ctx.radius[j];
            let xj = if img == 0 {
                ctx.pos[j]
            } else {
                ctx.images[img as usize].apply(ctx.pos[j])
            };
            let d = xj - xi;
            let dist2 = d.length_squared();
            let rsum = ri + rj;
            if dist2 >= rsum * rsum && !bridged {
                spring[kk] = DVec3::ZERO;
                pf[kk] = DVec3::ZERO;
                ptj[kk] = DVec3::ZERO;
                continue;
            }
            let l = lanes.n;
            lanes.k[l] = kk as u32;
            lanes.i[l] = i as u32;
            lanes.j[l] = j as u32;
            lanes.img[l] = img;
            lanes.d[l] = d;
            lanes.dist2[l] = dist2;
            lanes.ri[l] = ri;
            lanes.rj[l] = rj;
            lanes.n += 1;
            if lanes.n == LANES {
                lanes.process(
                    ctx,
                    spring,
                    flags,
                    pf,
                    ptj,
                    row0,
                    row_f,
                    row_t,
                    records.as_deref_mut(),
                );
            }
        }
    }
    lanes.process(ctx, spring, flags, pf, ptj, row0, row_f, row_t, records);
}

/// Pairs per batch of the pair stage.
const LANES: usize = 64;

/// A batch of interacting pairs, one array per quantity.
struct Lanes {
    n: usize,
    k: [u32; LANES],
    i: [u32; LANES],
    j: [u32; LANES],
    img: [u8; LANES],
    d: [DVec3; LANES],
    dist2: [f64; LANES],
    /// Centre distance, m, then its reciprocal, 1/m (whole batch at once).
    dist: [f64; LANES],
    inv: [f64; LANES],
    ri: [f64; LANES],
    rj: [f64; LANES],
    nrm: [DVec3; LANES],
    delta: [f64; LANES],
    a_i: [f64; LANES],
    a_j: [f64; LANES],
    vrel: [DVec3; LANES],
    f_n: [f64; LANES],
    /// Tangential velocity, m/s, and the force before the Coulomb limit, N.
    vt: [DVec3; LANES],
    tf: [DVec3; LANES],
    /// `|f|^2` and `fmax` of the trial, then `fmax / |f|` (whole batch at once).
    f2: [f64; LANES],
    fmax: [f64; LANES],
    scale: [f64; LANES],
    ft: [DVec3; LANES],
    f_b: [f64; LANES],
    sliding: [bool; LANES],
}

impl Lanes {
    fn new() -> Lanes {
        Lanes {
            n: 0,
            k: [0; LANES],
            i: [0; LANES],
            j: [0; LANES],
            img: [0; LANES],
            d: [DVec3::ZERO; LANES],
            dist2: [0.0; LANES],
            dist: [0.0; LANES],
            inv: [0.0; LANES],
            ri: [0.0; LANES],
            rj: [0.0; LANES],
            nrm: [DVec3::ZERO; LANES],
            delta: [0.0; LANES],
            a_i: [0.0; LANES],
            a_j: [0.0; LANES],
            vrel: [DVec3::ZERO; LANES],
            f_n: [0.0; LANES],
            vt: [DVec3::ZERO; LANES],
            tf: [DVec3::ZERO; LANES],
            f2: [0.0; LANES],
            fmax: [0.0; LANES],
            scale: [0.0; LANES],
            ft: [DVec3::ZERO; LANES],
            f_b: [0.0; LANES],
            sliding: [false; LANES],
        }
    }

    /// The laws on every lane, then the results in pair order; empties the batch.
    ///
    /// The square roots and divisions run over the whole batch in their own
    /// passes (lanes past `n` hold stale values whose results are unused), so
    /// that the compiler issues them two at a time; every lane computes the
    /// same operations in the same order as the laws' scalar functions.
    #[allow(clippy::too_many_arguments)]
    fn process(
        &mut self,
        ctx: &PairCtx,
        spring: &mut [DVec3],
        flags: &mut [u8],
        pf: &mut [DVec3],
        ptj: &mut [DVec3],
        row0: usize,
        row_f: &mut [DVec3],
        row_t: &mut [DVec3],
        mut records: Option<&mut Vec<ContactRecord>>,
    ) {
        let m = self.n;
        // Geometry.
        for l in 0..LANES {
            self.dist[l] = self.dist2[l].sqrt();
        }
        for l in 0..LANES {
            self.inv[l] = 1.0 / self.dist[l];
        }
        for l in 0..m {
            let dist = self.dist[l];
            self.nrm[l] = self.d[l] * self.inv[l];
            let delta = (self.ri[l] + self.rj[l]) - dist;
            self.delta[l] = delta;
            self.a_i[l] = self.ri[l] - 0.5 * delta;
            self.a_j[l] = self.rj[l] - 0.5 * delta;
        }
        // Relative velocity at the contact point (contacts only).
        for l in 0..m {
            self.vrel[l] = if self.delta[l] > 0.0 {
                let (i, j) = (self.i[l] as usize, self.j[l] as usize);
                let (vj, wj) = if self.img[l] == 0 {
                    (ctx.vel[j], ctx.spin[j])
                } else {
                    let t = &ctx.images[self.img[l] as usize];
                    (t.rotate(ctx.vel[j]), t.rotate(ctx.spin[j]))
                };
                let lever = ctx.laws.tangential.velocity_lever;
                let (li, lj) = (
                    lever.arm(self.ri[l], self.a_i[l]),
                    lever.arm(self.rj[l], self.a_j[l]),
                );
                vj - ctx.vel[i] - (li * ctx.spin[i] + lj * wj).cross(self.nrm[l])
            } else {
                DVec3::ZERO
            };
        }
        // Normal spring-dashpot.
        let laws = ctx.laws;
        for l in 0..m {
            let vn = self.vrel[l].dot(self.nrm[l]);
            self.f_n[l] = laws.normal.force(self.delta[l], -vn);
        }
        // Tangential spring with Coulomb limit (contacts), reset otherwise:
        // the trial force, the scales of the whole batch, then the limit.
        let tang = laws.tangential.active();
        if tang {
            for l in 0..m {
                let kk = self.k[l] as usize;
                if self.delta[l] > 0.0 {
                    let n = self.nrm[l];
                    let vt = self.vrel[l] - self.vrel[l].dot(n) * n;
                    self.vt[l] = vt;
                    let t = laws
                        .tangential
                        .trial(&mut spring[kk], n, vt, self.f_n[l], ctx.dt_hist);
                    self.tf[l] = t.f;
                    self.f2[l] = t.f2;
                    self.fmax[l] = t.fmax;
                } else {
                    spring[kk] = DVec3::ZERO;
                    self.f2[l] = 0.0;
                    self.fmax[l] = 0.0;
                }
            }
            for l in 0..LANES {
                self.scale[l] = self.fmax[l] / self.f2[l].sqrt();
            }
            for l in 0..m {
                if self.delta[l] > 0.0 {
                    let kk = self.k[l] as usize;
                    let trial = TangentialTrial {
                        f: self.tf[l],
                        f2: self.f2[l],
                        fmax: self.fmax[l],
                    };
                    let (ft, sl) =
                        laws.tangential
                            .finish(&trial, self.scale[l], &mut spring[kk], self.vt[l]);
                    self.ft[l] = ft;
                    self.sliding[l] = sl;
                } else {
                    self.ft[l] = DVec3::ZERO;
                    self.sliding[l] = false;
                }
            }
        } else {
            for l in 0..m {
                if self.delta[l] <= 0.0 {
                    spring[self.k[l] as usize] = DVec3::ZERO;
                }
                self.ft[l] = DVec3::ZERO;
                self.sliding[l] = false;
            }
        }
        // Liquid bridge.
        match ctx.bridge {
            Some(b) => {
                let none = EasoCoefficients::default();
                for l in 0..m {
                    let kk = self.k[l] as usize;
                    let (ki, kj) = if ctx.easo.is_empty() {
                        (&none, &none)
                    } else {
                        (&ctx.easo[self.i[l] as usize], &ctx.easo[self.j[l] as usize])
                    };
                    self.f_b[l] = if self.delta[l] > 0.0 {
                        flags[kk] |= BRIDGE;
                        b.force(self.ri[l], self.rj[l], 0.0, ki, kj)
                    } else if flags[kk] & BRIDGE != 0 {
                        if -self.delta[l] > b.rupture_gap(self.ri[l], self.rj[l]) {
                            flags[kk] &= !BRIDGE;
                            0.0
                        } else {
                            b.force(self.ri[l], self.rj[l], -self.delta[l], ki, kj)
                        }
                    } else {
                        0.0
                    };
                }
            }
            None => self.f_b[..m].iter_mut().for_each(|f| *f = 0.0),
        }
        // Results, in pair order.
        for l in 0..m {
            let (kk, i) = (self.k[l] as usize, self.i[l] as usize);
            let n = self.nrm[l];
            let force = if self.delta[l] > 0.0 {
                (self.f_b[l] - self.f_n[l]) * n + self.ft[l]
            } else {
                self.f_b[l] * n
            };
            let nft = n.cross(self.ft[l]);
            row_f[i - row0] += force;
            row_t[i - row0] += self.a_i[l] * nft;
            pf[kk] = force;
            ptj[kk] = self.a_j[l] * nft;
            if let Some(rec) = records.as_deref_mut() {
                rec.push(ContactRecord {
                    i: i as u32,
                    partner: Partner::Particle {
                        j: self.j[l],
                        image: self.img[l],
                    },
                    normal: n,
                    overlap: self.delta[l],
                    point: ctx.pos[i] + self.a_i[l] * n,
                    branch: self.d[l],
                    normal_force: self.f_n[l],
                    bridge_force: self.f_b[l],
                    tangential_force: self.ft[l],
                    force,
                    bridge: flags[kk] & BRIDGE != 0,
                    sliding: self.sliding[l],
                });
            }
        }
        self.n = 0;
    }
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

    fn integrate_first(&mut self) {
        let dt = self.cfg.dt;
        let h = 0.5 * dt;
        let g = self.cfg.gravity;
        let p = &mut self.particles;
        let half_skin2 = (0.5 * self.cfg.skin).powi(2);
        let far = p
            .pos
            .par_chunks_mut(BLOCK)
            .zip(p.vel.par_chunks_mut(BLOCK))
            .zip(p.spin.par_chunks_mut(BLOCK))
            .zip(p.motion.par_chunks(BLOCK))
            .enumerate()
            .map(|(b, (((xs, vs), ws), ms))| {
                let mut far = false;
                // The rotation of the last prescribed angular velocity seen
                // (the walls share one: one sine and cosine per block).
                let mut rot = (f64::NAN, Transform::rotation(0.0));
                for k in 0..xs.len() {
                    let i = b * BLOCK + k;
                    let (x, v, w) = (&mut xs[k], &mut vs[k], &mut ws[k]);
                    match ms[k] {
                        Motion::Free => {
                            *v += h * (p.force[i] * p.inv_mass[i] + g);
                            *w += h * p.torque[i] * p.inv_inertia[i];
                            *x += dt * *v;
                        }
                        Motion::Fixed => {}
                        Motion::Prescribed { velocity, omega_z } => {
                            if omega_z != 0.0 {
                                if rot.0 != omega_z {
                                    rot = (omega_z, Transform::rotation(omega_z * dt));
                                }
                                *x = rot.1.rotate(*x);
                            }
                            *x += velocity * dt;
                            *v = velocity + omega_z * DVec3::Z.cross(*x);
                            *w = DVec3::new(0.0, 0.0, omega_z);
                        }
                    }
                    far |= (*x - self.pos_at_build[i]).length_squared() > half_skin2;
                }
                far
            })
            .reduce(|| false, |a, b| a || b);
        self.rebuild_due |= far;
    }

    /// Balance the chunks of rows by pair count (4 per thread; the split
    /// does not change any result, only the load balance).
    fn balance_chunks(&mut self) {
        let t = 4 * self.cfg.threads;
        let n = self.particles.len();
        let total = self.list.len().max(1);
        self.row_splits.clear();
        self.row_splits.push(0);
        let mut row = 0;
        for c in 1..t {
            let target = (total * c / t) as u32;
            while row < n && self.list.offsets[row] < target {
                row += 1;
            }
            self.row_splits.push(row);
        }
        self.row_splits.push(n);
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

    fn neighbours(&mut self) -> Result<(), EngineError> {
        if let Some((lo, hi)) = self.cfg.bounds {
            let p = &mut self.particles;
            for i in 0..p.len() {
                let x = p.pos[i];
                if p.motion[i].is_free() && (x.cmplt(lo).any() || x.cmpgt(hi).any()) {
                    p.set_motion(i, Motion::Fixed);
                    self.lost += 1;
                }
            }
        }
        // Wrap particles that left the periodic domain, with their spring.
        let b = self.cfg.boundary;
        let np = self.cfg.walls.len();
        let p = &mut self.particles;
        for i in 0..p.len() {
            let k = b.wrap_image(p.pos[i]);
            self.wrap[i] = k as u8;
            if k != 0 {
                let t = self.images[k];
                p.pos[i] = t.apply(p.pos[i]);
                p.vel[i] = t.rotate(p.vel[i]);
                p.spin[i] = t.rotate(p.spin[i]);
                if let Motion::Prescribed { velocity, omega_z } = p.motion[i] {
                    p.motion[i] = Motion::Prescribed {
                        velocity: t.rotate(velocity),
                        omega_z,
                    };
                }
                for s in &mut self.wall_spring[i * np..(i + 1) * np] {
                    *s = t.rotate(*s);
                }
            }
        }
        let extra = self.cfg.laws.bridge.rupture_distance() + self.cfg.skin;
        let input = SearchInput {
            pos: &p.pos,
            radius: &p.radius,
            motion: &p.motion,
            boundary: b,
            images: &self.images,
            extra,
            exclude_non_free_pairs: self.cfg.exclude_non_free_pairs,
        };
        self.grid
            .build(&input, &self.list, &self.wrap, &mut self.spare)?;
        std::mem::swap(&mut self.list, &mut self.spare);
        self.pos_at_build.copy_from_slice(&p.pos);
        self.rebuild_due = false;
        self.list_extra = extra;
        self.timings.rebuilds += 1;
        self.balance_chunks();
        self.find_wall_near();
        Ok(())
    }

    /// The particles that can reach a wall before the next list build (see
    /// `wall_near`), from the positions at the last build; the next wall
    /// stage visits every particle.
    fn find_wall_near(&mut self) {
        let walls = &self.cfg.walls;
        let reach = self.cfg.laws.bridge.rupture_distance() + self.cfg.skin;
        let p = &self.particles;
        self.wall_near.clear();
        for (i, x) in self.pos_at_build.iter().enumerate() {
            let r = p.radius[i];
            if walls.iter().any(|w| w.distance(*x).0 < r + reach) {
                self.wall_near.push(i as u32);
            }
        }
        self.wall_visit_all = true;
    }

    fn forces(&mut self, dt_hist: f64) {
        let t0 = Instant::now();
        let bridge_law = self.bridge;
        let bridge = bridge_law.wet().then_some(&bridge_law);
        let record = self.record;
        self.records.clear();
        let p = &mut self.particles;
        let n = p.len();
        let ctx = PairCtx {
            pos: &p.pos,
            vel: &p.vel,
            spin: &p.spin,
            radius: &p.radius,
            images: &self.images,
            laws: &self.cfg.laws,
            bridge,
            easo: &self.easo,
            dt_hist,
        };
        let list = &mut self.list;
        let sc = &mut self.scratch;
        let npairs = list.len();
        sc.pf.resize(npairs, DVec3::ZERO);
        sc.ptj.resize(npairs, DVec3::ZERO);
        sc.row_f.resize(n, DVec3::ZERO);
        sc.row_t.resize(n, DVec3::ZERO);
        let nchunks = self.row_splits.len() - 1;
        sc.records.resize_with(nchunks, Vec::new);
        // Split the per-pair and per-row arrays at the chunk boundaries.
        let mut jobs = Vec::with_capacity(nchunks);
        {
            let mut spring: &mut [DVec3] = &mut list.spring;
            let mut flags: &mut [u8] = &mut list.flags;
            let mut pf: &mut [DVec3] = &mut sc.pf;
            let mut ptj: &mut [DVec3] = &mut sc.ptj;
            let mut row_f: &mut [DVec3] = &mut sc.row_f;
            let mut row_t: &mut [DVec3] = &mut sc.row_t;
            let mut recs: &mut [Vec<ContactRecord>] = &mut sc.records;
            let mut consumed = 0usize;
            for c in 0..nchunks {
                let rows = self.row_splits[c]..self.row_splits[c + 1];
                let len = list.offsets[rows.end] as usize - consumed;
                let nrows = rows.len();
                let (a, b) = std::mem::take(&mut spring).split_at_mut(len);
                spring = b;
                let (fa, fb) = std::mem::take(&mut flags).split_at_mut(len);
                flags = fb;
                let (pa, pb) = std::mem::take(&mut pf).split_at_mut(len);
                pf = pb;
                let (ta, tb) = std::mem::take(&mut ptj).split_at_mut(len);
                ptj = tb;
                let (ra, rb) = std::mem::take(&mut row_f).split_at_mut(nrows);
                row_f = rb;
                let (qa, qb) = std::mem::take(&mut row_t).split_at_mut(nrows);
                row_t = qb;
                let (ca, cb) = std::mem::take(&mut recs).split_at_mut(1);
                recs = cb;
                jobs.push((rows, a, fa, pa, ta, consumed, ra, qa, &mut ca[0]));
                consumed += len;
            }
        }
        let offsets = &list.offsets;
        let lj = &list.j;
        let limg = &list.image;
        jobs.into_par_iter()
            .for_each(|(rows, s, f, pf, ptj, first, rf, rt, rec)| {
                rec.clear();
                pair_rows(
                    &ctx,
                    offsets,
                    lj,
                    limg,
                    rows,
                    s,
                    f,
                    pf,
                    ptj,
                    first,
                    rf,
                    rt,
                    record.then_some(rec),
                );
            });
        // Gather: own row first, then the pairs in which the particle is second,
        // in pair order (a fixed order, whatever the thread count).
        let (tro, trp) = (&list.t_offsets, &list.t_pairs);
        let images = &self.images;
        let sc = &self.scratch;
        p.force
            .par_chunks_mut(BLOCK)
            .zip(p.torque.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, (fs, ts))| {
                for k in 0..fs.len() {
                    let i = b * BLOCK + k;
                    let mut f = sc.row_f[i];
                    let mut t = sc.row_t[i];
                    for &q in &trp[tro[i] as usize..tro[i + 1] as usize] {
                        let q = q as usize;
                        let img = limg[q];
                        if img == 0 {
                            f -= sc.pf[q];
                            t += sc.ptj[q];
                        } else {
                            let tr = &images[img as usize];
                            f -= tr.rotate_back(sc.pf[q]);
                            t += tr.rotate_back(sc.ptj[q]);
                        }
                    }
                    fs[k] = f;
                    ts[k] = t;
                }
            });
        if record {
            for r in &self.scratch.records {
                self.records.extend_from_slice(r);
            }
        }
        let t1 = Instant::now();
        self.timings.pair_forces += t1 - t0;
        self.wall_forces(dt_hist, bridge);
        self.timings.wall_forces += t1.elapsed();
    }

    fn wall_forces(&mut self, dt_hist: f64, bridge: Option<&PreparedBridge>) {
        let np = self.cfg.walls.len();
        if np == 0 {
            return;
        }
        let walls = &self.cfg.walls;
        let laws = &self.cfg.laws;
        let range = laws.bridge.rupture_distance();
        let easo = &self.easo;
        let none = EasoCoefficients::default();
        let p = &mut self.particles;
        let record = self.record;
        let all = std::mem::replace(&mut self.wall_visit_all, false);
        let near = &self.wall_near;
        let blocks: Vec<Vec<ContactRecord>> = p
            .force
            .par_chunks_mut(BLOCK)
            .zip(p.torque.par_chunks_mut(BLOCK))
            .zip(self.wall_spring.par_chunks_mut(BLOCK * np))
            .zip(self.wall_flags.par_chunks_mut(BLOCK * np))
            .enumerate()
            .map(|(b, (((fs, ts), springs), flags))| {
                let mut local = Vec::new();
                // The block's particles, all or the near ones, ascending.
                let (lo, hi) = (b * BLOCK, b * BLOCK + fs.len());
                let visit: Option<&[u32]> = (!all).then(|| {
                    let a = near.partition_point(|&i| (i as usize) < lo);
                    let e = near.partition_point(|&i| (i as usize) < hi);
                    &near[a..e]
                });
                let count = visit.map_or(fs.len(), <[u32]>::len);
                for c in 0..count {
                    let ii = visit.map_or(c, |v| v[c] as usize - lo);
                    let i = lo + ii;
                    if !p.motion[i].is_free() {
                        continue;
                    }
                    let x = p.pos[i];
                    let r = p.radius[i];
                    for (w, wall) in walls.iter().enumerate() {
                        let (h, normal) = wall.distance(x);
                        let delta = r - h;
                        let hw = ii * np + w;
                        if delta <= 0.0 && (flags[hw] & BRIDGE == 0 || -delta > range) {
                            springs[hw] = DVec3::ZERO;
                            flags[hw] &= !BRIDGE;
                            continue;
                        }
                        let n = -normal;
                        let a_i = r - 0.5 * delta;
                        let t = &laws.tangential;
                        let vrel = -p.vel[i] - (t.velocity_lever.arm(r, a_i) * p.spin[i]).cross(n);
                        let g = Geometry {
                            n,
                            delta,
                            vrel,
                            ri: r,
                        };
                        let k = easo.get(i).unwrap_or(&none);
                        let out = interact(
                            laws,
                            bridge,
                            k,
                            &g,
                            &mut springs[hw],
                            &mut flags[hw],
                            dt_hist,
                        );
                        fs[ii] += out.force;
                        ts[ii] += t.wall_torque_lever.arm(r, a_i) * n.cross(out.ft);
                        if record {
                            local.push(ContactRecord {
                                i: i as u32,
                                partner: Partner::Wall(w as u16),
                                normal: n,
                                overlap: delta,
                                point: x + a_i * n,
                                branch: h * n,
                                normal_force: out.f_n,
                                bridge_force: out.f_b,
                                tangential_force: out.ft,
                                force: out.force,
                                bridge: flags[hw] & BRIDGE != 0,
                                sliding: out.sliding,
                            });
                        }
                    }
                }
                local
            })
            .collect();
        if record {
            self.records.extend(blocks.into_iter().flatten());
        }
    }

    fn integrate_second(&mut self) -> Result<(), EngineError> {
        let h = 0.5 * self.cfg.dt;
        let g = self.cfg.gravity;
        let vmax2 = self.cfg.max_speed.powi(2);
        let p = &mut self.particles;
        p.vel
            .par_chunks_mut(BLOCK)
            .zip(p.spin.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, (vs, ws))| {
                for k in 0..vs.len() {
                    let i = b * BLOCK + k;
                    if p.motion[i].is_free() {
                        vs[k] += h * (p.force[i] * p.inv_mass[i] + g);
                        ws[k] += h * p.torque[i] * p.inv_inertia[i];
                    }
                }
            });
        let bad: Vec<usize> = p
            .vel
            .par_chunks(BLOCK)
            .enumerate()
            .flat_map_iter(|(b, vs)| {
                let mut local = Vec::new();
                for (k, v) in vs.iter().enumerate() {
                    let i = b * BLOCK + k;
                    let v2 = v.length_squared();
                    if !(v2 <= vmax2 && p.pos[i].is_finite() && p.spin[i].is_finite()) {
                        local.push(i);
                    }
                }
                local
            })
            .collect();
        if bad.is_empty() {
            return Ok(());
        }
        let nonfinite = bad
            .iter()
            .any(|&i| !(p.pos[i].is_finite() && p.vel[i].is_finite() && p.spin[i].is_finite()));
        Err(EngineError::Unstable {
            step: self.step,
            time: self.time,
            reason: if nonfinite {
                format!(
                    "{} particle(s) with non-finite position, velocity or spin",
                    bad.len()
                )
            } else {
                format!(
                    "{} particle(s) faster than the limit {} m/s",
                    bad.len(),
                    self.cfg.max_speed
                )
            },
            ids: bad.iter().take(16).map(|&i| p.id[i]).collect(),
        })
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
