//! Coarse graining (CG) of DEM snapshots onto an axisymmetric (r, z) grid,
//! averaged over the angle about the z axis and over snapshots (section 4.1 of
//! the paper, after S. Luding, Comput. Phys. Commun. 147, 134 (2002);
//! T. Weinhart, A. R. Thornton, S. Luding, O. Bokhove, Granular Matter 14, 289
//! (2012); I. Goldhirsch, Granular Matter 12, 239 (2010)). SI units throughout.
//!
//! # Kernel
//! The 3-D kernel is the normalised Gaussian of width w,
//! phi(x) = (2 pi w^2)^(-3/2) exp(-|x|^2 / (2 w^2)). Its average over the angle
//! about the z axis, for a node at (r, z) and a source at (R, Z), has the
//! closed form
//! phibar = (2 pi w^2)^(-3/2) exp(-[(r - R)^2 + (z - Z)^2] / (2 w^2)) I0e(r R / w^2),
//! with the exponentially scaled modified Bessel function
//! I0e(x) = exp(-x) I0(x) ([`bessel_i0e`], Abramowitz & Stegun 9.8.1/9.8.2).
//! The cut-off is applied to the meridional distance
//! rho^2 = (r - R)^2 + (z - Z)^2: phibar = 0 for rho > c w (c = `cutoff`,
//! default 3; the distance MercuryDPM's `CGCoordinates::RZ` uses), and the cut
//! kernel is divided by the 2-D truncated mass 1 - exp(-c^2/2) so that it
//! integrates to one over space: the integral of 2 pi r phibar dr dz is
//! 1 + 0.0063 (w/R)^2 + O((w/R)^4) for c = 3 (4e-5 at R = 13 w; tested).
//!
//! # Sector images
//! A sector of angle 2 pi / n with angular periodicity stands for n rotated
//! copies; the angle average over the full circle of the n copies equals n
//! times that of the sector, so every particle and contact carries the weight
//! n = `sector_images` (12 for the paper's 30 degree sector, 1 for a full
//! cell). All fields are full-cell fields.
//!
//! # Fields (per node, each snapshot, then the mean over snapshots)
//! With phibar_i the cut kernel of particle i and n the image count:
//! * number density n_d = n sum phibar_i (1/m^3); packing fraction
//!   nu = n sum (4/3 pi a_i^3) phibar_i; mass density rho = n sum m_i phibar_i
//!   (kg/m^3).
//! * momentum density `p = n sum m_i <v_i> phibar_i`, where `<v_i>` is the exact
//!   angle average of the particle velocity in the node's local basis:
//!   (rho1 v_r', rho1 v_theta', v_z'), v' the particle's cylindrical components
//!   at its own angle and rho1 = I1(kappa)/I0(kappa), kappa = r R / w^2
//!   (the kernel-weighted mean of cos(dtheta)). Velocity v = p / rho (m/s,
//!   NaN where rho = 0).
//! * angular velocity omega (rad/s), [`AngularVelocity`]: by default the ratio
//!   of the angular momentum density L = n sum m_i (x_i v_y,i - y_i v_x,i) phibar_i
//!   to the moment-of-inertia density I = n sum m_i R_i^2 phibar_i, which is
//!   exactly Omega for any rigidly rotating packing and equals v_theta / r in
//!   the continuum limit; alternatively v_theta / r itself.
//! * strain rate ([`strain_rate_field`]), by finite differences of the
//!   snapshot-averaged omega on the grid: for the azimuthal flow the only
//!   strain-rate components are D_rtheta = (1/2)(dv_theta/dr - v_theta/r)
//!   = (1/2) r domega/dr and D_ztheta = (1/2) dv_theta/dz = (1/2) r domega/dz,
//!   and gamma_dot = sqrt(D_rtheta^2 + D_ztheta^2)
//!   = (1/2) r sqrt((domega/dr)^2 + (domega/dz)^2) (1/s), the definition of
//!   S. Luding, Particuology 6, 501 (2008) and A. Singh et al., Phys. Rev. E 90,
//!   022202 (2014). The paper gives no formula; its band criterion (80 % of the
//!   row maximum) does not depend on the factor 1/2.
//! * stress (Pa), compression positive, sigma = sigma_c + sigma_k:
//!   - contact part sigma_c = sum_contacts n w_c (-f (x) b) int_0^1 phibar(x_i + s b) ds,
//!     f the force on i, b the branch vector from centre i to centre j (so for
//!     a repulsive contact -f (x) b is positive along the normal), the line
//!     integral by Gauss-Legendre quadrature (`quadrature_points`). The tensor
//!     is rotated into the local (r, theta, z) basis at the angle of each
//!     quadrature point and then angle-averaged exactly, which mixes rr with
//!     theta-theta and r-theta with theta-r by q = rho1/kappa and scales
//!     rz, theta-z, zr, z-theta by rho1 (see [`angle_average_tensor`]).
//!     w_c = `contact_weight` (1 when each pair is listed once).
//!   - kinetic part `sigma_k = n sum m_i <(v_i - V) (x) (v_i - V)> phibar_i`, with
//!     V the CG velocity of the same snapshot at the node (Goldhirsch 2010)
//!     from the first pass; a second pass over the particles. (Weinhart et al.
//!     write -sum m v' v' with tension positive; the sign here makes both parts
//!     compression positive, a gas has positive pressure.)
//!   - P = trace(sigma)/3; tau per [`ShearStress`] from the symmetric part.
//!
//! Snapshot averaging: the primary (additive) fields n_d, nu, rho, p, L, I,
//! sigma_c, sigma_k are the means of the per-snapshot fields; `v = <p>/<rho>`
//! and `omega = <L>/<I>` are formed from those means (density-weighted time
//! averages), strain rate, P and tau from the averaged fields.
//!
//! Grid nodes are r_k = r_min + k (r_max - r_min)/(nr - 1), k = 0..nr, and the
//! same in z; field vectors are stored row by row, index iz * nr + ir
//! ([`Grid::index`]).

// Index loops over the 3 x 3 tensor components read like the formulas.
#![allow(clippy::needless_range_loop)]

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A second-order tensor in cylindrical components, indices 0 = r,
/// 1 = theta, 2 = z: `t[a][b]`.
pub type Tensor = [[f64; 3]; 3];

/// One particle of a snapshot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Particle {
    /// Particle id.
    pub id: i64,
    /// Radius, m.
    pub radius: f64,
    /// Mass, kg (the harness CSV has no mass: density * 4/3 pi radius^3).
    pub mass: f64,
    /// Centre (x, y, z), m; z is the axis of the cell.
    pub pos: [f64; 3],
    /// Velocity (vx, vy, vz), m/s.
    pub vel: [f64; 3],
}

/// One interaction of a snapshot, listed once per pair (see `contact_weight`
/// in [`CgOptions`] otherwise).
///
/// From the harness's `contacts_NNNNN.csv`: `point` = (cx, cy, cz),
/// `force` = (fx, fy, fz) (total force on i), `branch` = (bx, by, bz),
/// `centre_i` = the position of particle `id_i`.
///
/// Wall convention: for a contact with a geometric wall (`id_j = None`; the
/// CSV's `id_j = -1`) the branch is the vector from centre i to the wall
/// surface (the harness records h n, h the centre-wall distance), not doubled:
/// the stress is then carried on the segment from the centre to the wall only,
/// as in the boundary term of Weinhart et al. (2012), and a wall contact
/// contributes f (x) b once, like a particle pair. Contacts with wall
/// *particles* are ordinary pairs (branch to the wall particle's centre).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Id of particle i.
    pub id_i: i64,
    /// Id of particle j, `None` for a geometric wall.
    pub id_j: Option<i64>,
    /// Contact point, m (not used by the CG itself; kept for torques).
    pub point: [f64; 3],
    /// Branch vector from centre i to centre j (periodic image), or to the
    /// wall surface for a wall contact, m.
    pub branch: [f64; 3],
    /// Total force on i from j, N.
    pub force: [f64; 3],
    /// Centre of particle i, m.
    pub centre_i: [f64; 3],
}

/// One snapshot: time, particles and contacts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Time, s.
    pub t: f64,
    /// Particles.
    pub particles: Vec<Particle>,
    /// Contacts.
    pub contacts: Vec<Contact>,
}

/// The (r, z) grid of nodes, inclusive of both ends.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// Smallest radius, m (>= 0).
    pub r_min: f64,
    /// Largest radius, m.
    pub r_max: f64,
    /// Number of nodes in r (>= 2).
    pub nr: usize,
    /// Lowest height, m.
    pub z_min: f64,
    /// Highest height, m.
    pub z_max: f64,
    /// Number of nodes in z (>= 2).
    pub nz: usize,
}

impl Grid {
    /// Check the grid: finite bounds, 0 <= r_min < r_max, z_min < z_max,
    /// nr, nz >= 2.
    pub fn validate(&self) -> Result<(), String> {
        let all = [self.r_min, self.r_max, self.z_min, self.z_max];
        if all.iter().any(|v| !v.is_finite()) {
            return Err(format!("grid bounds must be finite: {self:?}"));
        }
        if self.r_min < 0.0 || self.r_min >= self.r_max {
            return Err(format!(
                "grid needs 0 <= r_min < r_max, got r_min = {} m, r_max = {} m",
                self.r_min, self.r_max
            ));
        }
        if self.z_min >= self.z_max {
            return Err(format!(
                "grid needs z_min < z_max, got z_min = {} m, z_max = {} m",
                self.z_min, self.z_max
            ));
        }
        if self.nr < 2 || self.nz < 2 {
            return Err(format!(
                "grid needs at least 2 nodes in r and in z (finite differences), got nr = {}, nz = {}",
                self.nr, self.nz
            ));
        }
        Ok(())
    }
    /// Node spacing in r, m.
    pub fn dr(&self) -> f64 {
        (self.r_max - self.r_min) / (self.nr - 1) as f64
    }
    /// Node spacing in z, m.
    pub fn dz(&self) -> f64 {
        (self.z_max - self.z_min) / (self.nz - 1) as f64
    }
    /// Radius of node column `ir`, m.
    pub fn r(&self, ir: usize) -> f64 {
        self.r_min + ir as f64 * self.dr()
    }
    /// Height of node row `iz`, m.
    pub fn z(&self, iz: usize) -> f64 {
        self.z_min + iz as f64 * self.dz()
    }
    /// Index of node (ir, iz) in the field vectors: iz * nr + ir.
    pub fn index(&self, ir: usize, iz: usize) -> usize {
        iz * self.nr + ir
    }
    /// Number of nodes, nr * nz.
    pub fn len(&self) -> usize {
        self.nr * self.nz
    }
    /// Whether the grid has no nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Which scalar shear stress tau is computed from the symmetric part S of
/// the stress tensor with deviator s = S - P 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ShearStress {
    /// tau = sqrt(J2), J2 = (1/2) s : s (the group's convention; default).
    #[default]
    SqrtJ2,
    /// tau = sqrt(s_rtheta^2 + s_ztheta^2), the shear stress on the planes of
    /// the azimuthal flow.
    RThetaZTheta,
}

/// Definition of the angular-velocity field.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum AngularVelocity {
    /// omega = L / I (angular momentum density over moment-of-inertia
    /// density): exactly Omega for rigid rotation (default).
    #[default]
    MomentRatio,
    /// omega = v_theta / r with v = p / rho.
    VThetaOverR,
}

/// Options of the coarse graining.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CgOptions {
    /// Kernel width w, m (default 0.5 d).
    pub width: f64,
    /// Cut-off in widths, c (default 3).
    pub cutoff: f64,
    /// Number of rotated copies the snapshot stands for: 12 for a 30 degree
    /// periodic sector, 1 for a full cell.
    pub sector_images: usize,
    /// Gauss-Legendre points along each branch vector (default 8, at most 64).
    pub quadrature_points: usize,
    /// Weight of each listed contact: 1 when each pair is listed once, 0.5
    /// when both (i, j) and (j, i) are listed.
    pub contact_weight: f64,
    /// Shear-stress definition for `CgFields::shear_stress`.
    pub shear_stress: ShearStress,
    /// Angular-velocity definition for `CgFields::omega`.
    pub angular_velocity: AngularVelocity,
}

impl CgOptions {
    /// Defaults for particles of mean diameter `d` (m): w = 0.5 d, c = 3,
    /// 12 sector images (the paper's 30 degree sector), 8 quadrature points,
    /// contact weight 1, tau = sqrt(J2), omega = L/I.
    pub fn for_diameter(d: f64) -> Self {
        CgOptions {
            width: 0.5 * d,
            cutoff: 3.0,
            sector_images: 12,
            quadrature_points: 8,
            contact_weight: 1.0,
            shear_stress: ShearStress::SqrtJ2,
            angular_velocity: AngularVelocity::MomentRatio,
        }
    }

    /// Check the options.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.width.is_finite() && self.width > 0.0) {
            return Err(format!(
                "CG width {} m must be finite and positive",
                self.width
            ));
        }
        if !(self.cutoff.is_finite() && self.cutoff > 0.0) {
            return Err(format!(
                "CG cutoff {} (in widths) must be finite and positive",
                self.cutoff
            ));
        }
        if self.sector_images == 0 {
            return Err("sector_images must be at least 1 (1 for a full cell)".into());
        }
        if self.quadrature_points == 0 || self.quadrature_points > 64 {
            return Err(format!(
                "quadrature_points = {} must be in 1..=64",
                self.quadrature_points
            ));
        }
        if !(self.contact_weight.is_finite() && self.contact_weight > 0.0) {
            return Err(format!(
                "contact_weight {} must be finite and positive",
                self.contact_weight
            ));
        }
        Ok(())
    }
}

/// Coarse-grained fields on the grid (all full-cell fields, SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CgFields {
    /// The grid.
    pub grid: Grid,
    /// The options used.
    pub options: CgOptions,
    /// Times of the averaged snapshots, s.
    pub times: Vec<f64>,
    /// Number density, 1/m^3.
    pub number_density: Vec<f64>,
    /// Packing (solid volume) fraction.
    pub packing_fraction: Vec<f64>,
    /// Mass density, kg/m^3.
    pub mass_density: Vec<f64>,
    /// Velocity (v_r, v_theta, v_z), m/s (NaN where the mass density is 0).
    pub velocity: Vec<[f64; 3]>,
    /// Angular momentum density L_z, kg/(m s).
    pub angular_momentum: Vec<f64>,
    /// Moment-of-inertia density, kg/m.
    pub inertia: Vec<f64>,
    /// Angular velocity omega, rad/s (per `options.angular_velocity`).
    pub omega: Vec<f64>,
    /// Strain rate gamma_dot, 1/s (see [`strain_rate_field`]).
    pub strain_rate: Vec<f64>,
    /// Contact stress, Pa, compression positive.
    pub stress_contact: Vec<Tensor>,
    /// Kinetic stress, Pa, compression positive.
    pub stress_kinetic: Vec<Tensor>,
    /// Total stress, Pa.
    pub stress: Vec<Tensor>,
    /// Pressure P = trace/3, Pa.
    pub pressure: Vec<f64>,
    /// Shear stress tau per `options.shear_stress`, Pa.
    pub shear_stress: Vec<f64>,
}

impl CgFields {
    /// P and tau from the contact stress alone: `stress` becomes
    /// `stress_contact`, `pressure` and `shear_stress` are recomputed (the
    /// kinetic part stays in `stress_kinetic`).
    pub fn use_contact_stress_only(&mut self) {
        self.stress = self.stress_contact.clone();
        self.pressure = self.stress.iter().map(pressure).collect();
        self.set_shear_stress(self.options.shear_stress);
    }

    /// Recompute `shear_stress` with another definition.
    pub fn set_shear_stress(&mut self, kind: ShearStress) {
        self.options.shear_stress = kind;
        self.shear_stress = self.stress.iter().map(|t| shear_stress(t, kind)).collect();
    }
}

// ---------------------------------------------------------------------------
// Bessel functions (Abramowitz & Stegun, Handbook of Mathematical Functions,
// 1964, 9.8.1-9.8.4).

/// Exponentially scaled modified Bessel function I0e(x) = exp(-|x|) I0(x).
///
/// A&S 9.8.1 for |x| <= 3.75 (|error of I0| < 1.6e-7, I0 >= 1) and 9.8.2 for
/// |x| > 3.75 (|error of x^(1/2) e^(-x) I0| < 1.9e-7, that quantity >= 0.39):
/// relative error below 5e-7 everywhere, no overflow for any x.
pub fn bessel_i0e(x: f64) -> f64 {
    let ax = x.abs();
    if ax <= 3.75 {
        let t = (ax / 3.75).powi(2);
        let p = 1.0
            + t * (3.515_622_9
                + t * (3.089_942_4
                    + t * (1.206_749_2 + t * (0.265_973_2 + t * (0.036_076_8 + t * 0.004_581_3)))));
        p * (-ax).exp()
    } else {
        let t = 3.75 / ax;
        let p = 0.398_942_28
            + t * (0.013_285_92
                + t * (0.002_253_19
                    + t * (-0.001_575_65
                        + t * (0.009_162_81
                            + t * (-0.020_577_06
                                + t * (0.026_355_37 + t * (-0.016_476_33 + t * 0.003_923_77)))))));
        p / ax.sqrt()
    }
}

/// x^(-1) I1(x) / I0(x) for x >= 0 (the factor q of the tensor angle
/// average, finite at x = 0 where it is 1/2).
fn i1_over_x_i0(x: f64) -> f64 {
    if x <= 3.75 {
        let t = (x / 3.75).powi(2);
        // A&S 9.8.3: x^-1 I1(x), |error| < 8e-9.
        let i1x = 0.5
            + t * (0.878_905_94
                + t * (0.514_988_69
                    + t * (0.150_849_34
                        + t * (0.026_587_33 + t * (0.003_015_32 + t * 0.000_324_11)))));
        let i0 = 1.0
            + t * (3.515_622_9
                + t * (3.089_942_4
                    + t * (1.206_749_2 + t * (0.265_973_2 + t * (0.036_076_8 + t * 0.004_581_3)))));
        i1x / i0
    } else {
        bessel_i1e(x) / (x * bessel_i0e(x))
    }
}

/// Exponentially scaled modified Bessel function I1e(x) = exp(-|x|) I1(x)
/// (odd in x).
///
/// A&S 9.8.3 for |x| <= 3.75 (|error of x^-1 I1| < 8e-9) and 9.8.4 for
/// |x| > 3.75 (|error of x^(1/2) e^(-x) I1| < 2.2e-7, that quantity >= 0.35):
/// relative error below 7e-7.
pub fn bessel_i1e(x: f64) -> f64 {
    let ax = x.abs();
    let v = if ax <= 3.75 {
        let t = (ax / 3.75).powi(2);
        let p = 0.5
            + t * (0.878_905_94
                + t * (0.514_988_69
                    + t * (0.150_849_34
                        + t * (0.026_587_33 + t * (0.003_015_32 + t * 0.000_324_11)))));
        ax * p * (-ax).exp()
    } else {
        let t = 3.75 / ax;
        let p = 0.398_942_28
            + t * (-0.039_880_24
                + t * (-0.003_620_18
                    + t * (0.001_638_01
                        + t * (-0.010_315_55
                            + t * (0.022_829_67
                                + t * (-0.028_953_12 + t * (0.017_876_54 - t * 0.004_200_59)))))));
        p / ax.sqrt()
    };
    if x < 0.0 {
        -v
    } else {
        v
    }
}

/// The angular moments of the angle-averaged kernel for kappa = r R / w^2:
/// returns (rho1, q) with `rho1 = <cos dtheta> = I1(kappa)/I0(kappa)` and
/// `q = rho1 / kappa = (1 - <cos 2 dtheta>)/2 = <sin^2 dtheta>` (q -> 1/2 as
/// kappa -> 0).
pub fn angular_moments(kappa: f64) -> (f64, f64) {
    let q = i1_over_x_i0(kappa.max(0.0));
    (q * kappa.max(0.0), q)
}

/// Normalised 3-D Gaussian (2 pi w^2)^(-3/2) exp(-d2 / (2 w^2)) at squared
/// distance `d2` (m^2), width `w` (m); 1/m^3.
pub fn gaussian_3d(d2: f64, w: f64) -> f64 {
    (2.0 * PI * w * w).powf(-1.5) * (-d2 / (2.0 * w * w)).exp()
}

/// Angle average about the z axis of the (uncut) 3-D Gaussian for a node at
/// (r, z) and a source at (R, Z) (m), width w (m); 1/m^3:
/// (2 pi w^2)^(-3/2) exp(-[(r - R)^2 + (z - Z)^2]/(2 w^2)) I0e(r R / w^2).
pub fn ring_kernel(r: f64, z: f64, big_r: f64, big_z: f64, w: f64) -> f64 {
    let d2 = (r - big_r).powi(2) + (z - big_z).powi(2);
    gaussian_3d(d2, w) * bessel_i0e(r * big_r / (w * w))
}

/// The CG kernel: [`ring_kernel`] cut at meridional distance c w and divided
/// by 1 - exp(-c^2/2) (see the module doc); 1/m^3.
pub fn ring_kernel_cut(r: f64, z: f64, big_r: f64, big_z: f64, w: f64, cutoff: f64) -> f64 {
    let d2 = (r - big_r).powi(2) + (z - big_z).powi(2);
    if d2 > (cutoff * w).powi(2) {
        return 0.0;
    }
    ring_kernel(r, z, big_r, big_z, w) / (1.0 - (-0.5 * cutoff * cutoff).exp())
}

/// Exact angle average of a tensor given in the local basis at the source
/// angle, seen in the local basis at the node, for the kernel weight
/// exp(kappa cos dtheta): with (rho1, q) = [`angular_moments`]`(kappa)`,
/// rr = (1-q) t_rr + q t_tt, tt = q t_rr + (1-q) t_tt,
/// rt = (1-q) t_rt - q t_tr, tr = (1-q) t_tr - q t_rt,
/// rz = rho1 t_rz, tz = rho1 t_tz, zr = rho1 t_zr, zt = rho1 t_zt, zz = t_zz.
pub fn angle_average_tensor(t: &Tensor, rho1: f64, q: f64) -> Tensor {
    let c = 1.0 - q;
    [
        [
            c * t[0][0] + q * t[1][1],
            c * t[0][1] - q * t[1][0],
            rho1 * t[0][2],
        ],
        [
            c * t[1][0] - q * t[0][1],
            q * t[0][0] + c * t[1][1],
            rho1 * t[1][2],
        ],
        [rho1 * t[2][0], rho1 * t[2][1], t[2][2]],
    ]
}

/// Gauss-Legendre nodes and weights on [0, 1] (n points, exact for
/// polynomials of degree 2n - 1), by Newton iteration on P_n.
pub fn gauss_legendre_01(n: usize) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, 0.0); n];
    for i in 0..n.div_ceil(2) {
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p1, mut p2) = (1.0, 0.0);
            for j in 1..=n {
                let p3 = p2;
                p2 = p1;
                p1 = ((2 * j - 1) as f64 * x * p2 - (j - 1) as f64 * p3) / j as f64;
            }
            dp = n as f64 * (x * p1 - p2) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out[i] = (0.5 * (1.0 - x), 0.5 * w);
        out[n - 1 - i] = (0.5 * (1.0 + x), 0.5 * w);
    }
    out
}

/// Pressure P = trace(t)/3, Pa.
pub fn pressure(t: &Tensor) -> f64 {
    (t[0][0] + t[1][1] + t[2][2]) / 3.0
}

/// Shear stress of the symmetric part S of `t` with deviator s = S - P 1:
/// sqrt(J2) = sqrt((1/2) s : s), or sqrt(s_rtheta^2 + s_ztheta^2); Pa.
pub fn shear_stress(t: &Tensor, kind: ShearStress) -> f64 {
    let p = pressure(t);
    let mut s = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            s[a][b] = 0.5 * (t[a][b] + t[b][a]) - if a == b { p } else { 0.0 };
        }
    }
    match kind {
        ShearStress::SqrtJ2 => {
            let ss: f64 = s.iter().flatten().map(|v| v * v).sum();
            (0.5 * ss).sqrt()
        }
        ShearStress::RThetaZTheta => (s[0][1].powi(2) + s[2][1].powi(2)).sqrt(),
    }
}

/// Strain rate gamma_dot = (1/2) r sqrt((domega/dr)^2 + (domega/dz)^2) (1/s)
/// on the grid from the angular-velocity field `omega` (rad/s, index
/// [`Grid::index`]); see the module doc for the definition. Derivatives are
/// central differences, one-sided where a neighbour is missing or NaN, NaN
/// where the node or both neighbours are NaN.
pub fn strain_rate_field(grid: &Grid, omega: &[f64]) -> Result<Vec<f64>, String> {
    grid.validate()?;
    if omega.len() != grid.len() {
        return Err(format!(
            "omega has {} values but the grid has {} nodes",
            omega.len(),
            grid.len()
        ));
    }
    let deriv = |lo: Option<f64>, mid: f64, hi: Option<f64>, h: f64| -> f64 {
        let lo = lo.filter(|v| v.is_finite());
        let hi = hi.filter(|v| v.is_finite());
        match (lo, hi) {
            _ if !mid.is_finite() => f64::NAN,
            (Some(a), Some(b)) => (b - a) / (2.0 * h),
            (None, Some(b)) => (b - mid) / h,
            (Some(a), None) => (mid - a) / h,
            (None, None) => f64::NAN,
        }
    };
    let (dr, dz) = (grid.dr(), grid.dz());
    let mut out = vec![f64::NAN; grid.len()];
    for iz in 0..grid.nz {
        for ir in 0..grid.nr {
            let k = grid.index(ir, iz);
            let at = |i: usize, j: usize| omega[grid.index(i, j)];
            let w_r = deriv(
                (ir > 0).then(|| at(ir - 1, iz)),
                omega[k],
                (ir + 1 < grid.nr).then(|| at(ir + 1, iz)),
                dr,
            );
            let w_z = deriv(
                (iz > 0).then(|| at(ir, iz - 1)),
                omega[k],
                (iz + 1 < grid.nz).then(|| at(ir, iz + 1)),
                dz,
            );
            out[k] = 0.5 * grid.r(ir) * (w_r * w_r + w_z * w_z).sqrt();
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------
// Accumulation.

struct Kernel {
    w2: f64,
    cut2: f64,
    cutw: f64,
    norm: f64,
}

impl Kernel {
    fn new(o: &CgOptions) -> Self {
        let w = o.width;
        Kernel {
            w2: w * w,
            cut2: (o.cutoff * w).powi(2),
            cutw: o.cutoff * w,
            norm: (2.0 * PI * w * w).powf(-1.5) / (1.0 - (-0.5 * o.cutoff * o.cutoff).exp()),
        }
    }

    /// Call `f(node index, phibar, kappa)` for every node within the cut-off
    /// of a source at (R, Z).
    fn visit(&self, g: &Grid, big_r: f64, big_z: f64, mut f: impl FnMut(usize, f64, f64)) {
        let (dr, dz) = (g.dr(), g.dz());
        let lo = ((big_r - self.cutw - g.r_min) / dr).ceil().max(0.0);
        let hi = ((big_r + self.cutw - g.r_min) / dr)
            .floor()
            .min((g.nr - 1) as f64);
        let zlo = ((big_z - self.cutw - g.z_min) / dz).ceil().max(0.0);
        let zhi = ((big_z + self.cutw - g.z_min) / dz)
            .floor()
            .min((g.nz - 1) as f64);
        if lo > hi || zlo > zhi {
            return;
        }
        for iz in zlo as usize..=zhi as usize {
            let dzv = g.z(iz) - big_z;
            for ir in lo as usize..=hi as usize {
                let r = g.r(ir);
                let d2 = (r - big_r).powi(2) + dzv * dzv;
                if d2 > self.cut2 {
                    continue;
                }
                let kappa = r * big_r / self.w2;
                let phi = self.norm * (-d2 / (2.0 * self.w2)).exp() * bessel_i0e(kappa);
                f(g.index(ir, iz), phi, kappa);
            }
        }
    }
}

/// Additive per-snapshot fields.
#[derive(Clone)]
struct Acc {
    num: Vec<f64>,
    vol: Vec<f64>,
    mass: Vec<f64>,
    mom: Vec<[f64; 3]>,
    lz: Vec<f64>,
    inertia: Vec<f64>,
    sc: Vec<Tensor>,
    sk: Vec<Tensor>,
}

impl Acc {
    fn new(n: usize) -> Self {
        Acc {
            num: vec![0.0; n],
            vol: vec![0.0; n],
            mass: vec![0.0; n],
            mom: vec![[0.0; 3]; n],
            lz: vec![0.0; n],
            inertia: vec![0.0; n],
            sc: vec![[[0.0; 3]; 3]; n],
            sk: vec![[[0.0; 3]; 3]; n],
        }
    }
    fn add(&mut self, o: &Acc) {
        for k in 0..self.num.len() {
            self.num[k] += o.num[k];
            self.vol[k] += o.vol[k];
            self.mass[k] += o.mass[k];
            self.lz[k] += o.lz[k];
            self.inertia[k] += o.inertia[k];
            for a in 0..3 {
                self.mom[k][a] += o.mom[k][a];
                for b in 0..3 {
                    self.sc[k][a][b] += o.sc[k][a][b];
                    self.sk[k][a][b] += o.sk[k][a][b];
                }
            }
        }
    }
}

/// Cylindrical components (radial, azimuthal, axial) of `v` at angle `th`.
fn to_local(v: &[f64; 3], c: f64, s: f64) -> [f64; 3] {
    [v[0] * c + v[1] * s, -v[0] * s + v[1] * c, v[2]]
}

fn check_vec(v: &[f64; 3], what: &str) -> Result<(), String> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(format!("{what} {v:?} is not finite"))
    }
}

fn check_snapshot(s: &Snapshot, k: usize) -> Result<(), String> {
    for (i, p) in s.particles.iter().enumerate() {
        let at = || format!("snapshot {k} (t = {} s), particle {i} (id {})", s.t, p.id);
        if !(p.mass.is_finite() && p.mass > 0.0) {
            return Err(format!("{}: mass {} kg must be positive", at(), p.mass));
        }
        if !(p.radius.is_finite() && p.radius > 0.0) {
            return Err(format!("{}: radius {} m must be positive", at(), p.radius));
        }
        check_vec(&p.pos, "position").map_err(|e| format!("{}: {e}", at()))?;
        check_vec(&p.vel, "velocity").map_err(|e| format!("{}: {e}", at()))?;
    }
    for (i, c) in s.contacts.iter().enumerate() {
        let at = format!(
            "snapshot {k} (t = {} s), contact {i} (id_i {})",
            s.t, c.id_i
        );
        check_vec(&c.branch, "branch").map_err(|e| format!("{at}: {e}"))?;
        check_vec(&c.force, "force").map_err(|e| format!("{at}: {e}"))?;
        check_vec(&c.centre_i, "centre").map_err(|e| format!("{at}: {e}"))?;
    }
    Ok(())
}

fn snapshot_fields(s: &Snapshot, g: &Grid, o: &CgOptions, ker: &Kernel, gl: &[(f64, f64)]) -> Acc {
    let n = g.len();
    let img = o.sector_images as f64;
    let mut a = Acc::new(n);
    // First pass: densities, momentum, angular momentum, inertia.
    for p in &s.particles {
        let [x, y, z] = p.pos;
        let big_r = x.hypot(y);
        let th = y.atan2(x);
        let (sn, cs) = th.sin_cos();
        let v = to_local(&p.vel, cs, sn);
        let lz = p.mass * (x * p.vel[1] - y * p.vel[0]);
        let vol = 4.0 / 3.0 * PI * p.radius.powi(3);
        ker.visit(g, big_r, z, |k, phi, kappa| {
            let (rho1, _) = angular_moments(kappa);
            let wgt = img * phi;
            a.num[k] += wgt;
            a.vol[k] += wgt * vol;
            a.mass[k] += wgt * p.mass;
            a.mom[k][0] += wgt * p.mass * rho1 * v[0];
            a.mom[k][1] += wgt * p.mass * rho1 * v[1];
            a.mom[k][2] += wgt * p.mass * v[2];
            a.lz[k] += wgt * lz;
            a.inertia[k] += wgt * p.mass * big_r * big_r;
        });
    }
    // Contact stress: line integral along the branch.
    for c in &s.contacts {
        for &(sq, wq) in gl {
            let xq = [
                c.centre_i[0] + sq * c.branch[0],
                c.centre_i[1] + sq * c.branch[1],
                c.centre_i[2] + sq * c.branch[2],
            ];
            let big_r = xq[0].hypot(xq[1]);
            let (sn, cs) = xq[1].atan2(xq[0]).sin_cos();
            let f = to_local(&c.force, cs, sn);
            let b = to_local(&c.branch, cs, sn);
            let mut t = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    t[i][j] = -f[i] * b[j];
                }
            }
            let base = img * o.contact_weight * wq;
            ker.visit(g, big_r, xq[2], |k, phi, kappa| {
                let (rho1, q) = angular_moments(kappa);
                let m = angle_average_tensor(&t, rho1, q);
                let wgt = base * phi;
                for i in 0..3 {
                    for j in 0..3 {
                        a.sc[k][i][j] += wgt * m[i][j];
                    }
                }
            });
        }
    }
    // Second pass: kinetic stress about this snapshot's node velocity.
    let vel: Vec<Option<[f64; 3]>> = (0..n)
        .map(|k| {
            (a.mass[k] > 0.0).then(|| {
                [
                    a.mom[k][0] / a.mass[k],
                    a.mom[k][1] / a.mass[k],
                    a.mom[k][2] / a.mass[k],
                ]
            })
        })
        .collect();
    for p in &s.particles {
        let [x, y, z] = p.pos;
        let big_r = x.hypot(y);
        let (sn, cs) = y.atan2(x).sin_cos();
        let v = to_local(&p.vel, cs, sn);
        let mut vv = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                vv[i][j] = v[i] * v[j];
            }
        }
        ker.visit(g, big_r, z, |k, phi, kappa| {
            let Some(vn) = vel[k] else { return };
            let (rho1, q) = angular_moments(kappa);
            let m = angle_average_tensor(&vv, rho1, q);
            let av = [rho1 * v[0], rho1 * v[1], v[2]];
            let wgt = img * phi * p.mass;
            for i in 0..3 {
                for j in 0..3 {
                    a.sk[k][i][j] +=
                        wgt * (m[i][j] - av[i] * vn[j] - vn[i] * av[j] + vn[i] * vn[j]);
                }
            }
        });
    }
    a
}

/// Coarse-grain `snapshots` onto `grid` and average over them (see the module
/// doc for every definition). Errors name the snapshot and particle or contact
/// with a bad value, or the bad grid or option.
pub fn coarse_grain(
    snapshots: &[Snapshot],
    grid: &Grid,
    opts: &CgOptions,
) -> Result<CgFields, String> {
    grid.validate()?;
    opts.validate()?;
    if snapshots.is_empty() {
        return Err("no snapshots to coarse-grain".into());
    }
    for (k, s) in snapshots.iter().enumerate() {
        check_snapshot(s, k)?;
    }
    let ker = Kernel::new(opts);
    let gl = gauss_legendre_01(opts.quadrature_points);
    let n = grid.len();
    let mut sum = Acc::new(n);
    for s in snapshots {
        sum.add(&snapshot_fields(s, grid, opts, &ker, &gl));
    }
    let inv = 1.0 / snapshots.len() as f64;
    let scale = |v: &mut Vec<f64>| v.iter_mut().for_each(|x| *x *= inv);
    scale(&mut sum.num);
    scale(&mut sum.vol);
    scale(&mut sum.mass);
    scale(&mut sum.lz);
    scale(&mut sum.inertia);
    for k in 0..n {
        for a in 0..3 {
            sum.mom[k][a] *= inv;
            for b in 0..3 {
                sum.sc[k][a][b] *= inv;
                sum.sk[k][a][b] *= inv;
            }
        }
    }
    let velocity: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            if sum.mass[k] > 0.0 {
                let m = sum.mass[k];
                [sum.mom[k][0] / m, sum.mom[k][1] / m, sum.mom[k][2] / m]
            } else {
                [f64::NAN; 3]
            }
        })
        .collect();
    let omega: Vec<f64> = (0..n)
        .map(|k| match opts.angular_velocity {
            AngularVelocity::MomentRatio => {
                if sum.inertia[k] > 0.0 {
                    sum.lz[k] / sum.inertia[k]
                } else {
                    f64::NAN
                }
            }
            AngularVelocity::VThetaOverR => {
                let r = grid.r(k % grid.nr);
                if r > 0.0 {
                    velocity[k][1] / r
                } else {
                    f64::NAN
                }
            }
        })
        .collect();
    let strain_rate = strain_rate_field(grid, &omega)?;
    let stress: Vec<Tensor> = (0..n)
        .map(|k| {
            let mut t = sum.sc[k];
            for (row, krow) in t.iter_mut().zip(&sum.sk[k]) {
                for (v, kv) in row.iter_mut().zip(krow) {
                    *v += kv;
                }
            }
            t
        })
        .collect();
    let pressure_f = stress.iter().map(pressure).collect();
    let tau = stress
        .iter()
        .map(|t| shear_stress(t, opts.shear_stress))
        .collect();
    Ok(CgFields {
        grid: *grid,
        options: *opts,
        times: snapshots.iter().map(|s| s.t).collect(),
        number_density: sum.num,
        packing_fraction: sum.vol,
        mass_density: sum.mass,
        velocity,
        angular_momentum: sum.lz,
        inertia: sum.inertia,
        omega,
        strain_rate,
        stress_contact: sum.sc,
        stress_kinetic: sum.sk,
        stress,
        pressure: pressure_f,
        shear_stress: tau,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::analysis::testing::Rng;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn bessel_table_values() {
        // A&S Table 9.8 / standard values of I0, I1. The approximations'
        // relative errors are below 7e-7 (see the docs): tolerance 1e-6.
        let i0 = [
            (0.0, 1.0),
            (1.0, 1.266_065_878),
            (2.0, 2.279_585_302),
            (3.75, 9.118_945_897),
            (5.0, 27.239_871_82),
            (10.0, 2_815.716_628),
        ];
        for (x, v) in i0 {
            assert!(rel(bessel_i0e(x) * f64::exp(x), v) < 1e-6, "I0({x})");
        }
        let i1 = [
            (1.0, 0.565_159_104),
            (2.0, 1.590_636_855),
            (5.0, 24.335_642_14),
            (10.0, 2_670.988_304),
        ];
        for (x, v) in i1 {
            assert!(rel(bessel_i1e(x) * f64::exp(x), v) < 1e-6, "I1({x})");
        }
        assert_eq!(bessel_i1e(0.0), 0.0);
        assert!(rel(bessel_i1e(-2.0), -bessel_i1e(2.0)) < 1e-15);
        // Large argument: I0e(x) ~ (1 + 1/(8x) + 9/(128 x^2)) / sqrt(2 pi x).
        let x = 1e4;
        let asym = (1.0 + 1.0 / (8.0 * x) + 9.0 / (128.0 * x * x)) / (2.0 * PI * x).sqrt();
        assert!(rel(bessel_i0e(x), asym) < 1e-6);
        // q -> 1/2, rho1 -> kappa/2 at small kappa.
        let (r1, q) = angular_moments(1e-8);
        assert!((q - 0.5).abs() < 1e-12 && (r1 - 0.5e-8).abs() < 1e-18);
        let (r1, q) = angular_moments(0.0);
        assert_eq!((r1, q), (0.0, 0.5));
    }

    #[test]
    fn gauss_legendre_is_exact_for_degree_2n_minus_1() {
        for n in [1, 2, 5, 8, 16, 64] {
            let gl = gauss_legendre_01(n);
            let s: f64 = gl.iter().map(|p| p.1).sum();
            assert!((s - 1.0).abs() < 1e-13, "n = {n}: {s}");
            let d = 2 * n - 1;
            let m: f64 = gl.iter().map(|(x, w)| w * x.powi(d as i32)).sum();
            assert!((m - 1.0 / (d as f64 + 1.0)).abs() < 1e-13, "n = {n}");
        }
    }

    #[test]
    fn gaussian_3d_integrates_to_one() {
        // Midpoint rule, h = w/4, over [-6w, 6w]^3: aliasing error
        // ~exp(-2 pi^2 (w/h)^2) is nil, the truncated tail is ~1e-8:
        // tolerance 1e-7.
        let w = 1.3e-3;
        let h = w / 4.0;
        let m = 48;
        let mut s = 0.0;
        for i in 0..m {
            for j in 0..m {
                for k in 0..m {
                    let c = |i: usize| -6.0 * w + (i as f64 + 0.5) * h;
                    s += gaussian_3d(c(i).powi(2) + c(j).powi(2) + c(k).powi(2), w);
                }
            }
        }
        s *= h * h * h;
        assert!((s - 1.0).abs() < 1e-7, "{s}");
    }

    #[test]
    fn cut_ring_kernel_integrates_to_one() {
        // Integral of 2 pi r phibar_cut over the meridional disk rho < 3w, in
        // polar coordinates about the source (Gauss-Legendre 64 in rho,
        // trapezoid 512 in angle: both converge far below 1e-9). The expansion
        // in the module doc gives 1 + a (w/R)^2 + O((w/R)^4) with
        // a = 1/8 - <rho^2>/(16 w^2), <rho^2>/w^2 = (2 - 11 e^-4.5)/(1 - e^-4.5)
        // (a = 0.00632); the Bessel approximation adds up to 7e-7.
        // Tolerance on the remainder: 1e-6 + 0.1 (w/R)^4; and |integral - 1|
        // < 1e-4 for R >= 13 w (the inner wall of the cell at w = 1.1 mm).
        let w = 1.1e-3;
        let c: f64 = 3.0;
        let e = (-0.5 * c * c).exp();
        let a = 0.125 - (2.0 - (c * c + 2.0) * e) / (1.0 - e) / 16.0;
        let gl = gauss_legendre_01(64);
        for ratio in [3.0f64, 10.0, 13.0, 40.0] {
            let (big_r, big_z) = (ratio * w, 0.02);
            let na = 512;
            let mut s = 0.0;
            for &(u, wu) in &gl {
                let rho = u * c * w;
                for ia in 0..na {
                    let al = 2.0 * PI * ia as f64 / na as f64;
                    let r = big_r + rho * al.cos();
                    let z = big_z + rho * al.sin();
                    s += wu
                        * c
                        * w
                        * rho
                        * (2.0 * PI / na as f64)
                        * 2.0
                        * PI
                        * r
                        * ring_kernel_cut(r, z, big_r, big_z, w, c);
                }
            }
            let rem = s - 1.0 - a / (ratio * ratio);
            assert!(
                rem.abs() < 1e-6 + 0.1 / ratio.powi(4),
                "R = {ratio} w: {s}, remainder {rem:e}"
            );
            if ratio >= 13.0 {
                assert!((s - 1.0).abs() < 1e-4, "R = {ratio} w: {s}");
            }
        }
    }

    #[test]
    fn ring_kernel_matches_brute_force_angle_average() {
        // Brute force: mean over M = 4096 equally spaced angles of the 3-D
        // Gaussian (periodic trapezoid: exponentially convergent; the peak is
        // 1/sqrt(kappa) >= 0.02 rad wide, 14 points per width at worst).
        // Tolerance 1e-6 relative: the Bessel approximations' error.
        let m = 4096;
        let w = 1.0e-3;
        let mut rng = Rng(99);
        for _ in 0..20 {
            let r = rng.range(0.0, 0.05);
            let big_r = (r + rng.range(-3.0 * w, 3.0 * w)).abs();
            let (z, big_z) = (0.01, 0.01 + rng.range(-2.0 * w, 2.0 * w));
            let kappa = r * big_r / (w * w);
            // A tensor in the source's local basis.
            let t: Tensor = [
                [
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ],
                [
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ],
                [
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ],
            ];
            let (mut s, mut sc) = (0.0, 0.0);
            let mut st = [[0.0; 3]; 3];
            for k in 0..m {
                let d = 2.0 * PI * k as f64 / m as f64;
                let (sn, cs) = d.sin_cos();
                let d2 = r * r + big_r * big_r - 2.0 * r * big_r * cs + (z - big_z).powi(2);
                let g = gaussian_3d(d2, w);
                s += g;
                sc += g * cs;
                // Basis of the source at angle d, seen from the node at angle 0:
                // e_r' = (cs, sn), e_t' = (-sn, cs). Node components
                // T_ab = sum (e_a . e_i') t_ij (e_j' . e_b).
                let e = [[cs, -sn, 0.0], [sn, cs, 0.0], [0.0, 0.0, 1.0]];
                for a in 0..3 {
                    for b in 0..3 {
                        let mut v = 0.0;
                        for i in 0..3 {
                            for j in 0..3 {
                                v += e[a][i] * t[i][j] * e[b][j];
                            }
                        }
                        st[a][b] += g * v;
                    }
                }
            }
            let brute = s / m as f64;
            let closed = ring_kernel(r, z, big_r, big_z, w);
            assert!(
                rel(closed, brute) < 1e-6,
                "kappa {kappa}: {closed} vs {brute}"
            );
            let (rho1, q) = angular_moments(kappa);
            assert!((rho1 - sc / s).abs() < 1e-6, "kappa {kappa}");
            let mix = angle_average_tensor(&t, rho1, q);
            for a in 0..3 {
                for b in 0..3 {
                    assert!(
                        (mix[a][b] - st[a][b] / s).abs() < 2e-6,
                        "kappa {kappa} [{a}][{b}]"
                    );
                }
            }
        }
    }

    /// Simple cubic lattice of spacing d with R in [r0, r1] and k = 0..nzl.
    fn lattice(d: f64, r0: f64, r1: f64, nzl: i64, f: f64, u: f64) -> Snapshot {
        let n = (r1 / d).ceil() as i64 + 1;
        let inside = |i: i64, j: i64, k: i64| {
            let r = ((i * i + j * j) as f64).sqrt() * d;
            r >= r0 && r <= r1 && (0..=nzl).contains(&k)
        };
        let mass = 2000.0 * PI / 6.0 * d.powi(3);
        let mut particles = Vec::new();
        let mut contacts = Vec::new();
        for i in -n..=n {
            for j in -n..=n {
                for k in 0..=nzl {
                    if !inside(i, j, k) {
                        continue;
                    }
                    let pos = [i as f64 * d, j as f64 * d, k as f64 * d];
                    // Checkerboard +-u along z: zero mean, kinetic stress
                    // rho u^2 in zz only.
                    let sgn = if (i + j + k).rem_euclid(2) == 0 {
                        1.0
                    } else {
                        -1.0
                    };
                    particles.push(Particle {
                        id: particles.len() as i64,
                        radius: 0.5 * d,
                        mass,
                        pos,
                        vel: [0.0, 0.0, sgn * u],
                    });
                    for e in [[1i64, 0, 0], [0, 1, 0], [0, 0, 1]] {
                        if inside(i + e[0], j + e[1], k + e[2]) {
                            let b = [e[0] as f64 * d, e[1] as f64 * d, e[2] as f64 * d];
                            contacts.push(Contact {
                                id_i: 0,
                                id_j: Some(1),
                                point: [
                                    pos[0] + 0.5 * b[0],
                                    pos[1] + 0.5 * b[1],
                                    pos[2] + 0.5 * b[2],
                                ],
                                branch: b,
                                // Repulsive: the force on i points away from j.
                                force: [-f * e[0] as f64, -f * e[1] as f64, -f * e[2] as f64],
                                centre_i: pos,
                            });
                        }
                    }
                }
            }
        }
        Snapshot {
            t: 0.0,
            particles,
            contacts,
        }
    }

    #[test]
    fn simple_cubic_lattice_gives_isotropic_pressure() {
        // Spheres of diameter d touching on a simple cubic lattice, force F on
        // every contact: per particle (volume d^3) three bonds, each adds
        // F d e e, so sigma = (F d / d^3) 1: P = F/d^2 = 250 Pa, zero deviator,
        // packing fraction pi/6, number density 1/d^3. Kinetic part: a
        // checkerboard vz = +-u gives sigma_k,zz = rho u^2 = 2000 (pi/6) u^2
        // and nothing else (its mean velocity is suppressed by
        // exp(-3 pi^2 w^2/(2 d^2)) = 4e-7).
        //
        // (a) w = d, cutoff 6 w: the lattice modulation of a Gaussian smoothing
        // is exp(-2 pi^2 (w/d)^2) = 3e-9, the cut removes exp(-18) = 1.5e-8,
        // the normalisation correction is < 1e-6 and the Bessel approximation
        // < 7e-7: tolerance 1e-5 (relative; absolute 1e-5 P for the deviator).
        // (b) the default cutoff 3 w: the hard cut (a jump of exp(-4.5) = 1.1 %
        // of the peak) sampled on the lattice planes leaves a z-periodic error;
        // its amplitude for w = d is 0.3-0.4 % on n_d, nu, sigma_rr and
        // sigma_tt (the z bonds are lines, not planes: 3e-4 on sigma_zz):
        // tolerance 6e-3.
        let d = 2e-3;
        let f = 1e-3;
        let u = 1e-3;
        let snap = lattice(d, 25.5 * d, 44.5 * d, 18, f, u);
        let grid = Grid {
            r_min: 32.0 * d,
            r_max: 38.0 * d,
            nr: 7,
            z_min: 7.0 * d,
            z_max: 11.0 * d,
            nz: 9,
        };
        let p0 = f / (d * d);
        let sk = 2000.0 * PI / 6.0 * u * u;
        for (cutoff, tol) in [(6.0, 1e-5), (3.0, 6e-3)] {
            let opts = CgOptions {
                width: d,
                cutoff,
                sector_images: 1,
                ..CgOptions::for_diameter(d)
            };
            let cg = coarse_grain(std::slice::from_ref(&snap), &grid, &opts).unwrap();
            let mut worst = 0.0f64;
            for k in 0..grid.len() {
                let s = cg.stress_contact[k];
                for a in 0..3 {
                    worst = worst.max(rel(s[a][a], p0));
                    assert!(
                        rel(s[a][a], p0) < tol,
                        "c {cutoff} node {k} [{a}][{a}] {} vs {p0}",
                        s[a][a]
                    );
                    for b in 0..3 {
                        if a != b {
                            assert!(
                                s[a][b].abs() < tol * p0,
                                "c {cutoff} node {k} [{a}][{b}] {}",
                                s[a][b]
                            );
                        }
                    }
                }
                let pc = pressure(&s);
                assert!(
                    shear_stress(&s, ShearStress::SqrtJ2) < tol * pc,
                    "c {cutoff} node {k}"
                );
                assert!(rel(cg.number_density[k], 1.0 / d.powi(3)) < tol);
                assert!(rel(cg.packing_fraction[k], PI / 6.0) < tol);
                let kin = cg.stress_kinetic[k];
                assert!(
                    rel(kin[2][2], sk) < tol,
                    "c {cutoff} node {k} kinetic zz {} vs {sk}",
                    kin[2][2]
                );
                assert!(kin[0][0].abs() < tol * sk && kin[1][1].abs() < tol * sk);
                assert!(cg.velocity[k][2].abs() < tol * u);
                assert!(rel(cg.pressure[k], p0 + sk / 3.0) < tol);
            }
            eprintln!("lattice, cutoff {cutoff}: worst relative normal-stress error {worst:e}");
        }
    }

    /// Random particles in a 30 degree sector; velocities from `vel`.
    fn sector_packing(
        n: usize,
        seed: u64,
        vel: impl Fn(&[f64; 3], &mut Rng) -> [f64; 3],
    ) -> Vec<Particle> {
        let mut rng = Rng(seed);
        (0..n)
            .map(|i| {
                let r = rng.range(0.02, 0.10);
                let th = rng.range(0.0, PI / 6.0);
                let pos = [r * th.cos(), r * th.sin(), rng.range(0.0, 0.03)];
                let a = rng.range(0.8e-3, 1.2e-3);
                let v = vel(&pos, &mut rng);
                Particle {
                    id: i as i64,
                    radius: a,
                    mass: 2000.0 * 4.0 / 3.0 * PI * a.powi(3),
                    pos,
                    vel: v,
                }
            })
            .collect()
    }

    #[test]
    fn rigid_rotation_gives_omega_and_zero_strain_rate() {
        // omega = L/I is Omega exactly for a rigid rotation (L = m Omega R^2
        // per particle), so it must hold to rounding: 1e-12 relative; the
        // strain rate is then r/(2 dr) ~ 20 times the rounding of omega:
        // tolerance 1e-12 Omega. Three snapshots rotated by Omega t.
        let om = 2.0 * PI * 0.01;
        let base = sector_packing(3000, 5, |p, _| [-om * p[1], om * p[0], 0.0]);
        let snaps: Vec<Snapshot> = (0..3)
            .map(|k| {
                let t = 0.7 * k as f64;
                let (s, c) = (om * t).sin_cos();
                let particles = base
                    .iter()
                    .map(|p| {
                        let pos = [
                            c * p.pos[0] - s * p.pos[1],
                            s * p.pos[0] + c * p.pos[1],
                            p.pos[2],
                        ];
                        Particle {
                            pos,
                            vel: [-om * pos[1], om * pos[0], 0.0],
                            ..*p
                        }
                    })
                    .collect();
                Snapshot {
                    t,
                    particles,
                    contacts: vec![],
                }
            })
            .collect();
        let grid = Grid {
            r_min: 0.03,
            r_max: 0.09,
            nr: 31,
            z_min: 0.005,
            z_max: 0.025,
            nz: 11,
        };
        let opts = CgOptions::for_diameter(2e-3);
        let cg = coarse_grain(&snaps, &grid, &opts).unwrap();
        for k in 0..grid.len() {
            assert!(rel(cg.omega[k], om) < 1e-12, "node {k}: {}", cg.omega[k]);
            assert!(
                cg.strain_rate[k].abs() < 1e-12 * om,
                "node {k}: {}",
                cg.strain_rate[k]
            );
        }
        // v_theta / r is Omega r_bar / r, r_bar the kernel-weighted mean
        // radius, which scatters about r by ~ w / sqrt(N_k), N_k ~ 50 particles
        // under the kernel ring in this dilute packing: 0.5 % at r = 0.03 m,
        // about 1.5 % worst over the 341 nodes; tolerance 5 %.
        let alt = coarse_grain(
            &snaps,
            &grid,
            &CgOptions {
                angular_velocity: AngularVelocity::VThetaOverR,
                ..opts
            },
        )
        .unwrap();
        let worst = alt.omega.iter().map(|w| rel(*w, om)).fold(0.0, f64::max);
        let gmax = alt.strain_rate.iter().cloned().fold(0.0, f64::max);
        eprintln!("rigid rotation: worst |v_theta/r / Omega - 1| = {worst:e}, spurious strain rate up to {:e} Omega", gmax / om);
        assert!(worst < 0.05, "{worst}");
    }

    /// A 13 x 5 grid over the test packings' annulus.
    fn small_grid() -> Grid {
        Grid {
            r_min: 0.03,
            r_max: 0.09,
            nr: 13,
            z_min: 0.005,
            z_max: 0.025,
            nz: 5,
        }
    }

    /// Without contacts the stress is all kinetic: with the contact part
    /// alone P and tau are zero everywhere, where before they were not.
    #[test]
    fn contact_stress_only_leaves_the_kinetic_part_out() {
        let base = sector_packing(2000, 3, |p, _| {
            [0.01 * (3e3 * p[0]).sin(), 0.01 * (3e3 * p[1]).cos(), 0.0]
        });
        let snaps = vec![Snapshot {
            t: 0.0,
            particles: base,
            contacts: vec![],
        }];
        let grid = small_grid();
        let mut f = coarse_grain(&snaps, &grid, &CgOptions::for_diameter(2e-3)).unwrap();
        assert!(f.pressure.iter().any(|p| *p > 0.0));
        let kinetic = f.stress_kinetic.clone();
        f.use_contact_stress_only();
        assert!(f.pressure.iter().all(|p| *p == 0.0));
        assert!(f.shear_stress.iter().all(|t| *t == 0.0));
        assert_eq!(f.stress_kinetic, kinetic, "the kinetic part is kept apart");
    }

    #[test]
    fn mass_density_and_stress_integrate_to_totals() {
        // Integral of 2 pi r rho over a grid (spacing w/4) covering all
        // particles with a 7 w margin, by the trapezoid rule, must give the
        // full-cell mass 12 sum m. Errors: kernel normalisation (< 1.6e-5 at
        // R >= 20 w), and the trapezoid rule on a kernel with a hard cut (jump
        // 1.1 % of the peak along a circle of radius 3w): ~1e-3 per particle
        // but random in sign, ~2e-5 over 2000 particles: tolerance 1e-4. The
        // same for the trace of the contact stress: integral of tr(sigma) dV
        // = -12 sum f . b (the trace is invariant under the rotation into the
        // local basis); 500 compressive contacts: tolerance 5e-4.
        let w: f64 = 1e-3;
        let parts = sector_packing(2000, 11, |_, r| {
            [r.range(-1.0, 1.0), r.range(-1.0, 1.0), 0.0]
        });
        let mut rng = Rng(3);
        let contacts: Vec<Contact> = (0..500)
            .map(|i| {
                let p = &parts[i];
                let b = [
                    rng.range(-2e-3, 2e-3),
                    rng.range(-2e-3, 2e-3),
                    rng.range(-2e-3, 2e-3),
                ];
                // Repulsive: f = -F b/|b| plus a random part of at most F/2.
                let bl = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
                let fm = rng.range(0.2e-3, 1e-3);
                let mut force = [0.0; 3];
                for (a, fa) in force.iter_mut().enumerate() {
                    *fa = -fm * b[a] / bl + rng.range(-0.28e-3, 0.28e-3) * fm / 1e-3;
                }
                Contact {
                    id_i: p.id,
                    id_j: Some(0),
                    point: p.pos,
                    branch: b,
                    force,
                    centre_i: p.pos,
                }
            })
            .collect();
        let total_m: f64 = 12.0 * parts.iter().map(|p| p.mass).sum::<f64>();
        let total_fb: f64 = -12.0
            * contacts
                .iter()
                .map(|c| (0..3).map(|a| c.force[a] * c.branch[a]).sum::<f64>())
                .sum::<f64>();
        let grid = Grid {
            r_min: 0.02 - 7e-3,
            r_max: 0.10 + 7e-3,
            nr: ((0.094 / (w / 4.0)).round() as usize) + 1,
            z_min: -7e-3,
            z_max: 0.037,
            nz: ((0.044 / (w / 4.0)).round() as usize) + 1,
        };
        let opts = CgOptions::for_diameter(2.0 * w);
        let cg = coarse_grain(
            &[Snapshot {
                t: 0.0,
                particles: parts,
                contacts,
            }],
            &grid,
            &opts,
        )
        .unwrap();
        let integrate = |f: &dyn Fn(usize) -> f64| {
            let mut s = 0.0;
            for iz in 0..grid.nz {
                for ir in 0..grid.nr {
                    let wr = if ir == 0 || ir == grid.nr - 1 {
                        0.5
                    } else {
                        1.0
                    };
                    let wz = if iz == 0 || iz == grid.nz - 1 {
                        0.5
                    } else {
                        1.0
                    };
                    s += wr * wz * 2.0 * PI * grid.r(ir) * f(grid.index(ir, iz));
                }
            }
            s * grid.dr() * grid.dz()
        };
        let m = integrate(&|k| cg.mass_density[k]);
        assert!(rel(m, total_m) < 1e-4, "{m} vs {total_m}");
        let tr = integrate(&|k| {
            let s = cg.stress_contact[k];
            s[0][0] + s[1][1] + s[2][2]
        });
        assert!(rel(tr, total_fb) < 5e-4, "{tr} vs {total_fb}");
        eprintln!(
            "mass integral error {:e}, trace integral error {:e}",
            rel(m, total_m),
            rel(tr, total_fb)
        );
    }

    #[test]
    fn sector_images_equal_replicated_full_cell() {
        // A 30 degree sector with n = 12 against its 12 rotated copies with
        // n = 1: identical fields (rotation invariance of the angle average),
        // up to summation-order rounding: 1e-9 relative to the field scale.
        let parts = sector_packing(300, 21, |_, r| {
            [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)]
        });
        let mut rng = Rng(8);
        let contacts: Vec<Contact> = (0..200)
            .map(|i| {
                let p = &parts[i];
                Contact {
                    id_i: p.id,
                    id_j: Some(0),
                    point: p.pos,
                    branch: [
                        rng.range(-2e-3, 2e-3),
                        rng.range(-2e-3, 2e-3),
                        rng.range(-2e-3, 2e-3),
                    ],
                    force: [
                        rng.range(-1e-3, 1e-3),
                        rng.range(-1e-3, 1e-3),
                        rng.range(-1e-3, 1e-3),
                    ],
                    centre_i: p.pos,
                }
            })
            .collect();
        let rot = |v: &[f64; 3], a: f64| {
            let (s, c) = a.sin_cos();
            [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
        };
        let mut fp = Vec::new();
        let mut fc = Vec::new();
        for k in 0..12 {
            let a = k as f64 * PI / 6.0;
            fp.extend(parts.iter().map(|p| Particle {
                pos: rot(&p.pos, a),
                vel: rot(&p.vel, a),
                ..*p
            }));
            fc.extend(contacts.iter().map(|c| Contact {
                point: rot(&c.point, a),
                branch: rot(&c.branch, a),
                force: rot(&c.force, a),
                centre_i: rot(&c.centre_i, a),
                ..*c
            }));
        }
        let grid = small_grid();
        let opts = CgOptions::for_diameter(2e-3);
        let sec = coarse_grain(
            &[Snapshot {
                t: 0.0,
                particles: parts,
                contacts,
            }],
            &grid,
            &opts,
        )
        .unwrap();
        let full = coarse_grain(
            &[Snapshot {
                t: 0.0,
                particles: fp,
                contacts: fc,
            }],
            &grid,
            &CgOptions {
                sector_images: 1,
                ..opts
            },
        )
        .unwrap();
        let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-9 * scale;
        let smax = |v: &[f64]| {
            v.iter()
                .map(|x| x.abs())
                .filter(|x| x.is_finite())
                .fold(0.0, f64::max)
        };
        let ms = smax(&full.mass_density);
        let ps = full
            .stress
            .iter()
            .flatten()
            .flatten()
            .map(|x| x.abs())
            .fold(0.0, f64::max);
        for k in 0..grid.len() {
            assert!(close(sec.mass_density[k], full.mass_density[k], ms));
            for a in 0..3 {
                if full.mass_density[k] > 1e-6 * ms {
                    assert!(
                        close(sec.velocity[k][a], full.velocity[k][a], 1.0),
                        "v node {k}"
                    );
                }
                for b in 0..3 {
                    assert!(
                        close(sec.stress[k][a][b], full.stress[k][a][b], ps),
                        "sigma node {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn strain_rate_of_linear_omega_is_exact() {
        // omega = a r + b z: central and one-sided differences are exact, so
        // gamma_dot = r/2 sqrt(a^2 + b^2) to rounding (1e-10 relative).
        let g = Grid {
            r_min: 0.02,
            r_max: 0.1,
            nr: 9,
            z_min: 0.0,
            z_max: 0.04,
            nz: 5,
        };
        let (a, b) = (3.0, -4.0);
        let mut om: Vec<f64> = (0..g.len())
            .map(|k| a * g.r(k % g.nr) + b * g.z(k / g.nr))
            .collect();
        let gd = strain_rate_field(&g, &om).unwrap();
        for k in 0..g.len() {
            assert!(rel(gd[k], 0.5 * g.r(k % g.nr) * 5.0) < 1e-10, "node {k}");
        }
        // A NaN neighbour falls back to one-sided differences.
        om[g.index(4, 2)] = f64::NAN;
        let gd = strain_rate_field(&g, &om).unwrap();
        assert!(gd[g.index(4, 2)].is_nan());
        assert!(rel(gd[g.index(3, 2)], 0.5 * g.r(3) * 5.0) < 1e-10);
    }

    #[test]
    fn shear_stress_definitions() {
        // Pure shear s_rtheta = 5: J2 = 25 -> 5; both definitions 5.
        let s = 5.0;
        let t: Tensor = [[100.0, s, 0.0], [s, 100.0, 0.0], [0.0, 0.0, 100.0]];
        assert!((pressure(&t) - 100.0).abs() < 1e-12);
        assert!((shear_stress(&t, ShearStress::SqrtJ2) - s).abs() < 1e-12);
        assert!((shear_stress(&t, ShearStress::RThetaZTheta) - s).abs() < 1e-12);
        // Uniaxial zz = p: J2 = p^2/3, no r-theta/z-theta shear.
        let u: Tensor = [[0.0; 3], [0.0; 3], [0.0, 0.0, 3.0]];
        assert!((shear_stress(&u, ShearStress::SqrtJ2) - 3.0 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(shear_stress(&u, ShearStress::RThetaZTheta), 0.0);
        // Antisymmetric part is ignored.
        let a: Tensor = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0; 3]];
        assert_eq!(shear_stress(&a, ShearStress::SqrtJ2), 0.0);
    }

    #[test]
    fn bad_inputs_are_reported() {
        let g = Grid {
            r_min: 0.02,
            r_max: 0.1,
            nr: 1,
            z_min: 0.0,
            z_max: 0.04,
            nz: 5,
        };
        let o = CgOptions::for_diameter(2e-3);
        let s = Snapshot {
            t: 1.0,
            particles: vec![Particle {
                id: 7,
                radius: 1e-3,
                mass: 0.0,
                pos: [0.05, 0.0, 0.01],
                vel: [0.0; 3],
            }],
            contacts: vec![],
        };
        assert!(coarse_grain(std::slice::from_ref(&s), &g, &o)
            .unwrap_err()
            .contains("nr = 1"));
        let g = Grid { nr: 5, ..g };
        assert!(coarse_grain(std::slice::from_ref(&s), &g, &o)
            .unwrap_err()
            .contains("id 7"));
        assert!(coarse_grain(&[], &g, &o)
            .unwrap_err()
            .contains("no snapshots"));
        let bad = CgOptions {
            sector_images: 0,
            ..o
        };
        assert!(coarse_grain(&[s], &g, &bad)
            .unwrap_err()
            .contains("sector_images"));
        let g2 = Grid { r_min: -0.1, ..g };
        assert!(g2.validate().unwrap_err().contains("r_min"));
    }
}
