//! The micro cases: each a two-particle [`Case`] with explicit particles
//! and what it measures (impacts, oblique impacts, energy, bridge pull-off,
//! the sector seam, the other codes' bridge laws).

use super::*;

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
pub(super) fn rupture(theta: f64, v: f64) -> f64 {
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
