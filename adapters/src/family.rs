//! What LIGGGHTS and LAMMPS share (LIGGGHTS is a fork of LAMMPS from 2011):
//! the data file with particles and velocities, id groups, plane walls on
//! a coordinate axis, the prescribed motions, the torque print, the
//! trajectory and particle dumps with their parsers, and the loop time of
//! the log. Each adapter writes its own pair style, wall fix and contact
//! dump around these; the lines written here are the same in both.

use crate::dump;
use crate::{AdapterError, Job, Outputs, SnapParticle, Snapshot, TorqueTable, Trajectory};
use std::fmt::Write as _;
use std::path::Path;
use wetcell_engine::{Boundary, DVec3, Motion, Wall};

/// The files of a run folder, named alike for both programs (each
/// program's log has its own name: `liggghts::LOG`, `lammps::LOG`).
pub mod files {
    /// The input deck.
    pub const DECK: &str = "in.wetcell";
    /// The data file with the particles ([`super::data_file`]).
    pub const DATA: &str = "particles.data";
    /// The trajectory dump ([`super::trajectory_dump`]).
    pub const DUMP: &str = "dump.wetcell";
    /// The program's screen output.
    pub const SCREEN: &str = "screen.txt";
    /// The torque print ([`super::torque_print`]), flushed row by row: the
    /// progress file.
    pub const TORQUE: &str = "torque.txt";
    /// The particle snapshot dump ([`super::particle_dump`]).
    pub const SNAP_PARTICLES: &str = "snap.particles";
    /// The contact snapshot dump.
    pub const SNAP_CONTACTS: &str = "snap.contacts";
}
use files::*;

/// Why a job in a box periodic in x and y cannot be translated, if it
/// cannot: both decks wrap plain runs only (no explicit bounds, torque
/// groups or snapshots).
pub fn periodic_box_mismatch(job: &Job) -> Option<&'static str> {
    (matches!(job.config.boundary, Boundary::PeriodicXY { .. })
        && (job.config.bounds.is_some()
            || !job.torque_groups.is_empty()
            || job.snapshot_every > 0))
        .then_some(
            "a periodic x-y box is translated for plain runs only (no explicit bounds, torque groups or snapshots)",
        )
}

/// Write a job's deck and data file into `dir` ([`files::DECK`],
/// [`files::DATA`]).
pub fn write_deck(dir: &Path, deck: String, data: String) -> Result<(), AdapterError> {
    for (name, text) in [(DECK, deck), (DATA, data)] {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|e| AdapterError::io(&p, e))?;
    }
    Ok(())
}

/// The outputs `job` asks for, read from the files of `dir`: the
/// trajectory dump, and the torques and snapshots with the program's own
/// parsers (their rows differ: LAMMPS prints the torques at step 0 too, and
/// the two contact dumps have other columns).
pub fn parse_outputs(
    job: &Job,
    dir: &Path,
    torques: fn(&Job, &Path) -> Result<TorqueTable, AdapterError>,
    snapshots: fn(&Job, &Path, &Path) -> Result<Vec<Snapshot>, AdapterError>,
) -> Result<Outputs, AdapterError> {
    let mut out = Outputs::default();
    if job.trajectory {
        let p = dir.join(DUMP);
        out.trajectory = Some(trajectory(job, &p, &read_dump(&p)?)?);
    }
    if !job.torque_groups.is_empty() {
        out.torques = Some(torques(job, &dir.join(TORQUE))?);
    }
    if job.snapshot_every > 0 {
        out.snapshots = snapshots(job, &dir.join(SNAP_PARTICLES), &dir.join(SNAP_CONTACTS))?;
    }
    Ok(out)
}

/// A number as both programs read it back exactly (Rust's shortest
/// round-trip form with an exponent).
pub fn g(x: f64) -> String {
    format!("{x:e}")
}

/// The loop time of the last `run` of a log (`Loop time of T on P procs for
/// N steps with M atoms`): T in s and N; `None` without such a line. This is
/// the time stepping took, without start-up and input.
pub fn loop_time(log: &str) -> Option<(f64, u64)> {
    log.lines().rev().find_map(|l| {
        let rest = l.trim().strip_prefix("Loop time of ")?;
        let mut w = rest.split_whitespace();
        let t: f64 = w.next()?.parse().ok()?;
        let steps = rest
            .split(" for ")
            .nth(1)?
            .split_whitespace()
            .next()?
            .parse()
            .ok()?;
        Some((t, steps))
    })
}

/// A plane wall whose normal is a coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimitivePlane {
    /// Axis of the normal: 0 x, 1 y, 2 z.
    pub axis: usize,
    /// Position of the plane on that axis, m.
    pub position: f64,
    /// Whether the normal points along +axis (the material above the plane).
    pub positive: bool,
}

impl PrimitivePlane {
    /// The wall style: `xplane`, `yplane` or `zplane`.
    pub fn style(&self) -> &'static str {
        ["xplane", "yplane", "zplane"][self.axis]
    }
}

/// The job's walls as planes on a coordinate axis, with every free
/// particle's centre on the inside. The planes of both programs push
/// particles away from both of their sides; the native plane bounds a half
/// space, so the two agree while centres stay inside. Anything else is
/// refused with the reason, `code` naming the program.
pub fn planes(
    job: &Job,
    code: &str,
    unsupported: &dyn Fn(String) -> AdapterError,
) -> Result<Vec<PrimitivePlane>, AdapterError> {
    let mut out = Vec::new();
    for (w, wall) in job.config.walls.iter().enumerate() {
        let (point, normal) = match *wall {
            Wall::Plane { point, normal } => (point, normal),
            Wall::Cylinder { .. } => {
                return Err(unsupported(format!(
                    "wall {w}: cylinder walls are not translated yet ({code}'s cylinder wall acts on both sides of the cylinder; untested)"
                )))
            }
        };
        let n = normal.to_array();
        let Some(axis) =
            (0..3).find(|&k| n[k].abs() == 1.0 && (0..3).all(|j| j == k || n[j] == 0.0))
        else {
            return Err(unsupported(format!(
                "wall {w}: a plane with normal ({}, {}, {}): {code}'s plane walls (xplane, yplane, zplane) have a coordinate axis as normal; other planes need a mesh, which is not translated",
                n[0], n[1], n[2]
            )));
        };
        for (k, p) in job.particles.iter().enumerate() {
            if p.motion.is_free() && (p.position - point).dot(normal) <= 0.0 {
                return Err(unsupported(format!(
                    "wall {w}: particle {k} starts with its centre behind the plane; {code}'s plane acts on both sides, the native plane on its inside only"
                )));
            }
        }
        out.push(PrimitivePlane {
            axis,
            position: point.to_array()[axis],
            positive: n[axis] > 0.0,
        });
    }
    Ok(out)
}

/// Refusals both programs share: motions they cannot express and an empty
/// job.
pub fn check_motions(
    job: &Job,
    unsupported: &dyn Fn(String) -> AdapterError,
) -> Result<(), AdapterError> {
    let mut omegas = Vec::new();
    for p in &job.particles {
        if let Motion::Prescribed { velocity, omega_z } = p.motion {
            if velocity != DVec3::ZERO && omega_z != 0.0 {
                return Err(unsupported(
                    "a prescribed motion that both translates and rotates is not translated".into(),
                ));
            }
            if omega_z != 0.0 {
                omegas.push(omega_z);
            }
        }
    }
    if omegas.iter().any(|&w| w != omegas[0]) {
        return Err(unsupported(
            "prescribed rotations must share one rate".into(),
        ));
    }
    if job.particles.is_empty() {
        return Err(unsupported("no particles".into()));
    }
    Ok(())
}

/// The data file of a job (atom k+1 is particle k; one atom type): the box,
/// `Atoms` as `id type diameter density x y z` (LIGGGHTS' `granular` and
/// LAMMPS' `sphere` styles) and `Velocities` as `id vx vy vz wx wy wz`.
/// The box is the job's bounds, else the particles and planes with a margin
/// of 20 largest radii; a box periodic in x and y is the native domain
/// `[0, lx) x [0, ly)` with positions wrapped into it. Returns the data and
/// whether the box is periodic in x and y.
pub fn data_file(job: &Job, walls: &[PrimitivePlane]) -> (String, bool) {
    let c = &job.config;
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let mut rmax: f64 = 0.0;
    for p in &job.particles {
        lo = lo.min(p.position);
        hi = hi.max(p.position);
        rmax = rmax.max(p.radius);
    }
    let margin = 20.0 * rmax.max(1e-6);
    for w in walls {
        // Keep every plane inside the box.
        let mut a = lo.to_array();
        let mut b = hi.to_array();
        a[w.axis] = a[w.axis].min(w.position);
        b[w.axis] = b[w.axis].max(w.position);
        lo = DVec3::from_array(a);
        hi = DVec3::from_array(b);
    }
    let (mut lo, mut hi) = match c.bounds {
        Some(b) => b,
        None => (lo - DVec3::splat(margin), hi + DVec3::splat(margin)),
    };
    let periodic = match c.boundary {
        Boundary::PeriodicXY { lx, ly } => {
            (lo.x, hi.x, lo.y, hi.y) = (0.0, lx, 0.0, ly);
            Some((lx, ly))
        }
        _ => None,
    };
    let wrap = |x: DVec3| match periodic {
        Some((lx, ly)) => DVec3::new(x.x.rem_euclid(lx), x.y.rem_euclid(ly), x.z),
        None => x,
    };
    let mut data = String::new();
    let _ = writeln!(
        data,
        "wetcell job {} (generated)\n",
        crate::quote::comment(&job.name)
    );
    let _ = writeln!(data, "{} atoms\n1 atom types\n", job.particles.len());
    let _ = writeln!(
        data,
        "{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n",
        g(lo.x),
        g(hi.x),
        g(lo.y),
        g(hi.y),
        g(lo.z),
        g(hi.z)
    );
    let _ = writeln!(data, "Atoms\n");
    for (k, p) in job.particles.iter().enumerate() {
        let x = wrap(p.position);
        let _ = writeln!(
            data,
            "{} 1 {} {} {} {} {}",
            k + 1,
            g(2.0 * p.radius),
            g(p.density),
            g(x.x),
            g(x.y),
            g(x.z)
        );
    }
    let _ = writeln!(data, "\nVelocities\n");
    for (k, p) in job.particles.iter().enumerate() {
        // Moved atoms start with their prescribed velocity and spin (fix move
        // sets them from step 1 on; the step-0 forces need them too).
        let (v, w) = match p.motion {
            Motion::Free => (p.velocity, p.spin),
            Motion::Fixed => (DVec3::ZERO, DVec3::ZERO),
            Motion::Prescribed { velocity, omega_z } => (
                velocity + omega_z * DVec3::Z.cross(p.position),
                DVec3::new(0.0, 0.0, omega_z),
            ),
        };
        let _ = writeln!(
            data,
            "{} {} {} {} {} {} {}",
            k + 1,
            g(v.x),
            g(v.y),
            g(v.z),
            g(w.x),
            g(w.y),
            g(w.z)
        );
    }
    (data, periodic.is_some())
}

/// The atom ids (1-based) of the particles whose motion matches.
pub fn ids(job: &Job, f: &dyn Fn(&Motion) -> bool) -> Vec<String> {
    job.particles
        .iter()
        .enumerate()
        .filter(|(_, p)| f(&p.motion))
        .map(|(k, _)| (k + 1).to_string())
        .collect()
}

/// `group NAME id ...` in chunks of 500 ids (input lines are limited in
/// length). Repeating the command adds to the group: no helper groups, which
/// would run into the limit of 32 groups on large cells.
pub fn group(d: &mut String, name: &str, ids: &[String]) {
    for chunk in ids.chunks(500) {
        let _ = writeln!(d, "group {name} id {}", chunk.join(" "));
    }
}

/// The groups `walls` (fixed pairs excluded when the job asks), `rotating`
/// (`fix move rotate` about the z axis) and one group per translating
/// particle (`fix move linear`).
pub fn motions(d: &mut String, job: &Job) {
    let fixed = ids(job, &|m| !m.is_free());
    let rotating = ids(
        job,
        &|m| matches!(m, Motion::Prescribed { omega_z, .. } if *omega_z != 0.0),
    );
    let omega = job
        .particles
        .iter()
        .find_map(|p| match p.motion {
            Motion::Prescribed { omega_z, .. } => Some(omega_z),
            _ => None,
        })
        .unwrap_or(0.0);
    if !fixed.is_empty() {
        group(d, "walls", &fixed);
        if job.config.exclude_non_free_pairs {
            let _ = writeln!(d, "neigh_modify exclude group walls walls");
        }
    }
    if !rotating.is_empty() {
        group(d, "rotating", &rotating);
        let _ = writeln!(
            d,
            "fix spin rotating move rotate 0.0 0.0 0.0 0.0 0.0 1.0 {}",
            g(2.0 * std::f64::consts::PI / omega)
        );
    }
    for (k, p) in job.particles.iter().enumerate() {
        if let Motion::Prescribed { velocity, omega_z } = p.motion {
            if omega_z == 0.0 {
                let _ = writeln!(d, "group pm{} id {}", k + 1, k + 1);
                let _ = writeln!(
                    d,
                    "fix mv{} pm{} move linear {} {} {}",
                    k + 1,
                    k + 1,
                    g(velocity.x),
                    g(velocity.y),
                    g(velocity.z)
                );
            }
        }
    }
}

/// Gravity as `fix grav all gravity G vector ...` (nothing without gravity).
pub fn gravity(d: &mut String, job: &Job) {
    let gv = job.config.gravity;
    if gv.length() > 0.0 {
        let u = gv.normalize();
        let _ = writeln!(
            d,
            "fix grav all gravity {} vector {} {} {}",
            g(gv.length()),
            g(u.x),
            g(u.y),
            g(u.z)
        );
    }
}

/// The trajectory dump (`dump custom` of ids, positions, velocities, spins
/// and forces at `%.17g`, sorted by id) into `file` every job output;
/// `format` is the `dump_modify` keyword of a whole-line format (LIGGGHTS
/// `format`, LAMMPS `format line`).
pub fn trajectory_dump(d: &mut String, job: &Job, file: &str, format: &str) {
    if job.trajectory {
        let cols = "id x y z vx vy vz omegax omegay omegaz fx fy fz";
        let _ = writeln!(d, "dump d1 all custom {} {file} {cols}", job.every.max(1));
        let _ = writeln!(
            d,
            "dump_modify d1 sort id {format} \"%d{}\"",
            " %.17g".repeat(12)
        );
    }
}

/// The torque about z on each torque group, `sum of x fy - y fx + tqz`, and
/// the angular momentum `L_z = m (x v_y - y v_x) + (2/5) m r^2 omega_z` of
/// the momentum group, printed by `fix print` into `file` every output
/// (LIGGGHTS' RESEARCH.md, case 2).
pub fn torque_print(d: &mut String, job: &Job, file: &str) {
    if job.torque_groups.is_empty() {
        return;
    }
    let _ = writeln!(d, "compute tq all property/atom tqx tqy tqz");
    let _ = writeln!(d, "variable tz atom x*fy-y*fx+c_tq[3]");
    let mut fields = vec!["$(step)".to_string()];
    for (k, (_, members)) in job.torque_groups.iter().enumerate() {
        let ids: Vec<String> = members.iter().map(|i| (i + 1).to_string()).collect();
        group(d, &format!("tg{k}"), &ids);
        let _ = writeln!(d, "compute T{k} tg{k} reduce sum v_tz");
        let _ = writeln!(d, "variable T{k} equal c_T{k}");
        fields.push(format!("${{T{k}}}"));
    }
    if !job.momentum_group.is_empty() {
        let ids: Vec<String> = job
            .momentum_group
            .iter()
            .map(|i| (i + 1).to_string())
            .collect();
        group(d, "lgroup", &ids);
        let _ = writeln!(d, "compute sp all property/atom radius omegaz");
        let _ = writeln!(
            d,
            "variable lz atom mass*(x*vy-y*vx)+0.4*mass*c_sp[1]*c_sp[1]*c_sp[2]"
        );
        let _ = writeln!(d, "compute Lz lgroup reduce sum v_lz");
        let _ = writeln!(d, "variable Lz equal c_Lz");
        fields.push("${Lz}".into());
    }
    let _ = writeln!(
        d,
        "fix tprint all print {} \"{}\" file {file} screen no title \"{}\"",
        job.every.max(1),
        fields.join(" "),
        torque_title(job)
    );
}

/// The title line of the `fix print` torque file: `# step`, the torque
/// groups' names and `L_z` where the job records the angular momentum.
pub fn torque_title(job: &Job) -> String {
    let mut names: Vec<&str> = job.torque_groups.iter().map(|g| g.0.as_str()).collect();
    if !job.momentum_group.is_empty() {
        names.push("L_z");
    }
    format!("# step {}", names.join(" "))
}

/// The particle snapshot dump (`dump custom id radius x y z vx vy vz omegax
/// omegay omegaz` at `%.17g`, sorted by id) into `file` every
/// `snapshot_every` steps (`format` as for [`trajectory_dump`]).
pub fn particle_dump(d: &mut String, job: &Job, file: &str, format: &str) {
    let cols = "id radius x y z vx vy vz omegax omegay omegaz";
    let _ = writeln!(
        d,
        "dump snp all custom {} {file} {cols}",
        job.snapshot_every
    );
    let _ = writeln!(
        d,
        "dump_modify snp sort id {format} \"%d{}\"",
        " %.17g".repeat(10)
    );
}

/// The trajectory of a job from its dump frames (atom k+1 = particle k).
pub fn trajectory(
    job: &Job,
    file: &Path,
    frames: &[dump::Frame],
) -> Result<Trajectory, AdapterError> {
    let n = job.particles.len();
    let expected = job.steps / job.every.max(1) + 1;
    if frames.len() as u64 != expected {
        return Err(AdapterError::Parse {
            file: file.to_path_buf(),
            line: 0,
            message: format!(
                "{} frames, expected {expected} (run cut short?)",
                frames.len()
            ),
        });
    }
    let mut t = Trajectory::default();
    for f in frames {
        let col = |name: &str| {
            f.col(name).ok_or_else(|| AdapterError::Parse {
                file: file.to_path_buf(),
                line: 0,
                message: format!("frame of step {} has no column `{name}`", f.step),
            })
        };
        let c: Vec<usize> = [
            "id", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz", "fx", "fy", "fz",
        ]
        .iter()
        .map(|s| col(s))
        .collect::<Result<_, _>>()?;
        if f.rows.len() != n {
            return Err(AdapterError::Parse {
                file: file.to_path_buf(),
                line: 0,
                message: format!(
                    "frame of step {} has {} atoms, the job {n}",
                    f.step,
                    f.rows.len()
                ),
            });
        }
        let v3 = |r: &Vec<f64>, k: usize| DVec3::new(r[c[k]], r[c[k + 1]], r[c[k + 2]]);
        let mut pos = vec![DVec3::ZERO; n];
        let mut vel = vec![DVec3::ZERO; n];
        let mut spin = vec![DVec3::ZERO; n];
        let mut force = vec![DVec3::ZERO; n];
        let mut seen = vec![false; n];
        for r in &f.rows {
            let idf = r[c[0]];
            let id = idf as usize;
            if idf.fract() != 0.0 || id == 0 || id > n || seen[id - 1] {
                return Err(AdapterError::Parse {
                    file: file.to_path_buf(),
                    line: 0,
                    message: format!(
                        "frame of step {} has atom id {idf} outside 1..={n} or twice",
                        f.step
                    ),
                });
            }
            seen[id - 1] = true;
            pos[id - 1] = v3(r, 1);
            vel[id - 1] = v3(r, 4);
            spin[id - 1] = v3(r, 7);
            force[id - 1] = v3(r, 10);
        }
        t.t.push(f.step as f64 * job.config.dt);
        t.pos.push(pos);
        t.vel.push(vel);
        t.spin.push(spin);
        t.force.push(force);
    }
    Ok(t)
}

/// Read and parse a dump file.
pub fn read_dump(path: &Path) -> Result<Vec<dump::Frame>, AdapterError> {
    let bytes = std::fs::read(path).map_err(|e| AdapterError::io(path, e))?;
    dump::parse(path, &bytes)
}

/// The 0-based particle index of an atom id of a frame of `file`.
pub fn atom_index(file: &Path, step: u64, id: f64, n: usize) -> Result<usize, AdapterError> {
    let k = id as usize;
    if id.fract() != 0.0 || k == 0 || k > n {
        return Err(AdapterError::Parse {
            file: file.to_path_buf(),
            line: 0,
            message: format!("frame of step {step}: atom id {id} outside 1..={n}"),
        });
    }
    Ok(k - 1)
}

/// Both snapshot dumps' frames, checked for their count (`steps /
/// snapshot_every + 1`, step 0 included) and matching steps.
pub fn snapshot_frames(
    job: &Job,
    particles: &Path,
    contacts: &Path,
) -> Result<(Vec<dump::Frame>, Vec<dump::Frame>), AdapterError> {
    let pf = read_dump(particles)?;
    let cf = read_dump(contacts)?;
    let expected = job.steps / job.snapshot_every.max(1) + 1;
    for (file, frames) in [(particles, &pf), (contacts, &cf)] {
        if frames.len() as u64 != expected {
            return Err(AdapterError::Parse {
                file: file.to_path_buf(),
                line: 0,
                message: format!(
                    "{} frames, expected {expected} (run cut short?)",
                    frames.len()
                ),
            });
        }
    }
    for (fp, fc) in pf.iter().zip(&cf) {
        if fp.step != fc.step {
            return Err(AdapterError::Parse {
                file: contacts.to_path_buf(),
                line: 0,
                message: format!(
                    "frame of step {} where {} has step {}",
                    fc.step,
                    particles.display(),
                    fp.step
                ),
            });
        }
    }
    Ok((pf, cf))
}

/// The particles of one frame of the particle snapshot dump.
pub fn snapshot_particles(
    job: &Job,
    file: &Path,
    fp: &dump::Frame,
) -> Result<Vec<SnapParticle>, AdapterError> {
    let n = job.particles.len();
    let bad = |message: String| AdapterError::Parse {
        file: file.to_path_buf(),
        line: 0,
        message,
    };
    let names = [
        "id", "radius", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz",
    ];
    let c: Vec<usize> = names
        .iter()
        .map(|s| {
            fp.col(s)
                .ok_or_else(|| bad(format!("frame of step {} has no column `{s}`", fp.step)))
        })
        .collect::<Result<_, _>>()?;
    let mut seen = vec![false; n];
    let mut out = Vec::with_capacity(fp.rows.len());
    for r in &fp.rows {
        let v3 = |k: usize| DVec3::new(r[c[k]], r[c[k + 1]], r[c[k + 2]]);
        let i = atom_index(file, fp.step, r[c[0]], n)?;
        if std::mem::replace(&mut seen[i], true) {
            return Err(bad(format!(
                "frame of step {}: atom id {} twice",
                fp.step,
                i + 1
            )));
        }
        out.push(SnapParticle {
            index: i,
            radius: r[c[1]],
            pos: v3(2),
            vel: v3(5),
            spin: v3(8),
        });
    }
    Ok(out)
}
