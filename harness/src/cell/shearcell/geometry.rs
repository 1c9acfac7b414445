//! The cell's geometry in SI and the engine's configuration of it: the
//! annulus, the wall layers of particles, the sector's images.

use crate::case::{Case, Geometry, ShearCell, SizeDistribution};
use crate::cell::setup;
use crate::files::state::Group;
use anyhow::{bail, Result};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use wetcell_engine::{Config, ContactLaws, DVec3, Wall};

/// Shear-cell geometry in SI.
#[derive(Clone, Debug)]
pub struct Cell {
    /// The case's fields.
    pub spec: ShearCell,
    /// Sector angle, rad.
    pub sector: f64,
    /// Number of sectors in the full cell.
    pub n: u32,
    /// Angular velocity of the outer part, rad/s.
    pub omega: f64,
}

impl Cell {
    /// The shear cell of a case.
    pub fn of(case: &Case) -> Result<Cell> {
        let Geometry::ShearCell(c) = &case.spec.geometry else {
            bail!(
                "case `{}` is not a shear cell (geometry.kind = \"shear_cell\")",
                case.spec.name
            );
        };
        let n = (360.0 / c.sector_angle_deg).round() as u32;
        Ok(Cell {
            spec: c.clone(),
            sector: 2.0 * std::f64::consts::PI / f64::from(n),
            n,
            omega: 2.0 * std::f64::consts::PI * c.rotation_frequency,
        })
    }

    /// Area of the sector's annulus R_i < r < R_o, m^2.
    pub fn area(&self) -> f64 {
        0.5 * self.sector * (self.spec.outer_radius.powi(2) - self.spec.inner_radius.powi(2))
    }

    /// Geometric walls behind the particle walls.
    pub fn backing_walls(&self) -> Vec<Wall> {
        let t = self.spec.wall_thickness;
        vec![
            Wall::plane(DVec3::new(0.0, 0.0, -t), DVec3::Z),
            Wall::Cylinder {
                radius: self.spec.inner_radius - t,
                inside: false,
            },
            Wall::Cylinder {
                radius: self.spec.outer_radius + t,
                inside: true,
            },
        ]
    }

    /// Group of a wall particle at `x` (None: not in a wall layer).
    pub fn wall_group(&self, x: DVec3) -> Option<Group> {
        let c = &self.spec;
        let rho = (x.x * x.x + x.y * x.y).sqrt();
        if rho < c.inner_radius {
            Some(Group::Inner)
        } else if rho > c.outer_radius {
            Some(Group::Outer)
        } else if x.z < 0.0 {
            Some(if rho >= c.split_radius {
                Group::Outer
            } else {
                Group::Inner
            })
        } else {
            None
        }
    }
}

/// Mean particle volume of a size distribution, m^3.
pub fn mean_volume(dist: &SizeDistribution) -> f64 {
    let k = std::f64::consts::PI / 6.0;
    match dist {
        SizeDistribution::Uniform { d_min, d_max } => {
            if d_max > d_min {
                k * (d_max.powi(4) - d_min.powi(4)) / (4.0 * (d_max - d_min))
            } else {
                k * d_min.powi(3)
            }
        }
        SizeDistribution::Bins {
            diameters,
            fractions,
        } => {
            let tot: f64 = fractions.iter().sum();
            diameters
                .iter()
                .zip(fractions)
                .map(|(d, f)| k * d.powi(3) * f / tot)
                .sum()
        }
        SizeDistribution::Explicit => f64::NAN,
    }
}

/// Lattice sites in the sector annulus `r_lo..r_hi`, from `z_lo` upwards, with
/// spacing `a`, until `count` sites are found (jittered by the generator).
pub(super) fn annulus_sites(
    r_lo: f64,
    r_hi: f64,
    z_lo: f64,
    a: f64,
    sector: f64,
    count: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(count);
    let mut k = 0;
    while out.len() < count {
        let z = z_lo + 0.5 * a + k as f64 * a;
        let mut rho = r_lo + 0.5 * a;
        while rho <= r_hi - 0.5 * a && out.len() < count {
            let m = ((sector * rho / a).floor() as usize).max(1);
            let off = if k % 2 == 0 { 0.25 } else { 0.75 };
            for q in 0..m {
                if out.len() == count {
                    break;
                }
                let psi = sector * (q as f64 + off) / m as f64;
                let j = 0.02 * a;
                out.push(DVec3::new(
                    rho * psi.cos() + rng.gen_range(-j..j),
                    rho * psi.sin() + rng.gen_range(-j..j),
                    z,
                ));
            }
            rho += a;
        }
        k += 1;
        if k > 100_000 {
            break;
        }
    }
    out
}

/// The engine configuration of a shear cell during preparation or shear.
pub fn cell_config(case: &Case, cell: &Cell, laws: ContactLaws, threads: usize) -> Config {
    let mut cfg = setup::engine_config(case, threads);
    cfg.laws = laws;
    cfg.walls = cell.backing_walls();
    cfg
}

/// The engine configuration of a shear run, the same whichever code or
/// command runs it: a sector (n > 1) keeps the backing walls behind its
/// particle walls; the full 360 degree cell, which the external codes run
/// too, has none (they have none: the particle walls hold the material)
/// and the box of every code, the cell with a margin of 10 largest
/// diameters, where a particle that slips through the wall layer and
/// leaves it is lost.
pub fn shear_config(case: &Case, cell: &Cell, laws: ContactLaws, threads: usize) -> Config {
    let mut cfg = cell_config(case, cell, laws, threads);
    if cell.n == 1 {
        cfg.walls.clear();
        let margin = 10.0 * case.d_max;
        let r = cell.spec.outer_radius + cell.spec.wall_thickness + margin;
        cfg.bounds = Some((
            DVec3::new(-r, -r, -cell.spec.wall_thickness - margin),
            DVec3::new(r, r, cell.spec.fill_height + margin + 2.0 * case.d_max),
        ));
    }
    cfg
}
