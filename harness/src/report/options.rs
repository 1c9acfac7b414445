//! The analysis options of a report, and the sensitivity table that
//! re-analyses the runs with one choice changed at a time.

use super::laws::{fit_laws, Line};
use super::run::analyse_run;
use crate::analysis::cg;
use anyhow::Result;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Options of the analysis.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Options {
    /// Coarse-graining width in particle diameters (default 0.5).
    pub cg_width_d: f64,
    /// Band threshold: fraction of the row maximum of the strain rate.
    pub band_fraction: f64,
    /// Smallest pressure of a band point, Pa (default: the paper's 100 Pa
    /// scaled by the fill height, 100 Pa x H / 0.039 m, so that a smaller
    /// cell leaves out the same top part of its depth).
    pub p_min: Option<f64>,
    /// Start of the averaging window as a fraction of the simulated time
    /// (default: none, the MSER-5 start of the steady state).
    pub window_start_fraction: Option<f64>,
    /// Factor on p_min (1 in reports; the sensitivity table varies it).
    pub p_min_factor: f64,
    /// Band rows closer than this to the bottom (z = 0, the top of its wall
    /// particles) are left out, in mean diameters (default 2, as the side
    /// walls are; at most a third of the fill height): next to wall
    /// particles tau/P rises and the straight line's intercept goes
    /// negative (issue 16).
    pub bottom_gap_d: f64,
    /// Shear-stress definition of the band fit (default sqrt(J2), the
    /// group's; the other is the shear on the planes of the azimuthal flow).
    /// Reports written before it existed used the default.
    #[serde(default)]
    pub shear_stress: cg::ShearStress,
    /// P and tau from the contact stress alone, without the kinetic part
    /// (default false: the total stress, as reports before it).
    #[serde(default)]
    pub contact_stress_only: bool,
    /// How contacts between mobile and wall particles enter the contact
    /// stress (default: as pairs, the full branch; reports before it).
    #[serde(default)]
    pub wall_contacts: WallContacts,
}

/// How a contact between a mobile particle and a wall particle enters the
/// coarse-grained contact stress (issue 16: at the bottom 42 % of P comes
/// from them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallContacts {
    /// An ordinary pair: f (x) b on the whole branch, to the wall particle's
    /// centre (inside the wall layer).
    #[default]
    Pair,
    /// A boundary contact (Weinhart et al. 2012): f (x) b carried on the
    /// mobile particle's part of the branch only, from its centre to the
    /// contact point (fraction r_m / (r_m + r_w) of the branch), as a
    /// geometric wall's.
    MobileSide,
    /// Left out of the stress.
    LeftOut,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            cg_width_d: 0.5,
            band_fraction: 0.8,
            p_min: None,
            window_start_fraction: None,
            p_min_factor: 1.0,
            bottom_gap_d: 2.0,
            shear_stress: cg::ShearStress::SqrtJ2,
            contact_stress_only: false,
            wall_contacts: WallContacts::Pair,
        }
    }
}

/// The law coefficients of one analysis variant (one analysis choice
/// changed from the report's options), for the sensitivity table.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SensitivityRow {
    /// What was changed (`CG width 0.25 d`, ...).
    pub variant: String,
    /// Code.
    pub code: String,
    /// Laws.
    pub laws: String,
    /// Case.
    pub case: String,
    /// c0 and a of eq. 6 (Pa, Pa/m) with standard errors.
    pub c0_a: Option<[f64; 4]>,
    /// T0 and b of eq. 9 (N m, N) with standard errors.
    pub t0_b: Option<[f64; 4]>,
    /// Mean friction coefficient mu of the band fits over the runs.
    pub mu_mean: f64,
}

/// The analysis variants of the sensitivity table: CG width halved and
/// doubled, band fraction 0.7 and 0.9, p_min halved and doubled, the window
/// starting at a quarter and at half of the simulated time.
pub fn variants(base: &Options) -> Vec<(String, Options)> {
    let mut out = vec![("as reported".to_string(), base.clone())];
    for f in [0.5, 2.0] {
        let mut o = base.clone();
        o.cg_width_d = base.cg_width_d * f;
        out.push((format!("CG width {} d", o.cg_width_d), o));
    }
    for b in [0.7, 0.9] {
        let mut o = base.clone();
        o.band_fraction = b;
        out.push((format!("band fraction {b}"), o));
    }
    for f in [0.5, 2.0] {
        let mut o = base.clone();
        o.p_min_factor = base.p_min_factor * f;
        out.push((format!("p_min x {f}"), o));
    }
    for w in [0.25, 0.5] {
        let mut o = base.clone();
        o.window_start_fraction = Some(w);
        out.push((format!("window from {w} of the run"), o));
    }
    let mut o = base.clone();
    o.bottom_gap_d = 0.0;
    out.push(("rows next to the bottom kept".to_string(), o));
    let mut o = base.clone();
    o.shear_stress = match base.shear_stress {
        cg::ShearStress::SqrtJ2 => cg::ShearStress::RThetaZTheta,
        cg::ShearStress::RThetaZTheta => cg::ShearStress::SqrtJ2,
    };
    out.push((
        match o.shear_stress {
            cg::ShearStress::RThetaZTheta => "tau = sqrt(s_rtheta^2 + s_ztheta^2)",
            cg::ShearStress::SqrtJ2 => "tau = sqrt(J2)",
        }
        .to_string(),
        o,
    ));
    let mut o = base.clone();
    o.contact_stress_only = !base.contact_stress_only;
    out.push((
        if o.contact_stress_only {
            "contact stress only (no kinetic part)"
        } else {
            "kinetic part included"
        }
        .to_string(),
        o,
    ));
    for (w, name) in [
        (WallContacts::Pair, "wall-particle contacts as pairs"),
        (
            WallContacts::MobileSide,
            "wall-particle contacts on the mobile side only",
        ),
        (WallContacts::LeftOut, "wall-particle contacts left out"),
    ] {
        if w != base.wall_contacts {
            let mut o = base.clone();
            o.wall_contacts = w;
            out.push((name.to_string(), o));
        }
    }
    out
}

/// Re-analyse the runs under each variant and fit the laws: the effect of
/// the analysis choices on the coefficients.
pub fn sensitivity(dirs: &[PathBuf], base: &Options) -> Result<Vec<SensitivityRow>> {
    let mut rows = Vec::new();
    for (name, o) in variants(base) {
        let mut runs = Vec::new();
        for d in dirs {
            match analyse_run(d, &o) {
                Ok(a) => runs.push(a.result),
                Err(e) => eprintln!("sensitivity `{name}`: {} not analysed: {e:#}", d.display()),
            }
        }
        for l in fit_laws(&runs) {
            let mus: Vec<f64> = runs
                .iter()
                .filter(|r| r.code == l.code && r.laws == l.laws && r.case == l.case)
                .filter_map(|r| r.band.as_ref().map(|b| b.mu))
                .collect();
            let four = |x: &Option<Line>| {
                x.as_ref()
                    .map(|f| [f.intercept, f.se_intercept, f.slope, f.se_slope])
            };
            rows.push(SensitivityRow {
                variant: name.clone(),
                code: l.code.clone(),
                laws: l.laws.clone(),
                case: l.case.clone(),
                c0_a: four(&l.c_vs_vb),
                t0_b: four(&l.t_vs_vb),
                mu_mean: if mus.is_empty() {
                    f64::NAN
                } else {
                    crate::stats::mean(&mus)
                },
            });
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn sensitivity_variants_change_one_choice_each() {
        let base = Options::default();
        let v = variants(&base);
        assert_eq!(v[0].1, base, "the first row is the report's own analysis");
        // The base, 11 analysis choices and the two other treatments of
        // contacts with wall particles.
        assert_eq!(v.len(), 14);
        for (name, o) in &v[1..] {
            let changed = [
                o.cg_width_d != base.cg_width_d,
                o.band_fraction != base.band_fraction,
                o.p_min_factor != base.p_min_factor,
                o.window_start_fraction != base.window_start_fraction,
                o.bottom_gap_d != base.bottom_gap_d,
                o.shear_stress != base.shear_stress,
                o.contact_stress_only != base.contact_stress_only,
                o.wall_contacts != base.wall_contacts,
            ];
            assert_eq!(
                changed.iter().filter(|c| **c).count(),
                1,
                "{name}: exactly one choice changed"
            );
        }
    }
}
