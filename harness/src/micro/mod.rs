//! Two-particle validation cases (`wetcell micro`): each case is an ordinary
//! [`Case`] with explicit particles, run to a [`Trajectory`]; measurements on
//! the trajectory are compared with analytic results.
//!
//! The measurements only read positions, velocities, spins and forces of the
//! trajectory, never engine internals, so that other codes' trajectories can
//! be measured the same way.

use crate::case::{
    BridgeSpec, Case, CaseFile, ContactSpec, ExplicitParticle, Geometry, MotionSpec, NormalSpec,
    OutputSpec, ParticleSpec, RadiusConvention, RunSpec, SizeDistribution, TangentialSpec,
    TimeSpec,
};
use crate::cell::setup;
use serde::Serialize;
use std::f64::consts::PI;
use wetcell_engine::{DVec3, Motion, Simulation, Transform};

pub mod user;

/// Diameter of the paper's mean particle, m.
const D: f64 = 2.2e-3;
/// Density, kg/m^3.
const RHO: f64 = 2000.0;
/// Normal stiffness of the paper, N/m.
const K: f64 = 120.0;
/// Normal damping of the paper, kg/s.
const GAMMA: f64 = 0.5e-3;

/// One compared quantity.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Row {
    /// Micro case name.
    pub case: String,
    /// Code that produced the measurement.
    pub code: String,
    /// Quantity name.
    pub quantity: String,
    /// Unit of `analytic` and `measured`.
    pub unit: String,
    /// Analytic value.
    pub analytic: f64,
    /// Measured value.
    pub measured: f64,
    /// Relative error (see `note` for its definition where it is not
    /// |measured - analytic| / |analytic|).
    pub rel_error: f64,
    /// Tolerance on `rel_error`.
    pub tolerance: f64,
    /// `rel_error <= tolerance`.
    pub pass: bool,
    /// How the analytic value is obtained, or what the error means.
    pub note: String,
}

fn row(
    case: &str,
    quantity: &str,
    unit: &str,
    analytic: f64,
    measured: f64,
    tol: f64,
    note: &str,
) -> Row {
    let rel = if analytic != 0.0 {
        ((measured - analytic) / analytic).abs()
    } else {
        measured.abs()
    };
    Row {
        case: case.into(),
        code: "native".into(),
        quantity: quantity.into(),
        unit: unit.into(),
        analytic,
        measured,
        rel_error: rel,
        tolerance: tol,
        pass: rel <= tol,
        note: note.into(),
    }
}

#[allow(clippy::too_many_arguments)]
fn row_err(
    case: &str,
    quantity: &str,
    unit: &str,
    analytic: f64,
    measured: f64,
    rel: f64,
    tol: f64,
    note: &str,
) -> Row {
    Row {
        rel_error: rel,
        pass: rel <= tol,
        ..row(case, quantity, unit, analytic, measured, tol, note)
    }
}

pub use wetcell_adapters::Trajectory;

fn push(traj: &mut Trajectory, sim: &Simulation) {
    let p = &sim.particles;
    traj.t.push(sim.time());
    traj.pos.push(p.pos.clone());
    traj.vel.push(p.vel.clone());
    traj.spin.push(p.spin.clone());
    traj.force.push(p.force.clone());
}

fn mass(d: f64) -> f64 {
    RHO * PI / 6.0 * d.powi(3)
}

/// Unclipped contact time and restitution for effective mass `m`.
fn linear_tc_e(k: f64, gamma: f64, m: f64) -> (f64, f64) {
    let w = (k / m - (gamma / (2.0 * m)).powi(2)).sqrt();
    let tc = PI / w;
    (tc, (-gamma * tc / (2.0 * m)).exp())
}

#[allow(clippy::too_many_arguments)]
fn spec(
    name: &str,
    description: &str,
    geometry: Geometry,
    list: Vec<ExplicitParticle>,
    normal: (f64, f64),
    tangential: (f64, f64, f64),
    bridge: BridgeSpec,
    dt: f64,
    duration: f64,
    skin: Option<f64>,
) -> Case {
    let file = CaseFile {
        name: name.into(),
        description: description.into(),
        geometry,
        particles: ParticleSpec {
            density: RHO,
            size: SizeDistribution::Explicit,
            count: None,
            list,
        },
        contact: ContactSpec {
            normal: NormalSpec {
                stiffness: normal.0,
                damping: normal.1,
                clip_at_zero: false,
            },
            tangential: TangentialSpec {
                stiffness: tangential.0,
                damping: tangential.1,
                friction: tangential.2,
                coulomb_limit: Default::default(),
                normal_in_limit: Default::default(),
                velocity_lever: Default::default(),
                wall_torque_lever: Default::default(),
            },
            bridge,
        },
        time: TimeSpec {
            step: format!("{dt:?} s"),
            tc_diameter: None,
            duration,
            allow_large_step: false,
        },
        output: OutputSpec::default(),
        run: RunSpec {
            seed: 1,
            gravity: [0.0; 3],
            skin,
        },
    };
    Case::from_spec(&file, &format!("micro {name}"))
        .unwrap_or_else(|e| panic!("micro case {name}: {e}"))
}

fn particle(id: u64, d: f64, pos: [f64; 3], vel: [f64; 3], motion: MotionSpec) -> ExplicitParticle {
    ExplicitParticle {
        id,
        diameter: d,
        position: pos,
        velocity: vel,
        spin: [0.0; 3],
        motion,
        omega_z: 0.0,
    }
}

/// What a micro case measures.
#[derive(Clone, Debug)]
pub enum Measure {
    /// Head-on impact: contact time and restitution against the linear
    /// spring-dashpot solution for effective mass `m_eff`.
    Impact {
        /// Effective mass, kg.
        m_eff: f64,
        /// Tolerance on both quantities.
        tol: f64,
    },
    /// Oblique impact on a plane (Chung and Ooi 2011 tests 4 to 6).
    Oblique {
        /// Expected tangential velocity after the impact, m/s.
        vt_after: f64,
        /// Expected spin about y after the impact, rad/s.
        spin_after: f64,
        /// Which solution the expectation comes from.
        regime: &'static str,
    },
    /// Kinetic energy conservation of an undamped frictionless impact.
    Energy,
    /// Liquid bridge pull-off between two prescribed particles.
    PullOff {
        /// Relative approach / separation speed, m/s.
        speed: f64,
        /// Overlap at which the pull starts, m.
        overlap: f64,
    },
    /// A collision across the periodic seam against the same collision away
    /// from it; `rotation` is the angle between the two placements, rad.
    Seam {
        /// Rotation of the reference placement relative to the seam placement.
        rotation: f64,
    },
    /// An easo bridge (LIGGGHTS' capillary law) pulled apart from contact
    /// at constant speed: the force curve against the easo formula.
    PullOffEaso {
        /// Gap change per step, m.
        step_gap: f64,
    },
    /// A YADE-compatible Willett bridge (YADE's Willett_analytic) pulled
    /// apart from contact at constant speed: the force curve against that
    /// law, and its differences from the paper's law as measured numbers.
    PullOffYade {
        /// Gap change per step, m.
        step_gap: f64,
    },
}

/// A named two-particle case.
#[derive(Clone, Debug)]
pub struct MicroCase {
    /// The case (explicit particles).
    pub case: Case,
    /// What to measure.
    pub measure: Measure,
    /// Number of steps to run.
    pub steps: u64,
}

impl MicroCase {
    /// The case name.
    pub fn name(&self) -> &str {
        &self.case.spec.name
    }
}

fn impact_cases() -> Vec<MicroCase> {
    let mut out = Vec::new();
    let v = 0.1;
    for (label, d1, d2, wall) in [
        ("equal", D, D, false),
        ("unequal", 1.556e-3, 3.111e-3, false),
        ("wall-particle", D, D, true),
    ] {
        let (m1, m2) = (mass(d1), mass(d2));
        let m_eff = if wall { m1 } else { m1 * m2 / (m1 + m2) };
        let (tc, _) = linear_tc_e(K, GAMMA, m_eff);
        for (res, div, tol) in [("fine", 10000.0, 1e-4), ("coarse", 50.0, 1e-3)] {
            let dt = tc / div;
            let gap = 0.2 * v * tc;
            let (va, vb) = if wall { (v, 0.0) } else { (0.5 * v, -0.5 * v) };
            let list = vec![
                particle(
                    1,
                    d1,
                    [-(0.5 * d1 + 0.5 * gap), 0.0, 0.0],
                    [va, 0.0, 0.0],
                    MotionSpec::Free,
                ),
                particle(
                    2,
                    d2,
                    [0.5 * d2 + 0.5 * gap, 0.0, 0.0],
                    [vb, 0.0, 0.0],
                    if wall {
                        MotionSpec::Fixed
                    } else {
                        MotionSpec::Free
                    },
                ),
            ];
            let name = format!("impact-{label}-{res}");
            let case = spec(
                &name,
                &format!("head-on impact at {v} m/s, d = {d1} and {d2} m, dt = t_c/{div}"),
                Geometry::Free {
                    sector_angle_deg: None,
                },
                list,
                (K, GAMMA),
                (0.0, 0.0, 0.0),
                BridgeSpec::None,
                dt,
                1.6 * tc,
                None,
            );
            out.push(MicroCase {
                steps: (1.6 * tc / dt).ceil() as u64,
                case,
                measure: Measure::Impact { m_eff, tol },
            });
        }
    }
    out
}

fn oblique_cases() -> Vec<MicroCase> {
    // Sphere on a rigid plane z = 0. Elastic normal law (gamma_0 = 0) so that a
    // contact that slides from its first instant slides throughout; k_t = 2 k / 7.
    let r = 0.5 * D;
    let m = mass(D);
    let inertia = 0.4 * m * r * r;
    let kt = 2.0 * K / 7.0;
    let tc = PI * (m / K).sqrt();
    let m_t = 1.0 / (1.0 / m + r * r / inertia);
    let w_t = (kt / m_t).sqrt();
    let vn = 0.002;
    let mut out = Vec::new();
    let mut add = |name: String, vx: f64, vz: f64, wy: f64, sticking: bool| {
        let mu = if sticking { 1e6 } else { 0.3 };
        let vc0 = vx - r * wy; // slip of the contact point along x
        let (jx, regime) = if sticking {
            (
                m_t * (vc0 * (w_t * tc).cos() - vc0),
                "sticking: linear tangential spring, v_c' = v_c cos(w_t t_c)",
            )
        } else {
            let jn = 2.0 * m * vz.abs();
            (
                -mu * jn * vc0.signum(),
                "gross sliding: rigid-body impulse theory, J_t = mu J_n",
            )
        };
        let dt = tc / 2000.0;
        let gap = 0.2 * vz.abs() * tc;
        let mut p = particle(1, D, [0.0, 0.0, r + gap], [vx, 0.0, vz], MotionSpec::Free);
        p.spin = [0.0, wy, 0.0];
        let case = spec(
            &name,
            &format!("oblique impact on a plane: v = ({vx}, 0, {vz}) m/s, spin_y = {wy} rad/s, mu_p = {mu}"),
            Geometry::Plane {
                point: [0.0; 3],
                normal: [0.0, 0.0, 1.0],
            },
            vec![p],
            (K, 0.0),
            (kt, 0.0, mu),
            BridgeSpec::None,
            dt,
            1.6 * tc,
            None,
        );
        out.push(MicroCase {
            steps: (1.6 * tc / dt).ceil() as u64,
            case,
            measure: Measure::Oblique {
                vt_after: vx + jx / m,
                spin_after: wy - r * jx / inertia,
                regime,
            },
        });
    };
    // Test 4: constant resultant speed, varying incident angle (from the normal).
    let speed = 0.005;
    for (deg, stick) in [(70.0, false), (80.0, false), (20.0, true), (45.0, true)] {
        let th = f64::to_radians(deg);
        add(
            format!(
                "oblique-t4-{deg}deg-{}",
                if stick { "stick" } else { "slide" }
            ),
            speed * th.sin(),
            -speed * th.cos(),
            0.0,
            stick,
        );
    }
    // Test 5: constant normal velocity, varying tangential velocity.
    for (vt, stick) in [(0.006, false), (0.012, false), (0.002, true), (0.006, true)] {
        add(
            format!(
                "oblique-t5-vt{vt}-{}",
                if stick { "stick" } else { "slide" }
            ),
            vt,
            -vn,
            0.0,
            stick,
        );
    }
    // Test 6: constant normal velocity, varying spin.
    for (w, stick) in [(8.0, false), (16.0, false), (4.0, true), (8.0, true)] {
        add(
            format!(
                "oblique-t6-spin{w}-{}",
                if stick { "stick" } else { "slide" }
            ),
            0.0,
            -vn,
            w,
            stick,
        );
    }
    out
}

fn energy_case() -> MicroCase {
    let m_eff = 0.5 * mass(D);
    let tc = PI * (m_eff / K).sqrt();
    let dt = tc / 5000.0;
    let v = 0.1;
    let gap = 0.2 * v * tc;
    let list = vec![
        particle(
            1,
            D,
            [-(0.5 * D + 0.5 * gap), 0.0, 0.0],
            [0.5 * v, 0.0, 0.0],
            MotionSpec::Free,
        ),
        particle(
            2,
            D,
            [0.5 * D + 0.5 * gap, 0.0, 0.0],
            [-0.5 * v, 0.0, 0.0],
            MotionSpec::Free,
        ),
    ];
    let case = spec(
        "energy-elastic",
        "undamped frictionless head-on impact; dt = t_c/5000",
        Geometry::Free {
            sector_angle_deg: None,
        },
        list,
        (K, 0.0),
        (0.0, 0.0, 0.0),
        BridgeSpec::None,
        dt,
        1.6 * tc,
        None,
    );
    MicroCase {
        steps: (1.6 * tc / dt).ceil() as u64,
        case,
        measure: Measure::Energy,
    }
}

/// Rupture distance S_c = (1 + theta/2) V^(1/3) (paper eq. 4), m.
fn rupture(theta: f64, v: f64) -> f64 {
    (1.0 + 0.5 * theta) * v.cbrt()
}

fn pulloff_cases() -> Vec<MicroCase> {
    let mut out = Vec::new();
    let theta = 20f64.to_radians();
    for vnl in [1.0, 14.0, 200.0] {
        for radius in [RadiusConvention::Harmonic, RadiusConvention::Reduced] {
            let v = vnl * 1e-12;
            let sc = rupture(theta, v);
            let dt = 1e-5;
            let speed = sc / 1000.0 / dt; // the gap changes by S_c/1000 per step
            let gap0 = 0.5037 * sc; // off the step lattice, so S_c falls inside a step
            let list = vec![
                particle(
                    1,
                    D,
                    [-(0.5 * D + 0.5 * gap0), 0.0, 0.0],
                    [0.5 * speed, 0.0, 0.0],
                    MotionSpec::Prescribed,
                ),
                particle(
                    2,
                    D,
                    [0.5 * D + 0.5 * gap0, 0.0, 0.0],
                    [-0.5 * speed, 0.0, 0.0],
                    MotionSpec::Prescribed,
                ),
            ];
            let rname = match radius {
                RadiusConvention::Harmonic => "harmonic",
                RadiusConvention::Reduced => "reduced",
            };
            let name = format!("pulloff-{vnl}nl-{rname}");
            let case = spec(
                &name,
                "two prescribed spheres: approach, contact, pull apart past rupture, approach again",
                Geometry::Free { sector_angle_deg: None },
                list,
                (K, GAMMA),
                (0.0, 0.0, 0.0),
                BridgeSpec::Willett {
                    surface_tension: 0.020,
                    contact_angle_deg: 20.0,
                    volume: format!("{vnl} nl"),
                    radius,
                },
                dt,
                0.0,
                None,
            );
            out.push(MicroCase {
                steps: 0,
                case,
                measure: Measure::PullOff {
                    speed,
                    overlap: 5e-6,
                },
            });
        }
    }
    out
}

fn seam_cases() -> Vec<MicroCase> {
    let m_eff = 0.5 * mass(D);
    let tc = PI * (m_eff / K).sqrt();
    let dt = tc / 100.0;
    let rho = 0.02;
    let rotation = 15f64.to_radians();
    let mut out = Vec::new();
    for (label, rot) in [("across", 0.0), ("away", rotation)] {
        let t = Transform::rotation(rot);
        let place = |p: [f64; 3]| t.rotate(DVec3::from_array(p)).to_array();
        let list = vec![
            particle(
                1,
                D,
                place([rho, 0.8e-3, 0.0]),
                place([0.01, -0.06, 0.0]),
                MotionSpec::Free,
            ),
            particle(
                2,
                D,
                place([rho + 0.5e-3, -1.55e-3, 0.0]),
                place([-0.01, 0.0, 0.0]),
                MotionSpec::Free,
            ),
        ];
        let case = spec(
            &format!("seam-{label}"),
            "oblique wet collision with friction in a 30 degree periodic sector, drifting across the seam",
            Geometry::Free {
                sector_angle_deg: Some(30.0),
            },
            list,
            (K, GAMMA),
            (2.0 * K / 7.0, 0.5e-3, 0.3),
            BridgeSpec::Willett {
                surface_tension: 0.020,
                contact_angle_deg: 20.0,
                volume: "14 nl".into(),
                radius: RadiusConvention::Harmonic,
            },
            dt,
            4.0 * tc,
            Some(2e-5),
        );
        out.push(MicroCase {
            steps: (4.0 * tc / dt).ceil() as u64,
            case,
            measure: Measure::Seam { rotation: rot },
        });
    }
    out
}

/// Every micro case, in table order.
pub fn cases() -> Vec<MicroCase> {
    let mut v = impact_cases();
    v.extend(oblique_cases());
    v.push(energy_case());
    v.extend(pulloff_cases());
    v.extend(easo_cases());
    v.extend(yade_bridge_cases());
    v.extend(seam_cases());
    v
}

/// Two equal prescribed spheres pulled apart from an overlap of 5 um at
/// 0.05 m/s (relative), dt = 1e-6 s, 20 and 200 nl, for a parity bridge law:
/// `law` builds the bridge spec from the volume text, `sc` gives the
/// rupture gap for a volume (m^3) so the run goes 20 % beyond it.
fn law_pulloff_cases(
    label: &str,
    what: &str,
    law: impl Fn(String) -> BridgeSpec,
    sc: impl Fn(f64) -> f64,
    clip: bool,
    measure: impl Fn(f64) -> Measure,
) -> Vec<MicroCase> {
    let mut out = Vec::new();
    for vnl in [20.0, 200.0] {
        let dt = 1e-6;
        let speed = 0.05; // relative, m/s
        let overlap = 5e-6;
        let steps = ((overlap + 1.2 * sc(vnl * 1e-12)) / (speed * dt)).ceil() as u64;
        let x = 0.5 * D - 0.5 * overlap;
        let list = [(-x, -0.5 * speed), (x, 0.5 * speed)]
            .iter()
            .enumerate()
            .map(|(k, &(x, v))| {
                particle(
                    k as u64 + 1,
                    D,
                    [x, 0.0, 0.0],
                    [v, 0.0, 0.0],
                    MotionSpec::Prescribed,
                )
            })
            .collect();
        let name = format!("pulloff-{label}-{vnl}nl");
        let mut case = spec(
            &name,
            &format!("two prescribed spheres pulled apart from contact; {what}"),
            Geometry::Free {
                sector_angle_deg: None,
            },
            list,
            (K, GAMMA),
            (0.0, 0.0, 0.0),
            law(format!("{vnl} nl")),
            dt,
            steps as f64 * dt,
            None,
        );
        case.spec.contact.normal.clip_at_zero = clip;
        out.push(MicroCase {
            steps,
            case,
            measure: measure(speed * dt),
        });
    }
    out
}

fn easo_cases() -> Vec<MicroCase> {
    law_pulloff_cases(
        "easo",
        "LIGGGHTS' easo capillary law",
        |volume| BridgeSpec::Easo {
            surface_tension: 0.020,
            contact_angle_deg: 20.0,
            volume,
        },
        |v| rupture(20f64.to_radians(), v),
        false,
        |step_gap| Measure::PullOffEaso { step_gap },
    )
}

/// The pull-off of two equal spheres with YADE's Willett_analytic law
/// (`law = "willett_yade"`), 20 and 200 nl; YADE clips the normal force at
/// zero, so the case does too, for parity.
fn yade_bridge_cases() -> Vec<MicroCase> {
    law_pulloff_cases(
        "yade",
        "YADE's Willett_analytic law",
        |volume| BridgeSpec::WillettYade {
            surface_tension: 0.020,
            contact_angle_deg: 20.0,
            volume,
        },
        |v| rupture(20f64.to_radians(), v) * (1.0 + 0.1 * v.cbrt() / (0.5 * D)),
        true,
        |step_gap| Measure::PullOffYade { step_gap },
    )
}

/// The easo capillary force (LIGGGHTS' `easo/capillary/viscous`, capillary
/// part), written out independently of the engine: `pi gamma sqrt(r_i r_j)
/// (exp(A s/R2 + B) + C)`, `s = 0` in contact (EXTERNAL_CODES.md).
fn easo_formula(gamma: f64, theta: f64, ri: f64, rj: f64, v: f64, s: f64) -> f64 {
    let r2 = ri.max(rj);
    let vs = v / r2.powi(3);
    let a = -1.1 * vs.powf(-0.53);
    let b = (-0.148 * vs.ln() - 0.96) * theta * theta - 0.0082 * vs.ln() + 0.48;
    let c = 0.0018 * vs.ln() + 0.078;
    PI * gamma * (ri * rj).sqrt() * ((a * s.max(0.0) / r2 + b).exp() + c)
}

/// Gap `s` (m) of the two equal spheres of a pull-off trajectory at output
/// `k`, and the bridge force (N, attractive positive) implied by the force
/// on particle 2 along the axis once the spring-dashpot `k delta + gamma_0
/// d(delta)/dt` (clipped at zero when `clip`) is taken out.
fn bridge_force_at(traj: &Trajectory, k: usize, r: f64, clip: bool) -> (f64, f64) {
    let d = traj.pos[k][1] - traj.pos[k][0];
    let dist = d.length();
    let n = d / dist;
    let s = dist - 2.0 * r;
    let ddot = -(traj.vel[k][1] - traj.vel[k][0]).dot(n);
    let f_n = if s < 0.0 {
        let f = K * (-s) + GAMMA * ddot;
        if clip {
            f.max(0.0)
        } else {
            f
        }
    } else {
        0.0
    };
    (s, f_n - traj.force[k][1].dot(n))
}

/// The row of a measured rupture gap against the expected `sc` (m): the
/// bridge must break after `sc`, within one step of gap `step_gap` (m).
fn rupture_row(name: &str, sc: f64, gap: f64, step_gap: f64, note: &str) -> Row {
    let rel = (gap - sc) / sc;
    row_err(
        name,
        "rupture gap",
        "m",
        sc,
        gap,
        if rel > 0.0 { rel } else { f64::INFINITY },
        step_gap / sc,
        note,
    )
}

fn easo_rows(mc: &MicroCase, traj: &Trajectory, step_gap: f64) -> Vec<Row> {
    let name = mc.name();
    let (gamma, theta, vol) = (0.020, 20f64.to_radians(), mc.case.bridge_volume);
    let r = 0.5 * D;
    let sc = rupture(theta, vol);
    let mut dev = 0.0f64;
    let mut rupture_gap = f64::NAN;
    let mut curve: Vec<(f64, f64)> = Vec::new();
    for k in 1..traj.t.len() {
        let (s, fb) = bridge_force_at(traj, k, r, false);
        if s > 0.0 && fb == 0.0 {
            rupture_gap = s;
            break;
        }
        let e = easo_formula(gamma, theta, r, r, vol, s);
        dev = dev.max((fb - e).abs() / e);
        curve.push((s, fb));
    }
    // The measured curve against the paper's law (eq. 2, harmonic radius r
    // for equal spheres): differences, not criteria.
    let f0 = eq2(gamma, theta, r, vol, 0.0);
    let pick = |want: f64| -> (f64, f64) {
        curve
            .iter()
            .copied()
            .filter(|p| p.0 > 0.0)
            .min_by(|a, b| (a.0 - want).abs().total_cmp(&(b.0 - want).abs()))
            .unwrap_or((f64::NAN, f64::NAN))
    };
    let contact = curve
        .iter()
        .find(|p| p.0 < 0.0)
        .map(|p| p.1)
        .unwrap_or(f64::NAN);
    let (s_mid, f_mid) = pick(0.5 * sc);
    let (s_end, f_end) = curve
        .iter()
        .copied()
        .rfind(|p| p.0 > 0.0)
        .unwrap_or((f64::NAN, f64::NAN));
    let mut rows = vec![
        row_err(
            name,
            "bridge force vs easo formula",
            "-",
            0.0,
            dev,
            dev,
            1e-6,
            "max |F - easo| / easo until rupture (in contact and stretched)",
        ),
        rupture_row(
            name,
            sc,
            rupture_gap,
            step_gap,
            "S_c = (1 + theta/2) V_b^(1/3); error must be positive and within one step of gap",
        ),
    ];
    for (q, paper, easo, note) in [
        (
            "difference: in-contact force vs paper f_0",
            f0,
            contact,
            "measured, not a criterion: the measured contact force against 2 pi gamma r cos(theta)",
        ),
        (
            "difference: force near S_c/2 vs paper eq. 2",
            eq2(gamma, theta, r, vol, s_mid),
            f_mid,
            "measured, not a criterion: the step closest to S_c/2",
        ),
        (
            "difference: last force before rupture vs paper eq. 2",
            eq2(gamma, theta, r, vol, s_end),
            f_end,
            "measured, not a criterion",
        ),
    ] {
        rows.push(row_err(
            name,
            q,
            "N",
            paper,
            easo,
            (easo - paper) / paper,
            f64::INFINITY,
            note,
        ));
    }
    rows
}

/// YADE's Willett_analytic, written out independently of the engine: eq. 2
/// with the harmonic-mean radius for s > 0, nothing in contact, rupture at
/// `(1 + theta/2)(V^(1/3) + 0.1 V^(2/3)/r)` (Willett et al. 2000, eq. 15).
fn yade_rows(mc: &MicroCase, traj: &Trajectory, step_gap: f64) -> Vec<Row> {
    let name = mc.name();
    let (gamma, theta, vol) = (0.020, 20f64.to_radians(), mc.case.bridge_volume);
    let r = 0.5 * D;
    let r_eff = r; // harmonic mean of two equal radii r: 2 r r / 2 r = r
    let sc = rupture(theta, vol) * (1.0 + 0.1 * vol.cbrt() / r_eff);
    let sc_paper = rupture(theta, vol);
    let mut dev = 0.0f64;
    let mut contact_force = 0.0f64;
    let mut rupture_gap = f64::NAN;
    for k in 1..traj.t.len() {
        // The clipped spring-dashpot (YADE clips; both codes run clipped).
        let (s, fb) = bridge_force_at(traj, k, r, true);
        if s <= 0.0 {
            contact_force = contact_force.max(fb.abs());
            continue;
        }
        if fb == 0.0 {
            rupture_gap = s;
            break;
        }
        let e = eq2(gamma, theta, r_eff, vol, s);
        dev = dev.max((fb - e).abs() / e);
    }
    let f0 = eq2(gamma, theta, r_eff, vol, 0.0);
    vec![
        row_err(
            name,
            "bridge force vs eq. 2 (s > 0)",
            "-",
            0.0,
            dev,
            dev,
            1e-9,
            "max |F - eq. 2| / eq. 2 over the separated steps until rupture",
        ),
        row_err(
            name,
            "bridge force in contact",
            "N",
            0.0,
            contact_force,
            contact_force / f0,
            1e-12,
            "none in contact (relative to the paper's f_0)",
        ),
        rupture_row(
            name,
            sc,
            rupture_gap,
            step_gap,
            "(1 + theta/2)(V_b^(1/3) + 0.1 V_b^(2/3)/r); error positive and within one step of gap",
        ),
        row_err(
            name,
            "difference: in-contact force vs paper f_0",
            "N",
            f0,
            contact_force,
            1.0,
            f64::INFINITY,
            "measured, not a criterion: the paper has f_0 in contact, this law nothing",
        ),
        row_err(
            name,
            "difference: rupture gap vs paper S_c",
            "m",
            sc_paper,
            rupture_gap,
            (rupture_gap - sc_paper) / sc_paper,
            f64::INFINITY,
            "measured, not a criterion: later than eq. 4 by 0.1 V_b^(1/3)/r",
        ),
    ]
}

/// Run a case on the native engine, recording every step.
pub fn run_native(mc: &MicroCase) -> Result<Trajectory, setup::SetupError> {
    let mut sim = setup::simulation(&mc.case, 1)?;
    let mut traj = Trajectory::default();
    push(&mut traj, &sim);
    for _ in 0..mc.steps {
        sim.step()?;
        push(&mut traj, &sim);
    }
    Ok(traj)
}

/// Linear interpolation of the time where `f` crosses zero between k-1 and k.
fn crossing(t: &[f64], f: &[f64], k: usize) -> f64 {
    t[k - 1] + (t[k] - t[k - 1]) * (0.0 - f[k - 1]) / (f[k] - f[k - 1])
}

/// Contact time and restitution of the linear law with the normal force
/// clipped at zero (YADE): the force vanishes at `w t1 = pi - atan(g w /
/// (k - g beta))`, after which the bodies fly apart freely, so the overlap ends
/// at `t1 + delta(t1) / |delta'(t1)|` and `e = |delta'(t1)| / v0`.
fn clipped_tc_e(k: f64, gamma: f64, m: f64) -> (f64, f64) {
    let beta = gamma / (2.0 * m);
    let w = (k / m - beta * beta).sqrt();
    let t1 = (PI - (gamma * w / (k - gamma * beta)).atan()) / w;
    // For unit approach speed:
    let delta = (-beta * t1).exp() * (w * t1).sin() / w;
    let rate = (-beta * t1).exp() * ((w * t1).cos() - beta / w * (w * t1).sin());
    (t1 + delta / (-rate), -rate)
}

/// Measure a trajectory of `mc` (produced by any code) into table rows.
pub fn measure(mc: &MicroCase, traj: &Trajectory) -> Vec<Row> {
    measure_with(mc, traj, mc.case.spec.contact.normal.clip_at_zero)
}

/// [`measure`], against the clipped analytic solution when `clipped`.
pub fn measure_with(mc: &MicroCase, traj: &Trajectory, clipped: bool) -> Vec<Row> {
    let name = mc.name();
    let list = &mc.case.spec.particles.list;
    match &mc.measure {
        Measure::Impact { m_eff, tol } => {
            let (r1, r2) = (0.5 * list[0].diameter, 0.5 * list[1].diameter);
            let delta: Vec<f64> = traj
                .pos
                .iter()
                .map(|p| r1 + r2 - (p[1] - p[0]).length())
                .collect();
            let (tc, e) = if clipped {
                clipped_tc_e(K, GAMMA, *m_eff)
            } else {
                linear_tc_e(K, GAMMA, *m_eff)
            };
            let Some(ks) = delta.iter().position(|&d| d > 0.0) else {
                return vec![row(
                    name,
                    "contact time",
                    "s",
                    tc,
                    f64::NAN,
                    *tol,
                    "no contact happened",
                )];
            };
            let Some(ke) = delta[ks..].iter().position(|&d| d <= 0.0).map(|k| k + ks) else {
                return vec![row(
                    name,
                    "contact time",
                    "s",
                    tc,
                    f64::NAN,
                    *tol,
                    "contact did not end",
                )];
            };
            let t_meas = crossing(&traj.t, &delta, ke) - crossing(&traj.t, &delta, ks);
            let n = (traj.pos[0][1] - traj.pos[0][0]).normalize();
            let rel_v = |k: usize| (traj.vel[k][1] - traj.vel[k][0]).dot(n);
            let e_meas = -rel_v(traj.t.len() - 1) / rel_v(0);
            let (qt, qe, nt, ne) = if clipped {
                (
                    "contact time (force clipped at 0)",
                    "restitution (force clipped at 0)",
                    "clipped law: the force ends at w t1 = pi - atan(g w/(k - g b)); t1 + delta(t1)/|delta'(t1)|",
                    "clipped law: e = |delta'(t1)| / v0",
                )
            } else {
                (
                    "contact time",
                    "restitution",
                    "t_c = pi / sqrt(k/m - (g/2m)^2); start and end interpolated",
                    "e = exp(-g t_c / 2m)",
                )
            };
            vec![
                row(name, qt, "s", tc, t_meas, *tol, nt),
                row(name, qe, "-", e, e_meas, *tol, ne),
            ]
        }
        Measure::Oblique {
            vt_after,
            spin_after,
            regime,
        } => {
            let last = traj.t.len() - 1;
            let tol = 1e-3;
            vec![
                row(
                    name,
                    "tangential velocity after",
                    "m/s",
                    *vt_after,
                    traj.vel[last][0].x,
                    tol,
                    regime,
                ),
                row(
                    name,
                    "spin after",
                    "rad/s",
                    *spin_after,
                    traj.spin[last][0].y,
                    tol,
                    regime,
                ),
            ]
        }
        Measure::Energy => {
            let ke = |k: usize| -> f64 {
                (0..2)
                    .map(|i| 0.5 * mass(list[i].diameter) * traj.vel[k][i].length_squared())
                    .sum()
            };
            let last = traj.t.len() - 1;
            vec![row(
                name,
                "kinetic energy after / before",
                "-",
                1.0,
                ke(last) / ke(0),
                1e-6,
                "energy conservation",
            )]
        }
        Measure::PullOff { .. } => pulloff_rows(mc, traj),
        Measure::PullOffEaso { step_gap } => easo_rows(mc, traj, *step_gap),
        Measure::PullOffYade { step_gap } => yade_rows(mc, traj, *step_gap),
        Measure::Seam { .. } => Vec::new(),
    }
}

/// Eq. 2 of the paper, written out independently of the engine.
fn eq2(gamma: f64, theta: f64, r: f64, v: f64, s: f64) -> f64 {
    let sbar = s * (r / v).sqrt();
    2.0 * PI * gamma * r * theta.cos() / (1.0 + 1.05 * sbar + 2.5 * sbar * sbar)
}

/// Run the pull-off protocol on the native engine (its motion changes by
/// phase, so it is not a fixed step count).
pub fn run_pulloff_native(mc: &MicroCase) -> Result<Trajectory, setup::SetupError> {
    let Measure::PullOff { speed, overlap } = mc.measure else {
        panic!("not a pull-off case")
    };
    let mut sim = setup::simulation(&mc.case, 1)?;
    let sc = mc.case.laws().bridge.rupture_distance();
    let r = 0.5 * D;
    let gap = |sim: &Simulation| (sim.particles.pos[1] - sim.particles.pos[0]).length() - 2.0 * r;
    let set = |sim: &mut Simulation, u: f64| {
        for (k, sign) in [(0usize, 1.0), (1, -1.0)] {
            let v = DVec3::new(sign * 0.5 * u, 0.0, 0.0);
            sim.particles.motion[k] = Motion::Prescribed {
                velocity: v,
                omega_z: 0.0,
            };
            sim.particles.vel[k] = v;
        }
    };
    let mut traj = Trajectory::default();
    push(&mut traj, &sim);
    // Approach to the target overlap.
    while gap(&sim) > -overlap {
        sim.step()?;
        push(&mut traj, &sim);
    }
    // Pull apart past 1.5 S_c.
    set(&mut sim, -speed);
    while gap(&sim) < 1.5 * sc {
        sim.step()?;
        push(&mut traj, &sim);
    }
    // Approach again into contact.
    set(&mut sim, speed);
    while gap(&sim) > -overlap {
        sim.step()?;
        push(&mut traj, &sim);
    }
    Ok(traj)
}

fn pulloff_rows(mc: &MicroCase, traj: &Trajectory) -> Vec<Row> {
    let name = mc.name();
    let BridgeSpec::Willett { radius, .. } = &mc.case.spec.contact.bridge else {
        return vec![];
    };
    let (gamma, theta, vol) = (0.020, 20f64.to_radians(), mc.case.bridge_volume);
    let r = 0.5 * D;
    let r_eff = match radius {
        RadiusConvention::Harmonic => 2.0 * r * r / (r + r),
        RadiusConvention::Reduced => r * r / (r + r),
    };
    let f0 = 2.0 * PI * gamma * r_eff * theta.cos();
    let sc = rupture(theta, vol);
    // Per step: gap s, overlap rate, and the bridge force implied by the
    // measured force on particle 2 along the axis.
    let mut approach_max = 0.0f64;
    let mut contact_dev = 0.0f64;
    let mut eq2_dev = 0.0f64;
    let mut rupture_gap = f64::NAN;
    let mut after_max = 0.0f64;
    let mut recontact_dev = f64::NAN;
    let mut phase = 0; // 0 approach, 1 in contact / bridged, 2 ruptured, 3 contact again
    let mut last_gap = f64::NAN;
    for k in 1..traj.t.len() {
        let (s, fb) = bridge_force_at(traj, k, r, false);
        match phase {
            0 if s >= 0.0 => approach_max = approach_max.max(fb.abs() / f0),
            0 | 1 if s < 0.0 => {
                phase = 1;
                contact_dev = contact_dev.max((fb - f0).abs() / f0);
            }
            1 => {
                if fb == 0.0 {
                    phase = 2;
                    rupture_gap = s;
                    after_max = after_max.max(fb.abs() / f0);
                } else {
                    let e = eq2(gamma, theta, r_eff, vol, s);
                    eq2_dev = eq2_dev.max((fb - e).abs() / e);
                }
            }
            2 if s >= 0.0 => after_max = after_max.max(fb.abs() / f0),
            2 => {
                phase = 3;
                recontact_dev = (fb - f0).abs() / f0;
            }
            _ => {}
        }
        last_gap = s;
    }
    let _ = last_gap;
    let step_gap = sc / 1000.0;
    let rupt_err = (rupture_gap - sc) / sc;
    vec![
        row_err(
            name,
            "force on approach before contact",
            "-",
            0.0,
            approach_max,
            approach_max,
            1e-12,
            "max |F| / f_0 while approaching",
        ),
        row_err(
            name,
            "bridge force in contact",
            "N",
            f0,
            f0 * (1.0 + contact_dev),
            contact_dev,
            1e-12,
            "f_0 = 2 pi gamma r cos(theta), max deviation over the contact",
        ),
        row_err(
            name,
            "bridge force vs eq. 2",
            "-",
            0.0,
            eq2_dev,
            eq2_dev,
            1e-12,
            "max |F - eq.2| / eq.2 over the separated steps",
        ),
        row_err(
            name,
            "rupture gap",
            "m",
            sc,
            rupture_gap,
            if rupt_err > 0.0 {
                rupt_err
            } else {
                f64::INFINITY
            },
            step_gap / sc,
            "S_c = (1 + theta/2) V_b^(1/3); error must be positive and within one step of gap",
        ),
        row_err(
            name,
            "force after rupture, before next contact",
            "-",
            0.0,
            after_max,
            after_max,
            1e-12,
            "max |F| / f_0",
        ),
        row_err(
            name,
            "bridge force on the next contact",
            "N",
            f0,
            f0 * (1.0 + recontact_dev),
            recontact_dev,
            1e-12,
            "a new contact forms a new bridge",
        ),
    ]
}

/// Compare the two seam placements: `across` with the reference `away`
/// rotated back by the placement angle, modulo the sector angle.
pub fn seam_rows(across: (&MicroCase, &Trajectory), away: (&MicroCase, &Trajectory)) -> Vec<Row> {
    let Measure::Seam { rotation } = away.0.measure else {
        return vec![];
    };
    let back = Transform::rotation(-rotation);
    let sector = 30f64.to_radians();
    let (ta, tb) = (across.1, away.1);
    let k = ta.t.len() - 1;
    let mut dx = 0.0f64;
    let mut dv = 0.0f64;
    let mut dw = 0.0f64;
    let vscale = 0.06;
    let wscale = (0..2)
        .map(|i| tb.spin[k][i].length())
        .fold(0.0, f64::max)
        .max(1e-300);
    for i in 0..2 {
        // The seam particle may sit one sector away: choose the image closest.
        let b_pos = back.rotate(tb.pos[k][i]);
        let (best, _) = [-1.0, 0.0, 1.0]
            .iter()
            .map(|m| {
                let t = Transform::rotation(m * sector);
                (t, (t.rotate(ta.pos[k][i]) - b_pos).length())
            })
            .fold((Transform::IDENTITY, f64::INFINITY), |a, b| {
                if b.1 < a.1 {
                    b
                } else {
                    a
                }
            });
        dx = dx.max((best.rotate(ta.pos[k][i]) - b_pos).length() / 0.02);
        dv = dv.max((best.rotate(ta.vel[k][i]) - back.rotate(tb.vel[k][i])).length() / vscale);
        dw = dw.max((best.rotate(ta.spin[k][i]) - back.rotate(tb.spin[k][i])).length() / wscale);
    }
    let name = "seam";
    vec![
        row_err(
            name,
            "position difference",
            "-",
            0.0,
            dx,
            dx,
            1e-12,
            "max |x_across - x_away| / 0.02 m (radius of the placement)",
        ),
        row_err(
            name,
            "velocity difference",
            "-",
            0.0,
            dv,
            dv,
            1e-12,
            "max |v_across - v_away| / 0.06 m/s (impact speed)",
        ),
        row_err(
            name,
            "spin difference",
            "-",
            0.0,
            dw,
            dw,
            1e-12,
            "max |w_across - w_away| / max |w|",
        ),
    ]
}

/// Run every case on the native engine and measure it.
pub fn run_all_native(filter: Option<&str>) -> Result<Vec<Row>, setup::SetupError> {
    let all = cases();
    let mut rows = Vec::new();
    let mut seam: Vec<(MicroCase, Trajectory)> = Vec::new();
    for mc in all {
        if let Some(f) = filter {
            if !mc.name().contains(f) {
                continue;
            }
        }
        match mc.measure {
            Measure::PullOff { .. } => {
                let t = run_pulloff_native(&mc)?;
                rows.extend(measure(&mc, &t));
            }
            Measure::Seam { .. } => {
                let t = run_native(&mc)?;
                seam.push((mc, t));
            }
            _ => {
                let t = run_native(&mc)?;
                rows.extend(measure(&mc, &t));
            }
        }
    }
    if seam.len() == 2 {
        rows.extend(seam_rows(
            (&seam[0].0, &seam[0].1),
            (&seam[1].0, &seam[1].1),
        ));
    }
    Ok(rows)
}

/// The engine-level job of a micro case, for an external code.
pub fn job(mc: &MicroCase) -> wetcell_adapters::Job {
    wetcell_adapters::Job {
        name: mc.name().to_string(),
        config: setup::engine_config(&mc.case, 1),
        particles: setup::explicit_particles(&mc.case),
        steps: mc.steps,
        every: 1,
        trajectory: true,
        torque_groups: Vec::new(),
        momentum_group: Vec::new(),
        snapshot_every: 0,
    }
}

/// A case an external code could not run, and why.
#[derive(Clone, Debug, Serialize)]
pub struct Skipped {
    /// Case.
    pub case: String,
    /// Code.
    pub code: String,
    /// Why.
    pub reason: String,
}

/// Run every case that `code` can express and measure it the same way as
/// the native runs; the cases it cannot express are returned as skipped.
pub fn run_all_external(
    code: &dyn wetcell_adapters::Code,
    filter: Option<&str>,
) -> Result<(Vec<Row>, Vec<Skipped>), wetcell_adapters::AdapterError> {
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for mc in cases() {
        if filter.is_some_and(|f| !mc.name().contains(f)) {
            continue;
        }
        let skip = |reason: String| Skipped {
            case: mc.name().to_string(),
            code: code.name().to_string(),
            reason,
        };
        if matches!(mc.measure, Measure::PullOff { .. } | Measure::Seam { .. }) {
            skipped.push(skip(match mc.measure {
                Measure::PullOff { .. } => {
                    "the paper's Willett law is not in this code (LIGGGHTS runs pulloff-easo, YADE pulloff-yade: the parity laws)".into()
                }
                _ => "no angular periodic boundary in this code".into(),
            }));
            continue;
        }
        match wetcell_adapters::run_job(code, &job(&mc), None) {
            Ok(out) => rows.extend(
                measure_with(
                    &mc,
                    out.outputs.trajectory.as_ref().expect("asked for"),
                    code.clips_normal_force(),
                )
                .into_iter()
                .map(|mut r| {
                    r.code = code.name().to_string();
                    r
                }),
            ),
            Err(wetcell_adapters::AdapterError::Unsupported { what, .. }) => {
                skipped.push(skip(what))
            }
            Err(e) => return Err(e),
        }
    }
    Ok((rows, skipped))
}

/// One table with a column of measured values (and pass marks) per code.
pub fn format_by_code(rows: &[Row], codes: &[&str]) -> String {
    let mut keys: Vec<(String, String, String, f64)> = Vec::new();
    for r in rows {
        let k = (
            r.case.clone(),
            r.quantity.clone(),
            r.unit.clone(),
            r.analytic,
        );
        if !keys.iter().any(|x| x.0 == k.0 && x.1 == k.1) {
            keys.push(k);
        }
    }
    let mut s = format!("{:<30} {:<34} {:>14}", "case", "quantity", "analytic");
    for c in codes {
        s.push_str(&format!(" {:>24}", c));
    }
    s.push('\n');
    for (case, q, unit, analytic) in keys {
        s.push_str(&format!(
            "{:<30} {:<34} {:>14.7e}",
            case,
            format!("{q} [{unit}]"),
            analytic
        ));
        for c in codes {
            match rows
                .iter()
                .find(|r| r.case == case && r.quantity == q && r.code == *c)
            {
                Some(r) => s.push_str(&format!(
                    " {:>14.7e} {:>4} {:>4}",
                    r.measured,
                    format!("{:.0e}", r.rel_error).replace("e-0", "e-"),
                    verdict(r, "ok")
                )),
                None => s.push_str(&format!(" {:>24}", "-")),
            }
        }
        s.push('\n');
    }
    s
}

/// `info` for a measured difference without a criterion (infinite
/// tolerance), else `ok_word` or `FAIL`.
fn verdict(r: &Row, ok_word: &'static str) -> &'static str {
    if r.tolerance.is_infinite() {
        "info"
    } else if r.pass {
        ok_word
    } else {
        "FAIL"
    }
}

/// The table as aligned text.
pub fn format_table(rows: &[Row]) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "{:<34} {:<7} {:<42} {:>14} {:>14} {:>10} {:>8} {}\n",
        "case", "code", "quantity", "analytic", "measured", "rel.error", "tol", "pass"
    ));
    for r in rows {
        s.push_str(&format!(
            "{:<34} {:<7} {:<42} {:>14.7e} {:>14.7e} {:>10.2e} {:>8.0e} {}\n",
            r.case,
            r.code,
            format!("{} [{}]", r.quantity, r.unit),
            r.analytic,
            r.measured,
            r.rel_error,
            r.tolerance,
            verdict(r, "pass")
        ));
    }
    let failed = rows.iter().filter(|r| !r.pass).count();
    s.push_str(&format!(
        "{} passed, {} failed\n",
        rows.len() - failed,
        failed
    ));
    s
}

/// Write the rows as CSV.
pub fn write_csv(rows: &[Row], path: &std::path::Path) -> anyhow::Result<()> {
    use anyhow::Context;
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    for r in rows {
        w.serialize(r)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Write the rows as JSON.
pub fn write_json(rows: &[Row], path: &std::path::Path) -> anyhow::Result<()> {
    use anyhow::Context;
    let text = serde_json::to_string_pretty(&serde_json::json!({
        "units": "SI; each row names its unit",
        "rows": rows,
    }))?;
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}
