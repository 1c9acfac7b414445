//! From a validated case to an engine simulation: configuration, particles.

use crate::case::{Case, Geometry, MotionSpec, SizeDistribution};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wetcell_engine::{Boundary, Config, DVec3, Motion, ParticleInit, Particles, Simulation, Wall};

/// A free particle faster than this (m/s) stops a run as exploding. The
/// paper's grains move at most a few cm/s; impacts in the micro cases at 0.1 m/s.
pub const MAX_SPEED: f64 = 20.0;

/// Errors of setting up a simulation.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The engine refused.
    #[error(transparent)]
    Engine(#[from] wetcell_engine::EngineError),
    /// The case cannot be set up this way.
    #[error("case {case}: {message}")]
    Case {
        /// Case name.
        case: String,
        /// What is wrong.
        message: String,
    },
}

/// The engine configuration of a case.
pub fn engine_config(case: &Case, threads: usize) -> Config {
    let s = &case.spec;
    let (boundary, planes, exclude) = match &s.geometry {
        Geometry::Free { sector_angle_deg } => (
            match sector_angle_deg {
                Some(a) => Boundary::Sector {
                    n: (360.0 / a).round() as u32,
                },
                None => Boundary::Open,
            },
            vec![],
            false,
        ),
        Geometry::Plane { point, normal } => (
            Boundary::Open,
            vec![Wall::plane(
                DVec3::from_array(*point),
                DVec3::from_array(*normal).normalize(),
            )],
            false,
        ),
        Geometry::PeriodicBox { lx, ly, .. } => (
            Boundary::PeriodicXY { lx: *lx, ly: *ly },
            vec![Wall::plane(DVec3::ZERO, DVec3::Z)],
            false,
        ),
        Geometry::ShearCell(c) => (
            Boundary::Sector {
                n: (360.0 / c.sector_angle_deg).round() as u32,
            },
            vec![],
            true,
        ),
    };
    Config {
        laws: case.laws(),
        gravity: DVec3::from_array(s.run.gravity),
        dt: case.dt,
        boundary,
        walls: planes,
        skin: case.skin,
        exclude_non_free_pairs: exclude,
        threads: threads.max(1),
        max_speed: MAX_SPEED,
        bounds: None,
    }
}

/// The explicit particles of a case.
pub fn explicit_particles(case: &Case) -> Vec<ParticleInit> {
    let s = &case.spec;
    s.particles
        .list
        .iter()
        .map(|e| ParticleInit {
            id: e.id,
            radius: 0.5 * e.diameter,
            density: s.particles.density,
            position: DVec3::from_array(e.position),
            velocity: DVec3::from_array(e.velocity),
            spin: DVec3::from_array(e.spin),
            motion: match e.motion {
                MotionSpec::Free => Motion::Free,
                MotionSpec::Fixed => Motion::Fixed,
                MotionSpec::Prescribed => Motion::Prescribed {
                    velocity: DVec3::from_array(e.velocity),
                    omega_z: e.omega_z,
                },
            },
        })
        .collect()
}

/// Draw one diameter from the case's size distribution.
pub fn draw_diameter(dist: &SizeDistribution, rng: &mut ChaCha8Rng) -> f64 {
    match dist {
        SizeDistribution::Uniform { d_min, d_max } => {
            if d_max > d_min {
                rng.gen_range(*d_min..=*d_max)
            } else {
                *d_min
            }
        }
        SizeDistribution::Bins {
            diameters,
            fractions,
        } => {
            let total: f64 = fractions.iter().sum();
            let mut u = rng.gen::<f64>() * total;
            for (d, f) in diameters.iter().zip(fractions) {
                if u < *f {
                    return *d;
                }
                u -= f;
            }
            *diameters.last().unwrap()
        }
        SizeDistribution::Explicit => f64::NAN,
    }
}

/// Mobile particles on a jittered lattice filling a periodic box from its
/// floor up, `count` of them (seeded by the case's seed).
pub fn box_particles(case: &Case) -> Result<Vec<ParticleInit>, SetupError> {
    let s = &case.spec;
    let Geometry::PeriodicBox { lx, ly, height } = &s.geometry else {
        return Err(SetupError::Case {
            case: s.name.clone(),
            message: "not a periodic box".into(),
        });
    };
    let count = s.particles.count.unwrap_or(0) as usize;
    let a = 1.1 * case.d_max;
    let nx = (lx / a).floor() as usize;
    let ny = (ly / a).floor() as usize;
    let nz = ((height - a) / a).floor().max(0.0) as usize + 1;
    if nx == 0 || ny == 0 || nx * ny * nz < count {
        return Err(SetupError::Case {
            case: s.name.clone(),
            message: format!(
                "{count} particles of up to {} m do not fit the insertion region ({} lattice sites); raise geometry.height",
                case.d_max,
                nx * ny * nz
            ),
        });
    }
    let (ax, ay) = (lx / nx as f64, ly / ny as f64);
    let mut rng = ChaCha8Rng::seed_from_u64(s.run.seed);
    let mut out = Vec::with_capacity(count);
    'fill: for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if out.len() == count {
                    break 'fill;
                }
                let d = draw_diameter(&s.particles.size, &mut rng);
                let jitter = 0.04 * a;
                let pos = DVec3::new(
                    (i as f64 + 0.5) * ax + rng.gen_range(-jitter..jitter),
                    (j as f64 + 0.5) * ay + rng.gen_range(-jitter..jitter),
                    0.5 * a + k as f64 * a,
                );
                out.push(ParticleInit {
                    id: out.len() as u64,
                    radius: 0.5 * d,
                    density: s.particles.density,
                    position: pos,
                    velocity: DVec3::ZERO,
                    spin: DVec3::ZERO,
                    motion: Motion::Free,
                });
            }
        }
    }
    Ok(out)
}

/// Build the simulation of a case whose particles are explicit or generated
/// in a box.
pub fn simulation(case: &Case, threads: usize) -> Result<Simulation, SetupError> {
    let inits =
        match (&case.spec.geometry, &case.spec.particles.size) {
            (_, SizeDistribution::Explicit) => explicit_particles(case),
            (Geometry::PeriodicBox { .. }, _) => box_particles(case)?,
            (Geometry::ShearCell(_), _) => {
                return Err(SetupError::Case {
                    case: case.spec.name.clone(),
                    message:
                        "shear-cell preparation (particle walls, insertion) is not implemented yet"
                            .into(),
                })
            }
            _ => return Err(SetupError::Case {
                case: case.spec.name.clone(),
                message:
                    "this geometry needs explicit particles (particles.size.kind = \"explicit\")"
                        .into(),
            }),
        };
    Ok(Simulation::new(
        engine_config(case, threads),
        Particles::from_inits(&inits),
    )?)
}
