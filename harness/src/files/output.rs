//! Snapshot files of a run: particles and contacts as CSV (units in the
//! column names), particles as a ParaView VTU file.
//!
//! `particles_NNNNN.csv`:
//! `id,group,radius_m,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,t_s`
//!
//! `contacts_NNNNN.csv`, one row per interaction of the force evaluation of
//! the snapshot step, in the frame of the first particle:
//! `id_i,id_j,cx_m,cy_m,cz_m,nx,ny,nz,fn_N,fb_N,ftx_N,fty_N,ftz_N,fx_N,fy_N,fz_N,bx_m,by_m,bz_m,overlap_m,bridge`
//! where `c` is the contact point, `n` the unit normal from i to j, `fn` the
//! normal spring-dashpot force (repulsive positive), `fb` the bridge force
//! (attractive positive), `ft` the tangential force on i, `f` the total force
//! on i, `b` the branch vector from i to j, `overlap` negative for the gap of a
//! stretched bridge, `bridge` 1 when a bridge is formed. Contacts with a
//! geometric (backing) wall have `id_j = -1`.

use crate::files::state::Group;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;
use wetcell_engine::{Partner, Simulation};

/// Write the particle snapshot CSV.
pub fn particles_csv(path: &Path, sim: &Simulation, groups: &[Group]) -> Result<()> {
    let p = &sim.particles;
    let mut w = AtomicFile::create(path)?;
    writeln!(
        w,
        "id,group,radius_m,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,t_s"
    )?;
    for (i, group) in groups.iter().enumerate().take(p.len()) {
        let (x, v, s) = (p.pos[i], p.vel[i], p.spin[i]);
        writeln!(
            w,
            "{},{},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:?}",
            p.id[i],
            group.name(),
            p.radius[i],
            x.x,
            x.y,
            x.z,
            v.x,
            v.y,
            v.z,
            s.x,
            s.y,
            s.z,
            sim.time()
        )?;
    }
    w.commit()
}

/// Write the contact snapshot CSV from the simulation's contact records.
pub fn contacts_csv(path: &Path, sim: &Simulation) -> Result<()> {
    let p = &sim.particles;
    let mut w = AtomicFile::create(path)?;
    writeln!(
        w,
        "id_i,id_j,cx_m,cy_m,cz_m,nx,ny,nz,fn_N,fb_N,ftx_N,fty_N,ftz_N,fx_N,fy_N,fz_N,bx_m,by_m,bz_m,overlap_m,bridge"
    )?;
    for r in sim.contact_records() {
        let j = match r.partner {
            Partner::Particle { j, .. } => p.id[j as usize] as i64,
            Partner::Wall(_) => -1,
        };
        let (c, n, ft, f, b) = (r.point, r.normal, r.tangential_force, r.force, r.branch);
        writeln!(
            w,
            "{},{j},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{}",
            p.id[r.i as usize],
            c.x,
            c.y,
            c.z,
            n.x,
            n.y,
            n.z,
            r.normal_force,
            r.bridge_force,
            ft.x,
            ft.y,
            ft.z,
            f.x,
            f.y,
            f.z,
            b.x,
            b.y,
            b.z,
            r.overlap,
            r.bridge as u8
        )?;
    }
    w.commit()
}

/// Write the particles as a VTK unstructured grid of vertices (ASCII VTU),
/// with radius (m), velocity (m/s), spin (rad/s), id and group (0 mobile,
/// 1 inner, 2 outer, 3 other) as point data. Open in ParaView and use a Glyph
/// filter (sphere, scale by radius, factor 2) to see the spheres.
pub fn particles_vtu(path: &Path, sim: &Simulation, groups: &[Group]) -> Result<()> {
    let p = &sim.particles;
    let n = p.len();
    let mut w = AtomicFile::create(path)?;
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(
        w,
        r#"<UnstructuredGrid><Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#
    )?;
    writeln!(
        w,
        r#"<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">"#
    )?;
    for x in &p.pos {
        writeln!(w, "{:e} {:e} {:e}", x.x, x.y, x.z)?;
    }
    writeln!(w, "</DataArray></Points>")?;
    writeln!(w, r#"<PointData Scalars="radius_m">"#)?;
    writeln!(
        w,
        r#"<DataArray type="Float64" Name="radius_m" format="ascii">"#
    )?;
    for r in &p.radius {
        writeln!(w, "{r:e}")?;
    }
    writeln!(w, "</DataArray>")?;
    for (name, data) in [("velocity_m_s", &p.vel), ("spin_rad_s", &p.spin)] {
        writeln!(
            w,
            r#"<DataArray type="Float64" Name="{name}" NumberOfComponents="3" format="ascii">"#
        )?;
        for v in data.iter() {
            writeln!(w, "{:e} {:e} {:e}", v.x, v.y, v.z)?;
        }
        writeln!(w, "</DataArray>")?;
    }
    writeln!(w, r#"<DataArray type="Int64" Name="id" format="ascii">"#)?;
    for id in &p.id {
        writeln!(w, "{id}")?;
    }
    writeln!(w, "</DataArray>")?;
    writeln!(w, r#"<DataArray type="Int32" Name="group" format="ascii">"#)?;
    for g in groups {
        writeln!(w, "{}", *g as i32)?;
    }
    writeln!(w, "</DataArray></PointData>")?;
    writeln!(
        w,
        r#"<Cells><DataArray type="Int64" Name="connectivity" format="ascii">"#
    )?;
    for i in 0..n {
        writeln!(w, "{i}")?;
    }
    writeln!(
        w,
        r#"</DataArray><DataArray type="Int64" Name="offsets" format="ascii">"#
    )?;
    for i in 0..n {
        writeln!(w, "{}", i + 1)?;
    }
    writeln!(
        w,
        r#"</DataArray><DataArray type="UInt8" Name="types" format="ascii">"#
    )?;
    for _ in 0..n {
        writeln!(w, "1")?;
    }
    writeln!(
        w,
        "</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>"
    )?;
    w.commit()
}

/// The snapshot files of the common tables in `dir/snapshots`: particles
/// (`particles_KKKKK.csv`, the columns above) and interactions between
/// particles (`contacts_KKKKK.csv` with `id_i,id_j,fx_N,fy_N,fz_N,bx_m,by_m,bz_m,overlap_m`,
/// a subset of the native columns under the same names). Ids are the job's
/// particle indices (the state file's order). Every code's snapshots are
/// written so; values round-trip (shortest exact decimal).
pub fn write_snapshot(
    dir: &Path,
    k: u64,
    snap: &wetcell_adapters::Snapshot,
    groups: Option<&[Group]>,
) -> Result<()> {
    let d = dir.join("snapshots");
    std::fs::create_dir_all(&d).with_context(|| format!("cannot create {}", d.display()))?;
    let path = d.join(format!("particles_{k:05}.csv"));
    let mut text = String::from(
        "id,group,radius_m,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,t_s\n",
    );
    for p in &snap.particles {
        let g = groups
            .and_then(|g| g.get(p.index))
            .map(|g| g.name())
            .unwrap_or("unknown");
        let (x, v, w) = (p.pos, p.vel, p.spin);
        text.push_str(&format!(
            "{},{g},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
            p.index, p.radius, x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z, snap.t
        ));
    }
    write_atomic(&path, text.as_bytes())?;
    let path = d.join(format!("contacts_{k:05}.csv"));
    let mut text = String::from("id_i,id_j,fx_N,fy_N,fz_N,bx_m,by_m,bz_m,overlap_m\n");
    for c in &snap.contacts {
        let (f, b) = (c.force, c.branch);
        text.push_str(&format!(
            "{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
            c.i, c.j, f.x, f.y, f.z, b.x, b.y, b.z, c.overlap
        ));
    }
    write_atomic(&path, text.as_bytes())
}

/// Read back the snapshot `k` written by [`write_snapshot`] for a job of
/// `n` particles. Errors name the file and line.
pub fn read_snapshot(dir: &Path, k: u64, n: usize) -> Result<wetcell_adapters::Snapshot> {
    use wetcell_adapters::{SnapContact, SnapParticle, Snapshot};
    use wetcell_engine::DVec3;
    let d = dir.join("snapshots");
    let rows = |name: &str, cols: &[&str]| -> Result<Vec<Vec<f64>>> {
        let path = d.join(name);
        let mut r = csv::Reader::from_path(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let header = r
            .headers()
            .with_context(|| format!("{}:1: no header", path.display()))?
            .clone();
        let idx: Vec<usize> = cols
            .iter()
            .map(|c| {
                header
                    .iter()
                    .position(|h| h == *c)
                    .with_context(|| format!("{}:1: no column `{c}`", path.display()))
            })
            .collect::<Result<_>>()?;
        let mut out = Vec::new();
        for (line, rec) in r.records().enumerate() {
            let rec = rec.with_context(|| format!("{}:{}", path.display(), line + 2))?;
            let v = idx
                .iter()
                .map(|&i| {
                    rec.get(i)
                        .and_then(|s| s.parse::<f64>().ok())
                        .with_context(|| {
                            format!(
                                "{}:{}: column `{}` is not a number",
                                path.display(),
                                line + 2,
                                header.get(i).unwrap_or("?")
                            )
                        })
                })
                .collect::<Result<Vec<f64>>>()?;
            out.push(v);
        }
        Ok(out)
    };
    let pr = rows(
        &format!("particles_{k:05}.csv"),
        &[
            "id", "radius_m", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s",
            "wy_rad_s", "wz_rad_s", "t_s",
        ],
    )?;
    let cr = rows(
        &format!("contacts_{k:05}.csv"),
        &[
            "id_i",
            "id_j",
            "fx_N",
            "fy_N",
            "fz_N",
            "bx_m",
            "by_m",
            "bz_m",
            "overlap_m",
        ],
    )?;
    let index = |v: f64| -> Result<usize> {
        anyhow::ensure!(
            v >= 0.0 && v.fract() == 0.0 && (v as usize) < n,
            "snapshot {k} in {}: particle id {v} outside 0..{n}",
            d.display()
        );
        Ok(v as usize)
    };
    let mut s = Snapshot {
        t: pr.first().map(|r| r[11]).unwrap_or(0.0),
        ..Default::default()
    };
    for r in &pr {
        s.particles.push(SnapParticle {
            index: index(r[0])?,
            radius: r[1],
            pos: DVec3::new(r[2], r[3], r[4]),
            vel: DVec3::new(r[5], r[6], r[7]),
            spin: DVec3::new(r[8], r[9], r[10]),
        });
    }
    for r in &cr {
        s.contacts.push(SnapContact {
            i: index(r[0])?,
            j: index(r[1])?,
            force: DVec3::new(r[2], r[3], r[4]),
            branch: DVec3::new(r[5], r[6], r[7]),
            overlap: r[8],
        });
    }
    Ok(s)
}

/// A file written under a temporary name in its own folder
/// ([`tempfile::NamedTempFile`], `.<name>.XXXXXX.tmp`) and moved to its
/// final name by [`AtomicFile::commit`] (`persist`: a rename, so a reader
/// never sees half a file); dropped without a commit, the temporary file is
/// removed. The file gets the permissions of an ordinary new file (0644
/// before the umask), not the 0600 of a temporary one.
pub struct AtomicFile {
    w: Option<std::io::BufWriter<tempfile::NamedTempFile>>,
    path: std::path::PathBuf,
}

impl AtomicFile {
    /// Create the temporary file next to `path` for writing.
    pub fn create(path: &Path) -> Result<AtomicFile> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let mut prefix = std::ffi::OsString::from(".");
        prefix.push(path.file_name().unwrap_or_default());
        prefix.push(".");
        let f = tempfile::Builder::new()
            .prefix(&prefix)
            .suffix(".tmp")
            .permissions(ordinary_file())
            .tempfile_in(dir)
            .with_context(|| format!("cannot create a temporary file for {}", path.display()))?;
        Ok(AtomicFile {
            w: Some(std::io::BufWriter::new(f)),
            path: path.to_path_buf(),
        })
    }

    /// Flush, sync and move the file to its final name.
    pub fn commit(mut self) -> Result<()> {
        let w = self.w.take().expect("not committed yet");
        // On an error the NamedTempFile is dropped, which removes the
        // partial file (a full disk gets its space back).
        let f = w
            .into_inner()
            .map_err(|e| e.into_error())
            .with_context(|| format!("cannot write {}", self.path.display()))?;
        f.as_file()
            .sync_all()
            .with_context(|| format!("cannot write {}", self.path.display()))?;
        let tmp = f.path().to_path_buf();
        f.persist(&self.path).map_err(|e| {
            anyhow::Error::new(e.error).context(format!(
                "cannot rename {} to {}",
                tmp.display(),
                self.path.display()
            ))
        })?;
        Ok(())
    }
}

#[cfg(unix)]
fn ordinary_file() -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    // 0666, less the umask (open(2) applies it), as File::create gives.
    std::fs::Permissions::from_mode(0o666)
}

#[cfg(not(unix))]
fn ordinary_file() -> std::fs::Permissions {
    std::fs::metadata(".")
        .map(|m| m.permissions())
        .expect("the working folder")
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.w.as_mut().expect("not committed").write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.w.as_mut().expect("not committed").flush()
    }
}

/// Write `bytes` to `path` through a temporary name in the same folder and a
/// rename, so a crash never leaves a half file under the final name.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)
        .with_context(|| format!("cannot write {}", path.display()))?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// The atomic writer leaves only the final file, readable by others as
    /// File::create would make it (regression guard: a NamedTempFile is 0600).
    #[test]
    fn atomic_file_commits_with_ordinary_permissions_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("summary.json");
        write_atomic(&p, b"{}").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"{}");
        assert_eq!(names(dir.path()), vec!["summary.json".to_string()]);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let made = dir.path().join("plain");
            std::fs::File::create(&made).unwrap();
            let mode = |f: &Path| std::fs::metadata(f).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode(&p), mode(&made));
        }
        // Overwriting replaces the whole file.
        write_atomic(&p, b"[1]").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"[1]");
    }

    /// Dropped without a commit (a write failed half way), nothing is left
    /// and an older file of that name is untouched; a commit onto a folder
    /// fails naming it and removes the temporary file.
    #[test]
    fn atomic_file_dropped_or_failed_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("timeseries.csv");
        std::fs::write(&p, "old").unwrap();
        {
            let mut f = AtomicFile::create(&p).unwrap();
            f.write_all(b"half").unwrap();
        }
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(names(dir.path()), vec!["timeseries.csv".to_string()]);
        let target = dir.path().join("occupied");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("x"), "keep").unwrap();
        let e = format!("{:#}", write_atomic(&target, b"new").unwrap_err());
        assert!(e.contains("occupied"), "{e}");
        assert_eq!(
            names(dir.path()),
            vec!["occupied".to_string(), "timeseries.csv".to_string()]
        );
    }
}
