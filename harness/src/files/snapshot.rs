//! A run's particle and contact snapshots: one schema for every code, one
//! writer and one reader (`RUN/snapshots/particles_KKKKK.csv`,
//! `RUN/snapshots/contacts_KKKKK.csv`). Every float is written in the
//! shortest form that reads back to the same number (the csv crate's
//! serializer), so nothing is lost between a run and its report.
//!
//! `particles_KKKKK.csv`:
//! `id,group,radius_m,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,t_s`
//!
//! `contacts_KKKKK.csv`, one row per interaction of the force evaluation of
//! the snapshot step, in the frame of the first particle:
//! `id_i,id_j,cx_m,cy_m,cz_m,nx,ny,nz,fn_N,fb_N,ftx_N,fty_N,ftz_N,fx_N,fy_N,fz_N,bx_m,by_m,bz_m,overlap_m,bridge`
//! where `c` is the contact point, `n` the unit normal from i to j, `fn` the
//! normal spring-dashpot force (repulsive positive), `fb` the bridge force
//! (attractive positive), `ft` the tangential force on i, `f` the total
//! force on i, `b` the branch vector from i to j, `overlap` negative for the
//! gap of a stretched bridge, `bridge` 1 when a bridge is formed. Contacts
//! with a geometric (backing) wall have `id_j = -1`. The native engine fills
//! every column; a code whose output gives only the total force, the branch
//! and the overlap (LIGGGHTS, YADE, LAMMPS) leaves the others empty.

use crate::files::output::AtomicFile;
use crate::files::state::Group;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use wetcell_adapters::{SnapContact, SnapParticle, Snapshot};
use wetcell_engine::{DVec3, Partner, Simulation};

/// One particle of a snapshot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParticleRow {
    /// Particle id (the engine's id; the job's index for an external code).
    pub id: i64,
    /// Group name (`mobile`, `inner`, `outer`, ...; `unknown` where the
    /// writer had no groups).
    pub group: String,
    /// Radius, m.
    pub radius_m: f64,
    /// Position x, m.
    pub x_m: f64,
    /// Position y, m.
    pub y_m: f64,
    /// Position z, m.
    pub z_m: f64,
    /// Velocity x, m/s.
    pub vx_m_s: f64,
    /// Velocity y, m/s.
    pub vy_m_s: f64,
    /// Velocity z, m/s.
    pub vz_m_s: f64,
    /// Spin x, rad/s.
    pub wx_rad_s: f64,
    /// Spin y, rad/s.
    pub wy_rad_s: f64,
    /// Spin z, rad/s.
    pub wz_rad_s: f64,
    /// Time, s.
    pub t_s: f64,
}

/// One interaction of a snapshot (see the module documentation).
#[allow(non_snake_case)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactRow {
    /// First particle id.
    pub id_i: i64,
    /// Second particle id, -1 for a geometric wall.
    pub id_j: i64,
    /// Contact point x, m.
    #[serde(default)]
    pub cx_m: Option<f64>,
    /// Contact point y, m.
    #[serde(default)]
    pub cy_m: Option<f64>,
    /// Contact point z, m.
    #[serde(default)]
    pub cz_m: Option<f64>,
    /// Unit normal from i to j, x.
    #[serde(default)]
    pub nx: Option<f64>,
    /// Unit normal, y.
    #[serde(default)]
    pub ny: Option<f64>,
    /// Unit normal, z.
    #[serde(default)]
    pub nz: Option<f64>,
    /// Normal spring-dashpot force, N (repulsive positive).
    #[serde(default)]
    pub fn_N: Option<f64>,
    /// Bridge force, N (attractive positive).
    #[serde(default)]
    pub fb_N: Option<f64>,
    /// Tangential force on i, x, N.
    #[serde(default)]
    pub ftx_N: Option<f64>,
    /// Tangential force on i, y, N.
    #[serde(default)]
    pub fty_N: Option<f64>,
    /// Tangential force on i, z, N.
    #[serde(default)]
    pub ftz_N: Option<f64>,
    /// Total force on i, x, N.
    pub fx_N: f64,
    /// Total force on i, y, N.
    pub fy_N: f64,
    /// Total force on i, z, N.
    pub fz_N: f64,
    /// Branch vector from i to j, x, m.
    pub bx_m: f64,
    /// Branch vector, y, m.
    pub by_m: f64,
    /// Branch vector, z, m.
    pub bz_m: f64,
    /// Overlap, m (negative: the gap of a stretched bridge).
    pub overlap_m: f64,
    /// 1 when a bridge is formed.
    #[serde(default)]
    pub bridge: Option<u8>,
}

/// The two files of snapshot `k` in `run/snapshots`.
pub fn paths(run: &Path, k: u64) -> (PathBuf, PathBuf) {
    let d = run.join("snapshots");
    (
        d.join(format!("particles_{k:05}.csv")),
        d.join(format!("contacts_{k:05}.csv")),
    )
}

fn write_rows<T: Serialize>(path: &Path, rows: &[T], header: &str) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    {
        let mut w = csv::WriterBuilder::new()
            .has_headers(true)
            .from_writer(&mut f);
        if rows.is_empty() {
            // No rows: the header alone, so a reader still finds its columns.
            w.write_record(header.split(','))
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        for r in rows {
            w.serialize(r)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        w.flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    f.commit()
}

/// Header of a particle file.
pub const PARTICLES_HEADER: &str =
    "id,group,radius_m,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,t_s";
/// Header of a contact file.
pub const CONTACTS_HEADER: &str = "id_i,id_j,cx_m,cy_m,cz_m,nx,ny,nz,fn_N,fb_N,ftx_N,fty_N,ftz_N,fx_N,fy_N,fz_N,bx_m,by_m,bz_m,overlap_m,bridge";

/// Write snapshot `k` of a run (creating `run/snapshots`), each file
/// atomically.
pub fn write(run: &Path, k: u64, particles: &[ParticleRow], contacts: &[ContactRow]) -> Result<()> {
    let d = run.join("snapshots");
    std::fs::create_dir_all(&d).with_context(|| format!("cannot create {}", d.display()))?;
    let (pp, pc) = paths(run, k);
    // With rows, the csv serializer writes the header from the field names;
    // the constants are the same names (checked by a test).
    write_rows(&pp, particles, PARTICLES_HEADER)?;
    write_rows(&pc, contacts, CONTACTS_HEADER)
}

fn read_rows<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = Vec::new();
    for (k, rec) in r.deserialize().enumerate() {
        out.push(rec.with_context(|| format!("{}:{}", path.display(), k + 2))?);
    }
    Ok(out)
}

/// Read snapshot `k` of a run. Errors name the file and line.
pub fn read(run: &Path, k: u64) -> Result<(Vec<ParticleRow>, Vec<ContactRow>)> {
    let (pp, pc) = paths(run, k);
    Ok((read_rows(&pp)?, read_rows(&pc)?))
}

/// The rows of the native engine's state after a recorded step: particles
/// by engine id with their groups, and every interaction with all columns.
pub fn rows_of_sim(sim: &Simulation, groups: &[Group]) -> (Vec<ParticleRow>, Vec<ContactRow>) {
    let p = &sim.particles;
    let t = sim.time();
    let particles = groups
        .iter()
        .enumerate()
        .take(p.len())
        .map(|(i, g)| {
            particle_row(
                p.id[i] as i64,
                g.name(),
                p.radius[i],
                p.pos[i],
                p.vel[i],
                p.spin[i],
                t,
            )
        })
        .collect();
    let contacts = sim
        .contact_records()
        .iter()
        .map(|r| {
            let id_j = match r.partner {
                Partner::Particle { j, .. } => p.id[j as usize] as i64,
                Partner::Wall(_) => -1,
            };
            let (c, n, ft) = (r.point, r.normal, r.tangential_force);
            ContactRow {
                id_i: p.id[r.i as usize] as i64,
                id_j,
                cx_m: Some(c.x),
                cy_m: Some(c.y),
                cz_m: Some(c.z),
                nx: Some(n.x),
                ny: Some(n.y),
                nz: Some(n.z),
                fn_N: Some(r.normal_force),
                fb_N: Some(r.bridge_force),
                ftx_N: Some(ft.x),
                fty_N: Some(ft.y),
                ftz_N: Some(ft.z),
                bridge: Some(u8::from(r.bridge)),
                ..common_contact(id_j, r.force, r.branch, r.overlap)
            }
        })
        .collect();
    (particles, contacts)
}

fn particle_row(
    id: i64,
    group: &str,
    radius: f64,
    x: DVec3,
    v: DVec3,
    w: DVec3,
    t: f64,
) -> ParticleRow {
    ParticleRow {
        id,
        group: group.to_string(),
        radius_m: radius,
        x_m: x.x,
        y_m: x.y,
        z_m: x.z,
        vx_m_s: v.x,
        vy_m_s: v.y,
        vz_m_s: v.z,
        wx_rad_s: w.x,
        wy_rad_s: w.y,
        wz_rad_s: w.z,
        t_s: t,
    }
}

fn common_contact(id_j: i64, f: DVec3, b: DVec3, overlap: f64) -> ContactRow {
    ContactRow {
        id_i: 0,
        id_j,
        cx_m: None,
        cy_m: None,
        cz_m: None,
        nx: None,
        ny: None,
        nz: None,
        fn_N: None,
        fb_N: None,
        ftx_N: None,
        fty_N: None,
        ftz_N: None,
        fx_N: f.x,
        fy_N: f.y,
        fz_N: f.z,
        bx_m: b.x,
        by_m: b.y,
        bz_m: b.z,
        overlap_m: overlap,
        bridge: None,
    }
}

/// The rows of a code's snapshot in the common tables (ids are the job's
/// particle indices, the state file's order); `groups` by that index.
pub fn rows_of_snapshot(
    snap: &Snapshot,
    groups: Option<&[Group]>,
) -> (Vec<ParticleRow>, Vec<ContactRow>) {
    let particles = snap
        .particles
        .iter()
        .map(|p| {
            let g = groups
                .and_then(|g| g.get(p.index))
                .map(|g| g.name())
                .unwrap_or("unknown");
            particle_row(p.index as i64, g, p.radius, p.pos, p.vel, p.spin, snap.t)
        })
        .collect();
    let contacts = snap
        .contacts
        .iter()
        .map(|c| ContactRow {
            id_i: c.i as i64,
            ..common_contact(c.j as i64, c.force, c.branch, c.overlap)
        })
        .collect();
    (particles, contacts)
}

/// Rows read back into a code's snapshot of a job of `n` particles (ids
/// are its indices; wall contacts, `id_j = -1`, are not particle pairs and
/// are left out). `what` names the snapshot in errors.
pub fn to_snapshot(
    particles: &[ParticleRow],
    contacts: &[ContactRow],
    n: usize,
    what: &str,
) -> Result<Snapshot> {
    let index = |v: i64| -> Result<usize> {
        anyhow::ensure!(
            v >= 0 && (v as usize) < n,
            "{what}: particle id {v} outside 0..{n}"
        );
        Ok(v as usize)
    };
    let mut s = Snapshot {
        t: particles.first().map(|r| r.t_s).unwrap_or(0.0),
        ..Default::default()
    };
    for r in particles {
        s.particles.push(SnapParticle {
            index: index(r.id)?,
            radius: r.radius_m,
            pos: DVec3::new(r.x_m, r.y_m, r.z_m),
            vel: DVec3::new(r.vx_m_s, r.vy_m_s, r.vz_m_s),
            spin: DVec3::new(r.wx_rad_s, r.wy_rad_s, r.wz_rad_s),
        });
    }
    for r in contacts.iter().filter(|r| r.id_j >= 0) {
        s.contacts.push(SnapContact {
            i: index(r.id_i)?,
            j: index(r.id_j)?,
            force: DVec3::new(r.fx_N, r.fy_N, r.fz_N),
            branch: DVec3::new(r.bx_m, r.by_m, r.bz_m),
            overlap: r.overlap_m,
        });
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Vec<ParticleRow>, Vec<ContactRow>) {
        let p = vec![
            particle_row(
                0,
                "mobile",
                1.1e-3,
                DVec3::new(0.1 + 0.2, -1.0 / 3.0, 1e-300),
                DVec3::new(f64::MIN_POSITIVE, 2.0f64.sqrt(), -0.0),
                DVec3::new(1e22, 123456.789, 5e-324),
                0.1 * 3.0,
            ),
            particle_row(7, "outer", 1.1e-3, DVec3::X, DVec3::Y, DVec3::Z, 0.3),
        ];
        let mut full = common_contact(7, DVec3::new(1.0 / 7.0, 2.0, 3.0), DVec3::X * 2.2e-3, -1e-5);
        full.fn_N = Some(0.0);
        full.fb_N = Some(std::f64::consts::PI * 1e-4);
        full.bridge = Some(1);
        full.cx_m = Some(1.0 / 9.0);
        let c = vec![
            full,
            ContactRow {
                id_i: 7,
                ..common_contact(-1, DVec3::ONE, DVec3::ZERO, 1.0 / 3.0 * 1e-6)
            },
        ];
        (p, c)
    }

    /// Every float comes back bit for bit (regression: native snapshots
    /// were written with 11 significant digits), the common subset reads
    /// with empty native-only columns, and the headers are the constants.
    #[test]
    fn snapshot_rows_round_trip_bit_for_bit() {
        let dir = tempfile::tempdir().unwrap();
        let (p, c) = sample();
        write(dir.path(), 3, &p, &c).unwrap();
        let (p2, c2) = read(dir.path(), 3).unwrap();
        assert_eq!(p2, p);
        assert_eq!(c2, c);
        for (a, b) in p.iter().zip(&p2) {
            assert_eq!(a.x_m.to_bits(), b.x_m.to_bits());
            assert_eq!(a.vz_m_s.to_bits(), b.vz_m_s.to_bits());
            assert_eq!(a.wz_rad_s.to_bits(), b.wz_rad_s.to_bits());
        }
        let (pp, pc) = paths(dir.path(), 3);
        let first = |f: &Path| {
            std::fs::read_to_string(f)
                .unwrap()
                .lines()
                .next()
                .unwrap()
                .to_string()
        };
        assert_eq!(first(&pp), PARTICLES_HEADER);
        assert_eq!(first(&pc), CONTACTS_HEADER);
        // An empty snapshot keeps its header and reads back empty.
        write(dir.path(), 4, &p, &[]).unwrap();
        assert_eq!(first(&paths(dir.path(), 4).1), CONTACTS_HEADER);
        assert!(read(dir.path(), 4).unwrap().1.is_empty());
    }

    /// A file of the common nine contact columns (older runs of external
    /// codes) still reads, and a bad number is named with file and line.
    #[test]
    fn snapshot_reader_takes_the_common_subset_and_names_bad_lines() {
        let dir = tempfile::tempdir().unwrap();
        let (p, _) = sample();
        write(dir.path(), 1, &p, &[]).unwrap();
        let (_, pc) = paths(dir.path(), 1);
        std::fs::write(
            &pc,
            "id_i,id_j,fx_N,fy_N,fz_N,bx_m,by_m,bz_m,overlap_m\n0,7,1e-3,0,0,2.2e-3,0,0,1e-6\n",
        )
        .unwrap();
        let (_, c) = read(dir.path(), 1).unwrap();
        assert_eq!(c.len(), 1);
        assert_eq!((c[0].fx_N, c[0].fn_N, c[0].bridge), (1e-3, None, None));
        std::fs::write(
            &pc,
            "id_i,id_j,fx_N,fy_N,fz_N,bx_m,by_m,bz_m,overlap_m\n0,7,1e-3,0,0,2.2e-3,0,0,1e-6\n0,7,x,0,0,0,0,0,0\n",
        )
        .unwrap();
        let e = format!("{:#}", read(dir.path(), 1).unwrap_err());
        assert!(e.contains("contacts_00001.csv:3"), "{e}");
        let s = to_snapshot(&p, &c, 8, "snapshot 1").unwrap();
        assert_eq!(s.contacts.len(), 1);
        assert!(to_snapshot(&p, &c, 7, "snapshot 1")
            .unwrap_err()
            .to_string()
            .contains("outside 0..7"));
    }
}
