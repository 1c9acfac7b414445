//! Particle state files: every particle's id, radius, motion role, position,
//! velocity and spin, exactly (shortest round-trip decimal floats), as CSV
//! with a commented header.
//!
//! ```text
//! # wetcell state v1
//! # case = bench-bed
//! # time_s = 0.39
//! id,role,omega_z_rad_s,radius_m,density_kg_m3,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s
//! 0,free,0,0.0011,2000,...
//! ```
//! Roles: `free`, `fixed`, `prescribed` (with `omega_z_rad_s`; its translation
//! velocity is the row's velocity minus the rotation part).

use anyhow::{bail, Context, Result};
use std::io::{BufRead, Write};
use std::path::Path;
use wetcell_engine::{DVec3, Motion, ParticleInit, Particles};

const HEADER: &str = "id,role,omega_z_rad_s,radius_m,density_kg_m3,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s";

/// Write particles to a state file (temporary name, then renamed).
pub fn write(path: &Path, case: &str, time: f64, p: &Particles) -> Result<()> {
    let tmp = path.with_extension("tmp");
    {
        let f = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut w = std::io::BufWriter::new(f);
        writeln!(w, "# wetcell state v1")?;
        writeln!(w, "# case = {case}")?;
        writeln!(w, "# time_s = {time:?}")?;
        writeln!(w, "{HEADER}")?;
        for i in 0..p.len() {
            let (role, wz) = match p.motion[i] {
                Motion::Free => ("free", 0.0),
                Motion::Fixed => ("fixed", 0.0),
                Motion::Prescribed { omega_z, .. } => ("prescribed", omega_z),
            };
            let density = p.density[i];
            let (x, v, s) = (p.pos[i], p.vel[i], p.spin[i]);
            writeln!(
                w,
                "{},{role},{wz:?},{:?},{density:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
                p.id[i], p.radius[i], x.x, x.y, x.z, v.x, v.y, v.z, s.x, s.y, s.z
            )?;
        }
        w.flush()
            .with_context(|| format!("cannot write {}", tmp.display()))?;
    }
    std::fs::rename(&tmp, path)
        .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))?;
    Ok(())
}

/// Read a state file: the case name, the time, and the particles.
pub fn read(path: &Path) -> Result<(String, f64, Vec<ParticleInit>)> {
    let f = std::fs::File::open(path)
        .with_context(|| format!("cannot open state file {}", path.display()))?;
    let mut case = String::new();
    let mut time = 0.0;
    let mut out = Vec::new();
    let mut header_seen = false;
    for (k, line) in std::io::BufReader::new(f).lines().enumerate() {
        let n = k + 1;
        let line = line.with_context(|| format!("{}:{n}: cannot read line", path.display()))?;
        if let Some(c) = line.strip_prefix("# case = ") {
            case = c.to_string();
            continue;
        }
        if let Some(t) = line.strip_prefix("# time_s = ") {
            time = t
                .parse()
                .with_context(|| format!("{}:{n}: time_s is not a number", path.display()))?;
            continue;
        }
        if line.starts_with('#') || line.is_empty() {
            continue;
        }
        if !header_seen {
            if line != HEADER {
                bail!(
                    "{}:{n}: expected the column header `{HEADER}`",
                    path.display()
                );
            }
            header_seen = true;
            continue;
        }
        let cols: Vec<&str> = line.split(',').collect();
        if cols.len() != 14 {
            bail!(
                "{}:{n}: expected 14 columns, found {}",
                path.display(),
                cols.len()
            );
        }
        let num = |c: usize| -> Result<f64> {
            cols[c].parse::<f64>().with_context(|| {
                format!(
                    "{}:{n}: column {} (`{}`) is not a number",
                    path.display(),
                    HEADER.split(',').nth(c).unwrap(),
                    cols[c]
                )
            })
        };
        let id: u64 = cols[0].parse().with_context(|| {
            format!("{}:{n}: id `{}` is not an integer", path.display(), cols[0])
        })?;
        let wz = num(2)?;
        let position = DVec3::new(num(5)?, num(6)?, num(7)?);
        let velocity = DVec3::new(num(8)?, num(9)?, num(10)?);
        let motion = match cols[1] {
            "free" => Motion::Free,
            "fixed" => Motion::Fixed,
            "prescribed" => Motion::Prescribed {
                velocity: velocity - wz * DVec3::Z.cross(position),
                omega_z: wz,
            },
            r => bail!(
                "{}:{n}: role `{r}` is not one of free, fixed, prescribed",
                path.display()
            ),
        };
        out.push(ParticleInit {
            id,
            radius: num(3)?,
            density: num(4)?,
            position,
            velocity,
            spin: DVec3::new(num(11)?, num(12)?, num(13)?),
            motion,
        });
    }
    if !header_seen {
        bail!(
            "{}: no column header: not a wetcell state file",
            path.display()
        );
    }
    Ok((case, time, out))
}
