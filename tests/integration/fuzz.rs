//! Property tests on arbitrary and damaged bytes (proptest, a bounded
//! number of cases each, so the test command's time stays fixed): the case
//! parser, the state reader, the checkpoint reader and the external codes'
//! dump parsers never panic, never abort, and either accept the input
//! whole or return an error that names the file. The damaged inputs start
//! from a good file (a byte replaced, inserted or removed; a line dropped
//! or doubled), which reaches far deeper into a parser than random bytes.

use proptest::prelude::*;
use std::path::Path;
use wetcell::case;
use wetcell::files::checkpoint;
use wetcell::files::state;

/// Cases per property: enough to hit every field of the small inputs
/// several times; about a second each.
const CASES: u32 = 256;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: CASES,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// One damage to a text or file.
#[derive(Clone, Debug)]
enum Damage {
    Replace(usize, u8),
    Insert(usize, u8),
    Remove(usize),
    DropLine(usize),
    DoubleLine(usize),
    Truncate(usize),
}

fn damage() -> impl Strategy<Value = Vec<Damage>> {
    let one = prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Damage::Replace(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Damage::Insert(i, b)),
        any::<usize>().prop_map(Damage::Remove),
        any::<usize>().prop_map(Damage::DropLine),
        any::<usize>().prop_map(Damage::DoubleLine),
        any::<usize>().prop_map(Damage::Truncate),
    ];
    prop::collection::vec(one, 1..4)
}

fn apply(good: &[u8], damages: &[Damage]) -> Vec<u8> {
    let mut b = good.to_vec();
    for d in damages {
        let n = b.len().max(1);
        match *d {
            Damage::Replace(i, x) if !b.is_empty() => b[i % n] = x,
            Damage::Insert(i, x) => b.insert(i % (b.len() + 1), x),
            Damage::Remove(i) if !b.is_empty() => {
                b.remove(i % n);
            }
            Damage::DropLine(i) | Damage::DoubleLine(i) => {
                let mut lines: Vec<Vec<u8>> =
                    b.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect();
                let k = i % lines.len();
                if matches!(d, Damage::DropLine(_)) {
                    lines.remove(k);
                } else {
                    let l = lines[k].clone();
                    lines.insert(k, l);
                }
                b = lines.join(&b'\n');
            }
            Damage::Truncate(i) => b.truncate(i % n),
            _ => {}
        }
    }
    b
}

/// FNV-1a, as the checkpoint's trailer (to reseal damaged bodies so that
/// the decoder's later checks are reached, not only its hash check).
fn fnv1a(b: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &x in b {
        h ^= x as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

fn good_case() -> String {
    std::fs::read_to_string(crate::root().join("tests/cases/good/shear-cell.toml")).unwrap()
}

/// A small valid state (three particles of the tiny cell's case).
fn good_state() -> Vec<u8> {
    let text = std::fs::read_to_string(crate::root().join("tests/data/tiny-cell.toml")).unwrap();
    let c = case::parse("tiny-cell.toml", &text).unwrap();
    let p = |id: u64, x: f64| wetcell_engine::ParticleInit {
        id,
        radius: 0.5 * c.d_min,
        density: c.spec.particles.density,
        position: wetcell_engine::DVec3::new(x, 0.001, 0.0),
        velocity: wetcell_engine::DVec3::ZERO,
        spin: wetcell_engine::DVec3::ZERO,
        motion: wetcell_engine::Motion::Free,
    };
    let st = state::State {
        case_name: c.spec.name.clone(),
        case_toml: c.to_toml(),
        time: 0.0,
        particles: vec![p(0, 0.004), p(1, 0.006), p(2, 0.008)],
        groups: vec![
            state::Group::Inner,
            state::Group::Mobile,
            state::Group::Outer,
        ],
    };
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("state.csv");
    state::write(&f, &st).unwrap();
    std::fs::read(&f).unwrap()
}

/// A small valid checkpoint: three touching spheres after a few steps (so
/// that the neighbour list and its springs are not empty).
fn good_checkpoint() -> Vec<u8> {
    use wetcell_engine::{DVec3, Motion, ParticleInit, Particles, Simulation};
    static CP: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    CP.get_or_init(|| {
        let text =
            std::fs::read_to_string(crate::root().join("tests/cases/good/base.toml")).unwrap();
        let c = case::parse("base.toml", &text).unwrap();
        let cfg = wetcell::cell::setup::engine_config(&c, 1);
        let inits: Vec<ParticleInit> = (0..3)
            .map(|k| ParticleInit {
                id: k,
                radius: 1e-3,
                density: 2000.0,
                position: DVec3::new(1.9e-3 * k as f64, 0.0, 0.0),
                velocity: DVec3::new(0.0, 0.01 * k as f64, 0.0),
                spin: DVec3::ZERO,
                motion: Motion::Free,
            })
            .collect();
        let mut sim = Simulation::new(cfg, Particles::from_inits(&inits)).unwrap();
        sim.run(5).unwrap();
        checkpoint::encode(
            &sim.checkpoint(),
            &checkpoint::Owner {
                run_id: "0123456789abcdef".into(),
                series_sha256: "ab".repeat(32),
            },
        )
    })
    .clone()
}

fn names_the_file(err: &str, file: &Path) -> bool {
    err.contains(&file.display().to_string())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn case_parser_survives_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = case::parse("fuzz.toml", &text) {
            prop_assert!(e.to_string().contains("fuzz.toml"), "{e}");
        }
    }

    #[test]
    fn case_parser_survives_damaged_cases(d in damage()) {
        let text = String::from_utf8_lossy(&apply(good_case().as_bytes(), &d)).to_string();
        match case::parse("damaged.toml", &text) {
            Ok(c) => prop_assert!(c.dt > 0.0 && c.dt.is_finite()),
            Err(e) => prop_assert!(e.to_string().contains("damaged.toml"), "{e}"),
        }
    }

    #[test]
    fn state_reader_survives_damaged_and_arbitrary_files(
        d in damage(),
        junk in prop::collection::vec(any::<u8>(), 0..400),
    ) {
        let dir = tempfile::tempdir().unwrap();
        for (name, bytes) in [("damaged.csv", apply(&good_state(), &d)), ("junk.csv", junk)] {
            let f = dir.path().join(name);
            std::fs::write(&f, &bytes).unwrap();
            match state::read(&f) {
                Ok(st) => prop_assert!(st.particles.iter().all(|p| p.radius > 0.0
                    && p.position.is_finite() && p.velocity.is_finite())),
                Err(e) => prop_assert!(names_the_file(&format!("{e:#}"), &f), "{e:#}"),
            }
        }
    }

    #[test]
    fn checkpoint_reader_survives_damaged_and_arbitrary_bytes(
        d in damage(),
        junk in prop::collection::vec(any::<u8>(), 0..400),
    ) {
        let f = Path::new("fuzz-checkpoint.bin");
        let good = good_checkpoint();
        let body = apply(&good[..good.len() - 8], &d);
        let mut resealed = body.clone();
        resealed.extend_from_slice(&fnv1a(&body).to_le_bytes());
        for bytes in [apply(&good, &d), resealed, junk] {
            if let Err(e) = checkpoint::decode(&bytes, f) {
                prop_assert!(names_the_file(&format!("{e:#}"), f), "{e:#}");
            }
        }
    }

    #[test]
    fn dump_parsers_survive_damaged_outputs(d in damage(), which in 0usize..10) {
        let (code, parser, file) = [
            ("liggghts", "liggghts::trajectory", "liggghts/dump.wetcell"),
            ("liggghts", "liggghts::torques", "liggghts/torque.txt"),
            ("liggghts", "liggghts::snapshots/particles", "liggghts/snap.particles"),
            ("yade", "yade::parse_trajectory", "yade/trajectory.txt"),
            ("yade", "yade::parse_torques", "yade/torque.txt"),
            ("yade", "yade::parse_snapshot/particles", "yade/snap_particles_00001.txt"),
            ("lammps", "lammps::trajectory", "lammps/dump.wetcell"),
            ("lammps", "lammps::torques", "lammps/torque.txt"),
            ("lammps", "lammps::snapshots/contacts", "lammps/snap.contacts"),
            ("lammps", "lammps::screen", "lammps/screen.txt"),
        ][which];
        let job = crate::output_corpus::job(
            &format!("fuzz-{code}"),
            if code == "yade" { 30 } else { 20 },
        );
        let good_path = crate::output_corpus::corpus().join(file);
        let dir = tempfile::tempdir().unwrap();
        let name = good_path.file_name().unwrap();
        let f = dir.path().join(name);
        std::fs::write(&f, apply(&std::fs::read(&good_path).unwrap(), &d)).unwrap();
        if parser.starts_with("yade::parse_snapshot") {
            let partner = good_path.with_file_name("snap_contacts_00001.txt");
            std::fs::copy(&partner, dir.path().join("snap_contacts_00001.txt")).unwrap();
        }
        // `run` also asserts that an accepted file gives consistent tables.
        if let Err(e) = crate::output_corpus::run(&job, parser, &f) {
            // It names the damaged file, or the good partner it was read with.
            let shown = e.to_string();
            prop_assert!(
                shown.contains(&dir.path().display().to_string())
                    || shown.contains(&crate::output_corpus::corpus().display().to_string()),
                "{shown}"
            );
        }
    }
}
