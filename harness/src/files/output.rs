//! Output files of a run: the atomic writer every file goes through
//! ([`AtomicFile`], [`write_atomic`]) and the particles as a ParaView VTU
//! file. The CSV snapshots are in [`crate::files::snapshot`].

use crate::files::state::Group;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;
use wetcell_engine::Simulation;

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
        let mut b = tempfile::Builder::new();
        b.prefix(&prefix).suffix(".tmp");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // 0666, less the umask (open(2) applies it), as File::create gives.
            b.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let f = b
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
