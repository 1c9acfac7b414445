//! The effect of a changed setting on the steady torque: a screening table
//! of campaigns (issue 16: the open settings of PARAMETERS.md).
//!
//! Each arm is one campaign (the base, or the base with one setting
//! changed), given by its steady runs: volume, torque mean and its standard
//! error by the plateau rule ([`super::plateau`]), fluctuation s.d./mean and
//! integrated correlation time. For every volume both arms have:
//!
//! - the effect on the torque, `T_var - T_base`, with
//!   `SE = sqrt(SE_var^2 + SE_base^2)` (independent runs), or exactly 0 when
//!   both arms hold the same run (a bridge-only change leaves the dry branch
//!   as it is: the same store key);
//! - the wet increase slope `b = (T(V) - T(0)) / V^(1/3)` of each arm (the
//!   paper's law T = T0 + b V^(1/3) through two points), and its change,
//!   whose SE leaves out the dry run's when both arms share it;
//! - the fluctuation level and correlation time of each arm, since these
//!   set what a precision costs (needed window ~ (s/mean / precision)^2
//!   tau_int).
//!
//! `z = effect / SE`: |z| >= 2 is called resolved (about 95 % two-sided for
//! normal errors), otherwise the effect is within the noise at this
//! precision.

use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// One steady run of an arm.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Point {
    /// Store key (two arms holding the same key share that run).
    pub key: String,
    /// Bridge volume, nl.
    pub volume_nl: f64,
    /// Mean torque over the steady window, N m.
    pub torque_nm: f64,
    /// Its standard error, N m.
    pub se_nm: f64,
    /// Standard deviation of the torque / its mean.
    pub rel_sd: f64,
    /// Integrated correlation time, s.
    pub tau_int_s: f64,
    /// Length of the steady window, s.
    pub window_s: f64,
    /// Whether the run met its precision goal.
    pub precise: bool,
}

/// One campaign: a name (the setting) and its runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Arm {
    /// What it is, e.g. `contact.normal.damping=2e-3`.
    pub name: String,
    /// Its steady runs, one per volume.
    pub points: Vec<Point>,
}

/// The effect of an arm's setting on the torque at one volume.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TorqueEffect {
    /// The arm.
    pub setting: String,
    /// Volume, nl.
    pub volume_nl: f64,
    /// The base's run.
    pub base: Point,
    /// The arm's run.
    pub variant: Point,
    /// Both are the same run.
    pub shared: bool,
    /// `T_var - T_base`, N m.
    pub effect_nm: f64,
    /// Its SE, N m.
    pub se_nm: f64,
    /// effect / SE (0 for a shared run).
    pub z: f64,
}

/// The effect of an arm's setting on the two-point slope b at one volume.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SlopeEffect {
    /// The arm.
    pub setting: String,
    /// The wet volume of the two points, nl.
    pub volume_nl: f64,
    /// b of the base, N (N m / m).
    pub b_base_n: f64,
    /// Its SE, N.
    pub se_base_n: f64,
    /// b of the arm, N.
    pub b_variant_n: f64,
    /// Its SE, N.
    pub se_variant_n: f64,
    /// b_var - b_base, N.
    pub effect_n: f64,
    /// Its SE, N (without the dry run's where both arms share it).
    pub se_n: f64,
    /// effect / SE.
    pub z: f64,
}

/// The screening table.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Effects {
    /// The base arm.
    pub base: Arm,
    /// The changed arms.
    pub variants: Vec<Arm>,
    /// The torque effects.
    pub torque: Vec<TorqueEffect>,
    /// The slope effects.
    pub slope: Vec<SlopeEffect>,
}

fn at(arm: &Arm, v: f64) -> Option<&Point> {
    arm.points.iter().find(|p| (p.volume_nl - v).abs() < 1e-9)
}

fn slope(wet: &Point, dry: &Point) -> (f64, f64) {
    let cbrt = (wet.volume_nl * 1e-12).cbrt();
    (
        (wet.torque_nm - dry.torque_nm) / cbrt,
        wet.se_nm.hypot(dry.se_nm) / cbrt,
    )
}

/// The effects of each variant against the base.
pub fn effects(base: &Arm, variants: &[Arm]) -> Effects {
    let mut torque = Vec::new();
    let mut slopes = Vec::new();
    for var in variants {
        for vp in &var.points {
            let Some(bp) = at(base, vp.volume_nl) else {
                continue;
            };
            let shared = bp.key == vp.key;
            let (effect, se) = if shared {
                (0.0, 0.0)
            } else {
                (vp.torque_nm - bp.torque_nm, vp.se_nm.hypot(bp.se_nm))
            };
            torque.push(TorqueEffect {
                setting: var.name.clone(),
                volume_nl: vp.volume_nl,
                base: bp.clone(),
                variant: vp.clone(),
                shared,
                effect_nm: effect,
                se_nm: se,
                z: if se > 0.0 { effect / se } else { 0.0 },
            });
            if vp.volume_nl <= 0.0 {
                continue;
            }
            // The dry point of each arm: its own 0 nl run, else (a
            // bridge-only change) the base's.
            let Some(bd) = at(base, 0.0) else {
                continue;
            };
            let vd = at(var, 0.0).unwrap_or(bd);
            let (bb, sb) = slope(bp, bd);
            let (bv, sv) = slope(vp, vd);
            let cbrt = (vp.volume_nl * 1e-12).cbrt();
            let dry_shared = vd.key == bd.key;
            let se = if shared && dry_shared {
                0.0
            } else if dry_shared {
                vp.se_nm.hypot(bp.se_nm) / cbrt
            } else {
                sb.hypot(sv)
            };
            let effect = bv - bb;
            slopes.push(SlopeEffect {
                setting: var.name.clone(),
                volume_nl: vp.volume_nl,
                b_base_n: bb,
                se_base_n: sb,
                b_variant_n: bv,
                se_variant_n: sv,
                effect_n: effect,
                se_n: se,
                z: if se > 0.0 { effect / se } else { 0.0 },
            });
        }
    }
    Effects {
        base: base.clone(),
        variants: variants.to_vec(),
        torque,
        slope: slopes,
    }
}

fn verdict(z: f64, shared: bool) -> &'static str {
    if shared {
        "same run"
    } else if z.abs() >= 2.0 {
        "resolved"
    } else {
        "within noise"
    }
}

/// The table as Markdown.
pub fn markdown(e: &Effects) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Base: `{}`. Effect = changed - base, SE = sqrt(SE_changed^2 + SE_base^2) (runs that two arms share count once); |z| >= 2 is resolved.\n",
        e.base.name
    );
    let _ = writeln!(o, "### Torque\n");
    let _ = writeln!(o, "| setting | V_b [nl] | T base [N m] | T changed [N m] | effect [N m] | effect / T base | z | | s.d./mean base, changed | tau_int base, changed [s] | window base, changed [s] |");
    let _ = writeln!(o, "|---|---:|---:|---:|---:|---:|---:|---|---|---|---|");
    for t in &e.torque {
        let _ = writeln!(
            o,
            "| {} | {} | {:.4} +- {:.4} | {:.4} +- {:.4} | {:+.4} +- {:.4} | {:+.1} % | {:+.2} | {} | {:.3}, {:.3} | {:.3}, {:.3} | {:.1}, {:.1} |",
            t.setting,
            t.volume_nl,
            t.base.torque_nm,
            t.base.se_nm,
            t.variant.torque_nm,
            t.variant.se_nm,
            t.effect_nm,
            t.se_nm,
            100.0 * t.effect_nm / t.base.torque_nm,
            t.z,
            verdict(t.z, t.shared),
            t.base.rel_sd,
            t.variant.rel_sd,
            t.base.tau_int_s,
            t.variant.tau_int_s,
            t.base.window_s,
            t.variant.window_s,
        );
    }
    if !e.slope.is_empty() {
        let _ = writeln!(
            o,
            "\n### Slope b = (T(V) - T(0)) / V^(1/3) (paper: 33.46 N)\n"
        );
        let _ = writeln!(
            o,
            "| setting | V_b [nl] | b base [N] | b changed [N] | effect [N] | z | |"
        );
        let _ = writeln!(o, "|---|---:|---:|---:|---:|---:|---|");
        for s in &e.slope {
            let _ = writeln!(
                o,
                "| {} | {} | {:.1} +- {:.1} | {:.1} +- {:.1} | {:+.1} +- {:.1} | {:+.2} | {} |",
                s.setting,
                s.volume_nl,
                s.b_base_n,
                s.se_base_n,
                s.b_variant_n,
                s.se_variant_n,
                s.effect_n,
                s.se_n,
                s.z,
                verdict(s.z, s.se_n == 0.0)
            );
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(key: &str, v: f64, t: f64, se: f64) -> Point {
        Point {
            key: key.into(),
            volume_nl: v,
            torque_nm: t,
            se_nm: se,
            rel_sd: 0.3,
            tau_int_s: 0.2,
            window_s: 10.0,
            precise: true,
        }
    }

    #[test]
    fn a_shared_dry_run_has_no_effect_and_leaves_the_slope_error_to_the_wet_runs() {
        let base = Arm {
            name: "base".into(),
            points: vec![p("d", 0.0, 0.12, 0.005), p("w", 200.0, 0.14, 0.006)],
        };
        let var = Arm {
            name: "radius".into(),
            points: vec![p("d", 0.0, 0.12, 0.005), p("r", 200.0, 0.13, 0.006)],
        };
        let e = effects(&base, &[var]);
        assert!(e.torque[0].shared && e.torque[0].effect_nm == 0.0);
        let w = &e.torque[1];
        assert!((w.effect_nm + 0.01).abs() < 1e-12);
        assert!((w.se_nm - 0.006 * 2f64.sqrt()).abs() < 1e-12);
        let s = &e.slope[0];
        let cbrt = 2e-10f64.cbrt();
        // b_var - b_base = (T_var(200) - T_base(200)) / V^(1/3): the dry
        // run cancels, and so does its error.
        assert!((s.effect_n - (-0.01 / cbrt)).abs() < 1e-9);
        assert!((s.se_n - 0.006 * 2f64.sqrt() / cbrt).abs() < 1e-9);
        assert!((s.b_base_n - 0.02 / cbrt).abs() < 1e-9);
    }

    #[test]
    fn independent_arms_add_all_four_errors_to_the_slope() {
        let base = Arm {
            name: "base".into(),
            points: vec![p("d", 0.0, 0.12, 0.003), p("w", 200.0, 0.14, 0.004)],
        };
        let var = Arm {
            name: "damping".into(),
            points: vec![p("d2", 0.0, 0.13, 0.003), p("w2", 200.0, 0.16, 0.004)],
        };
        let e = effects(&base, &[var]);
        let cbrt = 2e-10f64.cbrt();
        let s = &e.slope[0];
        assert!(
            (s.se_n - 0.01 / cbrt * 2f64.sqrt() * 0.5).abs() < 1e-9,
            "{}",
            s.se_n
        );
        assert!((e.torque[0].z - 0.01 / (0.003 * 2f64.sqrt())).abs() < 1e-9);
        assert!(markdown(&e).contains("| damping | 200 |"));
    }
}
