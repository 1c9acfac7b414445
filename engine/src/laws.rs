//! Contact laws: every force law of the engine, in one place.
//!
//! Sign and frame conventions, used by every function here:
//! - `delta` is the overlap of two surfaces in m (`delta > 0` in contact);
//!   the surface gap is `s = -delta` in m.
//! - `delta_dot` is the rate of change of the overlap in m/s (positive while
//!   the particles approach).
//! - Scalar normal forces are *repulsive when positive*, in N.
//!
//! Paper: "Macroscopic bulk cohesion and torque for wet granular materials"
//! (`shared/seed/000_a4c92035fd57e7b4.txt`); equation numbers refer to it.

use glam::DVec3;

/// Linear normal spring-dashpot (paper, section 2):
///
/// `f_n = k * delta + gamma_0 * d(delta)/dt` while `delta > 0`, zero otherwise.
///
/// Units: `k` in N/m, `gamma_0` in kg/s (absolute damping, independent of the
/// particle masses), result in N. The force is not clipped at zero: at the end
/// of a contact the viscous term may pull slightly, as in MercuryDPM and
/// LIGGGHTS. With `clip_at_zero` the result is `max(f_n, 0)` (YADE's choice).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalLaw {
    /// Normal stiffness k, N/m.
    pub stiffness: f64,
    /// Normal viscous damping gamma_0, kg/s.
    pub damping: f64,
    /// Clip the total normal force at zero (no viscous pull).
    pub clip_at_zero: bool,
}

impl NormalLaw {
    /// Normal force in N for overlap `delta` (m) and overlap rate `delta_dot` (m/s).
    #[inline(always)]
    pub fn force(&self, delta: f64, delta_dot: f64) -> f64 {
        if delta <= 0.0 {
            return 0.0;
        }
        let f = self.stiffness * delta + self.damping * delta_dot;
        if self.clip_at_zero {
            f.max(0.0)
        } else {
            f
        }
    }

    /// Elastic energy in J stored at overlap `delta`: `k delta^2 / 2`.
    pub fn energy(&self, delta: f64) -> f64 {
        if delta <= 0.0 {
            0.0
        } else {
            0.5 * self.stiffness * delta * delta
        }
    }

    /// Duration in s of a binary contact with effective mass `m_eff` (kg) for the
    /// unclipped law: `t_c = pi / sqrt(k/m_eff - (gamma_0/(2 m_eff))^2)`.
    /// Returns `None` for an overdamped contact.
    pub fn contact_time(&self, m_eff: f64) -> Option<f64> {
        let w2 = self.stiffness / m_eff - (self.damping / (2.0 * m_eff)).powi(2);
        (w2 > 0.0).then(|| std::f64::consts::PI / w2.sqrt())
    }

    /// Normal restitution coefficient of a binary contact of effective mass
    /// `m_eff` (kg) for the unclipped law: `e = exp(-gamma_0 t_c / (2 m_eff))`.
    pub fn restitution(&self, m_eff: f64) -> Option<f64> {
        self.contact_time(m_eff)
            .map(|tc| (-self.damping * tc / (2.0 * m_eff)).exp())
    }
}

/// Which part of the tangential force the Coulomb limit bounds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CoulombLimit {
    /// The whole force, spring plus dashpot: `|k_t xi + gamma_t v_t| <= mu_p f_n`
    /// (MercuryDPM's sliding friction, the paper's code).
    #[default]
    Total,
    /// The spring part only: while `|k_t xi| <= mu_p f_n` the force is
    /// `k_t xi + gamma_t v_t` with the dashpot unbounded; beyond it the spring
    /// is scaled to the limit and the dashpot is dropped. This is LIGGGHTS
    /// 3.8.0's `tangential history` and YADE 2023.02a's
    /// `Law2_ScGeom_ViscElPhys_Basic` (with `k_t = 0` the dashpot is never
    /// bounded in either code).
    Spring,
}

/// Which normal force sets the Coulomb limit `mu_p f`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalInLimit {
    /// `f = max(f_n, 0)`: the repulsive part of the normal spring-dashpot
    /// force; a contact pulled by its dashpot at the end of an impact has no
    /// friction (MercuryDPM, LIGGGHTS, YADE).
    #[default]
    Repulsive,
    /// `f = |f_n|`: the magnitude of the normal spring-dashpot force, so a
    /// pulled contact keeps friction (LAMMPS 2021's `pair_style granular`,
    /// `Fncrit = fabs(Fntot)` for the hooke model).
    Magnitude,
}

/// Which lever arm a tangential contact takes from a particle's centre.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lever {
    /// The contact point, `r - delta/2` (the centre of the overlap):
    /// MercuryDPM, LIGGGHTS, YADE.
    #[default]
    ContactPoint,
    /// The full radius `r` (LAMMPS 2021: `pair_style granular` for the
    /// relative tangential velocity, `fix wall/gran` for the wall's
    /// velocity and torque).
    Radius,
}

impl Lever {
    /// The lever arm of a particle of radius `r` in a contact of overlap
    /// `delta`, given `contact = r - delta/2`.
    #[inline(always)]
    pub fn arm(self, r: f64, contact: f64) -> f64 {
        match self {
            Lever::ContactPoint => contact,
            Lever::Radius => r,
        }
    }
}

/// Linear tangential spring with history plus dashpot, with a Coulomb limit
/// (PARAMETERS.md, "tangential"; the paper's group's drivers):
///
/// `f_t = k_t xi + gamma_t v_t`, `|f_t| <= mu_p max(f_n, 0)`,
///
/// where `xi` (m) is the tangential spring, advanced by `v_t dt` each step and
/// projected onto the current tangent plane before that (no rescaling), `v_t`
/// (m/s) is the tangential relative velocity at the contact point and `f_n` is
/// the normal spring-dashpot force only: the capillary force is not in the
/// limit. When the limit is exceeded, `f_t` is scaled down to it and the spring
/// is reset to `xi = (f_t - gamma_t v_t) / k_t`. With
/// [`CoulombLimit::Spring`] the limit bounds `k_t xi` alone (see there).
///
/// Units: `k_t` N/m, `gamma_t` kg/s, `mu_p` dimensionless.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TangentialLaw {
    /// Tangential stiffness k_t, N/m.
    pub stiffness: f64,
    /// Tangential damping gamma_t, kg/s.
    pub damping: f64,
    /// Sliding friction coefficient mu_p (static = dynamic).
    pub friction: f64,
    /// What the Coulomb limit bounds.
    pub limit: CoulombLimit,
    /// Which normal force sets the limit.
    pub normal_in_limit: NormalInLimit,
    /// The lever arm of the relative tangential velocity at the contact,
    /// `v_j - v_i - (l_i w_i + l_j w_j) x n`, of particle and wall contacts.
    pub velocity_lever: Lever,
    /// The lever arm of a wall contact's torque on the particle, `l n x f_t`
    /// (a particle pair's torque is always about the contact point).
    pub wall_torque_lever: Lever,
}

impl TangentialLaw {
    /// Whether the law can ever produce a force.
    #[inline(always)]
    pub fn active(&self) -> bool {
        match self.limit {
            CoulombLimit::Total => {
                self.friction > 0.0 && (self.stiffness > 0.0 || self.damping > 0.0)
            }
            CoulombLimit::Spring => {
                self.damping > 0.0 || (self.friction > 0.0 && self.stiffness > 0.0)
            }
        }
    }

    /// Advance the spring `xi` for one step and return the tangential force (N)
    /// on the first body, given the unit normal `n` (first to second body), the
    /// tangential relative velocity `vt` (m/s, second body relative to the first,
    /// already in the tangent plane), the repulsive normal force `f_n` (N) and the
    /// time step `dt` (s). Returns the force and whether the contact slides.
    ///
    /// This is [`TangentialLaw::trial`], then the scale `fmax / |f|`, then
    /// [`TangentialLaw::finish`]; the pair loop runs the three over a batch of
    /// contacts at a time, with the same bits.
    #[inline(always)]
    pub fn force(&self, xi: &mut DVec3, n: DVec3, vt: DVec3, f_n: f64, dt: f64) -> (DVec3, bool) {
        let t = self.trial(xi, n, vt, f_n, dt);
        let scale = if t.f2 > t.fmax * t.fmax {
            t.fmax / t.f2.sqrt()
        } else {
            0.0
        };
        self.finish(&t, scale, xi, vt)
    }

    /// First part of [`TangentialLaw::force`]: the spring `xi` projected onto
    /// the tangent plane and advanced by `vt dt`, the force before the limit
    /// (`k_t xi + gamma_t v_t` for [`CoulombLimit::Total`], `k_t xi` for
    /// [`CoulombLimit::Spring`]), its square and the limit `mu_p max(f_n, 0)` (`mu_p |f_n|` with
    /// [`NormalInLimit::Magnitude`]).
    #[inline(always)]
    pub fn trial(&self, xi: &mut DVec3, n: DVec3, vt: DVec3, f_n: f64, dt: f64) -> TangentialTrial {
        let proj = *xi - xi.dot(n) * n;
        *xi = proj + vt * dt;
        let fmax = self.friction
            * match self.normal_in_limit {
                NormalInLimit::Repulsive => f_n.max(0.0),
                NormalInLimit::Magnitude => f_n.abs(),
            };
        let f = match self.limit {
            CoulombLimit::Total => self.stiffness * *xi + self.damping * vt,
            CoulombLimit::Spring => self.stiffness * *xi,
        };
        TangentialTrial {
            f,
            f2: f.length_squared(),
            fmax,
        }
    }

    /// Last part of [`TangentialLaw::force`]: with `scale = fmax / |f|` of the
    /// trial `t`, the force and whether it slides; a sliding contact's spring
    /// is reset to the limit (`xi = (f_t - gamma_t v_t) / k_t`, or scaled for
    /// [`CoulombLimit::Spring`]).
    #[inline(always)]
    pub fn finish(
        &self,
        t: &TangentialTrial,
        scale: f64,
        xi: &mut DVec3,
        vt: DVec3,
    ) -> (DVec3, bool) {
        let slides = t.f2 > t.fmax * t.fmax;
        match self.limit {
            CoulombLimit::Total => {
                if slides {
                    // One division for the scale and one for the spring reset.
                    let ft = t.f * scale;
                    if self.stiffness > 0.0 {
                        *xi = (ft - self.damping * vt) * (1.0 / self.stiffness);
                    } else {
                        *xi = DVec3::ZERO;
                    }
                    (ft, true)
                } else {
                    (t.f, false)
                }
            }
            CoulombLimit::Spring => {
                if slides {
                    *xi *= scale;
                    (t.f * scale, true)
                } else {
                    (t.f + self.damping * vt, false)
                }
            }
        }
    }

    /// Elastic energy in J of the tangential spring: `k_t |xi|^2 / 2`.
    pub fn energy(&self, xi: DVec3) -> f64 {
        0.5 * self.stiffness * xi.length_squared()
    }
}

/// The tangential force of one contact before the Coulomb limit (see
/// [`TangentialLaw::trial`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TangentialTrial {
    /// Force before the limit, N.
    pub f: DVec3,
    /// Its square, N^2.
    pub f2: f64,
    /// The limit `mu_p max(f_n, 0)`, N.
    pub fmax: f64,
}

/// Effective radius convention of a liquid bridge between radii r_i and r_j.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BridgeRadius {
    /// `r = 2 r_i r_j / (r_i + r_j)`: the harmonic mean, the paper's eq. 3
    /// (Derjaguin approximation). Against a flat wall (`r_j -> inf`): `2 r_i`.
    Harmonic,
    /// `r = r_i r_j / (r_i + r_j)`: the reduced radius of MercuryDPM's 2015
    /// Willett kernel, half the harmonic mean. Against a flat wall: `r_i`.
    Reduced,
}

impl BridgeRadius {
    /// Effective radius in m of two spheres of radii `ri`, `rj` (m); `rj = inf`
    /// for a flat wall.
    #[inline(always)]
    pub fn effective(self, ri: f64, rj: f64) -> f64 {
        let harmonic = if rj.is_infinite() {
            2.0 * ri
        } else {
            2.0 * ri * rj / (ri + rj)
        };
        match self {
            BridgeRadius::Harmonic => harmonic,
            BridgeRadius::Reduced => 0.5 * harmonic,
        }
    }
}

/// Willett liquid bridge (paper eqs. 2 to 4; Willett et al. 2000):
///
/// - no force on approach before the first contact (the bridge forms on
///   contact, `delta >= 0`);
/// - in contact (`delta >= 0`): constant `f_0 = 2 pi gamma r cos(theta)`;
/// - after separation, gap `s > 0`: eq. 2,
///   `f_c = 2 pi gamma r cos(theta) / (1 + 1.05 S + 2.5 S^2)`,
///   `S = s sqrt(r / V_b)`;
/// - rupture once `s > S_c = (1 + theta/2) V_b^(1/3)` (eq. 4, theta in
///   radians); a new bridge needs a new contact.
///
/// `r` is the effective radius of eq. 3 (see [`BridgeRadius`]). Units: surface
/// tension `gamma` N/m, contact angle `theta` rad, bridge volume `V_b` m^3,
/// lengths m, force N (attractive, pulling the two surfaces together).
/// `V_b = 0` means dry: no bridge forms at all.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WillettLaw {
    /// Surface tension gamma, N/m.
    pub surface_tension: f64,
    /// Contact angle theta, rad.
    pub contact_angle: f64,
    /// Bridge volume V_b, m^3.
    pub volume: f64,
    /// Effective radius convention (eq. 3 or MercuryDPM's).
    pub radius: BridgeRadius,
}

impl WillettLaw {
    /// Rupture distance S_c in m (eq. 4).
    #[inline(always)]
    pub fn rupture_distance(&self) -> f64 {
        (1.0 + 0.5 * self.contact_angle) * self.volume.cbrt()
    }

    /// Whether bridges can form at all (`V_b > 0`).
    #[inline(always)]
    pub fn wet(&self) -> bool {
        self.volume > 0.0
    }

    /// Force in N while in contact: `f_0 = 2 pi gamma r cos(theta)` for the
    /// effective radius `r_eff` (m).
    #[inline(always)]
    pub fn contact_force(&self, r_eff: f64) -> f64 {
        let k = self.constants();
        k.two_pi_gamma * r_eff * k.cos_theta
    }

    /// The constant factors: `2 pi gamma`, `cos(theta)` and S_c.
    #[inline(always)]
    pub fn constants(&self) -> BridgeConstants {
        BridgeConstants {
            two_pi_gamma: 2.0 * std::f64::consts::PI * self.surface_tension,
            cos_theta: self.contact_angle.cos(),
            rupture: self.rupture_distance(),
            ..BridgeConstants::default()
        }
    }

    /// Force in N of a formed bridge at gap `s` (m); eq. 2 for `s > 0`, the
    /// constant contact force for `s <= 0`, zero beyond the rupture distance.
    #[inline(always)]
    pub fn force(&self, r_eff: f64, s: f64) -> f64 {
        self.force_with(r_eff, s, &self.constants())
    }

    /// [`WillettLaw::force`] with its constants `k` ([`WillettLaw::constants`]).
    #[inline(always)]
    pub fn force_with(&self, r_eff: f64, s: f64, k: &BridgeConstants) -> f64 {
        let f0 = k.two_pi_gamma * r_eff * k.cos_theta;
        if s <= 0.0 {
            return f0;
        }
        if s > k.rupture {
            return 0.0;
        }
        let sn = s * (r_eff / self.volume).sqrt();
        f0 / (1.0 + 1.05 * sn + 2.5 * sn * sn)
    }

    /// Potential energy in J of a formed bridge at gap `0 <= s <= S_c`, relative
    /// to the energy at `s = 0`: `U(s) = int_0^s f_c(s') ds'`, so that
    /// `f_c = dU/ds` (the force is attractive: the energy grows with the gap).
    /// Closed form: with `q(S) = 2.5 S^2 + 1.05 S + 1`, `D = 4*2.5*1 - 1.05^2`,
    /// `int dS / q = (2 / sqrt(D)) atan((5 S + 1.05) / sqrt(D))`.
    pub fn energy(&self, r_eff: f64, s: f64) -> f64 {
        if s <= 0.0 {
            return -self.contact_force(r_eff) * (-s);
        }
        let scale = (r_eff / self.volume).sqrt();
        let d = 10.0 - 1.05f64 * 1.05;
        let sd = d.sqrt();
        let prim = |x: f64| (2.0 / sd) * ((5.0 * x + 1.05) / sd).atan();
        self.contact_force(r_eff) / scale * (prim(s * scale) - prim(0.0))
    }
}

/// The capillary law of LIGGGHTS' `easo/capillary/viscous` model (its
/// capillary part; a Soulie-type expression), for cross-code parity:
///
/// `F = pi gamma sqrt(r_i r_j) (exp(A s / R_2 + B) + C)`, with
/// `R_2 = max(r_i, r_j)`, `V* = V_b / R_2^3`, `A = -1.1 V*^-0.53`,
/// `B = (-0.148 ln V* - 0.96) theta^2 - 0.0082 ln V* + 0.48`,
/// `C = 0.0018 ln V* + 0.078`, and `s = 0` while in contact. Like the
/// Willett law here, the bridge forms only on contact, the force is constant
/// in contact, and the bridge ruptures at `S_c = (1 + theta/2) V_b^(1/3)`
/// (EXTERNAL_CODES.md and adapters/liggghts/RESEARCH.md, checked against
/// LIGGGHTS runs to 2e-10). Against a flat wall `r_j = r_i` is used.
///
/// Units: `gamma` N/m, `theta` rad, `V_b` m^3, lengths m, force N (attractive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EasoLaw {
    /// Surface tension gamma, N/m.
    pub surface_tension: f64,
    /// Contact angle theta, rad.
    pub contact_angle: f64,
    /// Bridge volume V_b, m^3.
    pub volume: f64,
}

impl EasoLaw {
    /// Force in N of a formed bridge between radii `ri`, `rj` (m) at gap `s` (m;
    /// `s <= 0` in contact), zero beyond the rupture distance.
    #[inline(always)]
    pub fn force(&self, ri: f64, rj: f64, s: f64) -> f64 {
        let rj = if rj.is_finite() { rj } else { ri };
        if s > self.rupture_distance() {
            return 0.0;
        }
        self.force_with(ri, rj, s, &self.coefficients(ri.max(rj)))
    }

    /// Rupture distance `S_c = (1 + theta/2) V_b^(1/3)`, m.
    #[inline(always)]
    pub fn rupture_distance(&self) -> f64 {
        (1.0 + 0.5 * self.contact_angle) * self.volume.cbrt()
    }

    /// The coefficients `A`, `B`, `C` (and `exp B`) for the larger radius
    /// `r2` (m): they depend on the pair only through `r2`.
    pub fn coefficients(&self, r2: f64) -> EasoCoefficients {
        let lv = (self.volume / (r2 * r2 * r2)).ln();
        let a = -1.1 * (self.volume / (r2 * r2 * r2)).powf(-0.53);
        let th = self.contact_angle;
        let b = (-0.148 * lv - 0.96) * th * th - 0.0082 * lv + 0.48;
        let c = 0.0018 * lv + 0.078;
        EasoCoefficients {
            a,
            b,
            c,
            exp_b: b.exp(),
        }
    }

    /// The force of [`EasoLaw::force`] inside the rupture distance, with the
    /// coefficients `k` of `r2 = max(ri, rj)` (both radii finite). In contact
    /// `exp(A s / R_2 + B)` is `exp B` exactly (`A s / R_2` is a signed zero).
    #[inline(always)]
    pub fn force_with(&self, ri: f64, rj: f64, s: f64, k: &EasoCoefficients) -> f64 {
        let e = if s > 0.0 {
            (k.a * s / ri.max(rj) + k.b).exp()
        } else {
            k.exp_b
        };
        std::f64::consts::PI * self.surface_tension * (ri * rj).sqrt() * (e + k.c)
    }
}

/// The radius-dependent coefficients of [`EasoLaw`] for one larger radius
/// `R_2` (dimensionless).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EasoCoefficients {
    /// `A = -1.1 V*^-0.53`.
    pub a: f64,
    /// `B = (-0.148 ln V* - 0.96) theta^2 - 0.0082 ln V* + 0.48`.
    pub b: f64,
    /// `C = 0.0018 ln V* + 0.078`.
    pub c: f64,
    /// `exp B`: the exponential in contact.
    pub exp_b: f64,
}

/// YADE 2023.02a's `Willett_analytic` capillary law of `ViscElCapMat`, for
/// cross-code parity (adapters/yade/RESEARCH.md, case 3, checked against
/// YADE runs to 1e-15):
///
/// - the bridge forms on contact (`delta >= 0`) but pulls with no force while
///   in contact (the paper has `f_0` there);
/// - after separation, gap `s > 0`: the paper's eq. 2 with the harmonic-mean
///   radius `r = 2 r_i r_j / (r_i + r_j)`;
/// - rupture once `s > (1 + theta/2) (V_b^(1/3) + 0.1 V_b^(2/3) / r)`
///   (Willett et al. 2000, eq. 15), later than the paper's eq. 4 by
///   `0.1 V_b^(1/3) / r` (2.5 % at 20 nl and r = 1.1 mm).
///
/// Units as [`WillettLaw`]; `min_radius` (m) is the smallest particle radius
/// of the packing: the rupture distance is largest for the smallest `r`, and
/// the neighbour list must reach it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WillettYadeLaw {
    /// Surface tension gamma, N/m.
    pub surface_tension: f64,
    /// Contact angle theta, rad.
    pub contact_angle: f64,
    /// Bridge volume V_b, m^3.
    pub volume: f64,
    /// Smallest particle radius of the packing, m.
    pub min_radius: f64,
}

impl WillettYadeLaw {
    /// Rupture gap in m for the harmonic-mean radius `r_eff` (m).
    #[inline(always)]
    pub fn rupture_gap(&self, r_eff: f64) -> f64 {
        self.rupture_gap_with(r_eff, &self.constants())
    }

    /// The constant factors: `2 pi gamma`, `cos(theta)`, `1 + theta/2`,
    /// `V_b^(1/3)` and `0.1 V_b^(2/3)`.
    #[inline(always)]
    pub fn constants(&self) -> BridgeConstants {
        let v3 = self.volume.cbrt();
        BridgeConstants {
            two_pi_gamma: 2.0 * std::f64::consts::PI * self.surface_tension,
            cos_theta: self.contact_angle.cos(),
            rupture: 1.0 + 0.5 * self.contact_angle,
            v3,
            v3sq: 0.1 * v3 * v3,
        }
    }

    /// [`WillettYadeLaw::rupture_gap`] with its constants `k`.
    #[inline(always)]
    pub fn rupture_gap_with(&self, r_eff: f64, k: &BridgeConstants) -> f64 {
        k.rupture * (k.v3 + k.v3sq / r_eff)
    }

    /// Force in N of a formed bridge at gap `s` (m): zero in contact
    /// (`s <= 0`) and beyond the rupture gap, eq. 2 between.
    #[inline(always)]
    pub fn force(&self, r_eff: f64, s: f64) -> f64 {
        self.force_with(r_eff, s, &self.constants())
    }

    /// [`WillettYadeLaw::force`] with its constants `k`
    /// ([`WillettYadeLaw::constants`]).
    #[inline(always)]
    pub fn force_with(&self, r_eff: f64, s: f64, k: &BridgeConstants) -> f64 {
        if s <= 0.0 || s > self.rupture_gap_with(r_eff, k) {
            return 0.0;
        }
        let sn = s * (r_eff / self.volume).sqrt();
        k.two_pi_gamma * r_eff * k.cos_theta / (1.0 + 1.05 * sn + 2.5 * sn * sn)
    }
}

/// The constant factors of the Willett laws, evaluated once per run by
/// [`PreparedBridge`] (and on every call by the plain `force`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BridgeConstants {
    /// `2 pi gamma`, N/m.
    pub two_pi_gamma: f64,
    /// `cos(theta)`.
    pub cos_theta: f64,
    /// [`WillettLaw`]: the rupture distance S_c (eq. 4), m;
    /// [`WillettYadeLaw`]: the factor `1 + theta/2`.
    pub rupture: f64,
    /// [`WillettYadeLaw`]: `V_b^(1/3)`, m.
    pub v3: f64,
    /// [`WillettYadeLaw`]: `0.1 V_b^(1/3) V_b^(1/3)`, m^2.
    pub v3sq: f64,
}

/// Liquid bridge law of a case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BridgeLaw {
    /// Dry: no liquid bridges.
    None,
    /// The paper's Willett law.
    Willett(WillettLaw),
    /// LIGGGHTS' easo capillary law (parity with LIGGGHTS).
    Easo(EasoLaw),
    /// YADE's Willett_analytic law (parity with YADE).
    WillettYade(WillettYadeLaw),
}

impl BridgeLaw {
    /// Rupture distance in m (0 when dry): the largest over all pairs, the
    /// reach the neighbour list needs.
    pub fn rupture_distance(&self) -> f64 {
        match self {
            BridgeLaw::Willett(w) if w.wet() => w.rupture_distance(),
            BridgeLaw::Easo(e) if e.volume > 0.0 => e.rupture_distance(),
            BridgeLaw::WillettYade(y) if y.volume > 0.0 => y.rupture_gap(y.min_radius),
            _ => 0.0,
        }
    }

    /// Rupture gap in m of a bridge between radii `ri`, `rj` (m; `rj`
    /// infinite for a flat wall).
    #[inline(always)]
    pub fn rupture_gap(&self, ri: f64, rj: f64) -> f64 {
        match self {
            BridgeLaw::WillettYade(y) => y.rupture_gap(BridgeRadius::Harmonic.effective(ri, rj)),
            _ => self.rupture_distance(),
        }
    }

    /// Whether bridges can form.
    pub fn wet(&self) -> bool {
        match self {
            BridgeLaw::None => false,
            BridgeLaw::Willett(w) => w.wet(),
            BridgeLaw::Easo(e) => e.volume > 0.0,
            BridgeLaw::WillettYade(y) => y.volume > 0.0,
        }
    }

    /// Force in N of a formed bridge between radii `ri`, `rj` (m; `rj`
    /// infinite for a flat wall) at gap `s` (m; `s <= 0` in contact).
    #[inline(always)]
    pub fn force(&self, ri: f64, rj: f64, s: f64) -> f64 {
        match self {
            BridgeLaw::None => 0.0,
            BridgeLaw::Willett(w) => w.force(w.radius.effective(ri, rj), s),
            BridgeLaw::Easo(e) => e.force(ri, rj, s),
            BridgeLaw::WillettYade(y) => y.force(BridgeRadius::Harmonic.effective(ri, rj), s),
        }
    }

    /// The bridge volume, m^3 (0 when dry).
    pub fn volume(&self) -> f64 {
        match self {
            BridgeLaw::None => 0.0,
            BridgeLaw::Willett(w) => w.volume,
            BridgeLaw::Easo(e) => e.volume,
            BridgeLaw::WillettYade(y) => y.volume,
        }
    }
}

/// A [`BridgeLaw`] with its constant factors evaluated once (cosines, cube
/// roots, the rupture distance): the form the force loops use. It calls the
/// laws' own `force_with` and `rupture_gap_with` with those constants, which
/// the plain `force` evaluates on every call, so the results are the same
/// bits (test `prepared_bridge_gives_the_same_bits`). Easo's
/// radius-dependent coefficients are evaluated per particle by the caller
/// ([`EasoLaw::coefficients`]) and passed in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedBridge {
    /// The law.
    pub law: BridgeLaw,
    /// Its constants (for easo only `rupture`, its rupture distance).
    k: BridgeConstants,
}

impl PreparedBridge {
    /// Evaluate the constants of `law`.
    pub fn new(law: BridgeLaw) -> PreparedBridge {
        let k = match law {
            BridgeLaw::Willett(w) => w.constants(),
            BridgeLaw::WillettYade(y) => y.constants(),
            BridgeLaw::Easo(e) => BridgeConstants {
                rupture: e.rupture_distance(),
                ..BridgeConstants::default()
            },
            BridgeLaw::None => BridgeConstants::default(),
        };
        PreparedBridge { law, k }
    }

    /// Whether bridges can form.
    #[inline(always)]
    pub fn wet(&self) -> bool {
        self.law.wet()
    }

    /// [`BridgeLaw::rupture_gap`], m.
    #[inline(always)]
    pub fn rupture_gap(&self, ri: f64, rj: f64) -> f64 {
        match self.law {
            BridgeLaw::WillettYade(y) => {
                y.rupture_gap_with(BridgeRadius::Harmonic.effective(ri, rj), &self.k)
            }
            BridgeLaw::None => 0.0,
            _ => self.k.rupture,
        }
    }

    /// [`BridgeLaw::force`] in N, for radii `ri`, `rj` (m; `rj` infinite for a
    /// flat wall) at gap `s` (m); `ki`, `kj` are the easo coefficients of the
    /// two particles (ignored by the other laws; `kj` is ignored at a wall).
    #[inline(always)]
    pub fn force(
        &self,
        ri: f64,
        rj: f64,
        s: f64,
        ki: &EasoCoefficients,
        kj: &EasoCoefficients,
    ) -> f64 {
        match self.law {
            BridgeLaw::None => 0.0,
            BridgeLaw::Willett(w) => w.force_with(w.radius.effective(ri, rj), s, &self.k),
            BridgeLaw::Easo(e) => {
                if s > self.k.rupture {
                    return 0.0;
                }
                let (rj, k) = if !rj.is_finite() {
                    (ri, ki)
                } else if rj > ri {
                    (rj, kj)
                } else {
                    (rj, ki)
                };
                e.force_with(ri, rj, s, k)
            }
            BridgeLaw::WillettYade(y) => {
                y.force_with(BridgeRadius::Harmonic.effective(ri, rj), s, &self.k)
            }
        }
    }
}

/// All contact laws of a simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaws {
    /// Normal spring-dashpot.
    pub normal: NormalLaw,
    /// Tangential spring-dashpot with Coulomb limit.
    pub tangential: TangentialLaw,
    /// Liquid bridge.
    pub bridge: BridgeLaw,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn willett(radius: BridgeRadius) -> WillettLaw {
        WillettLaw {
            surface_tension: 0.020,
            contact_angle: 20f64.to_radians(),
            volume: 14e-12,
            radius,
        }
    }

    /// Each force law is the derivative of its energy (central finite
    /// difference, step h = 1e-9 of the length scale; the truncation error is
    /// O(h^2) relative, so 1e-6 relative is a safe bound).
    #[test]
    fn willett_force_is_derivative_of_energy() {
        for radius in [BridgeRadius::Harmonic, BridgeRadius::Reduced] {
            let w = willett(radius);
            let r = w.radius.effective(1.1e-3, 0.8e-3);
            let sc = w.rupture_distance();
            for k in 1..20 {
                let s = sc * k as f64 / 20.0;
                let h = 1e-9 * sc;
                let fd = (w.energy(r, s + h) - w.energy(r, s - h)) / (2.0 * h);
                let f = w.force(r, s);
                assert!(((fd - f) / f).abs() < 1e-6, "s={s} fd={fd} f={f}");
            }
        }
    }

    #[test]
    fn normal_force_is_derivative_of_energy() {
        let law = NormalLaw {
            stiffness: 120.0,
            damping: 0.0,
            clip_at_zero: false,
        };
        for k in 1..10 {
            let d = 1e-5 * k as f64;
            let h = 1e-12;
            let fd = (law.energy(d + h) - law.energy(d - h)) / (2.0 * h);
            assert!((fd - law.force(d, 0.0)).abs() / law.force(d, 0.0) < 1e-6);
        }
    }

    #[test]
    fn tangential_force_is_derivative_of_energy() {
        let law = TangentialLaw {
            limit: CoulombLimit::Total,
            normal_in_limit: NormalInLimit::Repulsive,
            velocity_lever: Default::default(),
            wall_torque_lever: Default::default(),
            stiffness: 34.29,
            damping: 0.0,
            friction: 1e9,
        };
        let xi0 = DVec3::new(3e-6, -1e-6, 0.0);
        let h = 1e-12;
        for axis in 0..2 {
            let mut e = DVec3::ZERO;
            e[axis] = h;
            let fd = (law.energy(xi0 + e) - law.energy(xi0 - e)) / (2.0 * h);
            let mut xi = xi0;
            let (f, _) = law.force(&mut xi, DVec3::Z, DVec3::ZERO, 1.0, 0.0);
            assert!((fd - f[axis]).abs() <= 1e-6 * f.length());
        }
    }

    /// The easo force of LIGGGHTS, as measured in its runs
    /// (adapters/liggghts/RESEARCH.md): 1.1580163186e-4 N in contact for
    /// r = 1.1 mm, 20 nl, theta = 20 degrees; 1.0958560663e-4 N for 200 nl.
    #[test]
    fn easo_contact_force_matches_liggghts_runs() {
        for (v, f) in [(20e-12, 1.1580163186e-4), (200e-12, 1.0958560663e-4)] {
            let e = EasoLaw {
                surface_tension: 0.020,
                contact_angle: 20f64.to_radians(),
                volume: v,
            };
            let got = e.force(1.1e-3, 1.1e-3, 0.0);
            assert!(((got - f) / f).abs() < 1e-9, "{got} vs {f}");
        }
    }

    /// `EasoLaw::force` as it was first written (before its coefficients
    /// could be evaluated once per radius).
    fn easo_as_first_written(e: &EasoLaw, ri: f64, rj: f64, s: f64) -> f64 {
        let rj = if rj.is_finite() { rj } else { ri };
        if s > (1.0 + 0.5 * e.contact_angle) * e.volume.cbrt() {
            return 0.0;
        }
        let s = s.max(0.0);
        let r2 = ri.max(rj);
        let lv = (e.volume / (r2 * r2 * r2)).ln();
        let a = -1.1 * (e.volume / (r2 * r2 * r2)).powf(-0.53);
        let th = e.contact_angle;
        let b = (-0.148 * lv - 0.96) * th * th - 0.0082 * lv + 0.48;
        let c = 0.0018 * lv + 0.078;
        std::f64::consts::PI * e.surface_tension * (ri * rj).sqrt() * ((a * s / r2 + b).exp() + c)
    }

    /// `WillettLaw::force` as it was first written (constants on every call).
    fn willett_as_first_written(w: &WillettLaw, r_eff: f64, s: f64) -> f64 {
        let f0 = 2.0 * std::f64::consts::PI * w.surface_tension * r_eff * w.contact_angle.cos();
        if s <= 0.0 {
            return f0;
        }
        if s > (1.0 + 0.5 * w.contact_angle) * w.volume.cbrt() {
            return 0.0;
        }
        let sn = s * (r_eff / w.volume).sqrt();
        f0 / (1.0 + 1.05 * sn + 2.5 * sn * sn)
    }

    /// `WillettYadeLaw::force` as it was first written.
    fn yade_as_first_written(y: &WillettYadeLaw, r_eff: f64, s: f64) -> f64 {
        let v3 = y.volume.cbrt();
        let gap = (1.0 + 0.5 * y.contact_angle) * (v3 + 0.1 * v3 * v3 / r_eff);
        if s <= 0.0 || s > gap {
            return 0.0;
        }
        let sn = s * (r_eff / y.volume).sqrt();
        2.0 * std::f64::consts::PI * y.surface_tension * r_eff * y.contact_angle.cos()
            / (1.0 + 1.05 * sn + 2.5 * sn * sn)
    }

    /// The prepared laws give exactly the bits of the plain ones, and both
    /// the bits of the laws as first written (every constant evaluated on
    /// every call), in contact, stretched, near and beyond rupture, for
    /// unequal radii both ways round and against a wall.
    #[test]
    fn prepared_bridge_gives_the_same_bits() {
        let theta = 20f64.to_radians();
        let laws = [
            BridgeLaw::Willett(willett(BridgeRadius::Harmonic)),
            BridgeLaw::Willett(willett(BridgeRadius::Reduced)),
            BridgeLaw::Easo(EasoLaw {
                surface_tension: 0.020,
                contact_angle: theta,
                volume: 20e-12,
            }),
            BridgeLaw::WillettYade(WillettYadeLaw {
                surface_tension: 0.020,
                contact_angle: theta,
                volume: 200e-12,
                min_radius: 0.8e-3,
            }),
        ];
        let radii = [
            (1.1e-3, 1.1e-3),
            (1.1e-3, 0.8e-3),
            (0.8e-3, 1.1e-3),
            (0.95e-3, f64::INFINITY),
        ];
        for law in laws {
            let p = PreparedBridge::new(law);
            for (ri, rj) in radii {
                let coef = |r: f64| match law {
                    BridgeLaw::Easo(e) => e.coefficients(r),
                    _ => EasoCoefficients::default(),
                };
                let (ki, kj) = (coef(ri), coef(if rj.is_finite() { rj } else { ri }));
                let gap = law.rupture_gap(ri, rj);
                assert_eq!(p.rupture_gap(ri, rj).to_bits(), gap.to_bits(), "{law:?}");
                for k in -3..=45 {
                    let s = gap * k as f64 / 40.0;
                    for s in [s, -0.0, 0.0, gap, gap * (1.0 + 1e-15)] {
                        let want = law.force(ri, rj, s);
                        let first = match law {
                            BridgeLaw::Easo(e) => easo_as_first_written(&e, ri, rj, s),
                            BridgeLaw::Willett(w) => {
                                willett_as_first_written(&w, w.radius.effective(ri, rj), s)
                            }
                            BridgeLaw::WillettYade(y) => yade_as_first_written(
                                &y,
                                BridgeRadius::Harmonic.effective(ri, rj),
                                s,
                            ),
                            BridgeLaw::None => 0.0,
                        };
                        assert_eq!(want.to_bits(), first.to_bits(), "{law:?} s={s}");
                        let got = p.force(ri, rj, s, &ki, &kj);
                        assert_eq!(
                            got.to_bits(),
                            want.to_bits(),
                            "{law:?} ri={ri} rj={rj} s={s}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn rupture_distance_factor_for_20_degrees() {
        let w = willett(BridgeRadius::Harmonic);
        let factor = w.rupture_distance() / w.volume.cbrt();
        assert!((factor - (1.0 + 10f64.to_radians())).abs() < 1e-15);
    }

    #[test]
    fn contact_time_and_restitution_of_paper_pair() {
        // PARAMETERS.md: t_c about 0.677 ms, e about 0.970 for a 2.2 mm pair.
        let law = NormalLaw {
            stiffness: 120.0,
            damping: 0.5e-3,
            clip_at_zero: false,
        };
        let m = 2000.0 * std::f64::consts::PI / 6.0 * 2.2e-3f64.powi(3);
        let tc = law.contact_time(m / 2.0).unwrap();
        let e = law.restitution(m / 2.0).unwrap();
        assert!((tc - 0.677e-3).abs() < 0.001e-3, "{tc}");
        assert!((e - 0.970).abs() < 0.0005, "{e}");
    }

    #[test]
    fn coulomb_limit_excludes_negative_normal_force() {
        let law = TangentialLaw {
            limit: CoulombLimit::Total,
            normal_in_limit: NormalInLimit::Repulsive,
            velocity_lever: Default::default(),
            wall_torque_lever: Default::default(),
            stiffness: 100.0,
            damping: 0.0,
            friction: 0.5,
        };
        let mut xi = DVec3::new(1e-3, 0.0, 0.0);
        let (f, slide) = law.force(&mut xi, DVec3::Z, DVec3::ZERO, -1.0, 1e-5);
        assert!(slide);
        assert_eq!(f, DVec3::ZERO);
    }

    /// LAMMPS' limit, `mu |f_n|`: a contact pulled by its dashpot (f_n = -1 N)
    /// keeps friction mu * 1 N; a pushed one is as with the repulsive limit.
    #[test]
    fn magnitude_limit_keeps_friction_while_the_dashpot_pulls() {
        let law = TangentialLaw {
            limit: CoulombLimit::Total,
            normal_in_limit: NormalInLimit::Magnitude,
            velocity_lever: Default::default(),
            wall_torque_lever: Default::default(),
            stiffness: 100.0,
            damping: 0.0,
            friction: 0.5,
        };
        let mut xi = DVec3::new(1e-1, 0.0, 0.0);
        let (f, slide) = law.force(&mut xi, DVec3::Z, DVec3::ZERO, -1.0, 1e-5);
        assert!(slide);
        assert!((f.length() - 0.5).abs() < 1e-15, "{f:?}");
        assert!((xi.length() - 0.5 / 100.0).abs() < 1e-15, "{xi:?}");
        let repulsive = TangentialLaw {
            normal_in_limit: NormalInLimit::Repulsive,
            velocity_lever: Default::default(),
            wall_torque_lever: Default::default(),
            ..law
        };
        for f_n in [0.3, 2.0] {
            let (mut a, mut b) = (DVec3::new(1e-1, 0.0, 0.0), DVec3::new(1e-1, 0.0, 0.0));
            let fa = law.force(&mut a, DVec3::Z, DVec3::X * 1e-3, f_n, 1e-5);
            let fb = repulsive.force(&mut b, DVec3::Z, DVec3::X * 1e-3, f_n, 1e-5);
            assert_eq!(fa, fb);
            assert_eq!(a, b);
        }
    }
}
