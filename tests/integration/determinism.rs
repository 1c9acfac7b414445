//! Same case, same threads: bitwise identical. Different thread counts: the
//! engine gathers pair forces in a fixed order (see `wetcell_engine::sim`), so
//! the results are bitwise identical too; the test asserts exact equality,
//! which is stricter than "equal to rounding".

use wetcell_engine::{
    Boundary, BridgeLaw, BridgeRadius, Config, ContactLaws, CoulombLimit, DVec3, Motion, NormalLaw,
    ParticleInit, Particles, Simulation, TangentialLaw, Wall, WillettLaw,
};

/// A wet, frictional, polydisperse system in a 30 degree sector on a floor,
/// with a rotating ring of prescribed particles: every engine feature at once.
pub fn wet_sector(threads: usize) -> Simulation {
    let mut inits = Vec::new();
    let mut id = 0;
    let mut h: u64 = 12345;
    let mut rnd = || {
        h ^= h << 13;
        h ^= h >> 7;
        h ^= h << 17;
        (h >> 11) as f64 / (1u64 << 53) as f64
    };
    let a = 30f64.to_radians();
    for k in 0..6 {
        for rr in 0..8 {
            let rho = 0.02 + 0.003 * rr as f64;
            let nq = (a * rho / 2.6e-3).floor() as usize;
            for q in 0..nq {
                let psi = a * (q as f64 + 0.5) / nq as f64;
                let z = 0.0015 + 0.0028 * k as f64;
                let d = 1.6e-3 + 0.8e-3 * rnd();
                inits.push(ParticleInit {
                    id,
                    radius: 0.5 * d,
                    density: 2000.0,
                    position: DVec3::new(rho * psi.cos(), rho * psi.sin(), z),
                    velocity: DVec3::new(rnd() - 0.5, rnd() - 0.5, 0.0) * 0.05,
                    spin: DVec3::ZERO,
                    motion: Motion::Free,
                });
                id += 1;
            }
        }
    }
    // A ring of rotating particles on the floor at the outer edge.
    for q in 0..10 {
        let psi = a * (q as f64 + 0.5) / 10.0;
        inits.push(ParticleInit {
            id,
            radius: 1.1e-3,
            density: 2000.0,
            position: DVec3::new(0.046 * psi.cos(), 0.046 * psi.sin(), 1.1e-3),
            velocity: DVec3::ZERO,
            spin: DVec3::ZERO,
            motion: Motion::Prescribed {
                velocity: DVec3::ZERO,
                omega_z: 2.0,
            },
        });
        id += 1;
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
        boundary: Boundary::Sector { n: 12 },
        walls: vec![Wall::plane(DVec3::ZERO, DVec3::Z)],
        skin: 1.5e-4,
        exclude_non_free_pairs: true,
        threads,
        max_speed: 20.0,
        bounds: None,
    };
    Simulation::new(cfg, Particles::from_inits(&inits)).unwrap()
}

fn fingerprint(sim: &Simulation) -> Vec<u64> {
    let p = &sim.particles;
    let mut v = Vec::new();
    for i in 0..p.len() {
        for x in [p.pos[i], p.vel[i], p.spin[i], p.force[i], p.torque[i]] {
            v.extend(x.to_array().iter().map(|f| f.to_bits()));
        }
    }
    for s in &sim.neighbour_list().spring {
        v.extend(s.to_array().iter().map(|f| f.to_bits()));
    }
    v.extend(sim.neighbour_list().flags.iter().map(|&f| f as u64));
    v
}

#[test]
fn same_case_same_threads_is_bitwise_identical() {
    let mut a = wet_sector(2);
    let mut b = wet_sector(2);
    a.run(3000).unwrap();
    b.run(3000).unwrap();
    let (c, br) = a.contact_counts();
    assert!(
        c > 50 && br > 100,
        "the test must exercise contacts ({c}) and bridges ({br})"
    );
    assert!(
        a.timings().rebuilds > 3,
        "and several neighbour rebuilds with wrapping"
    );
    assert_eq!(fingerprint(&a), fingerprint(&b));
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    let mut a = wet_sector(1);
    let mut b = wet_sector(2);
    a.run(3000).unwrap();
    b.run(3000).unwrap();
    assert_eq!(fingerprint(&a), fingerprint(&b));
}
