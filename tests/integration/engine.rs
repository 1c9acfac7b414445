//! Engine behaviour seen from outside: prescribed and fixed particles,
//! explosion detection, periodic wrapping.

use crate::determinism::wet_sector;
use wetcell_engine::{
    Boundary, BridgeLaw, Config, ContactLaws, CoulombLimit, DVec3, EngineError, Motion, NormalLaw,
    ParticleInit, Particles, Simulation, TangentialLaw, Transform,
};

#[test]
fn prescribed_particles_move_only_by_their_rotation() {
    let mut sim = wet_sector(1);
    let ids: Vec<usize> = (0..sim.particles.len())
        .filter(|&i| !sim.particles.motion[i].is_free())
        .collect();
    let start: Vec<DVec3> = ids.iter().map(|&i| sim.particles.pos[i]).collect();
    let steps = 2000;
    sim.run(steps).unwrap();
    let angle = 2.0 * steps as f64 * sim.config().dt;
    let sector = 30f64.to_radians();
    for (k, &i) in ids.iter().enumerate() {
        let expect = Transform::rotation(angle).rotate(start[k]);
        let got = sim.particles.pos[i];
        // The particle may have been wrapped by whole sectors.
        let best = (-2..=2)
            .map(|m| (Transform::rotation(m as f64 * sector).rotate(got) - expect).length())
            .fold(f64::INFINITY, f64::min);
        assert!(
            best < 1e-12,
            "particle {i} is {best} m off its prescribed path"
        );
        assert!((sim.particles.pos[i].z - start[k].z).abs() == 0.0);
        let v = sim.particles.vel[i];
        assert!((v - 2.0 * DVec3::Z.cross(got)).length() < 1e-15);
    }
}

fn two(dt: f64, motion: Motion) -> Simulation {
    let inits = [
        ParticleInit {
            id: 10,
            radius: 1e-3,
            density: 2000.0,
            position: DVec3::ZERO,
            velocity: DVec3::new(1.0, 0.0, 0.0),
            spin: DVec3::ZERO,
            motion: Motion::Free,
        },
        ParticleInit {
            id: 11,
            radius: 1e-3,
            density: 2000.0,
            position: DVec3::new(2.1e-3, 0.0, 0.0),
            velocity: DVec3::ZERO,
            spin: DVec3::ZERO,
            motion,
        },
    ];
    let cfg = frictionless(1e5, DVec3::ZERO, dt, Boundary::Open, None);
    Simulation::new(cfg, Particles::from_inits(&inits)).unwrap()
}

#[test]
fn exploding_run_stops_with_ids_time_and_step() {
    // A time step far above the contact time launches the pair.
    let mut sim = two(2e-4, Motion::Free);
    let err = sim.run(1000).unwrap_err();
    match err {
        EngineError::Unstable {
            step, time, ids, ..
        } => {
            assert!(step > 0 && time > 0.0);
            assert!(ids.contains(&10) || ids.contains(&11), "{ids:?}");
        }
        e => panic!("unexpected {e}"),
    }
}

#[test]
fn fixed_particle_never_moves_but_feels_the_force() {
    let mut sim = two(1e-7, Motion::Fixed);
    let x0 = sim.particles.pos[1];
    let mut peak = 0.0f64;
    for _ in 0..2000 {
        sim.step().unwrap();
        peak = peak.max(sim.particles.force[1].x);
        assert_eq!(sim.particles.pos[1], x0);
        assert_eq!(sim.particles.vel[1], DVec3::ZERO);
    }
    assert!(peak > 0.0, "the fixed particle records the contact force");
    // Newton's third law, exactly.
    assert_eq!(sim.particles.force[0], -sim.particles.force[1]);
}

#[test]
fn particles_leaving_the_periodic_box_are_wrapped_with_their_velocity() {
    let inits = [ParticleInit {
        id: 1,
        radius: 1e-3,
        density: 2000.0,
        position: DVec3::new(0.0099, 0.005, 0.0),
        velocity: DVec3::new(1.0, 0.0, 0.0),
        spin: DVec3::ZERO,
        motion: Motion::Free,
    }];
    let cfg = frictionless(
        120.0,
        DVec3::ZERO,
        1e-5,
        Boundary::PeriodicXY { lx: 0.01, ly: 0.01 },
        None,
    );
    let mut sim = Simulation::new(cfg, Particles::from_inits(&inits)).unwrap();
    sim.run(100).unwrap();
    let x = sim.particles.pos[0].x;
    assert!(
        (0.0..0.01).contains(&x) || (x - 0.01).abs() < 1e-4,
        "x = {x}"
    );
    assert_eq!(sim.particles.vel[0], DVec3::new(1.0, 0.0, 0.0));
}

#[test]
fn particles_leaving_the_box_are_lost_and_stop() {
    let inits = [ParticleInit {
        id: 1,
        radius: 1e-3,
        density: 2000.0,
        position: DVec3::new(0.0, 0.0, 0.0),
        velocity: DVec3::new(0.0, 0.0, -1.0),
        spin: DVec3::ZERO,
        motion: Motion::Free,
    }];
    let cfg = frictionless(
        120.0,
        DVec3::new(0.0, 0.0, -9.81),
        1e-4,
        Boundary::Open,
        Some((DVec3::splat(-0.01), DVec3::splat(0.01))),
    );
    let mut sim = Simulation::new(cfg, Particles::from_inits(&inits)).unwrap();
    sim.run(1000).unwrap();
    assert_eq!(sim.lost(), 1);
    assert!(!sim.particles.motion[0].is_free());
    assert!(
        sim.particles.pos[0].z > -0.0102,
        "stopped where it left: {}",
        sim.particles.pos[0]
    );
}

/// A frictionless, undamped, dry configuration of one thread.
fn frictionless(
    stiffness: f64,
    gravity: DVec3,
    dt: f64,
    boundary: Boundary,
    bounds: Option<(DVec3, DVec3)>,
) -> Config {
    Config {
        laws: ContactLaws {
            normal: NormalLaw {
                stiffness,
                damping: 0.0,
                clip_at_zero: false,
            },
            tangential: TangentialLaw {
                stiffness: 0.0,
                damping: 0.0,
                friction: 0.0,
                limit: CoulombLimit::Total,
                normal_in_limit: Default::default(),
                velocity_lever: Default::default(),
                wall_torque_lever: Default::default(),
            },
            bridge: BridgeLaw::None,
        },
        gravity,
        dt,
        boundary,
        walls: vec![],
        skin: 1e-4,
        exclude_non_free_pairs: false,
        threads: 1,
        max_speed: 20.0,
        bounds,
    }
}
