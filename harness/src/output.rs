//! Snapshot files of a run: particles and contacts as CSV (units in the
//! column names), particles as a ParaView VTU file.
//!
//! `particles_NNNNN.csv`:
//! `id,group,radius_m,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s`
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

use crate::state::Group;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;
use wetcell_engine::{Partner, Simulation};

/// Write the particle snapshot CSV.
pub fn particles_csv(path: &Path, sim: &Simulation, groups: &[Group]) -> Result<()> {
    let p = &sim.particles;
    let mut w = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?,
    );
    writeln!(
        w,
        "id,group,radius_m,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s"
    )?;
    for (i, group) in groups.iter().enumerate().take(p.len()) {
        let (x, v, s) = (p.pos[i], p.vel[i], p.spin[i]);
        writeln!(
            w,
            "{},{},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e}",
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
            s.z
        )?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Write the contact snapshot CSV from the simulation's contact records.
pub fn contacts_csv(path: &Path, sim: &Simulation) -> Result<()> {
    let p = &sim.particles;
    let mut w = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?,
    );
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
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Write the particles as a VTK unstructured grid of vertices (ASCII VTU),
/// with radius (m), velocity (m/s), spin (rad/s), id and group (0 mobile,
/// 1 inner, 2 outer, 3 other) as point data. Open in ParaView and use a Glyph
/// filter (sphere, scale by radius, factor 2) to see the spheres.
pub fn particles_vtu(path: &Path, sim: &Simulation, groups: &[Group]) -> Result<()> {
    let p = &sim.particles;
    let n = p.len();
    let mut w = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?,
    );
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
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))
}
