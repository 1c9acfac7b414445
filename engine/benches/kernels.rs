//! criterion benchmarks of the hot kernels: neighbour-list build, contact
//! force loop, integration, on a dense random packing of 4,000 equal 2.2 mm
//! spheres in a box periodic in x and y on a floor (the bench bed's laws).
//! Run with `cargo bench -p wetcell-engine`; criterion keeps the last run
//! under `target/criterion` and reports the change against it.

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use wetcell_engine::{
    Boundary, BridgeLaw, Config, ContactLaws, CoulombLimit, DVec3, Kernel, Motion, NormalLaw,
    ParticleInit, Particles, Simulation, TangentialLaw, Wall,
};

const D: f64 = 2.2e-3;

/// A jittered simple-cubic packing with overlaps of about 1 % of d, every
/// particle moving a little, so that every kernel has contacts to work on.
fn packing(n_side: usize, layers: usize) -> (Config, Vec<ParticleInit>) {
    let a = 0.99 * D;
    let lx = n_side as f64 * a;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut p = Vec::new();
    for k in 0..layers {
        for j in 0..n_side {
            for i in 0..n_side {
                let jit = |r: &mut rand_chacha::ChaCha8Rng| r.gen_range(-0.002..0.002) * D;
                p.push(ParticleInit {
                    id: p.len() as u64,
                    radius: 0.5 * D,
                    density: 2000.0,
                    position: DVec3::new(
                        (i as f64 + 0.5) * a + jit(&mut rng),
                        (j as f64 + 0.5) * a + jit(&mut rng),
                        (k as f64 + 0.5) * a + jit(&mut rng),
                    ),
                    velocity: DVec3::new(
                        rng.gen_range(-1e-3..1e-3),
                        rng.gen_range(-1e-3..1e-3),
                        rng.gen_range(-1e-3..1e-3),
                    ),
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
                damping: 0.0,
                friction: 0.01,
                limit: CoulombLimit::Total,
                normal_in_limit: Default::default(),
                velocity_lever: Default::default(),
                wall_torque_lever: Default::default(),
            },
            bridge: BridgeLaw::None,
        },
        gravity: DVec3::new(0.0, 0.0, -9.81),
        dt: 1.3e-5,
        boundary: Boundary::PeriodicXY { lx, ly: lx },
        walls: vec![Wall::plane(DVec3::ZERO, DVec3::Z)],
        skin: 0.1 * D,
        exclude_non_free_pairs: false,
        threads: 1,
        max_speed: 20.0,
        bounds: None,
    };
    (cfg, p)
}

fn kernels(c: &mut Criterion) {
    let (cfg, p) = packing(20, 10);
    // Integration alone, repeated, accelerates the particles without end: a
    // copy with no speed limit, so that it never stops as unstable.
    let mut free_cfg = cfg.clone();
    free_cfg.max_speed = f64::INFINITY;
    let mut drift = Simulation::new(free_cfg, Particles::from_inits(&p)).expect("bench set-up");
    drift.run(1).expect("warm-up");
    let mut sim = Simulation::new(cfg, Particles::from_inits(&p)).expect("bench set-up");
    sim.run(10).expect("warm-up");
    let mut g = c.benchmark_group("kernels_4000_spheres");
    g.sample_size(20);
    g.bench_function("neighbour_list_build", |b| {
        b.iter(|| sim.kernel(black_box(Kernel::Neighbours)).unwrap())
    });
    g.bench_function("contact_forces", |b| {
        b.iter(|| sim.kernel(black_box(Kernel::Forces)).unwrap())
    });
    g.bench_function("integration", |b| {
        b.iter(|| {
            drift.kernel(Kernel::IntegrateFirst).unwrap();
            drift.kernel(black_box(Kernel::IntegrateSecond)).unwrap()
        })
    });
    g.bench_function("full_step", |b| b.iter(|| sim.step().unwrap()));
    g.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
