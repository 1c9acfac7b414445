//! Measurements on a trajectory of any code, each compared with its
//! analytic result: contact time and restitution, tangential rebound,
//! energy, the bridge force and rupture distance, the seam.

use super::*;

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
