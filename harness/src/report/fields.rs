//! Each run's coarse-grained fields as CSV beside the report
//! (`fields/<run>.csv`), for users who replot: one row per (r, z) node of
//! the axisymmetric grid, averaged over the snapshots of the run's steady
//! window. Stresses are compression positive, in cylindrical components
//! (r, theta, z); floats in shortest round-trip form.

use crate::analysis::cg::{self, CgFields};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::Path;

/// One grid node.
#[derive(Serialize)]
struct Row {
    r_m: f64,
    z_m: f64,
    number_density_1_m3: f64,
    mass_density_kg_m3: f64,
    packing_fraction: f64,
    v_r_m_s: f64,
    v_theta_m_s: f64,
    v_z_m_s: f64,
    angular_velocity_rad_s: f64,
    strain_rate_1_s: f64,
    sigma_rr_pa: f64,
    sigma_rtheta_pa: f64,
    sigma_rz_pa: f64,
    sigma_thetar_pa: f64,
    sigma_thetatheta_pa: f64,
    sigma_thetaz_pa: f64,
    sigma_zr_pa: f64,
    sigma_ztheta_pa: f64,
    sigma_zz_pa: f64,
    pressure_contact_pa: f64,
    pressure_kinetic_pa: f64,
    pressure_pa: f64,
    tau_pa: f64,
    /// 1 where the node is a point of the band fit.
    band: u8,
}

/// The header, in order (documented in the README).
pub const HEADER: &str = "r_m,z_m,number_density_1_m3,mass_density_kg_m3,packing_fraction,v_r_m_s,v_theta_m_s,v_z_m_s,angular_velocity_rad_s,strain_rate_1_s,sigma_rr_pa,sigma_rtheta_pa,sigma_rz_pa,sigma_thetar_pa,sigma_thetatheta_pa,sigma_thetaz_pa,sigma_zr_pa,sigma_ztheta_pa,sigma_zz_pa,pressure_contact_pa,pressure_kinetic_pa,pressure_pa,tau_pa,band";

/// Write `f` to `path` (atomically); `band` holds the (ir, iz) of the band
/// fit's points.
pub fn write(path: &Path, f: &CgFields, band: &[(usize, usize)]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let g = &f.grid;
    for iz in 0..g.nz {
        for ir in 0..g.nr {
            let k = g.index(ir, iz);
            let s = f.stress[k];
            w.serialize(Row {
                r_m: g.r(ir),
                z_m: g.z(iz),
                number_density_1_m3: f.number_density[k],
                mass_density_kg_m3: f.mass_density[k],
                packing_fraction: f.packing_fraction[k],
                v_r_m_s: f.velocity[k][0],
                v_theta_m_s: f.velocity[k][1],
                v_z_m_s: f.velocity[k][2],
                angular_velocity_rad_s: f.omega[k],
                strain_rate_1_s: f.strain_rate[k],
                sigma_rr_pa: s[0][0],
                sigma_rtheta_pa: s[0][1],
                sigma_rz_pa: s[0][2],
                sigma_thetar_pa: s[1][0],
                sigma_thetatheta_pa: s[1][1],
                sigma_thetaz_pa: s[1][2],
                sigma_zr_pa: s[2][0],
                sigma_ztheta_pa: s[2][1],
                sigma_zz_pa: s[2][2],
                pressure_contact_pa: cg::pressure(&f.stress_contact[k]),
                pressure_kinetic_pa: cg::pressure(&f.stress_kinetic[k]),
                pressure_pa: f.pressure[k],
                tau_pa: f.shear_stress[k],
                band: u8::from(band.contains(&(ir, iz))),
            })
            .context("cannot write a field row")?;
        }
    }
    let bytes = w.into_inner().context("cannot finish the field table")?;
    crate::files::output::write_atomic(path, &bytes)
}
