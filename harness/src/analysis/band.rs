//! Shear band and the yield line tau = mu P + c (section 4.1, eq. 5 of the
//! paper).
//!
//! Band selection: in each z row of the grid, the nodes whose strain rate
//! exceeds `fraction` (default 0.8) times the largest finite strain rate of
//! that row ("strain rates higher 80 % of the maximum for different heights");
//! the row maximum is taken over all nodes of the row (inside the optional
//! radial range), before the pressure cut. Nodes with P < `p_min` (default
//! 100 Pa, "neglecting ... data at very low pressure (< 100 Pa)") are then left
//! out, as are nodes with a non-finite strain rate, P or tau and rows whose
//! maximum is not positive. The fit of eq. 5 is an ordinary least-squares
//! line tau = c + mu P over the selected nodes ([`super::fit::ols_line`]: SEs
//! from the residual scatter). Note that neighbouring grid nodes are
//! correlated through the CG kernel, so these SEs understate the uncertainty
//! when the node spacing is below the kernel width; an honest SE of mu and c
//! comes from repeating the fit over independent time windows or replicas.

use super::cg::{CgFields, Grid};
use super::fit::{ols_line, LineFit};
use serde::{Deserialize, Serialize};

/// Options of the band selection.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BandOptions {
    /// Fraction of the row maximum of the strain rate (default 0.8).
    pub fraction: f64,
    /// Smallest pressure kept, Pa (default 100).
    pub p_min: f64,
    /// Optional radial range [r_lo, r_hi] (m) to which rows are restricted
    /// (e.g. to keep wall layers out); `None`: the whole row.
    pub r_range: Option<[f64; 2]>,
    /// Rows below this height (m) are left out: the layers next to the
    /// bottom's wall particles, where tau/P rises (session 10: at 0.6 mm
    /// 42 % of P comes from contacts with bottom wall particles at packing
    /// fraction 0.45), as the side walls are left out by `r_range`.
    /// `None`: every row.
    #[serde(default)]
    pub z_min: Option<f64>,
}

impl Default for BandOptions {
    fn default() -> Self {
        BandOptions {
            fraction: 0.8,
            p_min: 100.0,
            r_range: None,
            z_min: None,
        }
    }
}

/// One selected node.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BandPoint {
    /// Column index.
    pub ir: usize,
    /// Row index.
    pub iz: usize,
    /// Radius, m.
    pub r: f64,
    /// Height, m.
    pub z: f64,
    /// Strain rate, 1/s.
    pub strain_rate: f64,
    /// Pressure P, Pa.
    pub pressure: f64,
    /// Shear stress tau, Pa.
    pub tau: f64,
}

/// The band and the fit tau = mu P + c over it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BandFit {
    /// Options used.
    pub options: BandOptions,
    /// Macroscopic friction coefficient mu (slope).
    pub mu: f64,
    /// Bulk cohesion c, Pa (intercept).
    pub c: f64,
    /// SE of mu.
    pub se_mu: f64,
    /// SE of c, Pa.
    pub se_c: f64,
    /// Covariance of mu and c, Pa.
    pub cov_mu_c: f64,
    /// Number of points in the fit.
    pub n_points: usize,
    /// Mean pressure of the band points, Pa (P_avg of eq. 11/12).
    pub p_avg: f64,
    /// The full line fit (a = c, b = mu), with 90 % intervals.
    pub fit: LineFit,
    /// The selected points (for plotting).
    pub points: Vec<BandPoint>,
}

fn check_len(grid: &Grid, v: &[f64], what: &str) -> Result<(), String> {
    if v.len() != grid.len() {
        return Err(format!(
            "{what} has {} values but the grid has {} nodes",
            v.len(),
            grid.len()
        ));
    }
    Ok(())
}

/// Select the shear-band nodes (see the module doc).
pub fn select_band(
    grid: &Grid,
    strain_rate: &[f64],
    pressure: &[f64],
    tau: &[f64],
    opts: &BandOptions,
) -> Result<Vec<BandPoint>, String> {
    grid.validate()?;
    check_len(grid, strain_rate, "strain rate")?;
    check_len(grid, pressure, "pressure")?;
    check_len(grid, tau, "shear stress")?;
    if !(opts.fraction > 0.0 && opts.fraction < 1.0) {
        return Err(format!("band fraction {} must be in (0, 1)", opts.fraction));
    }
    if opts.p_min.is_nan() {
        return Err("p_min is NaN".into());
    }
    if let Some([lo, hi]) = opts.r_range {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return Err(format!("radial range [{lo}, {hi}] m is empty"));
        }
    }
    let in_range = |r: f64| match opts.r_range {
        None => true,
        Some([lo, hi]) => r >= lo && r <= hi,
    };
    if opts.z_min.is_some_and(f64::is_nan) {
        return Err("z_min is NaN".into());
    }
    let mut out = Vec::new();
    for iz in 0..grid.nz {
        if opts.z_min.is_some_and(|z| grid.z(iz) < z) {
            continue;
        }
        let cols: Vec<usize> = (0..grid.nr).filter(|&ir| in_range(grid.r(ir))).collect();
        let max = cols
            .iter()
            .map(|&ir| strain_rate[grid.index(ir, iz)])
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        if max.is_nan() || max <= 0.0 {
            continue;
        }
        for &ir in &cols {
            let k = grid.index(ir, iz);
            let (g, p, t) = (strain_rate[k], pressure[k], tau[k]);
            if g.is_finite()
                && p.is_finite()
                && t.is_finite()
                && g > opts.fraction * max
                && p >= opts.p_min
            {
                out.push(BandPoint {
                    ir,
                    iz,
                    r: grid.r(ir),
                    z: grid.z(iz),
                    strain_rate: g,
                    pressure: p,
                    tau: t,
                });
            }
        }
    }
    Ok(out)
}

/// Fit tau = mu P + c (OLS) over already selected points. Needs 3 points
/// with at least two distinct pressures.
pub fn fit_points(points: Vec<BandPoint>, opts: &BandOptions) -> Result<BandFit, String> {
    let p: Vec<f64> = points.iter().map(|q| q.pressure).collect();
    let t: Vec<f64> = points.iter().map(|q| q.tau).collect();
    let fit = ols_line(&p, &t).map_err(|e| format!("shear-band fit of tau against P: {e}"))?;
    let p_avg = p.iter().sum::<f64>() / p.len() as f64;
    Ok(BandFit {
        options: *opts,
        mu: fit.b,
        c: fit.a,
        se_mu: fit.se_b,
        se_c: fit.se_a,
        cov_mu_c: fit.cov_ab,
        n_points: points.len(),
        p_avg,
        fit,
        points,
    })
}

/// Select the band from field slices and fit tau = mu P + c.
pub fn fit_band(
    grid: &Grid,
    strain_rate: &[f64],
    pressure: &[f64],
    tau: &[f64],
    opts: &BandOptions,
) -> Result<BandFit, String> {
    let pts = select_band(grid, strain_rate, pressure, tau, opts)?;
    fit_points(pts, opts)
}

/// Select the band from coarse-grained fields (their `strain_rate`,
/// `pressure` and `shear_stress`) and fit tau = mu P + c.
pub fn shear_band_fit(fields: &CgFields, opts: &BandOptions) -> Result<BandFit, String> {
    fit_band(
        &fields.grid,
        &fields.strain_rate,
        &fields.pressure,
        &fields.shear_stress,
        opts,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        Grid {
            r_min: 0.02,
            r_max: 0.10,
            nr: 41,
            z_min: 0.0,
            z_max: 0.04,
            nz: 21,
        }
    }

    /// A band centred at r_c(z) = 0.085 - 0.5 z with Gaussian strain-rate
    /// profile of width 5 mm, P = 2000*0.6*9.81 (0.04 - z) + 20 + 2 ir (Pa),
    /// tau exactly mu P + c on nodes above 0.8 of the row max, and far off the
    /// line elsewhere.
    type Case = (Grid, Vec<f64>, Vec<f64>, Vec<f64>, Vec<(usize, usize)>);

    fn fields(mu: f64, c: f64) -> Case {
        let g = grid();
        let n = g.len();
        let (mut gd, mut p, mut t) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut want = Vec::new();
        for iz in 0..g.nz {
            let z = g.z(iz);
            let rc = 0.085 - 0.5 * z;
            let pz = 2000.0 * 0.6 * 9.81 * (0.04 - z) + 20.0;
            // Row maximum is the node nearest rc; with a 2 mm spacing and
            // width 5 mm the selected set is |r - rc| small enough.
            let vals: Vec<f64> = (0..g.nr)
                .map(|ir| (-(g.r(ir) - rc).powi(2) / (2.0 * 0.005f64.powi(2))).exp())
                .collect();
            let max = vals.iter().cloned().fold(0.0, f64::max);
            for (ir, &v) in vals.iter().enumerate() {
                let k = g.index(ir, iz);
                gd[k] = v;
                p[k] = pz + 2.0 * ir as f64;
                let inside = v > 0.8 * max && p[k] >= 100.0;
                t[k] = if inside {
                    mu * p[k] + c
                } else {
                    5.0 * p[k] + 1000.0
                };
                if inside {
                    want.push((ir, iz));
                }
            }
        }
        (g, gd, p, t, want)
    }

    #[test]
    fn band_and_line_recovered_exactly() {
        // tau = 0.15 P + 40 on the band only: the fit must return mu and c to
        // rounding (1e-10) with zero residual SEs, and exactly the band nodes.
        let (g, gd, p, t, want) = fields(0.15, 40.0);
        let f = fit_band(&g, &gd, &p, &t, &BandOptions::default()).unwrap();
        let got: Vec<(usize, usize)> = f.points.iter().map(|q| (q.ir, q.iz)).collect();
        assert_eq!(got, want);
        assert!(
            (f.mu - 0.15).abs() < 1e-10 && (f.c - 40.0).abs() < 1e-8,
            "{} {}",
            f.mu,
            f.c
        );
        assert!(f.se_mu < 1e-10 && f.se_c < 1e-8);
        assert_eq!(f.n_points, want.len());
        assert!(f.points.iter().all(|q| q.pressure >= 100.0));
        let pavg: f64 = f.points.iter().map(|q| q.pressure).sum::<f64>() / f.n_points as f64;
        assert!((f.p_avg - pavg).abs() < 1e-9);
    }

    #[test]
    fn pressure_cut_and_rows_without_flow() {
        // Rows near the top have P < 100 Pa: none of their nodes may be
        // selected. A row with zero strain rate everywhere is skipped.
        let (g, mut gd, p, t, _) = fields(0.15, 40.0);
        for ir in 0..g.nr {
            gd[g.index(ir, 3)] = 0.0;
        }
        let pts = select_band(&g, &gd, &p, &t, &BandOptions::default()).unwrap();
        assert!(pts.iter().all(|q| q.pressure >= 100.0));
        assert!(pts.iter().all(|q| q.iz != 3));
        // The cut is exercised: some nodes above 0.8 of their row maximum have
        // P < 100 Pa (near the top, P = 20 + 2 ir at z = 0.04 m).
        let excluded = (0..g.len()).filter(|&k| {
            let iz = k / g.nr;
            let max = (0..g.nr).map(|i| gd[g.index(i, iz)]).fold(0.0, f64::max);
            max > 0.0 && gd[k] > 0.8 * max && p[k] < 100.0
        });
        assert!(excluded.count() > 0);
    }

    #[test]
    fn bottom_rows_with_raised_tau_over_p_pull_c_negative_and_the_bottom_cut_restores_it() {
        // The paper's c0 is about 1 Pa. Next to the bottom's wall particles
        // (rows below 2 d = 4.4 mm) tau/P is 0.05 higher, as measured in the
        // cells: these rows hold the largest pressures, so they tilt the
        // line up and its intercept down, far below zero. Leaving them out
        // gives back c to rounding.
        let (g, gd, p, mut t, want) = fields(0.15, 1.0);
        for &(ir, iz) in &want {
            if g.z(iz) < 4.4e-3 {
                let k = g.index(ir, iz);
                t[k] = 0.20 * p[k] + 1.0;
            }
        }
        let all = fit_band(&g, &gd, &p, &t, &BandOptions::default()).unwrap();
        assert!(all.c < -5.0 && all.mu > 0.15, "c {} mu {}", all.c, all.mu);
        let cut = BandOptions {
            z_min: Some(4.4e-3),
            ..Default::default()
        };
        let f = fit_band(&g, &gd, &p, &t, &cut).unwrap();
        assert!(
            (f.c - 1.0).abs() < 1e-8 && (f.mu - 0.15).abs() < 1e-12,
            "{} {}",
            f.c,
            f.mu
        );
        assert!(f.points.iter().all(|q| q.z >= 4.4e-3));
        assert!(f.n_points < all.n_points);
        let nan = BandOptions {
            z_min: Some(f64::NAN),
            ..Default::default()
        };
        assert!(select_band(&g, &gd, &p, &t, &nan)
            .unwrap_err()
            .contains("z_min"));
    }

    #[test]
    fn a_curved_yield_line_fitted_straight_has_the_intercept_of_its_least_squares_chord() {
        // tau = c + mu P + k P^2 at evenly spaced P on [P1, P2]: the least-
        // squares line's intercept is c - k (P1^2 + 4 P1 P2 + P2^2) / 6 (the
        // line of P^2 on a uniform P: 2 m P - m^2 + h^2 / 3, m and h the
        // middle and half width), about c - k P1 P2 for a narrow range. A
        // yield line curving down by k = -1e-5 /Pa over 100-400 Pa moves a
        // true c of 1 Pa to 1 + 0.55 = 1.55 Pa; curving up, to 0.45 Pa.
        let (c, mu, p1, p2) = (1.0, 0.15, 100.0, 400.0);
        for k in [-1e-5, 1e-5] {
            let n = 2001;
            let pts: Vec<BandPoint> = (0..n)
                .map(|i| {
                    let p = p1 + (p2 - p1) * i as f64 / (n - 1) as f64;
                    BandPoint {
                        ir: i,
                        iz: 0,
                        r: 0.0,
                        z: 0.0,
                        strain_rate: 1.0,
                        pressure: p,
                        tau: c + mu * p + k * p * p,
                    }
                })
                .collect();
            let f = fit_points(pts, &BandOptions::default()).unwrap();
            let want = c - k * (p1 * p1 + 4.0 * p1 * p2 + p2 * p2) / 6.0;
            // Discrete points: their variance is h^2 / 3 (n + 1) / (n - 1),
            // which moves the intercept by 2 |k| h^2 / (3 (n - 1)) = 7.5e-5 Pa.
            let disc = 2.0 * k.abs() * (0.5 * (p2 - p1)).powi(2) / (3.0 * (n - 1) as f64);
            assert!(
                (f.c - want).abs() < 1.01 * disc,
                "k {k}: c {} want {want}",
                f.c
            );
        }
    }

    #[test]
    fn noisy_line_se_covers_truth() {
        // Add a deterministic +-2 Pa alternation to tau: mu and c within 3 SE.
        let (g, gd, p, mut t, _) = fields(0.15, 40.0);
        for (k, v) in t.iter_mut().enumerate() {
            *v += if k % 2 == 0 { 2.0 } else { -2.0 };
        }
        let f = fit_band(&g, &gd, &p, &t, &BandOptions::default()).unwrap();
        assert!(
            (f.mu - 0.15).abs() < 3.0 * f.se_mu + 1e-12,
            "{} +- {}",
            f.mu,
            f.se_mu
        );
        assert!((f.c - 40.0).abs() < 3.0 * f.se_c, "{} +- {}", f.c, f.se_c);
    }

    #[test]
    fn radial_range_and_errors() {
        let (g, gd, p, t, _) = fields(0.15, 40.0);
        let o = BandOptions {
            r_range: Some([0.07, 0.10]),
            ..Default::default()
        };
        let pts = select_band(&g, &gd, &p, &t, &o).unwrap();
        assert!(pts.iter().all(|q| q.r >= 0.07));
        assert!(select_band(&g, &gd[1..], &p, &t, &o)
            .unwrap_err()
            .contains("strain rate"));
        let bad = BandOptions {
            fraction: 1.2,
            ..Default::default()
        };
        assert!(select_band(&g, &gd, &p, &t, &bad)
            .unwrap_err()
            .contains("fraction"));
        let high = BandOptions {
            p_min: 1e9,
            ..Default::default()
        };
        assert!(fit_band(&g, &gd, &p, &t, &high)
            .unwrap_err()
            .contains("at least 3"));
    }
}
